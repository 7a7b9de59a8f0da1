//! Cases: settings at the ends of their ranges (`docs/stability.md`).

use super::*;

/// The settings cases' scenes: `ball_on_floor` (LH standard) and `sky` (RH reversed infinite).
fn settings_inputs(
    p: &Preset,
    s: bool,
    label: &str,
    change: impl Fn(&mut Settings) + Copy,
) -> Vec<Input> {
    vec![
        scene_input(&builtin("ball_on_floor"), [40, 30], LH, p, s).with(label, change),
        scene_input(&builtin("sky"), [40, 30], rh_reversed_infinite(), p, s).with(label, change),
    ]
}

#[test]
fn radius_zero() {
    // The radius is floored at MIN_RADIUS (spec §8 item 4: F = −∞, log2 ρ = −∞): every tap rounds
    // to the centre texel and falls off; no AO anywhere, nothing NaN.
    case(
        "radius_zero",
        ALL,
        BOTH,
        |p, s| settings_inputs(p, s, "radius=0", |s| s.radius = 0.0),
        |input, out, _, f| every_pixel_unoccluded("radius 0", input, out, f),
    );
}

#[test]
fn radius_huge() {
    // The largest radius (1e5): taps land up to 1e5 half texels away, clamped onto the border,
    // at the coarsest MIP level.
    let max = Settings::spec("radius").unwrap().max as f32;
    case(
        "radius_huge",
        ALL,
        BOTH,
        move |p, s| settings_inputs(p, s, "radius=max", move |s| s.radius = max),
        no_check,
    );
}

#[test]
fn fade_out_from_equals_to() {
    // Undefined in the original (spec §3.3, §8 item 4); the port steps at `to`: 1 before, 0 from
    // it. Each scene runs with the step beyond every depth (= no fade) and then at 0 (everything
    // unoccluded) and at 4.5 m: nearer than that the generate output equals the no-fade one,
    // from it on it is unoccluded.
    case(
        "fade_out_from_equals_to",
        ALL,
        BOTH,
        |p, s| {
            let mut v = Vec::new();
            for no_fade in settings_inputs(p, s, "fade=1e29..1e29", fade_off) {
                for to in [0.0f32, 4.5] {
                    let mut step = no_fade.clone().with(&format!("fade={to}..{to}"), |s| {
                        s.fade_out_from = to;
                        s.fade_out_to = to;
                    });
                    // The fade reads the pulled centre depth 0.9999 z (f32 storage).
                    let depth = step.view_depth.clone();
                    step.mark_unoccluded(|i| 0.9999 * depth[i] >= to * 1.0001);
                    v.push(no_fade.clone());
                    v.push(step);
                }
            }
            v
        },
        |input, out, prev, f| {
            let to = input.settings.fade_out_to;
            if to == FADE_OFF {
                return;
            }
            if to == 0.0 {
                every_pixel_unoccluded("fade 0..0", input, out, f);
            }
            let (ref_input, reference) = prev.expect("the no-fade input runs first");
            let nearer = |i: usize| 0.9999 * input.view_depth[i] < to * 0.9999;
            let now = generated_at(input, out, nearer);
            let before = generated_at(ref_input, reference, nearer);
            let changed: Vec<String> = now
                .iter()
                .zip(&before)
                .filter(|(a, b)| a.2 != b.2 || a.3 != b.3)
                .map(|(a, b)| {
                    format!(
                        "slice {} texel {}: gpu {} cpu {} (no fade: gpu {} cpu {})",
                        a.0, a.1, a.2, a.3, b.2, b.3
                    )
                })
                .collect();
            if !changed.is_empty() {
                f.push(format!(
                    "{} texels nearer than fade_out_to changed: {}",
                    changed.len(),
                    changed
                        .iter()
                        .take(4)
                        .cloned()
                        .collect::<Vec<_>>()
                        .join("; ")
                ));
            }
            if to > 0.0 && !now.iter().any(|t| t.3 < 250) {
                f.push(
                    "no occlusion left nearer than fade_out_to: the scene does not test the step"
                        .into(),
                );
            }
        },
    );
}

