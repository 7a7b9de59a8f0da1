//! Runtime errors: every one names the input, setting or file at fault.

use assao_model::settings::SettingError;
use assao_model::uniforms::{InputError, ProjectionError};
use assao_model::PresetFieldError;
use wgpu::TextureFormat;

/// Everything [`crate::Effect`] can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Setting(#[from] SettingError),
    #[error(transparent)]
    Preset(#[from] PresetFieldError),
    /// The message includes the cause, so it is not also a `source()`.
    #[error("projection: {0}")]
    Projection(ProjectionError),
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(
        "depth input: format {0:?} is not supported; use Depth32Float, Depth24Plus or R32Float"
    )]
    DepthFormat(TextureFormat),
    #[error("{what}: the texture is {size:?} but the viewport is {viewport:?}; it must cover the viewport")]
    TooSmall {
        what: &'static str,
        size: [u32; 2],
        viewport: [u32; 2],
    },
    #[error("{what}: the texture needs {usage} usage")]
    Usage {
        what: &'static str,
        usage: &'static str,
    },
    #[error("{what}: the texture is multisampled ({0} samples); resolve it first", .samples)]
    Multisampled { what: &'static str, samples: u32 },
    #[error("normals input: format {0:?} cannot be read as float; use a float or unorm/snorm colour format")]
    NormalsFormat(TextureFormat),
    #[error("composite target: format {0:?} is not a float colour render target")]
    CompositeFormat(TextureFormat),
    #[error("f16 depth storage needs R16Float storage textures: enable Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES on an adapter that supports them, or use DepthPrecision::F32")]
    F16Unsupported,
    #[error("shader module `{slug}` is not embedded (the embedded set covers the built-in presets); build a bundle with `assao build --presets FILE` and load it with ShaderSource::Bundle, or pass the modules as ShaderSource::Modules")]
    NotEmbedded { slug: String },
    #[error("{path}: {message}")]
    Bundle { path: String, message: String },
    #[error("shader module `{slug}` is not among the modules of ShaderSource::Modules")]
    MissingModule { slug: String },
    #[error("{what}: {got} values for a {size:?} image, expected {expected}")]
    BufferLength {
        what: &'static str,
        size: [u32; 2],
        expected: usize,
        got: usize,
    },
    #[error("viewport {viewport:?} exceeds this device's max_texture_dimension_2d of {limit}; request a device with a higher limit (the effect supports up to {max} a side)", max = assao_model::uniforms::MAX_VIEWPORT)]
    DeviceLimit { viewport: [u32; 2], limit: u32 },
    #[error("{what}: wgpu rejected it: {message}")]
    Wgpu { what: String, message: String },
    #[error("{what} = {value} is not finite")]
    NotFinite { what: &'static str, value: f32 },
}

impl From<ProjectionError> for Error {
    fn from(e: ProjectionError) -> Error {
        Error::Projection(e)
    }
}
