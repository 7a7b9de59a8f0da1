//! P4 importance map (spec §6.1–6.3): generate, post-process A and B, the
//! load counter and the limiter.

use super::sampling::{bilinear, from_unorm8, safe_pow, sat, unorm8, Plane};
use super::setup::{Constants, Ctx};
use assao_model::kernel;
use glam::Vec2;

/// Importance generate (§6.1): per quarter texel, the 16 base values of the 2×2 half texels
/// (2x + {0,1}, 2y + {0,1}) (clamped) of all four layers, each turned into a visibility
/// `sat(1 − strength · a)^pow`; importance = `sat(2 (max − min))^0.8`.
pub(super) fn generate(ctx: &Ctx, base: &[Plane<[u8; 2]>; 4]) -> Plane<u8> {
    importance_generate(&ctx.c, ctx.quarter, base)
}

/// Importance generate (§6.1) of any adaptive base (4 layers of (R, G) bytes, half size) with
/// these constants, at this quarter size: how the GPU tests get the importance a GPU's own base
/// should give.
pub fn importance_generate(
    c: &Constants,
    quarter: [u32; 2],
    base: &[Plane<[u8; 2]>; 4],
) -> Plane<u8> {
    Plane::from_fn(quarter, |x, y| {
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for layer in base {
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let a = from_unorm8(layer.get_clamped(2 * x as i64 + dx, 2 * y as i64 + dy)[0]);
                let v = safe_pow(sat(1.0 - c.shadow_strength * a), c.shadow_pow);
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        unorm8(safe_pow(sat(2.0 * (hi - lo)), 0.8))
    })
}

/// Mean of four bilinear (clamp) taps of `map` at the texel centre + `offsets` (quarter texels).
fn pinwheel(map: &Plane<u8>, x: u32, y: u32, offsets: [[f32; 2]; 4]) -> f32 {
    let size = map.size;
    let mut sum = 0.0;
    for [ox, oy] in offsets {
        let uv = Vec2::new(
            (x as f32 + 0.5 + ox) / size[0] as f32,
            (y as f32 + 0.5 + oy) / size[1] as f32,
        );
        sum += bilinear(size, uv, |i, j| from_unorm8(map.get(i, j)));
    }
    sum * 0.25
}

/// Post-process A (§6.2): mean of the taps at (−1.5, −0.5), (0.5, −1.5), (1.5, 0.5), (−0.5, 1.5).
pub fn post_a(map: &Plane<u8>) -> Plane<u8> {
    let offsets = [[-1.5, -0.5], [0.5, -1.5], [1.5, 0.5], [-0.5, 1.5]];
    Plane::from_fn(map.size, |x, y| unorm8(pinwheel(map, x, y, offsets)))
}

/// Post-process B (§6.2): the mirrored pinwheel (−0.5, −1.5), (1.5, −0.5), (0.5, 1.5),
/// (−1.5, 0.5), and the load counter: the sum of ⌊sat(result)·255 + 0.5⌋ over texels with
/// x mod 3 = 0 and y mod 3 = 0.
pub fn post_b(map: &Plane<u8>) -> (Plane<u8>, u32) {
    let offsets = [[-0.5, -1.5], [1.5, -0.5], [0.5, 1.5], [-1.5, 0.5]];
    let mut counter = 0u64;
    let stride = kernel::LOAD_COUNTER_STRIDE;
    let out = Plane::from_fn(map.size, |x, y| {
        let v = pinwheel(map, x, y, offsets);
        if x % stride == 0 && y % stride == 0 {
            counter += (sat(v) * 255.0 + 0.5).floor() as u64;
        }
        unorm8(v)
    });
    (out, counter.min(u32::MAX as u64) as u32)
}

/// The mean importance `counter · 9 / (Qw · Qh · 255)` (§6.3).
pub fn mean_importance(counter: u32, quarter: [u32; 2]) -> f32 {
    let s = kernel::LOAD_COUNTER_STRIDE as f32;
    counter as f32 * (s * s) / (quarter[0] as f32 * quarter[1] as f32 * 255.0)
}

/// The importance limiter `sat(limit / mean)`, 1 when the mean is 0 (§6.3, §8).
pub fn limiter(adaptive_limit: f32, mean: f32) -> f32 {
    if mean <= 0.0 {
        1.0
    } else {
        sat(adaptive_limit / mean)
    }
}
