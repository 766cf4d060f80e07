//! Acceptance tests of the simulator: the disturbances that make indirect TPMS hard are
//! present at real magnitudes. Each test prints the figures it measures
//! (`cargo test -p itpms-sim --release --test acceptance -- --nocapture`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use std::f64::consts::PI;

use itpms_core::model::QuarterCarParams;
use itpms_core::{RoadClass, Signal, Wheel};
use itpms_sim::spectrum::welch;
use itpms_sim::{
    Cycle, DiscreteCorner, GRID_STEP_M, STEP_S, SimConfig, Simulator, Stream, TrackPair,
};

fn signed_beta(w: &itpms_core::PerWheel<f64>) -> f64 {
    ((w.fl + w.rr) - (w.fr + w.rl)) / w.mean()
}

fn speeds(sample: &itpms_core::VehicleSample<'_>) -> Option<itpms_core::PerWheel<f64>> {
    let w = sample.wheel_speed_radps;
    Some(itpms_core::PerWheel::new(
        w.fl.finite()?,
        w.fr.finite()?,
        w.rl.finite()?,
        w.rr.finite()?,
    ))
}

#[test]
fn road_psd_lies_in_the_iso_8608_class_band() {
    let fs = 1.0 / GRID_STEP_M;
    for class in [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
    ] {
        let mut pair = TrackPair::new(Stream::new(11, class as u64));
        let profile = pair.stationary_profile(class, 400_000); // 20 km
        let left: Vec<f64> = profile.iter().map(|p| p[0]).collect();
        let right: Vec<f64> = profile.iter().map(|p| p[1]).collect();
        let (f, p) = welch(&left, fs, 8192);
        let (_, pr) = welch(&right, fs, 8192);
        let mut worst: f64 = 1.0;
        let mut line = String::new();
        for centre in [0.0625, 0.125, 0.25, 0.5, 1.0, 2.0] {
            let (lo, hi) = (centre / 2f64.sqrt(), centre * 2f64.sqrt());
            let band: Vec<usize> = (0..f.len()).filter(|&k| f[k] >= lo && f[k] < hi).collect();
            let measured: f64 =
                band.iter().map(|&k| p[k] + pr[k]).sum::<f64>() / (2.0 * band.len() as f64);
            let iso: f64 = band
                .iter()
                .map(|&k| class.displacement_psd_m3(f[k]))
                .sum::<f64>()
                / band.len() as f64;
            let ratio = measured / iso;
            line.push_str(&format!(" {centre}:{ratio:.2}"));
            if (ratio.ln()).abs() > worst.ln().abs() {
                worst = ratio;
            }
            assert!(
                (0.5..=2.0).contains(&ratio),
                "class {class} at {centre} cycles/m: {ratio} of the class mean"
            );
        }
        println!(
            "road class {class}: PSD / ISO class mean per octave (cycles/m){line}; worst {worst:.2}"
        );
    }
}

