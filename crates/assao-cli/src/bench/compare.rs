//! `assao bench-compare`: two `bench.csv` files (e.g. before and after an optimisation, from the
//! same GPU) side by side: per configuration the GPU time of each, the speed-up and both errors;
//! per pass the times at each preset's defaults. Rows are matched on the configuration columns;
//! a CSV without a `depth` column (older benches) is read as f32 depths.

use anyhow::{bail, Context as _, Result};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// The earlier bench.csv.
    #[arg(long)]
    pub before: PathBuf,
    /// The later bench.csv.
    #[arg(long)]
    pub after: PathBuf,
    /// The Markdown file to write.
    #[arg(long, default_value = "bench-compare.md")]
    pub out: PathBuf,
}

/// The columns that identify a configuration, in the order they are shown.
const KEY: [&str; 8] = [
    "preset",
    "normals",
    "depth",
    "blur_passes",
    "blur_runs",
    "adaptive_limit",
    "width",
    "height",
];

/// One bench.csv: its `#` header lines and its rows by configuration.
struct Table {
    path: PathBuf,
    comments: Vec<String>,
    rows: BTreeMap<Vec<String>, BTreeMap<String, String>>,
    /// Each configuration's line in the file, for errors.
    lines: BTreeMap<Vec<String>, usize>,
    /// Configurations in file order.
    order: Vec<Vec<String>>,
}

impl Table {
    fn read(path: &Path) -> Result<Table> {
        let text = assao_compiler::files::read_text_file(path)
            .with_context(|| format!("reading {}", path.display()))?;
        let mut comments = Vec::new();
        let mut header: Option<Vec<String>> = None;
        let mut rows = BTreeMap::new();
        let mut lines = BTreeMap::new();
        let mut order = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line_no = n + 1;
            if let Some(c) = line.strip_prefix('#') {
                comments.push(c.trim().to_owned());
                continue;
            }
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<String> = line.split(',').map(str::to_owned).collect();
            // No field a bench writes, header or value, has quotes (CSV quoting is not read
            // here) or a `|` (it would break the report's tables).
            if let Some(c) = cells.iter().find(|c| c.contains('"') || c.contains('|')) {
                bail!(
                    "{}:{line_no}: `{c}`: a bench.csv field holds no quotes or `|`",
                    path.display()
                );
            }
            let Some(names) = &header else {
                for required in KEY
                    .iter()
                    .filter(|k| **k != "depth")
                    .chain(&["gpu_ms_median"])
                {
                    if !cells.iter().any(|c| c == required) {
                        bail!(
                            "{}:{line_no}: the header has no `{required}` column (not a bench.csv?)",
                            path.display()
                        );
                    }
                }
                if let Some((i, name)) = cells
                    .iter()
                    .enumerate()
                    .find(|(i, c)| cells[..*i].contains(c))
                {
                    bail!(
                        "{}:{line_no}: column {} repeats the name `{name}`",
                        path.display(),
                        i + 1
                    );
                }
                header = Some(cells);
                continue;
            };
            if cells.len() != names.len() {
                bail!(
                    "{}:{line_no}: {} fields, the header has {}",
                    path.display(),
                    cells.len(),
                    names.len()
                );
            }
            let row: BTreeMap<String, String> = names.iter().cloned().zip(cells).collect();
            let key: Vec<String> = KEY
                .iter()
                .map(|k| match (row.get(*k), *k) {
                    (Some(v), _) => v.clone(),
                    (None, "depth") => "f32".to_owned(),
                    (None, _) => unreachable!("checked in the header"),
                })
                .collect();
            if rows.insert(key.clone(), row).is_some() {
                bail!(
                    "{}:{line_no}: a second row for configuration {}",
                    path.display(),
                    key.join(",")
                );
            }
            lines.insert(key.clone(), line_no);
            order.push(key);
        }
        if header.is_none() {
            bail!("{}: no header line (not a bench.csv?)", path.display());
        }
        Ok(Table {
            path: path.to_owned(),
            comments,
            rows,
            lines,
            order,
        })
    }

    /// `file:line: configuration ...` of a row, for its errors.
    fn at(&self, key: &[String]) -> String {
        let line = self
            .lines
            .get(key)
            .map_or(String::new(), |l| format!(":{l}"));
        format!(
            "{}{line}: configuration {}",
            self.path.display(),
            key.join(",")
        )
    }

    /// A numeric field of a row, or `None` if empty or absent.
    fn number(&self, key: &[String], field: &str) -> Result<Option<f64>> {
        let Some(v) = self.rows.get(key).and_then(|r| r.get(field)) else {
            return Ok(None);
        };
        if v.is_empty() {
            return Ok(None);
        }
        let x: f64 = v
            .parse()
            .with_context(|| format!("{}, field `{field}`: `{v}` is not a number", self.at(key)))?;
        // Every number a bench writes (times, errors, counts, ratios) is finite and not negative.
        if !(x.is_finite() && x >= 0.0) {
            bail!(
                "{}, field `{field}`: `{v}` is not a finite number ≥ 0 (a bench writes none)",
                self.at(key)
            );
        }
        Ok(Some(x))
    }

    /// The `ratio_to_bound` cell, or "bound not trusted" where the bench said so (files from
    /// before that column have only the ratio).
    fn against_bound(&self, key: &[String]) -> Result<String> {
        let untrusted = self
            .rows
            .get(key)
            .and_then(|r| r.get("bound_not_trusted"))
            .is_some_and(|v| !v.is_empty());
        Ok(if untrusted {
            "bound not trusted".to_owned()
        } else {
            fmt(self.number(key, "ratio_to_bound")?, 2)
        })
    }

    /// `pass=ms` pairs of the `passes` column.
    fn passes(&self, key: &[String]) -> Result<Vec<(String, f64)>> {
        let Some(v) = self.rows.get(key).and_then(|r| r.get("passes")) else {
            return Ok(Vec::new());
        };
        v.split_whitespace()
            .map(|item| {
                let (name, ms) = item.split_once('=').with_context(|| {
                    format!("{}, field `passes`: `{item}` is not pass=ms", self.at(key))
                })?;
                let ms: f64 = ms.parse().with_context(|| {
                    format!("{}, field `passes`: `{ms}` is not a number", self.at(key))
                })?;
                Ok((name.to_owned(), ms))
            })
            .collect()
    }
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".to_owned(), |v| format!("{v:.digits$}"))
}

