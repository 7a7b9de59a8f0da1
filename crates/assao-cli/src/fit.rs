//! `assao fit`: calibrated presets. For each preset it searches the settings that shape the
//! AO (shadow multiplier, power and clamp, radius, horizon-angle threshold, detail strength)
//! for the lowest RMSE of the CPU oracle's output against ray-traced radius-limited
//! visibility, on some built-in scenes, and reports on the others, which it never looks at
//! while fitting.
//!
//! ```text
//! assao fit                                  # presets/calibrated/*.ron and fit.md
//! assao fit --presets high --size 96x54 --evaluations 40 --out /tmp/cal
//! ```
//!
//! - The truth is fixed by the shipped preset: visibility within its nominal world radius
//!   (settings radius × radius multiplier); the estimator's own radius is a fitted parameter.
//! - The objective is the mean over the fit scenes of the interior RMSE (sky and a `--border`
//!   band excluded, `metrics::valid_mask`); the report gives the border band too.
//! - The fade is off while fitting (as `metrics::comparable` has it); the written presets keep
//!   the shipped fade and say so.
//! - The search starts from the better of the shipped settings and the comparable ones (what
//!   `assao bench` measures), so it never ends worse than either.
//! - Deterministic: the same options give byte-identical files (no times, no paths); the
//!   work runs on every core, but the results do not depend on how many.

mod data;
mod diagnosis;
mod preset_file;
mod report;
mod search;

use anyhow::{bail, Context as _, Result};
use assao_reference::metrics;
use assao_reference::scene::Scene;
use assao_runtime::{Preset, Settings};
use data::{Errors, Role, SceneData};
use indicatif::ProgressBar;
use std::path::PathBuf;

/// The default fit scenes: a corner, steps and columns (contact creases, open edges, gaps).
const FIT_SCENES: &str = "room_corner,stairs,pillars";
/// The default held-out scenes: a sphere, a tilted plane, a mixed arrangement, and geometry
/// with sky behind it (every built-in scene is used).
const HOLDOUT_SCENES: &str = "ball_on_floor,oblique_plane,clutter,sky";
/// The RMSE the calibrated presets aim at on the held-out scenes (issue 35).
pub const TARGET_RMSE: f64 = 0.07;

#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// Built-in presets to calibrate (default: all five).
    #[arg(long, value_delimiter = ',')]
    pub presets: Vec<String>,
    /// Built-in scenes the settings are fitted on.
    #[arg(long, value_delimiter = ',', default_value = FIT_SCENES)]
    pub fit_scenes: Vec<String>,
    /// Built-in scenes only reported on (never used by the search).
    #[arg(long, value_delimiter = ',', default_value = HOLDOUT_SCENES)]
    pub holdout_scenes: Vec<String>,
    /// Resolution of the scenes, the estimator and the truth (the default is `assao bench`'s
    /// `--error-size`).
    #[arg(long, default_value = "256x144", value_name = "WxH")]
    pub size: String,
    /// Rays per pixel of the ray-traced truth.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..=1 << 20))]
    pub rays: u32,
    /// Pixels within this many of the image border are the border band: not fitted, reported
    /// apart.
    #[arg(long, default_value_t = 8)]
    pub border: u32,
    /// Evaluations of the search per preset (each runs the oracle on every fit scene), besides
    /// its two starting points.
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub evaluations: u32,
    /// The normals the estimator gets.
    #[arg(long, value_enum, default_value = "supplied")]
    pub normals: crate::render::NormalsChoice,
    /// Taps of the converged estimator the report's diagnosis compares with.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=assao_reference::oracle::MAX_CONVERGED_TAPS as i64))]
    pub taps: u32,
    /// Where the ray-traced truth is cached.
    #[arg(long, default_value = ".assao-cache")]
    pub cache: PathBuf,
    /// Directory of the calibrated presets (`<preset>.ron`).
    #[arg(long, default_value = "presets/calibrated")]
    pub out: PathBuf,
    /// The Markdown report (default: `<out>/fit.md`).
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
}

/// The options that shape the result, checked; the report and the presets' headers state
/// them (as the canonical command line, without output or cache paths).
pub struct Meta {
    pub presets: Vec<String>,
    pub fit_scenes: Vec<String>,
    pub holdout_scenes: Vec<String>,
    pub size: [u32; 2],
    pub rays: u32,
    pub border: u32,
    pub evaluations: u32,
    pub supplied: bool,
    pub taps: u32,
}