#[test]
fn chassis_acceleration_follows_the_quarter_car_transfer_function() {
    let params = QuarterCarParams::default();
    let corner = DiscreteCorner::new(params, STEP_S).unwrap();
    let tf = params.check().unwrap().transfer_function();
    let mut worst_gain: f64 = 0.0;
    let mut worst_phase: f64 = 0.0;
    // Stepped sine sweep, 0.5-25 Hz, 1 mm road amplitude.
    for f_hz in [
        0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 8.0, 10.0, 11.0, 12.0, 15.0, 20.0, 25.0,
    ] {
        let w = 2.0 * PI * f_hz;
        let mut x = nalgebra::Vector4::zeros();
        let settle = (8.0 / f_hz).max(6.0);
        let n_settle = (settle / STEP_S) as usize;
        let periods = (4.0 * f_hz).ceil().max(4.0);
        let n_meas = (periods / f_hz / STEP_S).round() as usize;
        let (mut c, mut s) = (0.0, 0.0);
        for k in 0..n_settle + n_meas {
            // The road is held over each step: sample it mid-step.
            let t = (k as f64 + 0.5) * STEP_S;
            corner.step(&mut x, 1e-3 * (w * t).sin());
            if k >= n_settle {
                let tt = (k + 1) as f64 * STEP_S;
                let a = corner.chassis_accel(&x);
                c += a * (w * tt).cos();
                s += a * (w * tt).sin();
            }
        }
        let measured = nalgebra::Complex::new(s, c) * (2.0 / n_meas as f64) / 1e-3;
        let jw = nalgebra::Complex::new(0.0, w);
        let num = tf
            .num_chassis_accel
            .iter()
            .fold(nalgebra::Complex::new(0.0, 0.0), |acc, &k| acc * jw + k);
        let den = tf
            .den
            .iter()
            .fold(nalgebra::Complex::new(0.0, 0.0), |acc, &k| acc * jw + k);
        let g = num / den;
        let gain_err = measured.norm() / g.norm() - 1.0;
        let phase_err = (measured / g).arg().to_degrees();
        worst_gain = worst_gain.max(gain_err.abs());
        worst_phase = worst_phase.max(phase_err.abs());
        assert!(gain_err.abs() < 0.01, "{f_hz} Hz: gain off by {gain_err}");
        assert!(
            phase_err.abs() < 1.0,
            "{f_hz} Hz: phase off by {phase_err} deg"
        );
    }
    println!(
        "sine sweep 0.5-25 Hz: worst gain error {:.3} %, worst phase error {:.3} deg",
        worst_gain * 100.0,
        worst_phase
    );
}

/// Signed beta (DOMAIN.md 6.1) per CAN tick over the moving ticks (above 40 km/h).
fn beta_stats(cycle: Cycle, seconds: f64, seed: u64) -> (f64, f64) {
    let mut sim = Simulator::new(SimConfig::new(cycle, seconds, seed)).unwrap();
    let (mut n, mut s, mut ss) = (0.0, 0.0, 0.0);
    while let Some(tick) = sim.next_tick().unwrap() {
        if tick.truth.speed_mps < 40.0 / 3.6 {
            continue;
        }
        if let Some(w) = speeds(&tick.sample) {
            let b = signed_beta(&w);
            n += 1.0;
            s += b;
            ss += b * b;
        }
    }
    let mean = s / n;
    (mean, (ss / n - mean * mean).sqrt())
}

#[test]
fn fault_free_beta_has_the_spread_of_vehicle_data() {
    for seed in 1..=3 {
        let (mean, sd) = beta_stats(Cycle::Mixed, 1800.0, seed);
        println!(
            "mixed cycle, seed {seed}: beta mean {mean:.5}, sd {sd:.5} (thesis vehicle: -1.2e-5, 0.0113)"
        );
        assert!((0.005..=0.03).contains(&sd), "beta sd {sd}");
    }
}

/// Mean of each wheel's speed over the mean of the other three, on moving ticks.
fn wheel_ratio(cfg: SimConfig, wheel: Wheel, after_s: f64) -> f64 {
    let mut sim = Simulator::new(cfg).unwrap();
    let (mut n, mut s) = (0.0, 0.0);
    while let Some(tick) = sim.next_tick().unwrap() {
        if tick.sample.time_s < after_s || tick.truth.speed_mps < 40.0 / 3.6 {
            continue;
        }
        if let Some(w) = speeds(&tick.sample) {
            let others: f64 = Wheel::ALL
                .iter()
                .filter(|&&x| x != wheel)
                .map(|&x| w[x])
                .sum::<f64>()
                / 3.0;
            s += w[wheel] / others;
            n += 1.0;
        }
    }
    s / n
}

#[test]
fn deflation_and_corner_load_move_the_wheel_speed_by_real_amounts() {
    let base = SimConfig::new(Cycle::Regulation, 900.0, 5);
    for wheel in [Wheel::FL, Wheel::RR] {
        let nominal = wheel_ratio(base.clone(), wheel, 120.0);
        let fault = format!("puncture:{wheel}:-20%@0s").parse().unwrap();
        let deflated = wheel_ratio(base.clone().with_fault(fault), wheel, 120.0);
        let shift = (deflated / nominal - 1.0) * 100.0;
        let load = format!("load:+100kg:{wheel}@0s").parse().unwrap();
        let loaded = wheel_ratio(base.clone().with_fault(load), wheel, 120.0);
        let load_shift = (loaded / nominal - 1.0) * 100.0;
        println!(
            "{wheel}: -20 % pressure moves its speed by {shift:+.3} %; +100 kg on the corner by {load_shift:+.3} %"
        );
        assert!((0.3..=0.7).contains(&shift), "{wheel}: {shift} %");
        assert!(
            (0.15..=0.7).contains(&load_shift),
            "{wheel} load: {load_shift} %"
        );
    }
}

