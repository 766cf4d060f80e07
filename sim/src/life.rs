//! A car's year: the drives and the parking between them, the weather, and what happens to
//! the tyres (diffusion, a slow leak, tread wear, the tyre shop's work).
//!
//! [`Life`] plans one drive at a time ([`Life::next_drive`]): when it starts, the cycle and
//! length, the ambient temperature, the tyres as they are then ([`TyreCondition`]), and the
//! service done before it (a reset, re-inflation without one, a rotation, a seasonal change,
//! a compact spare, snow chains). Only the drives are simulated at full rate; the parking
//! between them is a jump in which the air diffuses or leaks out at its rate. After each drive
//! [`Life::finish_drive`] wears the treads by the distance driven and lets the driver react
//! to a lit tell-tale (re-inflate and reset the next day; a leaking tyre goes to the tyre
//! shop, with the compact spare on meanwhile).
//!
//! Pressures follow the gas law: each tyre's air is held as its gauge pressure at 20 degC;
//! its cold gauge pressure at an ambient temperature is what a tyre shop would measure.
//! Loss is measured against the cold pressures at the last reset, as the regulation does.

use core::f64::consts::PI;

use itpms_core::model::gauge_pressure_at_temperature;
use itpms_core::{Axle, DrivenAxle, PerWheel, VehicleDescription, Wheel};

use crate::rng::Stream;
use crate::{Cycle, SimConfig, TyreCondition};

/// The temperature at which a tyre's air is held, K.
const T_REF_K: f64 = 293.15;
/// A day, s.
const DAY_S: f64 = 86_400.0;
/// The compact spare's placard, kPa.
pub const SPARE_PLACARD_KPA: f64 = 420.0;
/// The compact spare's rolling radius against the tyre it stands in for (3 % smaller).
pub const SPARE_RADIUS_SHARE: f64 = -0.03;
/// Snow chains' rolling radius change, mm.
pub const CHAINS_RADIUS_MM: f64 = 10.0;
/// Tread a tyre loses before the driver replaces the axle's pair (8 mm new, 2 mm left), mm.
const WORN_OUT_MM: f64 = 6.0;

/// The weather of where the car lives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Climate {
    /// The year's mean temperature, degC.
    pub mean_c: f64,
    /// Half the difference between the warmest and the coldest month, K.
    pub season_k: f64,
    /// Half the difference between the afternoon and the night, K.
    pub day_k: f64,
    /// Day-to-day weather, standard deviation, K.
    pub weather_k: f64,
}

impl Climate {
    /// A temperate climate (10 degC mean, 9 K seasons).
    pub const TEMPERATE: Climate = Climate {
        mean_c: 10.0,
        season_k: 9.0,
        day_k: 4.0,
        weather_k: 3.0,
    };
    /// A continental climate with cold winters (6 degC mean, 13 K seasons).
    pub const COLD: Climate = Climate {
        mean_c: 6.0,
        season_k: 13.0,
        day_k: 5.0,
        weather_k: 4.0,
    };
    /// A warm climate (17 degC mean, 7 K seasons).
    pub const WARM: Climate = Climate {
        mean_c: 17.0,
        season_k: 7.0,
        day_k: 5.0,
        weather_k: 2.5,
    };
}

/// A slow leak on one tyre (a nail, a leaking valve).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leak {
    /// The tyre's corner when the leak starts.
    pub wheel: Wheel,
    /// Share of the pressure lost per week (0.05 = 5 % a week).
    pub per_week: f64,
    /// The day it starts.
    pub from_day: f64,
}

/// What a year holds.
#[derive(Clone, Debug, PartialEq)]
pub struct LifeParams {
    /// The car.
    pub vehicle: VehicleDescription,
    /// Seed of the year.
    pub seed: u64,
    /// Days to live.
    pub days: f64,
    /// The day of the year the life starts on (0 = 1 January); the tyres were reset then.
    pub start_day_of_year: f64,
    /// Where it lives.
    pub climate: Climate,
    /// Natural permeation, share of the pressure per 30 days, each tyre its own (drawn
    /// within these bounds).
    pub diffusion_per_month: (f64, f64),
    /// A slow leak, if any.
    pub leak: Option<Leak>,
    /// Winter tyres fitted from November to March (seasonal changes with reset; snow
    /// chains on a few winter drives).
    pub winter_tyres: bool,
    /// Kilometres per mm of tread on the driven axle (the other axle wears 1.75x slower;
    /// all-wheel drive wears both at 1.3x this).
    pub km_per_mm_driven: f64,
}

