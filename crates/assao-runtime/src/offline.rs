//! One-shot processing of CPU-side buffers (depth and normals read from files, analytic
//! scenes): upload, run the effect, read the AO back. For tools and tests, not for engines.

use crate::{gpu, Effect, EffectDesc, Error, Frame, NormalsInput};
use assao_model::uniforms::ClipDepth;
use assao_model::{Preset, Settings};

/// CPU-side inputs of one frame.
pub struct OfflineInput<'a> {
    /// Device depth, row-major, top row first, `size[0] * size[1]` values.
    pub depth: &'a [f32],
    pub size: [u32; 2],
    /// Encoded normals (same layout), decoded by `normals_unpack`; `None` = reconstruct.
    pub normals: Option<&'a [[f32; 3]]>,
    pub normals_unpack: [f32; 2],
    pub normals_world_to_view: Option<glam::Mat3>,
    pub projection: glam::Mat4,
    pub clip_depth: ClipDepth,
    pub scissor: Option<[u32; 4]>,
}

/// Runs one frame and returns the AO (one byte per pixel, row-major).
pub fn run(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    effect: &mut Effect,
    input: &OfflineInput,
    preset: &Preset,
    settings: &Settings,
) -> Result<Vec<u8>, Error> {
    let pixels = input.size[0] as usize * input.size[1] as usize;
    let lengths = [
        ("depth", Some(input.depth.len())),
        ("normals", input.normals.map(|n| n.len())),
    ];
    for (what, got) in lengths {
        if let Some(got) = got.filter(|&n| n != pixels) {
            return Err(Error::BufferLength {
                what,
                size: input.size,
                expected: pixels,
                got,
            });
        }
    }
    crate::check_viewport(device, input.size)?;
    let depth = gpu::upload_depth(
        device,
        queue,
        "assao_offline_depth",
        input.size,
        input.depth,
    );
    let depth_view = depth.create_view(&Default::default());
    let normals = input
        .normals
        .map(|n| gpu::upload_normals_f32(device, queue, "assao_offline_normals", input.size, n));
    let normals_view = normals.as_ref().map(|t| t.create_view(&Default::default()));
    let frame = Frame {
        depth: &depth_view,
        normals: normals_view.as_ref().map(|view| NormalsInput {
            view,
            unpack_mul: input.normals_unpack[0],
            unpack_add: input.normals_unpack[1],
            world_to_view: input.normals_world_to_view,
        }),
        projection: input.projection,
        clip_depth: input.clip_depth,
        viewport: input.size,
        scissor: input.scissor,
        composite: None,
    };
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("assao_offline"),
    });
    effect.record(&mut encoder, preset, settings, &frame)?;
    queue.submit([encoder.finish()]);
    let output = effect.output().expect("recorded a frame");
    let rgba = gpu::read_texture(device, queue, output, 0, 0)?;
    Ok(rgba.chunks_exact(4).map(|c| c[0]).collect())
}

/// A new effect with default options (f32 depth storage, embedded shaders).
pub fn effect(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Effect, Error> {
    Effect::new(device, queue, EffectDesc::default())
}
