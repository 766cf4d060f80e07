//! `itpms evaluate`: the scenario matrix, fused and per detector.

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use itpms_core::{FaultKind, Hypothesis, Wheel, WheelSet};
use itpms_detectors::{Config, Registry};
use itpms_sim::harness::{fault_free_hours, par_map};
use itpms_sim::procedure::{DEFLATION_STOP_S, WARM_SOAK_S, deflation_faults};
use itpms_sim::{Cycle, SimConfig, VehicleDescription};
use itpms_supervisor::{FusionConfig, PerWheelHypothesis};
use serde::Serialize;

use crate::calibration::{Calibration, Samples};
use crate::magnitude::{LossEstimate, MagnitudeFigures};
use itpms_replay::drive;

/// Which scenario matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Suite {
    /// The 15 tyre patterns at 20 %, a spring and a damper fault, 10 fault-free hours.
    Quick,
    /// The 15 tyre patterns at 15, 20 and 25 %, spring and damper faults on every corner,
    /// 50 fault-free hours over every cycle; each fault scenario with `--seeds` seeds.
    Full,
    /// `--hours` of fault-free driving (1000 by default) over every cycle, load, road class
    /// and the off-protocol set: false alarms and time with the malfunction indication lit.
    Soak,
    /// Each fleet vehicle (`--vehicles`, all without it) lives `--days` of drives: tread
    /// wear, the seasons' temperatures, diffusion and a slow leak, tyre service; the
    /// supervisor stored at every ignition off and restored at the next start.
    Year,
}

/// Arguments of `itpms evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Scenario matrix.
    #[arg(long, value_enum, default_value = "quick")]
    pub suite: Suite,
    /// Only these detectors of the configuration (comma-separated tags).
    #[arg(long, value_name = "A,B", value_delimiter = ',')]
    pub detectors: Vec<String>,
    /// Vehicle file (TOML); every field optional, defaults from the default vehicle.
    #[arg(long, value_name = "FILE.toml")]
    pub vehicle: Option<PathBuf>,
    /// Detector and supervisor configuration (TOML or JSON); the default set when absent.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Seeds per fault scenario (full suite): 4 runs of every tyre pattern at every level.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub seeds: u64,
    /// The runs' seeds count up from this one (another value gives other drives of the same
    /// matrix: tune on one set, report on another).
    #[arg(long, value_name = "N", default_value_t = 50_000)]
    pub first_seed: u64,
    /// Fault-free hours of the soak suite.
    #[arg(long, value_name = "H", default_value_t = 1000.0)]
    pub hours: f64,
    /// Days each vehicle lives (year suite).
    #[arg(
        long,
        value_name = "D",
        default_value_t = 365.0,
        allow_negative_numbers = true
    )]
    pub days: f64,
    /// Write the figures as JSON to this file.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// Run on every variant of the fleet (`itpms_sim::fleet`) instead of one vehicle: the 2-
    /// and 3-tyre patterns at -20 % (`--seeds` each), or with `--suite soak` the soak spread
    /// over the fleet with loads scaled to each car; figures per half (tuning: even variants).
    #[arg(long, conflicts_with = "vehicle")]
    pub fleet: bool,
    /// With --fleet: only these variants (`A..B`, `A..`, `..B` or `N`).
    #[arg(long, value_name = "A..B")]
    pub vehicles: Option<String>,
}

/// What a scenario puts wrong.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Wrong {
    /// Tyres deflated by a percentage.
    Tyres(WheelSet, u32),
    Spring(Wheel),
    Damper(Wheel),
    Nothing,
}

impl Wrong {
    pub(crate) fn hypothesis(self) -> Hypothesis {
        match self {
            Wrong::Spring(_) => Hypothesis::Spring,
            Wrong::Damper(_) => Hypothesis::Damper,
            Wrong::Tyres(..) | Wrong::Nothing => Hypothesis::Deflation,
        }
    }

