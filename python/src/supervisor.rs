//! `itpms.Supervisor`: the fused diagnosis sample by sample, or over a table of samples.

use std::sync::{Mutex, MutexGuard};

use itpms_can::SampleColumns;
use itpms_core::Diagnosis;
use itpms_replay::{DiagnosisChange, Event, Replay};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString};

use crate::columns::f64s;
use crate::{error, setup};

/// The supervisor with the configured detectors (see the Python class's docstring).
#[pyclass(module = "itpms._itpms")]
pub(crate) struct Supervisor {
    inner: Mutex<Inner>,
}

/// The supervisor's replay, and the mapping of the last sample dictionary's keys.
struct Inner {
    replay: Replay,
    keys: Vec<String>,
    /// Whether each key is a bus column (read) or ground truth (not read).
    bus: Vec<bool>,
    columns: Option<SampleColumns>,
}

impl Supervisor {
    /// The state, locked (the object may be shared between Python threads).
    fn lock(&self) -> PyResult<MutexGuard<'_, Inner>> {
        self.inner
            .lock()
            .map_err(|_| error("the supervisor was poisoned by a panic in another thread"))
    }
}

/// A column name is one `itpms simulate` writes (a bus column, or ground truth the
/// supervisor does not read); an error names the others.
fn check_names(names: &[String]) -> PyResult<SampleColumns> {
    let known = itpms_sim::csv::column_names();
    if let Some(bad) = names.iter().find(|n| !known.contains(n)) {
        return Err(error(format!(
            "column `{bad}` is not one `itpms simulate` writes (see itpms.column_names())"
        )));
    }
    SampleColumns::new(names).map_err(|e| error(format!("samples: {e}")))
}

/// A sample's value: a number or a bool; `None` (or NaN) is an invalid signal.
fn value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    if v.is_none() {
        return Ok(None);
    }
    if v.is_instance_of::<PyBool>() || v.is_instance_of::<PyInt>() || v.is_instance_of::<PyFloat>()
    {
        let x: f64 = v.extract()?;
        return Ok((!x.is_nan()).then_some(x));
    }
    match v.extract::<f64>() {
        // numpy scalars and other numbers
        Ok(x) => Ok((!x.is_nan()).then_some(x)),
        Err(_) => Err(error(format!(
            "sample `{key}`: expected a number, got {}",
            v.get_type()
                .name()
                .map_or_else(|_| "?".into(), |n| n.to_string())
        ))),
    }
}

/// The diagnosis as a dictionary.
fn diagnosis_dict<'py>(
    py: Python<'py>,
    d: &Diagnosis,
    names: &[String],
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("t", d.time_s)?;
    out.set_item("lamp", d.tell_tale)?;
    out.set_item("malfunction", d.malfunction)?;
    let finding = match d.finding {
        None => None,
        Some(f) => {
            let fd = PyDict::new(py);
            fd.set_item("kind", f.kind.name())?;
            fd.set_item("wheels", itpms_replay::wheels_of(d))?;
            fd.set_item("confidence", f.confidence)?;
            fd.set_item("since_s", f.since_s)?;
            let pct = |m: f64| (!m.is_nan()).then_some(-100.0 * m);
            fd.set_item("loss_pct", pct(f.magnitude))?;
            // The interval of a loss: the larger magnitude is the larger loss.
            fd.set_item("loss_low_pct", pct(f.magnitude_high))?;
            fd.set_item("loss_high_pct", pct(f.magnitude_low))?;
            Some(fd)
        }
    };
    out.set_item("finding", finding)?;
    out.set_item("contributors", itpms_replay::contributors(d, names))?;
    Ok(out)
}

/// Diagnosis changes as columns: a dictionary of lists.
pub(crate) fn changes_dict<'py>(
    py: Python<'py>,
    changes: &[DiagnosisChange],
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("t", changes.iter().map(|c| c.t_s).collect::<Vec<_>>())?;
    out.set_item("lamp", changes.iter().map(|c| c.lamp).collect::<Vec<_>>())?;
    out.set_item(
        "malfunction",
        changes.iter().map(|c| c.malfunction).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "wheels",
        PyList::new(py, changes.iter().map(|c| c.wheels.clone()))?,
    )?;
    out.set_item(
        "kind",
        changes.iter().map(|c| c.kind.clone()).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "confidence",
        changes.iter().map(|c| c.confidence).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "contributors",
        PyList::new(py, changes.iter().map(|c| c.contributors.clone()))?,
    )?;
    out.set_item(
        "lost_signals",
        PyList::new(py, changes.iter().map(|c| c.lost_signals.clone()))?,
    )?;
    Ok(out)
}

/// The diagnosis changes among `events`.
pub(crate) fn diagnosis_changes(events: Vec<Event>, into: &mut Vec<DiagnosisChange>) {
    into.extend(events.into_iter().filter_map(|e| match e {
        Event::Diagnosis(d) => Some(d),
        Event::Status(_) => None,
    }));
}

