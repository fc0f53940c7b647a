//! Shared helpers for workspace tests.

use bt_core::{RecordedEvent, RecordedKind};

/// One recorded event as a line: `enter P`, `tick P running`, `status P idle->running`,
/// `halt P`, `log P warn: message`.
pub fn event_line(e: &RecordedEvent) -> String {
    let p = &e.path;
    match &e.kind {
        RecordedKind::Enter => format!("enter {p}"),
        RecordedKind::Tick(s) => format!("tick {p} {}", s.as_str()),
        RecordedKind::Status { from, to } => {
            format!("status {p} {}->{}", from.as_str(), to.as_str())
        }
        RecordedKind::Halt => format!("halt {p}"),
        RecordedKind::Log { level, message } => format!("log {p} {}: {message}", level.as_str()),
    }
}
