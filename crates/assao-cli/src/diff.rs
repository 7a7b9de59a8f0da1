//! `assao diff OLD NEW`: what changed between two bundles written by `assao build`, file by
//! file (unified diffs of the text targets, a byte comparison of the SPIR-V binary) and, unless
//! `--no-render`, in the AO that every preset both bundles hold renders on the GPU for every
//! built-in scene.
//!
//! ```text
//! assao diff bundle-old bundle                  # every file, then every render
//! assao diff old new --summary --no-render      # changed files and the counts only
//! assao diff old new --target wgsl,spvasm --images diff-images/
//! assao diff old new --html review/              # also review/index.html (`html.rs`)
//! ```
//!
//! Invariants:
//! - Exit status 0 when every compared file and every render is identical, 1 when anything
//!   differs, 2 on errors (as diff(1)), so the command can gate CI.
//! - Output order is deterministic: `manifest.ron`, then modules by slug, each in
//!   [`Target::ALL`] order, then presets in the NEW manifest's order and scenes in built-in
//!   order. Nothing depends on hashing or on the file system's listing order.
//! - Files are named by the manifests (the module list and each target's file); a bundle that
//!   is not one, or a file the manifest names that cannot be read, is an error naming the path.
//!   `REFLECTION.md` and `manifest.json` restate `manifest.ron` and are not compared.

use crate::images;
use crate::render::parse_size;
use anyhow::{anyhow, bail, Context as _, Result};
use assao_compiler::bundle::{Manifest, PresetEntry, MANIFEST, MODULES_DIR};
use assao_compiler::Target;
use assao_model::{NormalSource, Stage};
use assao_reference::scene::{DepthConvention, Scene};
use assao_runtime::offline::{self, OfflineInput};
use assao_runtime::{gpu, DepthPrecision, Effect, EffectDesc, Preset, ShaderSource};
use html::{FileSection, Page, RenderRow};
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

mod html;

#[derive(clap::Args, Debug)]
pub struct DiffArgs {
    /// The bundle to compare from.
    pub old: PathBuf,
    /// The bundle to compare to.
    pub new: PathBuf,
    /// One line per changed file (and per differing render) and the counts; no diff text.
    #[arg(long)]
    pub summary: bool,
    /// Compare only these targets (extensions or manifest names, comma-separated: wgsl,
    /// naga.wgsl, spv, spvasm, 450.comp, es310.comp, sm51.hlsl, sm60.hlsl, msl). Without it
    /// every target and `manifest.ron` are compared.
    #[arg(long, value_delimiter = ',', value_name = "TARGET,...")]
    pub target: Vec<String>,
    /// Compare files only; do not render.
    #[arg(long)]
    pub no_render: bool,
    /// Render size of each scene.
    #[arg(long, default_value = "128x72", value_name = "WxH")]
    pub size: String,
    /// Also write a difference image per preset and scene: DIR/PRESET.SCENE.png,
    /// |new − old| × 8, clamped.
    #[arg(long, value_name = "DIR")]
    pub images: Option<PathBuf>,
    /// Also write DIR/index.html: one self-contained page with the summary, every changed
    /// file's diff, and per preset and scene the OLD and NEW AO and their difference.
    #[arg(long, value_name = "DIR")]
    pub html: Option<PathBuf>,
}

/// Runs `assao diff` and exits with its status (see the module docs). `main` maps every error
/// to status 1, which here means "differs", so this command reports its own errors.
pub fn diff(args: DiffArgs) -> Result<()> {
    let mut out = std::io::stdout().lock();
    let result = run(&args, &mut out);
    let _ = out.flush();
    match result {
        Ok(false) => Ok(()),
        Ok(true) => std::process::exit(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(2)
        }
    }
}

