//! Each event of a car's year as a short scenario of its own, so that a regression names the
//! event: the default car learns its tyres over two drives after a reset, the event happens
//! while it is parked, and two more drives follow, the supervisor stored and restored at
//! every ignition cycle (`itpms_replay::Ecu`). Events that leave every tyre within 10 % of
//! its reset pressure must not light the tell-tale; a tyre 22 % low must light it, naming
//! the tyre, within the regulation's 60 min of driving.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    missing_docs
)]

use itpms_core::model::gauge_pressure_at_temperature;
use itpms_core::{PerWheel, Wheel, WheelSet};
use itpms_detectors::Config;
use itpms_replay::Ecu;
use itpms_sim::life::{CHAINS_RADIUS_MM, SPARE_PLACARD_KPA, SPARE_RADIUS_SHARE};
use itpms_sim::{Cycle, SimConfig, TyreCondition, VehicleDescription};

/// Length of each drive, s.
const DRIVE_S: f64 = 40.0 * 60.0;
/// Parking between the drives of one day, s (the tyres are still warm).
const SHORT_PARK_S: f64 = 20.0 * 60.0;
/// Parking over the event (a night, or the tyre shop), s.
const LONG_PARK_S: f64 = 14.0 * 3600.0;

/// The tyres as the learning drives find them: a few mm worn (the driven front more), each
/// with its manufacturing spread, at placard.
fn base_tyres(vehicle: &VehicleDescription) -> TyreCondition {
    TyreCondition {
        cold_pressure_kpa: PerWheel::from_fn(|w| vehicle.axle(w.axle()).placard_pressure_kpa),
        radius_scale: PerWheel::new(1.0012, 0.9991, 1.0004, 0.9993),
        tread_worn_mm: PerWheel::new(3.0, 3.2, 1.8, 1.7),
        radius_offset_mm: PerWheel::splat(0.0),
        temperature_rise_k: PerWheel::splat(0.0),
    }
}

/// What the scenario saw after the event: the first lamp (the wheels named, the driving time
/// since the event, s, the detectors whose evidence was for it), the wheels the finding
/// named at the end, and whether the lamp lit before the event.
struct Outcome {
    lit_before: bool,
    lamp_after: Option<(WheelSet, f64)>,
    contributors: Vec<String>,
    final_wheels: WheelSet,
}

/// The default car at 15 degC.
fn vehicle() -> VehicleDescription {
    VehicleDescription {
        ambient_temperature_c: 15.0,
        ..VehicleDescription::default()
    }
}

/// Runs the scenario: two learning drives on the base tyres (the first after a reset), the
/// event (`after` the tyres it leaves made from the base ones, `ambient_c` the next drives'
/// ambient temperature, `reset` whether it is reset), two drives.
fn scenario(
    seed: u64,
    after: impl Fn(&TyreCondition) -> TyreCondition,
    ambient_c: f64,
    reset: bool,
) -> Outcome {
    let base = base_tyres(&vehicle());
    scenario_on(seed, base, after(&base), ambient_c, reset)
}

/// [`scenario`] with the learning drives on `learning` and the later ones on `after`.
fn scenario_on(
    seed: u64,
    learning: TyreCondition,
    after: TyreCondition,
    ambient_c: f64,
    reset: bool,
) -> Outcome {
    scenario_long(
        VehicleDescription::default(),
        seed,
        learning,
        after,
        ambient_c,
        reset,
        2,
    )
}

