//! Thesis 5.4 reproduced: RLS and parameter Kalman filters with cautious least squares on
//! the continuous-time quarter car; single faults (tyre, spring, damper) each ramping to
//! 50 %; N = 10 000 samples at 100 Hz, ARMA noise of variance 2.5e-3, a known white-noise
//! input; EN (eq 5.55) over the final 6000 samples.
//!
//! `cargo test --release -p itpms-cls --test thesis_5_4 -- --nocapture` prints the tables.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_cls::{Cautious, CautiousParams, FaultClass, KalmanBank, classify};
use itpms_core::estimation::{
    ParameterEstimator, ParameterKalman, Rls, normalised_euclidean_norm_percent,
};
use itpms_core::model::{Coefficients, ContinuousRegressor, Instruments, QuarterCarParams};
use itpms_sim::rig::{Rig, RigConfig};
use nalgebra::SVector;

const LAMBDA: f64 = 20.0;
const SAMPLES: usize = 10_000;
const TAIL: usize = 6000;
/// Random-walk variance per update of the cautious Kalman filter (scaled units).
const KF_DRIFT: f64 = 1e-8;
/// Updates before the reset counts start (5 s at 100 Hz).
const SETTLE: usize = 500;

fn trial(fault: Option<FaultClass>, seed: u64) -> RigConfig {
    let mut cfg = RigConfig::thesis_tyre_trial(100.0, SAMPLES, seed);
    cfg.end = match fault {
        Some(f) => f.apply(&cfg.start, 0.5),
        None => cfg.start,
    };
    let d = cfg.duration_s();
    cfg.ramp_start_s = 0.1 * d;
    cfg.ramp_end_s = 0.4 * d;
    cfg
}

/// Runs `estimators` (least squares or instrumental, on the scaled regression) over a trial;
/// returns the mean of each one's final estimates.
fn run_estimators<E: ParameterEstimator<6>>(
    cfg: RigConfig,
    estimators: &mut [E],
    instrumental: bool,
) -> Vec<Coefficients> {
    let nominal = Coefficients::of(&cfg.start).unwrap();
    let mut reg = ContinuousRegressor::new(LAMBDA).unwrap();
    let mut inst = Instruments::new(&nominal, LAMBDA).unwrap().unwrap();
    let h = cfg.fine_step_s();
    let mut sums = vec![[0.0; 6]; estimators.len()];
    let (mut k, mut n) = (0usize, 0.0);
    for p in Rig::new(cfg).unwrap() {
        reg.step(p.road_m, p.accel_mps2, h);
        inst.step(p.road_m, h);
        if !p.measurement {
            continue;
        }
        k += 1;
        if k <= 20 {
            continue;
        }
        let phi = reg.regressor();
        let zeta = if instrumental { inst.vector(&reg) } else { phi };
        for (e, s) in estimators.iter_mut().zip(sums.iter_mut()) {
            e.update_instrumental(&phi, &zeta, reg.target());
            if k > SAMPLES - TAIL {
                for (s, c) in s.iter_mut().zip(reg.unscale(e.theta()).0) {
                    *s += c;
                }
            }
        }
        if k > SAMPLES - TAIL {
            n += 1.0;
        }
    }
    sums.iter()
        .map(|s| Coefficients(s.map(|x| x / n)))
        .collect()
}

#[test]
fn table_5_10_rls_and_kalman_filters_follow_a_tyre_fault() {
    let cfg = trial(Some(FaultClass::Tyre), 1);
    let nominal = Coefficients::of(&cfg.start).unwrap();
    let truth = Coefficients::of(&cfg.end).unwrap();
    let reg = ContinuousRegressor::new(LAMBDA).unwrap();
    let safe = reg.scaled(&nominal);
    let rv = 0.03;
    let untuned = ParameterKalman::new(safe, 1.0, 1e-8, rv).unwrap();
    let sig = itpms_cls::signature(&cfg.start, FaultClass::Tyre).unwrap();
    let mut rw = SVector::<f64, 6>::zeros();
    for ((r, s), t) in rw.iter_mut().zip(sig).zip(safe.iter()) {
        *r = 1e-6 * s * s * t * t;
    }
    let tuned = ParameterKalman::with_drift(safe, 1.0, rw, rv).unwrap();
    let rls = Rls::new(safe, 1e5, 0.99).unwrap();
    let mut kfs = [untuned, tuned];
    let mut r = [rls];
    let e_rls = run_estimators(cfg, &mut r, false);
    let e_kf = run_estimators(cfg, &mut kfs, false);
    let cols = [
        ("RLS", &e_rls[0]),
        ("untuned KF", &e_kf[0]),
        ("tuned KF", &e_kf[1]),
    ];
    println!("\nTable 5.10: tyre fault (kt -> kt/2), mean of the final {TAIL} estimates");
    println!(
        "{:>4} {:>10} {:>10} {:>10} {:>10}",
        "", "true", cols[0].0, cols[1].0, cols[2].0
    );
    for i in 0..6 {
        println!(
            "{:>4} {:>10.1} {:>10.1} {:>10.1} {:>10.1}",
            itpms_core::model::COEFFICIENT_NAMES[i],
            truth.0[i],
            cols[0].1.0[i],
            cols[1].1.0[i],
            cols[2].1.0[i]
        );
    }
    let en: Vec<f64> = cols
        .iter()
        .map(|(_, c)| normalised_euclidean_norm_percent(&truth.0, &c.0))
        .collect();
    println!(
        "{:>4} {:>10} {:>10.4} {:>10.4} {:>10.4}   (thesis: 3.41, 3.61, 2.36)",
        "EN %", "", en[0], en[1], en[2]
    );
    // The thesis's ordering: the filter tuned for the fault is the most accurate, the untuned
    // one the least.
    assert!(
        en[2].abs() < en[0].abs() && en[0].abs() < en[1].abs(),
        "{en:?}"
    );
}

