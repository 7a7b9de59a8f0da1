//! The manifest's types. Model vocabulary (passes, stages, binding kinds, roles, formats,
//! settings) is `assao_model`'s, re-exported from the crate root; everything else is owned
//! data, so a manifest read from disk is the same value the compiler wrote.

use crate::{
    Api, BindingKind, Capabilities, DepthInput, DepthPrecision, Dispatch, EntryPoint, Features,
    FormatRule, Init, Mips, NormalSource, NormalsUse, ObjectKind, ObjectSize, Owner, Pass, Quality,
    Reason, Resource, Settings, Stage, StorageFormat, Target, TargetLayer,
};
use serde::{Deserialize, Serialize};

/// A bundle's `manifest.ron`: what each module is, how to bind and dispatch or draw it, and
/// every frame's schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Always [`crate::FORMAT`].
    pub format: String,
    /// [`crate::FORMAT_VERSION`] when written by this crate.
    pub format_version: u32,
    pub generator: String,
    /// SHA-256 of the templates and presets (see the compiler's `bundle` module docs).
    pub inputs_hash: String,
    /// What the engine manifest selected and left out, and why; absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub engine: Option<EngineEntry>,
    /// Layout of the one uniform buffer every module binds at `@group(0) @binding(0)`.
    pub constants: ConstantsLayout,
    /// Every buffer, texture and sampler the effect uses, by name: frame steps bind them.
    pub objects: Vec<ObjectEntry>,
    pub presets: Vec<PresetEntry>,
    pub modules: Vec<ModuleEntry>,
}

/// The bundle manifest's record of an engine manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineEntry {
    /// The engine manifest's file name.
    pub manifest: String,
    /// The target APIs as listed.
    pub apis: Vec<Api>,
    pub normals: NormalsUse,
    pub depth: DepthInput,
    pub capabilities: Capabilities,
    /// The axis values emitted.
    pub normal_sources: Vec<NormalSource>,
    pub depth_precisions: Vec<DepthPrecision>,
    pub targets: Vec<Target>,
    /// Reachable permutations: presets × normal sources × depth precisions.
    pub permutations: usize,
    /// Every axis value, target or API not served, with why.
    pub left_out: Vec<Reason>,
    /// What the manifest says that selects nothing (validated and recorded only), with why.
    pub recorded: Vec<Reason>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantsLayout {
    pub size: u32,
    pub fields: Vec<FieldEntry>,
    pub slice_struct_size: u32,
    pub slice_fields: Vec<FieldEntry>,
}

impl ConstantsLayout {
    /// The field named `name`.
    pub fn field(&self, name: &str) -> Option<&FieldEntry> {
        self.fields.iter().find(|f| f.name == name)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldEntry {
    pub name: String,
    pub offset: u32,
    pub wgsl_type: String,
    pub doc: String,
}

/// One GPU object (see `assao_model::objects::ObjectInfo`, which this records).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectEntry {
    pub name: String,
    pub owner: Owner,
    pub kind: ObjectKind,
    pub size: ObjectSize,
    pub layers: u32,
    pub mips: Mips,
    pub format: FormatRule,
    pub init: Init,
    pub format_notes: String,
    pub notes: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PresetEntry {
    pub name: String,
    pub file: String,
    pub quality: Quality,
    pub features: Features,
    pub radius_multiplier: f32,
    pub near_limit_multiplier: f32,
    pub settings: Settings,
    pub permutations: Vec<PermutationEntry>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PermutationEntry {
    pub slug: String,
    pub normals: NormalSource,
    pub depth: DepthPrecision,
    /// The format of the objects whose format is [`FormatRule::DepthPrecision`].
    pub depth_format: StorageFormat,
    pub slices: u32,
    /// For each stage the bundle has: the passes and their frames.
    pub stages: Vec<StagePlan>,
}

/// One permutation in one stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StagePlan {
    pub stage: Stage,
    /// The passes in pipeline order, each with the slug of the module that implements it.
    pub passes: Vec<(Pass, String)>,
    /// Every frame this permutation can run, one per distinct schedule: the blur-pass
    /// settings that select it, and its steps in order.
    pub frames: Vec<FramePlan>,
}

impl StagePlan {
    /// The frame a `blur_pass_count` setting runs.
    pub fn frame(&self, blur_pass_count: u32) -> Option<&FramePlan> {
        self.frames
            .iter()
            .find(|f| f.blur_passes.contains(&blur_pass_count))
    }
}

/// One frame's schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FramePlan {
    /// The values of the `blur_pass_count` setting that run this frame.
    pub blur_passes: Vec<u32>,
    pub steps: Vec<StepEntry>,
}

/// One dispatch (compute) or draw (fragment): the module, what each of its bindings and
/// render targets takes, and its size.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepEntry {
    /// A module's slug ([`ModuleEntry::slug`]).
    pub module: String,
    /// Runs only when the object `depths` has at least this many MIP levels (depth-mip steps;
    /// the level count follows from the viewport: [`Mips::count`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub needs_levels: Option<u32>,
    pub work: Work,
    /// For each of the module's bindings, by binding index: the view it takes.
    pub binds: Vec<Bind>,
    /// Fragment stage: for each render target, by location, the view it writes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub targets: Vec<Bind>,
}

