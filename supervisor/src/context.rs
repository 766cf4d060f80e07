//! The context stage: what the driving situation is, from the sample alone.
//!
//! - Speed: the ESC reference speed when valid, else the mean wheel speed at the nominal
//!   rolling radius. Steering angle and accelerations as measured (lateral acceleration from
//!   speed x yaw rate when the accelerometer is missing).
//! - Braking (brake switch or ABS) and slipping (ABS, ESC/TCS intervening, or the wheels'
//!   speeds spreading by more than `slip_spread` in straight driving).
//! - Road class from the chassis vertical acceleration where fitted: for the configured
//!   quarter car, an ISO 8608 road of displacement PSD `Gd(n0)` driven at speed `v` gives a
//!   chassis-acceleration variance `Gd(n0) v C` with
//!   `C = n0^2 * integral |H_a(j 2 pi f)|^2 / f^2 df` (computed once from the model), so
//!   `Gd(n0) = var(a) / (v C)`, averaged over `road_window_s`. Without chassis acceleration,
//!   from the wheel speeds' roughness: the dynamic tyre force moves the rolling radius
//!   (`dr/dFz`, the tyre model's load sensitivity), so the band-passed (2-15 Hz) log wheel
//!   speed carries the road. The ABS encoder's noise is larger than that on smooth roads, but
//!   it is independent between wheels while the rear wheel meets the front wheel's road one
//!   wheelbase later: the covariance of the front band signal delayed by `L / v` with the rear
//!   one is the road's part alone, `Gd(n0) v C_w` with
//!   `C_w = n0^2 * integral (dr/dFz / r)^2 |H_F|^2 |B|^2 / f^2 df` (`H_F` road to tyre force,
//!   `B` the band filter).
//! - Load-change events: a door or the tailgate opened at a standstill, or (without door
//!   signals) a standstill of at least `stop_s`, where people and luggage get in and out,
//!   flags `load_changed` for `load_changed_hold_s` after the car moves off.
//! - Driving time since the last reset.

use itpms_core::model::{QuarterCarParams, TyreParams};
use itpms_core::{
    Axle, Error, RoadClass, VehicleContext, VehicleDescription, VehicleSample, Wheel,
};
use serde::{Deserialize, Serialize};

/// Parameters of the context stage: its own tuning. The rolling radius that turns wheel
/// speed into vehicle speed, the wheelbase (the rear wheels meet the front wheels' road that
/// much later) and the corners and tyres the road-class estimates assume are the vehicle
/// description's ([`build_for`](Self::build_for)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContextParams {
    /// Averaging time of the road-class estimate, s.
    pub road_window_s: f64,
    /// Relative spread of the wheel speeds that counts as slipping on a straight.
    pub slip_spread: f64,
    /// Standstill that counts as a possible load change, s.
    pub stop_s: f64,
    /// How long `load_changed` stays set after moving off, s.
    pub load_changed_hold_s: f64,
}

impl Default for ContextParams {
    fn default() -> Self {
        ContextParams {
            road_window_s: 10.0,
            slip_spread: 0.05,
            stop_s: 60.0,
            load_changed_hold_s: 600.0,
        }
    }
}

/// Spatial reference frequency of ISO 8608, cycles/m.
const N0: f64 = 0.1;

/// `C = n0^2 * integral |H_a(j 2 pi f)|^2 / f^2 df` for the corner, by Simpson's rule on a
/// logarithmic grid from 0.01 Hz to 1 kHz (the integrand falls as f^-2 above the wheel hop
/// and tends to a constant below the body mode).
fn road_gain(corner: &QuarterCarParams) -> Result<f64, Error> {
    let car = corner.check()?;
    let tf = car.transfer_function();
    let [_, a1, a2, a3, a4] = tf.den;
    let [b1, b2, _, _] = tf.num_chassis_accel;
    let h2_over_f2 = |f: f64| {
        let w = core::f64::consts::TAU * f;
        // H(jw) = (b1 (jw)^3 + b2 (jw)^2) / ((jw)^4 + a1 (jw)^3 + a2 (jw)^2 + a3 jw + a4)
        let (w2, w3, w4) = (w * w, w * w * w, w * w * w * w);
        let num_re = -b2 * w2;
        let num_im = -b1 * w3;
        let den_re = w4 - a2 * w2 + a4;
        let den_im = -a1 * w3 + a3 * w;
        let h2 = (num_re * num_re + num_im * num_im) / (den_re * den_re + den_im * den_im);
        h2 / (f * f)
    };
    Ok(N0 * N0 * log_simpson(h2_over_f2))
}

