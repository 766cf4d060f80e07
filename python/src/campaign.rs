//! One simulated scenario through the supervisor, scored against its faults.

use itpms_core::WheelSet;
use itpms_sim::FaultKind;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::columns::SimSpec;
use crate::{error, setup};

/// Runs one scenario (the simulator's drive with its faults and events, through a
/// supervisor as an ECU runs it: snapshots at ignition restarts, resets when the driver
/// presses it) and scores it against the tyre faults it injects: `detect_s` is the
/// driving time from the last tyre fault's completion to the first lamp after the first
/// one's onset (0 when the lamp came during the ramp); a lamp before the onset, or in a
/// run without a tyre fault, is a false alarm; `isolated` when the lamp came and the
/// finding at the end names exactly the deflated tyres.
#[pyfunction]
#[pyo3(signature = (spec, config_kind="default", config_text=None))]
pub(crate) fn run_scenario<'py>(
    py: Python<'py>,
    spec: SimSpec,
    config_kind: &str,
    config_text: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let run = spec.config()?;
    let mut config = setup::config(config_kind, config_text)?;
    config = config.with_vehicle(run.vehicle.clone()).map_err(error)?;
    let (mut onset_s, mut done_s, mut deflated) =
        (f64::INFINITY, f64::NEG_INFINITY, WheelSet::EMPTY);
    for f in &run.faults {
        if let FaultKind::AirLoss { wheels, .. } = f.kind {
            onset_s = onset_s.min(f.at_s);
            done_s = done_s.max(f.at_s + f.duration_s);
            deflated = deflated.union(wheels);
        }
    }
    let scored = py.detach(move || {
        let mut samples = 0u64;
        let (mut lamp_s, mut lamp_driving_s, mut done_driving_s) = (None, None, None);
        let mut malfunction_s = None;
        let mut driving_s = 0.0;
        let supervisor = itpms_replay::drive(&config, run, |tick, sup| {
            samples += 1;
            let t = tick.sample.time_s;
            driving_s = tick.truth.driving_time_s;
            if t >= done_s && done_driving_s.is_none() {
                done_driving_s = Some(driving_s);
            }
            let d = sup.diagnosis();
            if d.tell_tale && lamp_s.is_none() {
                lamp_s = Some(t);
                lamp_driving_s = Some(driving_s);
            }
            if d.malfunction && malfunction_s.is_none() {
                malfunction_s = Some(t);
            }
        })?;
        let d = supervisor.diagnosis();
        let named = d
            .finding
            .filter(|f| f.kind.is_tyre_fault())
            .map(|f| f.wheels);
        Ok::<_, String>((
            samples,
            driving_s,
            lamp_s,
            lamp_driving_s,
            done_driving_s,
            malfunction_s,
            named,
            d.finding.map(|f| f.kind.name()),
        ))
    });
    let (samples, driving_s, lamp_s, lamp_driving_s, done_driving_s, malfunction_s, named, kind) =
        scored.map_err(error)?;
    let false_alarm = lamp_s.is_some_and(|t| t < onset_s);
    let detect_s = match (lamp_driving_s, done_driving_s) {
        (Some(lamp), Some(done)) if !false_alarm => Some((lamp - done).max(0.0)),
        (Some(_), None) if !false_alarm => Some(0.0),
        _ => None,
    };
    let row = PyDict::new(py);
    let names = |w: WheelSet| w.iter().map(|w| w.to_string()).collect::<Vec<_>>();
    row.set_item("samples", samples)?;
    row.set_item("driving_h", driving_s / 3600.0)?;
    row.set_item("lamp_s", lamp_s)?;
    row.set_item("detect_s", detect_s)?;
    row.set_item("true_wheels", names(deflated))?;
    row.set_item("wheels", names(named.unwrap_or(WheelSet::EMPTY)))?;
    row.set_item("kind", kind)?;
    row.set_item(
        "isolated",
        detect_s.is_some() && named == Some(deflated) && !deflated.is_empty(),
    )?;
    row.set_item("false_alarm", false_alarm)?;
    row.set_item("malfunction_s", malfunction_s)?;
    Ok(row)
}
