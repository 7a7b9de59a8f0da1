//! The diagnosis in `assao fit`'s report: where the fitted preset's held-out error comes
//! from (bias, tone curve, sampling, the estimator's model).

use super::data::{self, Role, SceneData};
use anyhow::Result;
use assao_model::{Preset, Settings};
use assao_reference::metrics::{self, Stats};

/// What is left of the fitted preset's error on the held-out scenes, and where it comes from;
/// every figure over all their interior pixels at once.
pub struct Diagnosis {
    /// The fitted output against the truth.
    pub pooled: Stats,
    /// The converged estimator under the fitted settings against the truth: the error that
    /// more taps would not remove.
    pub converged: Stats,
    /// The fitted output against that converged estimator: sampling (taps, blur, detail AO).
    pub sampling: Stats,
    /// The RMSE left after the best correction of each output value (the truth's mean over
    /// the pixels with that 8-bit value): what no tone curve applied to the fitted output can
    /// go below (strength, power and clamp act much like one; radius, threshold and detail do
    /// not). Optimistic: fitted on the very pixels it is measured on.
    pub remap_floor: f64,
    /// The darkest visibility the fitted settings can output, `(1 − min(strength, clamp))^power`
    /// (for an obscurance of at most 1).
    pub darkest: f64,
    /// The share of the held-out pixels whose truth is darker than that, and the share of the
    /// held-out squared error they make.
    pub darker_held_out: (f64, f64),
    /// The share of the fit scenes' pixels whose truth is darker than that.
    pub darker_fit: f64,
}

/// The darkest visibility `settings` can output (spec §4.9 steps 3–4 with an obscurance of 1).
pub fn darkest(settings: &Settings) -> f64 {
    let strength =
        (assao_model::kernel::SHADOW_STRENGTH_SCALE * settings.shadow_multiplier).clamp(0.0, 10.0);
    let a = strength.min(settings.shadow_clamp.clamp(0.0, 1.0));
    f64::from(assao_reference::oracle::safe_pow(
        1.0 - a,
        settings.shadow_power.clamp(0.0, 10.0),
    ))
}

/// Over the pixels `mask` keeps (truth not NaN): the share whose truth is below `level`, and
/// their share of the squared error of `ao` (`None`: only the first).
fn darker_than(level: f64, ao: Option<&[f32]>, truth: &[f32], mask: &[bool]) -> (f64, f64) {
    let (mut n, mut below, mut sse, mut sse_below) = (0usize, 0usize, 0f64, 0f64);
    for (i, (&t, _)) in truth.iter().zip(mask).enumerate().filter(|(_, (_, &m))| m) {
        if t.is_nan() {
            continue;
        }
        let e = ao.map_or(0.0, |a| (f64::from(a[i]) - f64::from(t)).powi(2));
        n += 1;
        sse += e;
        if f64::from(t) < level {
            below += 1;
            sse_below += e;
        }
    }
    (
        below as f64 / n.max(1) as f64,
        if sse > 0.0 { sse_below / sse } else { 0.0 },
    )
}

/// The RMSE left after replacing each output byte's pixels by their mean truth.
fn remap_floor(ao: &[f32], truth: &[f32], mask: &[bool]) -> f64 {
    let mut bins = [(0u64, 0f64, 0f64); 256];
    let mut n = 0u64;
    for ((&a, &t), _) in ao.iter().zip(truth).zip(mask).filter(|(_, &m)| m) {
        if a.is_nan() || t.is_nan() {
            continue;
        }
        let b = &mut bins[(a.clamp(0.0, 1.0) * 255.0).round() as usize];
        let t = f64::from(t);
        *b = (b.0 + 1, b.1 + t, b.2 + t * t);
        n += 1;
    }
    let sse: f64 = bins
        .iter()
        .filter(|b| b.0 > 0)
        .map(|&(k, s, sq)| (sq - s * s / k as f64).max(0.0))
        .sum();
    (sse / n.max(1) as f64).sqrt()
}

/// The diagnosis of `fitted` on the scenes `held` (indices into `scenes` and `truths`).
pub fn diagnose(
    preset: &Preset,
    fitted: &Settings,
    scenes: &[SceneData],
    truths: &[Vec<f32>],
    held: &[usize],
    taps: u32,
) -> Result<Diagnosis> {
    let images = data::parallel(held.len(), |k| -> Result<(Vec<f32>, Vec<f32>)> {
        let s = &scenes[held[k]];
        Ok((s.ao(preset, fitted)?, s.converged(preset, fitted, taps)?))
    });
    let (mut ao_all, mut converged_all, mut truth_all, mut mask_all) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (k, images) in images.into_iter().enumerate() {
        let (ao, converged) = images?;
        let s = &scenes[held[k]];
        ao_all.extend(ao);
        converged_all.extend(converged);
        truth_all.extend_from_slice(&truths[held[k]]);
        mask_all.extend_from_slice(&s.interior);
    }
    let stats = |a: &[f32], b: &[f32]| {
        metrics::compare(a, b, &mask_all).expect("equal lengths by construction")
    };
    let level = darkest(fitted);
    let (mut fit_truth, mut fit_mask) = (Vec::new(), Vec::new());
    for (s, t) in scenes.iter().zip(truths) {
        if s.role == Role::Fit {
            fit_truth.extend_from_slice(t);
            fit_mask.extend_from_slice(&s.interior);
        }
    }
    Ok(Diagnosis {
        darkest: level,
        darker_held_out: darker_than(level, Some(&ao_all), &truth_all, &mask_all),
        darker_fit: darker_than(level, None, &fit_truth, &fit_mask).0,
        pooled: stats(&ao_all, &truth_all),
        converged: stats(&converged_all, &truth_all),
        sampling: stats(&ao_all, &converged_all),
        remap_floor: remap_floor(&ao_all, &truth_all, &mask_all),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_remap_floor_is_zero_for_a_function_of_the_output_and_the_spread_otherwise() {
        let ao = [0.2, 0.2, 0.6, 0.6];
        let mask = [true; 4];
        assert_eq!(remap_floor(&ao, &[0.1, 0.1, 0.9, 0.9], &mask), 0.0);
        // Within each value, truths 0.0 and 0.2: 0.1 from their mean.
        let floor = remap_floor(&ao, &[0.0, 0.2, 0.5, 0.7], &mask);
        assert!((floor - 0.1).abs() < 1e-6, "{floor}");
    }

    #[test]
    fn the_darkest_output_follows_strength_clamp_and_power() {
        let s = Settings {
            shadow_multiplier: 1.0,
            shadow_clamp: 0.5,
            shadow_power: 2.0,
            ..Settings::default()
        };
        assert!((darkest(&s) - 0.25).abs() < 1e-6);
        let weak = Settings {
            shadow_multiplier: 0.1 / assao_model::kernel::SHADOW_STRENGTH_SCALE,
            shadow_power: 1.0,
            ..s
        };
        assert!((darkest(&weak) - 0.9).abs() < 1e-6);
        let (share, error_share) =
            darker_than(0.5, Some(&[0.5, 0.5]), &[0.25, 0.75], &[true, true]);
        assert_eq!((share, error_share), (0.5, 0.5));
    }
}
