//! The terminal view: a line per leaf that starts or finishes, and on a terminal a status line
//! with what is running now and the simulated and wall times.

use bt_core::{Event, EventKind, EventMask, EventSink, Level, NodeCategory, Status, Tree};
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

pub struct LiveView {
    is_leaf: Vec<bool>,
    running: Vec<bool>,
    /// Per node, its last finished result and the tick it came on: a condition that a reactive
    /// parent re-checks returns the same result every tick, which is not news.
    last_result: Vec<Option<(Status, u64)>>,
    /// Results like the last one on consecutive ticks, not printed yet.
    repeats: Vec<u64>,
    /// The nodes with repeats not printed yet.
    repeating: Vec<usize>,
    describe: Vec<String>,
    tty: bool,
    /// Dim the status line (not with NO_COLOR); clearing it is cursor control, done on any tty.
    colour: bool,
    quiet: bool,
    /// Every result, repeats too.
    verbose: bool,
    wall_start: Instant,
    last_draw: Option<Instant>,
    status_line_shown: bool,
    now: Duration,
}

impl LiveView {
    /// `colour`: dim the status line (the caller decides: a terminal without `NO_COLOR`).
    pub fn new(tree: &Tree, quiet: bool, verbose: bool, colour: bool) -> Self {
        let describe = tree
            .nodes()
            .map(|(_, i)| {
                let mut s = i.path.clone();
                if !i.taxonomy.is_empty() {
                    let nums: Vec<String> = i.taxonomy.iter().map(u32::to_string).collect();
                    s.push_str(&format!(" [{}]", nums.join(",")));
                }
                if let Some(d) = &i.description {
                    s.push_str(&format!(" - {d}"));
                }
                s
            })
            .collect();
        Self {
            is_leaf: tree
                .nodes()
                .map(|(_, i)| matches!(i.category, NodeCategory::Action | NodeCategory::Condition))
                .collect(),
            running: vec![false; tree.len()],
            last_result: vec![None; tree.len()],
            repeats: vec![0; tree.len()],
            repeating: Vec::new(),
            describe,
            tty: std::io::stderr().is_terminal(),
            colour,
            quiet,
            verbose,
            wall_start: Instant::now(),
            last_draw: None,
            status_line_shown: false,
            now: Duration::ZERO,
        }
    }

    fn clear_status(&mut self, err: &mut impl Write) {
        if self.status_line_shown {
            let _ = write!(err, "\r\x1b[2K");
            self.status_line_shown = false;
        }
    }

    fn line(&mut self, text: &str) {
        let mut err = std::io::stderr().lock();
        self.clear_status(&mut err);
        let _ = writeln!(err, "[{:>9.3}s] {text}", self.now.as_secs_f64());
    }

    /// Redraws the status line, at most 10 times a second of wall time.
    pub fn draw(&mut self) {
        if !self.tty || self.quiet {
            return;
        }
        if self
            .last_draw
            .is_some_and(|t| t.elapsed() < Duration::from_millis(100))
        {
            return;
        }
        self.last_draw = Some(Instant::now());
        let running: Vec<String> = self
            .running
            .iter()
            .enumerate()
            .filter(|(i, r)| **r && self.is_leaf[*i])
            .map(|(i, _)| self.describe[i].clone())
            .collect();
        let mut err = std::io::stderr().lock();
        self.clear_status(&mut err);
        let text = format!(
            "sim {:.3}s | wall {:.3}s | running: {}",
            self.now.as_secs_f64(),
            self.wall_start.elapsed().as_secs_f64(),
            if running.is_empty() {
                "-".to_string()
            } else {
                running.join(", ")
            }
        );
        let width = 160;
        let text: String = text.chars().take(width).collect();
        if self.colour {
            let _ = write!(err, "\x1b[2m{text}\x1b[0m");
        } else {
            let _ = write!(err, "{text}");
        }
        let _ = err.flush();
        self.status_line_shown = true;
    }

    /// Says how many consecutive ticks repeated node `i`'s last result, if any did.
    fn flush_repeats(&mut self, i: usize) {
        let n = std::mem::take(&mut self.repeats[i]);
        self.repeating.retain(|&k| k != i);
        if n > 0
            && let Some((s, _)) = self.last_result[i]
        {
            let d = self.describe[i].clone();
            let ticks = if n == 1 { "tick" } else { "ticks" };
            self.line(&format!(
                "{:<8} {d} (the same on the next {n} {ticks})",
                s.as_str()
            ));
        }
    }

    pub fn finish(&mut self) {
        if !self.quiet {
            for i in 0..self.repeats.len() {
                self.flush_repeats(i);
            }
        }
        let mut err = std::io::stderr().lock();
        self.clear_status(&mut err);
    }
}

impl EventSink for LiveView {
    fn on_event(&mut self, e: &Event<'_>) {
        self.now = e.time;
        let i = e.node.index();
        if i == 0 && matches!(e.kind, EventKind::Tick(_)) {
            // The root's tick ends a tree tick: a node that was not re-checked in it has ended
            // its run of repeats, and it is a good moment to redraw.
            let ended: Vec<usize> = self
                .repeating
                .iter()
                .copied()
                .filter(|&k| self.last_result[k].is_some_and(|(_, t)| t < e.tick))
                .collect();
            for k in ended {
                self.flush_repeats(k);
            }
            self.draw();
        }
        match e.kind {
            EventKind::Tick(s) => {
                let was = self.running[i];
                self.running[i] = s == Status::Running;
                if self.quiet || !self.is_leaf[i] {
                    return;
                }
                if s == Status::Running && !was {
                    self.flush_repeats(i);
                    let d = self.describe[i].clone();
                    self.line(&format!("start    {d}"));
                } else if s != Status::Running {
                    // The same result as on the previous tick: counted, said once later.
                    if !self.verbose
                        && matches!(self.last_result[i], Some((last, t)) if last == s && t + 1 == e.tick)
                    {
                        if self.repeats[i] == 0 {
                            self.repeating.push(i);
                        }
                        self.repeats[i] += 1;
                        self.last_result[i] = Some((s, e.tick));
                        return;
                    }
                    self.flush_repeats(i);
                    self.last_result[i] = Some((s, e.tick));
                    let d = self.describe[i].clone();
                    self.line(&format!("{:<8} {d}", s.as_str()));
                }
            }
            EventKind::Halt => {
                let was = self.running[i];
                self.running[i] = false;
                if was && self.is_leaf[i] && !self.quiet {
                    let d = self.describe[i].clone();
                    self.line(&format!("halted   {d}"));
                }
            }
            EventKind::Log { level, message } => {
                if self.quiet && level < Level::Error {
                    return;
                }
                self.line(&format!("{:<8} {}: {message}", level.as_str(), e.path));
            }
            _ => {}
        }
    }

    fn mask(&self) -> EventMask {
        EventMask {
            enter: false,
            status: false,
            ..EventMask::ALL
        }
    }
}
