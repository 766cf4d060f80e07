//! How well the estimated loss matches the truth: per deflation level, the fused finding's
//! estimate and each detector's own, at the end of each run.

use serde::Serialize;

use crate::evaluate_cmd::{RunResult, Wrong};

/// The estimated loss of one run, in percent of the pressure (positive = lost).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LossEstimate {
    /// The estimate, %.
    pub(crate) loss_pct: f64,
    /// Its stated 90 % interval, % (NaN when the party states none).
    pub(crate) low_pct: f64,
    /// See `low_pct`.
    pub(crate) high_pct: f64,
}

impl LossEstimate {
    /// From a relative change and its interval (-0.2 = 20 % lost).
    pub(crate) fn from_change(value: f64, low: f64, high: f64) -> Option<Self> {
        value.is_finite().then(|| LossEstimate {
            loss_pct: -100.0 * value,
            // A lower change is a larger loss.
            low_pct: -100.0 * high,
            high_pct: -100.0 * low,
        })
    }
}

/// One party's loss estimates at one deflation level.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MagnitudeFigures {
    /// `fused` or a detector's tag.
    pub party: String,
    /// The true loss, % of the pressure.
    pub level_pct: u32,
    /// Tyre-fault runs at this level.
    pub runs: usize,
    /// Runs with an estimate at the end (for the fused party: with a tyre finding).
    pub estimated: usize,
    /// Mean absolute error of the estimate, points of percent.
    pub mae_pts: Option<f64>,
    /// Mean error (estimate minus truth), points of percent.
    pub bias_pts: Option<f64>,
    /// Share of the estimated runs whose truth lies in the stated 90 % interval (the fused
    /// finding states one; the detectors' own estimates do not).
    pub coverage: Option<f64>,
}

/// The figures of the party at `index` (0 fused, then each detector) at every level.
fn party(name: &str, results: &[RunResult], index: usize) -> Vec<MagnitudeFigures> {
    let mut levels: Vec<u32> = results
        .iter()
        .filter_map(|r| match r.wrong {
            Wrong::Tyres(_, pct) => Some(pct),
            _ => None,
        })
        .collect();
    levels.sort_unstable();
    levels.dedup();
    levels
        .into_iter()
        .map(|level| {
            let runs: Vec<&RunResult> = results
                .iter()
                .filter(|r| matches!(r.wrong, Wrong::Tyres(_, pct) if pct == level))
                .collect();
            let estimates: Vec<LossEstimate> = runs
                .iter()
                .filter_map(|r| r.estimates.get(index).copied().flatten())
                .collect();
            let truth = f64::from(level);
            let n = estimates.len() as f64;
            let mean = |f: &dyn Fn(&LossEstimate) -> f64| {
                (!estimates.is_empty()).then(|| estimates.iter().map(f).sum::<f64>() / n)
            };
            let stated: Vec<&LossEstimate> = estimates
                .iter()
                .filter(|e| e.low_pct.is_finite() && e.high_pct.is_finite())
                .collect();
            let coverage = (!stated.is_empty()).then(|| {
                stated
                    .iter()
                    .filter(|e| e.low_pct <= truth && truth <= e.high_pct)
                    .count() as f64
                    / stated.len() as f64
            });
            MagnitudeFigures {
                party: name.into(),
                level_pct: level,
                runs: runs.len(),
                estimated: estimates.len(),
                mae_pts: mean(&|e| (e.loss_pct - truth).abs()),
                bias_pts: mean(&|e| e.loss_pct - truth),
                coverage,
            }
        })
        .collect()
}

/// The figures of every party (`parties[0]` fused, then the detectors in order).
pub(crate) fn figures(parties: &[&str], results: &[RunResult]) -> Vec<MagnitudeFigures> {
    parties
        .iter()
        .enumerate()
        .flat_map(|(i, p)| party(p, results, i))
        .collect()
}

/// Prints the table.
pub(crate) fn print(rows: &[MagnitudeFigures]) {
    println!("estimated loss at the end of each tyre-fault run (truth: the deflation level):");
    println!(
        "  {:<22} {:>6} {:>6} {:>10} {:>10} {:>10} {:>10}",
        "", "level", "runs", "estimated", "MAE_pts", "bias_pts", "coverage"
    );
    let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.1}"));
    let share = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{:.1}%", v * 100.0));
    for r in rows {
        println!(
            "  {:<22} {:>5}% {:>6} {:>10} {:>10} {:>10} {:>10}",
            r.party,
            r.level_pct,
            r.runs,
            r.estimated,
            opt(r.mae_pts),
            opt(r.bias_pts),
            share(r.coverage),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_change_becomes_a_loss_with_its_interval_turned_round() {
        let e = LossEstimate::from_change(-0.2, -0.25, -0.15).unwrap();
        assert!((e.loss_pct - 20.0).abs() < 1e-12);
        assert!((e.low_pct - 15.0).abs() < 1e-12);
        assert!((e.high_pct - 25.0).abs() < 1e-12);
        assert!(LossEstimate::from_change(f64::NAN, 0.0, 0.0).is_none());
    }
}
