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
                // A kind that declares no arm port (a plugin built before `names_arm`): lane `-`.
                let arm = i.arm.clone().unwrap_or_else(|| "-".into());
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
            "{:>8} {:>8}  {:<18} {:<10} {:<6} action",
            "start", "end", "primitive", "mode", "arm"
        );
        let mut runs: Vec<&PrimitiveRun> = self.runs.iter().collect();
        runs.sort_by_key(|r| (r.start, r.end));
        for r in runs {
            let mark = if r.outcome == "success" {
                String::new()
            } else {
                format!("  [{}]", r.outcome)
            };
            let _ = writeln!(
                s,
                "{:>8.2} {:>8.2}  {:<18} {:<10} {:<6} {}{mark}",
                r.start.as_secs_f64(),
                r.end.as_secs_f64(),
                bt_core::taxonomy_label(&r.taxonomy),
                r.mode,
                r.arm,
                r.action
            );
        }
        s
    }

    /// The time-line figure as SVG. Each box is labelled with its primitive's number and name
    /// (`14 contact-push`): inside the box when the label fits, else on a line under the lane,
    /// the first line where it overlaps no other label, with a leader to its box.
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
        let mut body = String::new();
        let mut y = top;
        for lane in &lanes {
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
            // Labels that do not fit their box: (centre x, half width, text, box bottom).
            let mut outside: Vec<(f64, f64, String, f64)> = Vec::new();
            for (r, row) in placed {
                let by = y + row as f64 * row_h - 4.0;
                let bh = row_h + 24.0 - 4.0;
                let x = left + r.start.as_secs_f64() * scale;
                let w = ((r.end - r.start).as_secs_f64() * scale).max(2.0);
                let compliant = matches!(r.mode.as_str(), "compliant" | "impedance");
                let (rx, fill) = if compliant {
                    (w.min(bh) / 2.5, "#cfe8d4")
                } else {
                    (0.0, "#d6e2f5")
                };
                // Halted runs (a held contact ended by its Parallel) are dashed; failures red.
                let stroke = match r.outcome {
                    "failure" => r##"#c00" stroke-width="2"##,
                    "halted" => r##"#333" stroke-dasharray="4 2"##,
                    _ => "#333",
                };
                let label = bt_core::taxonomy_label(&r.taxonomy);
                let half = label_width(&label) / 2.0;
                let inside = 2.0 * half + 6.0 <= w;
                let _ = write!(
                    body,
                    r#"<g><title>{} - {} ({:.2}-{:.2} s, {})</title><rect x="{x:.1}" y="{:.1}" width="{w:.1}" height="{:.1}" rx="{rx:.1}" fill="{fill}" stroke="{stroke}"/>"#,
                    xml(&r.path),
                    xml(&r.action),
                    r.start.as_secs_f64(),
                    r.end.as_secs_f64(),
                    r.outcome,
                    by + 12.0,
                    bh - 24.0,
                );
                if inside {
                    let _ = write!(
                        body,
                        r#"<text class="label" x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
                        x + w / 2.0,
                        by + bh / 2.0 + 4.0,
                        xml(&label)
                    );
                } else {
                    outside.push((x + w / 2.0, half, label, by + bh - 12.0));
                }
                body.push_str("</g>\n");
            }
            // Greedy by x: each outside label on the first line whose last label ends before it.
            outside.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut line_ends: Vec<f64> = Vec::new();
            let lines_top = y + lane_h + 4.0;
            for (cx, half, label, bottom) in outside {
                let line = match line_ends.iter().position(|&e| e + 6.0 <= cx - half) {
                    Some(i) => i,
                    None => {
                        line_ends.push(f64::NEG_INFINITY);
                        line_ends.len() - 1
                    }
                };
                line_ends[line] = cx + half;
                let ty = lines_top + 12.0 + line as f64 * LABEL_LINE;
                let _ = writeln!(
                    body,
                    r##"<line x1="{cx:.1}" y1="{bottom:.1}" x2="{cx:.1}" y2="{:.1}" stroke="#999"/><text class="label" x="{cx:.1}" y="{ty:.1}" text-anchor="middle">{}</text>"##,
                    ty - 10.0,
                    xml(&label)
                );
            }
            let this_h = lane_h + line_ends.len() as f64 * LABEL_LINE + 6.0;
            let _ = writeln!(
                body,
                r#"<text x="10" y="{:.1}" font-size="13">{}</text>"#,
                y + lane_h / 2.0 + 4.0,
                xml(lane)
            );
            let _ = writeln!(
                body,
                r##"<line x1="{left}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#ddd"/>"##,
                y + this_h,
                width - 20.0,
                y + this_h
            );
            y += this_h;
        }
        if lanes.is_empty() {
            y += lane_h;
        }
        // The time axis.
        let axis_y = y + 15.0;
        let step = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
            .into_iter()
            .find(|st| end / st <= 12.0)
            .unwrap_or(200.0);
        let mut t = 0.0;
        while t <= end + 1e-9 {
            let x = left + t * scale;
            let _ = writeln!(
                body,
                r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#999"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{t}</text>"##,
                axis_y - 5.0,
                axis_y,
                axis_y + 14.0
            );
            t += step;
        }
        let _ = writeln!(
            body,
            r#"<text x="{:.1}" y="{:.1}">time (s)</text>"#,
            width - 80.0,
            axis_y + 30.0
        );
        let height = axis_y + 50.0;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height:.0}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{left}" y="20" font-size="14">Primitives over time ({:.1} s): rectangles are position mode, rounded boxes compliant</text>"#,
            end
        );
        s.push_str(&body);
        s.push_str("</svg>\n");
        s
    }
}

/// Height of one line of labels under a lane, px.
const LABEL_LINE: f64 = 14.0;

/// A label's width at 12 px sans-serif, px: 7 px a character bounds the usual fonts' average.
pub(crate) fn label_width(text: &str) -> f64 {
    7.0 * text.chars().count() as f64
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
