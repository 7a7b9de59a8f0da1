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
use crate::targets::{Emitted, Target};
use crate::{Error, TemplateSet};
use assao_model::bindings::{BindingKind, ObjectInfo, Resource, OBJECTS};
use assao_model::constants::{self, Field};
use assao_model::{
    Api, DepthPrecision, EngineError, EngineManifest, Features, NormalSource, PassKey, Preset,
    Reason, Stage,
};
use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// A user's text file (preset, manifest, table), refusing what is not a regular file: a
/// device such as `/dev/zero` or a FIFO would be read without end.
/// A leading byte-order mark is dropped; text that is not UTF-8 is an error naming the line
/// and column of the first bad byte.
pub fn read_text_file(path: &Path) -> std::io::Result<String> {
    let bytes = read_file(path)?;
    let mut text = String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = good.iter().filter(|b| **b == b'\n').count() + 1;
        let start = good.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
        // Columns count characters, as the RON errors' do.
        let column = String::from_utf8_lossy(&good[start..]).chars().count() + 1;
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text: line {line}, column {column} (byte {})",
                good.len()
            ),
        )
    })?;
    if text.starts_with(assao_model::locate::BOM) {
        text.drain(..assao_model::locate::BOM.len_utf8());
    }
    Ok(text)
}

/// [`read_text_file`] for bytes (a bundle's module files).
pub fn read_file(path: &Path) -> std::io::Result<Vec<u8>> {
    regular_file(path)?;
    std::fs::read(path)
}

/// An error unless `path` is a regular file (after links): a FIFO would block its reader
/// for ever, a device such as `/dev/zero` would be read without end.
pub fn regular_file(path: &Path) -> std::io::Result<()> {
    if std::fs::metadata(path)?.is_file() {
        return Ok(());
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        "not a regular file",
    ))
}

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

