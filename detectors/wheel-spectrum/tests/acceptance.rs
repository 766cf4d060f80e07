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

/// A healthy tyre's loss as the detector reads it, by speed: the median of the monitored
/// windows' loss estimates (%, positive a loss) per 20 km/h band over two 4 h mixed drives
/// (seeds 6100-6101), without the speed dependence (the detector before it landed) and with
/// it, on the default car and two fleet variants (17, test half, the steepest of its half at
/// 0.068 Hz per m/s; 30, tuning half, 0.025, near the flat end at 0.017; both with the 1 kHz
/// signal). The spread of the medians over the bands (of
/// at least 100 windows, four bands or more) is asserted below 3 points with it (the designed
/// loss is 20 points): 1.8, 2.0 and 1.0; without it 6.8, 11.1 and 4.1.
#[test]
#[ignore]
fn a_healthy_tyre_reads_alike_at_every_speed() {
    use itpms_core::Hypothesis;
    let fleet = itpms_sim::fleet::Fleet::standard();
    let cars = [
        ("default car", itpms_core::VehicleDescription::default()),
        ("variant 17", fleet.variant(17).unwrap().vehicle),
        ("variant 30", fleet.variant(30).unwrap().vehicle),
    ];
    let without = SpectrumParams {
        speed_slope_prior_hz_per_mps: 0.0,
        speed_slope_windows: 0,
        ..SpectrumParams::default()
    };
    let cases: Vec<(usize, bool, SimConfig)> = (0..cars.len())
        .flat_map(|car| {
            [false, true].into_iter().flat_map(move |with| {
                (0..2).map(move |s| {
                    (
                        car,
                        with,
                        SimConfig::new(Cycle::Mixed, 4.0 * 3600.0, 6100 + s),
                    )
                })
            })
        })
        .map(|(car, with, mut c)| {
            c.vehicle = cars[car].1.clone();
            // The ABS ECU's 1 kHz signal, which a variant's sensor set may not pass on.
            c.vehicle.sensors.high_rate_wheel_speed_hz = 1000.0;
            (car, with, c)
        })
        .collect();
    let out = par_map(&cases, |(_, with, c)| {
        let params = if *with {
            SpectrumParams::default()
        } else {
            without
        };
        let mut d = params.build_for(&c.vehicle).unwrap();
        let mut sim = itpms_sim::Simulator::new(c.clone()).unwrap();
        let radius = c.vehicle.nominal_rolling_radius_m();
        let ctx = VehicleContext::default();
        let mut losses = Vec::new();
        while let Some(t) = sim.next_tick().unwrap() {
            let e = d.update(&t.sample, &ctx);
            let kmh = t.sample.wheel_speed_radps[Wheel::FL]
                .finite()
                .unwrap_or(0.0)
                * radius
                * 3.6;
            for (_, m) in e.magnitude.iter() {
                if let Some(m) = m[Hypothesis::Deflation] {
                    losses.push((kmh, -100.0 * m.relative_change));
                }
            }
        }
        (losses, d.speed_slope_hz_per_mps())
    });
    for (car, (name, _)) in cars.iter().enumerate() {
        for with in [false, true] {
            let mut bands = vec![Vec::new(); 7];
            let mut slopes = Vec::new();
            for ((c, w, _), (losses, slope)) in cases.iter().zip(&out) {
                if *c != car || *w != with {
                    continue;
                }
                slopes.push(format!("{slope:.3}"));
                for &(kmh, loss) in losses {
                    if let Some(b) = bands.get_mut((kmh / 20.0) as usize) {
                        b.push(loss);
                    }
                }
            }
            let medians: Vec<(usize, f64)> = bands
                .iter_mut()
                .enumerate()
                .filter(|(_, b)| b.len() >= 100)
                .map(|(i, b)| {
                    b.sort_by(f64::total_cmp);
                    (i * 20, b[b.len() / 2])
                })
                .collect();
            let lo = medians.iter().map(|m| m.1).fold(f64::INFINITY, f64::min);
            let hi = medians
                .iter()
                .map(|m| m.1)
                .fold(f64::NEG_INFINITY, f64::max);
            let table: Vec<String> = medians
                .iter()
                .map(|(k, m)| format!("{k}-{}: {m:+.1}", k + 20))
                .collect();
            println!(
                "{name}, {}: median loss read by km/h {}; spread {:.1} points; slopes learned {slopes:?} Hz per m/s",
                if with {
                    "with the speed dependence"
                } else {
                    "without"
                },
                table.join(", "),
                hi - lo
            );
            assert!(medians.len() >= 4, "{name}: {} speed bands", medians.len());
            if with {
                assert!(hi - lo < 3.0, "{name}: spread {:.1}", hi - lo);
            }
        }
    }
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

/// The high-rate wheel speed of four wheels rolling at 25 m/s (or `omega_radps`) whose
/// torsional resonance is at `resonance_hz`: white noise through a lightly damped resonator,
/// sampled at 1 kHz.
struct Resonant {
    state: [[f64; 2]; 4],
    rng: u64,
    time_s: f64,
    omega_radps: f64,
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
            omega_radps: Self::OMEGA_RADPS,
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
                    *x = self.omega_radps + 0.01 * y + 0.002 * self.noise();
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
                wheel_speed_radps: PerWheel::splat(Signal::Valid(self.omega_radps)),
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

/// The spectral peak of a car's road-excited mode rises with speed (0.017-0.073 Hz per m/s
/// over the fleet). Here 0.06 Hz per m/s: learned at 33 m/s, the peak sits 1.1 Hz lower at
/// 14 m/s, past the middle of the designed 1.5 Hz drop. Without the speed dependence the
/// detector names a tyre within minutes in town; with it, learned from the windows
/// after the reset, it names none. Once learned the dependence is kept, so a loss of all
/// four met later at another speed is still found.
#[test]
fn a_reference_learned_on_the_motorway_is_not_taken_for_a_loss_in_town() {
    let peak_hz = |speed_mps: f64| 45.0 + 0.06 * (speed_mps - 33.0);
    let town = |d: &mut WheelSpectrum, bus: &mut Resonant, drop_hz: f64| {
        bus.omega_radps = 14.0 / 0.3;
        let mut t = 0.0;
        while d.alarm().is_empty() && t < 3600.0 {
            bus.drive(d, peak_hz(14.0) - drop_hz, 30.0);
            t += 30.0;
        }
        t
    };
    let motorway = |params: SpectrumParams| {
        let mut d = SpectrumParams {
            common_loss: CommonLossBand::NONE,
            ..params
        }
        .build()
        .unwrap();
        let mut bus = Resonant::new();
        bus.omega_radps = 33.0 / 0.3;
        bus.drive(&mut d, peak_hz(33.0), 1200.0);
        assert!(d.learned(), "learned {:?}", d.learned_windows());
        (d, bus)
    };
    let (mut without, mut bus) = motorway(SpectrumParams {
        speed_slope_prior_hz_per_mps: 0.0,
        speed_slope_windows: 0,
        ..SpectrumParams::default()
    });
    let named_after_s = town(&mut without, &mut bus, 0.0);
    println!(
        "without the speed dependence: {} named after {named_after_s} s in town",
        without.alarm()
    );
    assert!(!without.alarm().is_empty());

    let learned_in = SpectrumParams {
        speed_slope_windows: 80,
        ..SpectrumParams::default()
    };
    let (mut with, mut bus) = motorway(learned_in);
    let t = town(&mut with, &mut bus, 0.0);
    let slope = with.speed_slope_hz_per_mps();
    println!(
        "with it: {} named after {t} s in town; slope learned {slope:.4} Hz per m/s",
        with.alarm()
    );
    assert!(with.alarm().is_empty());
    // Of the 80 windows about 40 at each speed, 19 m/s and 1.14 Hz apart: the line's sums
    // are 20 * 19^2 = 7220 (m/s)^2 and 20 * 19 * 1.14 = 433 Hz m/s, and the prior (0.034
    // Hz per m/s weighing 2000) shrinks the slope to (433 + 68) / (7220 + 2000) = 0.054.
    assert!((slope - 0.0543).abs() < 0.004, "{slope}");
    // Back on the motorway, then all four 2 Hz down (about 17 % of pressure) in town.
    bus.omega_radps = 33.0 / 0.3;
    bus.drive(&mut with, peak_hz(33.0), 600.0);
    let found_after_s = town(&mut with, &mut bus, 2.0);
    println!(
        "all four 2 Hz down in town: {} named after {found_after_s} s",
        with.alarm()
    );
    assert!(!with.alarm().is_empty() && found_after_s < 3600.0);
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
