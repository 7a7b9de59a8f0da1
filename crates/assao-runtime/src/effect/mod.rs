//! The effect object: permutation selection, the per-frame plan and recording.

use crate::composite::{Composite, CompositeCache};
use crate::pipelines::{Pipeline, PipelineCache};
use crate::resources::{Resources, Shape, FINAL, PING, PONG};
use crate::shaders::ShaderSource;
use crate::Error;
use assao_model::bindings::DRAW_PARAMS_SIZE;
use assao_model::constants::constants_size;
use assao_model::uniforms::{self, ClipDepth, FrameInputs, Projection};
use assao_model::{
    DepthPrecision, Features, NormalSource, Pass, PassKey, Permutation, Preset, Settings, Stage,
};

mod plan;

/// How the effect is created.
#[derive(Clone, Debug)]
pub struct EffectDesc {
    /// Storage of the deinterleaved depths: f32 (default, portable) or f16 (half the memory;
    /// needs R16Float storage textures, see [`Error::F16Unsupported`]).
    pub depth_precision: DepthPrecision,
    /// Embedded modules (default) or a bundle directory.
    pub shaders: ShaderSource,
    /// Compute dispatches writing storage textures (default), or the fragment path: full-screen
    /// triangles writing render targets, as the original did (for comparison with what a
    /// WebGL2 or D3D11 port runs; f16 depths then need no storage-format feature).
    pub stage: Stage,
    /// Wrap the frame and each pass in a debug group (`assao`, `assao_<pass>`), and label the
    /// passes, which GPU captures show. wgpu copies every label into the pass, which costs heap
    /// allocations each frame, and emits them only when its instance has
    /// `InstanceFlags::DEBUG` (which `InstanceFlags::from_build_config` sets in debug builds
    /// only, `WGPU_DEBUG=1` in any).
    /// Default: on in debug builds, off in release builds, the same rule.
    pub debug_groups: bool,
}

// In release builds `debug_groups` defaults to false, which clippy --release takes for a
// derivable impl; in debug builds it is true.
#[allow(clippy::derivable_impls)]
impl Default for EffectDesc {
    fn default() -> Self {
        EffectDesc {
            depth_precision: DepthPrecision::default(),
            shaders: ShaderSource::default(),
            stage: Stage::default(),
            debug_groups: cfg!(debug_assertions),
        }
    }
}

/// Supplied view-space normals.
#[derive(Clone, Copy, Debug)]
pub struct NormalsInput<'a> {
    /// Full-resolution, W×H or larger, any float-readable colour format.
    pub view: &'a wgpu::TextureView,
    /// Decoding: n = enc * unpack_mul + unpack_add (defaults 2 and −1).
    pub unpack_mul: f32,
    pub unpack_add: f32,
    /// Applied to the decoded normal (column vector): use it for world-space normals, or with
    /// `diag(1, 1, −1)` for a right-handed G-buffer (the effect expects x right, y up, z into
    /// the screen). `None` = identity.
    pub world_to_view: Option<glam::Mat3>,
}

impl<'a> NormalsInput<'a> {
    /// Normals encoded as n * 0.5 + 0.5, already in the effect's view space.
    pub fn new(view: &'a wgpu::TextureView) -> Self {
        NormalsInput {
            view,
            unpack_mul: 2.0,
            unpack_add: -1.0,
            world_to_view: None,
        }
    }
}

/// What one frame's ASSAO reads and where it writes.
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// The depth buffer: Depth32Float, Depth24Plus or R32Float, W×H or larger (level 0 of the
    /// view is read). The effect checks the view's texture (wgpu 30 does not tell a view's
    /// levels or layers): give a single-layer 2D view whose level 0 is the texture's, or wgpu
    /// refuses the binding (an [`Error::Wgpu`]) or the effect reads a smaller level.
    pub depth: &'a wgpu::TextureView,
    /// Supplied normals, or `None` to reconstruct them from depth.
    pub normals: Option<NormalsInput<'a>>,
    /// The projection the depth was rendered with (clip = P × view, column vectors): left- or
    /// right-handed, standard or reversed Z, finite or infinite far plane.
    pub projection: glam::Mat4,
    /// [0, 1] clip depth (default) or OpenGL's [−1, 1].
    pub clip_depth: ClipDepth,
    /// W×H.
    pub viewport: [u32; 2],
    /// (left, top, right, bottom), exclusive; `None` = the whole viewport.
    pub scissor: Option<[u32; 4]>,
    /// Also write the AO into a colour target.
    pub composite: Option<Composite<'a>>,
}

