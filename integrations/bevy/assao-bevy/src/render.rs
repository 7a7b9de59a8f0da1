//! The render world: the bundle's modules as shader assets and cached compute pipelines, each
//! view's objects and bind groups (made when the view's size, permutation or Bevy's textures
//! change, never per frame), the uniform buffer packed every frame, and the system in
//! `Core3d` that runs the frame's steps and copies the AO into Bevy's SSAO texture.

use crate::bundle::Bundle;
use crate::objects::{create_object, entry, layout_of, view_of, Object};
use crate::Assao;
use assao_manifest::{BindingKind, DepthPrecision, NormalSource, Stage, Work};
use assao_model::uniforms::{pack_constants_into, FrameInputs, Projection};
use assao_model::{Handedness, Preset, Settings};
use bevy::camera::{Camera, Camera3d};
use bevy::core_pipeline::prepass::ViewPrepassTextures;
use bevy::core_pipeline::schedule::{Core3d, Core3dSystems};
use bevy::ecs::query::Has;
use bevy::pbr::{
    ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionResources, SsaoPipelineId,
};
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::render_resource::{
    BindGroup, BindGroupEntry, BindGroupLayoutDescriptor, BindingResource, BindingType, Buffer,
    CachedComputePipelineId, CachedPipelineState, ComputePassDescriptor, ComputePipelineDescriptor,
    FilterMode, PipelineCache, Sampler, SamplerDescriptor, StorageTextureAccess, Texture,
    TextureFormat, TextureSampleType, TextureView, TextureViewDescriptor, TextureViewDimension,
    TextureViewId,
};
use bevy::render::renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery};
use bevy::render::sync_world::RenderEntity;
use bevy::render::view::{ExtractedView, Msaa};
use bevy::render::{Extract, ExtractSchedule, Render, RenderApp, RenderSystems};
use bevy::shader::Shader;
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;
use tracing::error;

/// The copy into Bevy's AO texture: the `output` object's R channel, for each format Bevy may
/// have chosen. Its workgroup size is this file's own (the copy is the plugin's, not a pass of
/// the bundle).
const COPY_WORKGROUP: u32 = 8;

fn copy_source(format: &str) -> String {
    format!(
        "// assao-bevy: the bundle's AO (R of rgba8unorm) into Bevy's SSAO texture.\n\
         @group(0) @binding(0) var ao: texture_2d<f32>;\n\
         @group(0) @binding(1) var dst: texture_storage_2d<{format}, write>;\n\
         @compute @workgroup_size({COPY_WORKGROUP}, {COPY_WORKGROUP}, 1)\n\
         fn main(@builtin(global_invocation_id) id: vec3<u32>) {{\n\
         \x20   let size = textureDimensions(dst);\n\
         \x20   if (id.x >= size.x || id.y >= size.y) {{ return; }}\n\
         \x20   let v = textureLoad(ao, vec2<i32>(id.xy), 0).r;\n\
         \x20   textureStore(dst, vec2<i32>(id.xy), vec4<f32>(v, 0.0, 0.0, 1.0));\n\
         }}\n"
    )
}

/// The formats Bevy's SSAO texture may have, with their WGSL names.
const AO_FORMATS: [(TextureFormat, &str); 2] = [
    (TextureFormat::R16Float, "r16float"),
    (TextureFormat::R32Float, "r32float"),
];

/// What the plugin holds in the render world.
#[derive(Resource)]
pub(crate) struct Effect {
    pub bundle: Arc<Bundle>,
    shaders: BTreeMap<String, Handle<Shader>>,
    copy_shaders: [Handle<Shader>; 2],
    layouts: HashMap<String, BindGroupLayoutDescriptor>,
    pipelines: HashMap<String, CachedComputePipelineId>,
    copy_layouts: [BindGroupLayoutDescriptor; 2],
    copy_pipelines: [Option<CachedComputePipelineId>; 2],
    sampler: Sampler,
}

/// A camera's settings, extracted when they change.
#[derive(Component, Clone, Debug)]
pub struct ExtractedAssao {
    pub(crate) assao: Assao,
    /// Set when the camera cannot run the effect (MSAA on, Bevy's SSAO on the same camera).
    pub(crate) refused: Option<Refusal>,
}

