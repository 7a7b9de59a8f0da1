//! The ASSAO permutation compiler: handlebars templates → WGSL (with a source map) → naga
//! validation → SPIR-V (+ disassembly), GLSL 4.50 / ES 3.10, HLSL SM 5.1 / 6.0, MSL 2.1 and
//! normalised WGSL; reflection; bundle writing and checking. It never touches a GPU.
//!
//! ```
//! use assao_compiler::{compile, TemplateSet, Target};
//! use assao_model::{DepthPrecision, NormalSource, Pass, Preset};
//! let templates = TemplateSet::embedded().unwrap();
//! let perm = Preset::builtin_named("medium").unwrap()
//!     .permutation(NormalSource::Supplied, DepthPrecision::F32);
//! let module = compile(&templates, &perm.key(Pass::Generate).unwrap().project()).unwrap();
//! assert!(module.outputs.contains_key(&Target::Spirv));
//! ```
//!
//! Invariants:
//! - Templates emit WGSL only; every target difference is a naga option in [`targets`].
//! - Every WGSL error names the template file and line that produced the offending line.
//! - Once a module validates, emitting a target returns an error, never panics.
//! - Output depends only on the templates, the presets and this crate's version: no time,
//!   path, host or hash-map order reaches a file.

pub mod bundle;
mod compile;
pub mod cost;
pub mod document;
mod entries;
mod error;
pub mod files;
pub mod reflect;
mod schedule;
pub mod targets;

pub use assao_templates::Context;
pub use assao_templates::{TemplateSet, TEMPLATE_FILES};
pub use bundle::{Bundle, BundleInputs};
pub use compile::{compile, generator, parse_and_validate, render, CompiledModule};
pub use error::Error;
pub use targets::{Emitted, EntryPoint, GlName, ShaderStage, Target};
