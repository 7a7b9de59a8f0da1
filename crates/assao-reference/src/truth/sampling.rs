//! Per-point ray directions: a seeded SplitMix64 stream, a jittered n × n grid on the unit
//! square, the concentric map onto the unit disc and its lift to the cosine-weighted
//! hemisphere, turned by a random angle about the normal.

use glam::DVec3;
use std::f64::consts::{FRAC_PI_4, TAU};

/// SplitMix64 (Steele, Lea and Flood, 2014): a 64-bit counter advanced by the golden-ratio
/// increment and passed through a bijective mixer. Small, fast, and good enough for jitter.
#[derive(Clone, Copy, Debug)]
pub(super) struct SplitMix64 {
    state: u64,
}

const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// The SplitMix64 output function: a bijection of u64 with good avalanche.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl SplitMix64 {
    /// The stream of one point: the seed and the pixel index are mixed (not added), so
    /// neighbouring seeds and neighbouring pixels give unrelated streams.
    pub(super) fn for_point(seed: u64, pixel_index: u64) -> SplitMix64 {
        SplitMix64 {
            state: mix(seed ^ mix(pixel_index.wrapping_add(GOLDEN))),
        }
    }

    pub(super) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix(self.state)
    }

    /// Uniform in [0, 1): the top 53 bits.
    pub(super) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The side of the stratification grid for a requested ray count: the nearest integer to its
/// square root, at least 1 (so `rays` is rounded to the nearest square, and 0 means 1).
pub(super) fn grid_side(rays: u32) -> u32 {
    (f64::from(rays).sqrt().round() as u32).max(1)
}

/// The concentric map of Shirley and Chiu (1997) from [0, 1)² onto the unit disc: squares
/// around the centre go to rings, so strata stay compact and area is preserved.
pub(super) fn concentric_disc(u: f64, v: f64) -> (f64, f64) {
    let a = 2.0 * u - 1.0;
    let b = 2.0 * v - 1.0;
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let (r, phi) = if a.abs() > b.abs() {
        (a, FRAC_PI_4 * (b / a))
    } else {
        (b, 2.0 * FRAC_PI_4 - FRAC_PI_4 * (a / b))
    };
    let (s, c) = phi.sin_cos();
    (r * c, r * s)
}

/// A right-handed orthonormal (tangent, bitangent) pair completing the unit `n`, continuous
/// except across n.z = 0 (the branch-free construction of Duff et al., 2017).
fn tangent_frame(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// The unit directions of one point, visited in a fixed order: cell (i, j) of an n × n grid
/// gets one uniformly jittered sample, mapped onto the disc, lifted to the hemisphere around
/// `n` (density cos θ / π) in a tangent frame turned by a random angle about `n`.
pub(super) struct Directions {
    rng: SplitMix64,
    side: u32,
    /// 1 / side.
    cell: f64,
    /// The next cell: column i, row j (j = side when done).
    i: u32,
    j: u32,
    tangent: DVec3,
    bitangent: DVec3,
    normal: DVec3,
}

impl Directions {
    /// `normal` must be unit.
    pub(super) fn new(normal: DVec3, side: u32, mut rng: SplitMix64) -> Directions {
        let (t, b) = tangent_frame(normal);
        // The per-point rotation decorrelates neighbouring points without breaking the
        // strata (a Cranley–Patterson shift of the square would split the cells that wrap).
        let (s, c) = (TAU * rng.next_f64()).sin_cos();
        Directions {
            rng,
            side,
            cell: 1.0 / f64::from(side),
            i: 0,
            j: 0,
            tangent: t * c + b * s,
            bitangent: b * c - t * s,
            normal,
        }
    }
}

impl Iterator for Directions {
    type Item = DVec3;

    fn next(&mut self) -> Option<DVec3> {
        if self.j >= self.side {
            return None;
        }
        let (i, j) = (self.i, self.j);
        self.i += 1;
        if self.i == self.side {
            (self.i, self.j) = (0, self.j + 1);
        }
        let u = (f64::from(i) + self.rng.next_f64()) * self.cell;
        let v = (f64::from(j) + self.rng.next_f64()) * self.cell;
        let (x, y) = concentric_disc(u, v);
        let z = (1.0 - x * x - y * y).max(0.0).sqrt();
        Some(self.tangent * x + self.bitangent * y + self.normal * z)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let done = u64::from(self.j.min(self.side)) * u64::from(self.side) + u64::from(self.i);
        let left = (u64::from(self.side).pow(2) - done) as usize;
        (left, Some(left))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_side_rounds_to_the_nearest_square() {
        for (rays, side) in [
            (0, 1),
            (1, 1),
            (2, 1),
            (3, 2),
            (1024, 32),
            (1000, 32),
            (4096, 64),
        ] {
            assert_eq!(grid_side(rays), side, "{rays} rays");
        }
        assert_eq!(grid_side(u32::MAX), 65536);
    }

    #[test]
    fn unit_floats_stay_in_range_and_streams_differ() {
        let mut a = SplitMix64::for_point(0, 0);
        let mut b = SplitMix64::for_point(0, 1);
        let mut c = SplitMix64::for_point(1, 0);
        let (mut lo, mut hi) = (1.0f64, 0.0f64);
        for _ in 0..10_000 {
            let x = a.next_f64();
            lo = lo.min(x);
            hi = hi.max(x);
            assert!((0.0..1.0).contains(&x));
        }
        assert!(lo < 1e-3 && hi > 0.999, "{lo} {hi}");
        let (x, y, z) = (a.next_u64(), b.next_u64(), c.next_u64());
        assert!(x != y && y != z && x != z);
    }

    #[test]
    fn concentric_map_lands_in_the_disc_and_keeps_area() {
        // Each of the 4 × 4 cells maps to 1/16 of the disc: count a fine grid's images.
        let n = 400;
        let mut inner = 0;
        for j in 0..n {
            for i in 0..n {
                let (u, v) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
                let (x, y) = concentric_disc(u, v);
                let r2 = x * x + y * y;
                assert!(r2 <= 1.0 + 1e-12);
                // The centre square [1/4, 3/4)² maps to the disc of radius 1/2.
                if (0.25..0.75).contains(&u) && (0.25..0.75).contains(&v) {
                    assert!(r2 <= 0.25 + 1e-12);
                    inner += 1;
                }
            }
        }
        assert_eq!(inner, n * n / 4);
        assert_eq!(concentric_disc(0.5, 0.5), (0.0, 0.0));
    }

    #[test]
    fn directions_are_unit_in_the_hemisphere_with_cosine_mean() {
        for n in [
            DVec3::Y,
            DVec3::NEG_Z,
            DVec3::Z,
            DVec3::new(0.3, -0.5, 0.8).normalize(),
        ] {
            let (t, b) = tangent_frame(n);
            assert!(t.dot(n).abs() < 1e-15 && b.dot(n).abs() < 1e-15 && t.dot(b).abs() < 1e-15);
            assert!((t.cross(b) - n).length() < 1e-15);
            let dirs: Vec<DVec3> = Directions::new(n, 64, SplitMix64::for_point(7, 3)).collect();
            assert_eq!(dirs.len(), 4096);
            let mut mean_cos = 0.0;
            for d in &dirs {
                assert!((d.length() - 1.0).abs() < 1e-14 && d.dot(n) >= 0.0);
                mean_cos += d.dot(n);
            }
            // E[cos θ] under density cos θ / π is 2/3.
            mean_cos /= dirs.len() as f64;
            assert!((mean_cos - 2.0 / 3.0).abs() < 1e-3, "{mean_cos}");
        }
    }
}
