//! Tests of the CPU oracle on hand-built analytic depth buffers (no scene module).

use assao_model::{DepthPrecision, Features, Preset, Quality, Settings};
use assao_reference::oracle::{
    self, blur_schedule, converged, importance_post_a, importance_post_b, mip_sizes, pack_edges,
    tap_offset, unpack_edges, AdaptiveInputs, BlurKind, Error, Input, Plane,
};
use glam::{Mat4, Vec3, Vec4};

const FOV: f32 = std::f32::consts::FRAC_PI_3; // 60°

/// A perspective matrix (column vectors): depth row (0, 0, a, b), w row (0, 0, w, 0).
fn persp(aspect: f32, a: f32, b: f32, w: f32) -> Mat4 {
    let fy = 1.0 / (FOV * 0.5).tan();
    Mat4::from_cols_array_2d(&[
        [fy / aspect, 0.0, 0.0, 0.0],
        [0.0, fy, 0.0, 0.0],
        [0.0, 0.0, a, w],
        [0.0, 0.0, b, 0.0],
    ])
}

/// D3D-style left-handed perspective, clip depth [0, 1] (near > far gives reversed Z).
fn perspective_lh(aspect: f32, near: f32, far: f32) -> Mat4 {
    persp(aspect, far / (far - near), -near * far / (far - near), 1.0)
}

/// Right-handed (looks down −z), clip depth [0, 1].
fn perspective_rh(aspect: f32, near: f32, far: f32) -> Mat4 {
    persp(aspect, far / (near - far), near * far / (near - far), -1.0)
}

/// A camera: projection (columns) and whether its view space is right-handed (looks down −z).
#[derive(Clone, Copy)]
struct Camera {
    proj: Mat4,
    rh: bool,
}

impl Camera {
    fn lh(w: u32, h: u32) -> Self {
        Camera {
            proj: perspective_lh(w as f32 / h as f32, 0.1, 100.0),
            rh: false,
        }
    }

    fn cols(&self) -> [[f32; 4]; 4] {
        self.proj.to_cols_array_2d()
    }

    /// View-space (internal, left-handed) direction through the centre of pixel (x, y), z = 1.
    fn ray(&self, x: u32, y: u32, w: u32, h: u32) -> Vec3 {
        let tx = 1.0 / self.proj.x_axis.x;
        let ty = 1.0 / self.proj.y_axis.y;
        let u = (x as f32 + 0.5) / w as f32;
        let v = (y as f32 + 0.5) / h as f32;
        Vec3::new(tx * (2.0 * u - 1.0), ty * (1.0 - 2.0 * v), 1.0)
    }

    /// Device depth of an internal view-space point.
    fn device_depth(&self, p: Vec3) -> f32 {
        let v = if self.rh {
            Vec3::new(p.x, p.y, -p.z)
        } else {
            p
        };
        let c = self.proj * Vec4::new(v.x, v.y, v.z, 1.0);
        c.z / c.w
    }
}

/// A rendered analytic scene: device depth, encoded normals ((n + 1) / 2) and view depths.
struct Frame {
    size: [u32; 2],
    depth: Vec<f32>,
    normals: Vec<[f32; 3]>,
    z: Vec<f32>,
}

/// Renders `hit(ray) -> Option<(z, normal)>`, `sky_depth` where it returns None.
fn render(
    cam: Camera,
    size: [u32; 2],
    sky_depth: f32,
    hit: impl Fn(Vec3) -> Option<(f32, Vec3)>,
) -> Frame {
    let [w, h] = size;
    let mut f = Frame {
        size,
        depth: Vec::new(),
        normals: Vec::new(),
        z: Vec::new(),
    };
    for y in 0..h {
        for x in 0..w {
            let d = cam.ray(x, y, w, h);
            match hit(d) {
                Some((z, n)) => {
                    f.depth.push(cam.device_depth(d * z));
                    f.normals.push(((n + Vec3::ONE) * 0.5).to_array());
                    f.z.push(z);
                }
                None => {
                    f.depth.push(sky_depth);
                    f.normals.push([0.5, 0.5, 0.0]);
                    f.z.push(f32::INFINITY);
                }
            }
        }
    }
    f
}

/// The plane n·p = c (n towards the camera, c < 0), hit along `d` (z = 1) at view depth t.
fn plane(n: Vec3, c: f32) -> impl Fn(Vec3) -> Option<(f32, Vec3)> {
    move |d: Vec3| {
        let t = c / n.dot(d);
        (t > 0.0 && t.is_finite()).then_some((t, n))
    }
}

fn facing(z: f32) -> impl Fn(Vec3) -> Option<(f32, Vec3)> {
    plane(Vec3::new(0.0, 0.0, -1.0), -z)
}

