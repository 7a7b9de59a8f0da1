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
//! - `modules/<slug>.<ext>`: one file per module and target ([`Target::extension`]).
//!
//! Content hashes are SHA-256. A module's hash covers, for each emitted target in
//! [`Target::ALL`] order: the target name, a NUL byte, the file length as 8 little-endian
//! bytes, and the file bytes. The inputs hash covers the generator string, then each template
//! (by file name) and each preset (by file name) in sorted order, each as name, NUL, length,
//! bytes; with an engine manifest, then the manifest (by file name) the same way.

use crate::compile::{compile, generator, CompiledModule};
use crate::entries::{field_entries, module_entry, object_entry};
pub use crate::files::{
    abandon_writes, follow_links, process_runs, read_file, read_text_file, regular_file,
};
use crate::files::{exchange, remove_stale_siblings, swap_into_place, OLD_TAG, TMP_TAG, WRITES};
use crate::targets::{Emitted, Target};
use crate::{Error, TemplateSet};
use assao_model::bindings::OBJECTS;
use assao_model::constants;
use assao_model::{
    Api, DepthPrecision, EngineError, EngineManifest, Features, NormalSource, PassKey, Preset,
    Reason, Stage,
};
use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

pub use assao_manifest::{
    Access, Area, Bind, ConstantsLayout, EngineEntry, FieldEntry, FramePlan, Manifest, ModuleEntry,
    PermutationEntry, PresetEntry, RenderTargetEntry, StagePlan, StepEntry, TargetEntry, Work,
    FORMAT, FORMAT_VERSION, MANIFEST, MANIFEST_JSON, MODULES_DIR,
};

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

/// A built bundle, in memory.
pub struct Bundle {
    pub manifest: Manifest,
    /// Path inside the bundle → contents, including `manifest.ron`.
    pub files: BTreeMap<String, Vec<u8>>,
}