/// What the preset and the frame select (spec §1.4, §2), or why the preset cannot be used
/// (its fields are public, so one built in code may be invalid).
pub fn select(
    preset: &Preset,
    frame_has_normals: bool,
    depth: DepthPrecision,
) -> Result<Permutation, Error> {
    let normals = if frame_has_normals {
        NormalSource::Supplied
    } else {
        NormalSource::Reconstructed
    };
    Ok(preset.try_permutation(normals, depth)?)
}

/// Where [`Effect::record_timed`] writes its timestamps.
#[derive(Clone, Copy, Debug)]
pub struct Timestamps<'a> {
    pub query_set: &'a wgpu::QuerySet,
    pub first: u32,
    /// True: at the beginning and end of every pass (two per step, for a per-pass profile);
    /// false: at the beginning of the first pass and the end of the last only (two per frame),
    /// which leaves the passes between them as an untimed frame has them.
    pub every_pass: bool,
}

/// Which texture a step writes (for inspection and tests).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Written {
    /// Deinterleaved depths, this MIP level (and, at level 0 in the compute stage,
    /// reconstructed normals); the compute MIP chain, `Depths(1)`, writes every level from 1.
    Depths(u32),
    /// Every level of the depths packed into one texel's channels (packed slices).
    PackedDepths,
    /// Reconstructed normals (fragment stage).
    Normals,
    Ping,
    Pong,
    Final,
    Importance,
    ImportancePong,
    Output,
}

/// What one step records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Work {
    /// A compute dispatch of this many workgroups.
    Dispatch([u32; 3]),
    /// A full-screen triangle into render targets of `size`, under `scissor` (left, top,
    /// right, bottom; exclusive), for one slice (`None`: a pass not run per slice).
    Draw {
        size: [u32; 2],
        scissor: [u32; 4],
        slice: Option<u32>,
    },
}

/// One dispatch or draw of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepInfo {
    pub pass: Pass,
    pub key: PassKey,
    pub writes: Written,
    pub work: Work,
    /// Texels the step computes: its extent times its slices (compute), or the scissor area
    /// of the draw.
    pub texels: u64,
}

struct Step {
    info: StepInfo,
    label: &'static str,
    bind_group: wgpu::BindGroup,
    /// Fragment stage: the colour attachments, by location.
    targets: Vec<wgpu::TextureView>,
}

/// What the cached plan (bind groups, dispatch sizes) depends on.
#[derive(Clone, PartialEq)]
struct PlanKey {
    permutation: Permutation,
    blur_passes: u32,
    generation: u64,
    depth: wgpu::TextureView,
    normals: Option<wgpu::TextureView>,
    scissors: ([u32; 4], [u32; 4]),
}

struct Plan {
    key: PlanKey,
    steps: Vec<Step>,
}

/// The ASSAO effect on one wgpu device.
pub struct Effect {
    device: wgpu::Device,
    queue: wgpu::Queue,
    desc: EffectDesc,
    pipelines: PipelineCache,
    uniforms: wgpu::Buffer,
    uniform_bytes: Vec<u8>,
    /// The constants last written to `uniforms` (empty before the first frame): a frame whose
    /// constants equal them uploads nothing, since the queue applies writes in order.
    uploaded: Vec<u8>,
    counter: wgpu::Buffer,
    /// Fragment stage: `DrawParams` of slices 0..3, one per uniform-offset-aligned block.
    draw_params: Option<(wgpu::Buffer, u64)>,
    sampler: wgpu::Sampler,
    resources: Option<Resources>,
    generation: u64,
    cleared_scissor: Option<[u32; 4]>,
    plan: Option<Plan>,
    composite: CompositeCache,
}

