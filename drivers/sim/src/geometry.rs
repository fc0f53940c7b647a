//! Contact geometry: sphere probes against the table, the stick (a box with rounded-edge blind
//! holes) and the free pin. glam (parry's math) lives here and in `world`; nothing public.

use crate::config::{PinConfig, StickConfig, TableConfig};
use parry3d_f64::math::{Pose as GPose, Vector as V3};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{Cuboid, Cylinder};

/// One contact of a probe sphere with an obstacle, in the obstacle's local frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LocalContact {
    /// Unit normal from the obstacle towards the probe centre.
    pub normal: V3,
    /// Penetration depth (> 0 in contact), m.
    pub depth: f64,
    /// Contact point on the obstacle surface.
    pub point: V3,
}

/// Sphere probe against a parry shape by point projection (what parry's ball–convex contact
/// does). `c` in the shape's frame.
fn sphere_vs_shape(shape: &dyn PointQuery, c: V3, rho: f64, out: &mut Vec<LocalContact>) {
    let proj = shape.project_local_point(c, false);
    let d = c - proj.point;
    let len = d.length();
    if len < 1e-15 {
        return;
    }
    let (dist, n) = if proj.is_inside {
        (-len, -d / len)
    } else {
        (len, d / len)
    };
    if dist < rho {
        out.push(LocalContact {
            normal: n,
            depth: rho - dist,
            point: proj.point,
        });
    }
}

/// The table: a parry cuboid whose top face is at `top_z`.
#[derive(Debug, Clone)]
pub(crate) struct TableGeom {
    pub cuboid: Cuboid,
    /// Pose of the cuboid centre in the world.
    pub pose: GPose,
    pub top_z: f64,
}

impl TableGeom {
    pub fn new(c: &TableConfig) -> Self {
        let thickness = 0.05;
        let [x0, x1, y0, y1] = c.extent;
        Self {
            cuboid: Cuboid::new(V3::new((x1 - x0) / 2.0, (y1 - y0) / 2.0, thickness / 2.0)),
            pose: GPose::translation((x0 + x1) / 2.0, (y0 + y1) / 2.0, c.top_z - thickness / 2.0),
            top_z: c.top_z,
        }
    }

    /// Sphere at world point `c`.
    pub fn query(&self, c: V3, rho: f64, out: &mut Vec<LocalContact>) {
        if c.z - self.top_z > rho {
            return;
        }
        let local = self.pose.inverse_transform_point(c);
        let h = self.cuboid.half_extents;
        if local.x.abs() > h.x + rho || local.y.abs() > h.y + rho {
            return;
        }
        let n0 = out.len();
        sphere_vs_shape(&self.cuboid, local, rho, out);
        for lc in &mut out[n0..] {
            lc.point = self.pose.transform_point(lc.point);
        }
    }
}

/// The stick: a box (parry cuboid, frame at its centre, holes in the +z face) minus blind
/// cylindrical holes with a rounded mouth. parry has no CSG, so a probe whose centre lies in a
/// hole's column (closer to its axis than hole radius + edge radius) is tested against the hole
/// (mouth round as a torus, wall as the inside of a cylinder, flat bottom) instead of the box.
#[derive(Debug, Clone)]
pub(crate) struct StickGeom {
    pub cuboid: Cuboid,
    pub holes: Vec<(f64, f64)>,
    pub hole_radius: f64,
    pub depth: f64,
    pub edge: f64,
}

impl StickGeom {
    pub fn new(c: &StickConfig) -> Self {
        Self {
            cuboid: Cuboid::new(V3::new(c.size[0], c.size[1], c.size[2]) / 2.0),
            holes: c.holes.iter().map(|h| (h.x, h.y)).collect(),
            hole_radius: c.hole_diameter / 2.0,
            depth: c.hole_depth,
            edge: c.hole_edge_radius,
        }
    }

    pub fn top(&self) -> f64 {
        self.cuboid.half_extents.z
    }

