//! `--events FILE.jsonl`: one JSON object per event. The format is stable; see docs/events.md.

use crate::truth::Truth;
use bt_core::{Event, EventKind, EventMask, EventSink};
use serde::Serialize;
use std::io::Write;
use std::time::Duration;

pub struct JsonlSink<W: Write> {
    out: W,
    /// The first write error, reported at the end of the run rather than per event.
    pub error: Option<std::io::Error>,
}

impl<W: Write> JsonlSink<W> {
    pub fn new(out: W) -> Self {
        Self { out, error: None }
    }

    /// The last line of a simulated run: the simulator's ground truth at its end (`tick` and
    /// `time` of the last tick). `status` is the simulator's verdict on the task.
    pub fn write_truth(&mut self, tick: u64, time: Duration, truth: &Truth) {
        if self.error.is_some() {
            return;
        }
        let line = TruthLine {
            tick,
            time: time.as_secs_f64(),
            node: "",
            event: "truth",
            status: if truth.succeeded() {
                "success"
            } else {
                "failure"
            },
            truth,
        };
        let text = serde_json::to_string(&line).unwrap_or_default();
        if let Err(err) = writeln!(self.out, "{text}") {
            self.error = Some(err);
        }
    }

    pub fn finish(mut self) -> std::io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()
    }
}

/// One line of the events file. Field order is part of the stable format (docs/events.md).
#[derive(Serialize)]
struct Line<'a> {
    tick: u64,
    time: f64,
    node: &'a str,
    event: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    status: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    from: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    level: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    message: Option<&'a str>,
}

/// The ground-truth line: the common fields, then [`Truth`]'s.
#[derive(Serialize)]
struct TruthLine<'a> {
    tick: u64,
    time: f64,
    node: &'static str,
    event: &'static str,
    status: &'static str,
    #[serde(flatten)]
    truth: &'a Truth,
}

/// The JSON text of one event.
pub fn event_line(e: &Event<'_>) -> String {
    let mut l = Line {
        tick: e.tick,
        time: e.time.as_secs_f64(),
        node: e.path,
        event: "enter",
        status: None,
        from: None,
        level: None,
        message: None,
    };
    match e.kind {
        EventKind::Enter => {}
        EventKind::Tick(s) => {
            l.event = "tick";
            l.status = Some(s.as_str());
        }
        EventKind::Status { from, to } => {
            l.event = "status";
            l.status = Some(to.as_str());
            l.from = Some(from.as_str());
        }
        EventKind::Halt => {
            l.event = "halt";
            l.status = Some("idle");
        }
        EventKind::Log { level, message } => {
            l.event = "log";
            l.level = Some(level.as_str());
            l.message = Some(message);
        }
    }
    serde_json::to_string(&l).unwrap_or_default()
}

impl<W: Write> EventSink for JsonlSink<W> {
    fn on_event(&mut self, e: &Event<'_>) {
        if self.error.is_some() {
            return;
        }
        let line = event_line(e);
        if let Err(err) = writeln!(self.out, "{line}") {
            self.error = Some(err);
        }
    }

    /// Every event, `enter` included: a porter can then tell a node that was entered but
    /// decided by its guard (an `enter`, then its status) from one that was ticked.
    fn mask(&self) -> EventMask {
        EventMask::ALL
    }
}
