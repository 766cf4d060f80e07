//! The CSV that `itpms simulate` writes, read back as samples (the bus columns only; the
//! ground truth is left out), streaming line by line.

use std::io::BufRead;

use itpms_core::{Gear, Signal, VehicleSample, Wheel};

use crate::error::CanError;
use crate::log::{malformed, next_line};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Column {
    Time,
    WheelSpeed(Wheel),
    Steering,
    YawRate,
    AccelLat,
    AccelLong,
    VehicleSpeed,
    Gps,
    Brake,
    Abs,
    Esc,
    Gear,
    Door,
    Ambient,
    ChassisAccel(Wheel),
    Deflection(Wheel),
    Other,
}

fn column(name: &str) -> Column {
    for w in Wheel::ALL {
        if name == format!("wheel_speed_{w}_radps") {
            return Column::WheelSpeed(w);
        }
        if name == format!("chassis_accel_{w}_mps2") {
            return Column::ChassisAccel(w);
        }
        if name == format!("suspension_deflection_{w}_m") {
            return Column::Deflection(w);
        }
    }
    match name {
        "time_s" => Column::Time,
        "steering_wheel_angle_rad" => Column::Steering,
        "yaw_rate_radps" => Column::YawRate,
        "accel_lat_mps2" => Column::AccelLat,
        "accel_long_mps2" => Column::AccelLong,
        "vehicle_speed_mps" => Column::VehicleSpeed,
        "gps_speed_mps" => Column::Gps,
        "brake_active" => Column::Brake,
        "abs_active" => Column::Abs,
        "esc_active" => Column::Esc,
        "gear" => Column::Gear,
        "door_open" => Column::Door,
        "ambient_temperature_k" => Column::Ambient,
        _ => Column::Other,
    }
}

/// Reads samples from a simulator CSV. An empty cell is an invalid signal (for the GPS speed,
/// no new fix: absent); a row that is not numbers is reported with its line number.
pub struct SimCsvReader<R> {
    input: R,
    columns: SampleColumns,
    line: String,
    line_no: u64,
    strict: bool,
}

impl<R: BufRead> SimCsvReader<R> {
    /// Reads the header; an error if it has no `time_s` or no wheel-speed column.
    pub fn new(mut input: R, strict: bool) -> Result<Self, CanError> {
        let mut line = String::new();
        input.read_line(&mut line).map_err(|e| CanError::Io {
            path: "csv".into(),
            message: e.to_string(),
        })?;
        let names: Vec<&str> = line.trim().split(',').collect();
        let columns =
            SampleColumns::new(&names).map_err(|message| CanError::Line { line: 1, message })?;
        Ok(SimCsvReader {
            input,
            columns,
            line,
            line_no: 1,
            strict,
        })
    }

    /// The next sample (`Ok(None)` at the end); bad rows go to `on_error` and are skipped,
    /// or end the reading in strict mode.
    pub fn next_sample(
        &mut self,
        mut on_error: impl FnMut(&CanError),
    ) -> Result<Option<VehicleSample<'static>>, CanError> {
        loop {
            if !next_line(&mut self.input, &mut self.line)? {
                return Ok(None);
            }
            self.line_no += 1;
            if self.line.trim().is_empty() {
                continue;
            }
            match self.parse_row() {
                Ok(s) => return Ok(Some(s)),
                Err(message) => malformed(self.strict, self.line_no, message, &mut on_error)?,
            }
        }
    }

    fn parse_row(&self) -> Result<VehicleSample<'static>, String> {
        let mut values = Vec::with_capacity(self.columns.len());
        let mut cells = 0;
        for (i, text) in self.line.trim_end().split(',').enumerate() {
            cells += 1;
            let read = self
                .columns
                .columns
                .get(i)
                .is_some_and(|c| *c != Column::Other);
            values.push(if text.is_empty() || !read {
                None
            } else {
                Some(
                    text.parse::<f64>()
                        .map_err(|_| format!("cell `{text}` is not a number"))?,
                )
            });
        }
        if cells != self.columns.len() {
            return Err(format!(
                "{cells} cells where the header has {}",
                self.columns.len()
            ));
        }
        self.columns.sample(values)
    }
}

/// The columns of a simulator CSV (or of a table with the same column names) mapped to the
/// sample's fields: the bus columns; the ground truth and unknown columns are left out.
#[derive(Clone, Debug)]
pub struct SampleColumns {
    columns: Vec<Column>,
}

impl SampleColumns {
    /// The mapping of a header's names; an error if there is no `time_s` or no wheel-speed
    /// column.
    pub fn new<S: AsRef<str>>(names: &[S]) -> Result<Self, String> {
        let columns: Vec<Column> = names.iter().map(|n| column(n.as_ref())).collect();
        if !columns.contains(&Column::Time)
            || !columns.iter().any(|c| matches!(c, Column::WheelSpeed(_)))
        {
            return Err("not a simulator CSV (no time_s or wheel_speed_*_radps column)".into());
        }
        Ok(SampleColumns { columns })
    }

    /// The number of columns.
    pub fn len(&self) -> usize {
        self.columns.len()
    }

    /// Whether there are no columns (never: `time_s` is one).
    pub fn is_empty(&self) -> bool {
        self.columns.is_empty()
    }

    /// Whether the column of this name is one the sample reads (not ground truth or unknown).
    pub fn is_bus_column(name: &str) -> bool {
        column(name) != Column::Other
    }

    /// One row as a sample: `values` in the columns' order, `None` for an empty cell (a
    /// signal invalid in that tick; for the GPS speed, no new fix). Flags are true when not
    /// zero; a value that is not finite is an invalid signal. An error if the time is empty.
    pub fn sample(
        &self,
        values: impl IntoIterator<Item = Option<f64>>,
    ) -> Result<VehicleSample<'static>, String> {
        let mut s = VehicleSample::default();
        let mut time = None;
        for (c, value) in self.columns.iter().zip(values) {
            let sig = value.map_or(Signal::Invalid, Signal::checked);
            let flag = value.map_or(Signal::Invalid, |v| Signal::Valid(v != 0.0));
            match *c {
                Column::Time => time = value,
                Column::WheelSpeed(w) => s.wheel_speed_radps[w] = sig,
                Column::Steering => s.steering_wheel_angle_rad = sig,
                Column::YawRate => s.yaw_rate_radps = sig,
                Column::AccelLat => s.accel_lat_mps2 = sig,
                Column::AccelLong => s.accel_long_mps2 = sig,
                Column::VehicleSpeed => s.vehicle_speed_mps = sig,
                Column::Gps => s.gps_speed_mps = value.map_or(Signal::Absent, Signal::checked),
                Column::Brake => s.brake_active = flag,
                Column::Abs => s.abs_active = flag,
                Column::Esc => s.esc_active = flag,
                Column::Door => s.door_open = flag,
                Column::Ambient => s.ambient_temperature_k = sig,
                Column::Gear => s.gear = sig.and_then(Gear::from_number),
                Column::ChassisAccel(w) => s.chassis_accel_mps2[w] = sig,
                Column::Deflection(w) => s.suspension_deflection_m[w] = sig,
                Column::Other => {}
            }
        }
        s.time_s = time.ok_or("no time")?;
        Ok(s)
    }
}
