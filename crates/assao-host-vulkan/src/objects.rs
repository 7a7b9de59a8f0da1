//! The frame's objects: textures, buffers and the sampler created as the manifest describes
//! them, the views a bind names, and the first commands of a frame (every image to `GENERAL`,
//! the caller's inputs uploaded, the initial contents written).

use crate::device::{Buffer, Image};
use crate::frame::barrier;
use crate::{Error, Host};
use ash::vk;
use assao_manifest::{
    Bind, FormatRule, Init, ObjectEntry, ObjectKind, ObjectSize, StorageFormat, TextureDim,
};
use std::collections::BTreeMap;

pub(crate) fn vk_format(f: StorageFormat) -> vk::Format {
    match f {
        StorageFormat::R16Float => vk::Format::R16_SFLOAT,
        StorageFormat::R32Float => vk::Format::R32_SFLOAT,
        StorageFormat::Rgba8Unorm => vk::Format::R8G8B8A8_UNORM,
        StorageFormat::Rgba16Float => vk::Format::R16G16B16A16_SFLOAT,
    }
}

/// Bytes of one texel.
pub(crate) fn texel_bytes(f: vk::Format) -> u64 {
    match f {
        vk::Format::R16_SFLOAT => 2,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        _ => 4,
    }
}

/// A texture object as created for this frame.
pub(crate) struct Texture {
    pub image: Image,
    pub size: [u32; 2],
    pub levels: u32,
    pub layers: u32,
    pub format: vk::Format,
}

pub(crate) enum Object {
    Texture(Texture),
    Buffer(Buffer),
    Sampler,
}

impl Host {
    pub(crate) fn object_entry(&self, name: &str) -> Result<&ObjectEntry, Error> {
        self.manifest
            .object(name)
            .ok_or_else(|| Error::Missing(format!("object `{name}`")))
    }

    pub(crate) fn create_object(
        &self,
        o: &ObjectEntry,
        usage: vk::ImageUsageFlags,
        viewport: [u32; 2],
        depth_format: StorageFormat,
    ) -> Result<Object, Error> {
        let transfer = vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC;
        Ok(match o.kind {
            ObjectKind::Texture2D | ObjectKind::Texture2DArray => {
                let size = o
                    .size
                    .texels(viewport)
                    .ok_or_else(|| Error::Missing(format!("texture size of `{}`", o.name)))?;
                let levels = o.mips.count(size);
                let format = match o.format {
                    FormatRule::Fixed(f) => vk_format(f),
                    FormatRule::DepthPrecision => vk_format(depth_format),
                    // The host's own choice for what the caller supplies.
                    FormatRule::Caller if o.name == "source_depth" => vk::Format::R32_SFLOAT,
                    FormatRule::Caller => vk::Format::R8G8B8A8_UNORM,
                    FormatRule::None => {
                        return Err(Error::Missing(format!("format of `{}`", o.name)))
                    }
                };
                let image = self
                    .device
                    .image(format, size, o.layers, levels, usage | transfer)?;
                Object::Texture(Texture {
                    image,
                    size,
                    levels,
                    layers: o.layers,
                    format,
                })
            }
            ObjectKind::UniformBuffer | ObjectKind::StorageBuffer => {
                let size = match o.size {
                    ObjectSize::ConstantsLayout => self.manifest.constants.size,
                    ObjectSize::Bytes(n) => n,
                    ObjectSize::Blocks { count, size } => count * self.block_stride(size),
                    _ => return Err(Error::Missing(format!("buffer size of `{}`", o.name))),
                };
                let kind = if o.kind == ObjectKind::UniformBuffer {
                    vk::BufferUsageFlags::UNIFORM_BUFFER
                } else {
                    vk::BufferUsageFlags::STORAGE_BUFFER
                };
                let buffer = self
                    .device
                    .buffer(size as u64, kind | vk::BufferUsageFlags::TRANSFER_DST)?;
                if let (Init::BlockIndex, ObjectSize::Blocks { count, size }) = (o.init, o.size) {
                    let stride = self.block_stride(size);
                    for b in 0..count {
                        self.device.write(
                            &buffer,
                            (b * stride) as u64,
                            &(b as i32).to_le_bytes(),
                        )?;
                    }
                }
                Object::Buffer(buffer)
            }
            ObjectKind::LinearClampSampler => Object::Sampler,
        })
    }

    /// A uniform block's stride: its size rounded up to the offset alignment.
    pub(crate) fn block_stride(&self, size: u32) -> u32 {
        let align = self.device.limits.min_uniform_buffer_offset_alignment as u32;
        size.next_multiple_of(align.max(1))
    }

