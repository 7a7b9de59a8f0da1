//! The CPU oracle: every ASSAO pass in plain f32 Rust, written from the specification
//! (`assao-spec.md`) independently of the WGSL templates, with every intermediate exposed so
//! the GPU port can be checked pass by pass. Plus [`converged`], a many-tap estimator.
//!
//! The preset's [`Features`] choose the code path; its quality chooses
//! the fixed tap count ([`Quality::fixed_taps`](assao_model::Quality::fixed_taps)), with
//! ADAPTIVE meaning the base + importance + adaptive path.
//!
//! | pass | module | spec |
//! |---|---|---|
//! | prepare depths, normals, depth MIPs | `prepare` | §1.3 P1/P2, §4.8, §7 |
//! | adaptive base, generate | `generate` | §4, §6.4 |
//! | importance generate / post A / post B | `importance` | §6.1–6.3 |
//! | blur (non-smart, wide, smart) | `blur` | §5.1–5.4 |
//! | apply (smart, non-smart) | `apply` | §5.5–5.6 |
//! | constants, sizes, scissors, schedule | `setup` | §3, §5.9 |
//!
//! Interpretations where the spec leaves something open:
//! - §3.2 besides orthographic (P32 = 0) matrices, P33 ≠ 0 (not a pure perspective), P00 ≤ 0
//!   (mirrored), P11 ≤ 0 (Y-flipped) and P23 = 0 (no depth translation) are rejected.
//! - §3.3 `L_near` is floored at `MIN_RADIUS` like every radius, so radius 0 gives no infinities.
//! - §4.5 depth edges in generate compare the neighbours with the centre's stored depth, not the
//!   precision-pulled `P_z`; detail AO (§4.7) uses the pulled `P` as the spec says.
//! - §4.9 step 2 (thin-feature fade) uses the final edges (depth × normal), unquantised.
//! - §4.10 the packed-edge byte is stored exactly (`packed/255` quantises back to itself).
//! - §7.1 normals are reconstructed from the unrounded f32 linear depths (the prepare pass has
//!   them in registers before the f16 store), at every pixel a computed slice reads as its own
//!   (with HALF_SLICES and odd sizes that includes the clamped border pixels of slice 3).
//! - §6.1 the base values outside the half scissor are the cleared (255, 255).
//! - Bilinear reads (non-smart blur, importance, apply) use exact f32 weights; GPUs quantise
//!   the sub-texel fraction (typically to 8 bits), so compare those passes with a tolerance.
//! - §2.2 a scissor with right or bottom 0 means the whole viewport; left > right or
//!   top > bottom is an error.
//!
//! Not open, but easy to misread (the spec says it; ports get it wrong):
//! - §4.2 `R_eff` uses the distance |P| of the centre before the precision pull (the spec
//!   applies the pull "after this").

mod apply;
mod blur;
mod converged;
mod generate;
mod importance;
mod prepare;
mod sampling;
mod setup;

pub use converged::{converged, MAX_CONVERGED_TAPS};
pub use generate::tap_offset;
pub use importance::{
    importance_generate, limiter, mean_importance, post_a as importance_post_a,
    post_b as importance_post_b,
};
pub use sampling::{
    bilinear, clamp_coord, from_unorm8, mirror_coord, pack_edges, point_texel, safe_pow, unorm8,
    unpack_edges, Plane,
};
pub use setup::{
    blur_schedule, check_preset, half_size, mip_sizes, rot_scale_matrices, scissors, BlurKind,
    Constants, Projection, MAX_VIEWPORT,
};

use assao_model::bindings::slice_normals_in;
use assao_model::{DepthPrecision, Features, NormalSource, Preset, SettingError, Settings, Stage};
use generate::{Mode, Slice};

/// Everything one ASSAO draw reads.
#[derive(Clone, Copy, Debug)]
pub struct Input<'a> {
    /// Device depth as the depth texture holds it, row-major, top row first.
    pub depth: &'a [f32],
    /// Depth (and normal) texture size, ≥ the viewport on each axis.
    pub depth_size: [u32; 2],
    /// W, H: the top-left part of the depth texture that is processed.
    pub viewport: [u32; 2],
    /// Supplied encoded normals (same size and layout as `depth`); `None` = reconstruct.
    pub normals: Option<&'a [[f32; 3]]>,
    /// Decode `n = enc · mul + add` (defaults 2, −1).
    pub normals_unpack: [f32; 2],
    /// Three columns, `n_view = M · n`; not normalised afterwards.
    pub normals_world_to_view: [[f32; 3]; 3],
    /// Four columns (`Mat4::to_cols_array_2d`), `clip = P · view`, clip depth in [0, 1].
    pub projection: [[f32; 4]; 4],
    /// `(left, top, right, bottom)`, right/bottom exclusive; `None` = the whole viewport.
    pub scissor: Option<[u32; 4]>,
    pub preset: &'a Preset,
    pub settings: &'a Settings,
    pub depth_precision: DepthPrecision,
    /// How an f32 becomes an f16 when stored: Vulkan lets an implementation round to nearest
    /// or toward zero (lavapipe does the latter), so the oracle can do either.
    pub f16_rounding: F16Rounding,
    /// Supplied normals are decoded once and stored as f16 before the AO passes read them, as
    /// the compute stage does with normal edges (`assao_model::bindings::slice_normals_in`);
    /// false: every pass decodes the caller's texture.
    pub f16_normals: bool,
}

