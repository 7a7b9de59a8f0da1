//! Engine manifests (`manifests/*.ron`): each example builds, reaches far fewer permutations,
//! modules and files than the full matrix (the counts are printed: `cargo test --test
//! engine_manifests -- --nocapture`), says what it left out and why, and malformed manifests
//! fail with file, line, column and field.

use assao_compiler::bundle::EngineEntry;
use assao_compiler::reflect::Layout;
use assao_compiler::{Bundle, BundleInputs, Target, TemplateSet};
use assao_model::{EngineManifest, PassKey, Permutation, Stage};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn build(path: &Path) -> Bundle {
    let inputs = BundleInputs::from_engine_manifest(path, TemplateSet::embedded().unwrap())
        .unwrap_or_else(|e| panic!("{e}"));
    Bundle::build(&inputs, &|| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn engine(bundle: &Bundle) -> &EngineEntry {
    bundle.manifest.engine.as_ref().expect("an engine entry")
}

/// Files of a bundle holding every valid key of both stages on every target of its stage: one
/// per key and target, less the GLSL ES files skipped (r16float storage for ES 3.10, the load
/// counter for ES 3.00), plus the manifest (RON and JSON) and its reflection document.
fn full_matrix_files(keys: &[PassKey]) -> usize {
    3 + keys
        .iter()
        .map(|k| {
            let layout = Layout::new(k);
            let skipped = match k.stage {
                Stage::Compute => usize::from(layout.es_incompatibility(310).is_some()),
                Stage::Fragment => 2 * usize::from(layout.es_incompatibility(300).is_some()),
            };
            Target::for_stage(k.stage).len() - skipped
        })
        .sum::<usize>()
}

struct Expected {
    file: &'static str,
    permutations: usize,
    modules: usize,
    files: usize,
    targets: &'static [Target],
    /// `what` of entries that must be in `left_out`.
    left_out: &'static [&'static str],
    /// `what` of entries that must not be.
    kept: &'static [&'static str],
}

// The counts are data: a template change that makes a pass read another axis changes them, and
// this table should then be updated after checking the new numbers make sense.
const EXAMPLES: &[Expected] = &[
    Expected {
        file: "deferred.ron",
        permutations: 4, // High, Highest × supplied × f16, f32
        modules: 14,
        files: 59,
        targets: &[
            Target::Wgsl,
            Target::Spirv,
            Target::SpirvAsm,
            Target::HlslSm60,
        ],
        left_out: &[
            "preset medium",
            "normals reconstructed",
            "target msl-21",
            "f16 arithmetic",
        ],
        kept: &["depth precision f16", "normals supplied"],
    },
    Expected {
        file: "forward.ron",
        permutations: 1, // Medium × reconstructed × f32
        // 6 compute modules (Metal, Vulkan; blur-smart-pair is compute-only) + 6 fragment
        // modules (D3D11: prepare-normals is its own pass there).
        modules: 12,
        files: 39,
        targets: &[
            Target::Wgsl,
            Target::Spirv,
            Target::SpirvAsm,
            Target::Msl21,
            Target::HlslSm50,
        ],
        left_out: &[
            "normals supplied",
            "depth precision f16",
            "target hlsl-sm60",
            "target hlsl-sm51",
        ],
        kept: &["normals reconstructed", "preset medium", "stage fragment"],
    },
    Expected {
        file: "webgl2.ron",
        permutations: 1, // Low × reconstructed × f32
        // 4 compute modules (WebGPU) + 5 fragment modules (WebGL2).
        modules: 9,
        files: 22,
        targets: &[
            Target::Wgsl,
            Target::GlslEs300Vertex,
            Target::GlslEs300Fragment,
        ],
        left_out: &["depth precision f16", "target spirv", "target hlsl-sm50"],
        kept: &["preset low", "stage fragment", "stage compute"],
    },
];

