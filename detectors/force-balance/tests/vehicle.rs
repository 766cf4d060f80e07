//! The force-balance detector on the simulated car, with ride height at every corner and the
//! body accelerometers above each corner or at three points (front left, front right, rear
//! centre): its block estimates against the truth, the acceptance suite (spring -30 % and
//! damper -50 % on every corner, urban and rural drives and rough roads of classes B to D),
//! the smaller faults (reported), load changes that must not read as a suspension fault, and
//! the 50 fault-free hours.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_core::{BodyAccelerometers, Detector, Hypothesis, VehicleContext, Wheel};
use itpms_force_balance::{ForceBalance, ForceBalanceParams};
use itpms_sim::harness::{fault_free_hours, par_map};
use itpms_sim::suspension::{DriveOutcome, SuiteResult, drive, fault_suite, load_runs};
use itpms_sim::{Cycle, SimConfig, Simulator};

const LAYOUTS: [BodyAccelerometers; 2] = [
    BodyAccelerometers::Corners,
    BodyAccelerometers::FrontCornersRearCentre,
];

fn detector(cfg: &SimConfig) -> ForceBalance {
    ForceBalanceParams::default()
        .build_for(&cfg.vehicle)
        .unwrap()
}

/// Drives `cfg` through a fresh detector: its first spring or damper decision (with
/// `also_load`, also a load decision) and the driving time at `mark_s`.
fn run(cfg: SimConfig, mark_s: f64, also_load: bool) -> DriveOutcome {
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

/// A spring or damper fault on the front left, urban and rural: the fitted `ks/ms` and `Bs/ms`
/// of every corner against the truth (the simulator's quarter cars), before and after.
#[test]
fn the_block_estimates_follow_the_corners() {
    for layout in LAYOUTS {
        let mut cfg = SimConfig::new(Cycle::Rural, 1200.0, 3);
        cfg.vehicle.sensors.body_accelerometers = layout;
        cfg.faults.push("spring:fl:-30%@600s/30s".parse().unwrap());
        let mut sim = Simulator::new(cfg.clone()).unwrap();
        let mut d = detector(&cfg);
        let ctx = VehicleContext::default();
        let mut errors: Vec<[f64; 2]> = Vec::new();
        let mut last = None;
        while let Some(tick) = sim.next_tick().unwrap() {
            d.update(&tick.sample, &ctx);
            let est = d.last_estimates();
            if Some(est) == last {
                continue;
            }
            last = Some(est);
            // Away from the ramp.
            let t = tick.sample.time_s;
            if (590.0..660.0).contains(&t) {
                continue;
            }
            for w in Wheel::ALL {
                if let Some([k, b]) = est[w] {
                    let c = tick.truth.corner[w];
                    errors.push([
                        k / (c.ks_n_per_m / c.ms_kg) - 1.0,
                        b / (c.bs_ns_per_m / c.ms_kg) - 1.0,
                    ]);
                }
            }
        }
        let n = errors.len() as f64;
        let rms = |i: usize| (errors.iter().map(|e| e[i] * e[i]).sum::<f64>() / n).sqrt();
        let mean = |i: usize| errors.iter().map(|e| e[i]).sum::<f64>() / n;
        println!(
            "{layout:?}: {} block estimates; ks/ms error mean {:+.4} rms {:.4}; Bs/ms error mean {:+.4} rms {:.4}",
            errors.len(),
            mean(0),
            rms(0),
            mean(1),
            rms(1)
        );
        assert!(errors.len() > 200, "{layout:?}: {}", errors.len());
        // The least-squares fit is unbiased to within a percent and scatters by a few.
        assert!(mean(0).abs() < 0.01 && mean(1).abs() < 0.01, "{layout:?}");
        assert!(rms(0) < 0.05 && rms(1) < 0.05, "{layout:?}");
    }
}

/// The acceptance suite on one layout: every corner, spring `spring_pct` and damper
/// `damper_pct`, five settings each.
fn suite(layout: BodyAccelerometers, spring_pct: f64, damper_pct: f64) -> SuiteResult {
    fault_suite(
        &Wheel::ALL,
        spring_pct,
        damper_pct,
        |cfg| cfg.vehicle.sensors.body_accelerometers = layout,
        |cfg| run(cfg, itpms_sim::suspension::ONSET_S, false),
    )
}

fn print_suite(label: &str, layout: BodyAccelerometers, result: &SuiteResult) {
    println!("{label}, {layout:?}: {}", result.summary());
    for m in &result.misses {
        println!("  miss: {m}");
    }
}

/// Spring -30 % and damper -50 % on each corner, five settings each (urban, rural, roads B,
/// C and D), with each layout of body accelerometers: found on the right corner as the
/// right kind within 10 min of driving in at least 95 % of the runs.
#[test]
#[ignore = "acceptance: 80 drives of 45 min; cargo test --release -- --ignored"]
fn spring_and_damper_faults_are_found_on_their_corner() {
    for layout in LAYOUTS {
        let result = suite(layout, 30.0, 50.0);
        print_suite("spring -30 %, damper -50 %", layout, &result);
        assert!(result.rate() >= 0.95, "{layout:?}: {}", result.rate());
    }
}

/// The smaller faults, spring -15 % and damper -30 %: reported, not required.
#[test]
#[ignore = "acceptance: 80 drives of 45 min; cargo test --release -- --ignored"]
fn smaller_faults_are_reported() {
    for layout in LAYOUTS {
        let result = suite(layout, 15.0, 30.0);
        print_suite("spring -15 %, damper -30 %", layout, &result);
    }
}

/// Added load, passengers getting in and out, a trailer: never a spring or damper decision
/// (a load decision is right), on every setting and both layouts.
#[test]
#[ignore = "acceptance: 30 drives of 75 min; cargo test --release -- --ignored"]
fn load_changes_are_no_suspension_fault() {
    let mut runs = Vec::new();
    for layout in LAYOUTS {
        for (label, mut cfg) in load_runs() {
            cfg.vehicle.sensors.body_accelerometers = layout;
            runs.push((format!("{label}, {layout:?}"), cfg));
        }
    }
    let out = par_map(&runs, |(_, cfg)| run(cfg.clone(), 0.0, true));
    let mut suspension = 0;
    let mut load = 0;
    for ((label, _), o) in runs.iter().zip(&out) {
        let first = o.first;
        match first.map(|f| f.hypothesis) {
            Some(Hypothesis::LoadIncrease) => load += 1,
            Some(h) => {
                suspension += 1;
                println!("  {label}: {h:?} {first:?}");
            }
            None => {}
        }
    }
    println!(
        "load changes: {} runs, {suspension} with a spring or damper decision, {load} with a load decision first",
        runs.len()
    );
    assert_eq!(suspension, 0);
}

/// The 50 fault-free hours (every cycle, passengers and luggage on and off, a tyre change
/// with reset, an ignition-off), with each layout: no spring or damper decision.
#[test]
#[ignore = "acceptance: 50 fault-free hours twice; cargo test --release -- --ignored"]
fn fault_free_hours_have_no_suspension_finding() {
    let mut runs = Vec::new();
    for layout in LAYOUTS {
        for mut cfg in fault_free_hours() {
            cfg.vehicle.sensors.body_accelerometers = layout;
            runs.push(cfg);
        }
    }
    let out = par_map(&runs, |cfg| run(cfg.clone(), 0.0, false));
    let hours: f64 = runs.iter().map(|c| c.duration_s).sum::<f64>() / 3600.0;
    let false_findings: Vec<_> = out.iter().filter_map(|o| o.first).collect();
    println!(
        "fault-free: {hours:.0} h over both layouts, {} spring or damper decisions {false_findings:?}",
        false_findings.len()
    );
    assert!(false_findings.is_empty());
}
