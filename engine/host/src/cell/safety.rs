//! The safety layer's vocabulary: limits, the workspace box, and [`SafetyError`], which every
//! cell method returns. It speaks device and force-control types only; the plugin adapter
//! (`crate::abi`) maps it to ABI codes.

use driver_api::{ArmLimits, DeviceError, Pose};
use nalgebra::{Vector3, Vector6};

/// Which kind of device a role names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeviceKind {
    Arm,
    Gripper,
    ForceTorqueSensor,
    Tracker,
}

impl std::fmt::Display for DeviceKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            DeviceKind::Arm => "arm",
            DeviceKind::Gripper => "gripper",
            DeviceKind::ForceTorqueSensor => "force/torque sensor",
            DeviceKind::Tracker => "tracker",
        })
    }
}

/// Why the cell refused a request or could not carry it out. Each names the device (`arm
/// `left``) and, for a limit, the limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SafetyError {
    #[error("the cell has no {kind} `{role}`")]
    NoSuchDevice { kind: DeviceKind, role: String },
    /// A value above a declared limit: refused, never clamped.
    #[error("{device}: {what} {value} exceeds the {limit_name} {limit}")]
    LimitExceeded {
        device: String,
        what: String,
        value: f64,
        limit: f64,
        limit_name: &'static str,
    },
    #[error(
        "{device}: target ({:.4}, {:.4}, {:.4}) m is outside the workspace box [{:?} .. {:?}]",
        position[0], position[1], position[2], min, max
    )]
    OutsideWorkspace {
        device: String,
        position: [f64; 3],
        min: [f64; 3],
        max: [f64; 3],
    },
    /// A malformed request (NaN, a zero speed, an unknown axis).
    #[error("{device}: {reason}")]
    BadArgument { device: String, reason: String },
    /// A request that conflicts with the cell's state (a move during a force task).
    #[error("{device}: {reason}")]
    Refused { device: String, reason: String },
    /// A latched protective stop: the device refuses motion until an operator clears it.
    #[error("{device} is in a protective stop: {reason}")]
    ProtectiveStop { device: String, reason: String },
    #[error("{device}: force control: {reason}")]
    ForceConfig { device: String, reason: String },
    #[error("{device}: no force task is running")]
    ForceNotActive { device: String },
    /// The device itself failed.
    #[error("{device}: {source}")]
    Device {
        device: String,
        #[source]
        source: DeviceError,
    },
}

impl SafetyError {
    /// True for errors that mean the device itself is in trouble (the host then makes it safe).
    pub fn is_device_fault(&self) -> bool {
        match self {
            SafetyError::Device { source, .. } => matches!(
                source,
                DeviceError::Fault(_)
                    | DeviceError::NotConnected
                    | DeviceError::Timeout { .. }
                    | DeviceError::Protocol(_)
                    | DeviceError::StaleData { .. }
            ),
            SafetyError::ProtectiveStop { .. } => true,
            _ => false,
        }
    }

    /// An arm error that means the arm cannot be trusted to hold still (a fault or a broken
    /// link: slave mode ended, no reply), as opposed to a refusal of one command: the role's
    /// protective stop latches on it at once.
    pub(crate) fn breaks_the_arm(e: &DeviceError) -> bool {
        matches!(
            e,
            DeviceError::Fault(_)
                | DeviceError::Protocol(_)
                | DeviceError::NotConnected
                | DeviceError::Timeout { .. }
        )
    }

    pub(crate) fn device(device: impl Into<String>, source: DeviceError) -> Self {
        SafetyError::Device {
            device: device.into(),
            source,
        }
    }

    pub(crate) fn bad(device: impl Into<String>, reason: impl Into<String>) -> Self {
        SafetyError::BadArgument {
            device: device.into(),
            reason: reason.into(),
        }
    }

    pub(crate) fn refused(device: impl Into<String>, reason: impl Into<String>) -> Self {
        SafetyError::Refused {
            device: device.into(),
            reason: reason.into(),
        }
    }
}

pub type SafetyResult<T> = Result<T, SafetyError>;

/// An axis-aligned box in an arm's base frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
}

impl Workspace {
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }

    /// The default box of a VS060 in its base frame: a generous reach, above the table.
    pub fn vs060_default() -> Self {
        Workspace {
            min: Vector3::new(-0.8, -0.8, 0.0),
            max: Vector3::new(0.8, 0.8, 0.9),
        }
    }

    /// Refuses a non-finite pose or one outside the box. `device` names the device for the
    /// error, built only on an error (this runs on servo setpoints: no allocation).
    pub fn check(&self, device: impl FnOnce() -> String, p: &Pose) -> SafetyResult<()> {
        let v = p.translation.vector;
        if !v.iter().all(|x| x.is_finite()) {
            return Err(SafetyError::bad(device(), "target is not a finite pose"));
        }
        if self.contains(&v) {
            Ok(())
        } else {
            Err(SafetyError::OutsideWorkspace {
                device: device(),
                position: [v.x, v.y, v.z],
                min: self.min.into(),
                max: self.max.into(),
            })
        }
    }
}

/// Cell-wide safety limits, on top of each device's declared limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyLimits {
    /// Largest force magnitude a force task may command or reach (N). The effective limit on an
    /// axis is the smaller of this and the sensor's declared range.
    pub max_force: f64,
    /// Largest torque a force task may command (N·m), likewise capped by the sensor range.
    pub max_torque: f64,
}

impl Default for SafetyLimits {
    fn default() -> Self {
        Self {
            max_force: 30.0,
            max_torque: 2.0,
        }
    }
}

/// Refuses a twist above the arm's declared Cartesian speeds.
pub(crate) fn check_twist(l: &ArmLimits, v: &Vector6<f64>, device: &str) -> SafetyResult<()> {
    if !v.iter().all(|x| x.is_finite()) {
        return Err(SafetyError::bad(device, "velocity is not finite"));
    }
    let lin = v.fixed_rows::<3>(0).norm();
    let ang = v.fixed_rows::<3>(3).norm();
    if lin > l.max_linear_speed {
        return Err(SafetyError::LimitExceeded {
            device: device.into(),
            what: "reference linear speed (m/s)".into(),
            value: lin,
            limit: l.max_linear_speed,
            limit_name: "arm's declared limit",
        });
    }
    if ang > l.max_angular_speed {
        return Err(SafetyError::LimitExceeded {
            device: device.into(),
            what: "reference angular speed (rad/s)".into(),
            value: ang,
            limit: l.max_angular_speed,
            limit_name: "arm's declared limit",
        });
    }
    Ok(())
}
