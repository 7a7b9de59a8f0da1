//! What a bundle is built from: presets (files, or an engine manifest's), templates, and the
//! stages, axes and targets they reach.

use super::EngineEntry;
use crate::compile::generator;
use crate::files::read_text_file;
use crate::targets::Target;
use crate::{Error, TemplateSet};
use assao_model::{
    Api, DepthPrecision, EngineError, EngineManifest, Features, NormalSource, PassKey, Preset,
    Reason, Stage,
};
use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// What a bundle is built from: presets and templates.
pub struct BundleInputs {
    pub templates: TemplateSet,
    /// Presets with the file name they came from, sorted by name.
    pub presets: Vec<(String, Preset)>,
    preset_sources: BTreeMap<String, String>,
    engine: Option<EngineInputs>,
}

/// An engine manifest and where it came from.
struct EngineInputs {
    /// The manifest's file name (bundles carry no directories).
    file: String,
    source: String,
    manifest: EngineManifest,
}

/// The compiler targets an API loads, from modules of [`api_stage`].
/// [`Target::SpirvAsm`] goes with [`Target::Spirv`] as its review text; [`Target::Wgsl`] is
/// always emitted, and is what WebGPU loads.
pub fn api_targets(api: Api) -> &'static [Target] {
    match api {
        Api::Vulkan => &[Target::Spirv, Target::SpirvAsm],
        Api::D3D12 => &[Target::HlslSm60],
        Api::D3D11 => &[Target::HlslSm50],
        Api::Metal => &[Target::Msl21],
        Api::WebGpu => &[Target::Wgsl],
        Api::WebGl2 => &[Target::GlslEs300Vertex, Target::GlslEs300Fragment],
        Api::OpenGl => &[Target::Glsl450],
        Api::OpenGlEs => &[Target::GlslEs310],
    }
}

/// The stage an API runs the effect in: compute, or the fragment path where the API has no
/// compute shaders (WebGL2) or naga's compute HLSL does not fit it (D3D11: shader model 5.0
/// has no register spaces, which naga's sampler heap needs; the fragment modules bind no
/// sampler).
pub fn api_stage(api: Api) -> Stage {
    match api {
        Api::WebGl2 | Api::D3D11 => Stage::Fragment,
        _ => Stage::Compute,
    }
}

fn engine_error(e: EngineError) -> Error {
    let field = e
        .field
        .map(|f| format!("field `{f}`: "))
        .unwrap_or_default();
    Error::Bundle {
        path: format!("{}:{}:{}", e.file, e.line, e.column),
        message: format!("{field}{}", e.message),
    }
}

impl BundleInputs {
    /// Reads presets from a directory (every `*.ron`, sorted) or one file.
    pub fn load(presets: &Path, templates: TemplateSet) -> Result<Self, Error> {
        let mut files = Vec::new();
        if presets.is_dir() {
            let entries = std::fs::read_dir(presets).map_err(|e| Error::io(presets, e))?;
            for entry in entries {
                let path = entry.map_err(|e| Error::io(presets, e))?.path();
                if path.extension().is_some_and(|e| e == "ron") {
                    files.push(path);
                }
            }
            files.sort();
            if files.is_empty() {
                return Err(Error::Bundle {
                    path: presets.display().to_string(),
                    message: "no preset files (*.ron) in this directory".into(),
                });
            }
        } else {
            files.push(presets.to_owned());
        }
        let mut sources = Vec::new();
        for path in files {
            let text = read_text_file(&path).map_err(|e| Error::io(&path, e))?;
            sources.push((path, text));
        }
        Self::from_sources(sources, templates)
    }

