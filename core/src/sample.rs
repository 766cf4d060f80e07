//! [`VehicleSample`]: what the vehicle bus delivers in one tick.

use serde::{Deserialize, Serialize};

use crate::signal::{Signal, SignalId, SignalSet};
use crate::wheel::PerWheel;

/// A block of equally spaced high-rate samples delivered with one tick (for example the ABS
/// ECU's 1-2 kHz wheel speed, or 500 Hz chassis acceleration).
///
/// The values are borrowed from the caller's buffer, so passing a block costs no allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block<'a> {
    /// Time of `values[0]`, s, on the same clock as [`VehicleSample::time_s`].
    pub start_time_s: f64,
    /// Spacing of the values, s.
    pub sample_period_s: f64,
    /// The samples, oldest first, in the SI unit of the signal (rad/s, m/s^2).
    pub values: &'a [f64],
}

impl Block<'_> {
    /// Whether the block is usable: finite times, positive period, at least one value.
    pub fn is_well_formed(&self) -> bool {
        self.start_time_s.is_finite()
            && self.sample_period_s.is_finite()
            && self.sample_period_s > 0.0
            && !self.values.is_empty()
    }

    /// Whether `other` has as many samples, the same period and starts at the same sample:
    /// the two can be read sample by sample together.
    pub fn aligned_with(&self, other: &Block<'_>) -> bool {
        self.values.len() == other.values.len()
            && libm::fabs(self.sample_period_s / other.sample_period_s - 1.0) < 1e-9
            && libm::fabs(self.start_time_s - other.start_time_s) < 0.5 * self.sample_period_s
    }
}

/// The edge times of a toothed wheel-speed sensor for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToothTimes<'a> {
    /// Number of teeth on the encoder ring (typically 48).
    pub teeth_per_revolution: u16,
    /// Times of successive tooth edges, s, oldest first.
    pub edge_times_s: &'a [f64],
}

/// The selected gear.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Gear {
    /// Park.
    Park,
    /// Reverse.
    Reverse,
    /// Neutral.
    Neutral,
    /// A forward gear (1 = first; automatic transmissions in drive report their current gear).
    Forward(u8),
}

impl Gear {
    /// The gear as buses and files carry it: -2 park, -1 reverse, 0 neutral, 1.. forward.
    ///
    /// ```
    /// use itpms_core::Gear;
    /// assert_eq!(Gear::Forward(3).number(), 3);
    /// assert_eq!(Gear::from_number(Gear::Park.number() as f64), Some(Gear::Park));
    /// assert_eq!(Gear::from_number(f64::NAN), None);
    /// ```
    pub const fn number(self) -> i32 {
        match self {
            Gear::Park => -2,
            Gear::Reverse => -1,
            Gear::Neutral => 0,
            Gear::Forward(n) => n as i32,
        }
    }

    /// The gear of a [`Gear::number`] (rounded); `None` for one that is no gear (not
    /// finite, below -2, above 20).
    pub fn from_number(x: f64) -> Option<Gear> {
        if !x.is_finite() {
            return None;
        }
        match libm::round(x) as i64 {
            -2 => Some(Gear::Park),
            -1 => Some(Gear::Reverse),
            0 => Some(Gear::Neutral),
            n @ 1..=20 => Some(Gear::Forward(n as u8)),
            _ => None,
        }
    }
}

