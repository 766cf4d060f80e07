//! CAN logs from Python: decoded frame by frame, or replayed through the supervisor.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use itpms_can::{Database, FrameReader};
use itpms_replay::{LogDrive, Replay, restore_state, store_state};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::columns::to_bytes;
use crate::supervisor::{changes_dict, diagnosis_changes};
use crate::{error, setup};

/// The warnings kept of a replay (malformed lines skipped), at most.
const WARNINGS: usize = 100;

/// The decoded frames of a log as columns: `t` (s), `id`, the message's index into the
/// returned message names, then one column per signal (NaN where a frame does not carry
/// it). A signal name two messages share is `MESSAGE.SIGNAL`. `messages` keeps only those.
#[pyfunction]
#[pyo3(signature = (log, dbc, messages=None, strict=false))]
#[allow(clippy::type_complexity)]
pub(crate) fn decode<'py>(
    py: Python<'py>,
    log: PathBuf,
    dbc: PathBuf,
    messages: Option<Vec<String>>,
    strict: bool,
) -> PyResult<(
    Bound<'py, PyBytes>,
    Vec<u32>,
    Vec<u32>,
    Vec<String>,
    Vec<String>,
    Vec<Bound<'py, PyBytes>>,
    u64,
)> {
    let db = Database::from_file(&dbc).map_err(error)?;
    if let Some(wanted) = &messages
        && let Some(bad) = wanted.iter().find(|m| db.message_by_name(m).is_none())
    {
        return Err(error(format!(
            "message `{bad}` is not in {}",
            dbc.display()
        )));
    }
    let decoded = py.detach(move || -> Result<_, String> {
        let mut reader = FrameReader::open(&log, strict).map_err(|e| e.to_string())?;
        // Signal names that more than one message carries are qualified.
        let mut count: BTreeMap<&str, usize> = BTreeMap::new();
        for m in db.messages() {
            for s in &m.signals {
                *count.entry(s.name.as_str()).or_default() += 1;
            }
        }
        let mut t = Vec::new();
        let mut ids = Vec::new();
        let mut msg = Vec::new();
        let mut names: Vec<String> = Vec::new();
        let mut column_of: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        let mut columns: Vec<Vec<f64>> = Vec::new();
        let mut values = Vec::new();
        let mut unknown = 0u64;
        while let Some(frame) = reader
            .next_frame(|_| {})
            .map_err(|e| format!("{}: {e}", log.display()))?
        {
            let Some(index) = db.index_of(frame.id, frame.extended) else {
                unknown += 1;
                continue;
            };
            let Some(m) = db.messages().get(index) else {
                continue;
            };
            if messages.as_ref().is_some_and(|w| !w.contains(&m.name)) {
                continue;
            }
            m.decode_into(frame.payload(), &mut values);
            let row = t.len();
            t.push(frame.time_s);
            ids.push(frame.id);
            msg.push(index as u32);
            for (i, v) in &values {
                let Some(sig) = m.signals.get(*i) else {
                    continue;
                };
                let c = *column_of.entry((index, *i)).or_insert_with(|| {
                    let name = if count.get(sig.name.as_str()).copied().unwrap_or(0) > 1 {
                        format!("{}.{}", m.name, sig.name)
                    } else {
                        sig.name.clone()
                    };
                    names.push(name);
                    columns.push(Vec::new());
                    columns.len() - 1
                });
                if let Some(col) = columns.get_mut(c) {
                    col.resize(row, f64::NAN);
                    col.push(*v);
                }
            }
        }
        for col in &mut columns {
            col.resize(t.len(), f64::NAN);
        }
        let message_names = db.messages().iter().map(|m| m.name.clone()).collect();
        Ok((t, ids, msg, message_names, names, columns, unknown))
    });
    let (t, ids, msg, message_names, names, columns, unknown) = decoded.map_err(error)?;
    Ok((
        to_bytes(py, &t),
        ids,
        msg,
        message_names,
        names,
        columns.iter().map(|c| to_bytes(py, c)).collect(),
        unknown,
    ))
}

/// Replays logs as one drive, as `itpms replay --json` does; returns the diagnosis changes
/// (a dictionary of lists), the status changes (JSON lines) and the summary (JSON).
#[pyfunction]
#[pyo3(signature = (logs, dbc=None, map=None, config_kind="default", config_text=None, vehicle_kind=None, vehicle_text=None, state=None, strict=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn replay<'py>(
    py: Python<'py>,
    logs: Vec<PathBuf>,
    dbc: Option<PathBuf>,
    map: Option<PathBuf>,
    config_kind: &str,
    config_text: Option<&str>,
    vehicle_kind: Option<&str>,
    vehicle_text: Option<&str>,
    state: Option<PathBuf>,
    strict: bool,
) -> PyResult<(Bound<'py, PyDict>, Vec<String>, String)> {
    let (_, mut supervisor) = setup::build(config_kind, config_text, vehicle_kind, vehicle_text)?;
    let done = py.detach(move || -> Result<_, String> {
        let resumed_s = match &state {
            Some(path) => restore_state(&mut supervisor, path).map_err(|e| format!("state {e}"))?,
            None => 0.0,
        };
        let mut replay = Replay::new(supervisor);
        replay.resume_after(resumed_s);
        let warnings = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&warnings);
        let mut drive = LogDrive::open(&logs, dbc.as_deref(), map.as_deref(), strict)
            .map_err(|e| e.to_string())?
            .on_error(move |e| {
                if let Ok(mut w) = sink.lock()
                    && w.len() < WARNINGS
                {
                    w.push(format!("skipped {e}"));
                }
            });
        let mut changes = Vec::new();
        let mut status = Vec::new();
        let mut events = Vec::new();
        while let Some(sample) = drive.next_sample().map_err(|e| e.to_string())? {
            replay.push(&sample, &mut events);
            for e in &events {
                if let itpms_replay::Event::Status(s) = e {
                    status.push(s.to_json().to_string());
                }
            }
            diagnosis_changes(std::mem::take(&mut events), &mut changes);
        }
        if let Some(path) = &state {
            store_state(replay.supervisor(), path, replay.end_s())
                .map_err(|e| format!("state {e}"))?;
        }
        let mut fields = replay.summary();
        fields.extend(drive.summary_fields());
        let w = warnings.lock().map(|w| w.clone()).unwrap_or_default();
        fields.insert("warnings".into(), serde_json::json!(w));
        Ok((
            changes,
            status,
            serde_json::Value::Object(fields).to_string(),
        ))
    });
    let (changes, status, summary) = done.map_err(error)?;
    Ok((changes_dict(py, &changes)?, status, summary))
}
