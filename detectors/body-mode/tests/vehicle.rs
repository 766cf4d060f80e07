//! The body-mode detector on the simulated car with body accelerometers and no ride height:
//! its block modes against the truth and across road classes and speeds, the acceptance runs
//! of the force-balance detector (spring -30 % and damper -50 % on every corner, urban and
//! rural drives and rough roads of classes B to D; spring -15 % and damper -30 %), load
//! changes, and the 50 fault-free hours, with the rates reported.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_body_mode::{BodyMode, BodyModeParams};
use itpms_core::BodyAccelerometers;
use itpms_core::{Detector, Hypothesis, RoadClass, VehicleContext, Wheel};
use itpms_sim::harness::{fault_free_hours, par_map};
use itpms_sim::suspension::{DriveOutcome, ONSET_S, SuiteResult, drive, fault_suite, load_runs};
use itpms_sim::{Cycle, SimConfig, Simulator};

/// A car without ride height.
fn without_ride_height(mut cfg: SimConfig) -> SimConfig {
    cfg.vehicle.sensors.ride_height = false;
    cfg
}

fn detector(cfg: &SimConfig) -> BodyMode {
    let p = BodyModeParams::default();
    p.build_for(&cfg.vehicle).unwrap()
}

/// Drives `cfg`; every block's modes as `(setting time, wheel, [omega^2, 2 zeta omega] over
/// the truth's [ks/ms, Bs/ms] - 1)`.
fn modes(cfg: SimConfig) -> Vec<(f64, Wheel, [f64; 2])> {
    let mut sim = Simulator::new(cfg.clone()).unwrap();
    let mut d = detector(&cfg);
    let ctx = VehicleContext::default();
    let mut out = Vec::new();
    let mut last = None;
    while let Some(tick) = sim.next_tick().unwrap() {
        d.update(&tick.sample, &ctx);
        let m = d.last_modes();
        if Some(m) == last {
            continue;
        }
        last = Some(m);
        for w in Wheel::ALL {
            if let Some(mode) = m[w] {
                let c = tick.truth.corner[w];
                out.push((
                    tick.sample.time_s,
                    w,
                    [
                        mode.stiffness_per_mass() / (c.ks_n_per_m / c.ms_kg) - 1.0,
                        mode.damping_per_mass() / (c.bs_ns_per_m / c.ms_kg) - 1.0,
                    ],
                ));
            }
        }
    }
    out
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|e| (e - m) * (e - m)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

/// The block modes on roads of classes B, C and D and urban and rural drives, against the
/// quarter cars' `ks/ms` and `Bs/ms`: the bias (the tyre in series, the model) and scatter,
/// and how little the road class and speed move the mean.
#[test]
fn the_block_modes_are_the_same_on_every_road() {
    let settings: Vec<(&str, SimConfig)> = [
        ("urban", Cycle::Urban, None),
        ("rural", Cycle::Rural, None),
        ("motorway", Cycle::Motorway, None),
        ("road B", Cycle::Mixed, Some(RoadClass::B)),
        ("road C", Cycle::Mixed, Some(RoadClass::C)),
        ("road D", Cycle::Mixed, Some(RoadClass::D)),
    ]
    .into_iter()
    .enumerate()
    .map(|(i, (name, cycle, class))| {
        let mut cfg = without_ride_height(SimConfig::new(cycle, 1200.0, 40 + i as u64));
        cfg.road_class = class;
        (name, cfg)
    })
    .collect();
    let out = par_map(&settings, |(_, cfg)| modes(cfg.clone()));
    let mut means = Vec::new();
    for ((name, _), blocks) in settings.iter().zip(&out) {
        let k: Vec<f64> = blocks.iter().map(|b| b.2[0]).collect();
        let b: Vec<f64> = blocks.iter().map(|b| b.2[1]).collect();
        let ratio: Vec<f64> = blocks
            .iter()
            .map(|b| ((1.0 + b.2[0]) / (1.0 + b.2[1])).ln())
            .collect();
        let (mk, sk) = mean_sd(&k);
        let (mb, sb) = mean_sd(&b);
        let (mr, sr) = mean_sd(&ratio);
        println!(
            "{name}: {} block modes; omega^2 / (ks/ms) - 1: mean {mk:+.3} sd {sk:.3}; 2 zeta omega / (Bs/ms) - 1: mean {mb:+.3} sd {sb:.3}; ln(ks/Bs) proxy: mean {mr:+.3} sd {sr:.3}",
            blocks.len()
        );
        means.push(mr);
        // The tyre in series lowers the body mode's omega^2 below ks/ms by about ks/kt (some
        // 10 %); the model's bias is within that.
        assert!(mk.abs() < 0.1, "{name}: {mk}");
    }
    let spread = means.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - means.iter().copied().fold(f64::INFINITY, f64::min);
    println!("ln(ks/Bs) proxy: spread of the settings' means {spread:.3}");
    // What road and speed leave of the spring and damper proxy is less than the change the
    // spring test is designed for (ln(1 / 0.75) = 0.288).
    assert!(spread < (1.0f64 / 0.75).ln(), "{spread}");
}

/// Drives `cfg` (without ride height) through a fresh detector: its first spring or damper
/// decision (with `also_load`, also a load decision) and the driving time at `mark_s`.
fn run(cfg: SimConfig, mark_s: f64, also_load: bool) -> DriveOutcome {
    let cfg = without_ride_height(cfg);
    let kinds: &[Hypothesis] = if also_load {
        &[
            Hypothesis::Spring,
            Hypothesis::Damper,
            Hypothesis::LoadIncrease,
        ]
    } else {
        &[Hypothesis::Spring, Hypothesis::Damper]
    };
    let d = detector(&cfg);
    drive(
        cfg,
        d,
        mark_s,
        kinds,
        |d, h, w| d.monitors()[w].alarm(h),
        |d| d.learned(),
    )
    .unwrap()
}

fn suite(spring_pct: f64, damper_pct: f64, layout: BodyAccelerometers) -> SuiteResult {
    let corners: &[Wheel] = match layout {
        BodyAccelerometers::Corners => &Wheel::ALL,
        BodyAccelerometers::FrontCornersRearCentre => &[Wheel::FL, Wheel::FR],
    };
    let result = fault_suite(
        corners,
        spring_pct,
        damper_pct,
        |cfg| cfg.vehicle.sensors.body_accelerometers = layout,
        |cfg| run(cfg, ONSET_S, false),
    );
    println!(
        "spring -{spring_pct} %, damper -{damper_pct} %, {layout:?}, no ride height: {}",
        result.summary()
    );
    for m in &result.misses {
        println!("  miss: {m}");
    }
    assert_eq!(result.runs, corners.len() * 10);
    result
}

/// Spring -30 % and damper -50 % on each corner (the fronts only with three accelerometers),
/// five settings each: the detection rate, reported.
#[test]
#[ignore = "acceptance report: 60 drives of 45 min; cargo test --release -- --ignored"]
fn spring_and_damper_faults_without_ride_height() {
    suite(30.0, 50.0, BodyAccelerometers::Corners);
    suite(30.0, 50.0, BodyAccelerometers::FrontCornersRearCentre);
}

/// Spring -15 % and damper -30 %: the detection rate, reported.
#[test]
#[ignore = "acceptance report: 40 drives of 45 min; cargo test --release -- --ignored"]
fn smaller_faults_without_ride_height() {
    suite(15.0, 30.0, BodyAccelerometers::Corners);
}

/// Added load, passengers on and off, a trailer: the spring or damper decisions, reported.
#[test]
#[ignore = "acceptance report: 15 drives of 75 min; cargo test --release -- --ignored"]
fn load_changes_without_ride_height() {
    let runs = load_runs();
    let out = par_map(&runs, |(_, cfg)| run(cfg.clone(), 0.0, true));
    let mut suspension = 0;
    let mut load = 0;
    for ((label, _), o) in runs.iter().zip(&out) {
        match o.first.map(|f| f.hypothesis) {
            Some(Hypothesis::LoadIncrease) => load += 1,
            Some(h) => {
                suspension += 1;
                println!("  {label}: {h:?} {:?}", o.first);
            }
            None => {}
        }
    }
    println!(
        "load changes, no ride height: {} runs, {suspension} with a spring or damper decision, {load} with a load decision first",
        runs.len()
    );
    assert_eq!(out.len(), 15);
}

/// The 50 fault-free hours: the false spring or damper decisions, reported.
#[test]
#[ignore = "acceptance report: 50 fault-free hours; cargo test --release -- --ignored"]
fn fault_free_hours_without_ride_height() {
    let runs = fault_free_hours();
    let out = par_map(&runs, |cfg| run(cfg.clone(), 0.0, false));
    let hours: f64 = runs.iter().map(|c| c.duration_s).sum::<f64>() / 3600.0;
    let false_findings: Vec<_> = out.iter().filter_map(|o| o.first).collect();
    println!(
        "fault-free, no ride height: {hours:.0} h, {} drives, {} with a spring or damper decision {false_findings:?}",
        runs.len(),
        false_findings.len()
    );
    assert_eq!(out.len(), runs.len());
}
