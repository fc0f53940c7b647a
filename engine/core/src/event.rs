//! The event stream: every tick, status change and halt, with the clock time and the node's path.
//!
//! Loggers (terminal, JSON lines, Chrome trace, timeline) are consumers of this stream.

use crate::status::Status;
use crate::tree::NodeId;
use std::time::Duration;

/// Severity of a log or error event emitted by a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    Debug,
    Info,
    Warn,
    Error,
}

impl Level {
    pub fn as_str(self) -> &'static str {
        match self {
            Level::Debug => "debug",
            Level::Info => "info",
            Level::Warn => "warn",
            Level::Error => "error",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind<'a> {
    /// The node is about to be ticked.
    Enter,
    /// The node's tick returned this status.
    Tick(Status),
    /// The node's stored status changed (including resets to Idle).
    Status { from: Status, to: Status },
    /// A running node was halted.
    Halt,
    /// A node reported something: a leaf's log line, or an error (a failed read, a panic).
    Log { level: Level, message: &'a str },
}

/// One event. `tick` counts root ticks from 1; `time` is the injected clock's reading.
#[derive(Debug, Clone, Copy)]
pub struct Event<'a> {
    pub tick: u64,
    pub time: Duration,
    pub node: NodeId,
    pub path: &'a str,
    pub kind: EventKind<'a>,
}

/// Which events a sink wants; the engine skips the others without building them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventMask {
    pub enter: bool,
    pub tick: bool,
    pub status: bool,
    pub halt: bool,
    pub log: bool,
}

impl EventMask {
    /// Whether this mask selects events of `kind`.
    pub fn selects(&self, kind: &EventKind<'_>) -> bool {
        match kind {
            EventKind::Enter => self.enter,
            EventKind::Tick(_) => self.tick,
            EventKind::Status { .. } => self.status,
            EventKind::Halt => self.halt,
            EventKind::Log { .. } => self.log,
        }
    }

    pub const ALL: EventMask = EventMask {
        enter: true,
        tick: true,
        status: true,
        halt: true,
        log: true,
    };
    pub const NONE: EventMask = EventMask {
        enter: false,
        tick: false,
        status: false,
        halt: false,
        log: false,
    };
}

/// A consumer of events. Called synchronously, in order, from inside the tick.
pub trait EventSink {
    fn on_event(&mut self, event: &Event<'_>);

    fn mask(&self) -> EventMask {
        EventMask::ALL
    }
}

/// Drops every event.
#[derive(Debug, Default, Clone, Copy)]
pub struct NullSink;

impl EventSink for NullSink {
    fn on_event(&mut self, _: &Event<'_>) {}
    fn mask(&self) -> EventMask {
        EventMask::NONE
    }
}

/// An owned copy of an event, for tests and buffering.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedEvent {
    pub tick: u64,
    pub time: Duration,
    pub node: NodeId,
    pub path: String,
    pub kind: RecordedKind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum RecordedKind {
    Enter,
    Tick(Status),
    Status { from: Status, to: Status },
    Halt,
    Log { level: Level, message: String },
}

/// Records every event it is given (except `Enter`, unless asked).
#[derive(Debug, Default, Clone)]
pub struct Recorder {
    pub events: Vec<RecordedEvent>,
    pub with_enter: bool,
}

impl EventSink for Recorder {
    fn on_event(&mut self, e: &Event<'_>) {
        let kind = match e.kind {
            EventKind::Enter => RecordedKind::Enter,
            EventKind::Tick(s) => RecordedKind::Tick(s),
            EventKind::Status { from, to } => RecordedKind::Status { from, to },
            EventKind::Halt => RecordedKind::Halt,
            EventKind::Log { level, message } => RecordedKind::Log {
                level,
                message: message.to_string(),
            },
        };
        self.events.push(RecordedEvent {
            tick: e.tick,
            time: e.time,
            node: e.node,
            path: e.path.to_string(),
            kind,
        });
    }

    fn mask(&self) -> EventMask {
        EventMask {
            enter: self.with_enter,
            ..EventMask::ALL
        }
    }
}

/// Sends every event to each sink in turn.
pub struct Fanout<'s>(pub Vec<&'s mut dyn EventSink>);

impl EventSink for Fanout<'_> {
    fn on_event(&mut self, e: &Event<'_>) {
        for s in &mut self.0 {
            s.on_event(e);
        }
    }

    fn mask(&self) -> EventMask {
        self.0.iter().fold(EventMask::NONE, |m, s| {
            let o = s.mask();
            EventMask {
                enter: m.enter || o.enter,
                tick: m.tick || o.tick,
                status: m.status || o.status,
                halt: m.halt || o.halt,
                log: m.log || o.log,
            }
        })
    }
}