/// Whether anything differs.
fn run(args: &DiffArgs, out: &mut impl Write) -> Result<bool> {
    if let Some(dir) = &args.images {
        crate::output::check_dir("--images", dir)?;
    }
    if let Some(dir) = &args.html {
        crate::output::check_dir("--html", dir)?;
    }
    let mut page = args.html.as_ref().map(|_| Page {
        old: args.old.display().to_string(),
        new: args.new.display().to_string(),
        ..Page::default()
    });
    // The page shows every diff, also with --summary.
    let with_text = !args.summary || page.is_some();
    let targets = parse_targets(&args.target)?;
    let size = parse_size("--size", &args.size)?;
    let old = BundleView::load(&args.old)?;
    let new = BundleView::load(&args.new)?;
    let mut files = FileCounts::default();
    if args.target.is_empty() {
        let (a, b) = (old.dir.join(MANIFEST), new.dir.join(MANIFEST));
        let change = compare(
            (&a, &old.manifest_text),
            (&b, &new.manifest_text),
            with_text,
        );
        files.report(out, args.summary, MANIFEST, None, &change)?;
    }
    let slugs: BTreeSet<&String> = old.modules.keys().chain(new.modules.keys()).collect();
    for slug in slugs {
        let mut changes = Vec::new();
        for &target in &targets {
            let file = |b: &BundleView| {
                b.modules
                    .get(slug)
                    .and_then(|m| m.get(&target))
                    .map(|sha| (b.dir.join(module_file(slug, target)), sha.clone()))
            };
            let change = match (file(&old), file(&new)) {
                (None, None) => continue,
                (None, Some(_)) => Change::Added,
                (Some(_), None) => Change::Removed,
                (Some((a, sha_a)), Some((b, sha_b))) => {
                    let (bytes_a, bytes_b) = (read(&a)?, read(&b)?);
                    if bytes_a == bytes_b {
                        Change::Unchanged
                    } else {
                        match (std::str::from_utf8(&bytes_a), std::str::from_utf8(&bytes_b)) {
                            (Ok(ta), Ok(tb)) if target.is_text() => {
                                compare((&a, ta), (&b, tb), with_text)
                            }
                            _ => Change::Binary(sha_a, sha_b),
                        }
                    }
                }
            };
            changes.push((target, change));
        }
        files.module(out, args.summary, slug, &changes)?;
    }
    let counts = format!(
        "files: {} compared: {} changed, {} added, {} removed, {} unchanged",
        files.compared(),
        files.changed,
        files.added,
        files.removed,
        files.unchanged
    );
    writeln!(out, "{counts}")?;
    let mut differs = files.compared() != files.unchanged;
    if let Some(page) = &mut page {
        page.summary.push(counts);
        page.files = std::mem::take(&mut files.sections);
    }
    if !args.no_render {
        differs |= render_all(args, size, &old, &new, out, page.as_mut())?;
    }
    let verdict = if differs {
        "the bundles differ"
    } else {
        "the bundles are identical"
    };
    writeln!(out, "{verdict}")?;
    if let (Some(mut page), Some(dir)) = (page, &args.html) {
        page.summary.push(verdict.to_owned());
        html::write(dir, &page)?;
        writeln!(out, "wrote {}", dir.join("index.html").display())?;
    }
    Ok(differs)
}

fn parse_targets(names: &[String]) -> Result<Vec<Target>> {
    if names.is_empty() {
        return Ok(Target::ALL.to_vec());
    }
    let mut chosen = BTreeSet::new();
    for name in names.iter().map(|n| n.trim()) {
        let target = Target::ALL
            .iter()
            .find(|t| t.extension() == name || t.name() == name)
            .ok_or_else(|| {
                let all: Vec<_> = Target::ALL.iter().map(|t| t.extension()).collect();
                anyhow!(
                    "--target {name}: unknown target; targets are {}",
                    all.join(", ")
                )
            })?;
        chosen.insert(*target);
    }
    Ok(chosen.into_iter().collect())
}

fn module_file(slug: &str, target: Target) -> String {
    format!("{MODULES_DIR}/{slug}.{}", target.extension())
}

fn read(path: &Path) -> Result<Vec<u8>> {
    assao_compiler::files::read_file(path).with_context(|| {
        format!(
            "{}: cannot read a file the manifest lists (a damaged bundle? rebuild it)",
            path.display()
        )
    })
}

/// How one file compares.
enum Change {
    Unchanged,
    Added,
    Removed,
    /// A unified diff of the text.
    Text(String),
    /// Binary (or not UTF-8): the manifest hashes, old and new.
    Binary(Option<String>, Option<String>),
}

/// The most work [`compare`] spends on a line diff, lines times differing lines: about a
/// second (two 10,000-line files that share nothing are within it; a bundle's manifest,
/// 17,000 lines, is diffed unless over 7,000 of its lines change).
const DIFF_MAX_WORK: usize = 500_000_000;

