//! Exact ray–primitive intersection in f64: closed forms, no tessellation, no iteration.

use super::Primitive;
use glam::{DMat3, DVec3};

/// The smallest t [`Scene::intersect`](super::Scene::intersect) accepts, in world units
/// (metres) for a unit direction: rays leaving a surface do not hit it again.
pub const RAY_EPSILON: f64 = 1e-9;

/// Where a ray meets the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter: position = origin + t · dir.
    pub t: f64,
    /// World space.
    pub position: [f64; 3],
    /// Unit surface normal in world space, facing the ray's origin (against `dir`).
    pub normal: [f64; 3],
    /// Index of the primitive in [`Scene::primitives`](super::Scene::primitives).
    pub primitive: usize,
}

/// A scene's primitives prepared for intersection (unit plane normals, box rotation
/// matrices), to be built once and queried for many rays.
#[derive(Clone, Debug)]
pub struct Tracer {
    shapes: Vec<Shape>,
}

#[derive(Clone, Copy, Debug)]
enum Shape {
    /// A primitive that [`Scene::validate`](super::Scene::validate) would reject.
    Invalid,
    /// Unit normal.
    Plane {
        point: DVec3,
        normal: DVec3,
    },
    Sphere {
        center: DVec3,
        radius: f64,
    },
    /// world = center + rotation · local.
    Box {
        center: DVec3,
        half: DVec3,
        rotation: DMat3,
    },
}

impl Tracer {
    /// A primitive with values that [`Scene::validate`](super::Scene::validate) rejects
    /// (zero normal, non-positive or non-finite size or position, non-finite rotation) is
    /// never hit.
    pub fn new(primitives: &[Primitive]) -> Tracer {
        Tracer {
            shapes: primitives.iter().map(Shape::new).collect(),
        }
    }

    /// The nearest hit of `origin + t · dir` with t in (`t_min`, `t_max`]; on a tie the
    /// lower primitive index wins. `None` for a zero or non-finite direction.
    pub fn intersect(
        &self,
        origin: [f64; 3],
        dir: [f64; 3],
        t_min: f64,
        t_max: f64,
    ) -> Option<Hit> {
        let (o, d) = (DVec3::from(origin), DVec3::from(dir));
        self.intersect_vec(o, d, t_min, t_max)
            .map(|(t, normal, primitive)| Hit {
                t,
                position: (o + d * t).to_array(),
                normal: normal.to_array(),
                primitive,
            })
    }

    /// Whether anything lies at t in (`t_min`, `t_max`] (stops at the first hit found).
    pub fn occluded(&self, origin: [f64; 3], dir: [f64; 3], t_min: f64, t_max: f64) -> bool {
        let (o, d) = (DVec3::from(origin), DVec3::from(dir));
        valid_dir(d)
            && self
                .shapes
                .iter()
                .any(|s| s.intersect(o, d, t_min, t_max).is_some())
    }

    pub(super) fn intersect_vec(
        &self,
        o: DVec3,
        d: DVec3,
        t_min: f64,
        t_max: f64,
    ) -> Option<(f64, DVec3, usize)> {
        if !valid_dir(d) {
            return None;
        }
        let mut best: Option<(f64, DVec3, usize)> = None;
        for (i, shape) in self.shapes.iter().enumerate() {
            let limit = best.map_or(t_max, |b| b.0);
            if let Some((t, n)) = shape.intersect(o, d, t_min, limit) {
                if best.is_none_or(|b| t < b.0) {
                    best = Some((t, n, i));
                }
            }
        }
        best
    }
}

fn valid_dir(d: DVec3) -> bool {
    d.is_finite() && d != DVec3::ZERO
}

impl Primitive {
    /// This primitive alone: the nearest t in (`t_min`, `t_max`] of `origin + t · dir` on
    /// it, with the unit normal there facing the origin.
    pub fn intersect(
        &self,
        origin: [f64; 3],
        dir: [f64; 3],
        t_min: f64,
        t_max: f64,
    ) -> Option<(f64, [f64; 3])> {
        let d = DVec3::from(dir);
        if !valid_dir(d) {
            return None;
        }
        Shape::new(self)
            .intersect(DVec3::from(origin), d, t_min, t_max)
            .map(|(t, n)| (t, n.to_array()))
    }

