//! `assao diff` end to end: two bundles that differ in one template line (the non-smart half
//! apply's average, which only the Lowest preset runs), compared file by file and by rendering
//! on the GPU (lavapipe in CI); exit status 0 / 1 / 2; errors that name the path.

mod common;

use common::{assao, repo};
use std::path::Path;
use std::time::Duration;

/// Stdout (stderr appended after a marker) and the exit status, checked against `code`.
fn run(args: &[&str], code: i32) -> String {
    let out = assao(args);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(code),
        "assao {args:?}\n{stdout}\n--- stderr\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    format!("{stdout}\n--- stderr\n{stderr}")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const LINE: &str = "    let ao = 0.5 * (sample_slice(uv, 0) + sample_slice(uv, 3));";
const CHANGED: &str = "    let ao = 0.45 * (sample_slice(uv, 0) + sample_slice(uv, 3));";
const MODULE: &str = "apply-non-smart-half.any.none.any.any";
/// Small frames keep the 2 × 5 × (scenes) renders fast on lavapipe.
const SIZE: &str = "32x18";

/// The render lines: (preset, scene) → RMSE.
fn rmse_lines(text: &str) -> Vec<(String, String, f64)> {
    text.lines()
        .filter_map(|l| {
            let words: Vec<&str> = l.split_whitespace().collect();
            let i = words.iter().position(|w| *w == "rmse")?;
            Some((
                words[i - 2].to_owned(),
                words[i - 1].to_owned(),
                words[i + 1].parse().ok()?,
            ))
        })
        .collect()
}

#[test]
fn one_changed_template_line_shows_in_its_modules_and_the_presets_that_run_them() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("A"), tmp.path().join("B"));
    let templates = tmp.path().join("templates");
    std::fs::create_dir(&templates).unwrap();
    for entry in std::fs::read_dir(repo().join("templates")).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, templates.join(path.file_name().unwrap())).unwrap();
    }
    let apply = templates.join("apply.wgsl.hbs");
    let source = std::fs::read_to_string(&apply).unwrap();
    assert_eq!(
        source.matches(LINE).count(),
        1,
        "the test's template line moved"
    );
    std::fs::write(&apply, source.replace(LINE, CHANGED)).unwrap();
    run(&["build", "--out", s(&a)], 0);
    run(&["build", "--templates", s(&templates), "--out", s(&b)], 0);

    // Identical bundles: exit 0, every module unchanged, every render equal.
    let same = run(&["diff", s(&a), s(&a), "--size", SIZE], 0);
    assert!(same.contains("manifest.ron: unchanged"), "{same}");
    assert!(
        same.contains(&format!("{MODULE}: unchanged (9 files)")),
        "{same}"
    );
    assert!(!same.contains("@@"), "{same}");
    assert!(same.contains("0 changed, 0 added, 0 removed"), "{same}");
    assert!(same.contains(": 0 differ"), "{same}");
    assert!(same.contains("the bundles are identical"), "{same}");

    // One changed line: a hunk with it in every text target of that module only.
    let images = tmp.path().join("images");
    let full = run(
        &["diff", s(&a), s(&b), "--size", SIZE, "--images", s(&images)],
        1,
    );
    assert!(full.contains(&format!("\n-{LINE}\n+{CHANGED}\n")), "{full}");
    assert!(full.contains("\n@@ -"), "{full}");
    let headers: Vec<&str> = full.lines().filter(|l| l.starts_with("+++ ")).collect();
    // The manifest (hashes), the compute module's 8 text targets, the fragment module's 6
    // (its GLSL ES vertex shader does not contain the line) and the 8 of the compute module
    // that fuses the blur into the same apply (`blur-` + MODULE); the SPIR-V binaries are a
    // line. REFLECTION.md restates the manifest and is not compared.
    assert_eq!(headers.len(), 23, "{headers:#?}");
    for h in &headers[1..] {
        let module = |m: &str| format!("+++ {}/modules/{m}.", b.display());
        assert!(
            h.starts_with(&module(MODULE)) || h.starts_with(&module(&format!("blur-{MODULE}"))),
            "{h}"
        );
    }
    assert!(
        full.contains("  spv: changed (binary; bytes differ, sha256 "),
        "{full}"
    );
    assert!(full.contains("apply-smart.any.none.any.any: unchanged (9 files)"));
    assert!(
        full.contains("files: 534 compared: 26 changed, 0 added, 0 removed"),
        "{full}"
    );
    // Only Lowest runs the non-smart half apply.
    let renders = rmse_lines(&full);
    let scenes = assao_reference::scene::Scene::builtin().len();
    assert_eq!(renders.len(), 5 * scenes, "{full}");
    for (preset, scene, rmse) in &renders {
        if preset == "lowest" {
            assert!(*rmse > 1.0, "{preset} {scene}: {rmse}");
        } else {
            assert_eq!(*rmse, 0.0, "{preset} {scene}");
        }
    }
    // Lowest differs in every scene.
    assert!(full.contains(&format!(": {scenes} differ")), "{full}");
    assert!(full.contains("the bundles differ"), "{full}");
    // Difference images: black where nothing changed, bright for Lowest (0.9 × AO: up to
    // 26 steps, × 8 clamps to 255).
    for (preset, scene, _) in &renders {
        let path = images.join(format!("{preset}.{scene}.png"));
        let img = image::open(&path).unwrap().to_luma8();
        assert_eq!(img.dimensions(), (32, 18));
        let max = img.pixels().map(|p| p.0[0]).max().unwrap();
        assert_eq!(
            max == 0,
            preset != "lowest",
            "{}: max {max}",
            path.display()
        );
    }

    // --summary: a line per changed file and per differing render, and the counts.
    let summary = run(&["diff", s(&a), s(&b), "--size", SIZE, "--summary"], 1);
    let stdout = summary.split("\n--- stderr").next().unwrap();
    assert!(!stdout.contains("@@"), "{stdout}");
    // 26 changed files, a differing render per scene and the counts.
    assert!(stdout.lines().count() <= 33 + scenes, "{stdout}");
    assert!(stdout.contains(&format!("changed  modules/{MODULE}.wgsl\n")));
    assert!(stdout.contains("changed  manifest.ron\n"), "{stdout}");

    // --html: one self-contained page, opened in headless Chromium.
    html_report_renders_in_chromium(&a, &b, scenes);

    // --target: only those files; --no-render: no GPU.
    let wgsl = run(
        &["diff", s(&a), s(&b), "--target", "wgsl,spv", "--no-render"],
        1,
    );
    // The three modules (compute, fragment, fused compute) each changed in both.
    assert!(wgsl.contains("files: 128 compared: 6 changed"), "{wgsl}");
    assert!(!wgsl.contains("rmse") && !wgsl.contains("manifest.ron"));
    let same = run(
        &["diff", s(&a), s(&b), "--target", "blur.wgsl", "--no-render"],
        2,
    );
    assert!(
        same.contains("--target blur.wgsl: unknown target"),
        "{same}"
    );

    // A damaged bundle (a file its manifest lists is gone): an error naming the file.
    let damaged = tmp.path().join("damaged");
    std::fs::create_dir_all(damaged.join("modules")).unwrap();
    for entry in std::fs::read_dir(a.join("modules")).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(
            &path,
            damaged.join("modules").join(path.file_name().unwrap()),
        )
        .unwrap();
    }
    std::fs::copy(a.join("manifest.ron"), damaged.join("manifest.ron")).unwrap();
    let gone = damaged.join(format!("modules/{MODULE}.msl"));
    std::fs::remove_file(&gone).unwrap();
    let err = run(&["diff", s(&a), s(&damaged), "--no-render"], 2);
    assert!(err.contains(&format!("error: {}", gone.display())), "{err}");

    // A module the GPU cannot compile, then a preset whose features make no permutation:
    // errors (exit 2), not panics, when the renders run.
    std::fs::copy(a.join(format!("modules/{MODULE}.msl")), &gone).unwrap();
    let wgsl = damaged.join(format!("modules/{MODULE}.wgsl"));
    let text = std::fs::read_to_string(&wgsl).unwrap();
    std::fs::write(&wgsl, format!("{text}\ngarbage\n")).unwrap();
    let err = run(&["diff", s(&a), s(&damaged), "--size", SIZE], 2);
    assert!(
        err.contains(&format!("shader module `{MODULE}`")) && err.contains("wgpu rejected"),
        "{err}"
    );
    std::fs::write(&wgsl, text).unwrap();
    let manifest = damaged.join("manifest.ron");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let low = "quality: Low,\n            features: \"none\"";
    assert_eq!(text.matches(low).count(), 1, "low's preset entry moved");
    let adaptive = "quality: Low,\n            features: \"adaptive\"";
    std::fs::write(&manifest, text.replace(low, adaptive)).unwrap();
    let err = run(&["diff", s(&a), s(&damaged), "--size", SIZE], 2);
    assert!(
        err.contains(&format!("{}: preset `", manifest.display())) && err.contains("adaptive"),
        "{err}"
    );
}

