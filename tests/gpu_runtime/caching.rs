//! What the effect keeps across frames: pipelines over resizes and preset switches, nothing
//! created by a steady frame, constants uploaded when they change, and timed frames.

use super::*;

#[test]
fn resizing_and_switching_presets_reuses_pipelines_and_reports_no_error() {
    let sizes = [[32, 24], [67, 45], [17, 9], [64, 64], [1, 1], [2, 3]];
    let inputs: Vec<Inputs> = sizes
        .iter()
        .map(|&s| inputs("ball_on_floor", s, wgpu::TextureFormat::R32Float))
        .collect();
    let presets = Preset::builtin();
    for stage in Stage::ALL {
        resize_and_switch(*stage, &inputs, &presets);
    }
}

pub(crate) fn resize_and_switch(stage: Stage, inputs: &[Inputs], presets: &[Preset]) {
    let mut effect = new_effect(EffectDesc {
        stage,
        ..Default::default()
    });
    for round in 0..3 {
        for (i, input) in inputs.iter().enumerate() {
            for (p, preset) in presets.iter().enumerate() {
                let supplied = (i + p + round) % 2 == 0;
                let mut settings = preset.settings;
                settings.blur_pass_count = ((i + p) % 7) as u32;
                record(&mut effect, preset, &settings, &input.frame(supplied));
                let out = ao_bytes(&effect);
                assert_eq!(out.len(), (input.size[0] * input.size[1]) as usize);
            }
        }
        if round == 0 {
            continue;
        }
        // Every key was seen in round 0: later rounds create no pipeline.
        assert_eq!(
            effect.pipeline_count(),
            pipelines_after_round0(presets, stage),
            "{stage}"
        );
    }
    // Memory follows the current size only.
    let last = effect.allocated_bytes();
    let mut small = new_effect(EffectDesc {
        stage,
        ..Default::default()
    });
    record(
        &mut small,
        &presets[4],
        &presets[4].settings,
        &inputs[5].frame(false),
    );
    assert_eq!(
        last,
        small.allocated_bytes(),
        "no memory kept from larger sizes"
    );
}

pub(crate) fn pipelines_after_round0(presets: &[Preset], stage: Stage) -> usize {
    let mut keys = std::collections::BTreeSet::new();
    for preset in presets {
        for normals in assao_model::NormalSource::ALL {
            for key in preset
                .permutation(*normals, DepthPrecision::F32)
                .pass_keys(stage)
            {
                keys.insert(key.slug());
            }
        }
    }
    keys.len()
}

#[test]
fn a_steady_frame_creates_nothing() {
    let input = inputs("stairs", [33, 21], wgpu::TextureFormat::R32Float);
    let preset = Preset::builtin_named("highest").unwrap();
    for stage in Stage::ALL {
        let mut effect = new_effect(EffectDesc {
            stage: *stage,
            ..Default::default()
        });
        record(&mut effect, &preset, &preset.settings, &input.frame(true));
        let first = ao_bytes(&effect);
        let pipelines = effect.pipeline_count();
        for _ in 0..5 {
            record(&mut effect, &preset, &preset.settings, &input.frame(true));
        }
        assert_eq!(effect.pipeline_count(), pipelines, "{stage}");
        assert_eq!(
            ao_bytes(&effect),
            first,
            "{stage}: the same inputs give the same AO"
        );
    }
}

/// A frame whose constants equal the last frame's uploads nothing; one that changes only a
/// constant (radius, projection) must still upload it: the AO equals a fresh effect's, and
/// returning to the first settings gives the first AO again.
#[test]
fn changing_only_constants_between_frames_gives_a_fresh_effects_ao() {
    let near = inputs("pillars", [40, 28], wgpu::TextureFormat::R32Float);
    let mut far = inputs("pillars", [40, 28], wgpu::TextureFormat::R32Float);
    far.projection.x_axis.x *= 0.8;
    let preset = Preset::builtin_named("medium").unwrap();
    let mut wide = preset.settings;
    wide.radius *= 2.0;
    let frames = [
        (&preset.settings, &near),
        (&wide, &near),
        (&wide, &far),
        (&preset.settings, &near),
    ];
    for stage in Stage::ALL {
        let fresh = |settings: &Settings, input: &Inputs| {
            let mut e = new_effect(EffectDesc {
                stage: *stage,
                ..Default::default()
            });
            record(&mut e, &preset, settings, &input.frame(true));
            ao_bytes(&e)
        };
        let expected: Vec<Vec<u8>> = frames.iter().map(|(s, i)| fresh(s, i)).collect();
        assert_ne!(
            expected[0], expected[1],
            "{stage}: the radius changes the AO"
        );
        assert_ne!(
            expected[1], expected[2],
            "{stage}: the projection changes the AO"
        );
        let mut effect = new_effect(EffectDesc {
            stage: *stage,
            ..Default::default()
        });
        for (k, (settings, input)) in frames.iter().enumerate() {
            record(&mut effect, &preset, settings, &input.frame(true));
            record(&mut effect, &preset, settings, &input.frame(true));
            assert_eq!(ao_bytes(&effect), expected[k], "{stage}: frame {k}");
        }
    }
}

#[test]
fn timed_frames_write_the_queries_they_report_and_the_same_ao() {
    // Timestamps around every pass (two per step) or at the frame's ends only (two): each
    // scope writes exactly the queries it reports, in order, and the AO is the untimed one.
    let g = gpu();
    let input = inputs("stairs", [33, 21], wgpu::TextureFormat::R32Float);
    let preset = Preset::builtin_named("highest").unwrap();
    for stage in Stage::ALL {
        let mut effect = new_effect(EffectDesc {
            stage: *stage,
            ..Default::default()
        });
        record(&mut effect, &preset, &preset.settings, &input.frame(true));
        let untimed = ao_bytes(&effect);
        let steps = effect.steps().count() as u32;
        let capacity = 2 * steps + 2;
        let query_set = g.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("test_timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: capacity,
        });
        for (every_pass, want) in [(false, 2), (true, 2 * steps)] {
            let resolve = g.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("test_timestamps_resolve"),
                size: 8 * capacity as u64,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let written = g.checked("record_timed", || {
                let mut enc = g.device.create_command_encoder(&Default::default());
                let written = effect
                    .record_timed(
                        &mut enc,
                        &preset,
                        &preset.settings,
                        &input.frame(true),
                        assao_runtime::Timestamps {
                            query_set: &query_set,
                            first: 1,
                            every_pass,
                        },
                    )
                    .unwrap();
                enc.resolve_query_set(&query_set, 1..1 + written, &resolve, 0);
                g.queue.submit([enc.finish()]);
                written
            });
            assert_eq!(written, want, "{stage} every_pass {every_pass}");
            let ticks = assao_runtime::gpu::read_buffer(&g.device, &g.queue, &resolve).unwrap();
            let ticks: Vec<u64> = ticks[..8 * written as usize]
                .chunks_exact(8)
                .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
                .collect();
            assert!(
                ticks.windows(2).all(|w| w[0] <= w[1]) && ticks[0] < ticks[ticks.len() - 1],
                "{stage} every_pass {every_pass}: timestamps out of order: {ticks:?}"
            );
            assert_eq!(
                ao_bytes(&effect),
                untimed,
                "{stage} every_pass {every_pass}"
            );
        }
    }
}