/// Band of the wheel-speed roughness: the difference of first-order low-passes, Hz.
const BAND_LOW_HZ: f64 = 2.0;
const BAND_HIGH_HZ: f64 = 15.0;
/// Front band values kept for the wheelbase delay.
const DELAY_SLOTS: usize = 160;
/// Averaging of the wheel-speed road estimate, in road windows.
const WHEEL_WINDOWS: f64 = 3.0;

/// `C_w` of the module documentation, by Simpson's rule on a logarithmic grid.
fn wheel_gain(corner: &QuarterCarParams, tyre: &TyreParams) -> Result<f64, Error> {
    let car = corner.check()?;
    let tyre = tyre.check()?;
    let p = tyre.params().reference_pressure_pa;
    let load = corner.static_tyre_load_n();
    let s_rel = tyre.load_sensitivity_m_per_n(p) / tyre.effective_rolling_radius_m(p, load);
    let band = |f: f64| {
        let lo = itpms_core::model::Complex::new(1.0, f / BAND_HIGH_HZ);
        let hi = itpms_core::model::Complex::new(1.0, f / BAND_LOW_HZ);
        (lo.inv() - hi.inv()).norm_sqr()
    };
    let g = |f: f64| car.tyre_force_response(f).norm_sqr() * band(f) / (f * f);
    Ok(N0 * N0 * s_rel * s_rel * log_simpson(g))
}

/// `integral g(f) df` from 0.01 Hz to 1 kHz by Simpson's rule in `ln f`.
fn log_simpson(g: impl Fn(f64) -> f64) -> f64 {
    let (lo, hi) = (libm::log(0.01), libm::log(1000.0));
    let n = 4000;
    let h = (hi - lo) / f64::from(n);
    let mut sum = 0.0;
    for i in 0..=n {
        let f = libm::exp(lo + h * f64::from(i));
        let weight = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += weight * g(f) * f;
    }
    sum * h / 3.0
}

/// The wheel-speed road-roughness estimator.
#[derive(Clone, Debug, PartialEq)]
struct Roughness {
    /// Per wheel: the two low-passes of `ln w`.
    fast: [f64; 4],
    slow: [f64; 4],
    started: bool,
    /// Front band values (time, FL, FR), a ring.
    ring: [(f64, f64, f64); DELAY_SLOTS],
    head: usize,
    len: usize,
    /// Running mean of the delayed front-rear products, and of the speed.
    cov: f64,
    speed: f64,
    time_s: f64,
}

impl Roughness {
    fn new() -> Self {
        Roughness {
            fast: [0.0; 4],
            slow: [0.0; 4],
            started: false,
            ring: [(f64::NAN, 0.0, 0.0); DELAY_SLOTS],
            head: 0,
            len: 0,
            cov: 0.0,
            speed: 0.0,
            time_s: 0.0,
        }
    }

    fn interrupt(&mut self) {
        self.started = false;
        self.len = 0;
    }

    /// Front band values at time `t`, interpolated.
    fn front_at(&self, t: f64) -> Option<(f64, f64)> {
        let mut newer: Option<(f64, f64, f64)> = None;
        for k in 0..self.len {
            let i = (self.head + DELAY_SLOTS - 1 - k) % DELAY_SLOTS;
            let e = *self.ring.get(i)?;
            if e.0 <= t {
                return Some(match newer {
                    Some(n) if n.0 > e.0 => {
                        let a = (t - e.0) / (n.0 - e.0);
                        (e.1 + a * (n.1 - e.1), e.2 + a * (n.2 - e.2))
                    }
                    _ => (e.1, e.2),
                });
            }
            newer = Some(e);
        }
        None
    }

