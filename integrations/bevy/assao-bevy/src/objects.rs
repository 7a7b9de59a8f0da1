//! A view's objects as the manifest describes them: textures (sizes, MIP levels, layers,
//! formats and initial contents from the object entries), buffers, the views a bind names,
//! and each module's bind group layout from its reflection.

use assao_manifest::{
    Bind, BindingKind, FormatRule, Init, ObjectEntry, ObjectKind, ObjectSize, StorageFormat,
    TextureDim,
};
use bevy::prelude::*;
use bevy::render::render_resource::{
    BindGroupLayoutDescriptor, BindGroupLayoutEntry, BindingType, Buffer, BufferBindingType,
    BufferDescriptor, BufferUsages, Extent3d, SamplerBindingType, ShaderStages,
    StorageTextureAccess, TexelCopyBufferLayout, TexelCopyTextureInfo, Texture, TextureAspect,
    TextureDescriptor, TextureDimension, TextureFormat, TextureSampleType, TextureUsages,
    TextureView, TextureViewDescriptor, TextureViewDimension,
};
use bevy::render::renderer::{RenderDevice, RenderQueue};
use std::collections::BTreeMap;
use std::num::NonZeroU64;

/// One object of a view's frame.
pub(crate) enum Object {
    Texture {
        texture: Texture,
        size: [u32; 2],
        levels: u32,
        layers: u32,
    },
    Buffer(Buffer),
    Caller(TextureView),
    Sampler,
}

pub(crate) fn entry(binding: u32, ty: BindingType) -> BindGroupLayoutEntry {
    BindGroupLayoutEntry {
        binding,
        visibility: ShaderStages::COMPUTE,
        ty,
        count: None,
    }
}

/// A module's bind group layout, from the manifest's reflection.
pub(crate) fn layout_of(module: &assao_manifest::ModuleEntry) -> BindGroupLayoutDescriptor {
    let dim = |d: TextureDim| match d {
        TextureDim::D2 => TextureViewDimension::D2,
        TextureDim::D2Array => TextureViewDimension::D2Array,
    };
    let entries: Vec<BindGroupLayoutEntry> = module
        .bindings
        .iter()
        .map(|b| {
            entry(
                b.binding,
                match b.kind {
                    BindingKind::Uniform { size } => BindingType::Buffer {
                        ty: BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: NonZeroU64::new(size as u64),
                    },
                    BindingKind::Texture { dim: d, filterable } => BindingType::Texture {
                        sample_type: TextureSampleType::Float { filterable },
                        view_dimension: dim(d),
                        multisampled: false,
                    },
                    BindingKind::StorageTexture { dim: d, format } => BindingType::StorageTexture {
                        access: StorageTextureAccess::WriteOnly,
                        format: texture_format(format),
                        view_dimension: dim(d),
                    },
                    BindingKind::Sampler => BindingType::Sampler(SamplerBindingType::Filtering),
                    BindingKind::LoadCounter { read_write } => BindingType::Buffer {
                        ty: BufferBindingType::Storage {
                            read_only: !read_write,
                        },
                        has_dynamic_offset: false,
                        min_binding_size: NonZeroU64::new(4),
                    },
                },
            )
        })
        .collect();
    BindGroupLayoutDescriptor::new(format!("assao {}", module.slug), &entries)
}

pub(crate) fn texture_format(f: StorageFormat) -> TextureFormat {
    match f {
        StorageFormat::R16Float => TextureFormat::R16Float,
        StorageFormat::R32Float => TextureFormat::R32Float,
        StorageFormat::Rgba8Unorm => TextureFormat::Rgba8Unorm,
        StorageFormat::Rgba16Float => TextureFormat::Rgba16Float,
    }
}

