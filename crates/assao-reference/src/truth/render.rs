//! Visibility of every pixel's primary hit, over all cores; and noise estimates.

use super::{Occluders, TruthParams};
use crate::metrics::compare;
use crate::scene::{DepthConvention, FarPlane, Scene};
use std::sync::Mutex;

/// A_R at each pixel's primary hit. Row-major, top row first, W × H entries, like
/// [`Render`](crate::scene::Render)'s buffers.
#[derive(Clone, Debug, PartialEq)]
pub struct Truth {
    /// (W, H).
    pub size: [u32; 2],
    /// Only its far plane matters: it decides which pixels are sky.
    pub convention: DepthConvention,
    /// Visibility in [0, 1] (rounded from f64); NaN for sky pixels.
    pub visibility: Vec<f32>,
    pub params: TruthParams,
}

impl Truth {
    /// Index of pixel (x, y) in [`Truth::visibility`].
    pub fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.size[0] as usize + x as usize
    }

    /// How many pixels show no geometry (NaN).
    pub fn sky_count(&self) -> usize {
        self.visibility.iter().filter(|v| v.is_nan()).count()
    }
}

/// [`render_truth_with`] in the default convention (finite far plane) on every core.
pub fn render_truth(scene: &Scene, size: [u32; 2], params: &TruthParams) -> Truth {
    render_truth_with(scene, size, DepthConvention::default(), params, 0)
}

/// A_R at the primary hit of every pixel of a `size` image: the pixel-centre ray of
/// [`Camera::pixel_ray`](crate::scene::Camera::pixel_ray), clipped to [near, far] as
/// [`Scene::render`] clips in `conv` (a pixel is sky here exactly where it is sky there).
/// Pixel (x, y) uses the random stream of index y · W + x. `threads`: how many to use, 0 for
/// one per core; the result does not depend on it.
pub fn render_truth_with(
    scene: &Scene,
    size: [u32; 2],
    conv: DepthConvention,
    params: &TruthParams,
    threads: usize,
) -> Truth {
    let (w, h) = (size[0] as usize, size[1] as usize);
    let mut visibility = vec![f32::NAN; w * h];
    let threads = match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
    .clamp(1, h.max(1));
    let tracer = scene.tracer();
    let occluders = Occluders::new(&scene.primitives);
    let camera = &scene.camera;
    // The clipping of `Scene::render`: t in (just below near, far].
    let t_min = camera.near.next_down();
    let t_max = match conv.far {
        FarPlane::Finite => camera.far_plane(),
        FarPlane::Infinite => f64::INFINITY,
    };
    let pixel = |x: u32, y: u32| -> f32 {
        let (origin, dir) = camera.pixel_ray(size, [x, y]);
        match tracer.intersect(origin, dir, t_min, t_max) {
            Some(hit) => {
                let index = u64::from(y) * u64::from(size[0]) + u64::from(x);
                occluders.visibility_at(hit.position, hit.normal, params, index) as f32
            }
            None => f32::NAN,
        }
    };
    // Threads take rows one at a time from a shared queue (rows differ a lot in cost).
    let rows = Mutex::new(visibility.chunks_mut(w.max(1)).enumerate());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                // A poisoned lock means another worker panicked: a tool bug, re-raised below.
                let next = match rows.lock() {
                    Ok(mut rows) => rows.next(),
                    Err(_) => None,
                };
                let Some((y, row)) = next else { break };
                for (x, v) in row.iter_mut().enumerate() {
                    *v = pixel(x as u32, y as u32);
                }
            });
        }
    });
    Truth {
        size,
        convention: conv,
        visibility,
        params: *params,
    }
}

/// The noise of an estimate, from two independent ones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// RMS of the difference over √2: the standard deviation of one estimate, averaged
    /// (in the mean-square sense) over the pixels.
    pub rms: f64,
    /// Largest absolute difference of the two estimates at one pixel (not divided by √2).
    pub max_abs_difference: f64,
    /// Pixels compared (those that are not sky).
    pub pixels: usize,
}

/// Renders `scene` twice in the default convention, with `params.seed` and the next seed,
/// and compares ([`noise_between`]).
pub fn noise_estimate(scene: &Scene, size: [u32; 2], params: &TruthParams) -> Noise {
    let a = render_truth(scene, size, params);
    let other = TruthParams {
        seed: params.seed.wrapping_add(1),
        ..*params
    };
    let b = render_truth(scene, size, &other);
    // Same scene, size and convention: the sizes match.
    noise_between(&a, &b).unwrap_or(Noise {
        rms: f64::NAN,
        max_abs_difference: f64::NAN,
        pixels: 0,
    })
}

/// The noise of two estimates of the same image with different seeds; `None` when their
/// sizes differ. Over no pixels (all sky) the values are NaN.
pub fn noise_between(a: &Truth, b: &Truth) -> Option<Noise> {
    if a.size != b.size {
        return None;
    }
    let mask = vec![true; a.visibility.len()];
    let stats = compare(&a.visibility, &b.visibility, &mask).ok()?;
    Some(Noise {
        rms: stats.rmse / std::f64::consts::SQRT_2,
        max_abs_difference: stats.max_abs,
        pixels: stats.pixels,
    })
}
