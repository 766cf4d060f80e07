//! Several logs read in order as one drive.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use itpms_can::{
    BuildStats, CanError, Database, FrameReader, SampleBuilder, SignalMap, SimCsvReader,
};
use itpms_core::VehicleSample;

use crate::ReplayError;

/// One log file being read.
enum Source {
    Can(Box<FrameReader<BufReader<File>>>),
    Csv(SimCsvReader<BufReader<File>>),
}

fn open(path: &Path) -> Result<BufReader<File>, ReplayError> {
    File::open(path)
        .map(|f| BufReader::with_capacity(1 << 16, f))
        .map_err(|e| ReplayError::Log(format!("cannot open {}: {e}", path.display())))
}

fn first_line(path: &Path) -> Result<String, ReplayError> {
    let mut input = open(path)?;
    let buf = input
        .fill_buf()
        .map_err(|e| ReplayError::Log(format!("{}: {e}", path.display())))?;
    Ok(String::from_utf8_lossy(buf)
        .lines()
        .next()
        .unwrap_or("")
        .to_string())
}

/// Whether a log is the simulator's CSV (by its extension or its header).
fn is_csv(path: &Path) -> Result<bool, ReplayError> {
    Ok(path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
        || first_line(path)?.starts_with("time_s,"))
}

/// The sample builder of a DBC file and a signal map: frames into samples, or samples
/// into frames. An error names the file and what is wrong in it.
pub fn sample_builder(dbc: &Path, map: &Path) -> Result<SampleBuilder, ReplayError> {
    let db = Database::from_file(dbc).map_err(|e| ReplayError::Setup(e.to_string()))?;
    let map = SignalMap::from_file(map)
        .map_err(|e| ReplayError::Setup(format!("{}: {e}", map.display())))?;
    SampleBuilder::new(db, &map).map_err(|e| ReplayError::Setup(e.to_string()))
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

/// What was read from the logs of a drive.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LogStats {
    /// Frames read (CAN logs).
    pub frames: u64,
    /// Malformed lines or records reported and skipped.
    pub malformed: u64,
    /// Objects skipped (error frames, unknown BLF objects).
    pub skipped: u64,
}

/// The samples of several logs in order, as one drive: one sample builder for all, each
/// file's timeline moved on when it starts before the previous one ended (ASC logs count
/// from their own start). CAN logs need a DBC file and a signal map; the simulator's CSV
/// needs neither; one drive does not mix them.
pub struct LogDrive {
    logs: Vec<PathBuf>,
    next: usize,
    current: Option<Source>,
    builder: Option<SampleBuilder>,
    strict: bool,
    timeline: Timeline,
    stats: LogStats,
    on_error: Box<dyn FnMut(&CanError) + Send>,
}

impl LogDrive {
    /// Opens the drive: `dbc` and `map` for CAN logs. In `strict` mode the first malformed
    /// line ends the reading; otherwise it goes to the warning hook
    /// ([`LogDrive::on_error`]) and is skipped.
    pub fn open(
        logs: &[PathBuf],
        dbc: Option<&Path>,
        map: Option<&Path>,
        strict: bool,
    ) -> Result<Self, ReplayError> {
        if logs.is_empty() {
            return Err(ReplayError::Log("no log to replay".into()));
        }
        let csv = logs
            .iter()
            .map(|p| is_csv(p))
            .collect::<Result<Vec<bool>, _>>()?;
        let builder = if csv.iter().all(|&c| c) {
            None
        } else if csv.iter().any(|&c| c) {
            return Err(ReplayError::Log(
                "the logs mix simulator CSV and CAN logs".into(),
            ));
        } else {
            let (Some(dbc), Some(map)) = (dbc, map) else {
                return Err(ReplayError::NoDbcOrMap);
            };
            Some(sample_builder(dbc, map)?)
        };
        Ok(LogDrive {
            logs: logs.to_vec(),
            next: 0,
            current: None,
            builder,
            strict,
            timeline: Timeline {
                shift_s: 0.0,
                started: false,
                last_s: f64::NEG_INFINITY,
            },
            stats: LogStats::default(),
            on_error: Box::new(|_| {}),
        })
    }

    /// Sets the hook that receives each malformed line or record before it is skipped.
    pub fn on_error(mut self, hook: impl FnMut(&CanError) + Send + 'static) -> Self {
        self.on_error = Box::new(hook);
        self
    }

    /// The number of logs.
    pub fn logs(&self) -> usize {
        self.logs.len()
    }

    fn open_next(&mut self) -> Result<bool, ReplayError> {
        let Some(path) = self.logs.get(self.next) else {
            return Ok(false);
        };
        self.next += 1;
        self.current = Some(if self.builder.is_none() {
            Source::Csv(
                SimCsvReader::new(open(path)?, self.strict)
                    .map_err(|e| ReplayError::Log(format!("{}: {e}", path.display())))?,
            )
        } else {
            Source::Can(Box::new(
                FrameReader::open(path, self.strict)
                    .map_err(|e| ReplayError::Log(e.to_string()))?,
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

    /// The next sample of the drive (`Ok(None)` after the last log's end).
    pub fn next_sample(&mut self) -> Result<Option<VehicleSample<'static>>, ReplayError> {
        loop {
            if self.current.is_none() && !self.open_next()? {
                return Ok(None);
            }
            let path = self.path();
            let failed = |e: CanError| ReplayError::Log(format!("{path}: {e}"));
            let on_error = &mut self.on_error;
            let got = match self.current.as_mut() {
                Some(Source::Can(reader)) => {
                    let mut out = None;
                    while let Some(mut frame) = reader.next_frame(&mut *on_error).map_err(failed)? {
                        self.stats.frames += 1;
                        frame.time_s = self.timeline.place(frame.time_s);
                        if let Some(s) = self.builder.as_mut().and_then(|b| b.push(&frame)) {
                            out = Some(s);
                            break;
                        }
                    }
                    if out.is_none() {
                        let st = reader.stats();
                        self.stats.malformed += st.malformed;
                        self.stats.skipped += st.skipped;
                    }
                    out
                }
                Some(Source::Csv(reader)) => {
                    let s = reader.next_sample(&mut *on_error).map_err(failed)?;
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

    /// What was read so far (the malformed and skipped counts of a log once it is done).
    pub fn stats(&self) -> LogStats {
        self.stats
    }

    /// The sample builder's counts (CAN logs only).
    pub fn build_stats(&self) -> Option<BuildStats> {
        self.builder.as_ref().map(SampleBuilder::stats)
    }

    /// The drive's log and build counts as the fields of a replay summary.
    pub fn summary_fields(&self) -> serde_json::Map<String, serde_json::Value> {
        let build = self.build_stats();
        let v = serde_json::json!({
            "frames": self.stats.frames, "malformed_lines": self.stats.malformed,
            "skipped_objects": self.stats.skipped, "logs": self.logs.len(),
            "ignored_frames": build.map(|b| b.ignored), "short_signals": build.map(|b| b.short),
            "out_of_range_signals": build.map(|b| b.out_of_range),
            "qualified_invalid_signals": build.map(|b| b.qualified_invalid),
            "counter_dropped_frames": build.map(|b| b.counter_stuck),
            "checksum_dropped_frames": build.map(|b| b.checksum_failed),
        });
        match v {
            serde_json::Value::Object(m) => m,
            _ => serde_json::Map::new(),
        }
    }
}
