//! Ray-traced visibility against every closed form of `shared/reference/ground-truth.md`,
//! radius-limited behaviour, determinism, noise, and agreement with `Scene::render`.

use assao_reference::metrics::compare;
use assao_reference::scene::*;
use assao_reference::truth::*;
use std::f64::consts::PI;

/// Rays per point for the closed forms: 128².
const RAYS: u32 = 16384;

/// Tolerance of one 16384-ray estimate against a closed form. Measured (100 seeds per form,
/// one point each, unlimited radius): the standard deviation is at most 4.8e-4 (ball on a
/// floor at s = r/2; crease, wedge, corner, wall and off-axis sphere 3.0e-4 to 3.9e-4), the
/// largest error seen 1.4e-3, the mean error under 1e-4. 3e-3 is six of the largest standard
/// deviation. The closed forms are exact for the geometry built here (infinite planes; the
/// wall is 2e4 long, which changes A by far less than 1e-9 at d ≤ 4), and the ray origin's
/// offset biases by about ε / d ≤ 1e-5 (d ≥ 0.01 from an edge). Uniform instead of cosine
/// weighting would move the 60° wedge by 0.08 and the sphere at h = 2r by 0.12.
const TOL: f64 = 3e-3;

const UP: [f64; 3] = [0.0, 1.0, 0.0];

/// Surface points with their normals.
type Points = Vec<([f64; 3], [f64; 3])>;

fn plane(point: [f64; 3], normal: [f64; 3]) -> Primitive {
    Primitive::Plane { point, normal }
}

fn floor() -> Primitive {
    plane([0.0; 3], UP)
}

fn sphere(center: [f64; 3], radius: f64) -> Primitive {
    Primitive::Sphere { center, radius }
}

fn unlimited(seed: u64) -> TruthParams {
    TruthParams {
        radius: f64::INFINITY,
        rays: RAYS,
        seed,
    }
}

/// The worst error of `visibility_at` against `expected` over the (point, normal) pairs,
/// each point with its own random stream (indexed by its coordinates, so that translated
/// copies of a scene do not repeat one estimate); fails above [`TOL`].
fn check(what: &str, prims: &[Primitive], points: &[([f64; 3], [f64; 3])], expected: f64) -> f64 {
    let tracer = Tracer::new(prims);
    let mut worst = 0.0f64;
    for (k, &(p, n)) in points.iter().enumerate() {
        let index =
            p[0].to_bits() ^ p[1].to_bits().rotate_left(21) ^ p[2].to_bits().rotate_left(42);
        let a = visibility_at(&tracer, p, n, &unlimited(11), index ^ k as u64);
        let err = (a - expected).abs();
        assert!(
            err <= TOL,
            "{what}: A at {p:?} (normal {n:?}) is {a}, closed form {expected} (|Δ| = {err:.2e})"
        );
        worst = worst.max(err);
    }
    eprintln!("{what}: worst |Δ| {worst:.2e} over {} points", points.len());
    worst
}

fn on_floor(points: &[[f64; 3]]) -> Points {
    points.iter().map(|&p| (p, UP)).collect()
}

// ---- Closed form 1: sphere above a plane -------------------------------------------------

#[test]
fn sphere_above_a_plane_on_axis() {
    for (r, h) in [(1.0, 2.0), (1.0, 1.5), (1.0, 3.0), (0.3, 2.0), (2.0, 9.0)] {
        // Floor points straight below the centre, in several places.
        let points: Vec<_> = [[0.0, 0.0, 0.0], [5.0, 0.0, -3.0], [-40.0, 0.0, 7.5]]
            .iter()
            .map(|&[x, _, z]| ([x, 0.0, z], [x, h, z]))
            .collect();
        for (p, c) in points {
            let prims = [floor(), sphere(c, r)];
            check(
                &format!("sphere r {r} at h {h}"),
                &prims,
                &on_floor(&[p]),
                1.0 - (r / h).powi(2),
            );
        }
    }
}

#[test]
fn sphere_above_a_plane_off_axis() {
    // Centre at distance D, angle θ from the normal, azimuth φ; wholly above the plane.
    for (r, d, theta, phi) in [
        (1.0, 3.0, 40.0f64, 0.0f64),
        (1.0, 2.5, 20.0, 110.0),
        (1.0, 4.0, 60.0, 225.0),
        (0.5, 1.5, 55.0, 300.0),
    ] {
        let (t, f) = (theta.to_radians(), phi.to_radians());
        assert!(d * t.cos() > r, "the sphere must clear the plane");
        let c = [d * t.sin() * f.cos(), d * t.cos(), d * t.sin() * f.sin()];
        check(
            &format!("sphere r {r} at D {d}, θ {theta}°"),
            &[floor(), sphere(c, r)],
            &on_floor(&[[0.0; 3]]),
            1.0 - (r / d).powi(2) * t.cos(),
        );
    }
}

