//! Cases: geometry (`docs/stability.md`).

use super::*;

const NEAR_PLANE_CUTS: &str = r#"(
    name: "near_plane_cuts",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.0, 0.0, -1.0), fov_y_degrees: 60.0, near: 0.1),
    primitives: [
        // Front face at z = -0.05, in front of the near plane: clipped, the inside shows.
        Box(center: (0.2, -0.1, -1.05), half_extents: (0.6, 0.4, 1.0)),
        Sphere(center: (-0.3, 0.2, -0.12), radius: 0.15),
        Plane(point: (0.0, -0.6, 0.0), normal: (0.0, 1.0, 0.0)),
    ],
)"#;

const INSIDE_SPHERE: &str = r#"(
    name: "inside_sphere",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.3, -0.2, -1.0), fov_y_degrees: 70.0, near: 0.1),
    primitives: [
        Sphere(center: (0.1, 0.0, 0.2), radius: 2.0),
        Box(center: (0.0, -0.8, -1.0), half_extents: (0.3, 0.3, 0.3), rotation_degrees: (10.0, 20.0, 0.0)),
    ],
)"#;

const ON_SPHERE: &str = r#"(
    name: "on_sphere",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.0, 0.0, -1.0), fov_y_degrees: 60.0, near: 0.1),
    primitives: [Sphere(center: (0.0, 0.0, -1.0), radius: 1.0)],
)"#;

const ON_PLANE: &str = r#"(
    name: "on_plane",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.0, 0.0, -1.0), fov_y_degrees: 60.0, near: 0.1),
    primitives: [Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0))],
)"#;

#[test]
fn camera_touching_or_inside_geometry() {
    // The near plane cuts a box and a sphere (their insides show), the camera inside a sphere,
    // on a sphere's surface, and on an infinite plane (seen edge-on at t = 0 only: all sky).
    case(
        "camera_touching_or_inside_geometry",
        ALL,
        BOTH,
        |p, s| {
            let mut v = Vec::new();
            for (name, src) in [
                ("near_plane_cuts", NEAR_PLANE_CUTS),
                ("inside_sphere", INSIDE_SPHERE),
                ("on_sphere", ON_SPHERE),
                ("on_plane", ON_PLANE),
            ] {
                let scene = parse(name, src);
                v.push(scene_input(&scene, [40, 30], LH, p, s));
                v.push(scene_input(&scene, [40, 30], rh_reversed_infinite(), p, s));
            }
            v
        },
        |input, out, _, f| {
            if input.variant.starts_with("on_plane") {
                every_pixel_unoccluded("camera on a plane", input, out, f);
            }
        },
    );
}

const GRAZING_FLOOR: &str = r#"(
    name: "grazing_floor",
    camera: (position: (0.0, 0.1, 0.0), look_at: (0.0, 0.0, -5.7), fov_y_degrees: 30.0, near: 0.01),
    primitives: [Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0))],
)"#;

const GRAZING_WALL: &str = r#"(
    name: "grazing_wall",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.0, 0.0, -1.0), fov_y_degrees: 40.0, near: 0.05),
    primitives: [Plane(point: (-0.3, 0.0, 0.0), normal: (0.99985, 0.0, 0.01745))],
)"#;

#[test]
fn grazing_angles() {
    // Planes seen at 1° and less at the view axis (a floor from 10 cm, a wall 1° off the view
    // direction), out to the horizon: the classic failure of depth-buffer AO. A plane is
    // unoccluded (ground-truth closed form 6); the horizon threshold limits self-occlusion.
    case(
        "grazing_angles",
        ALL,
        BOTH,
        |p, s| {
            let mut v = Vec::new();
            for (name, src) in [
                ("grazing_floor", GRAZING_FLOOR),
                ("grazing_wall", GRAZING_WALL),
            ] {
                let scene = parse(name, src);
                v.push(scene_input(&scene, [48, 32], LH, p, s));
                v.push(scene_input(&scene, [48, 32], rh_reversed_infinite(), p, s));
            }
            v
        },
        |input, out, _, f| {
            // Measured on lavapipe: supplied normals give 255 at every pixel; reconstructed ones
            // self-occlude down to 207 (mean ≥ 250.8), where the normal comes from depths one
            // pixel apart at 1°.
            let u = &input.unoccluded;
            let (min, mean) = if input.normals.is_some() {
                (250, 254.5)
            } else {
                (195, 249.0)
            };
            check_bright("grazing plane", input, out, 0, |i| !u[i], min, mean, f);
        },
    );
}