#[test]
fn shadow_power_zero() {
    // pow(x, 0) = 1, and pow(0, 0) is guarded by safe_pow (spec §8 item 4): no AO at all.
    case(
        "shadow_power_zero",
        ALL,
        BOTH,
        |p, s| settings_inputs(p, s, "shadow_power=0", |s| s.shadow_power = 0.0),
        |input, out, _, f| every_pixel_unoccluded("shadow power 0", input, out, f),
    );
}

#[test]
fn extreme_shadow_settings() {
    // Strength, clamp, power and detail at their maxima, threshold 0: fully black is allowed
    // (darkest_byte is then 0) but nothing may be NaN; and strength 0, which gives no AO.
    case(
        "extreme_shadow_settings",
        ALL,
        BOTH,
        |p, s| {
            let mut v = settings_inputs(p, s, "strongest", |s| {
                s.shadow_multiplier = 5.0;
                s.shadow_clamp = 1.0;
                s.shadow_power = 10.0;
                s.horizon_angle_threshold = 0.0;
                s.detail_shadow_strength = 5.0;
            });
            // A power below 1 with the clamp at 1: fully occluded texels are 0^0.1, which is
            // 0 (§8 item 4), not the 0.2 a floor of 1e-7 under the power would give.
            v.extend(settings_inputs(p, s, "strongest_power=0.1", |s| {
                s.shadow_multiplier = 5.0;
                s.shadow_clamp = 1.0;
                s.shadow_power = 0.1;
                s.detail_shadow_strength = 5.0;
            }));
            v.extend(settings_inputs(p, s, "shadow_multiplier=0", |s| {
                s.shadow_multiplier = 0.0
            }));
            v
        },
        |input, out, _, f| {
            if input.settings.shadow_multiplier == 0.0 {
                every_pixel_unoccluded("shadow multiplier 0", input, out, f);
            }
        },
    );
}

#[test]
fn sharpness_0_and_1() {
    // InvSharpness 1 (edges ignored) and 0 (never blur across a quantised edge).
    case(
        "sharpness_0_and_1",
        ALL,
        BOTH,
        |p, s| {
            let mut v = settings_inputs(p, s, "sharpness=0", |s| s.sharpness = 0.0);
            v.extend(settings_inputs(p, s, "sharpness=1", |s| s.sharpness = 1.0));
            v
        },
        no_check,
    );
}

#[test]
fn adaptive_quality_limit_0_and_1() {
    // Highest only. Limit 0: with a non-zero mean importance the limiter sat(0 / mean) = 0 and
    // no adaptive tap runs (§6.3); limit 1 (the maximum).
    case(
        "adaptive_quality_limit_0_and_1",
        &["highest"],
        BOTH,
        |p, s| {
            let mut v =
                settings_inputs(p, s, "adaptive_limit=0", |s| s.adaptive_quality_limit = 0.0);
            v.extend(settings_inputs(p, s, "adaptive_limit=1", |s| {
                s.adaptive_quality_limit = 1.0
            }));
            v
        },
        |input, out, _, f| {
            let (limiter, counter) = (
                out.cpu.limiter.expect("adaptive"),
                out.cpu.load_counter.expect("adaptive"),
            );
            if input.settings.adaptive_quality_limit == 0.0 && counter > 0 && limiter != 0.0 {
                f.push(format!("limit 0: limiter {limiter} with counter {counter}"));
            }
            if out.gpu_load_counter.is_none() {
                f.push("no GPU load counter on the adaptive path".into());
            }
        },
    );
}

