//! An error as a plugin sees it: an ABI code and a message.

use crate::cell::SafetyError;
use bt_plugin_api::abi::BtCode;
use driver_api::DeviceError;

/// A refusal or failure to report to the primitive: an ABI code and a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostError {
    pub code: BtCode,
    pub message: String,
    /// The device itself is in trouble: the host makes the leaf's devices safe when it fails.
    pub device_fault: bool,
}

impl HostError {
    pub fn new(code: BtCode, message: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
            device_fault: false,
        }
    }
}

impl From<SafetyError> for HostError {
    fn from(e: SafetyError) -> Self {
        let code = match &e {
            SafetyError::NoSuchDevice { .. } => BtCode::NO_SUCH_DEVICE,
            SafetyError::LimitExceeded { .. }
            | SafetyError::OutsideWorkspace { .. }
            | SafetyError::ProtectiveStop { .. } => BtCode::SAFETY_LIMIT,
            SafetyError::BadArgument { .. } => BtCode::BAD_ARGUMENT,
            SafetyError::Refused { .. } => BtCode::REFUSED,
            SafetyError::ForceConfig { .. } => BtCode::FORCE_CONFIG,
            SafetyError::ForceNotActive { .. } => BtCode::FORCE_NOT_ACTIVE,
            SafetyError::Device { source, .. } => device_code(source),
        };
        HostError {
            code,
            device_fault: e.is_device_fault(),
            message: e.to_string(),
        }
    }
}

impl std::fmt::Display for HostError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// The ABI code of a device error.
pub fn device_code(e: &DeviceError) -> BtCode {
    match e {
        DeviceError::Timeout { .. } => BtCode::TIMEOUT,
        DeviceError::StaleData { .. } => BtCode::STALE_DATA,
        DeviceError::Saturated { .. } => BtCode::SATURATED,
        DeviceError::LostTrack { .. } => BtCode::LOST_TRACK,
        DeviceError::UnknownBody { .. } => BtCode::UNKNOWN_BODY,
        DeviceError::GripperFault(_) => BtCode::GRIPPER_FAULT,
        DeviceError::OutOfLimits { .. } => BtCode::OUT_OF_LIMITS,
        DeviceError::Unreachable(_) => BtCode::UNREACHABLE,
        DeviceError::Refused(_) => BtCode::REFUSED,
        DeviceError::Fault(_) => BtCode::DEVICE_FAULT,
        DeviceError::NotConnected => BtCode::NOT_CONNECTED,
        DeviceError::Protocol(_) => BtCode::PROTOCOL,
        DeviceError::UnknownCommand(_) => BtCode::UNKNOWN_COMMAND,
        DeviceError::Unsupported(_) => BtCode::UNSUPPORTED,
        _ => BtCode::OTHER,
    }
}

impl HostError {
    pub fn device(what: &str, e: &DeviceError) -> Self {
        Self::new(device_code(e), format!("{what}: {e}"))
    }
}

pub type HostResult<T> = Result<T, HostError>;
