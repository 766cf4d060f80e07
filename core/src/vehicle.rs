//! The vehicle description: the car described once, for the simulator, the supervisor and
//! every detector.
//!
//! One schema serves the simulator's vehicle file and the `[vehicle]` section of a
//! configuration: masses and weight split, geometry, driven axle, tyre size and placard
//! pressure per axle, tyre construction, suspension, road load, the tyres' torsional mode and
//! the sensors fitted. Every field has a default (the default vehicle: a 1580 kg
//! front-wheel-drive saloon whose four corners are the thesis's quarter car, Table 4.1), so a
//! file names only what differs. What a detector expects of a fault on this car (the radius
//! change of a deflated tyre on each axle, the radius change a passenger causes, the road
//! load, the corner it inverts) is derived from it here, through the tyre and quarter-car
//! models ([`radius_change`](VehicleDescription::radius_change),
//! [`radius_change_per_kg`](VehicleDescription::radius_change_per_kg),
//! [`corner`](VehicleDescription::corner), ...).
//!
//! ```
//! use itpms_core::{Axle, VehicleDescription};
//!
//! // A light front-heavy car: its rear tyres carry less load, so a rear puncture moves the
//! // rolling radius less than a front one.
//! let car = VehicleDescription {
//!     curb_mass_kg: 1065.0,
//!     front_weight_share: Some(0.6),
//!     tyre: itpms_core::TyreDescription {
//!         size: Some("185/65 R15".parse()?),
//!         ..Default::default()
//!     },
//!     ..VehicleDescription::default()
//! };
//! car.check()?;
//! let front = car.radius_change(Axle::Front, 0.8);
//! let rear = car.radius_change(Axle::Rear, 0.8);
//! assert!(rear > front && rear < 0.0); // both shrink, the rear less
//! # Ok::<(), itpms_core::Error>(())
//! ```

use alloc::format;
use alloc::string::{String, ToString};
use core::fmt;
use core::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::geometry::{DrivenAxle, VehicleGeometry};
use crate::model::{QuarterCarParams, STANDARD_GRAVITY_MPS2, TyreParams};
use crate::wheel::Axle;

/// Air density for the road load, kg/m^3.
const AIR_DENSITY_KG_PER_M3: f64 = 1.2;

/// A tyre size as marked on the sidewall: section width, aspect ratio and rim diameter
/// (`205/55 R16`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TyreSize {
    /// Section width, mm.
    pub width_mm: f64,
    /// Aspect ratio, percent of the width.
    pub aspect_percent: f64,
    /// Rim diameter, inches.
    pub rim_in: f64,
}

impl TyreSize {
    /// The unloaded radius: half the rim plus the sidewall height, m.
    pub fn unloaded_radius_m(&self) -> f64 {
        0.5 * self.rim_in * 0.0254 + self.width_mm * self.aspect_percent * 1e-5
    }

    /// The vertical stiffness the air gives at gauge pressure `pressure_kpa`, N/m: the
    /// contact patch grows with the square root of width x diameter (Rhyne's scaling), and
    /// the stiffness with the pressure, calibrated to 190 kN/m for a 205/55 R16 at 230 kPa
    /// (the thesis's 200 kN/m with a standard carcass's 5 %).
    pub fn air_stiffness_n_per_m(&self, pressure_kpa: f64) -> f64 {
        const REFERENCE: TyreSize = TyreSize {
            width_mm: 205.0,
            aspect_percent: 55.0,
            rim_in: 16.0,
        };
        let scale = libm::sqrt(
            (self.width_mm * self.unloaded_radius_m())
                / (REFERENCE.width_mm * REFERENCE.unloaded_radius_m()),
        );
        190_000.0 * pressure_kpa / 230.0 * scale
    }
}

impl fmt::Display for TyreSize {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}/{} R{}",
            self.width_mm, self.aspect_percent, self.rim_in
        )
    }
}

impl FromStr for TyreSize {
    type Err = Error;

    /// `205/55 R16`, `205/55R16`, `225/40 ZR18`, `P215/60 R16`, `LT245/75 R16`.
    fn from_str(s: &str) -> Result<Self, Error> {
        const FORM: &str = "not a tyre size: width/aspect R rim, e.g. 205/55 R16";
        let bad = || Error::parse("tyre size", s, FORM);
        let t = s.trim();
        let t = t
            .strip_prefix("LT")
            .or_else(|| t.strip_prefix('P'))
            .unwrap_or(t);
        let (width, rest) = t.split_once('/').ok_or_else(bad)?;
        let rest = rest.trim();
        let split = rest
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .ok_or_else(bad)?;
        let (aspect, rest) = rest.split_at(split);
        let rest = rest.trim_start();
        let rest = rest.strip_prefix('Z').unwrap_or(rest);
        let rim = rest.strip_prefix('R').ok_or_else(bad)?.trim();
        let number = |x: &str| x.trim().parse::<f64>().map_err(|_| bad());
        let size = TyreSize {
            width_mm: number(width)?,
            aspect_percent: number(aspect)?,
            rim_in: number(rim)?,
        };
        let plausible = (115.0..=395.0).contains(&size.width_mm)
            && (20.0..=95.0).contains(&size.aspect_percent)
            && (10.0..=26.0).contains(&size.rim_in);
        if plausible {
            Ok(size)
        } else {
            Err(Error::parse(
                "tyre size",
                s,
                "outside the sizes of road tyres (width 115-395 mm, aspect 20-95, rim 10-26 in)",
            ))
        }
    }
}

impl Serialize for TyreSize {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

impl<'de> Deserialize<'de> for TyreSize {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(|e: Error| serde::de::Error::custom(e))
    }
}

/// How a tyre is built: how much of its vertical stiffness does not come from the air
/// (DOMAIN.md 9), and so how little its radius moves per kPa.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TyreConstruction {
    /// A standard radial tyre: the carcass carries 5 % of the stiffness.
    #[default]
    Standard,
    /// A low-profile tyre (aspect 45 or less): stiff sidewalls carry 12 %.
    LowProfile,
    /// A run-flat (self-supporting) tyre: reinforced sidewalls carry 32 % (25-40 %), so its
    /// radius changes least per kPa, the hardest case for an indirect system.
    RunFlat,
}

