//! The bundle's human-readable reflection (`REFLECTION.md`): generated from the manifest,
//! deterministic, and covering every module, binding, render target and emitted file.

use assao_compiler::document::REFLECTION;
use assao_compiler::{Bundle, BundleInputs};

#[test]
fn the_reflection_document_covers_every_module_and_file() {
    let bundle = Bundle::build(&BundleInputs::builtin().unwrap(), &|| {}).unwrap();
    let again = Bundle::build(&BundleInputs::builtin().unwrap(), &|| {}).unwrap();
    let doc = String::from_utf8(bundle.files[REFLECTION].clone()).unwrap();
    assert_eq!(
        bundle.files[REFLECTION], again.files[REFLECTION],
        "deterministic"
    );
    for section in [
        "## Running a frame",
        "## Objects",
        "## Uniform layout",
        "## Presets and pass order",
        "## Modules",
    ] {
        assert!(doc.contains(section), "{section}");
    }
    for f in &bundle.manifest.constants.fields {
        assert!(
            doc.contains(&format!("| {} | `{}` |", f.offset, f.name)),
            "{}",
            f.name
        );
    }
    for m in &bundle.manifest.modules {
        let start = doc
            .find(&format!("### `{}`\n", m.slug))
            .unwrap_or_else(|| panic!("{}: no section", m.slug));
        let section = &doc[start..];
        let section = &section[..section[4..].find("\n### ").map_or(section.len(), |e| e + 4)];
        for b in &m.bindings {
            let line = format!("| {}.{} | `{}` |", b.group, b.binding, b.name);
            assert!(section.contains(&line), "{}: {line}", m.slug);
            assert!(section.contains(&b.hlsl_register), "{}: {}", m.slug, b.name);
        }
        for t in &m.render_targets {
            assert!(
                section.contains(&format!("| {} | `{}` |", t.location, t.name)),
                "{}: {}",
                m.slug,
                t.name
            );
        }
        for t in &m.targets {
            match (&t.file, &t.skipped) {
                (Some(file), _) => {
                    assert!(bundle.files.contains_key(file), "{file}");
                    assert!(section.contains(&format!("`{file}`")), "{}: {file}", m.slug);
                }
                (None, Some(why)) => assert!(section.contains(why.as_str()), "{}", m.slug),
                (None, None) => panic!("{}: {:?} neither emitted nor skipped", m.slug, t.target),
            }
        }
        assert!(section.contains("Reads: ") && section.contains("Writes: "));
    }
    // Every permutation's pass order, per stage.
    for p in &bundle.manifest.presets {
        for perm in &p.permutations {
            for s in &perm.stages {
                let order: Vec<String> = s.passes.iter().map(|(_, m)| format!("`{m}`")).collect();
                assert!(
                    doc.contains(&format!("  - {}: {}", s.stage, order.join(" -> "))),
                    "{} {}",
                    perm.slug,
                    s.stage
                );
            }
        }
    }
}
