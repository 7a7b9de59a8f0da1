//! The runtime's contract on a real wgpu device (lavapipe in CI): input formats, the scissor,
//! composites, f16 storage, bundle loading, caching across resizes and preset switches, and
//! errors for bad inputs. Every GPU call runs inside validation error scopes.
mod common;

use assao_model::Stage;
use assao_reference::scene::{encode_normal_unorm8, DepthConvention, Scene};
use assao_runtime::{
    Composite, CompositeMode, DepthPrecision, Effect, EffectDesc, Error, Frame, NormalsInput,
    Preset, Settings, ShaderSource,
};
use common::gpu;

/// A scene's depth (R32Float) and encoded normals (Rgba8Unorm) as GPU textures.
struct Inputs {
    depth: wgpu::TextureView,
    normals: wgpu::TextureView,
    projection: glam::Mat4,
    size: [u32; 2],
}

fn inputs(scene: &str, size: [u32; 2], format: wgpu::TextureFormat) -> Inputs {
    let g = gpu();
    let render = Scene::builtin_named(scene)
        .unwrap()
        .render(size, DepthConvention::default());
    let bytes: Vec<[u8; 3]> = render
        .normals_view
        .iter()
        .map(|n| encode_normal_unorm8(*n))
        .collect();
    Inputs {
        depth: g
            .depth_texture(size, &render.device_depth, format)
            .create_view(&Default::default()),
        normals: g
            .rgba8_texture(size, &bytes)
            .create_view(&Default::default()),
        projection: render.projection,
        size,
    }
}

impl Inputs {
    /// The frame without supplied normals, multiplied into `target`.
    fn composited<'a>(&'a self, target: &'a wgpu::TextureView) -> Frame<'a> {
        Frame {
            composite: Some(Composite {
                target,
                mode: CompositeMode::Multiply,
            }),
            ..self.frame(false)
        }
    }

    fn frame(&self, supplied: bool) -> Frame<'_> {
        Frame {
            depth: &self.depth,
            normals: supplied.then(|| NormalsInput::new(&self.normals)),
            projection: self.projection,
            clip_depth: Default::default(),
            viewport: self.size,
            scissor: None,
            composite: None,
        }
    }
}

fn record(effect: &mut Effect, preset: &Preset, settings: &Settings, frame: &Frame) {
    let g = gpu();
    g.checked(&preset.name, || {
        let mut enc = g.device.create_command_encoder(&Default::default());
        effect.record(&mut enc, preset, settings, frame).unwrap();
        g.queue.submit([enc.finish()]);
    });
}

fn ao_bytes(effect: &Effect) -> Vec<u8> {
    gpu()
        .read(effect.output().unwrap(), 0, 0)
        .chunks_exact(4)
        .map(|c| c[0])
        .collect()
}

fn new_effect(desc: EffectDesc) -> Effect {
    let g = gpu();
    Effect::new(&g.device, &g.queue, desc).unwrap()
}

#[test]
fn every_depth_format_gives_the_same_ao() {
    let preset = Preset::builtin_named("high").unwrap();
    let mut results = Vec::new();
    for format in [
        wgpu::TextureFormat::R32Float,
        wgpu::TextureFormat::Depth32Float,
        wgpu::TextureFormat::Depth24Plus,
    ] {
        let input = inputs("ball_on_floor", [48, 32], format);
        let mut effect = new_effect(EffectDesc::default());
        record(&mut effect, &preset, &preset.settings, &input.frame(false));
        results.push((format, ao_bytes(&effect)));
    }
    let occluded = results[0].1.iter().filter(|&&v| v < 250).count();
    assert!(occluded > 20, "the ball casts AO: {occluded} pixels");
    // Depth32Float holds the same floats; Depth24Plus quantises depth to 24 bits (lavapipe
    // stores it as D32 or X8D24), which may move a few AO values by a step.
    assert_eq!(results[0].1, results[1].1, "Depth32Float = R32Float");
    let differ = results[0]
        .1
        .iter()
        .zip(&results[2].1)
        .filter(|(a, b)| a.abs_diff(**b) > 1)
        .count();
    assert!(
        differ * 100 <= results[0].1.len(),
        "Depth24Plus: {differ} pixels differ by > 1"
    );
}