#[test]
fn what_is_not_a_bundle_is_an_error_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("missing");
    let err = run(&["diff", s(&missing), s(&missing)], 2);
    assert!(
        err.contains(&format!("{}: not a directory", missing.display())),
        "{err}"
    );

    let plain = tmp.path().join("plain");
    std::fs::create_dir(&plain).unwrap();
    std::fs::write(plain.join("notes.txt"), "hello").unwrap();
    let err = run(&["diff", s(&plain), s(&plain)], 2);
    assert!(
        err.contains(&format!(
            "{}: not an ASSAO bundle (no manifest.ron",
            plain.display()
        )),
        "{err}"
    );

    std::fs::write(plain.join("manifest.ron"), "(format: \"something-else\")").unwrap();
    let err = run(&["diff", s(&plain), s(&plain)], 2);
    assert!(
        err.contains(&format!(
            "{}:1:2: field `format`: `something-else` is not an ASSAO bundle manifest",
            plain.join("manifest.ron").display()
        )),
        "{err}"
    );

    std::fs::write(
        plain.join("manifest.ron"),
        "(format: \"assao-bundle\",\n  modules: [",
    )
    .unwrap();
    let err = run(&["diff", s(&plain), s(&plain)], 2);
    let manifest = plain.join("manifest.ron");
    assert!(err.contains(&format!("{}:2:", manifest.display())), "{err}");

    // A manifest without a version, or of another version, is refused by its version.
    std::fs::write(plain.join("manifest.ron"), "(format: \"assao-bundle\")").unwrap();
    let err = run(&["diff", s(&plain), s(&plain)], 2);
    assert!(
        err.contains(&format!(
            "{}:1:1: field `format_version`: missing",
            manifest.display()
        )),
        "{err}"
    );
    std::fs::write(
        plain.join("manifest.ron"),
        "(format: \"assao-bundle\", format_version: 1)",
    )
    .unwrap();
    let err = run(&["diff", s(&plain), s(&plain)], 2);
    assert!(
        err.contains("version 1, but this reader understands version"),
        "{err}"
    );

    // A wrong field deep inside: its own line and column.
    std::fs::write(
        &manifest,
        format!(
            "(\n  format: \"assao-bundle\",\n  format_version: {},\n  modules: [\n    (slug: 7, targets: []),\n  ],\n)",
            assao_manifest::FORMAT_VERSION
        ),
    )
    .unwrap();
    let err = run(&["diff", s(&plain), s(&plain)], 2);
    assert!(
        err.contains(&format!(
            "{}:5:12: field `modules[0].slug`: Expected string",
            manifest.display()
        )),
        "{err}"
    );

    // A module file that is a FIFO is refused, not waited on (under `timeout`).
    #[cfg(unix)]
    {
        let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
        for dir in [&a, &b] {
            common::ok(&assao(&["build", "--out", s(dir)]));
        }
        let module = b.join(format!("modules/{MODULE}.wgsl"));
        std::fs::remove_file(&module).unwrap();
        common::mkfifo(&module);
        let out = common::assao_within_a_minute(&["diff", s(&a), s(&b), "--no-render"]);
        assert_eq!(out.status.code(), Some(2), "{}", common::text(&out));
        assert!(
            common::text(&out).contains("not a regular file"),
            "{}",
            common::text(&out)
        );
    }
}