/// One tick of vehicle data: the four wheel speeds and every optional signal with its
/// validity. Units are SI; the timestamp is seconds on a monotonic clock of the caller.
///
/// Only `time_s` and the wheel speeds are expected on every car; everything else is
/// [`Signal::Absent`] unless the vehicle fits it.
///
/// ```
/// use itpms_core::{PerWheel, Signal, SignalId, VehicleSample};
/// let sample = VehicleSample {
///     time_s: 12.5,
///     wheel_speed_radps: PerWheel::splat(Signal::Valid(70.0)),
///     yaw_rate_radps: Signal::Valid(0.01),
///     ..VehicleSample::default()
/// };
/// let have = sample.available_signals();
/// assert!(have.contains(SignalId::WheelSpeed) && have.contains(SignalId::YawRate));
/// assert!(!have.contains(SignalId::GpsSpeed));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VehicleSample<'a> {
    /// Time of the tick, s.
    pub time_s: f64,
    /// Wheel angular speeds from the ABS sensors, rad/s.
    pub wheel_speed_radps: PerWheel<Signal<f64>>,
    /// Steering-wheel angle, rad, positive to the left.
    pub steering_wheel_angle_rad: Signal<f64>,
    /// Yaw rate, rad/s, positive to the left (counter-clockwise seen from above).
    pub yaw_rate_radps: Signal<f64>,
    /// Lateral acceleration, m/s^2, positive to the left.
    pub accel_lat_mps2: Signal<f64>,
    /// Longitudinal acceleration, m/s^2, positive forwards.
    pub accel_long_mps2: Signal<f64>,
    /// Vehicle reference speed from the ESC, m/s.
    pub vehicle_speed_mps: Signal<f64>,
    /// Whether the brake is applied.
    pub brake_active: Signal<bool>,
    /// Whether the ABS is intervening.
    pub abs_active: Signal<bool>,
    /// Whether stability or traction control is intervening.
    pub esc_active: Signal<bool>,
    /// Selected gear.
    pub gear: Signal<Gear>,
    /// Whether a door or the tailgate is open (people and luggage get in and out).
    pub door_open: Signal<bool>,
    /// GPS ground speed, m/s.
    pub gps_speed_mps: Signal<f64>,
    /// Ambient air temperature, K.
    pub ambient_temperature_k: Signal<f64>,
    /// Chassis (body) vertical acceleration above each corner, m/s^2, positive up.
    pub chassis_accel_mps2: PerWheel<Signal<f64>>,
    /// Suspension deflection at each corner (body minus wheel position), m.
    pub suspension_deflection_m: PerWheel<Signal<f64>>,
    /// Road input: the road height under each wheel, m, where a road-preview sensor or a
    /// test rig provides it.
    pub road_input_m: PerWheel<Signal<f64>>,
    /// Each wheel's rotation counted by its ABS pulse counter since the counting began
    /// (unwrapped; one tooth's resolution, none of the speed signal's quantisation), rad,
    /// where the bus carries the counters (VW's `ESP_Wegimpuls_*`). Invalid on the tick
    /// after frames were lost for longer than the counter can be unwrapped over; the count
    /// then goes on from where it is, so differences must not span an invalid tick.
    pub wheel_angle_rad: PerWheel<Signal<f64>>,
    /// High-rate wheel-speed blocks, rad/s.
    pub wheel_speed_high_rate: PerWheel<Option<Block<'a>>>,
    /// Tooth-edge times of the wheel-speed sensors.
    pub tooth_times: PerWheel<Option<ToothTimes<'a>>>,
    /// High-rate chassis vertical acceleration blocks, m/s^2.
    pub chassis_accel_high_rate: PerWheel<Option<Block<'a>>>,
    /// High-rate road-input blocks (road height under each wheel), m.
    pub road_input_high_rate: PerWheel<Option<Block<'a>>>,
    /// High-rate suspension-deflection (ride-height) blocks, body minus wheel position, m:
    /// what the ride-height sensors of cars with adaptive dampers or air suspension give,
    /// each with its linkage's offset.
    pub suspension_deflection_high_rate: PerWheel<Option<Block<'a>>>,
    /// High-rate body vertical acceleration at the rear centre, m/s^2, positive up, on cars
    /// with three body accelerometers (front left, front right, rear centre): their rear
    /// corners' [`chassis_accel_high_rate`](Self::chassis_accel_high_rate) are absent.
    pub chassis_accel_rear_centre_high_rate: Option<Block<'a>>,
}

