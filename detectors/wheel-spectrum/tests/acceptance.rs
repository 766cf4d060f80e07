//! Acceptance of the wheel-spectrum detector on simulated drives (default vehicle, no GPS
//! used). Heavy runs are ignored by default:
//! `cargo test --release -p itpms-wheel-spectrum --test acceptance -- --include-ignored --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use itpms_core::decision::CommonLossBand;
use itpms_core::{
    Block, Detector, PerWheel, Signal, Unavailable, VehicleContext, VehicleSample, Wheel, WheelSet,
};
use itpms_sim::harness::{fault_free_hours, par_map, run_detector, score};
use itpms_sim::{Cycle, SimConfig};
use itpms_wheel_spectrum::{SpectrumParams, WheelSpectrum};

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

/// The high-rate wheel speed of four wheels rolling at 25 m/s whose torsional resonance is
/// at `resonance_hz`: white noise through a lightly damped resonator, sampled at 1 kHz.
struct Resonant {
    state: [[f64; 2]; 4],
    rng: u64,
    time_s: f64,
}

impl Resonant {
    const RATE_HZ: f64 = 1000.0;
    const TICK: usize = 12;
    const OMEGA_RADPS: f64 = 25.0 / 0.3;

    fn new() -> Self {
        Resonant {
            state: [[0.0; 2]; 4],
            rng: 0x9e37_79b9_7f4a_7c15,
            time_s: 0.0,
        }
    }

