//! Tests of the CPU oracle on hand-built analytic depth buffers (no scene module): the
//! shared cameras and analytic scenes here, the tests by concern in `prepare.rs`, `passes.rs`
//! and `inputs.rs`.

use assao_model::{DepthPrecision, Features, Preset, Quality, Settings};
use assao_reference::oracle::{
    self, blur_schedule, converged, importance_post_a, importance_post_b, mip_sizes, pack_edges,
    tap_offset, unpack_edges, AdaptiveInputs, BlurKind, Error, Input, Plane,
};
use glam::{Mat4, Vec3, Vec4};

const FOV: f32 = std::f32::consts::FRAC_PI_3; // 60°

/// A perspective matrix (column vectors): depth row (0, 0, a, b), w row (0, 0, w, 0).
fn persp(aspect: f32, a: f32, b: f32, w: f32) -> Mat4 {
    let fy = 1.0 / (FOV * 0.5).tan();
    Mat4::from_cols_array_2d(&[
        [fy / aspect, 0.0, 0.0, 0.0],
        [0.0, fy, 0.0, 0.0],
        [0.0, 0.0, a, w],
        [0.0, 0.0, b, 0.0],
    ])
}

/// D3D-style left-handed perspective, clip depth [0, 1] (near > far gives reversed Z).
fn perspective_lh(aspect: f32, near: f32, far: f32) -> Mat4 {
    persp(aspect, far / (far - near), -near * far / (far - near), 1.0)
}

/// Right-handed (looks down −z), clip depth [0, 1].
fn perspective_rh(aspect: f32, near: f32, far: f32) -> Mat4 {
    persp(aspect, far / (near - far), near * far / (near - far), -1.0)
}

/// A camera: projection (columns) and whether its view space is right-handed (looks down −z).
#[derive(Clone, Copy)]
struct Camera {
    proj: Mat4,
    rh: bool,
}

impl Camera {
    fn lh(w: u32, h: u32) -> Self {
        Camera {
            proj: perspective_lh(w as f32 / h as f32, 0.1, 100.0),
            rh: false,
        }
    }

    fn cols(&self) -> [[f32; 4]; 4] {
        self.proj.to_cols_array_2d()
    }

    /// View-space (internal, left-handed) direction through the centre of pixel (x, y), z = 1.
    fn ray(&self, x: u32, y: u32, w: u32, h: u32) -> Vec3 {
        let tx = 1.0 / self.proj.x_axis.x;
        let ty = 1.0 / self.proj.y_axis.y;
        let u = (x as f32 + 0.5) / w as f32;
        let v = (y as f32 + 0.5) / h as f32;
        Vec3::new(tx * (2.0 * u - 1.0), ty * (1.0 - 2.0 * v), 1.0)
    }

    /// Device depth of an internal view-space point.
    fn device_depth(&self, p: Vec3) -> f32 {
        let v = if self.rh {
            Vec3::new(p.x, p.y, -p.z)
        } else {
            p
        };
        let c = self.proj * Vec4::new(v.x, v.y, v.z, 1.0);
        c.z / c.w
    }
}

/// A rendered analytic scene: device depth, encoded normals ((n + 1) / 2) and view depths.
struct Frame {
    size: [u32; 2],
    depth: Vec<f32>,
    normals: Vec<[f32; 3]>,
    z: Vec<f32>,
}

/// Renders `hit(ray) -> Option<(z, normal)>`, `sky_depth` where it returns None.
fn render(
    cam: Camera,
    size: [u32; 2],
    sky_depth: f32,
    hit: impl Fn(Vec3) -> Option<(f32, Vec3)>,
) -> Frame {
    let [w, h] = size;
    let mut f = Frame {
        size,
        depth: Vec::new(),
        normals: Vec::new(),
        z: Vec::new(),
    };
    for y in 0..h {
        for x in 0..w {
            let d = cam.ray(x, y, w, h);
            match hit(d) {
                Some((z, n)) => {
                    f.depth.push(cam.device_depth(d * z));
                    f.normals.push(((n + Vec3::ONE) * 0.5).to_array());
                    f.z.push(z);
                }
                None => {
                    f.depth.push(sky_depth);
                    f.normals.push([0.5, 0.5, 0.0]);
                    f.z.push(f32::INFINITY);
                }
            }
        }
    }
    f
}

/// The plane n·p = c (n towards the camera, c < 0), hit along `d` (z = 1) at view depth t.
fn plane(n: Vec3, c: f32) -> impl Fn(Vec3) -> Option<(f32, Vec3)> {
    move |d: Vec3| {
        let t = c / n.dot(d);
        (t > 0.0 && t.is_finite()).then_some((t, n))
    }
}

fn facing(z: f32) -> impl Fn(Vec3) -> Option<(f32, Vec3)> {
    plane(Vec3::new(0.0, 0.0, -1.0), -z)
}

/// Floor y = −1 and back wall z = 4, seen from the side: a 90° crease.
fn crease(d: Vec3) -> Option<(f32, Vec3)> {
    let wall = (4.0, Vec3::new(0.0, 0.0, -1.0));
    if d.y < 0.0 {
        let t = -1.0 / d.y;
        if t < wall.0 {
            return Some((t, Vec3::Y));
        }
    }
    Some(wall)
}

fn input<'a>(f: &'a Frame, cam: Camera, preset: &'a Preset) -> Input<'a> {
    Input::new(&f.depth, f.size, cam.cols(), preset)
}

fn preset(name: &str) -> Preset {
    Preset::builtin_named(name).unwrap()
}

mod inputs;
mod passes;
mod prepare;
