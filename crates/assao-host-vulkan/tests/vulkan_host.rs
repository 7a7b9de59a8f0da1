//! The default bundle's compute SPIR-V run by the raw-Vulkan host (on lavapipe in CI, with the
//! Khronos validation layer on), from the bundle directory alone, against the CPU oracle:
//! every preset × supplied or reconstructed normals × standard (left-handed, finite) or
//! reversed (right-handed, infinite) Z at an odd size, f16 depths once, a scissor once, and
//! every blur-pass setting once.
//!
//! The uniform buffer's bytes come from the toolkit's packer (`assao_model::uniforms`), as
//! the scene and the oracle make the other inputs: the host ports no formula, it takes the
//! buffer size, the fields that size its dispatches and everything else from the manifest.
//!
//! Tolerances, as the GPU-vs-oracle tests' (`tests/gpu_vs_cpu.rs` says where they come from):
//! the final output within 1/255 on 99.9 % of pixels, never beyond 3/255; where the blur and
//! apply filter through the sampler (Low: Vulkan filters rgba8unorm at its own precision,
//! the oracle exactly) within 1/255 on 97 %; the adaptive preset, compared here with the
//! oracle's own importance map rather than the GPU's (an 8-bit importance one step off
//! changes a texel's tap count), within 1/255 on 99 %, never beyond 16/255. The oracle's
//! frame must be shadowed over a tenth of its pixels, so that a host that wrote nothing fails.

use assao_host_vulkan::{take_validation_messages, FrameInput, Host};
use assao_model::bindings::slice_normals_in;
use assao_model::uniforms::{pack_constants, FrameInputs, Projection};
use assao_model::{DepthPrecision, Features, NormalSource, Preset, Stage};
use assao_reference::oracle;
use assao_reference::scene::{
    encode_normal_unorm8, DepthConvention, FarPlane, Handedness, Scene, ZRange,
};
use std::sync::{Mutex, OnceLock};

/// The default bundle, written once for every test of this file.
fn bundle() -> &'static std::path::Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let inputs = assao_compiler::BundleInputs::builtin().unwrap();
        let bundle = assao_compiler::Bundle::build(&inputs, &|| {}).unwrap();
        bundle.write(&dir.path().join("bundle")).unwrap();
        dir
    })
    .path()
}

/// One host for the whole file (lavapipe compiles each pipeline once).
fn host() -> std::sync::MutexGuard<'static, Host> {
    static HOST: OnceLock<Mutex<Host>> = OnceLock::new();
    HOST.get_or_init(|| {
        let host = Host::new(&bundle().join("bundle"), true).expect("a Vulkan device");
        eprintln!("Vulkan host on {}", host.adapter());
        Mutex::new(host)
    })
    .lock()
    .unwrap_or_else(|p| p.into_inner())
}

/// A scene with occlusion over much of the frame at these small sizes (corners, stacked
/// boxes and spheres): the comparison is over shadowed pixels, not over sky and open floor.
const SCENE: &str = "clutter";

struct Case {
    preset: &'static str,
    supplied: bool,
    conv: DepthConvention,
    size: [u32; 2],
    depth: DepthPrecision,
    scissor: Option<[u32; 4]>,
    blur: Option<u32>,
}

const STANDARD: DepthConvention = DepthConvention {
    handedness: Handedness::Left,
    z: ZRange::Standard,
    far: FarPlane::Finite,
};
const REVERSED: DepthConvention = DepthConvention {
    handedness: Handedness::Right,
    z: ZRange::Reversed,
    far: FarPlane::Infinite,
};

fn case(preset: &'static str, supplied: bool, conv: DepthConvention) -> Case {
    Case {
        preset,
        supplied,
        conv,
        size: [67, 45],
        depth: DepthPrecision::F32,
        scissor: None,
        blur: None,
    }
}

