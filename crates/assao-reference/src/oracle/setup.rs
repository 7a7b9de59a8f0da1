//! Everything derived on the CPU before the passes run (spec §3): projection terms, effect
//! constants, rotation/scale matrices, sizes, scissors, the blur schedule, and input validation.
//! Re-derived here from the spec, independently of `assao_model::uniforms`.

use super::{Error, Input};
use assao_model::{kernel, DepthPrecision, Features, Preset, Quality, Settings};
use glam::{Vec2, Vec3};

/// Largest viewport side: keeps the load counter below 2³² (spec §8 item 14).
pub const MAX_VIEWPORT: u32 = 16384;

/// The projection terms ASSAO reads (spec §3.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// `1 / P00`.
    pub tx: f32,
    /// `1 / P11`.
    pub ty: f32,
    /// Depth unpack `mul` (= −P23).
    pub depth_mul: f32,
    /// Depth unpack `add` (= P22, negated when `mul · add < 0`).
    pub depth_add: f32,
}

impl Projection {
    /// From four columns (`clip = P · view`, clip depth in [0, 1]). Rejects non-finite,
    /// orthographic (P32 = 0), non-perspective (P33 ≠ 0), mirrored (P00 ≤ 0), Y-flipped
    /// (P11 ≤ 0) and depth-degenerate (P23 = 0) matrices.
    pub fn from_columns(m: &[[f32; 4]; 4]) -> Result<Self, Error> {
        let bad = |why: &'static str| Err(Error::Projection(why));
        if m.iter().flatten().any(|v| !v.is_finite()) {
            return bad("it has non-finite entries");
        }
        // m[column][row].
        let (p00, p11, p22, p23, p32, p33) = (m[0][0], m[1][1], m[2][2], m[3][2], m[2][3], m[3][3]);
        if p32 == 0.0 {
            return bad("it is orthographic (P32 = 0: no perspective divide)");
        }
        if p33 != 0.0 {
            return bad("it is not a perspective projection (P33 ≠ 0)");
        }
        if p00 <= 0.0 {
            return bad("P00 ≤ 0 (x mirrored or degenerate)");
        }
        if p11 <= 0.0 {
            return bad("P11 ≤ 0 (y flipped or degenerate)");
        }
        if p23 == 0.0 {
            return bad("P23 = 0: depth cannot be linearised");
        }
        let depth_mul = -p23;
        let mut depth_add = p22;
        if depth_mul * depth_add < 0.0 {
            depth_add = -depth_add;
        }
        let (tx, ty) = (1.0 / p00, 1.0 / p11);
        if !(tx.is_finite() && ty.is_finite() && tx > 0.0 && ty > 0.0) {
            return bad("1/P00 or 1/P11 is not a positive finite number");
        }
        Ok(Projection {
            tx,
            ty,
            depth_mul,
            depth_add,
        })
    }

    /// Linear view depth of a stored device depth, `mul / (add − d)`, with sky handling:
    /// a zero denominator, a non-finite result, a result below the smallest
    /// normal f32 (a denormal, which GPUs may flush to zero, or a non-positive one) or a
    /// result `≥ max_view_depth` gives `max_view_depth`.
    pub fn view_depth(&self, d: f32, max_view_depth: f32) -> f32 {
        let den = self.depth_add - d;
        let z = self.depth_mul / den;
        if den == 0.0 || !z.is_finite() || z < f32::MIN_POSITIVE || z >= max_view_depth {
            max_view_depth
        } else {
            z
        }
    }

    /// View position of screen `uv` (top-left origin, v down) at view depth `z` (spec §3.2).
    pub fn view_pos(&self, uv: Vec2, z: f32) -> Vec3 {
        Vec3::new(
            (2.0 * self.tx * uv.x - self.tx) * z,
            (-2.0 * self.ty * uv.y + self.ty) * z,
            z,
        )
    }
}