/// Compiles `keys` on all cores, calling `progress` after each; results in `keys` order.
pub fn compile_all(
    templates: &TemplateSet,
    keys: &[PassKey],
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<CompiledModule>, Error> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<CompiledModule, Error>>>> =
        Mutex::new((0..keys.len()).map(|_| None).collect());
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(keys.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(key) = keys.get(i) else { break };
                let r = compile(templates, key);
                let failed = r.is_err();
                results.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(r);
                progress();
                if failed {
                    next.store(keys.len(), Ordering::Relaxed);
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    // The first error in key order, so the message is deterministic too.
    let mut out = Vec::with_capacity(keys.len());
    for r in results {
        match r {
            Some(Ok(m)) => out.push(m),
            Some(Err(e)) => return Err(e),
            None => {}
        }
    }
    if out.len() != keys.len() {
        return Err(Error::Internal(
            "a module was neither compiled nor failed".into(),
        ));
    }
    Ok(out)
}

impl Bundle {
    /// Compiles every module the inputs reach into an in-memory bundle.
    pub fn build(inputs: &BundleInputs, progress: &(dyn Fn() + Sync)) -> Result<Bundle, Error> {
        let keys: Vec<PassKey> = inputs.modules().into_iter().collect();
        let compiled = compile_all(&inputs.templates, &keys, progress)?;
        let stages = inputs.stages();
        let targets: BTreeMap<Stage, Vec<Target>> =
            stages.iter().map(|&s| (s, inputs.targets_for(s))).collect();
        let (sources, depths) = (inputs.normal_sources(), inputs.depth_precisions());
        let mut files = BTreeMap::new();
        let mut modules = Vec::new();
        for mut m in compiled {
            let keep = &targets[&m.key.stage];
            m.outputs.retain(|t, _| keep.contains(t));
            let m = &m;
            let slug = m.key.slug();
            for (target, emitted) in &m.outputs {
                if let Emitted::File { bytes, .. } = emitted {
                    files.insert(
                        format!("{MODULES_DIR}/{slug}.{}", target.extension()),
                        bytes.clone(),
                    );
                }
            }
            modules.push(module_entry(m));
        }
        let presets = inputs
            .presets
            .iter()
            .map(|(file, p)| PresetEntry {
                name: p.name.clone(),
                file: file.clone(),
                quality: p.quality,
                features: p.features,
                radius_multiplier: p.radius_multiplier,
                near_limit_multiplier: p.near_limit_multiplier,
                settings: p.settings,
                permutations: sources
                    .iter()
                    .flat_map(|&n| depths.iter().map(move |&d| (n, d)))
                    .map(|(normals, depth)| {
                        let perm = p.permutation(normals, depth);
                        PermutationEntry {
                            slug: perm.slug(),
                            normals,
                            depth,
                            depth_format: crate::schedule::depth_format(depth),
                            slices: perm.slice_count(),
                            stages: stages
                                .iter()
                                .map(|&stage| crate::schedule::stage_plan(&perm, stage))
                                .collect(),
                        }
                    })
                    .collect(),
            })
            .collect();
        let manifest = Manifest {
            format: FORMAT.to_owned(),
            format_version: FORMAT_VERSION,
            generator: generator(),
            inputs_hash: inputs.inputs_hash(),
            engine: inputs.engine_entry(),
            constants: ConstantsLayout {
                size: constants::constants_size(),
                fields: field_entries(constants::FIELDS),
                slice_struct_size: constants::struct_size_align(constants::SLICE_FIELDS).0,
                slice_fields: field_entries(constants::SLICE_FIELDS),
            },
            objects: OBJECTS.iter().map(object_entry).collect(),
            presets,
            modules,
        };
        files.insert(MANIFEST.to_owned(), manifest.to_text().into_bytes());
        files.insert(MANIFEST_JSON.to_owned(), manifest.to_json().into_bytes());
        files.insert(
            crate::document::REFLECTION.to_owned(),
            crate::document::reflection_markdown(&manifest).into_bytes(),
        );
        Ok(Bundle { manifest, files })
    }

    /// Writes the bundle to `dir` atomically: into a sibling temporary directory, then renamed
    /// into place. An existing `dir` is replaced only if it is a bundle (or empty).
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        // A symbolic link is written through: the bundle replaces the one it points to and the
        // link stays, as a file output's link does.
        let dir = &follow_links(dir).map_err(|e| Error::Bundle {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
        let name = dir
            .file_name()
            .ok_or_else(|| Error::Bundle {
                path: dir.display().to_string(),
                message: "the output path needs a final directory name".into(),
            })?
            .to_string_lossy()
            .into_owned();
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
            _ => PathBuf::from("."),
        };
        let replacing = dir.exists();
        if replacing && !is_bundle(dir)? {
            return Err(Error::Bundle {
                path: dir.display().to_string(),
                message: format!(
                    "exists and is not an ASSAO bundle (no {MANIFEST} with format \"{FORMAT}\"); refusing to overwrite it"
                ),
            });
        }
        std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
        // From here to the end of the swap, a Ctrl-C handler's `abandon_writes` waits.
        let mut writes = WRITES.lock();
        remove_stale_siblings(&parent, &name);
        let tmp = parent.join(format!(".{name}.{TMP_TAG}-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
        }
        writes.push(tmp.clone());
        let result = self.write_into(&tmp).and_then(|()| {
            let old =
                replacing.then(|| parent.join(format!(".{name}.{OLD_TAG}-{}", std::process::id())));
            swap_into_place(&tmp, dir, old.as_deref(), exchange, |from, to| {
                std::fs::rename(from, to)
            })
        });
        // After an exchange `tmp` holds the previous bundle; after a failure, the unfinished one.
        if tmp.exists() {
            let removed = std::fs::remove_dir_all(&tmp).map_err(|e| Error::io(&tmp, e));
            if result.is_ok() {
                removed?;
            }
        }
        writes.retain(|p| *p != tmp);
        result
    }

    fn write_into(&self, dir: &Path) -> Result<(), Error> {
        std::fs::create_dir_all(dir.join(MODULES_DIR)).map_err(|e| Error::io(dir, e))?;
        // The manifest goes last: a directory with a manifest is complete.
        for (path, bytes) in self.files.iter().filter(|(p, _)| *p != MANIFEST) {
            let full = dir.join(path);
            std::fs::write(&full, bytes).map_err(|e| Error::io(&full, e))?;
        }
        let full = dir.join(MANIFEST);
        std::fs::write(&full, &self.files[MANIFEST]).map_err(|e| Error::io(&full, e))
    }

    /// Compares with a bundle on disk: the differences (missing, extra or changed files), empty
    /// when `dir` is up to date.
    pub fn check(&self, dir: &Path) -> Result<Vec<String>, Error> {
        if !dir.exists() {
            return Ok(vec![format!("{} does not exist", dir.display())]);
        }
        // Something else there is an error, not a difference: a build would refuse it too.
        if !is_bundle(dir)? {
            return Err(Error::Bundle {
                path: dir.display().to_string(),
                message: format!(
                    "is not an ASSAO bundle (no {MANIFEST} with format \"{FORMAT}\"), so there is nothing to check"
                ),
            });
        }
        let mut on_disk = BTreeSet::new();
        for sub in [dir.to_owned(), dir.join(MODULES_DIR)] {
            if !sub.is_dir() {
                continue;
            }
            for entry in std::fs::read_dir(&sub).map_err(|e| Error::io(&sub, e))? {
                let entry = entry.map_err(|e| Error::io(&sub, e))?;
                if entry.path().is_file() {
                    let rel = entry
                        .path()
                        .strip_prefix(dir)
                        .map(|p| p.to_string_lossy().replace('\\', "/"));
                    on_disk.insert(rel.unwrap_or_default());
                }
            }
        }
        let mut diffs = Vec::new();
        for (path, bytes) in &self.files {
            if !on_disk.contains(path) {
                diffs.push(format!("missing: {path}"));
                continue;
            }
            let full = dir.join(path);
            let current = std::fs::read(&full).map_err(|e| Error::io(&full, e))?;
            if &current != bytes {
                diffs.push(format!("changed: {path}"));
            }
        }
        for path in on_disk {
            if !self.files.contains_key(&path) {
                diffs.push(format!("extra: {path}"));
            }
        }
        Ok(diffs)
    }
}

/// Whether `dir` holds a bundle manifest (or is empty, which is safe to replace).
fn is_bundle(dir: &Path) -> Result<bool, Error> {
    if !dir.is_dir() {
        return Ok(false);
    }
    let mut entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    if entries.next().is_none() {
        return Ok(true);
    }
    let manifest = dir.join(MANIFEST);
    Ok(std::fs::read_to_string(manifest)
        .map(|t| t.contains(&format!("format: \"{FORMAT}\"")))
        .unwrap_or(false))
}
