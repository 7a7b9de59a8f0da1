//! Numerical stability: degenerate inputs, extreme projections and settings at the ends of their
//! ranges, each run on the GPU (through `assao_runtime::Effect`, inside wgpu validation error
//! scopes) and on the CPU oracle. `docs/stability.md` lists every case with what it feeds, what
//! it asserts and why (spec §8).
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
mod common;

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
// Inputs.

/// Supplied normals as the GPU and the oracle receive them.
#[derive(Clone)]
enum Supplied {
    /// rgba8unorm bytes of `n · 0.5 + 0.5` in the convention's own view space, decoded with
    /// (2, −1) and the world-to-view matrix (a z flip for right-handed conventions).
    Bytes {
        rgb: Vec<[u8; 3]>,
        world_to_view: glam::Mat3,
    },
    /// rgba32float holding the view-space normal itself (decode (1, 0), identity): can carry
    /// NaN, ±Inf, denormals and huge values.
    Floats(Vec<[f32; 3]>),
}

/// One frame's inputs plus what the case knows about them.
#[derive(Clone)]
struct Input {
    /// What distinguishes this input within its case (size, convention, variant).
    variant: String,
    preset: Preset,
    settings: Settings,
    precision: DepthPrecision,
    /// The depth texture's size; the viewport is its top-left part.
    depth_size: [u32; 2],
    viewport: [u32; 2],
    /// Device depth, `depth_size`, row-major.
    depth: Vec<f32>,
    projection: glam::Mat4,
    /// `depth_size` entries when supplied.
    normals: Option<Supplied>,
    /// Linear view depth of each viewport pixel as rendered (infinite for sky), for checks.
    view_depth: Vec<f32>,
    /// Viewport pixels that must come out unoccluded (graceful degradation, spec §8).
    unoccluded: Vec<bool>,
    /// Why the settings are invalid, if they are (see `Input::with`).
    invalid: Option<String>,
}

impl Input {
    fn normals_name(&self) -> &'static str {
        if self.normals.is_some() {
            "supplied"
        } else {
            "reconstructed"
        }
    }

    fn name(&self, case: &str) -> String {
        format!(
            "{case}[{}/{}/{}]",
            self.preset.name,
            self.normals_name(),
            self.variant
        )
    }

    fn pixels(&self) -> usize {
        (self.viewport[0] * self.viewport[1]) as usize
    }

    /// Marks every viewport pixel for which `f(pixel index)` holds as must-be-unoccluded.
    fn mark_unoccluded(&mut self, f: impl Fn(usize) -> bool) {
        for i in 0..self.pixels() {
            if f(i) {
                self.unoccluded[i] = true;
            }
        }
    }

    /// Changes the settings and says so in the variant. Settings the model rejects are
    /// recorded and reported by `run` as a failure of the input.
    fn with(mut self, label: &str, change: impl FnOnce(&mut Settings)) -> Input {
        change(&mut self.settings);
        if let Err(e) = self.settings.validate() {
            self.invalid = Some(e.to_string());
        }
        self.variant = format!("{} {label}", self.variant);
        self
    }
}

/// A scene rendered at `size` in `conv`; supplied normals as 8-bit bytes (as an engine holds
/// them, right-handed ones through a z flip) or reconstructed; sky pixels must be unoccluded.
fn scene_input(
    scene: &Scene,
    size: [u32; 2],
    conv: DepthConvention,
    preset: &Preset,
    supplied: bool,
) -> Input {
    let render = scene.render(size, conv);
    let rh = conv.handedness == Handedness::Right;
    let native = if rh {
        &render.normals_view_native
    } else {
        &render.normals_view
    };
    let rgb = native.iter().map(|n| encode_normal_unorm8(*n)).collect();
    let world_to_view = if rh {
        glam::Mat3::from_diagonal(glam::Vec3::new(1.0, 1.0, -1.0))
    } else {
        glam::Mat3::IDENTITY
    };
    from_render(
        &scene.name,
        render,
        preset,
        supplied.then_some(Supplied::Bytes { rgb, world_to_view }),
    )
}

/// As `scene_input`, but the supplied normals are the exact internal view-space normals as
/// floats.
fn scene_input_float_normals(
    scene: &Scene,
    size: [u32; 2],
    conv: DepthConvention,
    preset: &Preset,
) -> Input {
    let render = scene.render(size, conv);
    let normals = Supplied::Floats(render.normals_view.clone());
    from_render(&scene.name, render, preset, Some(normals))
}

fn from_render(name: &str, render: Render, preset: &Preset, normals: Option<Supplied>) -> Input {
    let size = render.size;
    Input {
        variant: format!(
            "{name} {}x{} {}",
            size[0],
            size[1],
            render.convention.name()
        ),
        preset: preset.clone(),
        settings: preset.settings,
        precision: DepthPrecision::F32,
        depth_size: size,
        viewport: size,
        unoccluded: (0..render.primitive.len())
            .map(|i| render.is_sky(i))
            .collect(),
        depth: render.device_depth,
        projection: render.projection,
        normals,
        view_depth: render.view_depth,
        invalid: None,
    }
}

fn conv(handedness: Handedness, z: ZRange, far: FarPlane) -> DepthConvention {
    DepthConvention { handedness, z, far }
}

const LH: DepthConvention = DepthConvention {
    handedness: Handedness::Left,
    z: ZRange::Standard,
    far: FarPlane::Finite,
};

fn builtin(name: &str) -> Scene {
    Scene::builtin_named(name).unwrap_or_else(|| panic!("no built-in scene {name}"))
}

fn parse(name: &str, source: &str) -> Scene {
    Scene::parse(&format!("tests/stability.rs:{name}"), source).unwrap_or_else(|e| panic!("{e}"))
}

// ---------------------------------------------------------------------------------------------
// Running one input on both sides.

/// One effect per depth precision, kept across a case's inputs (pipelines are compiled once).
#[derive(Default)]
struct Effects {
    f32: Option<Effect>,
    f16: Option<Effect>,
}

