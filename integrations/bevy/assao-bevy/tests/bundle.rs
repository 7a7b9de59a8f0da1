//! A bundle that does not fit Bevy is refused with an error that names the file and what
//! differs, never a panic: another engine's conventions, a missing module file, a malformed
//! or foreign manifest, no engine entry.

use assao_bevy::Bundle;
use std::path::{Path, PathBuf};

fn committed() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../bundle")
}

/// A copy of the committed bundle with `edit` applied to its manifest text.
fn edited(edit: impl Fn(String) -> String) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&committed(), dir.path());
    let manifest = dir.path().join("manifest.ron");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let changed = edit(text.clone());
    assert_ne!(changed, text, "the edit changed nothing");
    std::fs::write(&manifest, changed).unwrap();
    dir
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let dest = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_dir(&path, &dest);
        } else {
            std::fs::copy(&path, &dest).unwrap();
        }
    }
}

fn error_of(dir: &Path) -> String {
    match Bundle::load(dir) {
        Ok(_) => panic!("{} loaded", dir.display()),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(message: &str, words: &[&str]) {
    for w in words {
        assert!(message.contains(w), "`{message}` does not mention `{w}`");
    }
}

#[test]
fn the_committed_bundle_loads_with_every_preset() {
    let bundle = Bundle::load(committed()).unwrap_or_else(|e| panic!("{e}"));
    let presets: Vec<&str> = bundle.presets().collect();
    assert_eq!(presets, ["high", "highest", "low", "lowest", "medium"]);
    for p in presets {
        for blur in 0..=6 {
            bundle
                .check(
                    p,
                    assao_bevy::NormalSource::Supplied,
                    assao_bevy::DepthPrecision::F32,
                    blur,
                )
                .unwrap_or_else(|e| panic!("{p} blur {blur}: {e}"));
        }
    }
}

#[test]
fn another_engines_depth_convention_is_refused() {
    let dir = edited(|t| t.replacen("handedness: Right", "handedness: Left", 1));
    let e = error_of(dir.path());
    assert_mentions(
        &e,
        &["manifest.ron", "Left-handed", "Bevy's is", "Right-handed"],
    );
}

#[test]
fn view_space_normals_are_refused() {
    let dir = edited(|t| t.replacen("space: World", "space: View", 1));
    let e = error_of(dir.path());
    assert_mentions(&e, &["manifest.ron", "View space", "World space"]);
}

#[test]
fn a_bundle_without_an_engine_entry_is_refused() {
    let dir = edited(|t| {
        let start = t.find("    engine: Some(").unwrap();
        let end = start + t[start..].find("\n    constants:").unwrap();
        format!("{}    engine: None,{}", &t[..start], &t[end..])
    });
    let e = error_of(dir.path());
    assert_mentions(&e, &["no engine entry", "assao build --manifest"]);
}

#[test]
fn a_missing_module_file_is_named() {
    let dir = edited(|t| t + "\n");
    let modules = dir.path().join("modules");
    let victim = std::fs::read_dir(&modules)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    std::fs::remove_file(&victim).unwrap();
    let e = error_of(dir.path());
    let name = victim.file_name().unwrap().to_str().unwrap();
    assert_mentions(&e, &["cannot read module", name]);
}

#[test]
fn malformed_and_foreign_manifests_are_located() {
    let dir = edited(|t| t.replacen("format_version: 4", "format_version: 3", 1));
    assert_mentions(
        &error_of(dir.path()),
        &["manifest.ron:", "version 3", "version 4"],
    );
    let dir = edited(|t| t.replacen("presets: [", "presets: [[", 1));
    assert_mentions(&error_of(dir.path()), &["manifest.ron:"]);
    let empty = tempfile::tempdir().unwrap();
    assert_mentions(&error_of(empty.path()), &["manifest.ron"]);
}
