//! The distance `d` between two arm bases, and the objective it is chosen by.
//!
//! The paper maximises "a linear combination between the union and the intersection
//! workspace". Read literally that is degenerate: for any integrand, `max(qA, qB) + min(qA, qB)
//! = qA + qB`, so `∫max + ∫min` does not depend on `d`, and any `α·∫max + β·∫min` is monotone in
//! the overlap: it is maximised at `d = 0` or at `d = ∞`. We keep a linear combination, but of
//! two terms measured differently:
//!
//! `J(d) = λ·Ŝ(d) + (1 − λ)·Û(d)`, with
//! - `Ŝ = ∫ sqrt(w*_A · w*_B) dV / sqrt(∫w*_A dV · ∫w*_B dV)`: the intersection, by its quality,
//!   the geometric mean of the two arms' `w* = w/P` (0 where either cannot reach), normalised by
//!   its Cauchy–Schwarz bound (1 only for identical fields that coincide);
//! - `Û = ∫ max(r_A, r_B) dV / (∫r_A dV + ∫r_B dV)`: the union, by its volume, each point counted
//!   by the better arm's normalised reachability (1 when the workspaces are disjoint, ½ when two
//!   identical ones coincide).
//!
//! No identity ties the two (one integrates quality, the other reachability). The weight is
//! the one that makes `J` indifferent between the two degenerate placements, the workspaces
//! coinciding (`d = 0`) and disjoint (`d → ∞`): `λ·Ŝ(0) + (1 − λ)·Û(0) = 1 − λ`, so
//! `λ = (1 − Û(0)) / (Ŝ(0) + 1 − Û(0))` (1/3 for two identical arms). Neither end is then
//! favoured by construction; an interior `d` wins when overlapping the workspaces' good cores
//! gains more shared quality than it costs union volume.

use crate::field::ArmField;
use arm_kinematics::Pose;
use nalgebra::{Point3, Translation3, Vector3};

/// Integration points per grid cell along x and y.
const SUBSAMPLE: usize = 3;

/// The integrals at one `d` (m³, except the normalised ones).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms {
    pub d: f64,
    /// `∫ sqrt(w*_A w*_B) dV`.
    pub shared_quality: f64,
    /// `∫ max(r_A, r_B) dV`.
    pub union_reachability: f64,
    /// `∫ min(r_A, r_B) dV`: the intersection's volume, counted by reachability.
    pub intersection_reachability: f64,
    /// `∫ min(w*_A, w*_B) dV` and `∫ max(w*_A, w*_B) dV`: the literal reading's two terms.
    pub min_quality: f64,
    pub max_quality: f64,
    /// `Ŝ`, `Û`, the weight `λ` and `J`.
    pub shared_normalised: f64,
    pub union_normalised: f64,
    pub weight: f64,
    pub objective: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlacementError {
    #[error("arm `{0}`'s base is tilted: the analysis needs bases with a vertical z axis")]
    TiltedBase(&'static str),
    #[error("the two bases coincide: no line to move them along")]
    CoincidentBases,
    #[error("the d range [{lo}, {hi}] m is empty, negative or not finite")]
    BadRange { lo: f64, hi: f64 },
}

/// Two arms' fields and where their bases stand. `d` moves the bases apart along the line
/// through them, about their midpoint, keeping each base's orientation and height.
#[derive(Debug)]
pub struct TwoArms<'a> {
    pub a: &'a ArmField,
    pub b: &'a ArmField,
    rot_a: nalgebra::UnitQuaternion<f64>,
    rot_b: nalgebra::UnitQuaternion<f64>,
    mid: Vector3<f64>,
    /// Unit vector from B's base to A's (horizontal).
    line: Vector3<f64>,
    height_a: f64,
    height_b: f64,
    totals: (f64, f64, f64, f64),
    /// `λ`, from the terms at `d = 0`.
    weight: f64,
}

