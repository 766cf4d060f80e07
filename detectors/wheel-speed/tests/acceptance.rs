//! Acceptance of the wheel-speed detectors on simulated drives (default vehicle, R141 test
//! drive: rural and motorway at 40-130 km/h on roads A-C). The heavy Monte Carlo runs are
//! ignored in the default test run:
//! `cargo test --release -p itpms-wheel-speed --test acceptance -- --include-ignored --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use itpms_core::{PerWheel, Wheel, WheelSet};
use itpms_sim::harness::{Outcome, fault_free_hours, par_map, run_detector, score};
use itpms_sim::{Cycle, Fault, SimConfig};
use itpms_wheel_speed::{BetaComparator, RadiusDeviation, RadiusParams, beta};

/// Deflation starts here, after the 20 min warm soak (the detector learns in the first 10).
const FAULT_AT_S: f64 = 1200.0;
const RAMP_S: f64 = 60.0;

fn deflation(wheels: WheelSet, pct: f64) -> Fault {
    format!("puncture:{wheels}:-{pct}%@{FAULT_AT_S}s/{RAMP_S}s")
        .parse()
        .unwrap()
}

/// Beta on ideal inputs: thesis Table 5.11 (a -20 % tyre taken as +20 % angular speed).
#[test]
fn beta_reproduces_table_5_11() {
    let s = |set: &[Wheel]| PerWheel::from_fn(|w| if set.contains(&w) { 1.2 } else { 1.0 });
    let rows = [
        ("all nominal", s(&[]), 0.0),
        ("single", s(&[Wheel::FL]), 0.19),
        ("diagonal pair", s(&[Wheel::FL, Wheel::RR]), 0.36),
        ("same axle", s(&[Wheel::FL, Wheel::FR]), 0.0),
        ("same side", s(&[Wheel::FL, Wheel::RL]), 0.0),
        ("all four", s(&Wheel::ALL), 0.0),
    ];
    for (name, omega, table) in rows {
        let b = beta(&omega);
        println!("Table 5.11 {name:>13}: beta {b:.4} (thesis {table})");
        // The thesis prints two decimals: 0.2/1.05 = 0.1905, 0.4/1.1 = 0.3636.
        assert!((b - table).abs() < 0.005, "{name}: {b}");
    }
}

fn beta_run(cfg: SimConfig) -> Outcome {
    let mut d = BetaComparator::new().unwrap();
    run_detector(cfg, &mut d, |d| d.alarm(), FAULT_AT_S).unwrap()
}

#[test]
fn beta_sees_a_single_tyre_and_misses_the_axle_pair() {
    let base = SimConfig::new(Cycle::Regulation, FAULT_AT_S + RAMP_S + 600.0, 21);
    let configs = vec![
        base.clone()
            .with_fault(deflation(WheelSet::single(Wheel::FL), 20.0)),
        base.clone()
            .with_fault(deflation(WheelSet::of(&[Wheel::RL, Wheel::RR]), 45.0)),
        base.clone()
            .with_fault(deflation(WheelSet::of(&[Wheel::RL, Wheel::RR]), 20.0)),
        base.clone(),
    ];
    let out = par_map(&configs, |c| beta_run(c.clone()));
    let single = &out[0];
    println!("beta, -20 % FL: first alarm {:?}", single.first_alarm);
    let (t, set) = single.first_alarm.unwrap();
    assert!(t - FAULT_AT_S - RAMP_S < 600.0);
    assert!(
        set.contains(Wheel::FL),
        "the alarm names the diagonal holding FL: {set}"
    );
    for (o, name) in [
        (&out[1], "-45 % both rears"),
        (&out[2], "-20 % both rears"),
        (&out[3], "fault-free"),
    ] {
        println!("beta, {name}: first alarm {:?}", o.first_alarm);
        assert!(o.first_alarm.is_none(), "{name}");
    }
}

fn radius_run(cfg: SimConfig, use_gps: bool) -> Outcome {
    let mut d = RadiusParams {
        use_gps,
        ..RadiusParams::default()
    }
    .build()
    .unwrap();
    run_detector(cfg, &mut d, RadiusDeviation::alarm, 0.0).unwrap()
}