/// The effect constants of spec §3.1/§3.3/§3.4 as the shaders would use them.
#[derive(Clone, Debug, PartialEq)]
pub struct Constants {
    /// `clamp(radius, 0, 1e5) · radius_multiplier`, floored at `MIN_RADIUS`.
    pub effect_radius: f32,
    /// `clamp(4.3 · shadow_multiplier, 0, 10)`.
    pub shadow_strength: f32,
    /// `clamp(shadow_power, 0, 10)`.
    pub shadow_pow: f32,
    /// `clamp(shadow_clamp, 0, 1)`.
    pub shadow_clamp: f32,
    /// `clamp(horizon_angle_threshold, 0, 1)`.
    pub horizon_threshold: f32,
    /// Raw `fade_out_from` / `fade_out_to`.
    pub fade_from: f32,
    pub fade_to: f32,
    /// `L_near = 1.2 · radius · near_limit_multiplier / ty` (raw radius), floored at `MIN_RADIUS`.
    pub near_limit: f32,
    /// 0.9992 (f16) or 0.9999 (f32).
    pub precision_offset_mod: f32,
    /// 65504 (f16) or 1e15 (f32).
    pub max_view_depth: f32,
    /// `clamp(1 − sharpness, 0, 1)`.
    pub inv_sharpness: f32,
    pub detail_strength: f32,
    pub adaptive_limit: f32,
    /// `rot_scale[slice][s] = [x, y, z, w]`, `M = [[x, y], [z, w]]`, applied to column vectors.
    pub rot_scale: [[[f32; 4]; 5]; 4],
}

impl Constants {
    pub fn new(
        preset: &Preset,
        settings: &Settings,
        projection: &Projection,
        precision: DepthPrecision,
    ) -> Self {
        let radius = settings.radius.clamp(0.0, 100000.0);
        let near = 1.2 * settings.radius * preset.near_limit_multiplier / projection.ty;
        Constants {
            effect_radius: (radius * preset.radius_multiplier).max(kernel::MIN_RADIUS),
            shadow_strength: (kernel::SHADOW_STRENGTH_SCALE * settings.shadow_multiplier)
                .clamp(0.0, 10.0),
            shadow_pow: settings.shadow_power.clamp(0.0, 10.0),
            shadow_clamp: settings.shadow_clamp.clamp(0.0, 1.0),
            horizon_threshold: settings.horizon_angle_threshold.clamp(0.0, 1.0),
            fade_from: settings.fade_out_from,
            fade_to: settings.fade_out_to,
            near_limit: near.max(kernel::MIN_RADIUS),
            precision_offset_mod: precision.precision_offset_mod(),
            max_view_depth: precision.max_view_depth(),
            inv_sharpness: (1.0 - settings.sharpness).clamp(0.0, 1.0),
            detail_strength: settings.detail_shadow_strength,
            adaptive_limit: settings.adaptive_quality_limit,
            rot_scale: rot_scale_matrices(
                settings.temporal_supersampling_angle_offset,
                settings.temporal_supersampling_radius_offset,
            ),
        }
    }

    /// Distance-dependent effect radius (spec §3.3):
    /// `EffectRadius · (0.8 · sat(dist / L_near) + 0.2)`, floored at `MIN_RADIUS`.
    pub fn radius_at(&self, dist: f32) -> f32 {
        let t = (dist / self.near_limit).clamp(0.0, 1.0);
        (self.effect_radius * (0.8 * t + 0.2)).max(kernel::MIN_RADIUS)
    }

    /// Distance fade (spec §3.3, §8): `sat((to − z) / (to − from))`;
    /// with `from == to`, 1 below `to` and 0 from `to` on.
    pub fn fade(&self, z: f32) -> f32 {
        if self.fade_to == self.fade_from {
            if z < self.fade_to {
                1.0
            } else {
                0.0
            }
        } else {
            ((self.fade_to - z) / (self.fade_to - self.fade_from)).clamp(0.0, 1.0)
        }
    }
}

/// The 20 pattern rotation/scale matrices (spec §3.4), re-derived: for slice a and sub-index
/// s, b = `(0, 1, 4, 3, 2)[s]`, θ = (a + b/5)·π/2 + angle offset,
/// k = (1 + (a − 1.5 + (b − 2)/5)·0.07)·radius offset, stored (k cos θ, −k sin θ, −k sin θ, −k cos θ).
pub fn rot_scale_matrices(angle_offset: f32, radius_offset: f32) -> [[[f32; 4]; 5]; 4] {
    const MAP: [f32; 5] = [0.0, 1.0, 4.0, 3.0, 2.0];
    let mut out = [[[0.0; 4]; 5]; 4];
    for (a, slice) in out.iter_mut().enumerate() {
        let a = a as f32;
        for (s, m) in slice.iter_mut().enumerate() {
            let b = MAP[s];
            let theta = (a + b / 5.0) * std::f32::consts::FRAC_PI_2 + angle_offset;
            let k = (1.0 + (a - 1.5 + (b - 2.0) / 5.0) * 0.07) * radius_offset;
            let (sin, cos) = theta.sin_cos();
            *m = [k * cos, -k * sin, -k * sin, -k * cos];
        }
    }
    out
}

