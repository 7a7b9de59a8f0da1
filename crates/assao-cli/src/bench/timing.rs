//! GPU time from timestamp queries (per pass and in total), CPU recording time and memory.

use super::limits::Limits;
use super::model::{FrameCost, Model, TexelMix};
use super::Config;
use anyhow::{Context as _, Result};
use assao_reference::scene::{encode_normal_unorm8, DepthConvention, Scene};
use assao_runtime::{gpu, Effect, EffectDesc, Frame, NormalsInput, Pass, StepInfo, Timestamps};
use std::collections::{BTreeMap, HashMap};
use std::time::Instant;

/// Median and spread of a sample, in milliseconds.
#[derive(Clone, Copy, Debug, Default)]
pub struct Spread {
    pub median_ms: f64,
    pub p10_ms: f64,
    pub p90_ms: f64,
}

impl Spread {
    pub fn of(mut values: Vec<f64>) -> Spread {
        if values.is_empty() {
            return Spread::default();
        }
        values.sort_by(f64::total_cmp);
        let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
        Spread {
            median_ms: at(0.5),
            p10_ms: at(0.1),
            p90_ms: at(0.9),
        }
    }
}

/// One configuration at one size, pooled over the scenes.
#[derive(Clone, Debug)]
pub struct Timing {
    pub size: [u32; 2],
    /// From the first pass's start to the last pass's end, in frames timestamped there only.
    pub total: Spread,
    /// The same in the frames timestamped around every pass (those of `passes`): what the
    /// per-pass timestamps cost is the difference.
    pub total_every_pass: Spread,
    /// Per pass kind (several dispatches of a kind are summed per frame), in pipeline order.
    pub passes: Vec<(Pass, Spread)>,
    /// CPU time of `Effect::record_timed` with frame timestamps, microseconds (median).
    pub record_us: f64,
    pub memory_bytes: u64,
    pub frames: usize,
    /// The cost model of this configuration's frame at this size (with the measured limits).
    pub model: Option<FrameCost>,
}

struct SceneTextures {
    depth: wgpu::TextureView,
    normals: wgpu::TextureView,
    projection: glam::Mat4,
    /// Which pixels show sky (the cost model's texel mix).
    sky: SkyMask,
}

/// Per full-resolution pixel, row-major: whether it shows sky; and how many do not, counted
/// once per scene and size rather than for every configuration.
struct SkyMask {
    sky: Vec<bool>,
    non_sky: usize,
}

impl SkyMask {
    fn new(sky: Vec<bool>) -> SkyMask {
        let non_sky = sky.iter().filter(|s| !**s).count();
        SkyMask { sky, non_sky }
    }
}

/// Keeps one effect per size and the scenes' input textures across configurations.
pub struct Timer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    effects: HashMap<([u32; 2], assao_runtime::DepthPrecision), Effect>,
    inputs: HashMap<(String, [u32; 2]), SceneTextures>,
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
    /// Seconds of untimed frames after the timer had to create inputs or an effect: that CPU
    /// work leaves the GPU idle long enough to lower its clocks, and ten warm-up frames do not
    /// raise them again (docs/performance.md, "Measured design choices").
    settle_seconds: f64,
    /// The modules of every configuration (rendered ones where a variant is not embedded).
    shaders: assao_runtime::ShaderSource,
}

const QUERIES: u32 = 4096;