impl Meta {
    pub fn normals(&self) -> &'static str {
        if self.supplied {
            "supplied"
        } else {
            "reconstructed"
        }
    }

    /// The command that reproduces the numbers (outputs and cache left out).
    pub fn command(&self) -> String {
        format!(
            "assao fit --presets {} --fit-scenes {} --holdout-scenes {} --size {}x{} --rays {} \
             --border {} --evaluations {} --normals {} --taps {}",
            self.presets.join(","),
            self.fit_scenes.join(","),
            self.holdout_scenes.join(","),
            self.size[0],
            self.size[1],
            self.rays,
            self.border,
            self.evaluations,
            self.normals(),
            self.taps,
        )
    }
}

/// Everything measured for one preset: its settings before and after and their errors.
pub struct PresetFit {
    /// The shipped preset.
    pub preset: Preset,
    /// The truth's world radius (the shipped settings radius × radius multiplier).
    pub radius: f64,
    /// The searched settings.
    pub params: Vec<search::Param>,
    /// The shipped settings with the fade off.
    pub shipped: Settings,
    /// `metrics::comparable` of the shipped settings.
    pub comparable: Settings,
    /// The fitted settings (fade off).
    pub fitted: Settings,
    /// Which start the search took: "shipped" or "comparable".
    pub start: &'static str,
    pub search: search::Outcome,
    /// Per scene, fit scenes first.
    pub rows: Vec<Row>,
    pub diagnosis: diagnosis::Diagnosis,
}

/// One scene's errors under the three settings.
pub struct Row {
    /// The scene's name.
    pub scene: String,
    /// Fitted on or held out.
    pub role: Role,
    /// Shipped, comparable, fitted.
    pub errors: [Errors; 3],
    /// The truth's mean occlusion (1 − visibility) over the interior: how much AO there is
    /// to get right.
    pub occlusion: f64,
}

/// Names in `list` (the value of `option`) as built-in scenes, each once.
fn scenes_named(option: &str, list: &[String]) -> Result<Vec<Scene>> {
    let mut scenes: Vec<Scene> = Vec::new();
    for name in list.iter().map(|n| n.trim()) {
        let Some(scene) = Scene::builtin_named(name) else {
            let names: Vec<String> = Scene::builtin().into_iter().map(|s| s.name).collect();
            bail!(
                "{option} {name}: not a built-in scene (valid: {})",
                names.join(", ")
            );
        };
        if scenes.iter().any(|s| s.name == scene.name) {
            bail!("{option} {name}: named twice");
        }
        scenes.push(scene);
    }
    if scenes.is_empty() {
        bail!("{option}: give at least one built-in scene");
    }
    Ok(scenes)
}

/// The presets of `--presets` (empty: every built-in one), each once, in the order given.
fn presets_named(list: &[String]) -> Result<Vec<Preset>> {
    if list.is_empty() {
        return Ok(Preset::builtin());
    }
    let known: Vec<String> = Preset::builtin().into_iter().map(|p| p.name).collect();
    let mut presets: Vec<Preset> = Vec::new();
    for name in list.iter().map(|n| n.trim()) {
        let Some(preset) = Preset::builtin_named(name) else {
            bail!(
                "--presets {name}: not a built-in preset (valid: {})",
                known.join(", ")
            );
        };
        if presets.iter().any(|p| p.name == preset.name) {
            bail!("--presets {name}: named twice");
        }
        presets.push(preset);
    }
    Ok(presets)
}

/// Bytes a pixel the fit holds: each scene's render (48), encoded normals (12), truth (4),
/// masks (2) and the diagnosis's pooled copies of its output, converged estimate, truth and
/// mask (13 and the images they come from, 8), rounded up to 96; and each thread's oracle run
/// (`CPU_ORACLE_BYTES_PER_PX`). Derived from those buffers, not measured.
fn bytes_per_px(scenes: usize, threads: usize) -> u64 {
    scenes as u64 * 96 + threads as u64 * crate::memory::CPU_ORACLE_BYTES_PER_PX
}

