//! P6 blur iterations (spec §5.1–5.4). Every kernel passes the centre's packed
//! edges (G) through and runs only inside the half scissor; elsewhere the output is (255, 255).

use super::sampling::{bilinear, from_unorm8, unorm8, unpack_edges, Plane};
use super::setup::{BlurKind, Ctx};
use glam::Vec2;

/// One blur iteration of one slice.
pub(super) fn blur(ctx: &Ctx, kind: BlurKind, src: &Plane<[u8; 2]>) -> Plane<[u8; 2]> {
    let inv = ctx.c.inv_sharpness;
    Plane::from_fn(ctx.half, |x, y| {
        if !ctx.in_half_scissor(x, y) {
            return [255, 255];
        }
        let centre = src.get(x, y);
        let v = match kind {
            BlurKind::Smart => smart(src, x, y, inv),
            BlurKind::Wide => wide(src, x, y, inv),
            BlurKind::NonSmart => non_smart(src, x, y),
        };
        [unorm8(v), centre[1]]
    })
}

/// §5.1: centre weight 0.5, each axis neighbour (mirror) weighted by the centre's edge.
fn smart(src: &Plane<[u8; 2]>, x: u32, y: u32, inv: f32) -> f32 {
    let (xi, yi) = (x as i64, y as i64);
    let centre = src.get(x, y);
    let e = unpack_edges(centre[1], inv);
    let value = |dx, dy| from_unorm8(src.get_mirrored(xi + dx, yi + dy)[0]);
    let n = [value(-1, 0), value(1, 0), value(0, -1), value(0, 1)];
    let mut sum = 0.5 * from_unorm8(centre[0]);
    let mut wsum = 0.5;
    for k in 0..4 {
        sum += e[k] * n[k];
        wsum += e[k];
    }
    sum / wsum
}

/// §5.2: neighbours at ±2 (mirror), weight = centre edge × the neighbour's edge facing back;
/// centre weight 0.8.
fn wide(src: &Plane<[u8; 2]>, x: u32, y: u32, inv: f32) -> f32 {
    let (xi, yi) = (x as i64, y as i64);
    let centre = src.get(x, y);
    let e = unpack_edges(centre[1], inv);
    // (offset, the neighbour's edge index facing the centre): L ↔ R, T ↔ B.
    let dirs = [((-2, 0), 1), ((2, 0), 0), ((0, -2), 3), ((0, 2), 2)];
    let mut sum = 0.8 * from_unorm8(centre[0]);
    let mut wsum = 0.8;
    for (k, ((dx, dy), back)) in dirs.into_iter().enumerate() {
        let t = src.get_mirrored(xi + dx, yi + dy);
        let w = e[k] * unpack_edges(t[1], inv)[back];
        sum += w * from_unorm8(t[0]);
        wsum += w;
    }
    sum / wsum
}

/// §5.3: the centre and four bilinear (clamp) taps at (−1.5, −0.5), (0.5, −1.5), (−0.5, 1.5),
/// (1.5, 0.5) half texels, 0.2 each.
fn non_smart(src: &Plane<[u8; 2]>, x: u32, y: u32) -> f32 {
    let size = src.size;
    let offsets = [
        [0.0, 0.0],
        [-1.5, -0.5],
        [0.5, -1.5],
        [-0.5, 1.5],
        [1.5, 0.5],
    ];
    let mut sum = 0.0;
    for [ox, oy] in offsets {
        let uv = Vec2::new(
            (x as f32 + 0.5 + ox) / size[0] as f32,
            (y as f32 + 0.5 + oy) / size[1] as f32,
        );
        sum += 0.2 * bilinear(size, uv, |i, j| from_unorm8(src.get(i, j)[0]));
    }
    sum
}