/// One of the car's tyres.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Unit {
    /// Gauge pressure at 20 degC, kPa.
    gauge_ref_kpa: f64,
    /// Manufacturing radius spread (1 = nominal).
    radius_scale: f64,
    /// Tread worn off, mm.
    worn_mm: f64,
    /// Natural permeation, share per second.
    diffusion_per_s: f64,
    /// A leak, share per second (0 without one).
    leak_per_s: f64,
}

/// A service event before a drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Service {
    /// Re-inflation of all four to placard and the reset button.
    Reset,
    /// Re-inflation of all four to placard at a fuel station, without a reset.
    Reinflate,
    /// Front and rear tyres swapped on each side, with a reset.
    RotateWithReset,
    /// Front and rear tyres swapped on each side, without a reset.
    RotateWithoutReset,
    /// The other season's set fitted, at placard, with a reset.
    SeasonalChange,
    /// A new tyre on one corner (the old one could not be repaired), with a reset.
    NewTyre(Wheel),
    /// A worn-out axle pair replaced by new tyres, with a reset.
    NewPair(Axle),
    /// The compact spare fitted on one corner, in place of a leaking tyre.
    CompactSpare(Wheel),
    /// The repaired tyre back on its corner, at placard, with a reset.
    SpareRemoved(Wheel),
    /// Snow chains on the driven axle for this drive.
    SnowChains,
}

impl Service {
    /// Whether the driver presses reset with it.
    pub fn resets(self) -> bool {
        matches!(
            self,
            Service::Reset
                | Service::RotateWithReset
                | Service::SeasonalChange
                | Service::NewTyre(_)
                | Service::NewPair(_)
                | Service::SpareRemoved(_)
        )
    }

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Service::Reset => "reset",
            Service::Reinflate => "reinflate-without-reset",
            Service::RotateWithReset => "rotation-with-reset",
            Service::RotateWithoutReset => "rotation-without-reset",
            Service::SeasonalChange => "seasonal-change",
            Service::NewTyre(_) => "new-tyre",
            Service::NewPair(_) => "new-pair",
            Service::CompactSpare(_) => "compact-spare",
            Service::SpareRemoved(_) => "spare-removed",
            Service::SnowChains => "snow-chains",
        }
    }
}

/// One planned drive.
#[derive(Clone, Debug)]
pub struct PlannedDrive {
    /// When it starts, s since the life began.
    pub start_s: f64,
    /// The simulation (the vehicle at this drive's ambient temperature, the tyres as they
    /// are).
    pub config: SimConfig,
    /// The service done before it, in order.
    pub service: Vec<Service>,
    /// Each tyre's cold gauge pressure at the start, kPa.
    pub cold_kpa: PerWheel<f64>,
    /// Each corner's cold pressure at the last reset, kPa.
    pub reset_kpa: PerWheel<f64>,
    /// The corner the compact spare is on, if it is.
    pub spare: Option<Wheel>,
}

impl PlannedDrive {
    /// Each tyre's loss against its cold pressure at the last reset, share (0.2 = 20 %
    /// below); 0 on the compact spare's corner (it is not the reset tyre).
    pub fn loss(&self) -> PerWheel<f64> {
        PerWheel::from_fn(|w| {
            if self.spare == Some(w) {
                0.0
            } else {
                1.0 - self.cold_kpa[w] / self.reset_kpa[w]
            }
        })
    }
}

/// A car's life, drive by drive.
pub struct Life {
    p: LifeParams,
    rng: Stream,
    /// Time since the life began, s.
    now_s: f64,
    /// The next day to plan, and the drives planned for it (start time in the day, s;
    /// cycle; duration).
    day: u32,
    today: Vec<(f64, Cycle, f64)>,
    /// Today's weather offset, K.
    weather_k: f64,
    /// The set on the car (by corner), the other season's set, and the spare.
    fitted: PerWheel<Unit>,
    stored: Option<PerWheel<Unit>>,
    /// The tyre the spare stands in for, while it is on, and the day it comes back.
    spare: Option<(Wheel, Unit, f64)>,
    winter_fitted: bool,
    reset_kpa: PerWheel<f64>,
    pending: Vec<Service>,
    drives: u64,
    /// The days of the year planned for services (re-inflation, rotation).
    reinflate_days: Vec<u32>,
    rotation_day: u32,
    rotation_resets: bool,
    chains_left: u32,
    /// Each tyre's air temperature above the ambient when the last drive ended, K.
    parked_rise_k: PerWheel<f64>,
}

