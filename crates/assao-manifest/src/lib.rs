//! The bundle manifest: `manifest.ron` as one owned type, [`Manifest`], that the compiler
//! writes ([`Manifest::to_text`]) and every reader parses ([`Manifest::parse`],
//! [`Manifest::read_dir`]): the runtime-free hosts, `assao diff`, engine integrations. It
//! depends on `assao-model` for the vocabulary (passes, binding kinds, formats, settings) and
//! on nothing that touches a GPU or a shader compiler.
//!
//! ```no_run
//! let manifest = assao_manifest::Manifest::read_dir("bundle".as_ref())?;
//! let high = manifest.presets.iter().find(|p| p.name == "high").unwrap();
//! let perm = &high.permutations[0];
//! let compute = perm.stages.iter().find(|s| s.stage == assao_manifest::Stage::Compute).unwrap();
//! for step in &compute.frame(high.settings.blur_pass_count).unwrap().steps {
//!     let module = manifest.module(&step.module).unwrap();
//!     println!("{} with {} bindings: {:?}", module.slug, step.binds.len(), step.work);
//! }
//! # Ok::<(), assao_manifest::ManifestError>(())
//! ```
//!
//! Invariants:
//! - What [`Manifest::to_text`] writes, [`Manifest::parse`] reads back to an equal value.
//! - A manifest of another format, or of a format version this crate was not built for, is
//!   refused before anything else is read, with the version found and the one understood.
//! - Every error names the file, line, column and (where there is one) the field.

mod target;
mod types;

pub use assao_model::bindings::{BindingKind, Resource, StorageFormat, TargetLayer, TextureDim};
pub use assao_model::objects::{FormatRule, Init, Mips, ObjectKind, ObjectSize, Owner};
pub use assao_model::{
    Api, Capabilities, DepthInput, DepthPrecision, Dispatch, Extent, Features, Layers,
    NormalSource, NormalsUse, Pass, Quality, Reason, Settings, Stage,
};
pub use target::{EntryPoint, GlName, ShaderStage, Target};
pub use types::*;

use assao_model::locate::{without_bom, SpanIndex};
use std::path::Path;

/// The manifest's `format` value; a directory whose manifest has it is a bundle.
pub const FORMAT: &str = "assao-bundle";
/// The manifest structure this crate reads and writes; bumped when it changes.
pub const FORMAT_VERSION: u32 = 4;
/// The manifest file name inside a bundle.
pub const MANIFEST: &str = "manifest.ron";
/// The same manifest as JSON ([`Manifest::to_json`]), for hosts without a RON parser (a web
/// page); `manifest.ron` stays the source readers of this crate parse.
pub const MANIFEST_JSON: &str = "manifest.json";
/// The folder holding the module files.
pub const MODULES_DIR: &str = "modules";

/// A manifest that could not be read, with where.
pub type ManifestError = assao_model::locate::LocatedError;

/// The two fields read before the rest, so that a manifest of another version is refused
/// with its version rather than with the first field this crate does not know.
#[derive(serde::Deserialize)]
struct Header {
    #[serde(default)]
    format: Option<String>,
    #[serde(default)]
    format_version: Option<u32>,
}

