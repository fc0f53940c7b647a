//! The paper's Fig. 3 as a hand-written SVG: the normalised reachability of each arm and their
//! intersection, seen from above (the largest value over the region's height), at one `d`.

use crate::objective::TwoArms;
use nalgebra::{Point3, Vector3};
use std::fmt::Write as _;

/// A viridis-like ramp (5 stops) for `t` in [0, 1].
fn colour(t: f64) -> String {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |x: f64, y: f64| (x + f * (y - x)).round() as u8;
    format!(
        "#{:02x}{:02x}{:02x}",
        mix(a.0, b.0),
        mix(a.1, b.1),
        mix(a.2, b.2)
    )
}

/// Three panels (arm A, arm B, the intersection `min(r_A, r_B)`) over the world's x–y plane, on
/// a lattice of B's grid spacing. `names` label the arms.
pub fn reachability_svg(arms: &TwoArms<'_>, d: f64, names: [&str; 2], title: &str) -> String {
    let (base_a, base_b) = arms.bases(d);
    let (a, b) = (arms.a, arms.b);
    let h = b.spacing.x.min(a.spacing.x);
    // The world box holding both reach discs.
    let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
    for (f, base) in [(a, &base_a), (b, &base_b)] {
        let c = base * Point3::from(f.shoulder);
        for s in [-1.0, 1.0] {
            let p = c.coords + s * Vector3::new(f.reach, f.reach, 0.0);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
    }
    let nx = (((hi.x - lo.x) / h).ceil() as usize).max(1);
    let ny = (((hi.y - lo.y) / h).ceil() as usize).max(1);
    // World heights: both grids' z samples.
    let mut heights: Vec<f64> = Vec::new();
    for (f, base) in [(a, &base_a), (b, &base_b)] {
        for k in 0..f.dims[2] {
            heights.push(base.translation.z + f.origin.z + k as f64 * f.spacing.z);
        }
    }
    let mut maps = [vec![0.0; nx * ny], vec![0.0; nx * ny], vec![0.0; nx * ny]];
    let (ia, ib) = (base_a.inverse(), base_b.inverse());
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (lo.x + (i as f64 + 0.5) * h, lo.y + (j as f64 + 0.5) * h);
            let cell = j * nx + i;
            for &z in &heights {
                let p = Point3::new(x, y, z);
                let ra = a.sample(&(ia * p).coords).0;
                let rb = b.sample(&(ib * p).coords).0;
                maps[0][cell] = f64::max(maps[0][cell], ra);
                maps[1][cell] = f64::max(maps[1][cell], rb);
                maps[2][cell] = f64::max(maps[2][cell], ra.min(rb));
            }
        }
    }

    // Layout: world y to the left (as seen from behind the arms, x up the page).
    let scale = 240.0 / (hi.x - lo.x).max(hi.y - lo.y);
    let (pw, ph) = ((hi.y - lo.y) * scale, (hi.x - lo.x) * scale);
    let (margin, gap, top) = (50.0, 30.0, 50.0);
    let width = 2.0 * margin + 3.0 * pw + 2.0 * gap + 60.0;
    let height = top + ph + 60.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{margin}" y="20" font-size="13">{}</text>"#,
        escape(title)
    );
    let labels = [
        format!("{} arm", names[0]),
        format!("{} arm", names[1]),
        "intersection".to_string(),
    ];
    for (panel, map) in maps.iter().enumerate() {
        let x0 = margin + panel as f64 * (pw + gap);
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
            x0,
            top - 8.0,
            escape(&labels[panel])
        );
        let cw = h * scale;
        for j in 0..ny {
            for i in 0..nx {
                let v = map[j * nx + i];
                if v <= 0.0 {
                    continue;
                }
                // Page x grows with −world y, page y with −world x.
                let px = x0 + (hi.y - (lo.y + (j + 1) as f64 * h)) * scale;
                let py = top + (hi.x - (lo.x + (i + 1) as f64 * h)) * scale;
                let _ = writeln!(
                    s,
                    r#"<rect x="{px:.2}" y="{py:.2}" width="{:.2}" height="{:.2}" fill="{}"/>"#,
                    cw + 0.3,
                    cw + 0.3,
                    colour(v)
                );
            }
        }
        let _ = writeln!(
            s,
            r#"<rect x="{x0:.1}" y="{top:.1}" width="{pw:.1}" height="{ph:.1}" fill="none" stroke="black" stroke-width="0.8"/>"#
        );
        for base in [&base_a, &base_b] {
            let (bx, by) = (base.translation.x, base.translation.y);
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="4" fill="white" stroke="black"/>"#,
                x0 + (hi.y - by) * scale,
                top + (hi.x - bx) * scale
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}">y: {:.2} … {:.2} m (right to left), x: {:.2} … {:.2} m (up)</text>"#,
            x0,
            top + ph + 16.0,
            lo.y,
            hi.y,
            lo.x,
            hi.x
        );
    }
    // Colour bar.
    let bx = margin + 3.0 * pw + 2.0 * gap + 15.0;
    for k in 0..50 {
        let t = 1.0 - k as f64 / 49.0;
        let _ = writeln!(
            s,
            r#"<rect x="{bx:.1}" y="{:.2}" width="12" height="{:.2}" fill="{}"/>"#,
            top + k as f64 * ph / 50.0,
            ph / 50.0 + 0.3,
            colour(t)
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}">1</text><text x="{:.1}" y="{:.1}">0</text>"#,
        bx + 16.0,
        top + 8.0,
        bx + 16.0,
        top + ph
    );
    let _ = writeln!(
        s,
        r#"<text x="{margin}" y="{:.1}">Normalised reachability (fraction of the orientation set reached within the limits), the largest over the region's height; circles: the bases, d = {d:.3} m.</text>"#,
        top + ph + 34.0
    );
    s.push_str("</svg>\n");
    s
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