    pub(crate) fn wheels(self) -> WheelSet {
        match self {
            Wrong::Tyres(s, _) => s,
            Wrong::Spring(w) | Wrong::Damper(w) => WheelSet::single(w),
            Wrong::Nothing => WheelSet::EMPTY,
        }
    }

    pub(crate) fn class(self) -> String {
        match self {
            Wrong::Tyres(s, pct) => format!("tyres -{pct} % {:?}", s.pattern()).to_lowercase(),
            Wrong::Spring(w) => format!("spring {w}"),
            Wrong::Damper(w) => format!("damper {w}"),
            Wrong::Nothing => "fault-free".into(),
        }
    }
}

pub(crate) struct Scenario {
    pub(crate) wrong: Wrong,
    /// When the fault starts, s.
    pub(crate) onset_s: f64,
    /// When it is complete, s (detection times count from here).
    pub(crate) done_s: f64,
    /// Driving time allowed after the fault's completion for a detection, s.
    pub(crate) limit_s: f64,
    pub(crate) run: SimConfig,
}

/// Driving time allowed after the fault for a detection, s.
const LIMIT_S: f64 = 3600.0;

/// The tyre scenarios: every one of the 15 patterns at each of `percents`, `seeds` runs each,
/// seeds counting up from `first_seed` (the last one used is returned).
pub(crate) fn tyre_scenarios(
    percents: &[f64],
    seeds: u64,
    first_seed: u64,
    vehicle: &VehicleDescription,
) -> (Vec<Scenario>, u64) {
    let onset = WARM_SOAK_S + 60.0;
    let done = onset + 120.0;
    let mut out = Vec::new();
    let mut seed = first_seed;
    for &pct in percents {
        for wheels in WheelSet::all_non_empty() {
            for _ in 0..seeds {
                seed += 1;
                out.push(Scenario {
                    wrong: Wrong::Tyres(wheels, pct as u32),
                    onset_s: onset,
                    done_s: done,
                    limit_s: LIMIT_S,
                    run: regulation_run(vehicle, deflation_faults(wheels, pct / 100.0), seed),
                });
            }
        }
    }
    (out, seed)
}

/// The deflation levels of the full suite, %.
pub(crate) const FULL_LEVELS: [f64; 3] = [15.0, 20.0, 25.0];

/// The R141 drive of the scenarios: warm soak, the deflation stop, an hour of driving.
fn regulation_run(
    vehicle: &VehicleDescription,
    faults: Vec<itpms_sim::Fault>,
    seed: u64,
) -> SimConfig {
    SimConfig {
        vehicle: vehicle.clone(),
        cycle: Cycle::Regulation,
        seed,
        duration_s: WARM_SOAK_S + DEFLATION_STOP_S + LIMIT_S,
        faults,
        road_class: None,
        tyres: None,
        clock_start_s: 0.0,
    }
}

/// Spring -30 % and damper -50 % on each of `corners`, `seeds` runs each (their seeds
/// counting up from `seed`).
pub(crate) fn suspension_scenarios(
    corners: &[Wheel],
    seeds: u64,
    seed: &mut u64,
    vehicle: &VehicleDescription,
) -> Result<Vec<Scenario>, String> {
    let onset = WARM_SOAK_S + 60.0;
    let mut out = Vec::new();
    for &w in corners {
        for (kind, pct) in [("spring", 30.0), ("damper", 50.0)] {
            for _ in 0..seeds {
                *seed += 1;
                let spec = format!("{kind}:{w}:-{pct}%@{onset}s/60s");
                let fault = spec.parse().map_err(|e| format!("{spec}: {e}"))?;
                out.push(Scenario {
                    wrong: if kind == "spring" {
                        Wrong::Spring(w)
                    } else {
                        Wrong::Damper(w)
                    },
                    onset_s: onset,
                    done_s: onset + 60.0,
                    limit_s: LIMIT_S,
                    run: regulation_run(vehicle, vec![fault], *seed),
                });
            }
        }
    }
    Ok(out)
}

