//! Ray-traced ground truth: radius-limited, cosine-weighted visibility against a scene's
//! exact geometry (`shared/reference/ground-truth.md`),
//!
//! A_R(x) = (1/π) ∫ V_R(x, ω) (n·ω) dω over the hemisphere around n,
//!
//! V_R(x, ω) = 0 if the ray from x along ω meets geometry within distance R, else 1. A is
//! visibility: 1 means unoccluded.
//!
//! ```
//! use assao_reference::scene::Scene;
//! use assao_reference::truth::{render_truth, visibility_at, TruthParams};
//! let scene = Scene::builtin_named("ball_on_floor").unwrap();
//! let params = TruthParams { radius: f64::INFINITY, rays: 256, seed: 0 };
//! // A floor point one radius from the contact point: A = 1 − 1 / 2^(3/2) ≈ 0.646.
//! let a = visibility_at(&scene.tracer(), [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], &params, 0);
//! assert!((a - 0.6464).abs() < 0.02);
//! let truth = render_truth(&scene, [32, 18], &params);
//! assert_eq!(truth.visibility.len(), 32 * 18);
//! ```
//!
//! The estimator, per point:
//! - `rays` is rounded to the nearest square n² (at least 1): the unit square is cut into an
//!   n × n grid and each cell gets one uniformly jittered sample (stratified sampling).
//! - Samples go through the concentric map of Shirley and Chiu onto the unit disc and are
//!   lifted to the hemisphere (Malley's method), which gives density cos θ / π, so A is the
//!   plain fraction of rays that escape: exactly 1 where nothing is hit.
//! - The tangent frame is turned about the normal by a random angle per point, so that the
//!   strata's leftover structure does not line up from pixel to pixel.
//! - The jitter and the angle come from a SplitMix64 stream seeded by mixing `seed` with the
//!   point's `pixel_index`: a point's value depends only on its inputs, never on threads.
//! - Rays start ε = [`ORIGIN_OFFSET`] × max(1, ‖x‖∞) along n from x (0.1 µm in a
//!   metre-scale scene): about 10⁹ times the rounding error of a ray-cast hit point, so a
//!   surface never occludes its own point. The bias this adds is of order ε / (distance from
//!   x to the occluder): under 10⁻⁶ for points 0.1 m or more from an edge (the thinnest
//!   built-in feature is 0.2 m). Distances are measured from the offset origin, and a hit at
//!   exactly R counts as occluding.
//!
//! Invariants:
//! - Same inputs, bit-identical output, whatever the number of threads.
//! - [`render_truth`] casts each pixel's primary ray exactly as
//!   [`Scene::render`](crate::scene::Scene::render) does (same ray, same clipping, so the same
//!   primitive and the same sky).
//! - [`Occluders`] (bounding-sphere rejection in front of the same intersection code) answers
//!   every query as the scene's [`Tracer`] does, so [`Occluders::visibility_at`] equals
//!   [`visibility_at`] bit for bit.

mod occluders;
mod render;
mod sampling;

pub use occluders::Occluders;
pub use render::{noise_between, noise_estimate, render_truth, render_truth_with, Noise, Truth};

use crate::scene::Tracer;
use glam::DVec3;
use sampling::{grid_side, Directions, SplitMix64};

/// How the visibility of one point is estimated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthParams {
    /// R, in world units: what lies farther along a ray does not occlude. ≥ 0;
    /// `f64::INFINITY` means unlimited. Default 1.2 (ASSAO's default radius).
    pub radius: f64,
    /// Rays per point, rounded to the nearest square (see [`TruthParams::rays_per_point`]).
    /// Default 1024.
    pub rays: u32,
    /// Selects the jitter; different seeds give independent estimates. Default 0.
    pub seed: u64,
}

impl Default for TruthParams {
    fn default() -> TruthParams {
        TruthParams {
            radius: 1.2,
            rays: 1024,
            seed: 0,
        }
    }
}

impl TruthParams {
    /// n, the side of the stratification grid: the nearest integer to √`rays`, at least 1.
    pub fn grid_side(&self) -> u32 {
        grid_side(self.rays)
    }

    /// The number of rays actually cast per point: n² ([`TruthParams::grid_side`] squared).
    pub fn rays_per_point(&self) -> u64 {
        u64::from(self.grid_side()).pow(2)
    }
}

/// The ray origin's offset along the normal, relative to max(1, ‖x‖∞) (see the module doc).
pub const ORIGIN_OFFSET: f64 = 1e-7;

/// A_R at surface point `point` with normal `normal` (world space; it need not be unit and
/// chooses the side that is lit), estimated with the rays of `params` and the random stream
/// of (`params.seed`, `pixel_index`). NaN when the point or normal is not finite, the normal
/// is zero, or the radius is NaN or negative.
pub fn visibility_at(
    tracer: &Tracer,
    point: [f64; 3],
    normal: [f64; 3],
    params: &TruthParams,
    pixel_index: u64,
) -> f64 {
    visibility(
        |o, d, t_max| tracer.occluded(o, d, 0.0, t_max),
        point,
        normal,
        params,
        pixel_index,
    )
}

impl Occluders {
    /// [`visibility_at`] against these occluders: the same value, faster.
    pub fn visibility_at(
        &self,
        point: [f64; 3],
        normal: [f64; 3],
        params: &TruthParams,
        pixel_index: u64,
    ) -> f64 {
        visibility(
            |o, d, t_max| self.occluded(o, d, 0.0, t_max),
            point,
            normal,
            params,
            pixel_index,
        )
    }
}

/// The estimator, given `occluded(origin, unit direction, t_max)`.
fn visibility(
    occluded: impl Fn([f64; 3], [f64; 3], f64) -> bool,
    point: [f64; 3],
    normal: [f64; 3],
    params: &TruthParams,
    pixel_index: u64,
) -> f64 {
    let p = DVec3::from(point);
    let n = DVec3::from(normal).normalize_or_zero();
    if !p.is_finite() || n == DVec3::ZERO || params.radius.is_nan() || params.radius < 0.0 {
        return f64::NAN;
    }
    let origin = (p + n * (ORIGIN_OFFSET * p.abs().max_element().max(1.0))).to_array();
    let side = params.grid_side();
    let dirs = Directions::new(n, side, SplitMix64::for_point(params.seed, pixel_index));
    let open = dirs
        .filter(|d| !occluded(origin, d.to_array(), params.radius))
        .count();
    open as f64 / (f64::from(side) * f64::from(side))
}
