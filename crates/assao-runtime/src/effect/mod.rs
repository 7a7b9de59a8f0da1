//! The effect object: permutation selection, then each frame planned (`plan.rs`, on a cache
//! miss only) and encoded (`encode.rs`), after the input checks of `checks.rs`.

use crate::composite::{Composite, CompositeCache};
use crate::pipelines::PipelineCache;
use crate::resources::{Resources, Shape, FINAL, PING, PONG};
use crate::shaders::ShaderSource;
use crate::Error;
use assao_model::bindings::DRAW_PARAMS_SIZE;
use assao_model::constants::constants_size;
use assao_model::uniforms::{self, ClipDepth, FrameInputs, Projection};
use assao_model::{
    DepthPrecision, Features, NormalSource, Pass, PassKey, Permutation, Preset, Settings, Stage,
};

mod checks;
mod encode;
mod plan;

use checks::check_frame;
pub(crate) use checks::check_texture;
pub use checks::{check_viewport, supports_f16_storage};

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

    /// Plans the frame: selects the permutation, checks the inputs, packs the constants and
    /// (only when their inputs changed) creates the resources, pipelines and the plan's bind
    /// groups, then uploads the constants if their bytes changed. Returns the scissors.
    fn prepare(
        &mut self,
        preset: &Preset,
        settings: &Settings,
        frame: &Frame,
    ) -> Result<([u32; 4], [u32; 4]), Error> {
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

        Ok(scissors)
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
        let scissors = self.prepare(preset, settings, frame)?;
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
        encode::encode(encoder, &self.pipelines, steps, timestamps, groups);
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
