//! The Markdown report of `assao fit`: how it was made, the summary, each preset's settings
//! and per-scene errors before and after, and why the target is met or not.

use super::data::{Errors, Role};
use super::preset_file::value_text;
use super::{Meta, PresetFit, TARGET_RMSE};
use assao_model::Settings;
use assao_reference::truth::TruthParams;
use std::fmt::Write as _;

/// The mean over the held-out scenes of `f` of the errors of settings `which` (0 shipped,
/// 1 comparable, 2 fitted).
pub fn held_out_mean(fit: &PresetFit, which: usize, f: impl Fn(&Errors) -> f64) -> f64 {
    mean_over(fit, Role::HeldOut, which, f)
}

/// Below this mean truth occlusion a scene has (almost) nothing to occlude: an estimator that
/// writes "unoccluded" everywhere is right there, so such a scene flatters a mean.
const OCCLUDED: f64 = 0.01;

/// The held-out mean interior RMSE of the fitted settings over the scenes with occlusion
/// ([`OCCLUDED`]), and their names; `None` when no held-out scene has any.
fn occluded_held_out_mean(fit: &PresetFit) -> Option<(f64, Vec<&str>)> {
    let rows: Vec<_> = fit
        .rows
        .iter()
        .filter(|r| r.role == Role::HeldOut && r.occlusion >= OCCLUDED)
        .collect();
    if rows.is_empty() {
        return None;
    }
    let mean = rows.iter().map(|r| r.errors[2].interior.rmse).sum::<f64>() / rows.len() as f64;
    Some((mean, rows.iter().map(|r| r.scene.as_str()).collect()))
}

/// The interior RMSE of settings `which` over every pixel of the scenes of `role` at once
/// (from each scene's RMSE and pixel count).
fn pooled_rmse(fit: &PresetFit, role: Role, which: usize) -> f64 {
    let (mut sse, mut n) = (0.0, 0usize);
    for r in fit.rows.iter().filter(|r| r.role == role) {
        let s = &r.errors[which].interior;
        if s.pixels > 0 {
            sse += s.rmse * s.rmse * s.pixels as f64;
            n += s.pixels;
        }
    }
    if n == 0 {
        f64::NAN
    } else {
        (sse / n as f64).sqrt()
    }
}