impl Life {
    /// A life from `p`; the tyres are at placard and reset on the first day, worn by 0-3 mm.
    pub fn new(p: LifeParams) -> Self {
        let mut rng = Stream::new(p.seed, 40);
        let (lo, hi) = p.diffusion_per_month;
        let unit = |rng: &mut Stream, worn_mm: f64| Unit {
            gauge_ref_kpa: 0.0,
            radius_scale: 1.0 + p.vehicle.tyre_radius_spread * rng.normal(),
            worn_mm,
            diffusion_per_s: (lo + (hi - lo) * rng.uniform(0.0, 1.0)) / (30.0 * DAY_S),
            leak_per_s: 0.0,
        };
        let worn = 3.0 * rng.uniform(0.0, 1.0);
        let fitted = PerWheel::from_fn(|_| unit(&mut rng, worn));
        let stored = p.winter_tyres.then(|| {
            let worn = 3.0 * rng.uniform(0.0, 1.0);
            PerWheel::from_fn(|_| unit(&mut rng, worn))
        });
        let reinflate_days = (0..1 + (rng.uniform(0.0, 1.0) * 2.0) as u32)
            .map(|_| (rng.uniform(0.0, 1.0) * p.days) as u32)
            .collect();
        let rotation_day = (p.days * (0.3 + 0.4 * rng.uniform(0.0, 1.0))) as u32;
        let rotation_resets = rng.uniform(0.0, 1.0) < 0.5;
        let mut life = Life {
            rng,
            now_s: 0.0,
            day: 0,
            today: Vec::new(),
            weather_k: 0.0,
            fitted,
            stored,
            spare: None,
            winter_fitted: false,
            reset_kpa: PerWheel::splat(0.0),
            pending: Vec::new(),
            drives: 0,
            reinflate_days,
            rotation_day,
            rotation_resets,
            chains_left: 0,
            parked_rise_k: PerWheel::splat(0.0),
            p,
        };
        life.winter_fitted = life.p.winter_tyres && is_winter(life.p.start_day_of_year);
        if life.winter_fitted
            && let Some(s) = life.stored.as_mut()
        {
            core::mem::swap(s, &mut life.fitted);
        }
        let t = life.ambient_k(0.0, 10.0);
        life.inflate_all(t);
        life.reset_kpa = life.cold(t);
        life
    }

    /// The ambient temperature on day `d` (since the life began) at `hour`, K.
    fn ambient_k(&self, d: f64, hour: f64) -> f64 {
        let c = self.p.climate;
        let doy = (self.p.start_day_of_year + d) % 365.0;
        let season = -c.season_k * (2.0 * PI * (doy - 15.0) / 365.0).cos();
        let daily = -c.day_k * (2.0 * PI * (hour - 3.0) / 24.0).cos();
        c.mean_c + season + daily + self.weather_k + 273.15
    }

    fn cold_of(u: &Unit, t_k: f64) -> f64 {
        1e-3 * gauge_pressure_at_temperature(1e3 * u.gauge_ref_kpa, T_REF_K, t_k)
    }

    fn cold(&self, t_k: f64) -> PerWheel<f64> {
        self.fitted.map(|u| Self::cold_of(&u, t_k))
    }

    fn inflate(&mut self, w: Wheel, t_k: f64) {
        let target = if self.spare.is_some_and(|(s, _, _)| s == w) {
            SPARE_PLACARD_KPA
        } else {
            self.p.vehicle.axle(w.axle()).placard_pressure_kpa
        };
        self.fitted[w].gauge_ref_kpa =
            1e-3 * gauge_pressure_at_temperature(1e3 * target, t_k, T_REF_K);
    }

