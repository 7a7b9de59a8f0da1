//! The configurations `assao bench` measures.

use assao_model::Features;
use assao_runtime::{DepthPrecision, Preset, Settings};

/// One point of the speed/error plot.
#[derive(Clone, Debug)]
pub struct Config {
    pub preset: Preset,
    pub settings: Settings,
    pub supplied_normals: bool,
    /// Storage of the deinterleaved depths (the f16 axis: half the bytes, and faster fetches:
    /// the bench's limits table).
    pub depth: DepthPrecision,
    /// A calibrated preset (`assao fit`): its errors are measured at its own shadow settings
    /// (the calibration is that remapping) against visibility at its built-in preset's radius.
    pub calibrated: bool,
}

impl Config {
    /// The settings its errors are measured at: the comparable ones (strength, power and
    /// clamp 1, no fade), or, calibrated, its own without the fade.
    pub fn error_settings(&self, settings: &Settings) -> Settings {
        if self.calibrated {
            assao_reference::metrics::no_fade(settings)
        } else {
            assao_reference::metrics::comparable(settings)
        }
    }

    /// The world radius of the visibility its errors are measured against: its built-in
    /// preset's effective radius (settings radius × multiplier), the AO the user asked for.
    pub fn truth_radius(&self) -> f64 {
        let nominal = |p: &Preset| p.settings.radius as f64 * p.radius_multiplier as f64;
        match Preset::builtin_named(base_name(&self.preset.name)) {
            Some(p) if self.calibrated => nominal(&p),
            _ => nominal(&self.preset),
        }
    }

    pub fn name(&self) -> String {
        let mut name = format!(
            "{} blur {} {}",
            self.preset.name,
            self.settings.blur_pass_count,
            normals_name(self.supplied_normals)
        );
        if let Some(limit) = self.adaptive_limit() {
            name.push_str(&format!(" limit {limit}"));
        }
        if self.depth == DepthPrecision::F16 {
            name.push_str(" f16");
        }
        name
    }

    pub fn adaptive(&self) -> bool {
        self.preset
            .features
            .contains(assao_model::Features::ADAPTIVE)
    }

    /// The adaptive quality limit as every report prints it (two decimals), on the adaptive
    /// path only.
    pub fn adaptive_limit(&self) -> Option<String> {
        self.adaptive()
            .then(|| format!("{:.2}", self.settings.adaptive_quality_limit))
    }
}

/// The normal source as the reports name it.
pub fn normals_name(supplied: bool) -> &'static str {
    if supplied {
        "supplied"
    } else {
        "reconstructed"
    }
}

/// The variants the bench measures beside the original permutations, each on its own.
pub const VARIANTS: [Features; 1] = [Features::SKIP_OFFSCREEN];

/// A built-in preset with `variant` on, named `<preset>+<variant slug>`.
pub fn variant_of(preset: &Preset, variant: Features) -> Preset {
    let mut p = preset.clone();
    p.features |= variant;
    p.name = format!("{}+{}", preset.name, variant.slug());
    p
}

/// Each built-in preset's calibration found in `dir` (`<preset>.ron`, as `assao fit` writes
/// them), named `<preset>+calibrated`, at its settings, both normal sources, f32; in the
/// built-in presets' order. A preset without a file is left out.
pub fn calibrated(dir: &std::path::Path) -> anyhow::Result<Vec<Config>> {
    let mut out = Vec::new();
    for builtin in Preset::builtin() {
        let path = dir.join(format!("{}.ron", builtin.name));
        if !path.exists() {
            continue;
        }
        let mut preset = crate::engine::load_preset(&path.to_string_lossy())?;
        preset.name = format!("{}+calibrated", builtin.name);
        for supplied_normals in [true, false] {
            out.push(Config {
                settings: preset.settings,
                preset: preset.clone(),
                supplied_normals,
                depth: DepthPrecision::F32,
                calibrated: true,
            });
        }
    }
    Ok(out)
}

/// The built-in preset a configuration's preset is, or is a variant of.
pub fn base_name(name: &str) -> &str {
    name.split('+').next().unwrap_or(name)
}

