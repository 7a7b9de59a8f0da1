//! A foreign host for bundles: runs the compute path's SPIR-V (`modules/*.spv`) through raw
//! Vulkan with `ash`, reading **only the bundle directory** through the typed manifest
//! ([`assao_manifest::Manifest`]). It shares no code with `assao-runtime` and does not know
//! what any pass does: every object's size, layers, MIP levels, format and initial contents,
//! every descriptor set layout, the pass order, what each binding takes and each dispatch's
//! size come from the manifest.
//!
//! ```no_run
//! use assao_host_vulkan::{FrameInput, Host};
//! // A bundle from `assao build --out bundle`, a frame from
//! // `assao inputs --scene clutter --size 96x64 --out frame`.
//! let mut host = Host::new("bundle".as_ref(), true)?;
//! let depth: Vec<f32> = std::fs::read("frame/depth.f32")?
//!     .chunks_exact(4)
//!     .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
//!     .collect();
//! let constants = std::fs::read("frame/constants/high.reconstructed.bin")?;
//! let ao = host.run_frame(&FrameInput {
//!     preset: "high",
//!     normals: None,
//!     depth_precision: assao_manifest::DepthPrecision::F32,
//!     viewport: [96, 64],
//!     depth: &depth,
//!     constants: &constants,
//!     blur_pass_count: 2,
//! })?;
//! assert_eq!(ao.len(), 96 * 64);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! What the host chooses itself, as any engine would: the caller inputs' formats (depth as
//! `R32_SFLOAT`, normals as `R8G8B8A8_UNORM`), the `GENERAL` image layout for every image, and
//! a full memory barrier between dispatches.
//!
//! Invariants:
//! - Depends on `assao-manifest` and `ash` only; calls no function of the toolkit that decides
//!   anything about the effect (the manifest's own size and MIP rules excepted).
//! - With `validation`, the Khronos validation layer checks every call, and a frame that
//!   produced a validation message fails ([`take_validation_messages`]).

mod device;
mod frame;
mod hlsl;
mod objects;

pub use device::take_validation_messages;
pub use frame::{FrameInput, FrameOutput};

use ash::vk;
use assao_manifest::{BindingKind, Manifest, ManifestError, ShaderStage, Stage, Target};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What can go wrong running a bundle.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    #[error("{path}: {message}")]
    Bundle { path: String, message: String },
    #[error("the manifest has no {0}")]
    Missing(String),
    #[error("Vulkan: {0}")]
    Vulkan(String),
}

impl From<vk::Result> for Error {
    fn from(e: vk::Result) -> Error {
        Error::Vulkan(e.to_string())
    }
}

/// Which of the bundle's files the host runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shaders {
    /// The compute modules' SPIR-V (`.spv`), as shipped.
    Spirv,
    /// The fragment modules' SPIR-V (vertex and fragment entry points in one file): the
    /// fragment path, drawn with dynamic rendering.
    FragmentSpirv,
    /// HLSL compiled to SPIR-V by glslang at pipeline creation: the compute modules'
    /// (`Target::HlslSm51`, `Target::HlslSm60`) or the fragment modules' (`Target::HlslSm50`:
    /// vertex and pixel shader).
    Hlsl(Target),
}

impl Shaders {
    /// The bundle stage these shaders run.
    pub fn stage(self) -> Stage {
        match self {
            Shaders::Spirv | Shaders::Hlsl(Target::HlslSm51 | Target::HlslSm60) => Stage::Compute,
            _ => Stage::Fragment,
        }
    }

    fn target(self) -> Target {
        match self {
            Shaders::Spirv | Shaders::FragmentSpirv => Target::Spirv,
            Shaders::Hlsl(t) => t,
        }
    }
}

struct Pipeline {
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    /// The Vulkan binding of each manifest binding (by `@binding`); samplers reached through
    /// the HLSL sampler heap have none.
    slots: BTreeMap<u32, u32>,
    heap: Option<Heap>,
}

/// naga's HLSL sampler heap as bound here: the heap's binding, whose every slot holds the
/// linear-clamp sampler (the effect has no other), and the index buffer's, whose entries for
/// the module's samplers say [`HEAP_SLOT`] (the rest 0). One sampler in every slot, because
/// lavapipe (Mesa 22.3) reads slot 0 whatever the index: with the sampler in slot 5 only and a
/// nearest one elsewhere, its blurs came out nearest-filtered.
struct Heap {
    binding: u32,
    size: u32,
    index_binding: u32,
    index: device::Buffer,
}

