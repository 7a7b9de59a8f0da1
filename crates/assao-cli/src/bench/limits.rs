//! The machine's achievable limits, measured on the same GPU in the same run as the effect:
//! point-sampled texture fetches with an ASSAO-like scattered footprint (per format),
//! storage-texture stores (per format, the faster of one and four texels per invocation),
//! and memory bandwidth (a buffer copy larger than any cache). They are the denominators of
//! the cost model's lower bound ([`super::model`]).
//!
//! A bound is only as good as its limits, and a cold GPU measures them low (docs/performance.md,
//! "Limits the bound can trust"). So the GPU is
//! first kept busy for the settle time, and each microbenchmark then runs in rounds (each the
//! median of `runs` dispatches) until two consecutive rounds agree within [`AGREEMENT`]; a
//! rate whose rounds never agreed is reported as not settled, and the report trusts no bound
//! it enters.
//!
//! The shaders here are measurement tooling, not ASSAO passes, so they are written in this file
//! rather than in `templates/` and are in no bundle.

use anyhow::{Context as _, Result};
use assao_model::kernel;
use assao_runtime::gpu;
use std::fmt::Write as _;

/// Texel formats the passes fetch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FetchFormat {
    R32Float,
    R16Float,
    Rgba8Unorm,
    Rgba16Float,
}

impl FetchFormat {
    pub const ALL: [FetchFormat; 4] = [
        FetchFormat::R32Float,
        FetchFormat::R16Float,
        FetchFormat::Rgba8Unorm,
        FetchFormat::Rgba16Float,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FetchFormat::R32Float => "r32float",
            FetchFormat::R16Float => "r16float",
            FetchFormat::Rgba8Unorm => "rgba8unorm",
            FetchFormat::Rgba16Float => "rgba16float",
        }
    }

    pub fn bytes(self) -> u64 {
        match self {
            FetchFormat::R32Float | FetchFormat::Rgba8Unorm => 4,
            FetchFormat::R16Float => 2,
            FetchFormat::Rgba16Float => 8,
        }
    }

    fn wgpu(self) -> wgpu::TextureFormat {
        match self {
            FetchFormat::R32Float => wgpu::TextureFormat::R32Float,
            FetchFormat::R16Float => wgpu::TextureFormat::R16Float,
            FetchFormat::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
            FetchFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
        }
    }
}

/// Two consecutive rounds of a microbenchmark agree when they differ by at most this share of
/// the faster.
pub const AGREEMENT: f64 = 0.02;
/// Rounds after which a microbenchmark whose rounds still disagree is reported as not settled.
pub const MAX_ROUNDS: u32 = 12;

/// A rate (per second) measured in rounds until two consecutive rounds agreed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measured {
    /// The faster of the last two rounds.
    pub rate: f64,
    /// Rounds run, each the median of the limits' `runs` dispatches.
    pub rounds: u32,
    /// |a − b| / max(a, b) of the last two rounds.
    pub spread: f64,
}

impl Measured {
    /// Whether the last two rounds agreed within [`AGREEMENT`].
    pub fn settled(&self) -> bool {
        self.spread <= AGREEMENT
    }

    /// "482.1 G/s (3 rounds, spread 0.4 %)", with "not settled" where the rounds disagreed.
    pub fn describe(&self, unit: &str, scale: f64) -> String {
        format!(
            "{:.3} {unit} ({} rounds, spread {:.1} %{})",
            self.rate * scale,
            self.rounds,
            100.0 * self.spread,
            if self.settled() { "" } else { ", not settled" }
        )
    }
}

/// The fetch rates of one texel format (fetches per second).
#[derive(Clone, Copy, Debug)]
pub struct FetchRate {
    pub format: FetchFormat,
    /// Taps rotated per pixel, as every pass's footprint: the rate the bound uses.
    pub per_pixel: Measured,
    /// The same taps with one rotation per workgroup: the most cache-friendly footprint.
    /// Informative: a layout of one rotation per workgroup lost more in locality than this
    /// gains (docs/performance.md, "Measured design choices").
    pub uniform_rotation: Measured,
}

