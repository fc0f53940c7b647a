//! A run's recordings: the `--events` file and the `--monitor` feed. Both are JSON lines in the
//! format of `docs/events.md`, written by the same `JsonlSink`: the `tree` line first, the
//! engine's events as they happen, and, between ticks, `sample` lines (each arm's force and tool
//! position) and a `blackboard` line when an entry changed, at `--sample-rate`.

use bt_core::{Event, EventMask, EventSink, Tree};
use bt_observe::jsonl::{ArmSample, BlackboardEntry, JsonlSink, blackboard_entries};
use bt_observe::truth::Truth;
use std::cell::RefCell;
use std::io::Write;
use std::rc::Rc;
use std::time::Duration;

type Sink = JsonlSink<Box<dyn Write>>;

/// What the monitor's feed carries of the engine's events: status changes, halts and logs. A
/// leaf's `enter` and `tick` on every tick are most of an events file and draw nothing new.
pub const MONITOR_EVENTS: EventMask = EventMask {
    enter: false,
    tick: false,
    ..EventMask::ALL
};

/// The recordings of one run, shared between the event fan-out and the between-tick hook.
#[derive(Default)]
pub struct Recordings {
    sinks: Vec<Rc<RefCell<Sink>>>,
    /// Sample every this long of run time (None: never).
    period: Option<Duration>,
    next_sample: Duration,
    last_blackboard: Option<Vec<BlackboardEntry>>,
}

impl Recordings {
    /// `sample_rate` in Hz of the run's clock; 0 records no samples and no blackboard.
    pub fn new(sample_rate: f64) -> Self {
        Recordings {
            period: (sample_rate > 0.0).then(|| Duration::from_secs_f64(1.0 / sample_rate)),
            ..Recordings::default()
        }
    }

    /// Adds a recording; it starts with the `tree` line.
    pub fn add(&mut self, out: Box<dyn Write>, mask: EventMask, tree: &Tree) {
        let mut sink = JsonlSink::with_mask(out, mask);
        sink.write_tree(tree);
        self.sinks.push(Rc::new(RefCell::new(sink)));
    }

    /// One event sink per recording, for the run's fan-out.
    pub fn event_sinks(&self) -> Vec<SharedSink> {
        self.sinks.iter().cloned().map(SharedSink).collect()
    }

    /// Between ticks: the arms' signals and the blackboard, when a sample is due. `last` forces
    /// one (the end of the run).
    pub fn observe(
        &mut self,
        tree: &Tree,
        cell: &bt_host::SharedCell,
        ticks: u64,
        now: Duration,
        last: bool,
    ) {
        let Some(period) = self.period else { return };
        if self.sinks.is_empty() || (now < self.next_sample && !last) {
            return;
        }
        while self.next_sample <= now {
            self.next_sample += period;
        }
        let signals: Vec<(String, bt_host::ArmSignals)> = {
            let mut c = bt_host::lock_cell(cell);
            c.roles()
                .into_iter()
                .filter_map(|role| c.signals(&role).ok().map(|s| (role, s)))
                .collect()
        };
        // Only a change is news.
        let entries = blackboard_entries(tree);
        let changed = self.last_blackboard.as_ref() != Some(&entries);
        for sink in &self.sinks {
            let mut sink = sink.borrow_mut();
            for (role, s) in &signals {
                sink.write_sample(
                    ticks,
                    now,
                    &ArmSample {
                        arm: role,
                        force: [s.force.x, s.force.y, s.force.z],
                        position: [s.position.x, s.position.y, s.position.z],
                        in_contact: s.in_contact,
                        force_control: s.force_control,
                    },
                );
            }
            if changed {
                sink.write_blackboard(ticks, now, &entries);
            }
        }
        if changed {
            self.last_blackboard = Some(entries);
        }
    }

    /// The end: the ground truth on a simulated cell, then each recording is flushed. The first
    /// write error of any recording is returned.
    pub fn finish(
        &mut self,
        ticks: u64,
        now: Duration,
        truth: Option<&Truth>,
    ) -> std::io::Result<()> {
        let mut first_error = None;
        for sink in &self.sinks {
            let mut sink = sink.borrow_mut();
            if let Some(t) = truth {
                sink.write_truth(ticks, now, t);
            }
            if let Err(e) = sink.flush() {
                first_error.get_or_insert(e);
            }
        }
        first_error.map_or(Ok(()), Err)
    }
}

/// A recording as an event sink in the run's fan-out.
pub struct SharedSink(Rc<RefCell<Sink>>);

impl EventSink for SharedSink {
    fn on_event(&mut self, e: &Event<'_>) {
        self.0.borrow_mut().on_event(e);
    }

    fn mask(&self) -> EventMask {
        self.0.borrow().mask()
    }
}
