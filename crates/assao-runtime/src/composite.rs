//! Writing the AO into the caller's colour target: opaque, or multiplied into what is there
//! (spec §5.7; the article's DrawOpaque).

use crate::Error;
use std::collections::HashMap;

/// How the AO reaches the target.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CompositeMode {
    /// RGB = AO, A = 1, replacing the target.
    Opaque,
    /// RGB = target × AO; alpha is kept.
    #[default]
    Multiply,
}

/// A colour target to composite into, inside the scissor only.
#[derive(Clone, Copy, Debug)]
pub struct Composite<'a> {
    /// W×H or larger; a float (unorm/float) colour format with RENDER_ATTACHMENT usage, one
    /// sample. A single-layer 2D view in the texture's own format: wgpu 30 does not tell a
    /// view's format or dimension, so the effect checks the texture and renders with its
    /// format (a view of another format or of several layers fails in wgpu's validation).
    pub target: &'a wgpu::TextureView,
    pub mode: CompositeMode,
}

impl Composite<'_> {
    pub(crate) fn check(&self, viewport: [u32; 2]) -> Result<(), Error> {
        let t = self.target.texture();
        let format = t.format();
        let float = matches!(
            format.sample_type(None, None),
            Some(wgpu::TextureSampleType::Float { .. })
        );
        if !float || format.is_depth_stencil_format() {
            return Err(Error::CompositeFormat(format));
        }
        crate::effect::check_texture(
            "composite target",
            t,
            (wgpu::TextureUsages::RENDER_ATTACHMENT, "RENDER_ATTACHMENT"),
            viewport,
        )
    }
}

#[derive(Default)]
pub(crate) struct CompositeCache {
    shared: Option<Shared>,
    pipelines: HashMap<(wgpu::TextureFormat, CompositeMode), wgpu::RenderPipeline>,
    /// The bind group of the effect's current output view.
    bind_group: Option<(wgpu::TextureView, wgpu::BindGroup)>,
}

struct Shared {
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
}

impl CompositeCache {
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        composite: &Composite,
        output: &wgpu::TextureView,
        viewport: [u32; 2],
        scissor: [u32; 4],
    ) -> Result<(), Error> {
        let shared = self.shared.get_or_insert_with(|| Shared::new(device));
        let format = composite.target.texture().format();
        let pipeline = self
            .pipelines
            .entry((format, composite.mode))
            .or_insert_with(|| shared.pipeline(device, format, composite.mode));
        if self.bind_group.as_ref().map(|(v, _)| v) != Some(output) {
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("assao_composite"),
                layout: &shared.layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(output),
                }],
            });
            self.bind_group = Some((output.clone(), group));
        }
        let group = &self.bind_group.as_ref().expect("set above").1;
        let [l, t, r, b] = scissor;
        if r <= l || b <= t {
            return Ok(());
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("assao_composite"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: composite.target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_viewport(0.0, 0.0, viewport[0] as f32, viewport[1] as f32, 0.0, 1.0);
        pass.set_scissor_rect(l, t, r - l, b - t);
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.draw(0..3, 0..1);
        Ok(())
    }
}

impl Shared {
    fn new(device: &wgpu::Device) -> Shared {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("assao_composite"),
            source: wgpu::ShaderSource::Wgsl(include_str!("composite.wgsl").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("assao_composite"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("assao_composite"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        Shared {
            module,
            layout,
            pipeline_layout,
        }
    }

    fn pipeline(
        &self,
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        mode: CompositeMode,
    ) -> wgpu::RenderPipeline {
        let blend = match mode {
            CompositeMode::Opaque => None,
            CompositeMode::Multiply => Some(wgpu::BlendState {
                color: wgpu::BlendComponent {
                    src_factor: wgpu::BlendFactor::Zero,
                    dst_factor: wgpu::BlendFactor::Src,
                    operation: wgpu::BlendOperation::Add,
                },
                alpha: wgpu::BlendComponent {
                    src_factor: wgpu::BlendFactor::Zero,
                    dst_factor: wgpu::BlendFactor::One,
                    operation: wgpu::BlendOperation::Add,
                },
            }),
        };
        crate::pipelines::fullscreen_pipeline(
            device,
            "assao_composite",
            &self.pipeline_layout,
            &self.module,
            ("vs", "fs"),
            &[Some(wgpu::ColorTargetState {
                format,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        )
    }
}