    fn inflate_all(&mut self, t_k: f64) {
        for w in Wheel::ALL {
            self.inflate(w, t_k);
        }
    }

    /// Lets the air out over `dt_s` (diffusion and leaks).
    fn age(&mut self, dt_s: f64) {
        let dt = dt_s.max(0.0);
        for w in Wheel::ALL {
            let u = &mut self.fitted[w];
            u.gauge_ref_kpa *= (-(u.diffusion_per_s + u.leak_per_s) * dt).exp();
        }
        if let Some(s) = self.stored.as_mut() {
            for w in Wheel::ALL {
                s[w].gauge_ref_kpa *= (-s[w].diffusion_per_s * dt).exp();
            }
        }
    }

    /// Plans the drives of the next day that has any; `false` when the life is over.
    fn plan_day(&mut self) -> bool {
        while self.today.is_empty() {
            if f64::from(self.day) >= self.p.days {
                return false;
            }
            self.weather_k = self.p.climate.weather_k * self.rng.normal();
            // Day 0 of the year is taken as a Monday.
            let weekday = (self.p.start_day_of_year as u32 + self.day) % 7;
            let workday = weekday < 5;
            let r = &mut self.rng;
            let mut drives = Vec::new();
            if workday && r.uniform(0.0, 1.0) < 0.8 {
                let minutes = 15.0 + 20.0 * r.uniform(0.0, 1.0);
                let cycle = [Cycle::Mixed, Cycle::Urban, Cycle::Rural]
                    .get((r.uniform(0.0, 3.0) as usize).min(2))
                    .copied()
                    .unwrap_or(Cycle::Mixed);
                drives.push((7.5 * 3600.0 + 1800.0 * r.normal(), cycle, minutes * 60.0));
                drives.push((
                    17.5 * 3600.0 + 1800.0 * r.normal(),
                    cycle,
                    minutes * 60.0 * (0.9 + 0.2 * r.uniform(0.0, 1.0)),
                ));
            }
            let errands = if workday {
                u32::from(r.uniform(0.0, 1.0) < 0.3)
            } else {
                (r.uniform(0.0, 1.0) * 2.5) as u32
            };
            for k in 0..errands {
                drives.push((
                    (10.0 + 3.0 * f64::from(k)) * 3600.0 + 3600.0 * r.uniform(0.0, 1.0),
                    Cycle::Urban,
                    (8.0 + 12.0 * r.uniform(0.0, 1.0)) * 60.0,
                ));
            }
            if !workday && r.uniform(0.0, 1.0) < 0.12 {
                drives.push((
                    9.0 * 3600.0,
                    if r.uniform(0.0, 1.0) < 0.6 {
                        Cycle::Motorway
                    } else {
                        Cycle::Mixed
                    },
                    (90.0 + 90.0 * r.uniform(0.0, 1.0)) * 60.0,
                ));
            }
            drives.sort_by(|a, b| a.0.total_cmp(&b.0));
            // Drives do not overlap: each starts at least 10 min after the last ended.
            let mut end = 0.0_f64;
            for d in &mut drives {
                d.0 = d.0.max(end + 600.0).clamp(0.0, DAY_S - d.2 - 60.0);
                end = d.0 + d.2;
            }
            drives.reverse();
            self.today = drives;
            self.plan_services();
            self.day += 1;
        }
        true
    }

    /// The services of the day being planned (calendar ones; the driver's reactions come
    /// from [`Life::finish_drive`]).
    fn plan_services(&mut self) {
        let day = self.day;
        let doy = (self.p.start_day_of_year + f64::from(day)) % 365.0;
        if self.p.winter_tyres && self.spare.is_none() && is_winter(doy) != self.winter_fitted {
            self.pending.push(Service::SeasonalChange);
        }
        if day == self.rotation_day && !self.p.winter_tyres {
            self.pending.push(if self.rotation_resets {
                Service::RotateWithReset
            } else {
                Service::RotateWithoutReset
            });
        }
        if self.reinflate_days.contains(&day) {
            self.pending.push(Service::Reinflate);
        }
        if let Some(l) = self.p.leak
            && day == l.from_day as u32
        {
            // The air went at the old rates until the leak began.
            let at = f64::from(day) * DAY_S;
            if at > self.now_s {
                self.age(at - self.now_s);
                self.now_s = at;
            }
            let w = l.wheel;
            self.fitted[w].leak_per_s = -(1.0 - l.per_week).ln() / (7.0 * DAY_S);
        }
        if let Some((w, _, back)) = self.spare
            && f64::from(day) >= back
        {
            self.pending.push(Service::SpareRemoved(w));
        }
        if self.p.winter_tyres
            && self.winter_fitted
            && (15.0..60.0).contains(&doy)
            && self.chains_left == 0
            && self.rng.uniform(0.0, 1.0) < 0.04
        {
            self.chains_left = 2;
        }
    }

