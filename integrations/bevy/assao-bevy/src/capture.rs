//! Reading back one frame: Bevy's prepass depth and normals exactly as the effect read them,
//! the effect's AO, and the uniform buffer, for tests and for comparing with the CPU oracle.
//! Bevy's prepass textures cannot be copied (no `COPY_SRC`), so a small compute pass of this
//! crate loads them into a storage buffer, which is mapped after the frame was submitted.

use crate::render::ViewState;
use bevy::prelude::*;
use bevy::render::render_resource::{
    BindGroup, BindGroupEntry, BindGroupLayoutDescriptor, BindGroupLayoutEntry, BindingResource,
    BindingType, Buffer, BufferBindingType, BufferDescriptor, BufferUsages,
    CachedComputePipelineId, CommandEncoder, ComputePassDescriptor, ComputePipelineDescriptor,
    MapMode, PipelineCache, PollType, ShaderStages, TextureSampleType, TextureView,
    TextureViewDimension,
};
use bevy::render::renderer::RenderDevice;
use bevy::render::sync_world::{MainEntity, RenderEntity};
use bevy::render::{Extract, ExtractSchedule, RenderApp};
use bevy::shader::Shader;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use tracing::error;

/// Floats per pixel in the capture buffer: depth, the three normal channels, AO.
const FLOATS: u64 = 5;
const WORKGROUP: u32 = 8;

const SHADER: &str =
    "// assao-bevy capture: what the effect read and wrote, one pixel per 5 floats.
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

/// Put on a camera with [`crate::Assao`]: the next frame the effect runs on is read back into
/// [`AssaoCaptures`], and the component is removed.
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
    /// The effect's AO (the `output` object's R channel), 0..=255.
    pub ao: Vec<u8>,
    /// The uniform buffer of that frame.
    pub constants: Vec<u8>,
    /// Bevy's `clip_from_view`, four columns.
    pub clip_from_view: [[f32; 4]; 4],
    /// The matrix the effect applied to decoded normals (three columns).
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
pub(crate) struct CapturePipeline {
    layout: BindGroupLayoutDescriptor,
    id: CachedComputePipelineId,
}

/// Whether this view's next frame is read back, and the buffers for it.
#[derive(Default)]
pub(crate) struct CaptureState {
    pub requested: Option<Entity>,
    pending: Option<Pending>,
}

struct Pending {
    camera: Entity,
    viewport: [u32; 2],
    bind_group: BindGroup,
    storage: Buffer,
    readback: Buffer,
    pipeline: CachedComputePipelineId,
    constants: Vec<u8>,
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
            .add_systems(ExtractSchedule, extract_requests);
    }
}

#[derive(Resource)]
struct CaptureShader(Handle<Shader>);

fn remove_fulfilled(
    mut commands: Commands,
    captures: Res<AssaoCaptures>,
    cameras: Query<Entity, With<AssaoCapture>>,
) {
    let done: Vec<Entity> = {
        let list = captures.0.lock().unwrap_or_else(|e| e.into_inner());
        list.iter().map(|c| c.camera).collect()
    };
    for camera in cameras.iter().filter(|c| done.contains(c)) {
        commands.entity(camera).remove::<AssaoCapture>();
    }
}

fn extract_requests(
    cameras: Extract<Query<(Entity, RenderEntity), With<AssaoCapture>>>,
    mut views: Query<&mut ViewState>,
) {
    for (camera, render) in &cameras {
        if let Ok(mut state) = views.get_mut(render) {
            if state.capture.pending.is_none() {
                state.capture.requested = Some(camera);
            }
        }
    }
}

impl CaptureState {
    /// Makes the buffers for a requested capture (once per request).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn prepare(
        &mut self,
        device: &RenderDevice,
        pipeline_cache: &PipelineCache,
        pipeline: &CapturePipeline,
        viewport: UVec2,
        views: [&TextureView; 3],
        constants: &[u8],
        clip_from_view: [[f32; 4]; 4],
        normals_world_to_view: [[f32; 3]; 3],
    ) {
        let Some(camera) = self.requested.take() else {
            return;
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
        let [depth, normals, ao] = views;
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
        self.pending = Some(Pending {
            camera,
            viewport: viewport.to_array(),
            bind_group,
            storage,
            readback,
            pipeline: pipeline.id,
            constants: constants.to_vec(),
            clip_from_view,
            normals_world_to_view,
            recorded: AtomicBool::new(false),
        });
    }

    /// Records the capture after the effect's frame, when one is pending.
    pub(crate) fn record(&self, encoder: &mut CommandEncoder, pipeline_cache: &PipelineCache) {
        let Some(p) = &self.pending else {
            return;
        };
        let Some(pipeline) = pipeline_cache.get_compute_pipeline(p.pipeline) else {
            return;
        };
        {
            let mut pass = encoder.begin_compute_pass(&ComputePassDescriptor {
                label: Some("assao_capture"),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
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
}

/// Queues the capture pipeline (render world, at `finish`).
pub(crate) fn finish(world: &mut World) {
    let Some(shader) = world.get_resource::<CaptureShader>().map(|s| s.0.clone()) else {
        return;
    };
    let entry = |binding, ty| BindGroupLayoutEntry {
        binding,
        visibility: ShaderStages::COMPUTE,
        ty,
        count: None,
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
            shader,
            ..default()
        });
    world.insert_resource(CapturePipeline { layout, id });
}

/// After the frame was submitted: maps the recorded captures and hands them to the main world.
pub(crate) fn read_back(
    device: Res<RenderDevice>,
    captures: Res<AssaoCaptures>,
    mut views: Query<(&mut ViewState, &MainEntity)>,
) {
    for (mut state, _) in &mut views {
        let recorded = state
            .capture
            .pending
            .as_ref()
            .is_some_and(|p| p.recorded.load(Ordering::Acquire));
        if !recorded {
            continue;
        }
        let p = state.capture.pending.take().expect("checked above");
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
            ao: px.map(|v| (v[4] * 255.0).round() as u8).collect(),
            constants: p.constants,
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
