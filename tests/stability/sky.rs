//! Cases: sky and non-finite depth (`docs/stability.md`).

use super::*;

#[test]
fn sky_clear_value_next_to_geometry() {
    // Sky at the depth buffer's clear value (1 standard, 0 reversed) beside geometry, in four
    // of the eight conventions, and a frame of nothing but sky (spec §8 item 3).
    case(
        "sky_clear_value_next_to_geometry",
        ALL,
        BOTH,
        |p, s| {
            let sky = builtin("sky");
            // lh-standard-infinite, lh-reversed-infinite, rh-standard-finite, rh-reversed-finite.
            let mut out: Vec<Input> = [1, 3, 4, 6]
                .into_iter()
                .map(|k| scene_input(&sky, [40, 30], DepthConvention::ALL[k], p, s))
                .collect();
            out.push(scene_input(&parse("all_sky", ALL_SKY), [24, 16], LH, p, s));
            out
        },
        |input, out, _, f| {
            if input.variant.starts_with("all_sky") {
                every_pixel_unoccluded("all sky", input, out, f);
            }
        },
    );
}

/// `ball_on_floor` with `value` written into the depth at a scattered set of pixels and a 6×6
/// block; those pixels must be unoccluded (spec §8 item 3).
fn poisoned_depth(preset: &Preset, supplied: bool, value: f32, label: &str) -> Vec<Input> {
    let scene = builtin("ball_on_floor");
    [LH, rh_reversed_infinite()]
        .into_iter()
        .map(|c| {
            let mut input = scene_input(&scene, [40, 30], c, preset, supplied);
            let w = input.viewport[0] as usize;
            for i in 0..input.pixels() {
                let (x, y) = (i % w, i / w);
                if (x * 7 + y * 3) % 23 == 0 || ((20..26).contains(&x) && (14..20).contains(&y)) {
                    input.depth[i] = value;
                    input.unoccluded[i] = true;
                }
            }
            input.variant = format!("{} depth={label}", input.variant);
            input
        })
        .collect()
}

#[test]
fn nan_depth() {
    case(
        "nan_depth",
        ALL,
        BOTH,
        |p, s| poisoned_depth(p, s, f32::NAN, "nan"),
        no_check,
    );
}

#[test]
fn positive_infinite_depth() {
    case(
        "positive_infinite_depth",
        ALL,
        BOTH,
        |p, s| poisoned_depth(p, s, f32::INFINITY, "+inf"),
        no_check,
    );
}

#[test]
fn negative_infinite_depth() {
    case(
        "negative_infinite_depth",
        ALL,
        BOTH,
        |p, s| poisoned_depth(p, s, f32::NEG_INFINITY, "-inf"),
        no_check,
    );
}

#[test]
fn out_of_range_depth() {
    // Values no depth buffer holds (negative, above 1, ±1e30, f32::MAX, the smallest normal and
    // a denormal) on every fifth diagonal: some linearise behind the camera or beyond the sky
    // depth (sky), others to depths nearer than the near plane (geometry); only the universal
    // checks apply, which include GPU = oracle.
    case(
        "out_of_range_depth",
        ALL,
        BOTH,
        |p, s| {
            let scene = builtin("ball_on_floor");
            let values = [
                -0.5,
                1.5,
                2.0,
                -1.0e30,
                1.0e30,
                f32::MAX,
                f32::MIN_POSITIVE,
                1.0e-40,
            ];
            [
                LH,
                conv(Handedness::Left, ZRange::Reversed, FarPlane::Finite),
            ]
            .into_iter()
            .map(|c| {
                let mut input = scene_input(&scene, [40, 30], c, p, s);
                let w = input.viewport[0] as usize;
                for i in 0..input.pixels() {
                    if (i % w + i / w).is_multiple_of(5) {
                        input.depth[i] = values[(i / 5) % values.len()];
                    }
                }
                input.variant = format!("{} depth=out-of-range", input.variant);
                input
            })
            .collect()
        },
        no_check,
    );
}