    /// The next drive, with what was done before it; `None` when the life is over.
    pub fn next_drive(&mut self) -> Option<PlannedDrive> {
        if !self.plan_day() {
            return None;
        }
        let (start_in_day, cycle, duration_s) = self.today.pop()?;
        let day = f64::from(self.day - 1);
        let start_s = day * DAY_S + start_in_day;
        let parked_s = (start_s - self.now_s).max(0.0);
        self.age(start_s - self.now_s);
        self.now_s = start_s;
        let t = self.ambient_k(day, start_in_day / 3600.0);
        let mut service = core::mem::take(&mut self.pending);
        for s in &service {
            self.apply(*s, t);
        }
        let chains = self.chains_left > 0;
        if chains {
            self.chains_left -= 1;
            service.push(Service::SnowChains);
        }
        if service.iter().any(|s| s.resets()) {
            self.reset_kpa = self.cold(t);
        }
        let mut vehicle = self.p.vehicle.clone();
        vehicle.ambient_temperature_c = t - 273.15;
        let r0_mm = 1e3 * vehicle.nominal_rolling_radius_m();
        let driven = |w: Wheel| match vehicle.drive {
            DrivenAxle::Front => w.axle() == Axle::Front,
            DrivenAxle::Rear => w.axle() == Axle::Rear,
            DrivenAxle::All => w.axle() == Axle::Front,
        };
        let spare = self.spare.map(|(w, _, _)| w);
        let tyres = TyreCondition {
            cold_pressure_kpa: self.cold(t),
            radius_scale: self.fitted.map(|u| u.radius_scale),
            tread_worn_mm: self.fitted.map(|u| u.worn_mm.clamp(0.0, 12.0)),
            temperature_rise_k: self.parked_rise_k.map(|r| {
                (r * (-parked_s / self.p.vehicle.tyre_cool_time_constant_s).exp()).min(60.0)
            }),
            radius_offset_mm: PerWheel::from_fn(|w| {
                let spare_mm = if spare == Some(w) {
                    SPARE_RADIUS_SHARE * r0_mm
                } else {
                    0.0
                };
                let chains_mm = if chains && driven(w) {
                    CHAINS_RADIUS_MM
                } else {
                    0.0
                };
                spare_mm + chains_mm
            }),
        };
        self.drives += 1;
        let config = SimConfig {
            vehicle,
            cycle,
            seed: self.p.seed.wrapping_mul(100_003).wrapping_add(self.drives),
            duration_s,
            faults: Vec::new(),
            road_class: None,
            tyres: Some(tyres),
            clock_start_s: start_s,
        };
        Some(PlannedDrive {
            start_s,
            cold_kpa: tyres.cold_pressure_kpa,
            reset_kpa: self.reset_kpa,
            spare,
            config,
            service,
        })
    }

