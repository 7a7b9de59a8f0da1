//! The converged many-tap estimator (the spec's "512-tap reference", §4.3), the oracle of
//! sampling error.
//!
//! Same estimator as the preset's generate pass (§4.2–4.4, §4.9: radius with near limit,
//! precision pull, horizon threshold, quadratic falloff, halo reduction when the preset has
//! HALO_REDUCTION, strength, clamp, fade and power), but:
//! - evaluated at every full-res viewport pixel, with the pixel's own linear depth (f32,
//!   sky-clamped, not rounded to f16) and its own normal (supplied and decoded, or reconstructed
//!   per §7.1 in f32 without 8-bit quantisation);
//! - taps read full-res linear depth with point-clamp addressing; no MIPs, no deinterleaving;
//! - the lookup radius is §4.2's in full-res pixels: ρ = 0.85 · R_eff / s_x with
//!   s_x = z · 2 tx / W, times `temporal_supersampling_radius_offset` (the mean of the 20
//!   pattern scales of §3.4 is exactly that offset);
//! - the disk is a Vogel (golden-angle) spiral of `taps` points, rᵢ = sqrt((i + 0.5) / taps),
//!   φᵢ = i · 137.5° + φ₀(x, y), uniform in area; φ₀ is a per-pixel rotation from the R2
//!   sequence, 2π · frac(0.7548777 x + 0.5698403 y). Every point is evaluated at ±offset like
//!   the spec's taps. All taps weigh 1 (times the halo factor): the 32-entry table's weights
//!   only compensate for the uneven density of its short prefixes, and a constant weight
//!   cancels in the normalisation;
//! - offsets are rounded to whole pixels (ties to even, as §4.4) and a sample's view position
//!   uses its (unclamped) sample uv, as the generate pass does;
//! - no detail AO, no edges (so no thin-feature fade), no blur, no 8-bit storage;
//! - with SKIP_OFFSCREEN, a sample outside the viewport is skipped, as the generate pass
//!   does (the estimator the preset runs, converged), else clamped onto the edge.

use super::generate::{halo, obscurance, visibility};
use super::prepare::{exact_normals, linear_depths};
use super::sampling::{point_texel, Plane};
use super::setup::Ctx;
use super::{Error, Input};
use assao_model::{kernel, Features};
use glam::Vec2;

/// Most taps [`converged`] accepts.
pub const MAX_CONVERGED_TAPS: u32 = 1 << 16;

/// The converged visibility in [0, 1] at every viewport pixel (W×H); 1 at sky pixels.
/// `taps` in 1..=65536 (each evaluated at ±offset, so 2 · taps samples).
pub fn converged(input: &Input, taps: u32) -> Result<Plane<f32>, Error> {
    if taps == 0 || taps > MAX_CONVERGED_TAPS {
        return Err(Error::Taps(taps));
    }
    let ctx = Ctx::new(input)?;
    let lin = linear_depths(&ctx, input);
    let normals = exact_normals(&ctx, input, &lin);
    let golden = std::f32::consts::PI * (3.0 - 5.0f32.sqrt());
    let disk: Vec<(f32, f32)> = (0..taps)
        .map(|i| (((i as f32 + 0.5) / taps as f32).sqrt(), i as f32 * golden))
        .collect();
    let radius_offset = input.settings.temporal_supersampling_radius_offset;
    let c = &ctx.c;
    let (w, h) = (ctx.w as f32, ctx.h as f32);
    let halo_on = ctx.has(Features::HALO_REDUCTION);
    let skip_offscreen = ctx.has(Features::SKIP_OFFSCREEN);
    Ok(Plane::from_fn([ctx.w, ctx.h], |x, y| {
        let z = lin.get(x, y);
        if z >= c.max_view_depth {
            return 1.0;
        }
        let uv = Vec2::new((x as f32 + 0.5) / w, (y as f32 + 0.5) / h);
        let unpulled = ctx.proj.view_pos(uv, z);
        let sx = z * 2.0 * ctx.proj.tx / w;
        let r_eff = c.radius_at(unpulled.length());
        let rho = kernel::RADIUS_SHRINK * r_eff / sx * radius_offset;
        let falloff = -1.0 / (r_eff * r_eff);
        let pos = unpulled * c.precision_offset_mod;
        let n = normals.at(x, y);
        let phase = (0.754_877_7 * x as f32 + 0.569_840_3 * y as f32).fract();
        let phi0 = std::f32::consts::TAU * phase;
        let (mut num, mut sum) = (0.0f32, 0.0f32);
        for &(r, phi) in &disk {
            let (s, co) = (phi + phi0).sin_cos();
            let o = Vec2::new(
                (rho * r * co).round_ties_even(),
                (rho * r * s).round_ties_even(),
            );
            let step = o / Vec2::new(w, h);
            for s_uv in [uv + step, uv - step] {
                let outside = s_uv.x < 0.0 || s_uv.y < 0.0 || s_uv.x >= 1.0 || s_uv.y >= 1.0;
                if skip_offscreen && outside {
                    continue;
                }
                let [tx, ty] = point_texel(s_uv, [ctx.w, ctx.h]);
                let delta = ctx.proj.view_pos(s_uv, lin.get(tx, ty)) - pos;
                let wgt = if halo_on {
                    halo(delta.z, c.effect_radius)
                } else {
                    1.0
                };
                num += wgt * obscurance(n, delta, c.horizon_threshold, falloff);
                sum += wgt;
            }
        }
        visibility(&ctx, num / sum.max(1.0e-30), c.fade(pos.z))
    }))
}