// ---- Closed form 2: ball resting on a floor ----------------------------------------------

#[test]
fn ball_resting_on_a_floor() {
    for r in [1.0, 0.4] {
        let prims = [floor(), sphere([0.0, r, 0.0], r)];
        for s_over_r in [0.5, 1.0, 2.0] {
            let s = s_over_r * r;
            // Several azimuths around the contact point.
            let points: Vec<_> = [0.0f64, 1.3, 2.9, 4.4]
                .iter()
                .map(|&a| [s * a.cos(), 0.0, s * a.sin()])
                .collect();
            let expected = 1.0 - r.powi(3) / (s * s + r * r).powf(1.5);
            check(
                &format!("ball r {r} at s {s}"),
                &prims,
                &on_floor(&points),
                expected,
            );
        }
    }
    // The document's rounded values.
    let a = |s: f64| 1.0 - 1.0 / (s * s + 1.0f64).powf(1.5);
    assert!((a(1.0) - 0.6464).abs() < 5e-5 && (a(2.0) - 0.9106).abs() < 5e-5);
}

// ---- Closed form 3: crease -----------------------------------------------------------------

/// A wedge of free-space angle α between the floor (x > 0) and the plane through the z axis
/// at α from +x, with points on both faces at these distances from the edge.
fn wedge(alpha_degrees: f64, distances: &[f64]) -> (Vec<Primitive>, Points) {
    let a = alpha_degrees.to_radians();
    let (s, c) = a.sin_cos();
    // The second face's normal towards the free space.
    let n = [s, -c, 0.0];
    let prims = vec![floor(), plane([0.0; 3], n)];
    let mut points = Vec::new();
    for (k, &d) in distances.iter().enumerate() {
        let z = 0.7 * k as f64 - 1.0;
        points.push(([d, 0.0, z], UP));
        points.push(([d * c, d * s, -z], n));
    }
    (prims, points)
}

#[test]
fn creases_do_not_drift_with_distance_from_the_edge() {
    let distances = [0.01, 0.3, 3.0, 30.0, 300.0];
    for (alpha, expected) in [(90.0, 0.5), (60.0, 0.25), (120.0, 0.75)] {
        assert!((expected - (f64::to_radians(alpha) / 2.0).sin().powi(2)).abs() < 1e-12);
        let (prims, points) = wedge(alpha, &distances);
        // Each point is within TOL of the closed form, so any drift is under 2 TOL.
        check(&format!("{alpha}° crease"), &prims, &points, expected);
    }
}

// ---- Closed form 4: wall of height H -------------------------------------------------------

#[test]
fn floor_in_front_of_a_wall_of_height_h() {
    for h in [1.0, 0.2, 2.5] {
        // The wall's face is x = 0, its top y = H, 2e4 long in z and 1 thick.
        let wall = Primitive::Box {
            center: [-0.5, h / 2.0, 0.0],
            half_extents: [0.5, h / 2.0, 1e4],
            rotation_degrees: [0.0; 3],
        };
        let prims = [floor(), wall];
        for d in [0.25, 0.5, 1.0, 2.0, 4.0] {
            let points = on_floor(&[[d, 0.0, 0.0], [d, 0.0, 3.0], [d, 0.0, -17.0]]);
            let expected = 0.5 * (1.0 + d / (d * d + h * h).sqrt());
            check(&format!("wall H {h} at d {d}"), &prims, &points, expected);
        }
    }
}

// ---- Closed form 5: trihedral corner -------------------------------------------------------

#[test]
fn trihedral_corner_is_a_quarter_everywhere() {
    let prims = [
        floor(),
        plane([0.0; 3], [1.0, 0.0, 0.0]),
        plane([0.0; 3], [0.0, 0.0, 1.0]),
    ];
    let mut points = on_floor(&[
        [1.0, 0.0, 1.0],
        [0.05, 0.0, 2.0],
        [3.0, 0.0, 0.2],
        [40.0, 0.0, 0.01],
    ]);
    // By symmetry the walls' points are corner points too.
    points.push(([0.0, 0.5, 1.5], [1.0, 0.0, 0.0]));
    points.push(([2.0, 0.3, 0.0], [0.0, 0.0, 1.0]));
    check("trihedral corner", &prims, &points, 0.25);
}

