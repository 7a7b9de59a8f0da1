//! `assao render`, `assao run` and `assao sheet` end to end, on the GPU (lavapipe in CI) and
//! with `--cpu`; user-input errors name the file or option.

mod common;

use common::{assao, fails, ok, text};
use std::path::Path;

fn grey(path: &Path) -> image::GrayImage {
    image::open(path).unwrap().to_luma8()
}

/// Renders `scene` with `preset` at `size` on the GPU and with `--cpu`, checks that 99.9 % of
/// the pixels agree within 1 (the tolerance of tests/gpu_vs_cpu.rs for the final output), and
/// returns the GPU image.
fn render_on_gpu_and_cpu(
    dir: &Path,
    scene: &str,
    preset: &str,
    size: [u32; 2],
) -> image::GrayImage {
    let (gpu, cpu) = (dir.join("gpu.png"), dir.join("cpu.png"));
    let size_arg = format!("{}x{}", size[0], size[1]);
    let args = [
        "render", "--scene", scene, "--preset", preset, "--size", &size_arg,
    ];
    ok(&assao(
        &[&args[..], &["--out", gpu.to_str().unwrap()]].concat(),
    ));
    ok(&assao(
        &[&args[..], &["--cpu", "--out", cpu.to_str().unwrap()]].concat(),
    ));
    let (g, c) = (grey(&gpu), grey(&cpu));
    assert_eq!(g.dimensions(), (size[0], size[1]));
    let close = g
        .pixels()
        .zip(c.pixels())
        .filter(|(a, b)| a.0[0].abs_diff(b.0[0]) <= 1)
        .count();
    let pixels = (size[0] * size[1]) as usize;
    assert!(close * 1000 >= 999 * pixels, "{close} of {pixels} within 1");
    g
}

#[test]
fn render_on_gpu_and_cpu_agree() {
    let dir = tempfile::tempdir().unwrap();
    let g = render_on_gpu_and_cpu(dir.path(), "ball_on_floor", "medium", [96, 54]);
    assert!(
        g.pixels().any(|p| p.0[0] < 200),
        "the ball's contact shadow is visible"
    );
}

#[test]
fn sizes_past_wgpus_default_texture_limit_render_where_the_adapter_allows() {
    // wgpu's default limits stop at 8192 a side; the tool asks for the adapter's (up to the
    // effect's 16384), as lavapipe allows.
    let dir = tempfile::tempdir().unwrap();
    let g = render_on_gpu_and_cpu(dir.path(), "ball_on_floor", "low", [8193, 2]);
    assert_eq!(g.dimensions(), (8193, 2));
}