/// Half size `(⌈W/2⌉, ⌈H/2⌉)`.
pub fn half_size(size: [u32; 2]) -> [u32; 2] {
    [size[0].div_ceil(2), size[1].div_ceil(2)]
}

/// The four depth MIP sizes of a half-size slice. They follow the GPU's MIP chain rule,
/// level k = max(1, ⌊half / 2^k⌋) (D3D, Vulkan and WebGPU all round down), not the spec's
/// ⌈level k−1 / 2⌉ (§1.1), because the port stores the levels as MIPs of one texture; the last
/// odd row or column of a level is then not represented in the next one.
pub fn mip_sizes(half: [u32; 2]) -> [[u32; 2]; 4] {
    let mut out = [half; 4];
    for (k, size) in out.iter_mut().enumerate().skip(1) {
        *size = [(half[0] >> k).max(1), (half[1] >> k).max(1)];
    }
    out
}

/// `(full, half)` scissors, `[min x, min y, max x, max y)` (spec §2.2, §5.9). `None`, or a
/// scissor with right or bottom 0, means the whole viewport; otherwise it is clamped to the
/// viewport. The half scissor is `(⌊l/2⌋ − 10, ⌊t/2⌋ − 10, ⌈r/2⌉ + 10, ⌈b/2⌉ + 10)` clamped
/// to the half size. A scissor with left > right or top > bottom is an error.
pub fn scissors(
    viewport: [u32; 2],
    scissor: Option<[u32; 4]>,
) -> Result<([u32; 4], [u32; 4]), Error> {
    let [w, h] = viewport;
    let full = match scissor {
        None => [0, 0, w, h],
        Some([_, _, r, b]) if r == 0 || b == 0 => [0, 0, w, h],
        Some(s @ [l, t, r, b]) => {
            if l > r || t > b {
                return Err(Error::Scissor(s));
            }
            [l.min(w), t.min(h), r.min(w), b.min(h)]
        }
    };
    let half = half_size(viewport);
    let g = kernel::HALF_SCISSOR_GROWTH;
    let half_scissor = [
        (full[0] / 2).saturating_sub(g),
        (full[1] / 2).saturating_sub(g),
        (full[2].div_ceil(2) + g).min(half[0]),
        (full[3].div_ceil(2) + g).min(half[1]),
    ];
    Ok((full, half_scissor))
}

/// One blur iteration's kernel (spec §5.1–5.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlurKind {
    /// 5 bilinear taps, 0.2 each (§5.3).
    NonSmart,
    /// ±2-texel edge-aware blur, centre weight 0.8 (§5.2).
    Wide,
    /// 3×3 plus edge-aware blur, centre weight 0.5 (§5.1).
    Smart,
}

/// The blur iterations, in order (spec §5.4): N = min(count, 6);
/// ADAPTIVE forces N ≥ 1; without SMART_BLUR at most one non-smart pass; with SMART_BLUR
/// the first max(0, N − 2) are wide, the rest smart.
pub fn blur_schedule(features: Features, blur_pass_count: u32) -> Vec<BlurKind> {
    let mut n = blur_pass_count.min(kernel::MAX_BLUR_PASSES);
    if features.contains(Features::ADAPTIVE) {
        n = n.max(1);
    }
    if !features.contains(Features::SMART_BLUR) {
        return vec![BlurKind::NonSmart; n.min(1) as usize];
    }
    let wide = n.saturating_sub(2) as usize;
    (0..n as usize)
        .map(|i| {
            if i < wide {
                BlurKind::Wide
            } else {
                BlurKind::Smart
            }
        })
        .collect()
}

/// Checks a preset's feature combination and multipliers (the rules `Permutation` enforces).
pub fn check_preset(preset: &Preset) -> Result<(), Error> {
    let f = preset.features;
    let bad = |why: &str| Err(Error::Preset(format!("preset `{}`: {why}", preset.name)));
    if f.contains(Features::ADAPTIVE) != f.contains(Features::IMPORTANCE_MAP) {
        return bad("ADAPTIVE and IMPORTANCE_MAP go together");
    }
    if f.contains(Features::ADAPTIVE) && preset.quality != Quality::Highest {
        return bad("ADAPTIVE needs quality Highest");
    }
    if f.contains(Features::HALF_SLICES) && f.intersects(Features::ADAPTIVE | Features::SMART_APPLY)
    {
        return bad("HALF_SLICES excludes ADAPTIVE and SMART_APPLY");
    }
    for (name, v) in [
        ("radius_multiplier", preset.radius_multiplier),
        ("near_limit_multiplier", preset.near_limit_multiplier),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return bad(&format!("{name} = {v} must be finite and > 0"));
        }
    }
    Ok(())
}

