//! P7 apply (spec §5.5, §5.6): the full-resolution re-interleave.

use super::sampling::{bilinear, from_unorm8, unorm8, unpack_edges, Plane};
use super::setup::Ctx;
use assao_model::Features;
use glam::Vec2;

/// The W×H output byte; 255 outside the full scissor.
pub(super) fn apply(ctx: &Ctx, layers: &[Plane<[u8; 2]>; 4]) -> Plane<u8> {
    let s = ctx.full_scissor;
    Plane::from_fn([ctx.w, ctx.h], |x, y| {
        if x < s[0] || x >= s[2] || y < s[1] || y >= s[3] {
            return 255;
        }
        let ao = if ctx.has(Features::SMART_APPLY) {
            smart(ctx, layers, x, y)
        } else {
            non_smart(ctx, layers, x, y)
        };
        unorm8(ao)
    })
}

fn sample(layer: &Plane<[u8; 2]>, uv: Vec2) -> f32 {
    bilinear(layer.size, uv, |i, j| from_unorm8(layer.get(i, j)[0]))
}

/// §5.5: own slice by integer load, the horizontal, vertical and diagonal partners bilinearly at
/// full-res coordinates scaled by 1/(2 Hw), 1/(2 Hh), slid away from edges.
fn smart(ctx: &Ctx, layers: &[Plane<[u8; 2]>; 4], x: u32, y: u32) -> f32 {
    let (mx, my) = ((x % 2) as usize, (y % 2) as usize);
    let own = mx + 2 * my;
    let hor = (1 - mx) + 2 * my;
    let ver = mx + 2 * (1 - my);
    let diag = (1 - mx) + 2 * (1 - my);
    let centre = layers[own].get(x / 2, y / 2);
    let [el, er, et, eb] = unpack_edges(centre[1], ctx.c.inv_sharpness);
    let (dx, dy) = (er - el, eb - et);
    let scale = Vec2::new(
        1.0 / (2.0 * ctx.half[0] as f32),
        1.0 / (2.0 * ctx.half[1] as f32),
    );
    let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
    let (fmx, fmy) = (mx as f32, my as f32);
    let uv_h = Vec2::new(cx + fmx + dx - 0.5, cy + 0.5 - fmy) * scale;
    let uv_v = Vec2::new(cx + 0.5 - fmx, cy + fmy - 0.5 + dy) * scale;
    let uv_d = Vec2::new(cx + fmx - 0.5 + dx, cy + fmy - 0.5 + dy) * scale;
    let vh = sample(&layers[hor], uv_h);
    let vv = sample(&layers[ver], uv_v);
    let vd = sample(&layers[diag], uv_d);
    let wh = (el + er) * 0.5;
    let wv = (et + eb) * 0.5;
    let wd = (wh + wv) * 0.5;
    (from_unorm8(centre[0]) + wh * vh + wv * vv + wd * vd) / (1.0 + wh + wv + wd)
}

/// §5.6: mean of the layers (0 and 3 only with HALF_SLICES), each sampled bilinearly at the
/// full-res pixel centre uv.
fn non_smart(ctx: &Ctx, layers: &[Plane<[u8; 2]>; 4], x: u32, y: u32) -> f32 {
    let uv = Vec2::new(
        (x as f32 + 0.5) / ctx.w as f32,
        (y as f32 + 0.5) / ctx.h as f32,
    );
    let used: &[usize] = if ctx.has(Features::HALF_SLICES) {
        &[0, 3]
    } else {
        &[0, 1, 2, 3]
    };
    used.iter().map(|&p| sample(&layers[p], uv)).sum::<f32>() / used.len() as f32
}
