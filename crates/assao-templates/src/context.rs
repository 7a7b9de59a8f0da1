//! The template context of one pass key: the only place a key becomes template values.

use assao_model::{
    bindings, constants, kernel, DepthPrecision, Features, Layers, NormalSource, Pass, PassKey,
    Stage,
};
use serde::Serialize;
use std::collections::BTreeMap;

/// Values every template may read. Strict mode makes a misspelt name an error.
#[derive(Serialize)]
pub struct Context {
    pub slug: String,
    /// The stage: `compute` (storage-texture writes) or `fragment` (render targets).
    pub compute: bool,
    pub fragment: bool,
    /// Fragment stage: the generated output struct (empty for compute).
    pub outputs: String,
    /// The slices computed, in order (0..3, or 0 and 3 on the checkerboard).
    pub slices: Vec<u32>,
    /// `is.<pass_name>`: true for this key's pass (names with `_` for `-`).
    pub is: BTreeMap<String, bool>,
    /// `f.<feature field>`: the key's (projected) features, plus `any_edges`.
    pub f: BTreeMap<&'static str, bool>,
    /// The adaptive base pass (shares the generate template).
    pub base: bool,
    pub supplied: bool,
    pub reconstructed: bool,
    /// Prepare deinterleaves the decoded supplied normals, which the AO passes then read
    /// (`bindings::slice_normals`).
    pub slice_normals: bool,
    /// The pass maps invocations or loop indices to slices.
    pub slice_layers: bool,
    /// Fixed taps as WGSL `vec4<f32>(x, y, weight, mip bias)` literals.
    pub taps: Vec<String>,
    pub tap_count: usize,
    /// The adaptive extra taps (index ≥ base taps) with their literals.
    pub adaptive_taps: Vec<AdaptiveTap>,
    pub wg: [u32; 3],
    /// Compute: each invocation computes a 2×2 quad of texels (`Dispatch::texels_per_invocation`).
    pub quad: bool,
    /// Generated WGSL: the uniform structs and this pass's binding declarations.
    pub structs: String,
    pub bindings: String,
    /// Kernel constants (crate assao_model::kernel), pre-formatted as WGSL literals.
    pub k: KernelConstants,
    /// The paired smart blur's first iteration: the workgroup's texels and a one-texel border.
    pub half_tile: Tile,
    /// The paired smart blur's tile: the workgroup's texels and a two-texel border.
    pub pair_tile: Tile,
    /// The compute half apply's tile of slices 0 and 3.
    pub apply_tile: ApplyTile,
    /// The compute depth MIP chain: level 1, 2, 3 texels per workgroup and axis, and the
    /// workgroup-memory entries of levels 1 and 2 (4 slices each).
    pub mip_chain: [u32; 5],
    /// Depths are stored as r16float.
    pub f16: bool,
}

/// The first entry of each of an invocation's loads when `stride` invocations load `entries`
/// tile entries: 0, stride, 2 × stride, ...
fn load_offsets(entries: u32, stride: u32) -> Vec<u32> {
    (0..entries.div_ceil(stride)).map(|k| k * stride).collect()
}

/// The half-resolution texels of slices 0 and 3 the half apply reads for a workgroup of
/// full-resolution pixels: half the workgroup's pixels per axis, one texel before them, and two
/// after (an odd scissor origin shifts the pixels by half a texel; a bilinear tap may touch one
/// more texel with weight 0).
#[derive(Serialize)]
pub struct ApplyTile {
    /// The workgroup's pixels per axis.
    pub pixels: u32,
    pub width: u32,
    /// Entries per slice.
    pub size: u32,
    /// All entries (two slices).
    pub total: u32,
    pub stride: u32,
    pub loads: Vec<u32>,
}

impl ApplyTile {
    /// The tile of a workgroup covering `pixels` (x, y) with `wg` invocations.
    fn new(pixels: [u32; 2], wg: [u32; 3]) -> ApplyTile {
        assert_eq!(pixels[0], pixels[1], "the tiles assume square workgroups");
        let width = pixels[0] / 2 + 3;
        let size = width * width;
        let total = size * 2;
        let stride = wg[0] * wg[1];
        ApplyTile {
            pixels: pixels[0],
            width,
            size,
            total,
            stride,
            loads: load_offsets(total, stride),
        }
    }
}

/// A workgroup's tile: the workgroup's texels per axis plus a border on every side;
/// loaded `size / stride` (rounded up) entries per invocation.
#[derive(Serialize)]
pub struct Tile {
    pub pixels: u32,
    pub width: u32,
    pub size: u32,
    pub stride: u32,
    /// The offsets of an invocation's loads: 0, stride, 2 × stride, ...
    pub loads: Vec<u32>,
}

impl Tile {
    /// The tile of the workgroup's texels and a `border`-texel border.
    fn new(wg: [u32; 3], border: u32) -> Tile {
        // Square workgroups (the table's 8×8 and 16×16): one tile width serves both axes.
        assert_eq!(wg[0], wg[1], "the tiles assume square workgroups");
        let pixels = wg[0];
        let width = pixels + 2 * border;
        let size = width * width;
        let stride = wg[0] * wg[1];
        Tile {
            pixels,
            width,
            size,
            stride,
            loads: load_offsets(size, stride),
        }
    }
}

#[derive(Serialize)]
pub struct AdaptiveTap {
    pub index: u32,
    pub literal: String,
    /// The first and last tap of a group of `kernel::ADAPTIVE_TAP_GROUP` under one branch.
    pub group_start: bool,
    pub group_end: bool,
}

