//! P3 adaptive base, P5 generate (fixed taps and adaptive): spec §4, §6.4.

use super::prepare::{depth_edges, Normals};
use super::sampling::{
    bilinear, from_unorm8, pack_edges, point_texel, safe_pow, sat, unorm8, Plane,
};
use super::setup::Ctx;
use assao_model::{kernel, Features};
use glam::{Vec2, Vec3};

/// Which generate shader runs.
#[derive(Clone, Copy)]
pub(super) enum Mode<'a> {
    /// The first `taps` disk entries (Q0–Q2, or Highest without ADAPTIVE).
    Fixed { taps: usize },
    /// The adaptive base pass: 5 taps, no edges, no detail; writes (raw obscurance, Σw / 20).
    Base,
    /// The adaptive generate: base sums from `base`, extra taps from the importance map.
    Adaptive {
        base: &'a Plane<[u8; 2]>,
        importance: &'a Plane<u8>,
        limiter: f32,
    },
}

/// One slice's inputs.
pub(super) struct Slice<'a> {
    pub p: usize,
    /// MIP levels as stored (level 0 first).
    pub levels: &'a [Plane<f32>],
    pub normals: &'a Normals,
}

/// Per-sample obscurance (spec §4.4 step 5):
/// `max(0, n·Δ / sqrt(max(|Δ|², 1e-30)) − θ) · max(0, 1 + falloff · |Δ|²)`.
pub(super) fn obscurance(n: Vec3, delta: Vec3, threshold: f32, falloff: f32) -> f32 {
    let l2 = delta.length_squared();
    let cos = n.dot(delta) / l2.max(1.0e-30).sqrt();
    (cos - threshold).max(0.0) * (1.0 + falloff * l2).max(0.0)
}

/// A tap's integer offset in half-res texels (spec §4.4 step 1): `round(ρ · M · q)` with
/// round-half-to-even (HLSL/WGSL `round`), `M = [[m0, m1], [m2, m3]]` applied to the column `q`.
/// The matrix is scaled by ρ first (§4.2), as the shader does, so that both round the same
/// products.
pub fn tap_offset(rho: f32, m: [f32; 4], q: [f32; 2]) -> Vec2 {
    let m = m.map(|v| v * rho);
    Vec2::new(
        (m[0] * q[0] + m[1] * q[1]).round_ties_even(),
        (m[2] * q[0] + m[3] * q[1]).round_ties_even(),
    )
}

/// Halo factor (spec §4.4 step 6): `0.6 · sat(2 − max(0, −Δz) / EffectRadius) + 0.4`.
pub(super) fn halo(delta_z: f32, effect_radius: f32) -> f32 {
    let r = sat(2.0 - (-delta_z).max(0.0) / effect_radius);
    kernel::HALO_AMOUNT * r + (1.0 - kernel::HALO_AMOUNT)
}

/// The view-space size of one half-resolution pixel (x) at stored depth `z` (spec §3.2, before
/// the precision pull), R_eff there, and the lookup radius ρ in half-resolution texels (§4.2).
fn lookup_radius(ctx: &Ctx, uv: Vec2, z: f32) -> (f32, f32, f32) {
    let sx = z * 2.0 * ctx.proj.tx * 2.0 / ctx.w as f32;
    let r_eff = ctx.c.radius_at(ctx.proj.view_pos(uv, z).length());
    (sx, r_eff, kernel::RADIUS_SHRINK * r_eff / sx)
}

/// Final visibility from the averaged obscurance (spec §4.9 steps 3–4).
pub(super) fn visibility(ctx: &Ctx, a: f32, fade: f32) -> f32 {
    let a = (ctx.c.shadow_strength * a).min(ctx.c.shadow_clamp) * fade;
    safe_pow(sat(1.0 - a), ctx.c.shadow_pow)
}

/// Runs one generate-type pass over one slice; texels outside the half scissor hold (255, 255).
pub(super) fn generate(ctx: &Ctx, slice: &Slice, mode: Mode) -> Plane<[u8; 2]> {
    Plane::from_fn(ctx.half, |x, y| {
        if ctx.in_half_scissor(x, y) {
            texel(ctx, slice, mode, x, y)
        } else {
            [255, 255]
        }
    })
}

