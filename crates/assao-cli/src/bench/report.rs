//! bench.md, bench.csv and bench.svg.

use super::configs::normals_name;
use super::errors::Errors;
use super::limits::Limits;
use super::timing::Timing;
use super::trust::{bound, untrusted_list, Against, TRUSTED_RATIO};
use super::Config;
use anyhow::{Context as _, Result};
use assao_reference::metrics::Stats;
use assao_runtime::gpu::AdapterSummary;
use std::fmt::Write as _;
use std::path::Path;

pub struct Row {
    pub config: Config,
    pub timings: Vec<Timing>,
    pub errors: Errors,
}

pub struct Meta {
    pub adapter: AdapterSummary,
    pub command: String,
    pub frames: u32,
    pub warmup: u32,
    pub error_size: [u32; 2],
    pub rays: u32,
    pub taps: u32,
    pub border: u32,
    pub scenes: Vec<String>,
    pub model_bias: Vec<(String, bool, Stats)>,
    pub limits: Option<Limits>,
    pub seconds: f64,
}

/// Whether the row runs its preset's own settings (the per-pass profile and the defaults
/// table report these).
fn at_defaults(r: &&Row) -> bool {
    r.config.settings == r.config.preset.settings
}

/// The row's timing at `size`.
fn timing_at(r: &Row, size: [u32; 2]) -> Option<&Timing> {
    r.timings.iter().find(|t| t.size == size)
}

/// Per timed size: what the frames with timestamps around every pass took beyond those
/// timestamped at the ends only, over the configurations: "median µs (min to max µs)".
fn timestamp_cost(rows: &[Row]) -> Vec<([u32; 2], String)> {
    let sizes: Vec<[u32; 2]> = rows
        .first()
        .map(|r| r.timings.iter().map(|t| t.size).collect())
        .unwrap_or_default();
    sizes
        .into_iter()
        .filter_map(|size| {
            let mut added: Vec<f64> = rows
                .iter()
                .flat_map(|r| r.timings.iter().filter(|t| t.size == size))
                .map(|t| (t.total_every_pass.median_ms - t.total.median_ms) * 1e3)
                .filter(|v| v.is_finite())
                .collect();
            added.sort_by(f64::total_cmp);
            let median = *added.get(added.len() / 2)?;
            Some((
                size,
                format!(
                    "{median:.1} µs ({:.1} to {:.1} µs)",
                    added[0],
                    added[added.len() - 1]
                ),
            ))
        })
        .collect()
}

/// The effective blur iterations (spec §5.4 caps and floors the setting).
fn blur_runs(c: &Config) -> usize {
    c.preset
        .permutation(
            if c.supplied_normals {
                assao_model::NormalSource::Supplied
            } else {
                assao_model::NormalSource::Reconstructed
            },
            assao_model::DepthPrecision::F32,
        )
        .blur_schedule(c.settings.blur_pass_count)
        .count()
}

pub fn csv(meta: &Meta, rows: &[Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# adapter: {}; driver: {} {}; backend: {}; command: {}",
        meta.adapter.name,
        meta.adapter.driver,
        meta.adapter.driver_info,
        meta.adapter.backend,
        meta.command
    );
    if let Some(l) = &meta.limits {
        let _ = writeln!(out, "# limits: {l}");
    }
    let _ = writeln!(out, "{CONFIG_HEADER},{TIMING_HEADER},{ERROR_HEADER}");
    for r in rows {
        let c = &r.config;
        let config = format!(
            "{},{},{},{},{},{}",
            c.preset.name,
            normals_name(c.supplied_normals),
            c.depth,
            c.settings.blur_pass_count,
            blur_runs(c),
            c.adaptive_limit().unwrap_or_default(),
        );
        let e = &r.errors;
        let errors = format!(
            "{:.5},{:.5},{:.2},{:.5},{:.5},{:.2},{:.5},{:.5},{:.5},{:.5},{:.5}",
            e.vs_converged.rmse,
            e.vs_converged.max_abs,
            e.vs_converged.psnr_db,
            e.vs_truth.rmse,
            e.vs_truth.max_abs,
            e.vs_truth.psnr_db,
            e.vs_truth.mean_signed,
            e.border_vs_converged.rmse,
            e.border_vs_truth.rmse,
            e.border_vs_truth.max_abs,
            e.border_vs_truth.mean_signed,
        );
        // Errors only: the timing columns empty.
        let timings: Vec<String> = if r.timings.is_empty() {
            vec![",".repeat(TIMING_HEADER.matches(',').count())]
        } else {
            r.timings
                .iter()
                .map(|t| timing_columns(t, meta.limits.as_ref()))
                .collect()
        };
        for t in timings {
            let _ = writeln!(out, "{config},{t},{errors}");
        }
    }
    out
}

