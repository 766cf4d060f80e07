//! `itpms regulation`: the simulated UN R141 (R64 Annex 5) and FMVSS 138 procedures with the
//! fused diagnosis of the configured detectors.

use std::path::{Path, PathBuf};

use clap::Args;
use itpms_core::{Hypothesis, PerWheel, Wheel, WheelSet};
use itpms_detectors::{Config, Registry};

use itpms_replay::drive;
use itpms_sim::VehicleDescription;
use itpms_sim::procedure::{RegulationTest, Standard, fmvss138, r141};
use serde::Serialize;

use crate::report;

/// Arguments of `itpms regulation`.
#[derive(Debug, Args)]
pub struct RegulationArgs {
    /// Vehicle file (TOML); every field optional, defaults from the default vehicle.
    #[arg(long, value_name = "FILE.toml")]
    pub vehicle: Option<PathBuf>,
    /// Detector and supervisor configuration (TOML or JSON); the default set when absent.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Write the results as JSON to this file.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// Write an HTML report with one plot per test into this folder.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Seed of the simulated runs.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Run the procedures on every variant of the fleet (`itpms_sim::fleet`) instead of one
    /// vehicle: a table of vehicles x tests, per half (tuning: even variants; test: odd).
    #[arg(long, conflicts_with = "vehicle")]
    pub fleet: bool,
    /// With --fleet: only these variants (`A..B`, `A..`, `..B` or `N`).
    #[arg(long, value_name = "A..B")]
    pub vehicles: Option<String>,
}

/// One point of a test's trace (for the report's plots).
#[derive(Clone, Copy, Debug)]
pub struct TracePoint {
    /// Time, s.
    pub time_s: f64,
    /// True (warm gauge) pressures, kPa.
    pub pressure_kpa: PerWheel<f64>,
    /// Largest fused deflation belief over the wheels (1 = decided).
    pub belief: f64,
    /// Whether the tell-tale is lit.
    pub tell_tale: bool,
}

/// The outcome of one regulation test.
#[derive(Clone, Debug, Serialize)]
pub struct TestResult {
    /// Test name.
    pub name: String,
    /// `R141` or `FMVSS138`.
    pub standard: &'static str,
    /// Deflated wheels.
    pub faulted_wheels: Vec<String>,
    /// Deflation, percent.
    pub deflation_pct: f64,
    /// Driving time allowed after the deflation, s.
    pub limit_s: f64,
    /// Driving time from the deflation to the tell-tale, s (null when it did not light).
    pub detected_s: Option<f64>,
    /// Whether the diagnosis named exactly the deflated wheels.
    pub isolated: bool,
    /// Whether the tell-tale lit before the deflation (or at all in a fault-free test).
    pub false_alarm: bool,
    /// Whether the tell-tale stayed lit to the end and went off after a reset.
    pub latched: bool,
    /// Whether the test passed.
    pub pass: bool,
    /// The diagnosis at the end: kind and wheels.
    pub finding: Option<String>,
    /// Trace for the report (not in the JSON).
    #[serde(skip)]
    pub trace: Vec<TracePoint>,
    /// Time the deflation was complete, s (for the report).
    #[serde(skip)]
    pub deflated_at_s: f64,
}

/// The JSON document `itpms regulation --json` writes.
#[derive(Debug, Serialize)]
pub struct RegulationReport {
    /// Vehicle name (its file, or `default`).
    pub vehicle: String,
    /// Whether every test passed.
    pub pass: bool,
    /// The tests.
    pub tests: Vec<TestResult>,
}

fn wheel_names(set: WheelSet) -> Vec<String> {
    set.iter().map(|w| w.to_string()).collect()
}

/// Runs one regulation test with a supervisor built from `config` (see [`drive`]).
pub fn run_test(test: &RegulationTest, config: &Config) -> Result<TestResult, String> {
    let mut lit_at: Option<(f64, f64)> = None;
    let mut false_alarm = false;
    let mut driving_at_deflation = f64::NAN;
    let mut trace = Vec::new();
    let mut next_trace = 0.0;
    let mut lit_at_end = false;
    let mut supervisor = drive(config, test.config.clone(), |tick, supervisor| {
        let t = tick.sample.time_s;
        if t >= test.deflated_at_s && driving_at_deflation.is_nan() {
            driving_at_deflation = tick.truth.driving_time_s;
        }
        let lit = supervisor.diagnosis().tell_tale;
        lit_at_end = lit;
        if lit && lit_at.is_none() {
            lit_at = Some((t, tick.truth.driving_time_s));
            if t < test.deflated_at_s || test.faulted_wheels.is_empty() {
                false_alarm = true;
            }
        }
        if t >= next_trace {
            next_trace = t + 5.0;
            let belief = supervisor.fusion().belief();
            trace.push(TracePoint {
                time_s: t,
                pressure_kpa: tick.truth.pressure_kpa,
                belief: Wheel::ALL
                    .iter()
                    .map(|&w| belief[w][Hypothesis::Deflation])
                    .fold(0.0, f64::max),
                tell_tale: lit,
            });
        }
    })?;
    let finding = supervisor.diagnosis().finding;
    let detected_s = match lit_at {
        Some((t, driving)) if t >= test.deflated_at_s && !test.faulted_wheels.is_empty() => {
            Some((driving - driving_at_deflation).max(0.0))
        }
        _ => None,
    };
    let tyre_finding = finding.filter(|f| f.kind.is_tyre_fault());
    let isolated = if test.faulted_wheels.is_empty() {
        tyre_finding.is_none()
    } else {
        tyre_finding.is_some_and(|f| f.wheels == test.faulted_wheels)
    };
    // The lamp must stay lit to the end, and go off after the driver's reset.
    let latched = if test.faulted_wheels.is_empty() {
        true
    } else {
        supervisor.reset();
        lit_at_end && !supervisor.diagnosis().tell_tale
    };
    let pass = if test.faulted_wheels.is_empty() {
        !false_alarm && lit_at.is_none()
    } else {
        !false_alarm && detected_s.is_some_and(|s| s <= test.limit_driving_s) && isolated && latched
    };
    Ok(TestResult {
        name: test.name.clone(),
        standard: match test.standard {
            Standard::R141 => "R141",
            Standard::Fmvss138 => "FMVSS138",
        },
        faulted_wheels: wheel_names(test.faulted_wheels),
        deflation_pct: test.deflation_pct,
        limit_s: test.limit_driving_s,
        detected_s,
        isolated,
        false_alarm,
        latched,
        pass,
        finding: finding.map(|f| format!("{} {}", f.kind, f.wheels)),
        trace,
        deflated_at_s: test.deflated_at_s,
    })
}

