//! The binding table: for every pass key, its resources in binding order, with their WGSL types.
//! The templates render their declarations from [`wgsl_bindings`]; the runtime builds bind group
//! layouts from [`bindings`]; a compiler test checks both against naga's reflection.

pub use crate::objects::{ObjectInfo, OBJECTS};
use crate::{constants, Features, NormalSource, Pass, PassKey, Stage};
use serde::{Deserialize, Serialize};

/// Texture dimensionality.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TextureDim {
    D2,
    D2Array,
}

/// Storage texel formats the passes write. All but `R16Float` are core WebGPU storage formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StorageFormat {
    R16Float,
    R32Float,
    Rgba8Unorm,
    Rgba16Float,
}

impl StorageFormat {
    pub const fn wgsl(self) -> &'static str {
        match self {
            StorageFormat::R16Float => "r16float",
            StorageFormat::R32Float => "r32float",
            StorageFormat::Rgba8Unorm => "rgba8unorm",
            StorageFormat::Rgba16Float => "rgba16float",
        }
    }
}

/// What kind of binding this is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BindingKind {
    /// `var<uniform>` of `Constants`.
    Uniform { size: u32 },
    /// A sampled float texture read with `textureLoad`, or with `textureSampleLevel` when
    /// `filterable`.
    Texture { dim: TextureDim, filterable: bool },
    /// A write-only storage texture.
    StorageTexture {
        dim: TextureDim,
        format: StorageFormat,
    },
    /// The linear-clamp sampler (spec §1.2 slot s1); all point reads are explicit loads.
    /// Compute stage only: the fragment stage filters by hand from four loads, so its HLSL
    /// needs no sampler heap and runs on D3D11.
    Sampler,
    /// The one-`u32` load counter (spec §6.2): atomic and read-write, or read-only.
    LoadCounter { read_write: bool },
}

/// The resource a binding takes: a role the runtime maps to a texture view, buffer or sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Resource {
    /// The uniform buffer, see [`crate::constants`].
    Constants,
    /// The caller's depth (Depth32Float, Depth24Plus or R32Float), W×H or larger, level 0.
    SourceDepth,
    /// View-space normals, full resolution: the caller's, or the reconstructed texture.
    Normals,
    /// Reconstructed normals written by prepare: rgba8unorm, W×H.
    ReconstructedNormals,
    /// Compute stage, supplied normals and normal edges: the decoded view-space normals
    /// deinterleaved into the 4 slices by prepare ([`SLICE_NORMALS_FORMAT`], 4 layers, Hw×Hh),
    /// read by the AO passes.
    SliceNormals,
    /// Deinterleaved depths, all 4 MIP levels, 4 layers, Hw×Hh.
    Depths,
    /// Deinterleaved depths, level 0 only (write view).
    DepthsLevel0,
    /// Deinterleaved depths, the level above the one being written.
    DepthMipSource,
    /// Deinterleaved depths, the level being written.
    DepthMipTarget,
    /// Compute stage: the level below [`Resource::DepthMipTarget`] (k + 1), written by the
    /// same dispatch; the 1×1 spare when the chain ends earlier (a tiny viewport).
    DepthMipTarget2,
    /// Compute stage: level k + 2, or the spare, as [`Resource::DepthMipTarget2`].
    DepthMipTarget3,
    /// AO + packed edges, 4 layers, Hw×Hh: the input of a blur pass (ping, pong).
    AoIn,
    /// AO + packed edges, 4 layers, Hw×Hh: the output of generate or a blur pass.
    AoOut,
    /// The final AO array read by the adaptive generate (base values) and the apply pass.
    FinalAo,
    /// Importance map input, Qw×Qh (map or pong).
    ImportanceIn,
    /// Importance map output, Qw×Qh.
    ImportanceOut,
    /// The importance load counter, 4 bytes.
    LoadCounter,
    /// The effect's AO output, rgba8unorm W×H.
    Output,
    /// Linear filtering, clamp-to-edge.
    LinearClampSampler,
    /// Fragment stage: the per-draw uniform ([`DRAW_PARAMS_SIZE`] bytes) holding the slice a
    /// draw writes, for the passes that run once per slice.
    DrawParams,
}

/// Size of the fragment stage's per-draw uniform `DrawParams { slice: i32 }`, padded to 16.
pub const DRAW_PARAMS_SIZE: u32 = 16;

/// Which layer of its texture a render target is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TargetLayer {
    /// A 2D texture.
    None,
    /// This fixed array layer (slice).
    Slice(u32),
    /// The layer the draw's `DrawParams.slice` names (one draw per slice).
    DrawSlice,
}

