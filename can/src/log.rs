//! CAN log readers, streaming line by line in constant memory: candump (`-l` log format)
//! and Vector ASC.

use std::io::BufRead;

use crate::blf::BlfReader;
use crate::error::CanError;
use crate::mf4::Mf4Reader;

/// One CAN frame of a log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Time, s (absolute as logged; for ASC, from the log's start).
    pub time_s: f64,
    /// Identifier without the extended flag.
    pub id: u32,
    /// Bus channel, from 0 (candump: the interface's number; ASC and BLF: the logged
    /// channel minus one).
    pub channel: u16,
    /// 29-bit identifier.
    pub extended: bool,
    /// Remote request (no data).
    pub remote: bool,
    /// CAN FD frame.
    pub fd: bool,
    /// Data length, bytes (0-64).
    pub len: u8,
    /// Data (the first `len` bytes).
    pub data: [u8; 64],
}

impl Frame {
    /// The frame's data.
    pub fn payload(&self) -> &[u8] {
        self.data.get(..usize::from(self.len)).unwrap_or(&[])
    }
}

impl Default for Frame {
    fn default() -> Self {
        Frame {
            time_s: 0.0,
            id: 0,
            channel: 0,
            extended: false,
            remote: false,
            fd: false,
            len: 0,
            data: [0; 64],
        }
    }
}

/// Log formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogFormat {
    /// `candump -l`: `(1700000000.000000) can0 215#0011223344556677`.
    Candump,
    /// Vector ASC: `   0.010000 1  215             Rx   d 8 00 11 ...`.
    Asc,
    /// Vector BLF (binary logging format).
    Blf,
    /// ASAM MDF4 bus logging (read from a file: [`FrameReader::open`]).
    Mf4,
}

impl LogFormat {
    /// The binary format a log's first bytes say it is (`None`: text, or not known).
    pub fn detect(head: &[u8]) -> Option<Self> {
        if head.starts_with(b"LOGG") {
            Some(LogFormat::Blf)
        } else if head.starts_with(b"MDF ") || head.starts_with(b"UnFinMF") {
            Some(LogFormat::Mf4)
        } else {
            None
        }
    }

    /// The format a line of a log looks like (`None`: not recognisable).
    pub fn sniff(line: &str) -> Option<Self> {
        let t = line.trim_start();
        if t.starts_with('(') {
            Some(LogFormat::Candump)
        } else if t.starts_with("date ")
            || t.starts_with("base ")
            || t.starts_with("Begin")
            || t.starts_with("//")
            || t.split_whitespace()
                .next()
                .is_some_and(|w| w.parse::<f64>().is_ok())
        {
            Some(LogFormat::Asc)
        } else {
            None
        }
    }
}

fn hex_nibble(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        b'A'..=b'F' => Some(c - b'A' + 10),
        _ => None,
    }
}

fn parse_hex_u32(s: &str) -> Option<u32> {
    if s.is_empty() || s.len() > 8 {
        return None;
    }
    s.bytes()
        .try_fold(0u32, |acc, c| Some((acc << 4) | u32::from(hex_nibble(c)?)))
}

