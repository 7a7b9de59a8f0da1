//! Recording a steady frame allocates nothing of the runtime's own: the heap allocations made
//! while `Effect::record` runs are at most those of the same wgpu calls made directly (one
//! compute pass holding every dispatch, each with a pipeline per pass key and its own bind
//! group, with or without the debug groups of the frame and each step's label and the pass's
//! label; no constants upload, since a steady frame's constants equal the last ones written),
//! which are wgpu's.
//! Counted on this thread with a counting global allocator, so this file is its own test
//! binary.

mod common;

use assao_reference::scene::{encode_normal_unorm8, DepthConvention, Scene};
use assao_runtime::{Effect, EffectDesc, Frame, NormalsInput, Preset};
use common::gpu;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made on this thread while `f` runs.
fn allocations(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

const EMPTY: &str = "@group(0) @binding(0) var<uniform> u: vec4<f32>;
@compute @workgroup_size(8, 8, 1) fn main() { _ = u; }";

#[test]
fn recording_a_steady_frame_allocates_only_what_wgpu_does() {
    let g = gpu();
    let scene = Scene::builtin_named("pillars").unwrap();
    let size = [64, 48];
    let r = scene.render(size, DepthConvention::default());
    let depth = g.r32_texture(size, &r.device_depth);
    let depth = depth.create_view(&Default::default());
    let bytes: Vec<[u8; 3]> = r
        .normals_view
        .iter()
        .map(|n| encode_normal_unorm8(*n))
        .collect();
    let normals = g.rgba8_texture(size, &bytes);
    let normals = normals.create_view(&Default::default());
    let frame = Frame {
        depth: &depth,
        normals: Some(NormalsInput::new(&normals)),
        projection: r.projection,
        clip_depth: Default::default(),
        viewport: size,
        scissor: None,
        composite: None,
    };

    // The same calls, made directly: a uniform upload and one pass of all the steps.
    let uniform = g.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test_uniform"),
        size: assao_model::constants::constants_size() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let module = g.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("test_empty"),
        source: wgpu::ShaderSource::Wgsl(EMPTY.into()),
    });
    // Pipelines to stand for the effect's: one per pass key (below).
    let pipelines: Vec<wgpu::ComputePipeline> = (0..16)
        .map(|_| {
            g.device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("test_empty"),
                    layout: None,
                    module: &module,
                    entry_point: Some("main"),
                    compilation_options: Default::default(),
                    cache: None,
                })
        })
        .collect();

    for preset in Preset::builtin() {
        for debug_groups in [false, true] {
            steady_frame_allocations(g, &preset, &frame, debug_groups, &pipelines, &uniform);
        }
    }
}

/// Compares the allocations of `Effect::record` for a steady frame of `preset` with those of
/// the same wgpu calls made directly.
fn steady_frame_allocations(
    g: &common::Gpu,
    preset: &Preset,
    frame: &Frame,
    debug_groups: bool,
    pipelines: &[wgpu::ComputePipeline],
    uniform: &wgpu::Buffer,
) {
    let desc = EffectDesc {
        debug_groups,
        ..Default::default()
    };
    let mut effect = Effect::new(&g.device, &g.queue, desc).unwrap();
    let record_effect = |effect: &mut Effect| {
        let mut encoder = g.device.create_command_encoder(&Default::default());
        let n = allocations(|| {
            effect
                .record(&mut encoder, preset, &preset.settings, frame)
                .unwrap()
        });
        g.queue.submit([encoder.finish()]);
        n
    };
    let steps = {
        record_effect(&mut effect);
        effect.steps().count()
    };
    // Debug-group labels as long as the runtime's (wgpu copies them into the pass), and
    // the same pipeline wherever the effect's steps share a pass key (wgpu skips setting
    // the pipeline that is already set).
    let labels: Vec<String> = effect
        .steps()
        .map(|s| format!("assao_{}", s.pass.name().replace('-', "_")))
        .collect();
    let infos: Vec<_> = effect.steps().collect();
    let pipeline_of: Vec<usize> = infos
        .iter()
        .map(|s| infos.iter().position(|t| t.key == s.key).expect("present"))
        .collect();
    assert!(
        steps <= pipelines.len(),
        "{} has {steps} steps",
        preset.name
    );
    // A bind group per step, as the effect has (each step binds its own views).
    let bind_groups: Vec<wgpu::BindGroup> = pipeline_of
        .iter()
        .map(|&p| {
            g.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("test_empty"),
                layout: &pipelines[p].get_bind_group_layout(0),
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                }],
            })
        })
        .collect();
    let record_direct = || {
        let mut encoder = g.device.create_command_encoder(&Default::default());
        let n = allocations(|| {
            if debug_groups {
                encoder.push_debug_group("assao");
            }
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: debug_groups.then_some("assao"),
                timestamp_writes: None,
            });
            for (k, label) in labels.iter().enumerate() {
                if debug_groups {
                    pass.push_debug_group(label);
                }
                pass.set_pipeline(&pipelines[pipeline_of[k]]);
                pass.set_bind_group(0, &bind_groups[k], &[]);
                pass.dispatch_workgroups(1, 1, 1);
                if debug_groups {
                    pass.pop_debug_group();
                }
            }
            drop(pass);
            if debug_groups {
                encoder.pop_debug_group();
            }
        });
        g.queue.submit([encoder.finish()]);
        n
    };
    // Warm both up (first frames create the plan and grow wgpu's internal vectors), then
    // take the fewest allocations over several frames of each.
    for _ in 0..5 {
        record_effect(&mut effect);
        record_direct();
    }
    let effect_min = (0..10).map(|_| record_effect(&mut effect)).min().unwrap();
    let direct_min = (0..10).map(|_| record_direct()).min().unwrap();
    eprintln!(
        "{} (debug groups {debug_groups}): {steps} steps, {effect_min} allocations recording, \
         {direct_min} for the same wgpu calls",
        preset.name
    );
    assert!(
        effect_min <= direct_min,
        "{} (debug groups {debug_groups}): the effect allocates {effect_min} times per frame, \
         the wgpu calls alone {direct_min}",
        preset.name
    );
    g.device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
}
