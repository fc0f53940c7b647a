//! The driver backends a cell file can name, one module each.
//!
//! **Adding a backend is one entry:** a settings type with `validate` and `connect` in a module
//! here, and one variant in the device's enum in `file.rs` (`FtBackend::Netft(NetFtSettings)`).
//! The enum's `name`/`family` and `assemble.rs`'s match then say the rest; the schema follows
//! from the types.

pub mod bcap;
pub mod mock;
pub mod natnet;
pub mod netft;
pub mod robotiq;
pub mod sim;

/// A setting that parses but cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct SettingsError {
    /// The setting's key, relative to the backend's settings map.
    pub field: &'static str,
    pub reason: String,
}

impl SettingsError {
    pub fn new(field: &'static str, reason: impl Into<String>) -> Self {
        Self {
            field,
            reason: reason.into(),
        }
    }
}

/// A duration in ms that must be positive, finite, and at most a day.
pub(crate) fn check_positive_ms(field: &'static str, v: f64) -> Result<(), SettingsError> {
    if v.is_finite() && v > 0.0 && v <= 86_400_000.0 {
        Ok(())
    } else {
        Err(SettingsError::new(
            field,
            format!("must be a duration in ms in (0, 86400000], got {v}"),
        ))
    }
}
