//! The error of an invalid configuration value ([`ConfigError`], naming the field), the
//! range checks every part of the config shares to make one, and the bound on obstacles
//! those checks hold every world to.
//!
//! Its own module, apart from `config.rs`, so that the modules whose settings the config
//! holds (the worlds, the scene, the noise, the sensor's encodings) can name the error
//! without importing the config that imports them.

/// An invalid configuration value, naming the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("invalid config field `{field}` = {value}: {reason}")]
pub struct ConfigError {
    /// Dotted path of the field, e.g. `sensor.rays`.
    pub field: String,
    /// The offending value as text.
    pub value: String,
    /// Why it is rejected.
    pub reason: String,
}

impl ConfigError {
    /// The same error with its field placed inside section `prefix` (`sim` makes
    /// `sensor.rays` into `sim.sensor.rays`).
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = format!("{prefix}.{}", self.field);
        self
    }

    /// A new error for `field` holding `value`.
    pub fn new(field: &str, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Most obstacles one layout may hold (a bound on memory and time per episode).
pub const MAX_SHAPES: usize = 50_000;

/// Checks `lo <= v <= hi` (or `lo < v` when `open_lo`), naming the field.
pub(crate) fn within(
    field: &str,
    v: f32,
    lo: f32,
    open_lo: bool,
    hi: f32,
) -> Result<(), ConfigError> {
    let above = if open_lo { v > lo } else { v >= lo };
    if v.is_finite() && above && v <= hi {
        Ok(())
    } else {
        let bracket = if open_lo { "(" } else { "[" };
        Err(ConfigError::new(
            field,
            v,
            format!("must be in {bracket}{lo}, {hi}]"),
        ))
    }
}

/// Checks an integer range, naming the field.
pub(crate) fn count(field: &str, v: u32, lo: u32, hi: u32) -> Result<(), ConfigError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            v,
            format!("must be in {lo}..={hi}"),
        ))
    }
}

/// A field that must not exceed another.
pub(crate) fn ordered(field: &str, v: f32, other: &str, w: f32) -> Result<(), ConfigError> {
    if v <= w {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            v,
            format!("must be <= {other} ({w})"),
        ))
    }
}