#[test]
fn a_bundle_without_supplied_normal_modules_renders_with_reconstructed_ones() {
    // The forward-renderer manifest reconstructs normals: its bundle holds no module for
    // supplied normals, and the renders take the path both bundles hold.
    let tmp = tempfile::tempdir().unwrap();
    let bundle = tmp.path().join("forward");
    let manifest = repo().join("manifests/forward.ron");
    run(
        &["build", "--manifest", s(&manifest), "--out", s(&bundle)],
        0,
    );
    let text = run(&["diff", "--size", SIZE, s(&bundle), s(&bundle)], 0);
    let lines = rmse_lines(&text);
    assert_eq!(lines.len(), 7, "Medium on every built-in scene: {text}");
    assert!(lines
        .iter()
        .all(|(p, _, rmse)| p == "medium" && *rmse == 0.0));
    assert!(text.contains("(compute, reconstructed normals)"), "{text}");
    assert!(text.contains("the bundles are identical"), "{text}");
}

#[test]
fn files_too_large_to_diff_line_by_line_are_reported_without_a_line_diff() {
    // Two unrelated 20,000-line versions of one module: a line diff would cost minutes; the
    // report names both files instead, at once, and the summary needs no diff at all.
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for dir in [&a, &b] {
        common::ok(&assao(&["build", "--out", s(dir)]));
    }
    let file = format!("modules/{MODULE}.naga.wgsl");
    for (dir, tag) in [(&a, "a"), (&b, "b")] {
        let text: String = (0..20_000)
            .map(|i| format!("let {tag}{i} = {i};\n"))
            .collect();
        std::fs::write(dir.join(&file), text).unwrap();
    }
    let full = run(&["diff", s(&a), s(&b), "--no-render"], 1);
    assert!(
        full.contains("(20000 -> 20000 lines: too large to diff line by line here; compare"),
        "{full}"
    );
    let summary = run(&["diff", s(&a), s(&b), "--no-render", "--summary"], 1);
    assert!(summary.contains(&format!("changed  {file}")), "{summary}");
}

