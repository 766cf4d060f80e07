//! `itpms evaluate --suite soak`: fault-free hours through the supervisor, counting false
//! alarms and the time the malfunction indication is lit.

use std::path::Path;

use itpms_core::{DECISION_LEVEL, FaultKind, Hypothesis};
use itpms_detectors::Config;
use itpms_sim::fleet::Half;
use itpms_sim::harness::{par_map, soak_hours};
use itpms_sim::{SimConfig, VehicleDescription};
use serde::Serialize;

use itpms_replay::drive;

/// One soak run.
#[derive(Clone, Debug, Serialize)]
pub struct SoakRun {
    /// The vehicle's name.
    pub vehicle: String,
    /// Its half of the fleet (none off the fleet).
    pub half: Option<Half>,
    /// Cycle, events and road class.
    pub label: String,
    /// Seed of the run.
    pub seed: u64,
    /// Driving hours.
    pub driving_h: f64,
    /// Driving time when the tell-tale first lit, s (a false deflation alarm).
    pub tell_tale_at_s: Option<f64>,
    /// Spring or damper findings (false: nothing was wrong).
    pub suspension_findings: u32,
    /// Driving time with the malfunction indication lit, s.
    pub malfunction_s: f64,
    /// Per detector, its largest deflation evidence on any wheel while a load change was
    /// possible (the load rule held), as a share of the decision level: what
    /// [`itpms_core::Detector::load_excursion`] declares, measured.
    pub load_excursions: Vec<f64>,
}

/// The JSON document of the soak.
#[derive(Debug, Serialize)]
pub struct SoakReport {
    /// Runs simulated.
    pub runs: usize,
    /// Fault-free driving hours.
    pub driving_hours: f64,
    /// Runs whose tell-tale lit.
    pub false_deflation_alarms: usize,
    /// The same per 1000 h of driving.
    pub false_deflation_alarms_per_1000h: f64,
    /// Runs with a spring or damper finding.
    pub false_suspension_findings: usize,
    /// Driving hours with the malfunction indication lit.
    pub malfunction_hours: f64,
    /// The detectors, in the order of each run's `load_excursions`.
    pub detectors: Vec<String>,
    /// Every run.
    pub runs_detail: Vec<SoakRun>,
}

/// One run of a soak: the drive, under which label, on which vehicle and configuration.
pub struct SoakJob<'a> {
    /// Cycle, events and road class.
    pub label: String,
    /// The configuration, with the vehicle described.
    pub config: &'a Config,
    /// Its half of the fleet (none off the fleet).
    pub half: Option<Half>,
    /// The drive.
    pub run: SimConfig,
}

fn soak_run(job: &SoakJob<'_>) -> Result<SoakRun, String> {
    let (config, run) = (job.config, job.run.clone());
    let (vehicle, seed) = (run.vehicle.name.clone(), run.seed);
    let (mut tell_tale_at_s, mut suspension, mut malfunction_s) = (None, 0, 0.0);
    let (mut last_driving, mut was_suspension) = (0.0, false);
    let mut load_excursions = vec![0.0f64; config.detector.len()];
    let supervisor = drive(config, run, |tick, sup| {
        let driving = tick.truth.driving_time_s;
        if sup.load_change_possible() {
            for (i, x) in load_excursions.iter_mut().enumerate() {
                if let Some(a) = sup.detector_evidence(i) {
                    for (_, h) in a.iter() {
                        *x = x.max(h[Hypothesis::Deflation] / DECISION_LEVEL);
                    }
                }
            }
        }
        let d = sup.diagnosis();
        if d.tell_tale && tell_tale_at_s.is_none() {
            tell_tale_at_s = Some(driving);
        }
        let is_suspension = d
            .finding
            .is_some_and(|f| matches!(f.kind, FaultKind::Spring | FaultKind::Damper));
        if is_suspension && !was_suspension {
            suspension += 1;
        }
        was_suspension = is_suspension;
        if d.malfunction {
            malfunction_s += driving - last_driving;
        }
        last_driving = driving;
    })?;
    drop(supervisor);
    Ok(SoakRun {
        vehicle,
        half: job.half,
        label: job.label.clone(),
        seed,
        driving_h: last_driving / 3600.0,
        tell_tale_at_s,
        suspension_findings: suspension,
        malfunction_s,
        load_excursions,
    })
}

/// Runs the soak over `hours` of fault-free driving and prints its figures.
pub fn run(
    config: &Config,
    vehicle: &VehicleDescription,
    hours: f64,
    json: Option<&Path>,
) -> Result<(), String> {
    check_hours(hours)?;
    let jobs: Vec<SoakJob<'_>> = soak_hours(hours)
        .into_iter()
        .map(|(label, mut run)| {
            run.vehicle = vehicle.clone();
            SoakJob {
                label,
                config,
                half: None,
                run,
            }
        })
        .collect();
    run_jobs(&jobs, json)
}

/// `--hours` must be a positive number.
pub fn check_hours(hours: f64) -> Result<(), String> {
    if hours.is_finite() && hours > 0.0 {
        Ok(())
    } else {
        Err(format!(
            "--hours must be a positive number of hours, not {hours}"
        ))
    }
}

