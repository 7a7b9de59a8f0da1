//! Numeric constants of the AO kernel (spec §3.4, §4.3, §6). The templates render their WGSL
//! constant tables from here, and the CPU reference reads the same values.

/// The 32-entry progressive sample disk, `[x, y, weight, mip bias]` (spec §4.3, verbatim).
#[allow(clippy::excessive_precision)] // verbatim from the spec, not rounded to f32
pub const SAMPLE_DISK: [[f32; 4]; 32] = [
    [0.78488064, 0.56661671, 1.50, -0.126083],
    [0.26022232, -0.29575172, 1.50, -1.064030],
    [0.10459357, 0.08372527, 1.11, -2.730563],
    [-0.68286800, 0.04963045, 1.09, -0.498827],
    [-0.13570161, -0.64190155, 1.25, -0.532765],
    [-0.26193795, -0.08205118, 0.67, -1.783245],
    [-0.61177456, 0.66664219, 0.71, -0.044234],
    [0.43675563, 0.25119025, 0.61, -1.167283],
    [0.07884444, 0.86618668, 0.64, -0.459002],
    [-0.12790935, -0.29869005, 0.60, -1.729424],
    [-0.04031125, 0.02413622, 0.60, -4.792042],
    [0.16201244, -0.52851415, 0.79, -1.067055],
    [-0.70991218, 0.47301072, 0.64, -0.335236],
    [0.03277707, -0.22349690, 0.60, -1.982384],
    [0.68921727, 0.36800742, 0.63, -0.266718],
    [0.29251814, 0.37775412, 0.61, -1.422520],
    [-0.12224089, 0.96582592, 0.60, -0.426142],
    [0.11071457, -0.16131058, 0.60, -2.165947],
    [0.46562141, -0.59747696, 0.60, -0.189760],
    [-0.51548797, 0.11804193, 0.60, -1.246800],
    [0.89141309, -0.42090443, 0.60, 0.028192],
    [-0.32402530, -0.01591529, 0.60, -1.543018],
    [0.60771245, 0.41635221, 0.60, -0.605411],
    [0.02379565, -0.08239821, 0.60, -3.809046],
    [0.48951152, -0.23657045, 0.60, -1.189011],
    [-0.17611565, -0.81696892, 0.60, -0.513724],
    [-0.33930185, -0.20732205, 0.60, -1.698047],
    [-0.91974425, 0.05403209, 0.60, 0.062246],
    [-0.15064627, -0.14949332, 0.60, -1.896062],
    [0.53180975, -0.35210401, 0.60, -0.758838],
    [0.41487166, 0.81442589, 0.60, -0.505648],
    [-0.24106961, -0.32721516, 0.60, -1.665244],
];

/// Upper bound on taps per pixel (spec §4.3).
pub const MAX_TAPS: u32 = 32;
/// Taps of the adaptive base pass (spec §1.4).
pub const ADAPTIVE_BASE_TAPS: u32 = 5;
/// Adaptive taps beyond the base: `MAX_TAPS - ADAPTIVE_BASE_TAPS` (spec §6.4).
pub const ADAPTIVE_EXTRA_TAPS: u32 = MAX_TAPS - ADAPTIVE_BASE_TAPS;
/// The adaptive generate issues its extra taps in groups of this many under one branch (the
/// taps of a group past the pixel's tap count weigh 0): fewer divergent branches for a few
/// masked fetches. Not in the spec; the result is unchanged; 4 measured faster than 1 and 8
/// (docs/performance.md, "Measured design choices").
pub const ADAPTIVE_TAP_GROUP: u32 = 4;

/// `27 · importance′ + 0.5` of an adaptive pixel (spec §6.4 step 5), importance′ being its
/// sampled importance times the frame's limiter (§6.3), multiplied in that order (as the
/// shader does): its floor is the extra tap count, and what is left of it after each extra tap
/// fades that tap's weight.
pub fn adaptive_remaining(importance: f32, limiter: f32) -> f32 {
    ADAPTIVE_EXTRA_TAPS as f32 * (importance * limiter) + 0.5
}

/// The tap count of an adaptive pixel (spec §6.4 step 5): `min(32, 5 + ⌊27 · importance′ +
/// 0.5⌋)` ([`adaptive_remaining`]).
pub fn adaptive_tap_count(importance: f32, limiter: f32) -> u32 {
    let n = adaptive_remaining(importance, limiter).floor() as u32;
    MAX_TAPS.min(ADAPTIVE_BASE_TAPS + n)
}

/// The extra taps the adaptive generate evaluates (fetches) for a pixel whose tap count is
/// `last` (spec §6.4 step 5: `min(32, 5 + n)`): every tap of each group of
/// [`ADAPTIVE_TAP_GROUP`] that starts below `last`.
pub const fn adaptive_taps_evaluated(last: u32) -> u32 {
    let mut evaluated = 0;
    let mut start = ADAPTIVE_BASE_TAPS;
    while start < MAX_TAPS && start < last {
        let end = if start + ADAPTIVE_TAP_GROUP < MAX_TAPS {
            start + ADAPTIVE_TAP_GROUP
        } else {
            MAX_TAPS
        };
        evaluated += end - start;
        start = end;
    }
    evaluated
}