impl Timer {
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        settle_seconds: f64,
        shaders: assao_runtime::ShaderSource,
    ) -> Result<Timer> {
        let query_set = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("assao_bench_timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: QUERIES,
        });
        let bytes = QUERIES as u64 * 8;
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("assao_bench_resolve"),
            size: bytes,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("assao_bench_readback"),
            size: bytes,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Timer {
            device: device.clone(),
            queue: queue.clone(),
            effects: HashMap::new(),
            inputs: HashMap::new(),
            query_set,
            resolve,
            readback,
            period_ns: queue.get_timestamp_period() as f64,
            settle_seconds,
            shaders,
        })
    }

    fn inputs(&mut self, scene: &Scene, size: [u32; 2]) -> &SceneTextures {
        let key = (scene.name.clone(), size);
        let (device, queue) = (&self.device, &self.queue);
        self.inputs.entry(key).or_insert_with(|| {
            let render = scene.render(size, DepthConvention::default());
            let normals: Vec<[u8; 3]> = render
                .normals_view
                .iter()
                .map(|n| encode_normal_unorm8(*n))
                .collect();
            let depth = gpu::upload_depth(
                device,
                queue,
                "assao_bench_depth",
                size,
                &render.device_depth,
            );
            let normals =
                gpu::upload_normals_rgba8(device, queue, "assao_bench_normals", size, &normals);
            SceneTextures {
                depth: depth.create_view(&Default::default()),
                normals: normals.create_view(&Default::default()),
                projection: render.projection,
                sky: SkyMask::new(
                    (0..render.device_depth.len())
                        .map(|i| render.is_sky(i))
                        .collect(),
                ),
            }
        })
    }

    /// Times one configuration at one size over every scene, and models its frame.
    #[allow(clippy::too_many_arguments)]
    pub fn time(
        &mut self,
        config: &Config,
        scenes: &[Scene],
        size: [u32; 2],
        warmup: u32,
        frames: u32,
        model: &mut Model,
        limits: &Limits,
    ) -> Result<Timing> {
        let mut pending = Vec::new();
        let mut totals = Vec::new();
        let mut totals_every_pass = Vec::new();
        let mut per_pass: BTreeMap<usize, (Pass, Vec<f64>)> = BTreeMap::new();
        let mut record_us = Vec::new();
        // Everything this call needs exists before the first timed frame (see `settle_seconds`).
        let key = (size, config.depth);
        let mut fresh = !self.effects.contains_key(&key);
        for scene in scenes {
            fresh |= !self.inputs.contains_key(&(scene.name.clone(), size));
            self.inputs(scene, size);
        }
        for scene in scenes {
            let textures = &self.inputs[&(scene.name.clone(), size)];
            let frame = Frame {
                depth: &textures.depth,
                normals: config
                    .supplied_normals
                    .then(|| NormalsInput::new(&textures.normals)),
                projection: textures.projection,
                clip_depth: Default::default(),
                viewport: size,
                scissor: None,
                composite: None,
            };
            if !self.effects.contains_key(&key) {
                let desc = EffectDesc {
                    depth_precision: config.depth,
                    shaders: self.shaders.clone(),
                    ..Default::default()
                };
                let effect = Effect::new(&self.device, &self.queue, desc)?;
                self.effects.insert(key, effect);
            }
            let effect = self.effects.get_mut(&key).expect("inserted");
            // Warm-up: pipelines, resources and the plan are created here.
            for _ in 0..warmup.max(1) {
                let mut encoder = self.device.create_command_encoder(&Default::default());
                effect.record(&mut encoder, &config.preset, &config.settings, &frame)?;
                self.queue.submit([encoder.finish()]);
            }
            if std::mem::take(&mut fresh) {
                let settle = Instant::now();
                while settle.elapsed().as_secs_f64() < self.settle_seconds {
                    for _ in 0..10 {
                        let mut encoder = self.device.create_command_encoder(&Default::default());
                        effect.record(&mut encoder, &config.preset, &config.settings, &frame)?;
                        self.queue.submit([encoder.finish()]);
                    }
                    self.device
                        .poll(wgpu::PollType::wait_indefinitely())
                        .context("waiting for the GPU")?;
                }
            }
            let infos: Vec<StepInfo> = effect.steps().collect();
            let steps: Vec<Pass> = infos.iter().map(|s| s.pass).collect();
            if steps.is_empty() {
                anyhow::bail!("{}: the frame recorded no pass to time", config.preset.name);
            }
            // The total from frames timestamped at their first and last pass only; the
            // per-pass profile from as many other frames timestamped around every pass.
            for every_pass in [false, true] {
                let per_frame = if every_pass {
                    2 * steps.len() as u32
                } else {
                    2
                };
                let batch = (QUERIES / per_frame).max(1);
                let mut done = 0;
                while done < frames {
                    let count = batch.min(frames - done);
                    for f in 0..count {
                        let mut encoder = self.device.create_command_encoder(&Default::default());
                        let t = Instant::now();
                        effect.record_timed(
                            &mut encoder,
                            &config.preset,
                            &config.settings,
                            &frame,
                            Timestamps {
                                query_set: &self.query_set,
                                first: f * per_frame,
                                every_pass,
                            },
                        )?;
                        if !every_pass {
                            // As an untimed frame records: one compute pass for every dispatch.
                            record_us.push(t.elapsed().as_secs_f64() * 1e6);
                        }
                        self.queue.submit([encoder.finish()]);
                    }
                    let ticks = read_queries(
                        &self.device,
                        &self.queue,
                        &self.query_set,
                        &self.resolve,
                        &self.readback,
                        count * per_frame,
                    )?;
                    let period = self.period_ns;
                    let ms = |a: u64, b: u64| b.saturating_sub(a) as f64 * period * 1e-6;
                    for t in ticks.chunks_exact(per_frame as usize) {
                        let total = ms(t[0], t[t.len() - 1]);
                        if !every_pass {
                            totals.push(total);
                            continue;
                        }
                        totals_every_pass.push(total);
                        let mut sums: BTreeMap<usize, (Pass, f64)> = BTreeMap::new();
                        for (i, pass) in steps.iter().enumerate() {
                            // Key passes by their first position so the order is the pipeline's.
                            let first = steps.iter().position(|p| p == pass).expect("present");
                            sums.entry(first).or_insert((*pass, 0.0)).1 +=
                                ms(t[2 * i], t[2 * i + 1]);
                        }
                        for (k, (pass, v)) in sums {
                            per_pass.entry(k).or_insert((pass, Vec::new())).1.push(v);
                        }
                    }
                    done += count;
                }
            }
            // After the timed frames: the last frame's importance map and load counter (a
            // short readback; the texel mix they imply is computed after the last scene, so
            // the CPU work does not idle the GPU between scenes).
            let adaptive = infos
                .iter()
                .any(|s| s.pass == Pass::ImportancePostB)
                .then(|| read_importance(&self.device, &self.queue, effect))
                .transpose()?;
            pending.push((scene.name.clone(), infos, adaptive));
        }
        let limit = config.settings.adaptive_quality_limit;
        let frame_costs = pending
            .into_iter()
            .map(|(name, infos, adaptive)| {
                let sky = &self.inputs[&(name, size)].sky;
                let mix = texel_mix(sky, size, adaptive.as_ref().map(|a| (a, limit)));
                model.frame(&infos, size, config.depth, limits, mix)
            })
            .collect::<Result<Vec<_>>>()?;
        let memory_bytes = self.effects[&(size, config.depth)].allocated_bytes();
        let frames_measured = totals.len();
        Ok(Timing {
            size,
            total: Spread::of(totals),
            total_every_pass: Spread::of(totals_every_pass),
            passes: per_pass
                .into_values()
                .map(|(pass, v)| (pass, Spread::of(v)))
                .collect(),
            record_us: Spread::of(record_us).median_ms,
            memory_bytes,
            frames: frames_measured,
            model: FrameCost::mean(&frame_costs),
        })
    }
}

