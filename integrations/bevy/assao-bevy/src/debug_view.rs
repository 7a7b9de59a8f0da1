//! Showing the AO: the raw AO in place of the image, or the article's composite (the lit
//! image multiplied by the AO) where Bevy's PBR input cannot be used.

use crate::render::{output_view, ViewState};
use bevy::core_pipeline::schedule::{Core3d, Core3dSystems};
use bevy::core_pipeline::FullscreenShader;
use bevy::prelude::*;
use bevy::render::extract_component::{ExtractComponent, ExtractComponentPlugin};
use bevy::render::render_resource::{
    BindGroup, BindGroupEntry, BindGroupLayoutDescriptor, BindGroupLayoutEntry, BindingResource,
    BindingType, BlendComponent, BlendFactor, BlendOperation, BlendState, CachedRenderPipelineId,
    ColorTargetState, ColorWrites, FragmentState, LoadOp, Operations, PipelineCache,
    RenderPassColorAttachment, RenderPassDescriptor, RenderPipelineDescriptor, ShaderStages,
    StoreOp, TextureFormat, TextureSampleType, TextureViewDimension, TextureViewId,
};
use bevy::render::renderer::{RenderContext, RenderDevice, ViewQuery};
use bevy::render::view::ViewTarget;
use bevy::render::{Render, RenderApp, RenderSystems};
use bevy::shader::Shader;
use std::collections::HashMap;

/// Put on a camera with [`crate::Assao`] to look at the AO.
#[derive(Component, ExtractComponent, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AssaoDebugView {
    /// The raw AO replaces the final image (after tonemapping: a texel of AO `a` is stored
    /// as `a` in an sRGB target).
    Ao,
    /// The article's composite: the main pass's colour multiplied by the AO, before
    /// tonemapping. Darkens direct light as well; for when Bevy's PBR input is not used.
    Multiply,
}

const SHADER: &str = "// assao-bevy debug view: the AO, raw or as a multiplier.
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput
@group(0) @binding(0) var ao: texture_2d<f32>;
fn srgb_to_linear(c: f32) -> f32 {
    if (c <= 0.04045) { return c / 12.92; }
    return pow((c + 0.055) / 1.055, 2.4);
}
@fragment
fn raw(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let a = srgb_to_linear(textureLoad(ao, vec2<i32>(in.position.xy), 0).r);
    return vec4<f32>(a, a, a, 1.0);
}
@fragment
fn multiply(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let a = textureLoad(ao, vec2<i32>(in.position.xy), 0).r;
    return vec4<f32>(a, a, a, 1.0);
}
";

#[derive(Resource)]
struct DebugShader(Handle<Shader>);

#[derive(Resource)]
struct DebugPipelines {
    layout: BindGroupLayoutDescriptor,
    shader: Handle<Shader>,
    fullscreen: FullscreenShader,
    ids: HashMap<(AssaoDebugView, TextureFormat), CachedRenderPipelineId>,
}

/// A view's debug bind group and pipeline.
#[derive(Component)]
struct DebugState {
    made_for: (TextureViewId, AssaoDebugView, TextureFormat),
    bind_group: BindGroup,
    pipeline: CachedRenderPipelineId,
}

pub(crate) fn build(app: &mut App) {
    app.add_plugins(ExtractComponentPlugin::<AssaoDebugView>::default());
    let shader = app
        .world_mut()
        .resource_mut::<Assets<Shader>>()
        .add(Shader::from_wgsl(SHADER, "assao-bevy/debug_view.wgsl"));
    if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
        render_app.insert_resource(DebugShader(shader));
    }
}

pub(crate) fn finish(app: &mut App) {
    let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
        return;
    };
    let world = render_app.world_mut();
    let Some(shader) = world.remove_resource::<DebugShader>() else {
        return;
    };
    let fullscreen = FullscreenShader::from_world(world);
    let layout = BindGroupLayoutDescriptor::new(
        "assao_debug_view",
        &[BindGroupLayoutEntry {
            binding: 0,
            visibility: ShaderStages::FRAGMENT,
            ty: BindingType::Texture {
                sample_type: TextureSampleType::Float { filterable: false },
                view_dimension: TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        }],
    );
    render_app
        .insert_resource(DebugPipelines {
            layout,
            shader: shader.0,
            fullscreen,
            ids: HashMap::new(),
        })
        .add_systems(Render, prepare.in_set(RenderSystems::PrepareBindGroups))
        .add_systems(
            Core3d,
            (
                multiply
                    .after(Core3dSystems::MainPass)
                    .before(Core3dSystems::EarlyPostProcess),
                raw.after(Core3dSystems::PostProcess),
            ),
        );
}

