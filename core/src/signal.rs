//! Optional vehicle signals with validity, their identifiers and sets of them.

use core::fmt;

use serde::{Deserialize, Serialize};

/// One optional bus signal as an ECU sees it: not fitted, fitted but flagged invalid
/// (qualifier bit, timeout, plausibility failure), or valid with a value.
///
/// ```
/// use itpms_core::Signal;
/// assert_eq!(Signal::checked(1.5).finite(), Some(1.5));
/// assert_eq!(Signal::checked(f64::NAN), Signal::Invalid);
/// assert_eq!(Signal::<f64>::Absent.finite(), None);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Signal<T> {
    /// The vehicle does not provide this signal.
    #[default]
    Absent,
    /// The signal exists but its value must not be used this tick.
    Invalid,
    /// A valid value.
    Valid(T),
}

impl<T: Copy> Signal<T> {
    /// The value if the signal is valid.
    pub fn get(self) -> Option<T> {
        match self {
            Signal::Valid(v) => Some(v),
            _ => None,
        }
    }

    /// Whether the signal carries a valid value.
    pub fn is_valid(self) -> bool {
        matches!(self, Signal::Valid(_))
    }

    /// Whether the vehicle provides the signal at all (valid or not).
    pub fn is_present(self) -> bool {
        !matches!(self, Signal::Absent)
    }

    /// The signal with `f` applied to a valid value; absent and invalid stay so.
    ///
    /// ```
    /// use itpms_core::Signal;
    /// assert_eq!(Signal::Valid(1.0).map(|v| v != 0.0), Signal::Valid(true));
    /// assert_eq!(Signal::<f64>::Invalid.map(|v| v != 0.0), Signal::Invalid);
    /// ```
    pub fn map<U>(self, f: impl FnOnce(T) -> U) -> Signal<U> {
        match self {
            Signal::Absent => Signal::Absent,
            Signal::Invalid => Signal::Invalid,
            Signal::Valid(v) => Signal::Valid(f(v)),
        }
    }

    /// The signal with `f` applied to a valid value; `None` makes it invalid.
    pub fn and_then<U>(self, f: impl FnOnce(T) -> Option<U>) -> Signal<U> {
        match self {
            Signal::Absent => Signal::Absent,
            Signal::Invalid => Signal::Invalid,
            Signal::Valid(v) => f(v).map_or(Signal::Invalid, Signal::Valid),
        }
    }
}

impl Signal<f64> {
    /// `Valid(value)` if `value` is finite, `Invalid` otherwise.
    pub fn checked(value: f64) -> Self {
        if value.is_finite() {
            Signal::Valid(value)
        } else {
            Signal::Invalid
        }
    }

    /// The value if it is valid and finite: the only accessor a detector should use.
    pub fn finite(self) -> Option<f64> {
        match self {
            Signal::Valid(v) if v.is_finite() => Some(v),
            _ => None,
        }
    }
}

/// Identifies a signal of [`VehicleSample`](crate::VehicleSample), for operating zones and
/// for "unavailable" reasons.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum SignalId {
    /// The four ABS wheel angular speeds.
    WheelSpeed,
    /// Steering-wheel angle.
    SteeringWheelAngle,
    /// Yaw rate.
    YawRate,
    /// Lateral acceleration.
    AccelLat,
    /// Longitudinal acceleration.
    AccelLong,
    /// Vehicle reference speed from the ESC.
    VehicleSpeed,
    /// Brake pedal / brake pressure activity.
    Brake,
    /// ABS, traction or stability control intervention.
    SlipControl,
    /// Gear.
    Gear,
    /// GPS ground speed.
    GpsSpeed,
    /// Ambient temperature.
    AmbientTemperature,
    /// Per-corner chassis vertical acceleration.
    ChassisAccel,
    /// Per-corner suspension deflection (ride height).
    SuspensionDeflection,
    /// Road input: road height under each wheel, from a road-preview sensor or a test rig.
    RoadInput,
    /// High-rate wheel-speed blocks.
    HighRateWheelSpeed,
    /// Wheel-speed tooth-time blocks.
    ToothTimes,
    /// High-rate chassis-acceleration blocks.
    HighRateChassisAccel,
    /// Door and tailgate switches.
    Door,
    /// High-rate road-input blocks (road-preview sensor or test rig).
    HighRateRoadInput,
    /// The wheels' rotation counted by their ABS pulse counters.
    WheelAngle,
    /// High-rate suspension-deflection (ride-height) blocks.
    HighRateSuspensionDeflection,
    /// High-rate body vertical acceleration at the rear centre (cars with three body
    /// accelerometers: front left, front right, rear centre).
    HighRateRearCentreAccel,
}

impl SignalId {
    /// Every signal identifier.
    pub const ALL: [SignalId; 22] = [
        SignalId::WheelSpeed,
        SignalId::SteeringWheelAngle,
        SignalId::YawRate,
        SignalId::AccelLat,
        SignalId::AccelLong,
        SignalId::VehicleSpeed,
        SignalId::Brake,
        SignalId::SlipControl,
        SignalId::Gear,
        SignalId::GpsSpeed,
        SignalId::AmbientTemperature,
        SignalId::ChassisAccel,
        SignalId::SuspensionDeflection,
        SignalId::RoadInput,
        SignalId::HighRateWheelSpeed,
        SignalId::ToothTimes,
        SignalId::HighRateChassisAccel,
        SignalId::Door,
        SignalId::HighRateRoadInput,
        SignalId::WheelAngle,
        SignalId::HighRateSuspensionDeflection,
        SignalId::HighRateRearCentreAccel,
    ];

