//! The chassis-spectrum detector on the simulated car: the wheel hop it sees against the
//! quarter car's closed form, its indifference to road roughness, and the acceptance suites
//! (kt -30 % on one corner; 20 fault-free hours with road-class and load changes).
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_chassis_spectrum::{ChassisSpectrum, ChassisSpectrumParams};
use itpms_core::model::{Coefficients, QuarterCarParams};
use itpms_core::{Detector, RoadClass, VehicleContext, Wheel, WheelSet};
use itpms_sim::harness::road_input::{
    chassis_fault_free_suite, chassis_tyre_stiffness_suite, held_speed_run,
};
use itpms_sim::{Cycle, Fault, FaultKind, SimConfig, Simulator};

/// The band centroid of the quarter car's chassis acceleration on an ISO 8608 road (flat
/// road-velocity spectrum) in closed form: the power-weighted mean of the detector's bins
/// with power `|G(j w)|^2 / w^2`, `G` the transfer function of DOMAIN.md 4.
fn closed_form_centroid_hz(kt: f64) -> f64 {
    let p = ChassisSpectrumParams::default();
    let car = QuarterCarParams {
        kt_n_per_m: kt,
        ..QuarterCarParams::default()
    };
    let [a1, a2, a3, a4, b1, b2] = Coefficients::of(&car).unwrap().0;
    let (mut sum, mut moment) = (0.0, 0.0);
    for k in 0..p.bins {
        let f = p.band_low_hz + f64::from(k) * p.bin_hz;
        let w = 2.0 * std::f64::consts::PI * f;
        let (w2, w3) = (w * w, w * w * w);
        let (re, im) = (w2 * w2 - a2 * w2 + a4, a3 * w - a1 * w3);
        let gain2 = (b2 * b2 * w2 * w2 + b1 * b1 * w3 * w3) / (re * re + im * im);
        sum += gain2 / w2;
        moment += f * gain2 / w2;
    }
    moment / sum
}

/// Drives `cfg` and returns the detector and each corner's mean band centroid and mean
/// eq 3.2 distance over the windows of `[from_s, to_s)`.
fn centroids(cfg: SimConfig, from_s: f64, to_s: f64) -> (ChassisSpectrum, [f64; 4], [f64; 4]) {
    let mut sim = Simulator::new(cfg).unwrap();
    let mut d = ChassisSpectrumParams::default().build().unwrap();
    let ctx = VehicleContext::default();
    let (mut sum, mut n, mut distance) = ([0.0; 4], [0usize; 4], [0.0; 4]);
    let mut seen = [None; 4];
    while let Some(tick) = sim.next_tick().unwrap() {
        d.update(&tick.sample, &ctx);
        let t = tick.sample.time_s;
        for (i, w) in Wheel::ALL.into_iter().enumerate() {
            let last = d.corners()[w].last();
            if last != seen[i] {
                seen[i] = last;
                if let Some(s) = last
                    && t >= from_s
                    && t < to_s
                {
                    sum[i] += s.centroid_hz;
                    distance[i] += s.distance;
                    n[i] += 1;
                }
            }
        }
    }
    let mean = std::array::from_fn(|i| sum[i] / n[i] as f64);
    let distance = std::array::from_fn(|i| distance[i] / n[i] as f64);
    (d, mean, distance)
}