/// Parses one candump line (`None` for a blank line); `Err` names what is wrong.
pub fn parse_candump(line: &str) -> Result<Option<Frame>, String> {
    let line = line.trim();
    if line.is_empty() {
        return Ok(None);
    }
    let mut parts = line.split_ascii_whitespace();
    let stamp = parts.next().unwrap_or("");
    let time = stamp
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(|| format!("timestamp `{stamp}` is not `(SECONDS)`"))?;
    let time_s: f64 = time
        .parse()
        .map_err(|_| format!("timestamp `{time}` is not a number"))?;
    let interface = parts.next().ok_or("no interface")?;
    let body = parts.next().ok_or("no frame")?;
    // An optional trailing R/T (direction) flag.
    let extra = parts.next();
    if extra.is_some_and(|x| !matches!(x, "R" | "T")) || parts.next().is_some() {
        return Err("unexpected text after the frame".into());
    }
    let (id_text, rest) = body
        .split_once('#')
        .ok_or_else(|| format!("frame `{body}` has no `#`"))?;
    let id = parse_hex_u32(id_text).ok_or_else(|| format!("identifier `{id_text}` is not hex"))?;
    let extended = id_text.len() > 3;
    if (extended && id >= 1 << 29) || (!extended && id >= 1 << 11) {
        return Err(format!("identifier `{id_text}` is out of range"));
    }
    // The interface's trailing number (`can1`, `vcan0`) is the channel.
    let digits = interface.trim_start_matches(|c: char| !c.is_ascii_digit());
    let mut frame = Frame {
        time_s,
        id,
        extended,
        channel: digits.parse().unwrap_or(0),
        ..Frame::default()
    };
    let data = if let Some(fd) = rest.strip_prefix('#') {
        // CAN FD: one flags nibble, then the data.
        frame.fd = true;
        let flags = fd.as_bytes().first().copied().and_then(hex_nibble);
        if flags.is_none() {
            return Err("CAN FD frame without its flags nibble".into());
        }
        fd.get(1..).unwrap_or("")
    } else if let Some(r) = rest.strip_prefix(['R', 'r']) {
        frame.remote = true;
        if !r.is_empty() {
            let len: u8 = r
                .parse()
                .map_err(|_| format!("remote length `{r}` is not a number"))?;
            frame.len = len.min(8);
        }
        return Ok(Some(frame));
    } else {
        rest
    };
    let bytes = data.as_bytes();
    let max = if frame.fd { 64 } else { 8 };
    if bytes.len() % 2 != 0 || bytes.len() / 2 > max {
        return Err(format!("data `{data}` is not whole bytes (at most {max})"));
    }
    for (slot, pair) in frame.data.iter_mut().zip(bytes.chunks_exact(2)) {
        let (Some(h), Some(l)) = (
            pair.first().copied().and_then(hex_nibble),
            pair.get(1).copied().and_then(hex_nibble),
        ) else {
            return Err(format!("data `{data}` is not hex"));
        };
        *slot = (h << 4) | l;
    }
    frame.len = (bytes.len() / 2) as u8;
    Ok(Some(frame))
}

/// State of an ASC log across lines: whether timestamps are relative, and the last one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AscState {
    relative: bool,
    last_s: f64,
}

/// Parses one ASC line: a frame, or `None` for header, comment, event and trigger-block
/// lines (which update `state`); `Err` names what is wrong with a frame line.
pub fn parse_asc(line: &str, state: &mut AscState) -> Result<Option<Frame>, String> {
    let t = line.trim();
    let mut words = t.split_ascii_whitespace();
    let Some(first) = words.next() else {
        return Ok(None);
    };
    if first == "base" {
        state.relative = t.contains("relative");
        return Ok(None);
    }
    let Ok(stamp) = first.parse::<f64>() else {
        // date, Begin/End Triggerblock, comments, "no internal events logged" ...
        return Ok(None);
    };
    let time_s = if state.relative {
        state.last_s + stamp
    } else {
        stamp
    };
    state.last_s = time_s;
    let channel_text = words.next().ok_or("no channel")?;
    let Ok(channel) = channel_text.parse::<u16>() else {
        // Events such as "CANFD", "Start of measurement", "ErrorFrame".
        return Ok(None);
    };
    let id_text = words.next().ok_or("no identifier")?;
    if id_text.eq_ignore_ascii_case("ErrorFrame") {
        return Ok(None);
    }
    let (hex, extended) = match id_text.strip_suffix(['x', 'X']) {
        Some(h) => (h, true),
        None => (id_text, false),
    };
    let id = parse_hex_u32(hex).ok_or_else(|| format!("identifier `{id_text}` is not hex"))?;
    if (extended && id >= 1 << 29) || (!extended && id >= 1 << 11) {
        return Err(format!("identifier `{id_text}` is out of range"));
    }
    let _direction = words.next().ok_or("no direction")?;
    let kind = words.next().ok_or("no frame type")?;
    let mut frame = Frame {
        time_s,
        id,
        extended,
        channel: channel.saturating_sub(1),
        ..Frame::default()
    };
    let dlc_text = words.next().ok_or("no length")?;
    let dlc: u8 = dlc_text
        .parse()
        .map_err(|_| format!("length `{dlc_text}` is not a number"))?;
    match kind {
        "r" | "R" => {
            frame.remote = true;
            frame.len = dlc.min(8);
            return Ok(Some(frame));
        }
        "d" | "D" => {}
        other => return Err(format!("frame type `{other}` is not `d` or `r`")),
    }
    if dlc > 8 {
        return Err(format!("length {dlc} is more than 8"));
    }
    for slot in frame.data.iter_mut().take(usize::from(dlc)) {
        let b = words.next().ok_or("fewer data bytes than the length")?;
        *slot = u8::from_str_radix(b, 16).map_err(|_| format!("data byte `{b}` is not hex"))?;
    }
    frame.len = dlc;
    Ok(Some(frame))
}

