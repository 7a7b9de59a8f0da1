//! Analytic scenes: files and their errors, exact intersection, and renders in every depth
//! convention checked against closed forms.

use assao_model::uniforms::Projection;
use assao_reference::scene::*;
use glam::{DVec3, DVec4};
use std::path::Path;

/// Odd on both sides, so that the centre pixel's ray is the view axis.
const SIZE: [u32; 2] = [67, 45];
const CENTRE: [u32; 2] = [33, 22];

fn camera(position: [f64; 3], look_at: [f64; 3]) -> Camera {
    Camera {
        position,
        look_at,
        up: Camera::DEFAULT_UP,
        fov_y_degrees: 60.0,
        near: 0.1,
        far: Some(50.0),
    }
}

fn scene(camera: Camera, primitives: Vec<Primitive>) -> Scene {
    let s = Scene {
        name: "test".into(),
        camera,
        primitives,
    };
    s.validate().unwrap();
    s
}

/// A camera at the origin looking down −z at the plane z = −d facing it.
fn facing_plane(d: f64) -> Scene {
    scene(
        camera([0.0; 3], [0.0, 0.0, -1.0]),
        vec![Primitive::Plane {
            point: [0.0, 0.0, -d],
            normal: [0.0, 0.0, 1.0],
        }],
    )
}

/// Device depth of view depth z, written out per convention (not through a matrix).
fn depth_formula(conv: DepthConvention, z: f64, near: f64, far: f64) -> f64 {
    match (conv.z, conv.far) {
        (ZRange::Standard, FarPlane::Finite) => far * (z - near) / ((far - near) * z),
        (ZRange::Standard, FarPlane::Infinite) => 1.0 - near / z,
        (ZRange::Reversed, FarPlane::Finite) => near * (far - z) / ((far - near) * z),
        (ZRange::Reversed, FarPlane::Infinite) => near / z,
    }
}

fn centre(r: &Render) -> usize {
    r.index(CENTRE[0], CENTRE[1])
}

fn assert_close(a: [f64; 3], b: [f64; 3], tol: f64, what: &str) {
    let d = (DVec3::from(a) - DVec3::from(b)).length();
    assert!(d <= tol, "{what}: {a:?} vs {b:?} (|Δ| = {d:e})");
}

#[test]
fn facing_plane_centre_has_the_plane_distance_and_each_conventions_depth() {
    let d = 3.7;
    let s = facing_plane(d);
    for conv in DepthConvention::ALL {
        let r = s.render(SIZE, conv);
        let i = centre(&r);
        assert_eq!(r.view_depth[i], d as f32, "{conv}");
        let expected = depth_formula(conv, d, 0.1, 50.0) as f32;
        // Rounding the f64 depth to f32 once gives at most half an ulp; the formula and the
        // matrix differ in f64 rounding only, so they agree to one f32 ulp.
        assert!(
            (r.device_depth[i] - expected).abs() <= f32::EPSILON * expected,
            "{conv}: {} vs {expected}",
            r.device_depth[i]
        );
        assert_eq!(r.normals_world[i], [0.0, 0.0, 1.0], "{conv}");
        assert_eq!(r.normals_view[i], [0.0, 0.0, -1.0], "{conv}");
        let native_z = match conv.handedness {
            Handedness::Left => -1.0,
            Handedness::Right => 1.0,
        };
        assert_eq!(r.normals_view_native[i], [0.0, 0.0, native_z], "{conv}");
        assert_eq!(r.primitive[i], 0);
        assert_eq!(r.sky_count(), 0, "{conv}: the plane fills the image");
    }
}

#[test]
fn every_pixel_of_every_builtin_has_the_depth_formula_of_its_view_depth() {
    for s in Scene::builtin() {
        let (near, far) = (s.camera.near, s.camera.far_plane());
        for conv in DepthConvention::ALL {
            let r = s.render(SIZE, conv);
            assert_eq!(r.projection, s.projection(SIZE, conv));
            for i in (0..r.primitive.len()).filter(|&i| !r.is_sky(i)) {
                let z = r.view_depth[i];
                assert!(z >= near as f32 && (z <= far as f32 || conv.far == FarPlane::Infinite));
                let expected = depth_formula(conv, f64::from(z), near, far);
                // The view depth is rounded to f32 (relative error 6e-8); depth changes by
                // at most near / z times that relative error, plus the f32 rounding of the
                // depth itself: 2.5e-7 covers both with margin.
                let got = f64::from(r.device_depth[i]);
                assert!(
                    (got - expected).abs() < 2.5e-7,
                    "{} {conv} pixel {i}: {got} vs {expected}",
                    s.name
                );
                assert!((0.0..=1.0).contains(&got), "{} {conv}: {got}", s.name);
            }
        }
    }
}

