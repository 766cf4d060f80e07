//! `itpms replay`: recorded drives through the supervisor, saying why: the diagnosis
//! changes, each detector's lasting status changes (a missing signal named), the detectors
//! behind a malfunction indication, and each detector's share of time available, learning,
//! outside its zone or missing a signal. Several logs are one drive; `--state` carries the
//! supervisor over ignition cycles as an ECU does.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use clap::Args;
use itpms_can::{BuildStats, Database, FrameReader, SampleBuilder, SignalMap, SimCsvReader};
use itpms_core::{Diagnosis, VehicleSample, Wheel};
use itpms_detectors::{Config, Registry};
use itpms_supervisor::{FileSlots, SnapshotSlots, Stored, Supervisor};
use serde_json::json;

use crate::availability::{Availability, Change};
use crate::can_cmd::{open, quiet_when_closed, report, write_error};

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

/// One log file being read.
enum Source {
    Can(Box<FrameReader<BufReader<File>>>),
    Csv(SimCsvReader<BufReader<File>>),
}

fn is_csv(path: &Path, first_line: &str) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
        || first_line.starts_with("time_s,")
}

/// The files' timestamps on one timeline.
struct Timeline {
    /// Added to every timestamp of the current file, s.
    shift_s: f64,
    /// Whether the current file has given its first timestamp.
    started: bool,
    /// The last timestamp given (shifted), s.
    last_s: f64,
}

impl Timeline {
    /// Moves a timestamp of the current file onto the drive's timeline: a file that starts
    /// before the previous one ended (an ASC log counts from its own start) follows it.
    fn place(&mut self, t: f64) -> f64 {
        if !self.started {
            self.started = true;
            if t + self.shift_s < self.last_s {
                self.shift_s = self.last_s + 0.01 - t;
            }
        }
        let placed = t + self.shift_s;
        self.last_s = self.last_s.max(placed);
        placed
    }
}

/// The samples of several logs in order, as one drive: one sample builder for all, each
/// file's timeline moved on when it starts before the previous one ended (ASC logs count
/// from their own start).
struct Drive {
    logs: Vec<PathBuf>,
    next: usize,
    current: Option<Source>,
    builder: Option<SampleBuilder>,
    strict: bool,
    timeline: Timeline,
    /// Frames read, malformed lines and skipped objects over all files.
    frames: u64,
    malformed: u64,
    skipped: u64,
}

impl Drive {
    fn new(args: &ReplayArgs) -> Result<Self, String> {
        let any_csv = args
            .logs
            .iter()
            .map(|p| Ok(is_csv(p, &first_line(p)?)))
            .collect::<Result<Vec<bool>, String>>()?;
        let builder = if any_csv.iter().all(|&c| c) {
            None
        } else if any_csv.iter().any(|&c| c) {
            return Err("the logs mix simulator CSV and CAN logs".into());
        } else {
            let (Some(dbc), Some(map)) = (&args.dbc, &args.map) else {
                return Err("a CAN log needs --dbc FILE.dbc and --map FILE.toml".into());
            };
            let db = Database::from_file(dbc).map_err(|e| e.to_string())?;
            let map = SignalMap::from_file(map).map_err(|e| format!("{}: {e}", map.display()))?;
            Some(SampleBuilder::new(db, &map).map_err(|e| e.to_string())?)
        };
        Ok(Drive {
            logs: args.logs.clone(),
            next: 0,
            current: None,
            builder,
            strict: args.strict,
            timeline: Timeline {
                shift_s: 0.0,
                started: false,
                last_s: f64::NEG_INFINITY,
            },
            frames: 0,
            malformed: 0,
            skipped: 0,
        })
    }

    fn open_next(&mut self) -> Result<bool, String> {
        let Some(path) = self.logs.get(self.next) else {
            return Ok(false);
        };
        self.next += 1;
        self.current = Some(if self.builder.is_none() {
            Source::Csv(
                SimCsvReader::new(open(path)?, self.strict)
                    .map_err(|e| format!("{}: {e}", path.display()))?,
            )
        } else {
            Source::Can(Box::new(
                FrameReader::open(path, self.strict).map_err(|e| e.to_string())?,
            ))
        });
        self.timeline.started = false;
        Ok(true)
    }

    fn path(&self) -> String {
        self.logs
            .get(self.next.saturating_sub(1))
            .map(|p| p.display().to_string())
            .unwrap_or_default()
    }

