//! The cautious-least-squares detector on the simulated car with a road-preview sensor:
//! a tyre losing 30 % of its vertical stiffness on one corner, on class B-D roads, and
//! fault-free hours with passengers and luggage coming and going.
//!
//! Heavy: `cargo test --release -p itpms-cls --test vehicle -- --include-ignored --nocapture`.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_cls::ClsParams;
use itpms_core::{Hypothesis, Wheel, WheelSet};
use itpms_sim::harness::{fault_free_hours, par_map, run_detector, score};
use itpms_sim::{Cycle, Fault, FaultKind, SimConfig, Simulator};

/// When the tyre starts losing air, and over how long, s.
const FAULT_AT_S: f64 = 1800.0;
const FAULT_RAMP_S: f64 = 60.0;
/// Detection limit after the loss, s.
const LIMIT_S: f64 = 600.0;

fn with_preview(mut cfg: SimConfig) -> SimConfig {
    cfg.vehicle.sensors.road_preview = true;
    cfg
}

/// The air loss that takes 30 % of a tyre's vertical stiffness:
/// `kt = kt_ref (c + (1 - c) p / p_ref)`, so `p` must fall by `0.3 / (1 - c)`.
fn kt_loss_fraction(cfg: &SimConfig) -> f64 {
    0.30 / (1.0 - cfg.vehicle.tyre.carcass_fraction)
}

fn fault_run(i: usize) -> (SimConfig, WheelSet) {
    let cycles = [Cycle::Urban, Cycle::Rough, Cycle::Mountain, Cycle::Winter];
    let cycle = cycles[i % cycles.len()];
    let wheel = Wheel::ALL[i % 4];
    let cfg = with_preview(SimConfig::new(
        cycle,
        FAULT_AT_S + FAULT_RAMP_S + LIMIT_S,
        700 + i as u64,
    ));
    let fraction = kt_loss_fraction(&cfg);
    let set = WheelSet::EMPTY.with(wheel);
    let cfg = cfg.with_fault(Fault {
        kind: FaultKind::AirLoss {
            wheels: set,
            fraction,
            diffusion: false,
        },
        at_s: FAULT_AT_S,
        duration_s: FAULT_RAMP_S,
    });
    (cfg, set)
}

/// The stiffness really falls by 30 %: the ground truth of one run.
#[test]
fn the_fault_takes_30_percent_of_the_stiffness() {
    let (cfg, set) = fault_run(0);
    let w = set.iter().next().unwrap();
    let mut sim = Simulator::new(cfg).unwrap();
    let (mut before, mut after) = (f64::NAN, f64::NAN);
    while let Some(tick) = sim.next_tick().unwrap() {
        let t = tick.sample.time_s;
        let kt = tick.truth.tyre_stiffness_n_per_m[w];
        let other = tick.truth.tyre_stiffness_n_per_m[Wheel::ALL[(w as usize + 1) % 4]];
        if t < FAULT_AT_S {
            before = kt / other;
        } else if t > FAULT_AT_S + FAULT_RAMP_S + 1.0 {
            after = kt / other;
            break;
        }
    }
    let drop = 1.0 - after / before;
    println!("kt drop {:.1} %", 100.0 * drop);
    assert!((drop - 0.30).abs() < 0.01, "{drop}");
}

#[test]
#[ignore = "Monte Carlo: run with --release -- --include-ignored"]
fn detects_a_30_percent_tyre_stiffness_loss_within_10_minutes() {
    let runs: Vec<(SimConfig, WheelSet)> = (0..20).map(fault_run).collect();
    let outcomes = par_map(&runs, |(cfg, _)| {
        let mut d = ClsParams::default().build().unwrap();
        run_detector(cfg.clone(), &mut d, |d| d.alarm(), 0.0).unwrap()
    });
    let truth: Vec<WheelSet> = runs.iter().map(|r| r.1).collect();
    let (share, delays, early) = score(
        &outcomes,
        &truth,
        FAULT_AT_S,
        FAULT_AT_S + FAULT_RAMP_S,
        LIMIT_S,
    );
    let median = delays.get(delays.len() / 2).copied().unwrap_or(f64::NAN);
    let mut onset: Vec<f64> = outcomes
        .iter()
        .filter_map(|o| o.first_alarm.map(|(t, _)| t - FAULT_AT_S))
        .collect();
    onset.sort_by(f64::total_cmp);
    println!(
        "cls, kt -30 % on one corner ({FAULT_RAMP_S} s loss), class B-D roads (urban, rough, mountain, winter), 20 runs: {:.0} % detected and isolated within {LIMIT_S} s of the loss (median {median:.0} s after it ended; {:.0} s median, {:.0} s worst after it began), {early} alarms before it",
        share * 100.0,
        onset.get(onset.len() / 2).copied().unwrap_or(f64::NAN),
        onset.last().copied().unwrap_or(f64::NAN),
    );
    assert!(share >= 0.9 && early == 0);
}

