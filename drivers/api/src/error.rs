//! The one error type every device returns.

use crate::command::CommandId;
use crate::ft::AxisMask;
use crate::gripper::GripperFault;
use std::time::Duration;

/// A device fault or refusal. Faults are values: no driver panics on a device error.
///
/// `Clone + PartialEq` so that a failed command can carry it in [`crate::CommandStatus`]
/// and tests can compare it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DeviceError {
    /// A command or read did not complete in time.
    #[error("timed out after {waited:?}")]
    Timeout { waited: Duration },
    /// The newest sample is older than the consumer accepts.
    #[error("stale data: newest sample is {age:?} old")]
    StaleData { age: Duration },
    /// Sensor axes at or beyond their declared range: the value is clipped and cannot be trusted.
    #[error("sensor saturated on axes {axes}")]
    Saturated { axes: AxisMask },
    /// The tracker cannot see the rigid body.
    #[error("lost track of rigid body `{body}`")]
    LostTrack { body: String },
    /// The tracker does not know this rigid body name.
    #[error("unknown rigid body `{body}` (known: {known})")]
    UnknownBody { body: String, known: String },
    /// The gripper reports a fault.
    #[error("gripper fault: {0}")]
    GripperFault(GripperFault),
    /// A command value lies outside the device's declared limits. Drivers refuse; they never clamp silently.
    #[error("{quantity} = {value} is outside the declared limits [{min}, {max}]")]
    OutOfLimits {
        quantity: String,
        value: f64,
        min: f64,
        max: f64,
    },
    /// The target pose is within limits but cannot be reached (IK failure, workspace).
    #[error("target unreachable: {0}")]
    Unreachable(String),
    /// The device refused the command (protective stop, wrong mode, busy).
    #[error("command refused: {0}")]
    Refused(String),
    /// The device entered a fault state while executing.
    #[error("device fault: {0}")]
    Fault(String),
    /// No connection to the device.
    #[error("device not connected")]
    NotConnected,
    /// The wire protocol was violated or a reply could not be decoded.
    #[error("protocol error: {0}")]
    Protocol(String),
    /// The handle was not issued by this device.
    #[error("unknown command {0:?}")]
    UnknownCommand(CommandId),
    /// The device does not implement this operation.
    #[error("unsupported operation: {0}")]
    Unsupported(String),
}

impl DeviceError {
    /// Shorthand for [`DeviceError::OutOfLimits`].
    pub fn out_of_limits(quantity: impl Into<String>, value: f64, min: f64, max: f64) -> Self {
        DeviceError::OutOfLimits {
            quantity: quantity.into(),
            value,
            min,
            max,
        }
    }

    /// Checks `min <= value <= max` (and finiteness), naming the quantity on failure.
    pub fn check_range(quantity: &str, value: f64, min: f64, max: f64) -> Result<(), DeviceError> {
        if value.is_finite() && value >= min && value <= max {
            Ok(())
        } else {
            Err(DeviceError::out_of_limits(quantity, value, min, max))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_check_names_the_quantity() {
        assert!(DeviceError::check_range("speed", 0.05, 0.02, 0.15).is_ok());
        let err = DeviceError::check_range("speed", 0.2, 0.02, 0.15).unwrap_err();
        assert_eq!(
            err.to_string(),
            "speed = 0.2 is outside the declared limits [0.02, 0.15]"
        );
        assert!(DeviceError::check_range("speed", f64::NAN, 0.0, 1.0).is_err());
    }
}
