//! The passes of the effect (spec §1.3), what each reads of the key, and how each is
//! dispatched: [`module_dispatch`] is the single place where a module's workgroup size,
//! texels per invocation, extent and layers are decided ([`crate::PassKey::dispatch`] calls it).

use crate::axes::named_enum;
use crate::{Features, NormalSource, Stage};
use serde::{Deserialize, Serialize};

/// One pass of the effect: a compute entry point, or in the fragment stage a vertex and fragment
/// pair. A pass is compiled once per distinct projection of the key onto the axes it reads
/// ([`Pass::reads_in`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Pass {
    /// P1: deinterleave and linearise depth into the 4 slices (and, in the compute stage,
    /// reconstruct normals).
    PrepareDepths,
    /// P1, fragment stage only: reconstruct full-resolution normals from depth (§7.1). The
    /// compute stage does this inside [`Pass::PrepareDepths`]; a render pass cannot, because the
    /// normals are full resolution and the depth slices half.
    PrepareNormals,
    /// P2: the depth MIPs of the 4 slices ("smart average", §4.8). Compute stage: levels
    /// 1..3 in one dispatch, each workgroup carrying its 32×32 texels of level 0 down to 2×2
    /// of level 3 in workgroup memory; fragment stage: one draw per level from the level above.
    DepthMip,
    /// P3: the 5-tap adaptive base pass (§1.3, §4.9).
    AdaptiveBase,
    /// P4.1: importance from the base pass (§6.1).
    ImportanceGenerate,
    /// P4.2: importance smoothing A; also zeroes the load counter (§6.2).
    ImportancePostA,
    /// P4.3: importance smoothing B; accumulates the load counter (§6.2).
    ImportancePostB,
    /// P5: the AO kernel (Q0..Q3 by quality; §4).
    Generate,
    /// P6: 3×3 plus edge-aware blur (§5.1).
    BlurSmart,
    /// P6, compute stage only: two [`Pass::BlurSmart`] iterations in one dispatch, the first
    /// kept in workgroup memory (the same arithmetic and 8-bit rounding between them).
    BlurSmartPair,
    /// P6: wide (±2 texel) edge-aware blur (§5.2).
    BlurWide,
    /// P6: 5-tap bilinear pinwheel blur (§5.3).
    BlurNonSmart,
    /// P7: edge-aware re-interleave to full resolution (§5.5).
    ApplySmart,
    /// P7: average of the four slices (§5.6).
    ApplyNonSmart,
    /// P7: average of slices 0 and 3 (§5.6, Lowest).
    ApplyNonSmartHalf,
    /// P6 + P7, compute stage only: the last [`Pass::BlurNonSmart`] iteration and
    /// [`Pass::ApplyNonSmartHalf`] in one dispatch, the blurred texels (rounded to 8 bits as
    /// the blur's store would) kept in workgroup memory ([`crate::Permutation::fuses_last_blur`]).
    BlurApplyNonSmartHalf,
}

named_enum!(Pass {
    PrepareDepths => "prepare-depths",
    PrepareNormals => "prepare-normals",
    DepthMip => "depth-mip",
    AdaptiveBase => "adaptive-base",
    ImportanceGenerate => "importance-generate",
    ImportancePostA => "importance-post-a",
    ImportancePostB => "importance-post-b",
    Generate => "generate",
    BlurSmart => "blur-smart",
    BlurSmartPair => "blur-smart-pair",
    BlurWide => "blur-wide",
    BlurNonSmart => "blur-non-smart",
    ApplySmart => "apply-smart",
    ApplyNonSmart => "apply-non-smart",
    ApplyNonSmartHalf => "apply-non-smart-half",
    BlurApplyNonSmartHalf => "blur-apply-non-smart-half",
});

/// Which axes of a [`crate::Key`] a pass's code depends on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reads {
    pub quality: bool,
    pub features: Features,
    pub normals: bool,
    pub depth: bool,
}