/// How many lines one text has that the other lacks, counted with multiplicity.
fn unshared_lines(old: &str, new: &str) -> usize {
    let mut count: std::collections::HashMap<&str, isize> = std::collections::HashMap::new();
    for line in old.lines() {
        *count.entry(line).or_default() += 1;
    }
    for line in new.lines() {
        *count.entry(line).or_default() -= 1;
    }
    count.values().map(|c| c.unsigned_abs()).sum()
}

/// How two texts compare; `with_text` false (a summary) skips the unified diff itself.
fn compare((a, old): (&Path, &str), (b, new): (&Path, &str), with_text: bool) -> Change {
    if old == new {
        return Change::Unchanged;
    }
    if !with_text {
        return Change::Text(String::new());
    }
    // A line diff costs about (lines) × (lines that differ): two unrelated 100,000-line files
    // took minutes. Past DIFF_MAX_WORK the change is reported without one, decided from the
    // lines only one side has (a lower bound of the lines that differ; no deadline, so the
    // report stays the same from run to run).
    let (old_lines, new_lines) = (old.lines().count(), new.lines().count());
    if (old_lines + new_lines).saturating_mul(unshared_lines(old, new)) > DIFF_MAX_WORK {
        return Change::Text(format!(
            "  ({old_lines} -> {new_lines} lines: too large to diff line by line here; compare {} and {} with a diff tool)\n",
            a.display(),
            b.display()
        ));
    }
    let text = similar::TextDiff::from_lines(old, new)
        .unified_diff()
        .context_radius(3)
        .header(&a.display().to_string(), &b.display().to_string())
        .to_string();
    Change::Text(text)
}

#[derive(Default)]
struct FileCounts {
    unchanged: usize,
    changed: usize,
    added: usize,
    removed: usize,
    /// Every file that is not unchanged, for the page.
    sections: Vec<FileSection>,
}

impl FileCounts {
    fn compared(&self) -> usize {
        self.unchanged + self.changed + self.added + self.removed
    }

    /// Counts one file's change and, unless it is unchanged, keeps it for the page as `what`.
    fn record(&mut self, file: String, what: String, change: &Change) {
        match change {
            Change::Unchanged => self.unchanged += 1,
            Change::Added => self.added += 1,
            Change::Removed => self.removed += 1,
            Change::Text(_) | Change::Binary(..) => self.changed += 1,
        }
        if !matches!(change, Change::Unchanged) {
            self.sections.push(FileSection {
                file,
                what,
                diff: match change {
                    Change::Text(text) => Some(text.clone()),
                    _ => None,
                },
            });
        }
    }

    /// One module's targets: a single line when they all agree on unchanged, added or removed.
    fn module(
        &mut self,
        out: &mut impl Write,
        summary: bool,
        slug: &str,
        changes: &[(Target, Change)],
    ) -> Result<()> {
        let uniform = changes.first().and_then(|(_, first)| {
            let same = |c: &Change| std::mem::discriminant(c) == std::mem::discriminant(first);
            (matches!(first, Change::Unchanged | Change::Added | Change::Removed)
                && changes.iter().all(|(_, c)| same(c)))
            .then_some(first)
        });
        match uniform {
            Some(change) if !summary => {
                for (target, c) in changes {
                    self.record(module_file(slug, *target), word(c).to_owned(), c);
                }
                let n = changes.len();
                writeln!(out, "{slug}: {} ({n} files)", word(change))?;
            }
            _ => {
                if !summary {
                    writeln!(out, "{slug}:")?;
                }
                for (target, change) in changes {
                    let file = module_file(slug, *target);
                    self.report(out, summary, &file, Some(*target), change)?;
                }
            }
        }
        Ok(())
    }

    /// One file: a status line, and in full mode its diff.
    fn report(
        &mut self,
        out: &mut impl Write,
        summary: bool,
        file: &str,
        target: Option<Target>,
        change: &Change,
    ) -> Result<()> {
        let what = match change {
            Change::Binary(a, b) => format!(
                "changed (binary; bytes differ, sha256 {} -> {})",
                short(a),
                short(b)
            ),
            other => word(other).to_owned(),
        };
        self.record(file.to_owned(), what.clone(), change);
        if summary {
            if !matches!(change, Change::Unchanged) {
                writeln!(out, "{:<9}{file}", what.split(' ').next().unwrap_or(""))?;
            }
            return Ok(());
        }
        match target {
            Some(t) => writeln!(out, "  {}: {what}", t.extension())?,
            None => writeln!(out, "{file}: {what}")?,
        }
        if let Change::Text(text) = change {
            write!(out, "{text}")?;
        }
        Ok(())
    }
}