impl Effect {
    /// Creates the effect. Pipelines and textures are created on first use.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        desc: EffectDesc,
    ) -> Result<Self, Error> {
        if desc.stage == Stage::Compute
            && desc.depth_precision == DepthPrecision::F16
            && !supports_f16_storage(device)
        {
            return Err(Error::F16Unsupported);
        }
        let draw_params = (desc.stage == Stage::Fragment).then(|| {
            let stride = (device.limits().min_uniform_buffer_offset_alignment as u64)
                .max(DRAW_PARAMS_SIZE as u64);
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("assao_draw_params"),
                size: 4 * stride,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let mut bytes = vec![0u8; 4 * stride as usize];
            for slice in 0..4u32 {
                let at = (slice as u64 * stride) as usize;
                bytes[at..at + 4].copy_from_slice(&(slice as i32).to_le_bytes());
            }
            queue.write_buffer(&buffer, 0, &bytes);
            (buffer, stride)
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("assao_constants"),
            size: constants_size() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let counter = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("assao_load_counter"),
            size: 4,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("assao_linear_clamp"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Nearest,
            ..Default::default()
        });
        Ok(Effect {
            device: device.clone(),
            queue: queue.clone(),
            desc,
            pipelines: PipelineCache::default(),
            uniforms,
            uniform_bytes: vec![0; constants_size() as usize],
            uploaded: Vec::with_capacity(constants_size() as usize),
            counter,
            draw_params,
            sampler,
            resources: None,
            generation: 0,
            cleared_scissor: None,
            plan: None,
            composite: CompositeCache::default(),
        })
    }

    /// Records every pass of the permutation `preset` and `frame` select into `encoder`, and
    /// writes this frame's constants to the queue (so record at most one frame per
    /// submission per effect).
    pub fn record(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        preset: &Preset,
        settings: &Settings,
        frame: &Frame,
    ) -> Result<(), Error> {
        self.record_steps(encoder, preset, settings, frame, usize::MAX)
    }

    /// As [`Effect::record`], and writes GPU timestamps into `timestamps.query_set` from
    /// index `timestamps.first` on: at the beginning and end of every pass (two per step, in
    /// [`Effect::steps`] order) with `every_pass`, else at the beginning of the first pass and
    /// the end of the last (two). The device needs `Features::TIMESTAMP_QUERY`. Returns the
    /// number of queries written.
    pub fn record_timed(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        preset: &Preset,
        settings: &Settings,
        frame: &Frame,
        timestamps: Timestamps,
    ) -> Result<u32, Error> {
        self.record_inner(
            encoder,
            preset,
            settings,
            frame,
            usize::MAX,
            Some(timestamps),
        )?;
        let steps = self.plan.as_ref().map_or(0, |p| p.steps.len()) as u32;
        Ok(if timestamps.every_pass {
            2 * steps
        } else {
            2 * steps.min(1)
        })
    }

    /// As [`Effect::record`], but only the first `count` dispatches (and no composite unless
    /// all ran): to inspect intermediates that later passes overwrite.
    pub fn record_steps(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        preset: &Preset,
        settings: &Settings,
        frame: &Frame,
        count: usize,
    ) -> Result<(), Error> {
        self.record_inner(encoder, preset, settings, frame, count, None)
    }

    fn record_inner(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        preset: &Preset,
        settings: &Settings,
        frame: &Frame,
        count: usize,
        timestamps: Option<Timestamps>,
    ) -> Result<(), Error> {
        let permutation = select(preset, frame.normals.is_some(), self.desc.depth_precision)?;
        check_viewport(&self.device, frame.viewport)?;
        check_frame(frame)?;
        let projection =
            Projection::from_columns_clip(frame.projection.to_cols_array_2d(), frame.clip_depth)?;
        let (unpack, world_to_view) = match &frame.normals {
            Some(n) => (
                [n.unpack_mul, n.unpack_add],
                n.world_to_view
                    .unwrap_or(glam::Mat3::IDENTITY)
                    .to_cols_array_2d(),
            ),
            None => ([2.0, -1.0], glam::Mat3::IDENTITY.to_cols_array_2d()),
        };
        let inputs = FrameInputs {
            viewport: frame.viewport,
            scissor: frame.scissor,
            projection,
            normals: permutation.normals(),
            normals_unpack: unpack,
            normals_world_to_view: world_to_view,
            depth: self.desc.depth_precision,
        };
        uniforms::pack_constants_into(preset, settings, &inputs, &mut self.uniform_bytes)?;
        if let Some(c) = &frame.composite {
            c.check(frame.viewport)?;
        }

        let shape = Shape {
            viewport: frame.viewport,
            depth: self.desc.depth_precision,
            reconstruct_normals: permutation.normals() == NormalSource::Reconstructed,
            slice_normals: assao_model::bindings::slice_normals_in(
                self.desc.stage,
                permutation.normals(),
                permutation.features(),
            ),
            adaptive: permutation.features().contains(Features::ADAPTIVE),
            packed: self.desc.stage == assao_model::Stage::Compute
                && permutation.features().contains(Features::PACKED_SLICES),
            stage: self.desc.stage,
        };
        if self.resources.as_ref().map(|r| r.shape) != Some(shape) {
            let resources = crate::gpu::scoped(
                &self.device,
                || "the effect's textures".into(),
                || Resources::new(&self.device, shape),
            )?;
            self.resources = Some(resources);
            self.generation += 1;
            self.cleared_scissor = None;
        }
        let scissors = uniforms::scissors(frame.viewport, frame.scissor);
        let key = PlanKey {
            permutation,
            blur_passes: settings.blur_pass_count,
            generation: self.generation,
            depth: frame.depth.clone(),
            normals: frame.normals.map(|n| n.view.clone()),
            scissors,
        };
        if self.plan.as_ref().map(|p| &p.key) != Some(&key) {
            for key in permutation.pass_keys(self.desc.stage) {
                self.pipelines
                    .get_or_create(&self.device, &self.desc.shaders, &key)?;
            }
            // The caller's views go into bind groups here: a view wgpu cannot bind (an array
            // view, a format the layout does not take) is an error, not a panic.
            let steps = crate::gpu::scoped(
                &self.device,
                || "binding the frame's depth and normals views".into(),
                || self.build_steps(&key),
            )?;
            self.plan = Some(Plan { key, steps });
        }
        if self.uploaded != self.uniform_bytes {
            self.queue
                .write_buffer(&self.uniforms, 0, &self.uniform_bytes);
            self.uploaded.clear();
            self.uploaded.extend_from_slice(&self.uniform_bytes);
        }

        let resources = self.resources.as_ref().expect("created above");
        let groups = self.desc.debug_groups;
        if groups {
            encoder.push_debug_group("assao");
        }
        if self.cleared_scissor != Some(scissors.0) {
            resources.record_clear(encoder);
            self.cleared_scissor = Some(scissors.0);
        }
        let plan = self.plan.as_ref().expect("built above");
        let steps = &plan.steps[..plan.steps.len().min(count)];
        let every_pass = timestamps.is_some_and(|t| t.every_pass);
        // Consecutive dispatches share one compute pass (wgpu still orders each dispatch after
        // the writes it reads), unless every pass is timed: then each step is its own pass.
        // Frame timestamps go at the beginning of the first pass and the end of the last.
        let mut i = 0;
        while i < steps.len() {
            let dispatches = if every_pass {
                1
            } else {
                steps[i..]
                    .iter()
                    .take_while(|s| matches!(s.info.work, Work::Dispatch(_)))
                    .count()
                    .max(1)
            };
            let run = &steps[i..i + dispatches];
            let (begin, end) = match timestamps {
                Some(t) if t.every_pass => (
                    Some(t.first + 2 * i as u32),
                    Some(t.first + 2 * i as u32 + 1),
                ),
                Some(t) => (
                    (i == 0).then_some(t.first),
                    (i + dispatches == steps.len()).then_some(t.first + 1),
                ),
                None => (None, None),
            };
            // A pass with neither timestamp gets no timestamp writes at all.
            let query_set = timestamps
                .filter(|_| begin.is_some() || end.is_some())
                .map(|t| t.query_set);
            let step = &run[0];
            match step.info.work {
                Work::Dispatch(_) => {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: groups.then_some(if dispatches == 1 { step.label } else { "assao" }),
                        timestamp_writes: query_set.map(|query_set| {
                            wgpu::ComputePassTimestampWrites {
                                query_set,
                                beginning_of_pass_write_index: begin,
                                end_of_pass_write_index: end,
                            }
                        }),
                    });
                    for step in run {
                        let (Pipeline::Compute(p), Work::Dispatch([x, y, z])) =
                            (&self.pipelines.get(&step.info.key).pipeline, step.info.work)
                        else {
                            unreachable!("a dispatch step has a compute pipeline");
                        };
                        if groups {
                            pass.push_debug_group(step.label);
                        }
                        pass.set_pipeline(p);
                        pass.set_bind_group(0, &step.bind_group, &[]);
                        pass.dispatch_workgroups(x, y, z);
                        if groups {
                            pass.pop_debug_group();
                        }
                    }
                }
                Work::Draw { scissor, .. } => {
                    let Pipeline::Render(p) = &self.pipelines.get(&step.info.key).pipeline else {
                        unreachable!("a draw step has a render pipeline");
                    };
                    // At most 4 targets (the four slices): a fixed array, no allocation.
                    let attachments: [Option<wgpu::RenderPassColorAttachment>; 4] =
                        std::array::from_fn(|i| {
                            step.targets
                                .get(i)
                                .map(|view| wgpu::RenderPassColorAttachment {
                                    view,
                                    depth_slice: None,
                                    resolve_target: None,
                                    // Load: texels outside the scissor keep their values (§5.9).
                                    ops: wgpu::Operations {
                                        load: wgpu::LoadOp::Load,
                                        store: wgpu::StoreOp::Store,
                                    },
                                })
                        });
                    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                        label: groups.then_some(step.label),
                        color_attachments: &attachments[..step.targets.len()],
                        depth_stencil_attachment: None,
                        timestamp_writes: query_set.map(|query_set| {
                            wgpu::RenderPassTimestampWrites {
                                query_set,
                                beginning_of_pass_write_index: begin,
                                end_of_pass_write_index: end,
                            }
                        }),
                        occlusion_query_set: None,
                        multiview_mask: None,
                    });
                    if groups {
                        pass.push_debug_group(step.label);
                    }
                    pass.set_pipeline(p);
                    pass.set_bind_group(0, &step.bind_group, &[]);
                    let [l, t, r, b] = scissor;
                    pass.set_scissor_rect(l, t, r - l, b - t);
                    pass.draw(0..3, 0..1);
                    if groups {
                        pass.pop_debug_group();
                    }
                }
            }
            i += dispatches;
        }
        if count >= plan.steps.len() {
            if let Some(c) = &frame.composite {
                self.composite.record(
                    &self.device,
                    encoder,
                    c,
                    &resources.output_view,
                    resources.shape.viewport,
                    scissors.0,
                )?;
            }
        }
        if groups {
            encoder.pop_debug_group();
        }
        Ok(())
    }

    /// The effect's AO texture (rgba8unorm W×H; R = G = B = AO, A = 1), once a frame was
    /// recorded. Pixels outside the scissor hold 1.
    pub fn output(&self) -> Option<&wgpu::Texture> {
        self.resources.as_ref().map(|r| &r.output)
    }

    /// The dispatches (or draws) of the last recorded frame, in order.
    pub fn steps(&self) -> impl Iterator<Item = StepInfo> + '_ {
        self.plan
            .iter()
            .flat_map(|p| p.steps.iter().map(|s| s.info))
    }

    /// The intermediate textures, for inspection (tests, debugging, `assao` tools).
    pub fn intermediates(&self) -> Option<Intermediates<'_>> {
        self.resources.as_ref().map(|r| Intermediates {
            depths: &r.depths,
            normals: r.normals.as_ref().map(|n| &n.0),
            ping: &r.ao[PING],
            pong: &r.ao[PONG],
            final_ao: &r.ao[FINAL],
            importance: r.importance.as_ref().map(|i| &i[0].0),
            importance_pong: r.importance.as_ref().map(|i| &i[1].0),
            load_counter: &self.counter,
            output: &r.output,
        })
    }

    /// Texture memory the effect holds, in bytes.
    pub fn allocated_bytes(&self) -> u64 {
        self.resources.as_ref().map_or(0, |r| r.bytes) + constants_size() as u64 + 4
    }

    /// Number of pipelines created so far (each pass key once).
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }
}

