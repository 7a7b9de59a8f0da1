//! The host memory a frame needs, checked before the work starts: a size too large for the
//! machine is refused with an error that names the option, the need and what is available,
//! instead of the process being killed by the kernel's out-of-memory killer part way through.

use anyhow::{bail, Result};

/// Peak host memory a pixel of `assao render` costs on each engine: upper bounds of what
/// `tests/memory.rs` measures (the growth of the peak resident set between two sizes, over the
/// growth in pixels; the test fails if a figure is exceeded), 16 % and 24 % above the peaks of
/// release builds at 8192x8192 (96 and 135 bytes a pixel, `/usr/bin/time -f %M`).
/// The CPU oracle: the scene's buffers (48 bytes a pixel) and the oracle's planes.
pub const CPU_ORACLE_BYTES_PER_PX: u64 = 112;
/// `assao inputs`: the CPU oracle's figure plus the encoded normals it keeps beside them (12
/// bytes of decoded floats, 3 of bytes, 4 of the RGBA file contents, rounded up to 32; derived,
/// not measured).
pub const INPUTS_BYTES_PER_PX: u64 = CPU_ORACLE_BYTES_PER_PX + 32;
/// The GPU path on an adapter whose memory is host memory (lavapipe): the scene, the uploads,
/// every intermediate texture and the read-back.
pub const CPU_ADAPTER_BYTES_PER_PX: u64 = 168;
/// The GPU path on a discrete GPU, whose textures live in its own memory: the host holds the
/// scene (48), the encoded normals (12), the upload copies of depth and normals (4 + 4, and
/// wgpu's staging of each, 8), the read-back (4) and the AO (1). Derived from those buffers,
/// not measured (no discrete GPU runs the tests); rounded up.
pub const GPU_HOST_BYTES_PER_PX: u64 = 96;
/// `assao diff`'s renders on a CPU adapter: every built-in scene's frame (7 × 48 bytes) kept
/// for both bundles' effects of each stage (the peak grew by 530 to 900 bytes a pixel between
/// sizes from 256² to 1024², release, `/usr/bin/time -f %M assao diff A B --size S
/// --summary`; `tests/memory.rs` checks it as an upper bound only, so noisy is it).
pub const DIFF_CPU_ADAPTER_BYTES_PER_PX: u64 = 1000;
/// `assao diff` on a discrete GPU, which renders `scenes` scenes: every scene's frame and
/// each render's host buffers, as [`GPU_HOST_BYTES_PER_PX`] for each scene (derived, not
/// measured).
pub fn diff_gpu_host_bytes_per_px(scenes: usize) -> u64 {
    (scenes as u64).saturating_mul(GPU_HOST_BYTES_PER_PX)
}
/// `assao bench` on a CPU adapter keeps, for every timed size, the effects of both depth
/// precisions with every preset's resources and the limit microbenchmarks' textures (all
/// presets, one scene: the peak grew by 102 bytes a pixel between 512² and 1536², release,
/// `/usr/bin/time -f %M assao bench --quick --scenes pillars --sizes S --frames 1 --warmup 1
/// --settle-seconds 0 --limit-runs 1`; two scenes by 83 between 1024² and 2048²), rounded up;
/// [`BENCH_CPU_ADAPTER_SCENE_BYTES_PER_PX`] more for each scene.
pub const BENCH_CPU_ADAPTER_BYTES_PER_PX: u64 = 112;
/// Each scene's depth and normal textures, kept for every timed size (12 bytes a pixel: three
/// scenes grew the peak by 61 bytes a pixel instead of one's 37, Lowest only, same command).
pub const BENCH_CPU_ADAPTER_SCENE_BYTES_PER_PX: u64 = 16;
/// `assao bench`'s error references at `--error-size`, beside the scenes' own: the CPU
/// oracle's and ray tracer's working planes and the error renders (every preset, one scene:
/// the peak grew by 604 bytes a pixel between 128x72 and 384x216, release, `/usr/bin/time -f
/// %M assao bench --errors-only --quick --scenes pillars --error-size S --cache EMPTY_DIR`),
/// rounded up; [`BENCH_ERRORS_SCENE_BYTES_PER_PX`] more for each scene.
pub const BENCH_ERRORS_BYTES_PER_PX: u64 = 640;
/// Each scene's references, kept to the end of the run, beside
/// [`BENCH_ERRORS_PRESET_SCENE_BYTES_PER_PX`] for each preset: the ray-traced visibility of
/// every radius and the scene's masks (with the five presets, three scenes grew the peak by 697
/// bytes a pixel instead of one's 604, same command: 47 a scene against the 64 these give).
pub const BENCH_ERRORS_SCENE_BYTES_PER_PX: u64 = 24;
/// Each preset's (or variant's, or calibrated preset's) converged AO of one scene, both normal
/// sources: two planes of 4 bytes.
pub const BENCH_ERRORS_PRESET_SCENE_BYTES_PER_PX: u64 = 8;

