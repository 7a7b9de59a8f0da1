//! `assao build --manifest FILE`: prints the counts and what it left out and why, records it in
//! the bundle manifest, refuses a malformed manifest with file, line and field; a build without
//! `--manifest` has no `engine` entry.

mod common;

use common::{assao, text};

#[test]
fn a_manifest_build_prints_and_records_what_it_left_out() {
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("webgl2");
    let out = assao(&[
        "build",
        "--manifest",
        "manifests/webgl2.ron",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let printed = text(&out);
    assert!(out.status.success(), "{printed}");
    for want in [
        "engine manifest manifests/webgl2.ron: 1 presets x 1 normal sources (reconstructed) x 1 depth precisions (f32) = 1 permutations",
        "9 modules (of 2903 valid keys, compute and fragment), 3 targets (wgsl, glsl-es-300-vertex, glsl-es-300-fragment) of 12, 22 files",
        "left out:",
        "target hlsl-sm50: serves D3D11, which the manifest does not list",
        "depth precision f16: `capabilities.r16float_storage` is false",
        "recorded, selecting nothing:",
        "(1 presets, 9 modules, 22 files)",
    ] {
        assert!(printed.contains(want), "missing `{want}` in\n{printed}");
    }
    let manifest = std::fs::read_to_string(out_dir.join("manifest.ron")).unwrap();
    assert!(manifest.contains("engine: Some("), "{manifest}");
    assert!(manifest.contains("manifest: \"webgl2.ron\""));
    assert!(manifest.contains("what: \"target spirv\""));
    let modules: Vec<_> = std::fs::read_dir(out_dir.join("modules"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(modules.len(), 19);
    // WebGPU: the compute modules' WGSL; WebGL2: the fragment modules' GLSL ES 3.00 pairs.
    for m in &modules {
        let compute = !m.contains(".fragment.");
        let ok = if compute {
            m.ends_with(".wgsl") && !m.ends_with(".naga.wgsl")
        } else {
            m.ends_with(".fragment.wgsl")
                || m.ends_with(".es300.vert")
                || m.ends_with(".es300.frag")
        };
        assert!(ok, "{m}");
    }

    // `--check` against the same manifest is up to date; the default build is not it.
    let out_str = out_dir.to_str().unwrap();
    let check = assao(&[
        "build",
        "--manifest",
        "manifests/webgl2.ron",
        "--check",
        out_str,
    ]);
    assert!(check.status.success(), "{}", text(&check));
    assert!(text(&check).contains("is up to date (9 modules, 22 files)"));
    assert_eq!(assao(&["build", "--check", out_str]).status.code(), Some(1));
}

#[test]
fn every_example_manifest_builds() {
    let tmp = tempfile::tempdir().unwrap();
    for name in ["deferred", "forward", "webgl2"] {
        let out_dir = tmp.path().join(name);
        let file = format!("manifests/{name}.ron");
        let out = assao(&[
            "build",
            "--manifest",
            &file,
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", text(&out));
        assert!(text(&out).contains("left out:"));
    }
}

#[test]
fn without_a_manifest_the_bundle_has_no_engine_entry() {
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("bundle");
    let out = assao(&["build", "--out", out_dir.to_str().unwrap()]);
    let printed = text(&out);
    assert!(out.status.success(), "{printed}");
    assert!(!printed.contains("left out"), "{printed}");
    let manifest = std::fs::read_to_string(out_dir.join("manifest.ron")).unwrap();
    assert!(!manifest.contains("engine:"));
    assert!(!manifest.contains("left_out"));
}

#[test]
fn a_bad_manifest_fails_with_file_line_and_field_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.ron");
    std::fs::write(
        &bad,
        "// A broken engine.\n(\n    presets: [\"medium\"],\n    normals: Reconstructed,\n    depth: (format: R32Float, convention: (handedness: Left, z: Standard, far: Finite)),\n    targets: [Vulkan, Glide],\n)\n",
    )
    .unwrap();
    let out_dir = tmp.path().join("bundle");
    let out = assao(&[
        "build",
        "--manifest",
        bad.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.ron:6:23: field `targets[1]`: unknown variant `Glide`"),
        "{err}"
    );
    assert!(!out_dir.exists());

    // `--presets` and `--manifest` exclude each other.
    let both = assao(&[
        "build",
        "--presets",
        "presets",
        "--manifest",
        bad.to_str().unwrap(),
    ]);
    assert!(!both.status.success());
    assert!(String::from_utf8_lossy(&both.stderr).contains("cannot be used with"));
}
