//! `assao bench-compare`: two bench.csv files matched by configuration, speed-ups and errors
//! side by side; older files without a `depth` column read as f32; bad files are errors that
//! name the file and line.

mod common;

use common::{assao, fails, ok};
use std::path::Path;
use std::process::Output;

fn compare(before: &Path, after: &Path, out: &Path) -> Output {
    assao(&[
        "bench-compare",
        "--before",
        before.to_str().unwrap(),
        "--after",
        after.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

const HEADER: &str = "preset,normals,depth,blur_passes,blur_runs,adaptive_limit,width,height,gpu_ms_median,ratio_to_bound,passes,rmse_vs_truth,rmse_vs_converged";

#[test]
fn a_bound_the_bench_did_not_trust_is_not_shown_as_a_ratio() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("bench.csv");
    std::fs::write(
        &csv,
        "preset,normals,depth,blur_passes,blur_runs,adaptive_limit,width,height,gpu_ms_median,ratio_to_bound,bound_not_trusted,passes,rmse_vs_truth,rmse_vs_converged\n\
         high,supplied,f32,2,2,,3840,2160,0.4500,,measured at 0.25x its bound: faster than the fetch rates measured in this run allow (a limit measured low),generate=0.3500,0.12000,0.01000\n\
         low,supplied,f32,2,1,,3840,2160,0.4000,1.30,,generate=0.2000,0.13000,0.02000\n",
    )
    .unwrap();
    let out = tmp.path().join("compare.md");
    ok(&compare(&csv, &csv, &out));
    let md = std::fs::read_to_string(&out).unwrap();
    assert!(
        md.contains("| high | supplied | f32 | 2 (2) | — | 3840x2160 | 0.4500 | 0.4500 | 1.00× | bound not trusted |"),
        "{md}"
    );
    assert!(
        md.contains(
            "| low | supplied | f32 | 2 (1) | — | 3840x2160 | 0.4000 | 0.4000 | 1.00× | 1.30 |"
        ),
        "{md}"
    );
}

#[test]
fn matches_rows_and_reports_speed_up_and_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let before = tmp.path().join("before.csv");
    let after = tmp.path().join("after.csv");
    // The older format: no depth column.
    std::fs::write(
        &before,
        "# adapter: A\npreset,normals,blur_passes,blur_runs,adaptive_limit,width,height,gpu_ms_median,passes,rmse_vs_truth,rmse_vs_converged\n\
         high,supplied,2,2,,3840,2160,0.9000,generate=0.6000 blur-smart=0.2000,0.12000,0.01000\n\
         low,supplied,2,1,,3840,2160,0.4000,generate=0.2000,0.13000,0.02000\n",
    )
    .unwrap();
    std::fs::write(
        &after,
        format!(
            "# adapter: B\n{HEADER}\n\
             high,supplied,f32,2,2,,3840,2160,0.4500,1.50,generate=0.3500 blur-smart-pair=0.0500,0.12000,0.01000\n\
             high,supplied,f16,2,2,,3840,2160,0.3000,1.20,generate=0.2000,0.12100,0.01100\n"
        ),
    )
    .unwrap();
    let out = tmp.path().join("compare.md");
    ok(&compare(&before, &after, &out));
    let md = std::fs::read_to_string(&out).unwrap();
    assert!(
        md.contains("- adapter: A") && md.contains("- adapter: B"),
        "{md}"
    );
    assert!(
        md.contains("| high | supplied | f32 | 2 (2) | — | 3840x2160 | 0.9000 | 0.4500 | 2.00× | 1.50 | — → — | 0.12000 → 0.12000 |"),
        "{md}"
    );
    // Only in one file: shown with a dash on the other side.
    assert!(
        md.contains("| high | supplied | f16 | 2 (2) | — | 3840x2160 | — | 0.3000 | — |"),
        "{md}"
    );
    assert!(
        md.contains("| low | supplied | f32 | 2 (1) | — | 3840x2160 | 0.4000 | — | — |"),
        "{md}"
    );
    // Per pass: both files' passes, a dash where one lacks it.
    assert!(md.contains("| generate | 0.6000 | 0.3500 |"), "{md}");
    assert!(md.contains("| blur-smart | 0.2000 | — |"), "{md}");
    assert!(md.contains("| blur-smart-pair | — | 0.0500 |"), "{md}");
    assert!(!std::fs::read_dir(tmp.path()).unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with(".partial")));
}

#[test]
fn bad_files_name_the_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let good = tmp.path().join("good.csv");
    std::fs::write(
        &good,
        format!("{HEADER}\nhigh,supplied,f32,2,2,,64,64,0.1,1.0,,0.1,0.1\n"),
    )
    .unwrap();
    let short = tmp.path().join("short.csv");
    std::fs::write(&short, format!("{HEADER}\nhigh,supplied,f32\n")).unwrap();
    let nan = tmp.path().join("nan.csv");
    std::fs::write(
        &nan,
        format!("{HEADER}\nhigh,supplied,f32,2,2,,64,64,fast,1.0,,0.1,0.1\n"),
    )
    .unwrap();
    let out = tmp.path().join("out.md");
    let run = |before: &Path| compare(before, &good, &out);
    fails(&run(&short), "short.csv:2: 3 fields, the header has 13");
    fails(
        &run(&nan),
        "nan.csv:2: configuration high,supplied,f32,2,2,,64,64, field `gpu_ms_median`: `fast` is not a number",
    );
    fails(&run(&tmp.path().join("missing.csv")), "missing.csv");
    // Numbers no bench writes, a repeated column name, quoted fields and a `|` (which would
    // break the report's table).
    let bad = |name: &str, text: String| {
        let path = tmp.path().join(name);
        std::fs::write(&path, text).unwrap();
        run(&path)
    };
    for v in ["NaN", "inf", "1e309", "-0.5"] {
        fails(
            &bad(
                "odd.csv",
                format!("{HEADER}\nhigh,supplied,f32,2,2,,64,64,{v},1.0,,0.1,0.1\n"),
            ),
            &format!("field `gpu_ms_median`: `{v}` is not a finite number ≥ 0"),
        );
    }
    fails(
        &bad("twice.csv", HEADER.replace(",passes,", ",preset,") + "\n"),
        "twice.csv:1: column 11 repeats the name `preset`",
    );
    fails(
        &bad(
            "quoted.csv",
            format!("{HEADER}\n\"high\",supplied,f32,2,2,,64,64,0.1,1.0,,0.1,0.1\n"),
        ),
        "quoted.csv:2: `\"high\"`: a bench.csv field holds no quotes or `|`",
    );
    fails(
        &bad(
            "bar.csv",
            format!("{HEADER}\nhi|gh,supplied,f32,2,2,,64,64,0.1,1.0,,0.1,0.1\n"),
        ),
        "bar.csv:2: `hi|gh`",
    );
    // A byte-order mark before the comment line is skipped.
    let bom = tmp.path().join("bom.csv");
    std::fs::write(
        &bom,
        format!("\u{feff}# adapter: A\n{HEADER}\nhigh,supplied,f32,2,2,,64,64,0.1,1.0,,0.1,0.1\n"),
    )
    .unwrap();
    common::ok(&compare(&bom, &good, &tmp.path().join("bom.md")));
    assert!(!out.exists(), "no output after an error");
}
