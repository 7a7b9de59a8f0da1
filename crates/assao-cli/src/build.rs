//! `assao build`: presets + templates -> bundle directory.

use anyhow::{bail, Context as _, Result};
use assao_compiler::{Bundle, BundleInputs, TemplateSet};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

pub fn build(
    presets: PathBuf,
    templates: Option<PathBuf>,
    out: PathBuf,
    check: Option<PathBuf>,
) -> Result<()> {
    let started = Instant::now();
    let local = PathBuf::from("templates");
    let templates = match templates.or_else(|| local.is_dir().then_some(local)) {
        Some(dir) => TemplateSet::from_dir(&dir)
            .with_context(|| format!("reading templates from {}", dir.display()))?,
        None => TemplateSet::embedded()?,
    };
    let inputs = BundleInputs::load(&presets, templates)
        .with_context(|| format!("reading presets from {}", presets.display()))?;
    let count = inputs.modules().len() as u64;
    let bar = ProgressBar::with_draw_target(
        Some(count),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} compiling {pos}/{len} modules {wide_bar} {elapsed}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let bundle = Bundle::build(&inputs, &|| bar.inc(1));
    bar.finish_and_clear();
    let bundle = bundle?;
    let modules = bundle.manifest.modules.len();
    let files = bundle.files.len();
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