fn scenarios(
    suite: Suite,
    seeds: u64,
    first_seed: u64,
    vehicle: &VehicleDescription,
) -> Result<Vec<Scenario>, String> {
    let (percents, seeds): (&[f64], u64) = match suite {
        Suite::Quick => (&[20.0], 1),
        Suite::Full | Suite::Soak | Suite::Year => (&FULL_LEVELS, seeds.max(1)),
    };
    let run = |faults, seed| regulation_run(vehicle, faults, seed);
    let (mut out, mut seed) = tyre_scenarios(percents, seeds, first_seed, vehicle);
    let corners: &[Wheel] = match suite {
        Suite::Quick => &[Wheel::FL],
        Suite::Full | Suite::Soak | Suite::Year => &Wheel::ALL,
    };
    out.extend(suspension_scenarios(corners, seeds, &mut seed, vehicle)?);
    // Added mass (no fault): the supervisor must not call it a diffusion.
    for (i, place) in ["center", "trunk"].into_iter().enumerate() {
        for _ in 0..seeds {
            seed += 1;
            let mut faults = vec![];
            for spec in [
                format!("stop@{}s/120s", WARM_SOAK_S),
                format!("load:+300kg:{place}@{}s", WARM_SOAK_S),
            ] {
                faults.push(spec.parse().map_err(|e| format!("{spec}: {e}"))?);
            }
            let mut cfg = run(faults, seed);
            cfg.cycle = if i == 0 {
                Cycle::Regulation
            } else {
                Cycle::Mixed
            };
            out.push(Scenario {
                wrong: Wrong::Nothing,
                onset_s: f64::INFINITY,
                done_s: f64::INFINITY,
                limit_s: LIMIT_S,
                run: cfg,
            });
        }
    }
    let mut free = fault_free_hours();
    if suite == Suite::Quick {
        free.truncate(5);
    }
    for mut cfg in free {
        cfg.vehicle = vehicle.clone();
        out.push(Scenario {
            wrong: Wrong::Nothing,
            onset_s: f64::INFINITY,
            done_s: f64::INFINITY,
            limit_s: LIMIT_S,
            run: cfg,
        });
    }
    Ok(out)
}

/// What one deciding party (the fused diagnosis or one detector alone) did in one run.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Verdict {
    /// A decision before the fault (or at all, fault-free).
    pub(crate) false_alarm: bool,
    /// Driving time from the fault's completion to the first decision after the onset, s.
    pub(crate) detect_s: Option<f64>,
    /// The decision named exactly the faulty wheels (at the end of the run).
    pub(crate) isolated: bool,
}

pub(crate) struct RunResult {
    pub(crate) wrong: Wrong,
    pub(crate) seed: u64,
    /// What the fused diagnosis named at the end.
    pub(crate) fused_named: WheelSet,
    /// The wheels each party (fused first, then each detector alone) decided at the end.
    pub(crate) named: Vec<WheelSet>,
    /// Fused first, then each detector.
    pub(crate) verdicts: Vec<Verdict>,
    /// Driving hours counted for false alarms (fault-free runs, and before the onset).
    pub(crate) clean_hours: f64,
    /// Per detector, its weighted deflation increments by truth.
    pub(crate) samples: Vec<Samples>,
    /// The estimated loss at the end of a tyre-fault run: the fused finding's, then each
    /// detector's own (its latest magnitudes averaged over the deflated tyres).
    pub(crate) estimates: Vec<Option<LossEstimate>>,
}

/// The wheels detector `i` alone decides for `h`: its own accumulated evidence past the
/// fusion threshold.
fn decided(evidence: Option<&PerWheelHypothesis>, h: Hypothesis, threshold: f64) -> WheelSet {
    let Some(e) = evidence else {
        return WheelSet::EMPTY;
    };
    Wheel::ALL
        .into_iter()
        .filter(|&w| e[w][h] >= threshold)
        .fold(WheelSet::EMPTY, WheelSet::with)
}

