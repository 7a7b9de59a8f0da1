//! The speed/error plot as hand-written SVG: one panel per timing size and error kind, one
//! point per configuration, the Pareto front (no other point both faster and more accurate)
//! joined and ringed. No plotting crate: the output is small, deterministic text.

use super::report::{Meta, Row};
use crate::markup::escape;
use std::fmt::Write as _;

const PRESET_COLOURS: [(&str, &str); 5] = [
    ("lowest", "#7f7f7f"),
    ("low", "#1f77b4"),
    ("medium", "#2ca02c"),
    ("high", "#ff7f0e"),
    ("highest", "#d62728"),
];
const W: f64 = 460.0;
const H: f64 = 320.0;
const MARGIN: [f64; 4] = [64.0, 36.0, 16.0, 48.0]; // left, top, right, bottom

/// The colour of a preset, of its variants and of its calibration (`high+offskip`: high's).
fn colour(preset: &str) -> &'static str {
    let base = super::configs::base_name(preset);
    PRESET_COLOURS
        .iter()
        .find(|(n, _)| *n == base)
        .map_or("#9467bd", |(_, c)| c)
}

/// Indices of the Pareto-optimal points (minimise both), sorted by x.
pub fn pareto(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in order {
        if points[i].1 < best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

/// "Nice" axis ticks covering [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-9);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).floor() * step;
    let mut out = Vec::new();
    while t <= hi + step * 1e-6 {
        if t >= lo - step * 1e-6 {
            out.push(t);
        }
        t += step;
    }
    out
}

fn panel(out: &mut String, ox: f64, oy: f64, title: &str, points: &[(f64, f64, &str, bool)]) {
    let (l, t, r, b) = (MARGIN[0], MARGIN[1], MARGIN[2], MARGIN[3]);
    let (pw, ph) = (W - l - r, H - t - b);
    let xmax = points.iter().map(|p| p.0).fold(0.0, f64::max) * 1.08;
    let ymax = points.iter().map(|p| p.1).fold(0.0, f64::max) * 1.05;
    let ymin_data = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let (xmax, ymax) = (xmax.max(1e-6), ymax.max(1e-6));
    // Errors that all sit far from 0 get a zoomed axis (it starts at a tick below them).
    let ymin = if ymin_data > 0.5 * ymax {
        let step = ticks(0.0, ymax - ymin_data * 0.95)
            .get(1)
            .copied()
            .unwrap_or(0.0);
        if step > 0.0 {
            (ymin_data * 0.95 / step).floor() * step
        } else {
            0.0
        }
    } else {
        0.0
    };
    let sx = |x: f64| ox + l + x / xmax * pw;
    let sy = |y: f64| oy + t + ph - (y - ymin) / (ymax - ymin) * ph;
    let _ = writeln!(
        out,
        r##"<rect x="{:.1}" y="{:.1}" width="{pw:.1}" height="{ph:.1}" fill="white" stroke="#444"/>"##,
        ox + l,
        oy + t
    );
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" font-size="13" text-anchor="middle">{}</text>"#,
        ox + l + pw / 2.0,
        oy + 22.0,
        escape(title)
    );
    for x in ticks(0.0, xmax) {
        let _ = writeln!(
            out,
            r##"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="#ddd"/><text x="{0:.1}" y="{3:.1}" font-size="10" text-anchor="middle">{4}</text>"##,
            sx(x),
            oy + t,
            oy + t + ph,
            oy + t + ph + 14.0,
            trim(x)
        );
    }
    for y in ticks(ymin, ymax) {
        let _ = writeln!(
            out,
            r##"<line x1="{0:.1}" y1="{1:.1}" x2="{2:.1}" y2="{1:.1}" stroke="#ddd"/><text x="{3:.1}" y="{4:.1}" font-size="10" text-anchor="end">{5}</text>"##,
            ox + l,
            sy(y),
            ox + l + pw,
            ox + l - 4.0,
            sy(y) + 3.0,
            trim(y)
        );
    }
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle">GPU time, ms (median)</text>"#,
        ox + l + pw / 2.0,
        oy + H - 12.0
    );
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">RMSE</text>"#,
        ox + 16.0,
        oy + t + ph / 2.0,
        ox + 16.0,
        oy + t + ph / 2.0
    );
    let xy: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1)).collect();
    let front = pareto(&xy);
    let path: Vec<String> = front
        .iter()
        .map(|&i| format!("{:.1},{:.1}", sx(xy[i].0), sy(xy[i].1)))
        .collect();
    let _ = writeln!(
        out,
        r##"<polyline points="{}" fill="none" stroke="#000" stroke-width="1" stroke-dasharray="4 3"/>"##,
        path.join(" ")
    );
    for (x, y, preset, supplied) in points {
        let (cx, cy, c) = (sx(*x), sy(*y), colour(preset));
        // A variant or a calibrated preset: a triangle, filled with supplied normals.
        if super::configs::base_name(preset) != *preset {
            let fill = if *supplied { c } else { "none" };
            let _ = writeln!(
                out,
                r#"<polygon points="{:.1},{:.1} {:.1},{:.1} {:.1},{:.1}" fill="{fill}" stroke="{c}" stroke-width="1.2"/>"#,
                cx,
                cy - 4.0,
                cx - 3.6,
                cy + 2.8,
                cx + 3.6,
                cy + 2.8
            );
        } else if *supplied {
            let _ = writeln!(
                out,
                r#"<circle cx="{cx:.1}" cy="{cy:.1}" r="3.2" fill="{c}"/>"#
            );
        } else {
            let _ = writeln!(
                out,
                r#"<rect x="{:.1}" y="{:.1}" width="6" height="6" fill="none" stroke="{c}" stroke-width="1.4"/>"#,
                cx - 3.0,
                cy - 3.0
            );
        }
    }
    for &i in &front {
        let _ = writeln!(
            out,
            r##"<circle cx="{:.1}" cy="{:.1}" r="6" fill="none" stroke="#000" stroke-width="1"/><text x="{:.1}" y="{:.1}" font-size="8" fill="#333">{}</text>"##,
            sx(xy[i].0),
            sy(xy[i].1),
            sx(xy[i].0) + 7.0,
            sy(xy[i].1) - 5.0,
            escape(points[i].2)
        );
    }
}