/// `assao fit`: checks every option before any work, fits each preset in turn (writing its
/// file as soon as it is done), then writes the report.
pub fn fit(args: FitArgs) -> Result<()> {
    let size = crate::render::parse_size("--size", &args.size)?;
    let border_limit = metrics::border_limit(size);
    if args.border >= border_limit {
        bail!(
            "--border {}: leaves no interior pixel in a {}x{} image; it must be below \
             {border_limit}",
            args.border,
            size[0],
            size[1]
        );
    }
    let presets = presets_named(&args.presets)?;
    let fit_scenes = scenes_named("--fit-scenes", &args.fit_scenes)?;
    let holdout_scenes = scenes_named("--holdout-scenes", &args.holdout_scenes)?;
    if let Some(s) = holdout_scenes
        .iter()
        .find(|h| fit_scenes.iter().any(|f| f.name == h.name))
    {
        bail!(
            "--holdout-scenes {}: also a fit scene; a held-out scene must not be fitted on",
            s.name
        );
    }
    let report_path = args
        .report
        .clone()
        .unwrap_or_else(|| args.out.join("fit.md"));
    // Before any work: outputs that cannot be written are refused now.
    crate::output::check_dir("--out", &args.out)?;
    crate::output::check_dir("--cache", &args.cache)?;
    crate::output::check(&report_path).context("--report")?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let scene_count = fit_scenes.len() + holdout_scenes.len();
    crate::memory::check(
        "--size",
        size,
        bytes_per_px(scene_count, threads),
        0,
        crate::memory::available(),
    )?;
    let meta = Meta {
        presets: presets.iter().map(|p| p.name.clone()).collect(),
        fit_scenes: fit_scenes.iter().map(|s| s.name.clone()).collect(),
        holdout_scenes: holdout_scenes.iter().map(|s| s.name.clone()).collect(),
        size,
        rays: args.rays,
        border: args.border,
        evaluations: args.evaluations,
        supplied: args.normals == crate::render::NormalsChoice::Supplied,
        taps: args.taps,
    };

    let supplied = meta.supplied;
    let roles = fit_scenes
        .into_iter()
        .map(|s| (s, Role::Fit))
        .chain(holdout_scenes.into_iter().map(|s| (s, Role::HeldOut)));
    let scenes: Vec<SceneData> = roles
        .map(|(s, role)| SceneData::new(s, role, size, args.border, supplied))
        .collect();
    for s in &scenes {
        if s.interior_pixels() == 0 {
            let option = match s.role {
                Role::Fit => "--fit-scenes",
                Role::HeldOut => "--holdout-scenes",
            };
            bail!(
                "{option} {}: no interior pixel to compare at {}x{} with --border {} (the \
                 scene is sky there)",
                s.scene.name,
                size[0],
                size[1],
                args.border
            );
        }
    }
    eprintln!(
        "fitting {} presets on {} at {}x{} ({} evaluations each); held out: {}",
        presets.len(),
        meta.fit_scenes.join(", "),
        size[0],
        size[1],
        args.evaluations,
        meta.holdout_scenes.join(", ")
    );

    let mut fits = Vec::new();
    for preset in &presets {
        let result = fit_preset(preset, &scenes, &meta, &args)?;
        let text = preset_file::preset_file(&result, &meta);
        let path = args.out.join(format!("{}.ron", preset.name));
        // The file must load back as the preset it describes.
        let parsed = Preset::parse(&preset.name, &path.display().to_string(), &text)
            .with_context(|| format!("the calibrated {} preset (a tool bug)", preset.name))?;
        if parsed.settings != preset_file::written_settings(&result) {
            bail!(
                "the calibrated {} preset reads back with other settings (a tool bug)",
                preset.name
            );
        }
        crate::output::write_bytes(&path, text)?;
        fits.push(result);
    }
    crate::output::write_bytes(&report_path, report::markdown(&fits, &meta))?;
    println!(
        "wrote {} ({} presets) and {}",
        args.out.display(),
        fits.len(),
        report_path.display()
    );
    for f in &fits {
        let mean = |which: usize| report::held_out_mean(f, which, |e| e.interior.rmse);
        println!(
            "  {}: held-out interior RMSE {:.4} shipped, {:.4} comparable, {:.4} fitted{}",
            f.preset.name,
            mean(0),
            mean(1),
            mean(2),
            if mean(2) <= TARGET_RMSE {
                " (target met)"
            } else {
                ""
            }
        );
    }
    Ok(())
}

