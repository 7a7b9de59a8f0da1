//! Small helpers for programs without a window: a device with the features the effect can use,
//! and texture read-back.

use std::fmt;

/// The adapter a device came from, as every report prints it.
#[derive(Clone, Debug)]
pub struct AdapterSummary {
    pub name: String,
    pub driver: String,
    pub driver_info: String,
    pub backend: String,
    pub device_type: String,
}

impl fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({}; driver {} {}; {})",
            self.name, self.device_type, self.driver, self.driver_info, self.backend
        )
    }
}

/// Why no device could be created.
#[derive(Debug, thiserror::Error)]
pub enum DeviceError {
    #[error("no GPU adapter found (on Linux without a GPU install Mesa's lavapipe: apt-get install mesa-vulkan-drivers): {0}")]
    NoAdapter(#[from] wgpu::RequestAdapterError),
    #[error("the adapter refused a device: {0}")]
    Device(#[from] wgpu::RequestDeviceError),
}

/// A headless device with the optional features the toolkit uses when the adapter has them
/// (R16Float storage through adapter-specific format features, timestamp queries). Honours
/// `WGPU_BACKEND`, `WGPU_ADAPTER_NAME` and `WGPU_POWER_PREF`.
pub fn request_device() -> Result<(wgpu::Adapter, wgpu::Device, wgpu::Queue), DeviceError> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
        &instance, None,
    ))?;
    let wanted = wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES
        | wgpu::Features::TIMESTAMP_QUERY
        | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS;
    // Textures up to the effect's largest viewport, and read-back buffers to match, where the
    // adapter allows them (the defaults stop at 8192 and 256 MiB).
    let most = adapter.limits();
    let limits = wgpu::Limits {
        max_texture_dimension_2d: most
            .max_texture_dimension_2d
            .min(assao_model::uniforms::MAX_VIEWPORT),
        max_buffer_size: most.max_buffer_size.min(1 << 31),
        ..wgpu::Limits::default()
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("assao"),
        required_features: adapter.features() & wanted,
        required_limits: limits,
        ..Default::default()
    }))?;
    Ok((adapter, device, queue))
}

/// Runs `f` inside a validation error scope, so that a validation error wgpu raises while it
/// runs becomes [`crate::Error::Wgpu`] (named by `what`) instead of reaching the device's
/// uncaptured-error handler, which panics by default. For calls whose inputs come from the
/// caller (views, bundle shaders, sizes); native wgpu reports such errors at once.
pub(crate) fn scoped<T>(
    device: &wgpu::Device,
    what: impl FnOnce() -> String,
    f: impl FnOnce() -> T,
) -> Result<T, crate::Error> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let out = f();
    match pollster::block_on(scope.pop()) {
        None => Ok(out),
        Some(e) => Err(crate::Error::Wgpu {
            what: what(),
            message: e.to_string(),
        }),
    }
}

/// Name, driver and backend of an adapter.
pub fn summary(adapter: &wgpu::Adapter) -> AdapterSummary {
    let info = adapter.get_info();
    AdapterSummary {
        name: info.name,
        driver: info.driver,
        driver_info: info.driver_info,
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
    }
}

/// Reads one MIP level of one layer of a texture back to the CPU: tightly packed rows, top row
/// first, in the texture's texel format. Waits for the GPU; a texture without a single copyable
/// aspect (depth-stencil), a failed mapping or a lost device is an error.
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    layer: u32,
    mip: u32,
) -> Result<Vec<u8>, crate::Error> {
    let texel = texture
        .format()
        .block_copy_size(Some(wgpu::TextureAspect::All))
        .ok_or_else(|| crate::Error::Wgpu {
            what: "read-back".into(),
            message: format!(
                "format {:?} has no single copyable aspect",
                texture.format()
            ),
        })? as usize;
    let w = (texture.width() >> mip).max(1) as usize;
    let h = (texture.height() >> mip).max(1) as usize;
    let row = w * texel;
    let padded = row.div_ceil(256) * 256;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("assao_readback"),
        size: (padded * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: mip,
            origin: wgpu::Origin3d {
                x: 0,
                y: 0,
                z: layer,
            },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded as u32),
                rows_per_image: Some(h as u32),
            },
        },
        wgpu::Extent3d {
            width: w as u32,
            height: h as u32,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([encoder.finish()]);
    let bytes = read_buffer_all(device, &buffer)?;
    let mut out = Vec::with_capacity(row * h);
    for y in 0..h {
        out.extend_from_slice(&bytes[y * padded..y * padded + row]);
    }
    Ok(out)
}

