//! `itpms replay`: recorded drives through the supervisor, saying why: the diagnosis
//! changes, each detector's lasting status changes (a missing signal named), the detectors
//! behind a malfunction indication, and each detector's share of time available, learning,
//! outside its zone or missing a signal. Several logs are one drive; `--state` carries the
//! supervisor over ignition cycles as an ECU does.

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use clap::Args;
use itpms_detectors::{Config, Registry};
use itpms_replay::{
    DiagnosisChange, Event, LogDrive, Replay, ReplayError, StatusChange, restore_state, store_state,
};
use serde_json::json;

use crate::can_cmd::{quiet_when_closed, report, write_error};

/// `itpms replay LOG... [--dbc FILE.dbc --map FILE.toml] [--vehicle FILE.toml]
/// [--config FILE] [--state FILE] [--json]`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The logs, in order: candump, Vector ASC or BLF, ASAM MDF4 (with --dbc and --map), or the CSV
    /// `itpms simulate` writes. Several logs are one drive split into files: no gap, no
    /// relearning.
    #[arg(required = true, num_args = 1..)]
    pub logs: Vec<PathBuf>,
    /// The DBC file.
    #[arg(long, value_name = "FILE.dbc")]
    pub dbc: Option<PathBuf>,
    /// The signal map (TOML): which message and signal carries each sample field.
    #[arg(long, value_name = "FILE.toml")]
    pub map: Option<PathBuf>,
    /// The vehicle file (the simulator's schema): the car the detectors are configured for
    /// (else the configuration's [vehicle] section, else the default vehicle).
    #[arg(long, value_name = "FILE.toml")]
    pub vehicle: Option<PathBuf>,
    /// Supervisor and detector configuration (TOML or JSON); the default set without it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The supervisor's stored state, as an ECU keeps it over ignition cycles: restored
    /// before the replay from the snapshot slots FILE.a and FILE.b (if there are any) and
    /// stored after; the drive's timeline continues after the stored one. A state of another
    /// detector set or version is refused, naming why.
    #[arg(long, value_name = "FILE")]
    pub state: Option<PathBuf>,
    /// One JSON line per diagnosis change and per lasting detector status change, and a
    /// final summary line.
    #[arg(long)]
    pub json: bool,
    /// Stop at the first malformed line instead of reporting and skipping it.
    #[arg(long)]
    pub strict: bool,
}

/// Runs `itpms replay`.
pub fn replay(args: ReplayArgs) -> Result<(), String> {
    quiet_when_closed(replay_inner(args))
}

fn replay_inner(args: ReplayArgs) -> Result<(), String> {
    let config = match &args.config {
        Some(path) => Config::from_file(path).map_err(|e| e.to_string())?,
        None => Config::default_set().map_err(|e| e.to_string())?,
    };
    let config = match &args.vehicle {
        Some(path) => config
            .with_vehicle(itpms_sim::vehicle::from_file(path).map_err(|e| e.to_string())?)
            .map_err(|e| e.to_string())?,
        None => config,
    };
    let mut supervisor = config
        .build(&Registry::builtin())
        .map_err(|e| e.to_string())?;
    // The stored drive ended at `resumed_s`; this one starts after an ignition off.
    let resumed_s = match &args.state {
        Some(path) => restore_state(&mut supervisor, path).map_err(|e| format!("--state {e}"))?,
        None => 0.0,
    };
    let mut replay = Replay::new(supervisor);
    replay.resume_after(resumed_s);
    let mut drive = LogDrive::open(
        &args.logs,
        args.dbc.as_deref(),
        args.map.as_deref(),
        args.strict,
    )
    .map_err(|e| match e {
        ReplayError::NoDbcOrMap => "a CAN log needs --dbc FILE.dbc and --map FILE.toml".into(),
        e => e.to_string(),
    })?
    .on_error(report);
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let io = write_error;
    let mut events = Vec::new();
    while let Some(sample) = drive.next_sample().map_err(|e| e.to_string())? {
        events.clear();
        replay.push(&sample, &mut events);
        for event in &events {
            match event {
                Event::Status(change) => write_status(&mut out, change, args.json),
                Event::Diagnosis(change) => write_change(&mut out, change, args.json),
            }
            .map_err(io)?;
        }
    }
    if let Some(path) = &args.state {
        store_state(replay.supervisor(), path, replay.end_s())
            .map_err(|e| format!("--state {e}"))?;
    }
    let mut fields = replay.summary();
    fields.extend(drive.summary_fields());
    let summary = json!({ "summary": fields });
    if args.json {
        writeln!(out, "{summary}").map_err(io)?;
    } else {
        write_shares(&mut out, &replay.shares(), replay.replayed_s()).map_err(io)?;
        writeln!(
            out,
            "{} samples; lamp {}{}; {summary}",
            replay.samples(),
            if replay.supervisor().diagnosis().tell_tale {
                "ON"
            } else {
                "off"
            },
            replay
                .lamp_first_lit_s()
                .map_or(String::new(), |t| format!(" since {t:.1} s"))
        )
        .map_err(io)?;
    }
    out.flush().map_err(io)
}