#[test]
fn left_and_right_handed_renders_agree_exactly() {
    for s in Scene::builtin() {
        for z in [ZRange::Standard, ZRange::Reversed] {
            for far in [FarPlane::Finite, FarPlane::Infinite] {
                let lh = s.render(
                    SIZE,
                    DepthConvention {
                        handedness: Handedness::Left,
                        z,
                        far,
                    },
                );
                let rh = s.render(
                    SIZE,
                    DepthConvention {
                        handedness: Handedness::Right,
                        z,
                        far,
                    },
                );
                assert_eq!(lh.view_depth, rh.view_depth, "{}", s.name);
                assert_eq!(lh.device_depth, rh.device_depth, "{}", s.name);
                assert_eq!(lh.normals_view, rh.normals_view, "{}", s.name);
                assert_eq!(lh.normals_world, rh.normals_world, "{}", s.name);
                assert_eq!(lh.primitive, rh.primitive, "{}", s.name);
                assert_eq!(lh.normals_view, lh.normals_view_native);
                let flipped: Vec<[f32; 3]> = lh
                    .normals_view
                    .iter()
                    .map(|&[x, y, z]| [x, y, if z == 0.0 { z } else { -z }])
                    .collect();
                assert_eq!(rh.normals_view_native, flipped, "{}", s.name);
            }
        }
    }
}

#[test]
fn near_and_far_planes_land_on_the_ends_of_the_depth_range() {
    let at_near = facing_plane(0.1).render(SIZE, DepthConvention::default());
    assert_eq!(
        at_near.sky_count(),
        0,
        "a surface on the near plane is kept"
    );
    for conv in DepthConvention::ALL {
        let near = facing_plane(0.1).render(SIZE, conv);
        let far = facing_plane(50.0).render(SIZE, conv);
        let beyond = facing_plane(50.5).render(SIZE, conv);
        let before_near = facing_plane(0.099).render(SIZE, conv);
        let (dn, df) = (
            near.device_depth[centre(&near)],
            far.device_depth[centre(&far)],
        );
        // One f32 ulp at 1 and an f64 rounding residue at 0.
        match conv.z {
            ZRange::Standard => assert!(
                dn.abs() < 1e-7
                    && (conv.far == FarPlane::Infinite || (df - 1.0).abs() <= f32::EPSILON),
                "{conv}: {dn} {df}"
            ),
            ZRange::Reversed => assert!(
                (dn - 1.0).abs() <= f32::EPSILON
                    && (conv.far == FarPlane::Infinite || df.abs() < 1e-7),
                "{conv}: {dn} {df}"
            ),
        }
        let beyond_is_sky = beyond.is_sky(centre(&beyond));
        assert_eq!(beyond_is_sky, conv.far == FarPlane::Finite, "{conv}");
        assert_eq!(
            before_near.sky_count(),
            before_near.primitive.len(),
            "{conv}: clipped by near"
        );
    }
}

#[test]
fn reversed_z_maps_near_to_one_under_the_matrix_too() {
    let s = facing_plane(1.0);
    for conv in DepthConvention::ALL {
        let p = s.projection_f64(SIZE, conv);
        let v = s.view_matrix(conv.handedness);
        let depth_at = |dist: f64| {
            let clip = p * (v * DVec4::new(0.0, 0.0, -dist, 1.0));
            clip.z / clip.w
        };
        let (n, f) = (depth_at(0.1), depth_at(50.0));
        let (n_want, f_want) = match conv.z {
            ZRange::Standard => (0.0, 1.0),
            ZRange::Reversed => (1.0, 0.0),
        };
        assert!((n - n_want).abs() < 1e-12, "{conv}: near → {n}");
        if conv.far == FarPlane::Finite {
            assert!((f - f_want).abs() < 1e-12, "{conv}: far → {f}");
        } else {
            assert!((depth_at(1e12) - f_want).abs() < 1e-12, "{conv}");
        }
    }
}

