//! Input checks, non-finite depths, supplied normals, and the spec's numbers for
//! linearisation, constants and the settings that shape the result.

use super::*;

#[test]
fn invalid_input_is_an_error() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, facing(5.0));
    let p = preset("high");
    let ok = input(&frame, cam, &p);
    assert!(oracle::run(&ok).is_ok());

    let short = &frame.depth[..100];
    let e = oracle::run(&Input { depth: short, ..ok }).unwrap_err();
    assert!(
        matches!(
            e,
            Error::DepthLength {
                got: 100,
                want: 1024
            }
        ),
        "{e}"
    );
    let e = oracle::run(&Input {
        normals: Some(&frame.normals[..5]),
        ..ok
    })
    .unwrap_err();
    assert!(matches!(e, Error::NormalsLength { .. }), "{e}");
    let e = oracle::run(&Input {
        viewport: [33, 32],
        ..ok
    })
    .unwrap_err();
    assert!(matches!(e, Error::DepthSize { .. }), "{e}");
    let e = oracle::run(&Input {
        viewport: [0, 32],
        ..ok
    })
    .unwrap_err();
    assert!(matches!(e, Error::Viewport(_)), "{e}");

    let nan = Settings {
        radius: f32::NAN,
        ..p.settings
    };
    let e = oracle::run(&Input {
        settings: &nan,
        ..ok
    })
    .unwrap_err();
    assert!(matches!(e, Error::Settings(_)), "{e}");
    let unordered = Settings {
        fade_out_from: 10.0,
        fade_out_to: 5.0,
        ..p.settings
    };
    assert!(oracle::run(&Input {
        settings: &unordered,
        ..ok
    })
    .is_err());

    let ortho = Mat4::from_cols_array_2d(&[
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.01, 0.0],
        [0.0, 0.0, -0.001, 1.0],
    ])
    .to_cols_array_2d();
    let e = oracle::run(&Input {
        projection: ortho,
        ..ok
    })
    .unwrap_err();
    assert!(matches!(e, Error::Projection(_)), "{e}");
    let mut flipped = cam.cols();
    flipped[1][1] = -flipped[1][1];
    assert!(matches!(
        oracle::run(&Input {
            projection: flipped,
            ..ok
        }),
        Err(Error::Projection(_))
    ));
    let mut non_finite = cam.cols();
    non_finite[2][2] = f32::INFINITY;
    assert!(matches!(
        oracle::run(&Input {
            projection: non_finite,
            ..ok
        }),
        Err(Error::Projection(_))
    ));

    let mut bad = p.clone();
    bad.features |= Features::ADAPTIVE | Features::IMPORTANCE_MAP; // adaptive needs Highest
    assert!(matches!(
        oracle::run(&Input { preset: &bad, ..ok }),
        Err(Error::Preset(_))
    ));
    assert!(matches!(
        oracle::run(&Input {
            scissor: Some([20, 0, 10, 5]),
            ..ok
        }),
        Err(Error::Scissor(_))
    ));
    assert!(matches!(
        oracle::run(&Input {
            normals: Some(&frame.normals),
            normals_unpack: [f32::NAN, -1.0],
            ..ok
        }),
        Err(Error::NormalDecode)
    ));
    assert!(matches!(converged(&ok, 0), Err(Error::Taps(0))));
    assert!(matches!(
        converged(
            &Input {
                projection: ortho,
                ..ok
            },
            16
        ),
        Err(Error::Projection(_))
    ));
}

#[test]
fn non_finite_depths_are_sky_not_panics() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let mut frame = render(cam, size, 1.0, crease);
    for (i, d) in frame.depth.iter_mut().enumerate() {
        match i % 7 {
            0 => *d = f32::NAN,
            3 => *d = f32::INFINITY,
            5 => *d = -4.0,
            _ => {}
        }
    }
    for p in Preset::builtin() {
        let out = oracle::run(&input(&frame, cam, &p)).unwrap();
        assert_eq!(out.output.size, size);
        let v = converged(&input(&frame, cam, &p), 16).unwrap();
        assert!(v.data.iter().all(|x| (0.0..=1.0).contains(x)));
    }
}

#[test]
fn supplied_normals_use_unpack_and_world_to_view() {
    // Normals stored as world-space with a 90° rotation about y and a custom encoding must give
    // the same result as plain view-space normals with the default encoding.
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    let p = preset("high");
    let mut plain = input(&frame, cam, &p);
    plain.normals = Some(&frame.normals);
    let want = oracle::run(&plain).unwrap();
    // World n_w = R⁻¹ n_v with R: x → z (columns: R·x̂ = ẑ, R·ŷ = ŷ, R·ẑ = −x̂).
    let cols = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]];
    let r = glam::Mat3::from_cols_array_2d(&cols);
    let encoded: Vec<[f32; 3]> = frame
        .normals
        .iter()
        .map(|e| {
            let n_view = Vec3::from_array(*e) * 2.0 - Vec3::ONE;
            let n_world = r.inverse() * n_view;
            (n_world * 0.25 + Vec3::splat(0.5)).to_array() // decode: 4·enc − 2
        })
        .collect();
    let got = oracle::run(&Input {
        normals: Some(&encoded),
        normals_unpack: [4.0, -2.0],
        normals_world_to_view: cols,
        ..plain
    })
    .unwrap();
    let diff = want
        .output
        .data
        .iter()
        .zip(&got.output.data)
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap();
    assert!(diff <= 1, "max byte difference {diff}");
}