fn ratio(before: Option<f64>, after: Option<f64>) -> String {
    match (before, after) {
        (Some(b), Some(a)) if a > 0.0 => format!("{:.2}×", b / a),
        _ => "—".to_owned(),
    }
}

/// The comparison as Markdown.
fn markdown(before: &Table, after: &Table) -> Result<String> {
    let mut out = String::new();
    let _ = writeln!(out, "# Bench: before and after\n");
    let _ = writeln!(
        out,
        "Generated by `assao bench-compare --before {} --after {}`.\n",
        before.path.display(),
        after.path.display()
    );
    for (name, t) in [("Before", before), ("After", after)] {
        let _ = writeln!(out, "{name} (`{}`):", t.path.display());
        for c in &t.comments {
            let _ = writeln!(out, "- {c}");
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(
        out,
        "Speed-up = before / after GPU time (median). Fetches per pixel: the cost model's texture \
         fetches of the whole frame per full-resolution pixel (each module's static count). \
         Errors are RMSE of the AO against the ray-traced visibility and the converged estimator \
         (lower is better).\n"
    );
    let _ = writeln!(out, "## Every configuration\n");
    let _ = writeln!(
        out,
        "| preset | normals | depth | blur (runs) | limit | size | before ms | after ms | speed-up | after × bound | fetches / px before → after | RMSE vs truth before → after | RMSE vs converged before → after |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    // After's order, then configurations only the earlier file has.
    let mut keys: Vec<&Vec<String>> = after.order.iter().collect();
    keys.extend(before.order.iter().filter(|k| !after.rows.contains_key(*k)));
    for key in keys {
        let b = before.number(key, "gpu_ms_median")?;
        let a = after.number(key, "gpu_ms_median")?;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} ({}) | {} | {} | {} | {} | {} | {} | {} → {} | {} → {} | {} → {} |",
            key[0],
            key[1],
            key[2],
            key[3],
            key[4],
            if key[5].is_empty() { "—" } else { &key[5] },
            if key[6].is_empty() {
                "—".to_owned()
            } else {
                format!("{}x{}", key[6], key[7])
            },
            fmt(b, 4),
            fmt(a, 4),
            ratio(b, a),
            after.against_bound(key)?,
            fmt(before.number(key, "fetches_per_px")?, 1),
            fmt(after.number(key, "fetches_per_px")?, 1),
            fmt(before.number(key, "rmse_vs_truth")?, 5),
            fmt(after.number(key, "rmse_vs_truth")?, 5),
            fmt(before.number(key, "rmse_vs_converged")?, 5),
            fmt(after.number(key, "rmse_vs_converged")?, 5),
        );
    }
    // Per pass at each preset's first row (the bench lists the defaults first).
    let _ = writeln!(out, "\n## Per pass, each preset's first configuration\n");
    let mut seen = Vec::new();
    for key in &after.order {
        let group = (
            key[0].clone(),
            key[1].clone(),
            key[2].clone(),
            key[6].clone(),
            key[7].clone(),
        );
        if seen.contains(&group) || !before.rows.contains_key(key) {
            continue;
        }
        seen.push(group);
        let (bp, ap) = (before.passes(key)?, after.passes(key)?);
        let _ = writeln!(
            out,
            "### {} {} {} {}x{} (blur {}): {} → {} ms\n",
            key[0],
            key[1],
            key[2],
            key[6],
            key[7],
            key[3],
            fmt(before.number(key, "gpu_ms_median")?, 4),
            fmt(after.number(key, "gpu_ms_median")?, 4)
        );
        let _ = writeln!(out, "| pass | before ms | after ms |");
        let _ = writeln!(out, "|---|---|---|");
        let mut names: Vec<&String> = bp.iter().map(|(n, _)| n).collect();
        names.extend(
            ap.iter()
                .map(|(n, _)| n)
                .filter(|n| !bp.iter().any(|(b, _)| b == *n)),
        );
        for name in names {
            let get = |v: &[(String, f64)]| v.iter().find(|(n, _)| n == name).map(|(_, ms)| *ms);
            let _ = writeln!(
                out,
                "| {name} | {} | {} |",
                fmt(get(&bp), 4),
                fmt(get(&ap), 4)
            );
        }
        let _ = writeln!(out);
    }
    Ok(out)
}

pub fn compare(args: CompareArgs) -> Result<()> {
    let before = Table::read(&args.before)?;
    let after = Table::read(&args.after)?;
    let text = markdown(&before, &after)?;
    crate::output::write_bytes(&args.out, text)?;
    println!("wrote {}", args.out.display());
    Ok(())
}