/// Peak of the smoothed PSD of the high-rate wheel speed of `wheel` in 30-60 Hz.
fn torsional_peak(cfg: SimConfig, wheel: Wheel) -> (f64, f64, f64) {
    let mut sim = Simulator::new(cfg).unwrap();
    let mut x = Vec::new();
    let mut truth_hz = 0.0;
    while let Some(tick) = sim.next_tick().unwrap() {
        if tick.sample.time_s < 60.0 {
            continue;
        }
        if let Some(b) = tick.sample.wheel_speed_high_rate[wheel] {
            x.extend_from_slice(b.values);
        }
        truth_hz = tick.truth.torsional_frequency_hz[wheel];
    }
    // Remove the driving speed: difference against a 25 ms moving average.
    let k = 25;
    let detrended: Vec<f64> = (k..x.len())
        .map(|i| x[i] - x[i - k..i].iter().sum::<f64>() / k as f64)
        .collect();
    let (f, p) = welch(&detrended, 1000.0, 4096);
    let df = f[1] - f[0];
    let half = (1.0 / df).round() as usize; // +-1 Hz smoothing
    let smooth: Vec<f64> = (0..p.len())
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(p.len());
            p[lo..hi].iter().sum::<f64>() / (hi - lo) as f64
        })
        .collect();
    let band: Vec<usize> = (0..f.len())
        .filter(|&i| f[i] >= 30.0 && f[i] <= 60.0)
        .collect();
    let peak = *band
        .iter()
        .max_by(|&&a, &&b| smooth[a].total_cmp(&smooth[b]))
        .unwrap();
    let floor = (smooth[band[0]] + smooth[*band.last().unwrap()]) / 2.0;
    (f[peak], smooth[peak] / floor, truth_hz)
}

#[test]
fn torsional_resonance_falls_by_the_stated_amount_at_minus_20_percent() {
    let base = SimConfig::new(Cycle::Rural, 420.0, 8);
    let (f0, prominence0, t0) = torsional_peak(base.clone(), Wheel::FL);
    let (f1, prominence1, t1) = torsional_peak(
        base.with_fault("puncture:fl:-20%@0s".parse().unwrap()),
        Wheel::FL,
    );
    println!(
        "torsional resonance in the high-rate wheel speed: {f0:.2} Hz nominal (peak {prominence0:.1}x the band edges), \
         {f1:.2} Hz at -20 % ({prominence1:.1}x); shift {:.2} Hz; model {t0:.2} -> {t1:.2} Hz ({:.2} Hz)",
        f1 - f0,
        t1 - t0
    );
    // The model: f = f_ref sqrt(1 - share + share p/p_ref); share 0.5 gives -5.1 % at -20 %.
    assert!(
        (t1 / t0 - 1.0 + 0.051).abs() < 0.006,
        "model shift {}",
        t1 / t0 - 1.0
    );
    // Visible in the signal a detector gets, and moved by the model's amount (+-0.7 Hz).
    assert!(prominence0 > 2.0 && prominence1 > 2.0);
    assert!(
        ((f1 - f0) - (t1 - t0)).abs() < 0.7,
        "measured shift {} Hz",
        f1 - f0
    );
}

#[test]
fn tyres_warm_up_about_3_percent_in_20_minutes() {
    let mut sim = Simulator::new(SimConfig::new(Cycle::Regulation, 1200.0, 2)).unwrap();
    let mut first = None;
    let mut last = 0.0;
    while let Some(tick) = sim.next_tick().unwrap() {
        first.get_or_insert(tick.truth.pressure_kpa.fl);
        last = tick.truth.pressure_kpa.fl;
    }
    let rise = (last / first.unwrap() - 1.0) * 100.0;
    println!("tyre pressure after 20 min of the R141 drive: {rise:+.2} %");
    assert!((2.0..=4.0).contains(&rise), "{rise}");
}