/// The heap slot the index buffer names for every sampler binding.
const HEAP_SLOT: u32 = 5;

/// A Vulkan device with one bundle loaded; pipelines are created on first use, once.
pub struct Host {
    dir: PathBuf,
    manifest: Manifest,
    shaders: Shaders,
    pipelines: BTreeMap<String, Pipeline>,
    sampler: vk::Sampler,
    // Dropped last: everything above was created from it.
    device: device::Device,
}

/// A binding kind's descriptor type.
fn descriptor_type(kind: BindingKind) -> vk::DescriptorType {
    match kind {
        BindingKind::Uniform { .. } => vk::DescriptorType::UNIFORM_BUFFER,
        BindingKind::Texture { .. } => vk::DescriptorType::SAMPLED_IMAGE,
        BindingKind::StorageTexture { .. } => vk::DescriptorType::STORAGE_IMAGE,
        BindingKind::Sampler => vk::DescriptorType::SAMPLER,
        BindingKind::LoadCounter { .. } => vk::DescriptorType::STORAGE_BUFFER,
    }
}

impl Host {
    /// Opens the bundle in `dir` on the first Vulkan device with a compute queue;
    /// `validation` enables the Khronos validation layer (an error if it is not installed).
    pub fn new(dir: &Path, validation: bool) -> Result<Host, Error> {
        Host::with_shaders(dir, validation, Shaders::Spirv)
    }

    /// [`Host::new`] running the bundle's `shaders`.
    pub fn with_shaders(dir: &Path, validation: bool, shaders: Shaders) -> Result<Host, Error> {
        if let Shaders::Hlsl(t) = shaders {
            if !matches!(t, Target::HlslSm50 | Target::HlslSm51 | Target::HlslSm60) {
                return Err(Error::Missing(format!("an HLSL target {}", t.name())));
            }
        }
        let manifest = Manifest::read_dir(dir)?;
        let device = device::Device::new(validation)?;
        // SAFETY: a plain sampler: linear min/mag (the manifest's `LinearClampSampler` object
        // kind), nearest MIP, clamp-to-edge.
        let sampler = unsafe {
            let clamp = vk::SamplerAddressMode::CLAMP_TO_EDGE;
            device.device.create_sampler(
                &vk::SamplerCreateInfo::default()
                    .mag_filter(vk::Filter::LINEAR)
                    .min_filter(vk::Filter::LINEAR)
                    .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
                    .address_mode_u(clamp)
                    .address_mode_v(clamp)
                    .address_mode_w(clamp)
                    .max_lod(vk::LOD_CLAMP_NONE),
                None,
            )
        };
        Ok(Host {
            dir: dir.to_owned(),
            manifest,
            shaders,
            pipelines: BTreeMap::new(),
            sampler: sampler?,
            device,
        })
    }

    /// The device's name and driver, as Vulkan reports them.
    pub fn adapter(&self) -> String {
        format!("{} ({})", self.device.name, self.device.driver)
    }

    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// The compute pipeline of module `slug`, from its SPIR-V (or HLSL) file and bindings.
    fn pipeline(&mut self, slug: &str) -> Result<&Pipeline, Error> {
        if !self.pipelines.contains_key(slug) {
            let pipeline = self.create_pipeline(slug)?;
            self.pipelines.insert(slug.to_owned(), pipeline);
        }
        Ok(&self.pipelines[slug])
    }

