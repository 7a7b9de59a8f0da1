//! Snapshots of generated shaders (text only): the WGSL of every module of the default bundle
//! (compute and fragment stage), and every other text target of each preset's modules for the
//! article's profile (supplied normals, f32 depth), and the WGSL of the modules each variant
//! (`Features::VARIANTS`) changes in each preset. The key is in each snapshot's metadata. After the assertions, any
//! `.snap` file not produced here fails the test (`--unreferenced=reject` semantics without
//! needing cargo-insta in CI).

use assao_compiler::{compile, Emitted, Target, TemplateSet};
use assao_model::{DepthPrecision, Features, NormalSource, PassKey, Preset, Stage};
use insta::internals::Content;
use std::collections::BTreeSet;

fn snapshot(key: &PassKey, target: Target, bytes: &[u8], names: &mut BTreeSet<String>) {
    let name = format!("{}.{}", key.slug(), target.extension());
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.set_omit_expression(true);
    settings.set_description(format!("{} output of module {}", target.name(), key.slug()));
    settings.set_raw_info(&Content::Map(vec![
        (Content::from("key"), Content::from(key.slug())),
        (Content::from("target"), Content::from(target.name())),
    ]));
    let text = String::from_utf8(bytes.to_vec()).expect("text target");
    settings.bind(|| insta::assert_snapshot!(name.clone(), text));
    names.insert(format!("{name}.snap"));
}

#[test]
fn generated_shaders_match_their_snapshots() {
    let templates = TemplateSet::embedded().unwrap();
    let presets = Preset::builtin();
    let mut all = BTreeSet::new();
    let mut reviewed = BTreeSet::new();
    for p in &presets {
        for &normals in NormalSource::ALL {
            for &depth in DepthPrecision::ALL {
                for &stage in Stage::ALL {
                    for key in p.permutation(normals, depth).pass_keys(stage) {
                        all.insert(key);
                        if normals == NormalSource::Supplied && depth == DepthPrecision::F32 {
                            reviewed.insert(key);
                        }
                    }
                }
            }
        }
    }
    // Each variant (off in every built-in preset) on each preset: the modules it changes, in
    // WGSL, supplied normals, f32 depth.
    for variant in Features::VARIANTS.iter() {
        for p in &presets {
            let mut preset = p.clone();
            preset.features |= variant;
            for &stage in Stage::ALL {
                let permutation = preset
                    .try_permutation(NormalSource::Supplied, DepthPrecision::F32)
                    .unwrap();
                all.extend(permutation.pass_keys(stage));
            }
        }
    }
    let mut names = BTreeSet::new();
    for key in &all {
        let module = compile(&templates, key).unwrap_or_else(|e| panic!("{e}"));
        for (&target, emitted) in &module.outputs {
            let wanted = target == Target::Wgsl || (target.is_text() && reviewed.contains(key));
            if let (true, Emitted::File { bytes, .. }) = (wanted, emitted) {
                snapshot(key, target, bytes, &mut names);
            }
        }
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots");
    let on_disk: BTreeSet<String> = std::fs::read_dir(&dir)
        .map(|d| {
            d.filter_map(|e| e.ok()?.file_name().into_string().ok())
                .filter(|n| n.ends_with(".snap"))
                .collect()
        })
        .unwrap_or_default();
    let unreferenced: Vec<&String> = on_disk.difference(&names).collect();
    assert!(
        unreferenced.is_empty(),
        "unreferenced snapshots in tests/snapshots (delete them): {unreferenced:?}"
    );
}
