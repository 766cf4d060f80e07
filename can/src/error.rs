//! Errors of CAN ingestion; each names the file, line, field or signal that is wrong.

/// What went wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CanError {
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The system's message.
        message: String,
    },
    /// The DBC file has a signal that cannot be decoded, or could not be parsed for a reason
    /// other than its syntax.
    #[error("DBC: {0}")]
    Dbc(String),
    /// The DBC file's syntax is wrong at a line and column.
    #[error("DBC: {}{line}:{column}: {message}", file_prefix(.file))]
    DbcSyntax {
        /// The file, when parsed from one.
        file: Option<String>,
        /// Line, from 1.
        line: usize,
        /// Column (characters), from 1.
        column: usize,
        /// What was expected there, and what was found.
        message: String,
    },
    /// The signal map is wrong.
    #[error("signal map: {field}: {message}")]
    Map {
        /// The map entry (e.g. `wheel_speed.fl`).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A binary log (BLF, MF4) is corrupt at a byte offset.
    #[error("{format} at byte {offset}: {message}")]
    Format {
        /// The log format.
        format: &'static str,
        /// Byte offset in the file.
        offset: u64,
        /// What is wrong.
        message: String,
    },
    /// A log line is malformed (fatal only in strict mode).
    #[error("line {line}: {message}")]
    Line {
        /// Line number, from 1.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

fn file_prefix(file: &Option<String>) -> String {
    file.as_ref().map(|f| format!("{f}:")).unwrap_or_default()
}
