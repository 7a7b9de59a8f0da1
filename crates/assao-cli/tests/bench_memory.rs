//! The per-pixel memory figure `assao bench` checks `--error-size` against (`src/memory.rs`)
//! holds for what the bench really uses: the growth of the peak resident set between two
//! error sizes, over the growth in pixels, is at most the figure. (The timed sizes' figure
//! rests on the measurements its doc comment gives: at sizes CI can afford, the timed bench's
//! peak is mostly pipelines and the limit microbenchmarks, 24 bytes a pixel of growth between
//! 256² and 768² against 83 between 1024² and 2048².)
//! A binary of its own, since the peak of the children (`getrusage(RUSAGE_CHILDREN)`) is one
//! for the whole process: `tests/memory.rs` measures the renders the same way.
#![cfg(target_os = "linux")]

mod common;
#[allow(dead_code)]
#[path = "../src/memory.rs"]
mod memory;

use common::children_peak;

/// Two scenes: the figures are a base plus so much a scene.
const SCENES: &str = "pillars,stairs";
/// The variants `assao bench` measures beside each preset (`bench::configs::VARIANTS`).
const VARIANTS: u64 = 1;

/// Peak bytes of `assao bench` with `args` (each run's peak must be above the runs before it,
/// so they go smallest first).
fn bench_peak(args: &[&str]) -> u64 {
    let dir = tempfile::tempdir().unwrap();
    let (out, cache) = (dir.path().join("out"), dir.path().join("cache"));
    let mut all = vec!["bench", "--quick", "--scenes", SCENES];
    all.extend(args);
    all.extend([
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ]);
    common::ok(&common::assao(&all));
    children_peak()
}

fn pixels(side: [u32; 2]) -> f64 {
    f64::from(side[0]) * f64::from(side[1])
}

#[test]
fn the_memory_per_pixel_bounds_what_a_bench_uses() {
    // The error references alone, computed afresh (an empty cache each).
    let (small_e, large_e) = ([64u32, 36], [192u32, 108]);
    let errors = |s: [u32; 2]| {
        let size = format!("{}x{}", s[0], s[1]);
        bench_peak(&["--errors-only", "--error-size", &size, "--border", "2"])
    };
    let a = errors(small_e);
    let b = errors(large_e);
    let error_growth = (b - a) as f64 / (pixels(large_e) - pixels(small_e));
    let scenes = SCENES.split(',').count() as u64;
    // `--quick`: each preset, each of its variants and (where presets/calibrated exists in
    // the directory the bench runs in, the repository's) each calibrated preset.
    let calibrated = common::repo().join("presets/calibrated").is_dir();
    let presets = 5 * (1 + VARIANTS) + if calibrated { 5 } else { 0 };
    let bound = memory::bench_errors_bytes_per_px(scenes, presets);
    // At sizes CI can afford, fixed costs (the oracle's tables, the error renders' pipelines)
    // are much of each peak, so the growth is below what larger sizes show (459 bytes a pixel
    // here in a debug build against 604 for one scene between 128x72 and 384x216, release):
    // this holds that the figure is not exceeded, which is what keeps a bench from being
    // killed part way.
    assert!(
        error_growth <= bound as f64,
        "error references: {error_growth:.1} bytes a pixel measured against the figure {bound}"
    );
}