/// Runs the soak's `jobs` in parallel with a progress bar, prints its figures (per half too,
/// when the runs are on the fleet) and writes them as JSON to `json`; an error if any
/// tell-tale lit.
pub fn run_jobs(jobs: &[SoakJob<'_>], json: Option<&Path>) -> Result<(), String> {
    let bar = crate::fleet_cmd::progress(jobs.len(), "runs")?;
    let results = par_map(jobs, |job| {
        let r = soak_run(job);
        bar.inc(1);
        r
    });
    bar.finish_and_clear();
    let detail: Vec<SoakRun> = results.into_iter().collect::<Result<_, _>>()?;
    let detectors = match jobs.first() {
        Some(job) => job
            .config
            .build(&itpms_detectors::Registry::builtin())
            .map_err(|e| e.to_string())?
            .detector_names(),
        None => Vec::new(),
    };
    let driving_hours: f64 = detail.iter().map(|r| r.driving_h).sum();
    let alarms = detail.iter().filter(|r| r.tell_tale_at_s.is_some()).count();
    let suspension = detail.iter().filter(|r| r.suspension_findings > 0).count();
    let malfunction_hours = detail.iter().map(|r| r.malfunction_s).sum::<f64>() / 3600.0;
    println!(
        "itpms evaluate --suite soak: {} fault-free runs of 2 h, {driving_hours:.1} h of driving",
        detail.len()
    );
    println!(
        "  false deflation alarms: {alarms} ({:.2} per 1000 h)",
        alarms as f64 / driving_hours.max(1e-9) * 1000.0
    );
    println!("  runs with a spring or damper finding: {suspension}");
    println!(
        "  malfunction indication lit: {malfunction_hours:.2} h of driving ({:.3} %), in {} runs",
        malfunction_hours / driving_hours.max(1e-9) * 100.0,
        detail.iter().filter(|r| r.malfunction_s > 0.0).count()
    );
    print_by("cycle", &detail, 0);
    print_by("events", &detail, 1);
    print_halves(&detail);
    print_load_excursions(&detectors, &detail);
    for r in detail.iter().filter(|r| {
        r.tell_tale_at_s.is_some() || r.suspension_findings > 0 || r.malfunction_s > 0.0
    }) {
        println!(
            "  {}: {} (seed {}): tell-tale {}, suspension findings {}, malfunction {:.0} s",
            r.vehicle,
            r.label,
            r.seed,
            r.tell_tale_at_s
                .map_or("off".to_string(), |t| format!("lit at {t:.0} s")),
            r.suspension_findings,
            r.malfunction_s
        );
    }
    let report = SoakReport {
        runs: detail.len(),
        driving_hours,
        false_deflation_alarms: alarms,
        false_deflation_alarms_per_1000h: alarms as f64 / driving_hours.max(1e-9) * 1000.0,
        false_suspension_findings: suspension,
        malfunction_hours,
        detectors,
        runs_detail: detail,
    };
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if alarms > 0 {
        return Err(format!("{alarms} false deflation alarms in the soak"));
    }
    Ok(())
}

/// Per detector, its largest deflation evidence while a load change was possible, over
/// every run and per half on the fleet (share of the decision level).
fn print_load_excursions(detectors: &[String], detail: &[SoakRun]) {
    let groups: [(&str, Option<Half>); 3] = [
        ("all", None),
        ("tuning", Some(Half::Tuning)),
        ("test", Some(Half::Test)),
    ];
    let on_fleet = detail.iter().any(|r| r.half.is_some());
    println!("  largest deflation evidence while a load change was possible (share of the level):");
    for (i, name) in detectors.iter().enumerate() {
        print!("    {name:<22}");
        for (label, half) in groups.iter().filter(|(_, h)| on_fleet || h.is_none()) {
            let largest = detail
                .iter()
                .filter(|r| half.is_none() || r.half == *half)
                .filter_map(|r| r.load_excursions.get(i))
                .fold(0.0f64, |a, &b| a.max(b));
            print!(" {label} {largest:.2}");
        }
        println!();
    }
}

/// On the fleet: driving, false alarms and malfunction time per half, side by side.
fn print_halves(detail: &[SoakRun]) {
    if detail.iter().all(|r| r.half.is_none()) {
        return;
    }
    println!(
        "  {:12} {:>6} {:>9} {:>7} {:>13} {:>13}",
        "half", "runs", "driving_h", "alarms", "malfunction_h", "malfunction_%"
    );
    for half in [Half::Tuning, Half::Test] {
        let sub: Vec<&SoakRun> = detail.iter().filter(|r| r.half == Some(half)).collect();
        let driving: f64 = sub.iter().map(|r| r.driving_h).sum();
        let malfunction = sub.iter().map(|r| r.malfunction_s).sum::<f64>() / 3600.0;
        println!(
            "  {:12} {:>6} {:>9.1} {:>7} {:>13.2} {:>13.3}",
            format!("{half:?}").to_lowercase(),
            sub.len(),
            driving,
            sub.iter().filter(|r| r.tell_tale_at_s.is_some()).count(),
            malfunction,
            malfunction / driving.max(1e-9) * 100.0
        );
    }
}

/// Driving, false alarms and malfunction time per value of the label's `part`-th field
/// (0: the cycle, 1: the events).
fn print_by(what: &str, detail: &[SoakRun], part: usize) {
    let key = |r: &SoakRun| r.label.split(", ").nth(part).unwrap_or("").to_string();
    let mut keys: Vec<String> = Vec::new();
    for r in detail {
        let k = key(r);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    println!(
        "  {:14} {:>6} {:>9} {:>7} {:>13}",
        what, "runs", "driving_h", "alarms", "malfunction_h"
    );
    for k in &keys {
        let sub: Vec<&SoakRun> = detail.iter().filter(|r| &key(r) == k).collect();
        println!(
            "  {:14} {:>6} {:>9.1} {:>7} {:>13.2}",
            k,
            sub.len(),
            sub.iter().map(|r| r.driving_h).sum::<f64>(),
            sub.iter().filter(|r| r.tell_tale_at_s.is_some()).count(),
            sub.iter().map(|r| r.malfunction_s).sum::<f64>() / 3600.0
        );
    }
}
