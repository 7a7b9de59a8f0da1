//! The default bundle's compute SPIR-V run by the raw-Vulkan host (`assao-host-vulkan`; on
//! lavapipe in CI, with the Khronos validation layer on), from the bundle directory alone,
//! against the CPU oracle: every preset × supplied or reconstructed normals × standard
//! (left-handed, finite) or reversed (right-handed, infinite) Z at an odd size, f16 depths
//! once, two scissors and every blur-pass setting. Inputs and tolerances: `foreign/mod.rs`.

mod foreign;

use assao_host_vulkan::{take_validation_messages, FrameInput, Host};
use assao_model::{DepthPrecision, Stage};
use foreign::{assert_all, case, Case, Input, REVERSED, STANDARD};
use std::sync::{Mutex, OnceLock};

/// One host for the whole file (lavapipe compiles each pipeline once).
fn host() -> std::sync::MutexGuard<'static, Host> {
    static HOST: OnceLock<Mutex<Host>> = OnceLock::new();
    HOST.get_or_init(|| {
        let host = Host::new(foreign::bundle(), true).expect("a Vulkan device");
        eprintln!("Vulkan host on {}", host.adapter());
        Mutex::new(host)
    })
    .lock()
    .unwrap_or_else(|p| p.into_inner())
}

fn run(i: &Input) -> Result<Vec<u8>, String> {
    let ao = host()
        .run_frame(&FrameInput {
            preset: i.preset,
            normals: i.normals,
            depth_precision: i.depth_precision,
            viewport: i.viewport,
            depth: i.depth,
            constants: i.constants,
            blur_pass_count: i.blur_pass_count,
        })
        .map_err(|e| e.to_string())?;
    let messages = take_validation_messages();
    if messages.is_empty() {
        Ok(ao)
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