/// The rounding of f32 → f16 conversions on store.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum F16Rounding {
    #[default]
    NearestEven,
    TowardZero,
}

impl<'a> Input<'a> {
    /// Defaults: viewport = depth size, reconstructed normals, decode (2, −1), identity
    /// world-to-view, no scissor, the preset's settings, f32 depth, the compute stage's normal
    /// storage.
    pub fn new(
        depth: &'a [f32],
        size: [u32; 2],
        projection: [[f32; 4]; 4],
        preset: &'a Preset,
    ) -> Self {
        Input {
            depth,
            depth_size: size,
            viewport: size,
            normals: None,
            normals_unpack: [2.0, -1.0],
            normals_world_to_view: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            projection,
            scissor: None,
            preset,
            settings: &preset.settings,
            depth_precision: DepthPrecision::F32,
            f16_rounding: F16Rounding::NearestEven,
            f16_normals: slice_normals_in(Stage::Compute, NormalSource::Supplied, preset.features),
        }
    }
}

/// Every intermediate of one run, as the GPU textures would hold them.
#[derive(Clone, Debug, PartialEq)]
pub struct Intermediates {
    pub half_size: [u32; 2],
    pub quarter_size: [u32; 2],
    /// `[min x, min y, max x, max y)`, full-res pixels.
    pub full_scissor: [u32; 4],
    /// `[min x, min y, max x, max y)`, half-res texels (spec §5.9).
    pub half_scissor: [u32; 4],
    /// The derived projection terms (spec §3.2).
    pub projection: Projection,
    /// The derived effect constants (spec §3).
    pub constants: Constants,
    /// Per slice: MIP levels as stored (1, or 4 with DEPTH_MIPS); `None` for slices not computed.
    pub depths: [Option<Vec<Plane<f32>>>; 4],
    /// The rgba8unorm reconstructed-normal texture's RGB bytes (W×H); `None` when supplied.
    pub reconstructed_normals: Option<Plane<[u8; 3]>>,
    /// Adaptive base pass output (R, G bytes) per slice; ADAPTIVE only.
    pub base: Option<[Plane<[u8; 2]>; 4]>,
    /// Importance maps after generate, post A, post B; ADAPTIVE only, and `None` where the
    /// adaptive inputs were given ([`run_given`]).
    pub importance: Option<[Plane<u8>; 3]>,
    pub load_counter: Option<u32>,
    /// The limiter `sat(limit / mean)` the adaptive generate used; ADAPTIVE only.
    pub limiter: Option<f32>,
    /// Generate output (AO byte, packed-edges byte) per computed slice.
    pub generated: [Option<Plane<[u8; 2]>>; 4],
    /// The kernels of the blur iterations, in order.
    pub blur_schedule: Vec<BlurKind>,
    /// Output of each blur iteration, in order.
    pub blurred: Vec<[Option<Plane<[u8; 2]>>; 4]>,
    /// What apply reads: the last blur output, or the generate output without blur; layers not
    /// computed hold (255, 255).
    pub final_ao: [Plane<[u8; 2]>; 4],
    /// W×H final AO byte; 255 outside the scissor.
    pub output: Plane<u8>,
}

/// Invalid input. The oracle never panics on input it is given.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Error {
    #[error("viewport {0:?} must be between 1×1 and {MAX_VIEWPORT}×{MAX_VIEWPORT}")]
    Viewport([u32; 2]),
    #[error("depth texture {depth_size:?} is smaller than the viewport {viewport:?}")]
    DepthSize {
        depth_size: [u32; 2],
        viewport: [u32; 2],
    },
    #[error("depth slice has {got} texels, the depth size says {want}")]
    DepthLength { got: usize, want: usize },
    #[error("normal slice has {got} texels, the depth size says {want}")]
    NormalsLength { got: usize, want: usize },
    #[error("the normal decode (unpack or world-to-view matrix) is not finite")]
    NormalDecode,
    #[error("unsupported projection: {0}")]
    Projection(&'static str),
    #[error(transparent)]
    Settings(#[from] SettingError),
    #[error("{0}")]
    Preset(String),
    #[error(
        "given adaptive inputs have base sizes {base:?} and importance size {importance:?}; \
         the viewport needs {half:?} and {quarter:?}"
    )]
    AdaptiveInputsSize {
        base: [[u32; 2]; 4],
        importance: [u32; 2],
        half: [u32; 2],
        quarter: [u32; 2],
    },
    #[error("scissor {0:?} has left > right or top > bottom")]
    Scissor([u32; 4]),
    #[error("converged mode needs 1..={MAX_CONVERGED_TAPS} taps, not {0}")]
    Taps(u32),
}

