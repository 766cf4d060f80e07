//! `itpms decode` and `itpms replay`: CAN logs (candump, Vector ASC) through a DBC file, and
//! recorded drives through the supervisor.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use clap::Args;
use itpms_can::{CanError, Database, FrameReader, SampleBuilder, SignalMap, SimCsvReader};
use itpms_core::{Diagnosis, VehicleSample, Wheel};
use itpms_detectors::{Config, Registry};
use serde_json::json;

/// `itpms decode LOG --dbc FILE.dbc [--json]`.
#[derive(Debug, Args)]
pub struct DecodeArgs {
    /// The log: candump (`-l` format) or Vector ASC.
    pub log: PathBuf,
    /// The DBC file.
    #[arg(long, value_name = "FILE.dbc")]
    pub dbc: PathBuf,
    /// One JSON object per decoded frame: {"t", "id", "message", "signals": {NAME: VALUE}}.
    #[arg(long)]
    pub json: bool,
    /// Stop at the first malformed line instead of reporting and skipping it.
    #[arg(long)]
    pub strict: bool,
}

/// `itpms replay LOG [--dbc FILE.dbc --map FILE.toml] [--vehicle FILE.toml] [--config FILE]
/// [--json]`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The log: candump or Vector ASC (with --dbc and --map), or the CSV `itpms simulate`
    /// writes.
    pub log: PathBuf,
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
    /// One JSON line per diagnosis change and a final summary line.
    #[arg(long)]
    pub json: bool,
    /// Stop at the first malformed line instead of reporting and skipping it.
    #[arg(long)]
    pub strict: bool,
}

fn open(path: &Path) -> Result<BufReader<File>, String> {
    File::open(path)
        .map(|f| BufReader::with_capacity(1 << 16, f))
        .map_err(|e| format!("{}: {e}", path.display()))
}

fn report(e: &CanError) {
    eprintln!("skipped {e}");
}

/// The message of a write error; a closed pipe (`| head`) ends the output quietly.
const CLOSED: &str = "output closed";

fn write_error(e: std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        CLOSED.into()
    } else {
        format!("writing: {e}")
    }
}

fn quiet_when_closed(r: Result<(), String>) -> Result<(), String> {
    match r {
        Err(e) if e == CLOSED => Ok(()),
        other => other,
    }
}

/// Runs `itpms decode`.
pub fn decode(args: DecodeArgs) -> Result<(), String> {
    quiet_when_closed(decode_inner(args))
}

/// Runs `itpms replay`.
pub fn replay(args: ReplayArgs) -> Result<(), String> {
    quiet_when_closed(replay_inner(args))
}

fn decode_inner(args: DecodeArgs) -> Result<(), String> {
    let db = Database::from_file(&args.dbc).map_err(|e| e.to_string())?;
    let mut reader = FrameReader::new(open(&args.log)?, None, args.strict);
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let mut values = Vec::new();
    let (mut decoded, mut unknown, mut short) = (0u64, 0u64, 0u64);
    let io = write_error;
    while let Some(frame) = reader
        .next_frame(report)
        .map_err(|e| format!("{}: {e}", args.log.display()))?
    {
        let Some(m) = db.message(frame.id, frame.extended) else {
            unknown += 1;
            continue;
        };
        short += m.decode_into(frame.payload(), &mut values) as u64;
        decoded += 1;
        if args.json {
            let signals: serde_json::Map<String, serde_json::Value> = values
                .iter()
                .filter_map(|(i, v)| m.signals.get(*i).map(|s| (s.name.clone(), json!(v))))
                .collect();
            let line =
                json!({"t": frame.time_s, "id": frame.id, "message": m.name, "signals": signals});
            writeln!(out, "{line}").map_err(io)?;
        } else {
            write!(out, "{:.6} {:#x} {}", frame.time_s, frame.id, m.name).map_err(io)?;
            for (i, v) in &values {
                if let Some(s) = m.signals.get(*i) {
                    write!(out, " {}={v}{}", s.name, unit_suffix(&s.unit)).map_err(io)?;
                }
            }
            writeln!(out).map_err(io)?;
        }
    }
    out.flush().map_err(io)?;
    let st = reader.stats();
    eprintln!(
        "{} frames: {decoded} decoded, {unknown} of identifiers the DBC does not know, {short} signals the data were too short for; {} malformed lines skipped",
        st.frames, st.malformed
    );
    Ok(())
}

fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// The samples of a log, one at a time.
enum Source {
    Can(FrameReader<BufReader<File>>, Box<SampleBuilder>),
    Csv(SimCsvReader<BufReader<File>>),
}

impl Source {
    fn next(&mut self) -> Result<Option<VehicleSample<'static>>, CanError> {
        match self {
            Source::Can(reader, builder) => {
                while let Some(frame) = reader.next_frame(report)? {
                    if let Some(s) = builder.push(&frame) {
                        return Ok(Some(s));
                    }
                }
                Ok(None)
            }
            Source::Csv(reader) => reader.next_sample(report),
        }
    }
}

fn is_csv(path: &Path, first_line: &str) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
        || first_line.starts_with("time_s,")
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
    let mut input = open(&args.log)?;
    let first = input
        .fill_buf()
        .map(|b| {
            String::from_utf8_lossy(b)
                .lines()
                .next()
                .unwrap_or("")
                .to_string()
        })
        .map_err(|e| format!("{}: {e}", args.log.display()))?;
    let mut source = if is_csv(&args.log, &first) {
        Source::Csv(
            SimCsvReader::new(input, args.strict)
                .map_err(|e| format!("{}: {e}", args.log.display()))?,
        )
    } else {
        let (Some(dbc), Some(map)) = (&args.dbc, &args.map) else {
            return Err("a CAN log needs --dbc FILE.dbc and --map FILE.toml".into());
        };
        let db = Database::from_file(dbc).map_err(|e| e.to_string())?;
        let map = SignalMap::from_file(map).map_err(|e| format!("{}: {e}", map.display()))?;
        let builder = SampleBuilder::new(db, &map).map_err(|e| e.to_string())?;
        Source::Can(
            FrameReader::new(input, None, args.strict),
            Box::new(builder),
        )
    };
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let io = write_error;
    let mut last = (false, false, None, 0);
    let (mut samples, mut lamp_at) = (0u64, None);
    while let Some(sample) = source
        .next()
        .map_err(|e| format!("{}: {e}", args.log.display()))?
    {
        samples += 1;
        supervisor.update(&sample);
        let lost_set = supervisor.lost_signals();
        let d = supervisor.diagnosis();
        let sig = signature(d, lost_set.bits());
        if sig == last {
            continue;
        }
        last = sig;
        let lost: Vec<&str> = lost_set.iter().map(|s| s.name()).collect();
        if d.tell_tale && lamp_at.is_none() {
            lamp_at = Some(d.time_s);
        }
        let contributors: Vec<&str> = d
            .contributions
            .iter()
            .filter(|c| c.evidence > 0.0)
            .filter_map(|c| names.get(c.detector).map(String::as_str))
            .collect();
        let kind = d.finding.map(|f| f.kind.to_string());
        let confidence = d.finding.map(|f| f.confidence);
        if args.json {
            let line = json!({
                "t": d.time_s, "lamp": d.tell_tale, "malfunction": d.malfunction,
                "wheels": wheels_of(d), "kind": kind, "confidence": confidence,
                "contributors": contributors, "lost_signals": lost,
            });
            writeln!(out, "{line}").map_err(io)?;
        } else {
            writeln!(
                out,
                "{:9.2} s  lamp {}  malfunction {}  {} {}{}{}{}",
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
            )
            .map_err(io)?;
        }
    }
    let d = supervisor.diagnosis();
    let (frames, malformed, build) = match &source {
        Source::Can(r, b) => (r.stats().frames, r.stats().malformed, Some(b.stats())),
        Source::Csv(_) => (0, 0, None),
    };
    let summary = json!({
        "summary": {
            "samples": samples, "frames": frames, "malformed_lines": malformed,
            "ignored_frames": build.map(|b| b.ignored), "short_signals": build.map(|b| b.short),
            "out_of_range_signals": build.map(|b| b.out_of_range),
            "lamp": d.tell_tale, "lamp_first_lit_s": lamp_at, "wheels": wheels_of(d),
            "kind": d.finding.map(|f| f.kind.to_string()),
        }
    });
    if args.json {
        writeln!(out, "{summary}").map_err(io)?;
    } else {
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
