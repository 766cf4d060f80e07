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

use itpms_core::{RoadClass, Signal, Wheel};

use crate::sim::Tick;

/// The column names, in order.
pub fn column_names() -> Vec<String> {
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
    writeln!(out, "{}", column_names().join(","))
}

/// One cell of a row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// An empty cell: the signal absent or invalid in that tick.
    Empty,
    /// A number (flags are 0 or 1, the gear its number).
    Number(f64),
    /// The road class (its letter).
    RoadClass(RoadClass),
}

fn value(s: Signal<f64>) -> Cell {
    s.finite().map_or(Cell::Empty, Cell::Number)
}

fn flag(s: Signal<bool>) -> Cell {
    s.get()
        .map_or(Cell::Empty, |b| Cell::Number(f64::from(u8::from(b))))
}

/// One tick's cells, in the order of [`column_names`] (`out` is cleared first).
pub fn cells(tick: &Tick<'_>, out: &mut Vec<Cell>) {
    let s = &tick.sample;
    let t = tick.truth;
    out.clear();
    out.push(Cell::Number(s.time_s));
    out.extend(Wheel::ALL.map(|w| value(s.wheel_speed_radps[w])));
    out.extend(
        [
            s.steering_wheel_angle_rad,
            s.yaw_rate_radps,
            s.accel_lat_mps2,
            s.accel_long_mps2,
            s.vehicle_speed_mps,
            s.gps_speed_mps,
        ]
        .map(value),
    );
    out.extend([s.brake_active, s.abs_active, s.esc_active].map(flag));
    out.push(
        s.gear
            .get()
            .map_or(Cell::Empty, |g| Cell::Number(f64::from(g.number()))),
    );
    out.push(flag(s.door_open));
    out.push(value(s.ambient_temperature_k));
    out.extend(Wheel::ALL.map(|w| value(s.chassis_accel_mps2[w])));
    out.extend(Wheel::ALL.map(|w| value(s.suspension_deflection_m[w])));
    out.extend(Wheel::ALL.map(|w| Cell::Number(t.road_height_m[w])));
    out.push(Cell::RoadClass(t.road_class));
    out.extend(Wheel::ALL.map(|w| Cell::Number(t.pressure_kpa[w])));
    out.push(Cell::Number(t.added_load_kg));
    out.push(Cell::Number(t.speed_mps));
    out.extend(Wheel::ALL.map(|w| Cell::Number(t.tyre_stiffness_n_per_m[w])));
    out.push(Cell::Number(f64::from(u8::from(t.reset))));
    out.push(Cell::Number(f64::from(u8::from(t.ignition_restart))));
}

/// Writes one tick as a row.
pub fn write_row(out: &mut impl Write, tick: &Tick<'_>) -> io::Result<()> {
    let mut row = Vec::with_capacity(64);
    cells(tick, &mut row);
    for (i, c) in row.iter().enumerate() {
        if i > 0 {
            out.write_all(b",")?;
        }
        match c {
            Cell::Empty => {}
            Cell::Number(v) => write!(out, "{v}")?,
            Cell::RoadClass(r) => write!(out, "{r}")?,
        }
    }
    writeln!(out)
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