fn write_change(out: &mut impl Write, c: &DiagnosisChange, json: bool) -> std::io::Result<()> {
    if json {
        return writeln!(out, "{}", c.to_json());
    }
    writeln!(
        out,
        "{:9.2} s  lamp {}  malfunction {}  {} {}{}{}{}{}",
        c.t_s,
        if c.lamp { "ON " } else { "off" },
        if c.malfunction { "ON " } else { "off" },
        c.kind.as_deref().unwrap_or("no finding"),
        c.wheels.join("+"),
        c.confidence
            .map_or(String::new(), |v| format!(" (confidence {v:.2})")),
        if c.contributors.is_empty() {
            String::new()
        } else {
            format!(" by {}", c.contributors.join(", "))
        },
        if c.lost_signals.is_empty() {
            String::new()
        } else {
            format!(" (lost: {})", c.lost_signals.join(", "))
        },
        if c.why.is_empty() {
            String::new()
        } else {
            let w: Vec<String> = c.why.iter().map(|(n, r)| format!("{n}: {r}")).collect();
            format!(" -- why: {}", w.join("; "))
        },
    )
}

fn write_status(out: &mut impl Write, change: &StatusChange, json: bool) -> std::io::Result<()> {
    if json {
        writeln!(out, "{}", change.to_json())
    } else {
        writeln!(
            out,
            "{:9.2} s  {}: {}",
            change.t_s, change.detector, change.reason
        )
    }
}

/// Each detector's shares as a table.
fn write_shares(
    out: &mut impl Write,
    detectors: &serde_json::Value,
    total_s: f64,
) -> std::io::Result<()> {
    writeln!(
        out,
        "detector availability over {:.0} s: available / learning / outside zone / missing a signal / data gap",
        total_s
    )?;
    for d in detectors.as_array().into_iter().flatten() {
        let pct = |k: &str| 100.0 * d[k].as_f64().unwrap_or(0.0);
        let missing: Vec<String> = d["missing"]
            .as_object()
            .into_iter()
            .flatten()
            .map(|(k, v)| format!("{k} {:.0} %", 100.0 * v.as_f64().unwrap_or(0.0)))
            .collect();
        writeln!(
            out,
            "  {:<24} {:5.1} % {:5.1} % {:5.1} % {:5.1} % {:5.1} %{}",
            d["detector"].as_str().unwrap_or("?"),
            pct("available"),
            pct("learning"),
            pct("outside_zone"),
            pct("missing_signal"),
            pct("data_gap"),
            if missing.is_empty() {
                String::new()
            } else {
                format!("  (missing: {})", missing.join(", "))
            }
        )?;
    }
    Ok(())
}
