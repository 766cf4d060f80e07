//! The road observer against closed forms and the rig: its error dynamics from a wrong
//! initial state, and the noise-free reconstruction of a class C road at 80 km/h.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_core::RoadClass;
use itpms_core::dsp::Biquad;
use itpms_sim::rig::{Rig, RigConfig};
use itpms_uio::{ObserverParams, RoadObserver};

const RATE_HZ: f64 = 500.0;

/// The rig's corner (the thesis's) on a class C road at 80 km/h without measurement noise:
/// chassis acceleration and road at 500 Hz.
fn rig_run(seconds: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut cfg = RigConfig::thesis_tyre_trial(RATE_HZ, (seconds * RATE_HZ) as usize, seed)
        .with_road(RoadClass::C, 80.0 / 3.6);
    cfg.end = cfg.start;
    cfg.noise_variance = 0.0;
    let (mut accel, mut road) = (Vec::new(), Vec::new());
    for p in Rig::new(cfg).unwrap() {
        if p.measurement {
            accel.push(p.accel_mps2);
            road.push(p.road_m);
        }
    }
    (accel, road)
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// Two observers on the same data, one from a wrong state: their difference is the error,
/// which follows the closed form of the error dynamics exactly: `e^(-ks/Bs t)` for the
/// deflection, `(1 + eps t) e^(-eps t)` for a chassis-height error.
#[test]
fn the_error_decays_from_a_wrong_initial_state_as_designed() {
    let (accel, _) = rig_run(30.0, 1);
    let p = ObserverParams::default();
    let mut right = RoadObserver::new(&p, RATE_HZ, false).unwrap();
    let mut wrong = right;
    let (e_delta, e_xs) = (0.02, 0.05);
    wrong.set_state([e_delta, e_xs, 0.0, 0.0]);
    let rate = p.corner.ks_n_per_m / p.corner.bs_ns_per_m;
    let eps = p.drift_pole_radps;
    let mut worst: f64 = 0.0;
    let mut road_error_at = Vec::new();
    for (k, &y) in accel.iter().enumerate() {
        let t = k as f64 / RATE_HZ;
        let (zr, zw) = (right.state(), wrong.state());
        let expected_delta = e_delta * (-rate * t).exp();
        let expected_xs = e_xs * (1.0 + eps * t) * (-eps * t).exp();
        worst = worst
            .max((zw[0] - zr[0] - expected_delta).abs() / e_delta)
            .max((zw[1] - zr[1] - expected_xs).abs() / e_xs);
        let (er, ew) = (right.step(y, None), wrong.step(y, None));
        if k % (5 * RATE_HZ as usize) == 0 {
            road_error_at.push((t, (ew.road_m - er.road_m).abs()));
        }
    }
    println!(
        "observer error vs the closed form: worst {worst:.1e} of the initial error; road error from a 2 cm / 5 cm wrong start: {road_error_at:?}"
    );
    assert!(worst < 1e-6, "{worst}");
    let last = road_error_at.last().unwrap().1;
    assert!(last < 1e-3 * e_xs, "{last}");
}

/// Acceptance: noise-free, 80 km/h, class C: the reconstructed road correlates with the
/// true road. The reconstruction forgets the road below the drift pole (0.5 rad/s by
/// default, where 22 % of this road's variance lies); at 0.1 rad/s it keeps nearly all.
#[test]
fn the_noise_free_road_is_reconstructed() {
    let (accel, road) = rig_run(300.0, 2);
    let skip = (60.0 * RATE_HZ) as usize;
    let mut results = Vec::new();
    for eps in [0.5, 0.1] {
        let p = ObserverParams {
            drift_pole_radps: eps,
            ..ObserverParams::default()
        };
        let mut o = RoadObserver::new(&p, RATE_HZ, false).unwrap();
        let estimate: Vec<f64> = accel.iter().map(|&y| o.step(y, None).road_m).collect();
        let r = correlation(&estimate[skip..], &road[skip..]);
        // The road's velocity (what the tests read) is reconstructed too, up to the
        // observer's bandwidth: both through the same 20 Hz low pass.
        let v = |x: &[f64]| -> Vec<f64> {
            let mut lp = [
                Biquad::low_pass(20.0, RATE_HZ),
                Biquad::low_pass(20.0, RATE_HZ),
            ];
            x.windows(2)
                .map(|w| lp.iter_mut().fold(w[1] - w[0], |x, f| f.step(x)))
                .collect()
        };
        let rv = correlation(&v(&estimate[skip..]), &v(&road[skip..]));
        println!(
            "drift pole {eps} rad/s: reconstructed road vs the true road, correlation {r:.3} (velocity {rv:.3})"
        );
        results.push((r, rv));
    }
    assert!(results[1].0 >= 0.9, "{results:?}");
    assert!(results.iter().all(|r| r.1 >= 0.9), "{results:?}");
}