/// One colour output of a fragment-stage module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct RenderTarget {
    /// `@location(n)`.
    pub location: u32,
    /// The WGSL field name of the output struct.
    pub name: &'static str,
    pub resource: Resource,
    pub format: StorageFormat,
    pub layer: TargetLayer,
}

/// The render targets a fragment-stage module writes, by location (empty for compute). They
/// take the place of the compute module's storage-texture bindings.
pub fn render_targets(key: &PassKey) -> Vec<RenderTarget> {
    if key.stage == Stage::Compute {
        return Vec::new();
    }
    // No name ends in a digit: naga appends `_` to those in its outputs.
    const SLICE_NAMES: [&str; 4] = [
        "slice0_depth",
        "slice1_depth",
        "slice2_depth",
        "slice3_depth",
    ];
    let depth_format = depth_format(key);
    let target = |location: u32, name, resource, format, layer| RenderTarget {
        location,
        name,
        resource,
        format,
        layer,
    };
    let rgba = StorageFormat::Rgba8Unorm;
    match key.pass {
        Pass::PrepareDepths => (0..key.slice_count())
            .map(|i| {
                let slice = if key.features.contains(Features::HALF_SLICES) {
                    i * 3
                } else {
                    i
                };
                target(
                    i,
                    SLICE_NAMES[slice as usize],
                    Resource::DepthsLevel0,
                    depth_format,
                    TargetLayer::Slice(slice),
                )
            })
            .collect(),
        Pass::DepthMip => (0..4)
            .map(|i| {
                target(
                    i,
                    SLICE_NAMES[i as usize],
                    Resource::DepthMipTarget,
                    depth_format,
                    TargetLayer::Slice(i),
                )
            })
            .collect(),
        Pass::PrepareNormals => vec![target(
            0,
            "normal",
            Resource::ReconstructedNormals,
            rgba,
            TargetLayer::None,
        )],
        Pass::AdaptiveBase
        | Pass::Generate
        | Pass::BlurSmart
        | Pass::BlurSmartPair
        | Pass::BlurWide
        | Pass::BlurNonSmart => vec![target(
            0,
            "ao",
            Resource::AoOut,
            rgba,
            TargetLayer::DrawSlice,
        )],
        Pass::ImportanceGenerate | Pass::ImportancePostA | Pass::ImportancePostB => vec![target(
            0,
            "importance",
            Resource::ImportanceOut,
            rgba,
            TargetLayer::None,
        )],
        Pass::ApplySmart
        | Pass::ApplyNonSmart
        | Pass::ApplyNonSmartHalf
        | Pass::BlurApplyNonSmartHalf => {
            vec![target(0, "ao", Resource::Output, rgba, TargetLayer::None)]
        }
    }
}

/// The WGSL output struct of a fragment-stage module (empty for compute).
pub fn wgsl_outputs(key: &PassKey) -> String {
    let targets = render_targets(key);
    if targets.is_empty() {
        return String::new();
    }
    let mut out = String::from("struct FragmentOutput {\n");
    for t in targets {
        out.push_str(&format!(
            "    @location({}) {}: vec4<f32>, // {:?} {}\n",
            t.location,
            t.name,
            t.resource,
            t.format.wgsl()
        ));
    }
    out.push_str("}\n");
    out
}

/// Whether a pass key's prepare deinterleaves the decoded supplied normals into
/// [`Resource::SliceNormals`], which its AO passes then read instead of the caller's texture:
/// the compute stage with supplied normals and normal edges. Each normal is then decoded once
/// instead of five times, and generate reads one slice's normals as densely as its depths.
/// Without normal edges generate reads one normal per texel, and the extra store and read
/// cost more than they save (docs/performance.md, "Measured design choices").
pub fn slice_normals(key: &PassKey) -> bool {
    key.normals
        .is_some_and(|normals| slice_normals_in(key.stage, normals, key.features))
}

/// [`slice_normals`] of a whole permutation: whether its effect has [`Resource::SliceNormals`].
/// Every pass of such a permutation that reads normals also reads NORMAL_EDGES
/// ([`crate::Pass::features_read`]), so this holds for each of its pass keys alike.
pub fn slice_normals_in(stage: Stage, normals: NormalSource, features: Features) -> bool {
    stage == Stage::Compute
        && normals == NormalSource::Supplied
        && features.contains(Features::NORMAL_EDGES)
}

/// The texel format of [`Resource::SliceNormals`]: the decoded normal as is (not n × 0.5 +
/// 0.5: a supplied normal need not be unit length, spec §8 item 13), rounded to f16.
pub const SLICE_NORMALS_FORMAT: StorageFormat = StorageFormat::Rgba16Float;

fn depth_format(key: &PassKey) -> StorageFormat {
    match key.depth {
        Some(crate::DepthPrecision::F16) => StorageFormat::R16Float,
        _ => StorageFormat::R32Float,
    }
}

