//! The GPU objects of the effect ([`OBJECTS`]): the caller's inputs and every intermediate,
//! each with machine-readable size, layers, MIP levels, format and initial contents (what a
//! foreign host creates from a bundle's manifest) and the prose the reflection document
//! prints; and [`Resource::view`], which part of which object a binding role takes in one step
//! of a frame ([`crate::FrameStep`]).

use crate::bindings::{Resource, StorageFormat, TargetLayer};
use crate::{FrameStep, NormalSource};
use serde::{Deserialize, Serialize};

/// Who creates an object.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Owner {
    /// The engine's own texture (depth, G-buffer normals), bound as given.
    Caller,
    /// Created by whoever runs the effect, once per viewport size.
    Effect,
}

/// What kind of object.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObjectKind {
    Texture2D,
    Texture2DArray,
    UniformBuffer,
    StorageBuffer,
    /// Linear minification and magnification, nearest MIP, clamp-to-edge on every axis.
    LinearClampSampler,
}

/// An object's size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObjectSize {
    /// W×H, the viewport.
    Viewport,
    /// Hw×Hh = ⌈W/2⌉×⌈H/2⌉.
    Half,
    /// Qw×Qh = ⌈Hw/2⌉×⌈Hh/2⌉.
    Quarter,
    /// A fixed size in texels.
    Texels([u32; 2]),
    /// A buffer of this many bytes.
    Bytes(u32),
    /// A uniform buffer of `count` blocks of `size` bytes, each block at a multiple of the
    /// API's minimum uniform-buffer offset alignment (at least `size`).
    Blocks { count: u32, size: u32 },
    /// The uniform layout's size (`constants.size` in a bundle manifest).
    ConstantsLayout,
    /// The caller's texture: W×H or larger; level 0 is read, clamped to the viewport.
    AtLeastViewport,
    /// Not sized (a sampler).
    None,
}

impl ObjectSize {
    /// The size in texels for a viewport, where this is a texture size.
    pub fn texels(self, viewport: [u32; 2]) -> Option<[u32; 2]> {
        let [full, half, quarter] = crate::uniforms::sizes(viewport);
        match self {
            ObjectSize::Viewport | ObjectSize::AtLeastViewport => Some(full),
            ObjectSize::Half => Some(half),
            ObjectSize::Quarter => Some(quarter),
            ObjectSize::Texels(t) => Some(t),
            _ => None,
        }
    }
}

/// An object's MIP levels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mips {
    /// Exactly this many (1 for a plain texture; buffers and samplers say 1 too).
    Levels(u32),
    /// At most this many: the chain ends earlier when the size reaches 1×1, so an object of
    /// size w×h has `min(n, ⌊log2(max(w, h))⌋ + 1)` levels.
    UpTo(u32),
}

impl Mips {
    /// The level count of an object of `size` texels.
    pub fn count(self, size: [u32; 2]) -> u32 {
        match self {
            Mips::Levels(n) => n,
            Mips::UpTo(n) => n.min(32 - size[0].max(size[1]).max(1).leading_zeros()),
        }
    }
}

/// An object's texel format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FormatRule {
    /// Always this format.
    Fixed(StorageFormat),
    /// `r16float` in permutations of f16 depth precision, `r32float` in those of f32 (a
    /// bundle manifest's permutations say which: `depth_format`).
    DepthPrecision,
    /// The caller's: see the prose `format` for what is accepted.
    Caller,
    /// Not a texture.
    None,
}

/// What an object must hold before the first frame runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Init {
    /// Anything: every texel read is written first.
    Undefined,
    /// Every channel of every texel 1.0, once after creation: texels outside the scissor are
    /// read but never written (spec §5.9).
    Ones,
    /// All bytes zero.
    Zero,
    /// A [`ObjectSize::Blocks`] buffer whose block `b` starts with the `i32` `b` (the rest
    /// zero), written once.
    BlockIndex,
}

