//! Embeds the WGSL of every pass module the built-in presets can reach (5 presets × supplied or
//! reconstructed normals × f16 or f32 depth storage × compute or fragment stage), rendered from
//! the templates by
//! `assao-templates`: the runtime needs no handlebars at run time. Other presets load a bundle
//! directory written by `assao build` instead.

use assao_model::{DepthPrecision, NormalSource, PassKey, Preset, Stage};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let templates = assao_templates::TemplateSet::embedded().expect("embedded templates");
    let mut modules: BTreeMap<String, PassKey> = BTreeMap::new();
    for preset in Preset::builtin() {
        for normals in NormalSource::ALL {
            for depth in DepthPrecision::ALL {
                for stage in Stage::ALL {
                    for key in preset.permutation(*normals, *depth).pass_keys(*stage) {
                        modules.insert(key.slug(), key);
                    }
                }
            }
        }
    }
    let mut table = String::from(
        "/// (pass key slug, WGSL), sorted by slug.\npub static EMBEDDED: &[(&str, &str)] = &[\n",
    );
    for (slug, key) in &modules {
        let wgsl = assao_templates::render(&templates, key)
            .unwrap_or_else(|e| panic!("rendering {slug}: {e}"))
            .text;
        let file = format!("{slug}.wgsl");
        std::fs::write(out.join(&file), format!("// Key: {slug}\n{wgsl}")).expect("write module");
        writeln!(
            table,
            "    ({slug:?}, include_str!(concat!(env!(\"OUT_DIR\"), \"/{file}\"))),"
        )
        .expect("string");
    }
    table.push_str("];\n");
    std::fs::write(out.join("embedded.rs"), table).expect("write table");
}
