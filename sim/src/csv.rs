//! CSV output of a simulated drive: one row per CAN tick.
//!
//! Columns (SI units; an empty cell is a signal absent or invalid in that tick):
//! `time_s`, `wheel_speed_{fl,fr,rl,rr}_radps`, `steering_wheel_angle_rad`,
//! `yaw_rate_radps`, `accel_lat_mps2`, `accel_long_mps2`, `vehicle_speed_mps`,
//! `gps_speed_mps` (only in ticks that carry a new fix), `brake_active`, `abs_active`,
//! `esc_active` (0/1), `gear` (-2 park, -1 reverse, 0 neutral, 1.. forward), `door_open`
//! (0/1), `ambient_temperature_k`, `chassis_accel_{w}_mps2` (the latest 500 Hz sample),
//! `suspension_deflection_{w}_m`, `road_height_{w}_m` (the road under each wheel, from the
//! simulation: what a road-preview sensor or a test rig would record), `road_class`, then
//! ground truth: `truth_pressure_{w}_kpa` (warm gauge), `truth_load_kg` (load added since the
//! start), `truth_speed_mps`, `truth_tyre_stiffness_{w}_n_per_m`, `truth_reset`,
//! `truth_ignition_restart`.

use std::io::{self, Write};

use itpms_core::{Signal, Wheel};

use crate::sim::Tick;

fn columns() -> Vec<String> {
    let per = |prefix: &str, suffix: &str| -> Vec<String> {
        Wheel::ALL
            .iter()
            .map(|w| format!("{prefix}_{w}_{suffix}"))
            .collect()
    };
    let mut c = vec!["time_s".to_string()];
    c.extend(per("wheel_speed", "radps"));
    for n in [
        "steering_wheel_angle_rad",
        "yaw_rate_radps",
        "accel_lat_mps2",
        "accel_long_mps2",
        "vehicle_speed_mps",
        "gps_speed_mps",
        "brake_active",
        "abs_active",
        "esc_active",
        "gear",
        "door_open",
        "ambient_temperature_k",
    ] {
        c.push(n.into());
    }
    c.extend(per("chassis_accel", "mps2"));
    c.extend(per("suspension_deflection", "m"));
    c.extend(per("road_height", "m"));
    c.push("road_class".into());
    c.extend(per("truth_pressure", "kpa"));
    c.push("truth_load_kg".into());
    c.push("truth_speed_mps".into());
    c.extend(per("truth_tyre_stiffness", "n_per_m"));
    c.push("truth_reset".into());
    c.push("truth_ignition_restart".into());
    c
}

/// Writes the header line.
pub fn write_header(out: &mut impl Write) -> io::Result<()> {
    writeln!(out, "{}", columns().join(","))
}

fn cell(out: &mut impl Write, s: Signal<f64>) -> io::Result<()> {
    match s.finite() {
        Some(v) => write!(out, ",{v}"),
        None => write!(out, ","),
    }
}

fn flag(out: &mut impl Write, s: Signal<bool>) -> io::Result<()> {
    match s.get() {
        Some(b) => write!(out, ",{}", u8::from(b)),
        None => write!(out, ","),
    }
}

/// Writes one tick as a row.
pub fn write_row(out: &mut impl Write, tick: &Tick<'_>) -> io::Result<()> {
    let s = &tick.sample;
    let t = tick.truth;
    write!(out, "{}", s.time_s)?;
    for w in Wheel::ALL {
        cell(out, s.wheel_speed_radps[w])?;
    }
    for sig in [
        s.steering_wheel_angle_rad,
        s.yaw_rate_radps,
        s.accel_lat_mps2,
        s.accel_long_mps2,
        s.vehicle_speed_mps,
        s.gps_speed_mps,
    ] {
        cell(out, sig)?;
    }
    for sig in [s.brake_active, s.abs_active, s.esc_active] {
        flag(out, sig)?;
    }
    match s.gear.get() {
        Some(g) => write!(out, ",{}", g.number())?,
        None => write!(out, ",")?,
    }
    flag(out, s.door_open)?;
    cell(out, s.ambient_temperature_k)?;
    for w in Wheel::ALL {
        cell(out, s.chassis_accel_mps2[w])?;
    }
    for w in Wheel::ALL {
        cell(out, s.suspension_deflection_m[w])?;
    }
    for w in Wheel::ALL {
        write!(out, ",{}", t.road_height_m[w])?;
    }
    write!(out, ",{}", t.road_class)?;
    for w in Wheel::ALL {
        write!(out, ",{}", t.pressure_kpa[w])?;
    }
    write!(out, ",{},{}", t.added_load_kg, t.speed_mps)?;
    for w in Wheel::ALL {
        write!(out, ",{}", t.tyre_stiffness_n_per_m[w])?;
    }
    writeln!(
        out,
        ",{},{}",
        u8::from(t.reset),
        u8::from(t.ignition_restart)
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cycle, SimConfig, Simulator};

    #[test]
    fn rows_have_as_many_cells_as_the_header() {
        let mut sim = Simulator::new(SimConfig::new(Cycle::Urban, 2.0, 1)).unwrap();
        let mut buf = Vec::new();
        write_header(&mut buf).unwrap();
        while let Some(tick) = sim.next_tick().unwrap() {
            write_row(&mut buf, &tick).unwrap();
        }
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        let n = lines.next().unwrap().split(',').count();
        assert_eq!(n, 1 + 4 + 12 + 12 + 1 + 4 + 2 + 4 + 2);
        let mut rows = 0;
        for l in lines {
            assert_eq!(l.split(',').count(), n, "{l}");
            rows += 1;
        }
        assert!(rows > 100);
    }
}
