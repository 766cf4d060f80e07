//! The error type of itpms-core and its portable kind.

use alloc::string::String;

/// What went wrong, in a form that stays stable across crates and across the C ABI.
///
/// Each crate of itpms has its own error enum that wraps [`Error`]; every one of them
/// answers `kind()` with one of these, so an application can react without matching
/// crate-specific variants (the embedded-hal pattern).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// A parameter is out of its valid range (zero, negative, NaN, infinite, inconsistent).
    InvalidParameter,
    /// A text could not be parsed as the value it should name.
    Parse,
    /// Saved state could not be restored (wrong detector, version, length or checksum).
    Snapshot,
    /// A numerical method did not converge or produced a non-finite result.
    Numerical,
}

/// Errors of itpms-core.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is out of its valid range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name as it appears in configuration (`ms_kg`, `kt_n_per_m`, ...).
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// A parameter lies outside its range.
    #[error("invalid parameter `{name}` = {value}: must lie in [{min}, {max}]")]
    OutOfRange {
        /// The parameter's name as it appears in configuration.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The least value allowed.
        min: f64,
        /// The largest value allowed.
        max: f64,
    },
    /// A set of parameters is individually valid but together gives an unusable model.
    #[error("invalid {model} parameters: {reason}")]
    InvalidModel {
        /// The model (`quarter car`, `tyre`, ...).
        model: &'static str,
        /// Why the combination was rejected.
        reason: &'static str,
    },
    /// A text could not be parsed.
    #[error("cannot parse `{input}` as {what}: {reason}")]
    Parse {
        /// What the text should have named (`wheel`, `road class`, ...).
        what: &'static str,
        /// The offending text.
        input: String,
        /// What was expected.
        reason: &'static str,
    },
    /// Saved state could not be restored.
    #[error("cannot restore snapshot of `{detector}`: {reason}")]
    Snapshot {
        /// The detector (or component) whose state was being restored.
        detector: String,
        /// Why the bytes were refused.
        reason: String,
    },
    /// A numerical method failed.
    #[error("numerical failure in {method}: {reason}")]
    Numerical {
        /// The method that failed.
        method: &'static str,
        /// What happened.
        reason: &'static str,
    },
}

impl Error {
    /// The portable kind of this error.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::InvalidParameter { .. }
            | Error::OutOfRange { .. }
            | Error::InvalidModel { .. } => ErrorKind::InvalidParameter,
            Error::Parse { .. } => ErrorKind::Parse,
            Error::Snapshot { .. } => ErrorKind::Snapshot,
            Error::Numerical { .. } => ErrorKind::Numerical,
        }
    }

    /// The parameter an [`InvalidParameter`](Error::InvalidParameter) or
    /// [`OutOfRange`](Error::OutOfRange) error names.
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Error::InvalidParameter { name, .. } | Error::OutOfRange { name, .. } => Some(name),
            _ => None,
        }
    }

    /// Shorthand for [`Error::Parse`].
    pub fn parse(what: &'static str, input: &str, reason: &'static str) -> Self {
        Error::Parse {
            what,
            input: input.into(),
            reason,
        }
    }

    /// Checks that `value` is finite and strictly positive.
    pub fn check_positive(name: &'static str, value: f64) -> Result<f64, Error> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(Error::InvalidParameter {
                name,
                value,
                reason: "must be a finite number greater than zero",
            })
        }
    }

    /// Checks that `value` is finite and lies in `[lo, hi]`.
    pub fn check_range(name: &'static str, value: f64, lo: f64, hi: f64) -> Result<f64, Error> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(value)
        } else {
            Err(Error::OutOfRange {
                name,
                value,
                min: lo,
                max: hi,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::string::ToString;

    #[test]
    fn messages_name_the_field() {
        let e = Error::check_positive("ms_kg", f64::NAN).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::InvalidParameter);
        assert!(e.to_string().contains("ms_kg"));
        assert!(Error::check_positive("x", 0.0).is_err());
        assert!(Error::check_positive("x", f64::INFINITY).is_err());
        assert_eq!(Error::check_positive("x", 2.0), Ok(2.0));
        assert!(Error::check_range("x", 1.5, 0.0, 1.0).is_err());
    }
}