/// Read access to the effect's intermediates.
pub struct Intermediates<'a> {
    /// Deinterleaved view depths: 4 layers (slices), 4 MIP levels, Hw×Hh.
    pub depths: &'a wgpu::Texture,
    /// Reconstructed normals (n × 0.5 + 0.5), W×H, when normals are not supplied.
    pub normals: Option<&'a wgpu::Texture>,
    pub ping: &'a wgpu::Texture,
    pub pong: &'a wgpu::Texture,
    pub final_ao: &'a wgpu::Texture,
    pub importance: Option<&'a wgpu::Texture>,
    pub importance_pong: Option<&'a wgpu::Texture>,
    pub load_counter: &'a wgpu::Buffer,
    pub output: &'a wgpu::Texture,
}

/// Whether the compute stage can store f16 depths ([`DepthPrecision::F16`]): whether R16Float
/// storage textures can be created. `TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES` only makes
/// format support a question for the adapter (whose answer a device does not carry; OpenGL
/// adapters say no), so a 1×1 one is created in a validation error scope.
pub fn supports_f16_storage(device: &wgpu::Device) -> bool {
    if !device
        .features()
        .contains(wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES)
    {
        return false;
    }
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let probe = device.create_texture(&crate::gpu::texture_2d(
        "assao_f16_storage_probe",
        [1, 1],
        wgpu::TextureFormat::R16Float,
        wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
    ));
    let error = pollster::block_on(scope.pop());
    probe.destroy();
    error.is_none()
}

