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
}

/// The field names a map may use, with what they measure.
pub const FIELDS: [&str; 28] = [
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
            "deg" | "°" => (deg, 0.0),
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
        Quantity::Flag | Quantity::Gear => (1.0, 0.0),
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
}

impl Field {
    /// The field's signal in `sample`, as a number (SI; flags 0 or 1, gears as
    /// [`Gear::number`]).
    fn signal_in(&self, sample: &VehicleSample<'_>) -> Signal<f64> {
        let flag = |s: Signal<bool>| s.map(|b| if b { 1.0 } else { 0.0 });
        match self.target {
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
        }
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
}

/// Turns frames into samples through a compiled [`SignalMap`].
#[derive(Clone, Debug)]
pub struct SampleBuilder {
    db: Database,
    fields: Vec<Field>,
    latest: Vec<Option<Latest>>,
    /// Message index -> the fields it carries.
    routes: HashMap<usize, Vec<usize>>,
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
            routes.entry(mi).or_default().push(fields.len());
            fields.push(Field {
                target,
                quantity,
                signal: si,
                factor: factor * src.scale,
                offset,
                range: (s.min < s.max).then_some((s.min, s.max)),
                timeout_s: src.timeout_ms * 1e-3,
            });
        }
        Ok(SampleBuilder {
            latest: vec![None; fields.len()],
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
    /// stamped `time_s`: every field through its unit into its signal; an invalid field is
    /// sent as all ones (outside the DBC's range where it has one), an absent message not
    /// at all.
    pub fn encode(&self, sample: &VehicleSample<'_>, time_s: f64, out: &mut Vec<Frame>) {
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
                let Some(s) = m.signals.get(f.signal) else {
                    continue;
                };
                let raw = match signal.finite() {
                    Some(v) => s.raw_of((v - f.offset) / f.factor),
                    None => u64::MAX >> (64 - s.size),
                };
                s.insert(&mut frame.data, raw);
            }
            if any || mi == self.tick {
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
                for &fi in route {
                    let (Some(f), Some(slot)) = (fields.get(fi), latest.get_mut(fi)) else {
                        continue;
                    };
                    if !m.present(f.signal, data) {
                        continue;
                    }
                    let decoded = m.signals.get(f.signal).and_then(|s| s.decode(data));
                    let valid = match decoded {
                        None => {
                            self.stats.short += 1;
                            false
                        }
                        Some(v) => match f.range {
                            Some(range) if !within(v, range) => {
                                self.stats.out_of_range += 1;
                                false
                            }
                            _ => v.is_finite(),
                        },
                    };
                    *slot = Some(Latest {
                        value: decoded.map_or(f64::NAN, |v| v * f.factor + f.offset),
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
            }
        }
        s
    }
}

/// Whether `v` is inside the DBC's range (with a rounding margin).
fn within(v: f64, (lo, hi): (f64, f64)) -> bool {
    let margin = 1e-9 * lo.abs().max(hi.abs()).max(1.0);
    v >= lo - margin && v <= hi + margin
}