/// Which part of which object a binding (or render target) takes.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bind {
    /// The binding index (`@binding`), or a render target's location.
    pub at: u32,
    /// An object of [`Manifest::objects`].
    pub object: String,
    /// One MIP level; absent: every level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level: Option<u32>,
    /// Bound instead (level 0) when `object` has no level `level`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fallback: Option<String>,
    /// One array layer (render targets); absent: every layer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layer: Option<u32>,
    /// One block of a blocks buffer (`draw_params`): offset `block` × the block stride.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block: Option<u32>,
}

/// The size of a dispatch or draw, from the frame's constants.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Work {
    /// `[ceil(w / per_group[0]), ceil(h / per_group[1]), z]` workgroups, where `w × h` is
    /// `extent`.
    Dispatch {
        extent: Area,
        per_group: [u32; 2],
        z: u32,
    },
    /// One full-screen triangle into render targets of `size`, under `scissor` (absent: the
    /// whole target).
    Draw { size: Area, scissor: Option<Area> },
}

/// A size or rectangle the frame's constants say.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Area {
    /// A `vec2<u32>` field of the constants: a size from (0, 0).
    Size(String),
    /// Two `vec2<u32>` fields: inclusive minimum and exclusive maximum.
    Rect(String, String),
    /// The size of MIP level `level` of an object.
    Level(String, u32),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModuleEntry {
    pub slug: String,
    pub stage: Stage,
    pub pass: Pass,
    pub template: String,
    pub quality: Option<Quality>,
    pub features: Features,
    pub normals: Option<NormalSource>,
    pub depth: Option<DepthPrecision>,
    /// Compute: workgroup size, extent and layers; fragment: the extent and layers a draw covers.
    pub dispatch: Dispatch,
    /// `ceil(Hw/8) x ceil(Hh/8) x slices` (compute) or the draw (fragment).
    pub dispatch_formula: String,
    pub bindings: Vec<BindingReflection>,
    /// Fragment stage: colour attachments by location (empty for compute).
    pub render_targets: Vec<RenderTargetEntry>,
    /// What the pass reads and writes, as views of [`Manifest::objects`], in words.
    pub reads: Vec<Access>,
    pub writes: Vec<Access>,
    pub targets: Vec<TargetEntry>,
    /// SHA-256 over the module's files (see the compiler's `bundle` module docs).
    pub hash: String,
}

impl ModuleEntry {
    /// The entry of one target.
    pub fn target(&self, target: Target) -> Option<&TargetEntry> {
        self.targets.iter().find(|t| t.target == target)
    }
}

/// Register class of a binding, which decides its slot numbering in GLSL, HLSL and MSL.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BindingClass {
    Uniform,
    SampledTexture,
    StorageTexture,
    Sampler,
    StorageBuffer,
}

/// One binding with its place in every target.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BindingReflection {
    pub group: u32,
    pub binding: u32,
    pub name: String,
    pub resource: Resource,
    pub kind: BindingKind,
    pub wgsl_type: String,
    /// Decides the slot numbering in GLSL, HLSL and MSL.
    pub class: BindingClass,
    /// GLSL `layout(binding = N)`: texture units, image units, UBO and SSBO points are numbered
    /// separately; samplers have none (naga combines them with the textures they sample).
    pub glsl_binding: Option<u8>,
    /// HLSL register as naga writes it, e.g. `t1` (`, spaceN` only for group N > 0); samplers
    /// go through naga's sampler heap (compute modules only).
    pub hlsl_register: String,
    /// A sampler of a compute module: how naga's HLSL reaches it (SM 5.1+).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hlsl_sampler_heap: Option<SamplerHeap>,
    /// MSL argument slot within its table (buffer, texture or sampler): `[[buffer(n)]]`,
    /// `[[texture(n)]]` or `[[sampler(n)]]`.
    pub msl_slot: u8,
}

/// How naga's HLSL binds a sampler: every sampler lives in one heap, an array of
/// `SamplerState`, and a per-group index buffer says which heap slot each sampler binding
/// takes. An engine fills the heap and writes, at entry `index` of the index buffer, the slot
/// where it put this binding's sampler.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplerHeap {
    /// `SamplerState <heap>[<size>]: register(<heap_register>);`
    pub heap: String,
    pub size: u32,
    pub heap_register: String,
    /// `StructuredBuffer<uint> <index_buffer> : register(<index_register>);`
    pub index_buffer: String,
    pub index_register: String,
    /// The entry of the index buffer this binding reads.
    pub index: u32,
}

/// One colour output of a fragment-stage module.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderTargetEntry {
    /// `@location(n)`.
    pub location: u32,
    /// The WGSL field name of the output struct.
    pub name: String,
    pub resource: Resource,
    pub format: StorageFormat,
    pub layer: TargetLayer,
}

/// One resource a pass reads or writes: its binding role and the object it is a view of.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Access {
    pub resource: Resource,
    pub object: String,
    pub part: String,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetEntry {
    pub target: Target,
    /// Path inside the bundle, or `None` when skipped.
    pub file: Option<String>,
    /// The entry points as this back end named them (empty when skipped).
    pub entry_points: Vec<EntryPoint>,
    pub sha256: Option<String>,
    /// Why the target was not emitted.
    pub skipped: Option<String>,
}
