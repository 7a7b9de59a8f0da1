//! Shared GPU test plumbing: one device per test binary, uploads, read-back, error scopes.
#![allow(dead_code)]

pub mod compare;

use assao_reference::oracle;
use assao_runtime::{gpu, Intermediates, Pass, StepInfo, Written};
use std::sync::OnceLock;

pub struct Gpu {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

/// The test device. There is no skipping: without an adapter the test fails and says how to
/// install lavapipe.
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| {
        let (adapter, device, queue) =
            gpu::request_device().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
        eprintln!("GPU tests on {}", gpu::summary(&adapter));
        Gpu {
            adapter,
            device,
            queue,
        }
    })
}

impl Gpu {
    /// Runs `f` inside validation and out-of-memory error scopes and fails on any error.
    pub fn checked<T>(&self, what: &str, f: impl FnOnce() -> T) -> T {
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let out = f();
        if let Some(e) = pollster::block_on(memory.pop()) {
            panic!("{what}: wgpu out-of-memory error: {e}");
        }
        if let Some(e) = pollster::block_on(validation.pop()) {
            panic!("{what}: wgpu validation error: {e}");
        }
        out
    }

    /// An R32Float texture holding `values` (row-major).
    pub fn r32_texture(&self, size: [u32; 2], values: &[f32]) -> wgpu::Texture {
        gpu::upload_depth(&self.device, &self.queue, "test_depth_r32", size, values)
    }

    /// An Rgba8Unorm texture of encoded normals (bytes, alpha 255).
    pub fn rgba8_texture(&self, size: [u32; 2], rgb: &[[u8; 3]]) -> wgpu::Texture {
        gpu::upload_normals_rgba8(&self.device, &self.queue, "test_normals", size, rgb)
    }

    pub fn read(&self, texture: &wgpu::Texture, layer: u32, mip: u32) -> Vec<u8> {
        gpu::read_texture(&self.device, &self.queue, texture, layer, mip).expect("read back")
    }

    /// An r32float or r16float texture's values as f32.
    pub fn read_f32(&self, texture: &wgpu::Texture, layer: u32, mip: u32) -> Vec<f32> {
        let bytes = self.read(texture, layer, mip);
        match texture.format() {
            wgpu::TextureFormat::R16Float => bytes
                .chunks_exact(2)
                .map(|c| f32::from(half::f16::from_le_bytes([c[0], c[1]])))
                .collect(),
            _ => bytes
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
        }
    }
}

const DEPTH_BLIT: &str = r#"
@group(0) @binding(0) var src: texture_2d<f32>;
@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let t = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(t.x * 2.0 - 1.0, 1.0 - t.y * 2.0, 0.0, 1.0);
}
@fragment
fn fs(@builtin(position) p: vec4<f32>) -> @builtin(frag_depth) f32 {
    return textureLoad(src, vec2<i32>(p.xy), 0).x;
}
"#;

impl Gpu {
    /// A depth texture (Depth32Float or Depth24Plus) holding `values`, written by a full-screen
    /// pass (depth formats cannot be copy destinations).
    pub fn depth_texture(
        &self,
        size: [u32; 2],
        values: &[f32],
        format: wgpu::TextureFormat,
    ) -> wgpu::Texture {
        if format == wgpu::TextureFormat::R32Float {
            return self.r32_texture(size, values);
        }
        let d = &self.device;
        let src = self.r32_texture(size, values);
        let target = d.create_texture(&gpu::texture_2d(
            "test_depth",
            size,
            format,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        ));
        let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("test_depth_blit"),
            source: wgpu::ShaderSource::Wgsl(DEPTH_BLIT.into()),
        });
        let pipeline = d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("test_depth_blit"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[],
            }),
            multiview_mask: None,
            cache: None,
        });
        let group = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("test_depth_blit"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&src.create_view(&Default::default())),
            }],
        });
        let view = target.create_view(&Default::default());
        let mut enc = d.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("test_depth_blit"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.draw(0..3, 0..1);
        }
        self.queue.submit([enc.finish()]);
        target
    }
}

