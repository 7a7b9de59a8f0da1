//! Numerical stability: degenerate inputs, extreme projections and settings at the ends of their
//! ranges, each run on the GPU (through `assao_runtime::Effect`, inside wgpu validation error
//! scopes) and on the CPU oracle. `docs/stability.md` lists every case with what it feeds, what
//! it asserts and why (spec §8).
//!
//! The harness is here and in `inputs.rs` and `run.rs`; the cases are grouped as
//! `docs/stability.md` groups them (`projections.rs`, `sky.rs`, `normals.rs`, `sizes.rs`,
//! `settings.rs`, `geometry.rs`).
//!
//! Every test is one case (its name is the test's name); it runs each of its inputs over every
//! built-in preset (unless it is preset-specific) and, where normals matter, with supplied and
//! reconstructed normals, and reports every failing input by name:
//! `case[preset/normals/variant]: what failed`.
//!
//! Every input, whatever the case, must satisfy (see `run`):
//! - no wgpu validation or out-of-memory error;
//! - the oracle accepts the input and every one of its intermediates is sane: depths finite,
//!   positive and at most the sky depth (`max_view_depth`), the limiter in [0, 1], the load
//!   counter within its bound, every AO byte at least the darkest the settings allow
//!   (`darkest_byte`: an implementation stores NaN into an 8-bit UNORM texel as 0, so a byte
//!   below that bound is a NaN or a garbage value);
//! - the GPU's deinterleaved depths (every slice, every MIP level) finite, positive and at most
//!   the sky depth where written, finite everywhere; the generated AO, every surviving blur
//!   stage and the output no darker than `darkest_byte`; the output grey with alpha 1;
//! - GPU and oracle agree stage by stage (deinterleaved depths and MIPs, reconstructed normals,
//!   adaptive base, generate, every surviving blur, importance, load counter, output) within the
//!   tolerances of `tests/gpu_vs_cpu.rs`, which that file justifies: depths relative 2e-6, MIPs
//!   2e-5; AO within 1/255 on 99.5 %; output within 1/255 on 99.9 % and never beyond 3/255;
//!   bilinear passes within 1/255 on 97 %, never beyond 3/255; importance within 2/255 on 99 %;
//!   the importance generate within 1/255 on 94 %, never beyond 8/255 (`ADAPTIVE`). Each
//!   stage is given the GPU's own inputs where they are 8-bit results of approximate
//!   arithmetic (`oracle_on_gpu_inputs`): with reconstructed normals the passes after prepare
//!   are compared with the oracle run on the GPU's normals, and the adaptive generate and its
//!   blurs with the oracle given the GPU's base, importance map and load counter (a texel's
//!   importance a step off changes its tap count).
//!   Two additions, each justified where it is defined: the non-smart apply after a non-smart
//!   blur (two chained bilinear passes) uses the importance tolerance (`CHAINED_BILINEAR`), and
//!   settings that steepen the obscurance-to-visibility curve scale the AO tolerances
//!   (`amplification`);
//! - pixels the case marks as "must be unoccluded" (sky, non-finite depth, beyond the stored
//!   range, beyond the fade) generate visibility 1 exactly on both, and the output is 255 at
//!   those whose neighbourhood (the blur and apply footprint) is all such pixels.
//!
//! Cases add physical expectations on top (a flat plane stays unoccluded, radius 0 gives no
//! AO, a viewport inside a larger texture gives the same AO as an exact texture, ...).
// Channel, slice and pixel indices address the GPU and the CPU arrays alike.
#![allow(clippy::needless_range_loop)]
#[path = "../common/mod.rs"]
mod common;
mod geometry;
mod inputs;
mod normals;
mod projections;
mod run;
mod settings;
mod sizes;
mod sky;

use assao_model::bindings::slice_normals_in;
use assao_model::{Features, NormalSource, Settings};
use assao_reference::oracle::{self, Intermediates};
use assao_reference::scene::{
    encode_normal_unorm8, DepthConvention, FarPlane, Handedness, Render, Scene, ZRange,
};
use assao_runtime::{DepthPrecision, Effect, EffectDesc, Frame, NormalsInput, Pass, Preset};
use common::compare::{
    compare, f16_rounding, Tolerance, AO, BILINEAR, IMPORTANCE, NORMALS, OUTPUT,
};
use common::{gpu, read_ao, texture_of};
use inputs::*;
use run::*;

