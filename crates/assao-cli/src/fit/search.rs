//! The search of `assao fit`: coordinate descent over a few settings, each with its own step,
//! which doubles after a move that lowers the objective and halves after one that does not.
//!
//! At each parameter in turn it evaluates the two points one step either side (clamped to
//! the setting's valid range, `Settings::TABLE`), together, and moves to the lower if it is
//! strictly below the current value. When every step is below its parameter's resolution the
//! round has settled; a round that gained more than `ROUND_GAIN` is followed by another with the first steps,
//! and the search stops after one that did not or when the evaluation budget is spent. It is deterministic (the objective is), never
//! returns a point worse than its start, and evaluates no point twice.

use anyhow::Result;
use assao_model::{Features, Preset, Settings};
use std::collections::BTreeMap;

/// One searched setting.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The setting's name in [`Settings::TABLE`].
    pub name: &'static str,
    /// Its valid range, as f32 holds it.
    pub min: f32,
    pub max: f32,
    /// The first step.
    pub step: f32,
    /// Below this step the parameter is settled.
    pub resolution: f32,
}

/// The settings `assao fit` searches, in search order.
pub const SEARCHED: [&str; 6] = [
    "shadow_multiplier",
    "shadow_power",
    "shadow_clamp",
    "radius",
    "horizon_angle_threshold",
    "detail_shadow_strength",
];

/// A round that lowers the objective by more than this (an RMSE) is followed by another.
const ROUND_GAIN: f64 = 1e-4;

/// A step grows to at most this many times its first size.
const MAX_GROWTH: f32 = 4.0;

/// The searched parameters of `preset`, with steps for a start at `start`. Detail strength is
/// left out for presets without detail AO (it has no effect there).
pub fn parameters(preset: &Preset, start: &Settings) -> Vec<Param> {
    SEARCHED
        .iter()
        .filter(|&&name| {
            name != "detail_shadow_strength" || preset.features.contains(Features::DETAIL_AO)
        })
        .map(|&name| {
            let spec = Settings::spec(name).expect("a searched setting is in the table");
            let (step, resolution) = match name {
                // Relative to the scene scale the radius starts at.
                "radius" => {
                    let r = start.radius.max(0.1);
                    (0.25 * r, 0.005 * r)
                }
                "shadow_clamp" | "horizon_angle_threshold" => (0.05, 0.002),
                _ => (0.25, 0.005),
            };
            Param {
                name,
                min: spec.min as f32,
                max: spec.max as f32,
                step,
                resolution,
            }
        })
        .collect()
}

/// Where the search ended.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The lowest point found.
    pub best: Settings,
    pub best_value: f64,
    /// Evaluations spent by the search (the starts not counted).
    pub evaluations: u32,
    /// Every step fell below its resolution before the budget ran out.
    pub settled: bool,
}

/// The memo key of a point: the searched values' bits.
fn key(params: &[Param], s: &Settings) -> Vec<u32> {
    params
        .iter()
        .map(|p| (s.get(p.name).unwrap_or(f64::NAN) as f32).to_bits())
        .collect()
}