/// The mean over the scenes of `role` of `f` of the errors of settings `which`.
pub fn mean_over(fit: &PresetFit, role: Role, which: usize, f: impl Fn(&Errors) -> f64) -> f64 {
    let values: Vec<f64> = fit
        .rows
        .iter()
        .filter(|r| r.role == role)
        .map(|r| f(&r.errors[which]))
        .collect();
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

fn f4(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else {
        format!("{v:.4}")
    }
}

fn signed(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else {
        format!("{v:+.4}")
    }
}

/// The report: how it was made, the summary, each preset's settings and per-scene errors,
/// and why the target is met or not.
pub fn markdown(fits: &[PresetFit], meta: &Meta) -> String {
    let mut t = String::new();
    t.push_str("# Calibrated presets (`assao fit`)\n\n");
    let _ = writeln!(t, "Command: `{}`\n", meta.command());
    let _ = writeln!(
        t,
        "- Fit scenes: {}. Held-out scenes (never seen by the search): {}.",
        meta.fit_scenes.join(", "),
        meta.holdout_scenes.join(", ")
    );
    let _ = writeln!(
        t,
        "- {}x{}. *Interior*: the non-sky pixels at least {} px from every edge (the objective); \
         *border*: the non-sky pixels of that band (reported only).",
        meta.size[0], meta.size[1], meta.border
    );
    let _ = writeln!(
        t,
        "- Estimate: the CPU oracle's 8-bit output with {} normals and the fade off. Truth: \
         ray-traced radius-limited visibility, {} rays a pixel, within each preset's shipped \
         radius (settings radius × radius multiplier), whatever radius the estimator is given.",
        meta.normals(),
        meta.rays
    );
    let _ = writeln!(
        t,
        "- Objective: the mean over the fit scenes of the interior RMSE. Search: coordinate \
         descent over {}, each step doubling after a move that lowers the objective and halving \
         after one that does not, within the settings' valid ranges, at most {} evaluations a \
         preset, from the better of *shipped* and *comparable*.",
        super::search::SEARCHED.join(", "),
        meta.evaluations
    );
    t.push_str(
        "- *shipped*: the preset's settings, fade off. *comparable*: the same with strength 1, \
         power 1 and clamp 1 (`metrics::comparable`, what `assao bench` reports). *fitted*: the \
         search's result. *Mean*: of the per-scene RMSE; *pooled*: over all the scenes' pixels \
         at once (larger scenes weigh more).\n\n",
    );

    let _ = writeln!(
        t,
        "## Summary: held-out scenes\n\n\
         Interior RMSE, the mean of the scenes' and pooled; the fitted settings' mean over the \
         scenes with occlusion; the border band's mean; and whether each of the three fitted \
         interior figures is within the target of {TARGET_RMSE}.\n\n\
         | preset | mean shipped | mean comparable | mean fitted | pooled shipped | pooled \
         comparable | pooled fitted | with occlusion, fitted | border shipped | border \
         comparable | border fitted | target: mean / pooled / with occlusion |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for f in fits {
        let i = |w| held_out_mean(f, w, |e| e.interior.rmse);
        let p = |w| pooled_rmse(f, Role::HeldOut, w);
        let b = |w| held_out_mean(f, w, |e| e.border.rmse);
        let occluded = occluded_held_out_mean(f).map_or(f64::NAN, |o| o.0);
        let met = |v: f64| if v <= TARGET_RMSE { "met" } else { "not met" };
        let _ = writeln!(
            t,
            "| {} | {} | {} | **{}** | {} | {} | **{}** | **{}** | {} | {} | {} | {} / {} / {} |",
            f.preset.name,
            f4(i(0)),
            f4(i(1)),
            f4(i(2)),
            f4(p(0)),
            f4(p(1)),
            f4(p(2)),
            f4(occluded),
            f4(b(0)),
            f4(b(1)),
            f4(b(2)),
            met(i(2)),
            met(p(2)),
            met(occluded),
        );
    }
    if let Some(f) = fits.first() {
        let flat: Vec<&str> = f
            .rows
            .iter()
            .filter(|r| r.role == Role::HeldOut && r.occlusion < OCCLUDED)
            .map(|r| r.scene.as_str())
            .collect();
        if let (false, Some((_, with))) = (flat.is_empty(), occluded_held_out_mean(f)) {
            let _ = writeln!(
                t,
                "\nThe truth of {} has a mean occlusion below {OCCLUDED} (next to nothing to \
                 occlude: an estimate of \"unoccluded\" everywhere is right there), which \
                 flatters the mean; *scenes with occlusion* is the mean over {} alone.",
                flat.join(", "),
                with.join(", ")
            );
        }
    }
    t.push('\n');
    for f in fits {
        preset_section(&mut t, f);
    }
    explanation(&mut t, fits, meta);
    t
}

/// The searched settings that ended at an end of their valid range (the objective pulled them
/// further).
fn at_range_ends(f: &PresetFit) -> Vec<String> {
    f.params
        .iter()
        .filter_map(|p| {
            let v = f.fitted.get(p.name)? as f32;
            (v == p.min || v == p.max)
                .then(|| format!("{} = {v} (valid range [{}, {}])", p.name, p.min, p.max))
        })
        .collect()
}

fn preset_section(t: &mut String, f: &PresetFit) {
    let _ = writeln!(t, "## {}\n", f.preset.name);
    let _ = writeln!(
        t,
        "Truth radius {}. The search started from *{}* and used {} evaluations ({}).\n",
        value_text("radius", f.radius),
        f.start,
        f.search.evaluations,
        if f.search.settled {
            "every step settled"
        } else {
            "the budget ran out"
        }
    );
    t.push_str(
        "| setting | shipped | comparable | fitted | valid range |\n|---|---|---|---|---|\n",
    );
    for name in super::search::SEARCHED {
        let spec = Settings::spec(name).expect("a searched setting is in the table");
        let v = |s: &Settings| value_text(name, s.get(name).unwrap_or(f64::NAN));
        let searched = f.params.iter().any(|p| p.name == name);
        let _ = writeln!(
            t,
            "| {name} | {} | {} | {}{} | [{}, {}] |",
            v(&f.shipped),
            v(&f.comparable),
            v(&f.fitted),
            if searched {
                ""
            } else {
                " (not searched: no detail AO)"
            },
            spec.min,
            spec.max
        );
    }
    t.push_str(
        "\n| scene | role | truth occlusion | interior shipped | comparable | fitted | border \
         shipped | comparable | fitted | fitted mean signed: interior | border |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in &f.rows {
        let e = &r.errors;
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.scene,
            r.role.name(),
            f4(r.occlusion),
            f4(e[0].interior.rmse),
            f4(e[1].interior.rmse),
            f4(e[2].interior.rmse),
            f4(e[0].border.rmse),
            f4(e[1].border.rmse),
            f4(e[2].border.rmse),
            signed(e[2].interior.mean_signed),
            signed(e[2].border.mean_signed)
        );
    }
    for role in [Role::Fit, Role::HeldOut] {
        let m = |w: usize, pick: fn(&Errors) -> f64| f4(mean_over(f, role, w, pick));
        let _ = writeln!(
            t,
            "| **{} mean** | | {} | {} | {} | **{}** | {} | {} | {} | {} | {} |",
            role.name(),
            f4(f.rows
                .iter()
                .filter(|r| r.role == role)
                .map(|r| r.occlusion)
                .sum::<f64>()
                / f.rows.iter().filter(|r| r.role == role).count().max(1) as f64),
            m(0, |e| e.interior.rmse),
            m(1, |e| e.interior.rmse),
            m(2, |e| e.interior.rmse),
            m(0, |e| e.border.rmse),
            m(1, |e| e.border.rmse),
            m(2, |e| e.border.rmse),
            signed(mean_over(f, role, 2, |e| e.interior.mean_signed)),
            signed(mean_over(f, role, 2, |e| e.border.mean_signed))
        );
    }
    let ends = at_range_ends(f);
    if !ends.is_empty() {
        let _ = writeln!(
            t,
            "\nAt an end of its valid range (the objective pulled it further): {}.",
            ends.join("; ")
        );
    }
    t.push('\n');
}