#[test]
fn sky_pixels_hold_the_clear_value_and_nothing_else() {
    let empty = scene(camera([0.0, 1.0, 0.0], [0.0, 1.0, -1.0]), vec![]);
    let sky = Scene::builtin_named("sky").unwrap();
    for conv in DepthConvention::ALL {
        let r = empty.render(SIZE, conv);
        assert_eq!(r.sky_count(), r.primitive.len());
        for s in [&empty, &sky] {
            let r = s.render(SIZE, conv);
            for i in 0..r.primitive.len() {
                if r.is_sky(i) {
                    assert_eq!(r.primitive[i], -1);
                    assert_eq!(r.device_depth[i], conv.clear_depth(), "{conv}");
                    assert_eq!(r.view_depth[i], f32::INFINITY);
                    assert_eq!(r.normals_view[i], [0.0; 3]);
                    assert_eq!(r.normals_view_native[i], [0.0; 3]);
                    assert_eq!(r.normals_world[i], [0.0; 3]);
                } else {
                    assert!(r.view_depth[i].is_finite() && r.view_depth[i] > 0.0);
                }
            }
        }
    }
    assert_eq!(
        DepthConvention {
            z: ZRange::Reversed,
            ..Default::default()
        }
        .clear_depth(),
        0.0
    );
}

#[test]
fn sphere_normals_are_unit_radial_and_face_the_camera() {
    let center = [0.3, 1.1, -4.0];
    let radius = 1.3;
    let s = scene(
        camera([0.0, 1.0, 0.0], [0.0, 1.0, -1.0]),
        vec![Primitive::Sphere { center, radius }],
    );
    let [right, up, forward] = s.camera.basis().map(DVec3::from);
    let r = s.render(
        SIZE,
        DepthConvention {
            handedness: Handedness::Right,
            ..Default::default()
        },
    );
    let mut hits = 0;
    for y in 0..SIZE[1] {
        for x in 0..SIZE[0] {
            let i = r.index(x, y);
            if r.is_sky(i) {
                continue;
            }
            hits += 1;
            let (o, d) = s.camera.pixel_ray(SIZE, [x, y]);
            let hit = DVec3::from(o) + DVec3::from(d) * f64::from(r.view_depth[i]);
            let n = DVec3::from(r.normals_world[i].map(f64::from));
            // f32 storage: components within 6e-8 each.
            assert!((n.length() - 1.0).abs() < 1e-6, "{n}");
            assert!(n.dot(DVec3::from(o) - hit) > 0.0, "faces the camera");
            // The hit is rebuilt from the f32 view depth (about 4 m, so 3e-7 m off).
            let radial = (hit - DVec3::from(center)) / radius;
            assert_close(n.to_array(), radial.to_array(), 1e-5, "radial");
            let v = DVec3::from(r.normals_view[i].map(f64::from));
            assert!(v.z < 0.0, "internal view normals face −z: {v}");
            let expected = DVec3::new(right.dot(n), up.dot(n), forward.dot(n));
            assert_close(v.to_array(), expected.to_array(), 1e-6, "world → view");
            let native = r.normals_view_native[i];
            assert_eq!(
                native,
                [
                    r.normals_view[i][0],
                    r.normals_view[i][1],
                    -r.normals_view[i][2]
                ]
            );
        }
    }
    assert!(
        hits > 100,
        "the sphere covers the middle of the image ({hits} pixels)"
    );
    assert!(r.sky_count() > 100);
}

#[test]
fn pixel_rays_reproject_to_their_pixel_centres() {
    for s in Scene::builtin() {
        for conv in DepthConvention::ALL {
            let p = s.projection_f64(SIZE, conv);
            let v = s.view_matrix(conv.handedness);
            for [x, y] in [[0, 0], [66, 0], [0, 44], [66, 44], [33, 22], [10, 31]] {
                let (o, d) = s.camera.pixel_ray(SIZE, [x, y]);
                let point = DVec3::from(o) + DVec3::from(d) * 2.5;
                let clip = p * (v * point.extend(1.0));
                let ndc = [clip.x / clip.w, clip.y / clip.w];
                let want = [
                    2.0 * (f64::from(x) + 0.5) / f64::from(SIZE[0]) - 1.0,
                    1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(SIZE[1]),
                ];
                assert!(
                    (ndc[0] - want[0]).abs() < 1e-12 && (ndc[1] - want[1]).abs() < 1e-12,
                    "{} {conv} ({x}, {y}): {ndc:?} vs {want:?}",
                    s.name
                );
                assert!(clip.w > 0.0);
                // The forward component is one: t is view depth.
                let depth = match conv.handedness {
                    Handedness::Left => (v * point.extend(1.0)).z,
                    Handedness::Right => -(v * point.extend(1.0)).z,
                };
                assert!((depth - 2.5).abs() < 1e-12, "{depth}");
            }
        }
    }
}