impl<'a> TwoArms<'a> {
    /// `base_a` and `base_b` in the world; only their orientations, heights and the direction
    /// between them are kept.
    pub fn new(
        a: &'a ArmField,
        base_a: &Pose,
        b: &'a ArmField,
        base_b: &Pose,
    ) -> Result<Self, PlacementError> {
        for (name, base) in [("a", base_a), ("b", base_b)] {
            if (base.rotation * Vector3::z()).z < 1.0 - 1e-9 {
                return Err(PlacementError::TiltedBase(name));
            }
        }
        let mut line = base_a.translation.vector - base_b.translation.vector;
        line.z = 0.0;
        if line.norm() < 1e-9 {
            return Err(PlacementError::CoincidentBases);
        }
        let totals = |f: &ArmField| {
            let v = f.cell_volume();
            let q: f64 = f.values.iter().map(|n| n.quality).sum();
            let r: f64 = f.values.iter().map(|n| n.reachability).sum();
            (q * v, r * v)
        };
        let (qa, ra) = totals(a);
        let (qb, rb) = totals(b);
        let mut arms = Self {
            a,
            b,
            rot_a: base_a.rotation,
            rot_b: base_b.rotation,
            mid: 0.5 * (base_a.translation.vector + base_b.translation.vector),
            line: line.normalize(),
            height_a: base_a.translation.z,
            height_b: base_b.translation.z,
            totals: (qa, qb, ra, rb),
            weight: 0.0,
        };
        let (shared0, union0) = arms.normalised_terms(0.0);
        let excess = (1.0 - union0).max(0.0);
        arms.weight = if shared0 + excess > 0.0 {
            excess / (shared0 + excess)
        } else {
            0.5
        };
        Ok(arms)
    }

    /// `λ`.
    pub fn weight(&self) -> f64 {
        self.weight
    }

    fn normalised_terms(&self, d: f64) -> (f64, f64) {
        let t = self.terms(d);
        (t.shared_normalised, t.union_normalised)
    }

    /// The two bases at distance `d` (horizontal), A first.
    pub fn bases(&self, d: f64) -> (Pose, Pose) {
        let at = |s: f64, h: f64, rot| {
            let mut p = self.mid + s * 0.5 * d * self.line;
            p.z = h;
            Pose::from_parts(Translation3::from(p), rot)
        };
        (
            at(1.0, self.height_a, self.rot_a),
            at(-1.0, self.height_b, self.rot_b),
        )
    }

    /// The horizontal distance beyond which the two grids cannot overlap.
    pub fn separation(&self) -> f64 {
        let extent = |f: &ArmField| f.reach + f.shoulder.xy().norm();
        extent(self.a) + extent(self.b)
    }

