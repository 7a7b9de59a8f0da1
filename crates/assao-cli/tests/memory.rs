//! The per-pixel memory figures `assao render`, `sheet`, `run` and `diff` check a size against
//! (`src/memory.rs`) hold for what the tool really uses: the growth of the peak resident set
//! of `assao render` (and `assao diff`) between two sizes, over the growth in pixels, is at
//! most each figure and not far below it (a figure much too high would refuse sizes that
//! fit).
//! Linux only: the peak comes from `getrusage(RUSAGE_CHILDREN)`.
#![cfg(target_os = "linux")]

mod common;
#[allow(dead_code)]
#[path = "../src/memory.rs"]
mod memory;

use common::children_peak;

/// Peak bytes of `assao render` at `side`² (the peak of children only grows, so the sizes are
/// rendered smallest first, each alone in this test binary), and what it printed.
fn render_peak(side: u32, engine: &[&str]) -> (u64, String) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ao.png");
    let size = format!("{side}x{side}");
    let mut args = vec!["render", "--scene", "clutter", "--size", &size];
    args.extend(engine);
    args.extend(["--out", out.to_str().unwrap()]);
    let said = common::ok(&common::assao(&args));
    (children_peak(), said)
}

#[test]
fn the_memory_per_pixel_bounds_what_a_render_uses() {
    let (small, large) = (256u32, 768u32);
    let pixels = f64::from(large * large - small * small);
    // The CPU oracle (its peak is below any GPU run's), then the GPU path on this machine's
    // adapter, lavapipe in CI (host memory).
    let (a, _) = render_peak(small, &["--cpu"]);
    let (b, _) = render_peak(large, &["--cpu"]);
    let cpu = (b - a) as f64 / pixels;
    let (c, said) = render_peak(small, &[]);
    let (d, _) = render_peak(large, &[]);
    assert!(
        c >= b,
        "the GPU run at {small}² peaks below the CPU run at {large}²: {c} < {b}"
    );
    let gpu = (d - c) as f64 / pixels;
    // The engine line names the adapter's type: "(Cpu; driver ...)" for lavapipe.
    let (gpu_what, gpu_bound) = if said.contains("(Cpu;") {
        ("GPU on a CPU adapter", memory::CPU_ADAPTER_BYTES_PER_PX)
    } else {
        ("GPU host memory", memory::GPU_HOST_BYTES_PER_PX)
    };
    // `assao diff` of two bundles, rendering every preset and scene with both, after the
    // renders (its peak is above theirs).
    let bundles = tempfile::tempdir().unwrap();
    let (old, new) = (bundles.path().join("old"), bundles.path().join("new"));
    for dir in [&old, &new] {
        common::ok(&common::assao(&["build", "--out", dir.to_str().unwrap()]));
    }
    let diff_peak = |side: u32| {
        let size = format!("{side}x{side}");
        let (o, n) = (old.to_str().unwrap(), new.to_str().unwrap());
        common::ok(&common::assao(&[
            "diff",
            o,
            n,
            "--size",
            &size,
            "--summary",
        ]));
        children_peak()
    };
    let (e, f) = (diff_peak(128), diff_peak(384));
    assert!(
        e >= d,
        "the diff at 128² peaks below the render at {large}²: {e} < {d}"
    );
    let diff = (f - e) as f64 / f64::from(384 * 384 - 128 * 128);
    let diff_bound = if said.contains("(Cpu;") {
        memory::DIFF_CPU_ADAPTER_BYTES_PER_PX
    } else {
        memory::diff_gpu_host_bytes_per_px(assao_reference::scene::Scene::builtin().len())
    };
    assert!(
        diff <= diff_bound as f64,
        "diff: {diff:.1} bytes a pixel measured against the figure {diff_bound}"
    );
    for (what, measured, bound) in [
        ("CPU oracle", cpu, memory::CPU_ORACLE_BYTES_PER_PX),
        (gpu_what, gpu, gpu_bound),
    ] {
        let bound = bound as f64;
        assert!(
            measured <= bound && measured >= 0.6 * bound,
            "{what}: {measured:.1} bytes a pixel measured against the figure {bound}"
        );
    }
}
