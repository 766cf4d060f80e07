//! Faults and events: what happens to the vehicle during a run, parsed from specs such as
//! `puncture:fl:-20%@600s/60s`.
//!
//! Spec grammar (times take `s`, `min` or `h`; a ramp `/DURATION` is optional):
//!
//! | spec | meaning |
//! |---|---|
//! | `puncture:WHEELS:-P%@T/RAMP` | air loss of P % on the wheels (`fl`, `fl+rr`, `all`) from T over RAMP |
//! | `diffusion:-P%@T/RAMP` | slow air loss of P % on all four wheels |
//! | `spring:WHEEL:-P%@T/RAMP` | spring stiffness down by P % at a corner |
//! | `damper:WHEEL:-P%@T/RAMP` | damper coefficient down by P % at a corner |
//! | `load:+KGkg[:WHERE]@T` | load added (or removed with `-`) at the first standstill from T; WHERE is `center` (default), `front`, `rear`, `trunk`, `left`, `right`, `hitch` or a wheel (`fl`) |
//! | `trailer:+KGkg@T` | a trailer hitched at the first standstill from T (8 % of its mass on the hitch; its inertia, rolling resistance and drag pull) |
//! | `reset@T` | tyres re-inflated to placard at the first standstill from T, then the driver presses reset |
//! | `tyre-change:WHEELS@T` | new tyres (new manufacturing spread) at placard pressure, then reset |
//! | `stop@T/D` | the driver stops for D |
//! | `ignition-off@T/D` | the driver stops, switches off for D, and drives on |
//! | `sensor:SIGNAL:MODE@T/D` | sensor fault for D: SIGNAL `wheel_speed_fl` (fr, rl, rr; the CAN signal and its high-rate one), `steering`, `yaw_rate`, `accel_lat`, `accel_long`, `gps`, `chassis_accel_fl` (...); MODE `dropout`, `stuck`, `noise`, `spikes`, `nan`, `inf` or `bias` |
//! | `clock:MODE@T/D` | the bus timestamps fail for D: MODE `repeat` (frozen at T), `jump` (10 min ahead, back at the end) or `backwards` (1 min behind, caught up at the end) |

use std::str::FromStr;

use itpms_core::{Wheel, WheelSet};

use crate::SimError;

/// Where added load sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoadPlace {
    /// At the centre of gravity.
    Center,
    /// On the front seats.
    Front,
    /// On the rear seats.
    Rear,
    /// In the trunk, behind the rear axle.
    Trunk,
    /// On the left side.
    Left,
    /// On the right side.
    Right,
    /// On the tow hitch (vertical hitch load).
    Hitch,
    /// Right above one wheel.
    Corner(Wheel),
}

/// A sensor that can fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorId {
    /// One wheel's CAN wheel speed.
    WheelSpeed(Wheel),
    /// Steering-wheel angle.
    Steering,
    /// Yaw rate.
    YawRate,
    /// Lateral acceleration.
    AccelLat,
    /// Longitudinal acceleration.
    AccelLong,
    /// GPS speed.
    Gps,
    /// One corner's chassis acceleration.
    ChassisAccel(Wheel),
}

/// How a sensor fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorMode {
    /// Flagged invalid.
    Dropout,
    /// Holds its last value.
    Stuck,
    /// Much noisier.
    Noise,
    /// Occasional outliers: 2 % of the values jump by ten times the signal's scale.
    Spikes,
    /// Reports NaN while flagged valid (a bad gateway).
    Nan,
    /// Reports infinity while flagged valid.
    Inf,
    /// Offset.
    Bias,
}

/// How the bus timestamps fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClockMode {
    /// Every tick carries the timestamp of the fault's first tick.
    Repeat,
    /// The timestamps run 10 min ahead (a jump forward at the start, back at the end).
    Jump,
    /// The timestamps run 1 min behind (a jump back at the start, forward at the end).
    Backwards,
}