    fn next_sample(&mut self) -> Result<Option<VehicleSample<'static>>, String> {
        loop {
            if self.current.is_none() && !self.open_next()? {
                return Ok(None);
            }
            let path = self.path();
            let got = match self.current.as_mut() {
                Some(Source::Can(reader)) => {
                    let mut out = None;
                    while let Some(mut frame) = reader
                        .next_frame(report)
                        .map_err(|e| format!("{path}: {e}"))?
                    {
                        self.frames += 1;
                        frame.time_s = self.timeline.place(frame.time_s);
                        if let Some(s) = self.builder.as_mut().and_then(|b| b.push(&frame)) {
                            out = Some(s);
                            break;
                        }
                    }
                    let st = reader.stats();
                    if out.is_none() {
                        self.malformed += st.malformed;
                        self.skipped += st.skipped;
                    }
                    out
                }
                Some(Source::Csv(reader)) => {
                    let s = reader
                        .next_sample(report)
                        .map_err(|e| format!("{path}: {e}"))?;
                    s.map(|mut s| {
                        s.time_s = self.timeline.place(s.time_s);
                        s
                    })
                }
                None => None,
            };
            match got {
                Some(s) => return Ok(Some(s)),
                None => self.current = None,
            }
        }
    }

    fn build_stats(&self) -> Option<BuildStats> {
        self.builder.as_ref().map(SampleBuilder::stats)
    }
}

fn first_line(path: &Path) -> Result<String, String> {
    let mut input = open(path)?;
    let buf = input
        .fill_buf()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(String::from_utf8_lossy(buf)
        .lines()
        .next()
        .unwrap_or("")
        .to_string())
}

/// What changed in a diagnosis (and the signals lost) that is worth a line.
fn signature(d: &Diagnosis, lost: u32) -> (bool, bool, Option<(String, u8)>, u32) {
    (
        d.tell_tale,
        d.malfunction,
        d.finding.map(|f| (f.kind.to_string(), f.wheels.bits())),
        lost,
    )
}

fn wheels_of(d: &Diagnosis) -> Vec<String> {
    d.finding
        .map(|f| f.wheels.iter().map(|w: Wheel| w.to_string()).collect())
        .unwrap_or_default()
}

/// The replay's own record in the snapshot slots: a tag, the drive's last time, then the
/// supervisor's snapshot.
const STATE_TAG: &[u8; 8] = b"ITPMSRP1";

/// Restores the supervisor from `--state`; returns the stored drive's last time (0 when
/// there was no state).
fn restore_state(supervisor: &mut Supervisor, path: &Path) -> Result<f64, String> {
    let mut slots = SnapshotSlots::new(FileSlots::new(path));
    let name = path.display();
    match slots.load().map_err(|e| format!("--state {name}: {e}"))? {
        Stored::Empty => Ok(0.0),
        Stored::Damaged => Err(format!(
            "--state {name}: both snapshot slots are damaged (refused; delete {name}.a and {name}.b to start afresh)"
        )),
        Stored::Snapshot(bytes) => {
            let (time, snapshot) = match bytes.strip_prefix(STATE_TAG.as_slice()) {
                Some(rest) if rest.len() >= 8 => {
                    let (t, snap) = rest.split_at(8);
                    let t = f64::from_le_bytes(t.try_into().unwrap_or([0; 8]));
                    (if t.is_finite() { t } else { 0.0 }, snap)
                }
                _ => (0.0, bytes.as_slice()),
            };
            supervisor
                .restore(snapshot)
                .map_err(|e| format!("--state {name}: refused: {e}"))?;
            Ok(time)
        }
    }
}

