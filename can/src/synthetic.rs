//! Synthetic logs for benchmarks and memory tests (candump, Vector BLF, ASAM MDF4): frames
//! of every message of a database in turn, with random data, 1 ms apart.

use std::io::Read;

use crate::dbc::Database;
use crate::log::{Frame, write_candump};

/// A pseudo-random generator (xorshift64*), enough for test data.
#[derive(Clone, Copy, Debug)]
struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
}

/// An endless candump log of `db`'s messages as a reader: `bytes` long (cut at a line end),
/// generated as it is read, so that it takes no memory however long it is.
#[derive(Clone, Debug)]
pub struct SyntheticLog {
    db_frames: Vec<Frame>,
    rng: XorShift,
    line: Vec<u8>,
    pos: usize,
    left: u64,
    k: u64,
}

impl SyntheticLog {
    /// A log of about `bytes` bytes of `db`'s messages, seeded by `seed`.
    pub fn new(db: &Database, bytes: u64, seed: u64) -> Self {
        let db_frames = db
            .messages()
            .iter()
            .map(|m| Frame {
                id: m.id,
                extended: m.extended,
                len: m.size.min(8) as u8,
                ..Frame::default()
            })
            .collect();
        SyntheticLog {
            db_frames,
            rng: XorShift(seed | 1),
            line: Vec::with_capacity(64),
            pos: 0,
            left: bytes,
            k: 0,
        }
    }

    fn refill(&mut self) -> bool {
        if self.left == 0 || self.db_frames.is_empty() {
            return false;
        }
        let i = (self.k % self.db_frames.len() as u64) as usize;
        let Some(template) = self.db_frames.get(i) else {
            return false;
        };
        let mut f = *template;
        f.time_s = 1_767_225_600.0 + self.k as f64 * 1e-3;
        let word = self.rng.next().to_le_bytes();
        f.data[..8].copy_from_slice(&word);
        self.k += 1;
        self.line.clear();
        self.pos = 0;
        // Writing to a Vec does not fail.
        let _ = write_candump(&mut self.line, "can0", &f);
        self.left = self.left.saturating_sub(self.line.len() as u64);
        true
    }
}

impl Read for SyntheticLog {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let mut n = 0;
        while n < buf.len() {
            if self.pos >= self.line.len() && !self.refill() {
                break;
            }
            let (Some(src), Some(dst)) = (self.line.get(self.pos..), buf.get_mut(n..)) else {
                break;
            };
            let k = src.len().min(dst.len());
            if let (Some(d), Some(s)) = (dst.get_mut(..k), src.get(..k)) {
                d.copy_from_slice(s);
            }
            n += k;
            self.pos += k;
        }
        Ok(n)
    }
}

/// `frames` lines of a synthetic candump log of `db`, as text.
pub fn synthetic_candump(db: &Database, frames: usize, seed: u64) -> String {
    let mut log = SyntheticLog::new(db, u64::MAX, seed);
    let mut out = Vec::new();
    for _ in 0..frames {
        if !log.refill() {
            break;
        }
        out.extend_from_slice(&log.line);
    }
    String::from_utf8(out).unwrap_or_default()
}

/// Frames of `db`'s messages in turn, with random data, 1 ms apart (what the synthetic logs
/// hold).
fn synthetic_frames(db: &Database, seed: u64) -> impl Iterator<Item = Frame> + '_ {
    let mut log = SyntheticLog::new(db, u64::MAX, seed);
    std::iter::from_fn(move || {
        let i = (log.k % log.db_frames.len().max(1) as u64) as usize;
        let mut f = *log.db_frames.get(i)?;
        f.time_s = 1_767_225_600.0 + log.k as f64 * 1e-3;
        f.data[..8].copy_from_slice(&log.rng.next().to_le_bytes());
        log.k += 1;
        Some(f)
    })
}