/// "a–b" over the presets of `pick`, or "a" when they agree to four decimals.
fn span(fits: &[PresetFit], pick: impl Fn(&Breakdown) -> f64) -> String {
    let values: Vec<f64> = fits.iter().map(|f| pick(&breakdown(f))).collect();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if f4(lo) == f4(hi) {
        f4(lo)
    } else {
        format!("{}–{}", f4(lo), f4(hi))
    }
}

/// What the breakdown says over every preset at once.
fn conclusion(t: &mut String, fits: &[PresetFit]) {
    if fits.is_empty() {
        return;
    }
    let occluded: Vec<f64> = fits
        .iter()
        .filter_map(|f| occluded_held_out_mean(f).map(|o| o.0))
        .collect();
    let all_met = fits
        .iter()
        .all(|f| held_out_mean(f, 2, |e| e.interior.rmse) <= TARGET_RMSE);
    let mut s = String::from("\n**In short.** ");
    if all_met && occluded.iter().any(|&v| v > TARGET_RMSE) {
        let _ = write!(
            s,
            "Every preset meets the target on the held-out mean, but not over the held-out \
             scenes with occlusion alone (mean {}): the scenes with next to no occlusion carry \
             the mean below {TARGET_RMSE}. ",
            span(fits, |b| { b.occluded.unwrap_or(f64::NAN) })
        );
    } else if all_met {
        s.push_str("Every preset meets the target on the held-out scenes. ");
    } else {
        let missed: Vec<&str> = fits
            .iter()
            .filter(|f| held_out_mean(f, 2, |e| e.interior.rmse) > TARGET_RMSE)
            .map(|f| f.preset.name.as_str())
            .collect();
        let _ = write!(
            s,
            "The target is not met by {} (held-out mean {}). ",
            missed.join(", "),
            span(fits, |b| b.mean)
        );
    }
    let bs: Vec<Breakdown> = fits.iter().map(breakdown).collect();
    let within = |pick: fn(&Breakdown) -> f64| {
        if bs.iter().all(|b| pick(b) <= TARGET_RMSE) {
            "within the target"
        } else if bs.iter().all(|b| pick(b) > TARGET_RMSE) {
            "above the target"
        } else {
            "within the target for some presets"
        }
    };
    let _ = write!(
        s,
        "Pooled over the held-out pixels the fitted output is at {}; the best tone curve for \
         those very pixels would give {} ({}), and unlimited taps (the converged estimator \
         under the fitted settings) {} ({}). ",
        span(fits, |b| b.pooled),
        span(fits, |b| b.floor),
        within(|b| b.floor),
        span(fits, |b| b.converged),
        within(|b| b.converged),
    );
    // Neither the tone curve nor the taps: each would take off less than a fifth.
    if bs
        .iter()
        .all(|b| b.floor >= 0.8 * b.pooled && b.converged >= 0.8 * b.pooled)
    {
        s.push_str(
            "Neither the tone curve nor the tap count is what mostly stands between the \
             estimate and the truth: where the estimator puts its occlusion is. ",
        );
    }
    // The clamp learnt on the fit scenes, for the presets where a quarter or more of the
    // held-out error lies in the pixels it cannot reach.
    let capped: Vec<(&PresetFit, &Breakdown)> = fits
        .iter()
        .zip(&bs)
        .filter(|(_, b)| b.darker.1 >= 25.0 && b.darker.0 > b.darker.2)
        .collect();
    if !capped.is_empty() {
        let range = |pick: fn(&Breakdown) -> f64, pct: bool| {
            let v: Vec<f64> = capped.iter().map(|(_, b)| pick(b)).collect();
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let one = |x: f64| if pct { format!("{x:.1}") } else { f4(x) };
            let text = if one(lo) == one(hi) {
                one(lo)
            } else {
                format!("{}–{}", one(lo), one(hi))
            };
            if pct {
                text + " %"
            } else {
                text
            }
        };
        let names: Vec<&str> = capped.iter().map(|(f, _)| f.preset.name.as_str()).collect();
        let _ = write!(
            s,
            "For {}, the fitted clamp caps the darkest output at {}: only {} of the fit \
             scenes' pixels are darker in the truth, but {} of the held-out ones are, and they \
             make {} of the held-out squared error (the positive bias: too bright where the \
             occlusion is deep; the estimate does not single those pixels out, so no clamp \
             alone gives them back). ",
            names.join(", "),
            range(|b| b.darkest, false),
            range(|b| b.darker.2, true),
            range(|b| b.darker.0, true),
            range(|b| b.darker.1, true),
        );
    }
    let _ = write!(
        s,
        "The bias ({}) is {} of the mean square error; the held-out scenes are {} worse than \
         the fit scenes.",
        span(fits, |b| b.bias),
        if bs.iter().all(|b| b.bias_share < 0.5) {
            "the smaller part"
        } else if bs.iter().all(|b| b.bias_share >= 0.5) {
            "most"
        } else {
            "a part, depending on the preset,"
        },
        span(fits, |b| b.mean - b.fit_mean),
    );
    t.push_str(&s);
    t.push('\n');
}

