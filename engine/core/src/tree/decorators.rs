//! Decorators: the plain ones (Inverter, ForceSuccess, ForceFailure, SubTree), Repeat,
//! RetryUntilSuccessful, Timeout, Delay, RunOnce (BT.CPP's `decorators/`).

use super::{Exec, NodeId, NodeState};
use crate::event::Level;
use crate::ports::PortBinding;
use crate::status::Status;
use crate::value::Value;
use std::time::Duration;

impl Exec<'_> {
    /// A plain decorator: tick the child, map its status, reset it once it finished.
    pub(super) fn decorate(&mut self, id: NodeId, map: fn(Status) -> Status) -> Status {
        let c = self.child(id, 0);
        let st = self.tick(c);
        if st.is_completed() {
            self.reset(c);
        }
        map(st)
    }

    /// KeepRunningUntilFailure: a success restarts the child and returns Running.
    pub(super) fn keep_running(&mut self, id: NodeId) -> Status {
        let c = self.child(id, 0);
        let st = self.tick(c);
        if st.is_completed() {
            self.reset(c);
        }
        if st == Status::Success {
            Status::Running
        } else {
            st
        }
    }

    pub(super) fn repeat(&mut self, id: NodeId) -> Status {
        let NodeState::Repeat { mut count } = self.nodes[id.index()].state else {
            unreachable!("repeat state")
        };
        let cycles = match self.int_port(id, 0) {
            Ok(c) => c,
            Err(e) => return self.fail_halting(id, &e),
        };
        let c = self.child(id, 0);
        let mut do_loop = count < cycles || cycles == -1;
        while do_loop {
            let prev = self.nodes[c.index()].status;
            match self.tick(c) {
                Status::Success => {
                    count += 1;
                    do_loop = count < cycles || cycles == -1;
                    self.reset(c);
                    // Yield after a synchronous success, so each cycle is one tick.
                    if prev == Status::Idle && do_loop {
                        self.nodes[id.index()].state = NodeState::Repeat { count };
                        return Status::Running;
                    }
                }
                Status::Failure => {
                    self.reset(c);
                    self.nodes[id.index()].state = NodeState::Repeat { count: 0 };
                    return Status::Failure;
                }
                Status::Running => {
                    self.nodes[id.index()].state = NodeState::Repeat { count };
                    return Status::Running;
                }
                Status::Skipped => {
                    self.nodes[id.index()].state = NodeState::Repeat { count };
                    return Status::Skipped;
                }
                Status::Idle => unreachable!("tick never returns idle"),
            }
        }
        self.nodes[id.index()].state = NodeState::Repeat { count: 0 };
        Status::Success
    }

    pub(super) fn retry(&mut self, id: NodeId) -> Status {
        let NodeState::Retry { mut count } = self.nodes[id.index()].state else {
            unreachable!("retry state")
        };
        let mut attempts = match self.int_port(id, 0) {
            Ok(c) => c,
            Err(e) => return self.fail_halting(id, &e),
        };
        let c = self.child(id, 0);
        let mut do_loop = count < attempts || attempts == -1;
        while do_loop {
            let prev = self.nodes[c.index()].status;
            match self.tick(c) {
                Status::Success => {
                    self.reset(c);
                    self.nodes[id.index()].state = NodeState::Retry { count: 0 };
                    return Status::Success;
                }
                Status::Failure => {
                    count += 1;
                    // Re-read, in case a child changed it (as BT.CPP does).
                    attempts = self.int_port(id, 0).unwrap_or(attempts);
                    do_loop = count < attempts || attempts == -1;
                    self.reset(c);
                    // A child that failed synchronously yields; one that failed after running
                    // is re-ticked in this same tick (BT.CPP 4.10, verified).
                    if prev == Status::Idle && do_loop {
                        self.nodes[id.index()].state = NodeState::Retry { count };
                        return Status::Running;
                    }
                }
                Status::Running => {
                    self.nodes[id.index()].state = NodeState::Retry { count };
                    return Status::Running;
                }
                Status::Skipped => {
                    self.reset(c);
                    self.nodes[id.index()].state = NodeState::Retry { count };
                    return Status::Skipped;
                }
                Status::Idle => unreachable!("tick never returns idle"),
            }
        }
        self.nodes[id.index()].state = NodeState::Retry { count: 0 };
        Status::Failure
    }

    pub(super) fn timeout(&mut self, id: NodeId) -> Status {
        let NodeState::Timeout { started } = self.nodes[id.index()].state else {
            unreachable!("timeout state")
        };
        let msec = match self.int_port(id, 0) {
            Ok(m) => m.max(0) as u64,
            Err(e) => return self.fail_halting(id, &e),
        };
        let c = self.child(id, 0);
        if let Some(t0) = started
            && self.now.saturating_sub(t0) >= Duration::from_millis(msec)
        {
            self.halt_child(c);
            self.nodes[id.index()].state = NodeState::Timeout { started: None };
            self.log(id, Level::Warn, "timed out; the child was halted");
            return Status::Failure;
        }
        let st = self.tick(c);
        if st == Status::Running {
            self.nodes[id.index()].state = NodeState::Timeout {
                started: Some(started.unwrap_or(self.now)),
            };
        } else {
            if st.is_completed() {
                self.reset(c);
            }
            self.nodes[id.index()].state = NodeState::Timeout { started: None };
        }
        st
    }

    pub(super) fn delay(&mut self, id: NodeId) -> Status {
        let NodeState::Delay { started } = self.nodes[id.index()].state else {
            unreachable!("delay state")
        };
        let msec = match self.int_port(id, 0) {
            Ok(m) => m.max(0) as u64,
            Err(e) => return self.fail_halting(id, &e),
        };
        let t0 = started.unwrap_or(self.now);
        if self.now.saturating_sub(t0) < Duration::from_millis(msec) {
            self.nodes[id.index()].state = NodeState::Delay { started: Some(t0) };
            return Status::Running;
        }
        let c = self.child(id, 0);
        let st = self.tick(c);
        if st == Status::Running {
            self.nodes[id.index()].state = NodeState::Delay { started: Some(t0) };
        } else {
            if st.is_completed() {
                self.reset(c);
            }
            self.nodes[id.index()].state = NodeState::Delay { started: None };
        }
        st
    }

    pub(super) fn run_once(&mut self, id: NodeId) -> Status {
        let NodeState::RunOnce { done } = self.nodes[id.index()].state else {
            unreachable!("run_once state")
        };
        if let Some(st) = done {
            return match self.bool_port(id, 0) {
                Ok(true) => Status::Skipped,
                Ok(false) => st,
                Err(e) => self.fail(id, &e),
            };
        }
        let c = self.child(id, 0);
        let st = self.tick(c);
        if st.is_completed() {
            self.reset(c);
            self.nodes[id.index()].state = NodeState::RunOnce { done: Some(st) };
        }
        st
    }

    /// Precondition (BT.CPP `script_precondition.h`): the condition is evaluated only while
    /// the child is not running; false returns `else` without ticking the child.
    pub(super) fn precondition(&mut self, id: NodeId) -> Status {
        let NodeState::Precondition { cond, running } = &self.nodes[id.index()].state else {
            unreachable!("precondition state")
        };
        if !*running {
            match cond.evaluate(self.bb) {
                Ok(true) => {}
                Ok(false) => {
                    return match self
                        .read_port(id, 1)
                        .map(|v| v.as_str().and_then(parse_else))
                    {
                        Ok(Some(st)) => st,
                        Ok(None) => self.fail(
                            id,
                            "port `else` must be success, failure, skipped or running",
                        ),
                        Err(e) => self.fail(id, &e),
                    };
                }
                Err(e) => return self.fail(id, &format!("`if`: {e}")),
            }
        }
        let c = self.child(id, 0);
        let st = self.tick(c);
        if st.is_completed() {
            self.reset(c);
        }
        if let NodeState::Precondition { running, .. } = &mut self.nodes[id.index()].state {
            *running = st == Status::Running;
        }
        st
    }
}