/// Floor y = −1 and back wall z = 4, seen from the side: a 90° crease.
fn crease(d: Vec3) -> Option<(f32, Vec3)> {
    let wall = (4.0, Vec3::new(0.0, 0.0, -1.0));
    if d.y < 0.0 {
        let t = -1.0 / d.y;
        if t < wall.0 {
            return Some((t, Vec3::Y));
        }
    }
    Some(wall)
}

fn input<'a>(f: &'a Frame, cam: Camera, preset: &'a Preset) -> Input<'a> {
    Input::new(&f.depth, f.size, cam.cols(), preset)
}

fn preset(name: &str) -> Preset {
    Preset::builtin_named(name).unwrap()
}

#[test]
fn camera_facing_plane_is_unoccluded_for_every_preset() {
    let size = [67, 45];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, facing(5.0));
    for p in Preset::builtin() {
        for supplied in [false, true] {
            for precision in [DepthPrecision::F16, DepthPrecision::F32] {
                let mut inp = input(&frame, cam, &p);
                inp.depth_precision = precision;
                if supplied {
                    inp.normals = Some(&frame.normals);
                }
                let out = oracle::run(&inp).unwrap();
                let what = format!("{} supplied={supplied} {precision:?}", p.name);
                assert!(out.output.data.iter().all(|&b| b == 255), "{what}");
                for g in out.generated.iter().flatten() {
                    assert!(g.data.iter().all(|t| *t == [255, 255]), "{what}");
                }
                if p.features.contains(Features::ADAPTIVE) {
                    assert_eq!(out.load_counter, Some(0), "{what}");
                    assert_eq!(out.limiter, Some(1.0), "{what}");
                }
            }
        }
    }
}