/// Writes a synthetic Vector BLF log of `frames` of `db`'s messages (CAN_MESSAGE objects in
/// zlib-compressed containers of 128 kB, as Vector's tools write them) to `out`.
pub fn write_synthetic_blf(
    out: &mut impl std::io::Write,
    db: &Database,
    frames: u64,
    seed: u64,
) -> std::io::Result<()> {
    use std::io::Write as _;
    const CONTAINER: usize = 128 * 1024;
    let mut header = [0u8; 144];
    header[..4].copy_from_slice(b"LOGG");
    header[4..8].copy_from_slice(&144u32.to_le_bytes());
    // Measurement start: 2026-01-01 00:00:00.000 UTC (SYSTEMTIME).
    for (slot, v) in header[40..56]
        .chunks_exact_mut(2)
        .zip([2026u16, 1, 4, 1, 0, 0, 0, 0])
    {
        slot.copy_from_slice(&v.to_le_bytes());
    }
    out.write_all(&header)?;
    let mut inner = Vec::with_capacity(CONTAINER + 64);
    let flush = |inner: &mut Vec<u8>, out: &mut dyn std::io::Write| -> std::io::Result<()> {
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
        z.write_all(inner)?;
        let data = z.finish()?;
        let size = 32 + data.len() as u32;
        let mut head = Vec::with_capacity(32);
        head.extend_from_slice(b"LOBJ");
        head.extend_from_slice(&16u16.to_le_bytes());
        head.extend_from_slice(&1u16.to_le_bytes());
        head.extend_from_slice(&size.to_le_bytes());
        head.extend_from_slice(&10u32.to_le_bytes());
        head.extend_from_slice(&2u16.to_le_bytes());
        head.extend_from_slice(&[0; 6]);
        head.extend_from_slice(&(inner.len() as u32).to_le_bytes());
        head.extend_from_slice(&[0; 4]);
        out.write_all(&head)?;
        out.write_all(&data)?;
        out.write_all(&vec![0; (size % 4) as usize])?;
        inner.clear();
        Ok(())
    };
    for f in synthetic_frames(db, seed).take(frames as usize) {
        let stamp_10us = ((f.time_s - 1_767_225_600.0) * 1e5).round() as u64;
        inner.extend_from_slice(b"LOBJ");
        inner.extend_from_slice(&32u16.to_le_bytes());
        inner.extend_from_slice(&1u16.to_le_bytes());
        inner.extend_from_slice(&48u32.to_le_bytes());
        inner.extend_from_slice(&1u32.to_le_bytes());
        inner.extend_from_slice(&1u32.to_le_bytes());
        inner.extend_from_slice(&[0; 4]);
        inner.extend_from_slice(&stamp_10us.to_le_bytes());
        inner.extend_from_slice(&1u16.to_le_bytes());
        inner.push(0);
        inner.push(f.len);
        let id = f.id | if f.extended { 0x8000_0000 } else { 0 };
        inner.extend_from_slice(&id.to_le_bytes());
        inner.extend_from_slice(&f.data[..8]);
        if inner.len() >= CONTAINER {
            flush(&mut inner, out)?;
        }
    }
    if !inner.is_empty() {
        flush(&mut inner, out)?;
    }
    Ok(())
}

