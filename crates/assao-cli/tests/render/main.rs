//! `assao render`, `assao run` and `assao sheet` end to end, on the GPU (lavapipe in CI) and
//! with `--cpu`; user-input errors name the file or option.
//!
//! The user-input errors are in `errors.rs`; interrupted and unwritable outputs and inputs
//! that are not regular files in `outputs.rs`.

#[path = "../common/mod.rs"]
mod common;
mod errors;
mod outputs;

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