#[test]
fn prepared_depths_equal_analytic_view_depth() {
    let size = [67, 45];
    let aspect = size[0] as f32 / size[1] as f32;
    let cams = [
        Camera::lh(size[0], size[1]),
        Camera {
            proj: perspective_rh(aspect, 0.1, 100.0),
            rh: true,
        },
        Camera {
            proj: perspective_lh(aspect, 100.0, 0.1), // reversed Z
            rh: false,
        },
        Camera {
            proj: persp(aspect, 0.0, 0.1, -1.0),
            rh: true,
        },
    ];
    let tilted = plane(Vec3::new(0.3, 0.5, -0.8).normalize(), -3.0);
    let high = preset("high");
    for (i, cam) in cams.into_iter().enumerate() {
        let frame = render(cam, size, 1.0, &tilted);
        for precision in [DepthPrecision::F32, DepthPrecision::F16] {
            let mut inp = input(&frame, cam, &high);
            inp.depth_precision = precision;
            let out = oracle::run(&inp).unwrap();
            assert_eq!(out.half_size, [34, 23]);
            let tol = if precision == DepthPrecision::F16 {
                1e-3
            } else {
                1e-4
            };
            for p in 0..4 {
                let level0 = &out.depths[p].as_ref().unwrap()[0];
                for y in 0..23 {
                    for x in 0..34 {
                        let fx = (2 * x + p as u32 % 2).min(66);
                        let fy = (2 * y + p as u32 / 2).min(44);
                        let want = frame.z[(fy * 67 + fx) as usize];
                        let got = level0.get(x, y);
                        assert!(
                            ((got - want) / want).abs() < tol,
                            "camera {i} {precision:?} slice {p} ({x},{y}): {got} vs {want}"
                        );
                        if precision == DepthPrecision::F16 {
                            assert_eq!(half::f16::from_f32(got).to_f32(), got);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn depth_texture_larger_than_viewport_is_read_only_inside() {
    let size = [67, 45];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    let big = [70u32, 48];
    let mut depth = vec![f32::NAN; (big[0] * big[1]) as usize];
    let mut normals = vec![[9.0f32; 3]; depth.len()];
    for y in 0..45 {
        for x in 0..67 {
            depth[(y * 70 + x) as usize] = frame.depth[(y * 67 + x) as usize];
            normals[(y * 70 + x) as usize] = frame.normals[(y * 67 + x) as usize];
        }
    }
    for name in ["low", "high", "highest"] {
        let p = preset(name);
        for supplied in [false, true] {
            let mut tight = input(&frame, cam, &p);
            let mut wide = Input {
                depth: &depth,
                depth_size: big,
                viewport: size,
                ..tight
            };
            if supplied {
                tight.normals = Some(&frame.normals);
                wide.normals = Some(&normals);
            }
            let a = oracle::run(&tight).unwrap();
            let b = oracle::run(&wide).unwrap();
            assert_eq!(a, b, "{name} supplied={supplied}");
        }
    }
}

#[test]
fn sky_pixels_come_out_unoccluded() {
    let size = [32, 32];
    let aspect = 1.0;
    // The upper part is sky: a floor only.
    let floor = plane(Vec3::Y, -1.0);
    let cams = [
        (
            Camera {
                proj: persp(aspect, 1.0, -0.1, 1.0),
                rh: false,
            },
            1.0,
        ),
        (
            Camera {
                proj: persp(aspect, 0.0, 0.1, 1.0),
                rh: false,
            },
            0.0,
        ),
    ];
    for (cam, sky) in cams {
        let frame = render(cam, size, sky, &floor);
        for p in Preset::builtin() {
            for precision in [DepthPrecision::F16, DepthPrecision::F32] {
                let mut inp = input(&frame, cam, &p);
                inp.depth_precision = precision;
                let out = oracle::run(&inp).unwrap();
                let max = precision.max_view_depth();
                for (i, z) in frame.z.iter().enumerate() {
                    if !z.is_finite() {
                        assert_eq!(out.output.data[i], 255, "{} pixel {i}", p.name);
                    }
                }
                let d0 = &out.depths[0].as_ref().unwrap()[0];
                assert_eq!(d0.get(5, 0), max);
                assert_eq!(out.generated[0].as_ref().unwrap().get(5, 0), [255, 255]);
                if let Some(base) = &out.base {
                    assert_eq!(base[0].get(5, 0), [0, 0]);
                }
            }
        }
    }
}

#[test]
fn reconstructed_normals_of_tilted_plane_match_analytic() {
    let size = [67, 45];
    let cam = Camera::lh(size[0], size[1]);
    let n = Vec3::new(0.35, 0.55, -0.75).normalize();
    let frame = render(cam, size, 1.0, plane(n, -2.5));
    let want = (n * 0.5 + Vec3::splat(0.5)) * 255.0;
    for name in ["medium", "lowest"] {
        let p = preset(name);
        let out = oracle::run(&input(&frame, cam, &p)).unwrap();
        let bytes = out.reconstructed_normals.unwrap();
        assert_eq!(bytes.size, size);
        for y in 0..45 {
            for x in 0..67 {
                let b = bytes.get(x, y);
                if name == "lowest" && x % 2 != y % 2 && x != 66 && y != 44 {
                    assert_eq!(b, [0, 0, 0], "({x},{y}) is no slice-0/3 pixel");
                    continue;
                }
                // On the border one neighbour is clamped away, the curvature test of §4.5
                // degenerates to the plain depth step and the steep plane's quadrant weights
                // get small: the −z bias then shows. Checked in the interior only.
                if x == 0 || y == 0 || x == 66 || y == 44 {
                    continue;
                }
                for c in 0..3 {
                    assert!(
                        (b[c] as f32 - want[c]).abs() <= 1.0,
                        "{name} ({x},{y}): {b:?} vs {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn edge_packing_round_trips() {
    for code in 0..=255u8 {
        let e = unpack_edges(code, 0.0);
        assert_eq!(pack_edges(e), code);
        for v in e {
            assert!([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0].contains(&v));
        }
    }
    assert_eq!(pack_edges([1.0, 0.0, 0.5, 0.82]), 64 * 3 + 4 * 2 + 3);
    assert_eq!(pack_edges([0.81, 2.0, -1.0, 0.16]), 64 * 2 + 16 * 3);
    // L = 0 edge gets InvSharpness added, saturated.
    assert_eq!(
        unpack_edges(0b0001_1011, 0.5),
        [0.5, 0.5 + 1.0 / 3.0, 1.0, 1.0]
    );
}

#[test]
fn depth_step_produces_edges_and_no_blur_across() {
    // Left half at z = 3, right half at z = 6: a vertical depth step at full-res x = 32.
    let size = [64, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, |d: Vec3| {
        Some((if d.x < 0.0 { 3.0 } else { 6.0 }, Vec3::NEG_Z))
    });
    let p = preset("medium");
    let out = oracle::run(&input(&frame, cam, &p)).unwrap();
    let g = out.generated[0].as_ref().unwrap();
    // Slice 0 texel 15 is full-res x = 30, its right neighbour (x = 32) is across the step.
    let [l, r, t, b] = unpack_edges(g.get(15, 8)[1], 0.0);
    assert_eq!((l, r, t, b), (1.0, 0.0, 1.0, 1.0));
    let [l, r, _, _] = unpack_edges(g.get(16, 8)[1], 0.0);
    assert_eq!((l, r), (0.0, 1.0));
    assert_eq!(g.get(5, 8)[1], 255);
    // Both sides are flat and camera-facing: everything is unoccluded, edges and all.
    assert!(out.output.data.iter().all(|&v| v == 255));
}

#[test]
fn mip_sizes_for_odd_sizes() {
    assert_eq!(mip_sizes([34, 23]), [[34, 23], [17, 11], [8, 5], [4, 2]]);
    assert_eq!(mip_sizes([1, 2]), [[1, 2], [1, 1], [1, 1], [1, 1]]);
    let size = [67, 45];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, facing(5.0));
    let out = oracle::run(&input(&frame, cam, &preset("high"))).unwrap();
    assert_eq!(out.quarter_size, [17, 12]);
    for levels in out.depths.iter() {
        let levels = levels.as_ref().unwrap();
        let sizes: Vec<[u32; 2]> = levels.iter().map(|l| l.size).collect();
        assert_eq!(sizes, vec![[34, 23], [17, 11], [8, 5], [4, 2]]);
        for l in levels {
            assert!(
                l.data.iter().all(|&z| (z - 5.0).abs() < 1e-4),
                "{:?}",
                l.size
            );
        }
    }
    // Medium has no MIPs.
    let out = oracle::run(&input(&frame, cam, &preset("medium"))).unwrap();
    assert!(out.depths.iter().flatten().all(|l| l.len() == 1));
}

#[test]
fn mip_smart_average_rejects_background() {
    // A depth step between full-res x = 33 (near, z = 2) and 34 (far, z = 40): slice 0 half
    // texel 16 is near, 17 far.
    let size = [64, 32];
    let cam = Camera::lh(size[0], size[1]);
    let tx = 1.0 / cam.proj.x_axis.x;
    let frame = render(cam, size, 1.0, move |d: Vec3| {
        Some((if d.x < 0.0625 * tx { 2.0 } else { 40.0 }, Vec3::NEG_Z))
    });
    let out = oracle::run(&input(&frame, cam, &preset("high"))).unwrap();
    let levels = out.depths[0].as_ref().unwrap();
    assert!((levels[0].get(16, 3) - 2.0).abs() < 1e-4);
    assert!((levels[0].get(17, 3) - 40.0).abs() < 1e-3);
    // Level 1 texel 8 reduces half texels 16 (near) and 17 (far): the far one is rejected.
    let l1 = levels[1].get(8, 3);
    assert!((l1 - 2.0).abs() < 1e-4, "{l1}");
    assert!((levels[1].get(9, 3) - 40.0).abs() < 1e-3);
    // Two depths within the radius are averaged: a level of equal depths stays put.
    assert!((levels[3].get(0, 0) - 2.0).abs() < 1e-4);
}

#[test]
fn tap_offsets_round_half_to_even() {
    let id = [1.0, 0.0, 0.0, 1.0];
    assert_eq!(tap_offset(1.0, id, [0.5, 2.5]).to_array(), [0.0, 2.0]);
    assert_eq!(tap_offset(1.0, id, [1.5, -2.5]).to_array(), [2.0, -2.0]);
    assert_eq!(tap_offset(2.0, id, [0.75, -0.25]).to_array(), [2.0, -0.0]);
    assert_eq!(tap_offset(1.0, id, [0.51, -3.5]).to_array(), [1.0, -4.0]);
}

#[test]
fn blur_schedule_for_each_preset_and_count() {
    use BlurKind::*;
    for p in Preset::builtin() {
        for n in 0..=6u32 {
            let got = blur_schedule(p.features, n);
            let want: Vec<BlurKind> = match p.quality {
                Quality::Lowest | Quality::Low => vec![NonSmart; n.min(1) as usize],
                Quality::Medium | Quality::High => (0..n)
                    .map(|i| if i + 2 < n { Wide } else { Smart })
                    .collect(),
                Quality::Highest => {
                    let m = n.max(1);
                    (0..m)
                        .map(|i| if i + 2 < m { Wide } else { Smart })
                        .collect()
                }
            };
            assert_eq!(got, want, "{} count {n}", p.name);
        }
    }
    assert_eq!(
        blur_schedule(preset("high").features, 6),
        vec![Wide, Wide, Wide, Wide, Smart, Smart]
    );
    assert_eq!(blur_schedule(preset("highest").features, 0), vec![Smart]);
}

#[test]
fn blur_iterations_are_recorded_and_final_is_last() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    for name in ["lowest", "medium", "high"] {
        for n in [0, 1, 4] {
            let mut p = preset(name);
            p.settings.blur_pass_count = n;
            let out = oracle::run(&input(&frame, cam, &p)).unwrap();
            assert_eq!(out.blurred.len(), out.blur_schedule.len());
            assert_eq!(out.blur_schedule, blur_schedule(p.features, n));
            let last = out.blurred.last().unwrap_or(&out.generated);
            for (layer, fin) in last.iter().zip(&out.final_ao) {
                match layer {
                    Some(l) => assert_eq!(fin, l),
                    None => assert!(fin.data.iter().all(|t| *t == [255, 255])),
                }
            }
            // Every blur passes the packed edges through.
            for it in &out.blurred {
                for (b, g) in it.iter().zip(&out.generated) {
                    if let (Some(b), Some(g)) = (b, g) {
                        assert!(b.data.iter().zip(&g.data).all(|(x, y)| x[1] == y[1]));
                    }
                }
            }
        }
    }
}

#[test]
fn lowest_computes_only_diagonal_slices() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    let out = oracle::run(&input(&frame, cam, &preset("lowest"))).unwrap();
    for p in [1, 2] {
        assert!(out.depths[p].is_none() && out.generated[p].is_none());
        assert!(out.final_ao[p].data.iter().all(|t| *t == [255, 255]));
    }
    for p in [0, 3] {
        assert_eq!(out.depths[p].as_ref().unwrap().len(), 1);
        assert!(out.generated[p].is_some());
    }
}

#[test]
fn load_counter_on_constant_importance_map() {
    let map = Plane::filled([17, 12], 100u8);
    let a = importance_post_a(&map);
    assert!(a.data.iter().all(|&v| v == 100));
    let (b, counter) = importance_post_b(&a);
    assert!(b.data.iter().all(|&v| v == 100));
    // ⌈17/3⌉ · ⌈12/3⌉ = 6 · 4 counted texels.
    assert_eq!(counter, 100 * 6 * 4);
    let mean = oracle::mean_importance(counter, [17, 12]);
    assert!((mean - 2400.0 * 9.0 / (17.0 * 12.0 * 255.0)).abs() < 1e-6);
    assert_eq!(oracle::limiter(0.45, 0.0), 1.0);
    assert!((oracle::limiter(0.45, 0.9) - 0.5).abs() < 1e-6);
}

#[test]
fn adaptive_run_counter_matches_its_importance_map() {
    let size = [67, 45];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    let out = oracle::run(&input(&frame, cam, &preset("highest"))).unwrap();
    let [_, _, post_b] = out.importance.as_ref().unwrap();
    assert_eq!(post_b.size, [17, 12]);
    let mut want = 0;
    for y in (0..12).step_by(3) {
        for x in (0..17).step_by(3) {
            want += post_b.get(x, y) as u32;
        }
    }
    let counter = out.load_counter.unwrap();
    assert_eq!(counter, want);
    assert!(counter > 0, "the crease must be important somewhere");
    let mean = oracle::mean_importance(counter, out.quarter_size);
    assert_eq!(out.limiter, Some(oracle::limiter(0.45, mean)));
}

#[test]
fn given_adaptive_inputs_drive_the_generate() {
    let size = [67, 45];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    let p = preset("highest");
    let i = input(&frame, cam, &p);
    let own = oracle::run(&i).unwrap();
    // Its own base, final importance and counter give the same frame.
    let given = AdaptiveInputs {
        base: own.base.clone().unwrap(),
        importance: own.importance.as_ref().unwrap()[2].clone(),
        load_counter: own.load_counter.unwrap(),
    };
    let same = oracle::run_given(&i, Some(&given)).unwrap();
    assert_eq!(same.importance, None);
    assert_eq!((same.base, same.load_counter), (own.base, own.load_counter));
    assert_eq!(same.limiter, own.limiter);
    assert_eq!(
        (&same.generated, &same.output),
        (&own.generated, &own.output)
    );
    // Every texel fully important and a counter that leaves the limiter at 1: more taps run
    // wherever the crease's own importance was below 1, and the AO changes there.
    let full = AdaptiveInputs {
        importance: Plane::filled(own.quarter_size, 255),
        load_counter: 0,
        ..given.clone()
    };
    let more = oracle::run_given(&i, Some(&full)).unwrap();
    assert_eq!(more.limiter, Some(1.0));
    assert_ne!(more.generated, own.generated);
    assert_eq!(more.depths, own.depths);
    // Wrong sizes are an error, not a panic.
    let small = AdaptiveInputs {
        importance: Plane::filled([3, 3], 0),
        ..given
    };
    assert!(matches!(
        oracle::run_given(&i, Some(&small)),
        Err(Error::AdaptiveInputsSize { .. })
    ));
}

#[test]
fn crease_is_occluded_for_every_preset() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    // The crease (y = −1, z = 4) is at v = 0.5 + 0.125 / tan 30° ≈ 0.7165: row 22.9.
    for p in Preset::builtin() {
        for supplied in [false, true] {
            let mut inp = input(&frame, cam, &p);
            if supplied {
                inp.normals = Some(&frame.normals);
            }
            let out = oracle::run(&inp).unwrap();
            let row = |y: u32| (4..28).map(|x| out.output.get(x, y)).min().unwrap();
            assert!(row(22).min(row(23)) < 235, "{} supplied={supplied}", p.name);
            // The wall far above the floor is unoccluded.
            for y in 0..6 {
                assert_eq!(row(y), 255, "{} row {y}", p.name);
            }
        }
    }
}

#[test]
fn scissor_keeps_inside_and_clears_outside() {
    let size = [67, 45];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    let sc = [30, 24, 40, 44];
    for name in ["lowest", "low", "medium", "high"] {
        let p = preset(name);
        let full = oracle::run(&input(&frame, cam, &p)).unwrap();
        let mut inp = input(&frame, cam, &p);
        inp.scissor = Some(sc);
        let cut = oracle::run(&inp).unwrap();
        assert_eq!(cut.full_scissor, sc);
        assert_eq!(cut.half_scissor, [5, 2, 30, 23]);
        for y in 0..45 {
            for x in 0..67 {
                let inside = x >= sc[0] && x < sc[2] && y >= sc[1] && y < sc[3];
                let got = cut.output.get(x, y);
                if inside {
                    assert_eq!(got, full.output.get(x, y), "{name} ({x},{y})");
                } else {
                    assert_eq!(got, 255, "{name} ({x},{y})");
                }
            }
        }
    }
    // A tight scissor in a bigger frame: generate runs only inside the half scissor.
    let high = preset("high");
    let mut inp = input(&frame, cam, &high);
    inp.scissor = Some([40, 30, 44, 34]);
    let cut = oracle::run(&inp).unwrap();
    assert_eq!(cut.half_scissor, [10, 5, 32, 23]);
    let g = cut.generated[0].as_ref().unwrap();
    assert_eq!(g.get(9, 10), [255, 255]);
    assert_eq!(g.get(2, 2), [255, 255]);
}

#[test]
fn converged_plane_is_one() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, facing(5.0));
    let p = preset("high");
    for supplied in [false, true] {
        let mut inp = input(&frame, cam, &p);
        if supplied {
            inp.normals = Some(&frame.normals);
        }
        let v = converged(&inp, 128).unwrap();
        assert_eq!(v.size, size);
        assert!(v.data.iter().all(|&x| x == 1.0), "supplied={supplied}");
    }
}

#[test]
fn converged_crease_is_below_one_near_the_edge() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    let p = preset("high");
    let mut inp = input(&frame, cam, &p);
    inp.normals = Some(&frame.normals);
    let v = converged(&inp, 256).unwrap();
    let row_min = |y: u32| (0..32).map(|x| v.get(x, y)).fold(1.0f32, f32::min);
    assert!(
        row_min(22) < 0.9 && row_min(23) < 0.9,
        "{} {}",
        row_min(22),
        row_min(23)
    );
    for y in 0..6 {
        assert_eq!(row_min(y), 1.0, "row {y}");
    }
    assert!(v.data.iter().all(|x| (0.0..=1.0).contains(x)));
    // The 12-tap pipeline agrees with it to within sampling and 8-bit error near the crease.
    let out = oracle::run(&inp).unwrap();
    let band = |f: &dyn Fn(u32, u32) -> f32| {
        let mut s = 0.0;
        for y in 20..26 {
            for x in 4..28 {
                s += f(x, y);
            }
        }
        s / (6.0 * 24.0)
    };
    let conv = band(&|x, y| v.get(x, y));
    let high = band(&|x, y| out.output.get(x, y) as f32 / 255.0);
    assert!(
        (conv - high).abs() < 0.15,
        "converged {conv} vs high {high}"
    );
}

#[test]
fn invalid_input_is_an_error() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, facing(5.0));
    let p = preset("high");
    let ok = input(&frame, cam, &p);
    assert!(oracle::run(&ok).is_ok());

    let short = &frame.depth[..100];
    let e = oracle::run(&Input { depth: short, ..ok }).unwrap_err();
    assert!(
        matches!(
            e,
            Error::DepthLength {
                got: 100,
                want: 1024
            }
        ),
        "{e}"
    );
    let e = oracle::run(&Input {
        normals: Some(&frame.normals[..5]),
        ..ok
    })
    .unwrap_err();
    assert!(matches!(e, Error::NormalsLength { .. }), "{e}");
    let e = oracle::run(&Input {
        viewport: [33, 32],
        ..ok
    })
    .unwrap_err();
    assert!(matches!(e, Error::DepthSize { .. }), "{e}");
    let e = oracle::run(&Input {
        viewport: [0, 32],
        ..ok
    })
    .unwrap_err();
    assert!(matches!(e, Error::Viewport(_)), "{e}");

    let nan = Settings {
        radius: f32::NAN,
        ..p.settings
    };
    let e = oracle::run(&Input {
        settings: &nan,
        ..ok
    })
    .unwrap_err();
    assert!(matches!(e, Error::Settings(_)), "{e}");
    let unordered = Settings {
        fade_out_from: 10.0,
        fade_out_to: 5.0,
        ..p.settings
    };
    assert!(oracle::run(&Input {
        settings: &unordered,
        ..ok
    })
    .is_err());

    let ortho = Mat4::from_cols_array_2d(&[
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.01, 0.0],
        [0.0, 0.0, -0.001, 1.0],
    ])
    .to_cols_array_2d();
    let e = oracle::run(&Input {
        projection: ortho,
        ..ok
    })
    .unwrap_err();
    assert!(matches!(e, Error::Projection(_)), "{e}");
    let mut flipped = cam.cols();
    flipped[1][1] = -flipped[1][1];
    assert!(matches!(
        oracle::run(&Input {
            projection: flipped,
            ..ok
        }),
        Err(Error::Projection(_))
    ));
    let mut non_finite = cam.cols();
    non_finite[2][2] = f32::INFINITY;
    assert!(matches!(
        oracle::run(&Input {
            projection: non_finite,
            ..ok
        }),
        Err(Error::Projection(_))
    ));

    let mut bad = p.clone();
    bad.features |= Features::ADAPTIVE | Features::IMPORTANCE_MAP; // adaptive needs Highest
    assert!(matches!(
        oracle::run(&Input { preset: &bad, ..ok }),
        Err(Error::Preset(_))
    ));
    assert!(matches!(
        oracle::run(&Input {
            scissor: Some([20, 0, 10, 5]),
            ..ok
        }),
        Err(Error::Scissor(_))
    ));
    assert!(matches!(
        oracle::run(&Input {
            normals: Some(&frame.normals),
            normals_unpack: [f32::NAN, -1.0],
            ..ok
        }),
        Err(Error::NormalDecode)
    ));
    assert!(matches!(converged(&ok, 0), Err(Error::Taps(0))));
    assert!(matches!(
        converged(
            &Input {
                projection: ortho,
                ..ok
            },
            16
        ),
        Err(Error::Projection(_))
    ));
}

#[test]
fn non_finite_depths_are_sky_not_panics() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let mut frame = render(cam, size, 1.0, crease);
    for (i, d) in frame.depth.iter_mut().enumerate() {
        match i % 7 {
            0 => *d = f32::NAN,
            3 => *d = f32::INFINITY,
            5 => *d = -4.0,
            _ => {}
        }
    }
    for p in Preset::builtin() {
        let out = oracle::run(&input(&frame, cam, &p)).unwrap();
        assert_eq!(out.output.size, size);
        let v = converged(&input(&frame, cam, &p), 16).unwrap();
        assert!(v.data.iter().all(|x| (0.0..=1.0).contains(x)));
    }
}

#[test]
fn supplied_normals_use_unpack_and_world_to_view() {
    // Normals stored as world-space with a 90° rotation about y and a custom encoding must give
    // the same result as plain view-space normals with the default encoding.
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    let p = preset("high");
    let mut plain = input(&frame, cam, &p);
    plain.normals = Some(&frame.normals);
    let want = oracle::run(&plain).unwrap();
    // World n_w = R⁻¹ n_v with R: x → z (columns: R·x̂ = ẑ, R·ŷ = ŷ, R·ẑ = −x̂).
    let cols = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]];
    let r = glam::Mat3::from_cols_array_2d(&cols);
    let encoded: Vec<[f32; 3]> = frame
        .normals
        .iter()
        .map(|e| {
            let n_view = Vec3::from_array(*e) * 2.0 - Vec3::ONE;
            let n_world = r.inverse() * n_view;
            (n_world * 0.25 + Vec3::splat(0.5)).to_array() // decode: 4·enc − 2
        })
        .collect();
    let got = oracle::run(&Input {
        normals: Some(&encoded),
        normals_unpack: [4.0, -2.0],
        normals_world_to_view: cols,
        ..plain
    })
    .unwrap();
    let diff = want
        .output
        .data
        .iter()
        .zip(&got.output.data)
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap();
    assert!(diff <= 1, "max byte difference {diff}");
}

