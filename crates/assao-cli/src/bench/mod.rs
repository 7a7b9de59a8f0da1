//! `assao bench`: speed against error for every preset, from one command.
//!
//! For each configuration (preset × blur passes 0–6 × normals supplied or reconstructed, plus an
//! adaptive-limit sweep at Highest, with f32 depth storage; and each preset's defaults with f16
//! depth storage where the adapter has r16float storage) it measures, on the GPU:
//! - GPU time in total from timestamp queries at the frame's two ends (median and spread over
//!   `--frames` frames after `--warmup`), and per pass from as many other frames timestamped
//!   around every pass, at each `--sizes` resolution, on every built-in scene;
//! - CPU time to record a frame, and the texture memory the effect allocates;
//!
//! and, at `--error-size`, the error of the GPU's AO against (a) the converged estimator (the
//! same estimator with many taps, full resolution, no blur: sampling error) and (b) ray-traced
//! radius-limited visibility (model bias plus sampling error), with the settings that make (b)
//! comparable (effective strength 1, power 1, clamp 1, no fade; ground-truth.md). References
//! are cached on disk, keyed by scene, resolution, settings and ray or tap count.
//!
//! Before the configurations it measures the GPU's limits (`limits`: fetch rates, store rates,
//! bandwidth; after `--settle-seconds` of load, each repeated until two rounds agree) for the
//! cost model (`model`), whose bound a time below 0.9× of it does not trust; wherever the timer had to create scene inputs or an effect
//! (CPU work that idles the GPU), it runs `--settle-seconds` of untimed frames first.
//!
//! Outputs `bench.md`, `bench.csv` and `bench.svg` (GPU time against error, Pareto front
//! marked) in `--out`, each naming the adapter, driver and backend.

mod compare;
mod configs;
mod errors;
mod limits;
mod model;
mod plot;
mod report;
mod timing;
mod trust;

use anyhow::{Context as _, Result};
use assao_reference::scene::Scene;
use assao_runtime::gpu;
use std::path::PathBuf;
use std::time::Instant;

pub use compare::{compare, CompareArgs};
pub use configs::Config;

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Timing resolutions.
    #[arg(long, default_value = "1920x1080,3840x2160", value_delimiter = ',')]
    pub sizes: Vec<String>,
    /// Timed frames per configuration, scene and size (after the warm-up).
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: u32,
    #[arg(long, default_value_t = 10)]
    pub warmup: u32,
    /// Resolution at which errors are computed (the CPU references are costly).
    #[arg(long, default_value = "256x144", value_name = "WxH")]
    pub error_size: String,
    /// Rays per pixel of the ray-traced reference.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..))]
    pub rays: u32,
    /// Taps of the converged estimator.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=assao_reference::oracle::MAX_CONVERGED_TAPS as i64))]
    pub taps: u32,
    /// Pixels within this many of the image border are not counted in the errors (their
    /// kernels leave the screen).
    #[arg(long, default_value_t = 8)]
    pub border: u32,
    /// Only these scenes (default: every built-in scene).
    #[arg(long, value_delimiter = ',')]
    pub scenes: Vec<String>,
    /// Only these built-in presets (default: all five), e.g. `lowest` for a change that
    /// touches Lowest's passes only.
    #[arg(long, value_delimiter = ',')]
    pub presets: Vec<String>,
    /// A reduced configuration set (each preset at its default settings, both normal sources):
    /// for a quick look, not for the committed report.
    #[arg(long)]
    pub quick: bool,
    /// Measure only the errors (no timing): for machines without a GPU worth timing.
    #[arg(long)]
    pub errors_only: bool,
    /// Seconds of untimed frames before timing at a size or depth precision whose inputs or
    /// effect were just created (that CPU work idles the GPU), so that the GPU has raised its
    /// clocks again (without it such configurations measured slow: docs/performance.md,
    /// "Measured design choices").
    #[arg(long, default_value_t = 2.0)]
    pub settle_seconds: f64,
    /// Timed dispatches in each round of a limit microbenchmark (fetch rate per format, store
    /// rate, bandwidth); a round's median is its result, and rounds repeat until two
    /// consecutive ones agree within 2 %.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..))]
    pub limit_runs: u32,
    /// Also measure the calibrated presets in this directory (`<preset>.ron`, written by
    /// `assao fit`); default: `presets/calibrated` where it exists.
    #[arg(long, value_name = "DIR")]
    pub calibrated: Option<PathBuf>,
    /// Where the references are cached.
    #[arg(long, default_value = ".assao-cache")]
    pub cache: PathBuf,
    /// Output directory for bench.md, bench.csv and bench.svg.
    #[arg(long, default_value = "bench-report")]
    pub out: PathBuf,
}

