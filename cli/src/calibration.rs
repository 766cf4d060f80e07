//! Calibration of each detector's deflation evidence: whether its weighted increments are
//! log-likelihood ratios on the scale the fusion adds them on.
//!
//! A log-likelihood ratio `l = ln p1(x) / p0(x)` of independent observations satisfies
//! `E0[e^l] = 1` under no fault and `E1[e^-l] = 1` under the fault. Page's CUSUM on it then
//! crosses a level `h` from any start with probability at most `e^-h` (Lundberg's
//! inequality), so each increment can start at most one such crossing: the false-alarm rate
//! it promises is at most `n e^-h` for `n` increments. For increments of any other scale the
//! crossing probability is about `e^-c h`, with `c` the positive root of `E0[e^(c l)] = 1`
//! (the adjustment coefficient of ruin theory): `c` = 1 for calibrated evidence, `c` < 1 for
//! evidence more confident than it should be (it crosses the level more often than it
//! promises), `c` > 1 for evidence less confident (slower than it could be). For Gaussian
//! increments of mean `-m` and variance `s^2` under no fault, `c = 2 m / s^2`.

use serde::Serialize;

/// The grid of scales `c` at which `mean(e^(c l))` is accumulated: 0.02 to 5.0, 10 % apart.
const GRID: usize = 59;
/// Increments are clamped to this magnitude for the exponential moments (a larger one
/// alone decides, whatever its exact size).
const CLAMP: f64 = 60.0;

fn grid_c(k: usize) -> f64 {
    0.02 * 1.1f64.powi(k as i32)
}

/// Streaming moments of one set of increments: their count and sum, and `sum e^(c l)` on
/// the grid of `c` (constant memory, however long the drive).
#[derive(Clone, Debug)]
pub(crate) struct Moments {
    n: u64,
    sum: f64,
    sum_exp: [f64; GRID],
    /// `sum e^-l` (the H1 identity).
    sum_exp_neg: f64,
    /// `sum e^l` (the H0 identity).
    sum_exp_pos: f64,
}

impl Default for Moments {
    fn default() -> Self {
        Moments {
            n: 0,
            sum: 0.0,
            sum_exp: [0.0; GRID],
            sum_exp_neg: 0.0,
            sum_exp_pos: 0.0,
        }
    }
}

impl Moments {
    /// Adds one increment (non-finite ones are ignored).
    pub(crate) fn push(&mut self, l: f64) {
        if !l.is_finite() {
            return;
        }
        self.n += 1;
        self.sum += l;
        let x = l.clamp(-CLAMP, CLAMP);
        for (k, s) in self.sum_exp.iter_mut().enumerate() {
            *s += (grid_c(k) * x).exp();
        }
        self.sum_exp_pos += x.exp();
        self.sum_exp_neg += (-x).exp();
    }

    fn merge(&mut self, o: &Moments) {
        self.n += o.n;
        self.sum += o.sum;
        for (a, b) in self.sum_exp.iter_mut().zip(&o.sum_exp) {
            *a += b;
        }
        self.sum_exp_pos += o.sum_exp_pos;
        self.sum_exp_neg += o.sum_exp_neg;
    }

    fn mean_exp(&self, sum: f64) -> Option<f64> {
        (self.n > 0).then(|| sum / self.n as f64)
    }

    /// The positive root `c` of `mean(e^(c l)) = 1`, interpolated on the grid in `ln c`;
    /// `None` unless the mean is negative and the root lies within the grid.
    pub(crate) fn adjustment(&self) -> Option<f64> {
        if self.n == 0 || self.sum >= 0.0 {
            return None;
        }
        let g = |k: usize| {
            self.sum_exp
                .get(k)
                .map_or(f64::NAN, |s| (s / self.n as f64).ln())
        };
        // g is convex in c, 0 at c = 0 and falling there: the root is where it turns
        // positive.
        let k = (1..GRID).find(|&k| g(k) >= 0.0 && g(k - 1) < 0.0)?;
        let (c0, c1) = (grid_c(k - 1).ln(), grid_c(k).ln());
        let (g0, g1) = (g(k - 1), g(k));
        Some((c0 + (c1 - c0) * (-g0) / (g1 - g0)).exp())
    }
}

/// The road-class groups of [`Samples::h0_by_road`].
pub(crate) const ROAD_GROUPS: [&str; 3] = ["A-B", "C", "D-F"];

