//! Vector BLF (binary logging format), streamed in constant memory: the file header, then an
//! object stream (`LOBJ`) whose log containers hold, zlib-compressed or not, the logged
//! objects, an object possibly split across two containers. CAN_MESSAGE, CAN_MESSAGE2,
//! CAN_FD_MESSAGE and CAN_FD_MESSAGE_64 become frames; error frames and every other object
//! are counted and skipped. Object timestamps are in 10 us or 1 ns (the object's flags), from
//! the measurement start the file header gives (to the millisecond, UTC).

use std::io::Read;

use crate::error::CanError;
use crate::log::Frame;

const FILE_SIGNATURE: &[u8; 4] = b"LOGG";
const OBJ_SIGNATURE: &[u8; 4] = b"LOBJ";
/// Signature, header size, object size and type.
const BASE_HEADER: usize = 16;
/// The file header up to and with the two SYSTEMTIMEs.
const FILE_HEADER_MIN: usize = 72;

const CAN_MESSAGE: u32 = 1;
const LOG_CONTAINER: u32 = 10;
const CAN_ERROR_EXT: u32 = 73;
const CAN_MESSAGE2: u32 = 86;
const CAN_FD_MESSAGE: u32 = 100;
const CAN_FD_MESSAGE_64: u32 = 101;

const CAN_MSG_EXT: u32 = 0x8000_0000;
const REMOTE_FLAG: u8 = 0x80;
const TIME_TEN_MICS: u32 = 0x1;

/// An object larger than this is refused as corrupt (Vector's containers hold 128 kB).
const MAX_OBJECT: usize = 64 << 20;

/// What a [`BlfReader`] has seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BlfStats {
    /// Log containers read.
    pub containers: u64,
    /// Objects read (outside and inside containers, the containers not counted).
    pub objects: u64,
    /// CAN and CAN FD frames read.
    pub frames: u64,
    /// CAN error frames skipped.
    pub error_frames: u64,
    /// Objects of other kinds skipped (markers, other buses, statistics).
    pub skipped: u64,
}

/// Reads the CAN frames of a BLF file.
///
/// ```
/// use itpms_can::BlfReader;
/// // A header with no objects.
/// let mut file = vec![0u8; 144];
/// file[..4].copy_from_slice(b"LOGG");
/// file[4..8].copy_from_slice(&144u32.to_le_bytes());
/// let mut reader = BlfReader::new(&file[..])?;
/// assert!(reader.next_frame()?.is_none());
/// # Ok::<(), itpms_can::CanError>(())
/// ```
pub struct BlfReader<R> {
    input: R,
    /// Bytes read from the file so far (for the error's position).
    offset: u64,
    /// Measurement start, Unix seconds (0 when the header has none).
    start_s: f64,
    /// The current container's objects (what is left of the previous one first).
    inner: Vec<u8>,
    pos: usize,
    /// A top-level object's bytes (a container, compressed or not).
    object: Vec<u8>,
    stats: BlfStats,
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

/// Days from 1970-01-01 to a civil date (proleptic Gregorian).
fn days_from_civil(year: i64, month: i64, day: i64) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (month + 9) % 12;
    let doy = (153 * mp + 2) / 5 + day - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// A SYSTEMTIME (year, month, weekday, day, hour, minute, second, ms) as Unix seconds, 0 when
/// it is not a date.
fn systemtime_s(b: &[u8]) -> f64 {
    let f = |i: usize| u16_at(b, 2 * i).map_or(0, i64::from);
    let (year, month, day) = (f(0), f(1), f(3));
    if year < 1970 || !(1..=12).contains(&month) || !(1..=31).contains(&day) {
        return 0.0;
    }
    let days = days_from_civil(year, month, day);
    let s = days * 86_400 + f(4) * 3600 + f(5) * 60 + f(6);
    s as f64 + f(7) as f64 * 1e-3
}

impl<R: Read> BlfReader<R> {
    /// Reads the file header; an error says what is wrong with it.
    pub fn new(mut input: R) -> Result<Self, CanError> {
        let mut head = [0u8; FILE_HEADER_MIN];
        read_exact(&mut input, &mut head, 0, "the file header")?;
        if &head[..4] != FILE_SIGNATURE {
            return Err(format_error(0, "not a BLF file (no `LOGG` signature)"));
        }
        let size = u32_at(&head, 4).map_or(0, |s| s as usize);
        if !(FILE_HEADER_MIN..=1 << 20).contains(&size) {
            return Err(format_error(
                4,
                format!("file header size {size} is impossible"),
            ));
        }
        // The rest of the header (reserved bytes).
        let mut rest = vec![0u8; size - FILE_HEADER_MIN];
        read_exact(
            &mut input,
            &mut rest,
            FILE_HEADER_MIN as u64,
            "the file header",
        )?;
        Ok(BlfReader {
            input,
            offset: size as u64,
            start_s: head.get(40..56).map_or(0.0, systemtime_s),
            inner: Vec::new(),
            pos: 0,
            object: Vec::new(),
            stats: BlfStats::default(),
        })
    }

