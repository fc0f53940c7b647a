//! Parallel gripper.

use crate::command::{CommandId, CommandStatus};
use crate::error::DeviceError;
use crate::values::Timestamp;

/// What the fingers report about an object, as the Robotiq `gOBJ` register does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObjectDetection {
    /// Fingers moving towards the target, no object yet.
    Moving,
    /// Stopped by contact while opening (an internal grasp).
    ContactWhileOpening,
    /// Stopped by contact while closing (an external grasp: holding an object).
    ContactWhileClosing,
    /// At the target width with no object, or the object was lost.
    AtTargetNoObject,
}

impl ObjectDetection {
    /// Maps the Robotiq `gOBJ` value (0..=3); other values are a protocol error.
    pub fn from_robotiq_gobj(gobj: u8) -> Result<Self, DeviceError> {
        match gobj {
            0 => Ok(Self::Moving),
            1 => Ok(Self::ContactWhileOpening),
            2 => Ok(Self::ContactWhileClosing),
            3 => Ok(Self::AtTargetNoObject),
            other => Err(DeviceError::Protocol(format!(
                "gOBJ value {other} is not in 0..=3"
            ))),
        }
    }

    /// The Robotiq `gOBJ` value.
    pub fn to_robotiq_gobj(self) -> u8 {
        match self {
            Self::Moving => 0,
            Self::ContactWhileOpening => 1,
            Self::ContactWhileClosing => 2,
            Self::AtTargetNoObject => 3,
        }
    }

    /// Derives the detection from a finished or running motion: what a driver without a
    /// `gOBJ` register (or a simulator) reports.
    ///
    /// `closing` is the direction of the commanded motion; `stopped` says the fingers no longer
    /// move; `at_target` says they stopped within resolution of the commanded width.
    pub fn from_motion(closing: bool, stopped: bool, at_target: bool) -> Self {
        match (stopped, at_target, closing) {
            (false, _, _) => Self::Moving,
            (true, true, _) => Self::AtTargetNoObject,
            (true, false, true) => Self::ContactWhileClosing,
            (true, false, false) => Self::ContactWhileOpening,
        }
    }

    /// True when the fingers were stopped by an object in either direction.
    pub fn is_contact(self) -> bool {
        matches!(self, Self::ContactWhileOpening | Self::ContactWhileClosing)
    }
}

/// A gripper fault, as the device reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, thiserror::Error)]
#[non_exhaustive]
pub enum GripperFault {
    #[error("not activated")]
    NotActivated,
    #[error("action delayed: activation must complete first")]
    ActionDelayed,
    #[error("overcurrent")]
    Overcurrent,
    #[error("over temperature")]
    Overtemperature,
    #[error("under voltage")]
    UnderVoltage,
    #[error("communication lost")]
    CommunicationLost,
    #[error("activation fault")]
    ActivationFault,
    #[error("internal fault (code {0:#04x})")]
    Internal(u8),
}

impl GripperFault {
    /// Maps the Robotiq `gFLT` register; 0 is "no fault".
    pub fn from_robotiq_gflt(gflt: u8) -> Option<Self> {
        match gflt {
            0x00 => None,
            0x05 => Some(Self::ActionDelayed),
            0x07 => Some(Self::NotActivated),
            0x08 => Some(Self::Overtemperature),
            0x09 => Some(Self::CommunicationLost),
            0x0A => Some(Self::UnderVoltage),
            0x0D => Some(Self::ActivationFault),
            0x0E => Some(Self::Overcurrent),
            other => Some(Self::Internal(other)),
        }
    }
}

/// Measured gripper state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperState {
    /// Finger gap, m.
    pub width: f64,
    pub object: ObjectDetection,
    /// The fingers are within resolution of the commanded width.
    pub at_target: bool,
    pub fault: Option<GripperFault>,
    pub stamp: Timestamp,
}

/// What a gripper declares it can do, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperLimits {
    /// m
    pub min_width: f64,
    /// m
    pub max_width: f64,
    /// m/s
    pub min_speed: f64,
    /// m/s
    pub max_speed: f64,
    /// N
    pub min_force: f64,
    /// N
    pub max_force: f64,
    /// Width resolution, m.
    pub width_resolution: f64,
    /// Fingertip advance along the approach axis from open to closed, m.
    pub fingertip_advance: f64,
}