/// [`scenario_on`] on the car `described` (the detectors configured from its description,
/// the simulated car at 15 degC) with `drives_after` drives after the event (every third one
/// a night later, the others after a short parking).
fn scenario_long(
    described: VehicleDescription,
    seed: u64,
    learning: TyreCondition,
    after: TyreCondition,
    ambient_c: f64,
    reset: bool,
    drives_after: usize,
) -> Outcome {
    let config = Config::default_set()
        .and_then(|c| c.with_vehicle(described.clone()))
        .unwrap();
    let vehicle = VehicleDescription {
        ambient_temperature_c: 15.0,
        ..described
    };
    let mut ecu = Ecu::new(config);
    let mut clock_s = 0.0;
    let mut warm = PerWheel::splat(0.0);
    let mut outcome = Outcome {
        lit_before: false,
        lamp_after: None,
        contributors: Vec::new(),
        final_wheels: WheelSet::EMPTY,
    };
    let cycles = [Cycle::Mixed, Cycle::Rural];
    for k in 0..2 + drives_after {
        let cycle = cycles[k % 2];
        let event = k == 2;
        let park_s = match k {
            0 => 0.0,
            _ if k % 3 == 2 => LONG_PARK_S,
            _ => SHORT_PARK_S,
        };
        clock_s += park_s;
        let cool = (-park_s / vehicle.tyre_cool_time_constant_s).exp();
        let mut tyres = if k >= 2 { after } else { learning };
        tyres.temperature_rise_k = warm.map(|r| r * cool);
        let mut v = vehicle.clone();
        if k >= 2 {
            v.ambient_temperature_c = ambient_c;
        }
        let run = SimConfig {
            vehicle: v,
            tyres: Some(tyres),
            clock_start_s: clock_s,
            ..SimConfig::new(cycle, DRIVE_S, seed * 10 + k as u64)
        };
        let driven_before = if k >= 2 {
            (k - 2) as f64 * DRIVE_S
        } else {
            0.0
        };
        let end = ecu
            .drive(run, k == 0 || (event && reset), |tick, supervisor| {
                let d = supervisor.diagnosis();
                if !d.tell_tale {
                    return;
                }
                if k >= 2 {
                    outcome.final_wheels = d.finding.map_or(WheelSet::EMPTY, |f| f.wheels);
                }
                if k < 2 {
                    outcome.lit_before = true;
                } else if outcome.lamp_after.is_none() {
                    let wheels = d.finding.map_or(WheelSet::EMPTY, |f| f.wheels);
                    outcome.lamp_after = Some((wheels, driven_before + tick.truth.driving_time_s));
                    outcome.contributors =
                        itpms_replay::contributors(d, &supervisor.detector_names());
                }
            })
            .unwrap();
        warm = end.temperature_rise_k;
        clock_s += DRIVE_S;
    }
    assert_eq!(ecu.restore_failures(), 0, "every stored state restores");
    outcome
}

fn assert_quiet(event: &str, outcome: &Outcome) {
    assert!(!outcome.lit_before, "{event}: the lamp lit while learning");
    assert!(
        outcome.lamp_after.is_none(),
        "{event}: every tyre within 10 % of its reset pressure, yet the lamp lit naming {} after {:.0} s of driving, by {:?}",
        outcome
            .lamp_after
            .map_or(String::new(), |(w, _)| w.to_string()),
        outcome.lamp_after.map_or(0.0, |(_, t)| t),
        outcome.contributors
    );
}

fn assert_warned(event: &str, outcome: &Outcome, wheels: WheelSet) {
    assert!(!outcome.lit_before, "{event}: the lamp lit while learning");
    let Some((named, t)) = outcome.lamp_after else {
        panic!(
            "{event}: the lamp stayed off over {} s of driving",
            2.0 * DRIVE_S
        );
    };
    assert!(
        t <= 3600.0,
        "{event}: the lamp lit after {t:.0} s of driving, more than 60 min"
    );
    // The finding may name more tyres as their evidence grows: the one at the end counts.
    assert_eq!(
        outcome.final_wheels, wheels,
        "{event}: the finding named {} at the end instead of {wheels} (first {named} after {t:.0} s, by {:?})",
        outcome.final_wheels, outcome.contributors
    );
    println!(
        "{event}: lamp after {t:.0} s of driving, naming {named}, at the end {}, by {:?}",
        outcome.final_wheels, outcome.contributors
    );
}

fn swap_axles<T: Copy>(x: PerWheel<T>) -> PerWheel<T> {
    PerWheel::new(x.rl, x.rr, x.fl, x.fr)
}

