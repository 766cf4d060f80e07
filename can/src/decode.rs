//! Signal bits in and out of a frame's data, and frames decoded to physical values.

use crate::dbc::{ByteOrder, MessageDef, Multiplex, RawType, SignalDef};

/// The bytes a signal spans and where its least significant bit sits once those bytes are
/// read as one integer (little-endian for Intel, big-endian for Motorola).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Span {
    first: usize,
    last: usize,
    shift: u32,
}

impl SignalDef {
    fn span(&self) -> Span {
        let (start, size) = (self.start_bit as usize, self.size as usize);
        match self.byte_order {
            ByteOrder::Intel => {
                let last_bit = start + size - 1;
                Span {
                    first: start / 8,
                    last: last_bit / 8,
                    shift: (start % 8) as u32,
                }
            }
            ByteOrder::Motorola => {
                // MSB-first linear numbering: bit b of byte k is 8 k + 7 - b.
                let msb = (start / 8) * 8 + 7 - start % 8;
                let lsb = msb + size - 1;
                let last = lsb / 8;
                Span {
                    first: msb / 8,
                    last,
                    shift: ((last + 1) * 8 - 1 - lsb) as u32,
                }
            }
        }
    }

    /// The data bytes the signal's bits lie in, first and last.
    pub fn byte_span(&self) -> (usize, usize) {
        let span = self.span();
        (span.first, span.last)
    }

    /// The number of data bytes the signal needs.
    pub fn bytes_needed(&self) -> usize {
        self.span().last + 1
    }

    fn mask(&self) -> u128 {
        (1u128 << self.size) - 1
    }

    fn window(&self, data: &[u8], span: Span) -> Option<u128> {
        let bytes = data.get(span.first..=span.last)?;
        Some(match self.byte_order {
            ByteOrder::Intel => bytes
                .iter()
                .rev()
                .fold(0u128, |acc, &b| (acc << 8) | u128::from(b)),
            ByteOrder::Motorola => bytes
                .iter()
                .fold(0u128, |acc, &b| (acc << 8) | u128::from(b)),
        })
    }

    /// The raw bits of the signal (`None` if `data` is too short for it).
    ///
    /// ```
    /// use itpms_can::Database;
    /// let db = Database::parse(r#"
    /// BO_ 535 WheelSpeed: 8 ABS
    ///  SG_ WhlFl_W_Meas : 6|15@0+ (0.01,0) [0|327.65] "rad/s" X
    /// "#)?;
    /// let s = &db.messages()[0].signals[0];
    /// // Motorola, start bit 6: the 15 bits below the top bit of byte 0, then byte 1.
    /// assert_eq!(s.raw(&[0x12, 0x34, 0, 0, 0, 0, 0, 0]), Some(0x1234));
    /// assert_eq!(s.raw(&[0x12]), None);
    /// # Ok::<(), itpms_can::CanError>(())
    /// ```
    pub fn raw(&self, data: &[u8]) -> Option<u64> {
        let span = self.span();
        let w = self.window(data, span)?;
        Some(((w >> span.shift) & self.mask()) as u64)
    }

    /// The physical value of raw bits: sign-extended or reinterpreted as a float as the DBC
    /// says, then `raw * factor + offset`.
    pub fn physical(&self, raw: u64) -> f64 {
        let value = match self.raw_type {
            RawType::Unsigned => raw as f64,
            RawType::Signed => {
                let shift = 64 - self.size;
                (((raw << shift) as i64) >> shift) as f64
            }
            RawType::Float32 => f64::from(f32::from_bits(raw as u32)),
            RawType::Float64 => f64::from_bits(raw),
        };
        value * self.factor + self.offset
    }

    /// The signal's physical value in `data` (`None` if `data` is too short).
    pub fn decode(&self, data: &[u8]) -> Option<f64> {
        self.raw(data).map(|r| self.physical(r))
    }

    /// The raw bits that encode `value` (rounded to the nearest step, saturated at the raw
    /// range; NaN gives 0).
    pub fn raw_of(&self, value: f64) -> u64 {
        let scaled = (value - self.offset) / self.factor;
        match self.raw_type {
            RawType::Float32 => u64::from((scaled as f32).to_bits()),
            RawType::Float64 => scaled.to_bits(),
            RawType::Unsigned => {
                let max = self.mask() as f64;
                scaled.round().clamp(0.0, max) as u64 & self.mask() as u64
            }
            RawType::Signed => {
                let half = (1u128 << (self.size - 1)) as f64;
                let v = scaled.round().clamp(-half, half - 1.0) as i64;
                (v as u64) & (self.mask() as u64)
            }
        }
    }

    /// Writes `raw` into the signal's bits of `data`; `false` (and nothing written) if `data`
    /// is too short.
    pub fn insert(&self, data: &mut [u8], raw: u64) -> bool {
        let span = self.span();
        let Some(w) = self.window(data, span) else {
            return false;
        };
        let mask = self.mask() << span.shift;
        let w = (w & !mask) | ((u128::from(raw) << span.shift) & mask);
        let Some(bytes) = data.get_mut(span.first..=span.last) else {
            return false;
        };
        let n = bytes.len();
        for (i, b) in bytes.iter_mut().enumerate() {
            let k = match self.byte_order {
                ByteOrder::Intel => i,
                ByteOrder::Motorola => n - 1 - i,
            };
            *b = (w >> (8 * k)) as u8;
        }
        true
    }
}

