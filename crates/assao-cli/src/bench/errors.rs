//! The two references (converged estimator, ray-traced visibility), their disk cache, and the
//! errors of a configuration against both.

use super::{BenchArgs, Config};
use crate::render::{encoded, scene_input};
use anyhow::Result;
use assao_reference::metrics::{self, Stats};
use assao_reference::oracle;
use assao_reference::scene::{DepthConvention, Render, Scene};
use assao_runtime::{Preset, Settings};
use std::collections::BTreeMap;

struct SceneData {
    render: Render,
    /// The interior: not sky, `--border` pixels or more from every edge.
    mask: Vec<bool>,
    /// The border band: not sky, fewer than `--border` pixels from an edge.
    band: Vec<bool>,
}

/// Which pixels a statistic pools.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Region {
    Interior,
    Border,
}

/// (scene index, preset name, normals supplied).
type ConvergedKey = (usize, String, bool);

/// Every reference image, by scene; built once (or read from the cache).
pub struct References {
    scenes: Vec<SceneData>,
    /// (scene index, radius bits) -> visibility.
    truth: BTreeMap<(usize, u64), Vec<f32>>,
    /// (scene index, preset name, supplied) -> converged AO.
    converged: BTreeMap<ConvergedKey, Vec<f32>>,
    /// Preset name -> effective radius bits, for looking the truth up.
    radius: BTreeMap<String, u64>,
}