#[test]
fn depth_linearisation_matches_spec_examples() {
    // Spec §3.2: n = 0.1, f = 100: d = 0.900901 → 1.0 (standard), d = 0.099099 → 1.0 (reversed),
    // LH and RH alike; infinite far: n / (1 − d) and n / d.
    let f32_ = DepthPrecision::F32;
    let cases = [
        (perspective_lh(1.0, 0.1, 100.0), 0.900901, 1.0),
        (perspective_rh(1.0, 0.1, 100.0), 0.900901, 1.0),
        (perspective_lh(1.0, 100.0, 0.1), 0.099099, 1.0),
        (perspective_rh(1.0, 100.0, 0.1), 0.099099, 1.0),
        (persp(1.0, 1.0, -0.1, 1.0), 0.75, 0.4),
        (persp(1.0, 0.0, 0.1, 1.0), 0.25, 0.4),
    ];
    for (i, (m, d, want)) in cases.into_iter().enumerate() {
        let z = oracle::view_depth(&m.to_cols_array_2d(), d, f32_).unwrap();
        assert!((z - want).abs() < 1e-4, "case {i}: {z}");
    }
    // Sky: the far clear value of an infinite projection, beyond-range and negative depths.
    let inf = persp(1.0, 1.0, -0.1, 1.0).to_cols_array_2d();
    assert_eq!(oracle::view_depth(&inf, 1.0, f32_).unwrap(), 1.0e15);
    assert_eq!(
        oracle::view_depth(&inf, 1.0 - 1e-7, DepthPrecision::F16).unwrap(),
        65504.0
    );
    assert_eq!(oracle::view_depth(&inf, 1.5, f32_).unwrap(), 1.0e15);
    assert_eq!(oracle::view_depth(&inf, f32::NAN, f32_).unwrap(), 1.0e15);
}