/// bench.csv's columns: the configuration, one timing (`timing_columns`), the errors.
const CONFIG_HEADER: &str = "preset,normals,depth,blur_passes,blur_runs,adaptive_limit";
const TIMING_HEADER: &str = "width,height,gpu_ms_median,gpu_ms_p10,gpu_ms_p90,gpu_ms_median_every_pass,frames,record_us_median,memory_bytes,passes,bound_ms,ratio_to_bound,bound_not_trusted,fetches_per_px,bytes_per_px,pass_bounds_ms";
const ERROR_HEADER: &str = "rmse_vs_converged,max_vs_converged,psnr_vs_converged,rmse_vs_truth,max_vs_truth,psnr_vs_truth,bias_vs_truth,border_rmse_vs_converged,border_rmse_vs_truth,border_max_vs_truth,border_bias_vs_truth";

/// One timing's CSV columns, `width` to `pass_bounds_ms` (`ratio_to_bound` empty and
/// `bound_not_trusted` the reason where the bound is not trusted).
fn timing_columns(t: &Timing, limits: Option<&Limits>) -> String {
    let passes: Vec<String> = t
        .passes
        .iter()
        .map(|(p, s)| format!("{}={:.4}", p.name(), s.median_ms))
        .collect();
    let px = t.size[0] as f64 * t.size[1] as f64;
    let (bound_ms, ratio, untrusted) = match bound(t, limits) {
        Some((ms, Against::Ratio(r))) => (ms, format!("{r:.2}"), String::new()),
        Some((ms, Against::NotTrusted(why))) => (ms, String::new(), why),
        None => (f64::NAN, String::new(), String::new()),
    };
    let (fetches, bytes, pass_bounds) =
        t.model
            .as_ref()
            .map_or((f64::NAN, f64::NAN, String::new()), |m| {
                (
                    m.fetches / px,
                    m.bytes / px,
                    m.passes
                        .iter()
                        .map(|(p, c)| format!("{}={:.4}", p.name(), c.bound_s * 1e3))
                        .collect::<Vec<_>>()
                        .join(" "),
                )
            });
    format!(
        "{},{},{:.4},{:.4},{:.4},{:.4},{},{:.1},{},{},{:.4},{},{},{:.1},{:.1},{}",
        t.size[0],
        t.size[1],
        t.total.median_ms,
        t.total.p10_ms,
        t.total.p90_ms,
        t.total_every_pass.median_ms,
        t.frames,
        t.record_us,
        t.memory_bytes,
        passes.join(" "),
        bound_ms,
        ratio,
        untrusted,
        fetches,
        bytes,
        pass_bounds,
    )
}