/// A 2D extent a dispatch covers, in terms of the viewport (W×H), half (Hw×Hh = ⌈W/2⌉×⌈H/2⌉)
/// and quarter (Qw×Qh = ⌈Hw/2⌉×⌈Hh/2⌉) sizes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Extent {
    /// W×H.
    Full,
    /// Hw×Hh.
    Half,
    /// Qw×Qh.
    Quarter,
    /// The size of the depth MIP level being written (level k: max(1, ⌊Hw / 2^k⌋) ×
    /// max(1, ⌊Hh / 2^k⌋), the texture MIP chain rule); the compute chain covers level 1.
    MipLevel,
    /// The half-resolution scissor: the user scissor halved, grown by 10 texels, clamped (§5.9).
    HalfScissor,
    /// The user's full-resolution scissor (or W×H).
    FullScissor,
}

/// The third dispatch dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Layers {
    /// One.
    One,
    /// One workgroup layer per computed slice: 4, or 2 with [`Features::HALF_SLICES`]
    /// (invocation z = 0, 1 maps to slices 0, 3).
    Slices,
}

/// How a pass is dispatched: workgroup size, the texels each invocation computes and the
/// extent it covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Dispatch {
    /// Invocations a workgroup (the shader's `@workgroup_size`).
    pub workgroup_size: [u32; 3],
    /// Texels of the extent each invocation computes, as a block: `[1, 1]`, or `[2, 2]` for
    /// a pass whose invocations each compute a 2×2 quad (the module's cost counts are per
    /// invocation, so a quad's are divided by 4 per texel).
    pub texels_per_invocation: [u32; 2],
    pub extent: Extent,
    pub layers: Layers,
}

impl Dispatch {
    /// Texels of the extent one workgroup covers (x, y).
    pub fn workgroup_texels(&self) -> [u32; 2] {
        [
            self.workgroup_size[0] * self.texels_per_invocation[0],
            self.workgroup_size[1] * self.texels_per_invocation[1],
        ]
    }

    /// Workgroup counts for a given extent size and slice count.
    pub fn workgroups(&self, extent: [u32; 2], slices: u32) -> [u32; 3] {
        let z = match self.layers {
            Layers::One => 1,
            Layers::Slices => slices,
        };
        let [x, y] = self.workgroup_texels();
        [extent[0].div_ceil(x), extent[1].div_ceil(y), z]
    }

    /// The dispatch size as a formula a porter can read, e.g. `ceil(Hw/8) x ceil(Hh/8) x 1`.
    pub fn formula(&self) -> String {
        let (w, h) = match self.extent {
            Extent::Full => ("W", "H"),
            Extent::Half => ("Hw", "Hh"),
            Extent::Quarter => ("Qw", "Qh"),
            Extent::MipLevel => ("mip_w", "mip_h"),
            Extent::HalfScissor => ("half_scissor_w", "half_scissor_h"),
            Extent::FullScissor => ("scissor_w", "scissor_h"),
        };
        let z = match self.layers {
            Layers::One => "1",
            Layers::Slices => "slices",
        };
        let [x, y] = self.workgroup_texels();
        format!("ceil({w}/{x}) x ceil({h}/{y}) x {z}")
    }

    /// The fragment-stage equivalent: what one draw covers, e.g. `draw(3) into Hw x Hh, one
    /// per slice, scissor = half scissor`.
    pub fn draw_formula(&self) -> String {
        let (target, scissor) = match self.extent {
            Extent::Full => ("W x H", None),
            Extent::Half => ("Hw x Hh", None),
            Extent::Quarter => ("Qw x Qh", None),
            Extent::MipLevel => ("mip_w x mip_h", None),
            Extent::HalfScissor => ("Hw x Hh", Some("half scissor")),
            Extent::FullScissor => ("W x H", Some("user scissor")),
        };
        let per = match self.layers {
            Layers::One => "",
            Layers::Slices => ", one draw per slice (draw.slice; the slice's layer as target)",
        };
        let scissor = scissor.map_or(String::new(), |s| format!(", scissor rectangle = {s}"));
        format!("draw(3 vertices) into {target}{per}{scissor}")
    }
}

const WG: [u32; 3] = [8, 8, 1];
/// 256 invocations a group: the passes that load a tile with a border into workgroup memory
/// (the border is a smaller share of the loads), the compute depth MIP chain and, where it
/// measured faster, generate (`PassKey::dispatch`).
pub(crate) const TILE_WG: [u32; 3] = [16, 16, 1];
/// A 2×2 quad of texels an invocation ([`Dispatch::texels_per_invocation`]).
pub const QUAD: [u32; 2] = [2, 2];