/// Reads the next line of `input` into `line` (cleared first); `false` at the end.
pub(crate) fn next_line(input: &mut impl BufRead, line: &mut String) -> Result<bool, CanError> {
    line.clear();
    let n = input.read_line(line).map_err(|e| CanError::Io {
        path: "log".into(),
        message: e.to_string(),
    })?;
    Ok(n > 0)
}

/// A malformed line `number`: the error in strict mode, else reported to `on_error`.
pub(crate) fn malformed(
    strict: bool,
    number: u64,
    message: String,
    on_error: &mut impl FnMut(&CanError),
) -> Result<(), CanError> {
    let e = CanError::Line {
        line: number,
        message,
    };
    if strict {
        return Err(e);
    }
    on_error(&e);
    Ok(())
}

/// What a [`FrameReader`] has seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReadStats {
    /// Lines read.
    pub lines: u64,
    /// Frames read.
    pub frames: u64,
    /// Malformed lines skipped.
    pub malformed: u64,
    /// Objects of a binary log that are not CAN frames (error frames, markers, other
    /// buses), skipped.
    pub skipped: u64,
}

/// Reads frames from a log in constant memory: candump and ASC line by line (one line
/// buffer), Vector BLF object by object, the format recognised from the first bytes unless
/// given. Malformed text lines are reported to `on_error` with their line number and
/// skipped, or, in strict mode, end the reading with the error; a corrupt binary log ends
/// it with an error naming the byte offset.
pub struct FrameReader<R> {
    /// The text input (taken by the binary reader once recognised).
    input: Option<R>,
    blf: Option<BlfReader<R>>,
    mf4: Option<Mf4Reader>,
    format: Option<LogFormat>,
    asc: AscState,
    line: String,
    strict: bool,
    stats: ReadStats,
}

impl FrameReader<std::io::BufReader<std::fs::File>> {
    /// A reader of the log file `path`, whatever its format (candump, ASC, BLF, MF4: from
    /// its first bytes).
    pub fn open(path: &std::path::Path, strict: bool) -> Result<Self, CanError> {
        let io = |e: std::io::Error| CanError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let mut input = std::io::BufReader::with_capacity(1 << 16, file);
        let format = LogFormat::detect(input.fill_buf().map_err(io)?);
        let mut reader = FrameReader::new(input, format, strict);
        if format == Some(LogFormat::Mf4) {
            reader.input = None;
            reader.mf4 = Some(Mf4Reader::open(path)?);
        }
        Ok(reader)
    }
}

impl<R: BufRead> FrameReader<R> {
    /// A reader of `input`; the format is recognised from the first bytes (BLF) or the first
    /// recognisable line (candump, ASC) unless given.
    pub fn new(input: R, format: Option<LogFormat>, strict: bool) -> Self {
        FrameReader {
            input: Some(input),
            blf: None,
            mf4: None,
            format,
            asc: AscState::default(),
            line: String::with_capacity(256),
            strict,
            stats: ReadStats::default(),
        }
    }

    /// What was read so far.
    pub fn stats(&self) -> ReadStats {
        self.stats
    }