/// One GPU object the effect reads or writes: the caller's inputs and the intermediates an
/// engine must create to run a bundle (the runtime creates exactly these).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct ObjectInfo {
    /// Stable name: bundle manifests' frame steps bind objects by it.
    pub name: &'static str,
    pub owner: Owner,
    pub kind: ObjectKind,
    pub size: ObjectSize,
    pub layers: u32,
    pub mips: Mips,
    pub format: FormatRule,
    pub init: Init,
    /// The format in words (what a caller may supply, what the channels hold).
    pub format_notes: &'static str,
    /// When it exists and what it holds.
    pub notes: &'static str,
}

const fn object(
    name: &'static str,
    (owner, kind, size): (Owner, ObjectKind, ObjectSize),
    (layers, mips): (u32, Mips),
    (format, init): (FormatRule, Init),
    format_notes: &'static str,
    notes: &'static str,
) -> ObjectInfo {
    ObjectInfo {
        name,
        owner,
        kind,
        size,
        layers,
        mips,
        format,
        init,
        format_notes,
        notes,
    }
}

use FormatRule::Fixed;
use ObjectKind::*;
use Owner::*;
use StorageFormat::*;

const ONE: (u32, Mips) = (1, Mips::Levels(1));
const SLICES: (u32, Mips) = (4, Mips::Levels(1));

