//! Every emitted file of the default bundle through a compiler no one here wrote:
//! spirv-val (SPIR-V), glslangValidator (GLSL, and HLSL through its HLSL front end), and tint
//! (WGSL) when it is installed. A missing spirv-val or glslangValidator fails the test: CI
//! installs them (`scripts/test`), and a validation suite that silently skips proves nothing.

use assao_compiler::{Bundle, BundleInputs, ShaderStage, Target};
use std::path::Path;
use std::process::Command;

fn require(tool: &str) {
    assert!(
        installed(tool),
        "`{tool}` is not installed: run `scripts/test` (it installs spirv-tools and glslang-tools) \
         or `apt-get install spirv-tools glslang-tools`"
    );
}

fn installed(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Runs a validator; returns a failure description, or None.
fn run(tool: &str, args: &[&str], file: &Path, reject_in_output: Option<&str>) -> Option<String> {
    let out = Command::new(tool)
        .args(args)
        .arg(file)
        .output()
        .expect(tool);
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let rejected = reject_in_output.is_some_and(|w| text.contains(w));
    (!out.status.success() || rejected)
        .then(|| format!("{tool} {} {}:\n{text}", args.join(" "), file.display()))
}

#[test]
fn every_emitted_file_passes_an_external_validator() {
    require("spirv-val");
    require("glslangValidator");
    let bundle = Bundle::build(&BundleInputs::builtin().unwrap(), &|| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    bundle.write(&dir.path().join("b")).unwrap();
    let root = dir.path().join("b");
    let tint = installed("tint");
    let mut failures = Vec::new();
    let mut checked = [0usize; 4];
    let stage_flag = |s: ShaderStage| match s {
        ShaderStage::Compute => "comp",
        ShaderStage::Vertex => "vert",
        ShaderStage::Fragment => "frag",
    };
    for module in &bundle.manifest.modules {
        for t in &module.targets {
            let Some(file) = &t.file else {
                continue;
            };
            let path = root.join(file);
            let failure = match t.target {
                Target::Spirv => {
                    checked[0] += 1;
                    run("spirv-val", &["--target-env", "vulkan1.1"], &path, None)
                }
                Target::Glsl450
                | Target::GlslEs310
                | Target::GlslEs300Vertex
                | Target::GlslEs300Fragment => {
                    checked[1] += 1;
                    let stage = stage_flag(t.entry_points[0].stage);
                    run("glslangValidator", &["-S", stage], &path, None)
                }
                Target::HlslSm50 | Target::HlslSm51 | Target::HlslSm60 => {
                    checked[2] += 1;
                    // Every entry point (vertex and pixel shader of a fragment module). A wrong
                    // -e still exits 0 with this warning: count it as a failure.
                    t.entry_points
                        .iter()
                        .filter_map(|e| {
                            run(
                                "glslangValidator",
                                &[
                                    "-D",
                                    "-V",
                                    "-e",
                                    &e.name,
                                    "-S",
                                    stage_flag(e.stage),
                                    "-o",
                                    "/dev/null",
                                ],
                                &path,
                                Some("Entry point not found"),
                            )
                        })
                        .reduce(|a, b| format!("{a}\n{b}"))
                }
                Target::Wgsl | Target::NagaWgsl if tint => {
                    checked[3] += 1;
                    run(
                        "tint",
                        &["--format", "wgsl", "-o", "/dev/null"],
                        &path,
                        None,
                    )
                }
                _ => None,
            };
            failures.extend(failure);
        }
    }
    let modules = bundle.manifest.modules.len();
    let fragment = bundle
        .manifest
        .modules
        .iter()
        .filter(|m| m.stage == assao_model::Stage::Fragment)
        .count();
    assert!(
        fragment > 0 && fragment < modules,
        "{fragment} of {modules}"
    );
    let compute = modules - fragment;
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert_eq!(checked[0], modules, "one SPIR-V module per module");
    assert_eq!(
        checked[2],
        2 * compute + fragment,
        "two HLSL files per compute module (SM 5.1, 6.0), one per fragment module (SM 5.0)"
    );
    // GLSL is skipped only for r16float storage (ES 3.10) and the load counter (ES 3.00),
    // each with a reason: two GLSL files per module.
    let skipped = bundle
        .manifest
        .modules
        .iter()
        .flat_map(|m| &m.targets)
        .filter(|t| t.skipped.is_some())
        .count();
    assert_eq!(checked[1] + skipped, 2 * modules);
    if tint {
        assert_eq!(checked[3], 2 * modules);
    } else {
        eprintln!("note: tint is not installed; WGSL was validated by naga only");
    }
    // Nothing emitted is left unchecked (MSL has no Linux validator: generate only).
    for m in &bundle.manifest.modules {
        for t in &m.targets {
            if t.target == Target::Msl21 {
                assert!(t.file.is_some(), "{}: MSL must always be emitted", m.slug);
            }
        }
    }
}
