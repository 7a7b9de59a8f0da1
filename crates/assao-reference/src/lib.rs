//! The CPU side of the toolkit's checks: analytic scenes and an independent implementation of
//! the ASSAO passes.
//!
//! - [`scene`]: scenes described in RON (camera + planes, spheres, boxes), rendered by exact
//!   ray casting into device depth (any supported convention) and view-space normals.
//! - [`oracle`]: every ASSAO pass in plain Rust (f32), written from the specification, with
//!   every intermediate exposed; plus a converged many-tap estimator.

pub mod oracle;
pub mod scene;