impl Effects {
    fn get(&mut self, precision: DepthPrecision) -> &mut Effect {
        let slot = match precision {
            DepthPrecision::F32 => &mut self.f32,
            DepthPrecision::F16 => &mut self.f16,
        };
        slot.get_or_insert_with(|| {
            let g = gpu();
            let desc = EffectDesc {
                depth_precision: precision,
                ..Default::default()
            };
            Effect::new(&g.device, &g.queue, desc).expect("effect (f16 storage needs R16Float)")
        })
    }
}

/// What both sides produced.
struct Outcome {
    /// The oracle's own run (no GPU intermediates in it): what the case checks call "oracle".
    cpu: Intermediates,
    /// GPU generate output, per layer (R, G) bytes, half size.
    gpu_generated: Vec<Vec<[u8; 2]>>,
    /// GPU output AO (R), viewport size.
    gpu_output: Vec<u8>,
    gpu_load_counter: Option<u32>,
}

/// Runs `input` through the oracle and the GPU, checks everything every input must satisfy
/// (module docs) and returns what both produced for the case's own checks.
fn run(effects: &mut Effects, input: &Input, failures: &mut Vec<String>) -> Option<Outcome> {
    if let Some(why) = &input.invalid {
        failures.push(format!("the settings were rejected: {why}"));
        return None;
    }
    let g = gpu();
    let decoded: Option<Vec<[f32; 3]>> = input.normals.as_ref().map(|n| match n {
        Supplied::Bytes { rgb, .. } => rgb.iter().map(|b| b.map(|v| v as f32 / 255.0)).collect(),
        Supplied::Floats(v) => v.clone(),
    });
    let (unpack, matrix) = match &input.normals {
        Some(Supplied::Bytes { world_to_view, .. }) => ([2.0, -1.0], *world_to_view),
        Some(Supplied::Floats(_)) => ([1.0, 0.0], glam::Mat3::IDENTITY),
        None => ([2.0, -1.0], glam::Mat3::IDENTITY),
    };
    let oracle_input = oracle::Input {
        depth: &input.depth,
        depth_size: input.depth_size,
        viewport: input.viewport,
        normals: decoded.as_deref(),
        normals_unpack: unpack,
        normals_world_to_view: matrix.to_cols_array_2d(),
        projection: input.projection.to_cols_array_2d(),
        scissor: None,
        preset: &input.preset,
        settings: &input.settings,
        depth_precision: input.precision,
        f16_rounding: f16_rounding(),
        f16_normals: slice_normals_in(
            EffectDesc::default().stage,
            NormalSource::Supplied,
            input.preset.features,
        ),
    };
    let cpu = match oracle::run(&oracle_input) {
        Ok(cpu) => cpu,
        Err(e) => {
            failures.push(format!("oracle refused the input: {e}"));
            return None;
        }
    };
    check_oracle(input, &cpu, failures);
    // The case checks judge the oracle's own run; the stage comparisons below use the oracle
    // given the GPU's own inputs.
    let own = cpu.clone();

    let depth = g.r32_texture(input.depth_size, &input.depth);
    let depth_view = depth.create_view(&Default::default());
    let normals_texture = input.normals.as_ref().map(|n| match n {
        Supplied::Bytes { rgb, .. } => g.rgba8_texture(input.depth_size, rgb),
        Supplied::Floats(v) => {
            let bytes: Vec<u8> = v
                .iter()
                .flat_map(|n| [n[0], n[1], n[2], 1.0])
                .flat_map(f32::to_le_bytes)
                .collect();
            assao_runtime::gpu::upload_texture(
                &g.device,
                &g.queue,
                "test_normals_f32",
                input.depth_size,
                wgpu::TextureFormat::Rgba32Float,
                wgpu::TextureUsages::TEXTURE_BINDING,
                &bytes,
            )
        }
    });
    let normals_view = normals_texture
        .as_ref()
        .map(|t| t.create_view(&Default::default()));
    let frame = Frame {
        depth: &depth_view,
        normals: normals_view.as_ref().map(|view| NormalsInput {
            unpack_mul: unpack[0],
            unpack_add: unpack[1],
            world_to_view: Some(matrix),
            ..NormalsInput::new(view)
        }),
        projection: input.projection,
        clip_depth: Default::default(),
        viewport: input.viewport,
        scissor: None,
        composite: None,
    };
    let effect = effects.get(input.precision);
    let record = |effect: &mut Effect, steps: usize| {
        g.checked(&input.variant, || {
            let mut enc = g.device.create_command_encoder(&Default::default());
            let r = effect.record_steps(&mut enc, &input.preset, &input.settings, &frame, steps);
            g.queue.submit([enc.finish()]);
            r
        })
    };
    if let Err(e) = record(effect, usize::MAX) {
        failures.push(format!("the runtime refused the input: {e}"));
        return None;
    }
    // Reconstructed normals: the passes after prepare against the oracle on this GPU's normals.
    let cpu =
        common::oracle_on_gpu_inputs(&oracle_input, cpu, &effect.intermediates().unwrap(), None);
    let steps: Vec<_> = effect.steps().collect();
    // The importance-generate output is overwritten by the smoothing and the adaptive base by
    // the blurs: capture them with a prefix run.
    let adaptive_prefix = steps
        .iter()
        .position(|s| s.pass == Pass::ImportanceGenerate)
        .map(|k| {
            record(effect, k + 1).expect("recorded once already");
            let i = effect.intermediates().unwrap();
            let map = g.read(i.importance.unwrap(), 0, 0);
            let base = common::read_base(&cpu, i.final_ao);
            let want = common::importance_of_gpu_base(&cpu, &base);
            (map, want, base)
        });
    record(effect, usize::MAX).expect("recorded once already");
    let mut importance_generated = None;
    let mut gpu_adaptive = None;
    if let Some((map, want, base)) = adaptive_prefix {
        failures.extend(common::compare_adaptive_base(&cpu, &base));
        gpu_adaptive = common::gpu_adaptive_inputs(&cpu, &effect.intermediates().unwrap(), base);
        importance_generated = Some((map, want));
    }
    // The adaptive generate and every pass after it against the oracle given the GPU's base,
    // importance map and load counter.
    let cpu = common::oracle_on_gpu_inputs(
        &oracle_input,
        cpu,
        &effect.intermediates().unwrap(),
        gpu_adaptive.as_ref(),
    );
    let gpu_output: Vec<u8> = g
        .read(effect.output().expect("recorded"), 0, 0)
        .chunks_exact(4)
        .map(|c| c[0])
        .collect();
    let gpu_load_counter = g.checked(&input.variant, || {
        check_gpu_frame(input, effect, &steps, &cpu, importance_generated, failures)
    });

    // The generate output is overwritten by later passes: run a prefix.
    let upto = |pass: Pass| steps.iter().position(|s| s.pass == pass).map(|k| k + 1);
    let k = upto(Pass::Generate).expect("every permutation generates");
    record(effect, k).expect("recorded once already");
    let gpu_generated = read_ao(texture_of(
        &effect.intermediates().unwrap(),
        steps[k - 1].writes,
    ));
    let dark = darkest_byte(&input.settings);
    for (s, plane) in cpu.generated.iter().enumerate() {
        let Some(plane) = plane else { continue };
        if let Some(t) = gpu_generated[s].iter().position(|v| v[0] < dark) {
            failures.push(format!(
                "gpu generate slice {s} texel {t}: AO byte {} below the darkest the settings allow ({dark})",
                gpu_generated[s][t][0]
            ));
        }
        for c in 0..2 {
            let r = compare(
                &format!("generate slice {s} channel {c}"),
                plane.size,
                [0, 0, plane.size[0], plane.size[1]],
                |t| gpu_generated[s][t][c] as f32,
                |t| plane.data[t][c] as f32,
                match c {
                    0 => amplified(AO, &input.settings),
                    _ => AO,
                },
            );
            failures.extend(r.err());
        }
    }
    if let Some(p) = gpu_output.iter().position(|&v| v < dark) {
        failures.push(format!(
            "gpu output pixel {p}: {} below the darkest the settings allow ({dark})",
            gpu_output[p]
        ));
    }
    let outcome = Outcome {
        cpu: own,
        gpu_generated,
        gpu_output,
        gpu_load_counter,
    };
    check_unoccluded(input, &outcome, failures);
    Some(outcome)
}

