//! `assao`: the command-line front end of the ASSAO toolkit. The only crate that prints or
//! walks directories on a user's behalf.
//!
//! ```text
//! assao build                      # presets/ -> bundle/
//! assao build --presets my.ron --out my-bundle
//! assao build --check bundle       # exit 1 if bundle/ is stale
//! assao render --scene ball_on_floor --preset high --size 640x360 --out ao.png
//! assao run --depth depth.exr --fov-y 60 --near 0.1 --out ao.png
//! assao sheet --out contact-sheet.png
//! assao fit                        # presets/calibrated/*.ron and fit.md
//! ```

mod bench;
mod build;
mod cache;
mod diff;
mod engine;
mod fit;
mod images;
mod inputs;
mod markup;
mod memory;
mod output;
mod projection;
mod render;
mod run;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "assao",
    version,
    about = "ASSAO permutation compiler and toolkit"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compile every permutation reachable from the presets into a bundle directory.
    Build {
        /// A preset directory (every *.ron in it) or a single preset file.
        #[arg(long, default_value = "presets")]
        presets: PathBuf,
        /// The template directory [default: `templates` if it exists here, else the templates
        /// built into the binary].
        #[arg(long)]
        templates: Option<PathBuf>,
        /// The bundle directory to write (replaced atomically; never a non-bundle directory).
        #[arg(long, default_value = "bundle")]
        out: PathBuf,
        /// Write nothing: say whether the bundle in DIR is up to date; exit 1 if not.
        #[arg(long, value_name = "DIR")]
        check: Option<PathBuf>,
        /// An engine manifest (RON): build only the permutations and targets it reaches, and
        /// say what was left out and why. Its presets replace `--presets`.
        #[arg(long, value_name = "FILE", conflicts_with = "presets")]
        manifest: Option<PathBuf>,
    },
    /// Render a scene's AO (built-in scene name or a scene RON file) to an image.
    Render(render::RenderArgs),
    /// A contact sheet: every built-in scene (rows) under every built-in preset (columns).
    Sheet(render::SheetArgs),
    /// Apply ASSAO to your own depth (and normal) buffers from EXR or 16-bit PNG files.
    Run(run::RunArgs),
    /// Speed against error: GPU time (timestamp queries) and error against the converged
    /// estimator and ray-traced visibility, for every preset and configuration.
    Bench(bench::BenchArgs),
    /// Two bench.csv files side by side (e.g. before and after a change, same GPU): GPU time,
    /// speed-up and errors per configuration, and per pass at each preset's first configuration.
    BenchCompare(bench::CompareArgs),
    /// Compare two bundles: a unified diff per changed module file, then the AO of every preset
    /// both hold on every built-in scene. Exit 0 if identical, 1 if anything differs, 2 on errors.
    Diff(diff::DiffArgs),
    /// One frame of a scene as plain files for a foreign host (depth, normals, every preset's
    /// uniform buffer, the CPU oracle's AO): what the web page and ports without this toolkit
    /// read.
    Inputs(inputs::InputsArgs),
    /// Calibrated presets: fit the settings that shape the AO to ray-traced visibility on
    /// some built-in scenes (CPU oracle), report on held-out ones, write presets/calibrated/.
    Fit(fit::FitArgs),
}

fn main() {
    quiet_device_select();
    let cli = Cli::parse();
    if let Err(e) = output::remove_temporaries_on_interrupt().and_then(|()| dispatch(cli)) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

/// Mesa's implicit Vulkan layer `VK_LAYER_MESA_device_select` asks the Wayland compositor which
/// GPU drives the display. Without a usable `XDG_RUNTIME_DIR` (a shell outside a desktop
/// session, a container, a CI job) there is no compositor to ask, and libwayland prints
/// "error: XDG_RUNTIME_DIR is invalid or not set in the environment." for each try although
/// nothing failed. Then the layer is switched off with Mesa's own `NODEVICE_SELECT=1`, unless
/// the user set that variable; wgpu picks the adapter either way. Runs first in `main`, before
/// any other thread exists.
fn quiet_device_select() {
    let runtime_dir = std::env::var_os("XDG_RUNTIME_DIR").map(std::path::PathBuf::from);
    let usable = runtime_dir.is_some_and(|dir| dir.is_dir());
    if !usable && std::env::var_os("NODEVICE_SELECT").is_none() {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Build {
            presets,
            templates,
            out,
            check,
            manifest,
        } => build::build(presets, templates, out, check, manifest),
        Command::Render(args) => render::render(args),
        Command::Sheet(args) => render::sheet(args),
        Command::Run(args) => run::run(args),
        Command::Bench(args) => bench::bench(args),
        Command::BenchCompare(args) => bench::compare(args),
        Command::Diff(args) => diff::diff(args),
        Command::Inputs(args) => inputs::inputs(args),
        Command::Fit(args) => fit::fit(args),
    }
}

/// A progress bar of `len` steps drawn with `template` on a terminal only (hidden when stderr
/// is a pipe or file, so logs stay clean).
pub(crate) fn progress_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal as _;
    let target = if std::io::stderr().is_terminal() {
        indicatif::ProgressDrawTarget::stderr()
    } else {
        indicatif::ProgressDrawTarget::hidden()
    };
    let bar = indicatif::ProgressBar::with_draw_target(Some(len), target);
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}