// ---------------------------------------------------------------------------------------------
// Tolerances and comparison (the logic of tests/gpu_vs_cpu.rs, which justifies each number).

/// The non-smart apply after a non-smart blur: two chained bilinear passes, each within
/// `BILINEAR` and biased upwards on lavapipe (tests/gpu_vs_cpu.rs: +0.03 to +0.13 steps per
/// pass on its scenes; up to +0.8 in total here on smooth gradients such as the inside of a
/// sphere, where most texels sit between two byte values): as the importance map after its
/// two chained smoothings, within 2 on 99 %, never beyond 3.
const CHAINED_BILINEAR: Tolerance = IMPORTANCE;
/// including equal sky values).
fn compare_depths(what: &str, gpu: &[f32], cpu: &oracle::Plane<f32>, rel: f32) -> Option<String> {
    let bad: Vec<String> = (0..cpu.data.len())
        .filter(|&k| {
            let (g, c) = (gpu[k], cpu.data[k]);
            // NaN on either side is never close.
            let close = g == c || (g / c - 1.0).abs() <= rel;
            !close
        })
        .take(6)
        .map(|k| {
            let (x, y) = (k as u32 % cpu.size[0], k as u32 / cpu.size[0]);
            format!("({x},{y}) gpu {} cpu {}", gpu[k], cpu.data[k])
        })
        .collect();
    (!bad.is_empty()).then(|| {
        format!(
            "{what}: relative difference beyond {rel}: {}",
            bad.join("; ")
        )
    })
}

/// How much steeper than at the defaults the map from obscurance to visibility is:
/// `v = pow(1 − strength · a, power)` has slope up to `strength · power`, 4.3 × 1.5 at the
/// defaults. The 1-step AO tolerances bound float differences of the obscurance seen through
/// that slope, so with stronger settings (multiplier 5, power 10: 15.5×) the same differences
/// move the byte further: the "within" and "max" of the AO stages scale by this factor.
fn amplification(s: &Settings) -> f32 {
    let strength = (4.3 * s.shadow_multiplier).clamp(0.0, 10.0);
    let power = s.shadow_power.clamp(0.0, 10.0);
    (strength * power / (4.3 * 1.5)).max(1.0)
}

fn amplified(tol: Tolerance, s: &Settings) -> Tolerance {
    let k = amplification(s);
    Tolerance {
        within: (tol.within * k).round(),
        fraction: tol.fraction,
        max: (tol.max * k).round().min(AO.max.max(tol.max)),
    }
}

/// The darkest AO byte the settings allow. Visibility is `pow(sat(1 − a), power)` with the
/// obscurance `a ≤ shadow_clamp` (0 when the strength is 0), so it is at least
/// `pow(1 − clamp, power)`; the byte is the smallest that rounding any value at or above that
/// to nearest can give. A lower byte is a NaN (stored as 0 in UNORM) or garbage.
fn darkest_byte(s: &Settings) -> u8 {
    let strength = (4.3 * s.shadow_multiplier).clamp(0.0, 10.0);
    let a = if strength == 0.0 {
        0.0
    } else {
        s.shadow_clamp.clamp(0.0, 1.0)
    };
    let v = oracle::safe_pow(1.0 - a, s.shadow_power.clamp(0.0, 10.0));
    (255.0 * v - 0.5).ceil().clamp(0.0, 255.0) as u8
}

// ---------------------------------------------------------------------------------------------
// Cases.

/// `ASSAO_TEST_VERBOSE=1` prints what each input measured.
fn verbose() -> bool {
    std::env::var_os("ASSAO_TEST_VERBOSE").is_some()
}

/// The input run just before, in the same preset and normal source (a case's reference).
type Previous<'a> = Option<(&'a Input, &'a Outcome)>;

