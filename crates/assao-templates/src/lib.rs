//! The ASSAO templates (`templates/`, embedded or read from a directory) and the one function
//! that turns a pass key into template values. Rendering gives WGSL text plus a source map back
//! to template lines. This crate has no naga: the compiler validates and cross-compiles what it
//! renders, and the runtime's build script embeds it.
//!
//! ```
//! use assao_model::{DepthPrecision, NormalSource, Pass, Preset};
//! let templates = assao_templates::TemplateSet::embedded().unwrap();
//! let key = Preset::builtin_named("low").unwrap()
//!     .permutation(NormalSource::Supplied, DepthPrecision::F32)
//!     .key(Pass::Generate).unwrap().project();
//! let wgsl = assao_templates::render(&templates, &key).unwrap().text;
//! assert!(wgsl.contains("fn main"));
//! ```
//!
//! Invariants:
//! - Handlebars runs in strict mode without escaping: a misspelt name is an error.
//! - A key's context ([`Context::new`]) is the only place a key becomes template values.

mod context;
mod templates;

pub use context::Context;
pub use templates::{Rendered, SourceLocation, TemplateSet, TEMPLATE_FILES};

use assao_model::PassKey;

/// Why templates could not be loaded or rendered.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A template failed to parse or render.
    #[error("{file}:{line}: template error: {message}")]
    Template {
        file: String,
        line: usize,
        message: String,
    },
    /// A template file could not be read.
    #[error("{path}: {error}")]
    Io {
        path: String,
        /// The cause, shown in the message (and so not also a `source()`).
        error: std::io::Error,
    },
}

/// Renders the WGSL of a key (no validation).
pub fn render(templates: &TemplateSet, key: &PassKey) -> Result<Rendered, Error> {
    templates.render(key.pass.template(), &Context::new(key))
}