#[test]
fn example_manifests_need_far_fewer_permutations_than_the_full_matrix() {
    let all_keys: Vec<PassKey> = Stage::ALL
        .iter()
        .flat_map(|&s| PassKey::all_in(s))
        .collect();
    let full_modules = all_keys.len();
    let full_files = full_matrix_files(&all_keys);
    let full_permutations = Permutation::all().len();
    assert_eq!(PassKey::all().len(), 1460, "compute modules");
    assert_eq!(full_modules, 1460 + PassKey::all_in(Stage::Fragment).len());
    let default = Bundle::build(&BundleInputs::builtin().unwrap(), &|| {}).unwrap();
    assert!(default.manifest.engine.is_none());
    println!(
        "full matrix: {full_permutations} permutations, {full_modules} modules, {full_files} files; default bundle (5 presets): {} modules, {} files",
        default.manifest.modules.len(),
        default.files.len()
    );
    for ex in EXAMPLES {
        let bundle = build(&repo().join("manifests").join(ex.file));
        let e = engine(&bundle);
        let (modules, files) = (bundle.manifest.modules.len(), bundle.files.len());
        println!(
            "{}: {} permutations, {modules} modules, {files} files ({} targets)",
            ex.file,
            e.permutations,
            e.targets.len()
        );
        assert_eq!(
            (e.permutations, modules, files),
            (ex.permutations, ex.modules, ex.files),
            "{}: (permutations, modules, files)",
            ex.file
        );
        // "Far fewer": at most a tenth of the full matrix, and fewer than the default bundle.
        assert!(modules * 10 <= full_modules, "{}", ex.file);
        assert!(files * 10 <= full_files, "{}", ex.file);
        assert!(e.permutations * 10 <= full_permutations, "{}", ex.file);
        assert!(modules < default.manifest.modules.len(), "{}", ex.file);
        assert_eq!(e.targets, ex.targets, "{}", ex.file);

        // Only the selected targets' files, and every module entry lists only those.
        for path in bundle.files.keys().filter(|p| p.starts_with("modules/")) {
            assert!(
                ex.targets
                    .iter()
                    .any(|t| path.ends_with(&format!(".{}", t.extension()))
                        && !(*t == Target::Wgsl && path.ends_with(".naga.wgsl"))),
                "{}: unexpected file {path}",
                ex.file
            );
        }
        for m in &bundle.manifest.modules {
            assert!(m.targets.iter().all(|t| ex.targets.contains(&t.target)));
        }

        let what: Vec<&str> = e.left_out.iter().map(|r| r.what.as_str()).collect();
        for w in ex.left_out {
            assert!(
                what.contains(w),
                "{}: `{w}` not in left_out {what:?}",
                ex.file
            );
        }
        for w in ex.kept {
            assert!(!what.contains(w), "{}: `{w}` left out", ex.file);
        }
        assert!(e.left_out.iter().all(|r| !r.why.is_empty()));
        assert!(
            e.recorded
                .iter()
                .any(|r| r.what.starts_with("depth ")
                    && r.why.contains("do not change the shader code")),
            "{}: {:?}",
            ex.file,
            e.recorded
        );
        let text = String::from_utf8(bundle.files["manifest.ron"].clone()).unwrap();
        assert!(text.contains("engine: Some(") && text.contains("left_out: ["));
        assert!(!text.contains(&repo().display().to_string()), "no paths");
    }
}

/// WebGL2 gets the fragment path: every pass of its permutation has a GLSL ES 3.00 vertex and
/// fragment shader, and WebGPU (the other API listed) the compute path.
#[test]
fn webgl2_gets_glsl_es_300_for_every_fragment_pass() {
    let bundle = build(&repo().join("manifests/webgl2.ron"));
    let [preset] = &bundle.manifest.presets[..] else {
        panic!("one preset")
    };
    let [perm] = &preset.permutations[..] else {
        panic!("one permutation")
    };
    let stages: Vec<Stage> = perm.stages.iter().map(|s| s.stage).collect();
    assert_eq!(stages, [Stage::Compute, Stage::Fragment]);
    let fragment = &perm.stages[1].passes;
    assert!(fragment.len() >= 4, "{fragment:?}");
    for (pass, slug) in fragment {
        let m = bundle
            .manifest
            .modules
            .iter()
            .find(|m| &m.slug == slug)
            .unwrap_or_else(|| panic!("{pass:?}: module {slug} missing"));
        for t in [Target::GlslEs300Vertex, Target::GlslEs300Fragment] {
            let file = m
                .targets
                .iter()
                .find(|e| e.target == t)
                .and_then(|e| e.file.as_ref())
                .unwrap_or_else(|| panic!("{slug}: no {t:?}"));
            assert!(bundle.files.contains_key(file), "{file}");
        }
    }
}

