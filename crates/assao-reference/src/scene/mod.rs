//! Analytic scenes: a camera and a list of planes, spheres and boxes, described in RON and
//! rendered on the CPU by exact ray casting (f64 arithmetic, f32 storage) into a device depth
//! buffer of any [`DepthConvention`], linear view depth and normals, at any resolution.
//!
//! ```
//! use assao_reference::scene::{DepthConvention, Scene};
//! let scene = Scene::builtin_named("ball_on_floor").unwrap();
//! let render = scene.render([67, 45], DepthConvention::default());
//! assert_eq!(render.device_depth.len(), 67 * 45);
//! let hit = scene.intersect([0.0, 5.0, 0.0], [0.0, -1.0, 0.0], f64::INFINITY).unwrap();
//! assert_eq!(hit.primitive, 1); // the ball, from straight above
//! ```
//!
//! A scene file (the built-in ones are in the repository's `scenes/`; `up` defaults to +Y,
//! `far` to none, `rotation_degrees` to none):
//!
//! ```ron
//! (
//!     name: "example",
//!     camera: (position: (0.0, 2.2, 4.2), look_at: (0.0, 0.4, 0.0), fov_y_degrees: 50.0, near: 0.1),
//!     primitives: [
//!         Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0)),
//!         Sphere(center: (0.0, 1.0, 0.0), radius: 1.0),
//!         Box(center: (2.0, 0.5, 0.0), half_extents: (0.5, 0.5, 0.5), rotation_degrees: (0.0, 30.0, 0.0)),
//!     ],
//! )
//! ```
//!
//! Conventions:
//! - World space is right-handed with +Y up; one unit is meant as one metre.
//! - Pixel (x, y) is sampled at its centre, top row first: NDC x = 2 (x + ½) / W − 1,
//!   NDC y = 1 − 2 (y + ½) / H. The ray from the camera position through that point of the
//!   image plane has a forward component of exactly one, so its parameter t is the view depth.
//! - Rendering clips like a rasteriser: only hits with view depth in [near, far] count, far
//!   being infinite for [`FarPlane::Infinite`] and [`Camera::far_plane`] for
//!   [`FarPlane::Finite`]; what lies beyond is sky.
//! - Device depth is `clip.z / clip.w` of the hit's view-space position under the f64
//!   projection ([`Scene::projection_f64`]), rounded once to f32; [`Render::projection`] is
//!   that matrix rounded to f32, so the depth buffer and the matrix a GPU receives agree.
//!
//! Invariants:
//! - [`Scene::parse`] never panics: every problem is a [`SceneError`] naming the file, line,
//!   column and field. A parsed scene satisfies [`Scene::validate`].
//! - Intersection is exact up to f64 rounding (closed forms, no tessellation, no iteration),
//!   and its API ([`Scene::intersect`], [`Tracer`], [`Primitive::intersect`]) is public so
//!   that ray-traced ground truth tests against the very geometry that was rendered.
//! - Output depends only on the scene and the arguments, not on the number of threads.

mod camera;
mod convention;
mod file;
mod geometry;
mod render;

pub use convention::{DepthConvention, FarPlane, Handedness, ZRange};
pub use file::{InvalidScene, SceneError, BUILTIN_SOURCES};
pub use geometry::{Hit, Tracer, RAY_EPSILON};
pub use render::{encode_normal_unorm8, EngineNormals, Render};

use serde::{Deserialize, Serialize};

/// A camera and the geometry it looks at. Read one with [`Scene::parse`] or [`Scene::load`];
/// one built in code (or deserialized directly) should pass [`Scene::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The scene's name; for a built-in scene, its file stem. Lower-case letters, digits,
    /// `_` and `-`.
    pub name: String,
    pub camera: Camera,
    /// Primitives are numbered by their position here ([`Hit::primitive`]).
    pub primitives: Vec<Primitive>,
}

/// A perspective pinhole camera.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// World space.
    pub position: [f64; 3],
    /// A point the view direction goes through; differs from `position`.
    pub look_at: [f64; 3],
    /// Which way is up on screen; not parallel to the view direction, need not be unit or
    /// perpendicular to it. Default [`Camera::DEFAULT_UP`].
    #[serde(default = "default_up")]
    pub up: [f64; 3],
    /// Vertical field of view, in (0, 180) degrees. The horizontal one follows from the
    /// aspect ratio W / H.
    pub fov_y_degrees: f64,
    /// Distance of the near plane along the view axis, > 0.
    pub near: f64,
    /// Distance of the far plane, > near, used by [`FarPlane::Finite`] conventions. `None`:
    /// [`Camera::DEFAULT_FAR_OVER_NEAR`] × near (see [`Camera::far_plane`]).
    #[serde(default)]
    pub far: Option<f64>,
}

fn default_up() -> [f64; 3] {
    Camera::DEFAULT_UP
}

/// A surface. Every primitive is opaque and two-sided: a hit's normal faces the ray.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Primitive {
    /// The infinite plane through `point` perpendicular to `normal` (any non-zero length).
    Plane { point: [f64; 3], normal: [f64; 3] },
    /// A sphere, radius > 0.
    Sphere { center: [f64; 3], radius: f64 },
    /// A box with half extents > 0 along its local axes, rotated about its centre: world =
    /// center + Rx(a) · Ry(b) · Rz(c) · local, angles in degrees (intrinsic X, then Y, then Z;
    /// glam's `EulerRot::XYZ`). Default rotation none.
    Box {
        center: [f64; 3],
        half_extents: [f64; 3],
        #[serde(default)]
        rotation_degrees: [f64; 3],
    },
}

impl Scene {
    /// The view matrix of the camera ([`Camera::view_matrix`]).
    pub fn view_matrix(&self, handedness: Handedness) -> glam::DMat4 {
        self.camera.view_matrix(handedness)
    }

    /// The projection the depth of a `size` render in `conv` is made with, in f64
    /// ([`Camera::projection_f64`]).
    pub fn projection_f64(&self, size: [u32; 2], conv: DepthConvention) -> glam::DMat4 {
        self.camera.projection_f64(size, conv)
    }

    /// [`Scene::projection_f64`] rounded to f32: the matrix a GPU receives.
    pub fn projection(&self, size: [u32; 2], conv: DepthConvention) -> glam::Mat4 {
        self.camera.projection(size, conv)
    }

    /// The primitives prepared for many intersection queries.
    pub fn tracer(&self) -> Tracer {
        Tracer::new(&self.primitives)
    }

    /// The nearest hit of the ray `origin + t · dir` with t in ([`RAY_EPSILON`], `t_max`],
    /// world space. `dir` need not be unit (t is in units of its length). For many rays,
    /// build a [`Scene::tracer`] once instead.
    pub fn intersect(&self, origin: [f64; 3], dir: [f64; 3], t_max: f64) -> Option<Hit> {
        self.tracer().intersect(origin, dir, RAY_EPSILON, t_max)
    }
}
