//! Reading and checking the wheel-speed inputs of one tick, and the block statistics the
//! wheel-speed detectors share.

use serde::{Deserialize, Serialize};

use crate::geometry::VehicleGeometry;
use crate::{
    ContextQuantity, Error, OperatingZone, PerWheel, Signal, SignalId, SignalSet, Trapezoid,
    Unavailable, VehicleSample, Wheel,
};

/// The checked wheel-speed inputs of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelInputs {
    /// Wheel angular speeds, rad/s.
    pub omega_radps: PerWheel<f64>,
    /// Vehicle speed from the reference (non-driven) wheels at the nominal radius, m/s.
    pub speed_mps: f64,
    /// Yaw rate used for the cornering compensation, rad/s.
    pub yaw_radps: f64,
    /// Ground-speed factors of the wheels (1 on a straight).
    pub path_factors: PerWheel<f64>,
}

impl WheelInputs {
    /// Reads the wheel speeds and the yaw rate (sensor or steering angle), or says why it
    /// cannot: a missing or invalid wheel speed, a standstill or crawl below
    /// `min_speed_mps`, no yaw or steering signal.
    pub fn read(
        sample: &VehicleSample<'_>,
        geometry: &VehicleGeometry,
        min_speed_mps: f64,
    ) -> Result<Self, Unavailable> {
        Self::read_without_yaw_offset(sample, geometry, min_speed_mps, 0.0)
    }

    /// As [`read`](Self::read), with `offset_radps` (a yaw-rate sensor's offset,
    /// [`YawOffset`]) taken off the yaw rate where it comes from the sensor, and the cornering
    /// kinematics with it (a yaw rate from the steering angle has its own offset, which no
    /// standstill shows).
    ///
    /// [`YawOffset`]: crate::inputs::YawOffset
    pub fn read_without_yaw_offset(
        sample: &VehicleSample<'_>,
        geometry: &VehicleGeometry,
        min_speed_mps: f64,
        offset_radps: f64,
    ) -> Result<Self, Unavailable> {
        let mut omega = PerWheel::splat(0.0);
        for w in Wheel::ALL {
            omega[w] = match sample.wheel_speed_radps[w] {
                Signal::Absent => return Err(Unavailable::MissingSignal(SignalId::WheelSpeed)),
                Signal::Invalid => return Err(Unavailable::InvalidSignal(SignalId::WheelSpeed)),
                Signal::Valid(v) if v.is_finite() && v >= 0.0 => v,
                Signal::Valid(_) => return Err(Unavailable::InvalidSignal(SignalId::WheelSpeed)),
            };
        }
        let [a, b] = geometry.reference_wheels();
        let speed = 0.5 * (omega[a] + omega[b]) * geometry.nominal_rolling_radius_m;
        if speed.is_nan() || speed < min_speed_mps || Wheel::ALL.iter().any(|&w| omega[w] <= 0.0) {
            return Err(Unavailable::OutsideConditions);
        }
        let mut yaw = geometry
            .yaw_rate(sample, speed)
            .ok_or(Unavailable::MissingSignal(SignalId::YawRate))?;
        if sample.yaw_rate_radps.finite().is_some() {
            yaw -= offset_radps;
        }
        Ok(WheelInputs {
            omega_radps: omega,
            speed_mps: speed,
            yaw_radps: yaw,
            path_factors: geometry.path_factors(yaw, speed),
        })
    }

    /// Wheel speeds with the cornering geometry divided out.
    pub fn compensated(&self) -> PerWheel<f64> {
        self.omega_radps.zip(self.path_factors).map(|(w, f)| w / f)
    }
}

/// Running mean and variance (Welford).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Welford {
    /// Samples seen.
    pub n: u64,
    /// Mean.
    pub mean: f64,
    m2: f64,
}

impl Welford {
    /// Adds a sample (non-finite samples are ignored).
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            return;
        }
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    /// Sample variance (0 with fewer than two samples).
    pub fn variance(&self) -> f64 {
        if self.n < 2 {
            0.0
        } else {
            self.m2 / (self.n - 1) as f64
        }
    }

    /// The state as three numbers (for snapshots).
    pub fn to_parts(&self) -> [f64; 3] {
        [self.n as f64, self.mean, self.m2]
    }

    /// Rebuilds from [`to_parts`](Self::to_parts).
    pub fn from_parts([n, mean, m2]: [f64; 3]) -> Self {
        Welford {
            n: if n.is_finite() && n >= 0.0 {
                n as u64
            } else {
                0
            },
            mean,
            m2,
        }
    }
}