#[test]
#[ignore = "Monte Carlo: run with --release -- --include-ignored"]
fn no_false_detection_in_20_fault_free_hours_with_load_changes() {
    let runs: Vec<SimConfig> = fault_free_hours()
        .into_iter()
        .take(10)
        .map(with_preview)
        .collect();
    let hours: f64 = runs.iter().map(|c| c.duration_s).sum::<f64>() / 3600.0;
    let faults = [
        Hypothesis::Deflation,
        Hypothesis::Spring,
        Hypothesis::Damper,
    ];
    let outcomes = par_map(&runs, |cfg| {
        let mut d = ClsParams::default().build().unwrap();
        let out = run_detector(
            cfg.clone(),
            &mut d,
            |d| {
                faults
                    .iter()
                    .fold(WheelSet::EMPTY, |s, h| s.union(d.alarms(*h)))
            },
            0.0,
        )
        .unwrap();
        (out, d.counts(), d.classification())
    });
    let false_alarms = outcomes
        .iter()
        .filter(|(o, _, _)| o.first_alarm.is_some())
        .count();
    for (cfg, (o, counts, class)) in runs.iter().zip(&outcomes) {
        println!(
            "  {:?} seed {}: fault alarm {:?}, resets since learning {:?}, pattern {:?}",
            cfg.cycle, cfg.seed, o.first_alarm, counts, class
        );
    }
    println!(
        "cls: {false_alarms} fault-free drives of {} ({hours:.0} h) with a false tyre, spring or damper detection",
        runs.len()
    );
    assert_eq!(false_alarms, 0);
}

/// Spring and damper faults on the car (each losing half): the reset pattern names them.
#[test]
#[ignore = "Monte Carlo: run with --release -- --include-ignored"]
fn reset_patterns_name_spring_and_damper_faults_on_the_car() {
    let mut runs = Vec::new();
    for i in 0..8usize {
        let wheel = Wheel::ALL[i % 4];
        let cycle = [Cycle::Urban, Cycle::Rough][i % 2];
        let cfg = with_preview(SimConfig::new(
            cycle,
            FAULT_AT_S + FAULT_RAMP_S + LIMIT_S,
            900 + i as u64,
        ));
        let kind = if i < 4 {
            FaultKind::Spring(wheel, 0.5)
        } else {
            FaultKind::Damper(wheel, 0.5)
        };
        let h = if i < 4 {
            Hypothesis::Spring
        } else {
            Hypothesis::Damper
        };
        runs.push((
            cfg.with_fault(Fault {
                kind,
                at_s: FAULT_AT_S,
                duration_s: FAULT_RAMP_S,
            }),
            wheel,
            h,
        ));
    }
    let outcomes = par_map(&runs, |(cfg, _, h)| {
        let mut d = ClsParams::default().build().unwrap();
        let h = *h;
        let out = run_detector(cfg.clone(), &mut d, move |d| d.alarms(h), 0.0).unwrap();
        // The other fault hypotheses must stay quiet.
        let others = [
            Hypothesis::Deflation,
            Hypothesis::Spring,
            Hypothesis::Damper,
        ]
        .into_iter()
        .filter(|o| *o != h)
        .fold(WheelSet::EMPTY, |s, o| s.union(d.alarms(o)));
        (out, d.classification(), others)
    });
    let mut right = 0;
    for ((_, wheel, h), (o, class, others)) in runs.iter().zip(&outcomes) {
        let ok = o.final_alarm == WheelSet::EMPTY.with(*wheel) && others.is_empty();
        right += usize::from(ok);
        println!(
            "  {h:?} on {wheel:?}: alarm {:?} at {:?} s after onset, other alarms {others:?}, reset patterns since learning {:?}",
            o.final_alarm,
            o.first_alarm.map(|a| a.0 - FAULT_AT_S),
            class
        );
    }
    println!(
        "cls: {right} of {} spring and damper faults (to 50 %) named on the right corner, and nothing else, within {LIMIT_S} s",
        runs.len()
    );
    assert!(right * 10 >= runs.len() * 9);
}