#[test]
fn pixels_outside_the_scissor_are_untouched() {
    let g = gpu();
    let input = inputs("room_corner", [64, 48], wgpu::TextureFormat::R32Float);
    let scissor = [10, 7, 41, 30];
    for (stage, preset) in Stage::ALL
        .iter()
        .flat_map(|&s| Preset::builtin().into_iter().map(move |p| (s, p)))
    {
        // The caller's colour target: filled with a colour, composited (multiply) in the scissor.
        let colour: Vec<u8> = [200u8, 100, 50, 77].repeat(64 * 48);
        let target = assao_runtime::gpu::upload_texture(
            &g.device,
            &g.queue,
            "test_target",
            [64, 48],
            wgpu::TextureFormat::Rgba8Unorm,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            &colour,
        );
        let view = target.create_view(&Default::default());
        let mut frame = input.frame(true);
        frame.scissor = Some(scissor);
        frame.composite = Some(Composite {
            target: &view,
            mode: CompositeMode::Multiply,
        });
        let mut effect = new_effect(EffectDesc {
            stage,
            ..Default::default()
        });
        record(&mut effect, &preset, &preset.settings, &frame);
        let ao = ao_bytes(&effect);
        let out = g.read(&target, 0, 0);
        let mut inside_dark = 0;
        for y in 0..48u32 {
            for x in 0..64u32 {
                let i = (y * 64 + x) as usize;
                let px = &out[4 * i..4 * i + 4];
                let inside = x >= scissor[0] && x < scissor[2] && y >= scissor[1] && y < scissor[3];
                if !inside {
                    assert_eq!(
                        ao[i], 255,
                        "{stage} {}: AO outside the scissor at ({x},{y})",
                        preset.name
                    );
                    assert_eq!(
                        px,
                        &[200, 100, 50, 77],
                        "{}: target outside the scissor at ({x},{y})",
                        preset.name
                    );
                } else {
                    // Multiply: colour × AO, alpha kept.
                    let want = (200.0 * ao[i] as f32 / 255.0).round();
                    assert!(
                        (px[0] as f32 - want).abs() <= 1.0,
                        "{}: multiply at ({x},{y}): {} vs {want}",
                        preset.name,
                        px[0]
                    );
                    assert_eq!(px[3], 77, "{}: alpha kept", preset.name);
                    inside_dark += (ao[i] < 250) as u32;
                }
            }
        }
        assert!(
            inside_dark > 0,
            "{}: the corner is occluded inside the scissor",
            preset.name
        );
    }
}

#[test]
fn opaque_composite_writes_the_ao() {
    let g = gpu();
    let input = inputs("stairs", [40, 30], wgpu::TextureFormat::R32Float);
    let target = assao_runtime::gpu::upload_texture(
        &g.device,
        &g.queue,
        "test_target",
        [40, 30],
        wgpu::TextureFormat::Rgba16Float,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        &[0u8; 40 * 30 * 8],
    );
    let view = target.create_view(&Default::default());
    let mut frame = input.frame(false);
    frame.composite = Some(Composite {
        target: &view,
        mode: CompositeMode::Opaque,
    });
    let preset = Preset::builtin_named("medium").unwrap();
    let mut effect = new_effect(EffectDesc::default());
    record(&mut effect, &preset, &preset.settings, &frame);
    let ao = ao_bytes(&effect);
    let out = g.read(&target, 0, 0);
    for (i, px) in out.chunks_exact(8).enumerate() {
        let r = f32::from(half::f16::from_le_bytes([px[0], px[1]]));
        let a = f32::from(half::f16::from_le_bytes([px[6], px[7]]));
        assert!(
            (r - ao[i] as f32 / 255.0).abs() < 2e-3,
            "pixel {i}: {r} vs {}",
            ao[i]
        );
        assert_eq!(a, 1.0);
    }
}

