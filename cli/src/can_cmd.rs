//! `itpms decode`: CAN logs (candump, Vector ASC and BLF, ASAM MDF4) through a DBC file.

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use clap::Args;
use itpms_can::{CanError, Database, FrameReader};
use serde_json::json;

/// `itpms decode LOG --dbc FILE.dbc [--json]`.
#[derive(Debug, Args)]
pub struct DecodeArgs {
    /// The log: candump (`-l` format), Vector ASC, Vector BLF or ASAM MDF4.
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

pub(crate) fn report(e: &CanError) {
    eprintln!("skipped {e}");
}

/// The message of a write error; a closed pipe (`| head`) ends the output quietly.
const CLOSED: &str = "output closed";

pub(crate) fn write_error(e: std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        CLOSED.into()
    } else {
        format!("writing: {e}")
    }
}

pub(crate) fn quiet_when_closed(r: Result<(), String>) -> Result<(), String> {
    match r {
        Err(e) if e == CLOSED => Ok(()),
        other => other,
    }
}

/// Runs `itpms decode`.
pub fn decode(args: DecodeArgs) -> Result<(), String> {
    quiet_when_closed(decode_inner(args))
}

fn decode_inner(args: DecodeArgs) -> Result<(), String> {
    let db = Database::from_file(&args.dbc).map_err(|e| e.to_string())?;
    let mut reader = FrameReader::open(&args.log, args.strict).map_err(|e| e.to_string())?;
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