fn word(change: &Change) -> &'static str {
    match change {
        Change::Unchanged => "unchanged",
        Change::Added => "added",
        Change::Removed => "removed",
        Change::Text(_) | Change::Binary(..) => "changed",
    }
}

fn short(sha: &Option<String>) -> &str {
    sha.as_deref().map_or("?", |s| s.get(..12).unwrap_or(s))
}

/// What `assao diff` reads from a bundle directory.
struct BundleView {
    dir: PathBuf,
    manifest_text: String,
    /// Slug → emitted target → the manifest's SHA-256 of the file.
    modules: BTreeMap<String, BTreeMap<Target, Option<String>>>,
    /// The presets' definitions, in manifest order.
    presets: Vec<Preset>,
}

impl BundleView {
    fn load(dir: &Path) -> Result<BundleView> {
        if !dir.is_dir() {
            bail!(
                "{}: not a directory (expected a bundle written by `assao build`)",
                dir.display()
            );
        }
        let path = dir.join(MANIFEST);
        let text = match assao_compiler::files::read_text_file(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
                "{}: not an ASSAO bundle (no {MANIFEST}; bundles are written by `assao build`)",
                dir.display()
            ),
            Err(e) => return Err(e).with_context(|| format!("{}: cannot read", path.display())),
        };
        let manifest =
            Manifest::parse(&path.display().to_string(), &text).map_err(|e| anyhow!("{e}"))?;
        let mut modules = BTreeMap::new();
        for (i, module) in manifest.modules.iter().enumerate() {
            let slug = &module.slug;
            let place = |field: &str, what: &str| {
                anyhow!("{}: field `modules[{i}].{field}` {what}", path.display())
            };
            if slug.is_empty() || slug.contains(['/', '\\']) || slug.starts_with('.') {
                return Err(place("slug", "is not a module slug"));
            }
            let mut targets = BTreeMap::new();
            for (j, entry) in module.targets.iter().enumerate() {
                // Skipped targets have no file.
                let Some(file) = &entry.file else { continue };
                if *file != module_file(slug, entry.target) {
                    return Err(place(
                        &format!("targets[{j}].file"),
                        "names no target file of this module",
                    ));
                }
                targets.insert(entry.target, entry.sha256.clone());
            }
            modules.insert(slug.clone(), targets);
        }
        let presets = manifest
            .presets
            .iter()
            .map(|p| preset(&path, p))
            .collect::<Result<_>>()?;
        Ok(BundleView {
            dir: dir.to_owned(),
            manifest_text: text,
            modules,
            presets,
        })
    }
}

/// A preset's definition from its manifest entry. The manifest holds every field of
/// [`Preset`], so nothing falls back to the built-in presets (a custom preset renders as it
/// was built).
fn preset(path: &Path, p: &PresetEntry) -> Result<Preset> {
    p.settings
        .validate()
        .map_err(|e| anyhow!("{}: preset `{}`: {e}", path.display(), p.name))?;
    let preset = Preset {
        name: p.name.clone(),
        quality: p.quality,
        features: p.features,
        radius_multiplier: p.radius_multiplier,
        near_limit_multiplier: p.near_limit_multiplier,
        settings: p.settings,
    };
    preset
        .check()
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(preset)
}

/// How a preset is rendered: the first of compute with supplied normals, compute with
/// reconstructed ones, then the fragment stage likewise, whose every module (f32 depths) both
/// bundles hold as WGSL; `None` when no such combination exists (a bundle of f16-depth
/// modules only, say).
fn render_path(
    preset: &Preset,
    old: &BundleView,
    new: &BundleView,
) -> Option<(Stage, NormalSource)> {
    let holds = |b: &BundleView, slug: &str| {
        b.modules
            .get(slug)
            .is_some_and(|targets| targets.contains_key(&Target::Wgsl))
    };
    [Stage::Compute, Stage::Fragment]
        .into_iter()
        .flat_map(|stage| {
            [NormalSource::Supplied, NormalSource::Reconstructed].map(|normals| (stage, normals))
        })
        .find(|&(stage, normals)| {
            preset
                .try_permutation(normals, DepthPrecision::F32)
                .is_ok_and(|perm| {
                    perm.pass_keys(stage)
                        .iter()
                        .all(|k| holds(old, &k.slug()) && holds(new, &k.slug()))
                })
        })
}

