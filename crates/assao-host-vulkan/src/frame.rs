//! One frame: the objects its steps bind (`objects.rs`), every step dispatched or drawn with the
//! views its binds name, and the `output` object (and any texture asked for) read back.

use crate::device::Buffer;
use crate::objects::{copy_region, texel_bytes, Object};
use crate::{Error, Host};
use ash::vk;
use assao_manifest::{
    Area, BindingKind, DepthPrecision, NormalSource, StorageFormat, TextureDim, Work,
};
use std::collections::BTreeMap;

/// One frame's inputs.
pub struct FrameInput<'a> {
    /// A preset of the bundle, by name.
    pub preset: &'a str,
    /// Supplied normals, W×H RGBA8 (decoded by the constants' unpack terms); `None`:
    /// reconstructed from depth.
    pub normals: Option<&'a [[u8; 4]]>,
    pub depth_precision: DepthPrecision,
    pub viewport: [u32; 2],
    /// Device depth, W×H, row-major, top row first.
    pub depth: &'a [f32],
    /// The uniform buffer's bytes, laid out as the manifest's `constants` say.
    pub constants: &'a [u8],
    /// The `blur_pass_count` setting: selects the frame schedule.
    pub blur_pass_count: u32,
}

/// The AO bytes and the textures read back, by name.
pub type FrameOutput = (Vec<u8>, BTreeMap<String, Vec<u8>>);

fn bytes_of<T: Copy>(v: &[T]) -> &[u8] {
    // SAFETY: plain-old-data slices (f32, [u8; 4]) viewed as bytes.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), std::mem::size_of_val(v)) }
}

impl Host {
    /// Runs one frame of `input.preset` and returns the AO (the `output` object's R channel),
    /// W×H bytes, row-major.
    pub fn run_frame(&mut self, input: &FrameInput) -> Result<Vec<u8>, Error> {
        Ok(self.run_frame_reading(input, &[])?.0)
    }

    /// [`Host::run_frame`], also reading back level 0 of the textures named in `reads` (every
    /// layer, tightly packed, layer after layer) as they are at the end of the frame.
    pub fn run_frame_reading(
        &mut self,
        input: &FrameInput,
        reads: &[&str],
    ) -> Result<FrameOutput, Error> {
        let normals = if input.normals.is_some() {
            NormalSource::Supplied
        } else {
            NormalSource::Reconstructed
        };
        let stage = self.shaders.stage();
        let (perm, frame) = self
            .manifest
            .frame(
                input.preset,
                normals,
                input.depth_precision,
                stage,
                input.blur_pass_count,
            )
            .map_err(Error::Missing)?;
        let depth_format = perm.depth_format;
        let frame = frame.clone();
        self.manifest
            .check_inputs(
                input.viewport,
                input.depth.len(),
                input.normals.map(<[_]>::len),
                input.constants.len(),
            )
            .map_err(Error::Missing)?;

        // Which objects the frame binds, and as what (the image usages follow).
        let mut usage: BTreeMap<String, vk::ImageUsageFlags> = BTreeMap::new();
        for step in &frame.steps {
            let module = self
                .manifest
                .module(&step.module)
                .ok_or_else(|| Error::Missing(format!("module `{}`", step.module)))?;
            for b in &step.binds {
                let kind = module
                    .bindings
                    .iter()
                    .find(|x| x.binding == b.at)
                    .ok_or_else(|| {
                        Error::Missing(format!("binding {} in module `{}`", b.at, module.slug))
                    })?
                    .kind;
                let u = match kind {
                    BindingKind::Texture { .. } => vk::ImageUsageFlags::SAMPLED,
                    BindingKind::StorageTexture { .. } => vk::ImageUsageFlags::STORAGE,
                    _ => vk::ImageUsageFlags::empty(),
                };
                for name in std::iter::once(&b.object).chain(&b.fallback) {
                    *usage.entry(name.clone()).or_default() |= u;
                }
            }
            for t in &step.targets {
                *usage.entry(t.object.clone()).or_default() |=
                    vk::ImageUsageFlags::COLOR_ATTACHMENT;
            }
        }
        usage.entry("output".into()).or_default();

        let mut objects: BTreeMap<String, Object> = BTreeMap::new();
        let result = self.record_frame(
            input,
            &frame.steps,
            &usage,
            depth_format,
            &mut objects,
            reads,
        );
        for (_, o) in std::mem::take(&mut objects) {
            match o {
                Object::Texture(t) => self.device.destroy_image(t.image),
                Object::Buffer(b) => self.device.destroy_buffer(b),
                Object::Sampler => {}
            }
        }
        result
    }

