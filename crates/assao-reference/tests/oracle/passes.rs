//! Generate, the importance map, the blur schedule, scissors and the converged estimator.

use super::*;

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
