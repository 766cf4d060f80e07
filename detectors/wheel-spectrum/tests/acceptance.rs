//! Acceptance of the wheel-spectrum detector on simulated drives (default vehicle, no GPS
//! used). Heavy runs are ignored by default:
//! `cargo test --release -p itpms-wheel-spectrum --test acceptance -- --include-ignored --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use itpms_core::{
    Detector, PerWheel, Signal, Unavailable, VehicleContext, VehicleSample, WheelSet,
};
use itpms_sim::harness::{fault_free_hours, par_map, run_detector, score};
use itpms_sim::{Cycle, SimConfig};
use itpms_wheel_spectrum::WheelSpectrum;

const FAULT_AT_S: f64 = 1200.0;
const RAMP_S: f64 = 60.0;

#[test]
#[ignore]
fn all_four_at_minus_20_percent_within_60_min_without_gps() {
    let cases: Vec<SimConfig> = (0..20)
        .map(|i| {
            SimConfig::new(Cycle::Regulation, FAULT_AT_S + RAMP_S + 3600.0, 7000 + i).with_fault(
                format!("puncture:all:-20%@{FAULT_AT_S}s/{RAMP_S}s")
                    .parse()
                    .unwrap(),
            )
        })
        .collect();
    let out = par_map(&cases, |c| {
        let mut d = WheelSpectrum::new().unwrap();
        run_detector(c.clone(), &mut d, WheelSpectrum::alarm, 0.0).unwrap()
    });
    let truth = vec![WheelSet::ALL; cases.len()];
    let sets: Vec<String> = out.iter().map(|o| o.final_alarm.to_string()).collect();
    println!("WheelSpectrum, all four -20 %: wheels named at 60 min per run: {sets:?}");
    let (rate, delays, early) = score(&out, &truth, FAULT_AT_S, FAULT_AT_S + RAMP_S, 3600.0);
    println!(
        "WheelSpectrum, all four -20 %, 20 runs: {:.1} % detected (all four named) within 60 min, median {:.0} s, max {:.0} s, {early} alarms before the fault",
        rate * 100.0,
        delays.get(delays.len() / 2).copied().unwrap_or(f64::NAN),
        delays.last().copied().unwrap_or(f64::NAN)
    );
    assert!(rate >= 0.9);
}

#[test]
#[ignore]
fn no_false_detection_in_50_fault_free_hours() {
    let cases = fault_free_hours();
    let out = par_map(&cases, |c| {
        let mut d = WheelSpectrum::new().unwrap();
        run_detector(c.clone(), &mut d, WheelSpectrum::alarm, 0.0).unwrap()
    });
    let hours: f64 = cases.iter().map(|c| c.duration_s).sum::<f64>() / 3600.0;
    let alarms: Vec<_> = out
        .iter()
        .zip(&cases)
        .filter_map(|(o, c)| o.first_alarm.map(|a| (c.cycle, c.seed, a)))
        .collect();
    println!(
        "WheelSpectrum, {hours:.0} fault-free hours: {} false detections {alarms:?}",
        alarms.len()
    );
    assert!(alarms.is_empty());
}