fn fused_decision(d: &itpms_core::Diagnosis, h: Hypothesis) -> WheelSet {
    d.finding
        .filter(|f| match h {
            Hypothesis::Deflation => f.kind.is_tyre_fault(),
            Hypothesis::Spring => f.kind == FaultKind::Spring,
            Hypothesis::Damper => f.kind == FaultKind::Damper,
            Hypothesis::LoadIncrease => f.kind == FaultKind::LoadChange,
        })
        .map_or(WheelSet::EMPTY, |f| f.wheels)
}

pub(crate) fn run_scenario(
    s: &Scenario,
    config: &Config,
    threshold: f64,
) -> Result<RunResult, String> {
    let n = config.detector.len();
    let h = s.wrong.hypothesis();
    let mut verdicts = vec![Verdict::default(); n + 1];
    let mut first: Vec<Option<f64>> = vec![None; n + 1];
    let mut done_driving = f64::NAN;
    // Driving before the onset (all of it in a fault-free run).
    let mut clean_driving = 0.0;
    let mut any = vec![false; n + 1];
    let mut samples = vec![Samples::default(); n];
    let deflated = match s.wrong {
        Wrong::Tyres(set, _) => set,
        _ => WheelSet::EMPTY,
    };
    let mut last_driving = 0.0;
    let supervisor = drive(config, s.run.clone(), |tick, sup| {
        let t = tick.sample.time_s;
        let driven_h = (tick.truth.driving_time_s - last_driving) / 3600.0;
        last_driving = tick.truth.driving_time_s;
        let after = t >= s.done_s && !deflated.is_empty();
        if t < s.onset_s || after {
            collect(&mut samples, sup, t < s.onset_s, deflated, driven_h);
        }
        if t < s.onset_s {
            clean_driving = tick.truth.driving_time_s;
        }
        if t >= s.done_s && done_driving.is_nan() {
            done_driving = tick.truth.driving_time_s;
        }
        let d = sup.diagnosis();
        let fused = if s.wrong == Wrong::Nothing || h == Hypothesis::Deflation {
            d.tell_tale
        } else {
            !fused_decision(d, h).is_empty()
        };
        if let Some(slot) = any.get_mut(0) {
            *slot = fused;
        }
        for i in 0..n {
            if let Some(slot) = any.get_mut(i + 1) {
                *slot = !decided(sup.detector_evidence(i), h, threshold).is_empty();
            }
        }
        for ((v, f), &a) in verdicts.iter_mut().zip(first.iter_mut()).zip(&any) {
            if a && f.is_none() {
                *f = Some(tick.truth.driving_time_s);
                if t < s.onset_s {
                    v.false_alarm = true;
                }
            }
        }
    })?;
    let truth = s.wrong.wheels();
    let estimates = if deflated.is_empty() {
        Vec::new()
    } else {
        loss_estimates(&supervisor, deflated)
    };
    let named: Vec<WheelSet> = (0..=n)
        .map(|i| {
            if i == 0 {
                fused_decision(supervisor.diagnosis(), h)
            } else {
                decided(supervisor.detector_evidence(i - 1), h, threshold)
            }
        })
        .collect();
    for ((v, f), &named) in verdicts.iter_mut().zip(&first).zip(&named) {
        if s.wrong != Wrong::Nothing && !v.false_alarm {
            v.detect_s = f
                .map(|at| (at - done_driving).max(0.0))
                .filter(|&d| d <= s.limit_s);
            v.isolated = v.detect_s.is_some() && named == truth;
        }
    }
    Ok(RunResult {
        wrong: s.wrong,
        seed: s.run.seed,
        fused_named: fused_decision(supervisor.diagnosis(), h),
        named,
        verdicts,
        clean_hours: clean_driving / 3600.0,
        samples,
        estimates,
    })
}

