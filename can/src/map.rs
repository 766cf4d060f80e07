//! The signal map: for each `VehicleSample` field, the DBC message and signal that carry it
//! and its unit; compiled against a [`Database`] into routes from messages to fields, and
//! [`SampleBuilder`], which turns decoded frames into samples in SI units.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use itpms_core::{Gear, Signal, VehicleSample, Wheel};
use serde::Deserialize;

use crate::dbc::{Database, MessageDef};
use crate::error::CanError;
use crate::log::Frame;

/// One field's source, as written in the map file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldSource {
    /// DBC message name.
    pub message: String,
    /// DBC signal name.
    pub signal: String,
    /// Unit of the decoded value (default: the DBC's unit).
    #[serde(default)]
    pub unit: Option<String>,
    /// After this long without a refresh the field is invalid, ms.
    #[serde(default = "default_timeout_ms")]
    pub timeout_ms: f64,
    /// Extra factor on the decoded value (e.g. -1 for an opposite sign convention).
    #[serde(default = "one")]
    pub scale: f64,
    /// A signal of the same message that carries the field's sign, the field's own signal
    /// its magnitude (VW's `LWI_VZ_Lenkradwinkel` beside `LWI_Lenkradwinkel`).
    #[serde(default)]
    pub sign: Option<String>,
    /// The raw value of `sign` that makes the field negative (default 1; 0 for the opposite
    /// convention).
    #[serde(default = "one_u64")]
    pub sign_negative: u64,
    /// The field is invalid while this signal of the same message has this raw value (a
    /// qualifier bit such as VW's `ESP_QBit_Gierrate`).
    #[serde(default)]
    pub invalid_if: Option<Condition>,
    /// The field is valid only while this signal of the same message has this raw value (a
    /// validity flag).
    #[serde(default)]
    pub valid_if: Option<Condition>,
    /// Raw values of the field's own signal that mean "no value" (sentinels such as all
    /// ones).
    #[serde(default)]
    pub invalid_raw: Vec<u64>,
    /// Wheel pulse counters (`wheel_pulses_*`): the sensor wheel's teeth (pulses per
    /// revolution).
    #[serde(default)]
    pub teeth: Option<f64>,
    /// Wheel pulse counters: the count after which the counter wraps to 0 (default: two to
    /// the signal's length).
    #[serde(default)]
    pub modulus: Option<u64>,
    /// Whether a value outside the DBC's `[min|max]` is invalid (default true; false for
    /// DBCs whose ranges are wrong, such as opendbc's Toyota `KINEMATICS`).
    #[serde(default = "yes")]
    pub use_dbc_range: bool,
}

fn yes() -> bool {
    true
}

/// A condition on another signal of the same message: it has the raw value `value`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// DBC signal name.
    pub signal: String,
    /// Its raw value (default 1).
    #[serde(default = "one_u64")]
    pub value: u64,
}

/// The end-to-end protection of one message: an alive counter that must advance, a
/// checksum that must hold. A frame that fails either is dropped and counted.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MessageCheck {
    /// The alive counter's signal: a frame whose counter equals the previous frame's
    /// (stuck or repeated) is dropped; a jump (frames lost) is accepted.
    #[serde(default)]
    pub counter: Option<String>,
    /// The checksum's signal, checked with `crc`.
    #[serde(default)]
    pub checksum: Option<String>,
    /// The CRC-8 the checksum is (needed with `checksum`).
    #[serde(default)]
    pub crc: Option<Crc8>,
}

/// A CRC-8 as the AUTOSAR E2E profiles use it: over the message's data bytes but the
/// checksum's own, then the data identifier, MSB first, no reflection.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Crc8 {
    /// Polynomial (0x2F for AUTOSAR's CRC-8H2F, 0x1D for SAE J1850).
    pub poly: u8,
    /// Initial value (default 0xFF).
    #[serde(default = "all_ones")]
    pub init: u8,
    /// Final XOR (default 0xFF).
    #[serde(default = "all_ones")]
    pub xor_out: u8,
    /// Data identifiers, one per counter value (taken at the counter modulo their number;
    /// one value for all; none: no data identifier).
    #[serde(default)]
    pub data_ids: Vec<u8>,
}

