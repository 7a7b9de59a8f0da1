//! The checks of the caller's inputs that [`Effect::record`](super::Effect::record) makes
//! before anything reaches wgpu (whose uncaptured-error handler would panic).

use super::Frame;
use crate::Error;
use assao_model::uniforms;

/// Whether the compute stage can store f16 depths
/// ([`DepthPrecision::F16`](crate::DepthPrecision::F16)): whether R16Float storage textures
/// can be created. `TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES` only makes format support a
/// question for the adapter (whose answer a device does not carry; OpenGL adapters say no),
/// so a 1×1 one is created in a validation error scope.
pub fn supports_f16_storage(device: &wgpu::Device) -> bool {
    if !device
        .features()
        .contains(wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES)
    {
        return false;
    }
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let probe = device.create_texture(&crate::gpu::texture_2d(
        "assao_f16_storage_probe",
        [1, 1],
        wgpu::TextureFormat::R16Float,
        wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
    ));
    let error = pollster::block_on(scope.pop());
    probe.destroy();
    error.is_none()
}

fn size2(t: &wgpu::Texture) -> [u32; 2] {
    [t.width(), t.height()]
}

/// A caller's texture has `usage` (named `usage_name` in the error), one sample and covers
/// the viewport.
pub(crate) fn check_texture(
    what: &'static str,
    t: &wgpu::Texture,
    (usage, usage_name): (wgpu::TextureUsages, &'static str),
    viewport: [u32; 2],
) -> Result<(), Error> {
    if !t.usage().contains(usage) {
        return Err(Error::Usage {
            what,
            usage: usage_name,
        });
    }
    if t.sample_count() != 1 {
        return Err(Error::Multisampled {
            what,
            samples: t.sample_count(),
        });
    }
    let size = size2(t);
    if size[0] < viewport[0] || size[1] < viewport[1] {
        return Err(Error::TooSmall {
            what,
            size,
            viewport,
        });
    }
    Ok(())
}

/// The viewport is one the effect supports and its textures fit the device's
/// `max_texture_dimension_2d` (what [`Effect::record`](super::Effect::record) checks first;
/// for tools that create the inputs themselves).
pub fn check_viewport(device: &wgpu::Device, viewport: [u32; 2]) -> Result<(), Error> {
    uniforms::check_viewport(viewport)?;
    let limit = device.limits().max_texture_dimension_2d;
    if viewport[0].max(viewport[1]) > limit {
        return Err(Error::DeviceLimit { viewport, limit });
    }
    Ok(())
}

/// The usage the effect's inputs need.
const SAMPLED: (wgpu::TextureUsages, &str) =
    (wgpu::TextureUsages::TEXTURE_BINDING, "TEXTURE_BINDING");

pub(super) fn check_frame(frame: &Frame) -> Result<(), Error> {
    let depth = frame.depth.texture();
    match depth.format() {
        wgpu::TextureFormat::Depth32Float
        | wgpu::TextureFormat::Depth24Plus
        | wgpu::TextureFormat::R32Float => {}
        other => return Err(Error::DepthFormat(other)),
    }
    check_texture("depth input", depth, SAMPLED, frame.viewport)?;
    if let Some(n) = &frame.normals {
        let matrix = n.world_to_view.unwrap_or(glam::Mat3::IDENTITY);
        let values = [
            ("normals unpack_mul", n.unpack_mul),
            ("normals unpack_add", n.unpack_add),
        ];
        for (what, value) in values
            .into_iter()
            .chain(matrix.to_cols_array().map(|v| ("normals world_to_view", v)))
        {
            if !value.is_finite() {
                return Err(Error::NotFinite { what, value });
            }
        }
        let t = n.view.texture();
        match t.format().sample_type(None, None) {
            Some(wgpu::TextureSampleType::Float { .. }) => {}
            _ => return Err(Error::NormalsFormat(t.format())),
        }
        check_texture("normals input", t, SAMPLED, frame.viewport)?;
    }
    Ok(())
}