pub fn markdown(meta: &Meta, rows: &[Row]) -> String {
    let mut out = String::new();
    let a = &meta.adapter;
    let _ = writeln!(out, "# ASSAO speed against error\n");
    let _ = writeln!(
        out,
        "- Adapter: **{}** ({}), driver {} {}, backend {}",
        a.name, a.device_type, a.driver, a.driver_info, a.backend
    );
    let _ = writeln!(out, "- Command: `{}`", meta.command);
    if rows.first().is_some_and(|r| r.timings.is_empty()) {
        let _ = writeln!(
            out,
            "- **Errors only** (`--errors-only`): no GPU timing in this report."
        );
    } else {
        let _ = writeln!(
            out,
            "- GPU time: timestamp queries at the start of the first pass and the end of the last; median (p10–p90) of {} frames per scene after {} warm-up frames, pooled over the scenes {}. Each frame is its own submission. The per-pass times come from as many other frames with timestamps around every pass. Settings: each preset's defaults (spec §2.1) except the blur passes, adaptive limit and normal source shown.",
            meta.frames,
            meta.warmup,
            meta.scenes.join(", ")
        );
        for (size, added) in timestamp_cost(rows) {
            let _ = writeln!(
                out,
                "- Timing every pass (each step its own compute pass with a timestamp at both ends; those frames run after the frame-end ones) adds {} to a frame at {}x{} (median, range over the configurations; the totals here are without it).",
                added, size[0], size[1]
            );
        }
    }
    let _ = writeln!(
        out,
        "- Errors at {}x{} on the same scenes, sky excluded, pooled over the interior (pixels at least {} px from every edge; every error column not marked border) and, apart, over the border band (the rest): the border is where a kernel leaves the screen. Errors against the converged estimator ({} taps, full resolution, no blur, f32) = sampling error, and against ray-traced radius-limited visibility ({} stratified rays per pixel) = model bias + sampling error. Both with the settings that make the second comparable: effective strength 1, power 1, clamp 1, no fade (ground-truth.md).",
        meta.error_size[0], meta.error_size[1], meta.border, meta.taps, meta.rays
    );
    let _ = writeln!(
        out,
        "- {} configurations measured; run time {:.0} s.\n",
        rows.len(),
        meta.seconds
    );
    let _ = writeln!(out, "![GPU time against error](bench.svg)\n");
    if let Some(l) = &meta.limits {
        let _ = writeln!(out, "## Limits of this GPU (measured in this run)\n");
        let _ = writeln!(
            out,
            "Point-sampled fetches from a {}x{}x4 2D array, 32 per invocation at the effect's sample-disk offsets scaled to {:.0} texels and rotated per 4x4 pattern and slice (last column: rotated per workgroup instead, the most cache-friendly footprint: an upper bound for layouts that give a wave one rotation); stores: into a storage texture of the same size, nothing else, the faster of one texel per invocation and four (one per layer); bandwidth from a copy of {} MiB between two storage buffers (read + write). The GPU first ran the fetch test for {:.1} s; then each test ran in rounds of {} dispatches (a round's result is their median) until two consecutive rounds agreed within {:.0} % (at most {} rounds): the value is the faster of those two, with the number of rounds and the two rounds' spread. A time below {TRUSTED_RATIO}× its bound beats the limits it was computed from, so its ratio is shown as \"bound not trusted\", with the reason below the table.\n",
            l.fetch_size[0],
            l.fetch_size[1],
            l.fetch_radius,
            l.copy_bytes >> 20,
            l.settle_seconds,
            l.runs,
            100.0 * super::limits::AGREEMENT,
            super::limits::MAX_ROUNDS,
        );
        let _ = writeln!(
            out,
            "| limit | measured (rounds, spread) | with one rotation per workgroup |\n|---|---|---|"
        );
        for r in &l.fetch_rates {
            let _ = writeln!(
                out,
                "| {} fetches | {} | {} |",
                r.format.name(),
                r.per_pixel.describe("G/s", 1e-9),
                r.uniform_rotation.describe("G/s", 1e-9)
            );
        }
        for (format, rate) in &l.store_rates {
            let _ = writeln!(
                out,
                "| {} stores | {} | |",
                format.name(),
                rate.describe("G/s", 1e-9)
            );
        }
        let _ = writeln!(
            out,
            "| memory bandwidth | {} | |\n",
            l.bandwidth.describe("GB/s", 1e-9)
        );
        let _ = writeln!(
            out,
            "The cost model: per pass, the texture fetches (each module's static count per invocation, from its naga IR: a texel that takes every data-dependent branch, and the workgroup's mean where invocations share a tile's loads by their index; times the texels it computes; in the generate passes the mean over the scenes' texels instead, a sky texel loading only its depth and an adaptive texel only the extra taps its importance map and the load counter of the timed frames gave it), the storage-texture texels it writes and the bytes it must move (each texture it reads once, each texel it writes once); its lower bound is the largest of fetches / fetch rate (by format), stores / store rate (by format) and bytes / bandwidth, summed over the passes. The ratio is measured median / bound: 1 would be a pass running at the machine's measured limit.\n"
        );
    }
    let _ = writeln!(
        out,
        "## Model bias of the estimator (converged vs ray-traced)\n"
    );
    let _ = writeln!(
        out,
        "| preset | normals | RMSE | max | mean (ASSAO − truth) |\n|---|---|---|---|---|"
    );
    for (name, supplied, s) in &meta.model_bias {
        let _ = writeln!(
            out,
            "| {name} | {} | {:.4} | {:.3} | {:+.4} |",
            normals_name(*supplied),
            s.rmse,
            s.max_abs,
            s.mean_signed
        );
    }
    let sizes: Vec<[u32; 2]> = rows
        .first()
        .map(|r| r.timings.iter().map(|t| t.size).collect())
        .unwrap_or_default();
    if !sizes.is_empty() {
        defaults_table(&mut out, rows, &sizes, meta.limits.as_ref());
    }
    border_table(&mut out, meta, rows);
    let _ = writeln!(out, "\n## Every configuration\n");
    let mut header = String::from("| preset | normals | depth | blur (runs) | limit |");
    let mut rule = String::from("|---|---|---|---|---|");
    for s in &sizes {
        let _ = write!(header, " GPU ms {}x{} |", s[0], s[1]);
        rule.push_str("---|");
    }
    for s in &sizes {
        let _ = write!(header, " bound ms (× bound) {}x{} |", s[0], s[1]);
        rule.push_str("---|");
    }
    header.push_str(" record µs | memory MiB | RMSE vs converged | RMSE vs truth | max vs truth | border: RMSE vs converged | border: RMSE vs truth |");
    rule.push_str("---|---|---|---|---|---|---|");
    let _ = writeln!(out, "{header}\n{rule}");
    let mut untrusted = Vec::new();
    for r in rows {
        let c = &r.config;
        let mut line = format!(
            "| {} | {} | {} | {} ({}) | {} |",
            c.preset.name,
            normals_name(c.supplied_normals),
            c.depth,
            c.settings.blur_pass_count,
            blur_runs(c),
            c.adaptive_limit().as_deref().unwrap_or("–")
        );
        for t in &r.timings {
            let _ = write!(
                line,
                " {:.3} ({:.3}–{:.3}) |",
                t.total.median_ms, t.total.p10_ms, t.total.p90_ms
            );
        }
        for t in &r.timings {
            match bound(t, meta.limits.as_ref()) {
                Some((ms, against)) => {
                    let _ = write!(line, " {ms:.3} ({}) |", against.cell(1));
                    if let Some(why) = against.reason() {
                        untrusted.push((
                            format!("{} {}x{}", r.config.name(), t.size[0], t.size[1]),
                            why.to_owned(),
                        ));
                    }
                }
                None => line.push_str(" – |"),
            }
        }
        let last = r.timings.last();
        let _ = write!(
            line,
            " {} | {} | {:.4} | {:.4} | {:.3} | {:.4} | {:.4} |",
            last.map_or("–".into(), |t| format!("{:.1}", t.record_us)),
            last.map_or("–".into(), |t| format!(
                "{:.1}",
                t.memory_bytes as f64 / 1048576.0
            )),
            r.errors.vs_converged.rmse,
            r.errors.vs_truth.rmse,
            r.errors.vs_truth.max_abs,
            r.errors.border_vs_converged.rmse,
            r.errors.border_vs_truth.rmse,
        );
        let _ = writeln!(out, "{line}");
    }
    untrusted_list(&mut out, &untrusted);
    let _ = writeln!(
        out,
        "\n## Per pass at the defaults: measured and modelled\n"
    );
    for r in rows.iter().filter(at_defaults) {
        for t in &r.timings {
            let px = t.size[0] as f64 * t.size[1] as f64;
            let _ = writeln!(
                out,
                "### {} {} {} {}x{}: {:.3} ms ({:.3} ms when every pass is timed)\n",
                r.config.preset.name,
                normals_name(r.config.supplied_normals),
                r.config.depth,
                t.size[0],
                t.size[1],
                t.total.median_ms,
                t.total_every_pass.median_ms
            );
            if let Some(m) = &t.model {
                let taps = m.mix.extra_taps.map_or(String::new(), |e| {
                    format!(
                        "; a non-sky texel of the adaptive generate evaluated {e:.2} of its {} extra taps on average",
                        assao_model::kernel::ADAPTIVE_EXTRA_TAPS
                    )
                });
                let _ = writeln!(
                    out,
                    "Modelled with the scenes' texels: {:.1} % not sky{taps}.\n",
                    100.0 * m.mix.non_sky
                );
            }
            let _ = writeln!(
                out,
                "| pass | GPU ms (median) | fetches / px | stores / px | bytes / px | fetch bound ms | store bound ms | byte bound ms | bound ms | × bound |\n|---|---|---|---|---|---|---|---|---|---|"
            );
            let mut untrusted = Vec::new();
            for (pass, spread) in &t.passes {
                let c = t
                    .model
                    .as_ref()
                    .and_then(|m| m.passes.iter().find(|(p, _)| p == pass))
                    .map(|(_, c)| *c);
                match c {
                    Some(c) => {
                        let against = Against::new(
                            spread.median_ms,
                            c.bound_s * 1e3,
                            c.limited_by(),
                            meta.limits.as_ref(),
                        );
                        let _ = writeln!(
                            out,
                            "| {} | {:.4} | {:.1} | {:.2} | {:.1} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
                            pass.name(),
                            spread.median_ms,
                            c.fetches / px,
                            c.stores / px,
                            c.bytes / px,
                            c.fetch_s * 1e3,
                            c.store_s * 1e3,
                            c.bytes_s * 1e3,
                            c.bound_s * 1e3,
                            against.cell(1)
                        );
                        if let Some(why) = against.reason() {
                            untrusted.push((pass.name().to_owned(), why.to_owned()));
                        }
                    }
                    None => {
                        let _ = writeln!(
                            out,
                            "| {} | {:.4} | – | – | – | – | – | – | – | – |",
                            pass.name(),
                            spread.median_ms
                        );
                    }
                }
            }
            untrusted_list(&mut out, &untrusted);
            let _ = writeln!(out);
        }
    }
    out
}