/// Sanity of every oracle intermediate.
fn check_oracle(input: &Input, cpu: &Intermediates, failures: &mut Vec<String>) {
    let max = input.precision.max_view_depth();
    for (s, levels) in cpu.depths.iter().enumerate() {
        for (level, plane) in levels.iter().flatten().enumerate() {
            if let Some(k) = plane
                .data
                .iter()
                .position(|v| !(v.is_finite() && *v > 0.0 && *v <= max))
            {
                failures.push(format!(
                    "oracle depths slice {s} level {level}: texel {k} holds {} (must be finite, positive, at most {max})",
                    plane.data[k]
                ));
            }
        }
    }
    let dark = darkest_byte(&input.settings);
    let mut planes: Vec<(String, &oracle::Plane<[u8; 2]>)> = Vec::new();
    for (s, p) in cpu.generated.iter().enumerate() {
        planes.extend(p.as_ref().map(|p| (format!("generate slice {s}"), p)));
    }
    for (k, stage) in cpu.blurred.iter().enumerate() {
        for (s, p) in stage.iter().enumerate() {
            planes.extend(p.as_ref().map(|p| (format!("blur {k} slice {s}"), p)));
        }
    }
    for (s, p) in cpu.final_ao.iter().enumerate() {
        planes.push((format!("final slice {s}"), p));
    }
    for (what, plane) in planes {
        if let Some(t) = plane.data.iter().position(|v| v[0] < dark) {
            failures.push(format!(
                "oracle {what} texel {t}: AO byte {} below the darkest the settings allow ({dark})",
                plane.data[t][0]
            ));
        }
    }
    if let Some(p) = cpu.output.data.iter().position(|&v| v < dark) {
        failures.push(format!(
            "oracle output pixel {p}: {} below the darkest the settings allow ({dark})",
            cpu.output.data[p]
        ));
    }
    if let Some(l) = cpu.limiter {
        if !(0.0..=1.0).contains(&l) {
            failures.push(format!("oracle limiter {l} outside [0, 1]"));
        }
    }
    if let Some(c) = cpu.load_counter {
        let counted = cpu.quarter_size[0].div_ceil(3) * cpu.quarter_size[1].div_ceil(3);
        if c > counted * 255 {
            failures.push(format!(
                "oracle load counter {c} beyond {counted} counted texels × 255"
            ));
        }
    }
}

