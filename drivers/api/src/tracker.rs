//! Motion-capture rigid-body tracker.

use crate::error::DeviceError;
use crate::values::{Pose, Timestamp};

/// One rigid body's pose in the tracker's world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedPose {
    pub pose: Pose,
    /// False when the tracker lost the body; `pose` then repeats the last good one.
    pub valid: bool,
    pub stamp: Timestamp,
}

/// A motion-capture system (OptiTrack in the paper's cell).
pub trait PoseTracker: Send {
    /// Names of the rigid bodies the tracker knows.
    fn bodies(&self) -> Vec<String>;
    /// Latest pose of `body`. An unknown name is [`DeviceError::UnknownBody`].
    fn pose(&self, body: &str) -> Result<TrackedPose, DeviceError>;
}
