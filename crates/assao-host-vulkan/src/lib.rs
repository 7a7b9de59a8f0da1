//! A foreign host for bundles: runs the compute path's SPIR-V (`modules/*.spv`) through raw
//! Vulkan with `ash`, reading **only the bundle directory** through the typed manifest
//! ([`assao_manifest::Manifest`]). It shares no code with `assao-runtime` and does not know
//! what any pass does: every object's size, layers, MIP levels, format and initial contents,
//! every descriptor set layout, the pass order, what each binding takes and each dispatch's
//! size come from the manifest.
//!
//! ```no_run
//! use assao_host_vulkan::{FrameInput, Host};
//! let mut host = Host::new("bundle".as_ref(), true)?;
//! let depth = vec![0.5f32; 64 * 48];
//! let constants: Vec<u8> = todo!("the uniform buffer's bytes (spec §3, the manifest's layout)");
//! let ao = host.run_frame(&FrameInput {
//!     preset: "high",
//!     normals: None,
//!     depth_precision: assao_manifest::DepthPrecision::F32,
//!     viewport: [64, 48],
//!     depth: &depth,
//!     constants: &constants,
//!     blur_pass_count: 2,
//! })?;
//! assert_eq!(ao.len(), 64 * 48);
//! # Ok::<(), assao_host_vulkan::Error>(())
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

pub use device::take_validation_messages;
pub use frame::FrameInput;

use ash::vk;
use assao_manifest::{BindingKind, Manifest, ManifestError, Target};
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

struct Pipeline {
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
}

/// A Vulkan device with one bundle loaded; pipelines are created on first use, once.
pub struct Host {
    dir: PathBuf,
    manifest: Manifest,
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
        let manifest = Manifest::read_dir(dir)?;
        let device = device::Device::new(validation)?;
        // SAFETY: a plain sampler: linear min/mag, nearest MIP, clamp-to-edge (the manifest's
        // `LinearClampSampler` object kind).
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
            )?
        };
        Ok(Host {
            dir: dir.to_owned(),
            manifest,
            pipelines: BTreeMap::new(),
            sampler,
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

    /// The compute pipeline of module `slug`, from its SPIR-V file and bindings.
    fn pipeline(&mut self, slug: &str) -> Result<&Pipeline, Error> {
        if !self.pipelines.contains_key(slug) {
            let module = self
                .manifest
                .module(slug)
                .ok_or_else(|| Error::Missing(format!("module `{slug}`")))?;
            let target = module
                .target(Target::Spirv)
                .ok_or_else(|| Error::Missing(format!("spirv target in module `{slug}`")))?;
            let file = target.file.as_ref().ok_or_else(|| Error::Bundle {
                path: slug.to_owned(),
                message: format!(
                    "no SPIR-V file: {}",
                    target.skipped.as_deref().unwrap_or("skipped")
                ),
            })?;
            let path = self.dir.join(file);
            let bytes = std::fs::read(&path).map_err(|e| Error::Bundle {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
            let words = ash::util::read_spv(&mut std::io::Cursor::new(&bytes)).map_err(|e| {
                Error::Bundle {
                    path: path.display().to_string(),
                    message: format!("not SPIR-V: {e}"),
                }
            })?;
            let entry = target
                .entry_points
                .first()
                .ok_or_else(|| Error::Missing(format!("entry point in `{file}`")))?;
            let name = std::ffi::CString::new(entry.name.clone()).map_err(|_| Error::Bundle {
                path: file.clone(),
                message: "entry point name with a NUL byte".into(),
            })?;
            let bindings: Vec<vk::DescriptorSetLayoutBinding> = module
                .bindings
                .iter()
                .map(|b| {
                    vk::DescriptorSetLayoutBinding::default()
                        .binding(b.binding)
                        .descriptor_type(descriptor_type(b.kind))
                        .descriptor_count(1)
                        .stage_flags(vk::ShaderStageFlags::COMPUTE)
                })
                .collect();
            let d = &self.device.device;
            // SAFETY: objects created from valid create infos; the shader module is destroyed
            // once the pipeline holds the code.
            let pipeline = unsafe {
                let set_layout = d.create_descriptor_set_layout(
                    &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
                    None,
                )?;
                let set_layouts = [set_layout];
                let layout = d.create_pipeline_layout(
                    &vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts),
                    None,
                )?;
                let shader = d.create_shader_module(
                    &vk::ShaderModuleCreateInfo::default().code(&words),
                    None,
                )?;
                let created = d.create_compute_pipelines(
                    vk::PipelineCache::null(),
                    &[vk::ComputePipelineCreateInfo::default()
                        .stage(
                            vk::PipelineShaderStageCreateInfo::default()
                                .stage(vk::ShaderStageFlags::COMPUTE)
                                .module(shader)
                                .name(&name),
                        )
                        .layout(layout)],
                    None,
                );
                d.destroy_shader_module(shader, None);
                let pipeline = created.map_err(|(_, e)| Error::from(e))?[0];
                Pipeline {
                    set_layout,
                    layout,
                    pipeline,
                }
            };
            self.pipelines.insert(slug.to_owned(), pipeline);
        }
        Ok(&self.pipelines[slug])
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        let d = &self.device.device;
        // SAFETY: no work is in flight (every frame waits for its submission).
        unsafe {
            for p in self.pipelines.values() {
                d.destroy_pipeline(p.pipeline, None);
                d.destroy_pipeline_layout(p.layout, None);
                d.destroy_descriptor_set_layout(p.set_layout, None);
            }
            d.destroy_sampler(self.sampler, None);
        }
    }
}