// ---- Closed form 6: unoccluded plane -------------------------------------------------------

#[test]
fn unoccluded_planes_are_exactly_one() {
    let n = [0.25, 1.0, 0.15];
    // Occluders behind the plane must not matter.
    let prims = [
        plane([0.0; 3], n),
        sphere([0.0, -2.0, 0.0], 1.0),
        Primitive::Box {
            center: [3.0, -3.0, 1.0],
            half_extents: [1.0, 1.0, 1.0],
            rotation_degrees: [10.0, 20.0, 30.0],
        },
    ];
    let tracer = Tracer::new(&prims);
    let (x, z) = (1.7, -2.3);
    // On the plane n · p = 0: y = −(0.25 x + 0.15 z).
    let points = [[0.0; 3], [x, -(0.25 * x + 0.15 * z), z], [-50.0, 12.5, 0.0]];
    for radius in [f64::INFINITY, 1.2, 1e-3] {
        for (k, p) in points.into_iter().enumerate() {
            let params = TruthParams {
                radius,
                rays: 4096,
                seed: 3,
            };
            assert_eq!(
                visibility_at(&tracer, p, n, &params, k as u64),
                1.0,
                "{p:?}"
            );
        }
    }
    // A built-in scene rendered: every pixel.
    let scene = Scene::builtin_named("oblique_plane").unwrap();
    let truth = render_truth(&scene, [40, 24], &TruthParams::default());
    assert!(truth.visibility.iter().all(|&v| v == 1.0));
}

// ---- Radius-limited visibility -------------------------------------------------------------

#[test]
fn a_radius_shorter_than_the_distance_to_the_other_face_sees_nothing() {
    let prims = [floor(), plane([0.0; 3], [1.0, 0.0, 0.0])];
    let tracer = Tracer::new(&prims);
    for (d, radius) in [(2.0, 0.5), (2.0, 1.999), (0.1, 0.0999), (5.0, 0.0)] {
        let params = TruthParams {
            radius,
            rays: 4096,
            seed: 0,
        };
        assert_eq!(visibility_at(&tracer, [d, 0.0, 0.0], UP, &params, 0), 1.0);
    }
}

#[test]
fn radius_limited_crease_matches_its_closed_form() {
    // Floor point at distance d from the wall x = 0: the ray along ω hits it at t = d / −ω_x.
    // Cosine-distributed directions project to uniform points of the unit disc (ω_x, ω_z), so
    // A_R = 1 − |{ω_x ≤ −d/R}| / π = 1 − (acos c − c √(1 − c²)) / π with c = d / R < 1.
    let prims = [floor(), plane([0.0; 3], [1.0, 0.0, 0.0])];
    let tracer = Tracer::new(&prims);
    let d = 0.6;
    let mut worst = 0.0f64;
    for c in [0.05, 0.2, 0.5, 0.8, 0.95] {
        let params = TruthParams {
            radius: d / c,
            ..unlimited(5)
        };
        let expected = 1.0 - (f64::acos(c) - c * (1.0 - c * c).sqrt()) / PI;
        let a = visibility_at(&tracer, [d, 0.0, 0.0], UP, &params, 0);
        assert!((a - expected).abs() <= TOL, "c {c}: {a} vs {expected}");
        worst = worst.max((a - expected).abs());
    }
    eprintln!("radius-limited crease: worst |Δ| {worst:.2e}");
}

#[test]
fn visibility_grows_monotonically_as_the_radius_shrinks() {
    let scene = Scene::builtin_named("pillars").unwrap();
    let tracer = scene.tracer();
    // Floor points near the crease, near a pillar and in the open.
    for p in [[0.0, 0.0, -3.7], [-1.35, 0.0, -1.0], [1.0, 0.0, 0.5]] {
        let mut last = 0.0;
        for radius in [f64::INFINITY, 10.0, 3.0, 1.2, 0.6, 0.3, 0.1, 0.01, 0.0] {
            let params = TruthParams {
                radius,
                rays: 1024,
                seed: 9,
            };
            // The same seed casts the same rays, so a shorter reach can only lose hits.
            let a = visibility_at(&tracer, p, UP, &params, 4);
            assert!(
                a >= last,
                "{p:?}: A = {a} at R {radius}, {last} at the larger R"
            );
            last = a;
        }
        assert_eq!(last, 1.0);
    }
}

// ---- Parameters and bad input --------------------------------------------------------------