impl Gpu {
    /// Writes `value` through an r16float storage texture from a compute shader and reads it
    /// back: how this device rounds f32 → f16 on store.
    pub fn store_r16float(&self, value: f32) -> f32 {
        let d = &self.device;
        let texture = d.create_texture(&gpu::texture_2d(
            "test_f16_store",
            [1, 1],
            wgpu::TextureFormat::R16Float,
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        ));
        let source = format!(
            "@group(0) @binding(0) var t: texture_storage_2d<r16float, write>;\n\
             @compute @workgroup_size(1) fn main() {{ textureStore(t, vec2<i32>(0), vec4<f32>({value:e}, 0.0, 0.0, 0.0)); }}"
        );
        let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("test_f16_store"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("test_f16_store"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        let view = texture.create_view(&Default::default());
        let group = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("test_f16_store"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&view),
            }],
        });
        let mut enc = d.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        self.queue.submit([enc.finish()]);
        self.read_f32(&texture, 0, 0)[0]
    }
}

/// The AO array a step wrote.
pub fn texture_of<'a>(i: &Intermediates<'a>, w: Written) -> &'a wgpu::Texture {
    match w {
        Written::Ping => i.ping,
        Written::Pong => i.pong,
        Written::Final => i.final_ao,
        other => panic!("not an AO array: {other:?}"),
    }
}

/// The steps that write an AO array (generate, then every blur dispatch; not the adaptive
/// base), and for each the index of the oracle's blur iteration it ends with (`blurred[i]`; a
/// paired blur performs two iterations; generate's entry is 0 and unused).
pub fn ao_steps(steps: &[StepInfo]) -> (Vec<StepInfo>, Vec<usize>) {
    let ao: Vec<StepInfo> = steps
        .iter()
        .filter(|s| matches!(s.writes, Written::Ping | Written::Pong | Written::Final))
        .filter(|s| s.pass != Pass::AdaptiveBase)
        .copied()
        .collect();
    let iteration = ao
        .iter()
        .scan(0, |done, s| {
            *done += s.pass.blur_iterations() as usize;
            Some(done.saturating_sub(1))
        })
        .collect();
    (ao, iteration)
}

/// The oracle run again on what this GPU's earlier passes produced (in the frame `i` recorded),
/// so that the passes after them are compared given the same inputs:
/// - reconstructed normals: the normals the GPU reconstructed (the 8-bit texture its generate reads,
///   viewport-sized) in place of the oracle's own; the first run's normals are kept for
///   comparing the normals themselves. A real GPU's inverseSqrt and division move a
///   reconstructed normal by an ulp, and near a depth edge that moves the AO by a few steps
///   (an NVIDIA H100: up to 16/255 at single texels, `docs/bench/h100-d2ac6bd/tests.log`),
///   which is not an error of the passes.
/// - `adaptive`: the GPU's adaptive base, final importance map and load counter
///   ([`gpu_adaptive_inputs`]) for the adaptive generate; the first run's importance maps are
///   kept. An importance one step off changes a texel's tap count, and with the strongest
///   shadow settings that moved an H100's adaptive generate by 51/255 at a single texel.
pub fn oracle_on_gpu_inputs(
    input: &oracle::Input,
    first: oracle::Intermediates,
    i: &Intermediates,
    adaptive: Option<&oracle::AdaptiveInputs>,
) -> oracle::Intermediates {
    // Supplied normals are the caller's: only reconstructed ones are the GPU's.
    let normals = i.normals.filter(|_| input.normals.is_none());
    if normals.is_none() && adaptive.is_none() {
        return first;
    }
    let [vw, vh] = input.viewport;
    let [dw, dh] = input.depth_size;
    let encoded: Option<Vec<[f32; 3]>> = normals.map(|normals| {
        let bytes = gpu().read(normals, 0, 0);
        (0..dw * dh)
            .map(|k| {
                let (x, y) = (k % dw, k / dw);
                if x < vw && y < vh {
                    let t = 4 * (y * vw + x) as usize;
                    [bytes[t], bytes[t + 1], bytes[t + 2]].map(|v| v as f32 / 255.0)
                } else {
                    [0.5, 0.5, 0.0]
                }
            })
            .collect()
    });
    let input = match &encoded {
        Some(encoded) => oracle::Input {
            normals: Some(encoded),
            normals_unpack: [2.0, -1.0],
            normals_world_to_view: glam::Mat3::IDENTITY.to_cols_array_2d(),
            // The GPU's reconstructed normals are read as stored, never rounded to f16.
            f16_normals: false,
            ..*input
        },
        None => *input,
    };
    let mut downstream =
        oracle::run_given(&input, adaptive).expect("the oracle took this input once already");
    downstream.reconstructed_normals = first.reconstructed_normals;
    if adaptive.is_some() {
        downstream.importance = first.importance;
    }
    downstream
}