/// GPU intermediates after a full frame: depth sanity, and every stage against the oracle.
/// Returns the GPU's load counter on the adaptive path.
fn check_gpu_frame(
    input: &Input,
    effect: &Effect,
    steps: &[assao_runtime::StepInfo],
    cpu: &Intermediates,
    importance_generated: Option<(Vec<u8>, oracle::Plane<u8>)>,
    failures: &mut Vec<String>,
) -> Option<u32> {
    let g = gpu();
    let i = effect.intermediates().unwrap();
    let max = input.precision.max_view_depth();
    let mips = i.depths.mip_level_count();
    let written_levels = if steps.iter().any(|s| s.pass == Pass::DepthMip) {
        mips
    } else {
        1
    };
    for s in 0..4u32 {
        let computed = cpu.depths[s as usize].as_ref();
        for level in 0..mips {
            let got = g.read_f32(i.depths, s, level);
            let written = computed.is_some() && level < written_levels;
            let bad = got.iter().position(|v| {
                !v.is_finite() || (written && !(*v > 0.0 && *v <= max * (1.0 + 1e-6)))
            });
            if let Some(k) = bad {
                failures.push(format!(
                    "gpu depths slice {s} level {level}: texel {k} holds {} (must be finite{})",
                    got[k],
                    if written {
                        ", positive, at most the sky depth"
                    } else {
                        ""
                    }
                ));
            }
            if let Some(plane) = computed.and_then(|levels| levels.get(level as usize)) {
                if level < written_levels {
                    let rel = if level == 0 { 2e-6 } else { 2e-5 };
                    failures.extend(compare_depths(
                        &format!("depths slice {s} level {level}"),
                        &got,
                        plane,
                        rel,
                    ));
                }
            }
        }
    }
    if let (Some(gpu_n), Some(cpu_n)) = (i.normals, &cpu.reconstructed_normals) {
        let n = g.read(gpu_n, 0, 0);
        for c in 0..3 {
            let r = compare(
                &format!("reconstructed normals channel {c}"),
                cpu_n.size,
                [0, 0, cpu_n.size[0], cpu_n.size[1]],
                |k| n[4 * k + c] as f32,
                |k| cpu_n.data[k][c] as f32,
                NORMALS,
            );
            failures.extend(r.err());
        }
    }
    // Every blur iteration that was not overwritten later (the generate output is captured
    // separately by a prefix run).
    let (ao_steps, iteration) = common::ao_steps(steps);
    let dark = darkest_byte(&input.settings);
    for (k, step) in ao_steps.iter().enumerate().skip(1) {
        if ao_steps[k + 1..]
            .iter()
            .any(|later| later.writes == step.writes)
        {
            continue;
        }
        let got = read_ao(texture_of(&i, step.writes));
        let tol = amplified(
            if step.pass == Pass::BlurNonSmart {
                BILINEAR
            } else {
                AO
            },
            &input.settings,
        );
        for (s, plane) in cpu.blurred[iteration[k]].iter().enumerate() {
            let Some(plane) = plane else { continue };
            if let Some(t) = got[s].iter().position(|v| v[0] < dark) {
                failures.push(format!(
                    "gpu {} (step {k}) slice {s} texel {t}: AO byte {} below the darkest the settings allow ({dark})",
                    step.pass, got[s][t][0]
                ));
            }
            for c in 0..2 {
                let r = compare(
                    &format!("{} (step {k}) slice {s} channel {c}", step.pass),
                    plane.size,
                    [0, 0, plane.size[0], plane.size[1]],
                    |t| got[s][t][c] as f32,
                    |t| plane.data[t][c] as f32,
                    tol,
                );
                failures.extend(r.err());
            }
        }
    }
    let mut gpu_load_counter = None;
    if let Some((generated, want)) = importance_generated {
        let (chain, counter) = common::check_importance(&i, &generated, &want, BILINEAR);
        failures.extend(chain);
        gpu_load_counter = Some(counter);
    }
    let out = g.read(i.output, 0, 0);
    if let Some(p) = out
        .chunks_exact(4)
        .position(|c| c[3] != 255 || c[0] != c[1] || c[0] != c[2])
    {
        failures.push(format!(
            "gpu output pixel {p} is {:?}, not (ao, ao, ao, 255)",
            &out[4 * p..4 * p + 4]
        ));
    }
    let tol = amplified(
        if steps.iter().any(|s| s.pass == Pass::ApplySmart) {
            OUTPUT
        } else if steps.iter().any(|s| s.pass == Pass::BlurNonSmart) {
            CHAINED_BILINEAR
        } else {
            BILINEAR
        },
        &input.settings,
    );
    let r = compare(
        "output",
        cpu.output.size,
        [0, 0, cpu.output.size[0], cpu.output.size[1]],
        |k| out[4 * k] as f32,
        |k| cpu.output.data[k] as f32,
        tol,
    );
    failures.extend(r.err());
    gpu_load_counter
}

/// Half texel (x, y) of slice `s` holds this viewport pixel (clamped at odd edges).
fn slice_pixel(viewport: [u32; 2], s: usize, x: u32, y: u32) -> usize {
    let px = (2 * x + (s % 2) as u32).min(viewport[0] - 1);
    let py = (2 * y + (s / 2) as u32).min(viewport[1] - 1);
    (py * viewport[0] + px) as usize
}

/// Must-be-unoccluded pixels: visibility 1 from generate on both sides, and 255 in the output
/// where the whole blur and apply footprint is such pixels.
fn check_unoccluded(input: &Input, out: &Outcome, failures: &mut Vec<String>) {
    let [w, h] = input.viewport;
    let half = out.cpu.half_size;
    let mut checked = 0;
    for (s, plane) in out.cpu.generated.iter().enumerate() {
        let Some(plane) = plane else { continue };
        let mut bad = Vec::new();
        for y in 0..half[1] {
            for x in 0..half[0] {
                if !input.unoccluded[slice_pixel(input.viewport, s, x, y)] {
                    continue;
                }
                let t = (y * half[0] + x) as usize;
                checked += 1;
                let (gv, cv) = (out.gpu_generated[s][t][0], plane.data[t][0]);
                if gv != 255 || cv != 255 {
                    bad.push(format!("({x},{y}) gpu {gv} cpu {cv}"));
                }
            }
        }
        if !bad.is_empty() {
            failures.push(format!(
                "generate slice {s}: {} must-be-unoccluded texels are occluded: {}",
                bad.len(),
                bad.iter().take(6).cloned().collect::<Vec<_>>().join("; ")
            ));
        }
    }
    if verbose() {
        eprintln!(
            "{}: {checked} must-be-unoccluded texels checked",
            input.variant
        );
    }
    // Each blur iteration reaches at most 2 half texels, apply one more; in full-res pixels
    // that is twice as far, plus the slice offset.
    let reach = 2 * (2 * out.cpu.blur_schedule.len() as i64 + 1) + 1;
    let deep = |x: i64, y: i64| {
        (y - reach..=y + reach).all(|j| {
            (x - reach..=x + reach).all(|i| {
                let (ci, cj) = (i.clamp(0, w as i64 - 1), j.clamp(0, h as i64 - 1));
                input.unoccluded[(cj * w as i64 + ci) as usize]
            })
        })
    };
    let mut bad = Vec::new();
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let p = (y * w as i64 + x) as usize;
            if (out.gpu_output[p] != 255 || out.cpu.output.data[p] != 255) && deep(x, y) {
                bad.push(format!(
                    "({x},{y}) gpu {} cpu {}",
                    out.gpu_output[p], out.cpu.output.data[p]
                ));
            }
        }
    }
    if !bad.is_empty() {
        failures.push(format!(
            "output: {} pixels inside must-be-unoccluded regions are occluded: {}",
            bad.len(),
            bad.iter().take(6).cloned().collect::<Vec<_>>().join("; ")
        ));
    }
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

