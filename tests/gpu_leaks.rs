//! GPU object accounting through wgpu's internal counters (its own binary: the counters are per
//! device, and other tests would create objects concurrently). A steady frame creates no
//! texture, view, bind group, pipeline or buffer; many resizes and preset switches followed by
//! dropping the effect leave the device where it started.
mod common;

use assao_model::Stage;
use assao_reference::scene::{encode_normal_unorm8, DepthConvention, Scene};
use assao_runtime::{Effect, EffectDesc, Frame, NormalsInput, Preset};
use common::gpu;

/// wgpu-hal 30's Vulkan back end counts texture destruction but not creation, so textures are
/// accounted by their memory.
fn counts() -> [isize; 10] {
    let g = gpu();
    // Let wgpu retire staging buffers and finished submissions first.
    for _ in 0..2 {
        g.queue.submit([]);
        g.device
            .poll(wgpu::PollType::wait_indefinitely())
            .expect("poll");
    }
    let h = g.device.get_internal_counters().hal;
    [
        h.texture_memory.read(),
        h.texture_views.read(),
        h.bind_groups.read(),
        h.bind_group_layouts.read(),
        h.compute_pipelines.read(),
        h.render_pipelines.read(),
        h.buffers.read(),
        h.shader_modules.read(),
        h.samplers.read(),
        h.pipeline_layouts.read(),
    ]
}

const NAMES: [&str; 10] = [
    "texture memory",
    "texture views",
    "bind groups",
    "bind group layouts",
    "compute pipelines",
    "render pipelines",
    "buffers",
    "shader modules",
    "samplers",
    "pipeline layouts",
];

#[test]
fn steady_frames_create_nothing_and_dropping_releases_everything() {
    let g = gpu();
    let scene = Scene::builtin_named("pillars").unwrap();
    let sizes = [[40u32, 30u32], [67, 45], [9, 5], [64, 64]];
    let renders: Vec<_> = sizes
        .iter()
        .map(|&s| scene.render(s, DepthConvention::default()))
        .collect();
    let textures: Vec<_> = renders
        .iter()
        .map(|r| {
            let depth = g.r32_texture(r.size, &r.device_depth);
            let bytes: Vec<[u8; 3]> = r
                .normals_view
                .iter()
                .map(|n| encode_normal_unorm8(*n))
                .collect();
            let normals = g.rgba8_texture(r.size, &bytes);
            (
                depth.create_view(&Default::default()),
                normals.create_view(&Default::default()),
            )
        })
        .collect();
    let frame = |i: usize, supplied: bool| Frame {
        depth: &textures[i].0,
        normals: supplied.then(|| NormalsInput::new(&textures[i].1)),
        projection: renders[i].projection,
        clip_depth: Default::default(),
        viewport: renders[i].size,
        scissor: None,
        composite: None,
    };
    let record = |effect: &mut Effect, preset: &Preset, frame: &Frame| {
        g.checked(&preset.name, || {
            let mut enc = g.device.create_command_encoder(&Default::default());
            effect
                .record(&mut enc, preset, &preset.settings, frame)
                .unwrap();
            g.queue.submit([enc.finish()]);
        });
    };
    for stage in Stage::ALL {
        leak_check(*stage, &sizes, &frame, &record);
    }
}

fn leak_check<'a>(
    stage: Stage,
    sizes: &[[u32; 2]],
    frame: &dyn Fn(usize, bool) -> Frame<'a>,
    record: &dyn Fn(&mut Effect, &Preset, &Frame),
) {
    let g = gpu();
    let baseline = counts();
    {
        let desc = EffectDesc {
            stage,
            ..Default::default()
        };
        let mut effect = Effect::new(&g.device, &g.queue, desc).unwrap();
        let presets = Preset::builtin();
        for round in 0..4 {
            for i in 0..sizes.len() {
                for (p, preset) in presets.iter().enumerate() {
                    record(&mut effect, preset, &frame(i, (round + p) % 2 == 0));
                }
            }
        }
        // Steady state: the same frame again and again creates no GPU object.
        let highest = &presets[4];
        record(&mut effect, highest, &frame(1, true));
        let before = counts();
        for _ in 0..10 {
            record(&mut effect, highest, &frame(1, true));
        }
        let after = counts();
        for k in 0..NAMES.len() {
            assert_eq!(
                before[k], after[k],
                "{stage}: {} changed on steady frames",
                NAMES[k]
            );
        }
    }
    let end = counts();
    for k in 0..NAMES.len() {
        assert_eq!(
            baseline[k], end[k],
            "{stage} {}: {} before the effect, {} after dropping it",
            NAMES[k], baseline[k], end[k]
        );
    }
}