    /// What was read so far.
    pub fn stats(&self) -> BlfStats {
        self.stats
    }

    /// The measurement start the header gives, Unix seconds (0 if none).
    pub fn start_s(&self) -> f64 {
        self.start_s
    }

    /// The next CAN frame; `Ok(None)` at the end of the file. A corrupt file is an error
    /// naming the byte offset.
    pub fn next_frame(&mut self) -> Result<Option<Frame>, CanError> {
        loop {
            if let Some(frame) = self.next_inner()? {
                return Ok(Some(frame));
            }
            if !self.next_top()? {
                let left = self.inner.len() - self.pos;
                if left >= BASE_HEADER {
                    return Err(format_error(
                        self.offset,
                        format!("the file ends inside an object ({left} bytes of it)"),
                    ));
                }
                return Ok(None);
            }
        }
    }

    /// Reads the next top-level object into `inner`: a container's contents, or a bare
    /// object itself. `false` at the end of the file.
    fn next_top(&mut self) -> Result<bool, CanError> {
        let mut base = [0u8; BASE_HEADER];
        let at = self.offset;
        match self.input.read(&mut base[..1]) {
            Ok(0) => return Ok(false),
            Ok(_) => {}
            Err(e) => return Err(io(e)),
        }
        read_exact(&mut self.input, &mut base[1..], at + 1, "an object header")?;
        if &base[..4] != OBJ_SIGNATURE {
            return Err(format_error(at, "no `LOBJ` object signature"));
        }
        let size = u32_at(&base, 8).map_or(0, |s| s as usize);
        let kind = u32_at(&base, 12).unwrap_or(0);
        if !(BASE_HEADER..=MAX_OBJECT).contains(&size) {
            return Err(format_error(
                at + 8,
                format!("object size {size} is impossible"),
            ));
        }
        self.object.resize(size - BASE_HEADER, 0);
        read_exact(&mut self.input, &mut self.object, at + 16, "an object")?;
        // Objects are padded to four bytes at the top level.
        let mut pad = [0u8; 3];
        let pad = pad.get_mut(..size % 4).unwrap_or(&mut []);
        self.offset = at + size as u64;
        match self.input.read(pad) {
            Ok(n) => self.offset += n as u64,
            Err(e) => return Err(io(e)),
        }
        // Keep what is left of the last container: an object split across two.
        self.inner.drain(..self.pos);
        self.pos = 0;
        if kind != LOG_CONTAINER {
            self.inner.extend_from_slice(&base);
            self.inner.extend_from_slice(&self.object);
            return Ok(true);
        }
        self.stats.containers += 1;
        let method = u16_at(&self.object, 0).unwrap_or(0);
        let data = self.object.get(16..).unwrap_or(&[]);
        match method {
            0 => self.inner.extend_from_slice(data),
            2 => {
                let mut z = flate2::read::ZlibDecoder::new(data).take(MAX_OBJECT as u64);
                z.read_to_end(&mut self.inner)
                    .map_err(|e| format_error(at, format!("a log container's zlib data: {e}")))?;
            }
            other => {
                return Err(format_error(
                    at + 16,
                    format!("log container compression {other} is not 0 (none) or 2 (zlib)"),
                ));
            }
        }
        if self.inner.len() > MAX_OBJECT {
            return Err(format_error(at, "a log container holds more than 64 MiB"));
        }
        Ok(true)
    }

