//! The tyres' warm-up: a rolling tyre's air heats above the ambient temperature, so its
//! pressure rises by a few percent over the first minutes of a drive and falls again while the
//! car is parked. A loss is a loss of cold pressure (what a tyre shop measures), so a detector
//! that compares a tyre with the reference it learned must compare like with like: the
//! simulator drives each tyre's air temperature with this model (each tyre with its own spread
//! of rise and time constants), and the detectors use it, with the description's nominal
//! values, to take the predicted warm-up out of what they measure.
//!
//! The model: while the car moves (above 0.5 m/s), the rise `r` above ambient relaxes to
//! `R (0.4 + 0.6 min(v / 33 m/s, 1.3))` with time constant `tau_warm` (the rise `R` once warm
//! at motorway speed); at a standstill and while parked it decays with `tau_cool`. The air
//! follows the absolute temperature at constant volume.

use alloc::string::ToString;

use crate::model::STANDARD_ATMOSPHERE_PA;
use crate::vehicle::VehicleDescription;
use crate::{Error, PerWheel, VehicleSample};

/// Speed below which a tyre cools rather than warms, m/s.
const MOVING_MPS: f64 = 0.5;
/// A step longer than this is a stop of the bus (the ignition off, or a gap in a log): the
/// tyres cooled over it, s.
const LONGEST_STEP_S: f64 = 1.0;

/// The nominal warm-up of a vehicle's tyres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmUpParams {
    /// Rise of the air temperature once warm at motorway speed (33 m/s), K.
    pub rise_k: f64,
    /// Time constant of the warm-up while driving, s.
    pub warm_time_constant_s: f64,
    /// Time constant of the cooling at a standstill or parked, s.
    pub cool_time_constant_s: f64,
}

impl WarmUpParams {
    /// The description's nominal warm-up.
    pub fn of(vehicle: &VehicleDescription) -> Self {
        WarmUpParams {
            rise_k: vehicle.tyre_warm_rise_k,
            warm_time_constant_s: vehicle.tyre_warm_time_constant_s,
            cool_time_constant_s: vehicle.tyre_cool_time_constant_s,
        }
    }

    /// Checks the values: a rise of 0 K or more, positive time constants.
    pub fn check(self) -> Result<Self, Error> {
        Error::check_range("tyre_warm_rise_k", self.rise_k, 0.0, 60.0)?;
        Error::check_positive("tyre_warm_time_constant_s", self.warm_time_constant_s)?;
        Error::check_positive("tyre_cool_time_constant_s", self.cool_time_constant_s)?;
        Ok(self)
    }

    /// The rise the air relaxes to at speed `speed_mps` (0 at a standstill), K.
    pub fn target_rise_k(&self, speed_mps: f64) -> f64 {
        if speed_mps > MOVING_MPS {
            self.rise_k * (0.4 + 0.6 * (speed_mps / 33.0).min(1.3))
        } else {
            0.0
        }
    }

    /// The rise after `dt_s` at `speed_mps` from `rise_k` (a first-order step, exact for a
    /// constant speed).
    pub fn step(&self, rise_k: f64, speed_mps: f64, dt_s: f64) -> f64 {
        let tau = if speed_mps > MOVING_MPS {
            self.warm_time_constant_s
        } else {
            self.cool_time_constant_s
        };
        let target = self.target_rise_k(speed_mps);
        target + (rise_k - target) * libm::exp(-dt_s / tau)
    }
}

/// The relative change of a tyre's gauge pressure (0.03: 3 % up) when its air, at gauge
/// pressure `gauge_pa` at ambient `ambient_k`, warms by `rise_k`.
pub fn warm_pressure_change(rise_k: f64, ambient_k: f64, gauge_pa: f64) -> f64 {
    if !(ambient_k > 0.0 && gauge_pa > 0.0) {
        return 0.0;
    }
    rise_k / ambient_k * (gauge_pa + STANDARD_ATMOSPHERE_PA) / gauge_pa
}

/// The predicted air-temperature rise of a vehicle's tyres, followed from the samples' times
/// and the vehicle speed: it warms while driving, cools at standstills and over the gaps
/// between samples (an ignition cycle: the time a restored state was stored is kept). A time
/// that goes backwards (a clock that began again) starts it cold: a warm tyre taken as cold
/// reads as fuller than it is, never as a loss.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmUp {
    params: WarmUpParams,
    rise_k: f64,
    last_time_s: f64,
}

/// Number of values in [`WarmUp::parts`].
pub const WARM_UP_PARTS: usize = 2;

impl WarmUp {
    /// Cold tyres, no sample yet.
    pub fn new(params: WarmUpParams) -> Self {
        WarmUp {
            params,
            rise_k: 0.0,
            last_time_s: f64::NAN,
        }
    }

    /// Advances to the sample at `time_s` with vehicle speed `speed_mps` (a speed that is
    /// not a number counts as a standstill).
    pub fn advance(&mut self, time_s: f64, speed_mps: f64) {
        if !time_s.is_finite() {
            return;
        }
        let dt = time_s - self.last_time_s;
        self.last_time_s = time_s;
        if dt.is_nan() {
            // The first sample.
            return;
        }
        if dt < 0.0 {
            // A clock that began again.
            self.rise_k = 0.0;
            return;
        }
        let speed = if dt > LONGEST_STEP_S || speed_mps.is_nan() {
            0.0
        } else {
            speed_mps
        };
        self.rise_k = self.params.step(self.rise_k, speed, dt);
    }

    /// The predicted rise above ambient, K.
    pub fn rise_k(&self) -> f64 {
        self.rise_k
    }

    /// The predicted relative change of a gauge pressure `gauge_pa` at `ambient_k`.
    pub fn pressure_change(&self, ambient_k: f64, gauge_pa: f64) -> f64 {
        warm_pressure_change(self.rise_k, ambient_k, gauge_pa)
    }