/// Depth loads of one tap: the two samples mirrored about the pixel (spec §4.4).
pub const TAP_DEPTH_LOADS: u32 = 2;
/// The base pass stores its weight sum divided by this, to fit UNORM8 (spec §4.9).
pub const ADAPTIVE_BASE_WEIGHT_SCALE: f32 = 20.0;
/// Depth MIP levels including level 0 (spec §1.1).
pub const DEPTH_MIP_LEVELS: u32 = 4;
/// Global MIP offset: level = tap bias + log2(ρ) − 4.3 (spec §4.4).
pub const DEPTH_MIP_GLOBAL_OFFSET: f32 = -4.3;
/// Lookup-radius shrink so slope samples stay in the falloff sphere (spec §4.2).
pub const RADIUS_SHRINK: f32 = 0.85;

/// Halo reduction: weight = 0.6·r + 0.4 (spec §4.4 step 6).
pub const HALO_AMOUNT: f32 = 0.6;
/// Edge packing scale: k = round(sat(e)·3.05) (spec §4.10).
pub const EDGE_PACK_SCALE: f32 = 3.05;
/// Blur passes are capped at this many (spec §5.4).
pub const MAX_BLUR_PASSES: u32 = 6;
/// Texels the half-resolution scissor grows by: 6 blur passes + 4 for the wide kernel (§5.9).
pub const HALF_SCISSOR_GROWTH: u32 = 10;
/// The 1-in-N importance texels that add to the load counter, per axis (spec §6.2).
pub const LOAD_COUNTER_STRIDE: u32 = 3;
/// Strength scale: EffectShadowStrength = clamp(4.3·ShadowMultiplier, 0, 10) (spec §2.1).
pub const SHADOW_STRENGTH_SCALE: f32 = 4.3;
/// Smallest effective radius the shaders use, so the falloff never divides by zero (spec §8 item 4).
pub const MIN_RADIUS: f32 = 1.0e-6;

/// The 5 rotation/scale matrices of one slice (spec §3.4), each `[x, y, z, w]` for
/// `M = [[x, y], [z, w]]`, given the temporal angle and radius offsets.
pub fn pattern_rot_scale(slice: u32, angle_offset: f32, radius_offset: f32) -> [[f32; 4]; 5] {
    const SUB_INDEX_MAP: [u32; 5] = [0, 1, 4, 3, 2];
    let a = slice as f32;
    let mut out = [[0.0; 4]; 5];
    for (s, m) in out.iter_mut().enumerate() {
        let b = SUB_INDEX_MAP[s] as f32;
        let theta = (a + b / 5.0) * std::f32::consts::FRAC_PI_2 + angle_offset;
        let k = (1.0 + (a - 1.5 + (b - 2.0) / 5.0) * 0.07) * radius_offset;
        let (sin, cos) = theta.sin_cos();
        *m = [k * cos, -k * sin, -k * sin, -k * cos];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_table_matches_spec_rows() {
        // Spec §3.4 rows: slice 1 s=2 and slice 3 s=1, rounded to 4 decimals there.
        let m = pattern_rot_scale(1, 0.0, 1.0)[2];
        let want = [-0.9444, -0.3069, -0.3069, 0.9444];
        for (a, b) in m.iter().zip(want) {
            assert!((a - b).abs() < 6e-5, "{m:?}");
        }
        let m = pattern_rot_scale(3, 0.0, 1.0)[1];
        let want = [0.3371, 1.0376, 1.0376, -0.3371];
        for (a, b) in m.iter().zip(want) {
            assert!((a - b).abs() < 6e-5, "{m:?}");
        }
    }

    #[test]
    fn adaptive_taps_evaluated_by_whole_groups() {
        // Groups 5..9, 9..13, ..., 25..29, 29..32 (27 taps: six of 4 and one of 3).
        let cases = [
            (5, 0),
            (6, 4),
            (9, 4),
            (10, 8),
            (29, 24),
            (30, 27),
            (32, 27),
        ];
        for (last, want) in cases {
            assert_eq!(adaptive_taps_evaluated(last), want, "last {last}");
        }
        assert_eq!(adaptive_taps_evaluated(MAX_TAPS), ADAPTIVE_EXTRA_TAPS);
    }

    #[test]
    fn weight_sums_match_spec() {
        // Spec §4.3: first 3 = 4.11, first 5 = 6.45, first 12 = 11.07, all 32 = 23.15.
        let sum = |n: usize| SAMPLE_DISK[..n].iter().map(|e| e[2]).sum::<f32>();
        for (n, want) in [(3, 4.11), (5, 6.45), (12, 11.07), (32, 23.15)] {
            assert!((sum(n) - want).abs() < 1e-3, "{n}: {}", sum(n));
        }
    }
}
