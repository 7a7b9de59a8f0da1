//! Inputs the effect refuses: errors that name the problem, wgpu never panicking, and the
//! effect recovering after them.

use super::*;

/// The error `record` returns for a frame it refuses, as text; inside error scopes, so a
/// refusal that wgpu's handler saw as well fails the test.
pub(crate) fn refused(
    effect: &mut Effect,
    preset: &Preset,
    settings: &Settings,
    frame: &Frame,
) -> String {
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