    fn update(
        &mut self,
        t: f64,
        dt: f64,
        wheels: [f64; 4],
        speed: f64,
        wheelbase_m: f64,
        p: &ContextParams,
    ) {
        if !(dt > 0.0 && dt < 0.1 && speed > 5.0) || wheels.iter().any(|w| *w <= 0.0) {
            self.interrupt();
            return;
        }
        let x = wheels.map(libm::log);
        if !self.started {
            self.fast = x;
            self.slow = x;
            self.started = true;
        }
        let a_fast = 1.0 - libm::exp(-dt * core::f64::consts::TAU * BAND_HIGH_HZ);
        let a_slow = 1.0 - libm::exp(-dt * core::f64::consts::TAU * BAND_LOW_HZ);
        let mut u = [0.0; 4];
        for i in 0..4 {
            if let (Some(f), Some(s), Some(xi), Some(ui)) = (
                self.fast.get_mut(i),
                self.slow.get_mut(i),
                x.get(i),
                u.get_mut(i),
            ) {
                *f += a_fast * (xi - *f);
                *s += a_slow * (xi - *s);
                *ui = *f - *s;
            }
        }
        let [fl, fr, rl, rr] = u;
        if let Some(slot) = self.ring.get_mut(self.head) {
            *slot = (t, fl, fr);
        }
        self.head = (self.head + 1) % DELAY_SLOTS;
        self.len = (self.len + 1).min(DELAY_SLOTS);
        if let Some((dfl, dfr)) = self.front_at(t - wheelbase_m / speed) {
            let product = 0.5 * (dfl * rl + dfr * rr);
            let k = (dt / (WHEEL_WINDOWS * p.road_window_s)).min(1.0);
            self.cov += k * (product - self.cov);
            self.speed += k * (speed - self.speed);
            self.time_s += dt;
        }
    }
}

/// The time since the previous tick at `last_s`, which moves on to `time_s`: 0 for a step
/// that is not forwards, or a gap (ignition off) of more than 0.5 s.
pub(crate) fn step_s(time_s: f64, last_s: &mut f64) -> f64 {
    let dt = time_s - *last_s;
    if time_s.is_finite() && (last_s.is_nan() || time_s > *last_s) {
        *last_s = time_s;
    }
    if dt.is_finite() && dt > 0.0 && dt <= 0.5 {
        dt
    } else {
        0.0
    }
}

/// Number of values in [`ContextEstimator::state`].
pub const CONTEXT_STATE_LEN: usize = 15;

/// The context stage; see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct ContextEstimator {
    params: ContextParams,
    /// The vehicle's rolling radius (the ECU's), m, and wheelbase, m.
    nominal_rolling_radius_m: f64,
    wheelbase_m: f64,
    road_gain: f64,
    wheel_gain: f64,
    roughness: Roughness,
    /// Running means of chassis acceleration, its square and the speed (road class).
    accel_mean: [f64; 4],
    accel_sq: f64,
    speed_mean: f64,
    road_time_s: f64,
    last_time_s: f64,
    stopped_since_s: Option<f64>,
    /// A door opened during the standstill in progress.
    door_opened: bool,
    load_changed_until_s: f64,
    driving_since_reset_s: f64,
    context: VehicleContext,
}

impl ContextParams {
    /// Checks the parameters, naming the field, and builds the context stage for the default
    /// vehicle.
    pub fn build(self) -> Result<ContextEstimator, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the context stage for `vehicle`: the road-class
    /// gains are the mean of its two axles' (the chassis accelerometers of all four corners
    /// are averaged; the wheel-speed covariance pairs a front wheel with a rear one).
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<ContextEstimator, Error> {
        vehicle.check()?;
        Error::check_positive("road_window_s", self.road_window_s)?;
        Error::check_positive("slip_spread", self.slip_spread)?;
        Error::check_range("stop_s", self.stop_s, 0.0, 1e6)?;
        Error::check_range("load_changed_hold_s", self.load_changed_hold_s, 0.0, 1e6)?;
        let [front, rear] = [Axle::Front, Axle::Rear].map(|a| vehicle.corner(a));
        let [front_tyre, rear_tyre] = [Axle::Front, Axle::Rear].map(|a| vehicle.tyre(a));
        let road_gain = if front == rear {
            road_gain(&front)?
        } else {
            0.5 * (road_gain(&front)? + road_gain(&rear)?)
        };
        let wheel_gain = if front == rear && front_tyre == rear_tyre {
            wheel_gain(&front, &front_tyre)?
        } else {
            libm::sqrt(wheel_gain(&front, &front_tyre)? * wheel_gain(&rear, &rear_tyre)?)
        };
        Ok(ContextEstimator {
            params: self,
            nominal_rolling_radius_m: vehicle.nominal_rolling_radius_m(),
            wheelbase_m: vehicle.wheelbase_m,
            road_gain,
            wheel_gain,
            roughness: Roughness::new(),
            accel_mean: [0.0; 4],
            accel_sq: 0.0,
            speed_mean: 0.0,
            road_time_s: 0.0,
            last_time_s: f64::NAN,
            stopped_since_s: None,
            door_opened: false,
            load_changed_until_s: f64::NEG_INFINITY,
            driving_since_reset_s: 0.0,
            context: VehicleContext::default(),
        })
    }
}