fn rotated(t: &TyreCondition) -> TyreCondition {
    TyreCondition {
        radius_scale: swap_axles(t.radius_scale),
        tread_worn_mm: swap_axles(t.tread_worn_mm),
        ..*t
    }
}

/// Fails today (issue 21 open): the front tyres, worn 1.3 mm more, go to the rear, which
/// the radius deviation and the load sensitivity read as a deflated rear tyre within a
/// minute. Run with `--include-ignored`.
#[test]
#[ignore = "fails today: a rotation without reset reads as a deflated rear tyre (docs/validation.md, a year)"]
fn rotation_without_reset_is_no_loss() {
    assert_quiet("rotation without reset", &scenario(1, rotated, 15.0, false));
}

#[test]
fn rotation_with_reset_is_no_loss() {
    assert_quiet("rotation with reset", &scenario(2, rotated, 15.0, true));
}

#[test]
fn a_new_tyre_with_reset_is_no_loss() {
    let new_fl = |t: &TyreCondition| {
        let mut t = *t;
        t.tread_worn_mm.fl = 0.0;
        t.radius_scale.fl = 0.9990;
        t
    };
    assert_quiet("a new tyre with reset", &scenario(3, new_fl, 15.0, true));
}

#[test]
fn a_seasonal_change_with_reset_is_no_loss() {
    let winter = |t: &TyreCondition| TyreCondition {
        radius_scale: PerWheel::new(0.9995, 1.0008, 1.0001, 0.9990),
        tread_worn_mm: PerWheel::splat(0.5),
        ..*t
    };
    assert_quiet(
        "a seasonal change with reset",
        &scenario(4, winter, 15.0, true),
    );
}

#[test]
fn a_compact_spare_names_no_other_tyre() {
    let r0_mm = 1e3 * vehicle().nominal_rolling_radius_m();
    let spare = |t: &TyreCondition| {
        let mut t = *t;
        t.radius_offset_mm.fl = SPARE_RADIUS_SHARE * r0_mm;
        t.cold_pressure_kpa.fl = SPARE_PLACARD_KPA;
        t.tread_worn_mm.fl = 0.0;
        t
    };
    let outcome = scenario(5, spare, 15.0, false);
    assert!(
        !outcome.lit_before,
        "compact spare: the lamp lit while learning"
    );
    if let Some((named, t)) = outcome.lamp_after {
        println!("compact spare: lamp after {t:.0} s naming {named}");
        assert_eq!(
            named,
            WheelSet::EMPTY.with(Wheel::FL),
            "compact spare on FL: the lamp named another tyre"
        );
    }
}

#[test]
fn snow_chains_on_the_driven_axle_are_no_loss() {
    let chains = |t: &TyreCondition| {
        let mut t = *t;
        t.radius_offset_mm.fl = CHAINS_RADIUS_MM;
        t.radius_offset_mm.fr = CHAINS_RADIUS_MM;
        t
    };
    assert_quiet("snow chains", &scenario(6, chains, 15.0, false));
}

#[test]
fn reinflation_without_reset_is_no_loss() {
    // The learning drives at 93 % of placard (reset there), then topped up to placard.
    let placard = base_tyres(&vehicle());
    let low = TyreCondition {
        cold_pressure_kpa: placard.cold_pressure_kpa.map(|p| 0.93 * p),
        ..placard
    };
    let outcome = scenario_on(7, low, placard, 15.0, false);
    assert_quiet("re-inflation without reset", &outcome);
}

/// The tyres `t`, set at 15 degC, at `ambient_c`: their air follows the absolute
/// temperature.
fn at_ambient(t: &TyreCondition, ambient_c: f64) -> TyreCondition {
    TyreCondition {
        cold_pressure_kpa: t
            .cold_pressure_kpa
            .map(|p| 1e-3 * gauge_pressure_at_temperature(p * 1e3, 288.15, ambient_c + 273.15)),
        ..*t
    }
}