impl Crc8 {
    /// The CRC of `data` but the bytes `skip` (first, last), then the data identifier for
    /// `counter`.
    ///
    /// ```
    /// use itpms_can::Crc8;
    /// // AUTOSAR's CRC-8H2F check value: "123456789" gives 0xDF.
    /// let crc = Crc8 { poly: 0x2F, init: 0xFF, xor_out: 0xFF, data_ids: vec![] };
    /// assert_eq!(crc.compute(b"123456789", None, 0), 0xDF);
    /// ```
    pub fn compute(&self, data: &[u8], skip: Option<(usize, usize)>, counter: u64) -> u8 {
        let mut crc = self.init;
        let mut step = |b: u8| {
            crc ^= b;
            for _ in 0..8 {
                crc = if crc & 0x80 != 0 {
                    (crc << 1) ^ self.poly
                } else {
                    crc << 1
                };
            }
        };
        for (i, &b) in data.iter().enumerate() {
            if skip.is_none_or(|(a, z)| i < a || i > z) {
                step(b);
            }
        }
        if !self.data_ids.is_empty() {
            let k = (counter % self.data_ids.len() as u64) as usize;
            if let Some(&id) = self.data_ids.get(k) {
                step(id);
            }
        }
        crc ^ self.xor_out
    }
}

fn one_u64() -> u64 {
    1
}

fn all_ones() -> u8 {
    0xFF
}

fn default_timeout_ms() -> f64 {
    100.0
}

fn one() -> f64 {
    1.0
}

/// A signal map file.
///
/// ```toml
/// tick = "WHEEL_SPEEDS"        # each of its frames makes one sample
/// rolling_radius_m = 0.31      # for wheel speeds in km/h, m/s or mph
///
/// [fields.wheel_speed_fl]
/// message = "WHEEL_SPEEDS"
/// signal = "WHEEL_SPEED_FL"
/// unit = "km/h"
/// timeout_ms = 50
/// ```
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalMap {
    /// The message whose every frame makes one sample (the wheel speeds, usually).
    pub tick: String,
    /// Rolling radius turning a wheel's linear speed into its angular speed, m.
    #[serde(default)]
    pub rolling_radius_m: Option<f64>,
    /// Field name -> source (see [`FIELDS`]).
    pub fields: BTreeMap<String, FieldSource>,
    /// Message name -> its alive counter and checksum (off unless configured).
    #[serde(default)]
    pub messages: BTreeMap<String, MessageCheck>,
}

/// What a field measures, which fixes the units it accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Quantity {
    WheelSpeed,
    Angle,
    AngularRate,
    Acceleration,
    Speed,
    Temperature,
    Length,
    Flag,
    Gear,
    Pulses,
}

/// Where a field goes in the sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    WheelSpeed(Wheel),
    Steering,
    YawRate,
    AccelLat,
    AccelLong,
    VehicleSpeed,
    Brake,
    Abs,
    Esc,
    Gear,
    Door,
    Gps,
    Ambient,
    ChassisAccel(Wheel),
    Deflection(Wheel),
    RoadInput(Wheel),
    WheelAngle(Wheel),
}

/// The field names a map may use, with what they measure.
pub const FIELDS: [&str; 32] = [
    "wheel_speed_fl",
    "wheel_speed_fr",
    "wheel_speed_rl",
    "wheel_speed_rr",
    "steering_wheel_angle",
    "yaw_rate",
    "accel_lat",
    "accel_long",
    "vehicle_speed",
    "brake_active",
    "abs_active",
    "esc_active",
    "gear",
    "door_open",
    "gps_speed",
    "ambient_temperature",
    "chassis_accel_fl",
    "chassis_accel_fr",
    "chassis_accel_rl",
    "chassis_accel_rr",
    "suspension_deflection_fl",
    "suspension_deflection_fr",
    "suspension_deflection_rl",
    "suspension_deflection_rr",
    "road_input_fl",
    "road_input_fr",
    "road_input_rl",
    "road_input_rr",
    "wheel_pulses_fl",
    "wheel_pulses_fr",
    "wheel_pulses_rl",
    "wheel_pulses_rr",
];