impl ContextEstimator {
    /// The latest context.
    pub fn context(&self) -> &VehicleContext {
        &self.context
    }

    /// The road gain `C` (chassis-acceleration variance per unit `Gd(n0)` and speed), s^-3.
    pub fn road_gain(&self) -> f64 {
        self.road_gain
    }

    /// The wheel-speed road gain `C_w` (delayed front-rear covariance of the band-passed log
    /// wheel speed per unit `Gd(n0)` and speed), s/m^3.
    pub fn wheel_gain(&self) -> f64 {
        self.wheel_gain
    }

    /// The road's displacement PSD at `n0` from the wheel speeds, m^3 (NaN before enough
    /// driving).
    pub fn wheel_speed_road_psd_m3(&self) -> f64 {
        if self.roughness.time_s >= WHEEL_WINDOWS * self.params.road_window_s {
            self.roughness.cov / (self.roughness.speed * self.wheel_gain)
        } else {
            f64::NAN
        }
    }

    /// Starts counting the time since reset afresh.
    pub fn reset(&mut self) {
        self.driving_since_reset_s = 0.0;
    }

    /// Driving time since the last reset, s.
    pub fn driving_since_reset_s(&self) -> f64 {
        self.driving_since_reset_s
    }

    /// Sets the driving time since reset (from a snapshot).
    pub fn set_driving_since_reset_s(&mut self, seconds: f64) {
        self.driving_since_reset_s = if seconds.is_finite() {
            seconds.max(0.0)
        } else {
            0.0
        };
    }

    /// The estimator's running state, for snapshots.
    pub fn state(&self) -> [f64; CONTEXT_STATE_LEN] {
        [
            self.roughness.cov,
            self.roughness.speed,
            self.roughness.time_s,
            self.accel_mean[0],
            self.accel_mean[1],
            self.accel_mean[2],
            self.accel_mean[3],
            self.accel_sq,
            self.speed_mean,
            self.road_time_s,
            self.last_time_s,
            self.stopped_since_s.unwrap_or(f64::NAN),
            self.load_changed_until_s,
            self.driving_since_reset_s,
            f64::from(u8::from(self.door_opened)),
        ]
    }

    /// Restores [`state`](Self::state); non-finite running values start afresh.
    pub fn set_state(&mut self, state: [f64; CONTEXT_STATE_LEN]) {
        let [
            cov,
            wheel_speed,
            wheel_time,
            m0,
            m1,
            m2,
            m3,
            sq,
            speed,
            road,
            last,
            stopped,
            load,
            driving,
            door,
        ] = state;
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        self.roughness.interrupt();
        self.roughness.cov = finite(cov);
        self.roughness.speed = finite(wheel_speed);
        self.roughness.time_s = finite(wheel_time).max(0.0);
        self.accel_mean = [m0, m1, m2, m3].map(finite);
        self.accel_sq = finite(sq).max(0.0);
        self.speed_mean = finite(speed);
        self.road_time_s = finite(road).max(0.0);
        self.last_time_s = last;
        self.stopped_since_s = stopped.is_finite().then_some(stopped);
        self.load_changed_until_s = if load.is_nan() {
            f64::NEG_INFINITY
        } else {
            load
        };
        self.set_driving_since_reset_s(driving);
        self.door_opened = door == 1.0;
    }

