//! The runtime's embedded shaders are exactly the default bundle's modules, rendered from the
//! current templates (the build script cannot drift from `templates/`).

use assao_model::PassKey;
use assao_runtime::shaders;

#[test]
fn embedded_modules_are_the_templates_rendered() {
    let templates = assao_templates::TemplateSet::embedded().unwrap();
    let mut count = 0;
    for slug in shaders::embedded_slugs() {
        let key = PassKey::from_slug(slug).unwrap();
        let rendered = assao_templates::render(&templates, &key).unwrap().text;
        let embedded = shaders::embedded_wgsl(slug).unwrap();
        assert_eq!(
            embedded,
            format!("// Key: {slug}\n{rendered}"),
            "embedded module {slug} differs from the templates"
        );
        count += 1;
    }
    let bundle = assao_compiler::BundleInputs::builtin().unwrap();
    let mut expected: Vec<String> = bundle.modules().iter().map(|k| k.slug()).collect();
    expected.sort();
    let embedded: Vec<&str> = shaders::embedded_slugs().collect();
    assert_eq!(
        embedded, expected,
        "the embedded set is the default bundle's"
    );
    // 35 compute modules (blur-smart-pair is compute-only; prepare-depths with supplied normals
    // also by normal edges, which decide whether it deinterleaves them) and 29 fragment ones
    // (prepare-normals is a pass of its own there, and prepare-depths no longer depends on the
    // normal source).
    let fragment = embedded.iter().filter(|s| s.ends_with(".fragment")).count();
    assert_eq!((count - fragment, fragment), (35, 29));
}
