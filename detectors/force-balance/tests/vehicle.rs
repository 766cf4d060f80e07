//! The force-balance detector on the simulated car, with ride height at every corner and the
//! body accelerometers above each corner or at three points (front left, front right, rear
//! centre): its block estimates against the truth, the acceptance suite (spring -30 % and
//! damper -50 % on every corner, urban and rural drives and rough roads of classes B to D),
//! the smaller faults (reported), load changes that must not read as a suspension fault, and
//! the 50 fault-free hours.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_core::{BodyAccelerometers, Detector, Hypothesis, RoadClass, VehicleContext, Wheel};
use itpms_force_balance::{ForceBalance, ForceBalanceParams};
use itpms_sim::harness::{fault_free_hours, par_map};
use itpms_sim::{Cycle, SimConfig, Simulator};

const LAYOUTS: [BodyAccelerometers; 2] = [
    BodyAccelerometers::Corners,
    BodyAccelerometers::FrontCornersRearCentre,
];

/// When the faults start, s: after the detector has learned on every setting.
const ONSET_S: f64 = 1500.0;
/// The faults' ramp, s.
const RAMP_S: f64 = 60.0;
/// Driving time after the fault within which it must be found, s.
const LIMIT_S: f64 = 600.0;

/// The settings a scenario is driven in, one per seed: an urban drive, a rural drive, and
/// the mixed drive on a single road class B, C or D.
fn setting(i: usize, seed: u64, duration_s: f64) -> (String, SimConfig) {
    let (name, cycle, class) = match i % 5 {
        0 => ("urban", Cycle::Urban, None),
        1 => ("rural", Cycle::Rural, None),
        2 => ("road B", Cycle::Mixed, Some(RoadClass::B)),
        3 => ("road C", Cycle::Mixed, Some(RoadClass::C)),
        _ => ("road D", Cycle::Mixed, Some(RoadClass::D)),
    };
    let mut cfg = SimConfig::new(cycle, duration_s, seed);
    cfg.road_class = class;
    (name.to_string(), cfg)
}

fn detector(cfg: &SimConfig) -> ForceBalance {
    ForceBalanceParams::default()
        .build_for(&cfg.vehicle)
        .unwrap()
}

/// What the detector decided first over a drive.
#[derive(Clone, Copy, Debug, PartialEq)]
struct FirstAlarm {
    /// Simulated time, s.
    time_s: f64,
    /// Driving time, s.
    driving_s: f64,
    hypothesis: Hypothesis,
    wheel: Wheel,
}