fn texel(ctx: &Ctx, slice: &Slice, mode: Mode, x: u32, y: u32) -> [u8; 2] {
    let base_pass = matches!(mode, Mode::Base);
    let c = &ctx.c;
    let l0 = &slice.levels[0];
    let z = l0.get(x, y);
    if z >= c.max_view_depth {
        return if base_pass { [0, 0] } else { [255, 255] };
    }
    let (xi, yi) = (x as i64, y as i64);
    let zl = l0.get_mirrored(xi - 1, yi);
    let zr = l0.get_mirrored(xi + 1, yi);
    let zt = l0.get_mirrored(xi, yi - 1);
    let zb = l0.get_mirrored(xi, yi + 1);

    let (w, h) = (ctx.w as f32, ctx.h as f32);
    let uv = Vec2::new((2.0 * x as f32 + 0.5) / w, (2.0 * y as f32 + 0.5) / h);
    let unpulled = ctx.proj.view_pos(uv, z);
    let (sx, r_eff, rho) = lookup_radius(ctx, uv, z);
    let sy = -z * 2.0 * ctx.proj.ty * 2.0 / h;
    let falloff = -1.0 / (r_eff * r_eff);
    let pos = unpulled * c.precision_offset_mod;

    let (px, py) = ctx.slice_pixel(slice.p, xi, yi);
    let n = slice.normals.at(px, py);

    let mut edges = [1.0f32; 4];
    // The detail AO term and the taps' Σ weight · obscurance, kept apart for the border
    // handling by skipping.
    let mut detail = 0.0f32;
    let mut numerator = 0.0f32;
    if !base_pass {
        if ctx.has(Features::DEPTH_EDGES) {
            // The centre's stored depth, before the precision pull.
            edges = depth_edges(z, zl, zr, zt, zb);
        }
        if ctx.has(Features::DETAIL_AO) {
            detail = detail_ao(ctx, n, pos, [zl, zr, zt, zb], sx, sy, falloff, edges);
        }
        if ctx.has(Features::NORMAL_EDGES) {
            let neighbour = |dx: i64, dy: i64| {
                let (mx, my) = (
                    super::sampling::mirror_coord(xi + dx, ctx.half[0]) as i64,
                    super::sampling::mirror_coord(yi + dy, ctx.half[1]) as i64,
                );
                let (fx, fy) = ctx.slice_pixel(slice.p, mx, my);
                slice.normals.at(fx, fy)
            };
            let nn = [
                neighbour(-1, 0),
                neighbour(1, 0),
                neighbour(0, -1),
                neighbour(0, 1),
            ];
            for (e, nk) in edges.iter_mut().zip(nn) {
                *e *= sat(n.dot(nk) + 0.5);
            }
        }
    }

    // The pattern matrix (spec §3.4).
    let m = c.rot_scale[slice.p][((2 * y + x) % 5) as usize];
    let mip_offset = ctx
        .has(Features::DEPTH_MIPS)
        .then(|| rho.log2() + kernel::DEPTH_MIP_GLOBAL_OFFSET);
    let halo_on = ctx.has(Features::HALO_REDUCTION);
    let skip_offscreen = ctx.has(Features::SKIP_OFFSCREEN);
    let mut sum_w = 0.0f32;
    // The weight of the tap sides skipped for leaving the viewport (SKIP_OFFSCREEN).
    let skipped = std::cell::Cell::new(0.0f32);
    let tap = |i: usize, extra: f32, numerator: &mut f32, sum_w: &mut f32| {
        let [qx, qy, weight, bias] = kernel::SAMPLE_DISK[i];
        let o = tap_offset(rho, m, [qx, qy]);
        let level = match mip_offset {
            Some(off) => {
                ((bias + off + 0.5).floor().clamp(0.0, 3.0) as usize).min(slice.levels.len() - 1)
            }
            None => 0,
        };
        let lvl = &slice.levels[level];
        let step = o * Vec2::new(2.0 / w, 2.0 / h);
        for s_uv in [uv + step, uv - step] {
            let outside = s_uv.x < 0.0 || s_uv.y < 0.0 || s_uv.x >= 1.0 || s_uv.y >= 1.0;
            if skip_offscreen && outside {
                skipped.set(skipped.get() + weight * extra);
                continue;
            }
            let [tx, ty] = point_texel(s_uv, lvl.size);
            let hit = ctx.proj.view_pos(s_uv, lvl.get(tx, ty));
            let delta = hit - pos;
            let occ = obscurance(n, delta, c.horizon_threshold, falloff);
            let mut wgt = weight * extra;
            if halo_on {
                wgt *= halo(delta.z, c.effect_radius);
            }
            *numerator += wgt * occ;
            *sum_w += wgt;
        }
    };

    match mode {
        Mode::Fixed { taps } => {
            for i in 0..taps {
                tap(i, 1.0, &mut numerator, &mut sum_w);
            }
        }
        Mode::Base => {
            for i in 0..kernel::ADAPTIVE_BASE_TAPS as usize {
                tap(i, 1.0, &mut numerator, &mut sum_w);
            }
            let a = numerator / sum_w.max(1.0e-30);
            return [
                unorm8(a),
                unorm8(sum_w / kernel::ADAPTIVE_BASE_WEIGHT_SCALE),
            ];
        }
        Mode::Adaptive {
            base,
            importance,
            limiter,
        } => {
            let iuv = uv + Vec2::new((slice.p % 2) as f32 / w, (slice.p / 2) as f32 / h);
            let imp = bilinear(importance.size, iuv, |ix, iy| {
                from_unorm8(importance.get(ix, iy))
            });
            let base_taps = kernel::ADAPTIVE_BASE_TAPS as f32;
            let extra_taps = kernel::ADAPTIVE_EXTRA_TAPS as f32;
            let max_taps = kernel::MAX_TAPS as f32;
            detail *= base_taps / max_taps + imp * extra_taps / max_taps;
            let [ab, gb] = base.get(x, y);
            let bw = from_unorm8(gb) * kernel::ADAPTIVE_BASE_WEIGHT_SCALE;
            sum_w += bw;
            numerator += from_unorm8(ab) * bw;
            let mut nf = kernel::adaptive_remaining(imp, limiter);
            let last = kernel::adaptive_tap_count(imp, limiter) as usize;
            for i in kernel::ADAPTIVE_BASE_TAPS as usize..last {
                nf -= 1.0;
                tap(i, sat(nf / 3.0), &mut numerator, &mut sum_w);
            }
        }
    }

    let a = if skip_offscreen {
        // Border handling by skipping: the taps on screen averaged alone, the detail term
        // over the weight every tap side would have had (the base pass's skipped weight is not
        // stored, so the adaptive generate counts its extra taps' only).
        let taps = if sum_w > 0.0 { numerator / sum_w } else { 0.0 };
        taps + detail / (sum_w + skipped.get()).max(1.0e-30)
    } else {
        (numerator + detail) / sum_w.max(1.0e-30)
    };
    let mut fade = c.fade(pos.z);
    // Thin-feature fade (spec §4.9 step 2); with no edges (all 1) it is 1.
    let g = sat(0.35 * (1.0 - edges[0] - edges[1])) + sat(0.35 * (1.0 - edges[2] - edges[3]));
    fade *= sat(1.0 - g);
    [unorm8(visibility(ctx, a, fade)), pack_edges(edges)]
}

/// Detail AO numerator term (spec §4.7): `D · Σ edge_k · o_k` with falloff 4F, using the
/// pulled-in centre `pos` and the depth edges.
#[allow(clippy::too_many_arguments)]
fn detail_ao(
    ctx: &Ctx,
    n: Vec3,
    pos: Vec3,
    z: [f32; 4],
    sx: f32,
    sy: f32,
    falloff: f32,
    edges: [f32; 4],
) -> f32 {
    let dir = Vec3::new(pos.x / pos.z, pos.y / pos.z, 1.0);
    let steps = [
        Vec3::new(-sx, 0.0, 0.0),
        Vec3::new(sx, 0.0, 0.0),
        Vec3::new(0.0, -sy, 0.0),
        Vec3::new(0.0, sy, 0.0),
    ];
    let mut sum = 0.0;
    for k in 0..4 {
        let delta = steps[k] + dir * (z[k] - pos.z);
        sum += edges[k] * obscurance(n, delta, ctx.c.horizon_threshold, 4.0 * falloff);
    }
    ctx.c.detail_strength * sum
}