    fn apply(&mut self, s: Service, t_k: f64) {
        match s {
            Service::Reset | Service::Reinflate => self.inflate_all(t_k),
            Service::RotateWithReset | Service::RotateWithoutReset => {
                let f = self.fitted;
                self.fitted = PerWheel::from_fn(|w| f[w.mirror_front_rear()]);
                if s == Service::RotateWithReset {
                    self.inflate_all(t_k);
                }
            }
            Service::SeasonalChange => {
                if let Some(stored) = self.stored.as_mut() {
                    core::mem::swap(stored, &mut self.fitted);
                }
                self.winter_fitted = !self.winter_fitted;
                self.inflate_all(t_k);
            }
            Service::NewTyre(w) => {
                self.fitted[w].radius_scale =
                    1.0 + self.p.vehicle.tyre_radius_spread * self.rng.normal();
                self.fitted[w].worn_mm = 0.0;
                self.fitted[w].leak_per_s = 0.0;
                self.inflate_all(t_k);
            }
            Service::NewPair(axle) => {
                for w in Wheel::ALL {
                    if w.axle() == axle {
                        self.fitted[w].radius_scale =
                            1.0 + self.p.vehicle.tyre_radius_spread * self.rng.normal();
                        self.fitted[w].worn_mm = 0.0;
                    }
                }
                self.inflate_all(t_k);
            }
            Service::CompactSpare(w) => {
                let mut spare = Unit {
                    gauge_ref_kpa: 0.0,
                    radius_scale: 1.0,
                    worn_mm: 0.0,
                    diffusion_per_s: self.fitted[w].diffusion_per_s,
                    leak_per_s: 0.0,
                };
                core::mem::swap(&mut spare, &mut self.fitted[w]);
                let back = f64::from(self.day) + 1.0 + (self.rng.uniform(0.0, 1.0) * 4.0).floor();
                self.spare = Some((w, spare, back));
                self.inflate(w, t_k);
            }
            Service::SpareRemoved(w) => {
                if let Some((_, mut repaired, _)) = self.spare.take() {
                    repaired.leak_per_s = 0.0;
                    self.fitted[w] = repaired;
                }
                self.inflate_all(t_k);
            }
            Service::SnowChains => {}
        }
    }

    /// After a drive of `distance_m` that left the tyres' air `temperature_rise_k` above
    /// the ambient (they cool while parked, and the next drive starts from that): the treads wear, and the driver reacts to a tell-tale
    /// that was lit: a tyre clearly lower than the others (a leak) goes to the tyre shop
    /// with the compact spare on meanwhile (one in two cannot be repaired: a new tyre);
    /// otherwise all four are re-inflated and reset before the next drive. A worn-out axle
    /// pair is replaced.
    pub fn finish_drive(
        &mut self,
        planned: &PlannedDrive,
        distance_m: f64,
        temperature_rise_k: PerWheel<f64>,
        lamp_lit: bool,
    ) {
        self.parked_rise_k =
            temperature_rise_k.map(|r| if r.is_finite() { r.max(0.0) } else { 0.0 });
        let km = distance_m / 1e3;
        let rate = self.p.km_per_mm_driven;
        for w in Wheel::ALL {
            let km_per_mm = match self.p.vehicle.drive {
                DrivenAxle::All => rate * 1.3,
                DrivenAxle::Front if w.axle() == Axle::Front => rate,
                DrivenAxle::Rear if w.axle() == Axle::Rear => rate,
                _ => rate * 1.75,
            };
            if self.spare.is_none_or(|(s, _, _)| s != w) {
                self.fitted[w].worn_mm += km / km_per_mm;
            }
        }
        let end_s = planned.start_s + planned.config.duration_s;
        self.age(end_s - self.now_s);
        self.now_s = end_s;
        for axle in [Axle::Front, Axle::Rear] {
            let worn_out = Wheel::ALL
                .into_iter()
                .filter(|w| w.axle() == axle)
                .any(|w| self.fitted[w].worn_mm >= WORN_OUT_MM);
            if worn_out && self.spare.is_none() {
                self.pending.push(Service::NewPair(axle));
            }
        }
        if !lamp_lit || self.pending.iter().any(|s| s.resets()) {
            return;
        }
        let loss = planned.loss();
        let mean = loss.mean();
        let worst = Wheel::ALL
            .into_iter()
            .max_by(|a, b| loss[*a].total_cmp(&loss[*b]))
            .unwrap_or(Wheel::FL);
        if self.fitted[worst].leak_per_s > 0.0 && self.spare.is_none() && loss[worst] > mean + 0.05
        {
            if self.rng.uniform(0.0, 1.0) < 0.5 {
                self.pending.push(Service::NewTyre(worst));
            } else {
                self.pending.push(Service::CompactSpare(worst));
            }
        } else {
            self.pending.push(Service::Reset);
        }
    }

    /// The drives planned so far.
    pub fn drives(&self) -> u64 {
        self.drives
    }
}

/// November to March.
fn is_winter(day_of_year: f64) -> bool {
    let d = day_of_year % 365.0;
    !(90.0..305.0).contains(&d)
}