/// What was measured.
#[derive(Clone, Debug)]
pub struct Limits {
    /// Texture size of the fetch test (a half-resolution slice array: W×H×4 layers).
    pub fetch_size: [u32; 2],
    /// Radius of the scattered footprint, in texels.
    pub fetch_radius: f32,
    /// Point-sampled fetch rates, one entry per format.
    pub fetch_rates: Vec<FetchRate>,
    /// Storage-texture stores per second (the faster of one store per invocation and four),
    /// one entry per format the device can store (r16float needs adapter-specific format
    /// features), over the fetch test's texels.
    pub store_rates: Vec<(FetchFormat, Measured)>,
    /// Bytes per second read plus written by a buffer copy of `copy_bytes`.
    pub bandwidth: Measured,
    pub copy_bytes: u64,
    /// Dispatches per round.
    pub runs: u32,
    /// Seconds the GPU was kept busy before the first round.
    pub settle_seconds: f64,
}

impl std::fmt::Display for Limits {
    /// One line: every fetch rate, every store rate and the bandwidth.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Every format's per-pixel rate, then every format's uniform-rotation rate.
        for uniform in [false, true] {
            for r in &self.fetch_rates {
                let (label, rate) = if uniform {
                    (" uniform rotation", r.uniform_rotation)
                } else {
                    ("", r.per_pixel)
                };
                write!(
                    f,
                    "{}{label} {}, ",
                    r.format.name(),
                    rate.describe("Gfetch/s", 1e-9)
                )?;
            }
        }
        for (format, rate) in &self.store_rates {
            write!(
                f,
                "{} stores {}, ",
                format.name(),
                rate.describe("G/s", 1e-9)
            )?;
        }
        write!(f, "bandwidth {}", self.bandwidth.describe("GB/s", 1e-9))
    }
}

impl Limits {
    pub fn rate(&self, format: FetchFormat) -> f64 {
        self.fetch_rates
            .iter()
            .find(|r| r.format == format)
            .map_or(f64::NAN, |r| r.per_pixel.rate)
    }

    /// Stores per second of `format`; infinite (no bound) where it was not measured, which is
    /// only where the device cannot store it and so no pass does.
    pub fn store_rate(&self, format: FetchFormat) -> f64 {
        self.store_rates
            .iter()
            .find(|(f, _)| *f == format)
            .map_or(f64::INFINITY, |(_, r)| r.rate)
    }

    /// The limits the bound uses whose rounds never agreed, by name ("r32float fetches").
    pub fn unsettled(&self) -> Vec<String> {
        let mut out = Vec::new();
        for r in &self.fetch_rates {
            if !r.per_pixel.settled() {
                out.push(format!("{} fetches", r.format.name()));
            }
        }
        for (format, m) in &self.store_rates {
            if !m.settled() {
                out.push(format!("{} stores", format.name()));
            }
        }
        if !self.bandwidth.settled() {
            out.push("memory bandwidth".to_owned());
        }
        out
    }
}

const TAPS: usize = 32;
const WORKGROUP: u32 = 8;

/// A compute shader fetching `TAPS` texels per invocation from one slice of a 2D array, at the
/// sample disk's offsets (the effect's own, spec §4.3) scaled to `radius` and rotated per 4x4
/// pixel pattern and slice, as the generate pass does (or, `uniform_rotation`, per workgroup);
/// it writes the sum so nothing is elided.
fn fetch_shader(uniform_rotation: bool) -> String {
    let pattern = if uniform_rotation {
        "(wg.x & 3u) + 4u * (wg.y & 3u)"
    } else {
        "(gid.x & 3u) + 4u * (gid.y & 3u)"
    };
    let mut disk = String::new();
    for t in &kernel::SAMPLE_DISK[..TAPS] {
        let _ = write!(disk, "vec2<f32>({:?}, {:?}), ", t[0], t[1]);
    }
    format!(
        "struct Params {{ size: vec2<u32>, radius: f32, pad: u32 }}
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var src: texture_2d_array<f32>;
@group(0) @binding(2) var dst: texture_storage_2d_array<r32float, write>;
const DISK = array<vec2<f32>, {TAPS}>({disk});
@compute @workgroup_size({WORKGROUP}, {WORKGROUP}, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32>) {{
    if (any(gid.xy >= params.size)) {{ return; }}
    let k = f32({pattern}) + f32(gid.z) * 0.25;
    let a = k * 0.3926991;
    let c = cos(a) * params.radius;
    let s = sin(a) * params.radius;
    let last = vec2<i32>(params.size) - 1;
    let p = vec2<i32>(gid.xy);
    var sum = 0.0;
    for (var i = 0; i < {TAPS}; i++) {{
        let d = DISK[i];
        let o = vec2<i32>(round(vec2<f32>(c * d.x - s * d.y, s * d.x + c * d.y)));
        sum += textureLoad(src, clamp(p + o, vec2<i32>(0), last), i32(gid.z), 0).x;
    }}
    textureStore(dst, gid.xy, i32(gid.z), vec4<f32>(sum, 0.0, 0.0, 0.0));
}}
"
    )
}