    /// Back to cold tyres (a reset: the tyres were set cold).
    pub fn reset(&mut self) {
        self.rise_k = 0.0;
    }

    /// The state to persist: the rise and the time of the last sample.
    pub fn parts(&self) -> [f64; WARM_UP_PARTS] {
        [self.rise_k, self.last_time_s]
    }

    /// Restores [`parts`](Self::parts); a rise that is not a finite number of 0 K or more is
    /// refused.
    pub fn restore(&mut self, parts: [f64; WARM_UP_PARTS]) -> Result<(), Error> {
        let [rise, time] = parts;
        if !(rise.is_finite() && rise >= 0.0) || time.is_infinite() {
            return Err(Error::Snapshot {
                detector: "warm-up".to_string(),
                reason: "the tyre temperature rise or its time is out of range".to_string(),
            });
        }
        self.rise_k = rise;
        self.last_time_s = time;
        Ok(())
    }
}

/// A vehicle's four tyres as a detector predicts their warm-up: [`WarmUp`] driven by the
/// samples' wheel speeds, with each wheel's placard pressure and the ambient temperature from
/// the bus (the description's when the bus gives none), for taking the warm-up out of what
/// the detector measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmTyres {
    warm_up: WarmUp,
    placard_pa: PerWheel<f64>,
    ambient_k: f64,
    rolling_radius_m: f64,
}

impl WarmTyres {
    /// Cold tyres of `vehicle`, with its nominal warm-up.
    pub fn of(vehicle: &VehicleDescription) -> Result<Self, Error> {
        Ok(WarmTyres {
            warm_up: WarmUp::new(WarmUpParams::of(vehicle).check()?),
            placard_pa: PerWheel::from_fn(|w| 1e3 * vehicle.axle(w.axle()).placard_pressure_kpa),
            ambient_k: vehicle.ambient_temperature_c + 273.15,
            rolling_radius_m: vehicle.nominal_rolling_radius_m(),
        })
    }

    /// Advances to `sample` (the vehicle speed from its wheel speeds; a sample without
    /// four valid wheel speeds counts as a standstill).
    pub fn advance(&mut self, sample: &VehicleSample<'_>) {
        let sum: f64 = sample
            .wheel_speed_radps
            .iter()
            .map(|(_, s)| s.finite().unwrap_or(f64::NAN))
            .sum();
        self.warm_up
            .advance(sample.time_s, 0.25 * sum * self.rolling_radius_m);
    }

    /// Each tyre's predicted relative pressure change above its cold pressure (0.03: 3 %
    /// up), at the ambient temperature of `sample`.
    pub fn pressure_change(&self, sample: &VehicleSample<'_>) -> PerWheel<f64> {
        let ambient_k = sample
            .ambient_temperature_k
            .finite()
            .filter(|&k| k > 200.0 && k < 350.0)
            .unwrap_or(self.ambient_k);
        self.placard_pa
            .map(|p| self.warm_up.pressure_change(ambient_k, p))
    }

    /// The warm-up model followed.
    pub fn warm_up(&self) -> &WarmUp {
        &self.warm_up
    }

    /// The state to persist ([`WarmUp::parts`]).
    pub fn parts(&self) -> [f64; WARM_UP_PARTS] {
        self.warm_up.parts()
    }

    /// Restores [`parts`](Self::parts).
    pub fn restore(&mut self, parts: [f64; WARM_UP_PARTS]) -> Result<(), Error> {
        self.warm_up.restore(parts)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn params() -> WarmUpParams {
        WarmUpParams::of(&VehicleDescription::default())
            .check()
            .unwrap()
    }

    #[test]
    fn warms_to_the_motorway_rise_with_its_time_constant() {
        let p = params();
        let mut w = WarmUp::new(p);
        // 33 m/s for one time constant, sampled every 10 ms.
        let n = (p.warm_time_constant_s / 0.01).round() as usize;
        for i in 0..=n {
            w.advance(i as f64 * 0.01, 33.0);
        }
        let expected = p.rise_k * (1.0 - (-1.0f64).exp());
        assert!(
            (w.rise_k() - expected).abs() < 1e-6 * p.rise_k,
            "{}",
            w.rise_k()
        );
    }

    #[test]
    fn cools_over_a_gap_and_starts_cold_on_a_clock_that_began_again() {
        let p = params();
        let mut w = WarmUp::new(p);
        w.restore([6.0, 100.0]).unwrap();
        // Parked for 1500 s: one cooling time constant.
        w.advance(100.0 + p.cool_time_constant_s, 30.0);
        assert!((w.rise_k() - 6.0 * (-1.0f64).exp()).abs() < 1e-9);
        w.advance(10.0, 30.0);
        assert_eq!(w.rise_k(), 0.0);
        assert!(w.restore([f64::NAN, 0.0]).is_err());
        assert!(w.restore([-1.0, 0.0]).is_err());
    }

    #[test]
    fn the_air_follows_the_absolute_temperature() {
        // 230 kPa gauge at 20 degC warmed by 7.5 K: (331.325 * 300.65 / 293.15 - 101.325) kPa.
        let change = warm_pressure_change(7.5, 293.15, 230e3);
        let warm = crate::model::gauge_pressure_at_temperature(230e3, 293.15, 300.65);
        assert!((change - (warm / 230e3 - 1.0)).abs() < 1e-12);
        // About 1 % of gauge pressure per 2 K (DOMAIN.md).
        assert!((warm_pressure_change(2.0, 293.15, 230e3) - 0.01).abs() < 0.001);
        assert_eq!(warm_pressure_change(5.0, f64::NAN, 230e3), 0.0);
    }
}