// ----- Projections and depth ranges.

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

// ----- Sky and non-finite depth.

const ALL_SKY: &str = r#"(
    name: "all_sky",
    camera: (position: (0.0, 1.0, 0.0), look_at: (0.0, 5.0, -1.0), fov_y_degrees: 60.0, near: 0.1),
    primitives: [Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0))],
)"#;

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

// ----- Supplied normals.

/// `ball_on_floor` (40×30, LH standard) with exact float normals, then the same with
/// `f(normal, pixel)` applied at a scattered set of pixels and a 6×6 block. `unoccluded`:
/// those pixels must generate visibility 1.
fn poisoned_normals(
    preset: &Preset,
    label: &str,
    unoccluded: bool,
    f: impl Fn([f32; 3], usize) -> [f32; 3],
) -> [Input; 2] {
    let clean = scene_input_float_normals(&builtin("ball_on_floor"), [40, 30], LH, preset);
    let mut input = clean.clone();
    let w = input.viewport[0] as usize;
    let Some(Supplied::Floats(normals)) = &mut input.normals else {
        unreachable!("float normals")
    };
    for (i, n) in normals.iter_mut().enumerate() {
        if poisoned_pixel(i, w) {
            *n = f(*n, i);
            input.unoccluded[i] |= unoccluded;
        }
    }
    input.variant = format!("{} normals={label}", input.variant);
    [clean, input]
}

fn poisoned_pixel(i: usize, w: usize) -> bool {
    let (x, y) = (i % w, i / w);
    (x * 5 + y * 3) % 17 == 0 || ((16..22).contains(&x) && (16..22).contains(&y))
}

#[test]
fn nan_normals() {
    // No direction at all: like the sky for depth (spec §8 item 3), such a pixel must come out
    // unoccluded rather than rely on NaN semantics WGSL does not define.
    case(
        "nan_normals",
        ALL,
        SUPPLIED,
        |p, _| {
            let mut v = Vec::from(poisoned_normals(p, "nan", true, |_, _| [f32::NAN; 3]));
            v.push(
                poisoned_normals(p, "one-nan-component", true, |n, _| [n[0], f32::NAN, n[2]])[1]
                    .clone(),
            );
            v
        },
        no_check,
    );
}

#[test]
fn infinite_normals() {
    case(
        "infinite_normals",
        ALL,
        SUPPLIED,
        |p, _| {
            let mut v = Vec::from(poisoned_normals(p, "+inf", true, |_, _| [f32::INFINITY; 3]));
            v.push(poisoned_normals(p, "-inf", true, |_, _| [f32::NEG_INFINITY; 3])[1].clone());
            v.push(
                poisoned_normals(p, "mixed-inf", true, |n, i| {
                    if i % 2 == 0 {
                        [n[0], f32::INFINITY, n[2]]
                    } else {
                        [f32::NEG_INFINITY, n[1], f32::INFINITY]
                    }
                })[1]
                    .clone(),
            );
            v
        },
        no_check,
    );
}

#[test]
fn zero_and_denormal_normals() {
    // No direction: every tap's cosine is 0 (spec §4.4 step 5), so the pixel is unoccluded;
    // a denormal normal (which a GPU may flush to zero) likewise.
    case(
        "zero_and_denormal_normals",
        ALL,
        SUPPLIED,
        |p, _| {
            let mut v = Vec::from(poisoned_normals(p, "zero", true, |_, _| [0.0; 3]));
            v.push(poisoned_normals(p, "denormal", true, |n, _| n.map(|c| c * 1.0e-40))[1].clone());
            v
        },
        no_check,
    );
}

#[test]
fn huge_normals() {
    // Finite, but |n|² overflows f32: n·Δ and the cosine overflow towards ±∞ and ∞·0 = NaN
    // inside a tap. The port must stay finite (GPU = oracle in every stage, adaptive base
    // included) and such a pixel must not come out darker than with the unit normal.
    case(
        "huge_normals",
        ALL,
        SUPPLIED,
        |p, _| {
            let mut v = Vec::from(poisoned_normals(p, "1e30", false, |n, _| {
                n.map(|c| c * 1.0e30)
            }));
            v.extend(poisoned_normals(p, "f32-max", false, |n, _| {
                n.map(|c| c * f32::MAX)
            }));
            v
        },
        |input, out, prev, f| {
            let Some((clean, reference)) = prev.filter(|_| input.variant.contains("normals="))
            else {
                return;
            };
            let w = input.viewport[0] as usize;
            let now = generated_at(input, out, |i| poisoned_pixel(i, w));
            let before = generated_at(clean, reference, |i| poisoned_pixel(i, w));
            let darker: Vec<String> = now
                .iter()
                .zip(&before)
                .filter(|(a, b)| a.2 as i32 + 1 < b.2 as i32 || a.3 as i32 + 1 < b.3 as i32)
                .map(|(a, b)| {
                    format!(
                        "slice {} texel {}: gpu {} cpu {} (unit normal: gpu {} cpu {})",
                        a.0, a.1, a.2, a.3, b.2, b.3
                    )
                })
                .collect();
            if !darker.is_empty() {
                f.push(format!(
                    "{} huge-normal texels are darker than with the unit normal: {}",
                    darker.len(),
                    darker
                        .iter()
                        .take(4)
                        .cloned()
                        .collect::<Vec<_>>()
                        .join("; ")
                ));
            }
        },
    );
}