/// A compute shader storing into a 4-layer 2D array of `format` one texel per invocation (its
/// own layer's) or, `all_layers`, four (one in each layer): nothing but the stores (a value
/// from the texel's coordinates, so no two neighbours are equal).
fn store_shader(format: FetchFormat, all_layers: bool) -> String {
    let (first, layers) = if all_layers {
        ("0u", "4u")
    } else {
        ("gid.z", "gid.z + 1u")
    };
    format!(
        "@group(0) @binding(0) var dst: texture_storage_2d_array<{}, write>;
@compute @workgroup_size({WORKGROUP}, {WORKGROUP}, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {{
    if (any(gid.xy >= textureDimensions(dst))) {{ return; }}
    for (var z = {first}; z < {layers}; z++) {{
        let v = f32((gid.x ^ (gid.y * 7u) ^ (z * 13u)) & 255u) / 255.0;
        textureStore(dst, gid.xy, i32(z), vec4<f32>(v, 1.0 - v, 0.5 * v, 1.0));
    }}
}}
",
        format.name()
    )
}

const COPY_SHADER: &str = "
@group(0) @binding(0) var<storage, read> src: array<vec4<u32>>;
@group(0) @binding(1) var<storage, read_write> dst: array<vec4<u32>>;
@compute @workgroup_size(256, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) n: vec3<u32>) {
    let i = gid.x + gid.y * n.x * 256u;
    if (i < arrayLength(&src)) {
        dst[i] = src[i];
    }
}
";

struct Gpu<'a> {
    device: &'a wgpu::Device,
    queue: &'a wgpu::Queue,
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
}

impl Gpu<'_> {
    /// Median GPU time in seconds of `runs` dispatches, each in its own compute pass.
    fn time(
        &self,
        pipeline: &wgpu::ComputePipeline,
        bind_group: &wgpu::BindGroup,
        groups: [u32; 3],
        runs: u32,
    ) -> Result<f64> {
        let mut encoder = self.device.create_command_encoder(&Default::default());
        // One untimed warm-up dispatch.
        for r in 0..=runs {
            let timestamp_writes = (r > 0).then(|| wgpu::ComputePassTimestampWrites {
                query_set: &self.query_set,
                beginning_of_pass_write_index: Some(2 * (r - 1)),
                end_of_pass_write_index: Some(2 * (r - 1) + 1),
            });
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("assao_bench_limits"),
                timestamp_writes,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            pass.dispatch_workgroups(groups[0], groups[1], groups[2]);
        }
        encoder.resolve_query_set(&self.query_set, 0..2 * runs, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, 16 * runs as u64);
        self.queue.submit([encoder.finish()]);
        let slice = self.readback.slice(..16 * runs as u64);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .context("waiting for the GPU")?;
        let ticks: Vec<u64> = {
            let view = slice.get_mapped_range().context("mapping timestamps")?;
            view.chunks_exact(8)
                .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect()
        };
        self.readback.unmap();
        let period = self.queue.get_timestamp_period() as f64 * 1e-9;
        let mut times: Vec<f64> = ticks
            .chunks_exact(2)
            .map(|t| t[1].saturating_sub(t[0]) as f64 * period)
            .collect();
        times.sort_by(f64::total_cmp);
        Ok(times[times.len() / 2])
    }
}

