//! Reading back one frame of a camera: Bevy's prepass depth and normals, and the AO texture
//! Bevy's PBR shader read in the main pass (this plugin's AO, or Bevy's own SSAO on a camera
//! with `ScreenSpaceAmbientOcclusion`), with the view's matrices, for tests and comparisons
//! against the CPU references. Bevy's prepass textures cannot be copied (no `COPY_SRC`), so a
//! small compute pass of this crate loads the three into a storage buffer after the main pass;
//! the buffer is mapped once the frame was submitted.

use crate::objects::entry;
use crate::render::{normals_world_to_view, Effect, ViewState};
use bevy::core_pipeline::prepass::ViewPrepassTextures;
use bevy::core_pipeline::schedule::{Core3d, Core3dSystems};
use bevy::pbr::ScreenSpaceAmbientOcclusionResources;
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::render_resource::{
    BindGroup, BindGroupEntry, BindGroupLayoutDescriptor, BindingResource, BindingType, Buffer,
    BufferBindingType, BufferDescriptor, BufferUsages, CachedComputePipelineId,
    ComputePassDescriptor, ComputePipelineDescriptor, MapMode, PipelineCache, PollType,
    TextureSampleType, TextureViewDimension,
};
use bevy::render::renderer::{RenderContext, RenderDevice, ViewQuery};
use bevy::render::sync_world::RenderEntity;
use bevy::render::view::ExtractedView;
use bevy::render::{Extract, ExtractSchedule, Render, RenderApp, RenderSystems};
use bevy::shader::Shader;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use tracing::error;

/// Floats per pixel in the capture buffer: depth, the three normal channels, AO.
const FLOATS: u64 = 5;
const WORKGROUP: u32 = 8;

const SHADER: &str = "// assao-bevy capture: depth, normals and AO as the main pass saw them.
@group(0) @binding(0) var depth: texture_depth_2d;
@group(0) @binding(1) var normals: texture_2d<f32>;
@group(0) @binding(2) var ao: texture_2d<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(ao);
    if (id.x >= size.x || id.y >= size.y) { return; }
    let p = vec2<i32>(id.xy);
    let i = (id.y * size.x + id.x) * 5u;
    out[i] = textureLoad(depth, p, 0);
    let n = textureLoad(normals, p, 0).xyz;
    out[i + 1u] = n.x;
    out[i + 2u] = n.y;
    out[i + 3u] = n.z;
    out[i + 4u] = textureLoad(ao, p, 0).r;
}
";

/// Put on a camera with [`crate::Assao`] or Bevy's `ScreenSpaceAmbientOcclusion`: the next
/// frame its AO is computed in is read back into [`AssaoCaptures`]; the component is then
/// removed.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct AssaoCapture;

/// One frame read back.
#[derive(Clone, Debug)]
pub struct Capture {
    /// The main-world camera.
    pub camera: Entity,
    pub viewport: [u32; 2],
    /// Bevy's prepass depth (Depth32Float, reversed Z), row-major, top row first.
    pub depth: Vec<f32>,
    /// Bevy's prepass normals as stored (Rgb10a2Unorm: world-space `n * 0.5 + 0.5`).
    pub normals: Vec<[f32; 3]>,
    /// The AO the main pass read (Bevy's SSAO texture), rounded to 0..=255.
    pub ao: Vec<u8>,
    /// This plugin's uniform buffer of that frame (empty for Bevy's SSAO).
    pub constants: Vec<u8>,
    /// How many times this plugin made the view's objects, views and bind groups so far
    /// (once, unless its size, permutation or one of Bevy's textures changed; 0 for Bevy's
    /// SSAO).
    pub view_builds: u32,
    /// Bevy's `clip_from_view`, four columns.
    pub clip_from_view: [[f32; 4]; 4],
    /// What this plugin applies to decoded normals for that view (three columns).
    pub normals_world_to_view: [[f32; 3]; 3],
}

/// Captured frames, shared by the main and render worlds.
#[derive(Resource, Clone, Default)]
pub struct AssaoCaptures(Arc<Mutex<Vec<Capture>>>);