/// How a module is dispatched: its pass's [`Pass::dispatch`], then what its key changes. A
/// fragment invocation shades one texel. The compute depth MIP chain takes 16×16 workgroups
/// (one level-1 texel per invocation and slice: 2×2 of level 3 a group), and so does the compute
/// generate pass except at High: measured, not derived (docs/performance.md, "Workgroup
/// sizes").
pub fn module_dispatch(key: &crate::PassKey) -> Dispatch {
    let mut d = key.pass.dispatch();
    let compute = key.stage == Stage::Compute;
    let wide_generate = key.pass == Pass::Generate && key.quality != Some(crate::Quality::High);
    if compute && (key.pass == Pass::DepthMip || wide_generate) {
        d.workgroup_size = TILE_WG;
    }
    if !compute {
        d.texels_per_invocation = [1, 1];
    }
    d
}

/// The entry point of a compute-stage module (the templates declare it; the compiler checks).
pub const COMPUTE_ENTRY: &str = "main";
/// The vertex entry point of a fragment-stage module: a full-screen triangle from
/// `vertex_index` 0..3, no vertex buffers.
pub const VERTEX_ENTRY: &str = "vs_main";
/// The fragment entry point of a fragment-stage module.
pub const FRAGMENT_ENTRY: &str = "fs_main";

impl Pass {
    /// The axes this pass's compute code depends on.
    pub const fn reads(self) -> Reads {
        self.reads_in(Stage::Compute)
    }

    /// The features this pass's code depends on in a stage for a normal source: those of
    /// [`Pass::reads_in`], except that prepare-depths and adaptive-base read NORMAL_EDGES only
    /// where it decides whether prepare deinterleaves the decoded normals for the AO passes
    /// ([`crate::bindings::slice_normals_in`]: the compute stage with supplied normals).
    pub fn features_read(self, stage: Stage, normals: Option<NormalSource>) -> Features {
        let features = self.reads_in(stage).features;
        let decides_slice_normals = normals
            .is_some_and(|n| crate::bindings::slice_normals_in(stage, n, Features::NORMAL_EDGES));
        match self {
            Pass::PrepareDepths | Pass::AdaptiveBase if !decides_slice_normals => {
                features.difference(Features::NORMAL_EDGES)
            }
            _ => features,
        }
    }

    /// The axes this pass's code depends on in a stage (its features for every normal source:
    /// [`Pass::features_read`] narrows them). The fragment prepare pass writes only depths
    /// (normals have their own pass there), so it does not read the normal source.
    pub const fn reads_in(self, stage: Stage) -> Reads {
        let none = Reads {
            quality: false,
            features: Features::empty(),
            normals: false,
            depth: false,
        };
        match self {
            // NORMAL_EDGES: only where `features_read` keeps it.
            Pass::PrepareDepths => Reads {
                features: Features::HALF_SLICES.union(Features::NORMAL_EDGES),
                normals: matches!(stage, Stage::Compute),
                depth: true,
                ..none
            },
            Pass::DepthMip => Reads {
                depth: true,
                ..none
            },
            Pass::AdaptiveBase => Reads {
                features: Features::HALO_REDUCTION
                    .union(Features::DEPTH_MIPS)
                    .union(Features::NORMAL_EDGES)
                    .union(Features::SKIP_OFFSCREEN),
                normals: true,
                ..none
            },
            Pass::Generate => Reads {
                quality: true,
                features: Features::HALF_SLICES
                    .union(Features::DEPTH_MIPS)
                    .union(Features::HALO_REDUCTION)
                    .union(Features::DEPTH_EDGES)
                    .union(Features::NORMAL_EDGES)
                    .union(Features::DETAIL_AO)
                    .union(Features::ADAPTIVE)
                    .union(Features::SKIP_OFFSCREEN),
                normals: true,
                ..none
            },
            Pass::BlurSmart | Pass::BlurSmartPair | Pass::BlurWide | Pass::BlurNonSmart => Reads {
                features: Features::HALF_SLICES,
                ..none
            },
            Pass::PrepareNormals
            | Pass::ImportanceGenerate
            | Pass::ImportancePostA
            | Pass::ImportancePostB
            | Pass::ApplySmart
            | Pass::ApplyNonSmart
            | Pass::ApplyNonSmartHalf
            | Pass::BlurApplyNonSmartHalf => none,
        }
    }