#[test]
fn projections_are_glams_and_the_model_inverts_their_depth() {
    let s = Scene::builtin_named("pillars").unwrap();
    let (fov, aspect) = ((s.camera.fov_y_degrees as f32).to_radians(), 67.0f32 / 45.0);
    let (near, far) = (s.camera.near as f32, s.camera.far_plane() as f32);
    use glam::camera::{lh, rh};
    for conv in DepthConvention::ALL {
        let glam_f32 = match (conv.handedness, conv.z, conv.far) {
            (Handedness::Left, ZRange::Standard, FarPlane::Finite) => {
                lh::proj::directx::perspective(fov, aspect, near, far)
            }
            (Handedness::Left, ZRange::Standard, FarPlane::Infinite) => {
                lh::proj::directx::perspective_infinite(fov, aspect, near)
            }
            (Handedness::Left, ZRange::Reversed, FarPlane::Finite) => {
                lh::proj::directx::perspective(fov, aspect, far, near)
            }
            (Handedness::Left, ZRange::Reversed, FarPlane::Infinite) => {
                lh::proj::directx::perspective_infinite_reverse(fov, aspect, near)
            }
            (Handedness::Right, ZRange::Standard, FarPlane::Finite) => {
                rh::proj::directx::perspective(fov, aspect, near, far)
            }
            (Handedness::Right, ZRange::Standard, FarPlane::Infinite) => {
                rh::proj::directx::perspective_infinite(fov, aspect, near)
            }
            (Handedness::Right, ZRange::Reversed, FarPlane::Finite) => {
                rh::proj::directx::perspective(fov, aspect, far, near)
            }
            (Handedness::Right, ZRange::Reversed, FarPlane::Infinite) => {
                rh::proj::directx::perspective_infinite_reverse(fov, aspect, near)
            }
        };
        let ours = s.projection(SIZE, conv);
        // glam's f32 constructors compute in f32: a few ulps from the rounded f64 matrix.
        assert!(
            ours.abs_diff_eq(glam_f32, 1e-5),
            "{conv}: {ours} vs {glam_f32}"
        );

        let r = s.render(SIZE, conv);
        let model = Projection::from_columns(r.projection.to_cols_array_2d())
            .unwrap_or_else(|e| panic!("{conv}: {e}"));
        for i in (0..r.primitive.len()).filter(|&i| !r.is_sky(i)) {
            let z = r.view_depth[i];
            let back = model.view_depth(r.device_depth[i]);
            // f32 depth near 1 (standard Z) resolves view depth to about z² / near × 6e-8:
            // 6e-5 relative at the 10 m of this scene's wall.
            assert!(
                ((back - z) / z).abs() < 1e-4,
                "{conv} pixel {i}: {back} vs {z}"
            );
        }
    }
}

// ---- intersection (per primitive: unit tests of `geometry`) ----