/// Minimises `objective` from `start` (already evaluated: `start_value`) over `params`, with
/// at most `budget` evaluations. `objective` gets a batch of points (one or two) and returns
/// their values in order; `progress` hears the evaluations so far and the best value after
/// every batch.
pub fn minimise(
    start: Settings,
    start_value: f64,
    params: &[Param],
    budget: u32,
    objective: &mut dyn FnMut(&[Settings]) -> Result<Vec<f64>>,
    progress: &mut dyn FnMut(u32, f64),
) -> Result<Outcome> {
    let mut memo: BTreeMap<Vec<u32>, f64> = BTreeMap::new();
    memo.insert(key(params, &start), start_value);
    let (mut best, mut best_value) = (start, start_value);
    let mut steps: Vec<f32> = params.iter().map(|p| p.step).collect();
    let mut used = 0u32;
    let mut round_start = start_value;
    loop {
        let mut active = false;
        for (i, p) in params.iter().enumerate() {
            if steps[i] < p.resolution {
                continue;
            }
            active = true;
            let v = best.get(p.name).unwrap_or(0.0) as f32;
            let mut candidates: Vec<Settings> = Vec::new();
            for dir in [1.0f32, -1.0] {
                let moved = (v + dir * steps[i]).clamp(p.min, p.max);
                if moved == v {
                    continue;
                }
                let mut s = best;
                // In range by the clamp; `set` checks it again.
                s.set(p.name, f64::from(moved))?;
                candidates.push(s);
            }
            let mut fresh: Vec<Settings> = candidates
                .iter()
                .filter(|s| !memo.contains_key(&key(params, s)))
                .copied()
                .collect();
            if !fresh.is_empty() && used == budget {
                return Ok(Outcome {
                    best,
                    best_value,
                    evaluations: used,
                    settled: false,
                });
            }
            // The last evaluations of the budget go to the first candidates.
            fresh.truncate((budget - used) as usize);
            if !fresh.is_empty() {
                let values = objective(&fresh)?;
                used += fresh.len() as u32;
                for (s, v) in fresh.iter().zip(values) {
                    memo.insert(key(params, s), v);
                }
            }
            let mut moved = false;
            for s in &candidates {
                let Some(&v) = memo.get(&key(params, s)) else {
                    continue;
                };
                if v < best_value {
                    (best, best_value, moved) = (*s, v, true);
                }
            }
            steps[i] = if moved {
                (steps[i] * 2.0).min(p.step * MAX_GROWTH)
            } else {
                steps[i] * 0.5
            };
            progress(used, best_value);
        }
        if !active {
            // Settled. A round that gained starts again with the first steps, from where it
            // ended (a coordinate search can settle on a ridge that larger steps cross).
            if best_value < round_start - ROUND_GAIN {
                round_start = best_value;
                steps = params.iter().map(|p| p.step).collect();
                continue;
            }
            return Ok(Outcome {
                best,
                best_value,
                evaluations: used,
                settled: true,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> Vec<Param> {
        parameters(
            &Preset::builtin_named("high").unwrap(),
            &Settings::default(),
        )
    }

    /// A bowl with its floor at (multiplier 0.6, power 1.1, radius 0.9), other settings
    /// pulled to their defaults.
    fn bowl(s: &Settings) -> f64 {
        let d = Settings::default();
        let sq = |a: f32, b: f32| f64::from(a - b).powi(2);
        sq(s.shadow_multiplier, 0.6)
            + sq(s.shadow_power, 1.1)
            + sq(s.radius, 0.9)
            + sq(s.shadow_clamp, d.shadow_clamp)
            + sq(s.horizon_angle_threshold, d.horizon_angle_threshold)
            + sq(s.detail_shadow_strength, d.detail_shadow_strength)
    }

    fn run(budget: u32) -> (Outcome, u32) {
        let start = Settings::default();
        let mut calls = 0;
        let mut objective = |points: &[Settings]| {
            calls += points.len() as u32;
            Ok(points.iter().map(bowl).collect())
        };
        let out = minimise(
            start,
            bowl(&start),
            &params(),
            budget,
            &mut objective,
            &mut |_, _| {},
        )
        .unwrap();
        (out, calls)
    }

    #[test]
    fn the_search_finds_a_bowls_floor_within_its_resolution_and_is_repeatable() {
        let (out, calls) = run(1000);
        assert!(out.settled);
        assert_eq!(out.evaluations, calls);
        assert!(
            (out.best.shadow_multiplier - 0.6).abs() < 0.01,
            "{:?}",
            out.best
        );
        assert!((out.best.shadow_power - 1.1).abs() < 0.01, "{:?}", out.best);
        assert!((out.best.radius - 0.9).abs() < 0.01, "{:?}", out.best);
        let (again, _) = run(1000);
        assert_eq!(out.best, again.best);
    }

    #[test]
    fn the_budget_is_kept_and_the_start_is_never_beaten_by_a_worse_point() {
        for budget in [1, 2, 5, 17] {
            let (out, calls) = run(budget);
            assert!(calls <= budget, "{calls} > {budget}");
            assert!(out.best_value <= bowl(&Settings::default()));
        }
        // A start at the floor stays there.
        let floor = Settings {
            shadow_multiplier: 0.6,
            shadow_power: 1.1,
            radius: 0.9,
            ..Settings::default()
        };
        let out = minimise(
            floor,
            bowl(&floor),
            &params(),
            100,
            &mut |p: &[Settings]| Ok(p.iter().map(bowl).collect()),
            &mut |_, _| {},
        )
        .unwrap();
        assert_eq!(out.best, floor);
    }

    #[test]
    fn every_point_stays_in_the_settings_ranges() {
        // A slope that pulls every parameter past its upper end.
        let slope =
            |s: &Settings| -> f64 { -SEARCHED.iter().map(|n| s.get(n).unwrap()).sum::<f64>() };
        let start = Settings::default();
        let mut objective = |points: &[Settings]| {
            for p in points {
                p.validate().unwrap();
            }
            Ok(points.iter().map(slope).collect())
        };
        let out = minimise(
            start,
            slope(&start),
            &params(),
            400,
            &mut objective,
            &mut |_, _| {},
        )
        .unwrap();
        assert_eq!(out.best.shadow_clamp, 1.0);
        assert_eq!(out.best.horizon_angle_threshold, 1.0);
    }

    #[test]
    fn detail_strength_is_searched_only_where_the_preset_has_detail_ao() {
        let names = |p: &str| -> Vec<&str> {
            parameters(&Preset::builtin_named(p).unwrap(), &Settings::default())
                .iter()
                .map(|p| p.name)
                .collect()
        };
        assert_eq!(names("high"), SEARCHED);
        assert!(!names("low").contains(&"detail_shadow_strength"));
    }
}
