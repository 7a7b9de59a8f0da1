//! The ASSAO runtime on wgpu 30: an [`Effect`] created from a device selects the permutation
//! from the preset and the frame's inputs, creates each pipeline once per pass key, owns the
//! intermediate textures, and records every pass into the caller's command encoder.
//!
//! ```no_run
//! # fn demo(device: &wgpu::Device, queue: &wgpu::Queue, depth: &wgpu::TextureView) -> Result<(), assao_runtime::Error> {
//! use assao_runtime::{Effect, EffectDesc, Frame, Preset, Settings};
//! let mut effect = Effect::new(device, queue, EffectDesc::default())?;
//! let preset = Preset::builtin_named("high").unwrap();
//! let frame = Frame {
//!     depth,
//!     normals: None, // reconstructed from depth
//!     projection: glam::camera::rh::proj::directx::perspective(1.0, 16.0 / 9.0, 0.1, 100.0),
//!     clip_depth: Default::default(),
//!     viewport: [1920, 1080],
//!     scissor: None,
//!     composite: None,
//! };
//! let mut encoder = device.create_command_encoder(&Default::default());
//! effect.record(&mut encoder, &preset, &preset.settings, &frame)?;
//! queue.submit([encoder.finish()]);
//! let ao = effect.output().unwrap(); // rgba8unorm, R = AO
//! # Ok(()) }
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
