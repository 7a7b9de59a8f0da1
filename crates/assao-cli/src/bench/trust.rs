//! Whether a measured time may be set against its lower bound: not where it beats the limits
//! the bound was computed from (one was measured low), nor where a limit never settled. The
//! report prints such a bound as "bound not trusted" with the reason, never as a ratio.

use super::limits::Limits;
use super::model::FrameCost;
use super::timing::Timing;
use std::fmt::Write as _;

/// Below this multiple of its lower bound a time beats the limits the bound was computed
/// from, so one of them was measured low: the ratio says nothing and is not printed.
pub const TRUSTED_RATIO: f64 = 0.9;

/// A measured time set against its lower bound.
#[derive(Clone, Debug, PartialEq)]
pub enum Against {
    /// measured / bound, ≥ [`TRUSTED_RATIO`], from limits that settled.
    Ratio(f64),
    /// Why the ratio is not trusted (no commas, quotes or `|`: it is also a CSV field).
    NotTrusted(String),
}

impl Against {
    /// `measured_ms` against `bound_ms`, a bound set mostly by `limited_by`.
    pub fn new(
        measured_ms: f64,
        bound_ms: f64,
        limited_by: &str,
        limits: Option<&Limits>,
    ) -> Against {
        let unsettled = limits.map(Limits::unsettled).unwrap_or_default();
        if !unsettled.is_empty() {
            return Against::NotTrusted(format!(
                "the rounds of the {} limits never agreed within {:.0} %",
                unsettled.join(" and "),
                100.0 * super::limits::AGREEMENT
            ));
        }
        let ratio = measured_ms / bound_ms;
        if ratio >= TRUSTED_RATIO {
            Against::Ratio(ratio)
        } else {
            Against::NotTrusted(format!(
                "measured at {ratio:.2}x its bound: faster than the {limited_by} measured in this run allow (a limit measured low)"
            ))
        }
    }

    /// The table cell: "1.23×" or "bound not trusted".
    pub fn cell(&self, digits: usize) -> String {
        match self {
            Against::Ratio(r) => format!("{r:.digits$}×"),
            Against::NotTrusted(_) => "bound not trusted".to_owned(),
        }
    }

    pub fn reason(&self) -> Option<&str> {
        match self {
            Against::Ratio(_) => None,
            Against::NotTrusted(why) => Some(why),
        }
    }
}

/// Bound in ms of a timing, and its median against it.
pub fn bound(t: &Timing, limits: Option<&Limits>) -> Option<(f64, Against)> {
    let m: &FrameCost = t.model.as_ref()?;
    let ms = m.bound_s * 1e3;
    Some((
        ms,
        Against::new(t.total.median_ms, ms, m.limited_by(), limits),
    ))
}

/// Below a table: every bound it did not trust, grouped by the reason (in the order of
/// first appearance).
pub fn untrusted_list(out: &mut String, untrusted: &[(String, String)]) {
    if untrusted.is_empty() {
        return;
    }
    let mut reasons: Vec<(&str, Vec<&str>)> = Vec::new();
    for (what, why) in untrusted {
        match reasons.iter_mut().find(|(r, _)| r == why) {
            Some((_, whats)) => whats.push(what),
            None => reasons.push((why, vec![what])),
        }
    }
    let _ = writeln!(out, "\nBounds not trusted:\n");
    for (why, whats) in reasons {
        let _ = writeln!(out, "- {}: {why}.", whats.join(", "));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(spread: f64) -> Limits {
        let m = |rate| super::super::limits::Measured {
            rate,
            rounds: 3,
            spread,
        };
        Limits {
            fetch_size: [8, 8],
            fetch_radius: 2.0,
            fetch_rates: vec![super::super::limits::FetchRate {
                format: super::super::limits::FetchFormat::R32Float,
                per_pixel: m(1e9),
                uniform_rotation: m(2e9),
            }],
            store_rates: vec![(super::super::limits::FetchFormat::R16Float, m(1e9))],
            bandwidth: m(1e12),
            copy_bytes: 1 << 20,
            runs: 5,
            settle_seconds: 1.0,
        }
    }

    #[test]
    fn a_time_below_nine_tenths_of_its_bound_is_not_given_a_ratio() {
        let settled = limits(0.01);
        assert_eq!(
            Against::new(1.2, 1.0, "fetch rates", Some(&settled)),
            Against::Ratio(1.2)
        );
        assert_eq!(
            Against::new(0.9, 1.0, "fetch rates", Some(&settled)),
            Against::Ratio(0.9)
        );
        let fast = Against::new(0.55, 1.0, "fetch rates", Some(&settled));
        let why = fast.reason().expect("not trusted");
        assert!(
            why.contains("0.55x") && why.contains("fetch rates"),
            "{why}"
        );
        assert_eq!(fast.cell(2), "bound not trusted");
        // A CSV field: no commas, quotes or bars.
        assert!(!why.contains([',', '"', '|']), "{why}");
        // A NaN ratio (no bound) is not a trusted one either.
        assert!(Against::new(1.0, f64::NAN, "store rates", None)
            .reason()
            .is_some());
    }

    #[test]
    fn limits_whose_rounds_never_agreed_trust_no_bound() {
        let unsettled = limits(0.05);
        let against = Against::new(2.0, 1.0, "fetch rates", Some(&unsettled));
        let why = against.reason().expect("not trusted");
        assert!(
            why.contains("r32float fetches")
                && why.contains("r16float stores")
                && why.contains("memory bandwidth")
                && why.contains("never agreed"),
            "{why}"
        );
        assert!(!why.contains([',', '"', '|']), "{why}");
    }
}