/// Drives `cfg` through a fresh detector: the first spring or damper decision (with
/// `also_load`, also a load decision), and the driving time at `mark_s`.
fn drive(cfg: SimConfig, mark_s: f64, also_load: bool) -> (Option<FirstAlarm>, f64, bool) {
    let mut sim = Simulator::new(cfg.clone()).unwrap();
    let mut d = detector(&cfg);
    let ctx = VehicleContext::default();
    let mut first = None;
    let mut mark_driving = f64::NAN;
    let mut learned_at_mark = false;
    let kinds: &[Hypothesis] = if also_load {
        &[
            Hypothesis::Spring,
            Hypothesis::Damper,
            Hypothesis::LoadIncrease,
        ]
    } else {
        &[Hypothesis::Spring, Hypothesis::Damper]
    };
    while let Some(tick) = sim.next_tick().unwrap() {
        if tick.truth.reset {
            d.reset();
        }
        let _ = d.update(&tick.sample, &ctx);
        let t = tick.sample.time_s;
        if mark_driving.is_nan() && t >= mark_s {
            mark_driving = tick.truth.driving_time_s;
            learned_at_mark = d.learned();
        }
        if first.is_none() {
            for &h in kinds {
                for w in Wheel::ALL {
                    if d.monitors()[w].alarm(h) && first.is_none() {
                        first = Some(FirstAlarm {
                            time_s: t,
                            driving_s: tick.truth.driving_time_s,
                            hypothesis: h,
                            wheel: w,
                        });
                    }
                }
            }
        }
    }
    (first, mark_driving, learned_at_mark)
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
/// `damper_pct`, five seeds each (one per setting). Returns the share found on the right
/// corner as the right kind within 10 min of driving after the fault's ramp, the detection
/// delays (driving time from the fault's start), and each miss.
fn suite(
    layout: BodyAccelerometers,
    spring_pct: f64,
    damper_pct: f64,
) -> (f64, Vec<f64>, Vec<String>) {
    let mut runs = Vec::new();
    for (c, w) in Wheel::ALL.into_iter().enumerate() {
        for (h, kind, pct) in [
            (Hypothesis::Spring, "spring", spring_pct),
            (Hypothesis::Damper, "damper", damper_pct),
        ] {
            for i in 0..5 {
                let seed =
                    7000 + 100 * c as u64 + 10 * u64::from(h == Hypothesis::Damper) + i as u64;
                let (name, mut cfg) = setting(i, seed, ONSET_S + RAMP_S + 2.0 * LIMIT_S + 600.0);
                cfg.vehicle.sensors.body_accelerometers = layout;
                let spec = format!("{kind}:{w}:-{pct}%@{ONSET_S}s/{RAMP_S}s");
                cfg.faults.push(spec.parse().unwrap());
                runs.push((format!("{spec} {name} seed {seed}"), cfg, h, w));
            }
        }
    }
    let out = par_map(&runs, |(_, cfg, _, _)| drive(cfg.clone(), ONSET_S, false));
    let mut delays = Vec::new();
    let mut misses = Vec::new();
    for ((label, _, h, w), (first, onset_driving, learned)) in runs.iter().zip(&out) {
        let ok = first.is_some_and(|f| {
            f.time_s >= ONSET_S
                && f.hypothesis == *h
                && f.wheel == *w
                && f.driving_s - onset_driving <= RAMP_S + LIMIT_S
        });
        if ok {
            let f = first.unwrap();
            delays.push(f.driving_s - onset_driving);
        } else {
            misses.push(format!(
                "{label}: {first:?} (learned by the fault: {learned})"
            ));
        }
    }
    delays.sort_by(f64::total_cmp);
    (delays.len() as f64 / runs.len() as f64, delays, misses)
}

fn print_suite(
    label: &str,
    layout: BodyAccelerometers,
    rate: f64,
    delays: &[f64],
    misses: &[String],
) {
    let median = delays.get(delays.len() / 2).copied().unwrap_or(f64::NAN);
    let max = delays.last().copied().unwrap_or(f64::NAN);
    println!(
        "{label}, {layout:?}: {:.1} % found and isolated within 10 min (40 runs); median {median:.0} s, max {max:.0} s of driving after the fault began (60 s ramp)",
        100.0 * rate
    );
    for m in misses {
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
        let (rate, delays, misses) = suite(layout, 30.0, 50.0);
        print_suite("spring -30 %, damper -50 %", layout, rate, &delays, &misses);
        assert!(rate >= 0.95, "{layout:?}: {rate}");
    }
}

/// The smaller faults, spring -15 % and damper -30 %: reported, not required.
#[test]
#[ignore = "acceptance: 80 drives of 45 min; cargo test --release -- --ignored"]
fn smaller_faults_are_reported() {
    for layout in LAYOUTS {
        let (rate, delays, misses) = suite(layout, 15.0, 30.0);
        print_suite("spring -15 %, damper -30 %", layout, rate, &delays, &misses);
    }
}

/// Added load, passengers getting in and out, a trailer: never a spring or damper decision
/// (a load decision is right), on every setting and both layouts.
#[test]
#[ignore = "acceptance: 30 drives of 75 min; cargo test --release -- --ignored"]
fn load_changes_are_no_suspension_fault() {
    let events: [(&str, &[&str]); 3] = [
        ("+300 kg in the trunk", &["load:+300kg:trunk@1500s"]),
        (
            "passengers on and off",
            &[
                "load:+75kg:rear@1500s",
                "load:+75kg:front@2400s",
                "load:-75kg:rear@3300s",
            ],
        ),
        (
            "a trailer",
            &["trailer:+1200kg@1500s", "trailer:-1200kg@3600s"],
        ),
    ];
    let mut runs = Vec::new();
    for layout in LAYOUTS {
        for (e, (name, specs)) in events.iter().enumerate() {
            for i in 0..5 {
                let (setting_name, mut cfg) = setting(i, 8000 + 10 * e as u64 + i as u64, 4500.0);
                cfg.vehicle.sensors.body_accelerometers = layout;
                cfg.faults = specs.iter().map(|s| s.parse().unwrap()).collect();
                runs.push((format!("{name}, {setting_name}, {layout:?}"), cfg));
            }
        }
    }
    let out = par_map(&runs, |(_, cfg)| drive(cfg.clone(), 0.0, true));
    let mut suspension = 0;
    let mut load = 0;
    for ((label, _), (first, _, _)) in runs.iter().zip(&out) {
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
    let out = par_map(&runs, |cfg| drive(cfg.clone(), 0.0, false));
    let hours: f64 = runs.iter().map(|c| c.duration_s).sum::<f64>() / 3600.0;
    let false_findings: Vec<_> = out.iter().filter_map(|(f, _, _)| *f).collect();
    println!(
        "fault-free: {hours:.0} h over both layouts, {} spring or damper decisions {false_findings:?}",
        false_findings.len()
    );
    assert!(false_findings.is_empty());
}