#[test]
fn f16_depth_storage_needs_r16float_storage() {
    // A device without adapter-specific format features cannot store R16Float: the effect says
    // so instead of failing validation later.
    let g = gpu();
    let (device, queue) = pollster::block_on(g.adapter.request_device(&Default::default()))
        .expect("a default device");
    assert!(!assao_runtime::supports_f16_storage(&device));
    let f16 = EffectDesc {
        depth_precision: DepthPrecision::F16,
        ..Default::default()
    };
    assert!(matches!(
        Effect::new(&device, &queue, f16),
        Err(assao_runtime::Error::F16Unsupported)
    ));
    // The fragment stage renders f16 targets without the feature.
    let fragment = EffectDesc {
        depth_precision: DepthPrecision::F16,
        stage: assao_model::Stage::Fragment,
        ..Default::default()
    };
    assert!(Effect::new(&device, &queue, fragment).is_ok());
    assert!(assao_runtime::supports_f16_storage(&g.device));
}

#[test]
fn f16_depth_storage_matches_f32_closely() {
    let g = gpu();
    if !assao_runtime::supports_f16_storage(&g.device) {
        panic!("the test adapter must support R16Float storage (lavapipe does)");
    }
    let input = inputs("pillars", [64, 40], wgpu::TextureFormat::R32Float);
    for preset in Preset::builtin() {
        let mut a = new_effect(EffectDesc::default());
        let mut b = new_effect(EffectDesc {
            depth_precision: DepthPrecision::F16,
            ..Default::default()
        });
        record(&mut a, &preset, &preset.settings, &input.frame(true));
        record(&mut b, &preset, &preset.settings, &input.frame(true));
        let (a, b) = (ao_bytes(&a), ao_bytes(&b));
        // f16 keeps 11 significant bits: depths move by up to 0.05 %, which the 0.9992 pull and
        // relative thresholds absorb (spec §8 item 1); allow a few steps on a few pixels.
        let far = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.abs_diff(**y) > 3)
            .count();
        assert!(
            far * 50 <= a.len(),
            "{}: {far} pixels differ by > 3 between f16 and f32",
            preset.name
        );
    }
}

/// The default bundle (`assao build`'s), written to a temporary directory (kept while the
/// first value lives).
fn default_bundle() -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let bundle_dir = dir.path().join("bundle");
    let inputs = assao_compiler::BundleInputs::builtin().unwrap();
    assao_compiler::Bundle::build(&inputs, &|| {})
        .unwrap()
        .write(&bundle_dir)
        .unwrap();
    (dir, bundle_dir)
}

#[test]
fn a_bundle_directory_gives_the_embedded_result() {
    let (_dir, bundle_dir) = default_bundle();
    let input = inputs("sky", [50, 30], wgpu::TextureFormat::R32Float);
    for (stage, preset) in Stage::ALL
        .iter()
        .flat_map(|&s| Preset::builtin().into_iter().map(move |p| (s, p)))
    {
        let mut embedded = new_effect(EffectDesc {
            stage,
            ..Default::default()
        });
        let mut loaded = new_effect(EffectDesc {
            shaders: ShaderSource::Bundle(bundle_dir.clone()),
            stage,
            ..Default::default()
        });
        record(
            &mut embedded,
            &preset,
            &preset.settings,
            &input.frame(false),
        );
        record(&mut loaded, &preset, &preset.settings, &input.frame(false));
        assert_eq!(
            ao_bytes(&embedded),
            ao_bytes(&loaded),
            "{stage} {}",
            preset.name
        );
    }
    // A custom preset is not embedded: the error says how to get it.
    let custom = Preset::parse(
        "custom",
        "custom.ron",
        r#"(base: "high", features: (depth_mips: false))"#,
    )
    .unwrap();
    let mut effect = new_effect(EffectDesc::default());
    let g = gpu();
    let mut enc = g.device.create_command_encoder(&Default::default());
    let err = effect
        .record(&mut enc, &custom, &custom.settings, &input.frame(false))
        .unwrap_err();
    assert!(matches!(err, Error::NotEmbedded { .. }), "{err}");
    assert!(err.to_string().contains("assao build"), "{err}");
}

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