/// The group of a road class (`None`: not yet estimated, counted as average).
pub(crate) fn road_group(class: Option<itpms_core::RoadClass>) -> usize {
    use itpms_core::RoadClass;
    match class {
        Some(RoadClass::A | RoadClass::B) => 0,
        Some(RoadClass::C) | None => 1,
        Some(_) => 2,
    }
}

/// A detector's weighted deflation increments, split by truth.
#[derive(Clone, Debug, Default)]
pub(crate) struct Samples {
    /// Every wheel's increments without a fault on it (fault-free runs, before the onset).
    pub(crate) h0: Moments,
    /// Wheel-hours of driving those came from.
    pub(crate) h0_wheel_hours: f64,
    /// The same split by the road class the supervisor's context estimated
    /// ([`ROAD_GROUPS`]).
    pub(crate) h0_by_road: [Moments; 3],
    /// The deflated wheels' increments after the deflation was complete.
    pub(crate) h1: Moments,
    /// Wheel-hours of driving those came from.
    pub(crate) h1_wheel_hours: f64,
}

impl Samples {
    /// Adds another run's samples.
    pub(crate) fn merge(&mut self, other: &Samples) {
        self.h0.merge(&other.h0);
        for (a, b) in self.h0_by_road.iter_mut().zip(&other.h0_by_road) {
            a.merge(b);
        }
        self.h1.merge(&other.h1);
        self.h0_wheel_hours += other.h0_wheel_hours;
        self.h1_wheel_hours += other.h1_wheel_hours;
    }
}

/// What one detector's evidence is worth, measured.
#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    /// The detector's tag.
    pub name: String,
    /// Non-zero increments per wheel-hour without a fault.
    pub h0_increments_per_wheel_hour: f64,
    /// Mean sum of increments per wheel-hour without a fault (negative for evidence that
    /// drifts the right way).
    pub h0_llr_per_wheel_hour: f64,
    /// Mean sum of increments per wheel-hour on a deflated wheel (positive).
    pub h1_llr_per_wheel_hour: Option<f64>,
    /// `E0[e^l]` over the increments (1 for a log-likelihood ratio).
    pub h0_mean_exp: Option<f64>,
    /// `E1[e^-l]` over the increments on deflated wheels (1 for a log-likelihood ratio).
    pub h1_mean_exp_neg: Option<f64>,
    /// The adjustment coefficient `c` (1: calibrated; below 1: over-confident).
    pub adjustment: Option<f64>,
    /// `c` per road-class group (A-B, C, D-F, as the supervisor's context estimated the
    /// class): whether the scale holds on every road.
    pub adjustment_by_road: Vec<Option<f64>>,
    /// False crossings of the decision level per 1000 h that the scale promises at most
    /// (`n e^-h` per wheel, four wheels).
    pub promised_crossings_per_1000h: f64,
    /// The same implied by the measured scale (`n e^-c h`).
    pub implied_crossings_per_1000h: Option<f64>,
}

/// The calibration of detector `name` from its samples, against the decision level `level`.
pub(crate) fn calibrate(name: &str, s: &Samples, level: f64) -> Calibration {
    let per = |n: f64, hours: f64| if hours > 0.0 { n / hours } else { 0.0 };
    let rate = per(s.h0.n as f64, s.h0_wheel_hours);
    let adjustment = s.h0.adjustment();
    // Four wheels, 1000 h.
    let crossings = |c: f64| 4.0 * 1000.0 * rate * (-c * level).exp();
    Calibration {
        name: name.to_string(),
        h0_increments_per_wheel_hour: rate,
        h0_llr_per_wheel_hour: per(s.h0.sum, s.h0_wheel_hours),
        h1_llr_per_wheel_hour: (s.h1_wheel_hours > 0.0).then(|| per(s.h1.sum, s.h1_wheel_hours)),
        h0_mean_exp: s.h0.mean_exp(s.h0.sum_exp_pos),
        h1_mean_exp_neg: s.h1.mean_exp(s.h1.sum_exp_neg),
        adjustment,
        adjustment_by_road: s.h0_by_road.iter().map(Moments::adjustment).collect(),
        promised_crossings_per_1000h: crossings(1.0),
        implied_crossings_per_1000h: adjustment.map(crossings),
    }
}

