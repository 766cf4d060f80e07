//! ASAM MDF4 bus logging, read with the `falcon_mdf` crate: every channel group of CAN data
//! frames (`CAN_DataFrame.*`) and remote frames (`CAN_RemoteFrame.*`), sorted or unsorted,
//! with DT, DZ (compressed), DL and HL data blocks and fixed or variable-length payloads,
//! read a bounded window of records at a time and merged by time across groups; error
//! frames are counted and skipped.
//!
//! `falcon_mdf` reads a channel group window by window through an iterator that borrows the
//! open file, so the file lives on a reading thread that hands frames over a bounded
//! channel: memory stays constant whatever the log's length.

use std::collections::VecDeque;
use std::path::Path;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

use falcon_mdf::Mf4File;
use falcon_mdf::io::range::read_seek_source;
use falcon_mdf::model::{Channel, ChannelGroup};

use crate::error::CanError;
use crate::log::Frame;

/// Records read per window of a channel group.
const WINDOW: usize = 4096;
/// Frames in flight between the reading thread and the reader.
const IN_FLIGHT: usize = 8192;

/// What an [`Mf4Reader`] has seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Mf4Stats {
    /// CAN frame channel groups found.
    pub groups: u64,
    /// Frames read.
    pub frames: u64,
    /// Error frames skipped (records of `CAN_ErrorFrame` groups).
    pub error_frames: u64,
}

enum Message {
    Frame(Frame),
    Errors(u64),
    Groups(u64),
    Failed(CanError),
}

/// Reads the CAN frames of an MF4 file in time order.
pub struct Mf4Reader {
    rx: Receiver<Message>,
    stats: Mf4Stats,
    done: bool,
}

impl Mf4Reader {
    /// Opens `path` and starts reading it (the blocks it needs, as it needs them); an error
    /// if it cannot be opened.
    pub fn open(path: &Path) -> Result<Self, CanError> {
        let file = std::fs::File::open(path).map_err(|e| CanError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::start(&path.display().to_string(), move || {
            let source = read_seek_source(file).map_err(mdf_error)?;
            Mf4File::from_source(Arc::new(source)).map_err(mdf_error)
        })
    }

    /// Reads an MF4 file held in memory.
    pub fn from_bytes(bytes: Vec<u8>) -> Result<Self, CanError> {
        Self::start("MF4 bytes", move || {
            Mf4File::from_bytes(bytes).map_err(mdf_error)
        })
    }

    fn start(
        what: &str,
        open: impl FnOnce() -> Result<Mf4File, CanError> + Send + 'static,
    ) -> Result<Self, CanError> {
        let (tx, rx) = sync_channel(IN_FLIGHT);
        std::thread::Builder::new()
            .name("itpms-mf4".into())
            .spawn(move || {
                if let Err(e) = open().and_then(|mdf| read_file(&mdf, &tx)) {
                    let _ = tx.send(Message::Failed(e));
                }
            })
            .map_err(|e| CanError::Io {
                path: what.to_string(),
                message: format!("starting the MF4 reader: {e}"),
            })?;
        Ok(Mf4Reader {
            rx,
            stats: Mf4Stats::default(),
            done: false,
        })
    }

    /// What was read so far.
    pub fn stats(&self) -> Mf4Stats {
        self.stats
    }

    /// The next frame; `Ok(None)` at the end. A file that cannot be read is an error saying
    /// why.
    pub fn next_frame(&mut self) -> Result<Option<Frame>, CanError> {
        while !self.done {
            match self.rx.recv() {
                Ok(Message::Frame(f)) => {
                    self.stats.frames += 1;
                    return Ok(Some(f));
                }
                Ok(Message::Errors(n)) => self.stats.error_frames += n,
                Ok(Message::Groups(n)) => self.stats.groups = n,
                Ok(Message::Failed(e)) => {
                    self.done = true;
                    return Err(e);
                }
                Err(_) => self.done = true,
            }
        }
        Ok(None)
    }
}

fn mdf_error(e: falcon_mdf::error::Mf4Error) -> CanError {
    CanError::Format {
        format: "MF4",
        offset: 0,
        message: e.to_string(),
    }
}

/// The kind of frames a channel group holds, by its channels' prefix.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Data,
    Remote,
    Error,
}

fn kind_of(group: &ChannelGroup) -> Option<(Kind, &'static str)> {
    [
        (Kind::Data, "CAN_DataFrame"),
        (Kind::Remote, "CAN_RemoteFrame"),
        (Kind::Error, "CAN_ErrorFrame"),
    ]
    .into_iter()
    .find(|(_, p)| group.find_channel(&format!("{p}.ID")).is_some())
}

/// One channel group's frames, a window at a time.
struct GroupStream<'a> {
    chunks: falcon_mdf::stream::SignalsChunks<'a>,
    /// Which of the columns are there: IDE, BusChannel, DataLength, DataBytes, EDL.
    has: [bool; 5],
    remote: bool,
    start_s: f64,
    pending: VecDeque<Frame>,
}

