//! A DBC file, parsed by `can-dbc` and compiled into what decoding needs: per message its
//! identifier, length and signals with their place, byte order, sign, scaling and
//! multiplexing; lookup by identifier in constant time.

use std::collections::HashMap;
use std::path::Path;

use can_dbc::{
    ByteOrder as DbcByteOrder, Dbc, DbcError, MessageId, MultiplexIndicator, NumericValue,
    SignalExtendedValueType, ValueType,
};

use crate::error::CanError;

/// The syntax error of a DBC text that did not parse: where the grammar got furthest, what
/// it expected there and in which statement, and what stood there instead. Parsed again with
/// pest's error detail on, which tracks the attempts (off again afterwards: the switch is
/// global, and costs time on every parse).
fn syntax_error(text: &str) -> Option<CanError> {
    pest::set_error_detail(true);
    let again = Dbc::try_from(text);
    pest::set_error_detail(false);
    let Err(DbcError::Pest(e)) = again else {
        return None;
    };
    let attempts = e.parse_attempts()?;
    let mut at = attempts.max_position.min(text.len());
    // pest does not export the attempt's type: its debug form is `Rule(name)` or `Token`.
    let rule = attempts.call_stacks().into_iter().next().and_then(|s| {
        let d = format!("{:?}", s.deepest);
        d.strip_prefix("Rule(")
            .and_then(|r| r.strip_suffix(')'))
            .map(String::from)
    });
    let expected: Vec<String> = attempts
        .expected_tokens()
        .iter()
        .map(ToString::to_string)
        // Spaces and comments may stand anywhere: not worth naming.
        .filter(|t| ![" ", "\t", "//"].contains(&t.as_str()))
        .map(|t| match t.as_str() {
            "\r\n" | "\n" | "\r" => "the end of the line".into(),
            "0..9" => "a digit".into(),
            _ => format!("\"{t}\""),
        })
        .fold(Vec::new(), |mut v, t| {
            if !v.contains(&t) {
                v.push(t);
            }
            v
        });
    // Between statements every keyword may follow: name the usual ones.
    let expected = if expected.iter().any(|t| t == "\"BO_\"") && expected.len() > 6 {
        vec!["a statement such as BO_, SG_, CM_, BA_ or VAL_".to_string()]
    } else {
        expected
    };
    let mut message = match rule.as_deref() {
        // Inside a quoted string that runs to the end: point at where it opened.
        Some("string") => {
            at = text.get(..at)?.rfind('"')?;
            "a quoted string that is never closed".to_string()
        }
        Some(r) => match (field_name(r), one_of(&expected)) {
            (Some(f), Some(t)) => format!("expected {f} ({t})"),
            (Some(f), None) => format!("expected {f}"),
            (None, Some(t)) => format!("expected {t}"),
            (None, None) => format!("expected {}", r.replace('_', " ")),
        },
        None => format!("expected {}", one_of(&expected)?),
    };
    let before = text.get(..at)?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = before.matches('\n').count() + 1;
    let column = before.get(line_start..).map_or(0, |l| l.chars().count()) + 1;
    let this_line = text.get(line_start..)?.lines().next().unwrap_or("");
    if let Some(s) = this_line.split_whitespace().next().and_then(statement) {
        message = format!("{message} in {s}");
    }
    let rest = text.get(at..).unwrap_or("");
    let found: String = rest.lines().next().unwrap_or("").chars().take(24).collect();
    let found = if rest.is_empty() {
        "the end of the file".into()
    } else if found.trim().is_empty() {
        "the end of the line".into()
    } else {
        format!("\"{}\"", found.trim_end())
    };
    Some(CanError::DbcSyntax {
        file: None,
        line,
        column,
        message: format!("{message}, found {found}"),
    })
}

/// `"a"`, `"a" or "b"`, `"a", "b" or "c"` (`None` for none).
fn one_of(items: &[String]) -> Option<String> {
    match items {
        [] => None,
        [one] => Some(one.clone()),
        [init @ .., last] => Some(format!("{} or {last}", init.join(", "))),
    }
}

/// What a field rule of the DBC grammar holds.
fn field_name(rule: &str) -> Option<&'static str> {
    Some(match rule {
        "message_id" => "the message identifier",
        "message_name" => "the message name",
        "message_size" => "the message length in bytes",
        "transmitter" => "the transmitter",
        "signal_name" | "signal_nl_ident" => "the signal name",
        "multiplexer_indicator" => "the multiplexer indicator",
        "start_bit" => "the start bit",
        "signal_size" => "the signal length in bits",
        "factor" => "the factor",
        "offset" => "the offset",
        "min_max" => "the range [minimum|maximum]",
        "minimum" => "the minimum",
        "maximum" => "the maximum",
        "unit" => "the unit",
        "quoted_str" | "attribute_name" => "a quoted string",
        "int" | "uint" | "number" | "multiplexer_id" => "a number",
        "ident" | "ident_ext" | "node_name" | "env_var_name" | "table_name" | "group_name" => {
            "a name"
        }
        _ => return None,
    })
}