/// Reads a 4-layer rgba8 AO array: per layer (R, G) bytes.
pub fn read_ao(t: &wgpu::Texture) -> Vec<Vec<[u8; 2]>> {
    (0..4)
        .map(|l| {
            gpu()
                .read(t, l, 0)
                .chunks_exact(4)
                .map(|c| [c[0], c[1]])
                .collect()
        })
        .collect()
}

/// The GPU's adaptive base, read from `final_ao` while it still holds that base (after the
/// importance generate, before any blur writes it), as oracle planes of the half size.
pub fn read_base(
    cpu: &oracle::Intermediates,
    final_ao: &wgpu::Texture,
) -> [oracle::Plane<[u8; 2]>; 4] {
    let [w, h] = cpu.half_size;
    let layers = read_ao(final_ao);
    std::array::from_fn(|layer| {
        oracle::Plane::from_fn([w, h], |x, y| layers[layer][(y * w + x) as usize])
    })
}

/// The GPU's adaptive base ([`read_base`]) against the oracle's, both channels of every
/// slice inside the half scissor, to the AO tolerance: the failures.
pub fn compare_adaptive_base(
    cpu: &oracle::Intermediates,
    base: &[oracle::Plane<[u8; 2]>; 4],
) -> Vec<String> {
    let Some(want) = &cpu.base else {
        return vec!["the oracle has no adaptive base for an adaptive frame".into()];
    };
    let mut failures = Vec::new();
    for s in 0..4 {
        for c in 0..2 {
            let r = compare::compare(
                &format!("adaptive base slice {s} channel {c}"),
                cpu.half_size,
                cpu.half_scissor,
                |i| base[s].data[i][c] as f32,
                |i| want[s].data[i][c] as f32,
                compare::AO,
            );
            failures.extend(r.err());
        }
    }
    failures
}

/// The oracle's importance-generate of the GPU's own adaptive base ([`read_base`]): what the
/// GPU's importance-generate output is compared with. Importance is `sat(2 (max − min))^0.8`
/// of 16 base values, so a base difference the AO tolerance allows would otherwise come out
/// amplified (an H100: up to 23/255 on single texels).
pub fn importance_of_gpu_base(
    cpu: &oracle::Intermediates,
    base: &[oracle::Plane<[u8; 2]>; 4],
) -> oracle::Plane<u8> {
    oracle::importance_generate(&cpu.constants, cpu.quarter_size, base)
}

/// What the GPU's adaptive generate read in a recorded frame: `base` ([`read_base`]), the
/// final importance map (after post B) and the load counter.
pub fn gpu_adaptive_inputs(
    cpu: &oracle::Intermediates,
    i: &Intermediates,
    base: [oracle::Plane<[u8; 2]>; 4],
) -> Option<oracle::AdaptiveInputs> {
    let map = gpu().read(i.importance?, 0, 0);
    Some(oracle::AdaptiveInputs {
        base,
        importance: compare::red_plane(cpu.quarter_size, &map),
        load_counter: read_counter(i),
    })
}

fn read_counter(i: &Intermediates) -> u32 {
    let g = gpu();
    let counter = gpu::read_buffer(&g.device, &g.queue, i.load_counter).expect("read back");
    u32::from_le_bytes([counter[0], counter[1], counter[2], counter[3]])
}

/// The importance chain of a recorded frame, pass by pass (`compare::importance_chain`, given
/// the GPU's importance-generate output captured by a prefix run), and the load counter against
/// post B of the GPU's post A (each counted texel may differ by `smoothing.max`). Returns the
/// failures and the GPU's counter.
pub fn check_importance(
    i: &Intermediates,
    generated: &[u8],
    want_generated: &oracle::Plane<u8>,
    smoothing: compare::Tolerance,
) -> (Vec<String>, u32) {
    let g = gpu();
    let (Some(map), Some(pong)) = (i.importance, i.importance_pong) else {
        return (vec!["no importance maps on an adaptive frame".into()], 0);
    };
    let (pong, map) = (g.read(pong, 0, 0), g.read(map, 0, 0));
    let size = want_generated.size;
    let (mut failures, want) =
        compare::importance_chain(size, [generated, &pong, &map], want_generated, smoothing);
    let counter = read_counter(i);
    let stride = assao_model::kernel::LOAD_COUNTER_STRIDE;
    let texels = size[0].div_ceil(stride) * size[1].div_ceil(stride);
    if counter.abs_diff(want) > texels * smoothing.max as u32 {
        failures.push(format!(
            "load counter: gpu {counter}, post B of its post A {want}"
        ));
    }
    (failures, counter)
}
