//! The typed manifest reader: what the compiler writes reads back to the same value, and a
//! manifest of another format or version, or a damaged one, is refused with file, line,
//! column and field.

use assao_compiler::{Bundle, BundleInputs};
use assao_manifest::{Manifest, FORMAT_VERSION, MANIFEST};

fn default_manifest_text() -> (Manifest, String) {
    let bundle = Bundle::build(&BundleInputs::builtin().unwrap(), &|| {}).unwrap();
    let text = String::from_utf8(bundle.files[MANIFEST].clone()).unwrap();
    (bundle.manifest, text)
}

#[test]
fn the_written_manifest_reads_back_to_the_same_value_and_text() {
    let (written, text) = default_manifest_text();
    let read = Manifest::parse("manifest.ron", &text).unwrap();
    assert_eq!(read, written);
    assert_eq!(read.to_text(), text);
}

#[test]
fn an_engine_manifest_bundle_reads_back_too() {
    for engine in ["manifests/webgl2.ron", "manifests/deferred.ron"] {
        let inputs = BundleInputs::from_engine_manifest(
            engine.as_ref(),
            assao_compiler::TemplateSet::embedded().unwrap(),
        )
        .unwrap();
        let bundle = Bundle::build(&inputs, &|| {}).unwrap();
        let text = String::from_utf8(bundle.files[MANIFEST].clone()).unwrap();
        let read = Manifest::parse("manifest.ron", &text).unwrap();
        assert!(read.engine.is_some(), "{engine}");
        assert_eq!(read, bundle.manifest, "{engine}");
    }
}

fn error(text: &str) -> String {
    Manifest::parse("b/manifest.ron", text)
        .expect_err("a bad manifest is refused")
        .to_string()
}

#[test]
fn another_version_is_refused_with_both_versions_before_anything_else() {
    let (_, text) = default_manifest_text();
    let old = text.replacen(
        &format!("format_version: {FORMAT_VERSION},"),
        "format_version: 2,",
        1,
    );
    // Version 2 lacked fields version 3 has; the version, not a missing field, is reported.
    let old = old.replacen("depth_format:", "unknown_in_v2:", 1);
    assert_eq!(
        error(&old),
        format!(
            "b/manifest.ron:3:5: field `format_version`: version 2, but this reader understands \
             version {FORMAT_VERSION} only (an older toolkit wrote it: rebuild the bundle with \
             `assao build`)"
        )
    );
    let newer = text.replacen(
        &format!("format_version: {FORMAT_VERSION},"),
        "format_version: 99,",
        1,
    );
    assert!(error(&newer).contains("version 99, but this reader understands"));
    assert!(error(&newer).contains("a newer toolkit wrote it"));
}

#[test]
fn another_format_or_no_format_is_not_a_bundle_manifest() {
    assert_eq!(
        error("(format: \"cargo\", format_version: 3)"),
        "b/manifest.ron:1:2: field `format`: `cargo` is not an ASSAO bundle manifest (format `assao-bundle`)"
    );
    assert!(error("(name: \"x\")").contains("missing: not an ASSAO bundle manifest"));
    assert!(error("not ron at all").starts_with("b/manifest.ron:1:"));
}

#[test]
fn a_damaged_field_is_located_by_line_and_path() {
    let (_, text) = default_manifest_text();
    let damaged = text.replacen("z: 4)", "z: -4)", 1);
    let line = damaged.lines().position(|l| l.contains("z: -4)")).unwrap() + 1;
    let e = error(&damaged);
    assert!(e.starts_with(&format!("b/manifest.ron:{line}:")), "{e}");
    assert!(
        e.contains("field `presets[0].permutations[0].stages[0].frames[0].steps["),
        "{e}"
    );
    let missing = text.replacen("inputs_hash:", "inputs_hash_renamed:", 1);
    assert!(
        error(&missing).contains("unknown field `inputs_hash_renamed`"),
        "{}",
        error(&missing)
    );
}
