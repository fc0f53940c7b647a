//! The run as the paper's Table II (start, end, primitive, action, arm) and its time-line figure
//! (`--timeline FILE.svg`: one lane per arm, one box per primitive; rectangles for position mode,
//! rounded boxes for compliant mode, as in the paper's taxonomy figure).

use bt_core::{Event, EventKind, EventMask, EventSink, Status, Tree};
use std::fmt::Write as _;
use std::time::Duration;

/// One run of a leaf that carries taxonomy numbers.
#[derive(Debug, Clone)]
pub struct PrimitiveRun {
    pub start: Duration,
    pub end: Duration,
    pub taxonomy: Vec<u32>,
    pub mode: String,
    pub arm: String,
    pub action: String,
    pub path: String,
    pub outcome: &'static str,
}

pub struct TimelineSink {
    tracked: Vec<bool>,
    start: Vec<Option<Duration>>,
    pub runs: Vec<PrimitiveRun>,
    info: Vec<(Vec<u32>, String, String, String, String)>,
}

impl TimelineSink {
    pub fn new(tree: &Tree) -> Self {
        let info = tree
            .nodes()
            .map(|(_, i)| {
                let arm = i
                    .ports
                    .iter()
                    .find(|(k, _)| k == "arm")
                    .map(|(_, v)| v.clone())
                    .unwrap_or_else(|| "-".into());
                let action = i
                    .description
                    .clone()
                    .or_else(|| i.name.clone())
                    .unwrap_or_else(|| i.kind.clone());
                (
                    i.taxonomy.clone(),
                    i.control_mode.clone().unwrap_or_else(|| "-".into()),
                    arm,
                    action,
                    i.path.clone(),
                )
            })
            .collect::<Vec<_>>();
        Self {
            tracked: tree
                .nodes()
                .map(|(_, i)| !i.taxonomy.is_empty() && i.children.is_empty())
                .collect(),
            start: vec![None; tree.len()],
            runs: Vec::new(),
            info,
        }
    }

    fn close(&mut self, i: usize, t: Duration, outcome: &'static str) {
        if let Some(t0) = self.start[i].take() {
            let (taxonomy, mode, arm, action, path) = self.info[i].clone();
            self.runs.push(PrimitiveRun {
                start: t0,
                end: t,
                taxonomy,
                mode,
                arm,
                action,
                path,
                outcome,
            });
        }
    }

