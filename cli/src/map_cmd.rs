//! `itpms map check LOG --dbc F --map F`: what a signal map gives from a real log, field by
//! field (seen or not, rate, range, share of time stale or invalid), and what the detector
//! set needs that the map does not give.

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use clap::{Args, Subcommand};
use itpms_can::{Database, FrameReader, SampleBuilder, SignalMap, field_signal};
use itpms_core::{Signal, SignalSet};
use itpms_detectors::{Config, Registry};
use serde_json::json;

use crate::can_cmd::{quiet_when_closed, report, write_error};
use itpms_replay::Availability;

/// `itpms map ...`.
#[derive(Debug, Args)]
pub struct MapArgs {
    /// What to do with the map.
    #[command(subcommand)]
    pub command: MapCommand,
}

/// The `map` subcommands.
#[derive(Debug, Subcommand)]
pub enum MapCommand {
    /// Check a signal map against a log: each mapped field seen or not, its rate, its range,
    /// its share of time stale or invalid; and what the detectors need that it does not give.
    Check(CheckArgs),
}

/// `itpms map check LOG --dbc FILE.dbc --map FILE.toml [--config FILE] [--json]`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The log: candump, Vector ASC, Vector BLF or ASAM MDF4.
    pub log: PathBuf,
    /// The DBC file.
    #[arg(long, value_name = "FILE.dbc")]
    pub dbc: PathBuf,
    /// The signal map (TOML).
    #[arg(long, value_name = "FILE.toml")]
    pub map: PathBuf,
    /// The detector set whose needs are checked (the default set without it).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// One JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `itpms map`.
pub fn run(args: MapArgs) -> Result<(), String> {
    match args.command {
        MapCommand::Check(a) => quiet_when_closed(check(a)),
    }
}

/// What was seen of one field over the samples.
#[derive(Clone, Debug, Default)]
struct FieldSeen {
    frames: u64,
    valid: u64,
    invalid: u64,
    min: f64,
    max: f64,
}

