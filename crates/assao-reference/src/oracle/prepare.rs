//! P1 prepare (deinterleaved linear depths, §1.3), P2 depth MIPs (§4.8) and
//! normals: reconstruction from depth (§7.1) or supplied decode (§7.2).

use super::sampling::{safe_normalize, unorm8, Plane};
use super::setup::{mip_sizes, Ctx};
use super::{F16Rounding, Input};
use assao_model::{kernel, DepthPrecision, Features};
use glam::{Mat3, Vec2, Vec3};

/// Stores a value as a texture of this precision holds it (f32, or rounded to f16).
pub(super) fn store(z: f32, precision: DepthPrecision, rounding: F16Rounding) -> f32 {
    match precision {
        DepthPrecision::F32 => z,
        DepthPrecision::F16 => {
            let nearest = half::f16::from_f32(z);
            let back = nearest.to_f32();
            // Toward zero: step back one f16 when nearest rounding went away from zero.
            if rounding == F16Rounding::TowardZero && back.abs() > z.abs() && z.is_finite() {
                half::f16::from_bits(nearest.to_bits() - 1).to_f32()
            } else {
                back
            }
        }
    }
}

/// Linear view depth (sky-clamped, unrounded f32) of every viewport pixel, W×H.
pub(super) fn linear_depths(ctx: &Ctx, input: &Input) -> Plane<f32> {
    let dw = input.depth_size[0] as usize;
    let max = ctx.c.max_view_depth;
    Plane::from_fn([ctx.w, ctx.h], |x, y| {
        ctx.proj
            .view_depth(input.depth[y as usize * dw + x as usize], max)
    })
}

/// Prepare + MIPs: per computed slice, its levels as stored (1, or 4 with DEPTH_MIPS).
pub(super) fn depths(ctx: &Ctx, input: &Input, lin: &Plane<f32>) -> [Option<Vec<Plane<f32>>>; 4] {
    let precision = input.depth_precision;
    let rounding = input.f16_rounding;
    std::array::from_fn(|p| {
        if !ctx.slices[p] {
            return None;
        }
        let level0 = Plane::from_fn(ctx.half, |x, y| {
            let (fx, fy) = ctx.slice_pixel(p, x as i64, y as i64);
            store(lin.get(fx, fy), precision, rounding)
        });
        let mut levels = vec![level0];
        if ctx.has(Features::DEPTH_MIPS) {
            let sizes = mip_sizes(ctx.half);
            for size in &sizes[1..] {
                let prev = levels.last().expect("level 0 exists");
                let next = mip_level(ctx, prev, *size, precision, rounding);
                levels.push(next);
            }
        }
        Some(levels)
    })
}

/// One depth MIP level by the "smart average" (spec §4.8): of the 2×2 texels
/// (2x + {0,1}, 2y + {0,1}) of the previous level (clamped to its last texel), with
/// c = min, R' = EffectRadius·(0.8·sat(c / L_near) + 0.2) (floored at MIN_RADIUS),
/// wᵢ = sat(1 − (dᵢ − c)² / R'²), output Σwᵢdᵢ / Σwᵢ.
fn mip_level(
    ctx: &Ctx,
    prev: &Plane<f32>,
    size: [u32; 2],
    precision: DepthPrecision,
    rounding: F16Rounding,
) -> Plane<f32> {
    Plane::from_fn(size, |x, y| {
        let (x2, y2) = (2 * x as i64, 2 * y as i64);
        let d = [
            prev.get_clamped(x2, y2),
            prev.get_clamped(x2 + 1, y2),
            prev.get_clamped(x2, y2 + 1),
            prev.get_clamped(x2 + 1, y2 + 1),
        ];
        let c = d.iter().copied().fold(f32::INFINITY, f32::min);
        let r = (ctx.c.effect_radius * (0.8 * (c / ctx.c.near_limit).clamp(0.0, 1.0) + 0.2))
            .max(kernel::MIN_RADIUS);
        let (mut sum, mut wsum) = (0.0f32, 0.0f32);
        for di in d {
            let t = (di - c) / r;
            let w = (1.0 - t * t).clamp(0.0, 1.0);
            sum += w * di;
            wsum += w;
        }
        store(sum / wsum.max(1.0e-30), precision, rounding)
    })
}

/// Relative-depth edges (spec §4.5), L, R, T, B, 1 = no edge:
/// e = (zL, zR, zT, zB) − z, e' = e + (eR, eL, eB, eT), edge = sat(1.3 − min(|e|, |e'|) / (0.04 z)).
pub(super) fn depth_edges(z: f32, zl: f32, zr: f32, zt: f32, zb: f32) -> [f32; 4] {
    let e = [zl - z, zr - z, zt - z, zb - z];
    let e2 = [e[0] + e[1], e[1] + e[0], e[2] + e[3], e[3] + e[2]];
    let scale = 0.04 * z;
    std::array::from_fn(|k| (1.3 - e[k].abs().min(e2[k].abs()) / scale).clamp(0.0, 1.0))
}