/// What decoding one frame gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Decoded {
    /// Each present signal's index in the message and physical value (NaN: the data were
    /// too short for it).
    pub values: Vec<(usize, f64)>,
    /// Signals the data were too short for.
    pub short: usize,
}

impl MessageDef {
    /// Whether signal `index` is present in `data`: plain signals always, multiplexed ones
    /// when the switch has their value (none if the switch cannot be read).
    pub fn present(&self, index: usize, data: &[u8]) -> bool {
        let Some(s) = self.signals.get(index) else {
            return false;
        };
        match s.multiplex {
            Multiplex::Plain | Multiplex::Switch => true,
            Multiplex::When(v) => self
                .switch
                .and_then(|i| self.signals.get(i))
                .and_then(|sw| sw.raw(data))
                .is_some_and(|raw| raw == v),
        }
    }

    /// Decodes every signal present in `data` into `out` (cleared first); returns the number
    /// of signals the data were too short for (their value is NaN).
    pub fn decode_into(&self, data: &[u8], out: &mut Vec<(usize, f64)>) -> usize {
        out.clear();
        let mut short = 0;
        for (i, s) in self.signals.iter().enumerate() {
            if !self.present(i, data) {
                continue;
            }
            match s.decode(data) {
                Some(v) => out.push((i, v)),
                None => {
                    short += 1;
                    out.push((i, f64::NAN));
                }
            }
        }
        short
    }

    /// Decodes every signal present in `data`.
    pub fn decode(&self, data: &[u8]) -> Decoded {
        let mut values = Vec::with_capacity(self.signals.len());
        let short = self.decode_into(data, &mut values);
        Decoded { values, short }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;
    use crate::Database;
    use proptest::prelude::*;

    fn signal(start: u32, size: u32, order: ByteOrder, raw_type: RawType) -> SignalDef {
        SignalDef {
            name: "s".into(),
            start_bit: start,
            size,
            byte_order: order,
            raw_type,
            factor: 1.0,
            offset: 0.0,
            min: 0.0,
            max: 0.0,
            unit: String::new(),
            multiplex: Multiplex::Plain,
        }
    }

    #[test]
    fn intel_and_motorola_by_hand() {
        let data = [0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08];
        // Intel 16 bits from bit 8: bytes 1-2 little-endian.
        assert_eq!(
            signal(8, 16, ByteOrder::Intel, RawType::Unsigned).raw(&data),
            Some(0x0302)
        );
        // Motorola 16 bits from bit 7 (MSB of byte 0): bytes 0-1 big-endian.
        assert_eq!(
            signal(7, 16, ByteOrder::Motorola, RawType::Unsigned).raw(&data),
            Some(0x0102)
        );
        // 64 bits both ways.
        assert_eq!(
            signal(0, 64, ByteOrder::Intel, RawType::Unsigned).raw(&data),
            Some(0x0807_0605_0403_0201)
        );
        assert_eq!(
            signal(7, 64, ByteOrder::Motorola, RawType::Unsigned).raw(&data),
            Some(0x0102_0304_0506_0708)
        );
        // Signed: 0xFF in 8 bits is -1.
        let s = signal(0, 8, ByteOrder::Intel, RawType::Signed);
        assert_eq!(s.decode(&[0xFF]), Some(-1.0));
    }

    #[test]
    fn the_motohawk_temperature() {
        // cantools' test database: Temperature 0|12@0- (0.01,250), Enable 7|1@0+,
        // AverageRadius 6|6@0+ (0.1,0); cantools encodes {Temperature: 250.1,
        // AverageRadius: 3.2, Enable: 1} as c001400000000000.
        let db = Database::parse(
            r#"
BO_ 496 ExampleMessage: 8 PCM1
 SG_ Temperature : 0|12@0- (0.01,250) [229.52|270.47] "degK" PCM1,FOO
 SG_ AverageRadius : 6|6@0+ (0.1,0) [0|5] "m" Vector__XXX
 SG_ Enable : 7|1@0+ (1,0) [0|0] "-" Vector__XXX
"#,
        )
        .unwrap();
        let m = &db.messages()[0];
        let data = [0xc0, 0x01, 0x40, 0, 0, 0, 0, 0];
        let d = m.decode(&data);
        let v: Vec<f64> = d.values.iter().map(|(_, v)| *v).collect();
        assert!((v[0] - 250.1).abs() < 1e-9, "{v:?}");
        assert!((v[1] - 3.2).abs() < 1e-9, "{v:?}");
        assert_eq!(v[2], 1.0);
    }

    proptest! {
        #[test]
        fn insert_then_raw_round_trips(
            start in 0u32..64, size in 1u32..=64, motorola: bool, raw: u64, fill: u64,
        ) {
            let order = if motorola { ByteOrder::Motorola } else { ByteOrder::Intel };
            let s = signal(start, size, order, RawType::Unsigned);
            let mut data = fill.to_le_bytes();
            let value = raw & ((1u128 << size) - 1) as u64;
            if s.insert(&mut data, value) {
                prop_assert_eq!(s.raw(&data), Some(value));
                // The other bits are untouched.
                let mut other = fill.to_le_bytes();
                prop_assert!(s.insert(&mut other, value));
                prop_assert_eq!(other, data);
            } else {
                prop_assert_eq!(s.raw(&data), None);
            }
        }
    }
}