    /// Estimates the context of `sample`.
    pub fn update(&mut self, sample: &VehicleSample<'_>) -> &VehicleContext {
        let t = sample.time_s;
        let dt = step_s(t, &mut self.last_time_s);
        let wheels = WheelSpeeds::read(sample, self.nominal_rolling_radius_m);
        let speed = sample
            .vehicle_speed_mps
            .finite()
            .unwrap_or(wheels.speed_mps)
            .max(0.0);
        let speed = if speed.is_finite() { speed } else { f64::NAN };
        let yaw = sample.yaw_rate_radps.finite();
        let accel_lat = sample
            .accel_lat_mps2
            .finite()
            .or(yaw.map(|r| r * speed))
            .unwrap_or(f64::NAN);
        let braking =
            sample.brake_active.get() == Some(true) || sample.abs_active.get() == Some(true);
        let straight = accel_lat.is_nan() || libm::fabs(accel_lat) < 1.0;
        let slipping = sample.abs_active.get() == Some(true)
            || sample.esc_active.get() == Some(true)
            || (straight && wheels.spread() > self.params.slip_spread);
        self.track_stops(sample, speed, dt);
        let road_class = self.road_class(sample, &wheels, speed, dt);
        self.context = VehicleContext {
            time_s: t,
            speed_mps: speed,
            steering_wheel_angle_rad: sample.steering_wheel_angle_rad.finite().unwrap_or(f64::NAN),
            accel_lat_mps2: accel_lat,
            accel_long_mps2: sample.accel_long_mps2.finite().unwrap_or(f64::NAN),
            braking,
            slipping,
            added_load_kg: f64::NAN,
            load_changed: t < self.load_changed_until_s,
            road_class,
            time_since_reset_s: self.driving_since_reset_s,
            available: sample.available_signals(),
        };
        &self.context
    }

    /// Stops and load changes: a standstill in which a door opened, or (without door
    /// signals) one of at least `stop_s`, flags a load change from moving off; driving time
    /// since reset.
    fn track_stops(&mut self, sample: &VehicleSample<'_>, speed: f64, dt: f64) {
        let t = sample.time_s;
        let moving = speed > 1.0;
        if speed.is_finite() && !moving {
            if t.is_finite() {
                self.stopped_since_s.get_or_insert(t);
            }
            if sample.door_open.get() == Some(true) {
                self.door_opened = true;
            }
        } else if moving {
            let doors_known = sample.door_open.is_valid();
            if let Some(since) = self.stopped_since_s.take()
                && (self.door_opened || (!doors_known && t - since >= self.params.stop_s))
            {
                self.load_changed_until_s = t + self.params.load_changed_hold_s;
            }
            self.door_opened = false;
            self.driving_since_reset_s += dt;
        }
    }

    /// The road class: from chassis acceleration where fitted, else from the wheel speeds.
    fn road_class(
        &mut self,
        sample: &VehicleSample<'_>,
        wheels: &WheelSpeeds,
        speed: f64,
        dt: f64,
    ) -> Option<RoadClass> {
        let p = self.params;
        // Each corner's variance about its own slow mean (sensor offset), averaged over the
        // corners that have the signal.
        let mut sq = 0.0;
        let mut n = 0u32;
        let k = (dt / p.road_window_s).min(1.0);
        let moving_on = speed > 5.0 && dt > 0.0;
        for (w, mean) in Wheel::ALL.into_iter().zip(self.accel_mean.iter_mut()) {
            if let Some(a) = sample.chassis_accel_mps2[w].finite() {
                if moving_on {
                    *mean += k * (a - *mean);
                }
                let d = a - *mean;
                sq += d * d;
                n += 1;
            }
        }
        if n > 0 && moving_on {
            self.accel_sq += k * (sq / f64::from(n) - self.accel_sq);
            self.speed_mean += k * (speed - self.speed_mean);
            self.road_time_s += dt;
        } else if n == 0 {
            self.road_time_s = 0.0;
        }
        if wheels.all_valid {
            self.roughness
                .update(sample.time_s, dt, wheels.radps, speed, self.wheelbase_m, &p);
        } else {
            self.roughness.interrupt();
        }
        if self.road_time_s >= p.road_window_s && self.speed_mean > 5.0 {
            RoadClass::from_psd_n0(self.accel_sq / (self.speed_mean * self.road_gain))
        } else if n == 0 && self.roughness.time_s >= WHEEL_WINDOWS * p.road_window_s {
            // A negative covariance (noise on a very smooth road) reads as class A.
            let gd = (self.roughness.cov / (self.roughness.speed * self.wheel_gain)).max(1e-9);
            RoadClass::from_psd_n0(gd)
        } else {
            None
        }
    }
}

/// The four wheel speeds of a tick.
struct WheelSpeeds {
    /// FL, FR, RL, RR, rad/s (NaN where not valid).
    radps: [f64; 4],
    all_valid: bool,
    /// Summed by axle, so that a left-right mirror of the wheels gives the same bits.
    sum: f64,
    /// The mean wheel speed at the nominal rolling radius, m/s (NaN unless all valid).
    speed_mps: f64,
}

