//! Error statistics on small synthetic images with hand-computed answers.

use assao_reference::metrics::*;

fn all(n: usize) -> Vec<bool> {
    vec![true; n]
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn known_rmse_max_psnr_and_mean() {
    // Differences 0.5, −0.25, 0, 0.25 (all exact in f32): mean square 0.375 / 4.
    let a = [1.0, 0.25, 0.5, 0.75];
    let b = [0.5, 0.5, 0.5, 0.5];
    let s = compare(&a, &b, &all(4)).unwrap();
    let rmse = (0.375f64 / 4.0).sqrt();
    assert!(close(s.rmse, rmse), "{}", s.rmse);
    assert_eq!(s.max_abs, 0.5);
    assert!(close(s.mean_signed, 0.125), "{}", s.mean_signed);
    assert!(close(s.psnr_db, -20.0 * rmse.log10()));
    assert!(close(s.psnr_db, 10.280_287_236_002_437), "{}", s.psnr_db);
    assert_eq!((s.pixels, s.nan_excluded), (4, 0));
    // Swapping the images flips only the sign of the mean.
    let t = compare(&b, &a, &all(4)).unwrap();
    assert_eq!((t.rmse, t.max_abs, t.pixels), (s.rmse, s.max_abs, s.pixels));
    assert_eq!(t.mean_signed, -s.mean_signed);
}

#[test]
fn an_rmse_of_one_255th_is_48_db_and_identical_images_are_infinite() {
    let a = vec![0.0f32; 10];
    let b = vec![1.0f32 / 255.0; 10];
    let s = compare(&a, &b, &all(10)).unwrap();
    assert!(
        (s.psnr_db - 48.130_803_608_679_1).abs() < 1e-4,
        "{}",
        s.psnr_db
    );
    let same = compare(&b, &b, &all(10)).unwrap();
    assert_eq!((same.rmse, same.max_abs, same.mean_signed), (0.0, 0.0, 0.0));
    assert_eq!(same.psnr_db, f64::INFINITY);
    assert_eq!(psnr_db(0.1), 20.0);
    assert_eq!(psnr_db(0.0), f64::INFINITY);
}

#[test]
fn the_mask_selects_pixels() {
    let a = [0.0, 1.0, 0.2, 0.9];
    let b = [0.0, 0.0, 0.1, 0.9];
    // Only pixels 2 and 3: differences 0.1 (in f32) and 0.
    let s = compare(&a, &b, &[false, false, true, true]).unwrap();
    let d = f64::from(0.2f32) - f64::from(0.1f32);
    assert_eq!(s.pixels, 2);
    assert_eq!(s.max_abs, d);
    assert!(close(s.rmse, (d * d / 2.0).sqrt()));
    // An empty selection: no pixels, NaN statistics, no error.
    let none = compare(&a, &b, &[false; 4]).unwrap();
    assert_eq!((none.pixels, none.nan_excluded), (0, 0));
    assert!(none.rmse.is_nan() && none.max_abs.is_nan() && none.psnr_db.is_nan());
    assert!(none.mean_signed.is_nan());
}

#[test]
fn nan_pixels_are_excluded_and_counted() {
    let nan = f32::NAN;
    let a = [0.5, nan, 0.5, 0.5, nan];
    let b = [0.25, 0.5, nan, 0.5, 0.5];
    // Pixel 4 is masked off: not counted as a NaN exclusion.
    let mask = [true, true, true, true, false];
    let s = compare(&a, &b, &mask).unwrap();
    assert_eq!((s.pixels, s.nan_excluded), (2, 2));
    assert_eq!(s.max_abs, 0.25);
    assert!(close(s.rmse, (0.0625f64 / 2.0).sqrt()));
    assert!(close(s.mean_signed, 0.125));
    // Only NaN: nothing compared.
    let s = compare(&[nan, nan], &[0.0, nan], &all(2)).unwrap();
    assert_eq!((s.pixels, s.nan_excluded), (0, 2));
    assert!(s.rmse.is_nan());
    // Infinities are not NaN: they show as an infinite error.
    let s = compare(&[f32::INFINITY, 0.0], &[0.0, 0.0], &all(2)).unwrap();
    assert_eq!(s.rmse, f64::INFINITY);
    assert_eq!(s.psnr_db, f64::NEG_INFINITY);
}

#[test]
fn length_mismatches_are_errors() {
    for (a, b, m) in [(3, 2, 3), (2, 3, 3), (3, 3, 2), (0, 0, 1), (1, 0, 0)] {
        let err = compare(&vec![0.0; a], &vec![0.0; b], &vec![true; m]).unwrap_err();
        assert_eq!(err, MetricsError::LengthMismatch { a, b, mask: m });
        assert!(err.to_string().contains("length mismatch"), "{err}");
    }
    let empty = compare(&[], &[], &[]).unwrap();
    assert_eq!(empty.pixels, 0);
}

#[test]
fn valid_mask_drops_sky_and_the_border() {
    let inf = f32::INFINITY;
    // 5 × 4, sky at (2, 1) and (4, 3), a NaN depth at (1, 2).
    #[rustfmt::skip]
    let depth = [
        1.0, 1.0, 1.0, 1.0, 1.0,
        1.0, 1.0, inf, 1.0, 1.0,
        1.0, f32::NAN, 1.0, 1.0, 1.0,
        1.0, 1.0, 1.0, 1.0, inf,
    ];
    let mask = valid_mask(&depth, [5, 4], 0);
    let want: Vec<bool> = depth.iter().map(|d| d.is_finite()).collect();
    assert_eq!(mask, want);
    // Border 1: x in [1, 4), y in [1, 3); of those (2, 1) is sky and (1, 2) NaN.
    let mask = valid_mask(&depth, [5, 4], 1);
    let kept: Vec<usize> = (0..20).filter(|&i| mask[i]).collect();
    assert_eq!(kept, vec![6, 8, 12, 13]);
    // A border of half the size or more leaves nothing.
    assert!(valid_mask(&depth, [5, 4], 2).iter().all(|&m| !m));
    assert!(valid_mask(&depth, [5, 4], u32::MAX).iter().all(|&m| !m));
}

#[test]
fn border_mask_is_the_non_sky_band_the_interior_leaves_out() {
    let inf = f32::INFINITY;
    // 5 × 4, sky at (0, 0) and (2, 1).
    #[rustfmt::skip]
    let depth = [
        inf, 1.0, 1.0, 1.0, 1.0,
        1.0, 1.0, inf, 1.0, 1.0,
        1.0, 1.0, 1.0, 1.0, 1.0,
        1.0, 1.0, 1.0, 1.0, 1.0,
    ];
    let band = border_mask(&depth, [5, 4], 1);
    let kept: Vec<usize> = (0..20).filter(|&i| band[i]).collect();
    // Row 0 but the sky, the first and last columns of rows 1-2, row 3.
    assert_eq!(kept, vec![1, 2, 3, 4, 5, 9, 10, 14, 15, 16, 17, 18, 19]);
    let interior = valid_mask(&depth, [5, 4], 1);
    for i in 0..20 {
        assert!(!(band[i] && interior[i]), "pixel {i} in both");
        assert_eq!(band[i] || interior[i], depth[i].is_finite(), "pixel {i}");
    }
    assert!(border_mask(&depth, [5, 4], 0).iter().all(|&m| !m));
}

#[test]
fn border_limit_is_the_first_border_that_leaves_no_pixel() {
    for size in [[1, 1], [5, 4], [4, 5], [7, 7], [8, 3], [256, 144]] {
        let depth = vec![1.0f32; (size[0] * size[1]) as usize];
        let limit = border_limit(size);
        assert!(
            valid_mask(&depth, size, limit - 1).iter().any(|&m| m),
            "{size:?}: border {} should leave pixels",
            limit - 1
        );
        assert!(
            valid_mask(&depth, size, limit).iter().all(|&m| !m),
            "{size:?}: border {limit} should leave none"
        );
    }
}

#[test]
fn valid_mask_has_one_entry_per_pixel_whatever_the_depth_length() {
    let depth = [1.0f32; 4];
    // Too short: the pixels without a depth are invalid; too long: the extra is ignored.
    assert_eq!(
        valid_mask(&depth, [3, 2], 0),
        vec![true, true, true, true, false, false]
    );
    assert_eq!(valid_mask(&depth, [1, 2], 0), vec![true, true]);
    assert!(valid_mask(&depth, [0, 7], 0).is_empty());
}

#[test]
fn stats_display_names_every_value() {
    let s = compare(&[0.5, f32::NAN], &[0.25, 0.0], &[true, true]).unwrap();
    let text = s.to_string();
    for part in [
        "RMSE 0.250000",
        "max 0.250000",
        "PSNR 12.04 dB",
        "+0.250000",
        "1 pixels",
        "1 NaN",
    ] {
        assert!(text.contains(part), "{text}");
    }
}