#[test]
fn scene_intersect_returns_the_nearest_primitive() {
    let s = scene(
        camera([0.0, 1.0, 5.0], [0.0, 1.0, 0.0]),
        vec![
            Primitive::Plane {
                point: [0.0, 0.0, 0.0],
                normal: [0.0, 1.0, 0.0],
            },
            Primitive::Sphere {
                center: [0.0, 1.0, 0.0],
                radius: 1.0,
            },
            Primitive::Box {
                center: [0.0, 2.5, 0.0],
                half_extents: [0.5, 0.5, 0.5],
                rotation_degrees: [0.0; 3],
            },
        ],
    );
    let down = |x: f64| s.intersect([x, 10.0, 0.0], [0.0, -1.0, 0.0], f64::INFINITY);
    let hit = down(0.0).unwrap();
    assert_eq!(
        (hit.primitive, hit.t, hit.normal),
        (2, 7.0, [0.0, 1.0, 0.0])
    );
    assert_eq!(hit.position, [0.0, 3.0, 0.0]);
    let hit = down(0.8).unwrap();
    assert_eq!(hit.primitive, 1);
    assert!((hit.t - (9.0 - 0.36f64.sqrt())).abs() < 1e-12);
    let hit = down(3.0).unwrap();
    assert_eq!((hit.primitive, hit.t), (0, 10.0));
    assert_eq!(down(3.0).map(|h| h.primitive), Some(0));
    assert_eq!(s.intersect([3.0, 10.0, 0.0], [0.0, -1.0, 0.0], 9.0), None);
    // From the floor's surface, straight up: the sphere's bottom is not re-hit, the box is.
    let up = s
        .intersect([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], f64::INFINITY)
        .unwrap();
    assert_eq!(
        (up.primitive, up.t),
        (1, 2.0),
        "the ball's inside, then its top"
    );
    let tracer = s.tracer();
    assert!(tracer.occluded([3.0, 10.0, 0.0], [0.0, -1.0, 0.0], RAY_EPSILON, 10.0));
    assert!(!tracer.occluded([3.0, 10.0, 0.0], [0.0, -1.0, 0.0], RAY_EPSILON, 9.5));
}

// ---- built-in scenes ----

#[test]
fn builtin_scenes_are_the_files_of_scenes_dir_by_name() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let compiled_in: Vec<&str> = BUILTIN_SOURCES.iter().map(|(n, _)| *n).collect();
    assert_eq!(
        compiled_in, on_disk,
        "BUILTIN_SOURCES lists every file of scenes/, sorted"
    );
    let names: Vec<String> = Scene::builtin().into_iter().map(|s| s.name).collect();
    assert_eq!(names, on_disk, "each scene's name is its file stem");
    for name in &on_disk {
        let loaded = Scene::load(&dir.join(format!("{name}.ron"))).unwrap();
        assert_eq!(Some(loaded), Scene::builtin_named(name));
    }
    assert_eq!(Scene::builtin_named("nope"), None);
    for s in Scene::builtin() {
        let written = ron::ser::to_string_pretty(&s, Default::default()).unwrap();
        assert_eq!(Scene::parse("written.ron", &written), Ok(s), "{written}");
    }
    for (_, source) in BUILTIN_SOURCES {
        assert!(
            source.starts_with("// "),
            "every scene file starts with a comment header"
        );
    }
}

#[test]
fn builtin_scenes_render_with_every_primitive_visible_and_sky_only_where_meant() {
    for s in Scene::builtin() {
        for conv in DepthConvention::ALL {
            let r = s.render(SIZE, conv);
            let n = r.primitive.len();
            assert_eq!(n, 67 * 45);
            for p in 0..s.primitives.len() {
                assert!(
                    r.primitive.contains(&(p as i32)),
                    "{} {conv}: primitive {p} is on screen",
                    s.name
                );
            }
            for i in (0..n).filter(|&i| !r.is_sky(i)) {
                let len = DVec3::from(r.normals_view[i].map(f64::from)).length();
                assert!((len - 1.0).abs() < 1e-6, "{} {conv}: |n| = {len}", s.name);
                // Facing the pixel's ray (a face parallel to the view axis, such as a
                // pillar's side, is seen with view-space z = 0).
                let (x, y) = ((i % 67) as u32, (i / 67) as u32);
                let (_, d) = s.camera.pixel_ray(SIZE, [x, y]);
                let nw = DVec3::from(r.normals_world[i].map(f64::from));
                assert!(
                    nw.dot(DVec3::from(d)) < 0.0,
                    "{}: normals face the ray",
                    s.name
                );
            }
            if s.name == "sky" {
                let row_sky = |y: u32| (0..SIZE[0]).filter(|&x| r.is_sky(r.index(x, y))).count();
                assert!(
                    r.sky_count() > n / 4,
                    "{conv}: {} sky pixels",
                    r.sky_count()
                );
                assert!(row_sky(0) > 60 && row_sky(SIZE[1] - 1) == 0, "{conv}");
            } else {
                assert_eq!(r.sky_count(), 0, "{} {conv}: no sky", s.name);
            }
        }
    }
}

#[test]
fn renders_of_degenerate_sizes_do_not_panic() {
    let s = Scene::builtin_named("sky").unwrap();
    for size in [[0, 0], [0, 5], [5, 0], [1, 1], [1, 7]] {
        let r = s.render(size, DepthConvention::default());
        assert_eq!(r.device_depth.len(), (size[0] * size[1]) as usize);
        assert!(r.projection.is_finite());
    }
}

