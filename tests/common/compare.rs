//! Comparison of GPU and CPU planes with stated tolerances, shared by the GPU-vs-oracle tests
//! (`gpu_vs_cpu.rs`, `stability/`). Where each tolerance comes from is written in
//! `tests/gpu_vs_cpu.rs`'s module documentation.
#![allow(dead_code)]

use assao_reference::oracle;

#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Differences up to this many 1/255 steps are "within".
    pub within: f32,
    /// Fraction of compared texels that must be within.
    pub fraction: f64,
    /// No texel may differ more.
    pub max: f32,
}

pub const AO: Tolerance = Tolerance {
    within: 1.0,
    fraction: 0.995,
    max: 48.0,
};
pub const OUTPUT: Tolerance = Tolerance {
    within: 1.0,
    fraction: 0.999,
    max: 3.0,
};
pub const BILINEAR: Tolerance = Tolerance {
    within: 1.0,
    fraction: 0.97,
    max: 3.0,
};
pub const IMPORTANCE: Tolerance = Tolerance {
    within: 2.0,
    fraction: 0.99,
    max: 3.0,
};
/// The importance generate (Highest) against the oracle's importance of the GPU's own base:
/// `pow(sat(2 (max − min)), 0.8)` of 16 base values, each through the shadow `pow`, all
/// approximate on real GPUs, stored in 8 bits. (The adaptive generate and its blurs are given
/// the GPU's own importance map and held to `AO`.)
pub const ADAPTIVE: Tolerance = Tolerance {
    within: 1.0,
    fraction: 0.94,
    max: 8.0,
};
pub const NORMALS: Tolerance = Tolerance {
    within: 1.0,
    fraction: 0.99,
    max: 255.0,
};

/// Compares two equally sized planes of values over `region` ([x0, y0, x1, y1)); returns a
/// description of the failure with the worst texels.
pub fn compare(
    what: &str,
    size: [u32; 2],
    region: [u32; 4],
    gpu: impl Fn(usize) -> f32,
    cpu: impl Fn(usize) -> f32,
    tol: Tolerance,
) -> Result<(), String> {
    let mut worst: Vec<(f32, u32, u32, f32, f32)> = Vec::new();
    let (mut n, mut within, mut signed) = (0usize, 0usize, 0f64);
    for y in region[1]..region[3] {
        for x in region[0]..region[2] {
            let i = (y * size[0] + x) as usize;
            let (g, c) = (gpu(i), cpu(i));
            let d = if g.is_nan() || c.is_nan() {
                f32::INFINITY
            } else {
                (g - c).abs()
            };
            n += 1;
            if d.is_finite() {
                signed += (g - c) as f64;
            }
            if d <= tol.within {
                within += 1;
            } else {
                worst.push((d, x, y, g, c));
            }
        }
    }
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    let max = worst.first().map_or(0.0, |w| w.0);
    let ok_fraction = within as f64 >= tol.fraction * n as f64;
    let bias = signed / n.max(1) as f64;
    if std::env::var_os("ASSAO_TEST_VERBOSE").is_some() {
        eprintln!("{what}: {within}/{n} within, max {max}, mean gpu - cpu {bias:.4}");
    }
    if ok_fraction && max <= tol.max {
        return Ok(());
    }
    let list: Vec<String> = worst
        .iter()
        .take(6)
        .map(|(d, x, y, g, c)| format!("({x},{y}) gpu {g} cpu {c} (diff {d})"))
        .collect();
    Err(format!(
        "{what}: {within}/{n} within {} ({:.3} %, need {:.1} %), max diff {max} (limit {}), mean gpu - cpu {bias:.3}; worst: {}",
        tol.within,
        100.0 * within as f64 / n.max(1) as f64,
        100.0 * tol.fraction,
        tol.max,
        list.join("; ")
    ))
}

/// How the test device rounds f32 to f16 on a storage write (Vulkan allows nearest or toward
/// zero): measured once by storing a value halfway-plus between two f16 numbers.
pub fn f16_rounding() -> oracle::F16Rounding {
    static ROUNDING: std::sync::OnceLock<oracle::F16Rounding> = std::sync::OnceLock::new();
    *ROUNDING.get_or_init(|| {
        let g = super::gpu();
        // 1 + 0.75 f16 ulp: nearest gives 1 + ulp, toward zero gives 1. Stored as a depth
        // through prepare with an identity-like projection is awkward; write it directly.
        let value = 1.0 + 0.75 * 2f32.powi(-10);
        let stored = g.store_r16float(value);
        eprintln!("f16 stores on this device: {value} -> {stored}");
        if stored > 1.0 {
            oracle::F16Rounding::NearestEven
        } else {
            oracle::F16Rounding::TowardZero
        }
    })
}

/// The red channel of a read-back rgba8 texture (an importance map) as an oracle plane.
pub fn red_plane(size: [u32; 2], rgba: &[u8]) -> oracle::Plane<u8> {
    oracle::Plane::from_fn(size, |x, y| rgba[4 * (y * size[0] + x) as usize])
}

/// The importance chain pass by pass, each given the GPU's own input: importance-generate
/// against `want_generated`, the oracle's importance-generate of the GPU's adaptive base
/// (`importance_of_gpu_base`; `ADAPTIVE`), then post A against
/// the oracle's post A of the GPU's importance-generate output and post B against the
/// oracle's post B of the GPU's post A, with `smoothing` (the sampler's tolerance, or the
/// exact one where the stage filters by hand). Each read is 4 bytes a texel (R first).
/// Returns the failures and the load counter that post B of the GPU's post A gives.
pub fn importance_chain(
    size: [u32; 2],
    [generated, post_a, post_b]: [&[u8]; 3],
    want_generated: &oracle::Plane<u8>,
    smoothing: Tolerance,
) -> (Vec<String>, u32) {
    let want_a = oracle::importance_post_a(&red_plane(size, generated));
    let (want_b, counter) = oracle::importance_post_b(&red_plane(size, post_a));
    let all = [0, 0, size[0], size[1]];
    let failures = [
        ("importance generate", generated, want_generated, ADAPTIVE),
        ("importance post A", post_a, &want_a, smoothing),
        ("importance post B", post_b, &want_b, smoothing),
    ]
    .into_iter()
    .filter_map(|(name, got, want, tol)| {
        compare(
            name,
            size,
            all,
            |k| got[4 * k] as f32,
            |k| want.data[k] as f32,
            tol,
        )
        .err()
    })
    .collect();
    (failures, counter)
}
