//! `assao fit` end to end at a tiny size and budget: the calibrated presets load back, the
//! report names the split, the search never ends worse than it started, the outputs are
//! byte-identical from run to run, and bad options are refused naming the option.

mod common;

use assao_model::Preset;
use common::{assao, fails, ok};
use std::path::Path;

/// A fit small enough for a debug build: two presets (one with detail AO, one without), two
/// fit scenes and one held out, 48x27, 16 rays, 10 evaluations.
fn fit(out: &Path, cache: &Path) -> String {
    ok(&assao(&[
        "fit",
        "--presets",
        "low,high",
        "--fit-scenes",
        "room_corner,stairs",
        "--holdout-scenes",
        "ball_on_floor",
        "--size",
        "48x27",
        "--border",
        "4",
        "--rays",
        "16",
        "--taps",
        "16",
        "--evaluations",
        "10",
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ]))
}

/// The numbers of the report's row that starts with `| **{label}** |` in the section of
/// `section` (empty cells skipped).
fn row(report: &str, label: &str, section: &str) -> Vec<f64> {
    let start = report
        .find(&format!("## {section}\n"))
        .unwrap_or_else(|| panic!("no section {section}:\n{report}"));
    let line = report[start..]
        .lines()
        .find(|l| l.starts_with(&format!("| **{label}** |")))
        .unwrap_or_else(|| panic!("no row {label} in {section}:\n{report}"));
    line.split('|')
        .filter_map(|c| c.trim().trim_matches('*').parse::<f64>().ok())
        .collect()
}

#[test]
fn fit_writes_presets_that_load_back_and_a_report_of_the_split() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, cache) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("cache"),
    );
    fit(&a, &cache);
    for name in ["low", "high"] {
        let path = a.join(format!("{name}.ron"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("// "), "a header comment: {text}");
        assert!(text.contains("assao fit"), "{text}");
        assert!(text.contains("fade"), "the fade is explained: {text}");
        let parsed = Preset::parse(name, &path.display().to_string(), &text).unwrap();
        let shipped = Preset::builtin_named(name).unwrap();
        assert_eq!(parsed.quality, shipped.quality);
        assert_eq!(parsed.features, shipped.features);
        assert_eq!(parsed.radius_multiplier, shipped.radius_multiplier);
        assert_eq!(parsed.settings.fade_out_to, shipped.settings.fade_out_to);
        // And the CLI takes it as a preset file.
        let png = tmp.path().join(format!("{name}.png"));
        ok(&assao(&[
            "render",
            "--cpu",
            "--scene",
            "pillars",
            "--size",
            "32x18",
            "--preset",
            path.to_str().unwrap(),
            "--out",
            png.to_str().unwrap(),
        ]));
    }
    let report = std::fs::read_to_string(a.join("fit.md")).unwrap();
    assert!(
        report.contains("Fit scenes: room_corner, stairs."),
        "{report}"
    );
    assert!(report.contains("ball_on_floor."), "{report}");
    for (scene, role) in [
        ("room_corner", "fit"),
        ("stairs", "fit"),
        ("ball_on_floor", "held out"),
    ] {
        assert!(
            report.contains(&format!("| {scene} | {role} |")),
            "{scene}: {report}"
        );
    }
    for preset in ["low", "high"] {
        // Truth occlusion, then interior shipped, comparable, fitted, ...
        let fit_mean = row(&report, "fit mean", preset);
        let (shipped, comparable, fitted) = (fit_mean[1], fit_mean[2], fit_mean[3]);
        assert!(
            fitted <= shipped.min(comparable),
            "{preset}: fitted {fitted} vs shipped {shipped}, comparable {comparable}"
        );
    }
    assert!(report.contains("## Against the target"), "{report}");

    // A second run (truth from the cache, another directory) writes the same bytes, and no
    // output names a path of this machine.
    fit(&b, &cache);
    let tmp_text = tmp.path().to_string_lossy().into_owned();
    for file in ["low.ron", "high.ron", "fit.md"] {
        let (x, y) = (
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
        );
        assert!(x == y, "{file} differs between two runs");
        assert!(
            !String::from_utf8_lossy(&x).contains(&tmp_text),
            "{file} names a path"
        );
    }
    let cached: Vec<_> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        !cached.is_empty() && cached.iter().all(|n| n.starts_with("truth-")),
        "{cached:?}"
    );
}

#[test]
fn bad_options_are_refused_naming_the_option() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let cache = tmp.path().join("cache");
    // `extra`, and small values of the options it does not give.
    let run = |extra: &[&str]| {
        let mut args = vec!["fit", "--out", out.to_str().unwrap()];
        args.extend_from_slice(&["--cache", cache.to_str().unwrap()]);
        args.extend_from_slice(extra);
        for (option, value) in [
            ("--size", "48x27"),
            ("--border", "4"),
            ("--rays", "4"),
            ("--evaluations", "1"),
        ] {
            if !extra.contains(&option) {
                args.extend_from_slice(&[option, value]);
            }
        }
        assao(&args)
    };
    fails(&run(&["--size", "0x27"]), "--size 0x27");
    fails(&run(&["--size", "big"]), "expected WxH");
    fails(&run(&["--evaluations", "0"]), "--evaluations");
    fails(&run(&["--evaluations", "0"]), "1..=100000");
    fails(&run(&["--border", "14"]), "--border 14");
    fails(&run(&["--presets", "ultra"]), "--presets ultra");
    fails(&run(&["--presets", "high,high"]), "named twice");
    fails(&run(&["--fit-scenes", "nowhere"]), "--fit-scenes nowhere");
    fails(
        &run(&["--fit-scenes", "stairs", "--holdout-scenes", "stairs"]),
        "--holdout-scenes stairs: also a fit scene",
    );
    fails(&run(&["--holdout-scenes", ""]), "--holdout-scenes");
    // Nothing was written for any of them.
    assert!(!out.exists());
}