    /// Sphere centred at `c` (stick frame), radius `rho`.
    pub fn query(&self, c: V3, rho: f64, out: &mut Vec<LocalContact>) {
        let h = self.cuboid.half_extents;
        if c.x.abs() > h.x + rho || c.y.abs() > h.y + rho || c.z.abs() > h.z + rho {
            return;
        }
        let top = h.z;
        let mut best: Option<(f64, f64, f64)> = None;
        for &(hx, hy) in &self.holes {
            let (dx, dy) = (c.x - hx, c.y - hy);
            let s2 = dx * dx + dy * dy;
            if best.is_none_or(|(b, _, _)| s2 < b) {
                best = Some((s2, dx, dy));
            }
        }
        if let Some((s2, dx, dy)) = best {
            let s = s2.sqrt();
            let b = self.hole_radius + self.edge;
            if s < b && c.z > top - self.depth - rho {
                let radial = if s > 1e-12 {
                    V3::new(dx / s, dy / s, 0.0)
                } else {
                    V3::X
                };
                let axis = V3::new(c.x - dx, c.y - dy, 0.0);
                let zc = top - self.edge;
                if c.z > zc {
                    // The mouth's round: a torus of minor radius `edge` around the circle at
                    // radius `b`, height `zc`.
                    let (ds, dz) = (s - b, c.z - zc);
                    let len = (ds * ds + dz * dz).sqrt();
                    let dist = len - self.edge;
                    if dist < rho && len > 1e-15 {
                        let n = (radial * ds + V3::Z * dz) / len;
                        let centre = axis + radial * b + V3::Z * zc;
                        out.push(LocalContact {
                            normal: n,
                            depth: rho - dist,
                            point: centre + n * self.edge,
                        });
                    }
                } else {
                    let dist = self.hole_radius - s;
                    if dist < rho {
                        out.push(LocalContact {
                            normal: -radial,
                            depth: rho - dist,
                            point: axis + radial * self.hole_radius + V3::Z * c.z,
                        });
                    }
                    let zb = top - self.depth;
                    let dist = c.z - zb;
                    if dist < rho {
                        out.push(LocalContact {
                            normal: V3::Z,
                            depth: rho - dist,
                            point: V3::new(c.x, c.y, zb),
                        });
                    }
                }
                return;
            }
        }
        sphere_vs_shape(&self.cuboid, c, rho, out);
    }
}

/// The free pin as an obstacle (for fingertip probes): a parry cylinder.
#[derive(Debug, Clone)]
pub(crate) struct PinGeom {
    pub cylinder: Cylinder,
    pub radius: f64,
    pub length: f64,
    pub edge: f64,
}

impl PinGeom {
    pub fn new(c: &PinConfig) -> Self {
        Self {
            cylinder: Cylinder::new(c.length / 2.0, c.radius),
            radius: c.radius,
            length: c.length,
            edge: c.edge_radius,
        }
    }

    /// Pin frame (z along the axis, origin at one end) → parry's cylinder frame (y along the
    /// axis, origin at the centre).
    pub fn to_parry(&self, p: V3) -> V3 {
        V3::new(p.x, p.z - self.length / 2.0, -p.y)
    }

    pub fn parry_to_pin(&self, p: V3) -> V3 {
        V3::new(p.x, -p.z, p.y + self.length / 2.0)
    }

    fn parry_dir_to_pin(&self, n: V3) -> V3 {
        V3::new(n.x, -n.z, n.y)
    }

    /// Sphere centred at `c` (pin frame).
    pub fn query(&self, c: V3, rho: f64, out: &mut Vec<LocalContact>) {
        let q = self.to_parry(c);
        let r = self.radius + rho;
        if q.y.abs() > self.length / 2.0 + rho || q.x * q.x + q.z * q.z > r * r {
            return;
        }
        let n0 = out.len();
        sphere_vs_shape(&self.cylinder, q, rho, out);
        for lc in &mut out[n0..] {
            lc.normal = self.parry_dir_to_pin(lc.normal);
            lc.point = self.parry_to_pin(lc.point);
        }
    }