    /// Workgroup size and dispatch extent.
    pub const fn dispatch(self) -> Dispatch {
        let (extent, layers) = match self {
            Pass::PrepareDepths => (Extent::Half, Layers::One),
            Pass::PrepareNormals => (Extent::Full, Layers::One),
            Pass::DepthMip => (Extent::MipLevel, Layers::One),
            Pass::AdaptiveBase
            | Pass::Generate
            | Pass::BlurSmart
            | Pass::BlurSmartPair
            | Pass::BlurWide
            | Pass::BlurNonSmart => (Extent::HalfScissor, Layers::Slices),
            Pass::ImportanceGenerate | Pass::ImportancePostA | Pass::ImportancePostB => {
                (Extent::Quarter, Layers::One)
            }
            Pass::ApplySmart
            | Pass::ApplyNonSmart
            | Pass::ApplyNonSmartHalf
            | Pass::BlurApplyNonSmartHalf => (Extent::FullScissor, Layers::One),
        };
        Dispatch {
            workgroup_size: match self {
                // The tiled passes, 256 invocations a group: a tile's two-texel border is then
                // 56 % of the blur pair's loads, not 125 %.
                Pass::BlurSmartPair | Pass::ApplyNonSmartHalf | Pass::BlurApplyNonSmartHalf => {
                    TILE_WG
                }
                _ => WG,
            },
            texels_per_invocation: match self {
                // Each invocation computes the 2×2 pixels over one half-resolution texel
                // (one pixel of each slice), 16×16 pixels a group: measured faster than one
                // pixel an invocation, where the same quads in the half apply and the smart
                // blur pair were not (docs/performance.md, "Workgroup sizes").
                Pass::ApplySmart => QUAD,
                // 32×32 pixels a group from a 19×19 tile of blurred texels: the quads make the
                // tile border a smaller share; the fused pass was timed with them
                // (`Permutation::fuses_last_blur`).
                Pass::BlurApplyNonSmartHalf => QUAD,
                _ => [1, 1],
            },
            extent,
            layers,
        }
    }

    /// Whether a stage has this pass: [`Pass::PrepareNormals`] is fragment-only,
    /// [`Pass::BlurSmartPair`] and [`Pass::BlurApplyNonSmartHalf`] compute-only (they need
    /// workgroup memory).
    pub const fn runs_in(self, stage: Stage) -> bool {
        match self {
            Pass::PrepareNormals => matches!(stage, Stage::Fragment),
            Pass::BlurSmartPair | Pass::BlurApplyNonSmartHalf => matches!(stage, Stage::Compute),
            _ => true,
        }
    }

    /// Blur iterations (spec §5.4) one dispatch or draw of this pass performs.
    pub const fn blur_iterations(self) -> u32 {
        match self {
            Pass::BlurSmart | Pass::BlurWide | Pass::BlurNonSmart => 1,
            Pass::BlurSmartPair => 2,
            Pass::BlurApplyNonSmartHalf => 1,
            _ => 0,
        }
    }

    /// The template file (under `templates/`) that emits this pass.
    pub const fn template(self) -> &'static str {
        match self {
            Pass::PrepareDepths | Pass::PrepareNormals => "prepare_depths.wgsl.hbs",
            Pass::DepthMip => "depth_mip.wgsl.hbs",
            Pass::AdaptiveBase | Pass::Generate => "generate.wgsl.hbs",
            Pass::ImportanceGenerate | Pass::ImportancePostA | Pass::ImportancePostB => {
                "importance.wgsl.hbs"
            }
            Pass::BlurSmart | Pass::BlurSmartPair | Pass::BlurWide | Pass::BlurNonSmart => {
                "blur.wgsl.hbs"
            }
            Pass::ApplySmart
            | Pass::ApplyNonSmart
            | Pass::ApplyNonSmartHalf
            | Pass::BlurApplyNonSmartHalf => "apply.wgsl.hbs",
        }
    }
}