/// kt -30 % on the front left at 900 s of the FMVSS 138 drive on a class C road: the band
/// centroid of that corner falls as the quarter car's closed form says (within 1.5 %: the
/// 1 s frames smear the spectrum by about a bin), the others' stay within the warm-up tolerance, and the detector decides
/// on the front left only.
#[test]
fn a_soft_tyre_lowers_its_corner_s_wheel_hop() {
    let mut cfg = SimConfig::new(Cycle::Fmvss138, 1500.0, 31);
    cfg.road_class = Some(RoadClass::C);
    let fraction = 0.30 / (1.0 - cfg.vehicle.tyre(itpms_core::Axle::Front).carcass_fraction);
    let cfg = cfg.with_fault(Fault {
        kind: FaultKind::AirLoss {
            wheels: WheelSet::EMPTY.with(Wheel::FL),
            fraction,
            diffusion: false,
        },
        at_s: 900.0,
        duration_s: 30.0,
    });
    let (d, after, distance) = centroids(cfg, 960.0, 1500.0);
    let before = d.learned_means().map(|m| m[0].exp());
    let ratio = after[0] / before[Wheel::FL];
    let (nominal, soft) = (
        closed_form_centroid_hz(200e3),
        closed_form_centroid_hz(140e3),
    );
    let closed_form = soft / nominal;
    println!(
        "band centroid FL {:.2} -> {:.2} Hz (ratio {ratio:.3}; closed form {nominal:.2} -> {soft:.2} Hz, ratio {closed_form:.3}); other corners {:.3} {:.3} {:.3}",
        before[Wheel::FL],
        after[0],
        after[1] / before[Wheel::FR],
        after[2] / before[Wheel::RL],
        after[3] / before[Wheel::RR],
    );
    assert!((before[Wheel::FL] / nominal - 1.0).abs() < 0.015);
    assert!(
        (ratio / closed_form - 1.0).abs() < 0.015,
        "{ratio} vs {closed_form}"
    );
    for (i, w) in [Wheel::FR, Wheel::RL, Wheel::RR].into_iter().enumerate() {
        // Within the detector's tolerance: the tyres warm up after learning (about 1 %).
        assert!((after[i + 1] / before[w] - 1.0).abs() < 0.02, "{w:?}");
    }
    assert_eq!(d.alarm(), WheelSet::EMPTY.with(Wheel::FL));
    // Eq 3.2 against the learned spectrum, averaged over the windows after the loss: the
    // soft corner's squared difference stands out (one window's alone scatters too much
    // to decide on).
    println!("eq 3.2 distance, mean of the windows after the loss: {distance:.4?}");
    let others = distance[1].max(distance[2]).max(distance[3]);
    assert!(distance[0] > 3.0 * others, "{distance:?}");
}

/// The normalised spectrum is the corner's, not the road's: the centroids on a class B road
/// and on a class D road (four times rougher in amplitude) agree within 1 % (half the
/// detector's tolerance; 10 min of driving leaves about 0.3 % of scatter).
#[test]
fn road_roughness_drops_out() {
    let mut learned = Vec::new();
    for class in [RoadClass::B, RoadClass::D] {
        let mut cfg = SimConfig::new(Cycle::Fmvss138, 600.0, 32);
        cfg.road_class = Some(class);
        let (_, c, _) = centroids(cfg, 0.0, 600.0);
        println!("class {class:?}: band centroids {c:.3?} Hz");
        learned.push(c);
    }
    for i in 0..4 {
        assert!(
            (learned[0][i] / learned[1][i] - 1.0).abs() < 0.01,
            "{learned:?}"
        );
    }
}

#[test]
fn held_speed_runs_are_what_they_say() {
    let (cfg, set) = held_speed_run(4);
    assert_eq!(cfg.cycle, Cycle::Fmvss138);
    assert_eq!(cfg.road_class, Some(RoadClass::C));
    assert!(!cfg.vehicle.sensors.road_preview);
    assert_eq!(set, WheelSet::EMPTY.with(Wheel::FL));
}

/// Acceptance: kt -30 % on one corner within 10 min in at least 90 % of runs on class B-D
/// roads (mixed cycles, and held at 50-100 km/h), no alarm before the loss.
#[test]
#[ignore = "Monte Carlo: 40 drives of 41 min; cargo test --release -- --include-ignored"]
fn detects_a_soft_tyre_on_one_corner() {
    let (share, early) = chassis_tyre_stiffness_suite("chassis-spectrum", make, |d| d.alarm());
    assert!(share >= 0.9, "{share}");
    assert_eq!(early, 0);
}

/// Acceptance: no false detection in 20 fault-free hours with road-class and load changes,
/// a tyre change with its reset and an ignition-off.
#[test]
#[ignore = "Monte Carlo: 20 h of driving; cargo test --release -- --include-ignored"]
fn no_false_detection_in_20_fault_free_hours() {
    let false_alarms = chassis_fault_free_suite(
        "chassis-spectrum",
        make,
        |d| d.alarm(),
        |d| {
            let c = d.changes().map(|c| c[0].exp_m1());
            format!(
                "last centroid changes {:+.3} {:+.3} {:+.3} {:+.3}",
                c.fl, c.fr, c.rl, c.rr
            )
        },
    );
    assert_eq!(false_alarms, 0);
}

fn make() -> ChassisSpectrum {
    ChassisSpectrumParams::default().build().unwrap()
}
