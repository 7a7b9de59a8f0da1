//! How an engine calls the runtime: rasterise a frame (depth + lit colour) the engine's own
//! way, then record ASSAO into the same command encoder, multiplied into the colour target.
//!
//! ```text
//! cargo run --release -p assao-runtime --example engine -- [out.png] [preset]
//! ```
//! The engine here uses a right-handed view, reversed Z and an infinite far plane, and lets the
//! effect reconstruct normals from depth.

use assao_runtime::{gpu, Composite, CompositeMode, Effect, EffectDesc, Frame, Preset};
use glam::{Mat4, Vec3};

const SIZE: [u32; 2] = [640, 360];

/// The engine's scene shader: per-vertex colour, depth written by the rasteriser.
const SCENE: &str = r#"
struct Vertex { @location(0) position: vec3<f32>, @location(1) colour: vec3<f32> }
struct Out { @builtin(position) clip: vec4<f32>, @location(0) colour: vec3<f32> }
@group(0) @binding(0) var<uniform> view_projection: mat4x4<f32>;
@vertex fn vs(v: Vertex) -> Out {
    return Out(view_projection * vec4<f32>(v.position, 1.0), v.colour);
}
@fragment fn fs(o: Out) -> @location(0) vec4<f32> { return vec4<f32>(o.colour, 1.0); }
"#;

/// A floor and three boxes, as triangles with a flat, light-dependent colour per face.
fn geometry() -> Vec<[f32; 6]> {
    let light = Vec3::new(0.4, 1.0, 0.6).normalize();
    let mut out = Vec::new();
    let mut quad = |corners: [Vec3; 4], albedo: Vec3| {
        let n = (corners[1] - corners[0])
            .cross(corners[2] - corners[0])
            .normalize();
        let c = albedo * (0.35 + 0.65 * n.dot(light).max(0.0));
        for i in [0, 1, 2, 0, 2, 3] {
            let p = corners[i];
            out.push([p.x, p.y, p.z, c.x, c.y, c.z]);
        }
    };
    let s = 20.0;
    quad(
        [
            Vec3::new(-s, 0.0, s),
            Vec3::new(s, 0.0, s),
            Vec3::new(s, 0.0, -s),
            Vec3::new(-s, 0.0, -s),
        ],
        Vec3::new(0.8, 0.8, 0.75),
    );
    for (centre, half) in [
        (Vec3::new(0.0, 0.5, 0.0), Vec3::splat(0.5)),
        (Vec3::new(1.4, 0.3, 0.6), Vec3::new(0.3, 0.3, 0.6)),
        (Vec3::new(-1.2, 1.0, -0.8), Vec3::new(0.25, 1.0, 0.25)),
    ] {
        let c = |x: f32, y: f32, z: f32| centre + half * Vec3::new(x, y, z);
        let albedo = Vec3::new(0.7, 0.75, 0.9);
        quad(
            [
                c(-1., -1., 1.),
                c(1., -1., 1.),
                c(1., 1., 1.),
                c(-1., 1., 1.),
            ],
            albedo,
        );
        quad(
            [
                c(1., -1., -1.),
                c(-1., -1., -1.),
                c(-1., 1., -1.),
                c(1., 1., -1.),
            ],
            albedo,
        );
        quad(
            [
                c(1., -1., 1.),
                c(1., -1., -1.),
                c(1., 1., -1.),
                c(1., 1., 1.),
            ],
            albedo,
        );
        quad(
            [
                c(-1., -1., -1.),
                c(-1., -1., 1.),
                c(-1., 1., 1.),
                c(-1., 1., -1.),
            ],
            albedo,
        );
        quad(
            [
                c(-1., 1., 1.),
                c(1., 1., 1.),
                c(1., 1., -1.),
                c(-1., 1., -1.),
            ],
            albedo,
        );
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out_path = args.next().unwrap_or_else(|| "engine-example.png".into());
    let preset_name = args.next().unwrap_or_else(|| "high".into());
    let (adapter, device, queue) = gpu::request_device()?;
    println!("adapter: {}", gpu::summary(&adapter));

    // --- The engine's own frame: a depth buffer and a colour target. ---
    let target =
        |label, format, usage| device.create_texture(&gpu::texture_2d(label, SIZE, format, usage));
    let depth = target(
        "engine_depth",
        wgpu::TextureFormat::Depth32Float,
        // TEXTURE_BINDING: ASSAO reads the depth buffer.
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
    );
    let colour = target(
        "engine_colour",
        wgpu::TextureFormat::Rgba8Unorm,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let depth_view = depth.create_view(&Default::default());
    let colour_view = colour.create_view(&Default::default());

    let aspect = SIZE[0] as f32 / SIZE[1] as f32;
    let projection = glam::camera::rh::proj::directx::perspective_infinite_reverse(
        55f32.to_radians(),
        aspect,
        0.1,
    );
    let view: Mat4 = glam::camera::rh::view::look_at_mat4(
        Vec3::new(2.8, 2.2, 4.2),
        Vec3::new(0.0, 0.5, 0.0),
        Vec3::Y,
    );
    let view_projection = projection * view;

    use wgpu::util::DeviceExt;
    let vertices: Vec<f32> = geometry().into_iter().flatten().collect();
    let vertex_bytes: Vec<u8> = vertices.iter().flat_map(|v| v.to_le_bytes()).collect();
    let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("engine_vertices"),
        contents: &vertex_bytes,
        usage: wgpu::BufferUsages::VERTEX,
    });
    let matrix_bytes: Vec<u8> = view_projection
        .to_cols_array()
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let uniforms = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("engine_view_projection"),
        contents: &matrix_bytes,
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("engine_scene"),
        source: wgpu::ShaderSource::Wgsl(SCENE.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("engine_scene"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 24,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
            })],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            // Reversed Z: nearer is larger.
            depth_compare: Some(wgpu::CompareFunction::Greater),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let scene_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("engine_scene"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniforms.as_entire_binding(),
        }],
    });

    // --- Created once, at load time. ---
    let mut effect = Effect::new(&device, &queue, EffectDesc::default())?;
    let preset = Preset::builtin_named(&preset_name).ok_or("unknown preset")?;
    let mut settings = preset.settings;
    settings.radius = 0.8;

    // --- Every frame: the engine's passes, then ASSAO into the same encoder. ---
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("engine_frame"),
    });
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("engine_scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &colour_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 0.55,
                        g: 0.7,
                        b: 0.9,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &scene_group, &[]);
        pass.set_vertex_buffer(0, vertex_buffer.slice(..));
        pass.draw(0..(vertices.len() / 6) as u32, 0..1);
    }
    effect.record(
        &mut encoder,
        &preset,
        &settings,
        &Frame {
            depth: &depth_view,
            normals: None,
            projection,
            clip_depth: Default::default(),
            viewport: SIZE,
            scissor: None,
            composite: Some(Composite {
                target: &colour_view,
                mode: CompositeMode::Multiply,
            }),
        },
    )?;
    queue.submit([encoder.finish()]);

    let pixels = gpu::read_texture(&device, &queue, &colour, 0, 0)?;
    image::RgbaImage::from_raw(SIZE[0], SIZE[1], pixels)
        .ok_or("image size")?
        .save(&out_path)?;
    println!(
        "wrote {out_path}: the engine's frame with {} ASSAO multiplied in ({} KiB of effect memory)",
        preset.name,
        effect.allocated_bytes() / 1024
    );
    Ok(())
}
