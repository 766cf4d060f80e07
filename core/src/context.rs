//! [`VehicleContext`]: the driving situation a detector is judged in, and ISO 8608 road classes.

use core::fmt;
use core::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::signal::SignalSet;

/// ISO 8608 road roughness class, A (smoothest) to H.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum RoadClass {
    /// Very good (new motorway).
    A,
    /// Good.
    B,
    /// Average.
    C,
    /// Poor.
    D,
    /// Very poor.
    E,
    /// F.
    F,
    /// G.
    G,
    /// H (roughest).
    H,
}

impl RoadClass {
    /// All classes, smoothest first.
    pub const ALL: [RoadClass; 8] = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
        RoadClass::F,
        RoadClass::G,
        RoadClass::H,
    ];

    /// The spatial reference frequency of ISO 8608, cycles/m.
    pub const REFERENCE_SPATIAL_FREQUENCY_PER_M: f64 = 0.1;

    /// Geometric-mean displacement PSD of the class at n0 = 0.1 cycles/m, m^3
    /// (A 16e-6, then x4 per class). The class band is a factor 2 either side.
    pub fn displacement_psd_n0_m3(self) -> f64 {
        16e-6 * f64::from(4u32.pow(self as u32))
    }

    /// The displacement PSD of the class at spatial frequency `n` cycles/m:
    /// Gd(n) = Gd(n0) (n/n0)^-2, m^3.
    pub fn displacement_psd_m3(self, spatial_frequency_per_m: f64) -> f64 {
        let ratio = spatial_frequency_per_m / Self::REFERENCE_SPATIAL_FREQUENCY_PER_M;
        self.displacement_psd_n0_m3() / (ratio * ratio)
    }

    /// The class whose band holds the PSD value `gd_n0_m3` at n0 (nearest class in log scale;
    /// `None` for a non-finite or non-positive value).
    pub fn from_psd_n0(gd_n0_m3: f64) -> Option<RoadClass> {
        if !(gd_n0_m3.is_finite() && gd_n0_m3 > 0.0) {
            return None;
        }
        let steps = libm::round(libm::log(gd_n0_m3 / 16e-6) / libm::log(4.0));
        let index = steps.clamp(0.0, 7.0) as usize;
        RoadClass::ALL.get(index).copied()
    }

    /// The class letter.
    pub const fn letter(self) -> char {
        match self {
            RoadClass::A => 'A',
            RoadClass::B => 'B',
            RoadClass::C => 'C',
            RoadClass::D => 'D',
            RoadClass::E => 'E',
            RoadClass::F => 'F',
            RoadClass::G => 'G',
            RoadClass::H => 'H',
        }
    }
}

impl fmt::Display for RoadClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.letter())
    }
}

impl FromStr for RoadClass {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        RoadClass::ALL
            .into_iter()
            .find(|c| {
                let mut buf = [0u8; 4];
                c.letter()
                    .encode_utf8(&mut buf)
                    .eq_ignore_ascii_case(s.trim())
            })
            .ok_or_else(|| Error::parse("road class", s, "expected one letter A to H"))
    }
}

/// A set of road classes (bit mask).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct RoadClassSet(u8);

impl RoadClassSet {
    /// Every class.
    pub const ALL: RoadClassSet = RoadClassSet(0xff);
    /// No class.
    pub const EMPTY: RoadClassSet = RoadClassSet(0);

    /// The classes from `lo` to `hi` inclusive.
    pub const fn range(lo: RoadClass, hi: RoadClass) -> Self {
        let mut bits = 0u8;
        let mut i = lo as u8;
        while i <= hi as u8 {
            bits |= 1 << i;
            i += 1;
        }
        RoadClassSet(bits)
    }

    /// Whether `class` is in the set.
    pub const fn contains(self, class: RoadClass) -> bool {
        self.0 & (1 << class as u8) != 0
    }
}

impl Default for RoadClassSet {
    fn default() -> Self {
        RoadClassSet::ALL
    }
}

/// A context quantity an [`OperatingZone`](crate::OperatingZone) can constrain. Signed
/// quantities are judged by magnitude, so a zone is the same for left and right turns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContextQuantity {
    /// Vehicle speed, m/s.
    SpeedMps,
    /// |steering-wheel angle|, rad.
    SteeringWheelAngleRad,
    /// |lateral acceleration|, m/s^2.
    AccelLatMps2,
    /// |longitudinal acceleration|, m/s^2.
    AccelLongMps2,
    /// Estimated added load since the last reset, kg (may be negative when unloaded).
    AddedLoadKg,
    /// Driving time since the last reset, s.
    TimeSinceResetS,
}

