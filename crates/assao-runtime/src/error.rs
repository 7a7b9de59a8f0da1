//! Runtime errors: every one names the input, setting or file at fault.

use assao_model::settings::SettingError;
use assao_model::uniforms::{InputError, ProjectionError};
use wgpu::TextureFormat;

/// Everything [`crate::Effect`] can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Setting(#[from] SettingError),
    #[error("projection: {0}")]
    Projection(#[from] ProjectionError),
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(
        "depth input: format {0:?} is not supported; use Depth32Float, Depth24Plus or R32Float"
    )]
    DepthFormat(TextureFormat),
    #[error("{what} input: the texture is {size:?} but the viewport is {viewport:?}; it must cover the viewport")]
    TooSmall {
        what: &'static str,
        size: [u32; 2],
        viewport: [u32; 2],
    },
    #[error("{what} input: the texture needs TEXTURE_BINDING usage")]
    Usage { what: &'static str },
    #[error("{what} input: the texture is multisampled ({0} samples); resolve it first", .samples)]
    Multisampled { what: &'static str, samples: u32 },
    #[error("normals input: format {0:?} cannot be read as float; use a float or unorm/snorm colour format")]
    NormalsFormat(TextureFormat),
    #[error("composite target: format {0:?} is not a float colour render target")]
    CompositeFormat(TextureFormat),
    #[error(
        "composite target is {size:?} but the viewport is {viewport:?}; it must cover the viewport"
    )]
    CompositeTooSmall { size: [u32; 2], viewport: [u32; 2] },
    #[error("f16 depth storage needs R16Float storage textures: enable Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES on an adapter that supports them, or use DepthPrecision::F32")]
    F16Unsupported,
    #[error("shader module `{slug}` is not embedded (the embedded set covers the built-in presets); build a bundle with `assao build --presets FILE` and load it with ShaderSource::Bundle")]
    NotEmbedded { slug: String },
    #[error("{path}: {message}")]
    Bundle { path: String, message: String },
    #[error("{what}: {got} values for a {size:?} image, expected {expected}")]
    BufferLength {
        what: &'static str,
        size: [u32; 2],
        expected: usize,
        got: usize,
    },
    #[error("{what} = {value} is not finite")]
    NotFinite { what: &'static str, value: f32 },
}
