//! Storage planes, texture addressing and filtering, 8-bit quantisation and edge packing:
//! the small building blocks every pass shares (spec §1.2, §4.10, §5.8).

use assao_model::kernel;
use glam::{Vec2, Vec3};

/// A 2D image, row-major, top row first: texel `(x, y)` is `data[y * width + x]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Plane<T> {
    /// `[width, height]`.
    pub size: [u32; 2],
    /// `width * height` texels.
    pub data: Vec<T>,
}

impl<T: Copy> Plane<T> {
    /// A plane with every texel set to `value`.
    pub fn filled(size: [u32; 2], value: T) -> Self {
        Plane {
            size,
            data: vec![value; size[0] as usize * size[1] as usize],
        }
    }

    /// A plane whose texel `(x, y)` is `f(x, y)`, evaluated in row-major order.
    pub fn from_fn(size: [u32; 2], mut f: impl FnMut(u32, u32) -> T) -> Self {
        let mut data = Vec::with_capacity(size[0] as usize * size[1] as usize);
        for y in 0..size[1] {
            for x in 0..size[0] {
                data.push(f(x, y));
            }
        }
        Plane { size, data }
    }

    pub fn width(&self) -> u32 {
        self.size[0]
    }

    pub fn height(&self) -> u32 {
        self.size[1]
    }

    /// The texel at `(x, y)`. Panics when `(x, y)` is outside the plane.
    pub fn get(&self, x: u32, y: u32) -> T {
        assert!(
            x < self.size[0] && y < self.size[1],
            "texel ({x}, {y}) outside a {:?} plane",
            self.size
        );
        self.data[y as usize * self.size[0] as usize + x as usize]
    }

    /// Overwrites the texel at `(x, y)`. Panics when `(x, y)` is outside the plane.
    pub fn set(&mut self, x: u32, y: u32, value: T) {
        assert!(x < self.size[0] && y < self.size[1]);
        let w = self.size[0] as usize;
        self.data[y as usize * w + x as usize] = value;
    }

    /// The texel at `(x, y)` with clamp-to-edge addressing.
    pub fn get_clamped(&self, x: i64, y: i64) -> T {
        self.get(clamp_coord(x, self.size[0]), clamp_coord(y, self.size[1]))
    }

    /// The texel at `(x, y)` with mirror(-repeat) addressing: −1 → 0, −2 → 1, n → n−1.
    pub fn get_mirrored(&self, x: i64, y: i64) -> T {
        self.get(mirror_coord(x, self.size[0]), mirror_coord(y, self.size[1]))
    }

    /// A plane of the same size with `f` applied to every texel.
    pub fn map<U>(&self, f: impl FnMut(&T) -> U) -> Plane<U> {
        Plane {
            size: self.size,
            data: self.data.iter().map(f).collect(),
        }
    }
}

/// Clamp-to-edge addressing of one integer coordinate into `[0, n − 1]` (`n ≥ 1`).
pub fn clamp_coord(i: i64, n: u32) -> u32 {
    i.clamp(0, n.max(1) as i64 - 1) as u32
}

/// Mirror-repeat addressing (D3D `MIRROR`, WebGPU `mirror-repeat`) of an integer texel
/// coordinate: the pattern 0..n−1, n−1..0 repeats, so −1 → 0, −2 → 1, n → n−1, n+1 → n−2.
pub fn mirror_coord(i: i64, n: u32) -> u32 {
    let n = n.max(1) as i64;
    let m = i.rem_euclid(2 * n);
    (if m >= n { 2 * n - 1 - m } else { m }) as u32
}

/// The texel a point sample at `uv` reads with clamp addressing:
/// `clamp(floor(uv · size), 0, size − 1)` on each axis.
pub fn point_texel(uv: Vec2, size: [u32; 2]) -> [u32; 2] {
    let t = |c: f32, n: u32| -> u32 {
        let f = (c * n as f32).floor();
        // NaN and huge values go to the edges as the clamp would.
        if f.is_nan() || f <= 0.0 {
            0
        } else if f >= (n - 1) as f32 {
            n - 1
        } else {
            f as u32
        }
    };
    [t(uv.x, size[0]), t(uv.y, size[1])]
}

/// Bilinear filtering with clamp-to-edge addressing at `uv` (texel centres at
/// `(i + 0.5) / size`), reading texels through `fetch`. Exact f32 weights (GPUs quantise the
/// sub-texel fraction, usually to 8 bits: compare with a tolerance).
pub fn bilinear(size: [u32; 2], uv: Vec2, fetch: impl Fn(u32, u32) -> f32) -> f32 {
    let px = uv.x * size[0] as f32 - 0.5;
    let py = uv.y * size[1] as f32 - 0.5;
    let (x0, y0) = (px.floor(), py.floor());
    let (fx, fy) = (px - x0, py - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let cx = |i: i64| clamp_coord(i, size[0]);
    let cy = |i: i64| clamp_coord(i, size[1]);
    let a = fetch(cx(x0), cy(y0));
    let b = fetch(cx(x0 + 1), cy(y0));
    let c = fetch(cx(x0), cy(y0 + 1));
    let d = fetch(cx(x0 + 1), cy(y0 + 1));
    let top = a + (b - a) * fx;
    let bottom = c + (d - c) * fx;
    top + (bottom - top) * fy
}

/// `clamp(x, 0, 1)`; NaN becomes 0 (as `saturate` on GPUs).
pub fn sat(x: f32) -> f32 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(0.0, 1.0)
    }
}