fn all_finite(signals: &PerWheel<Signal<f64>>) -> bool {
    signals.iter().all(|(_, s)| s.finite().is_some())
}

impl VehicleSample<'_> {
    /// The signals that are valid (and finite) in this tick. A per-wheel signal counts only
    /// when all four corners are valid; a block signal when all four blocks are well formed.
    pub fn available_signals(&self) -> SignalSet {
        let mut set = SignalSet::EMPTY;
        let mut add = |ok: bool, id: SignalId| {
            if ok {
                set = set.with(id);
            }
        };
        add(all_finite(&self.wheel_speed_radps), SignalId::WheelSpeed);
        add(
            self.steering_wheel_angle_rad.finite().is_some(),
            SignalId::SteeringWheelAngle,
        );
        add(self.yaw_rate_radps.finite().is_some(), SignalId::YawRate);
        add(self.accel_lat_mps2.finite().is_some(), SignalId::AccelLat);
        add(self.accel_long_mps2.finite().is_some(), SignalId::AccelLong);
        add(
            self.vehicle_speed_mps.finite().is_some(),
            SignalId::VehicleSpeed,
        );
        add(self.brake_active.is_valid(), SignalId::Brake);
        add(
            self.abs_active.is_valid() || self.esc_active.is_valid(),
            SignalId::SlipControl,
        );
        add(self.gear.is_valid(), SignalId::Gear);
        add(self.door_open.is_valid(), SignalId::Door);
        add(self.gps_speed_mps.finite().is_some(), SignalId::GpsSpeed);
        add(
            self.ambient_temperature_k.finite().is_some(),
            SignalId::AmbientTemperature,
        );
        add(all_finite(&self.chassis_accel_mps2), SignalId::ChassisAccel);
        add(
            all_finite(&self.suspension_deflection_m),
            SignalId::SuspensionDeflection,
        );
        add(all_finite(&self.road_input_m), SignalId::RoadInput);
        add(all_finite(&self.wheel_angle_rad), SignalId::WheelAngle);
        add(
            self.wheel_speed_high_rate
                .iter()
                .all(|(_, b)| b.is_some_and(|b| b.is_well_formed())),
            SignalId::HighRateWheelSpeed,
        );
        add(
            self.tooth_times
                .iter()
                .all(|(_, t)| t.is_some_and(|t| t.teeth_per_revolution > 0)),
            SignalId::ToothTimes,
        );
        add(
            self.chassis_accel_high_rate
                .iter()
                .all(|(_, b)| b.is_some_and(|b| b.is_well_formed())),
            SignalId::HighRateChassisAccel,
        );
        add(
            self.road_input_high_rate
                .iter()
                .all(|(_, b)| b.is_some_and(|b| b.is_well_formed())),
            SignalId::HighRateRoadInput,
        );
        add(
            self.suspension_deflection_high_rate
                .iter()
                .all(|(_, b)| b.is_some_and(|b| b.is_well_formed())),
            SignalId::HighRateSuspensionDeflection,
        );
        add(
            self.chassis_accel_rear_centre_high_rate
                .is_some_and(|b| b.is_well_formed()),
            SignalId::HighRateRearCentreAccel,
        );
        set
    }

    /// The vehicle's speed, m/s: the bus's reference speed, else the mean of the four wheel
    /// speeds times `rolling_radius_m` (NaN if a wheel speed is not valid either).
    ///
    /// ```
    /// use itpms_core::{PerWheel, Signal, VehicleSample};
    /// let mut s = VehicleSample {
    ///     wheel_speed_radps: PerWheel::splat(Signal::Valid(50.0)),
    ///     ..VehicleSample::default()
    /// };
    /// assert!((s.speed_mps(0.3) - 15.0).abs() < 1e-12);
    /// s.vehicle_speed_mps = Signal::Valid(14.0);
    /// assert_eq!(s.speed_mps(0.3), 14.0);
    /// ```
    pub fn speed_mps(&self, rolling_radius_m: f64) -> f64 {
        if let Some(v) = self.vehicle_speed_mps.finite() {
            return v;
        }
        let mut sum = 0.0;
        for (_, s) in self.wheel_speed_radps.iter() {
            match s.finite() {
                Some(w) => sum += w,
                None => return f64::NAN,
            }
        }
        0.25 * sum * rolling_radius_m
    }

    /// Whether the brake, ABS or ESC reports activity this tick.
    pub fn braking_or_slip_control(&self) -> bool {
        [self.brake_active, self.abs_active, self.esc_active]
            .into_iter()
            .any(|s| s.get() == Some(true))
    }

    /// The same tick seen in a left-right mirror: per-wheel signals swap sides and the
    /// signed lateral quantities (steering, yaw rate, lateral acceleration) change sign.
    pub fn mirrored_left_right(&self) -> Self {
        let neg = |s: Signal<f64>| match s {
            Signal::Valid(v) => Signal::Valid(-v),
            other => other,
        };
        VehicleSample {
            wheel_speed_radps: self.wheel_speed_radps.mirrored_left_right(),
            steering_wheel_angle_rad: neg(self.steering_wheel_angle_rad),
            yaw_rate_radps: neg(self.yaw_rate_radps),
            accel_lat_mps2: neg(self.accel_lat_mps2),
            chassis_accel_mps2: self.chassis_accel_mps2.mirrored_left_right(),
            suspension_deflection_m: self.suspension_deflection_m.mirrored_left_right(),
            road_input_m: self.road_input_m.mirrored_left_right(),
            wheel_speed_high_rate: self.wheel_speed_high_rate.mirrored_left_right(),
            tooth_times: self.tooth_times.mirrored_left_right(),
            chassis_accel_high_rate: self.chassis_accel_high_rate.mirrored_left_right(),
            road_input_high_rate: self.road_input_high_rate.mirrored_left_right(),
            suspension_deflection_high_rate: self
                .suspension_deflection_high_rate
                .mirrored_left_right(),
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_wheel_speed_makes_signal_unavailable() {
        let mut s = VehicleSample {
            wheel_speed_radps: PerWheel::splat(Signal::Valid(50.0)),
            ..VehicleSample::default()
        };
        assert!(s.available_signals().contains(SignalId::WheelSpeed));
        s.wheel_speed_radps.rl = Signal::Valid(f64::NAN);
        assert!(!s.available_signals().contains(SignalId::WheelSpeed));
    }

    #[test]
    fn blocks_need_all_four_well_formed() {
        let data = [1.0, 2.0];
        let good = Block {
            start_time_s: 0.0,
            sample_period_s: 0.001,
            values: &data,
        };
        let mut s = VehicleSample {
            wheel_speed_high_rate: PerWheel::splat(Some(good)),
            ..VehicleSample::default()
        };
        assert!(s.available_signals().contains(SignalId::HighRateWheelSpeed));
        s.wheel_speed_high_rate.fr = Some(Block {
            sample_period_s: 0.0,
            ..good
        });
        assert!(!s.available_signals().contains(SignalId::HighRateWheelSpeed));
    }

    #[test]
    fn mirroring_is_an_involution_and_flips_lateral_signs() {
        let s = VehicleSample {
            wheel_speed_radps: PerWheel::new(1.0, 2.0, 3.0, 4.0).map(Signal::Valid),
            yaw_rate_radps: Signal::Valid(0.2),
            ..VehicleSample::default()
        };
        let m = s.mirrored_left_right();
        assert_eq!(m.yaw_rate_radps, Signal::Valid(-0.2));
        assert_eq!(m.wheel_speed_radps.fl, Signal::Valid(2.0));
        assert_eq!(m.mirrored_left_right(), s);
    }
}