/// Bytes a pixel of `--error-size` for `scenes` scenes and `presets` distinct presets.
pub fn bench_errors_bytes_per_px(scenes: u64, presets: u64) -> u64 {
    let scene = BENCH_ERRORS_SCENE_BYTES_PER_PX
        .saturating_add(presets.saturating_mul(BENCH_ERRORS_PRESET_SCENE_BYTES_PER_PX));
    BENCH_ERRORS_BYTES_PER_PX.saturating_add(scenes.saturating_mul(scene))
}
/// Whether `adapter`'s memory is host memory (a CPU adapter such as lavapipe), so that the
/// textures count against [`available`] too.
pub fn device_memory_is_host(adapter: &wgpu::Adapter) -> bool {
    adapter.get_info().device_type == wgpu::DeviceType::Cpu
}

/// What a process needs beside the pixels (code, the device, shaders; measured about 30 MiB
/// for the CPU oracle and 100 MiB with lavapipe), counted once.
const BASE_BYTES: u64 = 128 << 20;

/// Refuses `size` (given as `option`) when `per_px` bytes a pixel plus `extra` bytes exceed
/// the memory `available` (None: not known here, so not checked).
pub fn check(
    option: &str,
    size: [u32; 2],
    per_px: u64,
    extra: u64,
    available: Option<u64>,
) -> Result<()> {
    let Some(available) = available else {
        return Ok(());
    };
    let pixels = u64::from(size[0]) * u64::from(size[1]);
    let need = pixels
        .saturating_mul(per_px)
        .saturating_add(extra)
        .saturating_add(BASE_BYTES);
    if need <= available {
        return Ok(());
    }
    // The largest square that fits, for the message.
    let room = available.saturating_sub(extra.saturating_add(BASE_BYTES)) / per_px.max(1);
    let side = (room as f64).sqrt() as u64;
    bail!(
        "{option} {}x{}: needs about {} of memory ({per_px} bytes a pixel), but {} is available; \
         the largest square size that fits is about {side}x{side}",
        size[0],
        size[1],
        gib(need),
        gib(available)
    )
}

/// Refuses `assao bench --error-size` and `--sizes` beyond the memory `available`. The error
/// references of `scenes` scenes stay to the end of the run, so each timed size is checked with
/// them as extra bytes. On a CPU adapter the bench also keeps every size's effects and inputs,
/// so the sizes' needs add up (each is checked with the others' as extra bytes too); on a
/// discrete GPU only one scene's host buffers at one size exist at a time.
pub fn check_bench(
    sizes: &[[u32; 2]],
    error_size: [u32; 2],
    scenes: usize,
    presets: usize,
    device_memory_is_host: bool,
    available: Option<u64>,
) -> Result<()> {
    let scenes = scenes as u64;
    let error_per_px = bench_errors_bytes_per_px(scenes, presets as u64);
    check("--error-size", error_size, error_per_px, 0, available)?;
    // The references stay while the sizes are timed.
    let references =
        (u64::from(error_size[0]) * u64::from(error_size[1])).saturating_mul(error_per_px);
    let per_px = if device_memory_is_host {
        BENCH_CPU_ADAPTER_BYTES_PER_PX
            .saturating_add(scenes.saturating_mul(BENCH_CPU_ADAPTER_SCENE_BYTES_PER_PX))
    } else {
        GPU_HOST_BYTES_PER_PX
    };
    let bytes = |s: &[u32; 2]| (u64::from(s[0]) * u64::from(s[1])).saturating_mul(per_px);
    let all = sizes.iter().map(bytes).fold(0u64, u64::saturating_add);
    for size in sizes {
        let others = if device_memory_is_host {
            all.saturating_sub(bytes(size))
        } else {
            0
        };
        check(
            "--sizes",
            *size,
            per_px,
            others.saturating_add(references),
            available,
        )?;
    }
    Ok(())
}

/// The memory the system can give a new process without swapping: Linux's `MemAvailable`.
/// None elsewhere, or where it cannot be read.
pub fn available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    mem_available(&text)
}

/// `MemAvailable` of a `/proc/meminfo` text, in bytes.
fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line
        .trim_start_matches("MemAvailable:")
        .trim()
        .strip_suffix("kB")?
        .trim()
        .parse()
        .ok()?;
    kib.checked_mul(1024)
}

