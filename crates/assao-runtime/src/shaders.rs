//! Where WGSL comes from: the modules embedded at build time, or a bundle directory.

use crate::Error;
use assao_model::PassKey;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded.rs"));
}

/// The source of the pass modules.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum ShaderSource {
    /// The modules of the built-in presets, rendered from `templates/` when this crate was
    /// built.
    #[default]
    Embedded,
    /// A bundle directory written by `assao build` (its `modules/<slug>.wgsl` files).
    Bundle(PathBuf),
    /// WGSL held in memory, by module slug: rendered at run time (the `assao` tool does this
    /// for a custom preset) or loaded from an engine's own asset packs.
    Modules(Arc<BTreeMap<String, String>>),
}

/// The slugs of every embedded module, sorted.
pub fn embedded_slugs() -> impl Iterator<Item = &'static str> {
    embedded::EMBEDDED.iter().map(|(slug, _)| *slug)
}

/// The embedded WGSL of a module, if it is embedded.
pub fn embedded_wgsl(slug: &str) -> Option<&'static str> {
    embedded::EMBEDDED
        .binary_search_by(|(s, _)| (*s).cmp(slug))
        .ok()
        .map(|i| embedded::EMBEDDED[i].1)
}

impl ShaderSource {
    /// The WGSL of one pass module.
    pub fn wgsl(&self, key: &PassKey) -> Result<Cow<'static, str>, Error> {
        let slug = key.slug();
        match self {
            ShaderSource::Embedded => embedded_wgsl(&slug)
                .map(Cow::Borrowed)
                .ok_or(Error::NotEmbedded { slug }),
            ShaderSource::Bundle(dir) => {
                let path = dir.join("modules").join(format!("{slug}.wgsl"));
                std::fs::read_to_string(&path)
                    .map(Cow::Owned)
                    .map_err(|e| Error::Bundle {
                        path: path.display().to_string(),
                        message: if e.kind() == std::io::ErrorKind::NotFound {
                            format!("module `{slug}` is not in this bundle; rebuild it with a preset that reaches this permutation")
                        } else {
                            e.to_string()
                        },
                    })
            }
            ShaderSource::Modules(modules) => modules
                .get(&slug)
                .map(|wgsl| Cow::Owned(wgsl.clone()))
                .ok_or(Error::MissingModule { slug }),
        }
    }
}
