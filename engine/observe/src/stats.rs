//! Run statistics for the summary: per node, CPU (wall) time spent in its ticks, and how long it
//! ran on the injected clock.

use bt_core::{Event, EventKind, EventMask, EventSink, NodeCategory, Status, Tree};
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Default)]
pub struct NodeStats {
    pub ticks: u64,
    /// Wall time inside the node's ticks, children included.
    pub tick_wall: Duration,
    /// Injected-clock time from the start of each run to its end, summed over runs.
    pub run_time: Duration,
    pub runs: u64,
    run_start: Option<Duration>,
    enter_wall: Option<Instant>,
}

/// A leaf's path, a duration, and a count (runs or ticks).
pub type Ranked = (String, Duration, u64);

pub struct StatsSink {
    pub nodes: Vec<NodeStats>,
    pub errors: Vec<(String, String)>,
}

impl StatsSink {
    pub fn new(tree: &Tree) -> Self {
        Self {
            nodes: vec![NodeStats::default(); tree.len()],
            errors: Vec::new(),
        }
    }

    fn end_run(&mut self, i: usize, t: Duration) {
        let n = &mut self.nodes[i];
        if let Some(t0) = n.run_start.take() {
            n.run_time += t.saturating_sub(t0);
            n.runs += 1;
        }
    }

    /// The `k` leaves that ran longest on the clock, and the `k` with the most wall time per tick.
    pub fn slowest(&self, tree: &Tree, k: usize) -> (Vec<Ranked>, Vec<Ranked>) {
        let leaves = || {
            tree.nodes()
                .filter(|(_, i)| {
                    matches!(i.category, NodeCategory::Action | NodeCategory::Condition)
                })
                .map(|(id, i)| (i.path.clone(), &self.nodes[id.index()]))
        };
        let mut by_run: Vec<_> = leaves()
            .filter(|(_, s)| s.run_time > Duration::ZERO)
            .map(|(p, s)| (p, s.run_time, s.runs))
            .collect();
        by_run.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        by_run.truncate(k);
        let mut by_cpu: Vec<_> = leaves()
            .filter(|(_, s)| s.ticks > 0)
            .map(|(p, s)| (p, s.tick_wall / s.ticks.max(1) as u32, s.ticks))
            .collect();
        by_cpu.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        by_cpu.truncate(k);
        (by_run, by_cpu)
    }
}

impl EventSink for StatsSink {
    fn on_event(&mut self, e: &Event<'_>) {
        let i = e.node.index();
        match e.kind {
            EventKind::Enter => {
                let n = &mut self.nodes[i];
                n.enter_wall = Some(Instant::now());
                if n.run_start.is_none() {
                    n.run_start = Some(e.time);
                }
            }
            EventKind::Tick(s) => {
                let n = &mut self.nodes[i];
                n.ticks += 1;
                if let Some(w) = n.enter_wall.take() {
                    n.tick_wall += w.elapsed();
                }
                if s != Status::Running {
                    self.end_run(i, e.time);
                }
            }
            EventKind::Halt => self.end_run(i, e.time),
            EventKind::Log {
                level: bt_core::Level::Error,
                message,
            } => {
                self.errors.push((e.path.to_string(), message.to_string()));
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
