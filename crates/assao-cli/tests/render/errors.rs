//! User-input errors of `render`, `run` and `sheet`: each names the file, option or
//! setting, and nothing is written.

use super::*;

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
            // Refused from the header, before its pixels are decoded (as an EXR's).
            "wide.png: the image is 16385x1: viewport 16385x1 is outside the supported range",
        );
    }
    assert!(!dir.path().join("made").exists());
}