pub(crate) fn create_object(
    device: &RenderDevice,
    queue: &RenderQueue,
    o: &ObjectEntry,
    viewport: [u32; 2],
    depth_format: StorageFormat,
    manifest: &assao_manifest::Manifest,
) -> Result<Object, String> {
    Ok(match o.kind {
        ObjectKind::Texture2D | ObjectKind::Texture2DArray => {
            let size = o
                .size
                .texels(viewport)
                .ok_or_else(|| format!("object `{}` has no texture size", o.name))?;
            let levels = o.mips.count(size);
            let format = match o.format {
                FormatRule::Fixed(f) => f,
                FormatRule::DepthPrecision => depth_format,
                _ => return Err(format!("object `{}`: format {:?}", o.name, o.format)),
            };
            let texture = device.create_texture(&TextureDescriptor {
                label: Some(&o.name),
                size: Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: o.layers,
                },
                mip_level_count: levels,
                sample_count: 1,
                dimension: TextureDimension::D2,
                format: texture_format(format),
                usage: TextureUsages::TEXTURE_BINDING
                    | TextureUsages::STORAGE_BINDING
                    | TextureUsages::COPY_DST,
                view_formats: &[],
            });
            // wgpu zero-initialises every texture; `Ones` is written here, once.
            if o.init == Init::Ones {
                let texel: &[u8] = match format {
                    StorageFormat::R16Float => &[0x00, 0x3c],
                    StorageFormat::R32Float => &[0x00, 0x00, 0x80, 0x3f],
                    StorageFormat::Rgba8Unorm => &[0xff; 4],
                    StorageFormat::Rgba16Float => &[0x00, 0x3c, 0x00, 0x3c, 0x00, 0x3c, 0x00, 0x3c],
                };
                for level in 0..levels {
                    let [w, h] = [(size[0] >> level).max(1), (size[1] >> level).max(1)];
                    let data = texel.repeat((w * h * o.layers) as usize);
                    queue.write_texture(
                        TexelCopyTextureInfo {
                            texture: &texture,
                            mip_level: level,
                            origin: default(),
                            aspect: TextureAspect::All,
                        },
                        &data,
                        TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(w * texel.len() as u32),
                            rows_per_image: Some(h),
                        },
                        Extent3d {
                            width: w,
                            height: h,
                            depth_or_array_layers: o.layers,
                        },
                    );
                }
            }
            Object::Texture {
                texture,
                size,
                levels,
                layers: o.layers,
            }
        }
        ObjectKind::UniformBuffer | ObjectKind::StorageBuffer => {
            let size = match o.size {
                ObjectSize::ConstantsLayout => manifest.constants.size,
                ObjectSize::Bytes(n) => n,
                _ => return Err(format!("object `{}`: buffer size {:?}", o.name, o.size)),
            };
            let usage = if o.kind == ObjectKind::UniformBuffer {
                BufferUsages::UNIFORM
            } else {
                BufferUsages::STORAGE
            };
            // wgpu zero-initialises buffers, which is `Init::Zero`.
            Object::Buffer(device.create_buffer(&BufferDescriptor {
                label: Some(&o.name),
                size: size as u64,
                usage: usage | BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }))
        }
        ObjectKind::LinearClampSampler => Object::Sampler,
    })
}

/// The view a bind names, of the binding's dimensionality; a missing level takes the
/// fallback object's level 0, as the manifest says.
pub(crate) fn view_of(
    objects: &BTreeMap<String, Object>,
    b: &Bind,
    dim: TextureDim,
) -> Result<TextureView, String> {
    let mut name = b.object.as_str();
    let mut level = b.level;
    if let (Some(l), Some(fallback), Some(Object::Texture { levels, .. })) =
        (b.level, &b.fallback, objects.get(name))
    {
        if l >= *levels {
            name = fallback;
            level = Some(0);
        }
    }
    match objects.get(name) {
        Some(Object::Caller(view)) => Ok(view.clone()),
        Some(Object::Texture {
            texture,
            levels,
            layers,
            ..
        }) => {
            let (base, count) = match level {
                Some(l) if l < *levels => (l, 1),
                Some(l) => return Err(format!("level {l} of `{name}` ({levels} levels)")),
                None => (0, *levels),
            };
            let (dimension, first, count_layers) = match (dim, b.layer) {
                (_, Some(l)) => (TextureViewDimension::D2, l, 1),
                (TextureDim::D2, None) => (TextureViewDimension::D2, 0, 1),
                (TextureDim::D2Array, None) => (TextureViewDimension::D2Array, 0, *layers),
            };
            Ok(texture.create_view(&TextureViewDescriptor {
                label: Some(name),
                dimension: Some(dimension),
                base_mip_level: base,
                mip_level_count: Some(count),
                base_array_layer: first,
                array_layer_count: Some(count_layers),
                ..default()
            }))
        }
        _ => Err(format!("texture `{name}`")),
    }
}