    /// A uniform number in (-0.5, 0.5) (xorshift).
    fn noise(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    /// Drives `d` for `seconds` with the resonance at `resonance_hz`; returns the largest
    /// deflation increment it gave.
    fn drive(&mut self, d: &mut WheelSpectrum, resonance_hz: f64, seconds: f64) -> f64 {
        self.drive_each(d, [resonance_hz; 4], seconds)
    }

    /// As [`drive`](Self::drive), with a resonance per wheel (front left, front right, rear
    /// left, rear right).
    fn drive_each(&mut self, d: &mut WheelSpectrum, resonance_hz: [f64; 4], seconds: f64) -> f64 {
        let ctx = VehicleContext::default();
        let dt = 1.0 / Self::RATE_HZ;
        let coefficients = resonance_hz.map(|f| {
            let w = 2.0 * std::f64::consts::PI * f * dt;
            let r: f64 = (-0.06 * 2.0 * std::f64::consts::PI * f * dt).exp();
            (2.0 * r * w.cos(), -r * r)
        });
        let mut largest = f64::NEG_INFINITY;
        let ticks = (seconds * Self::RATE_HZ / Self::TICK as f64) as usize;
        for _ in 0..ticks {
            let mut values = [[0.0; Self::TICK]; 4];
            for (wheel, v) in values.iter_mut().enumerate() {
                let (a1, a2) = coefficients[wheel];
                for x in v.iter_mut() {
                    let e = self.noise();
                    let [y1, y2] = self.state[wheel];
                    let y = a1 * y1 + a2 * y2 + e;
                    self.state[wheel] = [y, y1];
                    *x = Self::OMEGA_RADPS + 0.01 * y + 0.002 * self.noise();
                }
            }
            let blocks = values.each_ref().map(|v| Block {
                start_time_s: self.time_s,
                sample_period_s: dt,
                values: v,
            });
            self.time_s += Self::TICK as f64 * dt;
            let sample = VehicleSample {
                time_s: self.time_s,
                wheel_speed_radps: PerWheel::splat(Signal::Valid(Self::OMEGA_RADPS)),
                wheel_speed_high_rate: PerWheel::from_array(blocks.map(Some)),
                ..VehicleSample::default()
            };
            let e = d.update(&sample, &ctx);
            for (_, h) in e.llr.iter() {
                largest = largest.max(h[itpms_core::Hypothesis::Deflation]);
            }
        }
        largest
    }
}

/// Learned on a 45 Hz resonance, the detector takes a peak 8 Hz lower (more than two and a
/// half designed drops: a spurious peak at the band's edge) for nothing, and one 2 Hz lower
/// (a tyre about 25 % down) for a deflation of every wheel. Without the rule the 8 Hz drop,
/// clipped to four standard deviations, is the strongest evidence of all. (The drop comes
/// on all four at once: the common loss is not forgiven here, see the next test.)
#[test]
fn a_peak_far_below_the_reference_is_spurious_and_a_designed_drop_is_not() {
    let unbounded = SpectrumParams {
        spurious_shifts: 1e9,
        common_loss: CommonLossBand::NONE,
        ..SpectrumParams::default()
    };
    let mut d = unbounded.build().unwrap();
    let mut bus = Resonant::new();
    bus.drive(&mut d, 45.0, 700.0);
    let counted = bus.drive(&mut d, 37.0, 300.0);
    assert!(counted > 0.0 && !d.alarm().is_empty(), "{counted}");

    let mut d = SpectrumParams {
        common_loss: CommonLossBand::NONE,
        ..SpectrumParams::default()
    }
    .build()
    .unwrap();
    let mut bus = Resonant::new();
    bus.drive(&mut d, 45.0, 900.0);
    assert!(d.learned(), "learned {:?}", d.learned_windows());
    let reference = d.reference_hz(25.0);
    for (w, f) in reference.iter() {
        assert!((f - 45.0).abs() < 1.0, "{w}: reference {f} Hz");
    }
    let spurious = bus.drive(&mut d, 37.0, 300.0);
    println!("largest increment on the 37 Hz peaks: {spurious}");
    assert!(spurious <= 0.0, "a spurious peak gave evidence {spurious}");
    assert!(d.alarm().is_empty());
    let drop = bus.drive(&mut d, 43.0, 300.0);
    println!("largest increment on the 43 Hz peaks: {drop}");
    assert_eq!(
        d.alarm(),
        WheelSet::ALL,
        "estimates {:?}",
        d.last_estimate_hz()
    );
}

/// A loss common to all four tyres is forgiven while it is inside the band, so the same
/// 2 Hz drop on all four at once (about 17 % of pressure on this resonance, past the band)
/// is found only once the smoothed losses have followed it past the band: later than
/// without the band, and within the 20 min of FMVSS 138's all-four test.
#[test]
fn a_loss_of_all_four_at_once_is_found_once_past_the_band() {
    let time_to_alarm = |common_loss| {
        let mut d = SpectrumParams {
            common_loss,
            ..SpectrumParams::default()
        }
        .build()
        .unwrap();
        let mut bus = Resonant::new();
        bus.drive(&mut d, 45.0, 900.0);
        assert!(d.learned());
        let mut t = 0.0;
        while d.alarm() != WheelSet::ALL && t < 3600.0 {
            bus.drive(&mut d, 43.0, 30.0);
            t += 30.0;
        }
        t
    };
    let (none, band) = (
        time_to_alarm(CommonLossBand::NONE),
        time_to_alarm(CommonLossBand::default()),
    );
    println!("all four 2 Hz low: alarm after {none:.0} s without the band, {band:.0} s with it");
    assert!(none <= 300.0, "{none}");
    assert!(band >= none && band <= 1200.0, "{band}");
    let smoothed = {
        let mut d = WheelSpectrum::new().unwrap();
        let mut bus = Resonant::new();
        bus.drive(&mut d, 45.0, 900.0);
        bus.drive(&mut d, 43.0, 1800.0);
        d.smoothed_loss()
    };
    for (w, l) in smoothed.iter() {
        assert!(*l > 0.15, "{w}: smoothed loss {l}");
    }
}

/// A wheel whose peak lies far from the other three's (a lightly excited wheel's spectrum
/// peaking near the band's top) learns no reference from it; it learns once its peak
/// agrees with theirs. Without the agreement it learns the odd peak as its reference.
#[test]
fn a_wheel_learns_only_estimates_that_agree_with_the_other_wheels() {
    let odd = [45.0, 45.0, 62.0, 45.0];
    let mut d = WheelSpectrum::new().unwrap();
    let mut bus = Resonant::new();
    bus.drive_each(&mut d, odd, 900.0);
    let windows = d.learned_windows();
    println!("odd rear left: windows learned {windows:?}");
    assert_eq!(windows[Wheel::RL], 0);
    for w in [Wheel::FL, Wheel::FR, Wheel::RR] {
        assert!(windows[w] >= 20, "{w}: {}", windows[w]);
    }
    assert!(d.monitoring() && !d.learned());
    bus.drive(&mut d, 45.0, 900.0);
    assert!(d.learned(), "{:?}", d.learned_windows());
    let reference = d.reference_hz(25.0)[Wheel::RL];
    assert!(
        (reference - 45.0).abs() < 1.0,
        "rear left reference {reference} Hz"
    );

    let mut d = SpectrumParams {
        learn_agreement_hz: 1e9,
        ..SpectrumParams::default()
    }
    .build()
    .unwrap();
    let mut bus = Resonant::new();
    bus.drive_each(&mut d, odd, 900.0);
    let reference = d.reference_hz(25.0)[Wheel::RL];
    assert!(
        (reference - 62.0).abs() < 1.5,
        "rear left reference {reference} Hz"
    );
}