/// One view's state. Made on the first frame and when the size, permutation or one of Bevy's
/// textures changes; the frame's uniform buffer is written every frame.
#[derive(Component, Default)]
pub struct ViewState {
    built: Option<Built>,
    /// The last error reported for this view, so it is logged once.
    error: Option<String>,
    constants: Vec<u8>,
    /// Whether the frame's steps were recorded this frame (for captures).
    pub(crate) ran: std::sync::atomic::AtomicBool,
    /// How many times the view's objects, views and bind groups were made.
    pub(crate) builds: u32,
}

/// What a built view state was made for.
struct Fingerprint {
    preset: String,
    normals: NormalSource,
    depth: DepthPrecision,
    blur_pass_count: u32,
    viewport: UVec2,
    inputs: [TextureViewId; 3],
}

struct Built {
    made_for: Fingerprint,
    preset: Preset,
    /// Keeps the objects alive; the bind groups hold their views.
    _objects: BTreeMap<String, Object>,
    constants: Buffer,
    steps: Vec<Step>,
    copy: Step,
    /// The `output` object, for captures and the debug view.
    pub output: TextureView,
}

struct Step {
    pipeline: CachedComputePipelineId,
    bind_group: BindGroup,
    workgroups: [u32; 3],
}

pub(crate) fn finish(app: &mut App, bundle: Arc<Bundle>) {
    let (shaders, copy_shaders) = {
        let mut assets = app.world_mut().resource_mut::<Assets<Shader>>();
        let shaders: BTreeMap<String, Handle<Shader>> = bundle
            .modules
            .iter()
            .map(|(slug, m)| {
                let shader = Shader::from_wgsl(m.source.clone(), format!("assao/{}", m.path));
                (slug.clone(), assets.add(shader))
            })
            .collect();
        let copy = AO_FORMATS.map(|(_, name)| {
            assets.add(Shader::from_wgsl(
                copy_source(name),
                format!("assao-bevy/copy_{name}.wgsl"),
            ))
        });
        (shaders, copy)
    };
    let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
        return;
    };
    let device = render_app.world().resource::<RenderDevice>();
    let sampler = device.create_sampler(&SamplerDescriptor {
        label: Some("assao_linear_clamp"),
        mag_filter: FilterMode::Linear,
        min_filter: FilterMode::Linear,
        ..default()
    });
    let copy_layouts = AO_FORMATS.map(|(format, _)| {
        BindGroupLayoutDescriptor::new(
            "assao_copy",
            &[
                entry(
                    0,
                    BindingType::Texture {
                        sample_type: TextureSampleType::Float { filterable: false },
                        view_dimension: TextureViewDimension::D2,
                        multisampled: false,
                    },
                ),
                entry(
                    1,
                    BindingType::StorageTexture {
                        access: StorageTextureAccess::WriteOnly,
                        format,
                        view_dimension: TextureViewDimension::D2,
                    },
                ),
            ],
        )
    });
    render_app
        .insert_resource(Effect {
            bundle,
            shaders,
            copy_shaders,
            layouts: HashMap::new(),
            pipelines: HashMap::new(),
            copy_layouts,
            copy_pipelines: [None, None],
            sampler,
        })
        .add_systems(ExtractSchedule, extract)
        .add_systems(
            Render,
            (
                bevy_ssao_off.in_set(RenderSystems::PrepareResources),
                prepare.in_set(RenderSystems::PrepareBindGroups),
            ),
        )
        .add_systems(
            Core3d,
            run.after(Core3dSystems::Prepass)
                .before(Core3dSystems::MainPass),
        );
}

type ExtractQuery<'w, 's> = Query<
    'w,
    's,
    (
        RenderEntity,
        &'static Camera,
        Ref<'static, Assao>,
        &'static Msaa,
        Has<ScreenSpaceAmbientOcclusion>,
    ),
    With<Camera3d>,
>;

