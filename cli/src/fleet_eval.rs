//! `itpms evaluate --fleet`: the 2- and 3-tyre patterns at -20 % on every variant of the
//! fleet, or with `--suite soak` the soak spread over it (with `--suite full` every pattern
//! at every level: [`crate::fleet_full`]); every figure per half (tuning: the even variants,
//! on which parameters are chosen; test: the odd ones).

use itpms_core::{Pattern, WheelSet};
use itpms_detectors::Config;
use itpms_sim::fleet::{Half, SensorSet, Variant};
use itpms_sim::harness::{fleet_soak_hours, par_map};
use itpms_sim::procedure::{DEFLATION_STOP_S, WARM_SOAK_S, deflation_faults};
use itpms_sim::{Cycle, SimConfig};
use serde::Serialize;

use crate::evaluate_cmd::{
    EvaluateArgs, RunResult, Scenario, Suite, Wrong, decision_threshold, percentile, run_scenario,
};
use crate::fleet_cmd::{fleet_config, progress, variant_configs, variants};
use crate::soak::{SoakJob, check_hours, run_jobs};

/// The deflation of the fleet's multi-tyre patterns, %.
pub const FLEET_DEFLATION_PCT: u32 = 20;
/// Driving time allowed from the deflation's completion to a detection that names exactly
/// the deflated tyres, s.
pub const FLEET_LIMIT_S: f64 = 1200.0;
/// Share of the runs that must be detected and isolated within the limit, in each half.
pub const FLEET_TARGET: f64 = 0.95;

/// One run of the fleet's pattern matrix.
#[derive(Clone, Debug, Serialize)]
pub struct FleetRun {
    /// The vehicle's name.
    pub vehicle: String,
    /// Its number in the fleet.
    pub variant: usize,
    /// Its half.
    pub half: Half,
    /// Its market segment.
    pub segment: &'static str,
    /// The sensors its ECU sees.
    pub sensors: SensorSet,
    /// The pattern (`axle`, `side`, `diagonal`, `three`).
    pub pattern: String,
    /// The deflated tyres.
    pub faulty: String,
    /// Seed of the run.
    pub seed: u64,
    /// What the fused diagnosis named at the end.
    pub named: String,
    /// Driving time from the deflation's completion to the tell-tale, s.
    pub detect_s: Option<f64>,
    /// Detected within the limit with exactly the deflated tyres named.
    pub isolated: bool,
    /// The tell-tale lit before the deflation.
    pub false_alarm: bool,
}

/// The figures of one half.
#[derive(Clone, Debug, Serialize)]
pub struct HalfFigures {
    /// Which half.
    pub half: Half,
    /// Runs.
    pub runs: usize,
    /// Share detected and isolated within the limit.
    pub isolated_rate: f64,
    /// Median detection time of the isolated runs, s of driving.
    pub median_detect_s: Option<f64>,
    /// Their 95th percentile, s of driving.
    pub p95_detect_s: Option<f64>,
}

/// The JSON document `itpms evaluate --fleet --json` writes.
#[derive(Debug, Serialize)]
pub struct FleetEvaluation {
    /// The deflation, %.
    pub deflation_pct: u32,
    /// The limit, s of driving after the deflation.
    pub limit_s: f64,
    /// Whether each half reached the target share.
    pub pass: bool,
    /// Per half.
    pub halves: Vec<HalfFigures>,
    /// Every run.
    pub runs: Vec<FleetRun>,
}

/// Runs `itpms evaluate --fleet`.
pub fn run(args: &EvaluateArgs, config: Config) -> Result<(), String> {
    fleet_config(&config)?;
    let variants = variants(args.vehicles.as_deref())?;
    let configs = variant_configs(&config, &variants)?;
    match args.suite {
        Suite::Soak => soak(args, &variants, &configs),
        Suite::Full => crate::fleet_full::run(args, &variants, &configs),
        Suite::Quick => patterns(args, &variants, &configs),
        Suite::Year => crate::year::run(&variants, &configs, args.days, args.json.as_deref()),
    }
}

