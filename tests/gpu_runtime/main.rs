//! The runtime's contract on a real wgpu device (lavapipe in CI): input formats, the scissor,
//! composites, f16 storage, bundle loading, caching across resizes and preset switches, and
//! errors for bad inputs. Every GPU call runs inside validation error scopes.
//!
//! The caching tests are in `caching.rs`, the refused inputs in `errors.rs`.
mod caching;
#[path = "../common/mod.rs"]
mod common;
mod errors;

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
