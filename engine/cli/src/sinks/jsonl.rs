//! `--events FILE.jsonl`: one JSON object per event. The format is stable; see docs/events.md.

use bt_core::{Event, EventKind, EventMask, EventSink};
use serde_json::json;
use std::io::Write;

pub struct JsonlSink<W: Write> {
    out: W,
    /// The first write error, reported at the end of the run rather than per event.
    pub error: Option<std::io::Error>,
}

impl<W: Write> JsonlSink<W> {
    pub fn new(out: W) -> Self {
        Self { out, error: None }
    }

    pub fn finish(mut self) -> std::io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()
    }
}

/// The JSON object of one event (also used by tests to check the format).
pub fn event_json(e: &Event<'_>) -> serde_json::Value {
    let mut v = json!({
        "tick": e.tick,
        "time": e.time.as_secs_f64(),
        "node": e.path,
    });
    let obj = v.as_object_mut().expect("object literal");
    match e.kind {
        EventKind::Enter => {
            obj.insert("event".into(), "enter".into());
        }
        EventKind::Tick(s) => {
            obj.insert("event".into(), "tick".into());
            obj.insert("status".into(), s.as_str().into());
        }
        EventKind::Status { from, to } => {
            obj.insert("event".into(), "status".into());
            obj.insert("status".into(), to.as_str().into());
            obj.insert("from".into(), from.as_str().into());
        }
        EventKind::Halt => {
            obj.insert("event".into(), "halt".into());
            obj.insert("status".into(), "idle".into());
        }
        EventKind::Log { level, message } => {
            obj.insert("event".into(), "log".into());
            obj.insert("level".into(), level.as_str().into());
            obj.insert("message".into(), message.into());
        }
    }
    v
}

impl<W: Write> EventSink for JsonlSink<W> {
    fn on_event(&mut self, e: &Event<'_>) {
        if self.error.is_some() || matches!(e.kind, EventKind::Enter) {
            return;
        }
        let line = event_json(e).to_string();
        if let Err(err) = writeln!(self.out, "{line}") {
            self.error = Some(err);
        }
    }

    fn mask(&self) -> EventMask {
        EventMask {
            enter: false,
            ..EventMask::ALL
        }
    }
}