fn target_of(name: &str) -> Option<(Target, Quantity)> {
    let wheel = |suffix: &str| match suffix {
        "fl" => Some(Wheel::FL),
        "fr" => Some(Wheel::FR),
        "rl" => Some(Wheel::RL),
        "rr" => Some(Wheel::RR),
        _ => None,
    };
    if let Some(w) = name.strip_prefix("wheel_speed_").and_then(wheel) {
        return Some((Target::WheelSpeed(w), Quantity::WheelSpeed));
    }
    if let Some(w) = name.strip_prefix("chassis_accel_").and_then(wheel) {
        return Some((Target::ChassisAccel(w), Quantity::Acceleration));
    }
    if let Some(w) = name.strip_prefix("suspension_deflection_").and_then(wheel) {
        return Some((Target::Deflection(w), Quantity::Length));
    }
    if let Some(w) = name.strip_prefix("road_input_").and_then(wheel) {
        return Some((Target::RoadInput(w), Quantity::Length));
    }
    if let Some(w) = name.strip_prefix("wheel_pulses_").and_then(wheel) {
        return Some((Target::WheelAngle(w), Quantity::Pulses));
    }
    Some(match name {
        "steering_wheel_angle" => (Target::Steering, Quantity::Angle),
        "yaw_rate" => (Target::YawRate, Quantity::AngularRate),
        "accel_lat" => (Target::AccelLat, Quantity::Acceleration),
        "accel_long" => (Target::AccelLong, Quantity::Acceleration),
        "vehicle_speed" => (Target::VehicleSpeed, Quantity::Speed),
        "brake_active" => (Target::Brake, Quantity::Flag),
        "abs_active" => (Target::Abs, Quantity::Flag),
        "esc_active" => (Target::Esc, Quantity::Flag),
        "gear" => (Target::Gear, Quantity::Gear),
        "door_open" => (Target::Door, Quantity::Flag),
        "gps_speed" => (Target::Gps, Quantity::Speed),
        "ambient_temperature" => (Target::Ambient, Quantity::Temperature),
        _ => return None,
    })
}

/// `(factor, offset)` to SI of `unit` for `quantity`, or `None` if it does not fit. Wheel
/// speeds in linear units need the rolling radius.
fn to_si(quantity: Quantity, unit: &str, radius: Option<f64>) -> Option<(f64, f64)> {
    let u = unit.trim().to_ascii_lowercase().replace(' ', "");
    // The ASAM-style unit names of VW group DBCs (`Unit_KiloMeterPerHour`).
    let u = match u.as_str() {
        "unit_kilometerperhour" => "km/h".to_string(),
        "unit_meterpersecond" | "unit_meterpersecon" => "m/s".to_string(),
        "unit_degreofarc" => "deg".to_string(),
        "unit_degreofarcpersecon" | "unit_degreofarcpersecond" => "deg/s".to_string(),
        "unit_meterperseconsquar" | "unit_meterpersecondsquare" => "m/s^2".to_string(),
        "unit_forceofgravi" | "unit_forceofgravity" => "g".to_string(),
        "unit_degreofcelsi" | "unit_degreeofcelsius" => "degc".to_string(),
        "unit_milliminute" | "unit_minutinver" => "rpm".to_string(),
        "unit_millimeter" | "unit_millimete" => "mm".to_string(),
        "unit_meter" => "m".to_string(),
        _ => u,
    };
    let deg = std::f64::consts::PI / 180.0;
    let linear = |u: &str| match u {
        "m/s" | "mps" => Some(1.0),
        "km/h" | "kph" | "kmh" => Some(1.0 / 3.6),
        "mph" => Some(0.44704),
        _ => None,
    };
    Some(match quantity {
        Quantity::WheelSpeed => match u.as_str() {
            "rad/s" | "radps" => (1.0, 0.0),
            "rpm" | "1/min" => (2.0 * std::f64::consts::PI / 60.0, 0.0),
            "deg/s" => (deg, 0.0),
            other => (linear(other)? / radius?, 0.0),
        },
        Quantity::Angle => match u.as_str() {
            "rad" => (1.0, 0.0),
            "deg" | "°" | "degrees" | "degree" => (deg, 0.0),
            _ => return None,
        },
        Quantity::AngularRate => match u.as_str() {
            "rad/s" => (1.0, 0.0),
            "deg/s" | "°/s" => (deg, 0.0),
            _ => return None,
        },
        Quantity::Acceleration => match u.as_str() {
            "m/s^2" | "m/s2" | "m/s²" | "mps2" => (1.0, 0.0),
            "g" => (9.806_65, 0.0),
            _ => return None,
        },
        Quantity::Speed => (linear(&u)?, 0.0),
        Quantity::Temperature => match u.as_str() {
            "k" => (1.0, 0.0),
            "degc" | "°c" | "c" => (1.0, 273.15),
            "degf" | "°f" | "f" => (5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0),
            _ => return None,
        },
        Quantity::Length => match u.as_str() {
            "m" => (1.0, 0.0),
            "mm" => (1e-3, 0.0),
            "cm" => (1e-2, 0.0),
            _ => return None,
        },
        // Flags and gears are read as numbers whatever the DBC calls their unit.
        Quantity::Flag | Quantity::Gear | Quantity::Pulses => (1.0, 0.0),
    })
}