impl TyreConstruction {
    /// The share of the vertical stiffness at placard pressure that the carcass keeps at
    /// zero pressure.
    pub fn carcass_fraction(self) -> f64 {
        match self {
            TyreConstruction::Standard => 0.05,
            TyreConstruction::LowProfile => 0.12,
            TyreConstruction::RunFlat => 0.32,
        }
    }
}

/// The tyres of an axle (or of all four, in the description's `[tyre]`). Every field is
/// optional: an axle's own `[front.tyre]` or `[rear.tyre]` field wins over `[tyre]`'s; a
/// field given nowhere is derived from the size and construction when a size is given, else
/// it is the default tyre's (a 205/55 R16 of the thesis's 200 kN/m).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TyreDescription {
    /// The size on the sidewall (`"205/55 R16"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub size: Option<TyreSize>,
    /// How the tyre is built (`"standard"`, `"low-profile"`, `"run-flat"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub construction: Option<TyreConstruction>,
    /// Unloaded radius r0, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unloaded_radius_m: Option<f64>,
    /// Vertical stiffness at the axle's placard pressure, N/m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness_at_placard_n_per_m: Option<f64>,
    /// Share of that stiffness the carcass keeps at zero pressure, in [0, 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub carcass_fraction: Option<f64>,
    /// Effective rolling radius loss per unit of deflection (about 1/3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius_deflection_ratio: Option<f64>,
    /// Load at which the radius follows the deflection exactly, N.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_load_n: Option<f64>,
    /// Exponent of the pressure ratio in the load sensitivity of the rolling radius
    /// (positive: an under-inflated radial tyre's radius moves less with load).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub load_sensitivity_pressure_exponent: Option<f64>,
}

impl TyreDescription {
    /// Each field of `self`, else of `base`.
    pub fn over(&self, base: &TyreDescription) -> TyreDescription {
        TyreDescription {
            size: self.size.or(base.size),
            construction: self.construction.or(base.construction),
            unloaded_radius_m: self.unloaded_radius_m.or(base.unloaded_radius_m),
            stiffness_at_placard_n_per_m: self
                .stiffness_at_placard_n_per_m
                .or(base.stiffness_at_placard_n_per_m),
            carcass_fraction: self.carcass_fraction.or(base.carcass_fraction),
            radius_deflection_ratio: self
                .radius_deflection_ratio
                .or(base.radius_deflection_ratio),
            reference_load_n: self.reference_load_n.or(base.reference_load_n),
            load_sensitivity_pressure_exponent: self
                .load_sensitivity_pressure_exponent
                .or(base.load_sensitivity_pressure_exponent),
        }
    }

    /// The tyre model of this tyre at placard pressure `placard_kpa` on a wheel whose static
    /// load is `static_load_n` (not yet checked). A sized tyre is taken as fitted for its
    /// load: its radius follows the deflection exactly at `static_load_n` unless
    /// `reference_load_n` says otherwise.
    pub fn at_placard(&self, placard_kpa: f64, static_load_n: f64) -> TyreParams {
        let d = TyreParams::default();
        let construction = self.construction.unwrap_or_default();
        let carcass = self.carcass_fraction.unwrap_or(match self.size {
            Some(_) => construction.carcass_fraction(),
            None if self.construction.is_some() => construction.carcass_fraction(),
            None => d.carcass_fraction,
        });
        let (radius, stiffness) = match self.size {
            Some(size) => (
                size.unloaded_radius_m(),
                size.air_stiffness_n_per_m(placard_kpa) / (1.0 - carcass),
            ),
            None => (d.unloaded_radius_m, d.reference_stiffness_n_per_m),
        };
        TyreParams {
            unloaded_radius_m: self.unloaded_radius_m.unwrap_or(radius),
            reference_pressure_pa: placard_kpa * 1e3,
            reference_stiffness_n_per_m: self.stiffness_at_placard_n_per_m.unwrap_or(stiffness),
            carcass_fraction: carcass,
            radius_deflection_ratio: self
                .radius_deflection_ratio
                .unwrap_or(d.radius_deflection_ratio),
            reference_load_n: self.reference_load_n.unwrap_or(match self.size {
                Some(_) => static_load_n,
                None => d.reference_load_n,
            }),
            load_sensitivity_pressure_exponent: self
                .load_sensitivity_pressure_exponent
                .unwrap_or(d.load_sensitivity_pressure_exponent),
        }
    }

    /// Every field given, as [`at_placard`](Self::at_placard) resolves it (the size and
    /// construction stay as given).
    pub fn explicit(&self, placard_kpa: f64, static_load_n: f64) -> TyreDescription {
        let t = self.at_placard(placard_kpa, static_load_n);
        TyreDescription {
            size: self.size,
            construction: self.construction,
            unloaded_radius_m: Some(t.unloaded_radius_m),
            stiffness_at_placard_n_per_m: Some(t.reference_stiffness_n_per_m),
            carcass_fraction: Some(t.carcass_fraction),
            radius_deflection_ratio: Some(t.radius_deflection_ratio),
            reference_load_n: Some(t.reference_load_n),
            load_sensitivity_pressure_exponent: Some(t.load_sensitivity_pressure_exponent),
        }
    }
}

/// Rim-belt torsional mode of the tyre, seen in the high-rate wheel speed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TorsionDescription {
    /// Resonance at the placard pressure, Hz.
    pub frequency_hz: f64,
    /// Share of the torsional stiffness that scales with pressure, in [0, 1]. The resonance
    /// goes as `sqrt(1 - share + share p / p_ref)`: 0.5 gives -5.1 % (-2.3 Hz at 45 Hz) for
    /// -20 % pressure.
    pub pressure_share: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Effective belt inertia, kg m^2.
    pub inertia_kg_m2: f64,
}

impl Default for TorsionDescription {
    fn default() -> Self {
        TorsionDescription {
            frequency_hz: 45.0,
            pressure_share: 0.5,
            damping_ratio: 0.06,
            inertia_kg_m2: 0.35,
        }
    }
}

impl TorsionDescription {
    /// The resonance's relative change when the pressure goes to `pressure_fraction` of its
    /// placard value (negative: it falls).
    pub fn frequency_change(&self, pressure_fraction: f64) -> f64 {
        libm::sqrt(1.0 - self.pressure_share + self.pressure_share * pressure_fraction) - 1.0
    }
}