    fn record_frame(
        &mut self,
        input: &FrameInput,
        steps: &[assao_manifest::StepEntry],
        usage: &BTreeMap<String, vk::ImageUsageFlags>,
        depth_format: StorageFormat,
        objects: &mut BTreeMap<String, Object>,
        reads: &[&str],
    ) -> Result<FrameOutput, Error> {
        for (name, &u) in usage {
            let entry = self.object_entry(name)?.clone();
            let object = self.create_object(&entry, u, input.viewport, depth_format)?;
            objects.insert(name.clone(), object);
        }
        // Staging: the caller's inputs, and the readback of the output.
        let [w, h] = input.viewport;
        let mut staging = Vec::new();
        let mut upload = |name: &str, bytes: &[u8]| -> Result<(), Error> {
            if objects.contains_key(name) {
                let b = self
                    .device
                    .buffer(bytes.len() as u64, vk::BufferUsageFlags::TRANSFER_SRC)?;
                self.device.write(&b, 0, bytes)?;
                staging.push((name.to_owned(), b));
            }
            Ok(())
        };
        upload("source_depth", bytes_of(input.depth))?;
        if let Some(n) = input.normals {
            upload("normals", bytes_of(n))?;
        }
        let readback = self
            .device
            .buffer(w as u64 * h as u64 * 4, vk::BufferUsageFlags::TRANSFER_DST)?;
        if let Some(Object::Buffer(b)) = objects.get("constants") {
            self.device.write(b, 0, input.constants)?;
        }
        let mut extra: Vec<(String, Buffer)> = Vec::new();
        for &name in reads {
            let Some(Object::Texture(t)) = objects.get(name) else {
                return Err(Error::Missing(format!("texture `{name}` in this frame")));
            };
            let bytes =
                t.size[0] as u64 * t.size[1] as u64 * t.layers as u64 * texel_bytes(t.format);
            extra.push((
                name.to_owned(),
                self.device
                    .buffer(bytes, vk::BufferUsageFlags::TRANSFER_DST)?,
            ));
        }

        // Pipelines first (they borrow `self` mutably), then the frame's views and sets.
        for step in steps {
            self.pipeline(&step.module)?;
        }
        let field = |name: &str| self.manifest.constants.read_uvec2(input.constants, name);
        let level_size = |name: &str, level: u32| -> Option<[u32; 2]> {
            match objects.get(name)? {
                Object::Texture(t) => {
                    Some([(t.size[0] >> level).max(1), (t.size[1] >> level).max(1)])
                }
                _ => None,
            }
        };
        let depth_levels = match objects.get("depths") {
            Some(Object::Texture(t)) => t.levels,
            _ => 0,
        };

        let d = &self.device.device;
        let pool_sizes = [
            vk::DescriptorType::UNIFORM_BUFFER,
            vk::DescriptorType::SAMPLED_IMAGE,
            vk::DescriptorType::STORAGE_IMAGE,
            vk::DescriptorType::SAMPLER,
            vk::DescriptorType::STORAGE_BUFFER,
        ]
        .map(|ty| vk::DescriptorPoolSize {
            ty,
            // The HLSL sampler heap takes its whole length in every set that has it.
            descriptor_count: steps.len() as u32
                * if ty == vk::DescriptorType::SAMPLER {
                    4096
                } else {
                    16
                },
        });
        // SAFETY: the pool and views live until the submission below completed.
        let pool = unsafe {
            d.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default()
                    .max_sets(steps.len() as u32)
                    .pool_sizes(&pool_sizes),
                None,
            )?
        };
        let mut views: Vec<vk::ImageView> = Vec::new();
        let mut recorded: Vec<Recorded> = Vec::new();
        let outcome = (|| -> Result<(), Error> {
            for step in steps {
                if step.needs_levels.is_some_and(|n| depth_levels < n) {
                    continue;
                }
                let module = self.manifest.module(&step.module).expect("checked above");
                let pipeline = &self.pipelines[&step.module];
                let work = match &step.work {
                    Work::Dispatch {
                        extent,
                        per_group,
                        z,
                    } => {
                        let r = area(extent, &field, &level_size)?;
                        Resolved::Dispatch([
                            (r[2] - r[0]).div_ceil(per_group[0]),
                            (r[3] - r[1]).div_ceil(per_group[1]),
                            *z,
                        ])
                    }
                    Work::Draw { size, scissor } => {
                        let r = area(size, &field, &level_size)?;
                        let s = match scissor {
                            Some(s) => area(s, &field, &level_size)?,
                            None => r,
                        };
                        let mut targets = Vec::new();
                        for t in &step.targets {
                            let view = self.view(objects, t, TextureDim::D2)?;
                            views.push(view);
                            targets.push(view);
                        }
                        Resolved::Draw {
                            size: [r[2] - r[0], r[3] - r[1]],
                            scissor: s,
                            targets,
                        }
                    }
                };
                // SAFETY: allocation from the pool sized for every step.
                let set = unsafe {
                    d.allocate_descriptor_sets(
                        &vk::DescriptorSetAllocateInfo::default()
                            .descriptor_pool(pool)
                            .set_layouts(&[pipeline.set_layout]),
                    )?[0]
                };
                let mut images = Vec::new();
                let mut buffers = Vec::new();
                let mut kinds = Vec::new();
                for b in &step.binds {
                    let binding = module
                        .bindings
                        .iter()
                        .find(|x| x.binding == b.at)
                        .expect("checked above");
                    kinds.push((b.at, binding.kind));
                    match binding.kind {
                        BindingKind::Texture { dim, .. }
                        | BindingKind::StorageTexture { dim, .. } => {
                            let view = self.view(objects, b, dim)?;
                            views.push(view);
                            images.push((
                                b.at,
                                vk::DescriptorImageInfo::default()
                                    .image_view(view)
                                    .image_layout(vk::ImageLayout::GENERAL),
                            ));
                        }
                        BindingKind::Sampler => images.push((
                            b.at,
                            vk::DescriptorImageInfo::default().sampler(self.sampler),
                        )),
                        BindingKind::Uniform { .. } | BindingKind::LoadCounter { .. } => {
                            let Some(Object::Buffer(buf)) = objects.get(&b.object) else {
                                return Err(Error::Missing(format!("buffer `{}`", b.object)));
                            };
                            // A block of a blocks buffer (`draw_params`), or the whole buffer.
                            let (offset, range) = match (b.block, binding.kind) {
                                (Some(block), BindingKind::Uniform { size }) => {
                                    ((block * self.block_stride(size)) as u64, size as u64)
                                }
                                _ => (0, vk::WHOLE_SIZE),
                            };
                            buffers.push((
                                b.at,
                                vk::DescriptorBufferInfo::default()
                                    .buffer(buf.buffer)
                                    .offset(offset)
                                    .range(range),
                            ));
                        }
                    }
                }
                // The HLSL sampler heap: the linear-clamp sampler in every slot.
                let heap_images: Vec<vk::DescriptorImageInfo> = pipeline
                    .heap
                    .as_ref()
                    .map(|h| {
                        (0..h.size)
                            .map(|_| vk::DescriptorImageInfo::default().sampler(self.sampler))
                            .collect()
                    })
                    .unwrap_or_default();
                let heap_index = pipeline.heap.as_ref().map(|h| {
                    [vk::DescriptorBufferInfo::default()
                        .buffer(h.index.buffer)
                        .offset(0)
                        .range(vk::WHOLE_SIZE)]
                });
                let mut writes: Vec<vk::WriteDescriptorSet> = Vec::new();
                for &(at, kind) in &kinds {
                    let Some(&slot) = pipeline.slots.get(&at) else {
                        // A sampler the HLSL reaches through the heap.
                        continue;
                    };
                    let write = vk::WriteDescriptorSet::default()
                        .dst_set(set)
                        .dst_binding(slot)
                        .descriptor_type(crate::descriptor_type(kind));
                    writes.push(match images.iter().find(|(a, _)| *a == at) {
                        Some((_, info)) => write.image_info(std::slice::from_ref(info)),
                        None => write.buffer_info(std::slice::from_ref(
                            &buffers.iter().find(|(a, _)| *a == at).expect("a buffer").1,
                        )),
                    });
                }
                if let (Some(h), Some(index)) = (&pipeline.heap, &heap_index) {
                    writes.push(
                        vk::WriteDescriptorSet::default()
                            .dst_set(set)
                            .dst_binding(h.binding)
                            .descriptor_type(vk::DescriptorType::SAMPLER)
                            .image_info(&heap_images),
                    );
                    writes.push(
                        vk::WriteDescriptorSet::default()
                            .dst_set(set)
                            .dst_binding(h.index_binding)
                            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                            .buffer_info(index),
                    );
                }
                // SAFETY: every write names a binding of the set's layout with its type.
                unsafe { d.update_descriptor_sets(&writes, &[]) };
                recorded.push(Recorded {
                    pipeline: pipeline.pipeline,
                    layout: pipeline.layout,
                    set,
                    work,
                });
            }
            Ok(())
        })();

