//! A foreign host for bundles: runs the GLSL a bundle ships through OpenGL and OpenGL ES on
//! EGL (no window), reading **only the bundle directory** through the typed manifest
//! ([`assao_manifest::Manifest`]): OpenGL 4.5 core runs the compute modules' `.450.comp`,
//! OpenGL ES 3.1 their `.es310.comp`, OpenGL ES 3.0 the fragment modules' `.es300.vert` /
//! `.es300.frag` pairs. It shares no code with `assao-runtime` and with the Vulkan host; every
//! object, binding point, uniform-block and sampler name, pass, draw and dispatch comes from
//! the manifest.
//!
//! ```no_run
//! use assao_host_gl::{Api, FrameInput, Host};
//! // A bundle from `assao build --out bundle`, a frame from
//! // `assao inputs --scene clutter --size 96x64 --out frame`.
//! let mut host = Host::new("bundle".as_ref(), Api::Gles30)?;
//! let depth: Vec<f32> = std::fs::read("frame/depth.f32")?
//!     .chunks_exact(4)
//!     .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
//!     .collect();
//! let constants = std::fs::read("frame/constants/medium.reconstructed.bin")?;
//! let ao = host.run_frame(&FrameInput {
//!     preset: "medium",
//!     normals: None,
//!     viewport: [96, 64],
//!     depth: &depth,
//!     constants: &constants,
//!     blur_pass_count: 2,
//! })?;
//! assert_eq!(ao.len(), 96 * 64);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! How the manifest maps onto GL, where the API has no equivalent of a view: a binding of one
//! MIP level of a sampled texture sets the texture's base and maximum level to it (`texelFetch`
//! levels count from the base level), which also keeps a level that a draw renders into out of
//! the sampled range (no feedback loop); compute modules bind by the manifest's
//! `glsl_binding` (texture units, image units, uniform and storage-buffer points numbered
//! apart), ES 3.00 modules by the GLSL names naga gave the bindings (`gl_names`). The caller's
//! inputs are `R32F` depth and `RGBA8` normals; every dispatch or draw is followed by a full
//! memory barrier.
//!
//! Invariants:
//! - Depends on `assao-manifest`, `glow` and `khronos-egl` only, and decides nothing about
//!   the effect (the manifest's own size and MIP rules excepted).
//! - Every GL error and every debug message of error severity fails the frame, naming the
//!   step it happened in.

mod context;
mod frame;

pub use frame::FrameInput;

use assao_manifest::{Manifest, ManifestError, Stage, Target};
use glow::HasContext;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Which GL API and which of the bundle's files it runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Api {
    /// OpenGL 4.5 core: compute, `.450.comp`.
    Gl45,
    /// OpenGL ES 3.1: compute, `.es310.comp`.
    Gles31,
    /// OpenGL ES 3.0: the fragment path, `.es300.vert` + `.es300.frag`.
    Gles30,
}

impl Api {
    pub const ALL: [Api; 3] = [Api::Gl45, Api::Gles31, Api::Gles30];

    pub const fn name(self) -> &'static str {
        match self {
            Api::Gl45 => "OpenGL 4.5",
            Api::Gles31 => "OpenGL ES 3.1",
            Api::Gles30 => "OpenGL ES 3.0",
        }
    }

    /// The stage of the bundle this API runs.
    pub const fn stage(self) -> Stage {
        match self {
            Api::Gl45 | Api::Gles31 => Stage::Compute,
            Api::Gles30 => Stage::Fragment,
        }
    }

    /// The bundle targets whose files it compiles (one, or a vertex and a fragment shader).
    pub const fn targets(self) -> &'static [Target] {
        match self {
            Api::Gl45 => &[Target::Glsl450],
            Api::Gles31 => &[Target::GlslEs310],
            Api::Gles30 => &[Target::GlslEs300Vertex, Target::GlslEs300Fragment],
        }
    }
}

/// What can go wrong running a bundle.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    #[error("{path}: {message}")]
    Bundle { path: String, message: String },
    #[error("the manifest has no {0}")]
    Missing(String),
    #[error("{0}")]
    Gl(String),
}

/// A linked program and, for ES 3.00 modules, nothing else: names are resolved per bind.
struct Program {
    program: glow::Program,
}

/// A GL context with one bundle loaded; programs are linked on first use, once.
pub struct Host {
    dir: PathBuf,
    manifest: Manifest,
    api: Api,
    programs: BTreeMap<String, Program>,
    /// Debug messages of error severity since the last check.
    messages: Arc<Mutex<Vec<String>>>,
    gl: glow::Context,
    // Dropped last: the GL objects above belong to its context.
    _context: context::Context,
}

