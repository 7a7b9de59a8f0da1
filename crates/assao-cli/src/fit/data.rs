//! What `assao fit` measures: each scene's render and masks, the ray-traced visibility (cached
//! on disk), the CPU oracle's AO under a set of settings, and its errors against the truth.

use crate::engine::Engine;
use crate::render::{encoded, scene_input};
use anyhow::{Context as _, Result};
use assao_reference::metrics::{self, Stats};
use assao_reference::oracle;
use assao_reference::scene::{DepthConvention, Render, Scene};
use assao_runtime::{Preset, Settings};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Whether a scene is fitted on or only reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Fit,
    HeldOut,
}

impl Role {
    /// As the report names it.
    pub fn name(self) -> &'static str {
        match self {
            Role::Fit => "fit",
            Role::HeldOut => "held out",
        }
    }
}

/// One scene as the fit uses it.
pub struct SceneData {
    pub scene: Scene,
    pub role: Role,
    pub render: Render,
    /// The encoded normals given to the estimator, or `None` to have it reconstruct them.
    pub normals: Option<Vec<[f32; 3]>>,
    /// Non-sky pixels at least `--border` pixels from every edge: what the fit minimises.
    pub interior: Vec<bool>,
    /// Non-sky pixels nearer an edge than that: reported only.
    pub border: Vec<bool>,
}

impl SceneData {
    /// Renders `scene` at `size` in the default depth convention.
    pub fn new(scene: Scene, role: Role, size: [u32; 2], border: u32, supplied: bool) -> Self {
        let render = scene.render(size, DepthConvention::default());
        let normals = supplied.then(|| encoded(&render));
        let interior = metrics::valid_mask(&render.view_depth, size, border);
        let border = metrics::border_mask(&render.view_depth, size, border);
        SceneData {
            scene,
            role,
            render,
            normals,
            interior,
            border,
        }
    }

    /// How many pixels the fit compares.
    pub fn interior_pixels(&self) -> usize {
        self.interior.iter().filter(|&&m| m).count()
    }

    /// The CPU oracle's AO in [0, 1] (its 8-bit output), as `assao render --cpu` computes it.
    pub fn ao(&self, preset: &Preset, settings: &Settings) -> Result<Vec<f32>> {
        let input = scene_input(&self.render, self.normals.as_deref());
        let bytes = Engine::Cpu
            .ao(&input, preset, settings)
            .with_context(|| format!("preset {} on scene {}", preset.name, self.scene.name))?;
        Ok(bytes.iter().map(|&b| f32::from(b) / 255.0).collect())
    }

    /// The converged many-tap estimator under the same settings (no detail AO, no blur, no
    /// 8-bit storage): what the preset's estimator tends to with unlimited taps.
    pub fn converged(&self, preset: &Preset, settings: &Settings, taps: u32) -> Result<Vec<f32>> {
        let render = &self.render;
        let input = oracle::Input {
            normals: self.normals.as_deref(),
            settings,
            ..oracle::Input::new(
                &render.device_depth,
                render.size,
                render.projection.to_cols_array_2d(),
                preset,
            )
        };
        let plane = oracle::converged(&input, taps).with_context(|| {
            format!(
                "the converged estimator of preset {} on scene {}",
                preset.name, self.scene.name
            )
        })?;
        Ok(plane.data)
    }
}

/// An image's errors against the truth.
#[derive(Clone, Copy, Debug)]
pub struct Errors {
    pub interior: Stats,
    pub border: Stats,
}

impl Errors {
    /// `ao` against `truth` over the scene's two masks.
    pub fn of(scene: &SceneData, ao: &[f32], truth: &[f32]) -> Errors {
        let stats = |mask: &[bool]| {
            metrics::compare(ao, truth, mask).expect("one size for every image of a scene")
        };
        Errors {
            interior: stats(&scene.interior),
            border: stats(&scene.border),
        }
    }
}

/// Radius-limited visibility of every pixel of `scene` at world radius `radius` (shared with
/// `assao bench` through [`crate::cache`]).
pub fn truth(scene: &SceneData, radius: f64, rays: u32, cache: &Path) -> Result<Vec<f32>> {
    crate::cache::truth(&scene.scene, scene.render.size, radius, rays, cache)
}

/// Runs `job(i)` for every `i` in `0..n` on every core, taking jobs from a shared counter, and
/// returns the results in index order: the same whatever the number of threads.
pub fn parallel<T: Send>(n: usize, job: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .clamp(1, n.max(1));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<T>>> = Mutex::new((0..n).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= n {
                    break;
                }
                let r = job(i);
                results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
            });
        }
    });
    results
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect()
}

/// The errors of every settings of `candidates` on every scene of `scenes` (with its truth in
/// `truths`), computed in parallel: `result[c][s]`.
pub fn evaluate(
    scenes: &[&SceneData],
    truths: &[&[f32]],
    preset: &Preset,
    candidates: &[Settings],
) -> Result<Vec<Vec<Errors>>> {
    let n = scenes.len();
    let flat = parallel(candidates.len() * n, |job| {
        let (c, s) = (job / n, job % n);
        let ao = scenes[s].ao(preset, &candidates[c])?;
        Ok(Errors::of(scenes[s], &ao, truths[s]))
    });
    let flat: Vec<Errors> = flat.into_iter().collect::<Result<_>>()?;
    Ok(flat.chunks(n.max(1)).map(<[Errors]>::to_vec).collect())
}

/// Mean of the scenes' interior RMSE: the objective the fit minimises.
pub fn objective(errors: &[Errors]) -> f64 {
    errors.iter().map(|e| e.interior.rmse).sum::<f64>() / errors.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_results_come_back_in_index_order() {
        let out = parallel(37, |i| i * i);
        assert_eq!(out, (0..37).map(|i| i * i).collect::<Vec<_>>());
        assert!(parallel(0, |i| i).is_empty());
    }
}