        let submitted = outcome.and_then(|()| {
            self.device.submit(|cmd| {
                // SAFETY: recording into a command buffer in the recording state; every
                // object outlives the submission.
                unsafe {
                    self.record_prologue(cmd, objects, &staging);
                    for r in &recorded {
                        let point = match r.work {
                            Resolved::Dispatch(_) => vk::PipelineBindPoint::COMPUTE,
                            Resolved::Draw { .. } => vk::PipelineBindPoint::GRAPHICS,
                        };
                        d.cmd_bind_pipeline(cmd, point, r.pipeline);
                        d.cmd_bind_descriptor_sets(cmd, point, r.layout, 0, &[r.set], &[]);
                        match &r.work {
                            Resolved::Dispatch(groups) => {
                                if groups.iter().all(|&g| g > 0) {
                                    d.cmd_dispatch(cmd, groups[0], groups[1], groups[2]);
                                }
                            }
                            Resolved::Draw {
                                size,
                                scissor,
                                targets,
                            } => draw(d, cmd, *size, *scissor, targets),
                        }
                        barrier(d, cmd);
                    }
                    if let Some(Object::Texture(out)) = objects.get("output") {
                        d.cmd_copy_image_to_buffer(
                            cmd,
                            out.image.image,
                            vk::ImageLayout::GENERAL,
                            readback.buffer,
                            &[copy_region(out.size)],
                        );
                    }
                    for (name, b) in &extra {
                        if let Some(Object::Texture(t)) = objects.get(name) {
                            let mut region = copy_region(t.size);
                            region.image_subresource.layer_count = t.layers;
                            d.cmd_copy_image_to_buffer(
                                cmd,
                                t.image.image,
                                vk::ImageLayout::GENERAL,
                                b.buffer,
                                &[region],
                            );
                        }
                    }
                }
            })
        });
        // SAFETY: the submission completed (or was never made).
        unsafe {
            for v in views {
                d.destroy_image_view(v, None);
            }
            d.destroy_descriptor_pool(pool, None);
        }
        for (_, b) in staging {
            self.device.destroy_buffer(b);
        }
        let out = submitted.and_then(|()| self.device.read(&readback));
        self.device.destroy_buffer(readback);
        let mut read = BTreeMap::new();
        for (name, b) in extra {
            let bytes = self.device.read(&b);
            self.device.destroy_buffer(b);
            read.insert(name, bytes?);
        }
        Ok((out?.chunks_exact(4).map(|p| p[0]).collect(), read))
    }
}