fn resize_and_switch(stage: Stage, inputs: &[Inputs], presets: &[Preset]) {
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

fn pipelines_after_round0(presets: &[Preset], stage: Stage) -> usize {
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

#[test]
fn world_space_normals_through_the_matrix_equal_view_space_normals() {
    // A known rotation Q: supplying n_w = Qᵀ·n_v (8-bit) with world_to_view = Q must equal
    // supplying Q·n_w directly (column-vector convention); Qᵀ instead must not.
    let g = gpu();
    let scene = Scene::builtin_named("ball_on_floor").unwrap();
    let size = [48, 32];
    let render = scene.render(size, DepthConvention::default());
    let q = glam::Mat3::from_axis_angle(glam::Vec3::new(1.0, 2.0, 3.0).normalize(), 0.6);
    let world: Vec<[u8; 3]> = render
        .normals_view
        .iter()
        .map(|n| {
            let w = q.transpose() * glam::Vec3::from(*n);
            encode_normal_unorm8(w.to_array())
        })
        .collect();
    let view: Vec<u8> = world
        .iter()
        .map(|b| q * glam::Vec3::from(b.map(|v| v as f32 / 255.0 * 2.0 - 1.0)))
        .flat_map(|n| [n.x, n.y, n.z, 0.0])
        .flat_map(|v: f32| v.to_le_bytes())
        .collect();
    let world_tex = g.rgba8_texture(size, &world);
    let view_tex = assao_runtime::gpu::upload_texture(
        &g.device,
        &g.queue,
        "test_view_normals",
        size,
        wgpu::TextureFormat::Rgba32Float,
        wgpu::TextureUsages::TEXTURE_BINDING,
        &view,
    );
    let depth = g
        .r32_texture(size, &render.device_depth)
        .create_view(&Default::default());
    let world_view = world_tex.create_view(&Default::default());
    let view_view = view_tex.create_view(&Default::default());
    let preset = Preset::builtin_named("high").unwrap();
    let run = |normals: NormalsInput| {
        let mut effect = new_effect(EffectDesc::default());
        let frame = Frame {
            depth: &depth,
            normals: Some(normals),
            projection: render.projection,
            clip_depth: Default::default(),
            viewport: size,
            scissor: None,
            composite: None,
        };
        record(&mut effect, &preset, &preset.settings, &frame);
        ao_bytes(&effect)
    };
    let through_matrix = run(NormalsInput {
        world_to_view: Some(q),
        ..NormalsInput::new(&world_view)
    });
    let direct = run(NormalsInput {
        unpack_mul: 1.0,
        unpack_add: 0.0,
        ..NormalsInput::new(&view_view)
    });
    let differ = through_matrix
        .iter()
        .zip(&direct)
        .filter(|(a, b)| a.abs_diff(**b) > 1)
        .count();
    assert_eq!(differ, 0, "{differ} pixels differ");
    let transposed = run(NormalsInput {
        world_to_view: Some(q.transpose()),
        ..NormalsInput::new(&world_view)
    });
    let changed = transposed
        .iter()
        .zip(&direct)
        .filter(|(a, b)| a.abs_diff(**b) > 8)
        .count();
    assert!(
        changed > 10,
        "the transposed rotation must change the AO ({changed} pixels)"
    );
}

/// The error `record` returns for a frame it refuses, as text; inside error scopes, so a
/// refusal that wgpu's handler saw as well fails the test.
fn refused(effect: &mut Effect, preset: &Preset, settings: &Settings, frame: &Frame) -> String {
    let g = gpu();
    g.checked("a refused frame", || {
        let mut enc = g.device.create_command_encoder(&Default::default());
        effect
            .record(&mut enc, preset, settings, frame)
            .unwrap_err()
            .to_string()
    })
}

#[test]
fn bad_inputs_are_errors_that_name_the_problem() {
    let g = gpu();
    let input = inputs("sky", [32, 16], wgpu::TextureFormat::R32Float);
    let preset = Preset::builtin_named("low").unwrap();
    let mut effect = new_effect(EffectDesc::default());
    let mut try_record =
        |settings: &Settings, frame: &Frame| refused(&mut effect, &preset, settings, frame);
    let mut s = preset.settings;
    s.radius = f32::NAN;
    assert!(try_record(&s, &input.frame(false)).contains("radius"));
    let mut s = preset.settings;
    s.blur_pass_count = 7;
    let e = try_record(&s, &input.frame(false));
    assert!(e.contains("blur_pass_count") && e.contains("[0, 6]"), "{e}");
    let mut f = input.frame(false);
    f.viewport = [33, 16];
    assert!(try_record(&preset.settings, &f).contains("depth input"));
    let mut f = input.frame(false);
    f.projection = glam::camera::lh::proj::directx::orthographic(-1.0, 1.0, -1.0, 1.0, 0.1, 10.0);
    assert!(try_record(&preset.settings, &f).contains("orthographic"));
    let mut f = input.frame(true);
    f.normals = Some(NormalsInput {
        unpack_mul: f32::INFINITY,
        ..NormalsInput::new(&input.normals)
    });
    assert!(try_record(&preset.settings, &f).contains("unpack_mul"));
    let wrong = g
        .rgba8_texture([32, 16], &[[0, 0, 0]; 32 * 16])
        .create_view(&Default::default());
    let mut f = input.frame(false);
    f.depth = &wrong;
    assert!(try_record(&preset.settings, &f).contains("Rgba8Unorm"));
    let mut f = input.frame(false);
    f.scissor = Some([20, 10, 5, 12]);
    let e = try_record(&preset.settings, &f);
    assert!(e.contains("scissor") && e.contains("left > right"), "{e}");
}

/// What a caller can hand the runtime that wgpu itself would reject (an array view, a
/// multisampled composite target, a preset built in code with impossible features, a
/// viewport over the device's limit, a bundle module that does not compile) is an error
/// from `record`, never wgpu's uncaptured-error panic; and the effect still works after.
#[test]
fn inputs_wgpu_would_reject_are_errors_and_the_effect_recovers() {
    let g = gpu();
    let input = inputs("pillars", [32, 16], wgpu::TextureFormat::R32Float);
    let low = Preset::builtin_named("low").unwrap();
    let mut effect = new_effect(EffectDesc::default());
    let try_record = |effect: &mut Effect, preset: &Preset, frame: &Frame| {
        refused(effect, preset, &preset.settings, frame)
    };
    let mut adaptive_low = low.clone();
    adaptive_low.features |= assao_model::Features::ADAPTIVE;
    let e = try_record(&mut effect, &adaptive_low, &input.frame(false));
    assert!(e.contains("preset `low`") && e.contains("adaptive"), "{e}");
    let mut shrunk = low.clone();
    shrunk.radius_multiplier = f32::NAN;
    let e = try_record(&mut effect, &shrunk, &input.frame(false));
    assert!(e.contains("radius_multiplier"), "{e}");

    let array = input
        .depth
        .texture()
        .create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
    let mut f = input.frame(false);
    f.depth = &array;
    let e = try_record(&mut effect, &low, &f);
    assert!(e.contains("depth") && e.contains("wgpu rejected"), "{e}");

    let msaa = g.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("test_msaa_target"),
        size: wgpu::Extent3d {
            width: 32,
            height: 16,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 4,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let msaa_view = msaa.create_view(&Default::default());
    let e = try_record(&mut effect, &low, &input.composited(&msaa_view));
    assert!(
        e.contains("composite target") && e.contains("4 samples"),
        "{e}"
    );
    let small_target = assao_runtime::gpu::upload_texture(
        &g.device,
        &g.queue,
        "test_small_target",
        [16, 8],
        wgpu::TextureFormat::Rgba8Unorm,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
        &[0u8; 16 * 8 * 4],
    );
    let small_view = small_target.create_view(&Default::default());
    let e = try_record(&mut effect, &low, &input.composited(&small_view));
    assert!(
        e.contains("composite target") && e.contains("must cover the viewport"),
        "{e}"
    );

    // The usage a texture lacks is named: the composite target's RENDER_ATTACHMENT (the
    // normals input is sampled only), the depth's TEXTURE_BINDING.
    let e = try_record(&mut effect, &low, &input.composited(&input.normals));
    assert!(
        e.contains("composite target") && e.contains("needs RENDER_ATTACHMENT usage"),
        "{e}"
    );
    let unsampled_view = g
        .device
        .create_texture(&assao_runtime::gpu::texture_2d(
            "test_unsampled_depth",
            input.size,
            wgpu::TextureFormat::R32Float,
            wgpu::TextureUsages::COPY_SRC,
        ))
        .create_view(&Default::default());
    let mut f = input.frame(false);
    f.depth = &unsampled_view;
    let e = try_record(&mut effect, &low, &f);
    assert!(
        e.contains("depth") && e.contains("needs TEXTURE_BINDING usage"),
        "{e}"
    );

    // A device with wgpu's default limits (8192 a side) refuses a wider viewport up front.
    let (small_device, small_queue) =
        pollster::block_on(g.adapter.request_device(&wgpu::DeviceDescriptor {
            required_limits: wgpu::Limits::default(),
            ..Default::default()
        }))
        .unwrap();
    let mut small = Effect::new(&small_device, &small_queue, EffectDesc::default()).unwrap();
    let mut f = input.frame(false);
    f.viewport = [9000, 16];
    let mut enc = small_device.create_command_encoder(&Default::default());
    let e = small
        .record(&mut enc, &low, &low.settings, &f)
        .unwrap_err()
        .to_string();
    assert!(e.contains("max_texture_dimension_2d of 8192"), "{e}");

    // After all that, the same effect renders what a fresh one does.
    record(&mut effect, &low, &low.settings, &input.frame(false));
    let mut fresh = new_effect(EffectDesc::default());
    record(&mut fresh, &low, &low.settings, &input.frame(false));
    assert_eq!(ao_bytes(&effect), ao_bytes(&fresh));

    // A bundle whose module does not compile.
    let (_dir, bundle_dir) = default_bundle();
    for entry in std::fs::read_dir(bundle_dir.join("modules")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "wgsl") {
            let text = std::fs::read_to_string(&path).unwrap();
            std::fs::write(&path, format!("{text}\ngarbage\n")).unwrap();
        }
    }
    let mut broken = new_effect(EffectDesc {
        shaders: ShaderSource::Bundle(bundle_dir),
        ..Default::default()
    });
    let e = try_record(&mut broken, &low, &input.frame(false));
    assert!(
        e.contains("shader module") && e.contains("wgpu rejected"),
        "{e}"
    );
}

#[test]
fn gl_style_projection_matches_its_zero_to_one_equivalent() {
    // The same depth buffer described by an OpenGL [-1, 1] matrix (with ClipDepth::
    // NegativeOneToOne) and by the D3D [0, 1] matrix gives the same AO.
    let g = gpu();
    let size = [40, 30];
    let (near, far, fov) = (0.1f32, 100.0f32, 1.0f32);
    let aspect = 40.0 / 30.0;
    let d3d = glam::camera::lh::proj::directx::perspective(fov, aspect, near, far);
    let gl = glam::camera::lh::proj::opengl::perspective(fov, aspect, near, far);
    // A tilted plane: view z = 3 + y_ndc.
    let depth: Vec<f32> = (0..size[0] * size[1])
        .map(|i| {
            let y = 1.0 - 2.0 * ((i / size[0]) as f32 + 0.5) / size[1] as f32;
            let z = 3.0 + y;
            let c = d3d * glam::Vec4::new(0.0, 0.0, z, 1.0);
            c.z / c.w
        })
        .collect();
    let view = g.r32_texture(size, &depth).create_view(&Default::default());
    let preset = Preset::builtin_named("medium").unwrap();
    let mut out = Vec::new();
    for (m, clip) in [
        (d3d, assao_runtime::ClipDepth::ZeroToOne),
        (gl, assao_runtime::ClipDepth::NegativeOneToOne),
    ] {
        let mut effect = new_effect(EffectDesc::default());
        let frame = Frame {
            depth: &view,
            normals: None,
            projection: m,
            clip_depth: clip,
            viewport: size,
            scissor: None,
            composite: None,
        };
        record(&mut effect, &preset, &preset.settings, &frame);
        out.push(ao_bytes(&effect));
    }
    let differ = out[0]
        .iter()
        .zip(&out[1])
        .filter(|(a, b)| a.abs_diff(**b) > 1)
        .count();
    assert_eq!(differ, 0);
}

#[test]
fn reading_back_a_texture_without_one_copyable_aspect_is_an_error() {
    // Depth24PlusStencil8 has no single aspect to copy; the read-back names the format instead
    // of panicking.
    let g = gpu();
    let texture = g.device.create_texture(&assao_runtime::gpu::texture_2d(
        "depth_stencil",
        [4, 4],
        wgpu::TextureFormat::Depth24PlusStencil8,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
    ));
    let err = assao_runtime::gpu::read_texture(&g.device, &g.queue, &texture, 0, 0)
        .expect_err("no single copyable aspect");
    let message = err.to_string();
    assert!(
        message.contains("read-back") && message.contains("Depth24PlusStencil8"),
        "{message}"
    );
}
