//! Error statistics between two images of values in [0, 1] (AO or visibility): RMSE, maximum
//! absolute error, PSNR and mean signed error, over the pixels a mask keeps.
//!
//! ```
//! use assao_reference::metrics::{compare, valid_mask};
//! let depth = [1.0, 2.0, f32::INFINITY, 3.0];
//! let mask = valid_mask(&depth, [2, 2], 0); // sky excluded
//! let stats = compare(&[0.5, 0.5, 0.0, 1.0], &[0.5, 0.25, 1.0, 1.0], &mask).unwrap();
//! assert_eq!((stats.pixels, stats.max_abs), (3, 0.25));
//! ```
//!
//! Invariants: sums run in f64 in pixel order (deterministic); a pixel where either value is
//! NaN (no value, e.g. sky in a [`Truth`](crate::truth::Truth)) is left out and counted in
//! [`Stats::nan_excluded`]; other values are used as they are (an infinity shows up as an
//! infinite error, values outside [0, 1] are not clamped); nothing panics on user data.

use assao_model::Settings;
use std::fmt;

/// The settings that make ASSAO's output comparable with visibility (ground-truth.md): the
/// estimator is not remapped (effective strength 1, power 1, clamp 1) and nothing fades. The
/// bench and the Bevy comparison measure errors under these.
pub fn comparable(settings: &Settings) -> Settings {
    let mut s = *settings;
    s.shadow_multiplier = 1.0 / assao_model::kernel::SHADOW_STRENGTH_SCALE;
    s.shadow_power = 1.0;
    s.shadow_clamp = 1.0;
    no_fade(&s)
}

/// `settings` with the distance fade far beyond any scene, so that it never applies.
pub fn no_fade(settings: &Settings) -> Settings {
    let mut s = *settings;
    s.fade_out_from = 1.0e20;
    s.fade_out_to = 1.0e20;
    s
}

/// Inputs that cannot be compared.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MetricsError {
    #[error("length mismatch: `a` has {a} values, `b` has {b} and the mask has {mask}")]
    LengthMismatch { a: usize, b: usize, mask: usize },
}

/// How far `a` is from `b` over the compared pixels. Over no pixels every statistic is NaN.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stats {
    /// √(mean (a − b)²).
    pub rmse: f64,
    /// max |a − b|.
    pub max_abs: f64,
    /// 20 log₁₀(1 / rmse), the peak value being 1; `f64::INFINITY` when rmse = 0.
    pub psnr_db: f64,
    /// mean (a − b): positive when `a` is brighter (less occluded) than `b`.
    pub mean_signed: f64,
    /// Pixels compared: kept by the mask and a number in both images.
    pub pixels: usize,
    /// Pixels kept by the mask but left out because `a` or `b` is NaN there.
    pub nan_excluded: usize,
}

impl fmt::Display for Stats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "RMSE {:.6}, max {:.6}, PSNR {:.2} dB, mean signed {:+.6} over {} pixels ({} NaN excluded)",
            self.rmse, self.max_abs, self.psnr_db, self.mean_signed, self.pixels, self.nan_excluded
        )
    }
}

/// The smallest border that leaves no pixel of a `size` image inside [`valid_mask`]'s border
/// (a border must be below it to count anything): half the shorter side, rounded up.
pub fn border_limit(size: [u32; 2]) -> u32 {
    size[0].min(size[1]).div_ceil(2)
}

/// The pixels worth comparing in a `size` image: true where the view depth is finite (not
/// sky) and the pixel is at least `border` pixels from every edge (x in [border, W − border),
/// likewise y), so that a screen-space kernel of that reach fits on screen. Always W × H
/// entries: pixels `view_depth` has no entry for are false, extra entries are ignored.
pub fn valid_mask(view_depth: &[f32], size: [u32; 2], border: u32) -> Vec<bool> {
    let (w, h) = (size[0], size[1]);
    let inside = |c: u32, len: u32| c >= border && c < len.saturating_sub(border);
    // `border_limit` restates `inside` for the whole image: keep the two together.
    let mut mask = Vec::with_capacity(w as usize * h as usize);
    for y in 0..h {
        for x in 0..w {
            let i = y as usize * w as usize + x as usize;
            let sky = view_depth.get(i).is_none_or(|d| !d.is_finite());
            mask.push(!sky && inside(x, w) && inside(y, h));
        }
    }
    mask
}

/// The border band of a `size` image: true where the view depth is finite (not sky) and the
/// pixel is fewer than `border` pixels from some edge, the pixels [`valid_mask`] leaves out
/// for their position. The two masks partition the image's non-sky pixels.
pub fn border_mask(view_depth: &[f32], size: [u32; 2], border: u32) -> Vec<bool> {
    let interior = valid_mask(view_depth, size, border);
    let everything = valid_mask(view_depth, size, 0);
    everything
        .iter()
        .zip(&interior)
        .map(|(&any, &inner)| any && !inner)
        .collect()
}

/// Statistics of `a − b` over the pixels where `mask` is true and neither value is NaN. All
/// three slices must have the same length.
pub fn compare(a: &[f32], b: &[f32], mask: &[bool]) -> Result<Stats, MetricsError> {
    if a.len() != b.len() || a.len() != mask.len() {
        return Err(MetricsError::LengthMismatch {
            a: a.len(),
            b: b.len(),
            mask: mask.len(),
        });
    }
    let (mut pixels, mut nan_excluded) = (0usize, 0usize);
    let (mut sum, mut sum_sq, mut max_abs) = (0.0f64, 0.0f64, 0.0f64);
    for ((&x, &y), _) in a.iter().zip(b).zip(mask).filter(|(_, &m)| m) {
        if x.is_nan() || y.is_nan() {
            nan_excluded += 1;
            continue;
        }
        let d = f64::from(x) - f64::from(y);
        pixels += 1;
        sum += d;
        sum_sq += d * d;
        max_abs = max_abs.max(d.abs());
    }
    if pixels == 0 {
        return Ok(Stats {
            rmse: f64::NAN,
            max_abs: f64::NAN,
            psnr_db: f64::NAN,
            mean_signed: f64::NAN,
            pixels,
            nan_excluded,
        });
    }
    let n = pixels as f64;
    let rmse = (sum_sq / n).sqrt();
    Ok(Stats {
        rmse,
        max_abs,
        psnr_db: psnr_db(rmse),
        mean_signed: sum / n,
        pixels,
        nan_excluded,
    })
}

/// 20 log₁₀(1 / rmse) for a peak value of 1; `f64::INFINITY` for rmse = 0.
pub fn psnr_db(rmse: f64) -> f64 {
    if rmse == 0.0 {
        f64::INFINITY
    } else {
        -20.0 * rmse.log10()
    }
}
