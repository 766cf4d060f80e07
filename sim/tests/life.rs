//! A car's year in the simulator: the tyre condition a drive starts from (pressure, wear,
//! radius changes, the clock) and the life's physics (the gas law, diffusion, a leak, wear,
//! the tyre shop), checked against closed forms.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    missing_docs
)]

use itpms_core::{PerWheel, Wheel};
use itpms_sim::life::{Climate, Leak, Life, LifeParams, Service};
use itpms_sim::{Cycle, SimConfig, Simulator, TyreCondition, VehicleDescription};

fn condition(kpa: f64) -> TyreCondition {
    TyreCondition {
        cold_pressure_kpa: PerWheel::splat(kpa),
        radius_scale: PerWheel::splat(1.0),
        tread_worn_mm: PerWheel::splat(0.0),
        radius_offset_mm: PerWheel::splat(0.0),
        temperature_rise_k: PerWheel::splat(0.0),
    }
}

/// The mean rolling radius of each wheel over the run's second half, m, and the first and
/// last sample times.
fn radii(cfg: SimConfig) -> (PerWheel<f64>, f64, f64) {
    let mut sim = Simulator::new(cfg).unwrap();
    let (mut sum, mut n, mut first, mut last) = (PerWheel::splat(0.0), 0.0, None, 0.0);
    while let Some(t) = sim.next_tick().unwrap() {
        first.get_or_insert(t.sample.time_s);
        last = t.sample.time_s;
        if t.truth.time_s > 60.0 {
            for w in Wheel::ALL {
                sum[w] += t.truth.rolling_radius_m[w];
            }
            n += 1.0;
        }
    }
    (sum.map(|s| s / n), first.unwrap(), last)
}

#[test]
fn worn_tread_and_radius_offsets_move_the_rolling_radius_by_as_much() {
    let base = SimConfig {
        tyres: Some(condition(
            VehicleDescription::default().front.placard_pressure_kpa,
        )),
        ..SimConfig::new(Cycle::Motorway, 120.0, 3)
    };
    let (r0, _, _) = radii(base.clone());
    let mut worn = base.clone();
    let c = worn.tyres.as_mut().unwrap();
    c.tread_worn_mm = PerWheel::new(4.0, 4.0, 0.0, 0.0);
    c.radius_offset_mm = PerWheel::new(0.0, 0.0, 10.0, 0.0);
    let (r1, _, _) = radii(worn);
    // The same drive (same seed): the worn fronts 4 mm smaller (their stiffer tyres sink a
    // little less), the chained rear left 10 mm larger.
    for w in [Wheel::FL, Wheel::FR] {
        let d_mm = 1e3 * (r0[w] - r1[w]);
        assert!((3.8..4.05).contains(&d_mm), "{w}: {d_mm} mm");
    }
    let d_mm = 1e3 * (r1[Wheel::RL] - r0[Wheel::RL]);
    assert!((d_mm - 10.0).abs() < 0.05, "rl: {d_mm} mm");
    assert!((r1[Wheel::RR] - r0[Wheel::RR]).abs() < 5e-5);
}

#[test]
fn a_drive_starts_at_its_tyre_pressures_and_its_clock() {
    let mut cfg = SimConfig::new(Cycle::Urban, 30.0, 4);
    cfg.tyres = Some(condition(200.0));
    cfg.clock_start_s = 1.0e7;
    let mut sim = Simulator::new(cfg.clone()).unwrap();
    let t = sim.next_tick().unwrap().unwrap();
    for w in Wheel::ALL {
        assert!(
            (t.truth.pressure_kpa[w] - 200.0).abs() < 0.5,
            "{w}: {}",
            t.truth.pressure_kpa[w]
        );
    }
    assert!(t.sample.time_s >= 1.0e7 && t.sample.time_s < 1.0e7 + 1.0);
    let (_, first, last) = radii(cfg);
    assert!(first >= 1.0e7 && last - first > 29.0 && last - first < 30.5);
    // A bad condition is refused, naming the corner.
    let mut bad = SimConfig::new(Cycle::Urban, 30.0, 4);
    let mut c = condition(230.0);
    c.tread_worn_mm[Wheel::RR] = -1.0;
    bad.tyres = Some(c);
    let e = Simulator::new(bad).err().unwrap().to_string();
    assert!(e.contains("rr"), "{e}");
}

