//! `assao build`: presets + templates -> bundle directory; with `--manifest`, only what an
//! engine manifest reaches, printing what was left out and why.

use anyhow::{bail, Context as _, Result};
use assao_compiler::bundle::EngineEntry;
use assao_compiler::{Bundle, BundleInputs, TemplateSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub fn build(
    presets: PathBuf,
    templates: Option<PathBuf>,
    out: PathBuf,
    check: Option<PathBuf>,
    manifest: Option<PathBuf>,
) -> Result<()> {
    let started = Instant::now();
    let local = PathBuf::from("templates");
    let templates = match templates.or_else(|| local.is_dir().then_some(local)) {
        Some(dir) => TemplateSet::from_dir(&dir)
            .with_context(|| format!("reading templates from {}", dir.display()))?,
        None => TemplateSet::embedded()?,
    };
    let inputs = match &manifest {
        Some(file) => BundleInputs::from_engine_manifest(file, templates)
            .with_context(|| format!("reading the engine manifest {}", file.display()))?,
        None => BundleInputs::load(&presets, templates)
            .with_context(|| format!("reading presets from {}", presets.display()))?,
    };
    let count = inputs.modules().len() as u64;
    let bar = crate::progress_bar(
        count,
        "{spinner} compiling {pos}/{len} modules {wide_bar} {elapsed}",
    );
    let bundle = Bundle::build(&inputs, &|| bar.inc(1));
    bar.finish_and_clear();
    let bundle = bundle?;
    let modules = bundle.manifest.modules.len();
    let files = bundle.files.len();
    if let (Some(file), Some(engine)) = (&manifest, &bundle.manifest.engine) {
        print_engine(file, engine, inputs.presets.len(), modules, files);
    }
    match check {
        Some(dir) => {
            let diffs = bundle.check(&dir)?;
            if diffs.is_empty() {
                println!(
                    "{} is up to date ({modules} modules, {files} files)",
                    dir.display()
                );
            } else {
                for d in &diffs {
                    println!("{d}");
                }
                bail!(
                    "{} is out of date with the templates and presets ({} differences); run `assao build --out {}`",
                    dir.display(),
                    diffs.len(),
                    dir.display()
                );
            }
        }
        None => {
            bundle.write(&out)?;
            println!(
                "wrote {} ({} presets, {modules} modules, {files} files) in {:.2} s",
                out.display(),
                inputs.presets.len(),
                started.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}

/// What an engine manifest selected, against the full matrix, and what it left out and why.
fn print_engine(file: &Path, e: &EngineEntry, presets: usize, modules: usize, files: usize) {
    let names = |v: Vec<&str>| v.join(", ");
    println!(
        "engine manifest {}: {presets} presets x {} normal sources ({}) x {} depth precisions ({}) = {} permutations (of {} valid)",
        file.display(),
        e.normal_sources.len(),
        names(e.normal_sources.iter().map(|n| n.name()).collect()),
        e.depth_precisions.len(),
        names(e.depth_precisions.iter().map(|d| d.name()).collect()),
        e.permutations,
        assao_model::Permutation::all().len(),
    );
    println!(
        "  {modules} modules (of {} valid keys, compute and fragment), {} targets ({}) of {}, {files} files",
        assao_model::Stage::ALL
            .iter()
            .map(|&s| assao_model::PassKey::all_in(s).len())
            .sum::<usize>(),
        e.targets.len(),
        names(e.targets.iter().map(|t| t.name()).collect()),
        assao_compiler::Target::ALL.len(),
    );
    println!("left out:");
    for r in &e.left_out {
        println!("  {}: {}", r.what, r.why);
    }
    println!("recorded, selecting nothing:");
    for r in &e.recorded {
        println!("  {}: {}", r.what, r.why);
    }
}
