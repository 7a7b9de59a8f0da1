//! A scene's primitives behind cheap bounding-sphere rejection, answering the same occlusion
//! queries as [`Tracer::occluded`] with the same intersection code.

use crate::scene::{Primitive, Tracer};
use glam::DVec3;

/// The primitives of a scene, each with a bounding sphere (planes have none), for many
/// shadow-ray queries. Every query gives exactly what [`Tracer::occluded`] gives for the
/// same primitives: the rejection is conservative (the spheres are padded), and what passes
/// it is tested by a [`Tracer`] of that one primitive.
#[derive(Clone, Debug)]
pub struct Occluders {
    /// Unbounded primitives (planes) first, so the common hit ends a query early.
    unbounded: Vec<Tracer>,
    bounded: Vec<(Bound, Tracer)>,
}

#[derive(Clone, Copy, Debug)]
struct Bound {
    center: DVec3,
    radius: f64,
}

impl Occluders {
    pub fn new(primitives: &[Primitive]) -> Occluders {
        let mut unbounded = Vec::new();
        let mut bounded = Vec::new();
        for p in primitives {
            let tracer = Tracer::new(std::slice::from_ref(p));
            match bound(p) {
                Some(b) => bounded.push((b, tracer)),
                None => unbounded.push(tracer),
            }
        }
        Occluders { unbounded, bounded }
    }

    /// Whether anything lies at t in (`t_min`, `t_max`] along `origin + t · dir`, as
    /// [`Tracer::occluded`].
    pub fn occluded(&self, origin: [f64; 3], dir: [f64; 3], t_min: f64, t_max: f64) -> bool {
        let (o, d) = (DVec3::from(origin), DVec3::from(dir));
        self.unbounded
            .iter()
            .any(|t| t.occluded(origin, dir, t_min, t_max))
            || self
                .bounded
                .iter()
                .any(|(b, t)| b.may_hit(o, d, t_max) && t.occluded(origin, dir, t_min, t_max))
    }
}

/// A sphere around the primitive, padded by a relative 1e-9 (far above the rounding of the
/// test below), or `None` for planes and for primitives the tracer never hits anyway.
fn bound(p: &Primitive) -> Option<Bound> {
    let (center, radius) = match *p {
        Primitive::Plane { .. } => return None,
        Primitive::Sphere { center, radius } => (DVec3::from(center), radius),
        Primitive::Box {
            center,
            half_extents,
            ..
        } => (DVec3::from(center), DVec3::from(half_extents).length()),
    };
    // A non-finite bound (an invalid primitive) keeps the primitive unconditionally tested.
    (center.is_finite() && radius.is_finite()).then(|| Bound {
        center,
        radius: radius * (1.0 + 1e-9) + 1e-12 * center.abs().max_element(),
    })
}

impl Bound {
    /// False only when `o + t · d`, t in [0, `t_max`], certainly misses the sphere. `d` need
    /// not be unit; a NaN anywhere makes a comparison false and so keeps the primitive.
    fn may_hit(&self, o: DVec3, d: DVec3, t_max: f64) -> bool {
        let oc = self.center - o;
        let dd = d.dot(d);
        let along = oc.dot(d); // t of the closest approach, times |d|²
        let r2 = self.radius * self.radius;
        let dist2 = oc.dot(oc);
        if dist2 <= r2 {
            return true; // starts inside
        }
        if along < 0.0 {
            return false; // outside and moving away
        }
        // Squared distance of the line from the centre: |oc|² − along² / |d|².
        let miss2 = dist2 - along * along / dd;
        if miss2 > r2 {
            return false;
        }
        // The entry point: t = (along − √(r² − miss²) |d|) / |d|², beyond t_max?
        let entry = (along - ((r2 - miss2).max(0.0) * dd).sqrt()) / dd;
        entry.partial_cmp(&t_max) != Some(std::cmp::Ordering::Greater)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Vec<Primitive> {
        vec![
            Primitive::Plane {
                point: [0.0; 3],
                normal: [0.0, 1.0, 0.0],
            },
            Primitive::Sphere {
                center: [0.0, 1.0, 0.0],
                radius: 1.0,
            },
            Primitive::Box {
                center: [2.0, 0.5, -1.0],
                half_extents: [0.5, 0.5, 0.3],
                rotation_degrees: [10.0, 30.0, 0.0],
            },
        ]
    }

    #[test]
    fn agrees_with_the_plain_tracer_on_many_rays() {
        let prims = scene();
        let (plain, fast) = (Tracer::new(&prims), Occluders::new(&prims));
        let mut rng = super::super::sampling::SplitMix64::for_point(1, 2);
        let mut hits = 0;
        for i in 0..200_000 {
            let mut r = || 6.0 * rng.next_f64() - 3.0;
            let o = [r(), r().abs() + 1e-3, r()];
            let d = [r(), r(), r()];
            let t_max = [0.5, 2.0, f64::INFINITY][i % 3];
            let want = plain.occluded(o, d, 0.0, t_max);
            assert_eq!(fast.occluded(o, d, 0.0, t_max), want, "{o:?} {d:?} {t_max}");
            hits += usize::from(want);
        }
        assert!(hits > 1000);
    }

    #[test]
    fn rejects_spheres_behind_and_beyond_reach() {
        let b = Bound {
            center: DVec3::new(0.0, 0.0, 5.0),
            radius: 1.0,
        };
        assert!(b.may_hit(DVec3::ZERO, DVec3::Z, 10.0));
        assert!(b.may_hit(DVec3::ZERO, DVec3::Z, 4.0));
        assert!(!b.may_hit(DVec3::ZERO, DVec3::Z, 3.9));
        assert!(!b.may_hit(DVec3::ZERO, DVec3::NEG_Z, 10.0));
        assert!(!b.may_hit(DVec3::ZERO, DVec3::X, 10.0));
        assert!(b.may_hit(DVec3::new(0.0, 0.0, 5.5), DVec3::X, 0.1));
        assert!(b.may_hit(DVec3::ZERO, DVec3::new(0.0, 0.0, 2.0), 2.0));
        assert!(!b.may_hit(DVec3::ZERO, DVec3::new(0.0, 0.0, 2.0), 1.9));
    }
}