/// What a fault or event does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// Air loss on some wheels (fraction lost, 0.2 = 20 %).
    AirLoss {
        /// The wheels.
        wheels: WheelSet,
        /// Fraction of the air lost.
        fraction: f64,
        /// Whether it is slow diffusion (for ground truth only).
        diffusion: bool,
    },
    /// Spring stiffness change at a corner (fraction lost).
    Spring(Wheel, f64),
    /// Damper change at a corner (fraction lost).
    Damper(Wheel, f64),
    /// Load change, kg, and where.
    Load(f64, LoadPlace),
    /// A trailer of this mass (kg) hitched at a stop (negative: unhitched): 8 % of it rests on
    /// the hitch, all of it adds inertia, rolling resistance and drag.
    Trailer(f64),
    /// Re-inflation to placard and reset.
    Reset,
    /// Tyre change on some wheels, then reset.
    TyreChange(WheelSet),
    /// A stop.
    Stop,
    /// A stop with the ignition off.
    IgnitionOff,
    /// A sensor fault.
    Sensor(SensorId, SensorMode),
    /// A fault of the bus timestamps.
    Clock(ClockMode),
}

/// One scheduled fault or event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// What happens.
    pub kind: FaultKind,
    /// When it starts, s.
    pub at_s: f64,
    /// Ramp or duration, s (0 for a step).
    pub duration_s: f64,
}

impl Fault {
    /// Progress of a ramp at time `t_s`, in [0, 1].
    pub fn progress(&self, t_s: f64) -> f64 {
        if t_s < self.at_s {
            0.0
        } else if self.duration_s <= 0.0 {
            1.0
        } else {
            ((t_s - self.at_s) / self.duration_s).clamp(0.0, 1.0)
        }
    }

    /// Whether a timed condition (sensor fault) is active at `t_s`.
    pub fn active(&self, t_s: f64) -> bool {
        t_s >= self.at_s && t_s < self.at_s + self.duration_s
    }
}

fn parse_time(s: &str) -> Result<f64, SimError> {
    let s = s.trim();
    let (num, scale) = if let Some(n) = s.strip_suffix("min") {
        (n, 60.0)
    } else if let Some(n) = s.strip_suffix('h') {
        (n, 3600.0)
    } else if let Some(n) = s.strip_suffix("ms") {
        (n, 1e-3)
    } else if let Some(n) = s.strip_suffix('s') {
        (n, 1.0)
    } else {
        (s, 1.0)
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| SimError::Spec(format!("`{s}` is not a time (e.g. 600s, 10min, 1h)")))?;
    if !(v.is_finite() && v >= 0.0) {
        return Err(SimError::Spec(format!(
            "`{s}` is not a time of zero or more"
        )));
    }
    Ok(v * scale)
}

fn parse_percent_loss(s: &str) -> Result<f64, SimError> {
    let t = s.trim();
    let body = t
        .strip_suffix('%')
        .ok_or_else(|| SimError::Spec(format!("`{t}` must be a percentage such as -20%")))?;
    let v: f64 = body
        .parse()
        .map_err(|_| SimError::Spec(format!("`{t}` is not a percentage")))?;
    if !(v.is_finite() && v < 0.0 && v > -100.0) {
        return Err(SimError::Spec(format!(
            "`{t}` must be a loss between -100% and 0%"
        )));
    }
    Ok(-v / 100.0)
}

/// A signed mass such as `+300kg`, within `+-limit_kg`.
fn parse_mass(s: &str, limit_kg: f64) -> Result<f64, SimError> {
    let t = s.trim();
    let body = t
        .strip_suffix("kg")
        .ok_or_else(|| SimError::Spec(format!("`{t}` must be a mass such as +300kg")))?;
    let mass: f64 = body
        .parse()
        .map_err(|_| SimError::Spec(format!("`{t}` is not a mass")))?;
    if !(mass.is_finite() && mass.abs() <= limit_kg) {
        return Err(SimError::Spec(format!(
            "`{t}` must be within +-{limit_kg} kg"
        )));
    }
    Ok(mass)
}

