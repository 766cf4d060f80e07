//! Synthetic candump logs for benchmarks and memory tests: frames of every message of a
//! database in turn, with random data, 1 ms apart.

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