/// The running variance of a series from the differences of consecutive values (half their
/// mean square, forgetting with a gain per value): the spread of a detector's estimates as
/// the road and the speed change after learning. A step in the series moves one
/// difference, not the variance, as a fault would.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scatter {
    variance: f64,
    last: f64,
}

impl Default for Scatter {
    fn default() -> Self {
        Scatter {
            variance: f64::NAN,
            last: f64::NAN,
        }
    }
}

impl Scatter {
    /// Adds `x`: the variance starts at `start_variance` and moves by `gain` (in (0, 1]) of
    /// each new half squared difference; returns it.
    pub fn add(&mut self, x: f64, start_variance: f64, gain: f64) -> f64 {
        let last = core::mem::replace(&mut self.last, x);
        if !self.variance.is_finite() {
            self.variance = start_variance;
        }
        if last.is_finite() && x.is_finite() {
            let d = x - last;
            self.variance += gain.clamp(0.0, 1.0) * (0.5 * d * d - self.variance);
        }
        self.variance
    }

    /// Forgets the last value (the next is not compared with it: after a gap).
    pub fn interrupt(&mut self) {
        self.last = f64::NAN;
    }

    /// The state as two numbers (for snapshots): the variance (NaN before the first value)
    /// and the last value.
    pub fn to_parts(&self) -> [f64; 2] {
        [self.variance, self.last]
    }

    /// Rebuilds from [`to_parts`](Self::to_parts); a variance that is not one starts afresh.
    pub fn from_parts([variance, last]: [f64; 2]) -> Self {
        Scatter {
            variance: if variance >= 0.0 { variance } else { f64::NAN },
            last,
        }
    }
}

/// Accumulates valid ticks into blocks of a given length of valid driving.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BlockTimer {
    /// Valid driving time in the current block, s.
    pub elapsed_s: f64,
    /// Ticks in the current block.
    pub n: u64,
    last_s: f64,
    has_last: bool,
}

impl BlockTimer {
    /// Counts a valid tick at `time_s`; returns the valid time since the previous valid
    /// tick (0 for the first, or after more than 0.5 s).
    pub fn tick(&mut self, time_s: f64) -> f64 {
        let dt = if self.has_last {
            time_s - self.last_s
        } else {
            0.0
        };
        let dt = if (0.0..=0.5).contains(&dt) { dt } else { 0.0 };
        self.last_s = time_s;
        self.has_last = true;
        self.elapsed_s += dt;
        self.n += 1;
        dt
    }

    /// Whether the block is complete.
    pub fn full(&self, block_s: f64) -> bool {
        self.elapsed_s >= block_s && self.n >= 2
    }

    /// Starts a new block.
    pub fn restart(&mut self) {
        self.elapsed_s = 0.0;
        self.n = 0;
    }

    /// Forgets the last tick (after a gap).
    pub fn forget(&mut self) {
        *self = BlockTimer::default();
    }

    /// The state as three numbers (for snapshots): the block's valid time, its ticks and
    /// the last tick's time (NaN when there is none).
    pub fn to_parts(&self) -> [f64; 3] {
        let last = if self.has_last { self.last_s } else { f64::NAN };
        [self.elapsed_s, self.n as f64, last]
    }

    /// Rebuilds from [`to_parts`](Self::to_parts); a time or count that is not one starts
    /// the block afresh.
    pub fn from_parts([elapsed_s, n, last_s]: [f64; 3]) -> Self {
        if !(elapsed_s.is_finite() && elapsed_s >= 0.0 && n.is_finite() && n >= 0.0) {
            return BlockTimer::default();
        }
        BlockTimer {
            elapsed_s,
            n: n as u64,
            last_s: if last_s.is_finite() { last_s } else { 0.0 },
            has_last: last_s.is_finite(),
        }
    }
}

/// The zone of the wheel-speed detectors: above `min_speed_mps`, moderate longitudinal and
/// lateral acceleration (soft edges 30 % wide), no braking, no slip control.
pub fn steady_driving_zone(
    min_speed_mps: f64,
    max_accel_long_mps2: f64,
    max_accel_lat_mps2: f64,
    required: SignalSet,
) -> Result<OperatingZone, Error> {
    Ok(OperatingZone::new()
        .with_range(
            ContextQuantity::SpeedMps,
            Trapezoid::at_least(min_speed_mps * 0.8, min_speed_mps)?,
        )
        .with_range(
            ContextQuantity::AccelLongMps2,
            Trapezoid::at_most(max_accel_long_mps2, max_accel_long_mps2 * 1.3)?,
        )
        .with_range(
            ContextQuantity::AccelLatMps2,
            Trapezoid::at_most(max_accel_lat_mps2, max_accel_lat_mps2 * 1.3)?,
        )
        .requiring(required)
        .with_braking_factor(0.0)
        .with_slipping_factor(0.0))
}

