//! Cases: projections and depth ranges (`docs/stability.md`).

use super::*;

#[test]
fn reversed_z_infinite_far() {
    // The sky's clear value 0 is z = n / 0 = ∞ under a reversed infinite projection (spec §3.2):
    // it must be recognised as sky (spec §8 item 3), not turned into NaN.
    case(
        "reversed_z_infinite_far",
        ALL,
        BOTH,
        |p, s| {
            let sky = builtin("sky");
            vec![
                scene_input(
                    &sky,
                    [48, 32],
                    conv(Handedness::Left, ZRange::Reversed, FarPlane::Infinite),
                    p,
                    s,
                ),
                scene_input(&sky, [40, 30], rh_reversed_infinite(), p, s),
                scene_input(
                    &builtin("ball_on_floor"),
                    [41, 29],
                    rh_reversed_infinite(),
                    p,
                    s,
                ),
            ]
        },
        |input, _, _, f| {
            let sky = input.unoccluded.iter().filter(|&&u| u).count();
            if input.variant.starts_with("sky") && sky < input.pixels() / 4 {
                f.push(format!("expected a large sky, got {sky} pixels"));
            }
        },
    );
}

const NEAR_FAR_EXTREME: &str = r#"(
    name: "near_far_extreme",
    camera: (position: (0.0, 1.6, 4.0), look_at: (0.0, 0.6, 0.0), fov_y_degrees: 60.0, near: 0.0001, far: Some(10000000.0)),
    primitives: [
        Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0)),
        Sphere(center: (0.0, 0.7, 0.0), radius: 0.7),
        Box(center: (1.5, 0.5, -1.0), half_extents: (0.5, 0.5, 0.5), rotation_degrees: (0.0, 30.0, 0.0)),
    ],
)"#;

#[test]
fn near_1e_minus_4_far_1e7() {
    // A depth range of 1e11. Reversed Z keeps full precision; standard Z keeps about 2.5
    // significant digits of view depth at 4 m (d = 1 − 2.5e-5, f32 steps of 6e-8 there, 0.24 %
    // of z). Either way the AO must stay within 2 steps, on 99 % of pixels, of the same scene
    // rendered with near 0.1 and far 1000.
    case(
        "near_1e_minus_4_far_1e7",
        ALL,
        BOTH,
        |p, s| {
            let scene = parse("near_far_extreme", NEAR_FAR_EXTREME);
            let mut reference = scene.clone();
            reference.name = "near_far_reference".into();
            reference.camera.near = 0.1;
            reference.camera.far = Some(1000.0);
            let mut v = Vec::new();
            for c in [
                LH,
                conv(Handedness::Left, ZRange::Reversed, FarPlane::Finite),
            ] {
                v.push(scene_input(&reference, [48, 32], c, p, s));
                v.push(scene_input(&scene, [48, 32], c, p, s));
            }
            v
        },
        |input, out, prev, f| {
            if !input.variant.starts_with("near_far_extreme") {
                return;
            }
            let (_, reference) = prev.expect("the reference runs first");
            // Measured on lavapipe: reversed Z equals the reference exactly; standard Z is
            // within 2 steps at 1531 of 1536 pixels or more, at most 11 steps off elsewhere.
            let (steps, share) = (2, 0.99);
            for (side, a, b) in [
                ("gpu", &reference.gpu_output, &out.gpu_output),
                ("oracle", &reference.cpu.output.data, &out.cpu.output.data),
            ] {
                let close = a
                    .iter()
                    .zip(b.iter())
                    .filter(|(x, y)| x.abs_diff(**y) <= steps)
                    .count();
                let worst = a
                    .iter()
                    .zip(b.iter())
                    .map(|(x, y)| x.abs_diff(*y))
                    .max()
                    .unwrap_or(0);
                if verbose() {
                    eprintln!(
                        "{} ({side}): {close}/{} within {steps} of near 0.1, worst {worst}",
                        input.variant,
                        a.len()
                    );
                }
                if (close as f64) < share * a.len() as f64 {
                    f.push(format!(
                        "{side}: only {close} of {} pixels within {steps} steps of the near-0.1 render (need {:.0} %), worst {worst}",
                        a.len(),
                        100.0 * share
                    ));
                }
            }
        },
    );
}

const BEYOND_HALF: &str = r#"(
    name: "beyond_half",
    camera: (position: (0.0, 30.0, 0.0), look_at: (0.0, 29.0, -100.0), fov_y_degrees: 60.0, near: 1.0, far: Some(10000000.0)),
    primitives: [
        Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0)),
        Box(center: (-300.0, 200.0, -2000.0), half_extents: (200.0, 200.0, 200.0)),
        // Its side faces run from 30 km to 100 km: they cross 65504.
        Box(center: (-9000.0, 1500.0, -65000.0), half_extents: (3000.0, 1500.0, 35000.0)),
        Box(center: (30000.0, 30000.0, -200000.0), half_extents: (60000.0, 30000.0, 10000.0)),
    ],
)"#;

#[test]
fn f16_depths_beyond_half_range() {
    // A floor running to the horizon, a box at 2 km and one at 200 km, with f16 depth storage
    // and no fade: view depths beyond 65504 become +∞ in R16F (spec §8 item 1); the port stores
    // the sky value there instead, so those pixels are unoccluded and nothing is NaN or black.
    case(
        "f16_depths_beyond_half_range",
        ALL,
        BOTH,
        |p, s| {
            let scene = parse("beyond_half", BEYOND_HALF);
            [
                conv(Handedness::Left, ZRange::Reversed, FarPlane::Infinite),
                conv(Handedness::Right, ZRange::Standard, FarPlane::Finite),
            ]
            .into_iter()
            .map(|c| {
                let mut input =
                    scene_input(&scene, [48, 32], c, p, s).with("f16 fade off", fade_off);
                input.precision = DepthPrecision::F16;
                let depth = input.view_depth.clone();
                input.mark_unoccluded(|i| depth[i] > 65504.0);
                input
            })
            .collect()
        },
        |input, _, _, f| {
            let beyond = input
                .view_depth
                .iter()
                .filter(|&&z| z > 65504.0 && z.is_finite())
                .count();
            if beyond < 20 {
                f.push(format!("only {beyond} geometry pixels lie beyond 65504"));
            }
        },
    );
}