#[test]
fn can_timing_gps_and_signals_are_realistic() {
    let mut sim = Simulator::new(SimConfig::new(Cycle::Mixed, 3600.0, 4)).unwrap();
    let mut last = 0.0;
    let mut gaps = Vec::new();
    let (mut fixes, mut outage_ticks, mut ticks) = (0, 0, 0);
    let mut quantum_ok = true;
    let mut high_rate = 0usize;
    let r_nominal = sim.nominal_radius_m();
    let mut chassis = 0usize;
    while let Some(tick) = sim.next_tick().unwrap() {
        let t = tick.sample.time_s;
        if ticks > 0 {
            gaps.push(t - last);
        }
        last = t;
        ticks += 1;
        match tick.sample.gps_speed_mps {
            Signal::Valid(_) => fixes += 1,
            Signal::Invalid => outage_ticks += 1,
            Signal::Absent => {}
        }
        if let Some(v) = tick.sample.wheel_speed_radps.fl.finite() {
            // 0.01 km/h steps at the nominal radius.
            let kph = v * r_nominal * 3.6 / 0.01;
            quantum_ok &= (kph - kph.round()).abs() < 0.02 || v == 0.0;
        }
        high_rate += tick
            .sample
            .wheel_speed_high_rate
            .fl
            .map_or(0, |b| b.values.len());
        chassis += tick
            .sample
            .chassis_accel_high_rate
            .fl
            .map_or(0, |b| b.values.len());
    }
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    let sd = (gaps.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / gaps.len() as f64).sqrt();
    let max = gaps.iter().cloned().fold(0.0, f64::max);
    let duration = last;
    println!(
        "CAN wheel-speed interval: mean {:.2} ms, sd {:.2} ms, max {:.2} ms; GPS {:.2} fixes/s, {:.1} % of ticks in outage; \
         high-rate {:.0} Hz, chassis {:.0} Hz",
        mean * 1e3,
        sd * 1e3,
        max * 1e3,
        fixes as f64 / duration,
        100.0 * outage_ticks as f64 / ticks as f64,
        high_rate as f64 / duration,
        chassis as f64 / duration
    );
    assert!((0.010..=0.014).contains(&mean));
    assert!((0.003..=0.006).contains(&sd));
    assert!(max <= 0.0301);
    assert!((4.0..=5.1).contains(&(fixes as f64 / duration)));
    assert!(outage_ticks > 0);
    assert!(quantum_ok);
    assert!((high_rate as f64 / duration - 1000.0).abs() < 10.0);
    assert!((chassis as f64 / duration - 500.0).abs() < 5.0);
}

#[test]
fn runs_are_deterministic_from_the_seed() {
    let run = |seed| {
        let mut sim = Simulator::new(SimConfig::new(Cycle::Urban, 60.0, seed)).unwrap();
        let mut out = Vec::new();
        while let Some(tick) = sim.next_tick().unwrap() {
            out.push((
                tick.sample.time_s,
                tick.sample.wheel_speed_radps,
                tick.sample.yaw_rate_radps,
            ));
        }
        out
    };
    assert_eq!(run(9), run(9));
    assert_ne!(run(9), run(10));
}

