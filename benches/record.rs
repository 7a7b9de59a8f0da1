//! CPU time of `Effect::record` for a steady frame of each preset's defaults (supplied
//! normals, 320×180, compute stage) on whatever adapter `wgpu` picks (lavapipe here): the
//! runtime's own work plus wgpu's command recording, without submitting; also with debug
//! groups and with constants that change every frame. Run with `cargo bench --bench record`.

use assao_reference::scene::{encode_normal_unorm8, DepthConvention, Scene};
use assao_runtime::{gpu, Effect, EffectDesc, Frame, NormalsInput, Preset};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let (adapter, device, queue) = gpu::request_device().expect("an adapter (lavapipe)");
    eprintln!("recording on {}", gpu::summary(&adapter));
    let size = [320, 180];
    let render = Scene::builtin_named("pillars")
        .expect("built-in scene")
        .render(size, DepthConvention::default());
    let depth_bytes: Vec<u8> = render
        .device_depth
        .iter()
        .flat_map(|d| d.to_le_bytes())
        .collect();
    let normal_bytes: Vec<u8> = render
        .normals_view
        .iter()
        .flat_map(|n| {
            let [x, y, z] = encode_normal_unorm8(*n);
            [x, y, z, 255]
        })
        .collect();
    let usage = wgpu::TextureUsages::TEXTURE_BINDING;
    let depth = gpu::upload_texture(
        &device,
        &queue,
        "bench_depth",
        size,
        wgpu::TextureFormat::R32Float,
        usage,
        &depth_bytes,
    );
    let normals = gpu::upload_texture(
        &device,
        &queue,
        "bench_normals",
        size,
        wgpu::TextureFormat::Rgba8Unorm,
        usage,
        &normal_bytes,
    );
    let depth = depth.create_view(&Default::default());
    let normals = normals.create_view(&Default::default());
    let frame = Frame {
        depth: &depth,
        normals: Some(NormalsInput::new(&normals)),
        projection: render.projection,
        clip_depth: Default::default(),
        viewport: size,
        scissor: None,
        composite: None,
    };
    let mut group = c.benchmark_group("record");
    group
        .sample_size(50)
        .measurement_time(Duration::from_secs(2));
    // Each preset three ways: the default (no debug groups in a release build; a steady
    // frame's constants equal the last upload, so none is written), with debug groups, and
    // with constants that change every frame (two radii in turn: the upload each frame costs).
    let variants = [
        ("", false, false),
        (", debug groups", true, false),
        (", new constants", false, true),
    ];
    for preset in Preset::builtin() {
        for (suffix, debug_groups, changing) in variants {
            let desc = EffectDesc {
                debug_groups,
                ..Default::default()
            };
            let mut effect = Effect::new(&device, &queue, desc).expect("effect");
            let mut other = preset.settings;
            other.radius *= 1.5;
            let settings = [preset.settings, other];
            // The first frames create the plan, pipelines and resources.
            for _ in 0..3 {
                let mut encoder = device.create_command_encoder(&Default::default());
                effect
                    .record(&mut encoder, &preset, &preset.settings, &frame)
                    .expect("record");
                queue.submit([encoder.finish()]);
            }
            let steps = effect.steps().count();
            let mut frame_index = 0usize;
            group.bench_function(format!("{} ({steps} steps{suffix})", preset.name), |b| {
                b.iter_batched_ref(
                    || device.create_command_encoder(&Default::default()),
                    |encoder| {
                        frame_index += usize::from(changing);
                        effect
                            .record(encoder, &preset, &settings[frame_index % 2], &frame)
                            .expect("record")
                    },
                    BatchSize::SmallInput,
                )
            });
            device
                .poll(wgpu::PollType::wait_indefinitely())
                .expect("poll");
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