impl Exec<'_> {
    /// LoopInt/Bool/Double/String (BT.CPP `decorators/loop_node.h`): while the child is not
    /// running, pop one element into `value` (none left: `if_empty`), then tick the child;
    /// Running after each element, Failure when the child fails.
    pub(super) fn loop_queue(&mut self, id: NodeId) -> Status {
        let NodeState::Loop {
            mut next,
            mut running,
        } = self.nodes[id.index()].state
        else {
            unreachable!("loop state")
        };
        if self.nodes[id.index()].status != Status::Running {
            // A new run: a literal queue starts again from its first element.
            next = 0;
            running = false;
        }
        if !running {
            let popped = match *self.binding(id, 0) {
                PortBinding::Literal(Value::List(ref items)) => {
                    let v = items.get(next as usize).cloned();
                    next += u32::from(v.is_some());
                    v
                }
                // A blackboard queue is consumed: the entry keeps the rest (as BT.CPP pops
                // its shared deque). This allocates the shorter list.
                PortBinding::Entry(slot) => match self.bb.get(slot) {
                    Some(Value::List(items)) if !items.is_empty() => {
                        let (first, rest) = (items[0].clone(), Value::List(items[1..].into()));
                        if let Err(e) = self.bb.write(slot, rest) {
                            return self.fail(id, &e.to_string());
                        }
                        Some(first)
                    }
                    _ => None,
                },
                _ => None,
            };
            self.nodes[id.index()].state = NodeState::Loop { next, running };
            let Some(v) = popped else {
                return match self
                    .read_port(id, 2)
                    .map(|v| v.as_str().and_then(parse_else))
                {
                    Ok(Some(st)) if st != Status::Running => st,
                    Ok(_) => self.fail(id, "port `if_empty` must be success, failure or skipped"),
                    Err(e) => self.fail(id, &e),
                };
            };
            if let PortBinding::Entry(out) = *self.binding(id, 1)
                && let Err(e) = self.bb.write(out, v)
            {
                return self.fail(id, &e.to_string());
            }
        }
        let c = self.child(id, 0);
        let st = self.tick(c);
        if st.is_completed() {
            self.reset(c);
        }
        self.nodes[id.index()].state = NodeState::Loop {
            next,
            running: st == Status::Running,
        };
        if st == Status::Failure {
            Status::Failure
        } else {
            Status::Running
        }
    }
}

