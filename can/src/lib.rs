//! # itpms-can
//!
//! Recorded drives into itpms the way the vehicle maker's own tools read them: a DBC file
//! (parsed by `can-dbc`) says where each signal sits in its message ([`Database`]: Intel and
//! Motorola byte order, signed, unsigned and IEEE float, any start bit and length up to 64,
//! factor and offset, multiplexing, extended identifiers); [`FrameReader`] streams candump
//! and Vector ASC logs line by line, Vector BLF object by object ([`BlfReader`]) and ASAM
//! MDF4 bus logs window by window ([`Mf4Reader`], through `falcon_mdf`), all in constant
//! memory, the format recognised from the first bytes, reporting malformed lines with their
//! number and corrupt files with their offset; a [`SignalMap`] names the message and signal
//! of each `VehicleSample` field and its unit (with sign signals, qualifiers, sentinels,
//! wheel pulse counters, and the alive counters and CRC-8 checksums of messages), and
//! [`SampleBuilder`] turns decoded frames into samples in SI units, with every signal not
//! refreshed within its timeout invalid and every frame failing its counter or checksum
//! dropped. [`SimCsvReader`] reads the CSV that `itpms simulate` writes back as samples.
//!
//! ```
//! use itpms_can::{Database, parse_candump};
//! let db = Database::parse(r#"
//! BO_ 170 WHEEL_SPEEDS: 8 XXX
//!  SG_ WHEEL_SPEED_FR : 7|16@0+ (0.01,-67.67) [0|250] "km/h" XXX
//! "#)?;
//! let frame = parse_candump("(0.01) can0 0AA#2B3C000000000000").unwrap().unwrap();
//! let m = db.message(frame.id, frame.extended).unwrap();
//! let fr = m.signals[0].decode(frame.payload()).unwrap();
//! assert!((fr - (0x2B3C as f64 * 0.01 - 67.67)).abs() < 1e-9);
//! # Ok::<(), itpms_can::CanError>(())
//! ```

mod blf;
mod dbc;
mod decode;
mod error;
mod log;
mod map;
mod mf4;
mod sim_csv;
mod synthetic;

pub use blf::{BlfReader, BlfStats};
pub use dbc::{ByteOrder, Database, MessageDef, Multiplex, RawType, SignalDef, frame_key};
pub use decode::Decoded;
pub use error::CanError;
pub use log::{
    AscState, Frame, FrameReader, LogFormat, ReadStats, parse_asc, parse_candump, write_candump,
};
pub use map::{
    BuildStats, Condition, Crc8, FIELDS, FieldSource, MessageCheck, SampleBuilder, SignalMap,
    field_signal,
};
pub use mf4::{Mf4Reader, Mf4Stats};
pub use sim_csv::{SampleColumns, SimCsvReader};
pub use synthetic::{SyntheticLog, synthetic_candump, write_synthetic_blf, write_synthetic_mf4};