/// Every preset × blur passes 0..=6 × normals, plus Highest's adaptive limit 0.1..=1.0 at its
/// default blur, with f32 depth storage; and, with `f16`, every preset's defaults with f16
/// depth storage; and every preset's defaults with each of [`VARIANTS`] (f32). `quick`: every
/// preset and variant at its defaults × normals (× f32, f16). The defaults come first, so an
/// interrupted run has measured them.
pub fn all(quick: bool, f16: bool) -> Vec<Config> {
    let mut defaults = Vec::new();
    let mut variants = Vec::new();
    let mut sweeps = Vec::new();
    for preset in Preset::builtin() {
        for supplied_normals in [true, false] {
            for variant in VARIANTS {
                let preset = variant_of(&preset, variant);
                variants.push(Config {
                    settings: preset.settings,
                    preset,
                    supplied_normals,
                    depth: DepthPrecision::F32,
                    calibrated: false,
                });
            }
        }
        for supplied_normals in [true, false] {
            let config = |settings: Settings| Config {
                preset: preset.clone(),
                settings,
                supplied_normals,
                depth: DepthPrecision::F32,
                calibrated: false,
            };
            defaults.push(config(preset.settings));
            if f16 {
                defaults.push(Config {
                    depth: DepthPrecision::F16,
                    ..config(preset.settings)
                });
            }
            if quick {
                continue;
            }
            for blur in 0..=assao_model::kernel::MAX_BLUR_PASSES {
                let mut s = preset.settings;
                s.blur_pass_count = blur;
                if s != preset.settings {
                    sweeps.push(config(s));
                }
            }
            if preset.features.contains(assao_model::Features::ADAPTIVE) {
                for tenth in 1..=10 {
                    let mut s = preset.settings;
                    s.adaptive_quality_limit = tenth as f32 / 10.0;
                    if s != preset.settings {
                        sweeps.push(config(s));
                    }
                }
            }
        }
    }
    defaults.extend(variants);
    defaults.extend(sweeps);
    defaults
}

/// The configurations of the named presets (`--presets`, checked by [`check_presets`];
/// empty: all of them), in their order.
pub fn only_presets(configs: Vec<Config>, names: &[String]) -> Vec<Config> {
    if names.is_empty() {
        return configs;
    }
    configs
        .into_iter()
        .filter(|c| names.iter().any(|n| n.trim() == base_name(&c.preset.name)))
        .collect()
}

/// Every name in `names` is a built-in preset's, or the error names the first that is not
/// and lists the valid ones (checked before `assao bench` opens a device).
pub fn check_presets(names: &[String]) -> anyhow::Result<()> {
    let known: Vec<String> = Preset::builtin().into_iter().map(|p| p.name).collect();
    match names.iter().find(|n| !known.iter().any(|k| k == n.trim())) {
        Some(bad) => anyhow::bail!(
            "--presets {bad}: not a built-in preset (valid: {})",
            known.join(", ")
        ),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_calibrated_preset_is_measured_at_its_settings_against_its_presets_radius() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("high.ron"),
            r#"(base: "high", settings: (radius: 2.0, shadow_multiplier: 1.5, shadow_power: 1.2))"#,
        )
        .unwrap();
        let found = calibrated(dir.path()).unwrap();
        assert_eq!(found.len(), 2, "both normal sources");
        let c = &found[0];
        assert!(c.calibrated && c.preset.name == "high+calibrated");
        assert_eq!(base_name(&c.preset.name), "high");
        let high = Preset::builtin_named("high").unwrap();
        assert_eq!(
            c.truth_radius(),
            high.settings.radius as f64 * high.radius_multiplier as f64
        );
        let e = c.error_settings(&c.settings);
        assert_eq!(
            (e.radius, e.shadow_multiplier, e.shadow_power),
            (2.0, 1.5, 1.2)
        );
        assert!(e.fade_out_from > 1e19 && e.fade_out_to > 1e19);
        // An original preset's errors use the comparable settings.
        let original = &all(true, false)[0];
        assert_eq!(
            original.error_settings(&original.settings).shadow_power,
            1.0
        );
        // A broken file is an error naming it.
        std::fs::write(dir.path().join("low.ron"), "(base: \"nope\")").unwrap();
        let err = format!("{:#}", calibrated(dir.path()).unwrap_err());
        assert!(err.contains("low.ron"), "{err}");
    }

    #[test]
    fn only_presets_keeps_the_named_ones_in_order_and_names_the_valid_ones() {
        let all = all(true, true);
        assert_eq!(only_presets(all.clone(), &[]).len(), all.len());
        let some = only_presets(all, &["highest".into(), "lowest".into()]);
        let names: Vec<&str> = some.iter().map(|c| c.preset.name.as_str()).collect();
        // Two presets × two normal sources × two depth precisions, Lowest first; then each
        // variant of the two at f32.
        assert_eq!(names.len(), 8 + 4 * VARIANTS.len());
        assert!(names[..4].iter().all(|n| *n == "lowest"));
        assert!(names[4..8].iter().all(|n| *n == "highest"));
        assert!(names[8..].iter().all(|n| base_name(n) != *n), "{names:?}");
        assert!(check_presets(&["highest".into(), " lowest".into()]).is_ok());
        let err = check_presets(&["low".into(), "ultra".into()])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("--presets ultra") && err.contains("lowest, low, medium, high, highest"),
            "{err}"
        );
    }
}