#[test]
fn custom_and_inline_presets_build() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir(tmp.path().join("p")).unwrap();
    std::fs::write(
        tmp.path().join("p/high-nomips.ron"),
        "(base: \"high\", features: (depth_mips: false))",
    )
    .unwrap();
    let manifest = tmp.path().join("engine.ron");
    std::fs::write(
        &manifest,
        r#"// A test engine.
(
    presets: ["medium"],
    custom_presets: ["p/high-nomips.ron"],
    inline_presets: {"soft": (base: "low", settings: (radius: 2.0))},
    normals: Both(encoding: (mul: 1.0, add: 0.0)),
    depth: (format: R32Float, convention: (handedness: Left, z: Standard, far: Finite)),
    targets: [Metal],
)
"#,
    )
    .unwrap();
    let bundle = build(&manifest);
    let names: Vec<&str> = bundle
        .manifest
        .presets
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(names, ["high-nomips", "medium", "soft"]);
    let e = engine(&bundle);
    assert_eq!(e.permutations, 3 * 2); // × supplied, reconstructed × f32
    assert!(bundle
        .manifest
        .modules
        .iter()
        .all(|m| !m.slug.starts_with("depth-mip.")));
    let soft = &bundle.manifest.presets[2];
    assert_eq!(soft.settings.radius, 2.0);
    assert_eq!(soft.file, "engine.ron");

    // A missing custom preset file is an error at its entry.
    std::fs::remove_file(tmp.path().join("p/high-nomips.ron")).unwrap();
    let err = BundleInputs::from_engine_manifest(&manifest, TemplateSet::embedded().unwrap())
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("engine.ron:4:") && err.contains("field `custom_presets[0]`"),
        "{err}"
    );
}

/// A malformed manifest: `(source, "line:column", field, words of the message)`. Returns what
/// is wrong, so that one run reports every case.
fn check_error(source: &str, at: &str, field: &str, words: &[&str]) -> Option<String> {
    let Err(e) = EngineManifest::parse("manifests/bad.ron", source) else {
        return Some(format!("accepted:\n{source}"));
    };
    let text = e.to_string();
    let prefix = format!("manifests/bad.ron:{at}: field `{field}`: ");
    let missing: Vec<&&str> = words.iter().filter(|w| !text.contains(**w)).collect();
    (!text.starts_with(&prefix) || !missing.is_empty())
        .then(|| format!("expected `{prefix}` and {missing:?} in\n  {text}\nfor\n{source}"))
}

const GOOD: &str = r#"// An engine.
(
    presets: ["high"],
    normals: Supplied(encoding: (mul: 2.0, add: -1.0)),
    depth: (format: Depth32Float, convention: (handedness: Right, z: Reversed, far: Infinite)),
    targets: [Vulkan, D3D12],
    capabilities: (r16float_storage: true),
)
"#;