#[test]
fn non_normalised_normals() {
    // Lengths 0.3 and 3 and unnormalised random vectors: the original does not normalise
    // (spec §4.1, §7.2, §8 item 13) and neither does the port: the AO scales with the length.
    // Defined behaviour, so GPU = oracle and nothing NaN or below the darkest byte.
    case(
        "non_normalised_normals",
        ALL,
        SUPPLIED,
        |p, _| {
            let mut v = Vec::from(poisoned_normals(p, "x0.3", false, |n, _| {
                n.map(|c| c * 0.3)
            }));
            v.push(poisoned_normals(p, "x3", false, |n, _| n.map(|c| c * 3.0))[1].clone());
            v.push(
                poisoned_normals(p, "random", false, |_, i| {
                    let f = |k: usize| ((i * 7919 + k * 104729) % 1000) as f32 / 500.0 - 1.0;
                    [f(1), f(2), f(3)]
                })[1]
                    .clone(),
            );
            v
        },
        no_check,
    );
}

// ----- Sizes.

const FACING_PLANE: &str = r#"(
    name: "facing_plane",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.0, 0.0, -1.0), fov_y_degrees: 60.0, near: 0.1),
    primitives: [Plane(point: (0.0, 0.0, -5.0), normal: (0.0, 0.0, 1.0))],
)"#;

/// Every size with `ball_on_floor` (GPU = oracle) and a camera-facing plane (also exactly
/// unoccluded), each in two depth conventions, cycling through all eight.
fn sizes_case(name: &str, sizes: &[[u32; 2]]) {
    case(
        name,
        ALL,
        BOTH,
        |p, s| {
            let mut out = Vec::new();
            for (k, &size) in sizes.iter().enumerate() {
                for c in [(3 * k) % 8, (3 * k + 7) % 8] {
                    let c = DepthConvention::ALL[c];
                    out.push(scene_input(&builtin("ball_on_floor"), size, c, p, s));
                    out.push(scene_input(
                        &parse("facing_plane", FACING_PLANE),
                        size,
                        c,
                        p,
                        s,
                    ));
                }
            }
            out
        },
        |input, out, _, f| {
            if input.variant.starts_with("facing_plane") {
                every_pixel_unoccluded("flat plane", input, out, f);
            }
        },
    );
}

#[test]
fn size_1x1() {
    sizes_case("size_1x1", &[[1, 1]]);
}

#[test]
fn size_2x2() {
    sizes_case("size_2x2", &[[2, 2]]);
}

#[test]
fn size_3x3() {
    sizes_case("size_3x3", &[[3, 3]]);
}

#[test]
fn size_1xn() {
    sizes_case("size_1xn", &[[1, 2], [1, 17], [1, 64]]);
}

#[test]
fn size_nx1() {
    sizes_case("size_nx1", &[[2, 1], [17, 1], [64, 1]]);
}

#[test]
fn odd_sizes() {
    // Odd W/H: the last slice column/row maps beyond the edge (spec §8 item 7), odd MIP sizes.
    sizes_case("odd_sizes", &[[7, 5], [13, 9], [33, 19], [5, 63]]);
}

#[test]
fn size_not_divisible_by_4() {
    // Even sizes with an odd half size (spec §8 item 8: Godot's centre-line artefacts).
    sizes_case(
        "size_not_divisible_by_4",
        &[[22, 18], [30, 26], [62, 38], [6, 10]],
    );
}

#[test]
fn depth_texture_larger_than_viewport() {
    // The viewport is the top-left part of a larger depth and normal texture whose other texels
    // hold junk (NaN and near-plane depths, normals pointing anywhere). Spec §8 item 9: nothing
    // outside the viewport may be read, so the AO equals that of an exact-size texture, bit for
    // bit on each side.
    let (viewport, texture) = ([40u32, 30u32], [53u32, 41u32]);
    case(
        "depth_texture_larger_than_viewport",
        ALL,
        BOTH,
        |p, s| {
            let scene = builtin("ball_on_floor");
            let inside = |x: u32, y: u32| x < viewport[0] && y < viewport[1];
            let at = |x: u32, y: u32| (y * viewport[0] + x) as usize;
            [LH, rh_reversed_infinite()]
                .into_iter()
                .flat_map(|c| {
                    let exact = scene_input(&scene, viewport, c, p, s);
                    let mut big = exact.clone();
                    big.depth_size = texture;
                    big.depth = (0..texture[0] * texture[1])
                        .map(|i| {
                            let (x, y) = (i % texture[0], i / texture[0]);
                            if inside(x, y) {
                                exact.depth[at(x, y)]
                            } else if (x + y) % 2 == 0 {
                                f32::NAN
                            } else {
                                1.0 - c.clear_depth() // the near plane
                            }
                        })
                        .collect();
                    if let Some(Supplied::Bytes { rgb, world_to_view }) = &exact.normals {
                        let rgb = (0..texture[0] * texture[1])
                            .map(|i| {
                                let (x, y) = (i % texture[0], i / texture[0]);
                                if inside(x, y) {
                                    rgb[at(x, y)]
                                } else {
                                    [(x * 37) as u8, (y * 91) as u8, 255]
                                }
                            })
                            .collect();
                        big.normals = Some(Supplied::Bytes {
                            rgb,
                            world_to_view: *world_to_view,
                        });
                    }
                    big.variant = format!("{} in {}x{}", exact.variant, texture[0], texture[1]);
                    [exact, big]
                })
                .collect()
        },
        |input, out, prev, f| {
            if input.depth_size == input.viewport {
                return;
            }
            let (_, exact) = prev.expect("the exact-size input runs first");
            for (side, big, small) in [
                ("gpu", &out.gpu_output, &exact.gpu_output),
                ("oracle", &out.cpu.output.data, &exact.cpu.output.data),
            ] {
                let n = big.iter().zip(small).filter(|(a, b)| a != b).count();
                if n > 0 {
                    f.push(format!(
                        "{side} output differs from the exact-size texture's at {n} pixels"
                    ));
                }
            }
        },
    );
}

// ----- Settings at the ends of their ranges.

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

// ----- Geometry.