/// The numbers the explanation of one preset rests on.
struct Breakdown {
    mean: f64,
    fit_mean: f64,
    pooled: f64,
    bias: f64,
    /// The share of the pooled mean square error that the bias is.
    bias_share: f64,
    floor: f64,
    converged: f64,
    sampling: f64,
    worst: Option<(String, f64, f64)>,
    /// The held-out mean over the scenes with occlusion.
    occluded: Option<f64>,
    /// The darkest output, and the shares (in %) of held-out pixels darker in the truth, of
    /// their squared error, and of such fit-scene pixels.
    darkest: f64,
    darker: (f64, f64, f64),
}

fn breakdown(f: &PresetFit) -> Breakdown {
    let d = &f.diagnosis;
    let worst = f
        .rows
        .iter()
        .filter(|r| r.role == Role::HeldOut)
        .max_by(|a, b| {
            a.errors[2]
                .interior
                .rmse
                .total_cmp(&b.errors[2].interior.rmse)
        })
        .map(|r| (r.scene.clone(), r.errors[2].interior.rmse, r.occlusion));
    Breakdown {
        mean: held_out_mean(f, 2, |e| e.interior.rmse),
        fit_mean: mean_over(f, Role::Fit, 2, |e| e.interior.rmse),
        pooled: d.pooled.rmse,
        bias: d.pooled.mean_signed,
        bias_share: (d.pooled.mean_signed / d.pooled.rmse).powi(2),
        floor: d.remap_floor,
        converged: d.converged.rmse,
        sampling: d.sampling.rmse,
        worst,
        occluded: occluded_held_out_mean(f).map(|o| o.0),
        darkest: d.darkest,
        darker: (
            100.0 * d.darker_held_out.0,
            100.0 * d.darker_held_out.1,
            100.0 * d.darker_fit,
        ),
    }
}