/// Reads a whole buffer (which needs COPY_SRC) back to the CPU. Waits for the GPU; a failed
/// mapping or a lost device is an error.
pub fn read_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    source: &wgpu::Buffer,
) -> Result<Vec<u8>, crate::Error> {
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("assao_readback"),
        size: source.size(),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(source, 0, &buffer, 0, source.size());
    queue.submit([encoder.finish()]);
    read_buffer_all(device, &buffer)
}

fn read_buffer_all(device: &wgpu::Device, buffer: &wgpu::Buffer) -> Result<Vec<u8>, crate::Error> {
    let failed = |message: String| crate::Error::Wgpu {
        what: "read-back".into(),
        message,
    };
    let slice = buffer.slice(..);
    let mapped = std::sync::Arc::new(std::sync::Mutex::new(None));
    let sink = mapped.clone();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        if let Ok(mut slot) = sink.lock() {
            *slot = Some(r);
        }
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| failed(format!("waiting for the GPU: {e}")))?;
    // With threads sharing the device, another thread's poll may run the callback after this
    // poll returns: the buffer is mapped by then, so only a reported failure stops here, and
    // a mapping that did not happen fails at `get_mapped_range`.
    if let Some(Err(e)) = mapped.lock().ok().and_then(|mut slot| slot.take()) {
        return Err(failed(format!("mapping the buffer: {e}")));
    }
    let bytes = slice
        .get_mapped_range()
        .map_err(|e| failed(format!("reading the mapped range: {e}")))?
        .to_vec();
    buffer.unmap();
    Ok(bytes)
}

/// The descriptor of a plain 2D texture: one layer, one MIP level, one sample.
pub fn texture_2d(
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::TextureDescriptor<'_> {
    wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    }
}

/// Uploads a 2D texture with the given texel bytes (tightly packed rows).
pub fn upload_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
    bytes: &[u8],
) -> wgpu::Texture {
    use wgpu::util::DeviceExt;
    device.create_texture_with_data(
        queue,
        &texture_2d(label, size, format, usage | wgpu::TextureUsages::COPY_DST),
        wgpu::util::TextureDataOrder::LayerMajor,
        bytes,
    )
}

/// A depth input the effect samples: R32Float, `values` row-major (top row first).
pub fn upload_depth(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    size: [u32; 2],
    values: &[f32],
) -> wgpu::Texture {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    upload_texture(
        device,
        queue,
        label,
        size,
        wgpu::TextureFormat::R32Float,
        wgpu::TextureUsages::TEXTURE_BINDING,
        &bytes,
    )
}

/// Encoded normals the effect samples: Rgba8Unorm, `rgb` row-major with alpha 255 (the
/// bytes `assao_reference::scene::encode_normal_unorm8` gives, or an engine's G-buffer).
pub fn upload_normals_rgba8(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    size: [u32; 2],
    rgb: &[[u8; 3]],
) -> wgpu::Texture {
    let bytes: Vec<u8> = rgb.iter().flat_map(|c| [c[0], c[1], c[2], 255]).collect();
    upload_texture(
        device,
        queue,
        label,
        size,
        wgpu::TextureFormat::Rgba8Unorm,
        wgpu::TextureUsages::TEXTURE_BINDING,
        &bytes,
    )
}

/// Encoded normals as floats: Rgba32Float, `rgb` row-major with alpha 0 (a float G-buffer, or
/// normals read from an EXR).
pub fn upload_normals_f32(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    size: [u32; 2],
    rgb: &[[f32; 3]],
) -> wgpu::Texture {
    let bytes: Vec<u8> = rgb
        .iter()
        .flat_map(|c| [c[0], c[1], c[2], 0.0])
        .flat_map(f32::to_le_bytes)
        .collect();
    upload_texture(
        device,
        queue,
        label,
        size,
        wgpu::TextureFormat::Rgba32Float,
        wgpu::TextureUsages::TEXTURE_BINDING,
        &bytes,
    )
}
