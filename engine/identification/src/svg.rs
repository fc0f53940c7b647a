//! The paper's Fig. 4: the six joint trajectories over one period, as a self-contained SVG
//! (no plotting crate; the same hand-written style as `bt-observe`'s timeline).

use crate::excitation::FourierTrajectory;
use arm_kinematics::DOF;
use std::fmt::Write as _;

/// One colour per joint (colour-blind safe, Okabe–Ito).
const COLOURS: [&str; DOF] = [
    "#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9",
];

const WIDTH: f64 = 720.0;
const HEIGHT: f64 = 420.0;
const LEFT: f64 = 60.0;
const RIGHT: f64 = 110.0;
const TOP: f64 = 30.0;
const BOTTOM: f64 = 50.0;
/// Points per joint curve.
const POINTS: usize = 400;

/// Joint positions (rad) against time over one period, one curve per joint, with a legend.
pub fn joint_trajectories_svg(tr: &FourierTrajectory, title: &str) -> String {
    let period = tr.period();
    let samples: Vec<_> = (0..=POINTS)
        .map(|i| {
            let t = period * i as f64 / POINTS as f64;
            (t, tr.sample(t).q)
        })
        .collect();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, q) in &samples {
        lo = lo.min(q.min());
        hi = hi.max(q.max());
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (-1.0, 1.0);
    }
    let (lo, hi, step) = nice_range(lo, hi);
    let plot_w = WIDTH - LEFT - RIGHT;
    let plot_h = HEIGHT - TOP - BOTTOM;
    let x = |t: f64| LEFT + plot_w * t / period;
    let y = |v: f64| TOP + plot_h * (hi - v) / (hi - lo);

    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="18" text-anchor="middle" font-size="14">{}</text>"#,
        LEFT + plot_w / 2.0,
        xml(title)
    );
    // Grid and axes.
    let mut v = lo;
    while v <= hi + step * 1e-9 {
        let yy = y(v);
        let _ = writeln!(
            s,
            r##"<line x1="{LEFT}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            LEFT + plot_w,
            LEFT - 6.0,
            yy + 4.0,
            tick(v, step)
        );
        v += step;
    }
    let seconds = period.ceil().max(1.0) as usize;
    let every = (seconds / 10).max(1);
    for k in (0..=seconds).step_by(every) {
        let t = k as f64;
        if t > period + 1e-9 {
            break;
        }
        let xx = x(t);
        let _ = writeln!(
            s,
            r##"<line x1="{xx:.1}" y1="{TOP}" x2="{xx:.1}" y2="{:.1}" stroke="#eee"/><text x="{xx:.1}" y="{:.1}" text-anchor="middle">{k}</text>"##,
            TOP + plot_h,
            TOP + plot_h + 16.0
        );
    }
    let _ = writeln!(
        s,
        r#"<rect x="{LEFT}" y="{TOP}" width="{plot_w:.1}" height="{plot_h:.1}" fill="none" stroke="black"/>"#
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">time (s)</text>"#,
        LEFT + plot_w / 2.0,
        HEIGHT - 12.0
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate(16 {:.1}) rotate(-90)" text-anchor="middle">joint position (rad)</text>"#,
        TOP + plot_h / 2.0
    );
    // Curves and legend.
    for j in 0..DOF {
        let mut d = String::new();
        for (i, (t, q)) in samples.iter().enumerate() {
            let _ = write!(
                d,
                "{}{:.2},{:.2}",
                if i == 0 { "M" } else { " L" },
                x(*t),
                y(q[j])
            );
        }
        let _ = writeln!(
            s,
            r#"<path d="{d}" fill="none" stroke="{}" stroke-width="1.6"><title>joint {}</title></path>"#,
            COLOURS[j],
            j + 1
        );
        let ly = TOP + 10.0 + 20.0 * j as f64;
        let lx = WIDTH - RIGHT + 14.0;
        let _ = writeln!(
            s,
            r#"<line x1="{lx:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{}" stroke-width="2.5"/><text x="{:.1}" y="{:.1}">joint {}</text>"#,
            lx + 22.0,
            COLOURS[j],
            lx + 28.0,
            ly + 4.0,
            j + 1
        );
    }
    s.push_str("</svg>\n");
    s
}

/// A range covering `[lo, hi]` with round ticks, and the tick step.
fn nice_range(lo: f64, hi: f64) -> (f64, f64, f64) {
    let span = (hi - lo).max(1e-3);
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    ((lo / step).floor() * step, (hi / step).ceil() * step, step)
}

fn tick(v: f64, step: f64) -> String {
    // As many decimals as the step needs (0.25 needs two).
    let decimals = (0..6)
        .find(|&d| {
            let scaled = step * 10f64.powi(d);
            (scaled - scaled.round()).abs() < 1e-6
        })
        .unwrap_or(6) as usize;
    format!("{v:.decimals$}")
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use arm_kinematics::JointVector;

    #[test]
    fn the_figure_has_six_curves_a_legend_and_escaped_text() {
        let mut tr =
            FourierTrajectory::constant(0.1, 5, &JointVector::new(0.0, 0.3, 1.4, 0.0, 1.2, 0.0))
                .unwrap();
        let mut x = tr.to_parameters();
        for (i, v) in x.iter_mut().enumerate() {
            if i % 11 != 10 {
                *v = 0.05 * (i % 7) as f64 - 0.15;
            }
        }
        tr = tr.with_parameters(&x).unwrap();
        tr.make_rest_to_rest();
        let svg = joint_trajectories_svg(&tr, "left <arm> & co");
        assert!(svg.starts_with("<svg ") && svg.ends_with("</svg>\n"));
        assert_eq!(svg.matches("<path ").count(), 6);
        for j in 1..=6 {
            assert!(svg.contains(&format!(">joint {j}</text>")));
        }
        assert!(svg.contains("left &lt;arm&gt; &amp; co"));
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        // Ten seconds on the time axis.
        assert!(svg.contains(">10</text>"));
    }

    #[test]
    fn ticks_are_round() {
        assert_eq!(nice_range(-0.93, 1.87), (-1.0, 2.0, 0.5));
        assert_eq!(tick(1.5, 0.5), "1.5");
        assert_eq!(tick(-0.25, 0.25), "-0.25");
        assert_eq!(tick(2.0, 1.0), "2");
    }
}
