//! The compiler over the whole key space, its error mapping and its reflection.

use assao_compiler::{bundle, compile, Emitted, Error, Target, TemplateSet};
use assao_model::{DepthPrecision, NormalSource, Pass, PassKey, Preset, Stage};
use std::path::Path;

/// Every module of every valid permutation (not only the presets') renders, parses, validates,
/// matches the binding table and emits all targets.
#[test]
fn every_valid_key_compiles_to_every_target() {
    let templates = TemplateSet::embedded().unwrap();
    let compute = PassKey::all();
    assert!(compute.len() > 300, "{}", compute.len());
    let fragment = PassKey::all_in(Stage::Fragment);
    assert!(fragment.len() > 300, "{}", fragment.len());
    let keys: Vec<PassKey> = compute.into_iter().chain(fragment).collect();
    let modules = bundle::compile_all(&templates, &keys, &|| {}).unwrap_or_else(|e| panic!("{e}"));
    for m in modules {
        let targets = Target::for_stage(m.key.stage);
        assert_eq!(m.outputs.len(), targets.len(), "{}", m.key);
        for target in targets {
            match &m.outputs[target] {
                Emitted::File {
                    bytes,
                    entry_points,
                } => {
                    assert!(!bytes.is_empty(), "{} {target:?}", m.key);
                    let expected = match (m.key.stage, *target) {
                        (_, Target::GlslEs300Vertex | Target::GlslEs300Fragment) => 1,
                        (Stage::Compute, _) => 1,
                        (Stage::Fragment, _) => 2,
                    };
                    assert_eq!(entry_points.len(), expected, "{} {target:?}", m.key);
                    assert!(entry_points.iter().all(|e| !e.name.is_empty()));
                }
                Emitted::Skipped { reason } => match *target {
                    // GLSL ES 3.10 skips only r16float storage.
                    Target::GlslEs310 => assert_eq!(
                        m.key.depth,
                        Some(DepthPrecision::F16),
                        "{}: {reason}",
                        m.key
                    ),
                    // GLSL ES 3.00 skips only the adaptive load counter.
                    Target::GlslEs300Vertex | Target::GlslEs300Fragment => assert!(
                        m.layout.bindings.iter().any(|b| b.name == "load_counter"),
                        "{}: {reason}",
                        m.key
                    ),
                    other => panic!("{}: {other:?} skipped: {reason}", m.key),
                },
            }
        }
    }
}

fn broken_templates(edit: impl Fn(&str) -> String, file: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("templates");
    for entry in std::fs::read_dir(&src).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_owned();
        let text = std::fs::read_to_string(&path).unwrap();
        let text = if name == file { edit(&text) } else { text };
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    dir
}

fn high_generate() -> PassKey {
    Preset::builtin_named("high")
        .unwrap()
        .permutation(NormalSource::Supplied, DepthPrecision::F32)
        .key(Pass::Generate)
        .unwrap()
        .project()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).expect(needle) + 1
}

#[test]
fn wgsl_errors_point_at_the_template_line() {
    let original = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("templates/generate.wgsl.hbs"),
    )
    .unwrap();
    let needle = "t.rho = {{k.radius_shrink}} * r_eff / pixel_size.x;";
    let want_line = line_of(&original, needle);
    // A type error (validation) and a syntax error (parse), both in generate.wgsl.hbs.
    for (broken, kind) in [
        (
            "t.rho = {{k.radius_shrink}} * r_eff / pixel_size.x * vec2<f32>(1.0) * vec3<f32>(1.0);",
            "validation",
        ),
        (
            "t.rho = {{k.radius_shrink}} * r_eff / pixel_size.x;;;)",
            "parse",
        ),
    ] {
        let dir = broken_templates(|t| t.replace(needle, broken), "generate.wgsl.hbs");
        let templates = TemplateSet::from_dir(dir.path()).unwrap();
        let err = compile(&templates, &high_generate()).expect_err(kind);
        let Error::Wgsl {
            file, line, slug, ..
        } = &err
        else {
            panic!("{kind}: {err}")
        };
        let want = format!("{}/generate.wgsl.hbs", dir.path().display());
        assert_eq!(file, &want, "{kind}: {err}");
        assert_eq!(*line, want_line, "{kind}: {err}");
        assert_eq!(slug, &high_generate().slug());
        let text = err.to_string();
        assert!(text.starts_with(&format!("{want}:{want_line}:")), "{text}");
    }
}

#[test]
fn errors_in_partials_point_at_the_partial() {
    let original = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("templates/edges.wgsl.hbs"),
    )
    .unwrap();
    let needle = "let t = u32(g * 255.5);";
    let want_line = line_of(&original, needle);
    let dir = broken_templates(
        |t| t.replace(needle, "let t = u32(g * 255.5) + undefined_name;"),
        "edges.wgsl.hbs",
    );
    let templates = TemplateSet::from_dir(dir.path()).unwrap();
    let err = compile(&templates, &high_generate()).unwrap_err();
    assert!(
        err.to_string().starts_with(&format!(
            "{}/edges.wgsl.hbs:{want_line}:",
            dir.path().display()
        )),
        "{err}"
    );
}