/// The fused finding's estimated loss (if it names a tyre fault), then each detector's own
/// latest estimate averaged over the `deflated` tyres.
fn loss_estimates(
    sup: &itpms_supervisor::Supervisor,
    deflated: WheelSet,
) -> Vec<Option<LossEstimate>> {
    let fused = sup
        .diagnosis()
        .finding
        .filter(|f| f.kind.is_tyre_fault())
        .and_then(|f| LossEstimate::from_change(f.magnitude, f.magnitude_low, f.magnitude_high));
    let mut out = vec![fused];
    for i in 0..sup.detectors().len() {
        let own: Vec<f64> = sup
            .detector_magnitudes(i)
            .map(|m| {
                deflated
                    .iter()
                    .filter_map(|w| m[w][Hypothesis::Deflation])
                    .map(|x| x.relative_change)
                    .collect()
            })
            .unwrap_or_default();
        let mean = own.iter().sum::<f64>() / own.len().max(1) as f64;
        out.push(if own.is_empty() {
            None
        } else {
            LossEstimate::from_change(mean, f64::NAN, f64::NAN)
        });
    }
    out
}

/// Adds this tick's weighted deflation increments of every detector: on all four wheels
/// before the onset (`clean`), else on the `deflated` wheels; `hours` of driving since the
/// previous tick.
fn collect(
    samples: &mut [Samples],
    sup: &itpms_supervisor::Supervisor,
    clean: bool,
    deflated: WheelSet,
    hours: f64,
) {
    let wheels = if clean { WheelSet::ALL } else { deflated };
    let d = sup.diagnosis();
    let road = crate::calibration::road_group(sup.context().road_class);
    for (i, (s, e)) in samples.iter_mut().zip(sup.evidence()).enumerate() {
        let weight = d.contributions.get(i).map_or(0.0, |c| c.weight);
        if clean {
            s.h0_wheel_hours += hours * wheels.len() as f64;
        } else {
            s.h1_wheel_hours += hours * wheels.len() as f64;
        }
        if !e.is_available() {
            continue;
        }
        for w in wheels.iter() {
            let l = weight * e.llr[w][Hypothesis::Deflation];
            if l != 0.0 && l.is_finite() {
                if clean {
                    s.h0.push(l);
                    if let Some(m) = s.h0_by_road.get_mut(road) {
                        m.push(l);
                    }
                } else {
                    s.h1.push(l);
                }
            }
        }
    }
}

/// The figures of one deciding party.
#[derive(Clone, Debug, Serialize)]
pub struct Figures {
    /// `fused` or a detector's tag.
    pub name: String,
    /// Share of fault runs detected within 60 min of driving.
    pub detection_rate: f64,
    /// Share of fault runs detected and isolated (exactly the faulty wheels named).
    pub isolation_rate: f64,
    /// Share of fault runs detected within 10 min of driving and isolated.
    pub isolated_10min: f64,
    /// The same within 20 min.
    pub isolated_20min: f64,
    /// The same within 30 min.
    pub isolated_30min: f64,
    /// Median detection time, s of driving (null when nothing was detected).
    pub median_detect_s: Option<f64>,
    /// 95th percentile of the detection time, s of driving.
    pub p95_detect_s: Option<f64>,
    /// False alarms per 1000 h of fault-free driving.
    pub false_alarms_per_1000h: f64,
    /// Fault-free driving hours counted.
    pub fault_free_hours: f64,
    /// Fault runs scored.
    #[serde(rename = "runs")]
    pub fault_runs: usize,
}

/// One run as the fused diagnosis saw it.
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord {
    /// Scenario class.
    pub class: String,
    /// Seed of the run.
    pub seed: u64,
    /// The faulty wheels.
    pub faulty: String,
    /// What the fused diagnosis named at the end.
    pub named: String,
    /// Detection time, s of driving.
    pub detect_s: Option<f64>,
    /// A decision before the fault.
    pub false_alarm: bool,
    /// The fused finding's estimated loss at the end, % (tyre faults).
    pub loss_pct: Option<f64>,
    /// Its stated 90 % interval, %.
    pub loss_interval_pct: Option<(f64, f64)>,
}