#[derive(Clone, Debug, PartialEq)]
struct Field {
    target: Target,
    quantity: Quantity,
    signal: usize,
    factor: f64,
    offset: f64,
    range: Option<(f64, f64)>,
    timeout_s: f64,
    /// The sign signal and its raw value for negative.
    sign: Option<(usize, u64)>,
    /// Invalid while this signal has this raw value.
    invalid_if: Option<(usize, u64)>,
    /// Valid only while this signal has this raw value.
    valid_if: Option<(usize, u64)>,
    invalid_raw: Vec<u64>,
    /// A wheel pulse counter: (radians per count, the counter's modulus).
    pulses: Option<(f64, u64)>,
}

/// A wheel pulse counter's state: its last raw count, when it came, and the rotation
/// counted so far.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PulseCount {
    raw: u64,
    time_s: f64,
    angle_rad: f64,
}

impl PulseCount {
    /// Takes a new raw count at `t`; returns the rotation so far and whether it is
    /// continuous (false after a gap longer than `timeout_s`, over which wraps may have been
    /// missed: the count goes on from the new value).
    fn update(
        state: &mut Option<PulseCount>,
        raw: u64,
        t: f64,
        (rad_per_count, modulus): (f64, u64),
        timeout_s: f64,
    ) -> (f64, bool) {
        match state {
            Some(p) if t - p.time_s <= timeout_s => {
                let step = (raw + modulus - p.raw % modulus) % modulus;
                p.angle_rad += step as f64 * rad_per_count;
                p.raw = raw;
                p.time_s = t;
                (p.angle_rad, true)
            }
            Some(p) => {
                p.raw = raw;
                p.time_s = t;
                (p.angle_rad, false)
            }
            None => {
                *state = Some(PulseCount {
                    raw,
                    time_s: t,
                    angle_rad: 0.0,
                });
                (0.0, true)
            }
        }
    }
}

/// A message's compiled end-to-end check.
#[derive(Clone, Debug, PartialEq)]
struct Check {
    counter: Option<usize>,
    checksum: Option<(usize, Crc8)>,
    /// The last accepted counter value.
    last: Option<u64>,
    /// The counter value the next encoded frame carries.
    next: u64,
}

impl Check {
    /// Whether a frame of `m` with `data` passes; counts the failure in `stats`.
    fn accept(&mut self, m: &MessageDef, data: &[u8], stats: &mut BuildStats) -> bool {
        let counter = self
            .counter
            .and_then(|i| m.signals.get(i))
            .and_then(|s| s.raw(data));
        if let Some((ci, crc)) = &self.checksum {
            let Some(s) = m.signals.get(*ci) else {
                return false;
            };
            let ok = s.raw(data).is_some_and(|got| {
                got == u64::from(crc.compute(data, Some(s.byte_span()), counter.unwrap_or(0)))
            });
            if !ok {
                stats.checksum_failed += 1;
                return false;
            }
        }
        if self.counter.is_some() {
            if counter.is_none() || counter == self.last {
                stats.counter_stuck += 1;
                return false;
            }
            self.last = counter;
        }
        true
    }

    /// Writes the counter and the checksum into an encoded frame of `m`.
    fn seal(&mut self, m: &MessageDef, data: &mut [u8]) {
        let counter = self.next;
        if let Some(s) = self.counter.and_then(|i| m.signals.get(i)) {
            let modulus = 1u64 << s.size.min(63);
            s.insert(data, counter % modulus);
            self.next = (counter + 1) % modulus;
        }
        if let Some((ci, crc)) = &self.checksum
            && let Some(s) = m.signals.get(*ci)
        {
            let value = crc.compute(data, Some(s.byte_span()), counter);
            s.insert(data, u64::from(value));
        }
    }
}

/// The signal of the sample field `name` (one of [`FIELDS`]) in `sample`, as a number (SI;
/// flags 0 or 1, gears as [`Gear::number`]); `None` for a name that is not a field.
///
/// ```
/// use itpms_can::field_signal;
/// use itpms_core::{Signal, VehicleSample};
/// let s = VehicleSample { yaw_rate_radps: Signal::Valid(0.1), ..Default::default() };
/// assert_eq!(field_signal(&s, "yaw_rate"), Some(Signal::Valid(0.1)));
/// assert_eq!(field_signal(&s, "gps_speed"), Some(Signal::Absent));
/// assert_eq!(field_signal(&s, "nope"), None);
/// ```
pub fn field_signal(sample: &VehicleSample<'_>, name: &str) -> Option<Signal<f64>> {
    target_of(name).map(|(target, _)| target_signal(target, sample))
}

impl Field {
    /// The field's signal in `sample`.
    fn signal_in(&self, sample: &VehicleSample<'_>) -> Signal<f64> {
        target_signal(self.target, sample)
    }
}

