//! The fused diagnosis per tyre pattern (each of the 15 sets of deflated tyres) and level:
//! the share of runs isolated within 10, 20 and 30 min of driving, and the worst pattern of
//! each level.

use serde::Serialize;

use crate::evaluate_cmd::{RunResult, Wrong};

/// One tyre pattern at one level.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PatternFigures {
    /// The deflated tyres (`fl+rr`).
    pub wheels: String,
    /// The loss, %.
    pub level_pct: u32,
    /// Runs.
    pub runs: usize,
    /// Share detected within 10 min of driving and isolated.
    pub isolated_10min: f64,
    /// The same within 20 min.
    pub isolated_20min: f64,
    /// The same within 30 min.
    pub isolated_30min: f64,
}

/// The fused figures of every pattern and level, in the order the runs first show them.
pub(crate) fn figures(results: &[RunResult]) -> Vec<PatternFigures> {
    let mut keys = Vec::new();
    for r in results {
        if let Wrong::Tyres(set, pct) = r.wrong
            && !keys.contains(&(set, pct))
        {
            keys.push((set, pct));
        }
    }
    keys.into_iter()
        .map(|(set, pct)| {
            let runs: Vec<_> = results
                .iter()
                .filter(|r| r.wrong == Wrong::Tyres(set, pct))
                .filter_map(|r| r.verdicts.first())
                .collect();
            let n = runs.len().max(1) as f64;
            let within = |limit_s: f64| {
                runs.iter()
                    .filter(|v| v.isolated && v.detect_s.is_some_and(|d| d <= limit_s))
                    .count() as f64
                    / n
            };
            PatternFigures {
                wheels: set.to_string(),
                level_pct: pct,
                runs: runs.len(),
                isolated_10min: within(600.0),
                isolated_20min: within(1200.0),
                isolated_30min: within(1800.0),
            }
        })
        .collect()
}

/// Prints, per level, the worst pattern within 10, 20 and 30 min.
pub(crate) fn print(rows: &[PatternFigures]) {
    println!("fused, the worst of the tyre patterns per level (isolated within the time):");
    let mut levels: Vec<u32> = rows.iter().map(|r| r.level_pct).collect();
    levels.sort_unstable();
    levels.dedup();
    for level in levels {
        let at: Vec<&PatternFigures> = rows.iter().filter(|r| r.level_pct == level).collect();
        let worst = |f: fn(&PatternFigures) -> f64| {
            at.iter()
                .min_by(|a, b| f(a).total_cmp(&f(b)))
                .map_or("-".to_string(), |r| {
                    format!("{:.0}% ({})", f(r) * 100.0, r.wheels)
                })
        };
        println!(
            "  -{level} %: {} patterns, runs {}: 10 min {}, 20 min {}, 30 min {}",
            at.len(),
            at.iter().map(|r| r.runs).sum::<usize>(),
            worst(|r| r.isolated_10min),
            worst(|r| r.isolated_20min),
            worst(|r| r.isolated_30min),
        );
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;
    use crate::evaluate_cmd::Verdict;
    use itpms_core::{Wheel, WheelSet};

    pub(crate) fn run(wrong: Wrong, detect_s: Option<f64>, isolated: bool) -> RunResult {
        RunResult {
            wrong,
            seed: 1,
            fused_named: WheelSet::EMPTY,
            named: vec![WheelSet::EMPTY],
            verdicts: vec![Verdict {
                false_alarm: false,
                detect_s,
                isolated,
            }],
            clean_hours: 0.0,
            samples: Vec::new(),
            estimates: Vec::new(),
        }
    }

    #[test]
    fn each_pattern_counts_its_runs_isolated_within_each_time() {
        let fl = WheelSet::single(Wheel::FL);
        let rr = WheelSet::single(Wheel::RR);
        let results = [
            run(Wrong::Tyres(fl, 15), Some(300.0), true),
            run(Wrong::Tyres(fl, 15), Some(900.0), true),
            run(Wrong::Tyres(fl, 15), Some(1500.0), true),
            run(Wrong::Tyres(fl, 15), Some(100.0), false),
            run(Wrong::Tyres(rr, 15), Some(100.0), true),
            run(Wrong::Nothing, None, false),
        ];
        let rows = figures(&results);
        assert_eq!(rows.len(), 2);
        let first = &rows[0];
        assert_eq!(
            (first.wheels.as_str(), first.level_pct, first.runs),
            ("fl", 15, 4)
        );
        assert!((first.isolated_10min - 0.25).abs() < 1e-12);
        assert!((first.isolated_20min - 0.5).abs() < 1e-12);
        assert!((first.isolated_30min - 0.75).abs() < 1e-12);
        assert!((rows[1].isolated_10min - 1.0).abs() < 1e-12);
    }
}