/// "The image border": at each preset's defaults (f32), the error against visibility in the
/// interior and in the border band, with the band's mean signed error (negative: darker than
/// visibility, occluders invented beyond the edge) and the time at the largest size: how the
/// border handling variants compare with the original's clamp.
fn border_table(out: &mut String, meta: &Meta, rows: &[Row]) {
    let _ = writeln!(out, "\n## The image border\n");
    let _ = writeln!(
        out,
        "RMSE against ray-traced visibility at each preset's defaults (f32), in the interior and in the {} px border band, where taps leave the screen; the band's mean signed error (negative: darker than visibility); the GPU time at the largest timed size.\n",
        meta.border
    );
    let _ = writeln!(
        out,
        "| preset | normals | interior RMSE | border RMSE | border mean signed | border RMSE vs converged | GPU ms |\n|---|---|---|---|---|---|---|"
    );
    for r in rows
        .iter()
        .filter(at_defaults)
        .filter(|r| r.config.depth == assao_runtime::DepthPrecision::F32)
    {
        let e = &r.errors;
        let ms = r
            .timings
            .iter()
            .max_by_key(|t| t.size[0] as u64 * t.size[1] as u64)
            .map_or("–".into(), |t| format!("{:.3}", t.total.median_ms));
        let _ = writeln!(
            out,
            "| {} | {} | {:.4} | {:.4} | {:+.4} | {:.4} | {ms} |",
            r.config.preset.name,
            normals_name(r.config.supplied_normals),
            e.vs_truth.rmse,
            e.border_vs_truth.rmse,
            e.border_vs_truth.mean_signed,
            e.border_vs_converged.rmse,
        );
    }
}

