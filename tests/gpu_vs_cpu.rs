//! The GPU passes (through the runtime, on lavapipe in CI) against the independent CPU oracle,
//! pass by pass, for every preset × normals supplied or reconstructed × left- or right-handed ×
//! standard or reversed Z, on the built-in scenes at small sizes (odd ones included). The
//! fragment path (full-screen triangles into render targets) runs a subset of the cases
//! against the same oracle stage by stage, and its output is also compared with the compute
//! path's output of the same frame.
//!
//! Tolerances (each stage compares 8-bit values or f32 depths; `within` is in 1/255 steps):
//! - Depths: relative 2e-6 (one f32 division, 1 ulp each side) at level 0; the MIP smart
//!   average adds a few more roundings: 2e-5.
//! - Reconstructed normals: bytes within 1 (quantisation boundary) on 99 % of pixels; a pixel
//!   next to a depth discontinuity may differ more, because the edge weight is a saturate of a
//!   depth difference measured by two different float evaluations; the stage max is 255 but
//!   its effect on AO is bounded by the AO tolerances below.
//! - AO stages: within 1/255 on 99.5 % of texels, never more than `max` (see `tolerance`):
//!   an 8-bit rounding boundary gives 1; a tap whose offset lies within float error of a
//!   rounding half (round-half-even on both sides, but computed in a different order) picks a
//!   neighbouring texel and moves one texel's AO by up to a few steps; a 2-bit edge at its
//!   rounding boundary changes a blur weight by 1/3.
//! - Final output: within 1/255 on 99.9 % of pixels, never beyond 3/255.
//! - Passes that read through the bilinear sampler (non-smart blur, non-smart apply, importance
//!   smoothing; the compute half apply filters by hand from workgroup memory and is held to
//!   the same): within 1/255 on 97 %, never beyond 3/255. Vulkan lets an implementation
//!   quantise filter weights (`subTexelPrecisionBits`, as few as 4 bits) and filter at low
//!   precision; the oracle filters exactly. lavapipe filters rgba8unorm in 8-bit integer
//!   arithmetic and rounds each lerp half up, so its results come out a fraction of a step
//!   higher (measured with ASSAO_TEST_VERBOSE=1: mean +0.03 to +0.13 steps per non-smart blur
//!   or apply, +0.23 to +0.36 per importance smoothing, whose taps all sit at fraction 1/2).
//! - The importance chain pass by pass, each given the GPU's own input (`importance_chain`):
//!   importance-generate against the oracle's importance of the GPU's adaptive base
//!   (`ADAPTIVE`, below), each smoothing against the
//!   oracle's smoothing of the GPU's previous map (the bilinear tolerance above in compute,
//!   exact filtering in the fragment stage), the load counter against post B of the GPU's
//!   post A. Chained, a real GPU's 1-step differences compound (an NVIDIA H100's post B was
//!   within 2 steps on as few as 34 % of a small map's texels against the oracle's chain).
//! - With reconstructed normals the passes after prepare are compared with the oracle run on
//!   the GPU's own 8-bit normals; the normals themselves with the oracle's. An H100's normals
//!   are an ulp off near depth edges, which moved single AO texels by up to 16/255 against the
//!   oracle's normals. Likewise the adaptive generate and its blurs are compared with the
//!   oracle given the GPU's adaptive base, importance map and load counter
//!   (`oracle_on_gpu_inputs`), and held to the AO tolerance: a texel's importance a step off
//!   the oracle's changes its tap count (an H100 at the strongest shadow settings: 51/255 at
//!   one texel against the oracle's own importance); lavapipe then matches exactly.
//! - Measured on an NVIDIA H100 (`docs/bench/h100/tests.log`): real GPUs evaluate `pow`,
//!   division and `inverseSqrt` approximately (within the Vulkan/WGSL error bounds), which
//!   lavapipe does not. Depths: 99.5 % of texels within the relative bounds above, none beyond
//!   1e-3 (one texel in 682 was 9e-4 off there). The importance generate is held to
//!   `ADAPTIVE`: within 1/255 on 94 %, never beyond 8/255, because it is `pow(·, 0.8)` of the
//!   spread of 16 base values, each through the shadow `pow`.
//! - The fragment path filters by hand in f32 from four loads, as the oracle does, so its
//!   filtered passes are held to the unfiltered AO tolerance; against the compute path's
//!   output (which went through the sampler) the output tolerance plus the filtering
//!   difference: within 1/255 on 97 %, never beyond 3/255 (`BILINEAR`).
// Channel and slice indices address the GPU and the CPU arrays alike.
#![allow(clippy::needless_range_loop)]
mod common;