/// The progress bar of one preset's search: shown on a terminal only.
fn progress_bar(preset: &str, budget: u32) -> ProgressBar {
    let bar = crate::progress_bar(
        u64::from(budget),
        "{spinner} fitting {prefix} {wide_bar} {pos}/{len} evaluations, {msg} {elapsed}",
    );
    bar.set_prefix(preset.to_owned());
    bar
}

/// Fits one preset and measures it before and after on every scene.
fn fit_preset(
    preset: &Preset,
    scenes: &[SceneData],
    meta: &Meta,
    args: &FitArgs,
) -> Result<PresetFit> {
    let radius = f64::from(preset.settings.radius) * f64::from(preset.radius_multiplier);
    let truths: Vec<Vec<f32>> = scenes
        .iter()
        .map(|s| data::truth(s, radius, meta.rays, &args.cache))
        .collect::<Result<_>>()
        .context("ray tracing the truth")?;
    let fit_idx: Vec<usize> = (0..scenes.len())
        .filter(|&i| scenes[i].role == Role::Fit)
        .collect();
    let fit_scenes: Vec<&SceneData> = fit_idx.iter().map(|&i| &scenes[i]).collect();
    let fit_truths: Vec<&[f32]> = fit_idx.iter().map(|&i| truths[i].as_slice()).collect();

    let shipped = metrics::no_fade(&preset.settings);
    let comparable = metrics::comparable(&preset.settings);
    let starts = data::evaluate(&fit_scenes, &fit_truths, preset, &[shipped, comparable])?;
    let (shipped_value, comparable_value) =
        (data::objective(&starts[0]), data::objective(&starts[1]));
    let (start, start_name, start_value) = if comparable_value < shipped_value {
        (comparable, "comparable", comparable_value)
    } else {
        (shipped, "shipped", shipped_value)
    };
    let params = search::parameters(preset, &start);
    let bar = progress_bar(&preset.name, meta.evaluations);
    let mut objective = |points: &[Settings]| -> Result<Vec<f64>> {
        let errors = data::evaluate(&fit_scenes, &fit_truths, preset, points)?;
        Ok(errors.iter().map(|e| data::objective(e)).collect())
    };
    let mut progress = |used: u32, best: f64| {
        bar.set_position(u64::from(used));
        bar.set_message(format!("fit-scene RMSE {best:.4}"));
    };
    progress(0, start_value);
    let outcome = search::minimise(
        start,
        start_value,
        &params,
        meta.evaluations,
        &mut objective,
        &mut progress,
    );
    bar.finish_and_clear();
    let outcome = outcome?;
    eprintln!(
        "{}: fit-scene interior RMSE {:.4} (shipped), {:.4} (comparable) -> {:.4} after {} \
         evaluations{}",
        preset.name,
        shipped_value,
        comparable_value,
        outcome.best_value,
        outcome.evaluations,
        if outcome.settled {
            " (settled)"
        } else {
            " (budget spent)"
        }
    );

    // Every scene under the three settings.
    let all: Vec<&SceneData> = scenes.iter().collect();
    let all_truths: Vec<&[f32]> = truths.iter().map(Vec::as_slice).collect();
    let fitted = outcome.best;
    let per = data::evaluate(&all, &all_truths, preset, &[shipped, comparable, fitted])?;
    let rows = scenes
        .iter()
        .enumerate()
        .map(|(s, d)| {
            let ones = vec![1.0; truths[s].len()];
            let occlusion = metrics::compare(&ones, &truths[s], &d.interior)
                .map_or(f64::NAN, |m| m.mean_signed);
            Row {
                scene: d.scene.name.clone(),
                role: d.role,
                errors: [per[0][s], per[1][s], per[2][s]],
                occlusion,
            }
        })
        .collect();
    let held: Vec<usize> = (0..scenes.len())
        .filter(|&i| scenes[i].role == Role::HeldOut)
        .collect();
    let diagnosis = diagnosis::diagnose(preset, &fitted, scenes, &truths, &held, meta.taps)?;
    Ok(PresetFit {
        preset: preset.clone(),
        radius,
        params,
        shipped,
        comparable,
        fitted,
        start: start_name,
        search: outcome,
        rows,
        diagnosis,
    })
}