#[test]
fn constants_follow_spec_section_3() {
    let cam = Camera::lh(40, 20);
    let proj = oracle::Projection::from_columns(&cam.cols()).unwrap();
    assert!((proj.ty - (FOV * 0.5).tan()).abs() < 1e-6);
    assert!((proj.tx - 2.0 * (FOV * 0.5).tan()).abs() < 1e-6);
    let mut s = Settings {
        shadow_multiplier: 5.0,
        sharpness: 0.25,
        ..Settings::default()
    };
    let lowest = preset("lowest");
    let c = oracle::Constants::new(&lowest, &s, &proj, DepthPrecision::F16);
    assert!((c.effect_radius - 1.2 * 0.8).abs() < 1e-6);
    assert_eq!(c.shadow_strength, 10.0);
    assert_eq!(c.inv_sharpness, 0.75);
    assert_eq!(c.precision_offset_mod, 0.9992);
    // L_near = 1.2 · raw radius · 1.5 / ty.
    assert!((c.near_limit - 1.2 * 1.2 * 1.5 / proj.ty).abs() < 1e-5);
    assert!((c.radius_at(0.0) - 0.2 * c.effect_radius).abs() < 1e-6);
    assert!((c.radius_at(1e9) - c.effect_radius).abs() < 1e-6);
    assert_eq!(c.fade(10.0), 1.0);
    assert!((c.fade(175.0) - 0.5).abs() < 1e-6);
    assert_eq!(c.fade(400.0), 0.0);
    s.fade_out_from = 7.0;
    s.fade_out_to = 7.0;
    let c = oracle::Constants::new(&lowest, &s, &proj, DepthPrecision::F32);
    assert_eq!((c.fade(6.9), c.fade(7.0)), (1.0, 0.0));
    s.radius = 0.0;
    let c = oracle::Constants::new(&lowest, &s, &proj, DepthPrecision::F32);
    assert!(c.effect_radius > 0.0 && c.near_limit > 0.0 && c.radius_at(3.0) > 0.0);
}