    /// The snake-case name used in files and messages.
    pub const fn name(self) -> &'static str {
        match self {
            SignalId::WheelSpeed => "wheel_speed",
            SignalId::SteeringWheelAngle => "steering_wheel_angle",
            SignalId::YawRate => "yaw_rate",
            SignalId::AccelLat => "accel_lat",
            SignalId::AccelLong => "accel_long",
            SignalId::VehicleSpeed => "vehicle_speed",
            SignalId::Brake => "brake",
            SignalId::SlipControl => "slip_control",
            SignalId::Gear => "gear",
            SignalId::GpsSpeed => "gps_speed",
            SignalId::AmbientTemperature => "ambient_temperature",
            SignalId::ChassisAccel => "chassis_accel",
            SignalId::SuspensionDeflection => "suspension_deflection",
            SignalId::RoadInput => "road_input",
            SignalId::HighRateWheelSpeed => "high_rate_wheel_speed",
            SignalId::ToothTimes => "tooth_times",
            SignalId::HighRateChassisAccel => "high_rate_chassis_accel",
            SignalId::Door => "door",
            SignalId::HighRateRoadInput => "high_rate_road_input",
            SignalId::WheelAngle => "wheel_angle",
            SignalId::HighRateSuspensionDeflection => "high_rate_suspension_deflection",
            SignalId::HighRateRearCentreAccel => "high_rate_rear_centre_accel",
        }
    }
}

impl fmt::Display for SignalId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of [`SignalId`]s (a bit mask).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct SignalSet(u32);

impl SignalSet {
    /// No signal.
    pub const EMPTY: SignalSet = SignalSet(0);

    /// The set of the given signals.
    pub const fn of(signals: &[SignalId]) -> Self {
        let mut bits = 0u32;
        let mut rest = signals;
        while let [first, tail @ ..] = rest {
            bits |= 1 << *first as u32;
            rest = tail;
        }
        SignalSet(bits)
    }

    /// This set with `signal` added.
    pub const fn with(self, signal: SignalId) -> Self {
        SignalSet(self.0 | (1 << signal as u32))
    }

    /// Whether `signal` is in the set.
    pub const fn contains(self, signal: SignalId) -> bool {
        self.0 & (1 << signal as u32) != 0
    }

    /// Whether every signal of `other` is in this set.
    pub const fn contains_all(self, other: SignalSet) -> bool {
        self.0 & other.0 == other.0
    }

    /// The first signal of `required` that is not in this set.
    pub fn first_missing(self, required: SignalSet) -> Option<SignalId> {
        SignalId::ALL
            .into_iter()
            .find(|&s| required.contains(s) && !self.contains(s))
    }

    /// Every signal.
    pub const ALL: SignalSet = SignalSet((1 << SignalId::ALL.len()) - 1);

    /// The bit mask: bit `i` for the signal with discriminant `i`.
    pub const fn bits(self) -> u32 {
        self.0
    }

    /// The set with the bit mask `bits`, or `None` if a bit names no signal.
    pub const fn from_bits(bits: u32) -> Option<Self> {
        if bits & !SignalSet::ALL.0 == 0 {
            Some(SignalSet(bits))
        } else {
            None
        }
    }

    /// The signals in this set and not in `other`.
    pub const fn difference(self, other: SignalSet) -> Self {
        SignalSet(self.0 & !other.0)
    }

    /// The signals in either set.
    pub const fn union(self, other: SignalSet) -> Self {
        SignalSet(self.0 | other.0)
    }

    /// Whether the set is empty.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The signals in the set.
    pub fn iter(self) -> impl Iterator<Item = SignalId> {
        SignalId::ALL.into_iter().filter(move |&s| self.contains(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_operations() {
        let req = SignalSet::of(&[SignalId::WheelSpeed, SignalId::GpsSpeed]);
        let have = SignalSet::EMPTY.with(SignalId::WheelSpeed);
        assert!(!have.contains_all(req));
        assert_eq!(have.first_missing(req), Some(SignalId::GpsSpeed));
        assert!(have.with(SignalId::GpsSpeed).contains_all(req));
        assert_eq!(req.iter().count(), 2);
        assert_eq!(SignalSet::ALL.iter().count(), SignalId::ALL.len());
        assert_eq!(SignalSet::from_bits(req.bits()), Some(req));
        assert_eq!(SignalSet::from_bits(1 << SignalId::ALL.len()), None);
        assert_eq!(have.union(req), req);
        assert_eq!(req.difference(have), SignalSet::of(&[SignalId::GpsSpeed]));
        assert_eq!(
            SignalId::ALL.len(),
            SignalId::HighRateRearCentreAccel as usize + 1
        );
    }

    #[test]
    fn validity() {
        assert_eq!(Signal::Valid(f64::INFINITY).finite(), None);
        assert!(Signal::<bool>::Invalid.is_present());
        assert!(!Signal::<bool>::Absent.is_present());
        assert_eq!(Signal::Valid(true).get(), Some(true));
    }
}