fn target_signal(target: Target, sample: &VehicleSample<'_>) -> Signal<f64> {
    let flag = |s: Signal<bool>| s.map(|b| if b { 1.0 } else { 0.0 });
    match target {
        Target::WheelSpeed(w) => sample.wheel_speed_radps[w],
        Target::Steering => sample.steering_wheel_angle_rad,
        Target::YawRate => sample.yaw_rate_radps,
        Target::AccelLat => sample.accel_lat_mps2,
        Target::AccelLong => sample.accel_long_mps2,
        Target::VehicleSpeed => sample.vehicle_speed_mps,
        Target::Brake => flag(sample.brake_active),
        Target::Abs => flag(sample.abs_active),
        Target::Esc => flag(sample.esc_active),
        Target::Door => flag(sample.door_open),
        Target::Gear => sample.gear.map(|g| f64::from(g.number())),
        Target::Gps => sample.gps_speed_mps,
        Target::Ambient => sample.ambient_temperature_k,
        Target::ChassisAccel(w) => sample.chassis_accel_mps2[w],
        Target::Deflection(w) => sample.suspension_deflection_m[w],
        Target::RoadInput(w) => sample.road_input_m[w],
        Target::WheelAngle(w) => sample.wheel_angle_rad[w],
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Latest {
    value: f64,
    time_s: f64,
    valid: bool,
}

/// What a [`SampleBuilder`] has seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BuildStats {
    /// Frames given.
    pub frames: u64,
    /// Frames of messages the map does not use (or the DBC does not know).
    pub ignored: u64,
    /// Mapped signals a frame was too short for (they became invalid).
    pub short: u64,
    /// Mapped values outside the DBC's range (they became invalid).
    pub out_of_range: u64,
    /// Samples made.
    pub samples: u64,
    /// Of those, samples made without the tick message (it had stopped coming).
    pub stand_in: u64,
    /// Frames dropped because their alive counter had not advanced (stuck or repeated).
    pub counter_stuck: u64,
    /// Frames dropped because their checksum failed.
    pub checksum_failed: u64,
    /// Mapped values invalid by their qualifier, validity flag or sentinel raw value.
    pub qualified_invalid: u64,
}

/// Turns frames into samples through a compiled [`SignalMap`].
#[derive(Clone, Debug)]
pub struct SampleBuilder {
    db: Database,
    fields: Vec<Field>,
    latest: Vec<Option<Latest>>,
    /// Message index -> the fields it carries.
    routes: HashMap<usize, Vec<usize>>,
    /// Message index -> its end-to-end check.
    checks: HashMap<usize, Check>,
    /// Each field's pulse count (pulse counter fields only).
    pulse_counts: Vec<Option<PulseCount>>,
    tick: usize,
    t0: Option<f64>,
    stats: BuildStats,
    /// Time of the last tick-message frame and of the last sample made, s.
    last_tick_s: f64,
    last_sample_s: f64,
    /// The usual time between tick-message frames, s (NaN until two were seen).
    tick_period_s: f64,
}

impl SignalMap {
    /// Parses a map file (TOML); an error names the key.
    pub fn parse(text: &str) -> Result<Self, CanError> {
        toml::from_str(text).map_err(|e| CanError::Map {
            field: "file".into(),
            message: e.to_string().trim().replace('\n', " "),
        })
    }

    /// Reads and parses a map file.
    pub fn from_file(path: &Path) -> Result<Self, CanError> {
        let text = std::fs::read_to_string(path).map_err(|e| CanError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::parse(&text)
    }
}

/// The index of signal `name` of message `m`, or an error for `field` naming it.
fn signal_index(m: &MessageDef, field: &str, name: &str) -> Result<usize, CanError> {
    m.signals
        .iter()
        .position(|s| s.name == name)
        .ok_or_else(|| CanError::Map {
            field: field.into(),
            message: format!("message `{}` has no signal `{name}`", m.name),
        })
}

fn resolve<'a>(
    db: &'a Database,
    field: &str,
    message: &str,
) -> Result<(usize, &'a MessageDef), CanError> {
    db.message_by_name(message).ok_or_else(|| CanError::Map {
        field: field.into(),
        message: format!("the DBC has no message `{message}`"),
    })
}

impl SampleBuilder {
    /// Compiles `map` against `db`: every field name known, every message and signal in the
    /// DBC, every unit fitting its field. An error names the field and what is wrong.
    pub fn new(db: Database, map: &SignalMap) -> Result<Self, CanError> {
        let (tick, _) = resolve(&db, "tick", &map.tick)?;
        let mut fields = Vec::new();
        let mut routes: HashMap<usize, Vec<usize>> = HashMap::new();
        for (name, src) in &map.fields {
            let err = |message: String| CanError::Map {
                field: name.clone(),
                message,
            };
            let (target, quantity) = target_of(name)
                .ok_or_else(|| err(format!("not a sample field (one of {})", FIELDS.join(", "))))?;
            let (mi, m) = resolve(&db, name, &src.message)?;
            let (si, s) = m
                .signals
                .iter()
                .enumerate()
                .find(|(_, s)| s.name == src.signal)
                .ok_or_else(|| {
                    err(format!(
                        "message `{}` has no signal `{}`",
                        src.message, src.signal
                    ))
                })?;
            let unit = src.unit.clone().unwrap_or_else(|| s.unit.clone());
            let (factor, offset) =
                to_si(quantity, &unit, map.rolling_radius_m).ok_or_else(|| {
                    err(
                        if quantity == Quantity::WheelSpeed && map.rolling_radius_m.is_none() {
                            format!("unit `{unit}` needs rolling_radius_m, or is not a speed")
                        } else {
                            format!("unit `{unit}` does not fit this field")
                        },
                    )
                })?;
            if !(src.timeout_ms.is_finite() && src.timeout_ms > 0.0) {
                return Err(err(format!(
                    "timeout_ms {} must be positive",
                    src.timeout_ms
                )));
            }
            if !src.scale.is_finite() {
                return Err(err("scale must be finite".into()));
            }
            let cond = |c: &Option<Condition>| -> Result<Option<(usize, u64)>, CanError> {
                c.as_ref()
                    .map(|c| Ok((signal_index(m, name, &c.signal)?, c.value)))
                    .transpose()
            };
            let sign = src
                .sign
                .as_ref()
                .map(|g| Ok::<_, CanError>((signal_index(m, name, g)?, src.sign_negative)))
                .transpose()?;
            let pulses = if quantity == Quantity::Pulses {
                let teeth = src
                    .teeth
                    .filter(|t| t.is_finite() && *t > 0.0)
                    .ok_or_else(|| {
                        err("a pulse counter needs `teeth` (pulses per revolution)".into())
                    })?;
                let modulus = src.modulus.unwrap_or(1u64 << s.size.min(63));
                if modulus < 2 {
                    return Err(err(format!("modulus {modulus} must be at least 2")));
                }
                Some((2.0 * std::f64::consts::PI / teeth, modulus))
            } else {
                None
            };
            routes.entry(mi).or_default().push(fields.len());
            fields.push(Field {
                pulses,
                target,
                quantity,
                signal: si,
                factor: factor * src.scale,
                offset,
                range: (src.use_dbc_range && s.min < s.max).then_some((s.min, s.max)),
                timeout_s: src.timeout_ms * 1e-3,
                sign,
                invalid_if: cond(&src.invalid_if)?,
                valid_if: cond(&src.valid_if)?,
                invalid_raw: src.invalid_raw.clone(),
            });
        }
        let mut checks = HashMap::new();
        for (name, check) in &map.messages {
            let field = format!("messages.{name}");
            let (mi, m) = resolve(&db, &field, name)?;
            let counter = check
                .counter
                .as_ref()
                .map(|c| signal_index(m, &field, c))
                .transpose()?;
            let checksum = match (&check.checksum, &check.crc) {
                (Some(c), Some(crc)) => Some((signal_index(m, &field, c)?, crc.clone())),
                (None, None) => None,
                (Some(_), None) => {
                    return Err(CanError::Map {
                        field,
                        message: "a checksum needs its crc (poly, init, xor_out, data_ids)".into(),
                    });
                }
                (None, Some(_)) => {
                    return Err(CanError::Map {
                        field,
                        message: "crc without the checksum signal it checks".into(),
                    });
                }
            };
            checks.insert(
                mi,
                Check {
                    counter,
                    checksum,
                    last: None,
                    next: 0,
                },
            );
        }
        Ok(SampleBuilder {
            checks,
            latest: vec![None; fields.len()],
            pulse_counts: vec![None; fields.len()],
            db,
            fields,
            routes,
            tick,
            t0: None,
            stats: BuildStats::default(),
            last_tick_s: f64::NAN,
            last_sample_s: f64::NAN,
            tick_period_s: f64::NAN,
        })
    }

    /// The database.
    pub fn database(&self) -> &Database {
        &self.db
    }

    /// What was seen so far.
    pub fn stats(&self) -> BuildStats {
        self.stats
    }

    /// Encodes `sample` as the frames of the mapped messages (the tick message last), each
    /// stamped `time_s`: every field through its unit into its signal (a magnitude and its
    /// sign signal where the map says so, the qualifier and validity flag set to say valid);
    /// an invalid field is sent as its first sentinel, or its qualifier set, or all ones
    /// (outside the DBC's range where it has one); an absent message not at all. Alive
    /// counters advance by one per frame and checksums are computed.
    pub fn encode(&mut self, sample: &VehicleSample<'_>, time_s: f64, out: &mut Vec<Frame>) {
        out.clear();
        let mut order: Vec<usize> = self
            .routes
            .keys()
            .copied()
            .filter(|&m| m != self.tick)
            .collect();
        order.sort_unstable();
        order.push(self.tick);
        for mi in order {
            let (Some(route), Some(m)) = (self.routes.get(&mi), self.db.messages().get(mi)) else {
                continue;
            };
            let mut frame = Frame {
                time_s,
                id: m.id,
                extended: m.extended,
                len: m.size.min(64) as u8,
                ..Frame::default()
            };
            let mut any = false;
            for f in route.iter().filter_map(|&fi| self.fields.get(fi)) {
                let signal = f.signal_in(sample);
                if !signal.is_present() {
                    continue;
                }
                any = true;
                write_field(f, m, signal.finite(), &mut frame.data);
            }
            if any || mi == self.tick {
                if let Some(check) = self.checks.get_mut(&mi) {
                    let len = usize::from(frame.len);
                    check.seal(m, frame.data.get_mut(..len).unwrap_or(&mut []));
                }
                out.push(frame);
            }
        }
    }

    /// Takes one frame; returns a sample when it is a frame of the tick message. Sample
    /// times are seconds since the first frame.
    ///
    /// When the tick message stops coming (three of its periods without a frame), the
    /// other messages' frames make a sample every tick period instead, the tick message's
    /// fields invalid once past their timeout: the supervisor goes on running and sees the
    /// loss.
    pub fn push(&mut self, frame: &Frame) -> Option<VehicleSample<'static>> {
        self.stats.frames += 1;
        let t0 = *self.t0.get_or_insert(frame.time_s);
        let t = frame.time_s - t0;
        let Some(mi) = self.db.index_of(frame.id, frame.extended) else {
            self.stats.ignored += 1;
            return None;
        };
        let (routes, fields, latest, db) = (&self.routes, &self.fields, &mut self.latest, &self.db);
        match (routes.get(&mi), db.messages().get(mi)) {
            (Some(route), Some(m)) if !frame.remote => {
                let data = frame.payload();
                if let Some(check) = self.checks.get_mut(&mi)
                    && !check.accept(m, data, &mut self.stats)
                {
                    return None;
                }
                for &fi in route {
                    let (Some(f), Some(slot)) = (fields.get(fi), latest.get_mut(fi)) else {
                        continue;
                    };
                    if !m.present(f.signal, data) {
                        continue;
                    }
                    let (mut value, mut valid) = read_field(f, m, data, &mut self.stats);
                    if let (Some(pulses), Some(count)) = (f.pulses, self.pulse_counts.get_mut(fi)) {
                        if valid {
                            let raw = m
                                .signals
                                .get(f.signal)
                                .and_then(|s| s.raw(data))
                                .unwrap_or(0);
                            (value, valid) = PulseCount::update(count, raw, t, pulses, f.timeout_s);
                        } else if let Some(c) = count {
                            value = c.angle_rad;
                        }
                    }
                    *slot = Some(Latest {
                        value,
                        time_s: t,
                        valid,
                    });
                }
            }
            _ if mi != self.tick => self.stats.ignored += 1,
            _ => {}
        }
        let stand_in = mi != self.tick
            && t - self.last_tick_s > 3.0 * self.tick_period_s
            && t - self.last_sample_s >= self.tick_period_s;
        if mi == self.tick {
            let dt = t - self.last_tick_s;
            if dt > 0.0 && dt < 1.0 {
                self.tick_period_s = if self.tick_period_s.is_nan() {
                    dt
                } else {
                    self.tick_period_s + 0.05 * (dt - self.tick_period_s)
                };
            }
            self.last_tick_s = t;
        } else if !stand_in {
            return None;
        } else {
            self.stats.stand_in += 1;
        }
        self.stats.samples += 1;
        self.last_sample_s = t;
        Some(self.sample(t))
    }

    fn sample(&self, t: f64) -> VehicleSample<'static> {
        let mut s = VehicleSample {
            time_s: t,
            ..VehicleSample::default()
        };
        for (f, l) in self.fields.iter().zip(&self.latest) {
            let value = match l {
                None => Signal::Absent,
                Some(l) if !l.valid || t - l.time_s > f.timeout_s => Signal::Invalid,
                Some(l) => Signal::Valid(l.value),
            };
            let flag = value.map(|v| v != 0.0);
            match f.target {
                Target::WheelSpeed(w) => s.wheel_speed_radps[w] = value,
                Target::Steering => s.steering_wheel_angle_rad = value,
                Target::YawRate => s.yaw_rate_radps = value,
                Target::AccelLat => s.accel_lat_mps2 = value,
                Target::AccelLong => s.accel_long_mps2 = value,
                Target::VehicleSpeed => s.vehicle_speed_mps = value,
                Target::Brake => s.brake_active = flag,
                Target::Abs => s.abs_active = flag,
                Target::Esc => s.esc_active = flag,
                Target::Door => s.door_open = flag,
                Target::Gear => s.gear = value.and_then(Gear::from_number),
                Target::Gps => s.gps_speed_mps = value,
                Target::Ambient => s.ambient_temperature_k = value,
                Target::ChassisAccel(w) => s.chassis_accel_mps2[w] = value,
                Target::Deflection(w) => s.suspension_deflection_m[w] = value,
                Target::RoadInput(w) => s.road_input_m[w] = value,
                Target::WheelAngle(w) => s.wheel_angle_rad[w] = value,
            }
        }
        s
    }
}