#[test]
fn strength_power_and_fade_settings_act() {
    let size = [32, 32];
    let cam = Camera::lh(size[0], size[1]);
    let frame = render(cam, size, 1.0, crease);
    for name in ["low", "high", "highest"] {
        let p = preset(name);
        let base = oracle::run(&input(&frame, cam, &p)).unwrap();
        assert!(base.output.data.iter().any(|&v| v < 235), "{name}");
        let run = |s: Settings| {
            oracle::run(&Input {
                settings: &s,
                ..input(&frame, cam, &p)
            })
            .unwrap()
            .output
        };
        let all_white = |o: Plane<u8>| o.data.iter().all(|&v| v == 255);
        let with = |f: &dyn Fn(&mut Settings)| {
            let mut s = p.settings;
            f(&mut s);
            s
        };
        assert!(
            all_white(run(with(&|s| s.shadow_multiplier = 0.0))),
            "{name}"
        );
        assert!(all_white(run(with(&|s| s.shadow_power = 0.0))), "{name}");
        // Everything is nearer than 6: a fade ending at 1 removes all AO, one at 1000 none.
        let faded = with(&|s| {
            s.fade_out_from = 0.5;
            s.fade_out_to = 1.0
        });
        assert!(all_white(run(faded)), "{name}");
        let step = with(&|s| {
            s.fade_out_from = 1000.0;
            s.fade_out_to = 1000.0
        });
        assert_eq!(run(step), base.output, "{name}");
        // A radius of 0 is legal and gives no occlusion (and no NaN).
        assert!(all_white(run(with(&|s| s.radius = 0.0))), "{name}");
    }
}