fn explanation(t: &mut String, fits: &[PresetFit], meta: &Meta) {
    let _ = writeln!(t, "## Against the target\n");
    let (met, missed): (Vec<&PresetFit>, Vec<&PresetFit>) = fits
        .iter()
        .partition(|f| held_out_mean(f, 2, |e| e.interior.rmse) <= TARGET_RMSE);
    let names = |v: &[&PresetFit]| {
        if v.is_empty() {
            return "none".to_owned();
        }
        v.iter()
            .map(|f| f.preset.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        t,
        "Held-out mean interior RMSE ≤ {TARGET_RMSE}: met by {}; not met by {}.\n",
        names(&met),
        names(&missed)
    );
    t.push_str(
        "Where the fitted presets' held-out error comes from (interior pixels of the held-out \
         scenes pooled): *bias*, the mean signed error (positive: the estimate is brighter than \
         the truth), and its share of the mean square error; *remap floor*, the RMSE left after \
         the best correction of each output value, so that no tone curve applied to the output \
         goes below it (strength, power and clamp act much like one); *converged*, the same estimator with many taps, no blur and no \
         detail AO, against the truth; *sampling*, the preset's output \
         against that converged estimator.\n\n\
         | preset | fit mean | held-out mean | pooled | bias | bias share | remap floor | \
         converged vs truth | sampling | worst held-out scene (RMSE, truth occlusion) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for f in fits {
        let b = breakdown(f);
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {:.0} % | {} | {} | {} | {} |",
            f.preset.name,
            f4(b.fit_mean),
            f4(b.mean),
            f4(b.pooled),
            signed(b.bias),
            100.0 * b.bias_share,
            f4(b.floor),
            f4(b.converged),
            f4(b.sampling),
            b.worst.as_ref().map_or("-".into(), |(n, r, o)| format!(
                "{n} ({}, {})",
                f4(*r),
                f4(*o)
            ))
        );
    }
    t.push('\n');
    for f in fits {
        let b = breakdown(f);
        let met = |v: f64| if v <= TARGET_RMSE { "met" } else { "not met" };
        let mut s = format!(
            "- **{}**: held-out mean {} ({}), pooled {}",
            f.preset.name,
            f4(b.mean),
            met(b.mean),
            f4(b.pooled),
        );
        if let Some((mean, names)) = occluded_held_out_mean(f) {
            let _ = write!(
                s,
                ", over {} {} ({})",
                names.join(", "),
                f4(mean),
                met(mean)
            );
        }
        let _ = write!(
            s,
            "; the fit scenes reach {}. The fitted radius is {:.2} times the truth's. ",
            f4(b.fit_mean),
            f64::from(f.fitted.radius) / f.radius
        );
        if b.bias_share >= 0.5 {
            let _ = write!(
                s,
                "Bias dominates ({} is {:.0} % of the mean square error). ",
                signed(b.bias),
                100.0 * b.bias_share
            );
        } else {
            let _ = write!(
                s,
                "Bias does not dominate ({} is {:.0} % of the mean square error): the spread does. ",
                signed(b.bias),
                100.0 * b.bias_share
            );
        }
        if b.floor > TARGET_RMSE {
            let _ = write!(
                s,
                "No tone curve of this output gets below {} on these pixels, above the target: \
                 what is left is where the estimator puts its occlusion, not how much. ",
                f4(b.floor)
            );
        } else {
            let _ = write!(s, "A per-value correction would leave {}. ", f4(b.floor));
        }
        let _ = write!(
            s,
            "With unlimited taps (converged, no blur, no detail AO) it would be {}; the \
             preset's output is {} from that. ",
            f4(b.converged),
            f4(b.sampling)
        );
        let d = &f.diagnosis;
        let _ = write!(
            s,
            "The fitted strength, clamp and power make {} the darkest output (shipped {}): \
             {:.1} % of the held-out pixels are darker in the truth, making {:.1} % of their \
             squared error ({:.1} % of the fit scenes' pixels).",
            f4(d.darkest),
            f4(super::diagnosis::darkest(&f.shipped)),
            100.0 * d.darker_held_out.0,
            100.0 * d.darker_held_out.1,
            100.0 * d.darker_fit
        );
        if let Some((name, rmse, occlusion)) = &b.worst {
            let _ = write!(
                s,
                " Worst held-out scene: {name} ({}, truth occlusion {}).",
                f4(*rmse),
                f4(*occlusion)
            );
        }
        t.push_str(&s);
        t.push('\n');
    }
    conclusion(t, fits);
    // The border band, which the fit does not see.
    let border = |w: usize| -> f64 {
        fits.iter()
            .map(|f| held_out_mean(f, w, |e| e.border.rmse))
            .sum::<f64>()
            / fits.len().max(1) as f64
    };
    let border_bias = fits
        .iter()
        .map(|f| held_out_mean(f, 2, |e| e.border.mean_signed))
        .sum::<f64>()
        / fits.len().max(1) as f64;
    let _ = writeln!(
        t,
        "\nThe border band (not fitted), held-out mean over the presets: {} shipped, {} \
         comparable, {} fitted; the fitted mean signed error there is {}{}.",
        f4(border(0)),
        f4(border(1)),
        f4(border(2)),
        signed(border_bias),
        if border_bias < 0.0 {
            " (darker than the truth: occlusion the truth does not have, where the kernel \
             leaves the screen)"
        } else {
            ""
        }
    );
    // A pixel's visibility is a fraction of independent rays: its standard deviation is at
    // most 0.5 / √rays (stratification only lowers it).
    let rays = TruthParams {
        rays: meta.rays,
        ..TruthParams::default()
    }
    .rays_per_point();
    let _ = writeln!(
        t,
        "\nThe truth's own noise is at most {} a pixel ({rays} rays).",
        f4(0.5 / (rays as f64).sqrt())
    );
}