    /// The pin's contact probes (pin frame): a ring of `ring` spheres of radius `edge` at each
    /// end's rounded edge, and axis spheres of the pin's radius along the middle for its side.
    pub fn probes(&self, ring: usize) -> Vec<(V3, f64)> {
        let mut v = Vec::new();
        let (e, r, l) = (self.edge.max(1e-4), self.radius, self.length);
        let rc = r - e;
        for end in [e, l - e] {
            for k in 0..ring {
                let a = std::f64::consts::TAU * k as f64 / ring as f64;
                v.push((V3::new(rc * a.cos(), rc * a.sin(), end), e));
            }
        }
        // Axis spheres: their lowest points stay 1 mm clear of the end faces, so the end rings
        // alone carry face contacts; they carry the side contacts (hole wall, stick sides).
        let z0 = r + e + 0.001;
        let z1 = l - z0;
        let n = (((z1 - z0) / 0.0025).ceil() as usize).max(1);
        for k in 0..=n {
            v.push((V3::new(0.0, 0.0, z0 + (z1 - z0) * k as f64 / n as f64), r));
        }
        v
    }
}

/// Fingertip advance along the approach axis relative to closed, as a function of the width:
/// a C¹ piecewise quadratic through (0, 0), its peak (`peak_width`, `peak`) and
/// (85 mm, −(13.9 mm − ... )) so that open − closed = −13.9 mm, as the 2F-85's four-bar.
pub(crate) fn fingertip_advance(width: f64, peak_width: f64, peak: f64, open_drop: f64) -> f64 {
    let w = width.clamp(0.0, 0.085);
    if w <= peak_width {
        let beta = peak / (peak_width * peak_width);
        peak - beta * (peak_width - w).powi(2)
    } else {
        let alpha = (peak + open_drop) / (0.085 - peak_width).powi(2);
        peak - alpha * (w - peak_width).powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SimConfig;

    #[test]
    fn advance_curve_matches_the_2f85() {
        let f = |w| fingertip_advance(w, 0.025, 0.0002, 0.0139);
        assert!(f(0.0).abs() < 1e-12);
        assert!((f(0.085) + 0.0139).abs() < 1e-12);
        assert!((f(0.025) - 0.0002).abs() < 1e-12);
        assert!(f(0.02) < f(0.025) && f(0.03) < f(0.025));
    }

    #[test]
    fn stick_top_hole_mouth_wall_and_bottom() {
        let s = StickGeom::new(&SimConfig::paper().stick);
        let top = s.top();
        let mut out = Vec::new();
        // On the flat top, far from holes.
        s.query(V3::new(0.02, 0.0, top + 0.0003), 0.0004, &mut out);
        assert_eq!(out.len(), 1);
        assert!((out[0].depth - 0.0001).abs() < 1e-12 && out[0].normal.z > 0.999);
        // Over a hole centre: nothing.
        out.clear();
        s.query(V3::new(0.0, 0.0, top + 0.0003), 0.0004, &mut out);
        assert!(out.is_empty());
        // Inside the hole near the wall.
        out.clear();
        s.query(V3::new(0.0038, 0.0, top - 0.005), 0.0004, &mut out);
        assert_eq!(out.len(), 1);
        assert!(out[0].normal.x < -0.999 && (out[0].depth - 0.00015).abs() < 1e-9);
        // On the mouth round: the normal leans towards the axis.
        out.clear();
        s.query(V3::new(0.0040, 0.0, top + 0.0002), 0.0004, &mut out);
        assert_eq!(out.len(), 1);
        assert!(out[0].normal.x < -0.1 && out[0].normal.z > 0.5);
        // Bottom.
        out.clear();
        s.query(V3::new(0.0, 0.0, top - 0.015 + 0.0003), 0.0004, &mut out);
        assert_eq!(out.len(), 1);
        assert!(out[0].normal.z > 0.999);
    }

    #[test]
    fn pin_cylinder_frames_round_trip() {
        let p = PinGeom::new(&SimConfig::paper().pin);
        let v = V3::new(0.001, 0.002, 0.003);
        assert!((p.parry_to_pin(p.to_parry(v)) - v).length() < 1e-15);
        let mut out = Vec::new();
        // A sphere touching the side of the pin at +x.
        p.query(V3::new(0.0055, 0.0, 0.015), 0.002, &mut out);
        assert_eq!(out.len(), 1);
        assert!(out[0].normal.x > 0.999 && (out[0].depth - 0.0005).abs() < 1e-9);
    }
}