    /// The next frame in `inner`, `None` when it holds no whole object any more.
    fn next_inner(&mut self) -> Result<Option<Frame>, CanError> {
        loop {
            let buf = &self.inner;
            // Objects inside containers are padded as their writer chose: find the signature
            // within the next few bytes.
            let Some(skip) =
                (0..4).find(|&k| buf.get(self.pos + k..self.pos + k + 4) == Some(OBJ_SIGNATURE))
            else {
                if buf.len() >= self.pos + 8 {
                    return Err(format_error(
                        self.offset,
                        "no `LOBJ` signature inside a log container",
                    ));
                }
                return Ok(None);
            };
            let pos = self.pos + skip;
            let (Some(header_size), Some(version), Some(size), Some(kind)) = (
                u16_at(buf, pos + 4),
                u16_at(buf, pos + 6),
                u32_at(buf, pos + 8),
                u32_at(buf, pos + 12),
            ) else {
                return Ok(None);
            };
            let (header_size, size) = (usize::from(header_size), size as usize);
            if !(BASE_HEADER..=MAX_OBJECT).contains(&size) || header_size > size {
                return Err(format_error(
                    self.offset,
                    format!("an object of size {size} with a header of {header_size} bytes"),
                ));
            }
            if pos + size > buf.len() {
                // Continues in the next container.
                self.pos = pos;
                return Ok(None);
            }
            self.pos = pos + size;
            self.stats.objects += 1;
            let object = buf.get(pos..pos + size).unwrap_or(&[]);
            let frame = parse_object(object, version, header_size, kind, self.start_s);
            match frame {
                Parsed::Frame(f) => {
                    self.stats.frames += 1;
                    return Ok(Some(f));
                }
                Parsed::Error => self.stats.error_frames += 1,
                Parsed::Other => self.stats.skipped += 1,
                Parsed::Bad(message) => return Err(format_error(self.offset, message)),
            }
        }
    }
}

enum Parsed {
    Frame(Frame),
    Error,
    Other,
    Bad(String),
}

/// One whole object (base header first).
fn parse_object(obj: &[u8], version: u16, header_size: usize, kind: u32, start_s: f64) -> Parsed {
    let (flags, stamp) = match version {
        1 | 2 => match (u32_at(obj, 16), u64_at(obj, 24)) {
            (Some(f), Some(t)) => (f, t),
            _ => return Parsed::Bad(format!("object type {kind}: header too short")),
        },
        _ => return Parsed::Other,
    };
    let time_s = start_s
        + if flags & TIME_TEN_MICS != 0 {
            stamp as f64 * 1e-5
        } else {
            stamp as f64 * 1e-9
        };
    let body = obj.get(header_size..).unwrap_or(&[]);
    let short = || {
        Parsed::Bad(format!(
            "object type {kind}: {} bytes is too short",
            obj.len()
        ))
    };
    let mut frame = Frame {
        time_s,
        ..Frame::default()
    };
    let set_id = |frame: &mut Frame, raw: u32| {
        frame.extended = raw & CAN_MSG_EXT != 0;
        frame.id = raw & 0x1FFF_FFFF;
    };
    match kind {
        CAN_MESSAGE | CAN_MESSAGE2 => {
            let (Some(channel), Some(&fl), Some(&dlc), Some(id), Some(data)) = (
                u16_at(body, 0),
                body.get(2),
                body.get(3),
                u32_at(body, 4),
                body.get(8..16),
            ) else {
                return short();
            };
            frame.channel = channel.saturating_sub(1);
            set_id(&mut frame, id);
            frame.remote = fl & REMOTE_FLAG != 0;
            frame.len = dlc.min(8);
            copy_data(&mut frame, data);
            if frame.remote {
                frame.data = [0; 64];
            }
        }
        CAN_FD_MESSAGE => {
            let (Some(channel), Some(&fl), Some(id), Some(&fd_flags), Some(&valid)) = (
                u16_at(body, 0),
                body.get(2),
                u32_at(body, 4),
                body.get(13),
                body.get(14),
            ) else {
                return short();
            };
            frame.channel = channel.saturating_sub(1);
            set_id(&mut frame, id);
            frame.remote = fl & REMOTE_FLAG != 0;
            frame.fd = fd_flags & 0x1 != 0;
            let len = if frame.fd {
                valid.min(64)
            } else {
                valid.min(8)
            };
            let Some(data) = body.get(20..20 + usize::from(len)) else {
                return short();
            };
            frame.len = len;
            copy_data(&mut frame, data);
        }
        CAN_FD_MESSAGE_64 => {
            let (Some(&channel), Some(&valid), Some(id), Some(fd_flags), Some(&ext)) = (
                body.first(),
                body.get(2),
                u32_at(body, 4),
                u32_at(body, 12),
                body.get(35),
            ) else {
                return short();
            };
            frame.channel = u16::from(channel).saturating_sub(1);
            set_id(&mut frame, id);
            frame.remote = fd_flags & 0x0010 != 0;
            frame.fd = fd_flags & 0x1000 != 0;
            let len = valid.min(64).min(if frame.fd { 64 } else { 8 });
            // The data follow the 40-byte body header, up to the extension data if any.
            let end = if ext == 0 {
                obj.len()
            } else {
                usize::from(ext)
            };
            let avail = end.saturating_sub(header_size + 40);
            let n = usize::from(len).min(avail);
            let Some(data) = body.get(40..40 + n) else {
                return short();
            };
            frame.len = len;
            copy_data(&mut frame, data);
        }
        CAN_ERROR_EXT => return Parsed::Error,
        _ => return Parsed::Other,
    }
    Parsed::Frame(frame)
}

/// Copies `data` to the start of the frame's data (at most 64 bytes).
fn copy_data(frame: &mut Frame, data: &[u8]) {
    for (d, s) in frame.data.iter_mut().zip(data) {
        *d = *s;
    }
}

fn format_error(offset: u64, message: impl Into<String>) -> CanError {
    CanError::Format {
        format: "BLF",
        offset,
        message: message.into(),
    }
}

fn io(e: std::io::Error) -> CanError {
    CanError::Io {
        path: "log".into(),
        message: e.to_string(),
    }
}

fn read_exact(input: &mut impl Read, buf: &mut [u8], at: u64, what: &str) -> Result<(), CanError> {
    input.read_exact(buf).map_err(|e| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            format_error(at, format!("the file ends inside {what}"))
        } else {
            io(e)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_days_match_known_dates() {
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        assert_eq!(days_from_civil(2024, 2, 29), 19_782);
    }
}