/// The reconstructed normal of full-res pixel `(x, y)` (spec §7.1), from the
/// linear depths `lin` (W×H) with neighbours clamped to the viewport.
pub(super) fn reconstruct_normal(ctx: &Ctx, lin: &Plane<f32>, x: u32, y: u32) -> Vec3 {
    let (w, h) = (ctx.w as f32, ctx.h as f32);
    let pos = |px: i64, py: i64| -> (f32, Vec3) {
        let (cx, cy) = (px.clamp(0, ctx.w as i64 - 1), py.clamp(0, ctx.h as i64 - 1));
        let z = lin.get(cx as u32, cy as u32);
        let uv = Vec2::new((cx as f32 + 0.5) / w, (cy as f32 + 0.5) / h);
        (z, ctx.proj.view_pos(uv, z))
    };
    let (xi, yi) = (x as i64, y as i64);
    let (zc, c) = pos(xi, yi);
    let (zl, l) = pos(xi - 1, yi);
    let (zr, r) = pos(xi + 1, yi);
    let (zt, t) = pos(xi, yi - 1);
    let (zb, b) = pos(xi, yi + 1);
    let [el, er, et, eb] = depth_edges(zc, zl, zr, zt, zb);
    let (l, r, t, b) = (
        safe_normalize(l - c),
        safe_normalize(r - c),
        safe_normalize(t - c),
        safe_normalize(b - c),
    );
    let n = Vec3::new(0.0, 0.0, -0.0005)
        + (el * et) * l.cross(t)
        + (et * er) * t.cross(r)
        + (er * eb) * r.cross(b)
        + (eb * el) * b.cross(l);
    safe_normalize(n)
}

/// View-space normals of every viewport pixel as the generate pass sees them.
pub(super) struct Normals {
    pub size: [u32; 2],
    pub data: Vec<Vec3>,
}

impl Normals {
    /// The normal of full-res pixel `(x, y)` (already clamped by the caller).
    pub fn at(&self, x: u32, y: u32) -> Vec3 {
        self.data[y as usize * self.size[0] as usize + x as usize]
    }
}

/// Supplied-normal decode (spec §7.2): `M · (enc · mul + add)`, not
/// normalised (§8 item 13), except that a non-finite result becomes the zero normal (no
/// occlusion) and one whose largest component exceeds 2 is scaled down and normalised.
pub(super) fn decode_supplied(input: &Input, enc: [f32; 3]) -> Vec3 {
    let [mul, add] = input.normals_unpack;
    let m = Mat3::from_cols_array_2d(&input.normals_world_to_view);
    let n = m * (Vec3::from_array(enc) * mul + Vec3::splat(add));
    if !n.is_finite() {
        return Vec3::ZERO;
    }
    let largest = n.abs().max_element();
    if largest > 2.0 {
        let s = n / largest;
        return s / s.length();
    }
    n
}

/// The generate pass's normal field and, when reconstructing, the stored rgba8 RGB bytes.
///
/// Reconstructed normals are computed at every full-res pixel that a computed slice reads as
/// its own pixel: `slice_pixel(p, x, y)` (clamped) for every half texel. With all four slices
/// this is every viewport pixel; with HALF_SLICES the checkerboard pixels of slices 0 and 3
/// (for odd sizes also the clamped border pixels they read). Other pixels keep bytes
/// `[0, 0, 0]`.
pub(super) fn normals(
    ctx: &Ctx,
    input: &Input,
    lin: &Plane<f32>,
) -> (Normals, Option<Plane<[u8; 3]>>) {
    let size = [ctx.w, ctx.h];
    if let Some(supplied) = input.normals {
        let dw = input.depth_size[0] as usize;
        let mut data = Vec::with_capacity(ctx.w as usize * ctx.h as usize);
        for y in 0..ctx.h as usize {
            for x in 0..ctx.w as usize {
                let n = decode_supplied(input, supplied[y * dw + x]);
                data.push(if input.f16_normals {
                    n.map(|c| store(c, DepthPrecision::F16, input.f16_rounding))
                } else {
                    n
                });
            }
        }
        return (Normals { size, data }, None);
    }
    let mut mask = Plane::filled(size, false);
    for p in (0..4).filter(|&p| ctx.slices[p]) {
        for y in 0..ctx.half[1] {
            for x in 0..ctx.half[0] {
                let (fx, fy) = ctx.slice_pixel(p, x as i64, y as i64);
                mask.set(fx, fy, true);
            }
        }
    }
    let bytes = Plane::from_fn(size, |x, y| {
        if !mask.get(x, y) {
            return [0u8; 3];
        }
        let n = reconstruct_normal(ctx, lin, x, y) * 0.5 + Vec3::splat(0.5);
        [unorm8(n.x), unorm8(n.y), unorm8(n.z)]
    });
    let data = bytes
        .data
        .iter()
        .map(|b| Vec3::new(b[0] as f32, b[1] as f32, b[2] as f32) / 255.0 * 2.0 - Vec3::ONE)
        .collect();
    (Normals { size, data }, Some(bytes))
}

/// Unquantised view-space normals of every viewport pixel (converged mode).
pub(super) fn exact_normals(ctx: &Ctx, input: &Input, lin: &Plane<f32>) -> Normals {
    let size = [ctx.w, ctx.h];
    let dw = input.depth_size[0] as usize;
    let mut data = Vec::with_capacity(ctx.w as usize * ctx.h as usize);
    for y in 0..ctx.h {
        for x in 0..ctx.w {
            data.push(match input.normals {
                Some(s) => decode_supplied(input, s[y as usize * dw + x as usize]),
                None => reconstruct_normal(ctx, lin, x, y),
            });
        }
    }
    Normals { size, data }
}