/// The driving the wheel-speed detectors use (their own tuning; the road load that turns the
/// longitudinal acceleration into the tractive acceleration is the car's,
/// [`RoadLoad`](crate::RoadLoad)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrivingLimits {
    /// Lowest speed used, m/s.
    pub min_speed_mps: f64,
    /// Largest |longitudinal acceleration| used, m/s^2.
    pub max_accel_long_mps2: f64,
    /// Largest |lateral acceleration| used, m/s^2.
    pub max_accel_lat_mps2: f64,
    /// Largest |tractive acceleration x lateral acceleration| used, (m/s^2)^2: traction in a
    /// turn makes the driven axle's wheels slip unequally and non-linearly.
    pub max_combined_mps2_sq: f64,
}

impl Default for DrivingLimits {
    /// Above 30 km/h, up to 1.5 m/s^2 along and 3 m/s^2 across.
    fn default() -> Self {
        DrivingLimits {
            min_speed_mps: 30.0 / 3.6,
            max_accel_long_mps2: 1.5,
            max_accel_lat_mps2: 3.0,
            max_combined_mps2_sq: 0.6,
        }
    }
}

impl DrivingLimits {
    /// Checks every value, naming the field (as `limits.FIELD`) in the error.
    pub fn check(&self) -> Result<(), Error> {
        Error::check_positive("limits.min_speed_mps", self.min_speed_mps)?;
        Error::check_positive("limits.max_accel_long_mps2", self.max_accel_long_mps2)?;
        Error::check_positive("limits.max_accel_lat_mps2", self.max_accel_lat_mps2)?;
        Error::check_positive("limits.max_combined_mps2_sq", self.max_combined_mps2_sq)?;
        Ok(())
    }

    /// Whether accelerations `a_x`, `a_y` and tractive acceleration `a_t` are within the
    /// limits.
    pub fn admits(&self, accel_long_mps2: f64, accel_lat_mps2: f64, tractive_mps2: f64) -> bool {
        libm::fabs(accel_long_mps2) <= self.max_accel_long_mps2
            && libm::fabs(accel_lat_mps2) <= self.max_accel_lat_mps2
            && libm::fabs(tractive_mps2 * accel_lat_mps2) <= self.max_combined_mps2_sq
    }

    /// The operating zone of these limits (see [`steady_driving_zone`]).
    pub fn zone(&self, required: SignalSet) -> Result<OperatingZone, Error> {
        steady_driving_zone(
            self.min_speed_mps,
            self.max_accel_long_mps2,
            self.max_accel_lat_mps2,
            required,
        )
    }
}

/// The longitudinal acceleration of the sample, or why it cannot be used.
pub fn read_accel_long(sample: &VehicleSample<'_>) -> Result<f64, Unavailable> {
    sample
        .accel_long_mps2
        .finite()
        .ok_or(if sample.accel_long_mps2.is_present() {
            Unavailable::InvalidSignal(SignalId::AccelLong)
        } else {
            Unavailable::MissingSignal(SignalId::AccelLong)
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scatter_of_white_noise_is_its_variance_and_a_step_moves_it_once() {
        // Values alternating +-a: each difference is 2a, half its square 2a^2; i.i.d.
        // values of variance s^2 give differences of variance 2 s^2, half of it s^2.
        let mut s = Scatter::default();
        assert_eq!(s.add(1.0, 0.5, 0.1), 0.5);
        for i in 0..400 {
            let x = if i % 2 == 0 { -1.0 } else { 1.0 };
            s.add(x, 0.5, 0.1);
        }
        assert!((s.to_parts()[0] - 2.0).abs() < 1e-9);
        // A constant series after a step: one difference, then the variance decays.
        let mut s = Scatter::default();
        s.add(0.0, 0.0, 0.1);
        assert_eq!(s.add(0.0, 0.0, 0.1), 0.0);
        let after_step = s.add(10.0, 0.0, 0.1);
        assert!((after_step - 0.1 * 50.0).abs() < 1e-12);
        assert!(s.add(10.0, 0.0, 0.1) < after_step);
        // After an interruption the next value is not compared.
        s.interrupt();
        let v = s.to_parts()[0];
        assert_eq!(s.add(-100.0, 0.0, 0.1), v);
        assert_eq!(Scatter::from_parts(s.to_parts()), s);
        assert!(Scatter::from_parts([f64::NAN, 1.0]).to_parts()[0].is_nan());
    }
}