fn median(v: &[f64]) -> f64 {
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

#[test]
#[ignore]
fn radius_deviation_isolates_any_single_tyre_within_10_min() {
    let cases: Vec<(SimConfig, WheelSet)> = (0..40)
        .map(|i| {
            let w = Wheel::ALL[i % 4];
            let cfg = SimConfig::new(
                Cycle::Regulation,
                FAULT_AT_S + RAMP_S + 600.0,
                1000 + i as u64,
            )
            .with_fault(deflation(WheelSet::single(w), 20.0));
            (cfg, WheelSet::single(w))
        })
        .collect();
    let out = par_map(&cases, |(c, _)| radius_run(c.clone(), false));
    let truth: Vec<WheelSet> = cases.iter().map(|c| c.1).collect();
    let (rate, times, early) = score(&out, &truth, FAULT_AT_S, FAULT_AT_S + RAMP_S, 600.0);
    println!(
        "RadiusDeviation, -20 % single tyre, 40 runs: {:.1} % detected and isolated within 10 min, median {:.0} s, max {:.0} s, {early} alarms before the fault",
        rate * 100.0,
        median(&times),
        times.last().copied().unwrap_or(f64::NAN)
    );
    assert!(rate >= 0.95);
}

#[test]
#[ignore]
fn radius_deviation_isolates_two_tyre_patterns() {
    let patterns = [
        ("axle", WheelSet::of(&[Wheel::FL, Wheel::FR])),
        ("axle", WheelSet::of(&[Wheel::RL, Wheel::RR])),
        ("side", WheelSet::of(&[Wheel::FL, Wheel::RL])),
        ("side", WheelSet::of(&[Wheel::FR, Wheel::RR])),
        ("diagonal", WheelSet::of(&[Wheel::FL, Wheel::RR])),
        ("diagonal", WheelSet::of(&[Wheel::FR, Wheel::RL])),
    ];
    for kind in ["axle", "side", "diagonal"] {
        let cases: Vec<(SimConfig, WheelSet)> = patterns
            .iter()
            .filter(|(k, _)| *k == kind)
            .flat_map(|&(_, set)| {
                (0..10).map(move |i| {
                    let cfg = SimConfig::new(
                        Cycle::Regulation,
                        FAULT_AT_S + RAMP_S + 600.0,
                        2000 + set.bits() as u64 * 100 + i,
                    )
                    .with_fault(deflation(set, 20.0));
                    (cfg, set)
                })
            })
            .collect();
        let out = par_map(&cases, |(c, _)| radius_run(c.clone(), false));
        let truth: Vec<WheelSet> = cases.iter().map(|c| c.1).collect();
        let (rate, times, early) = score(&out, &truth, FAULT_AT_S, FAULT_AT_S + RAMP_S, 600.0);
        println!(
            "RadiusDeviation, -20 % {kind} pair, {} runs: {:.1} % isolated within 10 min, median {:.0} s, {early} alarms before the fault",
            cases.len(),
            rate * 100.0,
            median(&times)
        );
        assert!(rate >= 0.90, "{kind}");
    }
}

#[test]
#[ignore]
fn radius_deviation_with_gps_sees_all_four_within_60_min() {
    let cases: Vec<SimConfig> = (0..20)
        .map(|i| {
            SimConfig::new(Cycle::Regulation, FAULT_AT_S + RAMP_S + 3600.0, 3000 + i)
                .with_fault(deflation(WheelSet::ALL, 20.0))
        })
        .collect();
    let out = par_map(&cases, |c| radius_run(c.clone(), true));
    let truth = vec![WheelSet::ALL; cases.len()];
    let (rate, times, early) = score(&out, &truth, FAULT_AT_S, FAULT_AT_S + RAMP_S, 3600.0);
    println!(
        "RadiusDeviation with GPS, all four -20 %, 20 runs: {:.1} % detected within 60 min, median {:.0} s, {early} alarms before the fault",
        rate * 100.0,
        median(&times)
    );
    assert!(rate >= 0.90);
}

/// Fails today without GPS: 2 false detections, the rear left after a passenger's load on the
/// rear seat (+75 kg on top of +40 kg in the trunk, and +150 kg; about 57 kg more on each
/// rear corner moves the rear radii beyond the tolerated band). Measured in
/// docs/validation.md (wheel-speed detectors).
#[test]
#[ignore = "fails today without GPS: 2 false detections after rear-seat loads (docs/validation.md, wheel-speed detectors)"]
fn radius_deviation_has_no_false_detection_in_50_fault_free_hours() {
    let cases = fault_free_hours();
    for use_gps in [false, true] {
        let out = par_map(&cases, |c| radius_run(c.clone(), use_gps));
        let hours: f64 = cases.iter().map(|c| c.duration_s).sum::<f64>() / 3600.0;
        let driving: f64 = out.iter().map(|o| o.driving_s).sum::<f64>() / 3600.0;
        let alarms: Vec<_> = out
            .iter()
            .zip(&cases)
            .filter_map(|(o, c)| o.first_alarm.map(|a| (c.cycle, c.seed, a)))
            .collect();
        println!(
            "RadiusDeviation (gps: {use_gps}), {hours:.0} fault-free hours ({driving:.1} h driving): {} false detections {alarms:?}",
            alarms.len()
        );
        assert!(alarms.is_empty());
    }
}

/// Tyres learned on snow (a slip slope about three times the dry one), then a stretch where
/// the friction differs: at steady traction the changed slip moves the axle contrast by
/// 0.6-1 % of radius, more than a -20 % tyre does. The detector does not take it for the rear
/// tyres deflating (a fault-free winter drive of the soak, seed 900022). Without the slip
/// dead band (`slip_slope_spread` 0) it took the rear tyres for flat 30 s after learning as
/// long as the evidence's spread was the learning's alone; with the block-to-block scatter
/// in the spread this drive no longer shows that, so only the detector as configured is
/// asserted here.
#[test]
fn a_slip_change_on_snow_is_not_a_deflation() {
    let mut cfg = SimConfig::new(Cycle::Winter, 1500.0, 900_022);
    cfg.faults.push("load:+40kg:trunk@1200s".parse().unwrap());
    let mut d = RadiusDeviation::new().unwrap();
    let out = run_detector(cfg, &mut d, RadiusDeviation::alarm, 0.0).unwrap();
    assert_eq!(out.first_alarm, None);
}

/// Tyres learned on near-straight roads (RMS lateral acceleration 0.25 m/s^2 in the first
/// 10 min of the mixed cycle), then curves at 3 m/s^2: the frozen side-contrast model would
/// extrapolate there (a 1 % residual, both axles, the sign of the curve) and took the front
/// left for deflated at 2373 s of this fault-free soak drive (seed 900285); the detector
/// monitors cornering only up to three times the learned RMS, or 2 m/s^2.
#[test]
fn curves_sharper_than_the_learning_saw_are_not_a_deflation() {
    let cfg = SimConfig::new(Cycle::Mixed, 2500.0, 900_285);
    let mut d = RadiusDeviation::new().unwrap();
    let out = run_detector(cfg, &mut d, RadiusDeviation::alarm, 0.0).unwrap();
    assert_eq!(out.first_alarm, None);
}

/// What the radius deviation tells the supervisor's load rule (`Detector::load_explained`):
/// 300 kg put on the rear seat at a stop steps both rear radii by about 0.55 %, beyond the
/// decrease at which the test's evidence turns positive (about 0.35 %), and stays explained for
/// the rest of the drive; a rear left tyre that
/// loses 25 % of its air half an hour later, with no stop, shrinks beyond the load's step
/// and is not. The context's load-change flag is made here as the context stage makes it
/// (a door opened at a standstill, held for 600 s after moving off).
#[test]
fn a_load_step_is_explained_and_a_later_deflation_is_not() {
    use itpms_core::Detector;
    for (puncture, rl_explained) in [(false, true), (true, false)] {
        let mut cfg = SimConfig::new(Cycle::Regulation, 4800.0, 7);
        cfg.faults.push("load:+300kg:rear@1200s".parse().unwrap());
        if puncture {
            cfg.faults
                .push("puncture:rl:-25%@3000s/60s".parse().unwrap());
        }
        let d = drive_with_load_events(cfg);
        let rear = d.radius_change();
        let explained = d
            .load_explained()
            .expect("learned, with a load-change event");
        println!(
            "puncture {puncture}: rear radii {:.3} / {:.3} %, counted load {:.3} / {:.3} %, explained {explained:?}",
            100.0 * rear.rl,
            100.0 * rear.rr,
            100.0 * d.load_decrease().rl,
            100.0 * d.load_decrease().rr
        );
        assert!(
            rear.rr < -0.0035,
            "the load shrinks the rear radii past the level"
        );
        assert!(explained.contains(Wheel::RR));
        assert_eq!(explained.contains(Wheel::RL), rl_explained);
    }
}

/// Runs the radius deviation through `cfg` with the context's load-change flag made as the
/// context stage makes it (a door opened at a standstill, held for 600 s after moving off).
fn drive_with_load_events(cfg: SimConfig) -> RadiusDeviation {
    use itpms_core::{Detector, VehicleContext};
    let mut sim = itpms_sim::Simulator::new(cfg).unwrap();
    let mut d = RadiusDeviation::new().unwrap();
    let (mut door_at_stop, mut changed_until_s) = (false, f64::NEG_INFINITY);
    let mut ctx = VehicleContext::default();
    while let Some(tick) = sim.next_tick().unwrap() {
        let s = &tick.sample;
        let speed = s.wheel_speed_radps.fl.get().unwrap_or(0.0) * 0.3;
        let moving = speed > 1.0;
        if !moving && s.door_open.get() == Some(true) {
            door_at_stop = true;
        } else if moving && door_at_stop {
            door_at_stop = false;
            changed_until_s = s.time_s + 600.0;
        }
        ctx.load_changed = s.time_s < changed_until_s;
        let _ = d.update(s, &ctx);
    }
    d
}

/// A braked trailer of 1100 kg (three quarters of the default car's mass) hitched at a stop:
/// the front-drive car's driven wheels slip more at every tractive acceleration, which reads
/// as both fronts shrinking. The detector sees the slip slope grow and tells the load rule
/// that a load could explain the front wheels' decrease; on the same drive without the
/// trailer it sees nothing pulled, nor when both fronts lose a quarter of their air instead
/// (a deflation shrinks the radii; it does not steepen the slip slope).
#[test]
fn a_pulled_trailer_is_told_from_the_slip_slope() {
    use itpms_core::Detector;
    for (trailer, deflated) in [(false, false), (true, false), (false, true)] {
        let mut cfg = SimConfig::new(Cycle::Fmvss138, 4200.0, 1_900_044);
        if trailer {
            cfg.faults.push("trailer:+1100kg@1800s".parse().unwrap());
        }
        if deflated {
            cfg.faults
                .push("puncture:fl+fr:-25%@1800s/60s".parse().unwrap());
        }
        let d = drive_with_load_events(cfg);
        let explained = d
            .load_explained()
            .expect("learned, with a load-change event");
        println!(
            "trailer {trailer}, fronts -25 % {deflated}: towing {}, explained {explained:?}, radii {:?}",
            d.towing(),
            d.radius_change()
        );
        assert_eq!(d.towing(), trailer);
        if trailer {
            assert!(explained.contains(Wheel::FL) && explained.contains(Wheel::FR));
        }
        if deflated {
            assert!(!explained.contains(Wheel::FL) && !explained.contains(Wheel::FR));
        }
    }
}

/// A yaw-rate sensor whose offset moves by 0.01 rad/s between the drive the tyres were
/// learned in and the next (3 sd of a usual sensor's spread; added to the simulator's own
/// offset of each drive) would read as a left-right radius difference of `track * 0.01 / v`,
/// about 0.15 % on both axles in town. The detector measures the offset while the car stands
/// and takes it off: the side contrasts of the second drive stay within a few hundredths of
/// a percent.
#[test]
fn a_yaw_rate_offset_of_the_drive_is_not_a_radius_difference() {
    use itpms_core::{Detector, PerWheel, Signal, VehicleContext};
    use itpms_sim::TyreCondition;
    let vehicle = itpms_sim::VehicleDescription::default();
    let tyres = TyreCondition {
        cold_pressure_kpa: PerWheel::from_fn(|w| vehicle.axle(w.axle()).placard_pressure_kpa),
        radius_scale: PerWheel::new(1.0012, 0.9991, 1.0004, 0.9993),
        tread_worn_mm: PerWheel::splat(1.0),
        radius_offset_mm: PerWheel::splat(0.0),
        temperature_rise_k: PerWheel::splat(0.0),
    };
    let mut d = RadiusDeviation::new().unwrap();
    let ctx = VehicleContext::default();
    let mut clock_s = 0.0;
    let mut means = [0.0; 2];
    for (k, (cycle, duration_s, offset_radps)) in [
        (Cycle::Mixed, 1500.0, 0.005),
        (Cycle::Urban, 1200.0, -0.005),
    ]
    .into_iter()
    .enumerate()
    {
        let cfg = SimConfig {
            tyres: Some(tyres),
            clock_start_s: clock_s,
            ..SimConfig::new(cycle, duration_s, 21 + k as u64)
        };
        let mut sim = itpms_sim::Simulator::new(cfg).unwrap();
        let (mut sums, mut n, mut last) = ([0.0; 2], 0.0, [f64::NAN; 3]);
        while let Some(tick) = sim.next_tick().unwrap() {
            let mut sample = tick.sample;
            if let Some(yaw) = sample.yaw_rate_radps.finite() {
                sample.yaw_rate_radps = Signal::Valid(yaw + offset_radps);
            }
            let _ = d.update(&sample, &ctx);
            let c = d.contrasts();
            if d.learned() && c != last {
                last = c;
                sums[0] += c[0];
                sums[1] += c[1];
                n += 1.0;
            }
        }
        means = sums.map(|s| s / f64::max(n, 1.0));
        clock_s += duration_s + 12.0 * 3600.0;
    }
    println!(
        "second drive's side contrasts: front {:+.4} %, rear {:+.4} %",
        100.0 * means[0],
        100.0 * means[1]
    );
    assert!(d.learned());
    assert!(
        means.iter().all(|m| m.abs() < 0.0003),
        "side contrasts {means:?}"
    );
}