fn gib(bytes: u64) -> String {
    format!("{:.1} GiB", bytes as f64 / f64::from(1u32 << 30))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_mem_available() {
        let text = "MemTotal:       24576000 kB\nMemFree:  100 kB\nMemAvailable:   20480000 kB\n";
        assert_eq!(mem_available(text), Some(20_480_000 * 1024));
        assert_eq!(mem_available("MemTotal: 5 kB\n"), None);
        assert_eq!(mem_available("MemAvailable: lots\n"), None);
    }

    #[test]
    fn a_size_beyond_the_memory_is_refused_with_the_need_and_what_fits() {
        let gib = 1u64 << 30;
        // 16384² at 112 bytes a pixel is 28 GiB, beyond 20 GiB.
        let e = check(
            "--size",
            [16384, 16384],
            CPU_ORACLE_BYTES_PER_PX,
            0,
            Some(20 * gib),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("--size 16384x16384: needs about 28.1 GiB"),
            "{e}"
        );
        assert!(
            e.contains("112 bytes a pixel") && e.contains("20.0 GiB is available"),
            "{e}"
        );
        // The square it suggests fits, and one a tenth larger does not.
        let side: u32 = e.rsplit('x').next().unwrap().parse().unwrap();
        let fits = |s: u32| check("--size", [s, s], CPU_ORACLE_BYTES_PER_PX, 0, Some(20 * gib));
        assert!(fits(side).is_ok(), "{side}");
        assert!(fits(side + side / 10).is_err(), "{side}");
        // Extra bytes count; unknown memory is not checked.
        assert!(check("--size", [1024, 1024], 112, 0, Some(gib)).is_ok());
        assert!(check("--size", [1024, 1024], 112, gib, Some(gib)).is_err());
        assert!(check("--size", [16384, 16384], 112, 0, None).is_ok());
    }

    #[test]
    fn bench_sizes_add_up_on_a_cpu_adapter_only() {
        let gib = 1u64 << 30;
        let k4 = [3840, 2160];
        // A few KiB of references.
        const TINY: [u32; 2] = [16, 9];
        // Seven scenes on a CPU adapter: 112 + 7 x 16 = 224 bytes a pixel, 1.73 GiB at 4K.
        assert!(check_bench(&[k4], TINY, 7, 5, true, Some(2 * gib)).is_ok());
        // Two 4K sizes need twice that: refused, naming the option and the per-pixel figure.
        let e = check_bench(&[k4, k4], TINY, 7, 5, true, Some(2 * gib))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--sizes 3840x2160: needs about 3.6 GiB")
                && e.contains("224 bytes a pixel"),
            "{e}"
        );
        // Fewer scenes need less; a discrete GPU holds one size's host buffers at a time.
        assert!(check_bench(&[k4, k4], TINY, 1, 5, true, Some(3 * gib)).is_ok());
        assert!(check_bench(&[k4, k4, k4], TINY, 7, 5, false, Some(gib)).is_ok());
        assert!(check_bench(&[[16384, 16384]], TINY, 7, 5, false, Some(gib)).is_err());
        // Sizes beyond any u64 sum saturate instead of wrapping around to a small need.
        let many = vec![[16384, 16384]; 1 << 12];
        assert!(check_bench(
            &many,
            TINY,
            usize::MAX,
            usize::MAX,
            true,
            Some(u64::MAX - 1)
        )
        .is_err());
    }

    #[test]
    fn bench_error_references_count_before_and_beside_the_sizes() {
        let gib = 1u64 << 30;
        // 4096x4096 errors of seven scenes, five presets: (640 + 7 x (24 + 5 x 8)) bytes a pixel,
        // 17 GiB.
        let e = check_bench(&[], [4096, 4096], 7, 5, false, Some(16 * gib))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--error-size 4096x4096: needs about 17.1 GiB")
                && e.contains("1088 bytes a pixel"),
            "{e}"
        );
        assert!(check_bench(&[], [4096, 4096], 7, 5, false, Some(18 * gib)).is_ok());
        // 2048x2048 references (4.25 GiB) leave too little beside a 4K size on a CPU adapter
        // (1.73 GiB) in 5.5 GiB, which each fits alone.
        let k4 = [3840, 2160];
        let room = Some(5 * gib + gib / 2);
        assert!(check_bench(&[], [2048, 2048], 7, 5, true, room).is_ok());
        assert!(check_bench(&[k4], [16, 9], 7, 5, true, room).is_ok());
        let e = check_bench(&[k4], [2048, 2048], 7, 5, true, room)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("--sizes 3840x2160"), "{e}");
    }
}