pub fn bench(args: BenchArgs) -> Result<()> {
    let started = Instant::now();
    // Before any work: a report that cannot be written is refused now, not at the end.
    crate::output::check_dir("--out", &args.out)?;
    crate::output::check_dir("--cache", &args.cache)?;
    let sizes: Vec<[u32; 2]> = if args.errors_only {
        Vec::new()
    } else {
        args.sizes
            .iter()
            .map(|s| crate::render::parse_size("--sizes", s))
            .collect::<Result<_>>()?
    };
    let error_size = crate::render::parse_size("--error-size", &args.error_size)?;
    configs::check_presets(&args.presets)?;
    let border_limit = assao_reference::metrics::border_limit(error_size);
    if args.border >= border_limit {
        anyhow::bail!(
            "--border {}: leaves no pixel of the {}x{} error images to count; it must be below {border_limit}",
            args.border,
            error_size[0],
            error_size[1],
        );
    }
    if !(args.settle_seconds.is_finite() && args.settle_seconds >= 0.0) {
        anyhow::bail!(
            "--settle-seconds {}: must be 0 or more",
            args.settle_seconds
        );
    }
    let scenes: Vec<Scene> = if args.scenes.is_empty() {
        Scene::builtin()
    } else {
        args.scenes
            .iter()
            .map(|s| crate::render::load_scene(s))
            .collect::<Result<_>>()?
    };
    let (adapter, device, queue) = gpu::request_device()?;
    let summary = gpu::summary(&adapter);
    eprintln!("GPU: {summary}");
    if !args.errors_only && !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
        anyhow::bail!("the adapter has no timestamp queries ({summary}); `assao bench` needs them");
    }
    for s in &sizes {
        assao_runtime::check_viewport(&device, *s)
            .with_context(|| format!("--sizes {}x{} on {summary}", s[0], s[1]))?;
    }
    // The f16 axis needs r16float storage textures.
    let f16 = assao_runtime::supports_f16_storage(&device);
    if !f16 {
        eprintln!("note: no r16float storage on this adapter: f16 depth configurations skipped");
    }
    let mut configs = configs::all(args.quick, f16);
    let calibrated_dir = match &args.calibrated {
        Some(dir) if !dir.is_dir() => {
            anyhow::bail!("--calibrated {}: not a directory", dir.display())
        }
        Some(dir) => Some(dir.clone()),
        None => Some(PathBuf::from("presets/calibrated")).filter(|d| d.is_dir()),
    };
    match &calibrated_dir {
        Some(dir) => {
            let found = configs::calibrated(dir)
                .with_context(|| format!("--calibrated {}", dir.display()))?;
            eprintln!(
                "{} calibrated presets from {}",
                found.len() / 2,
                dir.display()
            );
            // Before the sweeps, so that an interrupted run has measured them.
            let sweeps = configs
                .iter()
                .position(|c| c.settings != c.preset.settings)
                .unwrap_or(configs.len());
            configs.splice(sweeps..sweeps, found);
        }
        None => eprintln!("note: no presets/calibrated here: no calibrated presets measured"),
    }
    let configs = configs::only_presets(configs, &args.presets);
    let presets: std::collections::BTreeSet<&str> =
        configs.iter().map(|c| c.preset.name.as_str()).collect();
    crate::memory::check_bench(
        &sizes,
        error_size,
        scenes.len(),
        presets.len(),
        crate::memory::device_memory_is_host(&adapter),
        crate::memory::available(),
    )?;
    eprintln!(
        "{} configurations x {} scenes x {} sizes, {} timed frames each",
        configs.len(),
        scenes.len(),
        sizes.len(),
        args.frames
    );

    // The compute modules of every configuration: embedded for the built-in presets, rendered
    // and validated here for the variants.
    let mut keys = Vec::new();
    for c in &configs {
        for normals in [
            assao_model::NormalSource::Supplied,
            assao_model::NormalSource::Reconstructed,
        ] {
            let permutation = c.preset.try_permutation(normals, c.depth)?;
            keys.extend(permutation.pass_keys(assao_model::Stage::Compute));
        }
    }
    keys.sort();
    keys.dedup();
    let shaders = crate::engine::shaders_for(&keys)?;

    let references = errors::References::build(&scenes, &configs, error_size, &args)
        .context("building the reference images")?;
    eprintln!(
        "references ready after {:.1} s",
        started.elapsed().as_secs_f64()
    );
    // The machine's limits on the same GPU, at the half size of the largest timed viewport.
    let limits = match sizes.iter().max_by_key(|s| s[0] as u64 * s[1] as u64) {
        Some(&largest) => {
            let [_, half, _] = assao_model::uniforms::sizes(largest);
            let l = limits::measure(&device, &queue, half, args.limit_runs, args.settle_seconds)
                .context("measuring the fetch rates, store rates and bandwidth")?;
            eprintln!("limits: {l}");
            Some(l)
        }
        None => None,
    };
    let meta_now = || {
        meta(
            &args,
            &summary,
            &scenes,
            &references,
            &limits,
            started,
            error_size,
        )
    };
    let mut model = model::Model::new()?;
    let mut rows = Vec::new();
    let mut timer = timing::Timer::new(&device, &queue, args.settle_seconds, shaders.clone())?;
    let mut error_effects = std::collections::HashMap::new();
    for (c, config) in configs.iter().enumerate() {
        let error_effect = match error_effects.entry(config.depth) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => {
                let desc = assao_runtime::EffectDesc {
                    depth_precision: config.depth,
                    shaders: shaders.clone(),
                    ..Default::default()
                };
                e.insert(assao_runtime::Effect::new(&device, &queue, desc)?)
            }
        };
        let errors = errors::measure(&device, &queue, error_effect, config, &references)?;
        let mut timings = Vec::new();
        if let Some(limits) = &limits {
            for &size in &sizes {
                timings.push(timer.time(
                    config,
                    &scenes,
                    size,
                    args.warmup,
                    args.frames,
                    &mut model,
                    limits,
                )?);
            }
        }
        eprintln!(
            "[{}/{}] {}: {}",
            c + 1,
            configs.len(),
            config.name(),
            timings
                .iter()
                .map(|t| format!("{}x{} {:.3} ms", t.size[0], t.size[1], t.total.median_ms))
                .collect::<Vec<_>>()
                .join(", ")
        );
        rows.push(report::Row {
            config: config.clone(),
            timings,
            errors,
        });
        // The reports are rewritten after every configuration, so an interrupted run still
        // leaves complete files for what it measured (they say how many configurations).
        report::write(&args.out, &meta_now(), &rows)?;
    }
    report::write(&args.out, &meta_now(), &rows)?;
    println!(
        "wrote {} (bench.md, bench.csv, bench.svg) in {:.0} s",
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn meta(
    args: &BenchArgs,
    adapter: &gpu::AdapterSummary,
    scenes: &[Scene],
    references: &errors::References,
    limits: &Option<limits::Limits>,
    started: Instant,
    error_size: [u32; 2],
) -> report::Meta {
    report::Meta {
        adapter: adapter.clone(),
        command: std::env::args().collect::<Vec<_>>().join(" "),
        frames: args.frames,
        warmup: args.warmup,
        error_size,
        rays: args.rays,
        taps: args.taps,
        border: args.border,
        scenes: scenes.iter().map(|s| s.name.clone()).collect(),
        model_bias: references.model_bias(),
        limits: limits.clone(),
        seconds: started.elapsed().as_secs_f64(),
    }
}