/// Every object of the effect, in creation order.
pub const OBJECTS: &[ObjectInfo] = &[
    object(
        "constants",
        (Effect, UniformBuffer, ObjectSize::ConstantsLayout),
        ONE,
        (FormatRule::None, Init::Undefined),
        "the struct `Constants` of the uniform layout",
        "written once per frame before the first pass",
    ),
    object(
        "draw_params",
        (Effect, UniformBuffer, ObjectSize::Blocks {
            count: 4,
            size: crate::bindings::DRAW_PARAMS_SIZE,
        }),
        ONE,
        (FormatRule::None, Init::BlockIndex),
        "`DrawParams { slice: i32, pad: 3 x u32 }`, block s holds slice s",
        "fragment path only: bound per draw of a per-slice pass, written once",
    ),
    object(
        "source_depth",
        (Caller, Texture2D, ObjectSize::AtLeastViewport),
        ONE,
        (FormatRule::Caller, Init::Undefined),
        "Depth32Float, Depth24Plus or R32Float (read as float depth)",
        "the frame's depth buffer",
    ),
    object(
        "normals",
        (Caller, Texture2D, ObjectSize::AtLeastViewport),
        ONE,
        (FormatRule::Caller, Init::Undefined),
        "any float-readable colour format",
        "supplied normals only; decoded with normals_unpack and normals_world_to_view",
    ),
    object(
        "reconstructed_normals",
        (Effect, Texture2D, ObjectSize::Viewport),
        ONE,
        (Fixed(Rgba8Unorm), Init::Undefined),
        "rgba8unorm (n * 0.5 + 0.5)",
        "reconstructed normals only; written by prepare-depths (compute) or prepare-normals (fragment)",
    ),
    object(
        "slice_normals",
        (Effect, Texture2DArray, ObjectSize::Half),
        SLICES,
        (Fixed(crate::bindings::SLICE_NORMALS_FORMAT), Init::Undefined),
        "rgba16float (the decoded view-space normal, xyz)",
        "compute path with supplied normals and normal edges only: written by prepare-depths (layer = slice, the normal of the pixel the slice texel holds), read by adaptive-base and generate",
    ),
    object(
        "depths",
        (Effect, Texture2DArray, ObjectSize::Half),
        (4, Mips::UpTo(crate::kernel::DEPTH_MIP_LEVELS)),
        (FormatRule::DepthPrecision, Init::Undefined),
        "r16float (f16 permutations) or r32float (f32)",
        "deinterleaved view depths, layer = slice; MIP levels by depth-mip (DepthMips feature: one dispatch for levels 1..3 in compute, one draw per level in fragment)",
    ),
    object(
        "depths_spare",
        (Effect, Texture2DArray, ObjectSize::Texels([1, 1])),
        SLICES,
        (FormatRule::DepthPrecision, Init::Undefined),
        "as depths",
        "compute DepthMips only, when depths has fewer than 4 levels (half size below 8 texels): bound for the missing levels of depth-mip, never written (depth_mip_max_level)",
    ),
    object(
        "ao_ping",
        (Effect, Texture2DArray, ObjectSize::Half),
        SLICES,
        (Fixed(Rgba8Unorm), Init::Ones),
        "rgba8unorm (R = AO, G = packed edges)",
        "generate's output when blurs follow; blurs alternate ping and pong",
    ),
    object(
        "ao_pong",
        (Effect, Texture2DArray, ObjectSize::Half),
        SLICES,
        (Fixed(Rgba8Unorm), Init::Ones),
        "as ao_ping",
        "the second blur's output when more blurs follow",
    ),
    object(
        "ao_final",
        (Effect, Texture2DArray, ObjectSize::Half),
        SLICES,
        (Fixed(Rgba8Unorm), Init::Ones),
        "as ao_ping",
        "the last blur's output (generate's with no blur), read by the apply and the adaptive generate",
    ),
    object(
        "importance",
        (Effect, Texture2D, ObjectSize::Quarter),
        ONE,
        (Fixed(Rgba8Unorm), Init::Undefined),
        "rgba8unorm (R = importance)",
        "adaptive only: written by importance-generate and post B",
    ),
    object(
        "importance_pong",
        (Effect, Texture2D, ObjectSize::Quarter),
        ONE,
        (Fixed(Rgba8Unorm), Init::Undefined),
        "as importance",
        "adaptive only: written by importance post A",
    ),
    object(
        "load_counter",
        (Effect, StorageBuffer, ObjectSize::Bytes(4)),
        ONE,
        (FormatRule::None, Init::Zero),
        "u32 (atomic in importance-post-a/b)",
        "adaptive only: zeroed by post A, accumulated by post B, read by generate",
    ),
    object(
        "output",
        (Effect, Texture2D, ObjectSize::Viewport),
        ONE,
        (Fixed(Rgba8Unorm), Init::Ones),
        "rgba8unorm (R = G = B = AO, A = 1)",
        "the effect's result (pixels outside the scissor keep the 1 they were cleared to)",
    ),
    object(
        "linear_clamp",
        (Effect, LinearClampSampler, ObjectSize::None),
        ONE,
        (FormatRule::None, Init::Undefined),
        "linear min/mag, nearest MIP, clamp-to-edge",
        "compute path only (the fragment path filters by hand)",
    ),
];

/// The object of [`OBJECTS`] named `name`.
pub fn object_named(name: &str) -> Option<&'static ObjectInfo> {
    OBJECTS.iter().find(|o| o.name == name)
}

/// Which part of which object a binding role takes in one frame step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct View {
    /// An object of [`OBJECTS`].
    pub object: &'static str,
    /// One MIP level; `None`: every level (buffers and samplers: `None`).
    pub level: Option<u32>,
    /// Bound instead (its level 0) when `object` has no level `level` (a small viewport's
    /// depths for the compute depth-mip's lower targets).
    pub fallback: Option<&'static str>,
    /// One array layer (a render target); `None`: every layer.
    pub layer: Option<u32>,
    /// A uniform block of a [`ObjectSize::Blocks`] buffer.
    pub block: Option<u32>,
}

impl View {
    const fn whole(object: &'static str) -> View {
        View {
            object,
            level: None,
            fallback: None,
            layer: None,
            block: None,
        }
    }

    const fn level(object: &'static str, level: u32) -> View {
        View {
            level: Some(level),
            ..View::whole(object)
        }
    }
}