impl Gpu<'_> {
    /// `work` units (fetches, stores, bytes) per second of the dispatch, in rounds until two
    /// consecutive rounds agree within [`AGREEMENT`] or [`MAX_ROUNDS`] have run.
    fn measure(
        &self,
        work: f64,
        pipeline: &wgpu::ComputePipeline,
        bind_group: &wgpu::BindGroup,
        groups: [u32; 3],
        runs: u32,
    ) -> Result<Measured> {
        let mut previous = work / self.time(pipeline, bind_group, groups, runs)?;
        let mut rounds = 1;
        loop {
            let rate = work / self.time(pipeline, bind_group, groups, runs)?;
            rounds += 1;
            let measured = Measured {
                rate: rate.max(previous),
                rounds,
                spread: (rate - previous).abs() / rate.max(previous),
            };
            if measured.settled() || rounds >= MAX_ROUNDS {
                return Ok(measured);
            }
            previous = rate;
        }
    }

    /// Keeps the GPU busy with the dispatch for `seconds` (in submissions of a few
    /// milliseconds, each waited for), so that the rounds start at working clocks.
    fn settle(
        &self,
        pipeline: &wgpu::ComputePipeline,
        bind_group: &wgpu::BindGroup,
        groups: [u32; 3],
        seconds: f64,
    ) -> Result<()> {
        let start = std::time::Instant::now();
        while start.elapsed().as_secs_f64() < seconds {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            for _ in 0..8 {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, bind_group, &[]);
                pass.dispatch_workgroups(groups[0], groups[1], groups[2]);
            }
            self.queue.submit([encoder.finish()]);
            self.device
                .poll(wgpu::PollType::wait_indefinitely())
                .context("waiting for the GPU")?;
        }
        Ok(())
    }
}

fn pipeline(device: &wgpu::Device, label: &str, wgsl: &str) -> wgpu::ComputePipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(wgsl.into()),
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    })
}

