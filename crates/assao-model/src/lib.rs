//! The ASSAO model: presets, feature flags, typed permutation keys, settings, kernel constants,
//! the uniform layout and the binding table. No IO, no naga, no wgpu.
//!
//! ```
//! use assao_model::{DepthPrecision, NormalSource, Pass, Preset};
//! let high = Preset::builtin_named("high").unwrap();
//! let perm = high.permutation(NormalSource::Supplied, DepthPrecision::F32);
//! let key = perm.key(Pass::Generate).unwrap();
//! assert_eq!(key.project().slug(), "generate.high.mips-halo-dedge-nedge-detail.supplied.any");
//! ```
//!
//! Invariants:
//! - Every axis value has one stable name, and every slug parses back to the same key.
//! - An invalid combination of features cannot be built into a [`Permutation`].
//! - Binding indices, formats, workgroup sizes, dispatch extents and the uniform layout exist
//!   only here ([`bindings`], [`Pass::dispatch`], [`constants`]); templates and runtime derive
//!   from them.

mod axes;
pub mod bindings;
pub mod constants;
mod engine;
mod features;
pub mod kernel;
mod key;
pub mod locate;
pub mod objects;
mod pass;
mod preset;
mod schedule;
pub mod settings;
pub mod uniforms;

pub use axes::{DepthPrecision, NormalSource, Quality, Stage};
pub use engine::{
    Api, Capabilities, ClipRange, DepthConvention, DepthFormat, DepthInput, DepthZ, EngineError,
    EngineManifest, FarPlane, Handedness, NormalEncoding, NormalSpace, NormalsUse, PresetFile,
    Reason,
};
pub use features::Features;
pub use key::{Key, KeyError, PassKey, Permutation};
pub use pass::{
    module_dispatch, Dispatch, Extent, Layers, Pass, Reads, COMPUTE_ENTRY, FRAGMENT_ENTRY, QUAD,
    VERTEX_ENTRY,
};
pub use preset::{Preset, PresetError, PresetFieldError, BUILTIN_SOURCES};
pub use schedule::{AoArray, FrameStep, ImportanceMap};
pub use settings::{SettingError, SettingSpec, Settings};