/// The JSON document of `itpms evaluate --json`.
#[derive(Debug, Serialize)]
pub struct EvaluationReport {
    /// `quick` or `full`.
    pub suite: String,
    /// Runs simulated.
    pub runs: usize,
    /// Fused and per detector, over every fault scenario.
    pub groups: Vec<Figures>,
    /// The fused figures per scenario class (tyre pattern, spring, damper).
    pub fused_by_class: Vec<Figures>,
    /// Per deciding party (`fused` and each detector's tag), its figures per scenario class.
    pub by_class: BTreeMap<String, Vec<Figures>>,
    /// Per detector, the calibration of its deflation evidence
    /// ([`crate::calibration`]).
    pub calibration: Vec<Calibration>,
    /// The fused figures per tyre pattern and level ([`crate::patterns`]).
    pub patterns: Vec<crate::patterns::PatternFigures>,
    /// Per party, its deflation decisions at the end of the runs against the truth, per
    /// wheel ([`crate::calibration::Reliability`]).
    pub reliability: Vec<crate::calibration::Reliability>,
    /// Per party and deflation level, the estimated loss against the truth
    /// ([`crate::magnitude`]).
    pub magnitude: Vec<MagnitudeFigures>,
    /// Every run.
    pub runs_detail: Vec<RunRecord>,
}

pub(crate) fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted.get(i).copied()
}

/// Per party (`parties[i]` is the verdict `i`), its figures per scenario class in the order
/// the runs first show the classes (the fault-free runs count in every class).
pub(crate) fn class_figures(
    parties: &[&str],
    results: &[RunResult],
) -> BTreeMap<String, Vec<Figures>> {
    let mut classes: Vec<String> = Vec::new();
    for r in results.iter().filter(|r| r.wrong != Wrong::Nothing) {
        let c = r.wrong.class();
        if !classes.contains(&c) {
            classes.push(c);
        }
    }
    let mut by_class: BTreeMap<String, Vec<Figures>> = BTreeMap::new();
    for c in &classes {
        let subset: Vec<&RunResult> = results
            .iter()
            .filter(|r| &r.wrong.class() == c || r.wrong == Wrong::Nothing)
            .collect();
        for (i, party) in parties.iter().enumerate() {
            by_class
                .entry((*party).to_string())
                .or_default()
                .push(figures(c, &subset, i));
        }
    }
    by_class
}

pub(crate) fn figures(name: &str, results: &[&RunResult], index: usize) -> Figures {
    let faults: Vec<&Verdict> = results
        .iter()
        .filter(|r| r.wrong != Wrong::Nothing)
        .filter_map(|r| r.verdicts.get(index))
        .collect();
    let mut times: Vec<f64> = faults.iter().filter_map(|v| v.detect_s).collect();
    times.sort_by(f64::total_cmp);
    let n = faults.len().max(1) as f64;
    let alarms = results
        .iter()
        .filter(|r| r.verdicts.get(index).is_some_and(|v| v.false_alarm))
        .count();
    let hours: f64 = results.iter().map(|r| r.clean_hours).sum();
    let within = |limit_s: f64| {
        faults
            .iter()
            .filter(|v| v.isolated && v.detect_s.is_some_and(|d| d <= limit_s))
            .count() as f64
            / n
    };
    Figures {
        name: name.into(),
        detection_rate: times.len() as f64 / n,
        isolation_rate: faults.iter().filter(|v| v.isolated).count() as f64 / n,
        isolated_10min: within(600.0),
        isolated_20min: within(1200.0),
        isolated_30min: within(1800.0),
        median_detect_s: percentile(&times, 0.5),
        p95_detect_s: percentile(&times, 0.95),
        false_alarms_per_1000h: if hours > 0.0 {
            alarms as f64 / hours * 1000.0
        } else {
            0.0
        },
        fault_free_hours: hours,
        fault_runs: faults.len(),
    }
}

