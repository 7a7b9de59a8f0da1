//! Primary-ray rendering into depth and normal buffers.

use super::camera::PixelRays;
use super::{DepthConvention, FarPlane, Handedness, Scene};
use glam::{DMat4, DVec3, Mat4};

/// A normal as the rgba8unorm normal textures hold it: `n × 0.5 + 0.5`, clamped and rounded to
/// the nearest of 255 steps (the RGB bytes the GPU tests, benchmarks and bench timing upload).
pub fn encode_normal_unorm8(n: [f32; 3]) -> [u8; 3] {
    n.map(|c| ((c * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// Supplied normals as an engine holds them: 8-bit (`n × 0.5 + 0.5`) in the convention's own
/// view space, the same bytes decoded as the effect reads them (`byte / 255`, before its
/// `× 2 − 1`), and the world-to-view matrix (three columns) that turns them into ASSAO's view
/// space: a z flip when right-handed, else the identity.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineNormals {
    pub bytes: Vec<[u8; 3]>,
    pub encoded: Vec<[f32; 3]>,
    pub world_to_view: [[f32; 3]; 3],
}

/// A scene rendered in one depth convention. Every buffer is row-major, top row first,
/// W × H entries.
#[derive(Clone, Debug, PartialEq)]
pub struct Render {
    /// (W, H).
    pub size: [u32; 2],
    pub convention: DepthConvention,
    /// The matrix the depth was produced with, rounded to f32 ([`Scene::projection`]).
    pub projection: Mat4,
    /// `clip.z / clip.w` of the hit in f64, rounded to f32; sky is
    /// [`DepthConvention::clear_depth`].
    pub device_depth: Vec<f32>,
    /// Distance along the view axis (positive); `f32::INFINITY` for sky.
    pub view_depth: Vec<f32>,
    /// Unit normals in ASSAO's internal view space: x right, y up, z forward (into the
    /// screen), so a surface facing the camera has negative z. Sky: zero.
    pub normals_view: Vec<[f32; 3]>,
    /// The same normals in the convention's own view space (right-handed: z negated).
    pub normals_view_native: Vec<[f32; 3]>,
    /// The same normals in world space.
    pub normals_world: Vec<[f32; 3]>,
    /// Index of the primitive seen, −1 for sky.
    pub primitive: Vec<i32>,
}

impl Render {
    /// The normals as an engine would supply them ([`EngineNormals`]).
    pub fn engine_normals(&self) -> EngineNormals {
        let rh = self.convention.handedness == Handedness::Right;
        let native = if rh {
            &self.normals_view_native
        } else {
            &self.normals_view
        };
        let bytes: Vec<[u8; 3]> = native.iter().map(|n| encode_normal_unorm8(*n)).collect();
        let encoded = bytes.iter().map(|b| b.map(|v| v as f32 / 255.0)).collect();
        let z = if rh { -1.0 } else { 1.0 };
        EngineNormals {
            bytes,
            encoded,
            world_to_view: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, z]],
        }
    }

    /// Index of pixel (x, y) in the buffers.
    pub fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.size[0] as usize + x as usize
    }

    /// Whether pixel `i` (a buffer index) shows no geometry.
    pub fn is_sky(&self, i: usize) -> bool {
        self.primitive[i] < 0
    }

    /// How many pixels show no geometry.
    pub fn sky_count(&self) -> usize {
        self.primitive.iter().filter(|&&p| p < 0).count()
    }
}

/// One pixel of every buffer.
#[derive(Clone, Copy)]
struct Sample {
    device_depth: f32,
    view_depth: f32,
    normal_view: [f32; 3],
    normal_native: [f32; 3],
    normal_world: [f32; 3],
    primitive: i32,
}