#[test]
fn ground_truth_follows_faults_and_events() {
    let cfg = SimConfig::new(Cycle::Rural, 900.0, 6)
        .with_fault("puncture:rl:-20%@100s/60s".parse().unwrap())
        .with_fault("spring:fr:-50%@100s".parse().unwrap())
        .with_fault("ignition-off@300s/120s".parse().unwrap())
        .with_fault("load:+300kg:trunk@500s".parse().unwrap())
        .with_fault("reset@700s".parse().unwrap());
    let mut sim = Simulator::new(cfg).unwrap();
    let (mut restart, mut reset, mut max_gap) = (false, false, 0.0f64);
    let mut last = 0.0;
    let mut at_400 = None;
    while let Some(tick) = sim.next_tick().unwrap() {
        let t = tick.truth;
        max_gap = max_gap.max(tick.sample.time_s - last);
        last = tick.sample.time_s;
        restart |= t.ignition_restart;
        reset |= t.reset;
        if at_400.is_none() && tick.sample.time_s > 400.0 {
            at_400 = Some((t.air_loss.rl, t.spring_n_per_m.fr, t.deflated));
        }
    }
    let (loss, spring, deflated) = at_400.unwrap();
    assert!((loss - 0.2).abs() < 1e-9);
    assert!((spring - 7500.0).abs() < 50.0, "{spring}");
    assert_eq!(deflated, itpms_core::WheelSet::single(Wheel::RL));
    assert!(restart && reset);
    assert!(
        max_gap >= 120.0,
        "the bus is silent while the ignition is off"
    );
    let t = sim.truth();
    assert_eq!(t.air_loss.rl, 0.0, "re-inflated at the reset");
    assert_eq!(t.added_load_kg, 300.0);
}

#[test]
fn sensor_faults_show_in_the_sample_while_they_last() {
    let cfg = SimConfig::new(Cycle::Rural, 200.0, 12)
        .with_fault("sensor:wheel_speed_fl:dropout@50s/10s".parse().unwrap())
        .with_fault("sensor:yaw_rate:stuck@80s/10s".parse().unwrap())
        .with_fault("sensor:wheel_speed_rr:nan@120s/5s".parse().unwrap());
    let mut sim = Simulator::new(cfg).unwrap();
    let (mut dropped, mut nans) = (0, 0);
    let mut stuck = Vec::new();
    let mut after = 0;
    while let Some(tick) = sim.next_tick().unwrap() {
        let t = tick.sample.time_s;
        let s = &tick.sample;
        if (50.0..60.0).contains(&t) {
            assert_eq!(s.wheel_speed_radps.fl, Signal::Invalid);
            dropped += 1;
        }
        if (81.0..89.0).contains(&t) {
            stuck.push(s.yaw_rate_radps.get().unwrap());
        }
        if (120.0..125.0).contains(&t) {
            assert!(s.wheel_speed_radps.rr.get().unwrap().is_nan());
            nans += 1;
        }
        if t > 61.0 && s.wheel_speed_radps.fl.finite().is_some() {
            after += 1;
        }
    }
    assert!(dropped > 700 && nans > 350 && after > 1000);
    assert!(
        stuck.windows(2).all(|w| w[0] == w[1]),
        "a stuck sensor holds its value"
    );
}

#[test]
fn a_trailer_loads_the_hitch_and_pulls_the_driven_wheels() {
    // Same drive with and without an 800 kg trailer hitched at the start: the hitch load
    // shows in the truth, and the front (driven) wheels slip more at speed.
    let ratio = |cfg: SimConfig| {
        let mut sim = Simulator::new(cfg).unwrap();
        let (mut n, mut s) = (0.0, 0.0);
        let mut added = 0.0;
        while let Some(tick) = sim.next_tick().unwrap() {
            added = tick.truth.added_load_kg;
            if tick.truth.speed_mps > 20.0
                && let Some(w) = speeds(&tick.sample)
            {
                s += (w.fl + w.fr) / (w.rl + w.rr);
                n += 1.0;
            }
        }
        (s / n, added)
    };
    let base = SimConfig::new(Cycle::Motorway, 600.0, 31);
    let (solo, _) = ratio(base.clone());
    let (towing, added) = ratio(base.with_fault("trailer:+800kg@0s".parse().unwrap()));
    let slip = (towing / solo - 1.0) * 100.0;
    println!(
        "800 kg trailer: {added:.0} kg on the hitch, driven axle turns {slip:+.3} % faster at motorway speed"
    );
    assert!((added - 64.0).abs() < 1e-9);
    assert!(slip > 0.1, "{slip}");
}