/// One axle's corners (both wheels of an axle are alike).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AxleDescription {
    /// Track width, m.
    pub track_m: f64,
    /// Unsprung mass per corner, kg.
    pub unsprung_mass_kg: f64,
    /// Suspension spring per corner (at the wheel), N/m.
    pub spring_n_per_m: f64,
    /// Damper per corner (at the wheel), N s/m.
    pub damper_ns_per_m: f64,
    /// Placard (cold) tyre pressure, kPa.
    pub placard_pressure_kpa: f64,
    /// This axle's tyres where they differ from the description's `[tyre]` (a staggered
    /// fitment).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tyre: Option<TyreDescription>,
}

impl Default for AxleDescription {
    fn default() -> Self {
        let q = QuarterCarParams::default();
        AxleDescription {
            track_m: 1.55,
            unsprung_mass_kg: q.mus_kg,
            spring_n_per_m: q.ks_n_per_m,
            damper_ns_per_m: q.bs_ns_per_m,
            placard_pressure_kpa: 230.0,
            tyre: None,
        }
    }
}

/// Where a car's body (chassis) vertical accelerometers sit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyAccelerometers {
    /// One above each corner.
    #[default]
    Corners,
    /// Three: above the front left and front right corners and at the rear centre (the rear
    /// corners' own are absent; the rear centre one is
    /// [`VehicleSample::chassis_accel_rear_centre_high_rate`](crate::VehicleSample::chassis_accel_rear_centre_high_rate)).
    FrontCornersRearCentre,
}

/// The sensors fitted, and their quality.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorFit {
    /// Mean interval of the CAN wheel-speed message, ms.
    pub can_period_mean_ms: f64,
    /// Standard deviation of the interval (jitter), ms.
    pub can_period_sd_ms: f64,
    /// Shortest interval, ms.
    pub can_period_min_ms: f64,
    /// Longest interval, ms.
    pub can_period_max_ms: f64,
    /// Wheel-speed resolution on the bus, km/h.
    pub wheel_speed_resolution_kph: f64,
    /// Window over which the ABS ECU computes the wheel speed from tooth edges, ms.
    pub wheel_speed_window_ms: f64,
    /// Teeth on each encoder ring.
    pub encoder_teeth: u16,
    /// Standard deviation of each tooth edge's angular position error, fraction of a pitch.
    pub tooth_edge_error_sd: f64,
    /// Rate of the high-rate wheel-speed signal, Hz (0: not provided; inside the ESC ECU the
    /// tooth edges give it).
    pub high_rate_wheel_speed_hz: f64,
    /// Whether tooth-edge times are provided.
    pub tooth_times: bool,
    /// Steering-wheel angle noise (sd), rad.
    pub steering_noise_rad: f64,
    /// Steering-wheel angle offset (sd over vehicles), rad.
    pub steering_bias_sd_rad: f64,
    /// Yaw-rate noise (sd), rad/s.
    pub yaw_rate_noise_radps: f64,
    /// Yaw-rate offset (sd over runs), rad/s.
    pub yaw_rate_bias_sd_radps: f64,
    /// Acceleration noise (sd), m/s^2.
    pub accel_noise_mps2: f64,
    /// Acceleration offset (sd over runs), m/s^2.
    pub accel_bias_sd_mps2: f64,
    /// Whether a GPS receiver provides ground speed.
    pub gps: bool,
    /// GPS update rate, Hz (1-10).
    pub gps_rate_hz: f64,
    /// GPS speed noise (sd), m/s.
    pub gps_noise_mps: f64,
    /// Mean driving time between GPS outages, s.
    pub gps_outage_interval_s: f64,
    /// Mean GPS outage duration, s.
    pub gps_outage_mean_s: f64,
    /// Whether chassis vertical accelerometers (as `body_accelerometers` says) and, with
    /// `ride_height`, suspension deflection sensors are fitted.
    pub chassis_sensors: bool,
    /// Where the body accelerometers sit: one above each corner, or three (front left,
    /// front right, rear centre) as many cars with adaptive dampers have.
    pub body_accelerometers: BodyAccelerometers,
    /// Whether the suspension deflection (ride height) is measured at each corner, at the
    /// chassis acceleration's rate, with `chassis_sensors`.
    pub ride_height: bool,
    /// Chassis acceleration rate, Hz.
    pub chassis_accel_hz: f64,
    /// Chassis acceleration noise (sd), m/s^2.
    pub chassis_accel_noise_mps2: f64,
    /// Suspension deflection noise (sd), m.
    pub suspension_deflection_noise_m: f64,
    /// Offset of each ride-height sensor (sd over sensors), m: its linkage's fitting.
    pub suspension_deflection_offset_sd_m: f64,
    /// Whether a road-preview sensor (or a test rig) provides the road height under each
    /// wheel.
    pub road_preview: bool,
    /// Road-preview noise (sd), m.
    pub road_preview_noise_m: f64,
}

impl Default for SensorFit {
    fn default() -> Self {
        SensorFit {
            can_period_mean_ms: 12.0,
            can_period_sd_ms: 5.0,
            can_period_min_ms: 5.0,
            can_period_max_ms: 30.0,
            wheel_speed_resolution_kph: 0.01,
            wheel_speed_window_ms: 10.0,
            encoder_teeth: 48,
            tooth_edge_error_sd: 0.01,
            high_rate_wheel_speed_hz: 1000.0,
            tooth_times: true,
            steering_noise_rad: 0.002,
            steering_bias_sd_rad: 0.01,
            yaw_rate_noise_radps: 0.004,
            yaw_rate_bias_sd_radps: 0.003,
            accel_noise_mps2: 0.05,
            accel_bias_sd_mps2: 0.05,
            gps: true,
            gps_rate_hz: 5.0,
            gps_noise_mps: 0.08,
            gps_outage_interval_s: 900.0,
            gps_outage_mean_s: 40.0,
            chassis_sensors: true,
            body_accelerometers: BodyAccelerometers::Corners,
            ride_height: true,
            chassis_accel_hz: 500.0,
            chassis_accel_noise_mps2: 0.05,
            suspension_deflection_noise_m: 0.0005,
            suspension_deflection_offset_sd_m: 0.003,
            road_preview: false,
            road_preview_noise_m: 0.0005,
        }
    }
}