#[test]
fn malformed_manifests_name_file_line_and_field() {
    EngineManifest::parse("good.ron", GOOD).unwrap();
    let with = |from: &str, to: &str| {
        assert!(GOOD.contains(from), "{from}");
        GOOD.replacen(from, to, 1)
    };
    let mut failures = Vec::new();
    let mut check_error = |source: &str, at: &str, field: &str, words: &[&str]| {
        failures.extend(check_error(source, at, field, words));
    };
    // Unknown field.
    check_error(
        &with("    targets:", "    colour: true,\n    targets:"),
        "6:5",
        "colour",
        &["unknown field `colour`", "`presets`"],
    );
    check_error(
        &with("far: Infinite", "far: Infinite, near: 0.1"),
        "5:95",
        "depth.convention.near",
        &["unknown field `near`"],
    );
    // Wrong type.
    check_error(
        &with("mul: 2.0", "mul: \"2\""),
        "4:39",
        "normals.encoding.mul",
        &["float"],
    );
    check_error(
        &with("presets: [\"high\"]", "presets: \"high\""),
        "3:14",
        "presets",
        &["`[`"],
    );
    check_error(
        &with("r16float_storage: true", "r16float_storage: 1"),
        "7:38",
        "capabilities.r16float_storage",
        &["boolean"],
    );
    // Unknown preset name.
    check_error(
        &with("[\"high\"]", "[\"high\", \"ultra\"]"),
        "3:23",
        "presets[1]",
        &[
            "unknown built-in preset `ultra`",
            "lowest, low, medium, high, highest",
        ],
    );
    // Unknown target.
    check_error(
        &with("[Vulkan, D3D12]", "[Vulkan, Glide]"),
        "6:23",
        "targets[1]",
        &["unknown variant `Glide`", "`WebGl2`"],
    );
    // Unknown enum values elsewhere, a missing field, semantic errors.
    check_error(
        &with("Depth32Float", "Depth16Unorm"),
        "5:21",
        "depth.format",
        &["unknown variant `Depth16Unorm`", "`Depth24Plus`"],
    );
    check_error(
        &with(", add: -1.0", ""),
        "4:23",
        "normals.encoding.add",
        &["missing"],
    );
    check_error(
        &with("mul: 2.0", "mul: 0.0"),
        "4:34",
        "normals.encoding.mul",
        &["same vector"],
    );
    check_error(
        &with("[Vulkan, D3D12]", "[Vulkan, Vulkan]"),
        "6:23",
        "targets[1]",
        &["given twice"],
    );
    check_error(
        &with("[Vulkan, D3D12]", "[]"),
        "6:5",
        "targets",
        &["at least one"],
    );
    check_error(
        &with("presets: [\"high\"]", "presets: []"),
        "3:5",
        "presets",
        &["no presets"],
    );
    // An inline preset's own error, at its place in the manifest.
    check_error(
        &with(
            "    normals:",
            "    inline_presets: {\"sharp\": (\n        base: \"high\",\n        settings: (sharpness: 1.5),\n    )},\n    normals:",
        ),
        "6:20",
        "inline_presets.sharp.settings.sharpness",
        &["[0, 1]"],
    );
    check_error(
        &with(
            "[\"high\"]",
            "[\"high\"],\n    inline_presets: {\"high\": (base: \"low\")}",
        ),
        "4:22",
        "inline_presets.high",
        &["given twice"],
    );
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// Every file under `dir`, by path relative to it.
fn files_under(dir: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let bytes = std::fs::read(&path).unwrap();
                out.insert(path.strip_prefix(dir).unwrap().to_path_buf(), bytes);
            }
        }
    }
    out
}

/// The Bevy plugin's bundle (`integrations/bevy/bundle`, which the integration workspace
/// cannot build: it has no naga 30) is byte for byte what the compiler writes for
/// `integrations/bevy/bevy.ron` today, with no file more or less.
#[test]
fn the_committed_bevy_bundle_is_current() {
    let bundle = build(&repo().join("integrations/bevy/bevy.ron"));
    let dir = tempfile::tempdir().unwrap();
    let fresh = dir.path().join("bundle");
    bundle.write(&fresh).unwrap();
    let (fresh, committed) = (
        files_under(&fresh),
        files_under(&repo().join("integrations/bevy/bundle")),
    );
    let differ: Vec<String> = fresh
        .keys()
        .chain(committed.keys())
        .filter(|p| fresh.get(*p) != committed.get(*p))
        .map(|p| p.display().to_string())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    assert!(
        differ.is_empty(),
        "integrations/bevy/bundle is stale in {differ:?}; rebuild it with `cargo run -p \
         assao-cli -- build --manifest integrations/bevy/bevy.ron --out integrations/bevy/bundle`"
    );
}