#[test]
fn flat_planes_stay_unoccluded() {
    // Ground-truth closed form 6: a plane has A = 1 everywhere. Camera-facing: exactly 255.
    // The built-in oblique plane (34° at the view axis, under 10° at the top corners) also away
    // from the border; within a few pixels of it taps clamp onto the edge texels (spec §8 item
    // 10; the cure is the expanded frustum with a scissor, §5.9).
    case(
        "flat_planes_stay_unoccluded",
        ALL,
        BOTH,
        |p, s| {
            let mut v = Vec::new();
            for c in [LH, rh_reversed_infinite()] {
                v.push(scene_input(
                    &parse("facing_plane", FACING_PLANE),
                    [48, 32],
                    c,
                    p,
                    s,
                ));
                v.push(scene_input(&builtin("oblique_plane"), [48, 32], c, p, s));
            }
            v
        },
        |input, out, _, f| {
            if input.variant.starts_with("facing_plane") {
                every_pixel_unoccluded("camera-facing plane", input, out, f);
            } else {
                // Measured: min 249, mean ≥ 254.76 beyond 6 pixels from the border.
                check_bright("oblique plane", input, out, 6, |_| true, 245, 254.0, f);
            }
        },
    );
}

fn fov_scene(fov: f64, distance: f64) -> Scene {
    parse(
        "fov",
        &format!(
            r#"(name: "fov_{fov}", camera: (position: (0.0, {h}, {distance}), look_at: (0.0, 0.5, 0.0), fov_y_degrees: {fov}, near: 0.1),
                primitives: [
                    Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0)),
                    Sphere(center: (0.0, 0.5, 0.0), radius: 0.5),
                    Box(center: (0.9, 0.3, -0.2), half_extents: (0.3, 0.3, 0.3), rotation_degrees: (0.0, 25.0, 0.0)),
                ])"#,
            h = distance * 0.4 + 0.5,
        ),
    )
}

#[test]
fn field_of_view_1_degree() {
    // A scope: 1° at 150 m (tan(FOV/2) = 0.0087, so L_near and ρ are 115 times larger than at
    // 90°), reversed infinite and standard finite with the fade off.
    case(
        "field_of_view_1_degree",
        ALL,
        BOTH,
        |p, s| {
            let scene = fov_scene(1.0, 150.0);
            vec![
                scene_input(
                    &scene,
                    [48, 32],
                    conv(Handedness::Left, ZRange::Reversed, FarPlane::Infinite),
                    p,
                    s,
                ),
                scene_input(
                    &scene,
                    [48, 32],
                    conv(Handedness::Right, ZRange::Standard, FarPlane::Finite),
                    p,
                    s,
                )
                .with("fade off", fade_off),
            ]
        },
        no_check,
    );
}

#[test]
fn field_of_view_170_degrees() {
    // tan(FOV/2) = 11.4: strong perspective distortion, the screen's corners at 86°.
    case(
        "field_of_view_170_degrees",
        ALL,
        BOTH,
        |p, s| {
            let scene = fov_scene(170.0, 1.5);
            vec![
                scene_input(&scene, [48, 32], LH, p, s),
                scene_input(&scene, [48, 32], rh_reversed_infinite(), p, s),
            ]
        },
        no_check,
    );
}

const THIN: &str = r#"(
    name: "thin",
    camera: (position: (0.0, 1.0, 3.0), look_at: (0.0, 1.0, 0.0), fov_y_degrees: 50.0, near: 0.1),
    primitives: [
        Plane(point: (0.0, 0.0, -0.5), normal: (0.0, 0.0, 1.0)),
        Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0)),
        // About two pixels wide at 48x32 (one pixel is 2·3·tan(25°)/32 ≈ 0.087 m at 3 m).
        Box(center: (-0.6, 1.0, 0.0), half_extents: (0.087, 1.0, 0.087)),
        Box(center: (0.4, 1.3, 0.2), half_extents: (0.9, 0.08, 0.08)),
        Box(center: (0.7, 0.7, -0.3), half_extents: (0.04, 0.7, 0.04)),
    ],
)"#;