/// One binding of a pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Binding {
    pub group: u32,
    pub binding: u32,
    /// The WGSL variable name.
    pub name: &'static str,
    pub resource: Resource,
    pub kind: BindingKind,
}

/// The bind group every pass uses.
pub const GROUP: u32 = 0;

/// The bindings of a pass, in binding order (binding = index). The fragment stage has no
/// storage-texture outputs (they are [`render_targets`]), no sampler (textures are filtered by
/// hand), and a trailing [`Resource::DrawParams`] uniform for passes run once per slice.
pub fn bindings(key: &PassKey) -> Vec<Binding> {
    let list = compute_bindings(key);
    let list: Vec<(&'static str, Resource, BindingKind)> = match key.stage {
        Stage::Compute => list,
        Stage::Fragment => {
            let per_slice = key.dispatch().layers == crate::Layers::Slices;
            list.into_iter()
                .filter(|(_, _, kind)| {
                    !matches!(
                        kind,
                        BindingKind::StorageTexture { .. } | BindingKind::Sampler
                    )
                })
                .map(|(name, resource, kind)| match kind {
                    BindingKind::Texture { dim, .. } => (
                        name,
                        resource,
                        BindingKind::Texture {
                            dim,
                            filterable: false,
                        },
                    ),
                    other => (name, resource, other),
                })
                .chain(per_slice.then_some((
                    "draw",
                    Resource::DrawParams,
                    BindingKind::Uniform {
                        size: DRAW_PARAMS_SIZE,
                    },
                )))
                .collect()
        }
    };
    list.into_iter()
        .enumerate()
        .map(|(i, (name, resource, kind))| Binding {
            group: GROUP,
            binding: i as u32,
            name,
            resource,
            kind,
        })
        .collect()
}

fn compute_bindings(key: &PassKey) -> Vec<(&'static str, Resource, BindingKind)> {
    use BindingKind as K;
    use Resource as R;
    let load = |dim| K::Texture {
        dim,
        filterable: false,
    };
    let filtered = |dim| K::Texture {
        dim,
        filterable: true,
    };
    let store = |dim, format| K::StorageTexture { dim, format };
    let depth_format = depth_format(key);
    let ao_out = (
        "ao_out",
        R::AoOut,
        store(TextureDim::D2Array, StorageFormat::Rgba8Unorm),
    );
    let mut list: Vec<(&'static str, Resource, BindingKind)> = vec![(
        "constants",
        R::Constants,
        K::Uniform {
            size: constants::constants_size(),
        },
    )];
    match key.pass {
        Pass::PrepareNormals => {
            list.push(("source_depth", R::SourceDepth, load(TextureDim::D2)));
            list.push((
                "normals_out",
                R::ReconstructedNormals,
                store(TextureDim::D2, StorageFormat::Rgba8Unorm),
            ));
        }
        Pass::PrepareDepths => {
            list.push(("source_depth", R::SourceDepth, load(TextureDim::D2)));
            list.push((
                "depths_out",
                R::DepthsLevel0,
                store(TextureDim::D2Array, depth_format),
            ));
            if key.stage == Stage::Compute && key.normals == Some(NormalSource::Reconstructed) {
                list.push((
                    "normals_out",
                    R::ReconstructedNormals,
                    store(TextureDim::D2, StorageFormat::Rgba8Unorm),
                ));
            }
            if slice_normals(key) {
                list.push(("normals", R::Normals, load(TextureDim::D2)));
                list.push((
                    "slice_normals_out",
                    R::SliceNormals,
                    store(TextureDim::D2Array, SLICE_NORMALS_FORMAT),
                ));
            }
        }
        Pass::DepthMip => {
            list.push(("mip_source", R::DepthMipSource, load(TextureDim::D2Array)));
            list.push((
                "mip_target",
                R::DepthMipTarget,
                store(TextureDim::D2Array, depth_format),
            ));
            // The compute stage writes every level in one dispatch (workgroup memory carries
            // each level to the next).
            if key.stage == Stage::Compute {
                for (name, role) in [
                    ("mip_target_2", R::DepthMipTarget2),
                    ("mip_target_3", R::DepthMipTarget3),
                ] {
                    list.push((name, role, store(TextureDim::D2Array, depth_format)));
                }
            }
        }
        Pass::AdaptiveBase | Pass::Generate => {
            list.push(("depths", R::Depths, load(TextureDim::D2Array)));
            if slice_normals(key) {
                list.push(("slice_normals", R::SliceNormals, load(TextureDim::D2Array)));
            } else {
                list.push(("normals", R::Normals, load(TextureDim::D2)));
            }
            list.push(ao_out);
            if key.pass == Pass::Generate && key.features.contains(Features::ADAPTIVE) {
                list.push(("base_ao", R::FinalAo, load(TextureDim::D2Array)));
                list.push(("importance", R::ImportanceIn, filtered(TextureDim::D2)));
                list.push(("linear_clamp", R::LinearClampSampler, K::Sampler));
                list.push((
                    "load_counter",
                    R::LoadCounter,
                    K::LoadCounter { read_write: false },
                ));
            }
        }
        Pass::ImportanceGenerate => {
            list.push(("base_ao", R::FinalAo, load(TextureDim::D2Array)));
            list.push((
                "importance_out",
                R::ImportanceOut,
                store(TextureDim::D2, StorageFormat::Rgba8Unorm),
            ));
        }
        Pass::ImportancePostA | Pass::ImportancePostB => {
            list.push(("importance_in", R::ImportanceIn, filtered(TextureDim::D2)));
            list.push(("linear_clamp", R::LinearClampSampler, K::Sampler));
            list.push((
                "importance_out",
                R::ImportanceOut,
                store(TextureDim::D2, StorageFormat::Rgba8Unorm),
            ));
            list.push((
                "load_counter",
                R::LoadCounter,
                K::LoadCounter { read_write: true },
            ));
        }
        Pass::BlurSmart | Pass::BlurSmartPair | Pass::BlurWide => {
            list.push(("ao_in", R::AoIn, load(TextureDim::D2Array)));
            list.push(ao_out);
        }
        Pass::BlurNonSmart => {
            list.push(("ao_in", R::AoIn, filtered(TextureDim::D2Array)));
            list.push(("linear_clamp", R::LinearClampSampler, K::Sampler));
            list.push(ao_out);
        }
        Pass::ApplySmart
        | Pass::ApplyNonSmart
        | Pass::ApplyNonSmartHalf
        | Pass::BlurApplyNonSmartHalf => {
            // The fused pass blurs its tile's texels from the blur's input with the sampler.
            if key.pass == Pass::ApplyNonSmartHalf {
                // Filtered by hand from a workgroup tile (compute) or four loads (fragment).
                list.push(("final_ao", R::FinalAo, load(TextureDim::D2Array)));
            } else {
                list.push(("final_ao", R::FinalAo, filtered(TextureDim::D2Array)));
                list.push(("linear_clamp", R::LinearClampSampler, K::Sampler));
            }
            list.push((
                "output",
                R::Output,
                store(TextureDim::D2, StorageFormat::Rgba8Unorm),
            ));
        }
    }
    list
}

