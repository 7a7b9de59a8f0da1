//! The calibrated preset files of `assao fit`: the RON of `presets/*.ron` (quality, every
//! feature but the variants that are off, the multipliers) with a `settings` block, under a header that says how it was
//! made. It reads back through `Preset::parse` to exactly the settings it was written from.

use super::data::Role;
use super::report::{held_out_mean, mean_over};
use super::{Meta, PresetFit};
use assao_model::{Features, Settings};
use std::fmt::Write as _;

/// The settings the preset file holds: the fitted ones with the shipped fade.
pub fn written_settings(fit: &PresetFit) -> Settings {
    Settings {
        fade_out_from: fit.preset.settings.fade_out_from,
        fade_out_to: fit.preset.settings.fade_out_to,
        ..fit.fitted
    }
}

/// A setting's value as a preset file writes it: the shortest text that reads back to the
/// same f32 (or a whole number for integer settings).
pub fn value_text(name: &str, value: f64) -> String {
    match Settings::spec(name) {
        Some(spec) if spec.integer => format!("{value}"),
        _ => format!("{:?}", value as f32),
    }
}

/// The calibrated preset file: a header saying how it was made, then the shipped preset's
/// quality, features and multipliers and a `settings` block with the searched settings and
/// every other one that differs from the defaults.
pub fn preset_file(fit: &PresetFit, meta: &Meta) -> String {
    let p = &fit.preset;
    let mut t = String::new();
    let fit_mean = |w| mean_over(fit, Role::Fit, w, |e| e.interior.rmse);
    let held_mean = |w| held_out_mean(fit, w, |e| e.interior.rmse);
    let _ = writeln!(
        t,
        "// {} calibrated by `assao fit`: the settings that shape the AO fitted to ray-traced \
         visibility",
        title(&p.name)
    );
    let _ = writeln!(
        t,
        "// within {} (the shipped preset's radius), {} rays a pixel, at {}x{} with {} normals.",
        value_text("radius", fit.radius),
        meta.rays,
        meta.size[0],
        meta.size[1],
        meta.normals()
    );
    let _ = writeln!(t, "// Command: {}", meta.command());
    let _ = writeln!(
        t,
        "// Fit scenes: {} (mean interior RMSE {:.4} shipped -> {:.4});",
        meta.fit_scenes.join(", "),
        fit_mean(0),
        fit_mean(2)
    );
    let _ = writeln!(
        t,
        "// held out: {} ({:.4} shipped -> {:.4}).",
        meta.holdout_scenes.join(", "),
        held_mean(0),
        held_mean(2)
    );
    let _ = writeln!(
        t,
        "// The fade was off while fitting; this preset keeps the shipped fade (fade_out_from {}, \
         fade_out_to {}).",
        p.settings.fade_out_from, p.settings.fade_out_to
    );
    let _ = writeln!(
        t,
        "// Quality, features and multipliers are presets/{}.ron's.",
        p.name
    );
    t.push_str("(\n");
    let _ = writeln!(t, "    quality: {:?},", p.quality);
    t.push_str("    features: (\n");
    for (flag, _, field) in Features::TABLE {
        // As in presets/*.ron: a variant that is off is left out (off is what leaving it out
        // means).
        let on = p.features.contains(*flag);
        if on || !Features::VARIANTS.contains(*flag) {
            let _ = writeln!(t, "        {field}: {on},");
        }
    }
    t.push_str("    ),\n");
    let _ = writeln!(t, "    radius_multiplier: {:?},", p.radius_multiplier);
    let _ = writeln!(
        t,
        "    near_limit_multiplier: {:?},",
        p.near_limit_multiplier
    );
    t.push_str("    settings: (\n");
    let written = written_settings(fit);
    let defaults = Settings::default();
    for spec in Settings::TABLE {
        let value = written.get(spec.name).unwrap_or(f64::NAN);
        let searched = fit.params.iter().any(|q| q.name == spec.name);
        if !searched && value == defaults.get(spec.name).unwrap_or(f64::NAN) {
            continue;
        }
        let shipped = p.settings.get(spec.name).unwrap_or(f64::NAN);
        let note = if searched {
            format!(" // shipped {}", value_text(spec.name, shipped))
        } else {
            String::new()
        };
        let _ = writeln!(
            t,
            "        {}: {},{note}",
            spec.name,
            value_text(spec.name, value)
        );
    }
    t.push_str("    ),\n)\n");
    t
}

/// "high" -> "High".
fn title(name: &str) -> String {
    let mut c = name.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_written_so_that_they_read_back_exactly() {
        assert_eq!(value_text("radius", f64::from(1.2f32)), "1.2");
        assert_eq!(value_text("blur_pass_count", 2.0), "2");
        assert_eq!(value_text("fade_out_from", 1.0e20f32 as f64), "1e20");
        assert_eq!(title("highest"), "Highest");
    }
}