use assao_model::bindings::slice_normals_in;
use assao_model::{Features, NormalSource, PassKey, Stage};
use assao_reference::oracle::{self, Intermediates};
use assao_reference::scene::{
    encode_normal_unorm8, DepthConvention, FarPlane, Handedness, Scene, ZRange,
};
use assao_runtime::shaders::embedded_wgsl;
use assao_runtime::{Effect, EffectDesc, Frame, NormalsInput, Pass, Preset, ShaderSource};
use common::compare::{compare, f16_rounding, Tolerance, AO, BILINEAR, NORMALS, OUTPUT};
use common::{gpu, read_ao, texture_of};

struct Case {
    preset: Preset,
    scene: Scene,
    size: [u32; 2],
    supplied: bool,
    conv: DepthConvention,
    scissor: Option<[u32; 4]>,
    depth: assao_runtime::DepthPrecision,
    stage: Stage,
}

impl Case {
    fn name(&self) -> String {
        format!(
            "{} {} {} {}x{} {} {}",
            self.stage,
            self.preset.name,
            self.scene.name,
            self.size[0],
            self.size[1],
            if self.supplied {
                "supplied"
            } else {
                "reconstructed"
            },
            self.conv.name()
        )
    }
}

fn run_case(case: &Case) -> Vec<String> {
    let g = gpu();
    let render = case.scene.render(case.size, case.conv);
    let [w, h] = case.size;
    let rh = case.conv.handedness == Handedness::Right;
    // Supplied normals as an engine would hold them: 8-bit, in the convention's own view space;
    // right-handed ones go through the world-to-view matrix (a z flip).
    let native = if rh {
        &render.normals_view_native
    } else {
        &render.normals_view
    };
    let bytes: Vec<[u8; 3]> = native.iter().map(|n| encode_normal_unorm8(*n)).collect();
    let encoded: Vec<[f32; 3]> = bytes.iter().map(|b| b.map(|v| v as f32 / 255.0)).collect();
    let matrix = if rh {
        glam::Mat3::from_diagonal(glam::Vec3::new(1.0, 1.0, -1.0))
    } else {
        glam::Mat3::IDENTITY
    };

    let settings = case.preset.settings;
    let oracle_input = oracle::Input {
        f16_rounding: f16_rounding(),
        depth: &render.device_depth,
        depth_size: case.size,
        viewport: case.size,
        normals: case.supplied.then_some(encoded.as_slice()),
        normals_unpack: [2.0, -1.0],
        normals_world_to_view: matrix.to_cols_array_2d(),
        projection: render.projection.to_cols_array_2d(),
        scissor: case.scissor,
        preset: &case.preset,
        settings: &settings,
        depth_precision: case.depth,
        f16_normals: slice_normals_in(case.stage, NormalSource::Supplied, case.preset.features),
    };
    let cpu = oracle::run(&oracle_input).expect("oracle");

    let depth = g.r32_texture(case.size, &render.device_depth);
    let depth_view = depth.create_view(&Default::default());
    let normals = g.rgba8_texture(case.size, &bytes);
    let normals_view = normals.create_view(&Default::default());
    let frame = Frame {
        depth: &depth_view,
        normals: case.supplied.then(|| NormalsInput {
            world_to_view: Some(matrix),
            ..NormalsInput::new(&normals_view)
        }),
        projection: render.projection,
        clip_depth: Default::default(),
        viewport: case.size,
        scissor: case.scissor,
        composite: None,
    };
    let desc = EffectDesc {
        depth_precision: case.depth,
        stage: case.stage,
        shaders: shaders_for(&case.preset, case.depth),
        ..Default::default()
    };
    let mut effect = Effect::new(&g.device, &g.queue, desc.clone()).expect("effect");
    let mut failures = Vec::new();
    let record = |effect: &mut Effect, steps: usize| {
        g.checked(&case.name(), || {
            let mut enc = g.device.create_command_encoder(&Default::default());
            effect
                .record_steps(&mut enc, &case.preset, &settings, &frame, steps)
                .expect("record");
            g.queue.submit([enc.finish()]);
        });
    };

    // Reconstructed normals: the passes after prepare against the oracle on this GPU's normals.
    record(&mut effect, usize::MAX);
    let cpu =
        common::oracle_on_gpu_inputs(&oracle_input, cpu, &effect.intermediates().unwrap(), None);

    // The adaptive base is overwritten by the last blur and the importance-generate output by
    // the smoothing: capture them with a prefix run.
    let mut importance_generated = None;
    let mut gpu_base = None;
    if case
        .preset
        .features
        .contains(assao_model::Features::ADAPTIVE)
    {
        let steps: Vec<_> = effect.steps().collect();
        // Up to the last step of a pass (one per slice on the fragment path).
        let upto = |pass: Pass| steps.iter().rposition(|s| s.pass == pass).unwrap() + 1;
        record(&mut effect, upto(Pass::ImportanceGenerate));
        let i = effect.intermediates().unwrap();
        let base = common::read_base(&cpu, i.final_ao);
        importance_generated = Some((
            g.read(i.importance.unwrap(), 0, 0),
            common::importance_of_gpu_base(&cpu, &base),
        ));
        failures.extend(common::compare_adaptive_base(&cpu, &base));
        gpu_base = Some(base);
    }
    record(&mut effect, usize::MAX);
    // The adaptive generate and every pass after it against the oracle given the GPU's base,
    // importance map and load counter.
    let i = effect.intermediates().unwrap();
    let gpu_adaptive = gpu_base.and_then(|base| common::gpu_adaptive_inputs(&cpu, &i, base));
    let cpu = common::oracle_on_gpu_inputs(&oracle_input, cpu, &i, gpu_adaptive.as_ref());
    failures.extend(compare_frame(
        &effect,
        &cpu,
        case.stage,
        importance_generated,
    ));
    if case.stage == Stage::Fragment {
        // The same frame through the compute path: the outputs agree.
        let mut compute = Effect::new(
            &g.device,
            &g.queue,
            EffectDesc {
                stage: Stage::Compute,
                ..desc.clone()
            },
        )
        .expect("effect");
        record(&mut compute, usize::MAX);
        let a = g.read(effect.output().unwrap(), 0, 0);
        let b = g.read(compute.output().unwrap(), 0, 0);
        let r = compare(
            "fragment output vs compute output",
            case.size,
            cpu.full_scissor,
            |k| a[4 * k] as f32,
            |k| b[4 * k] as f32,
            BILINEAR,
        );
        failures.extend(r.err());
    }
    // Every pixel finite and in [0, 1] is implied by 8-bit storage; check the output is a
    // plausible AO image (alpha 1).
    let out = g.read(effect.output().unwrap(), 0, 0);
    if out.chunks_exact(4).any(|c| c[3] != 255) {
        failures.push("output alpha is not 1".into());
    }
    let _ = (w, h);
    failures
        .into_iter()
        .map(|f| format!("{}: {f}", case.name()))
        .collect()
}

