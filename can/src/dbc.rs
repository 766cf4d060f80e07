//! A DBC file, parsed by `can-dbc` and compiled into what decoding needs: per message its
//! identifier, length and signals with their place, byte order, sign, scaling and
//! multiplexing; lookup by identifier in constant time.

use std::collections::HashMap;
use std::path::Path;

use can_dbc::{
    ByteOrder as DbcByteOrder, Dbc, MessageId, MultiplexIndicator, NumericValue,
    SignalExtendedValueType, ValueType,
};

use crate::error::CanError;

/// Byte order of a signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ByteOrder {
    /// Intel (`@1`): the start bit is the least significant; bits ascend through the bytes.
    Intel,
    /// Motorola (`@0`): the start bit is the most significant, in the DBC's per-byte
    /// numbering; bits descend within a byte and go on at bit 7 of the next.
    Motorola,
}

/// How a signal's raw bits are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RawType {
    /// Unsigned integer.
    Unsigned,
    /// Two's-complement integer.
    Signed,
    /// IEEE 754 single precision (32 bits).
    Float32,
    /// IEEE 754 double precision (64 bits).
    Float64,
}

/// Whether a signal is always present or selected by the message's multiplexer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Multiplex {
    /// Always present.
    Plain,
    /// The multiplexer switch itself.
    Switch,
    /// Present when the switch has this value.
    When(u64),
}

/// One signal of a message.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalDef {
    /// Name.
    pub name: String,
    /// Start bit as the DBC numbers it.
    pub start_bit: u32,
    /// Length in bits (1-64).
    pub size: u32,
    /// Byte order.
    pub byte_order: ByteOrder,
    /// How the raw bits are read.
    pub raw_type: RawType,
    /// Physical = raw * factor + offset.
    pub factor: f64,
    /// Physical = raw * factor + offset.
    pub offset: f64,
    /// Least physical value the DBC allows (`min = max` means no range).
    pub min: f64,
    /// Largest physical value the DBC allows.
    pub max: f64,
    /// Unit as written in the DBC.
    pub unit: String,
    /// Multiplexing.
    pub multiplex: Multiplex,
}

/// One message.
#[derive(Clone, Debug, PartialEq)]
pub struct MessageDef {
    /// Name.
    pub name: String,
    /// Identifier (11 or 29 bits, without the extended flag).
    pub id: u32,
    /// Whether the identifier is extended (29 bits).
    pub extended: bool,
    /// Length in bytes.
    pub size: usize,
    /// Signals in the DBC's order.
    pub signals: Vec<SignalDef>,
    /// Index of the multiplexer switch in `signals`, if any.
    pub switch: Option<usize>,
}

/// A compiled DBC file.
#[derive(Clone, Debug, Default)]
pub struct Database {
    messages: Vec<MessageDef>,
    by_key: HashMap<u32, usize>,
}

/// The lookup key of an identifier: the id with bit 31 set for extended ones.
pub fn frame_key(id: u32, extended: bool) -> u32 {
    if extended { id | (1 << 31) } else { id }
}

fn numeric(v: &NumericValue) -> f64 {
    match v {
        NumericValue::Uint(u) => *u as f64,
        NumericValue::Int(i) => *i as f64,
        NumericValue::Double(d) => *d,
    }
}

impl Database {
    /// Parses DBC text; an error names what could not be parsed.
    pub fn parse(text: &str) -> Result<Self, CanError> {
        let dbc = Dbc::try_from(text).map_err(|e| CanError::Dbc(format!("{e:?}")))?;
        let mut messages = Vec::with_capacity(dbc.messages.len());
        for m in &dbc.messages {
            let (id, extended) = match m.id {
                MessageId::Standard(id) => (u32::from(id), false),
                MessageId::Extended(id) => (id, true),
            };
            let mut signals = Vec::with_capacity(m.signals.len());
            let mut switch = None;
            for s in &m.signals {
                let float = dbc.extended_value_type_for_signal(m.id, &s.name).copied();
                let raw_type = match (float, s.value_type) {
                    (Some(SignalExtendedValueType::IEEEfloat32Bit), _) => RawType::Float32,
                    (Some(SignalExtendedValueType::IEEEdouble64bit), _) => RawType::Float64,
                    (_, ValueType::Signed) => RawType::Signed,
                    (_, ValueType::Unsigned) => RawType::Unsigned,
                };
                let size = u32::try_from(s.size).unwrap_or(u32::MAX);
                if !(1..=64).contains(&size) {
                    return Err(CanError::Dbc(format!(
                        "signal {} of message {}: length {} bits is not 1-64",
                        s.name, m.name, s.size
                    )));
                }
                let multiplex = match s.multiplexer_indicator {
                    MultiplexIndicator::Plain => Multiplex::Plain,
                    MultiplexIndicator::Multiplexor => {
                        switch = Some(signals.len());
                        Multiplex::Switch
                    }
                    MultiplexIndicator::MultiplexedSignal(v)
                    | MultiplexIndicator::MultiplexorAndMultiplexedSignal(v) => Multiplex::When(v),
                };
                signals.push(SignalDef {
                    name: s.name.clone(),
                    start_bit: u32::try_from(s.start_bit).unwrap_or(u32::MAX),
                    size,
                    byte_order: match s.byte_order {
                        DbcByteOrder::LittleEndian => ByteOrder::Intel,
                        DbcByteOrder::BigEndian => ByteOrder::Motorola,
                    },
                    raw_type,
                    factor: s.factor,
                    offset: s.offset,
                    min: numeric(&s.min),
                    max: numeric(&s.max),
                    unit: s.unit.clone(),
                    multiplex,
                });
            }
            messages.push(MessageDef {
                name: m.name.clone(),
                id,
                extended,
                size: usize::try_from(m.size).unwrap_or(usize::MAX),
                signals,
                switch,
            });
        }
        let by_key = messages
            .iter()
            .enumerate()
            .map(|(i, m)| (frame_key(m.id, m.extended), i))
            .collect();
        Ok(Database { messages, by_key })
    }

    /// Reads and parses a DBC file (UTF-8, or Windows-1252 as many tools write).
    pub fn from_file(path: &Path) -> Result<Self, CanError> {
        let bytes = std::fs::read(path).map_err(|e| CanError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let text = match String::from_utf8(bytes) {
            Ok(t) => t,
            // Windows-1252: the printable ASCII range is the same; map the rest to Latin-1.
            Err(e) => e.into_bytes().iter().map(|&b| char::from(b)).collect(),
        };
        Self::parse(&text).map_err(|e| match e {
            CanError::Dbc(m) => CanError::Dbc(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// All messages.
    pub fn messages(&self) -> &[MessageDef] {
        &self.messages
    }

    /// The index of the message with this identifier.
    pub fn index_of(&self, id: u32, extended: bool) -> Option<usize> {
        self.by_key.get(&frame_key(id, extended)).copied()
    }

    /// The message with this identifier.
    pub fn message(&self, id: u32, extended: bool) -> Option<&MessageDef> {
        self.index_of(id, extended)
            .and_then(|i| self.messages.get(i))
    }

    /// The message of this name.
    pub fn message_by_name(&self, name: &str) -> Option<(usize, &MessageDef)> {
        self.messages
            .iter()
            .enumerate()
            .find(|(_, m)| m.name == name)
    }
}