/// The vehicle; see the module documentation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleDescription {
    /// A name for reports.
    pub name: String,
    /// Curb mass including the unsprung masses, kg.
    pub curb_mass_kg: f64,
    /// Wheelbase, m.
    pub wheelbase_m: f64,
    /// Distance from the sprung mass's centre of gravity to the front axle, m; give this or
    /// `front_weight_share` (neither: 1.35 m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cg_to_front_axle_m: Option<f64>,
    /// Share of the curb mass on the front axle (0.3-0.75); give this or
    /// `cg_to_front_axle_m`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub front_weight_share: Option<f64>,
    /// Height of the centre of gravity, m.
    pub cg_height_m: f64,
    /// Driven wheels: `front`, `rear` or `all`.
    pub drive: DrivenAxle,
    /// Steering ratio (steering-wheel angle over road-wheel angle).
    pub steering_ratio: f64,
    /// Understeer gradient, rad per m/s^2.
    pub understeer_gradient_rad_per_mps2: f64,
    /// Share of the lateral load transfer carried by the front axle.
    pub roll_stiffness_front_share: f64,
    /// Share of the braking force on the front axle.
    pub brake_front_share: f64,
    /// Aerodynamic drag area Cd A, m^2.
    pub drag_area_m2: f64,
    /// Rolling-resistance coefficient.
    pub rolling_resistance: f64,
    /// Longitudinal slip stiffness over wheel load (per unit slip).
    pub slip_stiffness_per_load: f64,
    /// Front axle.
    pub front: AxleDescription,
    /// Rear axle.
    pub rear: AxleDescription,
    /// The tyres (both axles, unless an axle gives its own).
    pub tyre: TyreDescription,
    /// Tyre-to-tyre manufacturing spread of the unloaded radius (sd, fraction).
    pub tyre_radius_spread: f64,
    /// Radial run-out of each tyre (amplitude), m.
    pub tyre_runout_m: f64,
    /// Rise of the tyre air temperature at motorway speed once warm, K.
    pub tyre_warm_rise_k: f64,
    /// Time constant of tyre warm-up, s.
    pub tyre_warm_time_constant_s: f64,
    /// Time constant of tyre cooling when parked, s.
    pub tyre_cool_time_constant_s: f64,
    /// Ambient temperature, degrees C.
    pub ambient_temperature_c: f64,
    /// Rim-belt torsional mode of the tyres.
    pub torsion: TorsionDescription,
    /// The sensors fitted.
    pub sensors: SensorFit,
}

impl Default for VehicleDescription {
    fn default() -> Self {
        VehicleDescription {
            name: "default".into(),
            curb_mass_kg: 1580.0,
            wheelbase_m: 2.7,
            cg_to_front_axle_m: None,
            front_weight_share: None,
            cg_height_m: 0.55,
            drive: DrivenAxle::Front,
            steering_ratio: 15.0,
            understeer_gradient_rad_per_mps2: 0.0025,
            roll_stiffness_front_share: 0.55,
            brake_front_share: 0.7,
            drag_area_m2: 0.68,
            rolling_resistance: 0.012,
            slip_stiffness_per_load: 17.0,
            front: AxleDescription::default(),
            rear: AxleDescription::default(),
            tyre: TyreDescription::default(),
            tyre_radius_spread: 0.002,
            tyre_runout_m: 0.0003,
            tyre_warm_rise_k: 7.5,
            tyre_warm_time_constant_s: 480.0,
            tyre_cool_time_constant_s: 1500.0,
            ambient_temperature_c: 20.0,
            torsion: TorsionDescription::default(),
            sensors: SensorFit::default(),
        }
    }
}

/// The road load of a vehicle as its detectors use it: the tractive acceleration that makes
/// the driven wheels slip is `a_x + drag v^2 + rolling`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadLoad {
    /// Aerodynamic drag over mass, 1/m (`0.5 rho Cd A / m`).
    pub drag_per_mass_per_m: f64,
    /// Rolling resistance as an acceleration, m/s^2.
    pub rolling_accel_mps2: f64,
}

impl Default for RoadLoad {
    /// The default vehicle's.
    fn default() -> Self {
        VehicleDescription::default().road_load()
    }
}

impl RoadLoad {
    /// Tractive acceleration `a_x + k_drag v^2 + k_roll` at longitudinal acceleration `a_x`
    /// (the accelerometer also feels the grade, as the tyres do) and speed `v`, m/s^2.
    pub fn tractive_accel_mps2(&self, accel_long_mps2: f64, speed_mps: f64) -> f64 {
        accel_long_mps2 + self.drag_per_mass_per_m * speed_mps * speed_mps + self.rolling_accel_mps2
    }
}

impl VehicleDescription {
    /// The axle's description.
    pub fn axle(&self, axle: Axle) -> &AxleDescription {
        match axle {
            Axle::Front => &self.front,
            Axle::Rear => &self.rear,
        }
    }

    /// Sprung mass of the body at curb weight, kg.
    pub fn sprung_mass_kg(&self) -> f64 {
        self.curb_mass_kg - 2.0 * (self.front.unsprung_mass_kg + self.rear.unsprung_mass_kg)
    }

    /// Distance from the sprung mass's centre of gravity to the front axle, m: as given, or
    /// from the front weight share, or 1.35 m.
    pub fn cg_to_front_axle_m(&self) -> f64 {
        match (self.cg_to_front_axle_m, self.front_weight_share) {
            (Some(a), _) => a,
            (None, Some(share)) => {
                let front_sprung = share * self.curb_mass_kg - 2.0 * self.front.unsprung_mass_kg;
                self.wheelbase_m * (1.0 - front_sprung / self.sprung_mass_kg())
            }
            (None, None) => 1.35,
        }
    }

    /// Share of the curb mass on the front axle.
    pub fn front_weight_share(&self) -> f64 {
        let l = self.wheelbase_m;
        let front = self.sprung_mass_kg() * (l - self.cg_to_front_axle_m()) / l
            + 2.0 * self.front.unsprung_mass_kg;
        front / self.curb_mass_kg
    }

    /// Sprung mass over each corner of `axle` at curb weight, kg.
    pub fn sprung_corner_mass_kg(&self, axle: Axle) -> f64 {
        let l = self.wheelbase_m;
        let a = self.cg_to_front_axle_m();
        let share = match axle {
            Axle::Front => (l - a) / l,
            Axle::Rear => a / l,
        };
        self.sprung_mass_kg() * share / 2.0
    }

