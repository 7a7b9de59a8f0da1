//! The cost model: for every step of a frame, the texture fetches (each module's static count
//! per invocation, `assao_compiler::cost`, times the texels the step computes), the
//! storage-texture stores, and the bytes it must move at least (every texture it reads once,
//! every texel it writes once), and from the measured [`Limits`] the lower bound of its GPU
//! time: the largest of fetches / fetch rate, stores / store rate and bytes / bandwidth. The
//! sum over the steps bounds the frame.
//!
//! The static count is that of a texel taking every branch; where the generate passes branch
//! on the scene, the model takes the scene's own [`TexelMix`] instead: a sky texel loads its
//! depth and returns, and an adaptive texel evaluates the extra taps its importance asks for
//! (in whole groups), not all 27.

use super::limits::{FetchFormat, Limits};
use anyhow::{anyhow, Result};
use assao_compiler::cost::{key_cost, Cost};
use assao_compiler::TemplateSet;
use assao_model::bindings::{self, BindingKind, Resource, StorageFormat};
use assao_model::uniforms::{depth_mip_levels, sizes};
use assao_model::{kernel, DepthPrecision, Features, Pass, PassKey};
use assao_runtime::{StepInfo, Written};
use std::collections::HashMap;

/// The model of one pass kind in one frame (its steps summed).
#[derive(Clone, Copy, Debug, Default)]
pub struct PassCost {
    pub fetches: f64,
    /// Storage-texture texels written.
    pub stores: f64,
    pub bytes: f64,
    /// Seconds at the measured fetch rates.
    pub fetch_s: f64,
    /// Seconds at the measured store rates.
    pub store_s: f64,
    /// Seconds at the measured bandwidth.
    pub bytes_s: f64,
    /// Σ over the steps of max(fetch_s, store_s, bytes_s).
    pub bound_s: f64,
}

impl PassCost {
    /// The limit that sets the bound: the largest of the three times.
    pub fn limited_by(&self) -> &'static str {
        if self.fetch_s >= self.store_s && self.fetch_s >= self.bytes_s {
            "fetch rates"
        } else if self.store_s >= self.bytes_s {
            "store rates"
        } else {
            "memory bandwidth"
        }
    }

    /// Adds every field of `other` divided by `n` (1: a further step of the pass; the frame
    /// count: one frame's share of a mean).
    fn add_divided(&mut self, other: &PassCost, n: f64) {
        self.fetches += other.fetches / n;
        self.stores += other.stores / n;
        self.bytes += other.bytes / n;
        self.fetch_s += other.fetch_s / n;
        self.store_s += other.store_s / n;
        self.bytes_s += other.bytes_s / n;
        self.bound_s += other.bound_s / n;
    }
}

/// The model of one frame.
#[derive(Clone, Debug, Default)]
pub struct FrameCost {
    pub passes: Vec<(Pass, PassCost)>,
    pub fetches: f64,
    pub bytes: f64,
    pub bound_s: f64,
    /// The texel mix the frame was modelled with.
    pub mix: TexelMix,
}

impl FrameCost {
    /// The limit behind the largest share of the frame's bound (each pass's bound counted for
    /// the limit that sets it).
    pub fn limited_by(&self) -> &'static str {
        let mut shares: Vec<(&'static str, f64)> = Vec::new();
        for (_, c) in &self.passes {
            match shares.iter_mut().find(|(l, _)| *l == c.limited_by()) {
                Some((_, s)) => *s += c.bound_s,
                None => shares.push((c.limited_by(), c.bound_s)),
            }
        }
        shares
            .into_iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map_or("fetch rates", |(l, _)| l)
    }

    /// The mean of frames with the same passes (one per scene), or `None` for no frame.
    pub fn mean(frames: &[FrameCost]) -> Option<FrameCost> {
        let first = frames.first()?;
        let n = frames.len() as f64;
        let mut mean = FrameCost {
            passes: first
                .passes
                .iter()
                .map(|(p, _)| (*p, PassCost::default()))
                .collect(),
            mix: TexelMix {
                non_sky: 0.0,
                extra_taps: first.mix.extra_taps.map(|_| 0.0),
            },
            ..FrameCost::default()
        };
        for f in frames {
            mean.mix.non_sky += f.mix.non_sky / n;
            if let (Some(m), Some(e)) = (&mut mean.mix.extra_taps, f.mix.extra_taps) {
                *m += e / n;
            }
            mean.fetches += f.fetches / n;
            mean.bytes += f.bytes / n;
            mean.bound_s += f.bound_s / n;
            for ((_, into), (_, c)) in mean.passes.iter_mut().zip(&f.passes) {
                into.add_divided(c, n);
            }
        }
        Some(mean)
    }
}

