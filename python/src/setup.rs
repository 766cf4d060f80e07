//! Configurations and vehicles as the Python side passes them: a kind and a text.

use itpms_detectors::{Config, Registry};
use itpms_sim::VehicleDescription;
use itpms_supervisor::Supervisor;
use pyo3::prelude::*;

use crate::error;

/// The configuration: `kind` is `default` (the default set), `toml` or `json` (the text),
/// or `file` (a path, TOML or JSON by its extension).
pub(crate) fn config(kind: &str, text: Option<&str>) -> PyResult<Config> {
    let text = || text.ok_or_else(|| error(format!("configuration of kind {kind} without text")));
    match kind {
        "default" => Config::default_set(),
        "toml" => Config::from_toml(text()?),
        "json" => Config::from_json(text()?),
        "file" => Config::from_file(std::path::Path::new(text()?)),
        other => return Err(error(format!("configuration kind `{other}`"))),
    }
    .map_err(error)
}

/// The vehicle: `kind` is `toml` (a vehicle file's text), `json` (the same fields as a
/// JSON object), `file` (a vehicle file) or `fleet` (a fleet variant's number).
pub(crate) fn vehicle(kind: &str, text: &str) -> PyResult<VehicleDescription> {
    match kind {
        "toml" => itpms_sim::vehicle::from_toml(text).map_err(error),
        "file" => itpms_sim::vehicle::from_file(std::path::Path::new(text)).map_err(error),
        "json" => {
            let value: serde_json::Value =
                serde_json::from_str(text).map_err(|e| error(format!("vehicle: {e}")))?;
            let toml = toml::Value::try_from(value)
                .and_then(|v| toml::to_string(&v))
                .map_err(|e| error(format!("vehicle: {e}")))?;
            itpms_sim::vehicle::from_toml(&toml).map_err(error)
        }
        "fleet" => {
            let fleet = itpms_sim::fleet::Fleet::standard();
            let n: usize = text
                .parse()
                .map_err(|_| error(format!("vehicle: fleet variant `{text}` is not a number")))?;
            fleet.variant(n).map(|v| v.vehicle).ok_or_else(|| {
                error(format!(
                    "vehicle: the fleet has variants 0 to {}, not {n}",
                    fleet.len().saturating_sub(1)
                ))
            })
        }
        other => Err(error(format!("vehicle kind `{other}`"))),
    }
}

/// The configuration with the vehicle (if any), and the supervisor it builds.
pub(crate) fn build(
    config_kind: &str,
    config_text: Option<&str>,
    vehicle_kind: Option<&str>,
    vehicle_text: Option<&str>,
) -> PyResult<(Config, Supervisor)> {
    let mut config = config(config_kind, config_text)?;
    if let (Some(kind), Some(text)) = (vehicle_kind, vehicle_text) {
        config = config.with_vehicle(vehicle(kind, text)?).map_err(error)?;
    }
    let supervisor = config.build(&Registry::builtin()).map_err(error)?;
    Ok((config, supervisor))
}

/// A fleet variant as a vehicle file (TOML), with its half, segment and sensor set.
#[pyfunction]
pub(crate) fn fleet_vehicle(n: usize) -> PyResult<(String, String, String, String)> {
    let fleet = itpms_sim::fleet::Fleet::standard();
    let v = fleet.variant(n).ok_or_else(|| {
        error(format!(
            "the fleet has variants 0 to {}, not {n}",
            fleet.len().saturating_sub(1)
        ))
    })?;
    Ok((
        itpms_sim::vehicle::to_toml(&v.vehicle),
        format!("{:?}", v.half).to_lowercase(),
        v.segment.to_string(),
        v.sensors.name().to_string(),
    ))
}