    /// Static load on each tyre of `axle` at curb weight, N.
    pub fn static_wheel_load_n(&self, axle: Axle) -> f64 {
        (self.sprung_corner_mass_kg(axle) + self.axle(axle).unsprung_mass_kg)
            * STANDARD_GRAVITY_MPS2
    }

    /// The tyres of `axle`: the axle's own fields over `[tyre]`'s.
    pub fn tyre_description(&self, axle: Axle) -> TyreDescription {
        match &self.axle(axle).tyre {
            Some(own) => own.over(&self.tyre),
            None => self.tyre.clone(),
        }
    }

    /// The tyre model of `axle`'s tyres at its placard pressure (not yet checked).
    pub fn tyre(&self, axle: Axle) -> TyreParams {
        self.tyre_description(axle).at_placard(
            self.axle(axle).placard_pressure_kpa,
            self.static_wheel_load_n(axle),
        )
    }

    /// The quarter car of a corner of `axle` at curb weight and placard pressure.
    pub fn corner(&self, axle: Axle) -> QuarterCarParams {
        let a = self.axle(axle);
        QuarterCarParams {
            ms_kg: self.sprung_corner_mass_kg(axle),
            mus_kg: a.unsprung_mass_kg,
            ks_n_per_m: a.spring_n_per_m,
            bs_ns_per_m: a.damper_ns_per_m,
            kt_n_per_m: self.tyre(axle).reference_stiffness_n_per_m,
        }
    }

    /// The rolling radius the ABS ECU uses to put the wheel speeds on the bus in km/h, m: the
    /// front tyre's unloaded radius less a third of its deflection under a quarter of the
    /// curb weight.
    pub fn nominal_rolling_radius_m(&self) -> f64 {
        let t = self.tyre(Axle::Front);
        t.unloaded_radius_m
            - t.radius_deflection_ratio * (self.curb_mass_kg / 4.0 * STANDARD_GRAVITY_MPS2)
                / t.reference_stiffness_n_per_m
    }

    /// The relative change of the effective rolling radius of a tyre of `axle` at its static
    /// load when its pressure goes to `pressure_fraction` of placard (0.8: -20 %), through
    /// the tyre model. Negative: the radius shrinks.
    pub fn radius_change(&self, axle: Axle, pressure_fraction: f64) -> f64 {
        let Ok(tyre) = self.tyre(axle).check() else {
            return f64::NAN;
        };
        let p = self.axle(axle).placard_pressure_kpa * 1e3;
        let load = self.static_wheel_load_n(axle);
        tyre.effective_rolling_radius_m(pressure_fraction * p, load)
            / tyre.effective_rolling_radius_m(p, load)
            - 1.0
    }

    /// The relative change of the effective rolling radius of a tyre of `axle`, at placard
    /// pressure and static load, per kg more on its wheel (negative: it shrinks).
    pub fn radius_change_per_kg(&self, axle: Axle) -> f64 {
        let Ok(tyre) = self.tyre(axle).check() else {
            return f64::NAN;
        };
        let p = self.axle(axle).placard_pressure_kpa * 1e3;
        let load = self.static_wheel_load_n(axle);
        -tyre.load_sensitivity_m_per_n(p) * STANDARD_GRAVITY_MPS2
            / tyre.effective_rolling_radius_m(p, load)
    }

    /// The vehicle geometry the wheel-speed detectors use.
    pub fn geometry(&self) -> VehicleGeometry {
        VehicleGeometry {
            wheelbase_m: self.wheelbase_m,
            track_front_m: self.front.track_m,
            track_rear_m: self.rear.track_m,
            steering_ratio: self.steering_ratio,
            understeer_gradient_rad_per_mps2: self.understeer_gradient_rad_per_mps2,
            nominal_rolling_radius_m: self.nominal_rolling_radius_m(),
            driven: self.drive,
        }
    }

    /// The road load at curb weight.
    pub fn road_load(&self) -> RoadLoad {
        RoadLoad {
            drag_per_mass_per_m: 0.5 * AIR_DENSITY_KG_PER_M3 * self.drag_area_m2
                / self.curb_mass_kg,
            rolling_accel_mps2: self.rolling_resistance * STANDARD_GRAVITY_MPS2,
        }
    }

    /// The driven axle's share of the curb weight (1 for all-wheel drive).
    pub fn driven_weight_share(&self) -> f64 {
        match self.drive {
            DrivenAxle::Front => self.front_weight_share(),
            DrivenAxle::Rear => 1.0 - self.front_weight_share(),
            DrivenAxle::All => 1.0,
        }
    }

    /// The driven wheels' slip per m/s^2 of tractive acceleration on a dry road: the
    /// tractive force `m a` over the driven axle's longitudinal slip stiffness
    /// `C W_driven = C m g share`, so `1 / (C g share)`.
    pub fn dry_slip_per_mps2(&self) -> f64 {
        1.0 / (self.slip_stiffness_per_load * STANDARD_GRAVITY_MPS2 * self.driven_weight_share())
    }

    /// One line for reports: name, mass, weight split, drive, tyre.
    pub fn summary(&self) -> String {
        let tyre = self.tyre_description(Axle::Front);
        let size = tyre
            .size
            .map_or_else(|| "default tyre".into(), |s| s.to_string());
        format!(
            "{}: {:.0} kg, {:.0} % front, {:?} drive, {size} {:?}",
            self.name,
            self.curb_mass_kg,
            100.0 * self.front_weight_share(),
            self.drive,
            tyre.construction.unwrap_or_default()
        )
    }

    /// Every value given as the description resolves it (the tyres' fields filled in): what
    /// a vehicle template prints.
    pub fn explicit(&self) -> VehicleDescription {
        let mut v = self.clone();
        v.cg_to_front_axle_m = Some(self.cg_to_front_axle_m());
        v.front_weight_share = None;
        let explicit = |axle| {
            self.tyre_description(axle).explicit(
                self.axle(axle).placard_pressure_kpa,
                self.static_wheel_load_n(axle),
            )
        };
        // `[tyre]` the front's; the rear's own where it differs.
        v.tyre = explicit(Axle::Front);
        v.front.tyre = None;
        let rear = explicit(Axle::Rear);
        v.rear.tyre = (rear != v.tyre).then_some(rear);
        v
    }