/// Gives each camera with [`Assao`] a render-world `ScreenSpaceAmbientOcclusion` (so Bevy's
/// PBR shader reads its AO texture) and the settings, when they change; the view's state is
/// made once and kept.
fn extract(
    mut commands: Commands,
    cameras: Extract<ExtractQuery>,
    views: Query<(Option<&ExtractedAssao>, Has<ViewState>)>,
) {
    for (entity, camera, assao, msaa, bevy_ssao) in &cameras {
        let (current, has_state) = views.get(entity).unwrap_or((None, false));
        let mut e = commands.entity(entity);
        if !camera.is_active {
            if current.is_some() {
                e.remove::<(ExtractedAssao, ScreenSpaceAmbientOcclusion)>();
            }
            continue;
        }
        let refused = if *msaa != Msaa::Off {
            Some(Refusal::Msaa(*msaa))
        } else if bevy_ssao {
            Some(Refusal::BevySsao)
        } else {
            None
        };
        let unchanged = current.is_some_and(|c| c.refused == refused && !assao.is_changed());
        if unchanged {
            continue;
        }
        match refused {
            None => {
                e.insert(ScreenSpaceAmbientOcclusion::default());
            }
            // Bevy's own extract keeps the camera's own SSAO settings.
            Some(Refusal::BevySsao) => {}
            Some(Refusal::Msaa(_)) => {
                e.remove::<ScreenSpaceAmbientOcclusion>();
            }
        }
        e.insert(ExtractedAssao {
            assao: Assao::clone(&assao),
            refused,
        });
        if !has_state {
            e.insert(ViewState::default());
        }
    }
}

/// Why a camera does not run the effect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Refusal {
    Msaa(Msaa),
    BevySsao,
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::Msaa(m) => write!(
                f,
                "ASSAO needs Msaa::Off on the camera (it has Msaa::{m:?}), as Bevy's SSAO does"
            ),
            Refusal::BevySsao => write!(
                f,
                "the camera has both Assao and Bevy's ScreenSpaceAmbientOcclusion; keep one"
            ),
        }
    }
}

/// Bevy's SSAO passes skip the views this plugin serves.
fn bevy_ssao_off(
    mut commands: Commands,
    views: Query<(Entity, &ExtractedAssao), With<SsaoPipelineId>>,
) {
    for (entity, extracted) in &views {
        if extracted.refused.is_none() {
            commands.entity(entity).remove::<SsaoPipelineId>();
        }
    }
}

type PrepareQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static ExtractedAssao,
        &'static ExtractedCamera,
        &'static ExtractedView,
        Option<&'static ViewPrepassTextures>,
        Option<&'static ScreenSpaceAmbientOcclusionResources>,
        &'static mut ViewState,
    ),
>;