fn compare_frame(
    effect: &Effect,
    cpu: &Intermediates,
    stage: Stage,
    importance_generated: Option<(Vec<u8>, oracle::Plane<u8>)>,
) -> Vec<String> {
    let g = gpu();
    let i = effect.intermediates().unwrap();
    let mut steps: Vec<_> = effect.steps().collect();
    // The fragment path draws a per-slice pass once per slice: one logical pass. Consecutive
    // blur iterations never write the same array (ping-pong), so this merges only slices.
    steps.dedup_by(|a, b| a.pass == b.pass && a.writes == b.writes);
    // Hand filtering (fragment) is exact, as the oracle's; the sampler (compute) is not.
    let bilinear = match stage {
        Stage::Compute => BILINEAR,
        Stage::Fragment => AO,
    };
    let mut failures = Vec::new();
    let hs = cpu.half_scissor;

    // Deinterleaved depths, every computed slice and level.
    for (s, levels) in cpu.depths.iter().enumerate() {
        let Some(levels) = levels else { continue };
        for (level, plane) in levels.iter().enumerate() {
            let gpu_depth = g.read_f32(i.depths, s as u32, level as u32);
            if let Some(k) = gpu_depth.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                failures.push(format!(
                    "depths slice {s} level {level}: texel {k} holds {} (must be finite and positive)",
                    gpu_depth[k]
                ));
            }
            let rel = if level == 0 { 2e-6 } else { 2e-5 };
            let r = compare(
                &format!("depths slice {s} level {level}"),
                plane.size,
                [0, 0, plane.size[0], plane.size[1]],
                |k| gpu_depth[k],
                |k| plane.data[k],
                Tolerance {
                    within: 0.0,
                    fraction: 1.0,
                    max: 0.0,
                },
            );
            // Relative comparison: rescale both by the CPU value.
            if r.is_err() {
                let r = compare(
                    &format!("depths slice {s} level {level} (relative x1e6)"),
                    plane.size,
                    [0, 0, plane.size[0], plane.size[1]],
                    |k| (gpu_depth[k] / plane.data[k] - 1.0) * 1e6,
                    |_| 0.0,
                    Tolerance {
                        within: rel * 1e6,
                        fraction: 0.995,
                        max: 1e-3 * 1e6,
                    },
                );
                failures.extend(r.err());
            }
        }
    }
    if let (Some(gpu_n), Some(cpu_n)) = (i.normals, &cpu.reconstructed_normals) {
        let n = g.read(gpu_n, 0, 0);
        // Only the pixels the passes read (every pixel unless on the checkerboard). The oracle
        // leaves the others 0 (no unit normal encodes to 0, 0, 0), as does the compute path,
        // which writes normals per slice; the fragment path writes every pixel.
        let unread = |k: usize| cpu_n.data[k] == [0; 3];
        for c in 0..3 {
            let r = compare(
                &format!("reconstructed normals channel {c}"),
                cpu_n.size,
                [0, 0, cpu_n.size[0], cpu_n.size[1]],
                |k| if unread(k) { 0.0 } else { n[4 * k + c] as f32 },
                |k| cpu_n.data[k][c] as f32,
                NORMALS,
            );
            failures.extend(r.err());
        }
    }
    // Generate output and every blur iteration that was not overwritten later.
    let (ao_steps, iteration) = common::ao_steps(&steps);
    for (k, step) in ao_steps.iter().enumerate() {
        if ao_steps[k + 1..]
            .iter()
            .any(|later| later.writes == step.writes)
        {
            continue;
        }
        let want: &[Option<oracle::Plane<[u8; 2]>>; 4] = if k == 0 {
            &cpu.generated
        } else {
            &cpu.blurred[iteration[k]]
        };
        let got = read_ao(texture_of(&i, step.writes));
        let tol = if step.pass == Pass::BlurNonSmart {
            bilinear
        } else {
            AO
        };
        for (s, plane) in want.iter().enumerate() {
            let Some(plane) = plane else { continue };
            for c in 0..2 {
                let r = compare(
                    &format!("{} (step {k}) slice {s} channel {c}", step.pass),
                    plane.size,
                    hs,
                    |t| got[s][t][c] as f32,
                    |t| plane.data[t][c] as f32,
                    tol,
                );
                failures.extend(r.err());
            }
        }
    }
    if let Some((generated, want)) = importance_generated {
        failures.extend(common::check_importance(&i, &generated, &want, bilinear).0);
    }
    let out = g.read(i.output, 0, 0);
    let smart_apply = steps.iter().any(|s| s.pass == Pass::ApplySmart);
    let r = compare(
        "output",
        cpu.output.size,
        cpu.full_scissor,
        |k| out[4 * k] as f32,
        |k| cpu.output.data[k] as f32,
        if smart_apply { OUTPUT } else { bilinear },
    );
    failures.extend(r.err());
    failures
}