    /// The format read (`None` until recognised).
    pub fn format(&self) -> Option<LogFormat> {
        self.format
    }

    /// Opens the binary reader when the first bytes say the log is binary.
    fn open_binary(&mut self) -> Result<(), CanError> {
        if self.blf.is_some()
            || self.mf4.is_some()
            || matches!(self.format, Some(LogFormat::Candump | LogFormat::Asc))
        {
            return Ok(());
        }
        let Some(input) = self.input.as_mut() else {
            return Ok(());
        };
        if self.format.is_none() {
            let head = input.fill_buf().map_err(|e| CanError::Io {
                path: "log".into(),
                message: e.to_string(),
            })?;
            self.format = LogFormat::detect(head);
        }
        if self.format == Some(LogFormat::Blf)
            && let Some(input) = self.input.take()
        {
            self.blf = Some(BlfReader::new(input)?);
        }
        if self.format == Some(LogFormat::Mf4) && self.mf4.is_none() {
            return Err(CanError::Format {
                format: "MF4",
                offset: 0,
                message: "an MF4 log is read from its file (FrameReader::open), not a stream"
                    .into(),
            });
        }
        Ok(())
    }

    /// The next frame; `Ok(None)` at the end. Malformed lines go to `on_error` (and are
    /// skipped) unless the reader is strict, when the first is returned as the error.
    pub fn next_frame(
        &mut self,
        mut on_error: impl FnMut(&CanError),
    ) -> Result<Option<Frame>, CanError> {
        if let Some(mf4) = self.mf4.as_mut() {
            let frame = mf4.next_frame()?;
            let st = mf4.stats();
            self.stats.frames = st.frames;
            self.stats.skipped = st.error_frames;
            return Ok(frame);
        }
        self.open_binary()?;
        if let Some(blf) = self.blf.as_mut() {
            let frame = blf.next_frame()?;
            let st = blf.stats();
            self.stats.frames = st.frames;
            self.stats.skipped = st.error_frames + st.skipped;
            return Ok(frame);
        }
        let Some(input) = self.input.as_mut() else {
            return Ok(None);
        };
        loop {
            if !next_line(input, &mut self.line)? {
                return Ok(None);
            }
            self.stats.lines += 1;
            if self.format.is_none() {
                self.format = LogFormat::sniff(&self.line);
            }
            let parsed = match self.format {
                Some(LogFormat::Candump) => parse_candump(&self.line),
                Some(LogFormat::Asc) => parse_asc(&self.line, &mut self.asc),
                None if self.line.trim().is_empty() => Ok(None),
                _ => Err("not a candump or ASC line".to_string()),
            };
            match parsed {
                Ok(Some(frame)) => {
                    self.stats.frames += 1;
                    return Ok(Some(frame));
                }
                Ok(None) => {}
                Err(message) => {
                    self.stats.malformed += 1;
                    malformed(self.strict, self.stats.lines, message, &mut on_error)?;
                }
            }
        }
    }
}