const NEAR_PLANE_CUTS: &str = r#"(
    name: "near_plane_cuts",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.0, 0.0, -1.0), fov_y_degrees: 60.0, near: 0.1),
    primitives: [
        // Front face at z = -0.05, in front of the near plane: clipped, the inside shows.
        Box(center: (0.2, -0.1, -1.05), half_extents: (0.6, 0.4, 1.0)),
        Sphere(center: (-0.3, 0.2, -0.12), radius: 0.15),
        Plane(point: (0.0, -0.6, 0.0), normal: (0.0, 1.0, 0.0)),
    ],
)"#;

const INSIDE_SPHERE: &str = r#"(
    name: "inside_sphere",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.3, -0.2, -1.0), fov_y_degrees: 70.0, near: 0.1),
    primitives: [
        Sphere(center: (0.1, 0.0, 0.2), radius: 2.0),
        Box(center: (0.0, -0.8, -1.0), half_extents: (0.3, 0.3, 0.3), rotation_degrees: (10.0, 20.0, 0.0)),
    ],
)"#;

const ON_SPHERE: &str = r#"(
    name: "on_sphere",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.0, 0.0, -1.0), fov_y_degrees: 60.0, near: 0.1),
    primitives: [Sphere(center: (0.0, 0.0, -1.0), radius: 1.0)],
)"#;

const ON_PLANE: &str = r#"(
    name: "on_plane",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.0, 0.0, -1.0), fov_y_degrees: 60.0, near: 0.1),
    primitives: [Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0))],
)"#;

#[test]
fn camera_touching_or_inside_geometry() {
    // The near plane cuts a box and a sphere (their insides show), the camera inside a sphere,
    // on a sphere's surface, and on an infinite plane (seen edge-on at t = 0 only: all sky).
    case(
        "camera_touching_or_inside_geometry",
        ALL,
        BOTH,
        |p, s| {
            let mut v = Vec::new();
            for (name, src) in [
                ("near_plane_cuts", NEAR_PLANE_CUTS),
                ("inside_sphere", INSIDE_SPHERE),
                ("on_sphere", ON_SPHERE),
                ("on_plane", ON_PLANE),
            ] {
                let scene = parse(name, src);
                v.push(scene_input(&scene, [40, 30], LH, p, s));
                v.push(scene_input(&scene, [40, 30], rh_reversed_infinite(), p, s));
            }
            v
        },
        |input, out, _, f| {
            if input.variant.starts_with("on_plane") {
                every_pixel_unoccluded("camera on a plane", input, out, f);
            }
        },
    );
}

const GRAZING_FLOOR: &str = r#"(
    name: "grazing_floor",
    camera: (position: (0.0, 0.1, 0.0), look_at: (0.0, 0.0, -5.7), fov_y_degrees: 30.0, near: 0.01),
    primitives: [Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0))],
)"#;

const GRAZING_WALL: &str = r#"(
    name: "grazing_wall",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.0, 0.0, -1.0), fov_y_degrees: 40.0, near: 0.05),
    primitives: [Plane(point: (-0.3, 0.0, 0.0), normal: (0.99985, 0.0, 0.01745))],
)"#;

#[test]
fn grazing_angles() {
    // Planes seen at 1° and less at the view axis (a floor from 10 cm, a wall 1° off the view
    // direction), out to the horizon: the classic failure of depth-buffer AO. A plane is
    // unoccluded (ground-truth closed form 6); the horizon threshold limits self-occlusion.
    case(
        "grazing_angles",
        ALL,
        BOTH,
        |p, s| {
            let mut v = Vec::new();
            for (name, src) in [
                ("grazing_floor", GRAZING_FLOOR),
                ("grazing_wall", GRAZING_WALL),
            ] {
                let scene = parse(name, src);
                v.push(scene_input(&scene, [48, 32], LH, p, s));
                v.push(scene_input(&scene, [48, 32], rh_reversed_infinite(), p, s));
            }
            v
        },
        |input, out, _, f| {
            // Measured on lavapipe: supplied normals give 255 at every pixel; reconstructed ones
            // self-occlude down to 207 (mean ≥ 250.8), where the normal comes from depths one
            // pixel apart at 1°.
            let u = &input.unoccluded;
            let (min, mean) = if input.normals.is_some() {
                (250, 254.5)
            } else {
                (195, 249.0)
            };
            check_bright("grazing plane", input, out, 0, |i| !u[i], min, mean, f);
        },
    );
}

#[test]
fn flat_planes_stay_unoccluded() {
    // Ground-truth closed form 6: a plane has A = 1 everywhere. Camera-facing: exactly 255.
    // The built-in oblique plane (34° at the view axis, under 10° at the top corners) also away
    // from the border; within a few pixels of it taps clamp onto the edge texels (spec §8 item
    // 10; the cure is the expanded frustum with a scissor, §5.9).
    case(
        "flat_planes_stay_unoccluded",
        ALL,
        BOTH,
        |p, s| {
            let mut v = Vec::new();
            for c in [LH, rh_reversed_infinite()] {
                v.push(scene_input(
                    &parse("facing_plane", FACING_PLANE),
                    [48, 32],
                    c,
                    p,
                    s,
                ));
                v.push(scene_input(&builtin("oblique_plane"), [48, 32], c, p, s));
            }
            v
        },
        |input, out, _, f| {
            if input.variant.starts_with("facing_plane") {
                every_pixel_unoccluded("camera-facing plane", input, out, f);
            } else {
                // Measured: min 249, mean ≥ 254.76 beyond 6 pixels from the border.
                check_bright("oblique plane", input, out, 6, |_| true, 245, 254.0, f);
            }
        },
    );
}

fn fov_scene(fov: f64, distance: f64) -> Scene {
    parse(
        "fov",
        &format!(
            r#"(name: "fov_{fov}", camera: (position: (0.0, {h}, {distance}), look_at: (0.0, 0.5, 0.0), fov_y_degrees: {fov}, near: 0.1),
                primitives: [
                    Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0)),
                    Sphere(center: (0.0, 0.5, 0.0), radius: 0.5),
                    Box(center: (0.9, 0.3, -0.2), half_extents: (0.3, 0.3, 0.3), rotation_degrees: (0.0, 25.0, 0.0)),
                ])"#,
            h = distance * 0.4 + 0.5,
        ),
    )
}

