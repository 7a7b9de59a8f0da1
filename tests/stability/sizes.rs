//! Cases: sizes (`docs/stability.md`).

use super::*;

/// Every size with `ball_on_floor` (GPU = oracle) and a camera-facing plane (also exactly
/// unoccluded), each in two depth conventions, cycling through all eight.
fn sizes_case(name: &str, sizes: &[[u32; 2]]) {
    case(
        name,
        ALL,
        BOTH,
        |p, s| {
            let mut out = Vec::new();
            for (k, &size) in sizes.iter().enumerate() {
                for c in [(3 * k) % 8, (3 * k + 7) % 8] {
                    let c = DepthConvention::ALL[c];
                    out.push(scene_input(&builtin("ball_on_floor"), size, c, p, s));
                    out.push(scene_input(
                        &parse("facing_plane", FACING_PLANE),
                        size,
                        c,
                        p,
                        s,
                    ));
                }
            }
            out
        },
        |input, out, _, f| {
            if input.variant.starts_with("facing_plane") {
                every_pixel_unoccluded("flat plane", input, out, f);
            }
        },
    );
}

#[test]
fn size_1x1() {
    sizes_case("size_1x1", &[[1, 1]]);
}

#[test]
fn size_2x2() {
    sizes_case("size_2x2", &[[2, 2]]);
}

#[test]
fn size_3x3() {
    sizes_case("size_3x3", &[[3, 3]]);
}

#[test]
fn size_1xn() {
    sizes_case("size_1xn", &[[1, 2], [1, 17], [1, 64]]);
}

#[test]
fn size_nx1() {
    sizes_case("size_nx1", &[[2, 1], [17, 1], [64, 1]]);
}

#[test]
fn odd_sizes() {
    // Odd W/H: the last slice column/row maps beyond the edge (spec §8 item 7), odd MIP sizes.
    sizes_case("odd_sizes", &[[7, 5], [13, 9], [33, 19], [5, 63]]);
}

#[test]
fn size_not_divisible_by_4() {
    // Even sizes with an odd half size (spec §8 item 8: Godot's centre-line artefacts).
    sizes_case(
        "size_not_divisible_by_4",
        &[[22, 18], [30, 26], [62, 38], [6, 10]],
    );
}

#[test]
fn depth_texture_larger_than_viewport() {
    // The viewport is the top-left part of a larger depth and normal texture whose other texels
    // hold junk (NaN and near-plane depths, normals pointing anywhere). Spec §8 item 9: nothing
    // outside the viewport may be read, so the AO equals that of an exact-size texture, bit for
    // bit on each side.
    let (viewport, texture) = ([40u32, 30u32], [53u32, 41u32]);
    case(
        "depth_texture_larger_than_viewport",
        ALL,
        BOTH,
        |p, s| {
            let scene = builtin("ball_on_floor");
            let inside = |x: u32, y: u32| x < viewport[0] && y < viewport[1];
            let at = |x: u32, y: u32| (y * viewport[0] + x) as usize;
            [LH, rh_reversed_infinite()]
                .into_iter()
                .flat_map(|c| {
                    let exact = scene_input(&scene, viewport, c, p, s);
                    let mut big = exact.clone();
                    big.depth_size = texture;
                    big.depth = (0..texture[0] * texture[1])
                        .map(|i| {
                            let (x, y) = (i % texture[0], i / texture[0]);
                            if inside(x, y) {
                                exact.depth[at(x, y)]
                            } else if (x + y) % 2 == 0 {
                                f32::NAN
                            } else {
                                1.0 - c.clear_depth() // the near plane
                            }
                        })
                        .collect();
                    if let Some(Supplied::Bytes { rgb, world_to_view }) = &exact.normals {
                        let rgb = (0..texture[0] * texture[1])
                            .map(|i| {
                                let (x, y) = (i % texture[0], i / texture[0]);
                                if inside(x, y) {
                                    rgb[at(x, y)]
                                } else {
                                    [(x * 37) as u8, (y * 91) as u8, 255]
                                }
                            })
                            .collect();
                        big.normals = Some(Supplied::Bytes {
                            rgb,
                            world_to_view: *world_to_view,
                        });
                    }
                    big.variant = format!("{} in {}x{}", exact.variant, texture[0], texture[1]);
                    [exact, big]
                })
                .collect()
        },
        |input, out, prev, f| {
            if input.depth_size == input.viewport {
                return;
            }
            let (_, exact) = prev.expect("the exact-size input runs first");
            for (side, big, small) in [
                ("gpu", &out.gpu_output, &exact.gpu_output),
                ("oracle", &out.cpu.output.data, &exact.cpu.output.data),
            ] {
                let n = big.iter().zip(small).filter(|(a, b)| a != b).count();
                if n > 0 {
                    f.push(format!(
                        "{side} output differs from the exact-size texture's at {n} pixels"
                    ));
                }
            }
        },
    );
}