impl Host {
    /// Opens the bundle in `dir` in a new context of `api`.
    pub fn new(dir: &Path, api: Api) -> Result<Host, Error> {
        let manifest = Manifest::read_dir(dir)?;
        let context = context::Context::new(api)?;
        // SAFETY: the context is current on this thread; EGL returns every GL entry point.
        let mut gl = unsafe {
            glow::Context::from_loader_function(|name| {
                context
                    .egl
                    .get_proc_address(name)
                    .map_or(std::ptr::null(), |f| f as *const std::ffi::c_void)
            })
        };
        let messages = Arc::new(Mutex::new(Vec::new()));
        if gl.supports_debug() {
            let sink = Arc::clone(&messages);
            // SAFETY: the callback only copies the message; synchronous output makes it run
            // inside the call that caused it.
            unsafe {
                gl.enable(glow::DEBUG_OUTPUT);
                gl.enable(glow::DEBUG_OUTPUT_SYNCHRONOUS);
                gl.debug_message_callback(move |_source, kind, _id, severity, text| {
                    if kind == glow::DEBUG_TYPE_ERROR || severity == glow::DEBUG_SEVERITY_HIGH {
                        sink.lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .push(text.to_owned());
                    }
                });
            }
        }
        Ok(Host {
            dir: dir.to_owned(),
            manifest,
            api,
            programs: BTreeMap::new(),
            messages,
            gl,
            _context: context,
        })
    }

    /// `GL_RENDERER` and `GL_VERSION`.
    pub fn adapter(&self) -> String {
        // SAFETY: plain queries on the current context.
        unsafe {
            format!(
                "{} ({})",
                self.gl.get_parameter_string(glow::RENDERER),
                self.gl.get_parameter_string(glow::VERSION)
            )
        }
    }

    pub fn api(&self) -> Api {
        self.api
    }

    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// Fails with what the GL reported since the last check, naming `during`.
    fn check(&self, during: &str) -> Result<(), Error> {
        let mut errors: Vec<String> =
            std::mem::take(&mut *self.messages.lock().unwrap_or_else(|p| p.into_inner()));
        // SAFETY: a plain query on the current context.
        loop {
            let e = unsafe { self.gl.get_error() };
            if e == glow::NO_ERROR {
                break;
            }
            errors.push(format!("glGetError 0x{e:04x}"));
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(Error::Gl(format!(
                "{} during {during}: {}",
                self.api.name(),
                errors.join("; ")
            )))
        }
    }

    /// The program of module `slug`, compiled from its files for this API.
    fn program(&mut self, slug: &str) -> Result<glow::Program, Error> {
        if let Some(p) = self.programs.get(slug) {
            return Ok(p.program);
        }
        let module = self
            .manifest
            .module(slug)
            .ok_or_else(|| Error::Missing(format!("module `{slug}`")))?;
        let mut sources = Vec::new();
        for &target in self.api.targets() {
            let (file, _) = module.file(target).map_err(|message| Error::Bundle {
                path: slug.to_owned(),
                message,
            })?;
            let path = self.dir.join(file);
            let text = std::fs::read_to_string(&path).map_err(|e| Error::Bundle {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
            let stage = match target {
                Target::GlslEs300Vertex => glow::VERTEX_SHADER,
                Target::GlslEs300Fragment => glow::FRAGMENT_SHADER,
                _ => glow::COMPUTE_SHADER,
            };
            sources.push((file.to_owned(), stage, text));
        }
        let gl = &self.gl;
        // SAFETY: shader and program objects of the current context, checked after each step.
        let program = unsafe {
            let program = gl.create_program().map_err(Error::Gl)?;
            let mut shaders = Vec::new();
            for (file, stage, text) in &sources {
                let shader = gl.create_shader(*stage).map_err(Error::Gl)?;
                gl.shader_source(shader, text);
                gl.compile_shader(shader);
                if !gl.get_shader_compile_status(shader) {
                    let log = gl.get_shader_info_log(shader);
                    gl.delete_shader(shader);
                    return Err(Error::Bundle {
                        path: file.clone(),
                        message: format!("{} rejected it: {log}", self.api.name()),
                    });
                }
                gl.attach_shader(program, shader);
                shaders.push(shader);
            }
            gl.link_program(program);
            for s in shaders {
                gl.detach_shader(program, s);
                gl.delete_shader(s);
            }
            if !gl.get_program_link_status(program) {
                return Err(Error::Bundle {
                    path: slug.to_owned(),
                    message: format!(
                        "{} did not link it: {}",
                        self.api.name(),
                        gl.get_program_info_log(program)
                    ),
                });
            }
            program
        };
        self.check(&format!("linking `{slug}`"))?;
        self.programs.insert(slug.to_owned(), Program { program });
        Ok(program)
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        // SAFETY: the context is still current (it is dropped after this).
        unsafe {
            for p in self.programs.values() {
                self.gl.delete_program(p.program);
            }
        }
    }
}