/// What a scene's texels do where the generate passes branch on data.
#[derive(Clone, Copy, Debug, Default)]
pub struct TexelMix {
    /// The share of texels that are not sky (a sky texel loads its depth and returns).
    pub non_sky: f64,
    /// The adaptive generate: the mean extra taps a non-sky texel evaluates
    /// (`kernel::adaptive_taps_evaluated` of its tap count), from the frame's own importance
    /// map and load counter.
    pub extra_taps: Option<f64>,
}

/// Static costs per module, computed once.
pub struct Model {
    templates: TemplateSet,
    costs: HashMap<PassKey, Cost>,
}

fn storage(format: StorageFormat) -> FetchFormat {
    match format {
        StorageFormat::R16Float => FetchFormat::R16Float,
        StorageFormat::R32Float => FetchFormat::R32Float,
        StorageFormat::Rgba8Unorm => FetchFormat::Rgba8Unorm,
        StorageFormat::Rgba16Float => FetchFormat::Rgba16Float,
    }
}

impl Model {
    pub fn new() -> Result<Model> {
        Ok(Model {
            templates: TemplateSet::embedded()?,
            costs: HashMap::new(),
        })
    }

    fn cost(&mut self, key: &PassKey) -> Result<&Cost> {
        if !self.costs.contains_key(key) {
            let c = key_cost(&self.templates, key)?;
            self.costs.insert(*key, c);
        }
        Ok(&self.costs[key])
    }

    /// The model of a frame with these steps at this viewport. `depth` is the depth storage;
    /// the caller's depth is r32float and supplied normals rgba8unorm (as the bench uploads
    /// them).
    pub fn frame(
        &mut self,
        steps: &[StepInfo],
        viewport: [u32; 2],
        depth: DepthPrecision,
        limits: &Limits,
        mix: TexelMix,
    ) -> Result<FrameCost> {
        let [full, half, quarter] = sizes(viewport);
        let area = |s: [u32; 2]| s[0] as f64 * s[1] as f64;
        let depth_format = match depth {
            DepthPrecision::F16 => FetchFormat::R16Float,
            DepthPrecision::F32 => FetchFormat::R32Float,
        };
        let levels = depth_mip_levels(viewport);
        let level_area = |k: u32| area([(half[0] >> k).max(1), (half[1] >> k).max(1)]);
        let mut frame = FrameCost {
            mix,
            ..FrameCost::default()
        };
        for step in steps {
            let binds = bindings::bindings(&step.key);
            let mut cost = self.cost(&step.key)?.clone();
            if matches!(step.pass, Pass::Generate | Pass::AdaptiveBase) {
                apply_mix(&mut cost, &step.key, &binds, mix);
            }
            let texels = step.texels as f64;
            let mip = match step.writes {
                Written::Depths(k) => k,
                _ => 0,
            };
            // What a read binding's texel is, and the bytes of the part of the object it reads.
            let read = |resource: Resource| -> Option<(FetchFormat, f64)> {
                let d = depth_format.bytes() as f64;
                Some(match resource {
                    Resource::SourceDepth => (FetchFormat::R32Float, 4.0 * area(full)),
                    Resource::Normals => (FetchFormat::Rgba8Unorm, 4.0 * area(full)),
                    Resource::SliceNormals => {
                        let format = storage(bindings::SLICE_NORMALS_FORMAT);
                        (format, 4.0 * format.bytes() as f64 * area(half))
                    }
                    Resource::Depths => (
                        depth_format,
                        4.0 * d * (0..levels).map(level_area).sum::<f64>(),
                    ),
                    Resource::DepthMipSource => {
                        (depth_format, 4.0 * d * level_area(mip.saturating_sub(1)))
                    }
                    Resource::AoIn | Resource::FinalAo => {
                        (FetchFormat::Rgba8Unorm, 4.0 * 4.0 * area(half))
                    }
                    Resource::ImportanceIn => (FetchFormat::Rgba8Unorm, 4.0 * area(quarter)),
                    _ => return None,
                })
            };
            let mut fetch_s = 0.0;
            let mut fetches = 0.0;
            let mut store_s = 0.0;
            let mut stores = 0.0;
            let mut bytes = 0.0;
            for b in &binds {
                let n = cost.loads.get(b.name).copied().unwrap_or(0.0)
                    + cost.samples.get(b.name).copied().unwrap_or(0.0);
                match b.kind {
                    BindingKind::Texture { .. } if n > 0.0 => {
                        let (format, footprint) = read(b.resource).ok_or_else(|| {
                            anyhow!("{}: no footprint for {:?}", step.key, b.resource)
                        })?;
                        let count = n * texels;
                        fetches += count;
                        fetch_s += count / limits.rate(format);
                        bytes += footprint;
                    }
                    BindingKind::StorageTexture { format, .. } => {
                        // A MIP level is written once whole (the compute chain's deeper levels
                        // by fewer invocations than it has); any other target once a texel
                        // per store.
                        let level = match b.resource {
                            Resource::DepthMipTarget => Some(mip),
                            Resource::DepthMipTarget2 => Some(mip + 1),
                            Resource::DepthMipTarget3 => Some(mip + 2),
                            _ => None,
                        };
                        let written = match level {
                            Some(k) if k < levels => 4.0 * level_area(k),
                            Some(_) => 0.0,
                            None => cost.stores.get(b.name).copied().unwrap_or(0.0) * texels,
                        };
                        let format = storage(format);
                        stores += written;
                        store_s += written / limits.store_rate(format);
                        bytes += written * format.bytes() as f64;
                    }
                    _ => {}
                }
            }
            for t in bindings::render_targets(&step.key) {
                bytes += texels * storage(t.format).bytes() as f64;
            }
            let bytes_s = bytes / limits.bandwidth.rate;
            let bound_s = fetch_s.max(store_s).max(bytes_s);
            let step_cost = PassCost {
                fetches,
                stores,
                bytes,
                fetch_s,
                store_s,
                bytes_s,
                bound_s,
            };
            match frame.passes.iter_mut().find(|(p, _)| *p == step.pass) {
                Some((_, c)) => c.add_divided(&step_cost, 1.0),
                None => frame.passes.push((step.pass, step_cost)),
            }
            frame.fetches += fetches;
            frame.bytes += bytes;
            frame.bound_s += bound_s;
        }
        Ok(frame)
    }
}