    /// The view a bind names, of the binding's dimensionality.
    pub(crate) fn view(
        &self,
        objects: &BTreeMap<String, Object>,
        b: &Bind,
        dim: TextureDim,
    ) -> Result<vk::ImageView, Error> {
        let texture = |name: &str| match objects.get(name) {
            Some(Object::Texture(t)) => Ok(t),
            _ => Err(Error::Missing(format!("texture `{name}`"))),
        };
        let mut t = texture(&b.object)?;
        let mut level = b.level;
        if let (Some(l), Some(fallback)) = (b.level, &b.fallback) {
            if l >= t.levels {
                t = texture(fallback)?;
                level = Some(0);
            }
        }
        let (base, count) = match level {
            Some(l) if l < t.levels => (l, 1),
            Some(l) => {
                return Err(Error::Missing(format!(
                    "level {l} of `{}` ({} levels)",
                    b.object, t.levels
                )))
            }
            None => (0, t.levels),
        };
        let (view_type, layers) = match (dim, b.layer) {
            (_, Some(l)) => (vk::ImageViewType::TYPE_2D, (l, 1)),
            (TextureDim::D2, None) => (vk::ImageViewType::TYPE_2D, (0, 1)),
            (TextureDim::D2Array, None) => (vk::ImageViewType::TYPE_2D_ARRAY, (0, t.layers)),
        };
        // SAFETY: a view of an existing image within its levels and layers.
        Ok(unsafe {
            self.device.device.create_image_view(
                &vk::ImageViewCreateInfo::default()
                    .image(t.image.image)
                    .view_type(view_type)
                    .format(t.format)
                    .subresource_range(vk::ImageSubresourceRange {
                        aspect_mask: vk::ImageAspectFlags::COLOR,
                        base_mip_level: base,
                        level_count: count,
                        base_array_layer: layers.0,
                        layer_count: layers.1,
                    }),
                None,
            )?
        })
    }

    /// Every image to `GENERAL`, the caller's inputs uploaded, the initial contents the
    /// manifest asks for written.
    pub(crate) unsafe fn record_prologue(
        &self,
        cmd: vk::CommandBuffer,
        objects: &BTreeMap<String, Object>,
        staging: &[(String, Buffer)],
    ) {
        let d = &self.device.device;
        let to_general: Vec<vk::ImageMemoryBarrier> = objects
            .values()
            .filter_map(|o| match o {
                Object::Texture(t) => Some(
                    vk::ImageMemoryBarrier::default()
                        .dst_access_mask(
                            vk::AccessFlags::MEMORY_WRITE | vk::AccessFlags::MEMORY_READ,
                        )
                        .old_layout(vk::ImageLayout::UNDEFINED)
                        .new_layout(vk::ImageLayout::GENERAL)
                        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .image(t.image.image)
                        .subresource_range(whole(t)),
                ),
                _ => None,
            })
            .collect();
        d.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::TOP_OF_PIPE,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &to_general,
        );
        for (name, b) in staging {
            if let Some(Object::Texture(t)) = objects.get(name) {
                d.cmd_copy_buffer_to_image(
                    cmd,
                    b.buffer,
                    t.image.image,
                    vk::ImageLayout::GENERAL,
                    &[copy_region(t.size)],
                );
            }
        }
        for (name, o) in objects {
            let init = self
                .manifest
                .object(name)
                .map_or(Init::Undefined, |e| e.init);
            match (o, init) {
                (Object::Texture(t), Init::Ones) => d.cmd_clear_color_image(
                    cmd,
                    t.image.image,
                    vk::ImageLayout::GENERAL,
                    &vk::ClearColorValue { float32: [1.0; 4] },
                    &[whole(t)],
                ),
                (Object::Texture(t), Init::Zero) => d.cmd_clear_color_image(
                    cmd,
                    t.image.image,
                    vk::ImageLayout::GENERAL,
                    &vk::ClearColorValue::default(),
                    &[whole(t)],
                ),
                (Object::Buffer(b), Init::Zero) => {
                    d.cmd_fill_buffer(cmd, b.buffer, 0, vk::WHOLE_SIZE, 0)
                }
                _ => {}
            }
        }
        barrier(d, cmd);
    }
}

pub(crate) fn whole(t: &Texture) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: t.levels,
        base_array_layer: 0,
        layer_count: t.layers,
    }
}

pub(crate) fn copy_region(size: [u32; 2]) -> vk::BufferImageCopy {
    vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D {
            width: size[0],
            height: size[1],
            depth: 1,
        })
}