#[test]
fn bad_input_is_unavailable_with_a_reason() {
    let ctx = VehicleContext::default();
    let mut d = WheelSpectrum::new().unwrap();
    let ok = |t: f64| VehicleSample {
        time_s: t,
        wheel_speed_radps: PerWheel::splat(Signal::Valid(70.0)),
        ..VehicleSample::default()
    };
    let e = d.update(&ok(1.0), &ctx);
    assert_eq!(
        e.unavailable,
        Some(Unavailable::MissingSignal(
            itpms_core::SignalId::HighRateWheelSpeed
        ))
    );
    let e = d.update(&ok(0.5), &ctx);
    assert_eq!(e.unavailable, Some(Unavailable::TimeNotIncreasing));
    let nan = VehicleSample {
        wheel_speed_radps: PerWheel::splat(Signal::Valid(f64::NAN)),
        ..ok(1.1)
    };
    assert_eq!(
        d.update(&nan, &ctx).unavailable,
        Some(Unavailable::InvalidSignal(itpms_core::SignalId::WheelSpeed))
    );
    let values = [70.0, f64::NAN];
    let block = itpms_core::Block {
        start_time_s: 1.2,
        sample_period_s: 1e-3,
        values: &values,
    };
    let bad = VehicleSample {
        wheel_speed_high_rate: PerWheel::splat(Some(block)),
        ..ok(1.2)
    };
    let e = d.update(&bad, &ctx);
    assert_eq!(
        e.unavailable,
        Some(Unavailable::InvalidSignal(
            itpms_core::SignalId::HighRateWheelSpeed
        ))
    );
    assert!(e.is_neutral());
}

#[test]
fn learns_a_reference_near_the_true_resonance_and_snapshots_it() {
    // 25 min of the R141 drive: the reference is learned on every wheel.
    let mut d = WheelSpectrum::new().unwrap();
    let cfg = SimConfig::new(Cycle::Regulation, 1500.0, 77);
    let mut sim = itpms_sim::Simulator::new(cfg).unwrap();
    let ctx = VehicleContext::default();
    let mut truth = PerWheel::splat(0.0);
    while let Some(t) = sim.next_tick().unwrap() {
        d.update(&t.sample, &ctx);
        truth = t.truth.torsional_frequency_hz;
    }
    println!(
        "windows learned {:?}, last estimates {:?}",
        d.learned_windows(),
        d.last_estimate_hz()
    );
    assert!(d.learned());
    let reference = d.reference_hz(85.0 / 3.6);
    println!("reference {reference:?}, true resonance {truth:?}");
    // The spectral peak of the road-excited mode sits about 1 Hz above the natural frequency
    // in the model; the detector works on changes of it.
    for (w, f) in reference.iter() {
        assert!((f - truth[w]).abs() < 1.5, "{w}: {f} vs {}", truth[w]);
    }
    let mut saved = Vec::new();
    d.snapshot(&mut saved);
    let mut other = WheelSpectrum::new().unwrap();
    other.restore(&saved).unwrap();
    assert_eq!(other.reference_hz(85.0 / 3.6), reference);
    assert!(other.restore(&saved[1..]).is_err());
}

mod random_input {
    use itpms_core::{Block, Detector, PerWheel, Signal, VehicleContext, VehicleSample};
    use itpms_wheel_spectrum::WheelSpectrum;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn never_panics_nor_gives_non_finite_or_unavailable_fault_evidence(
            ticks in prop::collection::vec(
                (-0.05..0.1f64, prop::array::uniform4(prop_oneof![Just(f64::NAN), 0.0..120.0f64]),
                 prop::collection::vec(prop_oneof![Just(f64::INFINITY), -50.0..150.0f64], 0..20),
                 prop_oneof![Just(1e-3), Just(0.0), Just(-1e-3), Just(2e-3)]),
                1..120,
            )
        ) {
            let ctx = VehicleContext::default();
            let mut d = WheelSpectrum::new().unwrap();
            let mut t = 0.0;
            for (dt, speeds, values, period) in &ticks {
                t += dt;
                let block = Block { start_time_s: t, sample_period_s: *period, values };
                let sample = VehicleSample {
                    time_s: t,
                    wheel_speed_radps: PerWheel::from_array(*speeds).map(Signal::Valid),
                    wheel_speed_high_rate: PerWheel::splat(Some(block)),
                    ..VehicleSample::default()
                };
                let e = d.update(&sample, &ctx);
                prop_assert!(e.llr.iter().all(|(_, h)| h.0.iter().all(|x| x.is_finite())));
                if !e.is_available() {
                    prop_assert!(e.is_neutral());
                }
            }
        }
    }
}