fn store_state(supervisor: &Supervisor, path: &Path, last_s: f64) -> Result<(), String> {
    let mut record = STATE_TAG.to_vec();
    record.extend_from_slice(&last_s.to_le_bytes());
    record.extend_from_slice(&supervisor.snapshot());
    SnapshotSlots::new(FileSlots::new(path))
        .store(&record)
        .map_err(|e| format!("--state {}: {e}", path.display()))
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
    let names = supervisor.detector_names();
    // The stored drive ended at `resumed_s`; this one starts after an ignition off.
    let resumed_s = match &args.state {
        Some(path) => restore_state(&mut supervisor, path)?,
        None => 0.0,
    };
    let start_s = if resumed_s > 0.0 {
        resumed_s + 60.0
    } else {
        0.0
    };
    let mut drive = Drive::new(&args)?;
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let io = write_error;
    let mut last = (false, false, None, 0);
    let (mut samples, mut lamp_at, mut malfunction_at) = (0u64, None, None);
    let mut availability = Availability::new(names.len());
    let mut end_s = start_s;
    while let Some(mut sample) = drive.next_sample()? {
        samples += 1;
        sample.time_s += start_s;
        end_s = sample.time_s;
        supervisor.update(&sample);
        let d = supervisor.diagnosis();
        for change in availability.update(d.time_s, &d.contributions) {
            write_status(&mut out, &change, &names, args.json).map_err(io)?;
        }
        let lost_set = supervisor.lost_signals();
        let sig = signature(d, lost_set.bits());
        if sig == last {
            continue;
        }
        last = sig;
        let lost: Vec<&str> = lost_set.iter().map(|s| s.name()).collect();
        if d.tell_tale && lamp_at.is_none() {
            lamp_at = Some(d.time_s);
        }
        if d.malfunction && malfunction_at.is_none() {
            malfunction_at = Some(d.time_s);
        }
        let contributors: Vec<&str> = d
            .contributions
            .iter()
            .filter(|c| c.evidence > 0.0)
            .filter_map(|c| names.get(c.detector).map(String::as_str))
            .collect();
        // While the malfunction indication is lit: each detector that is not available, and
        // why.
        let why = if d.malfunction {
            Availability::why(&d.contributions, &names)
        } else {
            Vec::new()
        };
        let kind = d.finding.map(|f| f.kind.to_string());
        let confidence = d.finding.map(|f| f.confidence);
        if args.json {
            let why: Vec<_> = why
                .iter()
                .map(|(n, r)| json!({"detector": n, "reason": r}))
                .collect();
            let line = json!({
                "t": d.time_s, "lamp": d.tell_tale, "malfunction": d.malfunction,
                "wheels": wheels_of(d), "kind": kind, "confidence": confidence,
                "contributors": contributors, "lost_signals": lost, "why": why,
            });
            writeln!(out, "{line}").map_err(io)?;
        } else {
            writeln!(
                out,
                "{:9.2} s  lamp {}  malfunction {}  {} {}{}{}{}{}",
                d.time_s,
                if d.tell_tale { "ON " } else { "off" },
                if d.malfunction { "ON " } else { "off" },
                kind.as_deref().unwrap_or("no finding"),
                wheels_of(d).join("+"),
                confidence.map_or(String::new(), |c| format!(" (confidence {c:.2})")),
                if contributors.is_empty() {
                    String::new()
                } else {
                    format!(" by {}", contributors.join(", "))
                },
                if lost.is_empty() {
                    String::new()
                } else {
                    format!(" (lost: {})", lost.join(", "))
                },
                if why.is_empty() {
                    String::new()
                } else {
                    let w: Vec<String> = why.iter().map(|(n, r)| format!("{n}: {r}")).collect();
                    format!(" -- why: {}", w.join("; "))
                },
            )
            .map_err(io)?;
        }
    }
    if let Some(path) = &args.state {
        store_state(&supervisor, path, end_s)?;
    }
    let d = supervisor.diagnosis();
    let build = drive.build_stats();
    let detectors = availability.shares(&names);
    let summary = json!({
        "summary": {
            "samples": samples, "frames": drive.frames, "malformed_lines": drive.malformed,
            "skipped_objects": drive.skipped, "logs": args.logs.len(),
            "ignored_frames": build.map(|b| b.ignored), "short_signals": build.map(|b| b.short),
            "out_of_range_signals": build.map(|b| b.out_of_range),
            "qualified_invalid_signals": build.map(|b| b.qualified_invalid),
            "counter_dropped_frames": build.map(|b| b.counter_stuck),
            "checksum_dropped_frames": build.map(|b| b.checksum_failed),
            "lamp": d.tell_tale, "lamp_first_lit_s": lamp_at, "wheels": wheels_of(d),
            "kind": d.finding.map(|f| f.kind.to_string()),
            "malfunction_first_lit_s": malfunction_at,
            "replayed_s": availability.total_s(), "resumed_from_s": (resumed_s > 0.0).then_some(resumed_s),
            "detectors": detectors,
        }
    });
    if args.json {
        writeln!(out, "{summary}").map_err(io)?;
    } else {
        write_shares(&mut out, &detectors, availability.total_s()).map_err(io)?;
        writeln!(
            out,
            "{samples} samples; lamp {}{}; {summary}",
            if d.tell_tale { "ON" } else { "off" },
            lamp_at.map_or(String::new(), |t| format!(" since {t:.1} s"))
        )
        .map_err(io)?;
    }
    out.flush().map_err(io)
}

fn write_status(
    out: &mut impl Write,
    change: &Change,
    names: &[String],
    json: bool,
) -> std::io::Result<()> {
    let name = names.get(change.detector).map_or("?", String::as_str);
    if json {
        let line = json!({"t": change.t_s, "detector": name, "status": change.status.key(),
            "reason": change.status.reason()});
        writeln!(out, "{line}")
    } else {
        writeln!(
            out,
            "{:9.2} s  {name}: {}",
            change.t_s,
            change.status.reason()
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