    /// Checks every value, naming the field.
    pub fn check(&self) -> Result<(), Error> {
        Error::check_range("curb_mass_kg", self.curb_mass_kg, 300.0, 10_000.0)?;
        Error::check_range("wheelbase_m", self.wheelbase_m, 1.5, 5.0)?;
        if self.cg_to_front_axle_m.is_some() && self.front_weight_share.is_some() {
            return Err(Error::InvalidModel {
                model: "vehicle",
                reason: "give `cg_to_front_axle_m` or `front_weight_share`, not both",
            });
        }
        if let Some(share) = self.front_weight_share {
            Error::check_range("front_weight_share", share, 0.3, 0.75)?;
        }
        for (name, axle) in [
            (AxleNames::FRONT, &self.front),
            (AxleNames::REAR, &self.rear),
        ] {
            Error::check_range(name.track, axle.track_m, 0.8, 3.0)?;
            Error::check_positive(name.unsprung, axle.unsprung_mass_kg)?;
            Error::check_positive(name.spring, axle.spring_n_per_m)?;
            Error::check_positive(name.damper, axle.damper_ns_per_m)?;
            Error::check_range(name.placard, axle.placard_pressure_kpa, 100.0, 600.0)?;
        }
        let unsprung = 2.0 * (self.front.unsprung_mass_kg + self.rear.unsprung_mass_kg);
        if unsprung >= 0.5 * self.curb_mass_kg {
            return Err(Error::InvalidModel {
                model: "vehicle",
                reason: "`curb_mass_kg` must be more than twice the four unsprung masses",
            });
        }
        let a = self.cg_to_front_axle_m();
        Error::check_range(
            "cg_to_front_axle_m",
            a,
            0.05 * self.wheelbase_m,
            0.95 * self.wheelbase_m,
        )?;
        Error::check_range("cg_height_m", self.cg_height_m, 0.1, 2.0)?;
        Error::check_positive("steering_ratio", self.steering_ratio)?;
        Error::check_range(
            "understeer_gradient_rad_per_mps2",
            self.understeer_gradient_rad_per_mps2,
            -0.01,
            0.02,
        )?;
        Error::check_range(
            "roll_stiffness_front_share",
            self.roll_stiffness_front_share,
            0.0,
            1.0,
        )?;
        Error::check_range("brake_front_share", self.brake_front_share, 0.0, 1.0)?;
        Error::check_range("drag_area_m2", self.drag_area_m2, 0.0, 10.0)?;
        Error::check_range("rolling_resistance", self.rolling_resistance, 0.0, 0.1)?;
        Error::check_positive("slip_stiffness_per_load", self.slip_stiffness_per_load)?;
        for (axle, names) in [
            (Axle::Front, TyreNames::FRONT),
            (Axle::Rear, TyreNames::REAR),
        ] {
            check_tyre(&self.tyre(axle), names)?;
        }
        self.check_rest()
    }

    fn check_rest(&self) -> Result<(), Error> {
        Error::check_range("tyre_radius_spread", self.tyre_radius_spread, 0.0, 0.02)?;
        Error::check_range("tyre_runout_m", self.tyre_runout_m, 0.0, 0.005)?;
        Error::check_range("tyre_warm_rise_k", self.tyre_warm_rise_k, 0.0, 60.0)?;
        Error::check_positive("tyre_warm_time_constant_s", self.tyre_warm_time_constant_s)?;
        Error::check_positive("tyre_cool_time_constant_s", self.tyre_cool_time_constant_s)?;
        Error::check_range(
            "ambient_temperature_c",
            self.ambient_temperature_c,
            -50.0,
            60.0,
        )?;
        let t = &self.torsion;
        Error::check_range("torsion.frequency_hz", t.frequency_hz, 5.0, 200.0)?;
        Error::check_range("torsion.pressure_share", t.pressure_share, 0.0, 1.0)?;
        Error::check_range("torsion.damping_ratio", t.damping_ratio, 0.001, 1.0)?;
        Error::check_positive("torsion.inertia_kg_m2", t.inertia_kg_m2)?;
        check_sensors(&self.sensors)
    }
}

/// The field names of an axle, for messages.
struct AxleNames {
    track: &'static str,
    unsprung: &'static str,
    spring: &'static str,
    damper: &'static str,
    placard: &'static str,
}

impl AxleNames {
    const FRONT: AxleNames = AxleNames {
        track: "front.track_m",
        unsprung: "front.unsprung_mass_kg",
        spring: "front.spring_n_per_m",
        damper: "front.damper_ns_per_m",
        placard: "front.placard_pressure_kpa",
    };
    const REAR: AxleNames = AxleNames {
        track: "rear.track_m",
        unsprung: "rear.unsprung_mass_kg",
        spring: "rear.spring_n_per_m",
        damper: "rear.damper_ns_per_m",
        placard: "rear.placard_pressure_kpa",
    };
}

/// The field names of an axle's tyre, for messages.
struct TyreNames {
    radius: &'static str,
    stiffness: &'static str,
    carcass: &'static str,
    ratio: &'static str,
    load: &'static str,
    exponent: &'static str,
}

impl TyreNames {
    const FRONT: TyreNames = TyreNames {
        radius: "tyre.unloaded_radius_m (front)",
        stiffness: "tyre.stiffness_at_placard_n_per_m (front)",
        carcass: "tyre.carcass_fraction (front)",
        ratio: "tyre.radius_deflection_ratio (front)",
        load: "tyre.reference_load_n (front)",
        exponent: "tyre.load_sensitivity_pressure_exponent (front)",
    };
    const REAR: TyreNames = TyreNames {
        radius: "tyre.unloaded_radius_m (rear)",
        stiffness: "tyre.stiffness_at_placard_n_per_m (rear)",
        carcass: "tyre.carcass_fraction (rear)",
        ratio: "tyre.radius_deflection_ratio (rear)",
        load: "tyre.reference_load_n (rear)",
        exponent: "tyre.load_sensitivity_pressure_exponent (rear)",
    };
}

fn check_tyre(t: &TyreParams, n: TyreNames) -> Result<(), Error> {
    Error::check_range(n.radius, t.unloaded_radius_m, 0.15, 0.6)?;
    Error::check_range(n.stiffness, t.reference_stiffness_n_per_m, 20_000.0, 2e6)?;
    Error::check_range(n.carcass, t.carcass_fraction, 0.0, 0.6)?;
    Error::check_range(n.ratio, t.radius_deflection_ratio, 0.0, 1.0)?;
    Error::check_positive(n.load, t.reference_load_n)?;
    Error::check_range(n.exponent, t.load_sensitivity_pressure_exponent, -2.0, 2.0)?;
    Ok(())
}