fn trim(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() {
        "0".into()
    } else {
        s.into()
    }
}

pub fn svg(meta: &Meta, rows: &[Row]) -> String {
    let sizes: Vec<[u32; 2]> = rows
        .first()
        .map(|r| r.timings.iter().map(|t| t.size).collect())
        .unwrap_or_default();
    let width = W * sizes.len().max(2) as f64;
    let height = 2.0 * H + 88.0;
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif">"#
    );
    let _ = writeln!(
        out,
        r##"<rect width="100%" height="100%" fill="#fafafa"/>"##
    );
    let a = &meta.adapter;
    let _ = writeln!(
        out,
        r#"<text x="10" y="18" font-size="13">{}</text>"#,
        escape(&format!(
            "ASSAO speed against error on {} ({}, driver {} {}); errors at {}x{}",
            a.name, a.backend, a.driver, a.driver_info, meta.error_size[0], meta.error_size[1]
        ))
    );
    for (k, size) in sizes.iter().enumerate() {
        for (row, kind) in [
            "vs ray-traced visibility (total error)",
            "vs converged estimator (sampling error)",
        ]
        .iter()
        .enumerate()
        {
            let points: Vec<(f64, f64, &str, bool)> = rows
                .iter()
                .map(|r| {
                    let t = &r.timings[k];
                    let e = if row == 0 {
                        r.errors.vs_truth.rmse
                    } else {
                        r.errors.vs_converged.rmse
                    };
                    (
                        t.total.median_ms,
                        e,
                        r.config.preset.name.as_str(),
                        r.config.supplied_normals,
                    )
                })
                .collect();
            panel(
                &mut out,
                k as f64 * W,
                30.0 + row as f64 * H,
                &format!("{}x{}: RMSE {kind}", size[0], size[1]),
                &points,
            );
        }
    }
    if sizes.is_empty() {
        let _ = writeln!(
            out,
            r#"<text x="20" y="80" font-size="13">errors only (--errors-only): no GPU timing, see bench.md</text>"#
        );
    }
    let mut x = 10.0;
    let y = height - 34.0;
    for (name, c) in PRESET_COLOURS {
        let _ = writeln!(
            out,
            r#"<circle cx="{x:.1}" cy="{:.1}" r="4" fill="{c}"/><text x="{:.1}" y="{y:.1}" font-size="11">{name}</text>"#,
            y - 4.0,
            x + 8.0
        );
        x += 78.0;
    }
    let (x, y) = (10.0, height - 14.0);
    let _ = writeln!(
        out,
        r#"<text x="{x:.1}" y="{y:.1}" font-size="11">● supplied normals  □ reconstructed  ▲ △ a variant or calibrated preset  ◯ Pareto front (dashed, named)</text>"#
    );
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_keeps_only_undominated_points() {
        let p = [(1.0, 5.0), (2.0, 3.0), (2.5, 4.0), (3.0, 1.0), (0.5, 9.0)];
        assert_eq!(pareto(&p), vec![4, 0, 1, 3]);
    }

    #[test]
    fn ticks_cover_the_range() {
        let t = ticks(0.0, 0.93);
        assert_eq!(t.first(), Some(&0.0));
        assert!(*t.last().unwrap() <= 0.93 + 1e-9 && t.len() >= 4, "{t:?}");
    }
}