    /// The integrals at `d`, over B's sample lattice extended to cover A's grid: B's values
    /// exactly, A's interpolated, so `J` changes smoothly with `d`.
    pub fn terms(&self, d: f64) -> Terms {
        let (base_a, base_b) = self.bases(d);
        let a_from_b = base_a.inverse() * base_b;
        let b_from_a = a_from_b.inverse();
        let (b, a) = (self.b, self.a);
        // A's grid box in B's frame, as lattice indices of B.
        let (mut lo, mut hi) = ([0i64; 2], [b.dims[0] as i64 - 1, b.dims[1] as i64 - 1]);
        for corner in 0..4 {
            let ext = |ax: usize| {
                let up = (corner >> ax) & 1 == 1;
                let n = a.dims[ax] as f64;
                a.origin[ax]
                    + if up {
                        (n - 0.5) * a.spacing[ax]
                    } else {
                        -0.5 * a.spacing[ax]
                    }
            };
            let p = b_from_a * Point3::new(ext(0), ext(1), a.origin.z);
            for ax in 0..2 {
                let f = (p[ax] - b.origin[ax]) / b.spacing[ax];
                lo[ax] = lo[ax].min(f.floor() as i64);
                hi[ax] = hi[ax].max(f.ceil() as i64);
            }
        }
        // Sub-sampled by SUBSAMPLE in x and y, both fields interpolated: on B's nodes alone, J
        // oscillated with a period of one cell as A's samples moved between its nodes.
        let m = SUBSAMPLE as i64;
        let (mut shared, mut union, mut inter, mut qmin, mut qmax) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 0..b.dims[2] {
            for j in (lo[1] * m)..=(hi[1] * m) {
                for i in (lo[0] * m)..=(hi[0] * m) {
                    let p = b.origin
                        + Vector3::new(
                            i as f64 / m as f64 * b.spacing.x,
                            j as f64 / m as f64 * b.spacing.y,
                            k as f64 * b.spacing.z,
                        );
                    let (rb, qb) = b.sample(&p);
                    let (ra, qa) = a.sample(&(a_from_b * Point3::from(p)).coords);
                    shared += (qa * qb).max(0.0).sqrt();
                    union += ra.max(rb);
                    inter += ra.min(rb);
                    qmin += qa.min(qb);
                    qmax += qa.max(qb);
                }
            }
        }
        let v = b.cell_volume() / (SUBSAMPLE * SUBSAMPLE) as f64;
        let (qa, qb, ra, rb) = self.totals;
        let shared_normalised = if qa > 0.0 && qb > 0.0 {
            shared * v / (qa * qb).sqrt()
        } else {
            0.0
        };
        let union_normalised = if ra + rb > 0.0 {
            union * v / (ra + rb)
        } else {
            0.0
        };
        Terms {
            d,
            shared_quality: shared * v,
            union_reachability: union * v,
            intersection_reachability: inter * v,
            min_quality: qmin * v,
            max_quality: qmax * v,
            shared_normalised,
            union_normalised,
            weight: self.weight,
            objective: self.weight * shared_normalised + (1.0 - self.weight) * union_normalised,
        }
    }

    /// Maximises `J` over `[lo, hi]`: a scan at `scan` points, then golden-section search on
    /// the best point's neighbours to `tolerance` (m).
    pub fn optimise(
        &self,
        lo: f64,
        hi: f64,
        scan: usize,
        tolerance: f64,
    ) -> Result<Optimum, PlacementError> {
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
            return Err(PlacementError::BadRange { lo, hi });
        }
        let scan = scan.max(3);
        let step = (hi - lo) / (scan - 1) as f64;
        let curve: Vec<Terms> = (0..scan)
            .map(|i| self.terms(lo + i as f64 * step))
            .collect();
        let best = (0..scan)
            .max_by(|&x, &y| curve[x].objective.total_cmp(&curve[y].objective))
            .unwrap_or(0);
        let (mut a, mut b) = (
            (curve[best].d - step).max(lo),
            (curve[best].d + step).min(hi),
        );
        let ratio = (5f64.sqrt() - 1.0) / 2.0;
        let mut c = b - ratio * (b - a);
        let mut e = a + ratio * (b - a);
        let (mut fc, mut fe) = (self.terms(c).objective, self.terms(e).objective);
        let mut evaluations = scan + 2;
        while b - a > tolerance && evaluations < scan + 200 {
            if fc >= fe {
                b = e;
                e = c;
                fe = fc;
                c = b - ratio * (b - a);
                fc = self.terms(c).objective;
            } else {
                a = c;
                c = e;
                fc = fe;
                e = a + ratio * (b - a);
                fe = self.terms(e).objective;
            }
            evaluations += 1;
        }
        let at = self.terms(0.5 * (a + b));
        Ok(Optimum {
            at,
            curve,
            range: (lo, hi),
            evaluations,
            interior: best > 0 && best + 1 < scan,
        })
    }
}

/// The result of [`TwoArms::optimise`].
#[derive(Clone, Debug)]
pub struct Optimum {
    /// The terms at the optimal `d`.
    pub at: Terms,
    /// The scan.
    pub curve: Vec<Terms>,
    pub range: (f64, f64),
    pub evaluations: usize,
    /// Whether the scan's best point was inside the range (not at an end).
    pub interior: bool,
}
