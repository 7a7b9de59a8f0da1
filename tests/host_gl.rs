//! The default bundle's GLSL run by the OpenGL host (`assao-host-gl`: EGL without a window; on
//! Mesa's llvmpipe in CI), from the bundle directory alone, against the CPU oracle: OpenGL 4.5
//! core runs the compute modules' `.450.comp`, OpenGL ES 3.1 their `.es310.comp`, OpenGL ES
//! 3.0 the fragment modules' `.es300.vert`/`.es300.frag`, for every preset × supplied or
//! reconstructed normals × standard or reversed Z at an odd size (ES 3.0: not the adaptive
//! preset, whose load counter is a storage buffer GLSL ES 3.00 lacks: the bundle has no such
//! files and says why), a scissor and two blur settings. Inputs and tolerances:
//! `foreign/mod.rs`.

mod foreign;

use assao_host_gl::{Api, FrameInput, Host};
use foreign::{assert_all, case, Case, Input, STANDARD};

fn run(api: Api, cases: &[Case]) {
    let mut host = Host::new(foreign::bundle(), api).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (Debian: libegl1 libegl-mesa0 libgl1-mesa-dri)",
            api.name()
        )
    });
    eprintln!("{} host on {}", api.name(), host.adapter());
    let mut frame = |i: &Input| {
        host.run_frame(&FrameInput {
            preset: i.preset,
            normals: i.normals,
            viewport: i.viewport,
            depth: i.depth,
            constants: i.constants,
            blur_pass_count: i.blur_pass_count,
        })
        .map_err(|e| e.to_string())
    };
    assert_all(cases.iter().map(|c| c.check(api.stage(), &mut frame)));
}

/// Every preset and convention, plus a scissor and two blur settings.
fn cases(adaptive: bool) -> Vec<Case> {
    let mut cases: Vec<Case> = foreign::every_preset()
        .into_iter()
        .filter(|c| adaptive || c.preset != "highest")
        .collect();
    cases.push(Case {
        scissor: Some([9, 7, 51, 38]),
        ..case("medium", true, STANDARD)
    });
    for blur in [0, 5] {
        cases.push(Case {
            blur: Some(blur),
            ..case("high", false, STANDARD)
        });
    }
    cases
}

#[test]
fn opengl_4_5_runs_the_compute_glsl_and_matches_the_oracle() {
    run(Api::Gl45, &cases(true));
}

#[test]
fn opengl_es_3_1_runs_the_compute_glsl_and_matches_the_oracle() {
    run(Api::Gles31, &cases(true));
}

#[test]
fn opengl_es_3_0_runs_the_fragment_path_and_matches_the_oracle() {
    run(Api::Gles30, &cases(false));
}

#[test]
fn the_adaptive_preset_has_no_es_3_0_files_and_says_why() {
    let mut host = Host::new(foreign::bundle(), Api::Gles30).unwrap();
    let depth = vec![0.5; 16];
    let constants = vec![0; host.manifest().constants.size as usize];
    let e = host
        .run_frame(&FrameInput {
            preset: "highest",
            normals: None,
            viewport: [4, 4],
            depth: &depth,
            constants: &constants,
            blur_pass_count: 2,
        })
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no glsl-es-300-vertex file") && e.contains("storage"),
        "{e}"
    );
}