fn check_sensors(s: &SensorFit) -> Result<(), Error> {
    Error::check_range("sensors.can_period_min_ms", s.can_period_min_ms, 1.0, 100.0)?;
    Error::check_range(
        "sensors.can_period_max_ms",
        s.can_period_max_ms,
        s.can_period_min_ms,
        200.0,
    )?;
    Error::check_range(
        "sensors.can_period_mean_ms",
        s.can_period_mean_ms,
        s.can_period_min_ms,
        s.can_period_max_ms,
    )?;
    Error::check_range("sensors.can_period_sd_ms", s.can_period_sd_ms, 0.0, 50.0)?;
    Error::check_positive(
        "sensors.wheel_speed_resolution_kph",
        s.wheel_speed_resolution_kph,
    )?;
    Error::check_range(
        "sensors.wheel_speed_window_ms",
        s.wheel_speed_window_ms,
        1.0,
        100.0,
    )?;
    Error::check_range(
        "sensors.encoder_teeth",
        f64::from(s.encoder_teeth),
        8.0,
        1000.0,
    )?;
    Error::check_range(
        "sensors.tooth_edge_error_sd",
        s.tooth_edge_error_sd,
        0.0,
        0.2,
    )?;
    Error::check_range(
        "sensors.high_rate_wheel_speed_hz",
        s.high_rate_wheel_speed_hz,
        0.0,
        1000.0,
    )?;
    for (name, v) in [
        ("sensors.steering_noise_rad", s.steering_noise_rad),
        ("sensors.steering_bias_sd_rad", s.steering_bias_sd_rad),
        ("sensors.yaw_rate_noise_radps", s.yaw_rate_noise_radps),
        ("sensors.yaw_rate_bias_sd_radps", s.yaw_rate_bias_sd_radps),
        ("sensors.accel_noise_mps2", s.accel_noise_mps2),
        ("sensors.accel_bias_sd_mps2", s.accel_bias_sd_mps2),
        ("sensors.gps_noise_mps", s.gps_noise_mps),
        (
            "sensors.chassis_accel_noise_mps2",
            s.chassis_accel_noise_mps2,
        ),
        (
            "sensors.suspension_deflection_noise_m",
            s.suspension_deflection_noise_m,
        ),
        (
            "sensors.suspension_deflection_offset_sd_m",
            s.suspension_deflection_offset_sd_m,
        ),
        ("sensors.road_preview_noise_m", s.road_preview_noise_m),
    ] {
        Error::check_range(name, v, 0.0, 10.0)?;
    }
    Error::check_range("sensors.gps_rate_hz", s.gps_rate_hz, 1.0, 10.0)?;
    Error::check_positive("sensors.gps_outage_interval_s", s.gps_outage_interval_s)?;
    Error::check_positive("sensors.gps_outage_mean_s", s.gps_outage_mean_s)?;
    if ![250.0, 500.0, 1000.0].contains(&s.chassis_accel_hz) {
        return Err(Error::InvalidParameter {
            name: "sensors.chassis_accel_hz",
            value: s.chassis_accel_hz,
            reason: "must be 250, 500 or 1000",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_vehicle_is_the_thesis_corner_and_tyre() {
        let v = VehicleDescription::default();
        v.check().unwrap();
        assert_eq!(v.corner(Axle::Front), QuarterCarParams::default());
        assert_eq!(v.corner(Axle::Rear), QuarterCarParams::default());
        assert_eq!(v.tyre(Axle::Front), TyreParams::default());
        assert!((v.front_weight_share() - 0.5).abs() < 1e-12);
        // The ECU's radius: r0 less a third of the deflection under a quarter of 1580 kg.
        let r = 0.316 - (1580.0 / 4.0 * STANDARD_GRAVITY_MPS2) / 3.0 / 200_000.0;
        assert!((v.nominal_rolling_radius_m() - r).abs() < 1e-15);
    }

    #[test]
    fn a_front_weight_share_places_the_centre_of_gravity() {
        let v = VehicleDescription {
            curb_mass_kg: 1200.0,
            front_weight_share: Some(0.62),
            ..VehicleDescription::default()
        };
        v.check().unwrap();
        assert!((v.front_weight_share() - 0.62).abs() < 1e-12);
        let total = 2.0 * (v.static_wheel_load_n(Axle::Front) + v.static_wheel_load_n(Axle::Rear));
        assert!((total / STANDARD_GRAVITY_MPS2 - 1200.0).abs() < 1e-9);
        let front = 2.0 * v.static_wheel_load_n(Axle::Front) / STANDARD_GRAVITY_MPS2;
        assert!((front / 1200.0 - 0.62).abs() < 1e-12);
    }

    #[test]
    fn a_deflated_tyre_moves_its_radius_by_its_static_load() {
        // Closed form of the tyre model at the reference load: the radius loses a third of
        // the extra deflection, F / (3 kt) (1 / (c + (1 - c) 0.8) - 1).
        let v = VehicleDescription::default();
        let t = v.tyre(Axle::Front);
        let load = v.static_wheel_load_n(Axle::Front);
        let extra = load / t.reference_stiffness_n_per_m * (1.0 / (0.05 + 0.95 * 0.8) - 1.0);
        // At a load away from the reference, the load-sensitivity term moves with pressure.
        let sens = |p: f64| libm::pow(p, 0.5) / (3.0 * t.reference_stiffness_n_per_m);
        let r0 = t.unloaded_radius_m - t.reference_load_n / (3.0 * t.reference_stiffness_n_per_m);
        let r = r0 - sens(1.0) * (load - t.reference_load_n);
        let r_deflated = t.unloaded_radius_m
            - t.reference_load_n / (3.0 * t.reference_stiffness_n_per_m * (0.05 + 0.95 * 0.8))
            - sens(0.8) * (load - t.reference_load_n);
        let closed = r_deflated / r - 1.0;
        assert!((v.radius_change(Axle::Front, 0.8) - closed).abs() < 1e-12);
        assert!(closed < -0.004 && extra > 0.0);
        // A sized tyre is fitted for its axle's load: the radius change is then the closed
        // form at the static load, and a front-heavy car's rear tyre, carrying less, moves
        // its radius less (DOMAIN.md 9: about two thirds on a 60/40 car).
        let light = VehicleDescription {
            curb_mass_kg: 1065.0,
            front_weight_share: Some(0.6),
            tyre: TyreDescription {
                size: Some("185/65 R15".parse().unwrap()),
                ..TyreDescription::default()
            },
            ..VehicleDescription::default()
        };
        for axle in [Axle::Front, Axle::Rear] {
            let t = light.tyre(axle);
            let load = light.static_wheel_load_n(axle);
            assert_eq!(t.reference_load_n, load);
            let c = t.carcass_fraction;
            let r = t.unloaded_radius_m - load / (3.0 * t.reference_stiffness_n_per_m);
            let closed = -load / (3.0 * t.reference_stiffness_n_per_m) / r
                * (1.0 / (c + (1.0 - c) * 0.8) - 1.0);
            assert!((light.radius_change(axle, 0.8) - closed).abs() < 1e-12);
        }
        let rear = light.radius_change(Axle::Rear, 0.8);
        let front = light.radius_change(Axle::Front, 0.8);
        assert!(front < rear && rear < 0.0, "{front} {rear}");
        let loads = light.static_wheel_load_n(Axle::Rear) / light.static_wheel_load_n(Axle::Front);
        assert!(
            (rear / front - loads).abs() < 0.02,
            "{rear} {front} {loads}"
        );
    }

    #[test]
    fn tyre_sizes_read_as_marked() {
        let s: TyreSize = "205/55 R16".parse().unwrap();
        assert!((s.unloaded_radius_m() - (8.0 * 0.0254 + 0.205 * 0.55)).abs() < 1e-12);
        assert!((s.air_stiffness_n_per_m(230.0) - 190_000.0).abs() < 1e-6);
        for ok in [
            "205/55R16",
            "225/40 ZR18",
            "P215/60 R16",
            "LT245/75 R16",
            " 185/65 R15 ",
        ] {
            assert!(ok.parse::<TyreSize>().is_ok(), "{ok}");
        }
        for bad in [
            "205/55",
            "205 R16",
            "R16",
            "905/55 R16",
            "205/55 R40",
            "abc/55 R16",
            "",
        ] {
            let e = bad.parse::<TyreSize>().unwrap_err();
            assert!(e.to_string().contains("tyre size"), "{bad}: {e}");
        }
        // A bigger tyre at a higher pressure is stiffer; a run-flat stiffer again.
        let van: TyreSize = "215/65 R16".parse().unwrap();
        let t = TyreDescription {
            size: Some(van),
            ..TyreDescription::default()
        };
        let run_flat = TyreDescription {
            construction: Some(TyreConstruction::RunFlat),
            ..t.clone()
        };
        let stiffness =
            |t: &TyreDescription, p| t.at_placard(p, 4000.0).reference_stiffness_n_per_m;
        assert!(stiffness(&t, 380.0) > stiffness(&t, 230.0));
        assert!(stiffness(&run_flat, 230.0) > stiffness(&t, 230.0));
        assert_eq!(run_flat.at_placard(230.0, 4000.0).carcass_fraction, 0.32);
    }

    #[test]
    fn a_run_flat_tyre_moves_its_radius_less_per_kpa() {
        let with = |c| VehicleDescription {
            tyre: TyreDescription {
                size: Some("205/55 R16".parse().unwrap()),
                construction: Some(c),
                ..TyreDescription::default()
            },
            ..VehicleDescription::default()
        };
        let standard = with(TyreConstruction::Standard).radius_change(Axle::Front, 0.8);
        let run_flat = with(TyreConstruction::RunFlat).radius_change(Axle::Front, 0.8);
        assert!(run_flat > standard && run_flat < 0.0);
        assert!(run_flat / standard < 0.6, "{run_flat} vs {standard}");
    }

    #[test]
    fn an_axle_tyre_overrides_the_description_tyre_field_by_field() {
        let v = VehicleDescription {
            tyre: TyreDescription {
                size: Some("225/40 R18".parse().unwrap()),
                construction: Some(TyreConstruction::RunFlat),
                ..TyreDescription::default()
            },
            rear: AxleDescription {
                tyre: Some(TyreDescription {
                    size: Some("255/35 R18".parse().unwrap()),
                    ..TyreDescription::default()
                }),
                ..AxleDescription::default()
            },
            ..VehicleDescription::default()
        };
        v.check().unwrap();
        let rear = v.tyre_description(Axle::Rear);
        assert_eq!(rear.construction, Some(TyreConstruction::RunFlat));
        assert!(v.tyre(Axle::Rear).unloaded_radius_m != v.tyre(Axle::Front).unloaded_radius_m);
        // The explicit form describes the same car.
        let e = v.explicit();
        assert_eq!(e.tyre(Axle::Front), v.tyre(Axle::Front));
        assert_eq!(e.tyre(Axle::Rear), v.tyre(Axle::Rear));
        assert!((e.cg_to_front_axle_m() - v.cg_to_front_axle_m()).abs() < 1e-12);
    }

    #[test]
    fn bad_values_name_the_field() {
        let cases: [(VehicleDescription, &str); 5] = [
            (
                VehicleDescription {
                    front_weight_share: Some(0.9),
                    ..VehicleDescription::default()
                },
                "front_weight_share",
            ),
            (
                VehicleDescription {
                    rear: AxleDescription {
                        placard_pressure_kpa: 700.0,
                        ..AxleDescription::default()
                    },
                    ..VehicleDescription::default()
                },
                "rear.placard_pressure_kpa",
            ),
            (
                VehicleDescription {
                    curb_mass_kg: f64::NAN,
                    ..VehicleDescription::default()
                },
                "curb_mass_kg",
            ),
            (
                VehicleDescription {
                    cg_to_front_axle_m: Some(1.3),
                    front_weight_share: Some(0.5),
                    ..VehicleDescription::default()
                },
                "not both",
            ),
            (
                VehicleDescription {
                    tyre: TyreDescription {
                        carcass_fraction: Some(0.9),
                        ..TyreDescription::default()
                    },
                    ..VehicleDescription::default()
                },
                "tyre.carcass_fraction",
            ),
        ];
        for (v, name) in cases {
            let e = v.check().unwrap_err().to_string();
            assert!(e.contains(name), "{name}: {e}");
        }
    }
}