/// One recorded step.
struct Recorded {
    pipeline: vk::Pipeline,
    layout: vk::PipelineLayout,
    set: vk::DescriptorSet,
    work: Resolved,
}

/// A step's work with its sizes resolved.
enum Resolved {
    Dispatch([u32; 3]),
    Draw {
        size: [u32; 2],
        scissor: [u32; 4],
        targets: Vec<vk::ImageView>,
    },
}

/// One full-screen triangle into `targets` (loaded and stored: outside the scissor they keep
/// what they hold), viewport the whole target, under `scissor`.
unsafe fn draw(
    d: &ash::Device,
    cmd: vk::CommandBuffer,
    size: [u32; 2],
    scissor: [u32; 4],
    targets: &[vk::ImageView],
) {
    if size[0] == 0 || size[1] == 0 || scissor[2] <= scissor[0] || scissor[3] <= scissor[1] {
        return;
    }
    let attachments: Vec<vk::RenderingAttachmentInfo> = targets
        .iter()
        .map(|&view| {
            vk::RenderingAttachmentInfo::default()
                .image_view(view)
                .image_layout(vk::ImageLayout::GENERAL)
                .load_op(vk::AttachmentLoadOp::LOAD)
                .store_op(vk::AttachmentStoreOp::STORE)
        })
        .collect();
    let extent = vk::Extent2D {
        width: size[0],
        height: size[1],
    };
    d.cmd_begin_rendering(
        cmd,
        &vk::RenderingInfo::default()
            .render_area(vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent,
            })
            .layer_count(1)
            .color_attachments(&attachments),
    );
    d.cmd_set_viewport(
        cmd,
        0,
        &[vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: size[0] as f32,
            height: size[1] as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }],
    );
    d.cmd_set_scissor(
        cmd,
        0,
        &[vk::Rect2D {
            offset: vk::Offset2D {
                x: scissor[0] as i32,
                y: scissor[1] as i32,
            },
            extent: vk::Extent2D {
                width: scissor[2] - scissor[0],
                height: scissor[3] - scissor[1],
            },
        }],
    );
    d.cmd_draw(cmd, 3, 1, 0, 0);
    d.cmd_end_rendering(cmd);
}

/// A full memory barrier: every earlier write is visible to every later access.
pub(crate) unsafe fn barrier(d: &ash::Device, cmd: vk::CommandBuffer) {
    d.cmd_pipeline_barrier(
        cmd,
        vk::PipelineStageFlags::ALL_COMMANDS,
        vk::PipelineStageFlags::ALL_COMMANDS,
        vk::DependencyFlags::empty(),
        &[vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::MEMORY_WRITE)
            .dst_access_mask(vk::AccessFlags::MEMORY_READ | vk::AccessFlags::MEMORY_WRITE)],
        &[],
        &[],
    );
}

fn area(
    a: &Area,
    field: &impl Fn(&str) -> Option<[u32; 2]>,
    level_size: &impl Fn(&str, u32) -> Option<[u32; 2]>,
) -> Result<[u32; 4], Error> {
    a.rect(field, level_size)
        .filter(|r| r[0] <= r[2] && r[1] <= r[3])
        .ok_or_else(|| Error::Missing(format!("the area {a:?} in the constants or objects")))
}
