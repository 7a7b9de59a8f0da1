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
/// `assao diff` on a discrete GPU: the seven frames and each render's host buffers, as
/// [`GPU_HOST_BYTES_PER_PX`] for each scene (derived, not measured).
pub const DIFF_GPU_HOST_BYTES_PER_PX: u64 = 7 * GPU_HOST_BYTES_PER_PX;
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
    let need = pixels * per_px + extra + BASE_BYTES;
    if need <= available {
        return Ok(());
    }
    // The largest square that fits, for the message.
    let room = available.saturating_sub(extra + BASE_BYTES) / per_px;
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
}
