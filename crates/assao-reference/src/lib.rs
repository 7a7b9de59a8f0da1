//! The CPU side of the toolkit's checks: analytic scenes and an independent implementation of
//! the ASSAO passes.
//!
//! - [`scene`]: scenes described in RON (camera + planes, spheres, boxes), rendered by exact
//!   ray casting into device depth (any supported convention) and view-space normals.
//! - [`oracle`]: every ASSAO pass in plain Rust (f32), written from the specification, with
//!   every intermediate exposed; plus a converged many-tap estimator.
//! - [`truth`]: radius-limited, cosine-weighted visibility ray traced against a scene's exact
//!   geometry (the physical reference).
//! - [`metrics`]: RMSE, maximum absolute error and PSNR over valid pixels.

pub mod metrics;
pub mod oracle;
pub mod scene;
pub mod truth;