/// Reset counts of cautious RLS, cautious Kalman filter, and the bank's verdict for one run.
struct Counts {
    rls: [u32; 6],
    kf: [u32; 6],
    bank: (Option<FaultClass>, f64),
}

fn cautious_run(fault: Option<FaultClass>, seed: u64) -> Counts {
    let cfg = trial(fault, seed);
    let nominal = Coefficients::of(&cfg.start).unwrap();
    let mut reg = ContinuousRegressor::new(LAMBDA).unwrap();
    let mut inst = Instruments::new(&nominal, LAMBDA).unwrap().unwrap();
    let safe = reg.scaled(&nominal);
    let params = CautiousParams::default();
    let mut rls = Cautious::new(Rls::new(safe, 1.0, 0.99).unwrap(), safe, params).unwrap();
    let mut kf = Cautious::new(
        ParameterKalman::new(safe, 1.0, KF_DRIFT, 0.03).unwrap(),
        safe,
        params,
    )
    .unwrap();
    let wide = CautiousParams {
        region: [0.9; 6],
        ..params
    };
    let mut bank = KalmanBank::new(&cfg.start, safe, 1e-6, 0.03, 500.0, 1.0, wide).unwrap();
    let h = cfg.fine_step_s();
    let mut k = 0usize;
    for p in Rig::new(cfg).unwrap() {
        reg.step(p.road_m, p.accel_mps2, h);
        inst.step(p.road_m, h);
        if !p.measurement {
            continue;
        }
        k += 1;
        if k <= 20 {
            continue;
        }
        let phi = reg.regressor();
        if k == SETTLE {
            // Counting starts once the estimators have converged from the safe set.
            rls.clear_counts();
            kf.clear_counts();
        }
        rls.update(&phi, reg.target());
        kf.update(&phi, reg.target());
        bank.update(&phi, reg.target());
    }
    Counts {
        rls: *rls.counts(),
        kf: *kf.counts(),
        bank: bank.verdict(),
    }
}

/// Reset counts below this are no evidence of a fault (the classifier's `min_counts`).
const MIN_COUNTS: u32 = 10;

/// Classification over 30 seeded runs of each fault (each to 50 %) and 30 fault-free runs,
/// for cautious RLS, the cautious parameter Kalman filter and the bank of tuned filters.
#[test]
fn reset_count_patterns_classify_the_faults() {
    let nominal = QuarterCarParams::default();
    let seeds = 101..=130u64;
    println!("\nThesis 5.4: classification of 30 seeded runs each (faults to 50 %)");
    println!(
        "{:>12} {:>10} {:>10} {:>10}",
        "fault", "CLS-RLS", "CLS-KF", "KF bank"
    );
    let mut worst_clean = 0u32;
    for fault in [
        Some(FaultClass::Tyre),
        Some(FaultClass::Spring),
        Some(FaultClass::Damper),
        None,
    ] {
        let mut right = [0usize; 3];
        for seed in seeds.clone() {
            let c = cautious_run(fault, seed);
            let verdict =
                |counts: &[u32; 6]| classify(counts, &nominal, MIN_COUNTS).map(|(f, _)| f);
            right[0] += usize::from(verdict(&c.rls) == fault);
            right[1] += usize::from(verdict(&c.kf) == fault);
            right[2] += usize::from(c.bank.0 == fault);
            if fault.is_none() {
                worst_clean = worst_clean.max(c.rls.iter().sum()).max(c.kf.iter().sum());
            }
        }
        let name = fault.map_or("none".to_string(), |f| format!("{f:?}").to_lowercase());
        println!(
            "{name:>12} {:>9}% {:>9}% {:>9}%",
            right[0] * 100 / 30,
            right[1] * 100 / 30,
            right[2] * 100 / 30
        );
        for (r, method) in right.iter().zip(["CLS-RLS", "CLS-KF", "KF bank"]) {
            assert!(*r >= 27, "{method}: {r}/30 runs of {name} classified right");
        }
    }
    println!("most resets in a fault-free run: {worst_clean} (a fault needs {MIN_COUNTS})");
    assert!(worst_clean < MIN_COUNTS);
}