/// "At each preset's defaults": the f32 rows at the preset's own settings, with the f16 row
/// of the same preset and normal source in brackets, the ratio to the bound, the smallest
/// size's time as a share of the largest's and the recording time: the summary a
/// performance table quotes.
fn defaults_table(out: &mut String, rows: &[Row], sizes: &[[u32; 2]], limits: Option<&Limits>) {
    let (first, last) = (sizes[0], sizes[sizes.len() - 1]);
    let _ = writeln!(out, "\n## At each preset's defaults\n");
    let _ = writeln!(
        out,
        "GPU ms median with f32 depth storage (f16 in brackets), the f32 time as a multiple of its lower bound, the {}x{} time as a share of the {}x{} one, and the CPU time to record a frame (at {}x{}).\n",
        first[0], first[1], last[0], last[1], last[0], last[1]
    );
    let mut header = String::from("| preset | normals |");
    let mut rule = String::from("|---|---|");
    for s in sizes {
        let _ = write!(header, " GPU ms {}x{} |", s[0], s[1]);
        rule.push_str("---|");
    }
    for s in sizes {
        let _ = write!(header, " × bound {}x{} |", s[0], s[1]);
        rule.push_str("---|");
    }
    let _ = writeln!(
        out,
        "{header} {}x{} / {}x{} | record µs |\n{rule}---|---|",
        first[0], first[1], last[0], last[1]
    );
    let mut untrusted = Vec::new();
    for r in rows
        .iter()
        .filter(at_defaults)
        .filter(|r| r.config.depth == assao_runtime::DepthPrecision::F32)
    {
        let c = &r.config;
        let f16 = rows.iter().filter(at_defaults).find(|o| {
            o.config.depth == assao_runtime::DepthPrecision::F16
                && o.config.preset.name == c.preset.name
                && o.config.supplied_normals == c.supplied_normals
        });
        let at = |row: &Row, size| timing_at(row, size).map(|t| t.total.median_ms);
        let mut line = format!(
            "| {} | {} |",
            c.preset.name,
            normals_name(c.supplied_normals)
        );
        for &size in sizes {
            let ms = at(r, size).map_or("–".into(), |ms| format!("{ms:.3}"));
            match f16.and_then(|o| at(o, size)) {
                Some(h) => {
                    let _ = write!(line, " {ms} ({h:.3}) |");
                }
                None => {
                    let _ = write!(line, " {ms} |");
                }
            }
        }
        for &size in sizes {
            match timing_at(r, size).and_then(|t| bound(t, limits)) {
                Some((_, against)) => {
                    let _ = write!(line, " {} |", against.cell(2));
                    if let Some(why) = against.reason() {
                        untrusted.push((
                            format!(
                                "{} {} {}x{}",
                                c.preset.name,
                                normals_name(c.supplied_normals),
                                size[0],
                                size[1]
                            ),
                            why.to_owned(),
                        ));
                    }
                }
                None => line.push_str(" – |"),
            }
        }
        let share = match (at(r, first), at(r, last)) {
            (Some(a), Some(b)) if b > 0.0 => format!("{:.0} %", 100.0 * a / b),
            _ => "–".into(),
        };
        let record = timing_at(r, last).map_or("–".into(), |t| format!("{:.1}", t.record_us));
        let _ = writeln!(out, "{line} {share} | {record} |");
    }
    untrusted_list(out, &untrusted);
}