#[test]
fn mean_importance_zero() {
    // Highest only. A camera-facing plane gives an importance map of 0 everywhere: the mean is 0
    // and sat(limit / mean) is undefined in the original (spec §8 item 4); the port disables
    // the limiter (1). The frame is unoccluded; also with limit 0 (0 / 0).
    case(
        "mean_importance_zero",
        &["highest"],
        BOTH,
        |p, s| {
            let plane = parse("facing_plane", FACING_PLANE);
            vec![
                scene_input(&plane, [40, 30], LH, p, s),
                scene_input(&plane, [40, 30], rh_reversed_infinite(), p, s)
                    .with("adaptive_limit=0", |s| s.adaptive_quality_limit = 0.0),
                scene_input(&parse("all_sky", ALL_SKY), [24, 16], LH, p, s),
            ]
        },
        |input, out, _, f| {
            if out.cpu.load_counter != Some(0) || out.gpu_load_counter != Some(0) {
                f.push(format!(
                    "load counter cpu {:?} gpu {:?}, expected 0",
                    out.cpu.load_counter, out.gpu_load_counter
                ));
            }
            if out.cpu.limiter != Some(1.0) {
                f.push(format!(
                    "limiter {:?}, expected 1 (disabled)",
                    out.cpu.limiter
                ));
            }
            every_pixel_unoccluded("no importance", input, out, f);
        },
    );
}

#[test]
fn blur_pass_count_0_and_6() {
    // Spec §5.4: min(N, 6); Low/Lowest (no smart blur) at most one pass; Highest at least one.
    case(
        "blur_pass_count_0_and_6",
        ALL,
        BOTH,
        |p, s| {
            let mut v = settings_inputs(p, s, "blur=0", |s| s.blur_pass_count = 0);
            v.extend(settings_inputs(p, s, "blur=6", |s| s.blur_pass_count = 6));
            v
        },
        |input, out, _, f| {
            let q = input.preset.features;
            let n = input.settings.blur_pass_count;
            let want = if !q.contains(Features::SMART_BLUR) {
                n.min(1)
            } else if q.contains(Features::ADAPTIVE) {
                n.max(1)
            } else {
                n
            };
            if out.cpu.blur_schedule.len() != want as usize {
                f.push(format!(
                    "{} blur passes, expected {want}",
                    out.cpu.blur_schedule.len()
                ));
            }
        },
    );
}

#[test]
fn temporal_offsets_extreme() {
    // Radius offset 0 collapses the kernel onto the centre (spec §2.1, §8 item 4): every tap
    // reads the centre texel, which the precision pull keeps behind the centre, so the taps
    // add no occlusion (detail AO remains); the other ends: angle offset π (the largest f32
    // that validates, see `settings_at_range_ends`) with radius offset 2.
    case(
        "temporal_offsets_extreme",
        ALL,
        BOTH,
        |p, s| {
            let mut v = settings_inputs(p, s, "radius_offset=0", |s| {
                s.temporal_supersampling_radius_offset = 0.0
            });
            v.extend(settings_inputs(p, s, "angle=pi radius_offset=2", |s| {
                s.temporal_supersampling_angle_offset = std::f32::consts::PI.next_down();
                s.temporal_supersampling_radius_offset = 2.0;
            }));
            v
        },
        |input, out, _, f| {
            let q = input.preset.features;
            // Without detail AO nothing but the taps occludes.
            if input.settings.temporal_supersampling_radius_offset == 0.0
                && !q.contains(Features::DETAIL_AO)
            {
                every_pixel_unoccluded("collapsed kernel", input, out, f);
            }
        },
    );
}

#[test]
fn settings_at_range_ends() {
    // Every setting of `Settings::TABLE` at its documented minimum and maximum, one at a time
    // (the fade pair together, to keep from ≤ to), as the f32 or u32 the settings hold: each
    // must validate and run. `ball_on_floor` 24×16, supplied normals.
    case(
        "settings_at_range_ends",
        ALL,
        SUPPLIED,
        |p, s| {
            let base = scene_input(&builtin("ball_on_floor"), [24, 16], LH, p, s);
            let mut v = Vec::new();
            for spec in Settings::TABLE.iter().filter(|s| s.name != "fade_out_to") {
                for (end, value) in [("min", spec.min), ("max", spec.max)] {
                    if spec.name == "fade_out_from" {
                        let label = format!("fade_out_from=fade_out_to={end}");
                        v.push(base.clone().with(&label, |s| {
                            s.set("fade_out_from", value).unwrap();
                            s.set("fade_out_to", value).unwrap();
                        }));
                    } else {
                        let label = format!("{}={end}", spec.name);
                        v.push(base.clone().with(&label, |s| {
                            s.set(spec.name, value).unwrap();
                        }));
                    }
                }
            }
            v
        },
        no_check,
    );
}