/// Every R141 and FMVSS 138 test on `vehicle`.
pub fn tests_of(vehicle: &VehicleDescription, seed: u64) -> Vec<RegulationTest> {
    let mut tests = r141(vehicle, seed);
    tests.extend(fmvss138(vehicle, seed));
    tests
}

/// Runs every R141 and FMVSS 138 test on `vehicle` with `config`, in parallel.
pub fn run_all(
    vehicle: &VehicleDescription,
    config: &Config,
    seed: u64,
) -> Result<Vec<TestResult>, String> {
    let tests = tests_of(vehicle, seed);
    itpms_sim::harness::par_map(&tests, |t| run_test(t, config))
        .into_iter()
        .collect()
}

/// The configuration file, or the default set.
pub fn load_config(path: Option<&Path>) -> Result<Config, String> {
    match path {
        Some(p) => Config::from_file(p).map_err(|e| e.to_string()),
        None => Config::default_set().map_err(|e| e.to_string()),
    }
}

/// Runs `itpms regulation`.
pub fn run(args: RegulationArgs) -> Result<(), String> {
    let config = load_config(args.config.as_deref())?;
    crate::fleet_cmd::vehicles_need_fleet(args.vehicles.as_deref(), args.fleet)?;
    if args.fleet {
        return crate::fleet_cmd::regulation(&args, config);
    }
    // One description of the car, for the simulator and the detectors alike: the vehicle
    // file, else the configuration's [vehicle] section.
    let (vehicle, name) = match &args.vehicle {
        Some(p) => (
            itpms_sim::vehicle::from_file(p).map_err(|e| e.to_string())?,
            p.display().to_string(),
        ),
        None => (config.vehicle.clone(), config.vehicle.name.clone()),
    };
    let config = config
        .with_vehicle(vehicle.clone())
        .map_err(|e| e.to_string())?;
    // Fail on a bad configuration before simulating anything.
    config
        .build(&Registry::builtin())
        .map_err(|e| e.to_string())?;
    let results = run_all(&vehicle, &config, args.seed)?;
    let pass = results.iter().all(|r| r.pass);
    println!(
        "{:<22} {:<9} {:<12} {:>6} {:>8} {:>10} {:>9} {:>6} {:>8} {:>5}",
        "test",
        "standard",
        "wheels",
        "defl%",
        "limit_s",
        "detected_s",
        "isolated",
        "false",
        "latched",
        "pass"
    );
    for r in &results {
        println!(
            "{:<22} {:<9} {:<12} {:>6.1} {:>8.0} {:>10} {:>9} {:>6} {:>8} {:>5}",
            r.name,
            r.standard,
            if r.faulted_wheels.is_empty() {
                "-".to_string()
            } else {
                r.faulted_wheels.join("+")
            },
            r.deflation_pct,
            r.limit_s,
            r.detected_s.map_or("-".to_string(), |s| format!("{s:.0}")),
            if r.isolated { "yes" } else { "no" },
            if r.false_alarm { "yes" } else { "no" },
            if r.latched { "yes" } else { "no" },
            if r.pass { "PASS" } else { "FAIL" }
        );
    }
    let passed = results.iter().filter(|r| r.pass).count();
    println!(
        "{passed} of {} tests passed on the {name} vehicle: {}",
        results.len(),
        if pass { "PASS" } else { "FAIL" }
    );
    let doc = RegulationReport {
        vehicle: name,
        pass,
        tests: results,
    };
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if let Some(dir) = &args.report {
        report::write_regulation(dir, &doc)?;
        println!("report: {}", dir.join("index.html").display());
    }
    if pass {
        Ok(())
    } else {
        Err(format!(
            "{} of {} regulation tests failed",
            doc.tests.len() - passed,
            doc.tests.len()
        ))
    }
}