impl Exec<'_> {
    /// SkipUnlessUpdated and WaitValueUpdate (BT.CPP `decorators/updated_decorator.cpp`): a
    /// running child goes on; otherwise the child is ticked only if the entry was written since
    /// the last look, else `if_not` (Skipped or Running).
    pub(super) fn entry_updated(&mut self, id: NodeId) -> Status {
        let NodeState::EntryUpdated {
            mut seen,
            running,
            if_not,
        } = self.nodes[id.index()].state
        else {
            unreachable!("entry_updated state")
        };
        if !running {
            let PortBinding::Entry(slot) = *self.binding(id, 0) else {
                return self.fail(id, "port `entry` is not a {key}");
            };
            let prev = seen;
            seen = self.bb.sequence_id(slot);
            self.nodes[id.index()].state = NodeState::EntryUpdated {
                seen,
                running,
                if_not,
            };
            if prev == seen || self.bb.get(slot).is_none() {
                return if_not;
            }
        }
        let c = self.child(id, 0);
        let st = self.tick(c);
        if st.is_completed() {
            self.reset(c);
        }
        self.nodes[id.index()].state = NodeState::EntryUpdated {
            seen,
            running: st == Status::Running,
            if_not,
        };
        st
    }
}

/// A Precondition's `else` status, any case (BT.CPP writes `FAILURE`); not Idle.
pub(crate) fn parse_else(text: &str) -> Option<Status> {
    [
        Status::Success,
        Status::Failure,
        Status::Skipped,
        Status::Running,
    ]
    .into_iter()
    .find(|s| s.as_str().eq_ignore_ascii_case(text.trim()))
}