impl AssaoCaptures {
    /// Takes the captures that arrived so far.
    pub fn take(&self) -> Vec<Capture> {
        std::mem::take(&mut *self.0.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

#[derive(Resource)]
struct CaptureShader(Handle<Shader>);

#[derive(Resource)]
struct CapturePipeline {
    layout: BindGroupLayoutDescriptor,
    id: CachedComputePipelineId,
}

/// A render-world view whose next frame is read back.
#[derive(Component)]
struct Requested {
    camera: Entity,
}

/// The buffers of a capture being recorded.
#[derive(Component)]
struct Pending {
    camera: Entity,
    viewport: [u32; 2],
    bind_group: BindGroup,
    storage: Buffer,
    readback: Buffer,
    constants: Vec<u8>,
    view_builds: u32,
    clip_from_view: [[f32; 4]; 4],
    normals_world_to_view: [[f32; 3]; 3],
    recorded: AtomicBool,
}

pub(crate) fn build(app: &mut App) {
    let captures = AssaoCaptures::default();
    app.insert_resource(captures.clone())
        .add_systems(PostUpdate, remove_fulfilled);
    let shader = app
        .world_mut()
        .resource_mut::<Assets<Shader>>()
        .add(Shader::from_wgsl(SHADER, "assao-bevy/capture.wgsl"));
    if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
        render_app
            .insert_resource(captures)
            .insert_resource(CaptureShader(shader))
            .add_systems(ExtractSchedule, extract_requests)
            .add_systems(
                Render,
                (
                    prepare.in_set(RenderSystems::PrepareBindGroups),
                    read_back.in_set(RenderSystems::Cleanup),
                ),
            )
            .add_systems(
                Core3d,
                record
                    .after(Core3dSystems::MainPass)
                    .before(Core3dSystems::EarlyPostProcess),
            );
    }
}

/// Queues the capture pipeline (render world).
pub(crate) fn finish(app: &mut App) {
    let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
        return;
    };
    let world = render_app.world_mut();
    let Some(shader) = world.remove_resource::<CaptureShader>() else {
        return;
    };
    let texture = |sample_type| BindingType::Texture {
        sample_type,
        view_dimension: TextureViewDimension::D2,
        multisampled: false,
    };
    let layout = BindGroupLayoutDescriptor::new(
        "assao_capture",
        &[
            entry(0, texture(TextureSampleType::Depth)),
            entry(1, texture(TextureSampleType::Float { filterable: false })),
            entry(2, texture(TextureSampleType::Float { filterable: false })),
            entry(
                3,
                BindingType::Buffer {
                    ty: BufferBindingType::Storage { read_only: false },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
            ),
        ],
    );
    let id = world
        .resource::<PipelineCache>()
        .queue_compute_pipeline(ComputePipelineDescriptor {
            label: Some("assao_capture".into()),
            layout: vec![layout.clone()],
            shader: shader.0,
            ..default()
        });
    world.insert_resource(CapturePipeline { layout, id });
}

fn remove_fulfilled(
    mut commands: Commands,
    captures: Res<AssaoCaptures>,
    cameras: Query<Entity, With<AssaoCapture>>,
) {
    let list = captures.0.lock().unwrap_or_else(|e| e.into_inner());
    for camera in cameras
        .iter()
        .filter(|c| list.iter().any(|x| x.camera == *c))
    {
        commands.entity(camera).remove::<AssaoCapture>();
    }
}

fn extract_requests(
    mut commands: Commands,
    cameras: Extract<Query<(Entity, RenderEntity), With<AssaoCapture>>>,
    busy: Query<(), With<Pending>>,
) {
    for (camera, render) in &cameras {
        if !busy.contains(render) {
            commands.entity(render).insert(Requested { camera });
        }
    }
}

type PrepareQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static Requested,
        &'static ExtractedCamera,
        &'static ExtractedView,
        &'static ViewPrepassTextures,
        &'static ScreenSpaceAmbientOcclusionResources,
        Option<&'static ViewState>,
    ),
>;

/// Makes the buffers for each requested capture.
fn prepare(
    mut commands: Commands,
    device: Res<RenderDevice>,
    pipeline_cache: Res<PipelineCache>,
    pipeline: Res<CapturePipeline>,
    effect: Res<Effect>,
    views: PrepareQuery,
) {
    for (entity, request, camera, view, prepass, ssao, state) in &views {
        let (Some(viewport), Some(depth), Some(normals)) = (
            camera.physical_viewport_size,
            prepass.depth_view(),
            prepass.normal_view(),
        ) else {
            continue;
        };
        let size = viewport.x as u64 * viewport.y as u64 * FLOATS * 4;
        let storage = device.create_buffer(&BufferDescriptor {
            label: Some("assao_capture"),
            size,
            usage: BufferUsages::STORAGE | BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&BufferDescriptor {
            label: Some("assao_capture_readback"),
            size,
            usage: BufferUsages::MAP_READ | BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let ao = &ssao.screen_space_ambient_occlusion_texture.default_view;
        let bind_group = device.create_bind_group(
            Some("assao_capture"),
            &pipeline_cache.get_bind_group_layout(&pipeline.layout),
            &[
                BindGroupEntry {
                    binding: 0,
                    resource: BindingResource::TextureView(depth),
                },
                BindGroupEntry {
                    binding: 1,
                    resource: BindingResource::TextureView(normals),
                },
                BindGroupEntry {
                    binding: 2,
                    resource: BindingResource::TextureView(ao),
                },
                BindGroupEntry {
                    binding: 3,
                    resource: storage.as_entire_binding(),
                },
            ],
        );
        commands
            .entity(entity)
            .remove::<Requested>()
            .insert(Pending {
                camera: request.camera,
                viewport: viewport.to_array(),
                bind_group,
                storage,
                readback,
                constants: state.map(|s| s.constants().to_vec()).unwrap_or_default(),
                view_builds: state.map_or(0, |s| s.builds()),
                clip_from_view: view.clip_from_view.to_cols_array_2d(),
                normals_world_to_view: normals_world_to_view(&effect.bundle, view),
                recorded: AtomicBool::new(false),
            });
    }
}

/// After the main pass: loads what it read into the capture buffer. On a camera with this
/// plugin, only in a frame whose steps ran (the AO texture holds this frame's AO).
fn record(
    view: ViewQuery<(&Pending, Option<&ViewState>)>,
    pipeline_cache: Res<PipelineCache>,
    pipeline: Res<CapturePipeline>,
    mut ctx: RenderContext,
) {
    let (p, state) = view.into_inner();
    if state.is_some_and(|s| !s.ran()) {
        return;
    }
    let Some(compute) = pipeline_cache.get_compute_pipeline(pipeline.id) else {
        return;
    };
    let encoder = ctx.command_encoder();
    {
        let mut pass = encoder.begin_compute_pass(&ComputePassDescriptor {
            label: Some("assao_capture"),
            timestamp_writes: None,
        });
        pass.set_pipeline(compute);
        pass.set_bind_group(0, &p.bind_group, &[]);
        pass.dispatch_workgroups(
            p.viewport[0].div_ceil(WORKGROUP),
            p.viewport[1].div_ceil(WORKGROUP),
            1,
        );
    }
    encoder.copy_buffer_to_buffer(&p.storage, 0, &p.readback, 0, p.storage.size());
    p.recorded.store(true, Ordering::Release);
}

/// After the frame was submitted: maps the recorded captures and hands them to the main world.
fn read_back(
    mut commands: Commands,
    device: Res<RenderDevice>,
    captures: Res<AssaoCaptures>,
    views: Query<(Entity, &Pending)>,
) {
    for (entity, p) in &views {
        if !p.recorded.load(Ordering::Acquire) {
            continue;
        }
        commands.entity(entity).remove::<Pending>();
        let slice = p.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        if device.poll(PollType::wait_indefinitely()).is_err() || !matches!(rx.recv(), Ok(Ok(()))) {
            error!("assao-bevy: the capture buffer could not be mapped");
            continue;
        }
        let floats: Vec<f32> = {
            let data = slice.get_mapped_range();
            data.chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect()
        };
        p.readback.unmap();
        let px = floats.chunks_exact(FLOATS as usize);
        let capture = Capture {
            camera: p.camera,
            viewport: p.viewport,
            depth: px.clone().map(|v| v[0]).collect(),
            normals: px.clone().map(|v| [v[1], v[2], v[3]]).collect(),
            ao: px
                .map(|v| (v[4].clamp(0.0, 1.0) * 255.0).round() as u8)
                .collect(),
            constants: p.constants.clone(),
            view_builds: p.view_builds,
            clip_from_view: p.clip_from_view,
            normals_world_to_view: p.normals_world_to_view,
        };
        captures
            .0
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(capture);
    }
}