fn prepare(
    mut effect: ResMut<Effect>,
    pipeline_cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    mut views: PrepareQuery,
) {
    for (entity, extracted, camera, view, prepass, ssao, mut state) in &mut views {
        let state = &mut *state;
        state.ran.store(false, std::sync::atomic::Ordering::Release);
        let outcome = prepare_view(
            &mut effect,
            &pipeline_cache,
            &device,
            &queue,
            extracted,
            camera,
            view,
            prepass,
            ssao,
            state,
        );
        match outcome {
            Ok(()) => state.error = None,
            Err(message) => {
                state.built = None;
                if state.error.as_deref() != Some(message.as_str()) {
                    error!("assao-bevy: view {entity}: {message}");
                    state.error = Some(message);
                }
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn prepare_view(
    effect: &mut Effect,
    pipeline_cache: &PipelineCache,
    device: &RenderDevice,
    queue: &RenderQueue,
    extracted: &ExtractedAssao,
    camera: &ExtractedCamera,
    view: &ExtractedView,
    prepass: Option<&ViewPrepassTextures>,
    ssao: Option<&ScreenSpaceAmbientOcclusionResources>,
    state: &mut ViewState,
) -> Result<(), String> {
    if let Some(refused) = &extracted.refused {
        return Err(refused.to_string());
    }
    let a = &extracted.assao;
    let (Some(viewport), Some(target)) =
        (camera.physical_viewport_size, camera.physical_target_size)
    else {
        return Ok(());
    };
    if viewport != target {
        return Err(format!(
            "the camera's viewport ({}x{}) does not cover its target ({}x{}); ASSAO reads \
             the prepass textures from texel (0, 0)",
            viewport.x, viewport.y, target.x, target.y
        ));
    }
    let (Some(prepass), Some(ssao)) = (prepass, ssao) else {
        return Ok(()); // the first frame: Bevy has not made them yet
    };
    let (Some(depth_view), Some(normal_view)) = (prepass.depth_view(), prepass.normal_view())
    else {
        return Ok(());
    };
    let bundle = effect.bundle.clone();
    let entry = bundle.manifest.preset(&a.preset).ok_or_else(|| {
        format!(
            "preset `{}` is not in the bundle (it has {})",
            a.preset,
            bundle.presets().collect::<Vec<_>>().join(", ")
        )
    })?;
    let settings: Settings = a.settings.unwrap_or(entry.settings);
    settings
        .validate()
        .map_err(|e| format!("preset `{}`: {e}", a.preset))?;
    let ao_texture = &ssao.screen_space_ambient_occlusion_texture;
    let inputs = [
        depth_view.id(),
        normal_view.id(),
        ao_texture.default_view.id(),
    ];
    // This frame's uniform buffer, packed once: a rebuild sizes its dispatches from it.
    let frame = inputs_of(&bundle, view, viewport, a)?;
    if state.built.as_ref().is_none_or(|b| {
        let f = &b.made_for;
        (
            f.preset.as_str(),
            f.normals,
            f.depth,
            f.blur_pass_count,
            f.viewport,
            f.inputs,
        ) != (
            a.preset.as_str(),
            a.normals,
            a.depth_precision,
            settings.blur_pass_count,
            viewport,
            inputs,
        )
    }) {
        state.built = None;
        let made_for = Fingerprint {
            preset: a.preset.clone(),
            normals: a.normals,
            depth: a.depth_precision,
            blur_pass_count: settings.blur_pass_count,
            viewport,
            inputs,
        };
        let preset = entry.preset().map_err(|e| e.to_string())?;
        state.constants = vec![0; bundle.manifest.constants.size as usize];
        pack_constants_into(&preset, &settings, &frame, &mut state.constants)
            .map_err(|e| e.to_string())?;
        let built = build(
            effect,
            pipeline_cache,
            device,
            queue,
            made_for,
            preset,
            [depth_view, normal_view],
            &ao_texture.texture,
            &ao_texture.default_view,
            &state.constants,
        );
        state.built = Some(built?);
        state.builds += 1;
    } else if let Some(built) = &state.built {
        pack_constants_into(&built.preset, &settings, &frame, &mut state.constants)
            .map_err(|e| e.to_string())?;
    }
    let built = state.built.as_ref().expect("built above");
    queue.write_buffer(&built.constants, 0, &state.constants);
    Ok(())
}

fn inputs_of(
    bundle: &Bundle,
    view: &ExtractedView,
    viewport: UVec2,
    a: &Assao,
) -> Result<FrameInputs, String> {
    let projection = Projection::from_columns(view.clip_from_view.to_cols_array_2d())
        .map_err(|e| format!("camera projection: {e}"))?;
    Ok(frame_inputs(bundle, view, viewport, projection, a))
}

/// The per-frame inputs of the uniform buffer. Supplied normals are decoded as the bundle's
/// engine entry says and turned into the effect's view space ([`normals_world_to_view`]).
pub(crate) fn frame_inputs(
    bundle: &Bundle,
    view: &ExtractedView,
    viewport: UVec2,
    projection: Projection,
    a: &Assao,
) -> FrameInputs {
    FrameInputs {
        viewport: viewport.to_array(),
        scissor: None,
        projection,
        normals: a.normals,
        normals_unpack: [bundle.normals.mul, bundle.normals.add],
        normals_world_to_view: normals_world_to_view(bundle, view),
        depth: a.depth_precision,
    }
}

/// The matrix (three columns) that turns a decoded supplied normal into the effect's view
/// space (x right, y up, z away from the camera): the view rotation for world-space normals,
/// then a flip of z for a right-handed engine.
pub(crate) fn normals_world_to_view(bundle: &Bundle, view: &ExtractedView) -> [[f32; 3]; 3] {
    let view_from_world = Mat3::from_mat4(view.world_from_view.to_matrix().inverse());
    let flip = match bundle.handedness {
        Handedness::Right => Mat3::from_diagonal(Vec3::new(1.0, 1.0, -1.0)),
        Handedness::Left => Mat3::IDENTITY,
    };
    match bundle.normals.space {
        assao_model::NormalSpace::World => flip * view_from_world,
        assao_model::NormalSpace::View => flip,
    }
    .to_cols_array_2d()
}

#[allow(clippy::too_many_arguments)]
fn build(
    effect: &mut Effect,
    pipeline_cache: &PipelineCache,
    device: &RenderDevice,
    queue: &RenderQueue,
    made_for: Fingerprint,
    preset: Preset,
    [depth_view, normal_view]: [&TextureView; 2],
    ao_texture: &Texture,
    ao_view: &TextureView,
    constants_bytes: &[u8],
) -> Result<Built, String> {
    let bundle = effect.bundle.clone();
    let manifest = &bundle.manifest;
    bundle.check(
        &made_for.preset,
        made_for.normals,
        made_for.depth,
        made_for.blur_pass_count,
    )?;
    let (perm, frame) = manifest
        .frame(
            &made_for.preset,
            made_for.normals,
            made_for.depth,
            Stage::Compute,
            made_for.blur_pass_count,
        )
        .map_err(|what| format!("the bundle has no {what}"))?;
    let viewport = made_for.viewport.to_array();

    // The objects the frame binds, as the manifest describes them.
    let mut names: Vec<&str> = frame
        .steps
        .iter()
        .flat_map(|s| s.binds.iter())
        .flat_map(|b| std::iter::once(b.object.as_str()).chain(b.fallback.as_deref()))
        .collect();
    names.push("output");
    names.sort_unstable();
    names.dedup();
    let mut objects = BTreeMap::new();
    for name in names {
        let o = manifest
            .object(name)
            .ok_or_else(|| format!("the manifest has no object `{name}`"))?;
        let object = match name {
            "source_depth" => Object::Caller(depth_view.clone()),
            "normals" => Object::Caller(normal_view.clone()),
            _ => create_object(device, queue, o, viewport, perm.depth_format, manifest)?,
        };
        objects.insert(name.to_owned(), object);
    }
    let Some(Object::Buffer(constants)) = objects.get("constants") else {
        return Err("the frame binds no uniform buffer `constants`".into());
    };
    let constants = constants.clone();
    let depth_levels = match objects.get("depths") {
        Some(Object::Texture { levels, .. }) => *levels,
        _ => 0,
    };
    let field = |name: &str| manifest.constants.read_uvec2(constants_bytes, name);

    let mut steps = Vec::new();
    for step in &frame.steps {
        if step.needs_levels.is_some_and(|n| depth_levels < n) {
            continue;
        }
        let module = manifest
            .module(&step.module)
            .ok_or_else(|| format!("the manifest has no module `{}`", step.module))?;
        let layout = effect
            .layouts
            .entry(module.slug.clone())
            .or_insert_with(|| layout_of(module))
            .clone();
        let source = &bundle.modules[&module.slug];
        let pipeline = *effect
            .pipelines
            .entry(module.slug.clone())
            .or_insert_with(|| {
                pipeline_cache.queue_compute_pipeline(ComputePipelineDescriptor {
                    label: Some(format!("assao {}", module.slug).into()),
                    layout: vec![layout.clone()],
                    shader: effect.shaders[&module.slug].clone(),
                    entry_point: Some(source.entry_point.clone().into()),
                    zero_initialize_workgroup_memory: false,
                    ..default()
                })
            });
        let Work::Dispatch {
            extent,
            per_group,
            z,
        } = &step.work
        else {
            return Err(format!("step `{}` is not a dispatch", step.module));
        };
        let level_size = |name: &str, level: u32| match objects.get(name)? {
            Object::Texture { size, .. } => {
                Some([(size[0] >> level).max(1), (size[1] >> level).max(1)])
            }
            _ => None,
        };
        let r = extent
            .rect(field, level_size)
            .ok_or_else(|| format!("step `{}`: extent {extent:?}", step.module))?;
        let workgroups = [
            (r[2] - r[0]).div_ceil(per_group[0]),
            (r[3] - r[1]).div_ceil(per_group[1]),
            *z,
        ];
        let mut views = Vec::new();
        for b in &step.binds {
            let binding = module
                .bindings
                .iter()
                .find(|x| x.binding == b.at)
                .ok_or_else(|| format!("module `{}` has no binding {}", module.slug, b.at))?;
            views.push(match binding.kind {
                BindingKind::Texture { dim, .. } | BindingKind::StorageTexture { dim, .. } => {
                    Some(view_of(&objects, b, dim)?)
                }
                _ => None,
            });
        }
        let mut entries = Vec::new();
        for (b, view) in step.binds.iter().zip(&views) {
            let resource = match (view, objects.get(&b.object)) {
                (Some(v), _) => BindingResource::TextureView(v),
                (None, Some(Object::Buffer(buffer))) => buffer.as_entire_binding(),
                (None, Some(Object::Sampler)) => BindingResource::Sampler(&effect.sampler),
                _ => return Err(format!("object `{}` for binding {}", b.object, b.at)),
            };
            entries.push(BindGroupEntry {
                binding: b.at,
                resource,
            });
        }
        let bind_group = device.create_bind_group(
            Some(module.slug.as_str()),
            &pipeline_cache.get_bind_group_layout(&layout),
            &entries,
        );
        steps.push(Step {
            pipeline,
            bind_group,
            workgroups,
        });
    }

    // The copy into Bevy's AO texture.
    let format = ao_texture.format();
    let k = AO_FORMATS
        .iter()
        .position(|(f, _)| *f == format)
        .ok_or_else(|| {
            format!("Bevy's SSAO texture has format {format:?}, which the copy does not write")
        })?;
    let copy_layout = effect.copy_layouts[k].clone();
    let copy_shader = effect.copy_shaders[k].clone();
    let copy_pipeline = *effect.copy_pipelines[k].get_or_insert_with(|| {
        pipeline_cache.queue_compute_pipeline(ComputePipelineDescriptor {
            label: Some("assao copy to Bevy's SSAO texture".into()),
            layout: vec![copy_layout.clone()],
            shader: copy_shader,
            ..default()
        })
    });
    let Some(Object::Texture { texture, .. }) = objects.get("output") else {
        return Err("the manifest's `output` is not a texture".into());
    };
    let output = texture.create_view(&TextureViewDescriptor::default());
    let copy = Step {
        pipeline: copy_pipeline,
        bind_group: device.create_bind_group(
            Some("assao_copy"),
            &pipeline_cache.get_bind_group_layout(&copy_layout),
            &[
                BindGroupEntry {
                    binding: 0,
                    resource: BindingResource::TextureView(&output),
                },
                BindGroupEntry {
                    binding: 1,
                    resource: BindingResource::TextureView(ao_view),
                },
            ],
        ),
        workgroups: [
            viewport[0].div_ceil(COPY_WORKGROUP),
            viewport[1].div_ceil(COPY_WORKGROUP),
            1,
        ],
    };
    Ok(Built {
        made_for,
        preset,
        _objects: objects,
        constants,
        steps,
        copy,
        output,
    })
}

/// Runs the view's frame: every step, then the copy into Bevy's SSAO texture. Skips the view
/// while a pipeline is still compiling; reports a pipeline that failed.
fn run(view: ViewQuery<&ViewState>, pipeline_cache: Res<PipelineCache>, mut ctx: RenderContext) {
    let state = view.into_inner();
    let Some(built) = &state.built else {
        return;
    };
    for step in built.steps.iter().chain([&built.copy]) {
        if pipeline_cache.get_compute_pipeline(step.pipeline).is_none() {
            if let CachedPipelineState::Err(e) =
                pipeline_cache.get_compute_pipeline_state(step.pipeline)
            {
                error_once(&format!("assao-bevy: a pipeline failed: {e}"));
            }
            return;
        }
    }
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), "assao");
    {
        let encoder = ctx.command_encoder();
        let mut pass = encoder.begin_compute_pass(&ComputePassDescriptor {
            label: Some("assao"),
            timestamp_writes: None,
        });
        for step in built.steps.iter().chain([&built.copy]) {
            let pipeline = pipeline_cache
                .get_compute_pipeline(step.pipeline)
                .expect("checked above");
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &step.bind_group, &[]);
            let [x, y, z] = step.workgroups;
            pass.dispatch_workgroups(x, y, z);
        }
    }
    span.end(ctx.command_encoder());
    state.ran.store(true, std::sync::atomic::Ordering::Release);
}

fn error_once(message: &str) {
    use std::sync::Mutex;
    static SEEN: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let mut seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
    if !seen.iter().any(|s| s == message) {
        error!("{message}");
        seen.push(message.to_owned());
    }
}

impl ViewState {
    /// Whether this frame's steps were recorded.
    pub(crate) fn ran(&self) -> bool {
        self.ran.load(std::sync::atomic::Ordering::Acquire)
    }

    /// The uniform buffer of the last frame.
    pub(crate) fn constants(&self) -> &[u8] {
        &self.constants
    }

    /// How many times the view's objects were made.
    pub(crate) fn builds(&self) -> u32 {
        self.builds
    }
}

/// The `output` view of a built view state, for the debug view.
pub(crate) fn output_view(state: &ViewState) -> Option<&TextureView> {
    state.built.as_ref().map(|b| &b.output)
}