pub fn write(dir: &Path, meta: &Meta, rows: &[Row]) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let files = [
        ("bench.md", markdown(meta, rows)),
        ("bench.csv", csv(meta, rows)),
        ("bench.svg", super::plot::svg(meta, rows)),
    ];
    for (name, text) in files {
        crate::output::write_bytes(&dir.join(name), text)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::timing::Spread;
    use super::*;
    use assao_runtime::Pass;

    #[test]
    fn a_timing_fills_exactly_the_timing_header_columns() {
        let timing = Timing {
            size: [64, 32],
            total: Spread::default(),
            total_every_pass: Spread::default(),
            passes: vec![
                (Pass::Generate, Spread::default()),
                (Pass::ApplySmart, Spread::default()),
            ],
            record_us: 1.0,
            memory_bytes: 2,
            frames: 3,
            model: None,
        };
        assert_eq!(
            timing_columns(&timing, None).matches(',').count(),
            TIMING_HEADER.matches(',').count()
        );
    }

    #[test]
    fn the_defaults_table_pairs_each_f32_row_with_its_f16_row() {
        let stats = Stats {
            rmse: 0.0,
            max_abs: 0.0,
            psnr_db: 0.0,
            mean_signed: 0.0,
            pixels: 0,
            nan_excluded: 0,
        };
        let sizes = [[64, 32], [128, 64]];
        // f32 takes 1 ms at the small size and 3 at the large one, f16 half of that.
        let rows: Vec<Row> = super::super::configs::all(true, true)
            .into_iter()
            .map(|config| {
                let scale = match config.depth {
                    assao_runtime::DepthPrecision::F16 => 0.5,
                    _ => 1.0,
                };
                let timings = sizes
                    .iter()
                    .map(|&size| Timing {
                        size,
                        total: Spread {
                            median_ms: scale * if size == sizes[0] { 1.0 } else { 3.0 },
                            ..Spread::default()
                        },
                        total_every_pass: Spread::default(),
                        passes: Vec::new(),
                        record_us: 7.0,
                        memory_bytes: 0,
                        frames: 1,
                        model: None,
                    })
                    .collect();
                Row {
                    config,
                    timings,
                    errors: Errors {
                        vs_converged: stats,
                        vs_truth: stats,
                        border_vs_converged: stats,
                        border_vs_truth: stats,
                    },
                }
            })
            .collect();
        let mut out = String::new();
        defaults_table(&mut out, &rows, &sizes, None);
        let lines: Vec<&str> = out.lines().filter(|l| l.starts_with("| ")).collect();
        // The header and one line per preset or variant and normal source.
        let variants = super::super::configs::VARIANTS.len();
        assert_eq!(lines.len(), 1 + 5 * 2 * (1 + variants), "{out}");
        assert_eq!(
            lines[1],
            "| lowest | supplied | 1.000 (0.500) | 3.000 (1.500) | – | – | 33 % | 7.0 |"
        );
        assert!(lines[0].contains("64x32 / 128x64"), "{}", lines[0]);
    }
}