// ---- files and errors ----

const BASE: &str = r#"(
    name: "test",
    camera: (
        position: (0.0, 1.0, 5.0),
        look_at: (0.0, 1.0, 0.0),
        fov_y_degrees: 60.0,
        near: 0.1,
    ),
    primitives: [
        Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0)),
        Sphere(center: (0.0, 1.0, 0.0), radius: 1.0),
        Box(center: (2.0, 0.5, 0.0), half_extents: (0.5, 0.5, 0.5)),
    ],
)"#;

/// Replaces the one occurrence of `from` in the base file.
fn edit(from: &str, to: &str) -> String {
    assert_eq!(BASE.matches(from).count(), 1, "`{from}` must occur once");
    BASE.replace(from, to)
}

/// Parsing `source` fails at `line`, at the column where `at` starts on that line, naming
/// `field` with a message containing `message`.
fn check_error(source: &str, line: usize, at: &str, field: Option<&str>, message: &str) {
    let e = Scene::parse("t.ron", source).expect_err(source);
    let text = source.lines().nth(line - 1).unwrap_or_default();
    let column = text
        .find(at)
        .unwrap_or_else(|| panic!("`{at}` not on line {line}"))
        + 1;
    assert_eq!(
        (e.line, e.column, e.field.as_deref()),
        (line, column, field),
        "{e}\n{source}"
    );
    assert!(
        e.message.contains(message),
        "`{}` lacks `{message}`",
        e.message
    );
    assert_eq!(e.file, "t.ron");
}

#[test]
fn base_file_parses_with_defaults() {
    let s = Scene::parse("t.ron", BASE).unwrap();
    assert_eq!(s.camera.up, [0.0, 1.0, 0.0]);
    assert_eq!(s.camera.far, None);
    assert_eq!(s.camera.far_plane(), 100.0);
    assert!(matches!(
        s.primitives[2],
        Primitive::Box {
            rotation_degrees: [0.0, 0.0, 0.0],
            ..
        }
    ));
    for far in ["far: 20.0,", "far: Some(20.0),", "far: 20,"] {
        let s = Scene::parse("t.ron", &edit("near: 0.1,", &format!("near: 0.1, {far}"))).unwrap();
        assert_eq!(s.camera.far, Some(20.0), "{far}");
    }
}

#[test]
fn syntax_and_type_errors_name_the_field_and_place() {
    check_error(
        &edit("near: 0.1", "near: \"close\""),
        7,
        "\"close\"",
        Some("camera.near"),
        "Expected float",
    );
    check_error(
        &edit("fov_y_degrees: 60.0", "fov: 60.0"),
        6,
        "fov",
        Some("camera.fov"),
        "unknown field `fov`",
    );
    check_error(
        &edit("radius: 1.0)", "radius: 1.0, height: 2.0)"),
        11,
        "height",
        Some("primitives[1].height"),
        "unknown field",
    );
    check_error(
        &edit("        near: 0.1,\n", ""),
        3,
        "camera",
        Some("camera.near"),
        "missing",
    );
    check_error(
        &edit(", radius: 1.0", ""),
        11,
        "Sphere",
        Some("primitives[1].radius"),
        "missing",
    );
    check_error(
        &edit("    name: \"test\",\n", ""),
        1,
        "(",
        Some("name"),
        "missing",
    );
    check_error(
        &edit("Box(", "Cube("),
        12,
        "Cube",
        Some("primitives[2]"),
        "unknown variant `Cube`",
    );
    check_error(
        &edit("position: (0.0, 1.0, 5.0)", "position: [0.0, 1.0, 5.0]"),
        4,
        "[",
        Some("camera.position"),
        "vector",
    );
    check_error(
        &edit("position: (0.0, 1.0, 5.0)", "position: (0.0, 1.0)"),
        4,
        ")",
        Some("camera.position"),
        "length 3",
    );
    check_error(
        &edit("near: 0.1,", "near: 0.1, near: 0.2,"),
        7,
        "near: 0.2",
        Some("camera.near"),
        "twice",
    );
    check_error(&format!("{BASE} x"), 14, "x", None, "trailing");
    check_error("", 1, "", None, "");
}

