//! One frame of Bevy through assao-bevy, checked against things Bevy did not write here: the
//! AO the PBR shader reads is the CPU oracle's on the same inputs (Bevy's own prepass depth
//! and normals, read back, with Bevy's projection), to the GPU-vs-oracle tests' tolerances
//! (99.9 % of pixels within 1/255, none beyond 3/255); and the lit image is darker with the AO
//! than without it exactly where the AO is below 1.

use assao_bevy::{Assao, AssaoDebugView, AssaoPlugin, Capture};
use assao_bevy_harness::{bundle_dir, Effect, Headless, Options};
use assao_model::{DepthPrecision, Stage};
use assao_reference::oracle;
use assao_reference::scene::Scene;
use bevy::math::UVec2;

const SIZE: UVec2 = UVec2::new(96, 64);

fn app(scene: &Scene, effect: Effect, hdr: bool) -> Headless {
    let plugin = AssaoPlugin::from_dir(bundle_dir()).expect("the Bevy bundle loads");
    Headless::new(
        plugin,
        scene,
        effect,
        Options {
            size: SIZE,
            hdr,
            timestamps: false,
            read_lit: true,
        },
    )
}

/// The oracle's AO on the capture's inputs.
fn oracle_ao(capture: &Capture, preset: &str) -> Vec<u8> {
    let bundle = assao_bevy::Bundle::load(bundle_dir()).unwrap();
    let preset = bundle.manifest().preset(preset).unwrap().preset().unwrap();
    let out = oracle::run(&oracle::Input {
        normals: Some(&capture.normals),
        normals_world_to_view: capture.normals_world_to_view,
        f16_normals: assao_model::bindings::slice_normals_in(
            Stage::Compute,
            assao_model::NormalSource::Supplied,
            preset.features,
        ),
        depth_precision: DepthPrecision::F32,
        ..oracle::Input::new(
            &capture.depth,
            capture.viewport,
            capture.clip_from_view,
            &preset,
        )
    })
    .expect("the oracle runs");
    out.output.data
}