fn parse_wheels(s: &str) -> Result<WheelSet, SimError> {
    let set: WheelSet = s
        .parse()
        .map_err(|e: itpms_core::Error| SimError::Spec(e.to_string()))?;
    if set.is_empty() {
        return Err(SimError::Spec(format!("`{s}` names no wheel")));
    }
    Ok(set)
}

fn parse_wheel(s: &str) -> Result<Wheel, SimError> {
    s.parse()
        .map_err(|e: itpms_core::Error| SimError::Spec(e.to_string()))
}

impl FromStr for Fault {
    type Err = SimError;

    fn from_str(spec: &str) -> Result<Self, SimError> {
        let err = |m: String| SimError::Spec(format!("fault `{spec}`: {m}"));
        let (what, when) = spec
            .rsplit_once('@')
            .ok_or_else(|| err("missing `@TIME`".into()))?;
        let (at, dur) = match when.split_once('/') {
            Some((a, d)) => (parse_time(a), parse_time(d)),
            None => (parse_time(when), Ok(0.0)),
        };
        let at_s = at.map_err(|e| err(e.to_string()))?;
        let duration_s = dur.map_err(|e| err(e.to_string()))?;
        let parts: Vec<&str> = what.split(':').collect();
        let kind = match parts.as_slice() {
            ["puncture", wheels, pct] => FaultKind::AirLoss {
                wheels: parse_wheels(wheels).map_err(|e| err(e.to_string()))?,
                fraction: parse_percent_loss(pct).map_err(|e| err(e.to_string()))?,
                diffusion: false,
            },
            ["diffusion", pct] => FaultKind::AirLoss {
                wheels: WheelSet::ALL,
                fraction: parse_percent_loss(pct).map_err(|e| err(e.to_string()))?,
                diffusion: true,
            },
            ["spring", wheel, pct] => FaultKind::Spring(
                parse_wheel(wheel).map_err(|e| err(e.to_string()))?,
                parse_percent_loss(pct).map_err(|e| err(e.to_string()))?,
            ),
            ["damper", wheel, pct] => FaultKind::Damper(
                parse_wheel(wheel).map_err(|e| err(e.to_string()))?,
                parse_percent_loss(pct).map_err(|e| err(e.to_string()))?,
            ),
            ["load", kg, rest @ ..] => {
                let mass = parse_mass(kg, 2000.0).map_err(|e| err(e.to_string()))?;
                let place = match rest {
                    [] | ["center"] => LoadPlace::Center,
                    ["front"] => LoadPlace::Front,
                    ["rear"] => LoadPlace::Rear,
                    ["trunk"] => LoadPlace::Trunk,
                    ["left"] => LoadPlace::Left,
                    ["right"] => LoadPlace::Right,
                    ["hitch"] => LoadPlace::Hitch,
                    [w] if w.parse::<Wheel>().is_ok() => {
                        LoadPlace::Corner(parse_wheel(w).map_err(|e| err(e.to_string()))?)
                    }
                    other => return Err(err(format!("unknown load place `{}`", other.join(":")))),
                };
                FaultKind::Load(mass, place)
            }
            ["trailer", kg] => {
                FaultKind::Trailer(parse_mass(kg, 3500.0).map_err(|e| err(e.to_string()))?)
            }
            ["reset"] => FaultKind::Reset,
            ["tyre-change", wheels] => {
                FaultKind::TyreChange(parse_wheels(wheels).map_err(|e| err(e.to_string()))?)
            }
            ["stop"] => FaultKind::Stop,
            ["ignition-off"] => FaultKind::IgnitionOff,
            ["sensor", signal, mode] => {
                let id = match *signal {
                    "steering" => SensorId::Steering,
                    "yaw_rate" => SensorId::YawRate,
                    "accel_lat" => SensorId::AccelLat,
                    "accel_long" => SensorId::AccelLong,
                    "gps" => SensorId::Gps,
                    s => {
                        if let Some(w) = s.strip_prefix("wheel_speed_") {
                            SensorId::WheelSpeed(parse_wheel(w).map_err(|e| err(e.to_string()))?)
                        } else if let Some(w) = s.strip_prefix("chassis_accel_") {
                            SensorId::ChassisAccel(parse_wheel(w).map_err(|e| err(e.to_string()))?)
                        } else {
                            return Err(err(format!("unknown sensor `{s}`")));
                        }
                    }
                };
                let mode = match *mode {
                    "dropout" => SensorMode::Dropout,
                    "stuck" => SensorMode::Stuck,
                    "noise" => SensorMode::Noise,
                    "spikes" => SensorMode::Spikes,
                    "nan" => SensorMode::Nan,
                    "inf" => SensorMode::Inf,
                    "bias" => SensorMode::Bias,
                    m => return Err(err(format!("unknown sensor fault mode `{m}`"))),
                };
                if duration_s <= 0.0 {
                    return Err(err("a sensor fault needs a duration (`@T/D`)".into()));
                }
                FaultKind::Sensor(id, mode)
            }
            ["clock", mode] => {
                let mode = match *mode {
                    "repeat" => ClockMode::Repeat,
                    "jump" => ClockMode::Jump,
                    "backwards" => ClockMode::Backwards,
                    m => return Err(err(format!("unknown clock fault mode `{m}`"))),
                };
                if duration_s <= 0.0 {
                    return Err(err("a clock fault needs a duration (`@T/D`)".into()));
                }
                FaultKind::Clock(mode)
            }
            _ => return Err(err("unknown fault (see `itpms simulate --help`)".into())),
        };
        if matches!(kind, FaultKind::Stop | FaultKind::IgnitionOff) && duration_s <= 0.0 {
            return Err(err("a stop needs a duration (`@T/D`)".into()));
        }
        Ok(Fault {
            kind,
            at_s,
            duration_s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse() {
        let f: Fault = "puncture:fl:-20%@600s/60s".parse().unwrap();
        assert_eq!(f.at_s, 600.0);
        assert_eq!(f.duration_s, 60.0);
        assert!(
            matches!(f.kind, FaultKind::AirLoss { fraction, .. } if (fraction - 0.2).abs() < 1e-12)
        );
        assert!((f.progress(630.0) - 0.5).abs() < 1e-12);
        let f: Fault = "diffusion:-25%@10min/30min".parse().unwrap();
        assert_eq!((f.at_s, f.duration_s), (600.0, 1800.0));
        let f: Fault = "load:+300kg:trunk@1200s".parse().unwrap();
        assert_eq!(f.kind, FaultKind::Load(300.0, LoadPlace::Trunk));
        let f: Fault = "sensor:wheel_speed_rr:stuck@100s/30s".parse().unwrap();
        assert_eq!(
            f.kind,
            FaultKind::Sensor(SensorId::WheelSpeed(Wheel::RR), SensorMode::Stuck)
        );
        assert!("ignition-off@1h/2min".parse::<Fault>().is_ok());
        assert!("reset@5s".parse::<Fault>().is_ok());
        assert_eq!(
            "trailer:+800kg@60s".parse::<Fault>().unwrap().kind,
            FaultKind::Trailer(800.0)
        );
        assert!("tyre-change:all@5s".parse::<Fault>().is_ok());
    }

    #[test]
    fn bad_specs_say_what_is_wrong() {
        for (spec, needle) in [
            ("puncture:fl:-20%", "@TIME"),
            ("puncture:xx:-20%@1s", "wheel"),
            ("puncture:fl:20%@1s", "loss"),
            ("puncture:fl:-20@1s", "percentage"),
            ("spring:fl:-50%@-3s", "time"),
            ("load:300@1s", "mass"),
            ("stop@10s", "duration"),
            ("sensor:gps:explode@1s/2s", "mode"),
            ("warp:fl@1s", "unknown fault"),
        ] {
            let e = spec.parse::<Fault>().unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains(spec), "{spec}: {e}");
        }
    }
}
