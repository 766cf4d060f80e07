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
    /// The DBC file could not be parsed or has a signal that cannot be decoded.
    #[error("DBC: {0}")]
    Dbc(String),
    /// The signal map is wrong.
    #[error("signal map: {field}: {message}")]
    Map {
        /// The map entry (e.g. `wheel_speed.fl`).
        field: String,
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