/// One edit of the base file per line: `from | to | line | at | field | message`, as
/// [`check_error`] takes them.
const INVALID_VALUES: &str = "
radius: 1.0 | radius: -0.5 | 11 | radius | primitives[1].radius | outside
radius: 1.0 | radius: 0.0 | 11 | radius | primitives[1].radius | outside
normal: (0.0, 1.0, 0.0) | normal: (0.0, 0.0, 0.0) | 10 | normal | primitives[0].normal | non-zero
normal: (0.0, 1.0, 0.0) | normal: (1e308, 1e308, 1e308) | 10 | normal | primitives[0].normal | length f64 cannot hold
half_extents: (0.5, 0.5, 0.5) | half_extents: (0.5, 0.0, 0.5) | 12 | half_extents | primitives[2].half_extents | positive
center: (0.0, 1.0, 0.0) | center: (0.0, NaN, 0.0) | 11 | center | primitives[1].center | finite
fov_y_degrees: 60.0 | fov_y_degrees: 180.0 | 6 | fov_y_degrees | camera.fov_y_degrees | (0, 180)
fov_y_degrees: 60.0 | fov_y_degrees: 0.0 | 6 | fov_y_degrees | camera.fov_y_degrees | (0, 180)
near: 0.1 | near: 0.0 | 7 | near | camera.near | outside
near: 0.1 | near: -1.0 | 7 | near | camera.near | outside
near: 0.1 | near: inf | 7 | near | camera.near | outside
near: 0.1 | near: 1e300 | 7 | near | camera.near | f32
near: 0.1 | near: 1e-300 | 7 | near | camera.near | f32
near: 0.1, | near: 0.1, far: 1e39, | 7 | far | camera.far | f32
fov_y_degrees: 60.0 | fov_y_degrees: 1e-300 | 6 | fov_y_degrees | camera.fov_y_degrees | f32
near: 0.1, | near: 0.1, far: 0.1, | 7 | far | camera.far | greater than near
look_at: (0.0, 1.0, 0.0) | look_at: (0.0, 1.0, 5.0) | 5 | look_at | camera.look_at | position
near: 0.1, | near: 0.1, up: (0.0, 0.0, -3.0), | 7 | up | camera.up | parallel
near: 0.1, | near: 0.1, up: (0.0, 0.0, 0.0), | 7 | up | camera.up | zero
look_at: (0.0, 1.0, 0.0) | look_at: (0.0, -2.0, 5.0) | 3 | camera | camera.up | parallel
name: \"test\" | name: \"Test Scene\" | 2 | name | name | lower-case
";

#[test]
fn invalid_values_name_the_field_and_place() {
    // The second-last case leaves `up` out (default +y) while looking straight down: the
    // camera struct is the place.
    for case in INVALID_VALUES.lines().filter(|l| !l.is_empty()) {
        let [from, to, line, at, field, message] = case
            .split(" | ")
            .collect::<Vec<_>>()
            .try_into()
            .unwrap_or_else(|_| panic!("bad case: {case}"));
        check_error(
            &edit(from, to),
            line.parse().unwrap(),
            at,
            Some(field),
            message,
        );
    }
}

#[test]
fn errors_display_file_line_column_field_and_message() {
    let e = Scene::parse("scenes/x.ron", &edit("near: 0.1", "near: -1.0")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "scenes/x.ron:7:9: field `camera.near`: -1 is outside its valid range (0, inf)"
    );
    let e = Scene::parse("x.ron", "(name: \"a\")").unwrap_err();
    assert_eq!(e.to_string(), "x.ron:1:1: field `camera`: missing");
    let missing = Path::new("no/such/scene.ron");
    let e = Scene::load(missing).unwrap_err();
    assert_eq!(
        (e.file.as_str(), e.field.as_deref()),
        ("no/such/scene.ron", None)
    );
    assert!(e.message.contains("cannot read"), "{e}");
}

#[test]
fn hostile_input_gives_errors_not_panics() {
    for source in [
        "(".repeat(10_000),
        "[".repeat(10_000),
        format!("{}\"", &BASE[..BASE.len() / 2]),
        BASE.replace("0.5", "1e999"),
        BASE.replace("(0.0, 1.0, 0.0)", "(1e308, 1e308, 1e308)"),
        "/* unclosed".into(),
        "\u{feff}(name: \"a\")".into(),
    ] {
        assert!(Scene::parse("t.ron", &source).is_err(), "{source:.80}");
    }
}
