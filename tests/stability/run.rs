//! Running one input on the GPU and the oracle, and the checks every input must pass (see
//! the crate docs).

use super::*;

/// One effect per depth precision, kept across a case's inputs (pipelines are compiled once).
#[derive(Default)]
pub(crate) struct Effects {
    pub(crate) f32: Option<Effect>,
    pub(crate) f16: Option<Effect>,
}

impl Effects {
    pub(crate) fn get(&mut self, precision: DepthPrecision) -> &mut Effect {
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
pub(crate) struct Outcome {
    /// The oracle's own run (no GPU intermediates in it): what the case checks call "oracle".
    pub(crate) cpu: Intermediates,
    /// GPU generate output, per layer (R, G) bytes, half size.
    pub(crate) gpu_generated: Vec<Vec<[u8; 2]>>,
    /// GPU output AO (R), viewport size.
    pub(crate) gpu_output: Vec<u8>,
    pub(crate) gpu_load_counter: Option<u32>,
}

/// Runs `input` through the oracle and the GPU, checks everything every input must satisfy
/// (module docs) and returns what both produced for the case's own checks.
pub(crate) fn run(
    effects: &mut Effects,
    input: &Input,
    failures: &mut Vec<String>,
) -> Option<Outcome> {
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
pub(crate) fn check_oracle(input: &Input, cpu: &Intermediates, failures: &mut Vec<String>) {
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
pub(crate) fn check_gpu_frame(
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
pub(crate) fn slice_pixel(viewport: [u32; 2], s: usize, x: u32, y: u32) -> usize {
    let px = (2 * x + (s % 2) as u32).min(viewport[0] - 1);
    let py = (2 * y + (s / 2) as u32).min(viewport[1] - 1);
    (py * viewport[0] + px) as usize
}

/// Must-be-unoccluded pixels: visibility 1 from generate on both sides, and 255 in the output
/// where the whole blur and apply footprint is such pixels.
pub(crate) fn check_unoccluded(input: &Input, out: &Outcome, failures: &mut Vec<String>) {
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