#[test]
fn regulation_procedures_deflate_during_the_stop_after_the_warm_soak() {
    use itpms_sim::procedure::{self, DEFLATION_STOP_S, Standard, WARM_SOAK_S};
    let vehicle = itpms_sim::VehicleDescription::default();
    let r141 = procedure::r141(&vehicle, 1);
    assert_eq!(r141.len(), 6);
    assert!(r141.iter().filter(|t| t.faulted_wheels.len() == 1).count() == 4);
    let fmvss = procedure::fmvss138(&vehicle, 1);
    assert!(
        fmvss
            .iter()
            .all(|t| t.standard == Standard::Fmvss138 && t.limit_driving_s == 1200.0)
    );
    // The R141 puncture on FL: parked while the tyre loses its air, then driving on.
    let test = &r141[0];
    let cfg = SimConfig {
        duration_s: WARM_SOAK_S + DEFLATION_STOP_S + 120.0,
        ..test.config.clone()
    };
    let mut sim = Simulator::new(cfg).unwrap();
    let (mut moving_while_deflating, mut warm, mut after) = (false, 0.0, 0.0);
    let mut last_speed = 0.0;
    while let Some(tick) = sim.next_tick().unwrap() {
        let t = tick.sample.time_s;
        let loss = tick.truth.air_loss.fl;
        if loss > 0.0 && loss < 0.2 - 1e-9 && tick.truth.speed_mps > 0.1 {
            if !moving_while_deflating {
                println!(
                    "moving at {t:.1} s, {:.1} m/s, loss {loss:.3}",
                    tick.truth.speed_mps
                );
            }
            moving_while_deflating = true;
        }
        if t < WARM_SOAK_S {
            warm = tick.truth.pressure_kpa.fl;
        }
        after = tick.truth.pressure_kpa.fl;
        last_speed = tick.truth.speed_mps;
    }
    println!(
        "R141 puncture FL: warm {warm:.1} kPa before the stop, {after:.1} kPa driving on after it"
    );
    assert!(!moving_while_deflating, "the tyre is deflated while parked");
    assert!(last_speed > 40.0 / 3.6, "driving on at test speed");
    // 20 % of the air of a warm tyre: the warm gauge pressure drops by about a quarter.
    assert!(
        after / warm < 0.82 && after / warm > 0.7,
        "{}",
        after / warm
    );
}

/// Town driving stands still at its stops, and every drive begins standing: a car's bus
/// shows the wheels at zero at the lights and after the ignition (where ESC units zero their
/// yaw rate). The share of standing time of a town drive is printed: the urban drive cycles
/// stand for about a quarter to two fifths of their time (ECE-15 31 %, WLTC low phase 26 %).
#[test]
fn town_drives_stop_at_their_stops_and_every_drive_begins_standing() {
    let standing = |cycle, duration_s: f64, seed| {
        let mut sim = Simulator::new(SimConfig::new(cycle, duration_s, seed)).unwrap();
        let (mut standing_s, mut first_moving_s, mut stops) = (0.0, f64::NAN, 0);
        let (mut last_t, mut was_standing) = (0.0, true);
        while let Some(tick) = sim.next_tick().unwrap() {
            let t = tick.sample.time_s;
            let zero = Wheel::ALL
                .iter()
                .all(|&w| tick.sample.wheel_speed_radps[w].get() == Some(0.0));
            if zero && tick.truth.speed_mps == 0.0 {
                standing_s += t - last_t;
                if !was_standing {
                    stops += 1;
                }
            } else if first_moving_s.is_nan() {
                first_moving_s = t;
            }
            was_standing = zero && tick.truth.speed_mps == 0.0;
            last_t = t;
        }
        (standing_s / duration_s, first_moving_s, stops)
    };
    let (share, first, stops) = standing(Cycle::Urban, 600.0, 3);
    println!(
        "urban: standing {:.0} % of the time, {stops} stops, driving off after {first:.1} s",
        100.0 * share
    );
    assert!((0.1..0.45).contains(&share), "standing share {share}");
    assert!(stops >= 5, "{stops} stops in 10 min of town");
    for seed in 0..5 {
        let (_, first, _) = standing(Cycle::Motorway, 20.0, seed);
        assert!((2.0..10.5).contains(&first), "drove off after {first} s");
    }
}