#[test]
fn a_custom_preset_renders_on_the_gpu_as_on_the_cpu() {
    // Its modules are not embedded: the tool renders and validates them itself.
    let dir = tempfile::tempdir().unwrap();
    let preset = dir.path().join("nomips.ron");
    std::fs::write(&preset, r#"(base: "high", features: (depth_mips: false))"#).unwrap();
    render_on_gpu_and_cpu(dir.path(), "pillars", preset.to_str().unwrap(), [80, 45]);
}

#[test]
fn run_reads_exr_and_16_bit_png_depth() {
    let dir = tempfile::tempdir().unwrap();
    // A floor-and-ball frame from the scene module, written as an engine would dump it.
    let scene = assao_reference::scene::Scene::builtin_named("ball_on_floor").unwrap();
    let (w, h) = (80u32, 48u32);
    let conv = assao_reference::scene::DepthConvention::default();
    let render = scene.render([w, h], conv);
    let exr = dir.path().join("depth.exr");
    let rgb: Vec<f32> = render
        .device_depth
        .iter()
        .flat_map(|&d| [d, d, d])
        .collect();
    image::Rgb32FImage::from_raw(w, h, rgb)
        .unwrap()
        .save(&exr)
        .unwrap();
    let png = dir.path().join("depth16.png");
    let levels: Vec<u16> = render
        .device_depth
        .iter()
        .map(|&d| (d * 65535.0).round() as u16)
        .collect();
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(w, h, levels)
        .unwrap()
        .save(&png)
        .unwrap();
    let fov = scene.camera.fov_y_degrees.to_string();
    let near = scene.camera.near.to_string();
    let far = scene.camera.far_plane().to_string();
    let projection = ["--fov-y", &fov, "--near", &near, "--far", &far];
    let out_exr = dir.path().join("ao_exr.png");
    let out_png = dir.path().join("ao_png.png");
    let out_scene = dir.path().join("ao_scene.png");
    let said = ok(&assao(
        &[
            &["run", "--depth", exr.to_str().unwrap(), "--preset", "high"][..],
            &projection,
            &["--out", out_exr.to_str().unwrap()],
        ]
        .concat(),
    ));
    assert!(!said.contains("warning"), "{said}");
    ok(&assao(
        &[
            &["run", "--depth", png.to_str().unwrap(), "--preset", "high"][..],
            &projection,
            &["--out", out_png.to_str().unwrap()],
        ]
        .concat(),
    ));
    ok(&assao(&[
        "render",
        "--scene",
        "ball_on_floor",
        "--preset",
        "high",
        "--size",
        "80x48",
        "--normals",
        "reconstructed",
        "--out",
        out_scene.to_str().unwrap(),
    ]));
    // EXR holds the exact floats: the same AO as rendering the scene directly (the CLI's
    // projection is glam's f32 matrix, the scene's the f64 one rounded: a step at most).
    let (a, s) = (grey(&out_exr), grey(&out_scene));
    let far_off = a
        .pixels()
        .zip(s.pixels())
        .filter(|(x, y)| x.0[0].abs_diff(y.0[0]) > 2)
        .count();
    assert!(
        far_off * 100 <= (w * h) as usize,
        "{far_off} pixels differ by more than 2"
    );
    // 16 bits of device depth are coarse near the far plane but the image is still AO.
    let b = grey(&out_png);
    assert!(b.pixels().any(|p| p.0[0] < 200));

    // A one-channel EXR (as engines dump depth: here `Z`) holds the same floats as the RGB one:
    // the same AO, byte for byte. A two-channel one without R, Y, Z or D is refused by name.
    use exr::prelude::{
        AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes,
        WritableImage as _,
    };
    let write_exr = |path: &std::path::Path, names: &[&str]| {
        let list = names
            .iter()
            .map(|&n| AnyChannel::new(n, FlatSamples::F32(render.device_depth.clone())))
            .collect();
        let layer = Layer::new(
            (w as usize, h as usize),
            LayerAttributes::default(),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(list),
        );
        Image::from_layer(layer).write().to_file(path).unwrap();
    };
    let z_only = dir.path().join("depth_z.exr");
    write_exr(&z_only, &["Z"]);
    let out_z = dir.path().join("ao_z.png");
    ok(&assao(
        &[
            &[
                "run",
                "--depth",
                z_only.to_str().unwrap(),
                "--preset",
                "high",
            ][..],
            &projection,
            &["--out", out_z.to_str().unwrap()],
        ]
        .concat(),
    ));
    assert_eq!(grey(&out_z), grey(&out_exr));
    // NaN, +inf and negative depth: the frame renders, with one warning for NaN and one for
    // the values outside [0, 1], each naming the first pixel.
    let odd = dir.path().join("depth_odd.exr");
    let mut values = render.device_depth.clone();
    values[1] = f32::NAN;
    values[3] = f32::INFINITY;
    values[2 * w as usize + 5] = -1.0;
    image::Rgb32FImage::from_raw(w, h, values.iter().flat_map(|&d| [d, d, d]).collect())
        .unwrap()
        .save(&odd)
        .unwrap();
    let said = ok(&assao(
        &[
            &["run", "--depth", odd.to_str().unwrap(), "--preset", "high"][..],
            &projection,
            &["--out", dir.path().join("ao_odd.png").to_str().unwrap()],
        ]
        .concat(),
    ));
    assert!(
        said.contains("depth_odd.exr: NaN depth at pixel (1, 0); treated as sky"),
        "{said}"
    );
    assert!(
        said.contains("depth_odd.exr: depth inf at pixel (3, 0) (2 pixels outside [0, 1])"),
        "{said}"
    );
    // Non-finite normals: one warning naming the first pixel and the count.
    let odd_normals = dir.path().join("normals_odd.exr");
    let mut n: Vec<f32> = vec![0.5; (w * h * 3) as usize];
    n[3 * 7] = f32::NAN;
    n[3 * 9 + 2] = f32::NEG_INFINITY;
    image::Rgb32FImage::from_raw(w, h, n)
        .unwrap()
        .save(&odd_normals)
        .unwrap();
    let said = ok(&assao(
        &[
            &["run", "--depth", odd.to_str().unwrap(), "--normals"][..],
            &[odd_normals.to_str().unwrap(), "--preset", "high"],
            &projection,
            &["--out", dir.path().join("ao_odd_n.png").to_str().unwrap()],
        ]
        .concat(),
    ));
    assert!(
        said.contains(
            "normals_odd.exr: normal [NaN, 0.5, 0.5] at pixel (7, 0) is not finite (2 pixels)"
        ),
        "{said}"
    );
    let two = dir.path().join("depth_uv.exr");
    write_exr(&two, &["U", "V"]);
    fails(
        &assao(
            &[
                &["run", "--depth", two.to_str().unwrap(), "--preset", "high"][..],
                &projection,
                &["--out", dir.path().join("no.png").to_str().unwrap()],
            ]
            .concat(),
        ),
        "depth_uv.exr: depth is read from the EXR channel R, Y, Z or D, or from its only channel; it has U, V",
    );
}

#[test]
fn sheet_has_a_tile_per_scene_and_preset() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sheet.png");
    let log = ok(&assao(&[
        "sheet",
        "--size",
        "48x32",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(log.contains("rows = scenes"), "{log}");
    let img = grey(&out);
    let scenes = assao_reference::scene::Scene::builtin().len() as u32;
    // 5 presets × 48 px + 6 gutters of 2 px.
    assert_eq!(
        img.dimensions(),
        (5 * 48 + 6 * 2, scenes * 32 + (scenes + 1) * 2)
    );
}

#[test]
fn user_errors_name_their_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = out.to_str().unwrap();
    fails(
        &assao(&["render", "--scene", "nope", "--out", o]),
        "built-in scene",
    );
    fails(
        &assao(&["render", "--scene", "sky", "--size", "0x5", "--out", o]),
        "--size 0x5",
    );
    // Each size option is named as given, and the converged taps are checked up front.
    fails(
        &assao(&["bench", "--quick", "--sizes", "64x36,0x0", "--out", o]),
        "--sizes 0x0",
    );
    fails(
        &assao(&["bench", "--quick", "--error-size", "1x0", "--out", o]),
        "--error-size 1x0",
    );
    fails(
        &assao(&["bench", "--quick", "--taps", "0", "--out", o]),
        "0 is not in 1..=65536",
    );
    // References too large for the memory are refused before any work (16384² of the seven
    // built-in scenes, five presets, their variant and five calibrated ones: 15 presets,
    // about 412 GiB at 1648 bytes a pixel).
    fails(
        &assao(&[
            "bench",
            "--errors-only",
            "--error-size",
            "16384x16384",
            "--out",
            o,
        ]),
        "--error-size 16384x16384: needs about 412.1 GiB",
    );
    fails(
        &assao(&["render", "--scene", "sky", "--preset", "ultra", "--out", o]),
        "--preset ultra",
    );
    fails(
        &assao(&["render", "--scene", "sky", "--set", "radius=-1", "--out", o]),
        "radius",
    );
    fails(
        &assao(&["render", "--scene", "sky", "--set", "colour=1", "--out", o]),
        "unknown setting `colour`",
    );
    // Depth of fewer than 16 bits is refused, named by what the file holds: an 8-bit PNG, and
    // a 1-bit one (which `image` decodes to 8 bits; 8x2 greyscale, written byte by byte since
    // no encoder here writes 1-bit PNGs).
    let l8 = dir.path().join("depth8.png");
    image::GrayImage::from_pixel(8, 2, image::Luma([128]))
        .save(&l8)
        .unwrap();
    let l1 = dir.path().join("depth1.png");
    #[rustfmt::skip]
    std::fs::write(&l1, [
        0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44,
        0x52, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x02, 0x01, 0x00, 0x00, 0x00, 0x00, 0x4d,
        0xef, 0xa0, 0x40, 0x00, 0x00, 0x00, 0x0c, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x58,
        0xc5, 0xb0, 0x0a, 0x00, 0x02, 0xac, 0x01, 0x55, 0x83, 0x74, 0xf3, 0xab, 0x00, 0x00, 0x00,
        0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82,
    ]).unwrap();
    for (file, what) in [
        (&l8, "this has 8 bits per channel (L8 decoded), too coarse"),
        (&l1, "this has 1 bit per channel (L8 decoded), too coarse"),
    ] {
        fails(
            &assao(&["run", "--depth", file.to_str().unwrap(), "--out", o]),
            what,
        );
    }
    // Text that is not UTF-8 is named by line and column; a byte-order mark is skipped.
    let latin1 = dir.path().join("latin1.ron");
    std::fs::write(&latin1, b"(\n  base: \"h\xe9\",\n)").unwrap();
    fails(
        &assao(&[
            "render",
            "--scene",
            "sky",
            "--preset",
            latin1.to_str().unwrap(),
            "--out",
            o,
        ]),
        "latin1.ron: not UTF-8 text: line 2, column 11 (byte 12)",
    );
    let bom_scene = dir.path().join("bom.ron");
    std::fs::write(
        &bom_scene,
        "\u{feff}(name: \"bom\", camera: (position: (0, 1, 5), look_at: (0, 0, 0), fov_y_degrees: 60, near: 0.1), primitives: [Plane(point: (0, 0, 0), normal: (0, 1, 0))])",
    )
    .unwrap();
    let bom_out = tempfile::tempdir().unwrap();
    let bom_png = bom_out.path().join("bom.png");
    ok(&assao(&[
        "render",
        "--scene",
        bom_scene.to_str().unwrap(),
        "--size",
        "16x9",
        "--cpu",
        "--out",
        bom_png.to_str().unwrap(),
    ]));
    let bad_scene = dir.path().join("bad.ron");
    std::fs::write(&bad_scene, "(name: \"bad\", camera: (position: (0, 1, 5), look_at: (0, 0, 0), fov_y_degrees: 60, near: -1), primitives: [])").unwrap();
    fails(
        &assao(&["render", "--scene", bad_scene.to_str().unwrap(), "--out", o]),
        "bad.ron:1",
    );
    let eight = dir.path().join("depth8.png");
    image::GrayImage::from_pixel(8, 8, image::Luma([200]))
        .save(&eight)
        .unwrap();
    fails(
        &assao(&[
            "run",
            "--depth",
            eight.to_str().unwrap(),
            "--fov-y",
            "60",
            "--near",
            "0.1",
            "--out",
            o,
        ]),
        "16-bit",
    );
    fails(
        &assao(&[
            "run",
            "--depth",
            "missing.exr",
            "--fov-y",
            "60",
            "--near",
            "0.1",
            "--out",
            o,
        ]),
        "missing.exr",
    );
    // A damaged PNG: the decoder's message once, not once more from its source.
    let damaged = dir.path().join("damaged.png");
    std::fs::write(&damaged, b"\x89PNG\r\n\x1a\nnot a chunk at all").unwrap();
    let out_damaged = assao(&[
        "run",
        "--depth",
        damaged.to_str().unwrap(),
        "--fov-y",
        "60",
        "--near",
        "0.1",
        "--out",
        o,
    ]);
    fails(
        &out_damaged,
        "damaged.png: not a readable EXR or PNG image: ",
    );
    let said = text(&out_damaged);
    assert_eq!(said.matches("IHDR").count(), 1, "{said}");
    let exr = dir.path().join("d.exr");
    image::Rgb32FImage::from_pixel(8, 8, image::Rgb([0.5, 0.5, 0.5]))
        .save(&exr)
        .unwrap();
    fails(
        &assao(&["run", "--depth", exr.to_str().unwrap(), "--out", o]),
        "--fov-y",
    );
    fails(
        &assao(&[
            "run",
            "--depth",
            exr.to_str().unwrap(),
            "--matrix",
            "1,0,0",
            "--out",
            o,
        ]),
        "16 numbers",
    );
    fails(
        &assao(&[
            "run",
            "--depth",
            exr.to_str().unwrap(),
            "--fov-y",
            "200",
            "--near",
            "0.1",
            "--out",
            o,
        ]),
        "(0, 180)",
    );
    let run = |extra: &[&str]| {
        let base = ["run", "--depth", exr.to_str().unwrap(), "--out", o];
        assao(&[&base[..], extra].concat())
    };
    let fov = ["--fov-y", "60", "--near", "0.1"];
    fails(
        &run(&["--matrix", "1,0,0,0,0,1,0,0,0,0,1,-0.1,0,0,1,nan"]),
        "--matrix: the projection matrix has a non-finite element",
    );
    fails(
        &run(&[&fov[..], &["--normals-unpack", "nan,0"]].concat()),
        "--normals-unpack nan,0",
    );
    fails(
        &run(&[&fov[..], &["--normals-unpack", "0,0.5"]].concat()),
        "--normals-unpack 0,0.5: MUL 0",
    );
    fails(
        &run(&[&fov[..], &["--scissor=-5,0,4,4"]].concat()),
        "--scissor -5,0,4,4",
    );
    fails(
        &run(&[&fov[..], &["--scissor", "6,0,2,4"]].concat()),
        "left > right",
    );
    fails(
        &run(&[&fov[..], &["--set", "blur_pass_count=2.5"]].concat()),
        "whole number",
    );
    fails(
        &run(&[&fov[..], &["--set", "blur_pass_count=1e12"]].concat()),
        "1e12 is outside its valid range [0, 6]",
    );
    let report = dir.path().join("report");
    let r = report.to_str().unwrap();
    let bench = |extra: &[&str]| {
        let base = [
            "bench",
            "--errors-only",
            "--error-size",
            "32x18",
            "--out",
            r,
        ];
        assao(&[&base[..], extra].concat())
    };
    fails(&bench(&["--border", "9"]), "--border 9: leaves no pixel");
    fails(&bench(&["--settle-seconds=-1"]), "--settle-seconds -1");
    fails(
        &bench(&["--presets", "lowest,ultra"]),
        "--presets ultra: not a built-in preset (valid: lowest, low, medium, high, highest)",
    );
    fails(&bench(&["--rays", "0"]), "--rays");
    assert!(!report.exists());
    assert!(!out.exists(), "nothing written on failure");
    // An existing directory as the output, and a path without a file name: refused before
    // anything is written or created.
    let outdir = dir.path().join("outdir");
    std::fs::create_dir(&outdir).unwrap();
    let unnamed = dir.path().join("made").join("..");
    for (target, message) in [(&outdir, "is a directory"), (&unnamed, "not a file name")] {
        let base = [
            "run",
            "--depth",
            exr.to_str().unwrap(),
            "--out",
            target.to_str().unwrap(),
        ];
        fails(&assao(&[&base[..], &fov[..]].concat()), message);
    }
    assert_eq!(std::fs::read_dir(&outdir).unwrap().count(), 0);
    let wide = dir.path().join("wide.png");
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_pixel(16385, 1, image::Luma([30000]))
        .save(&wide)
        .unwrap();
    for engine in [&[][..], &["--cpu"][..]] {
        let base = ["run", "--depth", wide.to_str().unwrap(), "--out", o];
        fails(
            &assao(&[&base[..], &fov[..], engine].concat()),
            "wide.png: the depth is 16385x1",
        );
    }
    assert!(!dir.path().join("made").exists());
}

#[test]
fn bench_writes_table_csv_and_plot_naming_the_adapter() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let cache = dir.path().join("cache");
    let args = [
        "bench",
        "--quick",
        "--sizes",
        "48x32",
        "--frames",
        "3",
        "--warmup",
        "1",
        "--error-size",
        "32x18",
        "--rays",
        "16",
        "--taps",
        "16",
        "--border",
        "2",
        "--scenes",
        "ball_on_floor",
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    ok(&assao(&args));
    let md = std::fs::read_to_string(out.join("bench.md")).unwrap();
    let csv = std::fs::read_to_string(out.join("bench.csv")).unwrap();
    let svg = std::fs::read_to_string(out.join("bench.svg")).unwrap();
    assert!(
        md.contains("Adapter: **") && csv.starts_with("# adapter: ") && svg.contains("on "),
        "adapter named"
    );
    // 5 presets × 2 normal sources × f32 and f16 depth storage (lavapipe has r16float storage),
    // each preset's variant offskip and its calibration (presets/calibrated) × 2 normal
    // sources at f32, one size: 40 data rows after the two comments (adapter, measured limits)
    // and the header.
    assert_eq!(csv.lines().count(), 43, "{csv}");
    assert_eq!(csv.matches(",f16,").count(), 10, "{csv}");
    for name in ["high+offskip,", "high+calibrated,"] {
        assert_eq!(csv.matches(name).count(), 2, "{name} {csv}");
    }
    assert!(md.contains("## The image border"), "{md}");
    assert!(csv
        .lines()
        .nth(1)
        .unwrap()
        .starts_with("# limits: r32float "));
    let header: Vec<&str> = csv.lines().nth(2).unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for line in csv.lines().skip(3) {
        let fields: Vec<&str> = line.split(',').collect();
        let num = |name: &str| -> f64 { fields[col(name)].parse().unwrap() };
        assert!(num("gpu_ms_median") > 0.0, "{line}");
        assert!((0.0..=1.0).contains(&num("rmse_vs_converged")), "{line}");
        // The cost model: every frame fetches and moves bytes, so its bound is positive.
        assert!(
            num("fetches_per_px") > 1.0 && num("bytes_per_px") > 1.0,
            "{line}"
        );
        // A ratio, or the reason it is not trusted (a time below 0.9x its bound), never both.
        let untrusted = fields[col("bound_not_trusted")];
        assert!(num("bound_ms") > 0.0, "{line}");
        if untrusted.is_empty() {
            assert!(num("ratio_to_bound") >= 0.9, "{line}");
        } else {
            assert!(fields[col("ratio_to_bound")].is_empty(), "{line}");
            assert!(
                untrusted.contains("its bound") || untrusted.contains("never agreed"),
                "{line}"
            );
        }
        assert!(
            fields[col("pass_bounds_ms")].contains("generate="),
            "{line}"
        );
    }
    assert!(
        md.contains("## Limits of this GPU") && md.contains("× bound"),
        "{md}"
    );
    // The store rate of every format a pass writes (lavapipe stores r16float too).
    let limits = csv.lines().nth(1).unwrap();
    for format in ["r32float", "r16float", "rgba8unorm", "rgba16float"] {
        assert!(limits.contains(&format!(", {format} stores ")), "{limits}");
        assert!(md.contains(&format!("| {format} stores | ")), "{md}");
    }
    // The first per-pass profile (Lowest, supplied normals): the apply (with the blur fused
    // into it) stores each full-resolution pixel once, the other passes write half-resolution
    // slices (less than one store a pixel).
    let profile: Vec<Vec<&str>> = md
        .lines()
        .skip_while(|l| !l.starts_with("| pass | GPU ms (median) |"))
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    let stores = profile[0].iter().position(|h| *h == "stores / px").unwrap();
    assert!(profile.len() > 3, "{md}");
    for row in &profile[2..] {
        let n: f64 = row[stores].parse().unwrap();
        if row[1].contains("apply") {
            assert_eq!(n, 1.0, "{row:?}");
        } else {
            assert!(n > 0.0 && n < 1.0, "{row:?}");
        }
    }
    assert!(svg.contains("<polyline"), "Pareto front drawn");
    // The references are cached: a second run reads them instead of ray tracing again.
    let files = std::fs::read_dir(&cache).unwrap().count();
    assert!(files >= 2, "{files} cache files");
    let second = ok(&assao(&args));
    assert!(!second.contains("ray tracing"), "{second}");
}

#[cfg(unix)]
#[test]
fn an_interrupted_render_exits_130_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.png");
    // About 12 s of CPU reference work: the interrupt comes long before it ends.
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_assao"))
        .current_dir(common::repo())
        .args([
            "render",
            "--scene",
            "clutter",
            "--size",
            "2048x2048",
            "--cpu",
        ])
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let done = child.wait_with_output().unwrap();
    let said = common::text(&done);
    assert_eq!(done.status.code(), Some(130), "{said}");
    assert!(said.contains("interrupted"), "{said}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[cfg(target_os = "linux")]
#[test]
fn an_image_write_cut_short_fails_and_leaves_nothing() {
    // A file-size limit of 1 KiB (SIGXFSZ ignored, so the write fails with EFBIG) stands in
    // for a full disk: the PNG (about 1.8 KB) cannot be written whole. The command must fail
    // and leave neither the image nor its temporary (image's own buffered file writer once
    // lost that error and left 1024 bytes under the name with exit 0).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ao.png");
    let done = std::process::Command::new("bash")
        .current_dir(common::repo())
        .arg("-c")
        .arg(r#"trap '' XFSZ; ulimit -f 1; exec "$0" "$@""#)
        .arg(env!("CARGO_BIN_EXE_assao"))
        .args([
            "render", "--scene", "pillars", "--size", "128x72", "--cpu", "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let said = common::text(&done);
    assert_eq!(done.status.code(), Some(1), "{said}");
    assert!(said.contains("File too large"), "{said}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn an_output_the_tool_cannot_write_is_refused_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("plain");
    std::fs::write(&file, "x").unwrap();
    let cases = [
        (dir.path().join("ao.jpg"), "an image output is PNG"),
        (dir.path().join("ao"), "an image output is PNG"),
        (file.join("ao.png"), "plain is a file, not a directory"),
        (dir.path().to_owned(), "is a directory"),
    ];
    for (out, needle) in cases {
        let o = out.to_str().unwrap();
        for args in [
            &[
                "render", "--scene", "pillars", "--size", "64x36", "--out", o,
            ][..],
            &["sheet", "--size", "16x9", "--out", o][..],
        ] {
            let done = assao(args);
            let said = common::text(&done);
            assert_eq!(done.status.code(), Some(1), "{args:?}: {said}");
            assert!(said.contains(needle), "{args:?}: {said}");
            // Refused before the engine opened.
            assert!(!said.contains("GPU:"), "{args:?}: {said}");
        }
    }
    // Output directories: a file there is refused before any work too.
    let f = file.to_str().unwrap();
    for (args, needle) in [
        (&["bench", "--quick", "--out", f][..], "--out "),
        (
            &["bench", "--quick", "--cache", f, "--out", "unused"][..],
            "--cache ",
        ),
        (&["diff", "old", "new", "--images", f][..], "--images "),
    ] {
        let said = common::text(&assao(args));
        assert!(
            said.contains(&format!("{needle}{f}: is a file, not a directory")),
            "{args:?}: {said}"
        );
        assert!(!said.contains("GPU:"), "{args:?}: {said}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[cfg(unix)]
#[test]
fn inputs_that_are_not_regular_files_are_refused_not_waited_on() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("depth.exr");
    common::mkfifo(&fifo);
    let out = dir.path().join("ao.png");
    let (f, o) = (fifo.to_str().unwrap(), out.to_str().unwrap());
    // Under `timeout`: a read of the FIFO would wait for a writer for ever.
    let limited = common::assao_within_a_minute;
    let run = limited(&[
        "run", "--depth", f, "--fov-y", "60", "--near", "0.1", "--out", o,
    ]);
    fails(&run, "depth.exr: cannot read: not a regular file");
    let depth = dir.path().join("d.png");
    image::ImageBuffer::<image::Luma<u16>, _>::from_pixel(8, 8, image::Luma([30000]))
        .save(&depth)
        .unwrap();
    let d = depth.to_str().unwrap();
    let normals = limited(&[
        "run",
        "--depth",
        d,
        "--normals",
        f,
        "--fov-y",
        "60",
        "--near",
        "0.1",
        "--out",
        o,
    ]);
    fails(&normals, "depth.exr: cannot read: not a regular file");
    let scene = limited(&["render", "--scene", f, "--out", o]);
    fails(&scene, "not a regular file and not a built-in scene");
    assert!(!out.exists());
}

/// Run outside the scripts (no `XDG_RUNTIME_DIR`, as in a plain shell or a container), a
/// command that succeeds prints no line that looks like an error: Mesa's device-select layer
/// would otherwise print libwayland's "error: XDG_RUNTIME_DIR is invalid" twice.
#[test]
fn a_successful_render_outside_a_desktop_session_prints_no_error() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("ao.png");
    for runtime_dir in [None, Some("/nonexistent-runtime-dir")] {
        let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_assao"));
        command
            .current_dir(common::repo())
            .args(["render", "--scene", "clutter", "--size", "48x32", "--out"])
            .arg(&out_path)
            .env_remove("NODEVICE_SELECT");
        match runtime_dir {
            None => command.env_remove("XDG_RUNTIME_DIR"),
            Some(d) => command.env("XDG_RUNTIME_DIR", d),
        };
        let out = command.output().expect("run assao");
        let t = ok(&out);
        let noisy: Vec<&str> = t
            .lines()
            .filter(|l| l.to_lowercase().contains("error"))
            .collect();
        assert!(noisy.is_empty(), "{runtime_dir:?}: {t}");
        assert!(out_path.exists());
    }
}