    /// The rotation of a [`Primitive::Box`] (identity for the others): Rx(a) · Ry(b) · Rz(c)
    /// of `rotation_degrees`, with exact values at multiples of 90°.
    pub fn rotation(&self) -> DMat3 {
        match self {
            Primitive::Box {
                rotation_degrees, ..
            } => euler_xyz_degrees(*rotation_degrees),
            _ => DMat3::IDENTITY,
        }
    }
}

impl Shape {
    fn new(p: &Primitive) -> Shape {
        let finite = |v: &[f64; 3]| DVec3::from(*v).is_finite();
        match p {
            Primitive::Plane { point, normal } => {
                let normal = DVec3::from(*normal).normalize_or_zero();
                if !finite(point) || normal == DVec3::ZERO {
                    return Shape::Invalid;
                }
                Shape::Plane {
                    point: DVec3::from(*point),
                    normal,
                }
            }
            Primitive::Sphere { center, radius } => {
                if !finite(center) || !radius.is_finite() || *radius <= 0.0 {
                    return Shape::Invalid;
                }
                Shape::Sphere {
                    center: DVec3::from(*center),
                    radius: *radius,
                }
            }
            Primitive::Box {
                center,
                half_extents,
                rotation_degrees,
            } => {
                let half = DVec3::from(*half_extents);
                if !finite(center)
                    || !half.is_finite()
                    || half.min_element() <= 0.0
                    || !finite(rotation_degrees)
                {
                    return Shape::Invalid;
                }
                Shape::Box {
                    center: DVec3::from(*center),
                    half,
                    rotation: p.rotation(),
                }
            }
        }
    }

    /// Nearest t in (t_min, t_max] and the unit normal facing against `d`.
    fn intersect(&self, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<(f64, DVec3)> {
        let accept = |t: f64| t > t_min && t <= t_max;
        match *self {
            Shape::Invalid => None,
            Shape::Plane { point, normal } => {
                let denom = normal.dot(d);
                if denom == 0.0 || !denom.is_finite() {
                    return None;
                }
                let t = normal.dot(point - o) / denom;
                accept(t).then(|| (t, if denom > 0.0 { -normal } else { normal }))
            }
            Shape::Sphere { center, radius } => {
                let oc = o - center;
                let a = d.dot(d);
                let b = oc.dot(d);
                // b² − a c, written so that it does not cancel for rays far from the centre:
                // a (r² − |oc − (b / a) d|²), |oc − (b / a) d| being the ray's distance to
                // the centre.
                let q = oc - d * (b / a);
                let disc = a * (radius * radius - q.dot(q));
                // (A NaN from non-finite input flows through to no accepted t.)
                if disc < 0.0 {
                    return None;
                }
                // Stable roots: h = −(b + sign(b) √disc), t = h / a and c / h.
                let h = -(b + disc.sqrt().copysign(b));
                let c = oc.dot(oc) - radius * radius;
                let (t0, t1) = if h == 0.0 { (0.0, 0.0) } else { (h / a, c / h) };
                let (t0, t1) = (t0.min(t1), t0.max(t1));
                let t = [t0, t1].into_iter().find(|&t| accept(t))?;
                let outward = (oc + d * t).normalize_or_zero();
                let n = if outward.dot(d) > 0.0 {
                    -outward
                } else {
                    outward
                };
                (n != DVec3::ZERO).then_some((t, n))
            }
            Shape::Box {
                center,
                half,
                rotation,
            } => {
                // Slabs in the box's frame (rotation is orthonormal: its transpose inverts it).
                let inv = rotation.transpose();
                let lo = inv * (o - center);
                let ld = inv * d;
                let (mut t_in, mut axis_in) = (f64::NEG_INFINITY, None);
                let (mut t_out, mut axis_out) = (f64::INFINITY, None);
                for i in 0..3 {
                    if ld[i] == 0.0 {
                        // Parallel to this slab: inside it for every t, or never.
                        if lo[i].abs() <= half[i] {
                            continue;
                        }
                        return None;
                    }
                    let t1 = (-half[i] - lo[i]) / ld[i];
                    let t2 = (half[i] - lo[i]) / ld[i];
                    let (near, far) = (t1.min(t2), t1.max(t2));
                    if near > t_in {
                        (t_in, axis_in) = (near, Some(i));
                    }
                    if far < t_out {
                        (t_out, axis_out) = (far, Some(i));
                    }
                }
                // NaN never replaces an infinite start value, so NaN input ends with no axis.
                if t_in > t_out {
                    return None;
                }
                let (t, axis) = [(t_in, axis_in), (t_out, axis_out)]
                    .into_iter()
                    .find_map(|(t, axis)| Some((t, axis?)).filter(|&(t, _)| accept(t)))?;
                // The face crossed at t, on the side the ray comes from.
                let mut local = DVec3::ZERO;
                local[axis] = -ld[axis].signum();
                Some((t, rotation * local))
            }
        }
    }
}

/// (sin, cos) of an angle in degrees, exact at multiples of 90°: the angle is reduced to
/// [−45°, 45°] around the nearest quadrant before converting to radians.
fn sin_cos_degrees(degrees: f64) -> (f64, f64) {
    let r = degrees.rem_euclid(360.0);
    let quadrant = (r / 90.0).round();
    let (s, c) = (r - 90.0 * quadrant).to_radians().sin_cos();
    match quadrant as i64 % 4 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Rx(a) · Ry(b) · Rz(c), angles in degrees.
fn euler_xyz_degrees([a, b, c]: [f64; 3]) -> DMat3 {
    let (sa, ca) = sin_cos_degrees(a);
    let (sb, cb) = sin_cos_degrees(b);
    let (sc, cc) = sin_cos_degrees(c);
    let rx = DMat3::from_cols(
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, ca, sa),
        DVec3::new(0.0, -sa, ca),
    );
    let ry = DMat3::from_cols(
        DVec3::new(cb, 0.0, -sb),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(sb, 0.0, cb),
    );
    let rz = DMat3::from_cols(
        DVec3::new(cc, sc, 0.0),
        DVec3::new(-sc, cc, 0.0),
        DVec3::new(0.0, 0.0, 1.0),
    );
    rx * ry * rz
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, EulerRot};