fn hash_entry(h: &mut Sha256, name: &str, bytes: &[u8]) {
    h.update(name.as_bytes());
    h.update([0]);
    h.update((bytes.len() as u64).to_le_bytes());
    h.update(bytes);
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn field_entries(fields: &[Field]) -> Vec<FieldEntry> {
    fields
        .iter()
        .zip(constants::offsets(fields))
        .map(|(f, offset)| FieldEntry {
            name: f.name.to_owned(),
            offset,
            wgsl_type: f.ty.wgsl(),
            doc: f.doc.to_owned(),
        })
        .collect()
}

fn access(resource: Resource) -> Access {
    let (object, part) = resource.object();
    Access {
        resource,
        object: object.to_owned(),
        part: part.to_owned(),
    }
}

/// Reads and writes of a module, from its bindings and render targets.
fn accesses(m: &CompiledModule) -> (Vec<Access>, Vec<Access>) {
    let mut reads = Vec::new();
    let mut writes = Vec::new();
    for b in &m.layout.bindings {
        match b.kind {
            BindingKind::StorageTexture { .. } => writes.push(access(b.resource)),
            BindingKind::LoadCounter { read_write: true } => {
                reads.push(access(b.resource));
                writes.push(access(b.resource));
            }
            _ => reads.push(access(b.resource)),
        }
    }
    for t in &m.layout.render_targets {
        let a = access(t.resource);
        if !writes.contains(&a) {
            writes.push(a);
        }
    }
    (reads, writes)
}

fn object_entry(o: &ObjectInfo) -> assao_manifest::ObjectEntry {
    assao_manifest::ObjectEntry {
        name: o.name.to_owned(),
        owner: o.owner,
        kind: o.kind,
        size: o.size,
        layers: o.layers,
        mips: o.mips,
        format: o.format,
        init: o.init,
        format_notes: o.format_notes.to_owned(),
        notes: o.notes.to_owned(),
    }
}

/// A built bundle, in memory.
pub struct Bundle {
    pub manifest: Manifest,
    /// Path inside the bundle → contents, including `manifest.ron`.
    pub files: BTreeMap<String, Vec<u8>>,
}

fn module_entry(m: &CompiledModule) -> ModuleEntry {
    let slug = m.key.slug();
    let mut h = Sha256::new();
    let mut targets = Vec::new();
    for (&target, emitted) in &m.outputs {
        targets.push(match emitted {
            Emitted::File {
                bytes,
                entry_points,
            } => {
                hash_entry(&mut h, target.name(), bytes);
                TargetEntry {
                    target,
                    file: Some(format!("{MODULES_DIR}/{slug}.{}", target.extension())),
                    entry_points: entry_points.clone(),
                    sha256: Some(hex(&Sha256::digest(bytes))),
                    skipped: None,
                }
            }
            Emitted::Skipped { reason } => TargetEntry {
                target,
                file: None,
                entry_points: Vec::new(),
                sha256: None,
                skipped: Some(reason.clone()),
            },
        });
    }
    let dispatch = m.key.dispatch();
    let (reads, writes) = accesses(m);
    ModuleEntry {
        slug,
        stage: m.key.stage,
        pass: m.key.pass,
        template: format!("templates/{}", m.key.pass.template()),
        quality: m.key.quality,
        features: m.key.features,
        normals: m.key.normals,
        depth: m.key.depth,
        dispatch,
        dispatch_formula: match m.key.stage {
            Stage::Compute => dispatch.formula(),
            Stage::Fragment => dispatch.draw_formula(),
        },
        bindings: m.layout.bindings.clone(),
        render_targets: m
            .layout
            .render_targets
            .iter()
            .map(|t| RenderTargetEntry {
                location: t.location,
                name: t.name.to_owned(),
                resource: t.resource,
                format: t.format,
                layer: t.layer,
            })
            .collect(),
        reads,
        writes,
        targets,
        hash: hex(&h.finalize()),
    }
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

/// Puts the finished `tmp` in place as `dir`. Where `dir` exists (`old` is given), the two are
/// exchanged in one step where the OS and file system can (`exchange`; `tmp` then holds the
/// previous bundle, for the caller to remove), so that `dir` names a complete bundle at every
/// moment, even if the process is killed. Otherwise the previous bundle is renamed to `old`
/// first and removed after; if the final rename fails it is put back rather than leave
/// nothing under `dir`. `exchange` is [`exchange`] and `rename` `std::fs::rename`
/// (parameters so that a test can make them fail).
fn swap_into_place(
    tmp: &Path,
    dir: &Path,
    old: Option<&Path>,
    exchange: impl Fn(&Path, &Path) -> std::io::Result<()>,
    rename: impl Fn(&Path, &Path) -> std::io::Result<()>,
) -> Result<(), Error> {
    let Some(old) = old else {
        return rename(tmp, dir).map_err(|e| Error::io(dir, e));
    };
    // Any failure (not supported here, or a real error) falls back to the two renames, which
    // report a real error themselves.
    if exchange(tmp, dir).is_ok() {
        return Ok(());
    }
    rename(dir, old).map_err(|e| Error::io(dir, e))?;
    if let Err(e) = rename(tmp, dir) {
        let _ = rename(old, dir);
        return Err(Error::io(dir, e));
    }
    std::fs::remove_dir_all(old).map_err(|e| Error::io(old, e))
}

/// Where a write to `path` goes: `path`, or the end of the chain of symbolic links there
/// (which need not exist yet), so that a link is written through and stays. Bundles and the
/// CLI's file outputs both write through it.
pub fn follow_links(path: &Path) -> std::io::Result<PathBuf> {
    let mut target = path.to_owned();
    // As far as the OS follows a chain (40 links on Linux).
    for _ in 0..40 {
        match std::fs::symlink_metadata(&target) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let link = std::fs::read_link(&target)?;
                target = target.parent().unwrap_or(Path::new("")).join(link);
            }
            _ => return Ok(target),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

/// Exchanges two directories in one step: Linux's `renameat2` with `RENAME_EXCHANGE`.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use nix::fcntl::{renameat2, RenameFlags, AT_FDCWD};
    renameat2(AT_FDCWD, a, AT_FDCWD, b, RenameFlags::RENAME_EXCHANGE).map_err(Into::into)
}

/// Where the OS has no exchange of two paths: always an error, so the renames are used.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<()> {
    Err(std::io::ErrorKind::Unsupported.into())
}

/// The temporary directories of the bundle writes in progress. A write holds the lock from
/// choosing its temporary to the end of its swap, so [`abandon_writes`] never finds a bundle
/// half swapped.
static WRITES: Writes = Writes(Mutex::new(Vec::new()));

struct Writes(Mutex<Vec<PathBuf>>);

impl Writes {
    fn lock(&self) -> MutexGuard<'_, Vec<PathBuf>> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits for a write in progress to finish, removes what is left of the temporaries and
    /// keeps the lock, so that no write starts after it.
    fn abandon(&self) {
        let mut writes = self.lock();
        for tmp in writes.drain(..) {
            let _ = std::fs::remove_dir_all(tmp);
        }
        std::mem::forget(writes);
    }
}

/// For a Ctrl-C or SIGTERM handler that exits next: waits for a bundle write in progress to
/// finish (a bundle's files are in memory by then, so that takes milliseconds), removes its
/// temporary directory and blocks any later write, so that the process leaves neither a
/// half-written bundle nor a temporary behind.
pub fn abandon_writes() {
    WRITES.abandon();
}

/// The tags of [`Bundle::write`]'s sibling directories, `.NAME.TAG-PID`: the bundle being
/// written, and the previous bundle while it is swapped out.
const TMP_TAG: &str = "assao-tmp";
const OLD_TAG: &str = "assao-old";

/// Removes the sibling directories a killed write of bundle `name` left in `parent`: those
/// whose process no longer runs. (Where that cannot be told, on systems without `/proc`,
/// they are kept.)
fn remove_stale_siblings(parent: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(rest) = file
            .to_str()
            .and_then(|f| f.strip_prefix(&format!(".{name}.")))
        else {
            continue;
        };
        let pid = [TMP_TAG, OLD_TAG].iter().find_map(|tag| {
            rest.strip_prefix(tag)?
                .strip_prefix('-')?
                .parse::<u32>()
                .ok()
        });
        if pid.is_some_and(|pid| !process_runs(pid)) {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

/// Whether process `pid` runs (true where that cannot be told): whether what it left may
/// still be in use.
pub fn process_runs(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// A directory holding one file `name` with `text`.
    fn dir_with(path: &Path, text: &str) {
        std::fs::create_dir_all(path).unwrap();
        std::fs::write(path.join("name"), text).unwrap();
    }

    fn text_of(path: &Path) -> String {
        std::fs::read_to_string(path.join("name")).unwrap()
    }

    /// `tmp` holding a new bundle and `dir` a previous one under `root`, and the `old` path.
    fn new_and_previous(root: &Path) -> (PathBuf, PathBuf, PathBuf) {
        let [tmp, dir, old] = ["tmp", "bundle", "old"].map(|n| root.join(n));
        dir_with(&tmp, "new");
        dir_with(&dir, "previous");
        (tmp, dir, old)
    }

    #[test]
    fn a_failed_final_rename_puts_the_previous_bundle_back() {
        let root = tempfile::tempdir().unwrap();
        let (tmp, dir, old) = new_and_previous(root.path());
        // The second rename (tmp -> dir) fails; the others are real.
        let calls = Cell::new(0);
        let rename = |from: &Path, to: &Path| {
            calls.set(calls.get() + 1);
            if calls.get() == 2 {
                return Err(std::io::Error::other("injected failure"));
            }
            std::fs::rename(from, to)
        };
        let e = swap_into_place(&tmp, &dir, Some(&old), unsupported, rename).unwrap_err();
        assert!(e.to_string().contains("injected failure"), "{e}");
        assert_eq!(calls.get(), 3);
        assert_eq!(text_of(&dir), "previous");
        assert!(!old.exists());
        assert_eq!(text_of(&tmp), "new", "the caller removes the temporary");

        // Without a failure the new bundle replaces the previous one, which is removed.
        swap_into_place(&tmp, &dir, Some(&old), unsupported, |f, t| {
            std::fs::rename(f, t)
        })
        .unwrap();
        assert_eq!(text_of(&dir), "new");
        assert!(!old.exists() && !tmp.exists());
    }

    /// An exchange that is never available (the fallback path).
    fn unsupported(_: &Path, _: &Path) -> std::io::Result<()> {
        Err(std::io::ErrorKind::Unsupported.into())
    }

    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[test]
    fn replacing_a_bundle_exchanges_the_two_directories_in_one_step() {
        let root = tempfile::tempdir().unwrap();
        let (tmp, dir, old) = new_and_previous(root.path());
        // No rename is made: the exchange alone swaps them.
        let no_rename = |_: &Path, _: &Path| -> std::io::Result<()> { panic!("renamed") };
        swap_into_place(&tmp, &dir, Some(&old), exchange, no_rename).unwrap();
        assert_eq!(text_of(&dir), "new");
        assert_eq!(
            text_of(&tmp),
            "previous",
            "the caller removes the previous bundle"
        );
        assert!(!old.exists());
    }

    #[test]
    fn abandoning_writes_waits_for_the_write_in_progress_and_removes_its_temporary() {
        let root = tempfile::tempdir().unwrap();
        let tmp = root.path().join(".b.assao-tmp-1");
        dir_with(&tmp, "half");
        let writes = Writes(Mutex::new(Vec::new()));
        let abandoned = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|scope| {
            let mut guard = writes.lock();
            guard.push(tmp.clone());
            scope.spawn(|| {
                writes.abandon();
                abandoned.store(true, std::sync::atomic::Ordering::SeqCst);
            });
            // The handler waits while the write holds the lock.
            std::thread::sleep(std::time::Duration::from_millis(50));
            assert!(!abandoned.load(std::sync::atomic::Ordering::SeqCst));
            assert!(tmp.exists());
            drop(guard);
        });
        assert!(abandoned.load(std::sync::atomic::Ordering::SeqCst));
        assert!(!tmp.exists());
        // The lock stays taken: no write starts after an abandon.
        assert!(writes.0.try_lock().is_err());
    }
}