/// Every preset × normals × handedness × Z, cycling through the scenes and sizes.
fn cases() -> Vec<Case> {
    let scenes = Scene::builtin();
    let sizes = [[67, 45], [64, 48], [45, 67], [33, 19]];
    let mut out = Vec::new();
    let mut k = 0;
    for preset in Preset::builtin() {
        for supplied in [true, false] {
            for handedness in [Handedness::Left, Handedness::Right] {
                for z in [ZRange::Standard, ZRange::Reversed] {
                    out.push(Case {
                        preset: preset.clone(),
                        scene: scenes[k % scenes.len()].clone(),
                        size: sizes[k % sizes.len()],
                        supplied,
                        conv: DepthConvention {
                            handedness,
                            z,
                            far: if k % 3 == 0 {
                                FarPlane::Infinite
                            } else {
                                FarPlane::Finite
                            },
                        },
                        scissor: None,
                        depth: assao_runtime::DepthPrecision::F32,
                        stage: Stage::Compute,
                    });
                    k += 1;
                }
            }
        }
        // A scissor (the "expand resolution" use, spec §5.9) and f16 depth storage; and a
        // larger frame, whole and scissored, where the tiled passes (blur pair, MIP chain,
        // half apply) also have workgroups whose tiles touch no edge of the scissor.
        for (size, scissor, depth) in [
            (
                [61, 43],
                Some([9, 6, 50, 37]),
                assao_runtime::DepthPrecision::F32,
            ),
            ([61, 43], None, assao_runtime::DepthPrecision::F16),
            ([160, 120], None, assao_runtime::DepthPrecision::F32),
            (
                [160, 120],
                Some([11, 6, 151, 113]),
                assao_runtime::DepthPrecision::F32,
            ),
        ] {
            out.push(Case {
                preset: preset.clone(),
                scene: scenes[k % scenes.len()].clone(),
                size,
                supplied: k % 2 == 0,
                conv: DepthConvention::default(),
                scissor,
                depth,
                stage: Stage::Compute,
            });
            k += 1;
        }
        // The fragment path: both normal sources, a right-handed reversed infinite-far frame, a
        // scissor and f16 depth storage (render targets: no storage-format feature needed).
        for (supplied, conv, scissor, depth) in [
            (
                true,
                DepthConvention::default(),
                None,
                assao_runtime::DepthPrecision::F32,
            ),
            (
                false,
                DepthConvention {
                    handedness: Handedness::Right,
                    z: ZRange::Reversed,
                    far: FarPlane::Infinite,
                },
                None,
                assao_runtime::DepthPrecision::F32,
            ),
            (
                false,
                DepthConvention::default(),
                Some([9, 6, 50, 37]),
                assao_runtime::DepthPrecision::F32,
            ),
            (
                true,
                DepthConvention::default(),
                None,
                assao_runtime::DepthPrecision::F16,
            ),
        ] {
            out.push(Case {
                preset: preset.clone(),
                scene: scenes[k % scenes.len()].clone(),
                size: sizes[k % sizes.len()],
                supplied,
                conv,
                scissor,
                depth,
                stage: Stage::Fragment,
            });
            k += 1;
        }
    }
    out
}