    fn create_pipeline(&self, slug: &str) -> Result<Pipeline, Error> {
        let module = self
            .manifest
            .module(slug)
            .ok_or_else(|| Error::Missing(format!("module `{slug}`")))?;
        let (file, entry_points) =
            module
                .file(self.shaders.target())
                .map_err(|message| Error::Bundle {
                    path: slug.to_owned(),
                    message,
                })?;
        let path = self.dir.join(file);
        let mut slots = BTreeMap::new();
        let mut heap = None;
        // Each entry point with its stage and code.
        let mut stages: Vec<(vk::ShaderStageFlags, Vec<u32>, std::ffi::CString)> = Vec::new();
        for ep in entry_points {
            let (flag, glslang) = match ep.stage {
                ShaderStage::Compute => (vk::ShaderStageFlags::COMPUTE, "comp"),
                ShaderStage::Vertex => (vk::ShaderStageFlags::VERTEX, "vert"),
                ShaderStage::Fragment => (vk::ShaderStageFlags::FRAGMENT, "frag"),
            };
            let words = match self.shaders {
                Shaders::Spirv | Shaders::FragmentSpirv => {
                    let bytes = std::fs::read(&path).map_err(|e| Error::Bundle {
                        path: path.display().to_string(),
                        message: e.to_string(),
                    })?;
                    ash::util::read_spv(&mut std::io::Cursor::new(&bytes)).map_err(|e| {
                        Error::Bundle {
                            path: path.display().to_string(),
                            message: format!("not SPIR-V: {e}"),
                        }
                    })?
                }
                Shaders::Hlsl(_) => hlsl::compile(&path, &ep.name, glslang)?,
            };
            let name = std::ffi::CString::new(ep.name.clone()).map_err(|_| Error::Bundle {
                path: file.to_owned(),
                message: "entry point name with a NUL byte".into(),
            })?;
            stages.push((flag, words, name));
        }
        if stages.is_empty() {
            return Err(Error::Missing(format!("entry point in `{file}`")));
        }
        let visibility = stages
            .iter()
            .fold(vk::ShaderStageFlags::empty(), |a, s| a | s.0);
        let mut bindings: Vec<vk::DescriptorSetLayoutBinding> = Vec::new();
        let layout_binding = |binding, ty, count| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(binding)
                .descriptor_type(ty)
                .descriptor_count(count)
                .stage_flags(visibility)
        };
        for b in &module.bindings {
            let slot = match self.shaders {
                Shaders::Spirv | Shaders::FragmentSpirv => b.binding,
                Shaders::Hlsl(_) if b.kind == BindingKind::Sampler => continue,
                Shaders::Hlsl(_) => match hlsl::register(&b.hlsl_register) {
                    Some((_, index, 0)) => index,
                    _ => {
                        return Err(Error::Bundle {
                            path: file.to_owned(),
                            message: format!(
                                "binding `{}`: register `{}` is not one of space 0",
                                b.name, b.hlsl_register
                            ),
                        })
                    }
                },
            };
            slots.insert(b.binding, slot);
            bindings.push(layout_binding(slot, descriptor_type(b.kind), 1));
        }
        if let Shaders::Hlsl(_) = self.shaders {
            let samplers: Vec<_> = module
                .bindings
                .iter()
                .filter_map(|b| b.hlsl_sampler_heap.as_ref())
                .collect();
            if let Some(first) = samplers.first() {
                let free = slots.values().max().map_or(0, |m| m + 1);
                // naga sizes the heap for D3D12 (2048 samplers); a Vulkan device may bind
                // fewer in one stage (lavapipe: 32), so the heap's array is shortened to the
                // limit. The index buffer names slots below it only.
                let size = first
                    .size
                    .min(self.device.limits.max_per_stage_descriptor_samplers);
                if size < first.size {
                    hlsl::shorten_array(&mut stages[0].1, &first.heap, size).map_err(
                        |message| Error::Bundle {
                            path: file.to_owned(),
                            message,
                        },
                    )?;
                }
                let words = &mut stages[0].1;
                for (name, binding) in [(&first.heap, free), (&first.index_buffer, free + 1)] {
                    if hlsl::rebind(words, name, (0, binding)) != 2 {
                        return Err(Error::Bundle {
                            path: file.to_owned(),
                            message: format!("glslang's SPIR-V has no variable `{name}` to bind"),
                        });
                    }
                }
                let entries = samplers.iter().map(|h| h.index).max().unwrap_or(0) + 1;
                let mut index = vec![0u32; entries as usize];
                for h in &samplers {
                    index[h.index as usize] = HEAP_SLOT;
                }
                let bytes: Vec<u8> = index.iter().flat_map(|v| v.to_le_bytes()).collect();
                let buffer = self
                    .device
                    .buffer(bytes.len() as u64, vk::BufferUsageFlags::STORAGE_BUFFER)?;
                self.device.write(&buffer, 0, &bytes)?;
                bindings.push(layout_binding(free, vk::DescriptorType::SAMPLER, size));
                bindings.push(layout_binding(
                    free + 1,
                    vk::DescriptorType::STORAGE_BUFFER,
                    1,
                ));
                heap = Some(Heap {
                    binding: free,
                    size,
                    index_binding: free + 1,
                    index: buffer,
                });
            }
        }
        let d = &self.device.device;
        // SAFETY: objects created from valid create infos; the shader module is destroyed
        // once the pipeline holds the code.
        unsafe {
            let set_layout = d.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
                None,
            )?;
            let set_layouts = [set_layout];
            let layout = d.create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts),
                None,
            )?;
            let mut shaders = Vec::new();
            for (_, words, _) in &stages {
                shaders.push(d.create_shader_module(
                    &vk::ShaderModuleCreateInfo::default().code(words),
                    None,
                )?);
            }
            let infos: Vec<vk::PipelineShaderStageCreateInfo> = stages
                .iter()
                .zip(&shaders)
                .map(|((flag, _, name), &shader)| {
                    vk::PipelineShaderStageCreateInfo::default()
                        .stage(*flag)
                        .module(shader)
                        .name(name)
                })
                .collect();
            let created = match self.shaders.stage() {
                Stage::Compute => d
                    .create_compute_pipelines(
                        vk::PipelineCache::null(),
                        &[vk::ComputePipelineCreateInfo::default()
                            .stage(infos[0])
                            .layout(layout)],
                        None,
                    )
                    .map_err(|(_, e)| e),
                Stage::Fragment => {
                    let formats: Vec<vk::Format> = module
                        .render_targets
                        .iter()
                        .map(|t| objects::vk_format(t.format))
                        .collect();
                    self.graphics_pipeline(&infos, layout, &formats)
                }
            };
            for shader in shaders {
                d.destroy_shader_module(shader, None);
            }
            let pipeline = created.map_err(Error::from)?[0];
            Ok(Pipeline {
                set_layout,
                layout,
                pipeline,
                slots,
                heap,
            })
        }
    }
}