/// Turns the static count of a generate pass (a non-sky texel, every adaptive tap) into the
/// mean over the scene's texels.
fn apply_mix(cost: &mut Cost, key: &PassKey, binds: &[bindings::Binding], mix: TexelMix) {
    let depths = binds
        .iter()
        .find(|b| matches!(b.resource, Resource::Depths | Resource::DepthsLevel0))
        .map(|b| b.name);
    if let (Pass::Generate, Some(extra), Some(name)) = (key.pass, mix.extra_taps, depths) {
        if key.features.contains(Features::ADAPTIVE) {
            let skipped = f64::from(kernel::ADAPTIVE_EXTRA_TAPS) - extra;
            if let Some(n) = cost.loads.get_mut(name) {
                *n -= f64::from(kernel::TAP_DEPTH_LOADS) * skipped;
            }
        }
    }
    for (name, n) in cost.loads.iter_mut().chain(cost.samples.iter_mut()) {
        // A sky texel's one fetch: its own depth.
        let sky = if Some(name.as_str()) == depths {
            1.0
        } else {
            0.0
        };
        *n = mix.non_sky * *n + (1.0 - mix.non_sky) * sky;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use assao_model::{Quality, Stage};

    fn highest_generate() -> PassKey {
        PassKey::all_in(Stage::Compute)
            .into_iter()
            .find(|k| {
                k.pass == Pass::Generate
                    && k.quality == Some(Quality::Highest)
                    && k.features.contains(Features::ADAPTIVE)
            })
            .expect("an adaptive generate key")
    }

    #[test]
    fn the_mix_scales_the_static_count() {
        let key = highest_generate();
        let cost = key_cost(&TemplateSet::embedded().unwrap(), &key).unwrap();
        let binds = bindings::bindings(&key);
        let depths = |c: &Cost| c.loads["depths"];
        // Every texel non-sky and every extra tap: the static count.
        let mut all = cost.clone();
        let every = f64::from(kernel::ADAPTIVE_EXTRA_TAPS);
        apply_mix(
            &mut all,
            &key,
            &binds,
            TexelMix {
                non_sky: 1.0,
                extra_taps: Some(every),
            },
        );
        assert_eq!(all, cost);
        // No extra tap: two depth loads fewer a tap, nothing else changes.
        let mut none = cost.clone();
        apply_mix(
            &mut none,
            &key,
            &binds,
            TexelMix {
                non_sky: 1.0,
                extra_taps: Some(0.0),
            },
        );
        assert_eq!(depths(&none), depths(&cost) - 2.0 * every);
        assert_eq!(none.fetches(), cost.fetches() - 2.0 * every);
        // All sky: one depth load a texel and no other fetch.
        let mut sky = cost.clone();
        apply_mix(
            &mut sky,
            &key,
            &binds,
            TexelMix {
                non_sky: 0.0,
                extra_taps: Some(every),
            },
        );
        assert_eq!(sky.fetches(), 1.0);
        assert_eq!(depths(&sky), 1.0);
        // Half sky, half taking every branch: the mean.
        let mut half = cost.clone();
        apply_mix(
            &mut half,
            &key,
            &binds,
            TexelMix {
                non_sky: 0.5,
                extra_taps: Some(every),
            },
        );
        assert_eq!(half.fetches(), 0.5 * cost.fetches() + 0.5);
    }
}