/// Renders every preset both bundles hold on every built-in scene with each bundle's shaders;
/// whether anything differs.
fn render_all(
    args: &DiffArgs,
    size: [u32; 2],
    old: &BundleView,
    new: &BundleView,
    out: &mut impl Write,
    mut page: Option<&mut Page>,
) -> Result<bool> {
    let mut differs = false;
    // A line of the report that the page shows too.
    let mut note = |out: &mut dyn Write, line: String| -> Result<()> {
        writeln!(out, "{line}")?;
        if let Some(page) = page.as_deref_mut() {
            page.notes.push(line);
        }
        Ok(())
    };
    let old_names: BTreeSet<&str> = old.presets.iter().map(|p| p.name.as_str()).collect();
    let new_names: BTreeSet<&str> = new.presets.iter().map(|p| p.name.as_str()).collect();
    for (names, other, side) in [
        (&old_names, &new_names, "OLD"),
        (&new_names, &old_names, "NEW"),
    ] {
        for name in names.difference(other) {
            differs = true;
            note(out, format!("preset {name}: only in {side}, not rendered"))?;
        }
    }
    // Both renders use the NEW bundle's definition (quality, features, settings), so only the
    // shaders differ; a definition that changed is reported as a difference of its own.
    let presets: Vec<&Preset> = new
        .presets
        .iter()
        .filter(|p| old_names.contains(p.name.as_str()))
        .collect();
    for preset in &presets {
        if old
            .presets
            .iter()
            .any(|o| o.name == preset.name && o != *preset)
        {
            differs = true;
            note(
                out,
                format!(
                    "preset {}: its definition differs between the manifests (both rendered with NEW's)",
                    preset.name
                ),
            )?;
        }
    }
    if presets.is_empty() {
        note(out, "renders: no preset in both bundles".into())?;
        return Ok(differs);
    }
    let mut rendered = Vec::new();
    for preset in presets {
        match render_path(preset, old, new) {
            Some(path) => rendered.push((preset, path)),
            None => note(
                out,
                format!(
                    "preset {}: the bundles do not both hold every module of one stage and normal source (f32 depths), not rendered",
                    preset.name
                ),
            )?,
        }
    }
    if rendered.is_empty() {
        note(out, "renders: no preset both bundles can render".into())?;
        return Ok(differs);
    }
    let (adapter, device, queue) = gpu::request_device()?;
    eprintln!("GPU: {}", gpu::summary(&adapter));
    let scenes = Scene::builtin();
    let per_px = if crate::memory::device_memory_is_host(&adapter) {
        crate::memory::DIFF_CPU_ADAPTER_BYTES_PER_PX
    } else {
        crate::memory::diff_gpu_host_bytes_per_px(scenes.len())
    };
    crate::memory::check("--size", size, per_px, 0, crate::memory::available())?;
    let effect = |dir: &Path, stage: Stage| {
        Effect::new(
            &device,
            &queue,
            EffectDesc {
                shaders: ShaderSource::Bundle(dir.to_owned()),
                stage,
                ..Default::default()
            },
        )
    };
    // OLD's and NEW's effect for each stage a preset renders in.
    let mut effects: BTreeMap<Stage, [Effect; 2]> = BTreeMap::new();
    for (_, (stage, _)) in &rendered {
        if !effects.contains_key(stage) {
            effects.insert(
                *stage,
                [effect(&old.dir, *stage)?, effect(&new.dir, *stage)?],
            );
        }
    }
    let (w, h) = (size[0], size[1]);
    if !args.summary {
        writeln!(
            out,
            "renders ({w}x{h}, default depth convention; compute with supplied normals where both bundles hold them), |NEW - OLD| in 1/255 steps:"
        )?;
    }
    let frames: Vec<_> = scenes
        .iter()
        .map(|scene| {
            let frame = scene.render(size, DepthConvention::default());
            let normals: Vec<[f32; 3]> = frame
                .normals_view
                .iter()
                .map(|n| n.map(|c| c * 0.5 + 0.5))
                .collect();
            (frame, normals)
        })
        .collect();
    let mut differing = 0;
    for &(preset, (stage, source)) in &rendered {
        let path = match (stage, source) {
            (Stage::Compute, NormalSource::Supplied) => String::new(),
            (stage, NormalSource::Supplied) => format!(" ({stage}, supplied normals)"),
            (stage, NormalSource::Reconstructed) => format!(" ({stage}, reconstructed normals)"),
        };
        let effects = effects
            .get_mut(&stage)
            .expect("an effect per stage rendered");
        for (scene, (frame, normals)) in scenes.iter().zip(&frames) {
            let input = OfflineInput {
                depth: &frame.device_depth,
                size,
                normals: (source == NormalSource::Supplied).then_some(normals.as_slice()),
                normals_unpack: [2.0, -1.0],
                normals_world_to_view: None,
                projection: frame.projection,
                clip_depth: Default::default(),
                scissor: None,
            };
            let mut ao = Vec::with_capacity(2);
            for (effect, (bundle, side)) in effects.iter_mut().zip([(old, "OLD"), (new, "NEW")]) {
                let bytes = offline::run(&device, &queue, effect, &input, preset, &preset.settings)
                    .with_context(|| {
                        format!(
                            "rendering preset {} on scene {} with {side} ({})",
                            preset.name,
                            scene.name,
                            bundle.dir.display()
                        )
                    })?;
                ao.push(bytes);
            }
            let d = Difference::of(&ao[0], &ao[1]);
            let line = format!(
                "{:<10} {:<16} rmse {:>8.4}  max {:>3}  differing {}/{}{path}",
                preset.name,
                scene.name,
                d.rmse,
                d.max,
                d.differing,
                ao[0].len()
            );
            if d.differing > 0 {
                differing += 1;
                if args.summary {
                    writeln!(out, "differs  {line}")?;
                }
            }
            if !args.summary {
                writeln!(out, "  {line}")?;
            }
            if let Some(dir) = &args.images {
                let path = dir.join(format!("{}.{}.png", preset.name, scene.name));
                images::save_grey(&path, size, &d.image)?;
            }
            if let Some(page) = page.as_deref_mut() {
                let [old_ao, new_ao]: [Vec<u8>; 2] = ao.try_into().expect("two renders");
                page.renders.push(RenderRow {
                    preset: preset.name.clone(),
                    scene: scene.name.clone(),
                    path: path.clone(),
                    rmse: d.rmse,
                    max: d.max,
                    differing: d.differing,
                    pixels: old_ao.len(),
                    old: old_ao,
                    new: new_ao,
                    difference: d.image,
                });
            }
        }
    }
    let total = rendered.len() * scenes.len();
    let counts = format!(
        "renders: {total} compared ({} presets x {} scenes, {w}x{h}): {differing} differ",
        rendered.len(),
        scenes.len()
    );
    writeln!(out, "{counts}")?;
    if let Some(page) = page {
        page.size = size;
        page.summary.push(counts);
    }
    if let Some(dir) = &args.images {
        writeln!(
            out,
            "wrote {total} difference images (|new - old| x 8) to {}",
            dir.display()
        )?;
    }
    Ok(differs || differing > 0)
}

/// NEW − OLD of two AO images, in 1/255 steps.
struct Difference {
    rmse: f64,
    max: u8,
    differing: usize,
    /// |new − old| × 8, clamped to 255.
    image: Vec<u8>,
}

impl Difference {
    fn of(old: &[u8], new: &[u8]) -> Difference {
        let mut sum = 0.0;
        let mut max = 0;
        let mut differing = 0;
        let image = old
            .iter()
            .zip(new)
            .map(|(&a, &b)| {
                let d = a.abs_diff(b);
                sum += f64::from(d) * f64::from(d);
                max = max.max(d);
                differing += usize::from(d != 0);
                d.saturating_mul(8)
            })
            .collect();
        Difference {
            rmse: (sum / old.len().max(1) as f64).sqrt(),
            max,
            differing,
            image,
        }
    }
}