impl References {
    pub fn build(
        scenes: &[Scene],
        configs: &[Config],
        size: [u32; 2],
        args: &BenchArgs,
    ) -> Result<References> {
        let data: Vec<SceneData> = scenes
            .iter()
            .map(|s| {
                let render = s.render(size, DepthConvention::default());
                let mask = metrics::valid_mask(&render.view_depth, size, args.border);
                let band = metrics::border_mask(&render.view_depth, size, args.border);
                SceneData { render, mask, band }
            })
            .collect();
        // Each preset once, with the settings and truth radius its errors are measured at.
        let mut presets: BTreeMap<String, (Preset, Settings, f64)> = BTreeMap::new();
        for c in configs {
            presets.insert(
                c.preset.name.clone(),
                (
                    c.preset.clone(),
                    c.error_settings(&c.preset.settings),
                    c.truth_radius(),
                ),
            );
        }
        let scene_text = |s: &Scene| ron::to_string(s).unwrap_or_else(|_| s.name.clone());
        let pixels = (size[0] * size[1]) as usize;

        // Ray-traced visibility, one per scene and distinct radius.
        let mut radius = BTreeMap::new();
        let mut truth = BTreeMap::new();
        for (name, (_, _, r)) in &presets {
            let r = *r;
            radius.insert(name.clone(), r.to_bits());
            for (i, scene) in scenes.iter().enumerate() {
                if truth.contains_key(&(i, r.to_bits())) {
                    continue;
                }
                let values = crate::cache::truth(scene, size, r, args.rays, &args.cache)?;
                truth.insert((i, r.to_bits()), values);
            }
        }

        // Converged estimator, one per scene, preset and normal source (the estimator depends
        // on the preset's radius multiplier, near limit and halo reduction).
        let mut jobs = Vec::new();
        for (name, (preset, settings, _)) in &presets {
            for (i, scene) in scenes.iter().enumerate() {
                for supplied in [true, false] {
                    let settings = *settings;
                    let path = crate::cache::path(
                        &args.cache,
                        "converged",
                        &[
                            scene_text(scene),
                            format!("{size:?}"),
                            format!("{preset:?}"),
                            format!("{settings:?}"),
                            supplied.to_string(),
                            args.taps.to_string(),
                        ],
                    );
                    jobs.push((i, name.clone(), preset.clone(), settings, supplied, path));
                }
            }
        }
        let converged_list: Vec<Result<(ConvergedKey, Vec<f32>)>> = std::thread::scope(|scope| {
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
            let chunk = jobs.len().div_ceil(threads).max(1);
            let handles: Vec<_> = jobs
                .chunks(chunk)
                .map(|part| {
                    let data = &data;
                    scope.spawn(move || {
                        part.iter()
                            .map(|(i, name, preset, settings, supplied, path)| {
                                if let Some(v) = crate::cache::load(path, pixels) {
                                    return Ok(((*i, name.clone(), *supplied), v));
                                }
                                let render = &data[*i].render;
                                let normals = supplied.then(|| encoded(render));
                                let input = oracle::Input {
                                    normals: normals.as_deref(),
                                    settings,
                                    ..oracle::Input::new(
                                        &render.device_depth,
                                        size,
                                        render.projection.to_cols_array_2d(),
                                        preset,
                                    )
                                };
                                let plane = oracle::converged(&input, args.taps)?;
                                crate::cache::store(path, &plane.data)?;
                                Ok(((*i, name.clone(), *supplied), plane.data))
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().expect("reference thread"))
                .collect()
        });
        let mut converged = BTreeMap::new();
        for item in converged_list {
            let (key, values) = item?;
            converged.insert(key, values);
        }
        Ok(References {
            scenes: data,
            truth,
            converged,
            radius,
        })
    }

    fn pooled(&self, region: Region, pick: impl Fn(usize) -> (Vec<f32>, Vec<f32>)) -> Stats {
        let (mut a, mut b, mut mask) = (Vec::new(), Vec::new(), Vec::new());
        for (i, scene) in self.scenes.iter().enumerate() {
            let (x, y) = pick(i);
            a.extend(x);
            b.extend(y);
            mask.extend(match region {
                Region::Interior => &scene.mask,
                Region::Border => &scene.band,
            });
        }
        metrics::compare(&a, &b, &mask).expect("equal lengths by construction")
    }

    /// Converged estimator against visibility, per preset and normal source: the estimator's
    /// own bias, pooled over the scenes' interiors.
    pub fn model_bias(&self) -> Vec<(String, bool, Stats)> {
        let mut out = Vec::new();
        for (name, r) in &self.radius {
            for supplied in [true, false] {
                let stats = self.pooled(Region::Interior, |i| {
                    (
                        self.converged[&(i, name.clone(), supplied)].clone(),
                        self.truth[&(i, *r)].clone(),
                    )
                });
                out.push((name.clone(), supplied, stats));
            }
        }
        out
    }
}

/// A configuration's errors, pooled over the scenes: over their interiors, and over their
/// border bands apart.
#[derive(Clone, Debug)]
pub struct Errors {
    /// Against the converged estimator: sampling error.
    pub vs_converged: Stats,
    /// Against ray-traced visibility: model bias plus sampling error.
    pub vs_truth: Stats,
    /// The same two over the border band.
    pub border_vs_converged: Stats,
    pub border_vs_truth: Stats,
}

/// Runs the configuration on the GPU at the error size on every scene (at its error settings)
/// and compares with both references.
pub fn measure(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    effect: &mut assao_runtime::Effect,
    config: &Config,
    refs: &References,
) -> Result<Errors> {
    let settings = config.error_settings(&config.settings);
    let mut outputs = Vec::new();
    for scene in &refs.scenes {
        let render = &scene.render;
        let normals = config.supplied_normals.then(|| encoded(render));
        let input = scene_input(render, normals.as_deref());
        let bytes =
            assao_runtime::offline::run(device, queue, effect, &input, &config.preset, &settings)?;
        outputs.push(
            bytes
                .iter()
                .map(|&b| b as f32 / 255.0)
                .collect::<Vec<f32>>(),
        );
    }
    let name = config.preset.name.clone();
    let r = refs.radius[&name];
    let vs_converged = |region| {
        refs.pooled(region, |i| {
            (
                outputs[i].clone(),
                refs.converged[&(i, name.clone(), config.supplied_normals)].clone(),
            )
        })
    };
    let vs_truth = |region| {
        refs.pooled(region, |i| {
            (outputs[i].clone(), refs.truth[&(i, r)].clone())
        })
    };
    Ok(Errors {
        vs_converged: vs_converged(Region::Interior),
        vs_truth: vs_truth(Region::Interior),
        border_vs_converged: vs_converged(Region::Border),
        border_vs_truth: vs_truth(Region::Border),
    })
}
