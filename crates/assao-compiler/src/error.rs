//! Compiler errors. User mistakes name their place (template file and line, preset file, line
//! and field, or a path); defects of the tool itself are [`Error::Internal`].

/// Everything the compiler can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A template failed to load, parse or render (file and line in the message).
    #[error(transparent)]
    Template(#[from] assao_templates::Error),
    /// naga rejected the rendered WGSL; `file:line` is the template line that produced it.
    #[error("{file}:{line}: {message}\n  in module `{slug}`, generated WGSL line {generated_line}:\n{detail}")]
    Wgsl {
        file: String,
        line: usize,
        slug: String,
        generated_line: usize,
        message: String,
        detail: String,
    },
    /// A naga back end failed on a module that validated (a naga or tool defect).
    #[error("module `{slug}`: the {target} back end failed: {message}")]
    Backend {
        slug: String,
        target: &'static str,
        message: String,
    },
    /// A preset file is invalid.
    #[error(transparent)]
    Preset(#[from] assao_model::PresetError),
    /// Reading or writing a file failed.
    #[error("{path}: {error}")]
    Io {
        path: String,
        /// The cause, shown in the message (and so not also a `source()`).
        error: std::io::Error,
    },
    /// A bundle directory cannot be used as asked.
    #[error("{path}: {message}")]
    Bundle { path: String, message: String },
    /// A module's interface (bindings, entry points, workgroup size, fragment outputs, uniform
    /// layout) differs from the model's tables: templates may change code, not the interface.
    #[error("module `{slug}`: {message} (templates may change a module's code, not its interface, which comes from assao-model's tables)")]
    Interface { slug: String, message: String },
    /// An invariant of the tool itself broke: a bug to report, not a user mistake.
    #[error("internal error (a bug in assao-compiler, please report it): {0}")]
    Internal(String),
}

impl Error {
    pub(crate) fn interface(slug: &str, message: String) -> Error {
        Error::Interface {
            slug: slug.to_owned(),
            message,
        }
    }

    pub(crate) fn io(path: &std::path::Path, error: std::io::Error) -> Error {
        Error::Io {
            path: path.display().to_string(),
            error,
        }
    }
}