#[test]
fn a_cold_morning_within_ten_percent_is_no_loss() {
    // Learned at 15 degC; the next drives at 1 degC: the cold pressure 6 % lower.
    let cold = |t: &TyreCondition| at_ambient(t, 1.0);
    assert_quiet("a cold morning", &scenario(8, cold, 1.0, false));
}

/// A warm spell against the spring's reset, on the fleet's first car (a front-heavy small
/// hatch with GPS): learned at 15 degC, then 8 drives at 28 degC, every tyre about 6.4 %
/// fuller than at the reset. A pressure rise common to all four grows the loaded front
/// axle's radii about twice as much as the rear's; with the fullest tyre in radius taken as
/// unchanged, the radius deviation reads the rear tyres as losing air, and its drive-to-drive
/// drift (the accelerometer's and the yaw rate's offsets) adds to it. It failed (the rear
/// left named after 5504 s) until both offsets of the drive were taken off.
#[test]
fn a_warm_spell_is_no_loss() {
    let car = itpms_sim::fleet::Fleet::standard()
        .variant(0)
        .unwrap()
        .vehicle;
    let base = base_tyres(&car);
    let warm = at_ambient(&base, 28.0);
    let rise = warm.cold_pressure_kpa.fl / base.cold_pressure_kpa.fl - 1.0;
    assert!((0.05..0.08).contains(&rise), "{rise}");
    let outcome = scenario_long(car, 13, base, warm, 28.0, false, 8);
    assert_quiet("a warm spell", &outcome);
}

/// A winter against the autumn's reset: learned at 15 degC, then 15 drives (10 h) at
/// -3 degC, every tyre 9 % below its reset pressure all that time. Each detector's evidence
/// per wheel goes on over the ignition cycles, so a common loss just inside the 10 % that
/// must stay quiet has hours to build up.
#[test]
fn a_winter_within_ten_percent_is_no_loss() {
    let base = base_tyres(&vehicle());
    let cold = at_ambient(&base, -3.0);
    let loss = 1.0 - cold.cold_pressure_kpa.fl / base.cold_pressure_kpa.fl;
    assert!((0.085..0.10).contains(&loss), "{loss}");
    assert_quiet(
        "a winter",
        &scenario_long(
            VehicleDescription::default(),
            12,
            base,
            cold,
            -3.0,
            false,
            15,
        ),
    );
}

/// Fails today (issue 21 open): a year of wear (3 mm on the driven front, 1.7 mm on the
/// rear) without a reset shrinks the front radii as much as a deflation of the front pair.
/// Run with `--include-ignored`.
#[test]
#[ignore = "fails today: a year of wear without a reset reads as a deflated front tyre (docs/validation.md, a year)"]
fn months_of_tread_wear_are_no_loss() {
    let worn = |t: &TyreCondition| TyreCondition {
        tread_worn_mm: t.tread_worn_mm.map_with_wheel(|w, mm| match w.axle() {
            itpms_core::Axle::Front => mm + 3.0,
            itpms_core::Axle::Rear => mm + 1.7,
        }),
        ..*t
    };
    assert_quiet("tread wear", &scenario(9, worn, 15.0, false));
}

#[test]
fn a_slow_leak_on_one_tyre_is_warned() {
    let leak = |t: &TyreCondition| {
        let mut t = *t;
        t.cold_pressure_kpa.rr *= 0.78;
        t
    };
    let outcome = scenario(10, leak, 15.0, false);
    assert_warned(
        "a slow leak on RR",
        &outcome,
        WheelSet::EMPTY.with(Wheel::RR),
    );
}

#[test]
fn diffusion_on_all_four_is_warned() {
    let diffused = |t: &TyreCondition| TyreCondition {
        cold_pressure_kpa: t.cold_pressure_kpa.map(|p| p * 0.78),
        ..*t
    };
    let outcome = scenario(11, diffused, 15.0, false);
    assert_warned("diffusion on all four", &outcome, WheelSet::ALL);
}