/// `assao diff A B --html DIR` (with `--summary`, which the page does not follow): the page
/// has the counts, the changed line in its diff and Lowest's renders under "differ"; in
/// headless Chromium every image decodes (OLD, NEW and the difference of each of the 5 ×
/// `scenes` renders) and the screenshot shows them: the renders' grey levels, not a blank
/// page.
fn html_report_renders_in_chromium(a: &Path, b: &Path, scenes: usize) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("review");
    let out = run(
        &[
            "diff",
            s(a),
            s(b),
            "--size",
            SIZE,
            "--summary",
            "--html",
            s(&dir),
        ],
        1,
    );
    let page_path = dir.join("index.html");
    assert!(
        out.contains(&format!("wrote {}", page_path.display())),
        "{out}"
    );
    let page = std::fs::read_to_string(&page_path).unwrap();
    assert!(
        !page.contains("src=\"http") && !page.contains("href="),
        "the page loads nothing"
    );
    assert!(page.contains("files: 534 compared: 26 changed"), "counts");
    assert!(
        page.contains(&format!("Renders that differ ({scenes})")),
        "Lowest differs in every scene"
    );
    assert!(page.contains(&format!("Identical renders ({})", 4 * scenes)));
    assert!(
        page.contains(&format!("<span class=\"del\">-{LINE}</span>")),
        "the old line"
    );
    assert!(
        page.contains(&format!("<span class=\"add\">+{CHANGED}</span>")),
        "the new line"
    );

    let url = format!("file://{}", page_path.display());
    let deadline = Duration::from_secs(60);
    let dom = common::chromium::run(
        &["--virtual-time-budget=5000", "--dump-dom"],
        &url,
        deadline,
    );
    let images = 3 * 5 * scenes;
    assert!(
        dom.stdout
            .contains(&format!("<p id=\"status\">all {images} images decoded</p>")),
        "{}\n{}",
        common::chromium::tail(&dom.stdout),
        common::chromium::tail(&dom.log)
    );
    let shot = tmp.path().join("shot.png");
    common::chromium::run(
        &[
            "--virtual-time-budget=5000",
            "--window-size=1280,900",
            "--hide-scrollbars",
            &format!("--screenshot={}", shot.display()),
        ],
        &url,
        deadline,
    );
    let shot = image::open(&shot)
        .unwrap_or_else(|e| panic!("no screenshot at {}: {e}", shot.display()))
        .to_luma8();
    assert_eq!(shot.dimensions(), (1280, 900));
    // The first differing render's OLD image, decoded from the page, must be on the screen
    // as the page shows it: each pixel a 2×2 block (within 2 grey levels, for colour
    // management).
    let first = page
        .split_once("Renders that differ")
        .and_then(|(_, rest)| rest.split_once("src=\"data:image/png;base64,"))
        .and_then(|(_, rest)| rest.split_once('"'))
        .map(|(data, _)| common::base64(data))
        .expect("an image after \"Renders that differ\"");
    let old = image::load_from_memory(&first).unwrap().to_luma8();
    let (w, h) = old.dimensions();
    let at = |x: u32, y: u32| {
        (0..h).all(|j| {
            (0..w).all(|i| {
                let want = old.get_pixel(i, j).0[0];
                [(0, 0), (1, 0), (0, 1), (1, 1)].iter().all(|&(dx, dy)| {
                    shot.get_pixel(x + 2 * i + dx, y + 2 * j + dy).0[0].abs_diff(want) <= 2
                })
            })
        })
    };
    let shown = (0..=900 - 2 * h).any(|y| (0..=1280 - 2 * w).any(|x| at(x, y)));
    assert!(
        shown,
        "the first differing render's OLD image is not in the screenshot"
    );
}