#[test]
fn depth_linearisation_matches_spec_examples() {
    // Spec §3.2: n = 0.1, f = 100: d = 0.900901 → 1.0 (standard), d = 0.099099 → 1.0 (reversed),
    // LH and RH alike; infinite far: n / (1 − d) and n / d.
    let f32_ = DepthPrecision::F32;
    let cases = [
        (perspective_lh(1.0, 0.1, 100.0), 0.900901, 1.0),
        (perspective_rh(1.0, 0.1, 100.0), 0.900901, 1.0),
        (perspective_lh(1.0, 100.0, 0.1), 0.099099, 1.0),
        (perspective_rh(1.0, 100.0, 0.1), 0.099099, 1.0),
        (persp(1.0, 1.0, -0.1, 1.0), 0.75, 0.4),
        (persp(1.0, 0.0, 0.1, 1.0), 0.25, 0.4),
    ];
    for (i, (m, d, want)) in cases.into_iter().enumerate() {
        let z = oracle::view_depth(&m.to_cols_array_2d(), d, f32_).unwrap();
        assert!((z - want).abs() < 1e-4, "case {i}: {z}");
    }
    // Sky: the far clear value of an infinite projection, beyond-range and negative depths.
    let inf = persp(1.0, 1.0, -0.1, 1.0).to_cols_array_2d();
    assert_eq!(oracle::view_depth(&inf, 1.0, f32_).unwrap(), 1.0e15);
    assert_eq!(
        oracle::view_depth(&inf, 1.0 - 1e-7, DepthPrecision::F16).unwrap(),
        65504.0
    );
    assert_eq!(oracle::view_depth(&inf, 1.5, f32_).unwrap(), 1.0e15);
    assert_eq!(oracle::view_depth(&inf, f32::NAN, f32_).unwrap(), 1.0e15);
}

#[test]
fn constants_follow_spec_section_3() {
    let cam = Camera::lh(40, 20);
    let proj = oracle::Projection::from_columns(&cam.cols()).unwrap();
    assert!((proj.ty - (FOV * 0.5).tan()).abs() < 1e-6);
    assert!((proj.tx - 2.0 * (FOV * 0.5).tan()).abs() < 1e-6);
    let mut s = Settings {
        shadow_multiplier: 5.0,
        sharpness: 0.25,
        ..Settings::default()
    };
    let lowest = preset("lowest");
    let c = oracle::Constants::new(&lowest, &s, &proj, DepthPrecision::F16);
    assert!((c.effect_radius - 1.2 * 0.8).abs() < 1e-6);
    assert_eq!(c.shadow_strength, 10.0);
    assert_eq!(c.inv_sharpness, 0.75);
    assert_eq!(c.precision_offset_mod, 0.9992);
    // L_near = 1.2 · raw radius · 1.5 / ty.
    assert!((c.near_limit - 1.2 * 1.2 * 1.5 / proj.ty).abs() < 1e-5);
    assert!((c.radius_at(0.0) - 0.2 * c.effect_radius).abs() < 1e-6);
    assert!((c.radius_at(1e9) - c.effect_radius).abs() < 1e-6);
    assert_eq!(c.fade(10.0), 1.0);
    assert!((c.fade(175.0) - 0.5).abs() < 1e-6);
    assert_eq!(c.fade(400.0), 0.0);
    s.fade_out_from = 7.0;
    s.fade_out_to = 7.0;
    let c = oracle::Constants::new(&lowest, &s, &proj, DepthPrecision::F32);
    assert_eq!((c.fade(6.9), c.fade(7.0)), (1.0, 0.0));
    s.radius = 0.0;
    let c = oracle::Constants::new(&lowest, &s, &proj, DepthPrecision::F32);
    assert!(c.effect_radius > 0.0 && c.near_limit > 0.0 && c.radius_at(3.0) > 0.0);
}

#[test]
fn strength_power_and_fade_settings_act() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    for name in ["low", "high", "highest"] {
        let p = preset(name);
        let base = oracle::run(&input(&frame, cam, &p)).unwrap();
        assert!(base.output.data.iter().any(|&v| v < 235), "{name}");
        let run = |s: Settings| {
            oracle::run(&Input {
                settings: &s,
                ..input(&frame, cam, &p)
            })
            .unwrap()
            .output
        };
        let all_white = |o: Plane<u8>| o.data.iter().all(|&v| v == 255);
        let with = |f: &dyn Fn(&mut Settings)| {
            let mut s = p.settings;
            f(&mut s);
            s
        };
        assert!(
            all_white(run(with(&|s| s.shadow_multiplier = 0.0))),
            "{name}"
        );
        assert!(all_white(run(with(&|s| s.shadow_power = 0.0))), "{name}");
        // Everything is nearer than 6: a fade ending at 1 removes all AO, one at 1000 none.
        let faded = with(&|s| {
            s.fade_out_from = 0.5;
            s.fade_out_to = 1.0
        });
        assert!(all_white(run(faded)), "{name}");
        let step = with(&|s| {
            s.fade_out_from = 1000.0;
            s.fade_out_to = 1000.0
        });
        assert_eq!(run(step), base.output, "{name}");
        // A radius of 0 is legal and gives no occlusion (and no NaN).
        assert!(all_white(run(with(&|s| s.radius = 0.0))), "{name}");
    }
}