impl GripperLimits {
    /// Robotiq 2F-85 (vendor datasheet): stroke 0–85 mm, 20–150 mm/s, 20–235 N,
    /// 0.4 mm resolution, fingertips advance 13.9 mm between open and closed.
    pub const fn robotiq_2f85() -> Self {
        Self {
            min_width: 0.0,
            max_width: 0.085,
            min_speed: 0.02,
            max_speed: 0.15,
            min_force: 20.0,
            max_force: 235.0,
            width_resolution: 0.0004,
            fingertip_advance: 0.0139,
        }
    }

    /// Refuses a command outside the declared limits. Drivers never clamp silently.
    pub fn check(&self, width: f64, speed: f64, force: f64) -> Result<(), DeviceError> {
        DeviceError::check_range("gripper width", width, self.min_width, self.max_width)?;
        DeviceError::check_range("gripper speed", speed, self.min_speed, self.max_speed)?;
        DeviceError::check_range("gripper force", force, self.min_force, self.max_force)
    }

    /// Clamps `(width, speed, force)` into the limits, for callers that choose to.
    pub fn clamp(&self, width: f64, speed: f64, force: f64) -> (f64, f64, f64) {
        (
            width.clamp(self.min_width, self.max_width),
            speed.clamp(self.min_speed, self.max_speed),
            force.clamp(self.min_force, self.max_force),
        )
    }
}

/// A parallel gripper.
///
/// A move that stops on an object finishes `Done`; [`GripperState::object`] says why it stopped.
pub trait Gripper: Send {
    fn limits(&self) -> GripperLimits;
    /// Moves the fingers to `width_m` at `speed_m_s`, gripping with at most `force_n`.
    fn move_to(
        &mut self,
        width_m: f64,
        speed_m_s: f64,
        force_n: f64,
    ) -> Result<CommandId, DeviceError>;
    /// Stops the fingers where they are. The running command becomes `Cancelled`.
    fn stop(&mut self) -> Result<(), DeviceError>;
    fn status(&self, id: CommandId) -> CommandStatus;
    fn state(&self) -> Result<GripperState, DeviceError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gobj_round_trips() {
        for v in 0..=3u8 {
            assert_eq!(
                ObjectDetection::from_robotiq_gobj(v)
                    .unwrap()
                    .to_robotiq_gobj(),
                v
            );
        }
        assert!(matches!(
            ObjectDetection::from_robotiq_gobj(4),
            Err(DeviceError::Protocol(_))
        ));
    }

    #[test]
    fn detection_from_motion() {
        use ObjectDetection::*;
        assert_eq!(ObjectDetection::from_motion(true, false, false), Moving);
        assert_eq!(
            ObjectDetection::from_motion(true, true, true),
            AtTargetNoObject
        );
        assert_eq!(
            ObjectDetection::from_motion(true, true, false),
            ContactWhileClosing
        );
        assert_eq!(
            ObjectDetection::from_motion(false, true, false),
            ContactWhileOpening
        );
        assert!(ContactWhileClosing.is_contact() && !AtTargetNoObject.is_contact());
    }

    #[test]
    fn gflt_mapping() {
        assert_eq!(GripperFault::from_robotiq_gflt(0), None);
        assert_eq!(
            GripperFault::from_robotiq_gflt(0x0E),
            Some(GripperFault::Overcurrent)
        );
        assert_eq!(
            GripperFault::from_robotiq_gflt(0x0F),
            Some(GripperFault::Internal(0x0F))
        );
    }

    #[test]
    fn limits_of_the_2f85() {
        let l = GripperLimits::robotiq_2f85();
        assert!(l.check(0.04, 0.05, 40.0).is_ok());
        assert!(l.check(0.09, 0.05, 40.0).is_err());
        assert!(l.check(0.04, 0.01, 40.0).is_err());
        assert!(l.check(0.04, 0.05, 300.0).is_err());
        assert_eq!(l.clamp(0.1, 0.01, 300.0), (0.085, 0.02, 235.0));
    }
}