/// Validated sizes and derived values shared by every pass.
pub(super) struct Ctx {
    pub w: u32,
    pub h: u32,
    pub half: [u32; 2],
    pub quarter: [u32; 2],
    pub full_scissor: [u32; 4],
    pub half_scissor: [u32; 4],
    pub proj: Projection,
    pub c: Constants,
    pub features: Features,
    pub quality: Quality,
    /// Which slices are computed (0 and 3 only with HALF_SLICES).
    pub slices: [bool; 4],
}

impl Ctx {
    /// Validates `input` (sizes, lengths, settings, preset, projection, normal decode).
    pub fn new(input: &Input) -> Result<Self, Error> {
        let [w, h] = input.viewport;
        if w == 0 || h == 0 || w > MAX_VIEWPORT || h > MAX_VIEWPORT {
            return Err(Error::Viewport(input.viewport));
        }
        let [dw, dh] = input.depth_size;
        if dw < w || dh < h {
            return Err(Error::DepthSize {
                depth_size: input.depth_size,
                viewport: input.viewport,
            });
        }
        let want = dw as usize * dh as usize;
        if input.depth.len() != want {
            return Err(Error::DepthLength {
                got: input.depth.len(),
                want,
            });
        }
        if let Some(n) = input.normals {
            if n.len() != want {
                return Err(Error::NormalsLength { got: n.len(), want });
            }
            let finite = input.normals_unpack.iter().all(|v| v.is_finite())
                && input
                    .normals_world_to_view
                    .iter()
                    .flatten()
                    .all(|v| v.is_finite());
            if !finite {
                return Err(Error::NormalDecode);
            }
        }
        input.settings.validate()?;
        check_preset(input.preset)?;
        let proj = Projection::from_columns(&input.projection)?;
        let (full_scissor, half_scissor) = scissors(input.viewport, input.scissor)?;
        let half = half_size(input.viewport);
        let features = input.preset.features;
        let half_slices = features.contains(Features::HALF_SLICES);
        Ok(Ctx {
            w,
            h,
            half,
            quarter: half_size(half),
            full_scissor,
            half_scissor,
            proj,
            c: Constants::new(input.preset, input.settings, &proj, input.depth_precision),
            features,
            quality: input.preset.quality,
            slices: [true, !half_slices, !half_slices, true],
        })
    }

    pub fn has(&self, f: Features) -> bool {
        self.features.contains(f)
    }

    /// The full-res pixel slice `p` holds at half texel `(x, y)`, clamped to the viewport.
    pub fn slice_pixel(&self, p: usize, x: i64, y: i64) -> (u32, u32) {
        let fx = 2 * x + (p % 2) as i64;
        let fy = 2 * y + (p / 2) as i64;
        (
            fx.clamp(0, self.w as i64 - 1) as u32,
            fy.clamp(0, self.h as i64 - 1) as u32,
        )
    }

    /// Whether half texel `(x, y)` is inside the half scissor.
    pub fn in_half_scissor(&self, x: u32, y: u32) -> bool {
        let s = self.half_scissor;
        x >= s[0] && x < s[2] && y >= s[1] && y < s[3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_matrices_match_spec_table() {
        let m = rot_scale_matrices(0.0, 1.0);
        // Spec §3.4 rows (4 decimals).
        let rows: [(usize, usize, [f32; 4]); 4] = [
            (0, 1, [0.8379, -0.2722, -0.2722, -0.8379]),
            (1, 2, [-0.9444, -0.3069, -0.3069, 0.9444]),
            (2, 3, [-0.6166, 0.8487, 0.8487, 0.6166]),
            (3, 4, [0.6495, 0.8940, 0.8940, -0.6495]),
        ];
        for (a, s, want) in rows {
            for (got, want) in m[a][s].iter().zip(want) {
                assert!((got - want).abs() < 6e-5, "slice {a} s {s}: {:?}", m[a][s]);
            }
        }
    }

    #[test]
    fn half_scissor_grows_and_clamps() {
        let (full, half) = scissors([100, 80], Some([30, 21, 71, 60])).unwrap();
        assert_eq!(full, [30, 21, 71, 60]);
        assert_eq!(half, [5, 0, 46, 40]);
        let (full, half) = scissors([100, 80], Some([5, 5, 0, 7])).unwrap();
        assert_eq!(full, [0, 0, 100, 80]);
        assert_eq!(half, [0, 0, 50, 40]);
        assert!(scissors([100, 80], Some([50, 5, 40, 7])).is_err());
    }
}