    /// Reads an engine manifest: its built-in, custom (files relative to the manifest) and
    /// inline presets, and the axes and targets it selects.
    pub fn from_engine_manifest(path: &Path, templates: TemplateSet) -> Result<Self, Error> {
        let source = read_text_file(path).map_err(|e| Error::io(path, e))?;
        let manifest =
            EngineManifest::parse(&path.display().to_string(), &source).map_err(engine_error)?;
        let mut sources: Vec<(PathBuf, String)> = manifest
            .presets
            .iter()
            .map(|p| {
                let text = assao_model::BUILTIN_SOURCES
                    .iter()
                    .find(|(n, _)| *n == p.name)
                    .map_or("", |(_, t)| t);
                (
                    PathBuf::from(format!("presets/{}.ron", p.name)),
                    text.to_owned(),
                )
            })
            .collect();
        let dir = path.parent().unwrap_or(Path::new(""));
        let mut taken: Vec<String> = manifest
            .presets
            .iter()
            .chain(&manifest.inline_presets)
            .map(|p| p.name.clone())
            .collect();
        for file in &manifest.custom_presets {
            let full = dir.join(&file.path);
            let text = read_text_file(&full).map_err(|e| {
                engine_error(file.error(format!("cannot read {}: {e}", full.display())))
            })?;
            let stem = full
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if taken.contains(&stem) {
                return Err(engine_error(
                    file.error(format!("a preset named `{stem}` is given twice")),
                ));
            }
            taken.push(stem);
            sources.push((full, text));
        }
        let mut inputs = Self::from_sources(sources, templates)?;
        let file = path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        for p in &manifest.inline_presets {
            inputs.presets.push((file.clone(), p.clone()));
        }
        inputs.presets.sort_by(|a, b| a.1.name.cmp(&b.1.name));
        inputs.engine = Some(EngineInputs {
            file,
            source,
            manifest,
        });
        Ok(inputs)
    }

    /// The normal sources the bundle covers: both, or those the engine uses.
    pub fn normal_sources(&self) -> Vec<NormalSource> {
        self.engine.as_ref().map_or_else(
            || NormalSource::ALL.to_vec(),
            |e| e.manifest.normal_sources(),
        )
    }

    /// The depth precisions the bundle covers: both, or those the engine's capabilities allow.
    pub fn depth_precisions(&self) -> Vec<DepthPrecision> {
        self.engine.as_ref().map_or_else(
            || DepthPrecision::ALL.to_vec(),
            |e| e.manifest.depth_precisions(),
        )
    }

    /// The stages the bundle has modules of: both, or those the engine's APIs run.
    pub fn stages(&self) -> Vec<Stage> {
        match &self.engine {
            None => Stage::ALL.to_vec(),
            Some(e) => Stage::ALL
                .iter()
                .copied()
                .filter(|&s| e.manifest.targets.iter().any(|&a| api_stage(a) == s))
                .collect(),
        }
    }

    /// The targets the bundle emits for modules of `stage`, in [`Target::ALL`] order: all of
    /// the stage's, or those the engine's APIs of that stage load, plus [`Target::Wgsl`].
    pub fn targets_for(&self, stage: Stage) -> Vec<Target> {
        let own = Target::for_stage(stage);
        match &self.engine {
            None => own.to_vec(),
            Some(e) => own
                .iter()
                .copied()
                .filter(|t| {
                    *t == Target::Wgsl
                        || e.manifest
                            .targets
                            .iter()
                            .any(|&a| api_stage(a) == stage && api_targets(a).contains(t))
                })
                .collect(),
        }
    }

    /// Every target the bundle emits, in [`Target::ALL`] order.
    pub fn targets(&self) -> Vec<Target> {
        let stages = self.stages();
        Target::ALL
            .iter()
            .copied()
            .filter(|t| stages.iter().any(|&s| self.targets_for(s).contains(t)))
            .collect()
    }