    /// Table II's shape: start, end, primitive, mode, arm, action.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:>8} {:>8}  {:<9} {:<10} {:<6} action",
            "start", "end", "primitive", "mode", "arm"
        );
        let mut runs: Vec<&PrimitiveRun> = self.runs.iter().collect();
        runs.sort_by_key(|r| (r.start, r.end));
        for r in runs {
            let nums: Vec<String> = r.taxonomy.iter().map(u32::to_string).collect();
            let mark = if r.outcome == "success" {
                String::new()
            } else {
                format!("  [{}]", r.outcome)
            };
            let _ = writeln!(
                s,
                "{:>8.2} {:>8.2}  {:<9} {:<10} {:<6} {}{mark}",
                r.start.as_secs_f64(),
                r.end.as_secs_f64(),
                nums.join(","),
                r.mode,
                r.arm,
                r.action
            );
        }
        s
    }

    /// The time-line figure as SVG.
    pub fn svg(&self) -> String {
        let mut lanes: Vec<&str> = Vec::new();
        for r in &self.runs {
            if !lanes.contains(&r.arm.as_str()) {
                lanes.push(&r.arm);
            }
        }
        lanes.sort_by_key(|l| match *l {
            "left" => 0,
            "right" => 1,
            _ => 2,
        });
        let end = self
            .runs
            .iter()
            .map(|r| r.end.as_secs_f64())
            .fold(1.0, f64::max);
        let (left, top, lane_h, width) = (90.0, 40.0, 70.0, 1100.0);
        let scale = (width - left - 20.0) / end;
        let height = top + lane_h * lanes.len().max(1) as f64 + 50.0;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{left}" y="20" font-size="14">Primitives over time ({:.1} s): rectangles are position mode, rounded boxes compliant</text>"#,
            end
        );
        for (li, lane) in lanes.iter().enumerate() {
            let y = top + lane_h * li as f64;
            let _ = writeln!(
                s,
                r#"<text x="10" y="{:.1}" font-size="13">{}</text>"#,
                y + lane_h / 2.0 + 4.0,
                xml(lane)
            );
            let _ = writeln!(
                s,
                r##"<line x1="{left}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#ddd"/>"##,
                y + lane_h,
                width - 20.0,
                y + lane_h
            );
            // Runs that overlap on one arm (a contact held while the gripper closes) get rows.
            let mut rows: Vec<Duration> = Vec::new();
            let mut placed: Vec<(&PrimitiveRun, usize)> = Vec::new();
            let mut lane_runs: Vec<&PrimitiveRun> =
                self.runs.iter().filter(|r| r.arm == *lane).collect();
            lane_runs.sort_by_key(|r| (r.start, std::cmp::Reverse(r.end)));
            for r in lane_runs {
                let row = match rows.iter().position(|end| *end <= r.start) {
                    Some(i) => i,
                    None => {
                        rows.push(Duration::ZERO);
                        rows.len() - 1
                    }
                };
                rows[row] = r.end;
                placed.push((r, row));
            }
            let row_h = (lane_h - 16.0) / rows.len().max(1) as f64;
            for (r, row) in placed {
                let y = y + row as f64 * row_h - 4.0;
                let lane_h = row_h + 24.0 - 4.0;
                let x = left + r.start.as_secs_f64() * scale;
                let w = ((r.end - r.start).as_secs_f64() * scale).max(2.0);
                let compliant = matches!(r.mode.as_str(), "compliant" | "impedance");
                let (rx, fill) = if compliant {
                    (w.min(lane_h) / 2.5, "#cfe8d4")
                } else {
                    (0.0, "#d6e2f5")
                };
                // Halted runs (a held contact ended by its Parallel) are dashed; failures red.
                let stroke = match r.outcome {
                    "failure" => r##"#c00" stroke-width="2"##,
                    "halted" => r##"#333" stroke-dasharray="4 2"##,
                    _ => "#333",
                };
                let nums: Vec<String> = r.taxonomy.iter().map(u32::to_string).collect();
                let _ = writeln!(
                    s,
                    r#"<g><title>{} - {} ({:.2}-{:.2} s, {})</title><rect x="{x:.1}" y="{:.1}" width="{w:.1}" height="{:.1}" rx="{rx:.1}" fill="{fill}" stroke="{stroke}"/><text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text></g>"#,
                    xml(&r.path),
                    xml(&r.action),
                    r.start.as_secs_f64(),
                    r.end.as_secs_f64(),
                    r.outcome,
                    y + 12.0,
                    lane_h - 24.0,
                    x + w / 2.0,
                    y + lane_h / 2.0 + 4.0,
                    nums.join(",")
                );
            }
        }
        // The time axis.
        let axis_y = top + lane_h * lanes.len().max(1) as f64 + 15.0;
        let step = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
            .into_iter()
            .find(|st| end / st <= 12.0)
            .unwrap_or(200.0);
        let mut t = 0.0;
        while t <= end + 1e-9 {
            let x = left + t * scale;
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#999"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{t}</text>"##,
                axis_y - 5.0,
                axis_y,
                axis_y + 14.0
            );
            t += step;
        }
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}">time (s)</text>"#,
            width - 80.0,
            axis_y + 30.0
        );
        s.push_str("</svg>\n");
        s
    }
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl EventSink for TimelineSink {
    fn on_event(&mut self, e: &Event<'_>) {
        let i = e.node.index();
        if !self.tracked[i] {
            return;
        }
        match e.kind {
            EventKind::Tick(s) => {
                if self.start[i].is_none() {
                    self.start[i] = Some(e.time);
                }
                match s {
                    Status::Running => {}
                    Status::Success => self.close(i, e.time, "success"),
                    Status::Failure => self.close(i, e.time, "failure"),
                    _ => self.close(i, e.time, "skipped"),
                }
            }
            EventKind::Halt => self.close(i, e.time, "halted"),
            _ => {}
        }
    }

    fn mask(&self) -> EventMask {
        EventMask {
            enter: false,
            status: false,
            log: false,
            ..EventMask::ALL
        }
    }
}
