//! Columns of f64 as little-endian bytes: what the Python side turns into pyarrow arrays
//! without a copy per value. A NaN is a null (an empty cell of the CSV).

use std::path::PathBuf;

use itpms_core::RoadClass;
use itpms_sim::csv::Cell;
use itpms_sim::{Cycle, Fault, SimConfig, Simulator};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::{error, setup};

/// The columns `itpms simulate` writes, in order.
#[pyfunction]
pub(crate) fn column_names() -> Vec<String> {
    itpms_sim::csv::column_names()
}

/// The f64 values of `bytes` (little endian); an error naming `what` if the length is not a
/// multiple of 8 or not `rows` values.
pub(crate) fn f64s(bytes: &[u8], rows: usize, what: &str) -> PyResult<Vec<f64>> {
    if bytes.len() != rows.saturating_mul(8) {
        return Err(error(format!(
            "column `{what}`: {} bytes where {rows} values need {}",
            bytes.len(),
            rows.saturating_mul(8)
        )));
    }
    Ok(bytes
        .chunks_exact(8)
        .map(|c| {
            let mut b = [0u8; 8];
            b.copy_from_slice(c);
            f64::from_le_bytes(b)
        })
        .collect())
}

/// The bytes of f64 values (little endian).
pub(crate) fn to_bytes<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyBytes> {
    let mut out = Vec::with_capacity(values.len() * 8);
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    PyBytes::new(py, &out)
}

/// A simulation as the Python side describes it (a dict with every key).
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub(crate) struct SimSpec {
    cycle: String,
    duration_s: f64,
    seed: u64,
    faults: Vec<String>,
    vehicle_kind: Option<String>,
    vehicle_text: Option<String>,
    road_class: Option<String>,
    road_input: bool,
}

impl SimSpec {
    /// The simulator's configuration; an error names a bad cycle, fault, vehicle or road
    /// class.
    pub(crate) fn config(&self) -> PyResult<SimConfig> {
        let cycle: Cycle = self.cycle.parse().map_err(error)?;
        let faults = self
            .faults
            .iter()
            .map(|f| f.parse::<Fault>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(error)?;
        let mut vehicle = match (&self.vehicle_kind, &self.vehicle_text) {
            (Some(kind), Some(text)) => setup::vehicle(kind, text)?,
            _ => itpms_sim::VehicleDescription::default(),
        };
        vehicle.sensors.road_preview |= self.road_input;
        let road_class = match &self.road_class {
            Some(c) => Some(
                c.parse::<RoadClass>()
                    .map_err(|e| error(format!("road_class {c}: {e}")))?,
            ),
            None => None,
        };
        Ok(SimConfig {
            vehicle,
            cycle,
            seed: self.seed,
            duration_s: self.duration_s,
            faults,
            road_class,
            tyres: None,
            clock_start_s: 0.0,
        })
    }
}

/// Simulates a drive; returns the column names and each column's f64 bytes (NaN for an
/// empty cell; the road class as its index in `ABCDEFGH`).
#[pyfunction]
pub(crate) fn simulate<'py>(
    py: Python<'py>,
    spec: SimSpec,
) -> PyResult<(Vec<String>, Vec<Bound<'py, PyBytes>>)> {
    let config = spec.config()?;
    let names = itpms_sim::csv::column_names();
    let n = names.len();
    let columns = py.detach(move || -> Result<Vec<Vec<f64>>, String> {
        let mut sim = Simulator::new(config).map_err(|e| e.to_string())?;
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); n];
        let mut row = Vec::with_capacity(n);
        while let Some(tick) = sim.next_tick().map_err(|e| e.to_string())? {
            itpms_sim::csv::cells(&tick, &mut row);
            for (column, cell) in columns.iter_mut().zip(&row) {
                column.push(match cell {
                    Cell::Empty => f64::NAN,
                    Cell::Number(v) => *v,
                    Cell::RoadClass(r) => RoadClass::ALL
                        .iter()
                        .position(|c| c == r)
                        .map_or(f64::NAN, |i| i as f64),
                });
            }
        }
        Ok(columns)
    });
    let columns = columns.map_err(error)?;
    Ok((names, columns.iter().map(|c| to_bytes(py, c)).collect()))
}

/// Simulates a drive into a file as `itpms simulate --out` does: the simulator's CSV, or a
/// candump log through a DBC file and a signal map. Returns the ticks written.
#[pyfunction]
#[pyo3(signature = (path, spec, format="csv", dbc=None, map=None))]
pub(crate) fn simulate_to_file(
    py: Python<'_>,
    path: PathBuf,
    spec: SimSpec,
    format: &str,
    dbc: Option<PathBuf>,
    map: Option<PathBuf>,
) -> PyResult<u64> {
    let config = spec.config()?;
    let mut encoder = match format {
        "csv" => None,
        "candump" => {
            let (Some(dbc), Some(map)) = (&dbc, &map) else {
                return Err(error("format candump needs dbc and map"));
            };
            Some(itpms_replay::sample_builder(dbc, map).map_err(error)?)
        }
        other => return Err(error(format!("format `{other}`: not csv or candump"))),
    };
    py.detach(move || {
        let mut sim = Simulator::new(config).map_err(|e| e.to_string())?;
        let file = std::fs::File::create(&path)
            .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        let mut out = std::io::BufWriter::new(file);
        itpms_replay::write_log(&mut sim, &mut out, encoder.as_mut(), |_| Ok(()))
            .map_err(|e| format!("{}: {e}", path.display()))
    })
    .map_err(error)
}