impl Resource {
    /// The object of [`OBJECTS`] this binding role is a view of, and which part, in words
    /// (the reflection document's reads and writes).
    pub const fn object(self) -> (&'static str, &'static str) {
        match self {
            Resource::Constants => ("constants", "whole buffer"),
            Resource::SourceDepth => ("source_depth", "level 0"),
            Resource::Normals => (
                "normals or reconstructed_normals",
                "the caller's, or the effect's when reconstructed",
            ),
            Resource::ReconstructedNormals => ("reconstructed_normals", "whole texture"),
            Resource::SliceNormals => ("slice_normals", "all layers"),
            Resource::Depths => ("depths", "all levels, all layers"),
            Resource::DepthsLevel0 => ("depths", "level 0, all layers"),
            Resource::DepthMipSource => ("depths", "level k - 1, all layers"),
            Resource::DepthMipTarget => ("depths", "level k, all layers"),
            Resource::DepthMipTarget2 => ("depths or depths_spare", "level k + 1, all layers"),
            Resource::DepthMipTarget3 => ("depths or depths_spare", "level k + 2, all layers"),
            Resource::AoIn => ("ao_ping, ao_pong, ao_final", "the blur's input array"),
            Resource::AoOut => ("ao_ping, ao_pong, ao_final", "the pass's output array"),
            Resource::FinalAo => ("ao_final", "all layers"),
            Resource::ImportanceIn => ("importance, importance_pong", "the pass's input"),
            Resource::ImportanceOut => ("importance, importance_pong", "the pass's output"),
            Resource::LoadCounter => ("load_counter", "4 bytes"),
            Resource::Output => ("output", "whole texture"),
            Resource::LinearClampSampler => ("linear_clamp", "-"),
            Resource::DrawParams => ("draw_params", "the draw's slice block (16 bytes)"),
        }
    }

    /// The view this role binds in `step` of a permutation with `normals`: the one mapping
    /// from roles to objects. A render target ([`crate::bindings::RenderTarget`]) passes its
    /// `layer`; a binding passes [`TargetLayer::None`].
    pub fn view(self, step: &FrameStep, normals: NormalSource, layer: TargetLayer) -> View {
        let mip = step.mip;
        let mut view = match self {
            Resource::Constants => View::whole("constants"),
            Resource::SourceDepth => View::level("source_depth", 0),
            Resource::Normals => View::whole(match normals {
                NormalSource::Supplied => "normals",
                NormalSource::Reconstructed => "reconstructed_normals",
            }),
            Resource::ReconstructedNormals => View::whole("reconstructed_normals"),
            Resource::SliceNormals => View::whole("slice_normals"),
            Resource::Depths => View::whole("depths"),
            Resource::DepthsLevel0 => View::level("depths", 0),
            Resource::DepthMipSource => View::level("depths", mip.saturating_sub(1)),
            Resource::DepthMipTarget => View::level("depths", mip),
            Resource::DepthMipTarget2 | Resource::DepthMipTarget3 => View {
                fallback: Some("depths_spare"),
                ..View::level(
                    "depths",
                    mip + 1 + u32::from(self == Resource::DepthMipTarget3),
                )
            },
            Resource::AoIn => View::whole(step.ao_in.object()),
            Resource::AoOut => View::whole(step.ao_out.object()),
            Resource::FinalAo => View::whole(crate::AoArray::Final.object()),
            Resource::ImportanceIn => View::whole(step.importance_in.object()),
            Resource::ImportanceOut => View::whole(step.importance_out.object()),
            Resource::LoadCounter => View::whole("load_counter"),
            Resource::Output => View::whole("output"),
            Resource::LinearClampSampler => View::whole("linear_clamp"),
            Resource::DrawParams => View {
                block: step.slice,
                ..View::whole("draw_params")
            },
        };
        view.layer = match layer {
            TargetLayer::None => None,
            TargetLayer::Slice(l) => Some(l),
            TargetLayer::DrawSlice => step.slice,
        };
        view
    }
}