/// What the adaptive generate (§6.3) reads from the passes before it: an adaptive base
/// (4 layers of (R, G) bytes, half size), the final importance map (after post B, quarter
/// size) and the load counter. Given to [`run_given`] by the GPU tests, so that the generate
/// and every pass after it are compared given the GPU's own importance: a texel's importance
/// one step off moves its tap count and with it the AO by more than arithmetic error does.
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveInputs {
    pub base: [Plane<[u8; 2]>; 4],
    pub importance: Plane<u8>,
    pub load_counter: u32,
}

/// Runs every pass of the preset's permutation and returns all intermediates.
pub fn run(input: &Input) -> Result<Intermediates, Error> {
    run_given(input, None)
}

/// [`run`], except that on the adaptive path the generate reads `given` (its base, importance
/// map and load counter) instead of the oracle's own. The result then reports the given base
/// and load counter and the limiter they imply, and no importance maps (`importance` is
/// `None`). Without ADAPTIVE `given` is ignored.
pub fn run_given(input: &Input, given: Option<&AdaptiveInputs>) -> Result<Intermediates, Error> {
    let ctx = setup::Ctx::new(input)?;
    let lin = prepare::linear_depths(&ctx, input);
    let depths = prepare::depths(&ctx, input, &lin);
    let (normals, reconstructed_normals) = prepare::normals(&ctx, input, &lin);
    let slice = |p: usize| -> Option<Slice> {
        depths[p].as_deref().map(|levels| Slice {
            p,
            levels,
            normals: &normals,
        })
    };
    let cleared = Plane::filled(ctx.half, [255u8, 255]);

    let adaptive = ctx.has(Features::ADAPTIVE);
    let mut base = None;
    let mut importance = None;
    let mut load_counter = None;
    let mut limit = None;
    if let (true, Some(g)) = (adaptive, given) {
        if g.base.iter().any(|p| p.size != ctx.half) || g.importance.size != ctx.quarter {
            return Err(Error::AdaptiveInputsSize {
                base: g.base.each_ref().map(|p| p.size),
                importance: g.importance.size,
                half: ctx.half,
                quarter: ctx.quarter,
            });
        }
        limit = Some(limiter(
            ctx.c.adaptive_limit,
            mean_importance(g.load_counter, ctx.quarter),
        ));
        load_counter = Some(g.load_counter);
        base = Some(g.base.clone());
    } else if adaptive {
        let planes: [Plane<[u8; 2]>; 4] = std::array::from_fn(|p| match slice(p) {
            Some(s) => generate::generate(&ctx, &s, Mode::Base),
            None => cleared.clone(),
        });
        let generated = importance::generate(&ctx, &planes);
        let post_a = importance::post_a(&generated);
        let (post_b, counter) = importance::post_b(&post_a);
        let mean = mean_importance(counter, ctx.quarter);
        limit = Some(limiter(ctx.c.adaptive_limit, mean));
        load_counter = Some(counter);
        base = Some(planes);
        importance = Some([generated, post_a, post_b]);
    }

    let generated: [Option<Plane<[u8; 2]>>; 4] = std::array::from_fn(|p| {
        let s = slice(p)?;
        let final_importance = given
            .filter(|_| adaptive)
            .map(|g| &g.importance)
            .or(importance.as_ref().map(|i| &i[2]));
        let mode = match (&base, final_importance, limit) {
            (Some(b), Some(importance), Some(limiter)) => Mode::Adaptive {
                base: &b[p],
                importance,
                limiter,
            },
            _ => Mode::Fixed {
                taps: (ctx.quality.fixed_taps() as usize)
                    .min(assao_model::kernel::MAX_TAPS as usize),
            },
        };
        Some(generate::generate(&ctx, &s, mode))
    });

    let schedule = blur_schedule(ctx.features, input.settings.blur_pass_count);
    let mut blurred: Vec<[Option<Plane<[u8; 2]>>; 4]> = Vec::with_capacity(schedule.len());
    for &kind in &schedule {
        let src = blurred.last().unwrap_or(&generated);
        let next = std::array::from_fn(|p| src[p].as_ref().map(|s| blur::blur(&ctx, kind, s)));
        blurred.push(next);
    }
    let last = blurred.last().unwrap_or(&generated);
    let final_ao: [Plane<[u8; 2]>; 4] =
        std::array::from_fn(|p| last[p].clone().unwrap_or_else(|| cleared.clone()));
    let output = apply::apply(&ctx, &final_ao);

    Ok(Intermediates {
        half_size: ctx.half,
        quarter_size: ctx.quarter,
        full_scissor: ctx.full_scissor,
        half_scissor: ctx.half_scissor,
        projection: ctx.proj,
        constants: ctx.c.clone(),
        depths,
        reconstructed_normals,
        base,
        importance,
        load_counter,
        limiter: limit,
        generated,
        blur_schedule: schedule,
        blurred,
        final_ao,
        output,
    })
}

/// The quantities most tests want: the linear depth `mul / (add − d)` of a device depth with
/// sky handling (`Constants::view_depth`), for a projection given as columns.
pub fn view_depth(
    projection: &[[f32; 4]; 4],
    d: f32,
    precision: DepthPrecision,
) -> Result<f32, Error> {
    Ok(Projection::from_columns(projection)?.view_depth(d, precision.max_view_depth()))
}