fn prepare(
    mut commands: Commands,
    mut pipelines: ResMut<DebugPipelines>,
    pipeline_cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    views: Query<(
        Entity,
        &AssaoDebugView,
        &ViewTarget,
        &ViewState,
        Option<&DebugState>,
    )>,
) {
    for (entity, mode, target, state, debug) in &views {
        let Some(output) = output_view(state) else {
            continue;
        };
        let format = target.main_texture_format();
        let made_for = (output.id(), *mode, format);
        if debug.is_some_and(|d| d.made_for == made_for) {
            continue;
        }
        let DebugPipelines {
            layout,
            shader,
            fullscreen,
            ids,
        } = &mut *pipelines;
        let pipeline = *ids.entry((*mode, format)).or_insert_with(|| {
            let (entry, blend) = match mode {
                AssaoDebugView::Ao => ("raw", None),
                // colour = dst * src; alpha kept.
                AssaoDebugView::Multiply => (
                    "multiply",
                    Some(BlendState {
                        color: BlendComponent {
                            src_factor: BlendFactor::Zero,
                            dst_factor: BlendFactor::Src,
                            operation: BlendOperation::Add,
                        },
                        alpha: BlendComponent {
                            src_factor: BlendFactor::Zero,
                            dst_factor: BlendFactor::One,
                            operation: BlendOperation::Add,
                        },
                    }),
                ),
            };
            pipeline_cache.queue_render_pipeline(RenderPipelineDescriptor {
                label: Some(format!("assao debug view {entry}").into()),
                layout: vec![layout.clone()],
                vertex: fullscreen.to_vertex_state(),
                fragment: Some(FragmentState {
                    shader: shader.clone(),
                    entry_point: Some(entry.into()),
                    targets: vec![Some(ColorTargetState {
                        format,
                        blend,
                        write_mask: ColorWrites::ALL,
                    })],
                    ..default()
                }),
                ..default()
            })
        });
        let bind_group = device.create_bind_group(
            Some("assao_debug_view"),
            &pipeline_cache.get_bind_group_layout(layout),
            &[BindGroupEntry {
                binding: 0,
                resource: BindingResource::TextureView(output),
            }],
        );
        commands.entity(entity).insert(DebugState {
            made_for,
            bind_group,
            pipeline,
        });
    }
}

fn draw(
    target: &ViewTarget,
    debug: &DebugState,
    pipeline_cache: &PipelineCache,
    ctx: &mut RenderContext,
) {
    let Some(pipeline) = pipeline_cache.get_render_pipeline(debug.pipeline) else {
        return;
    };
    let mut pass = ctx
        .command_encoder()
        .begin_render_pass(&RenderPassDescriptor {
            label: Some("assao_debug_view"),
            color_attachments: &[Some(RenderPassColorAttachment {
                view: target.main_texture_view(),
                depth_slice: None,
                resolve_target: None,
                ops: Operations {
                    load: LoadOp::Load,
                    store: StoreOp::Store,
                },
            })],
            ..default()
        });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, &debug.bind_group, &[]);
    pass.draw(0..3, 0..1);
}

fn multiply(
    view: ViewQuery<(&ViewTarget, &AssaoDebugView, &DebugState)>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (target, mode, debug) = view.into_inner();
    if *mode == AssaoDebugView::Multiply {
        draw(target, debug, &pipeline_cache, &mut ctx);
    }
}

fn raw(
    view: ViewQuery<(&ViewTarget, &AssaoDebugView, &DebugState)>,
    pipeline_cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (target, mode, debug) = view.into_inner();
    if *mode == AssaoDebugView::Ao {
        draw(target, debug, &pipeline_cache, &mut ctx);
    }
}
