//! The error a planner configuration with an out-of-range value is refused with.

use std::fmt;

/// A configuration field holds a value the planner cannot work with.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConfigError {
    /// The offending field, as it is spelled in the config struct.
    pub field: &'static str,
    /// What the field must satisfy, and the value it had.
    pub message: String,
}

impl ConfigError {
    /// The error for `field`.
    pub fn new(field: &'static str, message: impl Into<String>) -> Self {
        Self {
            field,
            message: message.into(),
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.field, self.message)
    }
}

impl std::error::Error for ConfigError {}

/// `Ok` when `value` is a finite number in `[lo, hi]`.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
) -> Result<(), ConfigError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("must be a number in [{lo}, {hi}], got {value}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_names_the_field_and_the_value() {
        let err = check_range("min_prob", 1.5, 0.0, 1.0).unwrap_err();
        assert_eq!(err.field, "min_prob");
        assert_eq!(
            err.to_string(),
            "`min_prob`: must be a number in [0, 1], got 1.5"
        );
        assert!(check_range("min_prob", f64::NAN, 0.0, 1.0).is_err());
        assert!(check_range("min_prob", 0.1, 0.0, 1.0).is_ok());
    }
}