#[test]
fn ray_counts_round_to_a_square_and_defaults_are_documented() {
    let d = TruthParams::default();
    assert_eq!((d.radius, d.rays, d.seed), (1.2, 1024, 0));
    let tracer = Tracer::new(&[floor(), sphere([0.0, 1.0, 0.0], 1.0)]);
    for (rays, cast) in [(0, 1), (1, 1), (10, 9), (1000, 1024), (1024, 1024)] {
        let params = TruthParams {
            rays,
            ..unlimited(0)
        };
        assert_eq!(params.rays_per_point(), cast);
        let a = visibility_at(&tracer, [0.7, 0.0, 0.0], UP, &params, 0) * cast as f64;
        assert_eq!(a, a.round(), "{rays} rays: A is a count over {cast}");
    }
}

#[test]
fn bad_input_gives_nan() {
    let tracer = Tracer::new(&[floor()]);
    let p = TruthParams::default();
    for (point, normal, radius) in [
        ([0.0; 3], [0.0; 3], 1.0),
        ([f64::NAN, 0.0, 0.0], UP, 1.0),
        ([0.0, f64::INFINITY, 0.0], UP, 1.0),
        ([0.0; 3], [0.0, f64::NAN, 0.0], 1.0),
        ([0.0; 3], UP, -1.0),
        ([0.0; 3], UP, f64::NAN),
    ] {
        let params = TruthParams { radius, ..p };
        assert!(visibility_at(&tracer, point, normal, &params, 0).is_nan());
    }
    // A normal need not be unit.
    let a = visibility_at(&tracer, [0.0; 3], [0.0, 3.0, 0.0], &p, 0);
    assert_eq!(a, 1.0);
}

// ---- Rendering -----------------------------------------------------------------------------

#[test]
fn renders_cast_the_primary_ray_of_scene_render() {
    let params = TruthParams {
        rays: 64,
        ..TruthParams::default()
    };
    let size = [37, 21];
    for name in ["pillars", "sky", "stairs"] {
        let scene = Scene::builtin_named(name).unwrap();
        let render = scene.render(size, DepthConvention::default());
        let truth = render_truth(&scene, size, &params);
        let tracer = scene.tracer();
        let far = scene.camera.far_plane();
        let mut geometry = 0;
        for y in 0..size[1] {
            for x in 0..size[0] {
                let i = render.index(x, y);
                assert_eq!(truth.index(x, y), i);
                let (o, d) = scene.camera.pixel_ray(size, [x, y]);
                let hit = tracer.intersect(o, d, scene.camera.near.next_down(), far);
                let Some(hit) = hit else {
                    assert!(render.is_sky(i) && truth.visibility[i].is_nan());
                    continue;
                };
                geometry += 1;
                assert_eq!(
                    hit.primitive as i32, render.primitive[i],
                    "{name} ({x}, {y})"
                );
                assert_eq!(hit.t as f32, render.view_depth[i], "{name} ({x}, {y})");
                let want = visibility_at(&tracer, hit.position, hit.normal, &params, i as u64);
                // Bit for bit: the same point, the same stream, and the accelerated
                // occluders answer as the plain tracer.
                assert_eq!(truth.visibility[i].to_bits(), (want as f32).to_bits());
            }
        }
        assert!(geometry > 0);
    }
}

#[test]
fn sky_pixels_are_nan_exactly_where_the_render_has_sky() {
    let scene = Scene::builtin_named("sky").unwrap();
    // Tall enough that pixel rows land on the floor between 100 m (the far plane) and the
    // horizon, 0.69° of the 50° field of view.
    let size = [128, 144];
    let params = TruthParams {
        rays: 4,
        ..TruthParams::default()
    };
    let mut sky_counts = Vec::new();
    for conv in DepthConvention::ALL {
        let render = scene.render(size, conv);
        let truth = render_truth_with(&scene, size, conv, &params, 0);
        assert_eq!(truth.visibility.len(), render.primitive.len());
        for (i, v) in truth.visibility.iter().enumerate() {
            assert_eq!(v.is_nan(), render.is_sky(i), "{conv}: pixel {i}");
            assert!(v.is_nan() || (0.0..=1.0).contains(v));
        }
        assert!(render.sky_count() > 0);
        sky_counts.push((conv.far, truth.sky_count()));
    }
    // The floor beyond the 100 m far plane is sky only with a finite far plane.
    let finite = sky_counts
        .iter()
        .find(|c| c.0 == FarPlane::Finite)
        .unwrap()
        .1;
    let infinite = sky_counts
        .iter()
        .find(|c| c.0 == FarPlane::Infinite)
        .unwrap()
        .1;
    assert!(finite > infinite, "{finite} vs {infinite}");
}