/// The soak spread over the fleet.
fn soak(args: &EvaluateArgs, variants: &[Variant], configs: &[Config]) -> Result<(), String> {
    check_hours(args.hours)?;
    let vehicles: Vec<_> = variants.iter().map(|v| v.vehicle.clone()).collect();
    let mut jobs = Vec::new();
    for (label, i, run) in fleet_soak_hours(args.hours, &vehicles) {
        if let (Some(config), Some(v)) = (configs.get(i), variants.get(i)) {
            jobs.push(SoakJob {
                label,
                config,
                half: Some(v.half),
                run,
            });
        }
    }
    run_jobs(&jobs, args.json.as_deref())
}

/// The 2- and 3-tyre patterns at [`FLEET_DEFLATION_PCT`], `seeds` each, on variant `v`.
fn scenarios_of(v: &Variant, seeds: u64) -> Vec<Scenario> {
    let onset = WARM_SOAK_S + 60.0;
    let done = onset + 120.0;
    let fraction = f64::from(FLEET_DEFLATION_PCT) / 100.0;
    let mut out = Vec::new();
    let mut seed = 1_000_000 + 1000 * v.number as u64;
    let multi = WheelSet::all_non_empty().into_iter().filter(|s| {
        matches!(
            s.pattern(),
            Pattern::Axle | Pattern::Side | Pattern::Diagonal | Pattern::Three
        )
    });
    for wheels in multi {
        for _ in 0..seeds {
            seed += 1;
            out.push(Scenario {
                wrong: Wrong::Tyres(wheels, FLEET_DEFLATION_PCT),
                onset_s: onset,
                done_s: done,
                limit_s: FLEET_LIMIT_S,
                run: SimConfig {
                    vehicle: v.vehicle.clone(),
                    cycle: Cycle::Regulation,
                    seed,
                    duration_s: WARM_SOAK_S + DEFLATION_STOP_S + FLEET_LIMIT_S + 120.0,
                    faults: deflation_faults(wheels, fraction),
                    road_class: None,
                    tyres: None,
                    clock_start_s: 0.0,
                },
            });
        }
    }
    out
}

fn record(v: &Variant, r: &RunResult) -> FleetRun {
    let verdict = r.verdicts.first().copied().unwrap_or_default();
    let wheels = r.wrong.wheels();
    FleetRun {
        vehicle: v.vehicle.name.clone(),
        variant: v.number,
        half: v.half,
        segment: v.segment,
        sensors: v.sensors,
        pattern: format!("{:?}", wheels.pattern()).to_lowercase(),
        faulty: wheels.to_string(),
        seed: r.seed,
        named: r.fused_named.to_string(),
        detect_s: verdict.detect_s,
        isolated: verdict.isolated,
        false_alarm: verdict.false_alarm,
    }
}

/// Runs the scenarios `scenarios(i)` of every variant `i` (with its configuration
/// `configs[i]`) in parallel with a progress bar; each result with its variant's index.
pub(crate) fn run_on_variants(
    configs: &[Config],
    scenarios: impl Fn(usize) -> Vec<Scenario>,
) -> Result<Vec<(usize, RunResult)>, String> {
    let mut jobs = Vec::new();
    for (i, c) in configs.iter().enumerate() {
        let threshold = decision_threshold(c);
        jobs.extend(scenarios(i).into_iter().map(|s| (i, threshold, s)));
    }
    let bar = progress(jobs.len(), "runs")?;
    let results = par_map(&jobs, |(i, threshold, s)| {
        let r = configs
            .get(*i)
            .ok_or_else(|| "no configuration".to_string())
            .and_then(|c| run_scenario(s, c, *threshold));
        bar.inc(1);
        r.map(|r| (*i, r))
    });
    bar.finish_and_clear();
    results.into_iter().collect()
}