fn check(scene_name: &str, preset: &str, hdr: bool) -> Result<(), String> {
    let scene = Scene::builtin_named(scene_name).unwrap();
    let mut with = app(&scene, Effect::Assao(Assao::preset(preset)), hdr);
    let capture = with
        .capture(300)
        .ok_or("the plugin read back no frame in 300 frames")?;
    let texels = (SIZE.x * SIZE.y) as usize;
    assert_eq!(capture.ao.len(), texels);
    let sky = capture.depth.iter().filter(|&&d| d == 0.0).count();
    assert!(
        sky < texels / 2,
        "{scene_name}: {sky} of {texels} texels show no geometry"
    );

    let cpu = oracle_ao(&capture, preset);
    let diffs: Vec<u8> = capture
        .ao
        .iter()
        .zip(&cpu)
        .map(|(a, b)| a.abs_diff(*b))
        .collect();
    let close = diffs.iter().filter(|&&d| d <= 1).count() as f64 / texels as f64;
    let worst = diffs.iter().copied().max().unwrap_or(0);
    let shadowed = cpu.iter().filter(|&&v| v < 230).count() as f64 / texels as f64;
    eprintln!(
        "{scene_name} {preset} hdr={hdr}: {:.2} % within 1/255, max {worst}, {:.0} % of \
         pixels below 230/255",
        100.0 * close,
        100.0 * shadowed
    );
    if shadowed < 0.05 {
        return Err(format!(
            "only {:.1} % of the oracle's pixels are shadowed",
            100.0 * shadowed
        ));
    }
    if close < 0.999 || worst > 3 {
        return Err(format!(
            "{:.3} % within 1/255 (want 99.9 %), max {worst} (want <= 3)",
            100.0 * close
        ));
    }

    // Steady frames make nothing: the view's objects were made once, and still are after
    // another 30 frames.
    let later = with.capture(30).ok_or("no second frame read back")?;
    if (capture.view_builds, later.view_builds) != (1, 1) {
        return Err(format!(
            "the view's objects were made {} times, then {} times",
            capture.view_builds, later.view_builds
        ));
    }

    // The lit image: darker with the AO than without it where the AO shadows, the same where
    // it does not (Bevy's PBR applies the AO to ambient light only).
    let lit = with.lit_after(2).ok_or("no lit image")?;
    let mut without = app(&scene, Effect::None, hdr);
    let plain = without.lit_after(10).ok_or("no lit image without AO")?;
    let luma = |px: &[u8]| px[0] as u32 + px[1] as u32 + px[2] as u32;
    let (mut darker, mut shadowed_px, mut changed_open, mut open) = (0, 0, 0, 0);
    for (i, (a, b)) in lit.chunks_exact(4).zip(plain.chunks_exact(4)).enumerate() {
        if capture.depth[i] == 0.0 {
            continue;
        }
        if capture.ao[i] < 200 {
            shadowed_px += 1;
            if luma(a) + 6 <= luma(b) {
                darker += 1;
            }
        } else if capture.ao[i] == 255 {
            open += 1;
            if luma(a).abs_diff(luma(b)) > 3 {
                changed_open += 1;
            }
        }
    }
    eprintln!(
        "{scene_name} {preset} hdr={hdr}: {darker} of {shadowed_px} shadowed pixels darker; \
         {changed_open} of {open} unshadowed pixels changed"
    );
    if shadowed_px == 0 || (darker as f64) < 0.95 * shadowed_px as f64 {
        return Err(format!(
            "{darker} of {shadowed_px} shadowed pixels are darker in the lit image"
        ));
    }
    if changed_open as f64 > 0.01 * open as f64 {
        return Err(format!(
            "{changed_open} of {open} unshadowed pixels changed"
        ));
    }

    // The debug views: the raw AO replaces the image; the multiply darkens it further.
    let camera = with.camera();
    with.app
        .world_mut()
        .entity_mut(camera)
        .insert(AssaoDebugView::Ao);
    let raw = with.lit_after(3).ok_or("no image with the raw AO view")?;
    let off = raw
        .chunks_exact(4)
        .zip(&capture.ao)
        .filter(|(px, ao)| px[0].abs_diff(**ao) > 1 || px[0] != px[1] || px[1] != px[2])
        .count();
    if off > 0 {
        return Err(format!(
            "the raw AO view differs from the AO at {off} pixels"
        ));
    }
    with.app
        .world_mut()
        .entity_mut(camera)
        .insert(AssaoDebugView::Multiply);
    let multiplied = with.lit_after(3).ok_or("no image with the multiply view")?;
    let brighter = multiplied
        .chunks_exact(4)
        .zip(lit.chunks_exact(4))
        .filter(|(m, l)| luma(m) > luma(l) + 3)
        .count();
    let darker = multiplied
        .chunks_exact(4)
        .zip(lit.chunks_exact(4))
        .zip(&capture.ao)
        .filter(|((m, l), ao)| **ao < 200 && luma(m) + 6 <= luma(l))
        .count();
    if brighter > 0 || (darker as f64) < 0.95 * shadowed_px as f64 {
        return Err(format!(
            "the multiply view: {brighter} pixels brighter, {darker} of {shadowed_px} shadowed darker"
        ));
    }
    Ok(())
}

#[test]
fn the_ao_bevy_lights_with_is_the_oracles() {
    let failures: Vec<String> = [("room_corner", "medium", false), ("clutter", "high", true)]
        .into_iter()
        .filter_map(|(scene, preset, hdr)| {
            check(scene, preset, hdr)
                .err()
                .map(|e| format!("{scene} {preset} hdr={hdr}: {e}"))
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A preset the bundle lacks, a setting out of range and MSAA each leave the camera without
/// AO (reported through the log), while Bevy keeps rendering: no panic.
#[test]
fn bad_settings_leave_the_camera_without_ao() {
    let scene = Scene::builtin_named("room_corner").unwrap();
    let mut radius = Assao::preset("medium");
    radius.settings = Some(assao_bevy::Settings {
        radius: -1.0,
        ..Default::default()
    });
    let cases = [
        ("unknown preset", Assao::preset("ultra"), false),
        ("radius -1", radius, false),
        ("MSAA x4", Assao::preset("medium"), true),
    ];
    for (what, assao, msaa) in cases {
        let mut app = app(&scene, Effect::Assao(assao), false);
        if msaa {
            let camera = app.camera();
            app.app
                .world_mut()
                .entity_mut(camera)
                .insert(bevy::prelude::Msaa::Sample4);
        }
        assert!(app.capture(30).is_none(), "{what}: the effect ran");
        assert!(app.lit_after(1).is_some(), "{what}: Bevy stopped rendering");
    }
}