    /// What an engine manifest selected and left out; `None` without one.
    pub fn engine_entry(&self) -> Option<EngineEntry> {
        let e = self.engine.as_ref()?;
        let m = &e.manifest;
        let names: Vec<&str> = self.presets.iter().map(|(_, p)| p.name.as_str()).collect();
        let targets = self.targets();
        let mut left_out = m.left_out(&names);
        let apis = m
            .targets
            .iter()
            .map(|a| format!("{a:?}"))
            .collect::<Vec<_>>()
            .join(", ");
        for &t in Target::ALL.iter().filter(|t| !targets.contains(t)) {
            let users: Vec<String> = Api::ALL
                .iter()
                .filter(|&&a| api_targets(a).contains(&t))
                .map(|a| format!("{a:?}"))
                .collect();
            left_out.push(Reason::new(
                format!("target {}", t.name()),
                if t == Target::NagaWgsl {
                    "a review output (naga's re-emitted WGSL) that no API loads".to_owned()
                } else if users.is_empty() {
                    "no API here loads it (D3D12 loads hlsl-sm60; D3D11 runs the fragment path's hlsl-sm50): compute HLSL for toolchains limited to shader model 5.1".to_owned()
                } else {
                    format!(
                        "serves {}, which the manifest does not list (its APIs: {apis})",
                        users.join(", ")
                    )
                },
            ));
        }
        for &stage in Stage::ALL {
            if !self.stages().contains(&stage) {
                left_out.push(Reason::new(
                    format!("stage {stage}"),
                    format!("no listed API runs the {stage} path (its APIs: {apis})"),
                ));
            }
        }
        for &api in &m.targets {
            if api == Api::WebGl2 && names.iter().any(|n| self.is_adaptive(n)) {
                left_out.push(Reason::new(
                    "adaptive modules for WebGL2",
                    "the adaptive passes use the load counter, a storage buffer, which GLSL ES 3.00 lacks: those modules have no glsl-es-300 files (each says why in its targets)",
                ));
            }
        }
        Some(EngineEntry {
            manifest: e.file.clone(),
            apis: m.targets.clone(),
            normals: m.normals,
            depth: m.depth,
            capabilities: m.capabilities,
            normal_sources: self.normal_sources(),
            depth_precisions: self.depth_precisions(),
            targets,
            permutations: m.permutations(self.presets.iter().map(|(_, p)| p)).len(),
            left_out,
            recorded: m.recorded(),
        })
    }

    /// The built-in presets and the embedded templates.
    pub fn builtin() -> Result<Self, Error> {
        let sources = assao_model::BUILTIN_SOURCES
            .iter()
            .map(|(name, text)| {
                (
                    PathBuf::from(format!("presets/{name}.ron")),
                    text.to_string(),
                )
            })
            .collect();
        Self::from_sources(sources, TemplateSet::embedded()?)
    }

    fn from_sources(
        sources: Vec<(PathBuf, String)>,
        templates: TemplateSet,
    ) -> Result<Self, Error> {
        let mut presets = Vec::new();
        let mut preset_sources = BTreeMap::new();
        for (path, text) in sources {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let preset = Preset::parse(&stem, &path.display().to_string(), &text)?;
            let file = path
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if preset_sources.insert(file.clone(), text).is_some() {
                return Err(Error::Bundle {
                    path: path.display().to_string(),
                    message: format!("a preset named `{stem}` was given twice"),
                });
            }
            presets.push((file, preset));
        }
        presets.sort_by(|a, b| a.1.name.cmp(&b.1.name));
        Ok(BundleInputs {
            templates,
            presets,
            preset_sources,
            engine: None,
        })
    }

    fn is_adaptive(&self, preset: &str) -> bool {
        self.presets
            .iter()
            .any(|(_, p)| p.name == preset && p.features.contains(Features::ADAPTIVE))
    }

    /// Every distinct module the presets reach, for [`Self::stages`],
    /// [`Self::normal_sources`] and [`Self::depth_precisions`] (without an engine manifest:
    /// all of each).
    pub fn modules(&self) -> BTreeSet<PassKey> {
        let mut out = BTreeSet::new();
        let (sources, depths) = (self.normal_sources(), self.depth_precisions());
        for stage in self.stages() {
            for (_, preset) in &self.presets {
                for &normals in &sources {
                    for &depth in &depths {
                        out.extend(preset.permutation(normals, depth).pass_keys(stage));
                    }
                }
            }
        }
        out
    }

    /// SHA-256 of everything the bundle depends on (see the module docs).
    pub fn inputs_hash(&self) -> String {
        let mut h = Sha256::new();
        h.update(generator().as_bytes());
        for (name, text) in self.templates.sources() {
            hash_entry(&mut h, name, text.as_bytes());
        }
        for (name, text) in &self.preset_sources {
            hash_entry(&mut h, name, text.as_bytes());
        }
        if let Some(e) = &self.engine {
            hash_entry(&mut h, &e.file, e.source.as_bytes());
        }
        hex(&h.finalize())
    }
}

pub(crate) fn hash_entry(h: &mut Sha256, name: &str, bytes: &[u8]) {
    h.update(name.as_bytes());
    h.update([0]);
    h.update((bytes.len() as u64).to_le_bytes());
    h.update(bytes);
}

pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
