//! Bundles: every module reachable from a set of presets, all targets, and a RON manifest
//! (`manifest.ron`) that says how to bind and dispatch each module. Built from an engine
//! manifest ([`BundleInputs::from_engine_manifest`]), a bundle holds only the permutations and
//! targets that engine reaches, and its manifest's `engine` entry says what was left out and why.
//!
//! Layout of a bundle directory:
//! - `manifest.ron`: see [`Manifest`];
//! - `manifest.json`: the same manifest as JSON, for web pages;
//! - `REFLECTION.md`: the manifest as a human-readable document (objects, uniform layout, pass
//!   order, and per module its bindings in every target, render targets, reads and writes);
//! - `modules/<slug>.<ext>`: one file per module and target
//!   ([`Target::extension`](crate::Target::extension)).
//!
//! Content hashes are SHA-256. A module's hash covers, for each emitted target in
//! [`Target::ALL`](crate::Target::ALL) order: the target name, a NUL byte, the file length as 8 little-endian
//! bytes, and the file bytes. The inputs hash covers the generator string, then each template
//! (by file name) and each preset (by file name) in sorted order, each as name, NUL, length,
//! bytes; with an engine manifest, then the manifest (by file name) the same way.

mod build;
mod inputs;
mod write;

pub use assao_manifest::{
    Access, Area, Bind, ConstantsLayout, EngineEntry, FieldEntry, FramePlan, Manifest, ModuleEntry,
    PermutationEntry, PresetEntry, RenderTargetEntry, StagePlan, StepEntry, TargetEntry, Work,
    FORMAT, FORMAT_VERSION, MANIFEST, MANIFEST_JSON, MODULES_DIR,
};
pub use build::compile_all;
pub use inputs::{api_stage, api_targets, BundleInputs};
pub(crate) use inputs::{hash_entry, hex};

use std::collections::BTreeMap;

/// A built bundle, in memory.
pub struct Bundle {
    pub manifest: Manifest,
    /// Path inside the bundle → contents, including `manifest.ron`.
    pub files: BTreeMap<String, Vec<u8>>,
}