impl GroupStream<'_> {
    /// The next frame's time, reading the next window when this one is used up.
    fn peek(&mut self) -> Result<Option<f64>, CanError> {
        if self.pending.is_empty() {
            self.refill()?;
        }
        Ok(self.pending.front().map(|f| f.time_s))
    }

    fn refill(&mut self) -> Result<(), CanError> {
        let Some(chunk) = self.chunks.next() else {
            return Ok(());
        };
        let signals = chunk.map_err(mdf_error)?;
        let column = |i: usize| -> Result<Option<falcon_mdf::model::SignalValues>, CanError> {
            signals
                .get(i)
                .map(|s| s.values().map_err(mdf_error))
                .transpose()
        };
        let (Some(times), Some(ids)) = (column(0)?, column(1)?) else {
            return Ok(());
        };
        let (times, ids) = (times.to_f64(), ids.to_f64());
        // Optional columns follow in the order of `has`, each only if present.
        let mut next = 2;
        let mut optional =
            |present: bool| -> Result<Option<falcon_mdf::model::SignalValues>, CanError> {
                if !present {
                    return Ok(None);
                }
                let v = column(next)?;
                next += 1;
                Ok(v)
            };
        let ide = optional(self.has[0])?.map(|v| v.to_f64());
        let bus = optional(self.has[1])?.map(|v| v.to_f64());
        let lengths = optional(self.has[2])?.map(|v| v.to_f64());
        let payloads = optional(self.has[3])?;
        let edl = optional(self.has[4])?.map(|v| v.to_f64());
        for (i, (&t, &id)) in times.iter().zip(&ids).enumerate() {
            let at = |v: &Option<Vec<f64>>| v.as_ref().and_then(|v| v.get(i).copied());
            let mut frame = Frame {
                time_s: self.start_s + t,
                id: (id as u32) & 0x1FFF_FFFF,
                // Without an IDE column an identifier above 11 bits must be extended.
                extended: at(&ide).map_or(id as u32 > 0x7FF, |x| x != 0.0),
                remote: self.remote,
                fd: at(&edl).is_some_and(|x| x != 0.0),
                channel: at(&bus).map_or(0, |b| (b as u16).saturating_sub(1)),
                ..Frame::default()
            };
            let data = payloads.as_ref().and_then(|p| p.bytes_at(i)).unwrap_or(&[]);
            let max = if frame.fd { 64 } else { 8 };
            let len = at(&lengths).map_or(data.len(), |l| l as usize).min(max);
            if self.remote {
                frame.len = len.min(8) as u8;
            } else {
                let n = len.min(data.len());
                for (d, s) in frame.data.iter_mut().zip(data.get(..n).unwrap_or(&[])) {
                    *d = *s;
                }
                frame.len = n as u8;
            }
            self.pending.push_back(frame);
        }
        Ok(())
    }
}

fn column<'g>(group: &'g ChannelGroup, prefix: &str, name: &str) -> Option<&'g Channel> {
    group.find_channel(&format!("{prefix}.{name}"))
}

/// Reads every frame group of the file, merged by time, into `tx`.
fn read_file(mdf: &Mf4File, tx: &SyncSender<Message>) -> Result<(), CanError> {
    let start_s = mdf.start_time().as_unix_seconds();
    let mut streams = Vec::new();
    let mut errors = 0u64;
    for dg in mdf.data_groups() {
        for group in &dg.channel_groups {
            let Some((kind, prefix)) = kind_of(group) else {
                continue;
            };
            if kind == Kind::Error {
                errors += group.sample_count;
                continue;
            }
            let (Some(master), Some(id)) = (group.master_channel(), column(group, prefix, "ID"))
            else {
                continue;
            };
            let optional = ["IDE", "BusChannel", "DataLength", "DataBytes", "EDL"]
                .map(|n| column(group, prefix, n));
            let mut channels: Vec<Channel> = vec![master.clone(), id.clone()];
            channels.extend(optional.iter().flatten().map(|c| (*c).clone()));
            let chunks = mdf.signals_chunks(&channels, WINDOW).map_err(mdf_error)?;
            streams.push(GroupStream {
                chunks,
                has: optional.map(|c| c.is_some()),
                remote: kind == Kind::Remote,
                start_s,
                pending: VecDeque::new(),
            });
        }
    }
    if tx.send(Message::Groups(streams.len() as u64)).is_err()
        || tx.send(Message::Errors(errors)).is_err()
    {
        return Ok(());
    }
    loop {
        // The group whose next frame is earliest.
        let mut best: Option<(usize, f64)> = None;
        for (i, s) in streams.iter_mut().enumerate() {
            if let Some(t) = s.peek()?
                && best.is_none_or(|(_, b)| t < b)
            {
                best = Some((i, t));
            }
        }
        let Some((i, _)) = best else {
            return Ok(());
        };
        let Some(frame) = streams.get_mut(i).and_then(|s| s.pending.pop_front()) else {
            return Ok(());
        };
        if tx.send(Message::Frame(frame)).is_err() {
            // The reader was dropped.
            return Ok(());
        }
    }
}