/// WGSL type of a binding.
pub fn wgsl_type(binding: &Binding) -> String {
    let kind = binding.kind;
    let dim = |d| match d {
        TextureDim::D2 => "2d",
        TextureDim::D2Array => "2d_array",
    };
    match kind {
        BindingKind::Uniform { .. } if binding.resource == Resource::DrawParams => {
            "DrawParams".into()
        }
        BindingKind::Uniform { .. } => "Constants".into(),
        BindingKind::Texture { dim: d, .. } => format!("texture_{}<f32>", dim(d)),
        BindingKind::StorageTexture { dim: d, format } => {
            format!("texture_storage_{}<{}, write>", dim(d), format.wgsl())
        }
        BindingKind::Sampler => "sampler".into(),
        BindingKind::LoadCounter { read_write: true } => "LoadCounter".into(),
        BindingKind::LoadCounter { read_write: false } => "LoadCounterValue".into(),
    }
}

/// The WGSL declarations of a pass's bindings (plus the load counter struct it needs).
pub fn wgsl_bindings(key: &PassKey) -> String {
    let mut out = String::new();
    for b in bindings(key) {
        let space = match b.kind {
            BindingKind::Uniform { .. } => "<uniform>",
            BindingKind::LoadCounter { read_write: true } => "<storage, read_write>",
            BindingKind::LoadCounter { read_write: false } => "<storage, read>",
            _ => "",
        };
        match b.kind {
            BindingKind::LoadCounter { read_write: true } => {
                out.push_str("struct LoadCounter { value: atomic<u32> }\n")
            }
            BindingKind::LoadCounter { read_write: false } => {
                out.push_str("struct LoadCounterValue { value: u32 }\n")
            }
            BindingKind::Uniform { .. } if b.resource == Resource::DrawParams => {
                out.push_str("struct DrawParams { slice: i32, pad0: u32, pad1: u32, pad2: u32 }\n")
            }
            _ => {}
        }
        out.push_str(&format!(
            "@group({}) @binding({}) var{space} {}: {};\n",
            b.group,
            b.binding,
            b.name,
            wgsl_type(&b)
        ));
    }
    out
}