/// Runs a case on the host and the oracle; returns a failure description, if any.
fn check(c: &Case) -> Option<String> {
    let preset = Preset::builtin_named(c.preset).unwrap();
    let mut settings = preset.settings;
    if let Some(b) = c.blur {
        settings.blur_pass_count = b;
    }
    let scene = Scene::builtin_named(SCENE).unwrap();
    let render = scene.render(c.size, c.conv);
    let rh = c.conv.handedness == Handedness::Right;
    let native = if rh {
        &render.normals_view_native
    } else {
        &render.normals_view
    };
    let bytes: Vec<[u8; 3]> = native.iter().map(|n| encode_normal_unorm8(*n)).collect();
    let encoded: Vec<[f32; 3]> = bytes.iter().map(|b| b.map(|v| v as f32 / 255.0)).collect();
    let rgba: Vec<[u8; 4]> = bytes.iter().map(|b| [b[0], b[1], b[2], 255]).collect();
    let matrix = if rh {
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]
    } else {
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    };
    let normals = if c.supplied {
        NormalSource::Supplied
    } else {
        NormalSource::Reconstructed
    };
    let projection = render.projection.to_cols_array_2d();
    let cpu = oracle::run(&oracle::Input {
        f16_rounding: oracle::F16Rounding::TowardZero,
        depth: &render.device_depth,
        depth_size: c.size,
        viewport: c.size,
        normals: c.supplied.then_some(encoded.as_slice()),
        normals_unpack: [2.0, -1.0],
        normals_world_to_view: matrix,
        projection,
        scissor: c.scissor,
        preset: &preset,
        settings: &settings,
        depth_precision: c.depth,
        f16_normals: slice_normals_in(Stage::Compute, NormalSource::Supplied, preset.features),
    })
    .expect("oracle");
    let constants = pack_constants(
        &preset,
        &settings,
        &FrameInputs {
            viewport: c.size,
            scissor: c.scissor,
            projection: Projection::from_columns(projection).unwrap(),
            normals,
            normals_unpack: [2.0, -1.0],
            normals_world_to_view: matrix,
            depth: c.depth,
        },
    )
    .unwrap();
    let ao = host()
        .run_frame(&FrameInput {
            preset: c.preset,
            normals: c.supplied.then_some(rgba.as_slice()),
            depth_precision: c.depth,
            viewport: c.size,
            depth: &render.device_depth,
            constants: &constants,
            blur_pass_count: settings.blur_pass_count,
        })
        .expect("host frame");
    let name = format!(
        "{} {} {}x{} {:?} {} {:?} blur {}",
        c.preset,
        normals,
        c.size[0],
        c.size[1],
        c.conv,
        c.depth,
        c.scissor,
        settings.blur_pass_count
    );
    let messages = take_validation_messages();
    if !messages.is_empty() {
        return Some(format!(
            "{name}: validation layer:\n{}",
            messages.join("\n")
        ));
    }
    let (within, max) = if preset.features.contains(Features::ADAPTIVE) {
        (0.99, 16)
    } else if !preset.features.contains(Features::SMART_BLUR) && preset.name != "lowest" {
        // The non-smart blur and apply filter through the sampler (Lowest's fused apply
        // filters by hand).
        (0.97, 3)
    } else {
        (0.999, 3)
    };
    let diffs: Vec<u8> = ao
        .iter()
        .zip(&cpu.output.data)
        .map(|(a, b)| a.abs_diff(*b))
        .collect();
    let close = diffs.iter().filter(|&&d| d <= 1).count() as f64 / diffs.len() as f64;
    let worst = diffs.iter().copied().max().unwrap_or(0);
    // The oracle's AO must be worth comparing: a host that wrote nothing (the output's
    // initial 1) must fail.
    let shadowed = cpu.output.data.iter().filter(|&&v| v < 230).count() as f64 / diffs.len() as f64;
    assert!(
        shadowed > 0.1,
        "{name}: only {:.1} % of pixels are shadowed",
        100.0 * shadowed
    );
    eprintln!(
        "{name}: {:.2} % within 1/255, max {worst}, {:.0} % of pixels below 230/255",
        100.0 * close,
        100.0 * shadowed
    );
    (close < within || worst > max).then(|| {
        format!(
            "{name}: {:.3} % within 1/255 (want {:.1} %), max {worst} (want <= {max})",
            100.0 * close,
            100.0 * within
        )
    })
}

fn run(cases: &[Case]) {
    let failures: Vec<String> = cases.iter().filter_map(check).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_preset_runs_from_the_bundle_alone_and_matches_the_oracle() {
    let mut cases = Vec::new();
    for preset in ["lowest", "low", "medium", "high", "highest"] {
        for supplied in [true, false] {
            for conv in [STANDARD, REVERSED] {
                cases.push(case(preset, supplied, conv));
            }
        }
    }
    run(&cases);
}

#[test]
fn f16_depths_a_scissor_and_every_blur_setting_match_the_oracle() {
    let mut cases = vec![
        Case {
            depth: DepthPrecision::F16,
            ..case("high", true, REVERSED)
        },
        Case {
            scissor: Some([9, 7, 51, 38]),
            ..case("medium", true, STANDARD)
        },
        Case {
            scissor: Some([9, 7, 51, 38]),
            ..case("highest", false, REVERSED)
        },
    ];
    for blur in 0..=6 {
        cases.push(Case {
            blur: Some(blur),
            size: [33, 21],
            ..case("high", false, STANDARD)
        });
    }
    run(&cases);
}

#[test]
fn a_missing_preset_or_bad_constants_is_an_error_not_a_crash() {
    let mut host = host();
    let depth = vec![0.5; 16];
    let input = |preset, constants: &'static [u8]| FrameInput {
        preset,
        normals: None,
        depth_precision: DepthPrecision::F32,
        viewport: [4, 4],
        depth: &depth,
        constants,
        blur_pass_count: 2,
    };
    let e = host.run_frame(&input("nonesuch", &[])).unwrap_err();
    assert_eq!(e.to_string(), "the manifest has no preset `nonesuch`");
    let e = host.run_frame(&input("high", &[0; 8])).unwrap_err();
    assert!(e.to_string().contains("constants of"), "{e}");
}