impl ContextQuantity {
    /// Number of quantities.
    pub const COUNT: usize = 6;
    /// Every quantity, in index order.
    pub const ALL: [ContextQuantity; Self::COUNT] = [
        ContextQuantity::SpeedMps,
        ContextQuantity::SteeringWheelAngleRad,
        ContextQuantity::AccelLatMps2,
        ContextQuantity::AccelLongMps2,
        ContextQuantity::AddedLoadKg,
        ContextQuantity::TimeSinceResetS,
    ];
}

/// The driving situation of one tick as the supervisor's context stage estimates it.
///
/// A quantity that could not be estimated is NaN (numbers) or `None` (road class); a zone
/// that constrains an unknown quantity gives membership 0 for it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VehicleContext {
    /// Time of the tick, s.
    pub time_s: f64,
    /// Vehicle speed, m/s.
    pub speed_mps: f64,
    /// Steering-wheel angle, rad, positive left.
    pub steering_wheel_angle_rad: f64,
    /// Lateral acceleration, m/s^2, positive left.
    pub accel_lat_mps2: f64,
    /// Longitudinal acceleration, m/s^2, positive forwards.
    pub accel_long_mps2: f64,
    /// Whether the vehicle is braking.
    pub braking: bool,
    /// Whether the wheels slip noticeably or slip control (ABS, TCS, ESC) intervenes.
    pub slipping: bool,
    /// Estimated added load since the last reset, kg (NaN when unknown).
    pub added_load_kg: f64,
    /// Whether a load change was detected recently (door event, stop, load evidence).
    pub load_changed: bool,
    /// Road roughness class, when known.
    pub road_class: Option<RoadClass>,
    /// Driving time since the last reset, s.
    pub time_since_reset_s: f64,
    /// The signals that are valid in this tick.
    pub available: SignalSet,
}

impl Default for VehicleContext {
    /// A context in which nothing is known yet.
    fn default() -> Self {
        VehicleContext {
            time_s: f64::NAN,
            speed_mps: f64::NAN,
            steering_wheel_angle_rad: f64::NAN,
            accel_lat_mps2: f64::NAN,
            accel_long_mps2: f64::NAN,
            braking: false,
            slipping: false,
            added_load_kg: f64::NAN,
            load_changed: false,
            road_class: None,
            time_since_reset_s: f64::NAN,
            available: SignalSet::EMPTY,
        }
    }
}

impl VehicleContext {
    /// The value of `quantity` as a zone judges it (magnitudes of signed quantities).
    pub fn quantity(&self, quantity: ContextQuantity) -> f64 {
        match quantity {
            ContextQuantity::SpeedMps => self.speed_mps,
            ContextQuantity::SteeringWheelAngleRad => libm::fabs(self.steering_wheel_angle_rad),
            ContextQuantity::AccelLatMps2 => libm::fabs(self.accel_lat_mps2),
            ContextQuantity::AccelLongMps2 => libm::fabs(self.accel_long_mps2),
            ContextQuantity::AddedLoadKg => self.added_load_kg,
            ContextQuantity::TimeSinceResetS => self.time_since_reset_s,
        }
    }

    /// The same context seen in a left-right mirror (signed lateral quantities change sign).
    pub fn mirrored_left_right(&self) -> Self {
        VehicleContext {
            steering_wheel_angle_rad: -self.steering_wheel_angle_rad,
            accel_lat_mps2: -self.accel_lat_mps2,
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_8608_class_means() {
        let expected = [
            16.0, 64.0, 256.0, 1024.0, 4096.0, 16384.0, 65536.0, 262144.0,
        ];
        for (c, e) in RoadClass::ALL.into_iter().zip(expected) {
            assert!((c.displacement_psd_n0_m3() - e * 1e-6).abs() < 1e-18);
            assert_eq!(RoadClass::from_psd_n0(e * 1e-6), Some(c));
            assert_eq!(RoadClass::from_psd_n0(e * 1.9e-6), Some(c));
        }
        assert_eq!(RoadClass::from_psd_n0(f64::NAN), None);
        assert!((RoadClass::C.displacement_psd_m3(0.2) - 64e-6).abs() < 1e-15);
        assert_eq!("c".parse::<RoadClass>().ok(), Some(RoadClass::C));
        assert!("Z".parse::<RoadClass>().is_err());
    }

    #[test]
    fn class_sets() {
        let s = RoadClassSet::range(RoadClass::B, RoadClass::D);
        assert!(s.contains(RoadClass::C) && !s.contains(RoadClass::A) && !s.contains(RoadClass::E));
    }
}
