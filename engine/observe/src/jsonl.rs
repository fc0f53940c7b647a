//! `--events FILE.jsonl`: one JSON object per event. The format is stable; see docs/events.md.

use crate::truth::Truth;
use bt_core::{Event, EventKind, EventMask, EventSink, Tree};
use serde::Serialize;
use std::io::Write;
use std::time::Duration;

pub struct JsonlSink<W: Write> {
    out: W,
    mask: EventMask,
    /// The first write error, reported at the end of the run rather than per event.
    pub error: Option<std::io::Error>,
}

impl<W: Write> JsonlSink<W> {
    /// Every event, `enter` included: a porter can then tell a node that was entered but
    /// decided by its guard (an `enter`, then its status) from one that was ticked.
    pub fn new(out: W) -> Self {
        Self::with_mask(out, EventMask::ALL)
    }

    /// Only the kinds of event `mask` selects (the monitor needs no `enter` or `tick` lines).
    pub fn with_mask(out: W, mask: EventMask) -> Self {
        Self {
            out,
            mask,
            error: None,
        }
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
        self.write_line(&text);
    }

    /// The first line of a recording: the tree's nodes, so that a replay can draw it.
    pub fn write_tree(&mut self, tree: &Tree) {
        self.write_line(&tree_line(tree));
    }

    /// One arm's signals at `time` (a `sample` line).
    pub fn write_sample(&mut self, tick: u64, time: Duration, sample: &ArmSample<'_>) {
        self.write_line(&sample_line(tick, time, sample));
    }

    /// The blackboard's entries at `time` (a `blackboard` line), from [`blackboard_entries`].
    pub fn write_blackboard(&mut self, tick: u64, time: Duration, entries: &[BlackboardEntry]) {
        self.write_line(&blackboard_line(tick, time, entries));
    }

    fn write_line(&mut self, line: &str) {
        if self.error.is_some() {
            return;
        }
        if let Err(err) = writeln!(self.out, "{line}") {
            self.error = Some(err);
        }
    }

    pub fn finish(mut self) -> std::io::Result<()> {
        self.flush()
    }

    /// Flushes, and reports the first write error so far (once).
    pub fn flush(&mut self) -> std::io::Result<()> {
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

/// One node of the `tree` line.
#[derive(Serialize)]
struct NodeRecord<'a> {
    path: &'a str,
    name: Option<&'a str>,
    kind: &'a str,
    category: &'static str,
    /// Index of the parent in `nodes`, null for the root.
    parent: Option<usize>,
    #[serde(skip_serializing_if = "<[u32]>::is_empty")]
    taxonomy: &'a [u32],
    /// `14 contact-push`: the taxonomy numbers with their names.
    #[serde(skip_serializing_if = "Option::is_none")]
    primitive: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mode: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    arm: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    description: Option<&'a str>,
}

#[derive(Serialize)]
struct TreeLine<'a> {
    tick: u64,
    time: f64,
    node: &'static str,
    event: &'static str,
    nodes: Vec<NodeRecord<'a>>,
}

/// The `tree` line: every node, parents before children, in the tree's order.
pub fn tree_line(tree: &Tree) -> String {
    let nodes = tree
        .nodes()
        .map(|(_, i)| NodeRecord {
            path: &i.path,
            name: i.name.as_deref(),
            kind: &i.kind,
            category: i.category.as_str(),
            parent: i.parent.map(|p| p.index()),
            taxonomy: &i.taxonomy,
            primitive: (!i.taxonomy.is_empty()).then(|| bt_core::taxonomy_label(&i.taxonomy)),
            mode: i.control_mode.as_deref(),
            arm: i.arm.as_deref(),
            description: i.description.as_deref(),
        })
        .collect();
    serde_json::to_string(&TreeLine {
        tick: 0,
        time: 0.0,
        node: "",
        event: "tree",
        nodes,
    })
    .unwrap_or_default()
}

/// One arm's signals, as the host's safety layer and force loop see them.
#[derive(Debug, Clone, Serialize)]
pub struct ArmSample<'a> {
    pub arm: &'a str,
    /// External force on the tool, base frame, N.
    pub force: [f64; 3],
    /// Tool position, base frame, m.
    pub position: [f64; 3],
    pub in_contact: bool,
    pub force_control: bool,
}

#[derive(Serialize)]
struct SampleLine<'a> {
    tick: u64,
    time: f64,
    node: &'static str,
    event: &'static str,
    #[serde(flatten)]
    sample: &'a ArmSample<'a>,
}

/// A `sample` line: one arm's force and tool position at `time`.
pub fn sample_line(tick: u64, time: Duration, sample: &ArmSample<'_>) -> String {
    serde_json::to_string(&SampleLine {
        tick,
        time: time.as_secs_f64(),
        node: "",
        event: "sample",
        sample,
    })
    .unwrap_or_default()
}

/// One blackboard entry: key, type, and the value as the summary prints it (None: unset).
pub type BlackboardEntry = (String, String, Option<String>);

/// Every entry of the tree's blackboard, in its order.
pub fn blackboard_entries(tree: &Tree) -> Vec<BlackboardEntry> {
    tree.blackboard()
        .entries()
        .map(|(k, ty, v)| (k.to_string(), ty.to_string(), v.map(|v| v.to_string())))
        .collect()
}

#[derive(Serialize)]
struct BlackboardLine<'a> {
    tick: u64,
    time: f64,
    node: &'static str,
    event: &'static str,
    /// `[key, type, value]`, the value null when unset.
    entries: &'a [BlackboardEntry],
}

/// A `blackboard` line: the entries at `time`.
pub fn blackboard_line(tick: u64, time: Duration, entries: &[BlackboardEntry]) -> String {
    serde_json::to_string(&BlackboardLine {
        tick,
        time: time.as_secs_f64(),
        node: "",
        event: "blackboard",
        entries,
    })
    .unwrap_or_default()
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
        // A fan-out passes every event to every sink; this one keeps only its own kinds.
        if self.error.is_some() || !self.mask.selects(&e.kind) {
            return;
        }
        let line = event_line(e);
        self.write_line(&line);
    }

    fn mask(&self) -> EventMask {
        self.mask
    }
}