#[test]
fn field_of_view_1_degree() {
    // A scope: 1° at 150 m (tan(FOV/2) = 0.0087, so L_near and ρ are 115 times larger than at
    // 90°), reversed infinite and standard finite with the fade off.
    case(
        "field_of_view_1_degree",
        ALL,
        BOTH,
        |p, s| {
            let scene = fov_scene(1.0, 150.0);
            vec![
                scene_input(
                    &scene,
                    [48, 32],
                    conv(Handedness::Left, ZRange::Reversed, FarPlane::Infinite),
                    p,
                    s,
                ),
                scene_input(
                    &scene,
                    [48, 32],
                    conv(Handedness::Right, ZRange::Standard, FarPlane::Finite),
                    p,
                    s,
                )
                .with("fade off", fade_off),
            ]
        },
        no_check,
    );
}

#[test]
fn field_of_view_170_degrees() {
    // tan(FOV/2) = 11.4: strong perspective distortion, the screen's corners at 86°.
    case(
        "field_of_view_170_degrees",
        ALL,
        BOTH,
        |p, s| {
            let scene = fov_scene(170.0, 1.5);
            vec![
                scene_input(&scene, [48, 32], LH, p, s),
                scene_input(&scene, [48, 32], rh_reversed_infinite(), p, s),
            ]
        },
        no_check,
    );
}

const THIN: &str = r#"(
    name: "thin",
    camera: (position: (0.0, 1.0, 3.0), look_at: (0.0, 1.0, 0.0), fov_y_degrees: 50.0, near: 0.1),
    primitives: [
        Plane(point: (0.0, 0.0, -0.5), normal: (0.0, 0.0, 1.0)),
        Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0)),
        // About two pixels wide at 48x32 (one pixel is 2·3·tan(25°)/32 ≈ 0.087 m at 3 m).
        Box(center: (-0.6, 1.0, 0.0), half_extents: (0.087, 1.0, 0.087)),
        Box(center: (0.4, 1.3, 0.2), half_extents: (0.9, 0.08, 0.08)),
        Box(center: (0.7, 0.7, -0.3), half_extents: (0.04, 0.7, 0.04)),
    ],
)"#;

#[test]
fn geometry_two_pixels_thin() {
    // Pillars and a bar two (and one) pixels wide in front of a wall: depth edges on opposite
    // sides, the thin-feature fade (spec §4.9 step 2), blur weights at both edges.
    case(
        "geometry_two_pixels_thin",
        ALL,
        BOTH,
        |p, s| {
            let scene = parse("thin", THIN);
            vec![
                scene_input(&scene, [48, 32], LH, p, s),
                scene_input(&scene, [48, 32], rh_reversed_infinite(), p, s),
            ]
        },
        no_check,
    );
}

/// `ball_on_floor` with every length multiplied by `k` (camera, geometry, near plane).
fn scaled_ball_on_floor(k: f64) -> Scene {
    use assao_reference::scene::Primitive;
    let mut scene = builtin("ball_on_floor");
    scene.name = format!("ball_on_floor_x{k:e}");
    let c = &mut scene.camera;
    c.position = c.position.map(|v| v * k);
    c.look_at = c.look_at.map(|v| v * k);
    c.near *= k;
    c.far = c.far.map(|f| f * k);
    for p in &mut scene.primitives {
        match p {
            Primitive::Plane { point, .. } => *point = point.map(|v| v * k),
            Primitive::Sphere { center, radius } => {
                *center = center.map(|v| v * k);
                *radius *= k;
            }
            Primitive::Box {
                center,
                half_extents,
                ..
            } => {
                *center = center.map(|v| v * k);
                *half_extents = half_extents.map(|v| v * k);
            }
        }
    }
    scene.validate().expect("a scaled scene is valid");
    scene
}

#[test]
fn everything_very_far() {
    // ball_on_floor scaled by 1e5 (view depths 2e5 to 1e6), reversed infinite Z:
    // - default settings: far beyond fade_out_to (300), so every pixel is unoccluded;
    // - the unscaled scene with radius 1 and the scaled one with radius 1e5 (the maximum), no
    //   fade: ASSAO is scale-free (radius, depth edges, MIP weights and the near limit are all
    //   relative), so the two outputs agree within 2 steps on 99 % of pixels;
    // - f16 storage: every depth is beyond 65504, i.e. sky (spec §8 item 1): unoccluded.
    case(
        "everything_very_far",
        ALL,
        BOTH,
        |p, s| {
            let (far, near) = (scaled_ball_on_floor(1.0e5), builtin("ball_on_floor"));
            let c = rh_reversed_infinite();
            let mut faded = scene_input(&far, [48, 32], c, p, s);
            faded.mark_unoccluded(|_| true);
            let scaled = |scene: &Scene, radius: f32| {
                scene_input(scene, [48, 32], c, p, s).with(
                    &format!("radius={radius:e} fade off"),
                    move |s| {
                        s.radius = radius;
                        fade_off(s);
                    },
                )
            };
            let mut half = scaled(&far, 1.0e5);
            half.precision = DepthPrecision::F16;
            half.variant = format!("{} f16", half.variant);
            half.mark_unoccluded(|_| true);
            vec![faded, scaled(&near, 1.0), scaled(&far, 1.0e5), half]
        },
        |input, out, prev, f| {
            if input.variant.starts_with("ball_on_floor_x") && input.variant.ends_with("fade off") {
                let (_, near) = prev.expect("the unscaled scene runs first");
                let n = near.gpu_output.len();
                for (side, a, b) in [
                    ("gpu", &near.gpu_output, &out.gpu_output),
                    ("oracle", &near.cpu.output.data, &out.cpu.output.data),
                ] {
                    let differ = a
                        .iter()
                        .zip(b.iter())
                        .filter(|(x, y)| x.abs_diff(**y) > 2)
                        .count();
                    if differ * 100 > n {
                        f.push(format!("{side}: scaled by 1e5 the AO differs from the unscaled scene's by more than 2 steps at {differ} of {n} pixels"));
                    }
                }
            }
        },
    );
}