/// Writes a field's value (`None`: invalid) into a frame of `m`.
fn write_field(f: &Field, m: &MessageDef, value: Option<f64>, data: &mut [u8]) {
    let Some(s) = m.signals.get(f.signal) else {
        return;
    };
    let set = |i: usize, raw: u64, data: &mut [u8]| {
        if let Some(q) = m.signals.get(i) {
            q.insert(data, raw);
        }
    };
    // The other raw value of a one-bit flag (for wider ones, 0 or 1).
    let other = |v: u64| u64::from(v == 0);
    // The raw bits of a valid value: a rotation as the counter's count, else the value in
    // the signal's unit (its magnitude, with the sign bit set, for a sign signal).
    let raw = value.map(|v| match f.pulses {
        Some((rad_per_count, modulus)) => {
            (v / rad_per_count).floor().rem_euclid(modulus as f64) as u64
        }
        None => {
            let phys = (v - f.offset) / f.factor;
            if let Some((i, negative)) = f.sign {
                set(
                    i,
                    if phys < 0.0 {
                        negative
                    } else {
                        other(negative)
                    },
                    data,
                );
            }
            s.raw_of(if f.sign.is_some() { phys.abs() } else { phys })
        }
    });
    let valid = raw.is_some();
    let all_ones = u64::MAX >> (64 - s.size);
    s.insert(
        data,
        raw.unwrap_or_else(|| f.invalid_raw.first().copied().unwrap_or(all_ones)),
    );
    if let Some((i, v)) = f.invalid_if {
        set(i, if valid { other(v) } else { v }, data);
    }
    if let Some((i, v)) = f.valid_if {
        set(i, if valid { v } else { other(v) }, data);
    }
}

