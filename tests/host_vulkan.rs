//! The default bundle's compute SPIR-V run by the raw-Vulkan host (`assao-host-vulkan`; on
//! lavapipe in CI, with the Khronos validation layer on), from the bundle directory alone,
//! against the CPU oracle: every preset × supplied or reconstructed normals × standard
//! (left-handed, finite) or reversed (right-handed, infinite) Z at an odd size, f16 depths
//! once, two scissors and every blur-pass setting. The same host then runs the compute HLSL
//! (`.sm51.hlsl`, `.sm60.hlsl`) compiled to SPIR-V by glslang's HLSL front end, a compiler that
//! shares nothing with naga, bound by the manifest's HLSL registers and naga's sampler heap.
//! The fragment path runs too, as SPIR-V and as the SM 5.0 HLSL through glslang (dynamic
//! rendering, every preset × normals × Z and a scissor). Inputs and tolerances:
//! `foreign/mod.rs`.

mod foreign;

use assao_compiler::Target;
use assao_host_vulkan::{take_validation_messages, FrameInput, Host, Shaders};
use assao_model::{DepthPrecision, Stage};
use foreign::{assert_all, case, Case, HostFrame, Input, REVERSED, STANDARD};
use std::sync::{Mutex, OnceLock};

/// One host per kind of shader for the whole file (lavapipe compiles each pipeline once).
fn host_of(shaders: Shaders) -> std::sync::MutexGuard<'static, Host> {
    static HOSTS: [OnceLock<Mutex<Host>>; 5] = [const { OnceLock::new() }; 5];
    let i = match shaders {
        Shaders::Spirv => 0,
        Shaders::FragmentSpirv => 1,
        Shaders::Hlsl(Target::HlslSm51) => 2,
        Shaders::Hlsl(Target::HlslSm60) => 3,
        Shaders::Hlsl(_) => 4,
    };
    HOSTS[i]
        .get_or_init(|| {
            let host =
                Host::with_shaders(foreign::bundle(), true, shaders).expect("a Vulkan device");
            eprintln!("Vulkan host ({shaders:?}) on {}", host.adapter());
            Mutex::new(host)
        })
        .lock()
        .unwrap_or_else(|p| p.into_inner())
}

fn host() -> std::sync::MutexGuard<'static, Host> {
    host_of(Shaders::Spirv)
}

fn run(i: &Input) -> Result<HostFrame, String> {
    run_with(Shaders::Spirv, i)
}

/// The AO, and with reconstructed normals the host's own (compared as the wgpu tests do).
fn run_with(shaders: Shaders, i: &Input) -> Result<HostFrame, String> {
    let reads: &[&str] = if i.normals.is_none() {
        &["reconstructed_normals"]
    } else {
        &[]
    };
    let (ao, mut read) = host_of(shaders)
        .run_frame_reading(
            &FrameInput {
                preset: i.preset,
                normals: i.normals,
                depth_precision: i.depth_precision,
                viewport: i.viewport,
                depth: i.depth,
                constants: i.constants,
                blur_pass_count: i.blur_pass_count,
            },
            reads,
        )
        .map_err(|e| e.to_string())?;
    let messages = take_validation_messages();
    if messages.is_empty() {
        Ok(HostFrame {
            ao,
            reconstructed_normals: read.remove("reconstructed_normals"),
        })
    } else {
        Err(format!("validation layer:\n{}", messages.join("\n")))
    }
}

fn check(c: &Case) -> Option<String> {
    c.check(Stage::Compute, run)
}

#[test]
fn every_preset_runs_from_the_bundle_alone_and_matches_the_oracle() {
    assert_all(foreign::every_preset().iter().map(check));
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
    assert_all(cases.iter().map(check));
}

#[test]
fn the_compute_hlsl_through_glslang_matches_the_oracle_at_both_shader_models() {
    for target in [Target::HlslSm51, Target::HlslSm60] {
        assert_all(
            foreign::every_preset()
                .iter()
                .map(|c| c.check(Stage::Compute, |i| run_with(Shaders::Hlsl(target), i))),
        );
    }
}

#[test]
fn the_fragment_path_spirv_and_its_sm50_hlsl_through_glslang_match_the_oracle() {
    for shaders in [Shaders::FragmentSpirv, Shaders::Hlsl(Target::HlslSm50)] {
        let mut cases = foreign::every_preset();
        cases.push(Case {
            scissor: Some([9, 7, 51, 38]),
            ..case("medium", true, STANDARD)
        });
        assert_all(
            cases
                .iter()
                .map(|c| c.check(Stage::Fragment, |i| run_with(shaders, i))),
        );
    }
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