fn check(args: CheckArgs) -> Result<(), String> {
    let db = Database::from_file(&args.dbc).map_err(|e| e.to_string())?;
    let map =
        SignalMap::from_file(&args.map).map_err(|e| format!("{}: {e}", args.map.display()))?;
    let mut builder = SampleBuilder::new(db.clone(), &map).map_err(|e| e.to_string())?;
    let config = match &args.config {
        Some(path) => Config::from_file(path).map_err(|e| e.to_string())?,
        None => Config::default_set().map_err(|e| e.to_string())?,
    };
    let mut supervisor = config
        .build(&Registry::builtin())
        .map_err(|e| e.to_string())?;
    let detector_names = supervisor.detector_names();
    // The detectors run over the log too: a signal they find missing is one the map does
    // not give (some needs are alternatives, such as a yaw rate or a steering angle).
    let mut availability = Availability::new(detector_names.len());
    let names: Vec<&String> = map.fields.keys().collect();
    // Each field's message index, for its frame count.
    let message_of: Vec<Option<usize>> = map
        .fields
        .values()
        .map(|f| db.message_by_name(&f.message).map(|(i, _)| i))
        .collect();
    let mut seen = vec![
        FieldSeen {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            ..FieldSeen::default()
        };
        names.len()
    ];
    let mut given = SignalSet::EMPTY;
    let mut reader = FrameReader::open(&args.log, false).map_err(|e| e.to_string())?;
    let (mut first, mut last, mut samples) = (f64::NAN, f64::NAN, 0u64);
    while let Some(frame) = reader
        .next_frame(report)
        .map_err(|e| format!("{}: {e}", args.log.display()))?
    {
        if first.is_nan() {
            first = frame.time_s;
        }
        last = frame.time_s;
        let mi = db.index_of(frame.id, frame.extended);
        for (s, m) in seen.iter_mut().zip(&message_of) {
            if mi.is_some() && *m == mi {
                s.frames += 1;
            }
        }
        let Some(sample) = builder.push(&frame) else {
            continue;
        };
        samples += 1;
        given = given.union(sample.available_signals());
        let d = supervisor.update(&sample);
        let _ = availability.update(d.time_s, &d.contributions);
        for (s, name) in seen.iter_mut().zip(&names) {
            match field_signal(&sample, name) {
                Some(Signal::Valid(v)) => {
                    s.valid += 1;
                    s.min = s.min.min(v);
                    s.max = s.max.max(v);
                }
                Some(Signal::Invalid) => s.invalid += 1,
                _ => {}
            }
        }
    }
    let duration = (last - first).max(f64::MIN_POSITIVE);
    let fields: Vec<_> = names
        .iter()
        .zip(&seen)
        .zip(map.fields.values())
        .map(|((name, s), src)| {
            let n = (s.valid + s.invalid).max(1) as f64;
            json!({
                "field": name, "message": src.message, "signal": src.signal,
                "seen": s.valid > 0, "rate_hz": s.frames as f64 / duration,
                "min": (s.valid > 0).then_some(s.min), "max": (s.valid > 0).then_some(s.max),
                "stale_or_invalid": if samples == 0 { 1.0 } else { s.invalid as f64 / n },
            })
        })
        .collect();
    let shares = availability.shares(&detector_names);
    let detectors: Vec<_> = supervisor
        .detectors()
        .iter()
        .zip(shares.as_array().into_iter().flatten())
        .map(|(d, share)| {
            let needs = d.zone().required_signals;
            let mut missing: Vec<String> = needs
                .iter()
                .filter(|s| !given.contains(*s))
                .map(|s| s.name().to_string())
                .collect();
            for (signal, _) in share["missing"].as_object().into_iter().flatten() {
                if !missing.contains(signal) {
                    missing.push(signal.clone());
                }
            }
            json!({"detector": d.name(), "needs": needs.iter().map(|s| s.name()).collect::<Vec<_>>(),
                   "not_given": missing, "available": share["available"],
                   "missing_share": share["missing"]})
        })
        .collect();
    let st = builder.stats();
    let report = json!({
        "log": args.log.display().to_string(), "duration_s": duration, "samples": samples,
        "frames": st.frames, "ignored_frames": st.ignored, "counter_dropped_frames": st.counter_stuck,
        "checksum_dropped_frames": st.checksum_failed, "out_of_range_signals": st.out_of_range,
        "qualified_invalid_signals": st.qualified_invalid, "fields": fields, "detectors": detectors,
    });
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let io = write_error;
    if args.json {
        writeln!(out, "{report}").map_err(io)?;
        return out.flush().map_err(io);
    }
    writeln!(
        out,
        "{} over {duration:.1} s: {} frames, {samples} samples; {} of messages the map does not use; dropped: {} by their counter, {} by their checksum",
        args.log.display(),
        st.frames,
        st.ignored,
        st.counter_stuck,
        st.checksum_failed
    )
    .map_err(io)?;
    writeln!(
        out,
        "{:<24} {:<44} {:>4} {:>8} {:>24} {:>9}",
        "field", "message.signal", "seen", "rate Hz", "range (SI)", "stale/inv"
    )
    .map_err(io)?;
    for f in &fields {
        let range = match (f["min"].as_f64(), f["max"].as_f64()) {
            (Some(a), Some(b)) => format!("{a:.4} .. {b:.4}"),
            _ => "-".into(),
        };
        writeln!(
            out,
            "{:<24} {:<44} {:>4} {:>8.1} {:>24} {:>8.1}%",
            f["field"].as_str().unwrap_or(""),
            format!(
                "{}.{}",
                f["message"].as_str().unwrap_or(""),
                f["signal"].as_str().unwrap_or("")
            ),
            if f["seen"] == true { "yes" } else { "NO" },
            f["rate_hz"].as_f64().unwrap_or(0.0),
            range,
            100.0 * f["stale_or_invalid"].as_f64().unwrap_or(1.0)
        )
        .map_err(io)?;
    }
    writeln!(out, "what the detectors need:").map_err(io)?;
    for d in &detectors {
        let missing: Vec<&str> = d["not_given"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|v| v.as_str())
            .collect();
        writeln!(
            out,
            "  {:<24} {}",
            d["detector"].as_str().unwrap_or(""),
            if missing.is_empty() {
                "everything it needs is given".to_string()
            } else {
                format!("not given by the map: {}", missing.join(", "))
            }
        )
        .map_err(io)?;
    }
    out.flush().map_err(io)
}