fn params(days: f64) -> LifeParams {
    LifeParams {
        vehicle: VehicleDescription::default(),
        seed: 5,
        days,
        start_day_of_year: 100.0,
        climate: Climate::TEMPERATE,
        diffusion_per_month: (0.02, 0.02),
        leak: None,
        winter_tyres: false,
        km_per_mm_driven: 6000.0,
    }
}

#[test]
fn cold_pressures_follow_the_gas_law_and_diffuse_at_their_rate() {
    let mut life = Life::new(params(60.0));
    let first = life.next_drive().unwrap();
    let placard = VehicleDescription::default().front.placard_pressure_kpa;
    let t0 = first.config.vehicle.ambient_temperature_c + 273.15;
    let mut drives = vec![first];
    loop {
        life.finish_drive(drives.last().unwrap(), 0.0, PerWheel::splat(0.0), false);
        match life.next_drive() {
            Some(d) => drives.push(d),
            None => break,
        }
    }
    assert!(drives.len() > 40, "{} drives", drives.len());
    // Each tyre's air as its gauge pressure at 20 degC: the cold pressure at the drive's
    // ambient temperature through the gas law, back. Until the first re-inflation it decays
    // at 2 % a month.
    let atm = 101.325;
    let at_20 = |d: &itpms_sim::life::PlannedDrive| {
        let t = d.config.vehicle.ambient_temperature_c + 273.15;
        (d.cold_kpa[Wheel::FL] + atm) * 293.15 / t - atm
    };
    let g0 = at_20(&drives[0]);
    let mut checked = 0;
    for d in drives.iter().take_while(|d| d.service.is_empty()) {
        let dt = d.start_s - drives[0].start_s;
        let want = g0 * (-(0.02 / (30.0 * 86_400.0)) * dt).exp();
        assert!((at_20(d) - want).abs() < 1e-6, "{} vs {want}", at_20(d));
        checked += 1;
    }
    assert!(checked > 10, "{checked} drives checked");
    // At the reset (10:00 of the first day) all four were at placard.
    let t_first = drives[0].config.vehicle.ambient_temperature_c + 273.15;
    let reset_t = (placard + atm) * t_first / (drives[0].reset_kpa[Wheel::FL] + atm);
    assert!((250.0..310.0).contains(&reset_t), "{reset_t} K");
    let _ = t0;
    // 1 % of the gauge pressure per 2 K, about.
    let warm = drives
        .iter()
        .map(|d| d.config.vehicle.ambient_temperature_c)
        .fold(f64::MIN, f64::max);
    let cold = drives
        .iter()
        .map(|d| d.config.vehicle.ambient_temperature_c)
        .fold(f64::MAX, f64::min);
    assert!(warm - cold > 5.0, "the weather varies: {cold}..{warm} degC");
}

#[test]
fn a_leak_takes_its_share_a_week_and_a_lit_lamp_sends_the_tyre_to_the_shop() {
    let mut p = params(120.0);
    p.diffusion_per_month = (0.0, 0.0);
    p.climate = Climate {
        mean_c: 15.0,
        season_k: 0.0,
        day_k: 0.0,
        weather_k: 0.0,
    };
    p.leak = Some(Leak {
        wheel: Wheel::RL,
        per_week: 0.07,
        from_day: 5.0,
    });
    let mut life = Life::new(p);
    let (mut serviced, mut shop) = (false, false);
    while let Some(d) = life.next_drive() {
        let days = (d.start_s - 5.0 * 86_400.0) / 86_400.0;
        serviced |= !d.service.is_empty();
        shop |= d.service.iter().any(|s| {
            matches!(
                s,
                Service::NewTyre(Wheel::RL) | Service::CompactSpare(Wheel::RL)
            )
        });
        if days > 1.0 && !serviced {
            let loss = d.loss()[Wheel::RL];
            let want = 1.0 - 0.93_f64.powf(days / 7.0);
            // The leak took its share; the other tyres kept their air.
            assert!(
                (loss - want).abs() < 0.02,
                "day {days:.1}: {loss} vs {want}"
            );
            assert!(d.loss()[Wheel::FL].abs() < 1e-9);
        }
        // The driver sees the lamp once the tyre is 20 % down.
        let lamp = d.loss()[Wheel::RL] > 0.2;
        life.finish_drive(&d, 10_000.0, PerWheel::splat(0.0), lamp);
    }
    assert!(shop, "the leaking tyre went to the shop");
}