/// Prints the calibration table.
pub(crate) fn print(rows: &[Calibration], level: f64) {
    println!(
        "calibration of the deflation evidence (per wheel-hour; decision level {level}; c = 1 calibrated, < 1 over-confident):"
    );
    println!(
        "  {:<20} {:>10} {:>10} {:>10} {:>9} {:>9} {:>7} {:>14} {:>14}",
        "",
        "incr/h",
        "H0 llr/h",
        "H1 llr/h",
        "E0[e^l]",
        "E1[e^-l]",
        "c",
        "promised/1000h",
        "implied/1000h"
    );
    let opt =
        |x: Option<f64>, digits: usize| x.map_or("-".to_string(), |v| format!("{v:.digits$}"));
    for c in rows {
        println!(
            "  {:<20} {:>10.1} {:>10.1} {:>10} {:>9} {:>9} {:>7} {:>14.3} {:>14}",
            c.name,
            c.h0_increments_per_wheel_hour,
            c.h0_llr_per_wheel_hour,
            opt(c.h1_llr_per_wheel_hour, 1),
            opt(c.h0_mean_exp, 3),
            opt(c.h1_mean_exp_neg, 3),
            opt(c.adjustment, 2),
            c.promised_crossings_per_1000h,
            opt(c.implied_crossings_per_1000h, 3),
        );
    }
    print!("  c by road class (the context's estimate):");
    for c in rows {
        let cells: Vec<String> = ROAD_GROUPS
            .iter()
            .zip(&c.adjustment_by_road)
            .map(|(g, a)| format!("{g} {}", opt(*a, 2)))
            .collect();
        print!("  {}: {}", c.name, cells.join(", "));
    }
    println!();
}

/// One party's deflation decisions at the end of the runs against the truth, counted per
/// wheel over the tyre-fault and fault-free runs (decided vs true).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Reliability {
    /// `fused` or a detector's tag.
    pub party: String,
    /// Deflated wheels it decided.
    pub decided_deflated: usize,
    /// Wheels without a fault it decided.
    pub decided_healthy: usize,
    /// Deflated wheels it did not decide.
    pub missed_deflated: usize,
    /// Wheels without a fault it did not decide.
    pub quiet_healthy: usize,
    /// Share of its decided wheels that were deflated.
    pub precision: Option<f64>,
    /// Share of the deflated wheels it decided.
    pub recall: Option<f64>,
}

/// Every party's [`Reliability`] (`parties[0]` fused, then the detectors in order).
pub(crate) fn reliability(
    parties: &[&str],
    results: &[crate::evaluate_cmd::RunResult],
) -> Vec<Reliability> {
    use crate::evaluate_cmd::Wrong;
    use itpms_core::Wheel;
    parties
        .iter()
        .enumerate()
        .map(|(i, party)| {
            let mut r = Reliability {
                party: (*party).to_string(),
                ..Reliability::default()
            };
            for run in results {
                let truth = match run.wrong {
                    Wrong::Tyres(set, _) => set,
                    Wrong::Nothing => itpms_core::WheelSet::EMPTY,
                    _ => continue,
                };
                let Some(named) = run.named.get(i) else {
                    continue;
                };
                for w in Wheel::ALL {
                    match (named.contains(w), truth.contains(w)) {
                        (true, true) => r.decided_deflated += 1,
                        (true, false) => r.decided_healthy += 1,
                        (false, true) => r.missed_deflated += 1,
                        (false, false) => r.quiet_healthy += 1,
                    }
                }
            }
            let share = |a: usize, b: usize| (a + b > 0).then(|| a as f64 / (a + b) as f64);
            r.precision = share(r.decided_deflated, r.decided_healthy);
            r.recall = share(r.decided_deflated, r.missed_deflated);
            r
        })
        .collect()
}

