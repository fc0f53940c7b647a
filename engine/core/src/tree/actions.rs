//! The built-in leaves with state or ports: Sleep, SetBlackboard, UnsetBlackboard,
//! WasEntryUpdated and the Scripted test leaf (BT.CPP's `actions/`).

use super::{Exec, NodeId, NodeState};
use crate::ports::PortBinding;
use crate::status::Status;
use std::time::Duration;

impl Exec<'_> {
    pub(super) fn sleep(&mut self, id: NodeId) -> Status {
        let NodeState::Sleep { started } = self.nodes[id.index()].state else {
            unreachable!("sleep state")
        };
        let started = started.unwrap_or(self.now);
        let msec = match self.int_port(id, 0) {
            Ok(m) => m,
            Err(e) => return self.fail(id, &e),
        };
        if self.now.saturating_sub(started) >= Duration::from_millis(msec.max(0) as u64) {
            self.nodes[id.index()].state = NodeState::Sleep { started: None };
            Status::Success
        } else {
            self.nodes[id.index()].state = NodeState::Sleep {
                started: Some(started),
            };
            Status::Running
        }
    }

    pub(super) fn set_blackboard(&mut self, id: NodeId) -> Status {
        let value = match self.read_port(id, 1) {
            Ok(v) => v.clone(),
            Err(e) => return self.fail(id, &e),
        };
        if let PortBinding::Entry(slot) = *self.binding(id, 0)
            && let Err(e) = self.bb.write(slot, value)
        {
            return self.fail(id, &e.to_string());
        }
        Status::Success
    }

    pub(super) fn unset_blackboard(&mut self, id: NodeId) -> Status {
        if let PortBinding::Entry(slot) = *self.binding(id, 0) {
            self.bb.unset(slot);
        }
        Status::Success
    }
    /// WasEntryUpdated (BT.CPP `actions/updated_action.h`).
    pub(super) fn was_entry_updated(&mut self, id: NodeId) -> Status {
        let NodeState::WasEntryUpdated { seen } = self.nodes[id.index()].state else {
            unreachable!("was_entry_updated state")
        };
        let PortBinding::Entry(slot) = *self.binding(id, 0) else {
            return self.fail(id, "port `entry` is not a {key}");
        };
        let now = self.bb.sequence_id(slot);
        self.nodes[id.index()].state = NodeState::WasEntryUpdated { seen: now };
        // An unset entry fails, as a missing one does in BT.CPP.
        if now != seen && self.bb.get(slot).is_some() {
            Status::Success
        } else {
            Status::Failure
        }
    }

    pub(super) fn scripted(&mut self, id: NodeId) -> Status {
        let NodeState::Scripted { statuses, next } = &self.nodes[id.index()].state else {
            unreachable!("scripted state")
        };
        let i = (*next as usize).min(statuses.len() - 1);
        let st = statuses[i];
        let next = (*next + 1).min(statuses.len() as u32 - 1);
        if let NodeState::Scripted { next: n, .. } = &mut self.nodes[id.index()].state {
            *n = next;
        }
        st
    }
}