/// The statement a line of the DBC file opens with its keyword.
fn statement(keyword: &str) -> Option<&'static str> {
    Some(match keyword {
        "VERSION" => "the version (VERSION)",
        "NS_" => "the new symbols (NS_)",
        "BS_:" | "BS_" => "the bit timing (BS_)",
        "BU_:" | "BU_" => "the nodes (BU_)",
        "BO_" => "a message (BO_)",
        "SG_" => "a signal (SG_)",
        "CM_" => "a comment (CM_)",
        "BA_DEF_" => "an attribute definition (BA_DEF_)",
        "BA_" => "an attribute value (BA_)",
        "VAL_" => "a value description (VAL_)",
        "VAL_TABLE_" => "a value table (VAL_TABLE_)",
        "SIG_GROUP_" => "a signal group (SIG_GROUP_)",
        "SIG_VALTYPE_" => "a signal value type (SIG_VALTYPE_)",
        "BO_TX_BU_" => "a message's transmitters (BO_TX_BU_)",
        "BA_DEF_REL_" => "a relation attribute definition (BA_DEF_REL_)",
        "BA_REL_" => "a relation attribute value (BA_REL_)",
        "BA_DEF_DEF_REL_" => "a relation attribute default (BA_DEF_DEF_REL_)",
        "BA_DEF_DEF_" => "an attribute default (BA_DEF_DEF_)",
        "SG_MUL_VAL_" => "an extended multiplexing (SG_MUL_VAL_)",
        "EV_" => "an environment variable (EV_)",
        "ENVVAR_DATA_" => "environment variable data (ENVVAR_DATA_)",
        _ => return None,
    })
}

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
        let dbc = Dbc::try_from(text).map_err(|e| match e {
            DbcError::Pest(_) => syntax_error(text).unwrap_or_else(|| CanError::Dbc(e.to_string())),
            other => CanError::Dbc(other.to_string()),
        })?;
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
            CanError::DbcSyntax {
                line,
                column,
                message,
                ..
            } => CanError::DbcSyntax {
                file: Some(path.display().to_string()),
                line,
                column,
                message,
            },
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::panic)]

    use super::*;

    const HEAD: &str = "VERSION \"\"\n\nBO_ 100 MSG: 8 Vector__XXX\n SG_ SIG : 0|8@1+ (1,0) [0|255] \"\" Vector__XXX\n";

    /// The error of `HEAD` followed by `line` (line 5), as displayed.
    fn error_of(line: &str) -> (usize, usize, String) {
        match Database::parse(&format!("{HEAD}{line}\n")) {
            Err(CanError::DbcSyntax {
                file: None,
                line,
                column,
                message,
            }) => (line, column, message),
            other => panic!("not a syntax error: {other:?}"),
        }
    }

    #[test]
    fn a_syntax_error_names_line_column_what_was_expected_and_what_was_found() {
        assert_eq!(
            error_of("BO_ 200 BROKEN 8 Vector__XXX"),
            (
                5,
                16,
                "expected \":\" in a message (BO_), found \"8 Vector__XXX\"".into()
            )
        );
        let (line, column, message) = error_of(" SG_ SIG2 : x|8@1+ (1,0) [0|255] \"\" Vector__XXX");
        assert_eq!((line, column), (5, 13));
        assert!(
            message.starts_with(
                "expected the start bit (\"+\", \"-\" or a digit) in a signal (SG_), found \"x|8@1+"
            ),
            "{message}"
        );
        // An unterminated string points at its opening quote.
        let (line, column, message) = error_of("CM_ SG_ 100 SIG \"never closed;");
        assert_eq!((line, column), (5, 17));
        assert!(message.starts_with("a quoted string that is never closed in a comment (CM_)"));
        let (_, column, message) = error_of("garbage here");
        assert_eq!(column, 1);
        assert!(
            message.starts_with("expected a statement such as BO_"),
            "{message}"
        );
    }

    #[test]
    fn a_syntax_error_in_a_file_names_the_file_in_one_line() {
        let path = std::env::temp_dir().join(format!("itpms-bad-{}.dbc", std::process::id()));
        std::fs::write(&path, format!("{HEAD}BO_ 200 BROKEN 8 Vector__XXX\n")).unwrap();
        let e = Database::from_file(&path).unwrap_err().to_string();
        let _ = std::fs::remove_file(&path);
        assert_eq!(
            e,
            format!(
                "DBC: {}:5:16: expected \":\" in a message (BO_), found \"8 Vector__XXX\"",
                path.display()
            )
        );
        assert_eq!(e.lines().count(), 1);
    }
}