#[test]
fn geometry_two_pixels_thin() {
    // Pillars and a bar two (and one) pixels wide in front of a wall: depth edges on opposite
    // sides, the thin-feature fade (spec §4.9 step 2), blur weights at both edges.
    case(
        "geometry_two_pixels_thin",
        ALL,
        BOTH,
        |p, s| {
            let scene = parse("thin", THIN);
            vec![
                scene_input(&scene, [48, 32], LH, p, s),
                scene_input(&scene, [48, 32], rh_reversed_infinite(), p, s),
            ]
        },
        no_check,
    );
}

/// `ball_on_floor` with every length multiplied by `k` (camera, geometry, near plane).
fn scaled_ball_on_floor(k: f64) -> Scene {
    use assao_reference::scene::Primitive;
    let mut scene = builtin("ball_on_floor");
    scene.name = format!("ball_on_floor_x{k:e}");
    let c = &mut scene.camera;
    c.position = c.position.map(|v| v * k);
    c.look_at = c.look_at.map(|v| v * k);
    c.near *= k;
    c.far = c.far.map(|f| f * k);
    for p in &mut scene.primitives {
        match p {
            Primitive::Plane { point, .. } => *point = point.map(|v| v * k),
            Primitive::Sphere { center, radius } => {
                *center = center.map(|v| v * k);
                *radius *= k;
            }
            Primitive::Box {
                center,
                half_extents,
                ..
            } => {
                *center = center.map(|v| v * k);
                *half_extents = half_extents.map(|v| v * k);
            }
        }
    }
    scene.validate().expect("a scaled scene is valid");
    scene
}

#[test]
fn everything_very_far() {
    // ball_on_floor scaled by 1e5 (view depths 2e5 to 1e6), reversed infinite Z:
    // - default settings: far beyond fade_out_to (300), so every pixel is unoccluded;
    // - the unscaled scene with radius 1 and the scaled one with radius 1e5 (the maximum), no
    //   fade: ASSAO is scale-free (radius, depth edges, MIP weights and the near limit are all
    //   relative), so the two outputs agree within 2 steps on 99 % of pixels;
    // - f16 storage: every depth is beyond 65504, i.e. sky (spec §8 item 1): unoccluded.
    case(
        "everything_very_far",
        ALL,
        BOTH,
        |p, s| {
            let (far, near) = (scaled_ball_on_floor(1.0e5), builtin("ball_on_floor"));
            let c = rh_reversed_infinite();
            let mut faded = scene_input(&far, [48, 32], c, p, s);
            faded.mark_unoccluded(|_| true);
            let scaled = |scene: &Scene, radius: f32| {
                scene_input(scene, [48, 32], c, p, s).with(
                    &format!("radius={radius:e} fade off"),
                    move |s| {
                        s.radius = radius;
                        fade_off(s);
                    },
                )
            };
            let mut half = scaled(&far, 1.0e5);
            half.precision = DepthPrecision::F16;
            half.variant = format!("{} f16", half.variant);
            half.mark_unoccluded(|_| true);
            vec![faded, scaled(&near, 1.0), scaled(&far, 1.0e5), half]
        },
        |input, out, prev, f| {
            if input.variant.starts_with("ball_on_floor_x") && input.variant.ends_with("fade off") {
                let (_, near) = prev.expect("the unscaled scene runs first");
                let n = near.gpu_output.len();
                for (side, a, b) in [
                    ("gpu", &near.gpu_output, &out.gpu_output),
                    ("oracle", &near.cpu.output.data, &out.cpu.output.data),
                ] {
                    let differ = a
                        .iter()
                        .zip(b.iter())
                        .filter(|(x, y)| x.abs_diff(**y) > 2)
                        .count();
                    if differ * 100 > n {
                        f.push(format!("{side}: scaled by 1e5 the AO differs from the unscaled scene's by more than 2 steps at {differ} of {n} pixels"));
                    }
                }
            }
        },
    );
}