/// The adaptive frame's importance map (after the smoothings), its size and the load counter.
struct Importance {
    map: Vec<u8>,
    size: [u32; 2],
    counter: u32,
}

fn read_importance(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    effect: &Effect,
) -> Result<Importance> {
    let inter = effect
        .intermediates()
        .context("no intermediates after a frame")?;
    let texture = inter
        .importance
        .context("an adaptive frame without an importance map")?;
    let counter = gpu::read_buffer(device, queue, inter.load_counter)?;
    Ok(Importance {
        map: gpu::read_texture(device, queue, texture, 0, 0)?,
        size: [texture.width(), texture.height()],
        counter: u32::from_le_bytes(counter[..4].try_into().context("the load counter")?),
    })
}

/// The share of non-sky texels and, for an adaptive frame (its importance and adaptive
/// limit), the mean extra taps a non-sky texel evaluated (spec §6.3, §6.4: the texel of slice
/// s at half-resolution p samples the importance at the centre of full-resolution pixel
/// 2p + (s mod 2, s / 2), so the full-resolution pixels enumerate every slice's texels once).
fn texel_mix(mask: &SkyMask, size: [u32; 2], adaptive: Option<(&Importance, f32)>) -> TexelMix {
    use assao_model::kernel;
    use assao_reference::oracle::{bilinear, from_unorm8, limiter, mean_importance};
    let (sky, non_sky_count) = (&mask.sky, mask.non_sky);
    let non_sky = non_sky_count as f64 / sky.len().max(1) as f64;
    let extra_taps = adaptive.map(|(importance, limit)| {
        let q = importance.size;
        let limiter = limiter(limit, mean_importance(importance.counter, q));
        let [w, h] = size;
        let rows = |ys: std::ops::Range<u32>| {
            let mut evaluated = 0u64;
            for y in ys {
                for x in 0..w {
                    if sky[(y * w + x) as usize] {
                        continue;
                    }
                    let uv =
                        glam::Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                    let wanted = bilinear(q, uv, |ix, iy| {
                        from_unorm8(importance.map[(iy * q[0] + ix) as usize])
                    });
                    let last = kernel::adaptive_tap_count(wanted, limiter);
                    evaluated += u64::from(kernel::adaptive_taps_evaluated(last));
                }
            }
            evaluated
        };
        // Rows split over the CPU's threads: the GPU waits for this between configurations.
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get() as u32);
        let chunk = h.div_ceil(threads.max(1)).max(1);
        let evaluated: u64 = std::thread::scope(|scope| {
            let workers: Vec<_> = (0..h)
                .step_by(chunk as usize)
                .map(|y0| scope.spawn(move || rows(y0..(y0 + chunk).min(h))))
                .collect();
            workers
                .into_iter()
                .map(|t| t.join().expect("a texel-mix worker (no panic path)"))
                .sum()
        });
        evaluated as f64 / non_sky_count.max(1) as f64
    });
    TexelMix {
        non_sky,
        extra_taps,
    }
}