impl Manifest {
    /// Parses a manifest's text; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Manifest, ManifestError> {
        let text = without_bom(text);
        let index = SpanIndex::scan(text);
        let at = |field: &str, message: String| index.at(file, field, message);
        let header: Header = assao_model::locate::parse_ron(file, text)?;
        match header.format.as_deref() {
            Some(FORMAT) => {}
            Some(other) => {
                return Err(at(
                    "format",
                    format!("`{other}` is not an ASSAO bundle manifest (format `{FORMAT}`)"),
                ))
            }
            None => {
                return Err(at(
                    "format",
                    format!("missing: not an ASSAO bundle manifest (format `{FORMAT}`)"),
                ))
            }
        }
        match header.format_version {
            Some(FORMAT_VERSION) => {}
            Some(v) => {
                let advice = if v > FORMAT_VERSION {
                    "a newer toolkit wrote it: read it with that version"
                } else {
                    "an older toolkit wrote it: rebuild the bundle with `assao build`"
                };
                return Err(at(
                    "format_version",
                    format!("version {v}, but this reader understands version {FORMAT_VERSION} only ({advice})"),
                ));
            }
            None => return Err(at("format_version", "missing".into())),
        }
        ron::from_str(text).map_err(|e| index.located(file, &e))
    }

    /// Reads `dir/manifest.ron`.
    pub fn read_dir(dir: &Path) -> Result<Manifest, ManifestError> {
        let path = dir.join(MANIFEST);
        let name = path.display().to_string();
        let text = std::fs::read_to_string(&path)
            .map_err(|e| ManifestError::new(&name, (0, 0), None, format!("cannot read: {e}")))?;
        Manifest::parse(&name, &text)
    }

    /// The canonical text: pretty RON, steps and bindings one a line, ending in a newline.
    pub fn to_text(&self) -> String {
        let config = ron::ser::PrettyConfig::new().depth_limit(DEPTH_LIMIT);
        let text = ron::ser::to_string_pretty(self, config)
            .expect("a manifest has no maps with non-string keys and no non-finite floats");
        format!("{text}\n")
    }

    /// The same value as JSON (serde's default representation: an enum variant with data as
    /// `{"Variant": ...}`, `None` as `null`), on one line ending in a newline.
    pub fn to_json(&self) -> String {
        let text = serde_json::to_string(self)
            .expect("a manifest has no maps with non-string keys and no non-finite floats");
        format!("{text}\n")
    }

    /// The module whose slug is `slug`.
    pub fn module(&self, slug: &str) -> Option<&ModuleEntry> {
        self.modules.iter().find(|m| m.slug == slug)
    }

    /// The object named `name`.
    pub fn object(&self, name: &str) -> Option<&ObjectEntry> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// The preset named `name`.
    pub fn preset(&self, name: &str) -> Option<&PresetEntry> {
        self.presets.iter().find(|p| p.name == name)
    }

    /// The permutation and frame a host runs: `preset` with `normals` and `depth`, in `stage`,
    /// for a `blur_pass_count` setting; the error says which of them the bundle lacks.
    pub fn frame(
        &self,
        preset: &str,
        normals: NormalSource,
        depth: DepthPrecision,
        stage: Stage,
        blur_pass_count: u32,
    ) -> Result<(&PermutationEntry, &FramePlan), String> {
        let p = self
            .preset(preset)
            .ok_or_else(|| format!("preset `{preset}`"))?;
        let perm = p
            .permutations
            .iter()
            .find(|p| p.normals == normals && p.depth == depth)
            .ok_or_else(|| {
                format!("permutation of `{preset}` with {normals} normals and {depth} depth")
            })?;
        let frame = perm
            .stage(stage)
            .and_then(|s| s.frame(blur_pass_count))
            .ok_or_else(|| {
                format!(
                    "{stage} frame of `{}` for {blur_pass_count} blur passes",
                    perm.slug
                )
            })?;
        Ok((perm, frame))
    }

    /// Whether a frame's inputs have the sizes a host needs: depth (and supplied normals) of
    /// `viewport` texels, a uniform buffer of the layout's size; the error says what is
    /// expected.
    pub fn check_inputs(
        &self,
        viewport: [u32; 2],
        depth_texels: usize,
        normals_texels: Option<usize>,
        constants_bytes: usize,
    ) -> Result<(), String> {
        let [w, h] = viewport;
        let texels = w as usize * h as usize;
        if depth_texels != texels || normals_texels.is_some_and(|n| n != texels) {
            return Err(format!("inputs of {w}x{h} texels"));
        }
        if constants_bytes != self.constants.size as usize {
            return Err(format!(
                "constants of {} bytes (got {constants_bytes})",
                self.constants.size
            ));
        }
        Ok(())
    }
}

impl ConstantsLayout {
    /// The `vec2<u32>` field `name` of a uniform buffer's `bytes` laid out as this says.
    pub fn read_uvec2(&self, bytes: &[u8], name: &str) -> Option<[u32; 2]> {
        let f = self.field(name)?;
        let at = f.offset as usize;
        let word = |i: usize| {
            let b = bytes.get(at + 4 * i..at + 4 * i + 4)?;
            Some(u32::from_le_bytes(b.try_into().ok()?))
        };
        (f.wgsl_type == "vec2<u32>").then_some([word(0)?, word(1)?])
    }
}

impl ModuleEntry {
    /// The path inside the bundle of this module's `target` file, and its entry points; the
    /// error says why there is none (no such target, or the reason it was skipped).
    pub fn file(&self, target: Target) -> Result<(&str, &[EntryPoint]), String> {
        let entry = self
            .target(target)
            .ok_or_else(|| format!("no {} target in module `{}`", target.name(), self.slug))?;
        match &entry.file {
            Some(file) => Ok((file, &entry.entry_points)),
            None => Err(format!(
                "module `{}` has no {} file: {}",
                self.slug,
                target.name(),
                entry.skipped.as_deref().unwrap_or("skipped")
            )),
        }
    }
}

/// Nesting below which [`Manifest::to_text`] writes a value on one line: the depth of a frame
/// step (manifest, presets, preset, permutations, permutation, stages, stage, frames, frame,
/// steps), so each step is one line.
const DEPTH_LIMIT: usize = 10;

impl PresetEntry {
    /// The preset as the model's type, for packing a frame's uniform buffer
    /// (`assao_model::pack_constants`); the error says which field is out of range.
    pub fn preset(&self) -> Result<assao_model::Preset, assao_model::PresetFieldError> {
        let preset = assao_model::Preset {
            name: self.name.clone(),
            quality: self.quality,
            features: self.features,
            radius_multiplier: self.radius_multiplier,
            near_limit_multiplier: self.near_limit_multiplier,
            settings: self.settings,
        };
        preset.check()?;
        Ok(preset)
    }
}

impl PermutationEntry {
    /// This permutation's plan in `stage`.
    pub fn stage(&self, stage: Stage) -> Option<&StagePlan> {
        self.stages.iter().find(|s| s.stage == stage)
    }
}

impl Area {
    /// The rectangle `[min x, min y, max x, max y]` this area covers, given a way to read a
    /// `vec2<u32>` constants field and the size of an object's MIP level.
    pub fn rect(
        &self,
        field: impl Fn(&str) -> Option<[u32; 2]>,
        level_size: impl Fn(&str, u32) -> Option<[u32; 2]>,
    ) -> Option<[u32; 4]> {
        match self {
            Area::Size(f) => field(f).map(|[w, h]| [0, 0, w, h]),
            Area::Rect(min, max) => {
                let (a, b) = (field(min)?, field(max)?);
                Some([a[0], a[1], b[0], b[1]])
            }
            Area::Level(object, level) => level_size(object, *level).map(|[w, h]| [0, 0, w, h]),
        }
    }
}