/// Writes `frame` as a candump line (`(SECONDS) IFACE ID#DATA`).
pub fn write_candump(
    out: &mut impl std::io::Write,
    iface: &str,
    frame: &Frame,
) -> std::io::Result<()> {
    write!(out, "({:.6}) {iface} ", frame.time_s)?;
    if frame.extended {
        write!(out, "{:08X}#", frame.id)?;
    } else {
        write!(out, "{:03X}#", frame.id)?;
    }
    if frame.remote {
        return writeln!(out, "R");
    }
    for b in frame.payload() {
        write!(out, "{b:02X}")?;
    }
    writeln!(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;

    #[test]
    fn candump_variants() {
        let f = parse_candump("(1700000000.000000) can0 215#0011223344556677")
            .unwrap()
            .unwrap();
        assert_eq!((f.id, f.extended, f.len), (0x215, false, 8));
        assert_eq!(
            f.payload(),
            &[0x00, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77]
        );
        assert_eq!(f.time_s, 1_700_000_000.0);
        let f = parse_candump("(1.5) vcan0 18FEF100#0102 R")
            .unwrap()
            .unwrap();
        assert!(f.extended && f.id == 0x18FE_F100 && f.len == 2);
        let f = parse_candump("(1.5) can0 123#R").unwrap().unwrap();
        assert!(f.remote && f.len == 0);
        let f = parse_candump("(1.5) can0 123##1").unwrap().unwrap();
        assert!(f.fd && f.len == 0);
        let f = parse_candump(&format!("(2.0) can0 123##0{}", "AB".repeat(64)))
            .unwrap()
            .unwrap();
        assert!(f.fd && f.len == 64 && f.data[63] == 0xAB);
        for bad in [
            "1.0 can0 123#00",
            "(x) can0 123#00",
            "(1.0) can0 123",
            "(1.0) can0 1G3#00",
            "(1.0) can0 123#0",
            "(1.0) can0 123#001122334455667788",
            "(1.0) can0 800#00",
            "(1.0) can0 123#00 X",
        ] {
            assert!(parse_candump(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_candump("  "), Ok(None));
    }

    #[test]
    fn asc_absolute_and_relative() {
        let mut st = AscState::default();
        let lines = [
            "date Mon Dec 14 10:00:00.000 am 2026",
            "base hex  timestamps absolute",
            "no internal events logged",
            "Begin Triggerblock Mon Dec 14 10:00:00.000 am 2026",
            "   0.000000 Start of measurement",
            "   0.010000 1  215             Rx   d 8 00 11 22 33 44 55 66 77  Length = 0 BitCount = 0 ID = 533",
            "   0.020000 1  18FEF100x       Rx   d 2 01 02",
            "   0.030000 1  123             Rx   r 8",
            "End TriggerBlock",
        ];
        let frames: Vec<Frame> = lines
            .iter()
            .filter_map(|l| parse_asc(l, &mut st).unwrap())
            .collect();
        assert_eq!(frames.len(), 3);
        assert_eq!(
            (frames[0].id, frames[0].len, frames[0].data[7]),
            (0x215, 8, 0x77)
        );
        assert!(frames[1].extended && frames[1].id == 0x18FE_F100);
        assert!(frames[2].remote);
        let mut st = AscState::default();
        parse_asc("base hex  timestamps relative", &mut st).unwrap();
        let a = parse_asc("0.5 1 100 Rx d 1 00", &mut st).unwrap().unwrap();
        let b = parse_asc("0.25 1 100 Rx d 1 00", &mut st).unwrap().unwrap();
        assert_eq!((a.time_s, b.time_s), (0.5, 0.75));
        assert!(parse_asc("0.5 1 100 Rx d 2 00", &mut st).is_err());
        assert!(parse_asc("0.5 1 10Z Rx d 1 00", &mut st).is_err());
    }

    #[test]
    fn the_reader_reports_and_skips_or_stops() {
        let log = "(1.0) can0 100#01\ngarbage\n(2.0) can0 100#02\n";
        let mut r = FrameReader::new(log.as_bytes(), None, false);
        let mut errors = Vec::new();
        let mut n = 0;
        while let Some(_f) = r.next_frame(|e| errors.push(e.to_string())).unwrap() {
            n += 1;
        }
        assert_eq!(n, 2);
        assert_eq!(errors.len(), 1);
        assert!(errors[0].starts_with("line 2:"), "{errors:?}");
        let mut r = FrameReader::new(log.as_bytes(), None, true);
        assert!(r.next_frame(|_| {}).unwrap().is_some());
        let e = r.next_frame(|_| {}).unwrap_err();
        assert!(e.to_string().starts_with("line 2:"), "{e}");
    }

    #[test]
    fn candump_written_reads_back() {
        let mut f = Frame {
            time_s: 12.345678,
            id: 0x1ABC_DEF0,
            extended: true,
            len: 3,
            ..Frame::default()
        };
        f.data[..3].copy_from_slice(&[1, 2, 0xFF]);
        let mut out = Vec::new();
        write_candump(&mut out, "can0", &f).unwrap();
        let line = String::from_utf8(out).unwrap();
        assert_eq!(parse_candump(&line).unwrap().unwrap(), f);
    }
}