fn read_queries(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    query_set: &wgpu::QuerySet,
    resolve: &wgpu::Buffer,
    readback: &wgpu::Buffer,
    count: u32,
) -> Result<Vec<u64>> {
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.resolve_query_set(query_set, 0..count, resolve, 0);
    encoder.copy_buffer_to_buffer(resolve, 0, readback, 0, count as u64 * 8);
    queue.submit([encoder.finish()]);
    let slice = readback.slice(..count as u64 * 8);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .context("waiting for the GPU")?;
    let ticks = {
        let view = slice.get_mapped_range().context("mapping timestamps")?;
        view.chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect()
    };
    readback.unmap();
    Ok(ticks)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A uniform importance map of `value` and the counter post B would leave for it.
    fn uniform(size: [u32; 2], value: u8) -> Importance {
        let quarter = [size[0] / 4, size[1] / 4];
        let s = assao_model::kernel::LOAD_COUNTER_STRIDE;
        let counted = quarter[0].div_ceil(s) * quarter[1].div_ceil(s);
        Importance {
            map: vec![value; (quarter[0] * quarter[1]) as usize],
            size: quarter,
            counter: counted * u32::from(value),
        }
    }

    #[test]
    fn texel_mix_counts_non_sky_texels_and_whole_groups() {
        let size = [48, 24];
        let mut pixels = vec![false; 48 * 24];
        pixels[..48 * 6].fill(true);
        let sky = SkyMask::new(pixels);
        // No importance: no extra tap.
        let none = texel_mix(&sky, size, Some((&uniform(size, 0), 0.45)));
        assert_eq!(none.non_sky, 0.75);
        assert_eq!(none.extra_taps, Some(0.0));
        // Importance 1 everywhere at limit 0.45: the limiter 0.45 gives 27 · 0.45 + 0.5 →
        // 12 taps, three whole groups of 4.
        let full = texel_mix(&sky, size, Some((&uniform(size, 255), 0.45)));
        assert_eq!(full.extra_taps, Some(12.0));
        // Limit 1: every tap.
        let all = texel_mix(&sky, size, Some((&uniform(size, 255), 1.0)));
        assert_eq!(all.extra_taps, Some(27.0));
        // Not adaptive: the sky share only.
        assert_eq!(texel_mix(&sky, size, None).extra_taps, None);
    }
}
