//! [`ConfigError`], the one error every crate's config `validate` returns, and the range
//! checks they share.
//!
//! Keys are dotted paths within the config that checked them ("epsilon"); a config that
//! embeds another prefixes its section with [`ConfigError::within`] ("mcts.epsilon"), so
//! the error a user sees names the key as it is spelled in their TOML file.

use thiserror::Error;

/// A configuration value that is out of range.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[error("`{key}` {reason}")]
pub struct ConfigError {
    /// The offending key, as a dotted path ("learning_rate", "network.set_attention.heads").
    pub key: String,
    /// What the value must satisfy, and the value it had.
    pub reason: String,
}

impl ConfigError {
    /// The error for `key`.
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// The same error with its key inside `section` ("epsilon" in "mcts": "mcts.epsilon").
    pub fn within(self, section: &str) -> Self {
        Self {
            key: format!("{section}.{}", self.key),
            reason: self.reason,
        }
    }
}

/// `Ok` when the count `value` lies in `lo..=hi`.
pub fn check_count(key: &str, value: u64, lo: u64, hi: u64) -> Result<(), ConfigError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else if lo == 1 && value == 0 {
        Err(ConfigError::new(
            key,
            format!("must be at least 1 (at most {hi}), got 0"),
        ))
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a whole number in [{lo}, {hi}], got {value}"),
        ))
    }
}

/// `Ok` when `value` is a finite number in `[lo, hi]`.
pub fn check_number(key: &str, value: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a number in [{lo}, {hi}], got {value}"),
        ))
    }
}

/// `Ok` when `value` is a finite number in `(0, hi]`.
pub fn check_positive(key: &str, value: f64, hi: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 && value <= hi {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a number in (0, {hi}], got {value}"),
        ))
    }
}

/// `Ok` when `value` is a probability, a finite number in `[0, 1]`.
pub fn check_probability(key: &str, value: f64) -> Result<(), ConfigError> {
    check_number(key, value, 0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_names_the_key_the_range_and_the_value() {
        let err = check_number("min_prob", 1.5, 0.0, 1.0).unwrap_err();
        assert_eq!(
            err.to_string(),
            "`min_prob` must be a number in [0, 1], got 1.5"
        );
        let err = check_positive("epsilon", 5.0, 1.0)
            .unwrap_err()
            .within("mcts");
        assert_eq!(err.key, "mcts.epsilon");
        assert_eq!(
            err.to_string(),
            "`mcts.epsilon` must be a number in (0, 1], got 5"
        );
        assert!(check_positive("epsilon", 0.0, 1.0).is_err());
        assert!(check_number("x", f64::NAN, 0.0, 1.0).is_err());
        assert!(check_probability("x", 1.0).is_ok());
        let err = check_count("depth", 0, 1, 100).unwrap_err();
        assert_eq!(
            err.to_string(),
            "`depth` must be at least 1 (at most 100), got 0"
        );
        assert!(check_count("depth", 101, 1, 100).is_err());
    }
}