#[test]
fn template_errors_name_the_file_and_strict_mode_rejects_unknown_names() {
    let dir = broken_templates(
        |t| t.replace("{{k.radius_shrink}}", "{{k.radius_shrinkk}}"),
        "generate.wgsl.hbs",
    );
    let templates = TemplateSet::from_dir(dir.path()).unwrap();
    let err = compile(&templates, &high_generate()).unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with(&format!("{}/generate.wgsl.hbs:", dir.path().display()))
            && text.contains("radius_shrinkk"),
        "{text}"
    );

    let dir = broken_templates(
        |t| format!("{t}\n{{{{#if f.halo_reduction}}\n"),
        "blur.wgsl.hbs",
    );
    let err = TemplateSet::from_dir(dir.path())
        .err()
        .expect("unclosed block");
    assert!(
        err.to_string()
            .starts_with(&format!("{}/blur.wgsl.hbs:", dir.path().display())),
        "{err}"
    );
}

#[test]
fn a_partial_that_includes_itself_is_an_error_not_a_stack_overflow() {
    // Directly, and through another partial (generate includes edges).
    for (file, include) in [
        ("generate.wgsl.hbs", "{{> generate}}"),
        ("edges.wgsl.hbs", "{{~> generate }}"),
        // A partial block includes its partial as well.
        ("common.wgsl.hbs", "{{#> common}}{{/common}}"),
    ] {
        let dir = broken_templates(|t| format!("{t}\n{include}\n"), file);
        let err = TemplateSet::from_dir(dir.path())
            .err()
            .unwrap_or_else(|| panic!("{file}: a recursive partial was accepted"));
        let text = err.to_string();
        assert!(
            text.starts_with(&format!("{}/", dir.path().display()))
                && text.contains("includes itself"),
            "{text}"
        );
    }
}

#[test]
fn constructs_handlebars_would_recurse_on_are_errors_not_a_stack_overflow() {
    // Each would overflow the stack (an abort, not an error) in handlebars' parser or
    // renderer: an inline partial that includes itself, a dynamic partial, and blocks nested
    // thousands deep (directly or as a chain of `else if`).
    let deep = "{{#if true}}".repeat(3000) + &"{{/if}}".repeat(3000);
    let chain = "{{#if a}}".to_owned() + &"{{else if a}}".repeat(3000) + "{{/if}}";
    for (addition, needle) in [
        (
            "{{#*inline \"loop\"}}x{{> loop}}{{/inline}}\n{{> loop}}".to_owned(),
            "inline partials",
        ),
        ("{{> (lookup this \"p\")}}".to_owned(), "dynamic partials"),
        (deep, "blocks nest 33 deep"),
        (chain, "blocks nest 33 deep"),
    ] {
        let dir = broken_templates(|t| format!("{t}\n{addition}\n"), "blur.wgsl.hbs");
        let err = TemplateSet::from_dir(dir.path())
            .err()
            .unwrap_or_else(|| panic!("{needle}: accepted"));
        let text = err.to_string();
        assert!(
            text.starts_with(&format!("{}/blur.wgsl.hbs:", dir.path().display()))
                && text.contains(needle),
            "{text}"
        );
    }
}

#[test]
fn a_wgsl_error_without_a_position_names_the_pass_template() {
    // naga's parser stops at its recursion limit without a span.
    let parens = "(".repeat(300) + "1.0" + &")".repeat(300);
    let dir = broken_templates(
        |t| format!("{t}\nconst TOO_DEEP: f32 = {parens};\n"),
        "apply.wgsl.hbs",
    );
    let templates = TemplateSet::from_dir(dir.path()).unwrap();
    let key = PassKey::all_in(Stage::Compute)
        .into_iter()
        .find(|k| k.pass.template() == "apply.wgsl.hbs")
        .unwrap();
    let err = compile(&templates, &key).expect_err("too deep for naga");
    let text = err.to_string();
    assert!(
        text.starts_with(&format!("{}/apply.wgsl.hbs:0: ", dir.path().display()))
            && text.contains("naga gives no position"),
        "{text}"
    );
}

#[test]
fn entry_point_names_come_from_the_back_ends() {
    let templates = TemplateSet::embedded().unwrap();
    let m = compile(&templates, &high_generate()).unwrap();
    let name = |t| match &m.outputs[&t] {
        Emitted::File { entry_points, .. } => entry_points[0].name.clone(),
        Emitted::Skipped { reason } => panic!("{reason}"),
    };
    assert_eq!(name(Target::Spirv), "main");
    assert_eq!(name(Target::Glsl450), "main");
    // naga renames `main` for MSL (reserved there); the manifest must carry the real name.
    assert_ne!(name(Target::Msl21), "main");
    let Emitted::File { bytes, .. } = &m.outputs[&Target::Msl21] else {
        unreachable!()
    };
    assert!(
        String::from_utf8_lossy(bytes).contains(&format!("kernel void {}", name(Target::Msl21)))
    );
}

#[test]
fn a_template_that_changes_the_interface_is_a_user_error_naming_the_module() {
    let dir = broken_templates(
        |t| format!("{t}\n@group(0) @binding(99) var<uniform> extra: vec4<f32>;\n"),
        "generate.wgsl.hbs",
    );
    let templates = TemplateSet::from_dir(dir.path()).unwrap();
    let err = compile(&templates, &high_generate()).unwrap_err();
    assert!(matches!(err, Error::Interface { .. }), "{err}");
    let text = err.to_string();
    assert!(
        text.contains(&high_generate().slug()) && text.contains("extra") && !text.contains("bug"),
        "{text}"
    );
}