/// Runs a case: every input `make` gives for every preset (all when `presets` is empty) and
/// normal source (supplied: true), the universal checks and the case's own `check`, which
/// also sees the previous input and outcome; fails listing every failing input by name.
fn case(
    name: &str,
    presets: &[&str],
    normals: &[bool],
    make: impl Fn(&Preset, bool) -> Vec<Input>,
    check: impl Fn(&Input, &Outcome, Previous, &mut Vec<String>),
) {
    let start = std::time::Instant::now();
    let mut effects = Effects::default();
    let mut report = Vec::new();
    let mut count = 0;
    for preset in Preset::builtin() {
        if !presets.is_empty() && !presets.contains(&preset.name.as_str()) {
            continue;
        }
        for &supplied in normals {
            let mut previous: Option<(Input, Outcome)> = None;
            for input in make(&preset, supplied) {
                count += 1;
                let mut failures = Vec::new();
                let outcome = run(&mut effects, &input, &mut failures);
                if let Some(outcome) = &outcome {
                    let prev = previous.as_ref().map(|(i, o)| (i, o));
                    check(&input, outcome, prev, &mut failures);
                }
                let label = input.name(name);
                report.extend(failures.into_iter().map(|f| format!("{label}: {f}")));
                previous = outcome.map(|o| (input, o));
            }
        }
    }
    eprintln!(
        "{name}: {count} inputs, {} failures, {:.2} s",
        report.len(),
        start.elapsed().as_secs_f64()
    );
    assert!(
        report.is_empty(),
        "{name}: {} failures:\n{}",
        report.len(),
        report.join("\n")
    );
}

const ALL: &[&str] = &[];
const BOTH: &[bool] = &[true, false];
const SUPPLIED: &[bool] = &[true];

/// A fade that never starts: the largest `fade_out_*` that validates is below 1e30 (see the
/// `settings_at_range_ends` case), 1e29 is far beyond any depth here.
const FADE_OFF: f32 = 1.0e29;

fn fade_off(s: &mut Settings) {
    s.fade_out_from = FADE_OFF;
    s.fade_out_to = FADE_OFF;
}

fn rh_reversed_infinite() -> DepthConvention {
    conv(Handedness::Right, ZRange::Reversed, FarPlane::Infinite)
}

/// The output over the pixels at least `margin` from the border where `mask` holds: at least
/// `min` everywhere and `mean` on average, on both sides.
#[allow(clippy::too_many_arguments)]
fn check_bright(
    what: &str,
    input: &Input,
    out: &Outcome,
    margin: u32,
    mask: impl Fn(usize) -> bool,
    min: u8,
    mean: f32,
    failures: &mut Vec<String>,
) {
    let [w, h] = input.viewport;
    let inside = |i: usize| {
        let (x, y) = (i as u32 % w, i as u32 / w);
        x >= margin && y >= margin && x + margin < w && y + margin < h
    };
    for (side, data) in [("gpu", &out.gpu_output), ("cpu", &out.cpu.output.data)] {
        let values: Vec<(usize, u8)> = (0..input.pixels())
            .filter(|&i| inside(i) && mask(i))
            .map(|i| (i, data[i]))
            .collect();
        if values.is_empty() {
            failures.push(format!("{what}: no pixels to check"));
            return;
        }
        let avg = values.iter().map(|v| v.1 as f32).sum::<f32>() / values.len() as f32;
        let (worst_i, worst) = *values.iter().min_by_key(|v| v.1).unwrap();
        let at = (worst_i as u32 % w, worst_i as u32 / w);
        if verbose() {
            eprintln!(
                "{} {what} ({side}): min {worst} at {at:?}, mean {avg:.2} over {} pixels",
                input.variant,
                values.len()
            );
        }
        if worst < min || avg < mean {
            failures.push(format!(
                "{what} ({side}): min {worst} at {at:?} (need {min}), mean {avg:.2} (need {mean}) over {} pixels",
                values.len()
            ));
        }
    }
}

fn every_pixel_unoccluded(what: &str, input: &Input, out: &Outcome, failures: &mut Vec<String>) {
    check_bright(what, input, out, 0, |_| true, 255, 255.0, failures);
}

fn no_check(_: &Input, _: &Outcome, _: Previous, _: &mut Vec<String>) {}

/// Visibility bytes of the generate output at the texels whose pixel `pick` selects, on both
/// sides: (slice, texel, gpu, cpu).
fn generated_at(
    input: &Input,
    out: &Outcome,
    pick: impl Fn(usize) -> bool,
) -> Vec<(usize, usize, u8, u8)> {
    let half = out.cpu.half_size;
    let mut v = Vec::new();
    for (s, plane) in out.cpu.generated.iter().enumerate() {
        let Some(plane) = plane else { continue };
        for y in 0..half[1] {
            for x in 0..half[0] {
                if pick(slice_pixel(input.viewport, s, x, y)) {
                    let t = (y * half[0] + x) as usize;
                    v.push((s, t, out.gpu_generated[s][t][0], plane.data[t][0]));
                }
            }
        }
    }
    v
}
