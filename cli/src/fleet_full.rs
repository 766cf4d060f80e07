//! `itpms evaluate --fleet --suite full`: every tyre pattern at -15, -20 and -25 % on each
//! selected variant of the fleet (and spring -30 % and damper -50 % on every corner of those
//! with body accelerometers), the fused diagnosis's figures per half (the tuning half's
//! even variants, on which parameters are chosen, and the test half's odd ones): per
//! scenario class, the worst tyre pattern of each level within 10, 20 and 30 min, and the
//! estimated loss.

use itpms_detectors::Config;
use itpms_sim::fleet::{Half, Variant};
use serde::Serialize;

use crate::evaluate_cmd::{
    EvaluateArgs, FULL_LEVELS, Figures, RunResult, class_figures, print_figures,
    suspension_scenarios, tyre_scenarios,
};
use crate::magnitude::MagnitudeFigures;
use crate::patterns::PatternFigures;
use itpms_core::Wheel;

/// The figures of one half.
#[derive(Debug, Serialize)]
pub struct FullHalf {
    /// Which half.
    pub half: Half,
    /// Its variants that ran.
    pub variants: Vec<usize>,
    /// The fused figures per scenario class (pattern and level).
    pub by_class: Vec<Figures>,
    /// The fused figures per tyre pattern and level.
    pub patterns: Vec<PatternFigures>,
    /// The fused finding's estimated loss per level.
    pub magnitude: Vec<MagnitudeFigures>,
}

/// The JSON document of `itpms evaluate --fleet --suite full --json`.
#[derive(Debug, Serialize)]
pub struct FullFleetEvaluation {
    /// `full`.
    pub suite: &'static str,
    /// Seeds per pattern, level and variant.
    pub seeds: u64,
    /// Per half that ran.
    pub halves: Vec<FullHalf>,
}

/// Runs the matrix on `variants` (their configurations in `configs`).
pub fn run(args: &EvaluateArgs, variants: &[Variant], configs: &[Config]) -> Result<(), String> {
    if !(1..=99).contains(&args.seeds) {
        return Err(format!(
            "--seeds {}: 1 to 99 seeds per pattern, level and vehicle on the fleet",
            args.seeds
        ));
    }
    let results = crate::fleet_eval::run_on_variants(configs, |i| {
        variants
            .get(i)
            .map(|v| {
                let first = args.first_seed + 2_000_000 + 1000 * v.number as u64;
                let (mut runs, mut seed) =
                    tyre_scenarios(&FULL_LEVELS, args.seeds, first, &v.vehicle);
                // Spring and damper faults on the cars with body accelerometers.
                if v.vehicle.sensors.chassis_sensors {
                    runs.extend(
                        suspension_scenarios(&Wheel::ALL, args.seeds, &mut seed, &v.vehicle)
                            .unwrap_or_default(),
                    );
                }
                runs
            })
            .unwrap_or_default()
    })?;
    let mut by_half: Vec<(Half, Vec<usize>, Vec<RunResult>)> = [Half::Tuning, Half::Test]
        .into_iter()
        .map(|h| (h, Vec::new(), Vec::new()))
        .collect();
    for (i, r) in results {
        let Some(v) = variants.get(i) else { continue };
        if let Some((_, numbers, runs)) = by_half.iter_mut().find(|(h, ..)| *h == v.half) {
            if !numbers.contains(&v.number) {
                numbers.push(v.number);
            }
            runs.push(r);
        }
    }
    let mut halves = Vec::new();
    for (half, variants, runs) in by_half.into_iter().filter(|(.., r)| !r.is_empty()) {
        println!(
            "itpms evaluate --fleet --suite full, {} half: {} runs on variants {variants:?}",
            format!("{half:?}").to_lowercase(),
            runs.len()
        );
        let by_class = class_figures(&["fused"], &runs)
            .remove("fused")
            .unwrap_or_default();
        print_figures("fused, per scenario class:", &by_class);
        let patterns = crate::patterns::figures(&runs);
        crate::patterns::print(&patterns);
        let magnitude = crate::magnitude::figures(&["fused"], &runs);
        crate::magnitude::print(&magnitude);
        halves.push(FullHalf {
            half,
            variants,
            by_class,
            patterns,
            magnitude,
        });
    }
    let doc = FullFleetEvaluation {
        suite: "full",
        seeds: args.seeds,
        halves,
    };
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}
