//! `assao inputs`: one frame as plain files a foreign host reads (the web page's inputs), and
//! its refusals: a size beyond the machine's memory, an unknown scene.

mod common;

use common::{assao, ok, text};

#[test]
fn a_frame_is_written_as_the_files_frame_json_lists() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("frame");
    let printed = ok(&assao(&[
        "inputs",
        "--scene",
        "stairs",
        "--size",
        "33x21",
        "--rh",
        "--reversed-z",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(
        printed.contains("33 x 21 stairs, 5 presets x 2 normal sources"),
        "{printed}"
    );
    let frame: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("frame.json")).unwrap()).unwrap();
    assert_eq!(
        (frame["width"].as_u64(), frame["height"].as_u64()),
        (Some(33), Some(21))
    );
    assert_eq!(frame["right_handed"], true);
    assert_eq!(frame["reversed_z"], true);
    let len = |name: &str| std::fs::metadata(out.join(name)).unwrap().len();
    assert_eq!(len(frame["depth"].as_str().unwrap()), 33 * 21 * 4);
    assert_eq!(len(frame["normals"].as_str().unwrap()), 33 * 21 * 4);
    let presets = frame["presets"].as_array().unwrap();
    assert_eq!(presets.len(), 5);
    let manifest_size = {
        // The uniform buffer every file holds is the bundle manifest's layout.
        let dir = tmp.path().join("bundle");
        ok(&assao(&["build", "--out", dir.to_str().unwrap()]));
        assao_manifest::Manifest::read_dir(&dir)
            .unwrap()
            .constants
            .size as u64
    };
    for p in presets {
        for normals in ["supplied", "reconstructed"] {
            let files = &p[normals];
            assert_eq!(len(files["constants"].as_str().unwrap()), manifest_size);
            for stage in ["oracle_compute", "oracle_fragment"] {
                assert_eq!(len(files[stage].as_str().unwrap()), 33 * 21, "{p}");
            }
        }
    }
}

#[test]
fn a_size_beyond_the_memory_or_an_unknown_scene_is_refused_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("frame");
    let o = out.to_str().unwrap();
    let huge = assao(&[
        "inputs",
        "--scene",
        "clutter",
        "--size",
        "16384x16384",
        "--out",
        o,
    ]);
    assert!(!huge.status.success());
    assert!(
        text(&huge).contains("--size 16384x16384: needs about"),
        "{}",
        text(&huge)
    );
    let unknown = assao(&["inputs", "--scene", "nonesuch", "--out", o]);
    assert!(!unknown.status.success());
    assert!(text(&unknown).contains("nonesuch"), "{}", text(&unknown));
    assert!(!out.exists(), "nothing written");
}