pub(crate) fn print_figures(title: &str, rows: &[Figures]) {
    println!("{title}");
    println!(
        "  {:<26} {:>6} {:>9} {:>9} {:>7} {:>7} {:>7} {:>9} {:>9} {:>13} {:>8}",
        "",
        "runs",
        "detected",
        "isolated",
        "10min",
        "20min",
        "30min",
        "median_s",
        "p95_s",
        "FA_per_1000h",
        "clean_h"
    );
    let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.0}"));
    for f in rows {
        println!(
            "  {:<26} {:>6} {:>8.1}% {:>8.1}% {:>6.0}% {:>6.0}% {:>6.0}% {:>9} {:>9} {:>13.2} {:>8.1}",
            f.name,
            f.fault_runs,
            f.detection_rate * 100.0,
            f.isolation_rate * 100.0,
            f.isolated_10min * 100.0,
            f.isolated_20min * 100.0,
            f.isolated_30min * 100.0,
            opt(f.median_detect_s),
            opt(f.p95_detect_s),
            f.false_alarms_per_1000h,
            f.fault_free_hours
        );
    }
}

/// Per detector, the calibration of its evidence over every run.
pub(crate) fn calibrations(
    names: &[String],
    results: &[RunResult],
    level: f64,
) -> Vec<Calibration> {
    names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let mut all = Samples::default();
            for s in results.iter().filter_map(|r| r.samples.get(i)) {
                all.merge(s);
            }
            crate::calibration::calibrate(name, &all, level)
        })
        .collect()
}

/// Per scenario class, each party's isolation rate and median detection time side by side.
fn print_members_by_class(parties: &[&str], by_class: &BTreeMap<String, Vec<Figures>>) {
    println!("isolated / median detection s, per scenario class:");
    print!("  {:<26}", "");
    for p in parties {
        print!(" {p:>18}");
    }
    println!();
    let Some(classes) = by_class.get("fused") else {
        return;
    };
    for (k, class) in classes.iter().enumerate() {
        print!("  {:<26}", class.name);
        for p in parties {
            let cell = by_class.get(*p).and_then(|rows| rows.get(k)).map_or_else(
                || "-".to_string(),
                |f| {
                    let median = f.median_detect_s.map_or("-".into(), |m| format!("{m:.0}"));
                    format!("{:.0}% / {median}", f.isolation_rate * 100.0)
                },
            );
            print!(" {cell:>18}");
        }
        println!();
    }
}

/// Keeps only the detectors `--detectors` names (all without it).
fn filter_detectors(config: &mut Config, wanted: &[String]) -> Result<(), String> {
    if wanted.is_empty() {
        return Ok(());
    }
    let tag = |v: &serde_json::Value| v.get("type").and_then(|t| t.as_str()).map(String::from);
    for want in wanted {
        if !config
            .detector
            .iter()
            .any(|d| tag(d).as_deref() == Some(want.as_str()))
        {
            let have: Vec<String> = config.detector.iter().filter_map(tag).collect();
            return Err(format!(
                "--detectors: `{want}` is not in the configuration (it has: {})",
                have.join(", ")
            ));
        }
    }
    config
        .detector
        .retain(|d| tag(d).is_some_and(|t| wanted.contains(&t)));
    Ok(())
}

/// The fusion's decision level, against which a detector's own evidence is decided.
pub(crate) fn decision_threshold(config: &Config) -> f64 {
    match config.supervisor.fusion {
        FusionConfig::WeightedSum(p) => p.threshold,
        _ => itpms_supervisor::WeightedSumParams::default().threshold,
    }
}