/// The pattern matrix over the fleet.
fn patterns(args: &EvaluateArgs, variants: &[Variant], configs: &[Config]) -> Result<(), String> {
    if !(1..=99).contains(&args.seeds) {
        return Err(format!(
            "--seeds {}: 1 to 99 seeds per pattern and vehicle on the fleet",
            args.seeds
        ));
    }
    let results = run_on_variants(configs, |i| {
        variants
            .get(i)
            .map(|v| scenarios_of(v, args.seeds))
            .unwrap_or_default()
    })?;
    let mut runs = Vec::with_capacity(results.len());
    for (i, r) in results {
        if let Some(v) = variants.get(i) {
            runs.push(record(v, &r));
        }
    }
    print_patterns(&runs);
    let halves: Vec<HalfFigures> = [Half::Tuning, Half::Test]
        .into_iter()
        .map(|h| half_figures(h, &runs))
        .filter(|f| f.runs > 0)
        .collect();
    let doc = FleetEvaluation {
        deflation_pct: FLEET_DEFLATION_PCT,
        limit_s: FLEET_LIMIT_S,
        pass: halves.iter().all(|h| h.isolated_rate >= FLEET_TARGET),
        halves,
        runs,
    };
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if doc.pass {
        Ok(())
    } else {
        Err(format!(
            "fewer than {:.0} % of a half's runs detected and isolated within {:.0} min",
            FLEET_TARGET * 100.0,
            FLEET_LIMIT_S / 60.0
        ))
    }
}

fn half_figures(half: Half, runs: &[FleetRun]) -> HalfFigures {
    let sub: Vec<&FleetRun> = runs.iter().filter(|r| r.half == half).collect();
    let mut times: Vec<f64> = sub
        .iter()
        .filter(|r| r.isolated)
        .filter_map(|r| r.detect_s)
        .collect();
    times.sort_by(f64::total_cmp);
    HalfFigures {
        half,
        runs: sub.len(),
        isolated_rate: times.len() as f64 / sub.len().max(1) as f64,
        median_detect_s: percentile(&times, 0.5),
        p95_detect_s: percentile(&times, 0.95),
    }
}

/// `isolated/runs (share), median` of the runs `keep` selects in `half`.
fn cell(runs: &[FleetRun], half: Half, keep: &dyn Fn(&FleetRun) -> bool) -> String {
    let sub: Vec<&FleetRun> = runs.iter().filter(|r| r.half == half && keep(r)).collect();
    if sub.is_empty() {
        return "-".into();
    }
    let mut times: Vec<f64> = sub
        .iter()
        .filter(|r| r.isolated)
        .filter_map(|r| r.detect_s)
        .collect();
    times.sort_by(f64::total_cmp);
    let median = percentile(&times, 0.5).map_or("-".into(), |m| format!("{m:.0} s"));
    format!(
        "{}/{} ({:.1} %), {median}",
        times.len(),
        sub.len(),
        times.len() as f64 / sub.len() as f64 * 100.0
    )
}

fn print_patterns(runs: &[FleetRun]) {
    println!(
        "itpms evaluate --fleet: {} runs, 2- and 3-tyre patterns at -{FLEET_DEFLATION_PCT} %, \
         detected and isolated within {:.0} min of driving (isolated/runs, median)",
        runs.len(),
        FLEET_LIMIT_S / 60.0
    );
    println!("  {:<24} {:<28} {:<28}", "", "tuning half", "test half");
    let row = |name: &str, keep: &dyn Fn(&FleetRun) -> bool| {
        println!(
            "  {:<24} {:<28} {:<28}",
            name,
            cell(runs, Half::Tuning, keep),
            cell(runs, Half::Test, keep)
        );
    };
    row("all", &|_| true);
    for p in ["axle", "side", "diagonal", "three"] {
        row(p, &|r| r.pattern == p);
    }
    for s in [
        SensorSet::Esc,
        SensorSet::CanGps,
        SensorSet::Can,
        SensorSet::EscNoGps,
    ] {
        row(&format!("sensors {}", s.name()), &|r| r.sensors == s);
    }
    let mut segments: Vec<&str> = Vec::new();
    for r in runs {
        if !segments.contains(&r.segment) {
            segments.push(r.segment);
        }
    }
    for seg in segments {
        row(seg, &|r| r.segment == seg);
    }
    for r in runs.iter().filter(|r| !r.isolated) {
        println!(
            "  missed: {} ({:?}, {}) {} seed {}: named {} {}",
            r.vehicle,
            r.half,
            r.sensors.name(),
            r.faulty,
            r.seed,
            if r.named.is_empty() { "-" } else { &r.named },
            r.detect_s
                .map_or("not within the limit".to_string(), |t| format!(
                    "at {t:.0} s"
                )),
        );
    }
}