/// A field's value in a frame of `m` (SI) and whether it is valid: the signal's
/// magnitude, signed by the sign signal, checked against the DBC's range, the sentinels,
/// the qualifier and the validity flag.
fn read_field(f: &Field, m: &MessageDef, data: &[u8], stats: &mut BuildStats) -> (f64, bool) {
    let raw_of = |i: usize| m.signals.get(i).and_then(|s| s.raw(data));
    let Some(s) = m.signals.get(f.signal) else {
        return (f64::NAN, false);
    };
    let Some(raw) = s.raw(data) else {
        stats.short += 1;
        return (f64::NAN, false);
    };
    let qualified = f.invalid_raw.contains(&raw)
        || f.invalid_if
            .is_some_and(|(i, v)| raw_of(i).is_none_or(|r| r == v))
        || f.valid_if.is_some_and(|(i, v)| raw_of(i) != Some(v));
    if qualified {
        stats.qualified_invalid += 1;
        return (f64::NAN, false);
    }
    let magnitude = s.physical(raw);
    if f.range.is_some_and(|range| !within(magnitude, range)) {
        stats.out_of_range += 1;
        return (f64::NAN, false);
    }
    let sign = match f.sign {
        None => 1.0,
        Some((i, negative)) => match raw_of(i) {
            Some(r) if r == negative => -1.0,
            Some(_) => 1.0,
            None => {
                stats.short += 1;
                return (f64::NAN, false);
            }
        },
    };
    let value = sign * magnitude * f.factor + f.offset;
    (value, value.is_finite())
}

/// Whether `v` is inside the DBC's range (with a rounding margin).
fn within(v: f64, (lo, hi): (f64, f64)) -> bool {
    let margin = 1e-9 * lo.abs().max(hi.abs()).max(1.0);
    v >= lo - margin && v <= hi + margin
}