/// The embedded modules for the built-in presets; for a variant (a feature of
/// [`Features::VARIANTS`] on), its modules rendered from the templates and validated.
/// Both stages' (a fragment case also runs the compute path).
fn shaders_for(preset: &Preset, depth: assao_runtime::DepthPrecision) -> ShaderSource {
    let mut keys: Vec<PassKey> = Vec::new();
    for normals in [NormalSource::Supplied, NormalSource::Reconstructed] {
        let permutation = preset.try_permutation(normals, depth).expect("valid");
        for stage in Stage::ALL {
            keys.extend(permutation.pass_keys(*stage));
        }
    }
    if keys.iter().all(|k| embedded_wgsl(&k.slug()).is_some()) {
        return ShaderSource::Embedded;
    }
    let templates = assao_compiler::TemplateSet::embedded().unwrap();
    let modules = keys
        .iter()
        .map(|k| {
            let rendered = assao_compiler::render(&templates, k).unwrap();
            assao_compiler::parse_and_validate(k, &rendered).unwrap_or_else(|e| panic!("{e}"));
            (k.slug(), rendered.text)
        })
        .collect();
    ShaderSource::Modules(std::sync::Arc::new(modules))
}

/// Each built-in preset with `variant` on: both stages and normal sources, on the scenes whose
/// border the variant changes most (open floors and planes reaching the image's edges).
fn variant_cases(variant: Features) -> Vec<Case> {
    let scenes: Vec<Scene> = ["ball_on_floor", "oblique_plane", "stairs"]
        .iter()
        .map(|n| Scene::builtin_named(n).expect("built-in scene"))
        .collect();
    let mut out = Vec::new();
    let mut k = 0;
    for mut preset in Preset::builtin() {
        preset.features |= variant;
        preset.name = format!("{}+{}", preset.name, variant.slug());
        for (stage, supplied, size) in [
            (Stage::Compute, true, [67, 45]),
            (Stage::Compute, false, [64, 48]),
            (Stage::Fragment, true, [45, 67]),
            (Stage::Fragment, false, [33, 19]),
        ] {
            out.push(Case {
                preset: preset.clone(),
                scene: scenes[k % scenes.len()].clone(),
                size,
                supplied,
                conv: DepthConvention::default(),
                scissor: None,
                depth: assao_runtime::DepthPrecision::F32,
                stage,
            });
            k += 1;
        }
    }
    out
}

fn run_cases(cases: &[Case]) {
    let failures: Vec<String> = cases.iter().flat_map(run_case).collect();
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn skipping_offscreen_taps_matches_cpu() {
    run_cases(&variant_cases(Features::SKIP_OFFSCREEN));
}

fn run_preset(name: &str) {
    let cases: Vec<Case> = cases()
        .into_iter()
        .filter(|c| c.preset.name == name)
        .collect();
    run_cases(&cases);
}

#[test]
fn lowest_matches_cpu() {
    run_preset("lowest");
}
#[test]
fn low_matches_cpu() {
    run_preset("low");
}
#[test]
fn medium_matches_cpu() {
    run_preset("medium");
}
#[test]
fn high_matches_cpu() {
    run_preset("high");
}
#[test]
fn highest_matches_cpu() {
    run_preset("highest");
}