#[pymethods]
impl Supervisor {
    #[new]
    #[pyo3(signature = (config_kind="default", config_text=None, vehicle_kind=None, vehicle_text=None))]
    fn new(
        config_kind: &str,
        config_text: Option<&str>,
        vehicle_kind: Option<&str>,
        vehicle_text: Option<&str>,
    ) -> PyResult<Self> {
        let (_, supervisor) = setup::build(config_kind, config_text, vehicle_kind, vehicle_text)?;
        Ok(Supervisor {
            inner: Mutex::new(Inner {
                replay: Replay::new(supervisor),
                keys: Vec::new(),
                bus: Vec::new(),
                columns: None,
            }),
        })
    }

    /// The detectors' names, in the supervisor's order.
    fn detector_names(&self) -> PyResult<Vec<String>> {
        Ok(self.lock()?.replay.detector_names().to_vec())
    }

    /// Feeds one sample (a dictionary keyed by the columns of `itpms simulate`); returns
    /// the diagnosis.
    fn update<'py>(
        &self,
        py: Python<'py>,
        sample: &Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut guard = self.lock()?;
        let inner = &mut *guard;
        let items: Vec<_> = sample.iter().collect();
        let same = inner.columns.is_some()
            && items.len() == inner.keys.len()
            && items.iter().zip(&inner.keys).all(|((k, _), name)| {
                k.cast::<PyString>().ok().and_then(|s| s.to_str().ok()) == Some(name.as_str())
            });
        if !same {
            let keys = items
                .iter()
                .map(|(k, _)| {
                    k.cast::<PyString>()
                        .map_err(|_| error("sample: every key must be a column name (a str)"))
                        .and_then(|s| Ok(s.to_str()?.to_string()))
                })
                .collect::<PyResult<Vec<String>>>()?;
            inner.columns = Some(check_names(&keys)?);
            inner.bus = keys
                .iter()
                .map(|k| SampleColumns::is_bus_column(k))
                .collect();
            inner.keys = keys;
        }
        // Ground truth (the road class a letter) is not read.
        let values = items
            .iter()
            .zip(inner.keys.iter().zip(&inner.bus))
            .map(|((_, v), (key, &bus))| if bus { value(key, v) } else { Ok(None) })
            .collect::<PyResult<Vec<Option<f64>>>>()?;
        let Some(columns) = &inner.columns else {
            return Err(error("sample: no columns"));
        };
        let s = columns
            .sample(values)
            .map_err(|e| error(format!("sample: {e}")))?;
        let mut events = Vec::new();
        inner.replay.push(&s, &mut events);
        diagnosis_dict(
            py,
            inner.replay.supervisor().diagnosis(),
            inner.replay.detector_names(),
        )
    }

    /// The current diagnosis.
    fn diagnosis<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inner = self.lock()?;
        diagnosis_dict(
            py,
            inner.replay.supervisor().diagnosis(),
            inner.replay.detector_names(),
        )
    }

    /// Feeds `rows` samples given as columns (names and f64 bytes, NaN for an invalid
    /// signal); returns the diagnosis changes as a dictionary of lists. Releases the GIL.
    fn run_columns<'py>(
        &self,
        py: Python<'py>,
        names: Vec<String>,
        columns: Vec<Bound<'py, PyBytes>>,
        rows: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        if names.len() != columns.len() {
            return Err(error("run: as many column names as columns"));
        }
        let mapping = check_names(&names)?;
        let data = names
            .iter()
            .zip(&columns)
            .map(|(n, c)| f64s(c.as_bytes(), rows, n))
            .collect::<PyResult<Vec<Vec<f64>>>>()?;
        let mut inner = self.lock()?;
        let replay = &mut inner.replay;
        let changes = py.detach(move || -> Result<Vec<DiagnosisChange>, String> {
            let mut changes = Vec::new();
            let mut events = Vec::new();
            let mut row = Vec::with_capacity(data.len());
            for r in 0..rows {
                row.clear();
                row.extend(
                    data.iter()
                        .map(|c| c.get(r).copied().filter(|v| !v.is_nan())),
                );
                let s = mapping
                    .sample(row.iter().copied())
                    .map_err(|e| format!("row {r}: {e}"))?;
                replay.push(&s, &mut events);
                diagnosis_changes(std::mem::take(&mut events), &mut changes);
            }
            Ok(changes)
        });
        changes_dict(py, &changes.map_err(error)?)
    }

    /// The supervisor's state as bytes (checksummed), to restore later.
    fn snapshot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        Ok(PyBytes::new(
            py,
            &self.lock()?.replay.supervisor().snapshot(),
        ))
    }

    /// Restores a snapshot of the same detector set and version; refused with the reason
    /// otherwise (the supervisor is then unchanged).
    fn restore(&self, snapshot: &[u8]) -> PyResult<()> {
        self.lock()?
            .replay
            .supervisor_mut()
            .restore(snapshot)
            .map_err(|e| error(format!("restore refused: {e}")))
    }

    /// The driver's reset: re-inflated to placard, relearn.
    fn reset(&self) -> PyResult<()> {
        self.lock()?.replay.supervisor_mut().reset();
        Ok(())
    }

    /// The replay summary so far (JSON): samples, lamp, each detector's shares.
    fn summary(&self) -> PyResult<String> {
        Ok(serde_json::Value::Object(self.lock()?.replay.summary()).to_string())
    }
}
