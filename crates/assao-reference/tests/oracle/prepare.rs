//! Prepare-depths, normals, edges and the depth MIPs on analytic depth buffers.

use super::*;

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