#[test]
fn output_does_not_depend_on_the_number_of_threads() {
    let scene = Scene::builtin_named("stairs").unwrap();
    let size = [45, 27];
    let params = TruthParams {
        rays: 100,
        seed: 77,
        ..TruthParams::default()
    };
    let conv = DepthConvention::default();
    let bits = |t: &Truth| t.visibility.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let one = bits(&render_truth_with(&scene, size, conv, &params, 1));
    for threads in [0, 2, 3, 7, 1000] {
        let other = bits(&render_truth_with(&scene, size, conv, &params, threads));
        assert!(one == other, "{threads} threads");
    }
    assert!(one == bits(&render_truth(&scene, size, &params)));
    // A different seed does change it.
    let reseeded = TruthParams { seed: 78, ..params };
    assert!(one != bits(&render_truth(&scene, size, &reseeded)));
}

#[test]
fn noise_at_1024_rays_is_below_one_8_bit_step() {
    // Image RMS of one estimate's deviation, from two seeds. Measured at 256 × 144 with the
    // default radius: 0.0012 (ball_on_floor) to 0.0019 (sky), about half of 1/255.
    for name in ["room_corner", "sky", "stairs"] {
        let scene = Scene::builtin_named(name).unwrap();
        let noise = noise_estimate(&scene, [64, 36], &TruthParams::default());
        eprintln!(
            "{name}: noise RMS {:.5} over {} pixels",
            noise.rms, noise.pixels
        );
        assert!(noise.pixels > 1000 && noise.rms > 0.0);
        assert!(noise.rms < 1.0 / 255.0, "{name}: {}", noise.rms);
    }
}

#[test]
fn rendered_scenes_match_their_closed_forms() {
    let params = TruthParams {
        radius: f64::INFINITY,
        ..TruthParams::default()
    };
    let size = [48, 27];
    // Every pixel of the room corner is inside the trihedral corner: A = 1/4.
    let scene = Scene::builtin_named("room_corner").unwrap();
    let truth = render_truth(&scene, size, &params);
    let expected = vec![0.25f32; truth.visibility.len()];
    let mask = vec![true; expected.len()];
    let stats = compare(&truth.visibility, &expected, &mask).unwrap();
    eprintln!("room_corner vs 1/4: {stats}");
    // 1024 rays: a single point's deviation is about 0.0024 (see `TOL`'s measurements).
    assert!(stats.rmse < 0.004 && stats.max_abs < 0.015 && stats.mean_signed.abs() < 5e-4);

    // The ball's floor: the contact shadow A(s), s measured from the ray-cast hit point.
    let scene = Scene::builtin_named("ball_on_floor").unwrap();
    let truth = render_truth(&scene, size, &params);
    let render = scene.render(size, DepthConvention::default());
    let tracer = scene.tracer();
    let mut expected = vec![f32::NAN; truth.visibility.len()];
    for y in 0..size[1] {
        for x in 0..size[0] {
            let (o, d) = scene.camera.pixel_ray(size, [x, y]);
            let hit = tracer.intersect(o, d, scene.camera.near.next_down(), f64::INFINITY);
            if let Some(hit) = hit.filter(|h| h.primitive == 0) {
                let [px, _, pz] = hit.position;
                let s2 = px * px + pz * pz;
                expected[render.index(x, y)] = (1.0 - 1.0 / (s2 + 1.0).powf(1.5)) as f32;
            }
        }
    }
    let stats = compare(&truth.visibility, &expected, &mask).unwrap();
    eprintln!("ball_on_floor floor vs A(s): {stats}");
    assert!(stats.pixels > 500 && stats.nan_excluded > 100);
    assert!(stats.rmse < 0.004 && stats.max_abs < 0.02 && stats.mean_signed.abs() < 5e-4);
}

#[test]
fn accelerated_occluders_answer_as_the_tracer() {
    for scene in Scene::builtin() {
        let (tracer, fast) = (scene.tracer(), Occluders::new(&scene.primitives));
        let params = TruthParams {
            rays: 256,
            ..TruthParams::default()
        };
        for k in 0..40u64 {
            let f = k as f64;
            let p = [(f * 0.37).sin() * 2.0, (f * 0.11).cos().abs(), -(f * 0.05)];
            let n = [(f * 0.7).sin() * 0.3, 1.0, (f * 0.3).cos() * 0.3];
            let (a, b) = (
                visibility_at(&tracer, p, n, &params, k),
                fast.visibility_at(p, n, &params, k),
            );
            assert_eq!(a.to_bits(), b.to_bits(), "{} at {p:?}", scene.name);
        }
    }
}
