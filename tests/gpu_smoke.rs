mod common;
use assao_runtime::{Effect, EffectDesc, Frame, Preset};

#[test]
fn smoke() {
    let g = common::gpu();
    let size = [67u32, 45];
    let proj = glam::camera::lh::proj::directx::perspective(1.0, 67.0 / 45.0, 0.1, 100.0);
    // A camera-facing plane at z = 5.
    let clip = proj * glam::Vec4::new(0.0, 0.0, 5.0, 1.0);
    let d = clip.z / clip.w;
    let depth = g.r32_texture(size, &vec![d; 67 * 45]);
    let view = depth.create_view(&Default::default());
    for preset in Preset::builtin() {
        let mut effect = Effect::new(&g.device, &g.queue, EffectDesc::default()).unwrap();
        g.checked(&preset.name, || {
            let frame = Frame { depth: &view, normals: None, projection: proj, clip_depth: Default::default(), viewport: size, scissor: None, composite: None };
            let mut enc = g.device.create_command_encoder(&Default::default());
            effect.record(&mut enc, &preset, &preset.settings, &frame).unwrap();
            g.queue.submit([enc.finish()]);
        });
        let out = g.read(effect.output().unwrap(), 0, 0);
        let min = out.chunks(4).map(|c| c[0]).min().unwrap();
        eprintln!("{}: min {min} steps {:?}", preset.name, effect.steps().map(|s| s.pass).collect::<Vec<_>>());
    }
}

#[test]
fn lowest_debug() {
    let g = common::gpu();
    let size = [67u32, 45];
    let proj = glam::camera::lh::proj::directx::perspective(1.0, 67.0 / 45.0, 0.1, 100.0);
    let clip = proj * glam::Vec4::new(0.0, 0.0, 5.0, 1.0);
    let d = clip.z / clip.w;
    let depth = g.r32_texture(size, &vec![d; 67 * 45]);
    let view = depth.create_view(&Default::default());
    let preset = Preset::builtin_named("lowest").unwrap();
    let mut effect = Effect::new(&g.device, &g.queue, EffectDesc::default()).unwrap();
    let frame = Frame { depth: &view, normals: None, projection: proj, clip_depth: Default::default(), viewport: size, scissor: None, composite: None };
    let mut enc = g.device.create_command_encoder(&Default::default());
    effect.record_steps(&mut enc, &preset, &preset.settings, &frame, 2).unwrap();
    g.queue.submit([enc.finish()]);
    let i = effect.intermediates().unwrap();
    for layer in [0, 3] {
        let ping = g.read(i.ping, layer, 0);
        let bad: Vec<_> = ping.chunks(4).enumerate().filter(|(_, c)| c[0] < 255).map(|(k, c)| (k % 34, k / 34, c[0], c[1])).take(10).collect();
        eprintln!("layer {layer}: {bad:?}");
    }
    let n = g.read(i.normals.unwrap(), 0, 0);
    let bad: Vec<_> = n.chunks(4).enumerate().filter(|(k, _)| (k % 67) % 2 == (k / 67) % 2).filter(|(_, c)| c[2] > 1).map(|(k, c)| (k % 67, k / 67, c[0], c[1], c[2])).take(10).collect();
    eprintln!("normals: {bad:?}");
}