impl WheelSpeeds {
    fn read(sample: &VehicleSample<'_>, rolling_radius_m: f64) -> Self {
        let mut radps = [f64::NAN; 4];
        let mut all_valid = true;
        for (slot, w) in radps.iter_mut().zip(Wheel::ALL) {
            match sample.wheel_speed_radps[w].finite() {
                Some(v) => *slot = v,
                None => all_valid = false,
            }
        }
        let [fl, fr, rl, rr] = radps;
        let sum = (fl + fr) + (rl + rr);
        let speed_mps = if all_valid {
            0.25 * sum * rolling_radius_m
        } else {
            f64::NAN
        };
        WheelSpeeds {
            radps,
            all_valid,
            sum,
            speed_mps,
        }
    }

    /// The relative spread of the four wheel speeds above 5 m/s, else 0.
    fn spread(&self) -> f64 {
        if self.all_valid && self.speed_mps > 5.0 {
            let (lo, hi) = self
                .radps
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                });
            (hi - lo) / (0.25 * self.sum)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use itpms_core::{PerWheel, Signal};

    /// The road gain agrees with an independent midpoint sum on a fine linear grid.
    #[test]
    fn road_gain_matches_a_brute_force_sum() {
        let corner = QuarterCarParams::default();
        let c = road_gain(&corner).unwrap();
        let tf = corner.check().unwrap().transfer_function();
        let [_, a1, a2, a3, a4] = tf.den;
        let [b1, b2, _, _] = tf.num_chassis_accel;
        let mut sum = 0.0;
        let df = 1e-3;
        let mut f = df / 2.0;
        while f < 1000.0 {
            let w = core::f64::consts::TAU * f;
            let num = (b2 * w * w).powi(2) + (b1 * w * w * w).powi(2);
            let den = (w.powi(4) - a2 * w * w + a4).powi(2) + (a3 * w - a1 * w.powi(3)).powi(2);
            sum += num / den / (f * f) * df;
            f += df;
        }
        let brute = 0.01 * sum;
        assert!((c / brute - 1.0).abs() < 1e-3, "{c} vs {brute}");
    }

    #[test]
    fn a_door_opened_in_a_short_stop_flags_a_load_change() {
        let mut ctx = ContextParams::default().build().unwrap();
        let sample = |t: f64, w: f64, door: Signal<bool>| VehicleSample {
            time_s: t,
            wheel_speed_radps: PerWheel::splat(Signal::Valid(w)),
            door_open: door,
            ..VehicleSample::default()
        };
        let mut t = 0.0;
        // A 10 s stop with the doors shut: no load change (the car has door switches).
        for (speed, door, n) in [(50.0, false, 100), (0.0, false, 1000), (50.0, false, 1)] {
            for _ in 0..n {
                t += 0.01;
                ctx.update(&sample(t, speed, Signal::Valid(door)));
            }
        }
        assert!(!ctx.context().load_changed);
        // A 10 s stop in which a door opens: a load change.
        for (speed, door, n) in [(0.0, true, 1000), (50.0, false, 1)] {
            for _ in 0..n {
                t += 0.01;
                ctx.update(&sample(t, speed, Signal::Valid(door)));
            }
        }
        assert!(ctx.context().load_changed);
    }

    #[test]
    fn stop_of_a_minute_flags_a_load_change() {
        let mut ctx = ContextParams::default().build().unwrap();
        let sample = |t: f64, w: f64| VehicleSample {
            time_s: t,
            wheel_speed_radps: PerWheel::splat(Signal::Valid(w)),
            ..VehicleSample::default()
        };
        let mut t = 0.0;
        for _ in 0..100 {
            t += 0.01;
            assert!(!ctx.update(&sample(t, 50.0)).load_changed);
        }
        for _ in 0..7000 {
            t += 0.01;
            ctx.update(&sample(t, 0.0));
        }
        t += 0.01;
        let c = ctx.update(&sample(t, 50.0));
        assert!(c.load_changed);
        // The default vehicle's ECU radius: r0 less a third of the deflation under a quarter
        // of the curb weight.
        let radius = 0.316 - 1580.0 / 4.0 * itpms_core::model::STANDARD_GRAVITY_MPS2 / 3.0 / 2e5;
        assert!((c.speed_mps - 50.0 * radius).abs() < 1e-9);
        assert!((ctx.driving_since_reset_s() - 1.0).abs() < 0.02);
    }
}