    #[test]
    fn sin_cos_is_exact_at_right_angles() {
        for (deg, s, c) in [
            (0.0, 0.0, 1.0),
            (90.0, 1.0, 0.0),
            (180.0, 0.0, -1.0),
            (270.0, -1.0, 0.0),
            (-90.0, -1.0, 0.0),
            (450.0, 1.0, 0.0),
        ] {
            let (gs, gc) = sin_cos_degrees(deg);
            assert_eq!((gs, gc), (s, c), "{deg}°");
        }
        for deg in [-721.3, -30.0, 12.5, 44.9, 45.0, 135.0, 200.0, 359.99] {
            let (s, c) = sin_cos_degrees(deg);
            let (es, ec) = deg.to_radians().sin_cos();
            assert!((s - es).abs() < 1e-14 && (c - ec).abs() < 1e-14, "{deg}°");
        }
        let (s, c) = sin_cos_degrees(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }

    #[test]
    fn euler_order_matches_glams_intrinsic_xyz() {
        let angles = [20.0, -35.0, 110.0];
        let ours = euler_xyz_degrees(angles);
        let [a, b, c] = angles.map(f64::to_radians);
        let theirs = DMat3::from_quat(DQuat::from_euler(EulerRot::XYZ, a, b, c));
        assert!(ours.abs_diff_eq(theirs, 1e-14), "{ours} vs {theirs}");
        let x_then_y = DMat3::from_rotation_x(a) * DMat3::from_rotation_y(b);
        assert!(euler_xyz_degrees([20.0, -35.0, 0.0]).abs_diff_eq(x_then_y, 1e-14));
    }

    #[test]
    fn grazing_sphere_ray_far_from_centre_keeps_its_roots() {
        // A ray 1e6 away from a unit sphere, aimed to pass 0.5 from its centre.
        let s = Primitive::Sphere {
            center: [0.0, 0.0, 0.0],
            radius: 1.0,
        };
        let (t, n) = s
            .intersect([-1e6, 0.5, 0.0], [1.0, 0.0, 0.0], 0.0, f64::INFINITY)
            .unwrap();
        let expected = 1e6 - 0.75f64.sqrt();
        assert!((t - expected).abs() < 1e-9, "{t} vs {expected}");
        assert!((n[0] + 0.75f64.sqrt()).abs() < 1e-6 && (n[1] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn degenerate_input_misses_instead_of_panicking() {
        let tracer = Tracer::new(&[
            Primitive::Plane {
                point: [0.0; 3],
                normal: [0.0; 3],
            },
            Primitive::Sphere {
                center: [0.0; 3],
                radius: f64::NAN,
            },
            Primitive::Box {
                center: [0.0; 3],
                half_extents: [1.0, 1.0, 1.0],
                rotation_degrees: [f64::INFINITY, 0.0, 0.0],
            },
            Primitive::Box {
                center: [0.0; 3],
                half_extents: [-1.0, 1.0, 1.0],
                rotation_degrees: [0.0; 3],
            },
        ]);
        for dir in [
            [0.0, 0.0, -1.0],
            [1.0, 0.0, 0.0],
            [0.0; 3],
            [f64::NAN, 0.0, 1.0],
        ] {
            assert_eq!(tracer.intersect([0.0, 0.0, 5.0], dir, 0.0, 1e9), None);
        }
    }

    fn assert_close(a: [f64; 3], b: [f64; 3], tol: f64, what: &str) {
        let d = (DVec3::from(a) - DVec3::from(b)).length();
        assert!(d <= tol, "{what}: {a:?} vs {b:?} (|Δ| = {d:e})");
    }

    /// `p` hit from `origin` along `dir` at t with the normal, or missed.
    fn check_hit(p: &Primitive, origin: [f64; 3], dir: [f64; 3], want: Option<(f64, [f64; 3])>) {
        let got = p.intersect(origin, dir, RAY_EPSILON, f64::INFINITY);
        match (got, want) {
            (None, None) => {}
            (Some((t, n)), Some((wt, wn))) => {
                assert!(
                    (t - wt).abs() < 1e-12,
                    "{p:?} from {origin:?}: t {t} vs {wt}"
                );
                assert_close(n, wn, 1e-12, &format!("{p:?} normal"));
            }
            _ => panic!("{p:?} from {origin:?} along {dir:?}: {got:?}, expected {want:?}"),
        }
    }

    #[test]
    fn planes_intersect_from_either_side() {
        let p = Primitive::Plane {
            point: [0.0, 1.0, 0.0],
            normal: [1.0, 2.0, 2.0],
        };
        let n = [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
        check_hit(&p, [0.0, 5.0, 0.0], [0.0, -1.0, 0.0], Some((4.0, n)));
        check_hit(
            &p,
            [0.0, -3.0, 0.0],
            [0.0, 1.0, 0.0],
            Some((4.0, n.map(|c| -c))),
        );
        check_hit(&p, [0.0, 5.0, 0.0], [0.0, 1.0, 0.0], None);
        check_hit(&p, [0.0, 5.0, 0.0], [0.0, 1.0, -1.0], None); // parallel
        check_hit(&p, [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], None); // leaving the surface
                                                               // An oblique ray: (0, 5, 0) + t (1, −1, 0) / √2 meets x + 2y + 2z = 2 at t = 8 √2.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        check_hit(&p, [0.0, 5.0, 0.0], [s, -s, 0.0], Some((8.0 / s, n)));
    }

    #[test]
    fn spheres_intersect_from_outside_and_inside() {
        let p = Primitive::Sphere {
            center: [1.0, 2.0, 3.0],
            radius: 0.5,
        };
        // A direction of length 2: t is in units of its length.
        check_hit(
            &p,
            [1.0, 2.0, 10.0],
            [0.0, 0.0, -2.0],
            Some((3.25, [0.0, 0.0, 1.0])),
        );
        check_hit(
            &p,
            [1.0, 2.0, 3.0],
            [1.0, 0.0, 0.0],
            Some((0.5, [-1.0, 0.0, 0.0])),
        );
        check_hit(&p, [1.6, 2.0, 10.0], [0.0, 0.0, -1.0], None);
        check_hit(&p, [1.0, 2.0, 10.0], [0.0, 0.0, 1.0], None);
        // Off-centre: the ray x = 1.3 meets the sphere at z = 3 + √(0.25 − 0.09) = 3.4.
        check_hit(
            &p,
            [1.3, 2.0, 10.0],
            [0.0, 0.0, -1.0],
            Some((6.6, [0.6, 0.0, 0.8])),
        );
        // From the surface: outward misses, inward crosses the diameter.
        check_hit(&p, [1.0, 2.5, 3.0], [0.0, 1.0, 0.0], None);
        check_hit(
            &p,
            [1.0, 2.5, 3.0],
            [0.0, -1.0, 0.0],
            Some((1.0, [0.0, 1.0, 0.0])),
        );
        assert_eq!(
            p.intersect([1.0, 2.0, 10.0], [0.0, 0.0, -1.0], 0.0, 6.4),
            None
        );
    }

    #[test]
    fn boxes_intersect_on_each_face_and_rotate_in_xyz_order() {
        let b = Primitive::Box {
            center: [0.0, 0.0, 0.0],
            half_extents: [1.0, 2.0, 3.0],
            rotation_degrees: [0.0; 3],
        };
        check_hit(
            &b,
            [5.0, 0.5, 0.5],
            [-1.0, 0.0, 0.0],
            Some((4.0, [1.0, 0.0, 0.0])),
        );
        check_hit(
            &b,
            [-5.0, 0.5, 0.5],
            [1.0, 0.0, 0.0],
            Some((4.0, [-1.0, 0.0, 0.0])),
        );
        check_hit(
            &b,
            [0.5, -5.0, 0.5],
            [0.0, 1.0, 0.0],
            Some((3.0, [0.0, -1.0, 0.0])),
        );
        check_hit(
            &b,
            [0.5, 0.5, 10.0],
            [0.0, 0.0, -1.0],
            Some((7.0, [0.0, 0.0, 1.0])),
        );
        check_hit(
            &b,
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            Some((3.0, [0.0, 0.0, -1.0])),
        );
        check_hit(&b, [5.0, 2.5, 0.0], [-1.0, 0.0, 0.0], None);
        check_hit(&b, [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], None); // leaving a face
                                                               // A diagonal ray through the corner region: enters the x face at (1, 1.5, 0.5).
        check_hit(
            &b,
            [3.0, 3.5, 0.5],
            [-1.0, -1.0, 0.0],
            Some((2.0, [1.0, 0.0, 0.0])),
        );

        // Turned 45° about y: the faces seen from +x have normals (1, 0, ±1)/√2, at distance 1.
        let turned = Primitive::Box {
            center: [0.0, 0.0, 0.0],
            half_extents: [1.0, 1.0, 1.0],
            rotation_degrees: [0.0, 45.0, 0.0],
        };
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let t = 5.3 - std::f64::consts::SQRT_2;
        check_hit(
            &turned,
            [5.0, 0.0, 0.3],
            [-1.0, 0.0, 0.0],
            Some((t, [s, 0.0, s])),
        );
        check_hit(
            &turned,
            [5.0, 0.0, -0.3],
            [-1.0, 0.0, 0.0],
            Some((t, [s, 0.0, -s])),
        );

        // A rod along local x, rotated (90, 90, 0): Rx(90) Ry(90) takes local x to world +y
        // (the other order, Ry(90) Rx(90), would take it to −z).
        let rod = Primitive::Box {
            center: [0.0, 0.0, 0.0],
            half_extents: [2.0, 0.1, 0.1],
            rotation_degrees: [90.0, 90.0, 0.0],
        };
        check_hit(
            &rod,
            [0.0, 5.0, 0.0],
            [0.0, -1.0, 0.0],
            Some((3.0, [0.0, 1.0, 0.0])),
        );
        check_hit(
            &rod,
            [0.0, 1.5, 5.0],
            [0.0, 0.0, -1.0],
            Some((4.9, [0.0, 0.0, 1.0])),
        );
        check_hit(
            &rod,
            [0.0, 0.0, -5.0],
            [0.0, 0.0, 1.0],
            Some((4.9, [0.0, 0.0, -1.0])),
        );
        check_hit(&rod, [0.5, 0.0, 5.0], [0.0, 0.0, -1.0], None);
        // With any rotation, t and the normal stay exact at right angles.
        let (t, n) = rod
            .intersect([0.0, 5.0, 0.0], [0.0, -1.0, 0.0], 0.0, 10.0)
            .unwrap();
        assert_eq!((t, n), (3.0, [0.0, 1.0, 0.0]));
    }
}