/// Runs `itpms evaluate`.
pub fn run(args: EvaluateArgs) -> Result<(), String> {
    let mut config = crate::regulation_cmd::load_config(args.config.as_deref())?;
    filter_detectors(&mut config, &args.detectors)?;
    // The year suite lives on the fleet's vehicles.
    let fleet = args.fleet || args.suite == Suite::Year;
    crate::fleet_cmd::vehicles_need_fleet(args.vehicles.as_deref(), fleet)?;
    if fleet {
        return crate::fleet_eval::run(&args, config);
    }
    // One description of the car, for the simulator and the detectors alike.
    let vehicle = match &args.vehicle {
        Some(p) => itpms_sim::vehicle::from_file(p).map_err(|e| e.to_string())?,
        None => config.vehicle.clone(),
    };
    let config = config
        .with_vehicle(vehicle.clone())
        .map_err(|e| e.to_string())?;
    let names = config
        .build(&Registry::builtin())
        .map_err(|e| e.to_string())?
        .detector_names();
    if args.suite == Suite::Soak {
        return crate::soak::run(&config, &vehicle, args.hours, args.json.as_deref());
    }
    let threshold = decision_threshold(&config);
    let scenarios = scenarios(args.suite, args.seeds, args.first_seed, &vehicle)?;
    let bar = ProgressBar::new(scenarios.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta}")
            .map_err(|e| e.to_string())?,
    );
    let results: Vec<Result<RunResult, String>> = par_map(&scenarios, |s| {
        let r = run_scenario(s, &config, threshold);
        bar.inc(1);
        r
    });
    bar.finish_and_clear();
    let results: Vec<RunResult> = results.into_iter().collect::<Result<_, _>>()?;
    let all: Vec<&RunResult> = results.iter().collect();
    let mut groups = vec![figures("fused", &all, 0)];
    for (i, n) in names.iter().enumerate() {
        groups.push(figures(n, &all, i + 1));
    }
    let parties: Vec<&str> = groups.iter().map(|g| g.name.as_str()).collect();
    let by_class = class_figures(&parties, &results);
    let fused_by_class = by_class.get("fused").cloned().unwrap_or_default();
    let suite = match args.suite {
        Suite::Quick => "quick",
        Suite::Full => "full",
        Suite::Soak => "soak",
        Suite::Year => "year",
    };
    println!(
        "itpms evaluate --suite {suite}: {} runs ({} fault, {} fault-free)",
        results.len(),
        results.iter().filter(|r| r.wrong != Wrong::Nothing).count(),
        results.iter().filter(|r| r.wrong == Wrong::Nothing).count()
    );
    print_figures("over every fault scenario (tyres and suspension):", &groups);
    print_figures("fused, per scenario class:", &fused_by_class);
    print_members_by_class(&parties, &by_class);
    let calibration = calibrations(&names, &results, threshold);
    crate::calibration::print(&calibration, threshold);
    let patterns = crate::patterns::figures(&results);
    crate::patterns::print(&patterns);
    let reliability = crate::calibration::reliability(&parties, &results);
    crate::calibration::print_reliability(&reliability);
    let magnitude = crate::magnitude::figures(&parties, &results);
    crate::magnitude::print(&magnitude);
    let runs_detail = results
        .iter()
        .map(|r| {
            let v = r.verdicts.first().copied().unwrap_or_default();
            let fused = r.estimates.first().copied().flatten();
            RunRecord {
                class: r.wrong.class(),
                seed: r.seed,
                faulty: r.wrong.wheels().to_string(),
                named: r.fused_named.to_string(),
                detect_s: v.detect_s,
                false_alarm: v.false_alarm,
                loss_pct: fused.map(|e| e.loss_pct),
                loss_interval_pct: fused.map(|e| (e.low_pct, e.high_pct)),
            }
        })
        .collect();
    let doc = EvaluationReport {
        suite: suite.into(),
        runs: results.len(),
        groups,
        fused_by_class,
        by_class,
        calibration,
        patterns,
        reliability,
        magnitude,
        runs_detail,
    };
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}