/// Prints the reliability table.
pub(crate) fn print_reliability(rows: &[Reliability]) {
    println!(
        "reliability: deflation decided vs true, per wheel at the end of the tyre-fault and fault-free runs:"
    );
    println!(
        "  {:<20} {:>16} {:>16} {:>16} {:>16} {:>10} {:>8}",
        "",
        "decided+deflated",
        "decided+healthy",
        "missed+deflated",
        "quiet+healthy",
        "precision",
        "recall"
    );
    let pct = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{:.1}%", v * 100.0));
    for r in rows {
        println!(
            "  {:<20} {:>16} {:>16} {:>16} {:>16} {:>10} {:>8}",
            r.party,
            r.decided_deflated,
            r.decided_healthy,
            r.missed_deflated,
            r.quiet_healthy,
            pct(r.precision),
            pct(r.recall)
        );
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;
    use rand_pcg::Pcg64Mcg;

    fn gaussian(mean: f64, sd: f64, n: usize, seed: u64) -> Moments {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let mut m = Moments::default();
        for _ in 0..n {
            m.push(mean + sd * rng.sample::<f64, _>(StandardNormal));
        }
        m
    }

    #[test]
    fn the_adjustment_coefficient_of_gaussian_increments_is_2m_over_s2() {
        // A Gaussian log-likelihood ratio under H0: mean -m, variance 2m, so c = 1, and
        // E0[e^l] = 1.
        let m = gaussian(-0.5, 1.0, 200_000, 1);
        let c = m.adjustment().unwrap();
        assert!((c - 1.0).abs() < 0.03, "{c}");
        assert!((m.mean_exp(m.sum_exp_pos).unwrap() - 1.0).abs() < 0.03);
        // Twice as confident (mean -1, sd 2): c = 1/2.
        let c2 = gaussian(-1.0, 2.0, 200_000, 1).adjustment().unwrap();
        assert!((c2 - 0.5).abs() < 0.015, "{c2}");
        // Mean -0.2, sd 0.5: c = 2 (0.2) / 0.25 = 1.6.
        let c3 = gaussian(-0.2, 0.5, 200_000, 2).adjustment().unwrap();
        assert!((c3 - 1.6).abs() < 0.05, "{c3}");
        // Merging two halves gives the whole.
        let mut a = gaussian(-0.5, 1.0, 100_000, 7);
        a.merge(&gaussian(-0.5, 1.0, 100_000, 8));
        assert!((a.adjustment().unwrap() - 1.0).abs() < 0.03);
    }

    #[test]
    fn no_root_without_a_negative_drift_or_a_positive_increment() {
        let of = |xs: &[f64]| {
            let mut m = Moments::default();
            xs.iter().for_each(|&x| m.push(x));
            m.adjustment()
        };
        assert_eq!(of(&[]), None);
        assert_eq!(of(&[0.5, -0.1]), None);
        assert_eq!(of(&[-0.5, -0.1]), None);
        assert_eq!(of(&[f64::NAN]), None);
    }

    #[test]
    fn reliability_counts_every_wheel_decided_against_the_truth() {
        use crate::evaluate_cmd::{RunResult, Wrong};
        use itpms_core::{Wheel, WheelSet};
        let run = |wrong, named: [WheelSet; 2]| RunResult {
            wrong,
            seed: 1,
            fused_named: named[0],
            named: named.to_vec(),
            verdicts: Vec::new(),
            clean_hours: 1.0,
            samples: Vec::new(),
            estimates: Vec::new(),
        };
        let fl = WheelSet::single(Wheel::FL);
        let both = fl.with(Wheel::FR);
        let results = [
            // A single tyre: fused right, the detector names a second wheel.
            run(Wrong::Tyres(fl, 20), [fl, both]),
            // Fault-free: the detector decides one wheel.
            run(Wrong::Nothing, [WheelSet::EMPTY, fl]),
            // A spring fault is not a deflation run: left out.
            run(Wrong::Spring(Wheel::FL), [fl, fl]),
        ];
        let r = reliability(&["fused", "d"], &results);
        assert_eq!(
            (
                r[0].decided_deflated,
                r[0].decided_healthy,
                r[0].missed_deflated,
                r[0].quiet_healthy
            ),
            (1, 0, 0, 7)
        );
        assert_eq!(r[0].precision, Some(1.0));
        assert_eq!(
            (
                r[1].decided_deflated,
                r[1].decided_healthy,
                r[1].missed_deflated,
                r[1].quiet_healthy
            ),
            (1, 2, 0, 5)
        );
        assert!((r[1].precision.unwrap() - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(r[1].recall, Some(1.0));
    }

    #[test]
    fn the_promised_rate_is_n_e_to_the_minus_h_on_four_wheels() {
        let s = Samples {
            h0: gaussian(-0.5, 1.0, 10_000, 3),
            h0_wheel_hours: 100.0,
            ..Samples::default()
        };
        let c = calibrate("x", &s, 12.0);
        assert!((c.h0_increments_per_wheel_hour - 100.0).abs() < 1e-9);
        let promised = 4.0 * 1000.0 * 100.0 * (-12.0f64).exp();
        assert!((c.promised_crossings_per_1000h - promised).abs() < 1e-9);
        let implied = c.implied_crossings_per_1000h.unwrap();
        assert!(
            implied / promised > 0.5 && implied / promised < 2.0,
            "{implied}"
        );
    }
}