/// UNORM8 storage: `round(saturate(v) · 255)`, halves away from zero.
pub fn unorm8(v: f32) -> u8 {
    (sat(v) * 255.0).round() as u8
}

/// What a pass reads back from a UNORM8 texel: `byte / 255`.
pub fn from_unorm8(b: u8) -> f32 {
    b as f32 / 255.0
}

/// `x^p` defined at 0 as the shaders' `safe_pow` (spec §8 item 4): 0 for x ≤ 0 and p > 0, 1
/// for p = 0 (0^0 included).
pub fn safe_pow(x: f32, p: f32) -> f32 {
    if p == 0.0 {
        1.0
    } else if x <= 0.0 {
        0.0
    } else {
        x.max(1.0e-30).powf(p)
    }
}

/// `v / sqrt(max(|v|², 1e-30))`: the zero vector stays zero.
pub fn safe_normalize(v: Vec3) -> Vec3 {
    v / v.length_squared().max(1.0e-30).sqrt()
}

/// Packs four edge values (L, R, T, B; 1 = no edge) into one byte (spec §4.10):
/// `k = round(sat(e) · 3.05)` (ties to even, HLSL/WGSL `round`), byte = 64 kL + 16 kR + 4 kT + kB.
/// The GPU stores byte/255 in a UNORM channel, which quantises back to exactly this byte.
pub fn pack_edges(edges: [f32; 4]) -> u8 {
    let k = |e: f32| {
        (sat(e) * kernel::EDGE_PACK_SCALE)
            .round_ties_even()
            .min(3.0) as u8
    };
    64 * k(edges[0]) + 16 * k(edges[1]) + 4 * k(edges[2]) + k(edges[3])
}

/// Unpacks [`pack_edges`] (spec §4.10): four 2-bit fields from the high bits down (L, R, T, B),
/// each /3, then `sat(edge + inv_sharpness)`.
pub fn unpack_edges(byte: u8, inv_sharpness: f32) -> [f32; 4] {
    let field = |shift: u32| sat(((byte >> shift) & 3) as f32 / 3.0 + inv_sharpness);
    [field(6), field(4), field(2), field(0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safe_pow_is_defined_at_zero() {
        // §8 item 4: a fully occluded value stays black at any positive power (the shaders'
        // former max(x, 1e-7) gave 1e-7^0.1 = 0.2 there), and power 0 gives 1, 0^0 included.
        for p in [0.1, 0.25, 1.5, 10.0] {
            assert_eq!(safe_pow(0.0, p), 0.0, "0^{p}");
            assert_eq!(safe_pow(0.5, p), 0.5f32.powf(p), "0.5^{p}");
        }
        assert_eq!(safe_pow(0.0, 0.0), 1.0);
        assert_eq!(safe_pow(0.3, 0.0), 1.0);
    }

    #[test]
    fn mirror_and_clamp_addressing() {
        assert_eq!(mirror_coord(-1, 5), 0);
        assert_eq!(mirror_coord(-2, 5), 1);
        assert_eq!(mirror_coord(5, 5), 4);
        assert_eq!(mirror_coord(6, 5), 3);
        assert_eq!(mirror_coord(-2, 1), 0);
        assert_eq!(clamp_coord(-3, 5), 0);
        assert_eq!(clamp_coord(9, 5), 4);
    }

    #[test]
    fn bilinear_halfway_and_clamped() {
        let p = Plane::from_fn([4, 1], |x, _| x as f32);
        let f = |x, y| p.get(x, y);
        assert!((bilinear([4, 1], Vec2::new(0.25, 0.5), f) - 0.5).abs() < 1e-6);
        assert!((bilinear([4, 1], Vec2::new(-1.0, 0.5), f) - 0.0).abs() < 1e-6);
        assert!((bilinear([4, 1], Vec2::new(0.875, 0.5), f) - 3.0).abs() < 1e-6);
    }

    #[test]
    fn point_texel_is_floor_then_clamp() {
        assert_eq!(point_texel(Vec2::new(0.26, 0.99), [4, 10]), [1, 9]);
        assert_eq!(point_texel(Vec2::new(-0.3, 1.7), [4, 10]), [0, 9]);
    }

    #[test]
    fn unorm8_rounds_half_away_from_zero() {
        assert_eq!(unorm8(0.5), 128);
        assert_eq!(unorm8(1.5), 255);
        assert_eq!(unorm8(-0.1), 0);
        assert_eq!(unorm8(f32::NAN), 0);
    }
}