fn size2(t: &wgpu::Texture) -> [u32; 2] {
    [t.width(), t.height()]
}

/// A caller's texture has `usage` (named `usage_name` in the error), one sample and covers
/// the viewport.
pub(crate) fn check_texture(
    what: &'static str,
    t: &wgpu::Texture,
    (usage, usage_name): (wgpu::TextureUsages, &'static str),
    viewport: [u32; 2],
) -> Result<(), Error> {
    if !t.usage().contains(usage) {
        return Err(Error::Usage {
            what,
            usage: usage_name,
        });
    }
    if t.sample_count() != 1 {
        return Err(Error::Multisampled {
            what,
            samples: t.sample_count(),
        });
    }
    let size = size2(t);
    if size[0] < viewport[0] || size[1] < viewport[1] {
        return Err(Error::TooSmall {
            what,
            size,
            viewport,
        });
    }
    Ok(())
}

/// The viewport is one the effect supports and its textures fit the device's
/// `max_texture_dimension_2d` (what [`Effect::record`] checks first; for tools that create
/// the inputs themselves).
pub fn check_viewport(device: &wgpu::Device, viewport: [u32; 2]) -> Result<(), Error> {
    uniforms::check_viewport(viewport)?;
    let limit = device.limits().max_texture_dimension_2d;
    if viewport[0].max(viewport[1]) > limit {
        return Err(Error::DeviceLimit { viewport, limit });
    }
    Ok(())
}

/// The usage the effect's inputs need.
const SAMPLED: (wgpu::TextureUsages, &str) =
    (wgpu::TextureUsages::TEXTURE_BINDING, "TEXTURE_BINDING");

fn check_frame(frame: &Frame) -> Result<(), Error> {
    let depth = frame.depth.texture();
    match depth.format() {
        wgpu::TextureFormat::Depth32Float
        | wgpu::TextureFormat::Depth24Plus
        | wgpu::TextureFormat::R32Float => {}
        other => return Err(Error::DepthFormat(other)),
    }
    check_texture("depth input", depth, SAMPLED, frame.viewport)?;
    if let Some(n) = &frame.normals {
        let matrix = n.world_to_view.unwrap_or(glam::Mat3::IDENTITY);
        let values = [
            ("normals unpack_mul", n.unpack_mul),
            ("normals unpack_add", n.unpack_add),
        ];
        for (what, value) in values
            .into_iter()
            .chain(matrix.to_cols_array().map(|v| ("normals world_to_view", v)))
        {
            if !value.is_finite() {
                return Err(Error::NotFinite { what, value });
            }
        }
        let t = n.view.texture();
        match t.format().sample_type(None, None) {
            Some(wgpu::TextureSampleType::Float { .. }) => {}
            _ => return Err(Error::NormalsFormat(t.format())),
        }
        check_texture("normals input", t, SAMPLED, frame.viewport)?;
    }
    Ok(())
}
