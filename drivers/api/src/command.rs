//! Non-blocking command handles.

use crate::error::DeviceError;

/// Handle of a command issued to one device. Ids are unique per device, not across devices.
///
/// Copy and tiny, so a leaf can keep it between ticks and poll it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CommandId(pub u64);

/// Progress of a command, polled through the device's `status(id)`.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandStatus {
    /// Accepted, not started (queued behind the controller).
    Pending,
    /// Executing.
    Running,
    /// Finished. For a gripper this includes stopping on an object: read the state to know which.
    Done,
    /// Stopped by a device error.
    Failed(DeviceError),
    /// Superseded by a newer command or by `stop()`.
    Cancelled,
}

impl CommandStatus {
    /// True once the command will make no further progress.
    pub fn is_finished(&self) -> bool {
        !matches!(self, CommandStatus::Pending | CommandStatus::Running)
    }

    /// True for `Done` only.
    pub fn is_done(&self) -> bool {
        matches!(self, CommandStatus::Done)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finished_states() {
        assert!(!CommandStatus::Pending.is_finished());
        assert!(!CommandStatus::Running.is_finished());
        assert!(CommandStatus::Done.is_finished() && CommandStatus::Done.is_done());
        assert!(CommandStatus::Cancelled.is_finished());
        let failed = CommandStatus::Failed(DeviceError::NotConnected);
        assert!(failed.is_finished() && !failed.is_done());
    }
}
