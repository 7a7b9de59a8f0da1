//! The ASSAO runtime on wgpu 30: an [`Effect`] created from a device selects the permutation
//! from the preset and the frame's inputs, creates each pipeline once per pass key, owns the
//! intermediate textures, and records every pass into the caller's command encoder.
//!
//! A whole frame, from a device to the AO read back (this runs as a test, on lavapipe in CI):
//!
//! ```
//! use assao_runtime::{gpu, Effect, EffectDesc, Frame, Preset};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Any adapter (`WGPU_BACKEND` and `WGPU_ADAPTER_NAME` choose one).
//! let (_adapter, device, queue) = gpu::request_device()?;
//!
//! // The engine's depth buffer and projection: a camera (left-handed, [0, 1] clip depth,
//! // 1 radian vertical field of view) looking into a vertical 90° crease 5 units away, two
//! // walls meeting at the centre column; 64x36 pixels of R32Float device depth.
//! let (w, h) = (64, 36);
//! let aspect = w as f32 / h as f32;
//! let projection = glam::camera::lh::proj::directx::perspective(1.0, aspect, 0.1, 100.0);
//! let tan_x = 0.5f32.tan() * aspect;
//! let depth_of_column = |x: u32| {
//!     // The pixel's ray (dx, dy, 1) meets the wall z = 5 - |x_view| at z = 5 / (1 + |dx|).
//!     let dx = ((x as f32 + 0.5) / w as f32 * 2.0 - 1.0) * tan_x;
//!     let z = 5.0 / (1.0 + dx.abs());
//!     projection.project_point3(glam::Vec3::new(0.0, 0.0, z)).z
//! };
//! let texels: Vec<u8> = (0..w * h)
//!     .flat_map(|i| depth_of_column(i % w).to_le_bytes())
//!     .collect();
//! let depth = gpu::upload_texture(
//!     &device,
//!     &queue,
//!     "depth",
//!     [w, h],
//!     wgpu::TextureFormat::R32Float,
//!     wgpu::TextureUsages::TEXTURE_BINDING,
//!     &texels,
//! );
//! let depth = depth.create_view(&Default::default());
//!
//! // The effect: pipelines and textures are made on the first frame and kept.
//! let mut effect = Effect::new(&device, &queue, EffectDesc::default())?;
//! let preset = Preset::builtin_named("high").expect("a built-in preset");
//! let frame = Frame {
//!     depth: &depth,
//!     normals: None, // reconstructed from depth
//!     projection,
//!     clip_depth: Default::default(),
//!     viewport: [w, h],
//!     scissor: None,
//!     composite: None, // or multiply the AO into a colour target
//! };
//! let mut encoder = device.create_command_encoder(&Default::default());
//! effect.record(&mut encoder, &preset, &preset.settings, &frame)?;
//! queue.submit([encoder.finish()]);
//!
//! // The AO: rgba8unorm, R = G = B = AO: dark in the crease, open on the walls away from it.
//! let output = effect.output().expect("a frame was recorded");
//! let ao = gpu::read_texture(&device, &queue, output, 0, 0)?;
//! let at = |x: u32, y: u32| ao[4 * (y * w + x) as usize];
//! assert!(at(w / 2, h / 2) < 128, "the crease is occluded");
//! assert!(at(8, h / 2) > 250 && at(w - 8, h / 2) > 250, "the walls away from it are not");
//! # Ok(())
//! # }
//! ```
//!
//! Invariants:
//! - Bind group layouts, formats and dispatch sizes come from `assao_model`'s tables; nothing
//!   here restates a binding index or a workgroup size.
//! - A pipeline is created once per pass key; textures only when the viewport size, the depth
//!   storage, the normal source or the adaptive path change; bind groups only when those, the
//!   caller's views, the scissor or the blur count change. A steady frame creates no GPU object
//!   and the runtime's own code allocates no memory; the constants are uploaded only when their
//!   bytes differ from the last upload.
//! - Every texture, buffer, pipeline and bind group has an `assao_` label; with
//!   `EffectDesc::debug_groups` (debug builds' default) every step runs in a debug group and
//!   the passes are labelled too (a step's own pass by its `assao_` name, the compute pass
//!   that holds several dispatches `assao`); without them passes carry no label, which would
//!   cost two heap allocations a frame.
//! - No handlebars at run time: WGSL is embedded by the build script or read from a bundle.

mod composite;
mod effect;
mod error;
pub mod gpu;
pub mod offline;
mod pipelines;
mod resources;
pub mod shaders;

pub use assao_model::uniforms::ClipDepth;
pub use assao_model::{DepthPrecision, NormalSource, Pass, Permutation, Preset, Quality, Settings};
pub use composite::{Composite, CompositeMode};
pub use effect::{
    check_viewport, select, supports_f16_storage, Effect, EffectDesc, Frame, Intermediates,
    NormalsInput, StepInfo, Timestamps, Work, Written,
};
pub use error::Error;
pub use shaders::ShaderSource;