/// Measures the fetch and store rates on a `fetch_size` × 4-layer array (the half-resolution
/// slices of the largest timed viewport) and the bandwidth on a copy of up to 128 MiB, after
/// `settle_seconds` of the first fetch test.
pub fn measure(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    fetch_size: [u32; 2],
    runs: u32,
    settle_seconds: f64,
) -> Result<Limits> {
    let runs = runs.max(1);
    let bytes = 16 * runs as u64;
    let gpu = Gpu {
        device,
        queue,
        query_set: device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("assao_bench_limits"),
            ty: wgpu::QueryType::Timestamp,
            count: 2 * runs,
        }),
        resolve: device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("assao_bench_limits_resolve"),
            size: bytes,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        }),
        readback: device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("assao_bench_limits_readback"),
            size: bytes,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        }),
    };

    // Fetch rate per format.
    let [w, h] = fetch_size;
    let radius = 24.0f32.min(w.min(h) as f32 / 4.0).max(1.0);
    let fetch = pipeline(device, "assao_bench_fetch", &fetch_shader(false));
    let fetch_uniform = pipeline(device, "assao_bench_fetch_uniform", &fetch_shader(true));
    let extent = wgpu::Extent3d {
        width: w,
        height: h,
        depth_or_array_layers: 4,
    };
    // The microbenchmark textures: `fetch_size`, four layers.
    let layers = |label, format, usage| wgpu::TextureDescriptor {
        size: extent,
        ..gpu::texture_2d(label, fetch_size, format, usage)
    };
    let dst = device.create_texture(&layers(
        "assao_bench_fetch_dst",
        wgpu::TextureFormat::R32Float,
        wgpu::TextureUsages::STORAGE_BINDING,
    ));
    let mut params = Vec::new();
    params.extend_from_slice(&w.to_le_bytes());
    params.extend_from_slice(&h.to_le_bytes());
    params.extend_from_slice(&radius.to_le_bytes());
    params.extend_from_slice(&0u32.to_le_bytes());
    let uniform = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("assao_bench_fetch_params"),
        size: 16,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&uniform, 0, &params);
    let dst_view = dst.create_view(&Default::default());
    // The texels of the four layers; the fetch test runs one invocation per texel.
    let texels = w as u64 * h as u64 * 4;
    let groups = [w.div_ceil(WORKGROUP), h.div_ceil(WORKGROUP), 4];
    let mut fetch_rates = Vec::new();
    for format in FetchFormat::ALL {
        let src = device.create_texture(&layers(
            "assao_bench_fetch_src",
            format.wgpu(),
            wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        ));
        // Deterministic, varied contents (a hash of the texel index); any values will do.
        let texel_bytes = format.bytes() as usize;
        let data: Vec<u8> = (0..texels as usize * texel_bytes)
            .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8 & 0x3f)
            .collect();
        queue.write_texture(
            src.as_image_copy(),
            &data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(w * texel_bytes as u32),
                rows_per_image: Some(h),
            },
            extent,
        );
        let src_view = src.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let bind_group = |pipeline: &wgpu::ComputePipeline| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("assao_bench_fetch"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: uniform.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(&src_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(&dst_view),
                    },
                ],
            })
        };
        let fetches = texels as f64 * TAPS as f64;
        let per_pixel_group = bind_group(&fetch);
        if fetch_rates.is_empty() {
            gpu.settle(&fetch, &per_pixel_group, groups, settle_seconds)?;
        }
        let per_pixel = gpu.measure(fetches, &fetch, &per_pixel_group, groups, runs)?;
        let uniform_group = bind_group(&fetch_uniform);
        let uniform_rotation =
            gpu.measure(fetches, &fetch_uniform, &uniform_group, groups, runs)?;
        fetch_rates.push(FetchRate {
            format,
            per_pixel,
            uniform_rotation,
        });
    }

    // Store rate per format, on the same texels.
    let mut store_rates = Vec::new();
    for format in FetchFormat::ALL {
        // The three others are WebGPU's guaranteed storage formats.
        if format == FetchFormat::R16Float && !assao_runtime::supports_f16_storage(device) {
            continue;
        }
        let dst = device.create_texture(&layers(
            "assao_bench_store_dst",
            format.wgpu(),
            wgpu::TextureUsages::STORAGE_BINDING,
        ));
        let view = dst.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        // One store per invocation (as most passes) and four (as the depth MIP level 1 and
        // the slice-writing passes): the faster is the floor of any pass.
        let mut fastest: Option<Measured> = None;
        for all_layers in [false, true] {
            let store = pipeline(
                device,
                "assao_bench_store",
                &store_shader(format, all_layers),
            );
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("assao_bench_store"),
                layout: &store.get_bind_group_layout(0),
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                }],
            });
            let z = if all_layers { 1 } else { 4 };
            // Either dispatch stores every texel once.
            let m = gpu.measure(
                texels as f64,
                &store,
                &bind_group,
                [groups[0], groups[1], z],
                runs,
            )?;
            if fastest.is_none_or(|f| m.rate > f.rate) {
                fastest = Some(m);
            }
        }
        if let Some(m) = fastest {
            store_rates.push((format, m));
        }
    }

    // Bandwidth: a copy between two buffers larger than any cache.
    let limit = device.limits().max_storage_buffer_binding_size;
    let copy_bytes = limit.min(128 << 20) / 16 * 16;
    let make = |label, usage| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: copy_bytes,
            usage,
            mapped_at_creation: false,
        })
    };
    let src = make("assao_bench_copy_src", wgpu::BufferUsages::STORAGE);
    let dst = make("assao_bench_copy_dst", wgpu::BufferUsages::STORAGE);
    let copy = pipeline(device, "assao_bench_copy", COPY_SHADER);
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("assao_bench_copy"),
        layout: &copy.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: src.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: dst.as_entire_binding(),
            },
        ],
    });
    let elements = copy_bytes / 16;
    let groups = elements.div_ceil(256);
    let max_x = device.limits().max_compute_workgroups_per_dimension as u64;
    let (gx, gy) = if groups <= max_x {
        (groups, 1)
    } else {
        (max_x, groups.div_ceil(max_x))
    };
    let bandwidth = gpu.measure(
        2.0 * copy_bytes as f64,
        &copy,
        &bind_group,
        [gx as u32, gy as u32, 1],
        runs,
    )?;
    Ok(Limits {
        fetch_size,
        fetch_radius: radius,
        fetch_rates,
        store_rates,
        bandwidth,
        copy_bytes,
        runs,
        settle_seconds,
    })
}
