//! `--trace FILE.json`: Chrome trace-event JSON (opens in Perfetto), one span per node run.
//!
//! Timestamps are the injected clock's (simulated time for sim runs), so the trace shows the
//! task's timeline. Each branch of a Parallel gets its own track, so spans on a track nest.

use bt_core::{Event, EventKind, EventMask, EventSink, NodeCategory, NodeId, Status, Tree};
use serde_json::json;
use std::time::Duration;

pub struct TraceSink {
    start: Vec<Option<Duration>>,
    lane: Vec<u32>,
    names: Vec<String>,
    events: Vec<serde_json::Value>,
    last_time: Duration,
}

impl TraceSink {
    pub fn new(tree: &Tree) -> Self {
        let n = tree.len();
        let mut lane = vec![0u32; n];
        let mut next_lane = 1;
        for (id, info) in tree.nodes() {
            let parallel = matches!(info.kind.as_str(), "Parallel" | "ParallelAll");
            for (i, c) in info.children.iter().enumerate() {
                lane[c.index()] = if parallel && i > 0 {
                    next_lane += 1;
                    next_lane - 1
                } else {
                    lane[id.index()]
                };
            }
        }
        let mut events = Vec::new();
        for l in 0..next_lane {
            events.push(json!({"ph": "M", "name": "thread_name", "pid": 1, "tid": l,
                "args": {"name": if l == 0 { "tree".to_string() } else { format!("parallel branch {l}") }}}));
        }
        Self {
            start: vec![None; n],
            lane,
            names: tree
                .nodes()
                .map(|(_, i)| match (&i.name, i.category) {
                    (Some(n), _) => n.clone(),
                    (None, NodeCategory::SubTree) => {
                        i.path.rsplit('/').next().unwrap_or("").to_string()
                    }
                    (None, _) => i.kind.clone(),
                })
                .collect(),
            events,
            last_time: Duration::ZERO,
        }
    }

    fn close(&mut self, node: NodeId, path: &str, t: Duration, status: &str) {
        if let Some(t0) = self.start[node.index()].take() {
            let us = |d: Duration| d.as_secs_f64() * 1e6;
            self.events.push(json!({
                "ph": "X", "pid": 1, "tid": self.lane[node.index()],
                "name": self.names[node.index()],
                "ts": us(t0), "dur": us(t.saturating_sub(t0)),
                "args": {"path": path, "status": status},
            }));
        }
    }

    /// Adds a counter sample (a force, a position, a flag) on the trace's timeline.
    pub fn counter(&mut self, name: &str, t: Duration, values: &[(&str, f64)]) {
        let args: serde_json::Map<String, serde_json::Value> = values
            .iter()
            .map(|(k, v)| (k.to_string(), json!(v)))
            .collect();
        self.events.push(
            json!({"ph": "C", "pid": 1, "name": name, "ts": t.as_secs_f64() * 1e6, "args": args}),
        );
    }

    pub fn into_json(self) -> serde_json::Value {
        json!({"traceEvents": self.events, "displayTimeUnit": "ms"})
    }
}

impl EventSink for TraceSink {
    fn on_event(&mut self, e: &Event<'_>) {
        self.last_time = e.time;
        match e.kind {
            EventKind::Enter if self.start[e.node.index()].is_none() => {
                self.start[e.node.index()] = Some(e.time);
            }
            EventKind::Tick(s) if s != Status::Running => {
                self.close(e.node, e.path, e.time, s.as_str())
            }
            EventKind::Halt => self.close(e.node, e.path, e.time, "halted"),
            EventKind::Log { level, message } => {
                self.events.push(
                    json!({"ph": "i", "s": "t", "pid": 1, "tid": self.lane[e.node.index()],
                    "name": message, "ts": e.time.as_secs_f64() * 1e6,
                    "args": {"path": e.path, "level": level.as_str()}}),
                );
            }
            _ => {}
        }
    }

    fn mask(&self) -> EventMask {
        EventMask {
            status: false,
            ..EventMask::ALL
        }
    }
}