/// Writes a synthetic ASAM MDF4 bus log of `frames` of `db`'s messages to `out`: one sorted
/// data group with a `CAN_DataFrame` channel group (time, BusChannel, ID, IDE, DLC,
/// DataLength, eight DataBytes: 24-byte records) in one DT block, the records streamed.
pub fn write_synthetic_mf4(
    out: &mut impl std::io::Write,
    db: &Database,
    frames: u64,
    seed: u64,
) -> std::io::Result<()> {
    fn block(kind: &[u8; 2], links: &[u64], data: &[u8]) -> Vec<u8> {
        let pad = (8 - data.len() % 8) % 8;
        let len = 24 + 8 * links.len() + data.len() + pad;
        let mut b = b"##".to_vec();
        b.extend_from_slice(kind);
        b.extend_from_slice(&[0; 4]);
        b.extend_from_slice(&(len as u64).to_le_bytes());
        b.extend_from_slice(&(links.len() as u64).to_le_bytes());
        for l in links {
            b.extend_from_slice(&l.to_le_bytes());
        }
        b.extend_from_slice(data);
        b.extend(std::iter::repeat_n(0, pad));
        b
    }
    // The identification block: file id, version, program, reserved, version number.
    let mut file = b"MDF     4.10    itpms   \0\0\0\0".to_vec();
    file.extend_from_slice(&410u16.to_le_bytes());
    file.resize(64, 0);
    let hd_at = file.len();
    let mut hd_data = (1_767_225_600u64 * 1_000_000_000).to_le_bytes().to_vec();
    hd_data.extend_from_slice(&[0; 24]);
    file.extend(block(b"HD", &[0; 6], &hd_data));
    // (name, cn_type, sync type, data type, byte offset, bits)
    let fields: [(&str, u8, u8, u8, u32, u32); 7] = [
        ("t", 2, 1, 4, 0, 64),
        ("CAN_DataFrame.BusChannel", 0, 0, 0, 8, 8),
        ("CAN_DataFrame.ID", 0, 0, 0, 9, 32),
        ("CAN_DataFrame.IDE", 0, 0, 0, 13, 8),
        ("CAN_DataFrame.DLC", 0, 0, 0, 14, 8),
        ("CAN_DataFrame.DataLength", 0, 0, 0, 15, 8),
        ("CAN_DataFrame.DataBytes", 0, 0, 10, 16, 64),
    ];
    let mut next_cn = 0u64;
    for (name, cn_type, sync, dtype, offset, bits) in fields.into_iter().rev() {
        let tx = file.len() as u64;
        let mut text = name.as_bytes().to_vec();
        text.push(0);
        file.extend(block(b"TX", &[], &text));
        let mut d = vec![cn_type, sync, dtype, 0];
        d.extend_from_slice(&offset.to_le_bytes());
        d.extend_from_slice(&bits.to_le_bytes());
        d.extend_from_slice(&[0; 8]);
        d.extend_from_slice(&[0; 4]);
        d.extend_from_slice(&[0; 48]);
        let at = file.len() as u64;
        file.extend(block(b"CN", &[next_cn, 0, tx, 0, 0, 0, 0, 0], &d));
        next_cn = at;
    }
    let name = file.len() as u64;
    file.extend(block(b"TX", &[], b"CAN_DataFrame\0"));
    let cg = file.len() as u64;
    let mut cg_data = 0u64.to_le_bytes().to_vec();
    cg_data.extend_from_slice(&frames.to_le_bytes());
    cg_data.extend_from_slice(&[0; 8]);
    cg_data.extend_from_slice(&24u32.to_le_bytes());
    cg_data.extend_from_slice(&0u32.to_le_bytes());
    file.extend(block(b"CG", &[0, next_cn, name, 0, 0, 0], &cg_data));
    let dg = file.len() as u64;
    let dt = dg + 24 + 32 + 8;
    file.extend(block(b"DG", &[0, cg, dt, 0], &[0; 8]));
    // The header's first link: the data group.
    if let Some(link) = file.get_mut(hd_at + 24..hd_at + 32) {
        link.copy_from_slice(&dg.to_le_bytes());
    }
    // The DT block: its header, then the records as they are made.
    file.extend_from_slice(b"##DT\0\0\0\0");
    file.extend_from_slice(&(24 + 24 * frames).to_le_bytes());
    file.extend_from_slice(&0u64.to_le_bytes());
    out.write_all(&file)?;
    let mut record = [0u8; 24];
    for f in synthetic_frames(db, seed).take(frames as usize) {
        record[..8].copy_from_slice(&(f.time_s - 1_767_225_600.0).to_le_bytes());
        record[8] = 1;
        record[9..13].copy_from_slice(&f.id.to_le_bytes());
        record[13] = u8::from(f.extended);
        record[14] = f.len;
        record[15] = f.len;
        record[16..24].copy_from_slice(&f.data[..8]);
        out.write_all(&record)?;
    }
    Ok(())
}
