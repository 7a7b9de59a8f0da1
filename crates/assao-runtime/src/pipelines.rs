//! Bind group layouts built from the model's binding table, and pipelines (compute, or render
//! for the fragment stage) created once per pass key.

use crate::shaders::ShaderSource;
use crate::Error;
use assao_model::bindings::{self, BindingKind, StorageFormat, TextureDim};
use assao_model::{PassKey, Stage, COMPUTE_ENTRY, FRAGMENT_ENTRY, VERTEX_ENTRY};
use std::collections::HashMap;
use std::num::NonZeroU64;

/// The wgpu format of a storage format of the binding table.
pub(crate) fn storage_format(format: StorageFormat) -> wgpu::TextureFormat {
    match format {
        StorageFormat::R16Float => wgpu::TextureFormat::R16Float,
        StorageFormat::R32Float => wgpu::TextureFormat::R32Float,
        StorageFormat::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
        StorageFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
    }
}

fn view_dimension(dim: TextureDim) -> wgpu::TextureViewDimension {
    match dim {
        TextureDim::D2 => wgpu::TextureViewDimension::D2,
        TextureDim::D2Array => wgpu::TextureViewDimension::D2Array,
    }
}

/// The layout entry of one binding of the table.
fn layout_entry(binding: &bindings::Binding, stage: Stage) -> wgpu::BindGroupLayoutEntry {
    let ty = match binding.kind {
        BindingKind::Uniform { size } => wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: NonZeroU64::new(size as u64),
        },
        BindingKind::Texture { dim, filterable } => wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable },
            view_dimension: view_dimension(dim),
            multisampled: false,
        },
        BindingKind::StorageTexture { dim, format } => wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::WriteOnly,
            format: storage_format(format),
            view_dimension: view_dimension(dim),
        },
        BindingKind::Sampler => wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        BindingKind::LoadCounter { read_write } => wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage {
                read_only: !read_write,
            },
            has_dynamic_offset: false,
            min_binding_size: NonZeroU64::new(4),
        },
    };
    wgpu::BindGroupLayoutEntry {
        binding: binding.binding,
        visibility: match stage {
            Stage::Compute => wgpu::ShaderStages::COMPUTE,
            Stage::Fragment => wgpu::ShaderStages::FRAGMENT,
        },
        ty,
        count: None,
    }
}

/// A compute pipeline, or a render pipeline of the fragment stage.
pub(crate) enum Pipeline {
    Compute(wgpu::ComputePipeline),
    Render(wgpu::RenderPipeline),
}

/// One pass module, ready to dispatch or draw.
pub(crate) struct PassPipeline {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: Pipeline,
    pub bindings: Vec<bindings::Binding>,
    pub render_targets: Vec<bindings::RenderTarget>,
}

/// Pipelines by pass key, created on first use and kept.
#[derive(Default)]
pub(crate) struct PipelineCache {
    pipelines: HashMap<PassKey, PassPipeline>,
    /// How many pipelines have been created (for tests of the cache).
    pub created: usize,
}

impl PipelineCache {
    /// The pipeline of `key`, creating it if needed.
    pub fn get_or_create(
        &mut self,
        device: &wgpu::Device,
        source: &ShaderSource,
        key: &PassKey,
    ) -> Result<&PassPipeline, Error> {
        if !self.pipelines.contains_key(key) {
            // A module from a bundle may not compile: wgpu's error becomes ours.
            let pipeline = crate::gpu::scoped(
                device,
                || format!("shader module `{}`", key.slug()),
                || create(device, source, key),
            )??;
            self.created += 1;
            self.pipelines.insert(*key, pipeline);
        }
        Ok(&self.pipelines[key])
    }

    pub fn get(&self, key: &PassKey) -> &PassPipeline {
        &self.pipelines[key]
    }

    pub fn len(&self) -> usize {
        self.pipelines.len()
    }
}

fn create(
    device: &wgpu::Device,
    source: &ShaderSource,
    key: &PassKey,
) -> Result<PassPipeline, Error> {
    let slug = key.slug();
    let wgsl = source.wgsl(key)?;
    let bindings = bindings::bindings(key);
    let entries: Vec<_> = bindings
        .iter()
        .map(|b| layout_entry(b, key.stage))
        .collect();
    let label = format!("assao_{slug}");
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(&label),
        entries: &entries,
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(&label),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(&label),
        source: wgpu::ShaderSource::Wgsl(wgsl),
    });
    let render_targets = bindings::render_targets(key);
    let pipeline = match key.stage {
        Stage::Compute => Pipeline::Compute(device.create_compute_pipeline(
            &wgpu::ComputePipelineDescriptor {
                label: Some(&label),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(COMPUTE_ENTRY),
                compilation_options: Default::default(),
                cache: None,
            },
        )),
        Stage::Fragment => {
            let targets: Vec<Option<wgpu::ColorTargetState>> = render_targets
                .iter()
                .map(|t| {
                    Some(wgpu::ColorTargetState {
                        format: storage_format(t.format),
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })
                })
                .collect();
            Pipeline::Render(fullscreen_pipeline(
                device,
                &label,
                &pipeline_layout,
                &module,
                (VERTEX_ENTRY, FRAGMENT_ENTRY),
                &targets,
            ))
        }
    };
    Ok(PassPipeline {
        layout,
        pipeline,
        bindings,
        render_targets,
    })
}

/// A render pipeline drawing one full-screen triangle (3 vertices from `vertex_index`, no
/// vertex buffers, no depth, no multisampling): the fragment passes and the composite.
pub(crate) fn fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    (vertex, fragment): (&str, &str),
    targets: &[Option<wgpu::ColorTargetState>],
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(vertex),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fragment),
            compilation_options: Default::default(),
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}