impl Scene {
    /// Renders the scene at `size` in `conv` by casting one ray through each pixel centre.
    /// A hit counts if its view depth is in [near, far] (far infinite for
    /// [`FarPlane::Infinite`]), as a rasteriser clips. Rows are shared among threads; the
    /// result does not depend on how many.
    pub fn render(&self, size: [u32; 2], conv: DepthConvention) -> Render {
        let setup = Setup::new(self, size, conv);
        let (w, h) = (size[0] as usize, size[1] as usize);
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, h.max(1));
        let rows_per = h.div_ceil(threads).max(1);
        let samples: Vec<Sample> = std::thread::scope(|s| {
            let setup = &setup;
            let bands: Vec<_> = (0..h)
                .step_by(rows_per)
                .map(|y0| {
                    s.spawn(move || {
                        let y1 = (y0 + rows_per).min(h);
                        let mut out = Vec::with_capacity((y1 - y0) * w);
                        for y in y0..y1 {
                            out.extend((0..w).map(|x| setup.sample(x as u32, y as u32)));
                        }
                        out
                    })
                })
                .collect();
            bands
                .into_iter()
                .flat_map(|b| {
                    // A band only panics on an internal defect; surface it on this thread.
                    b.join().unwrap_or_else(|e| std::panic::resume_unwind(e))
                })
                .collect()
        });
        Render {
            size,
            convention: conv,
            projection: setup.projection.as_mat4(),
            device_depth: samples.iter().map(|s| s.device_depth).collect(),
            view_depth: samples.iter().map(|s| s.view_depth).collect(),
            normals_view: samples.iter().map(|s| s.normal_view).collect(),
            normals_view_native: samples.iter().map(|s| s.normal_native).collect(),
            normals_world: samples.iter().map(|s| s.normal_world).collect(),
            primitive: samples.iter().map(|s| s.primitive).collect(),
        }
    }
}

/// Everything per image, shared by all pixels.
struct Setup {
    tracer: super::Tracer,
    rays: PixelRays,
    origin: DVec3,
    view: DMat4,
    projection: DMat4,
    handedness: Handedness,
    /// Hits need t > t_min (t_min just below near, so t = near counts) and t ≤ t_max.
    t_min: f64,
    t_max: f64,
    axes: (DVec3, DVec3, DVec3),
    sky: Sample,
}

impl Setup {
    fn new(scene: &Scene, size: [u32; 2], conv: DepthConvention) -> Setup {
        let camera = &scene.camera;
        Setup {
            tracer: scene.tracer(),
            rays: PixelRays::new(camera, size),
            origin: DVec3::from(camera.position),
            view: camera.view_matrix(conv.handedness),
            projection: camera.projection_f64(size, conv),
            handedness: conv.handedness,
            t_min: camera.near.next_down(),
            t_max: match conv.far {
                FarPlane::Finite => camera.far_plane(),
                FarPlane::Infinite => f64::INFINITY,
            },
            axes: camera.axes(),
            sky: Sample {
                device_depth: conv.clear_depth(),
                view_depth: f32::INFINITY,
                normal_view: [0.0; 3],
                normal_native: [0.0; 3],
                normal_world: [0.0; 3],
                primitive: -1,
            },
        }
    }

    fn sample(&self, x: u32, y: u32) -> Sample {
        let d = self.rays.dir(x, y);
        let Some((t, n, primitive)) =
            self.tracer
                .intersect_vec(self.origin, d, self.t_min, self.t_max)
        else {
            return self.sky;
        };
        let view = self.view * (self.origin + d * t).extend(1.0);
        let clip = self.projection * view;
        let (right, up, forward) = self.axes;
        let internal = DVec3::new(right.dot(n), up.dot(n), forward.dot(n));
        let (native, view_depth) = match self.handedness {
            Handedness::Left => (internal, view.z),
            Handedness::Right => (internal * DVec3::new(1.0, 1.0, -1.0), -view.z),
        };
        Sample {
            device_depth: (clip.z / clip.w) as f32,
            view_depth: view_depth as f32,
            normal_view: internal.as_vec3().to_array(),
            normal_native: native.as_vec3().to_array(),
            normal_world: n.as_vec3().to_array(),
            primitive: i32::try_from(primitive).unwrap_or(i32::MAX),
        }
    }
}