#[derive(Serialize)]
pub struct KernelConstants {
    pub min_radius: String,
    pub edge_pack_scale: String,
    pub radius_shrink: String,
    pub halo_amount: String,
    pub mip_global_offset: String,
    pub base_weight_scale: String,
    pub mip_levels: u32,
    pub max_taps: u32,
    pub base_taps: u32,
    pub extra_taps: u32,
    pub tap_group: u32,
    pub load_counter_stride: u32,
}

/// A float as a WGSL literal that always parses as a float (`1.0`, `1e-6`).
pub fn wgsl_float(x: f32) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn tap_literal(t: &[f32; 4]) -> String {
    format!(
        "vec4<f32>({}, {}, {}, {})",
        wgsl_float(t[0]),
        wgsl_float(t[1]),
        wgsl_float(t[2]),
        wgsl_float(t[3])
    )
}

/// Whether an invocation computes a quad; the templates know one texel and the 2×2 quad.
fn quad(texels_per_invocation: [u32; 2]) -> bool {
    match texels_per_invocation {
        [1, 1] => false,
        assao_model::QUAD => true,
        other => panic!("the templates have no {other:?} texels an invocation"),
    }
}

/// Level 1, 2, 3 texels per axis of one workgroup of the compute MIP chain, and the entries of
/// the level-1 and level-2 arrays. Level 2 takes one invocation per texel and slice (4 slices ×
/// (side / 2)² = side²), level 3 a quarter of them: a square workgroup whose side 4 divides.
fn mip_chain(wg: [u32; 3]) -> [u32; 5] {
    let side = wg[0];
    let l2 = side / 2;
    assert!(
        wg[1] == side && side.is_multiple_of(4),
        "the MIP chain takes square workgroups whose side is a multiple of 4"
    );
    [side, l2, side / 4, 4 * side * side, 4 * l2 * l2]
}

impl Context {
    pub fn new(key: &PassKey) -> Context {
        let is = Pass::ALL
            .iter()
            .map(|p| (p.name().replace('-', "_"), *p == key.pass))
            .collect();
        let mut f: BTreeMap<&'static str, bool> = Features::TABLE
            .iter()
            .map(|(flag, _, field)| (*field, key.features.contains(*flag)))
            .collect();
        f.insert("any_edges", key.features.any_edges());
        let base = key.pass == Pass::AdaptiveBase;
        let tap_count = match (key.pass, key.quality) {
            (Pass::AdaptiveBase, _) => kernel::ADAPTIVE_BASE_TAPS,
            (Pass::Generate, Some(q)) if !key.features.contains(Features::ADAPTIVE) => {
                q.fixed_taps()
            }
            _ => 0,
        } as usize;
        let taps = kernel::SAMPLE_DISK[..tap_count]
            .iter()
            .map(tap_literal)
            .collect();
        let dispatch = key.dispatch();
        Context {
            slug: key.slug(),
            compute: key.stage == Stage::Compute,
            fragment: key.stage == Stage::Fragment,
            outputs: bindings::wgsl_outputs(key),
            slices: if key.features.contains(Features::HALF_SLICES) {
                vec![0, 3]
            } else {
                vec![0, 1, 2, 3]
            },
            is,
            f,
            base,
            supplied: key.normals == Some(NormalSource::Supplied),
            reconstructed: key.normals == Some(NormalSource::Reconstructed),
            slice_normals: bindings::slice_normals(key),
            slice_layers: key.stage == Stage::Compute
                && (dispatch.layers == Layers::Slices
                    || key.pass.reads().features.contains(Features::HALF_SLICES)),
            taps,
            tap_count,
            adaptive_taps: if key.features.contains(Features::ADAPTIVE) {
                (kernel::ADAPTIVE_BASE_TAPS..kernel::MAX_TAPS)
                    .map(|index| {
                        let in_group =
                            (index - kernel::ADAPTIVE_BASE_TAPS) % kernel::ADAPTIVE_TAP_GROUP;
                        AdaptiveTap {
                            index,
                            literal: tap_literal(&kernel::SAMPLE_DISK[index as usize]),
                            group_start: in_group == 0,
                            group_end: in_group + 1 == kernel::ADAPTIVE_TAP_GROUP
                                || index + 1 == kernel::MAX_TAPS,
                        }
                    })
                    .collect()
            } else {
                Vec::new()
            },
            wg: dispatch.workgroup_size,
            quad: quad(dispatch.texels_per_invocation),
            half_tile: Tile::new(dispatch.workgroup_size, 1),
            pair_tile: Tile::new(dispatch.workgroup_size, 2),
            apply_tile: ApplyTile::new(dispatch.workgroup_texels(), dispatch.workgroup_size),
            mip_chain: mip_chain(dispatch.workgroup_size),
            f16: key.depth == Some(DepthPrecision::F16),
            structs: constants::wgsl_structs(),
            bindings: bindings::wgsl_bindings(key),
            k: KernelConstants {
                min_radius: wgsl_float(kernel::MIN_RADIUS),
                edge_pack_scale: wgsl_float(kernel::EDGE_PACK_SCALE),
                radius_shrink: wgsl_float(kernel::RADIUS_SHRINK),
                halo_amount: wgsl_float(kernel::HALO_AMOUNT),
                mip_global_offset: wgsl_float(kernel::DEPTH_MIP_GLOBAL_OFFSET),
                base_weight_scale: wgsl_float(kernel::ADAPTIVE_BASE_WEIGHT_SCALE),
                mip_levels: kernel::DEPTH_MIP_LEVELS,
                max_taps: kernel::MAX_TAPS,
                base_taps: kernel::ADAPTIVE_BASE_TAPS,
                extra_taps: kernel::ADAPTIVE_EXTRA_TAPS,
                tap_group: kernel::ADAPTIVE_TAP_GROUP,
                load_counter_stride: kernel::LOAD_COUNTER_STRIDE,
            },
        }
    }
}