impl Host {
    /// A full-screen-triangle pipeline: no vertex input, a triangle list, no culling or
    /// blending, viewport and scissor dynamic, colour attachments of `formats` by location
    /// (dynamic rendering).
    unsafe fn graphics_pipeline(
        &self,
        stages: &[vk::PipelineShaderStageCreateInfo],
        layout: vk::PipelineLayout,
        formats: &[vk::Format],
    ) -> Result<Vec<vk::Pipeline>, vk::Result> {
        let blend: Vec<vk::PipelineColorBlendAttachmentState> = formats
            .iter()
            .map(|_| {
                vk::PipelineColorBlendAttachmentState::default()
                    .color_write_mask(vk::ColorComponentFlags::RGBA)
            })
            .collect();
        let dynamic = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let mut rendering =
            vk::PipelineRenderingCreateInfo::default().color_attachment_formats(formats);
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let color = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend);
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic);
        self.device
            .device
            .create_graphics_pipelines(
                vk::PipelineCache::null(),
                &[vk::GraphicsPipelineCreateInfo::default()
                    .push_next(&mut rendering)
                    .stages(stages)
                    .vertex_input_state(&vertex_input)
                    .input_assembly_state(&assembly)
                    .viewport_state(&viewport)
                    .rasterization_state(&raster)
                    .multisample_state(&multisample)
                    .color_blend_state(&color)
                    .dynamic_state(&dynamic)
                    .layout(layout)],
                None,
            )
            .map_err(|(_, e)| e)
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        let d = &self.device.device;
        // SAFETY: no work is in flight (every frame waits for its submission).
        unsafe {
            for p in std::mem::take(&mut self.pipelines).into_values() {
                d.destroy_pipeline(p.pipeline, None);
                d.destroy_pipeline_layout(p.layout, None);
                d.destroy_descriptor_set_layout(p.set_layout, None);
                if let Some(h) = p.heap {
                    self.device.destroy_buffer(h.index);
                }
            }
            d.destroy_sampler(self.sampler, None);
        }
    }
}
