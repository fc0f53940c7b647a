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
//!
//! **How `d` is computed.** The two arms' grids are paired ([`TwoArms::grids`]): one spacing
//! `h`, the same world heights, an axis along the line between the bases. At `d = m·h` every
//! sample of one lattice then lies on a sample of the other, and the integrals are sums over
//! the samples themselves ([`TwoArms::lattice_terms`]), with the same quadrature as the
//! normalisations (so `Ŝ(0) = 1` and `Û(0) = ½` exactly for two identical arms). Interpolating
//! one field at the other's shifted samples, as this did first, smeared each reachability step
//! over a cell: it biased `Û`'s slope by 2–5 % and added a ripple of period `h`, which moved
//! the argmax by centimetres with the grid. `J`'s top is also flat (within 10⁻⁴ over ±2 cm),
//! below the lattice sums' own noise (a reachability step is counted by the samples it
//! covers), so its plain argmax is not a stable figure either. `d` is the maximum of `J`
//! smoothed over `±w` ([`smoothed`]): the piecewise-linear curve through the lattice values,
//! convolved with the biweight kernel `(1 − (s/w)²)²`. It is a property of `J` and `w`, not
//! of the grid, once `h` is well below `w`; `w` = [`DEFAULT_SMOOTHING`].

use crate::field::{ArmField, GridSpec};
use arm_kinematics::{ArmModel, Pose};
use nalgebra::{Translation3, Vector3};

/// The default half-width `w` of the smoothing of `J` in `d`, m.
pub const DEFAULT_SMOOTHING: f64 = 0.1;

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

impl Terms {
    /// `Σ cᵢ·tᵢ` field by field, at `d` (the terms are linear in the samples).
    fn combination(d: f64, parts: impl Iterator<Item = (f64, Terms)>) -> Terms {
        let mut t = Terms {
            d,
            shared_quality: 0.0,
            union_reachability: 0.0,
            intersection_reachability: 0.0,
            min_quality: 0.0,
            max_quality: 0.0,
            shared_normalised: 0.0,
            union_normalised: 0.0,
            weight: 0.0,
            objective: 0.0,
        };
        for (c, x) in parts {
            t.shared_quality += c * x.shared_quality;
            t.union_reachability += c * x.union_reachability;
            t.intersection_reachability += c * x.intersection_reachability;
            t.min_quality += c * x.min_quality;
            t.max_quality += c * x.max_quality;
            t.shared_normalised += c * x.shared_normalised;
            t.union_normalised += c * x.union_normalised;
            t.weight += c * x.weight;
            t.objective += c * x.objective;
        }
        t
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlacementError {
    #[error("arm `{0}`'s base is tilted: the analysis needs bases with a vertical z axis")]
    TiltedBase(&'static str),
    #[error("the two bases coincide: no line to move them along")]
    CoincidentBases,
    #[error("the d range [{lo}, {hi}] m is empty, negative or not finite")]
    BadRange { lo: f64, hi: f64 },
    #[error("the smoothing half-width {0} m is not positive and finite")]
    BadSmoothing(f64),
    #[error(
        "the two fields' grids are not paired ({0}): compute them on `TwoArms::grids`, so that moving the bases by a cell maps one lattice onto the other"
    )]
    UnpairedGrids(&'static str),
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

/// The unit horizontal vector from B's base to A's, with the bases checked upright.
fn placement_line(base_a: &Pose, base_b: &Pose) -> Result<Vector3<f64>, PlacementError> {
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
    Ok(line.normalize())
}

/// The heading (about the base's z) of a grid whose second axis points along `line` (world).
fn heading_along(base: &Pose, line: &Vector3<f64>) -> f64 {
    let y = base.rotation.inverse() * line;
    // The first axis is the second turned by −90° about z.
    (-y.x).atan2(y.y)
}

impl<'a> TwoArms<'a> {
    /// Paired grids for two arms at `base_a` and `base_b`: `n × n` cells of one spacing (the
    /// larger arm's square), the second axis along the line from B to A, and `nz` cells over
    /// the world heights `world_z`, the same layers for both arms.
    pub fn grids(
        model_a: &ArmModel,
        base_a: &Pose,
        model_b: &ArmModel,
        base_b: &Pose,
        n: usize,
        nz: usize,
        world_z: (f64, f64),
    ) -> Result<[GridSpec; 2], PlacementError> {
        let line = placement_line(base_a, base_b)?;
        let half =
            GridSpec::covering_half_width(model_a).max(GridSpec::covering_half_width(model_b));
        let grid = |base: &Pose| GridSpec {
            n,
            nz,
            z_range: (
                world_z.0 - base.translation.z,
                world_z.1 - base.translation.z,
            ),
            half_width: Some(half),
            heading: heading_along(base, &line),
        };
        Ok([grid(base_a), grid(base_b)])
    }

    /// `base_a` and `base_b` in the world; only their orientations, heights and the direction
    /// between them are kept. The fields must be on paired grids ([`TwoArms::grids`]).
    pub fn new(
        a: &'a ArmField,
        base_a: &Pose,
        b: &'a ArmField,
        base_b: &Pose,
    ) -> Result<Self, PlacementError> {
        let line = placement_line(base_a, base_b)?;
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * (1.0 + x.abs().max(y.abs()));
        if a.dims != b.dims {
            return Err(PlacementError::UnpairedGrids("different sample counts"));
        }
        if !(0..3).all(|i| close(a.spacing[i], b.spacing[i]))
            || !close(a.origin.x, b.origin.x)
            || !close(a.origin.y, b.origin.y)
        {
            return Err(PlacementError::UnpairedGrids(
                "different spacings or extents",
            ));
        }
        for (f, base) in [(a, base_a), (b, base_b)] {
            let y = base.rotation * (f.turn() * Vector3::y());
            if y.dot(&line) < 1.0 - 1e-9 {
                return Err(PlacementError::UnpairedGrids(
                    "a grid's second axis is not along the line between the bases",
                ));
            }
        }
        if !close(
            base_a.translation.z + a.origin.z,
            base_b.translation.z + b.origin.z,
        ) {
            return Err(PlacementError::UnpairedGrids(
                "the grids' layers are at different world heights",
            ));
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
            line,
            height_a: base_a.translation.z,
            height_b: base_b.translation.z,
            totals: (qa, qb, ra, rb),
            weight: 0.0,
        };
        let t0 = arms.lattice_terms(0);
        let (shared0, union0) = (t0.shared_normalised, t0.union_normalised);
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

    /// The lattice's step in `d`: the grids' spacing along the line, m.
    pub fn step(&self) -> f64 {
        self.b.spacing.y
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

    /// The integrals at `d = m·h`, exactly on the lattice: A's sample `(i, j, k)` lies on B's
    /// `(i, j + m, k)`, so every term is a sum over the samples (the midpoint rule, as the
    /// normalisations), with no interpolation.
    pub fn lattice_terms(&self, m: usize) -> Terms {
        let (a, b) = (self.a, self.b);
        let [nx, ny, nz] = b.dims;
        let (mut shared, mut union, mut inter, mut qmin, mut qmax) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 0..nz {
            for jb in 0..ny + m {
                let row_b = (jb < ny).then(|| b.index(0, jb, k));
                let row_a = (jb >= m && jb - m < ny).then(|| a.index(0, jb - m, k));
                for i in 0..nx {
                    let vb = row_b.map(|r| b.values[r + i]);
                    let va = row_a.map(|r| a.values[r + i]);
                    let (rb, qb) = vb.map_or((0.0, 0.0), |v| (v.reachability, v.quality));
                    let (ra, qa) = va.map_or((0.0, 0.0), |v| (v.reachability, v.quality));
                    shared += (qa * qb).max(0.0).sqrt();
                    union += ra.max(rb);
                    inter += ra.min(rb);
                    qmin += qa.min(qb);
                    qmax += qa.max(qb);
                }
            }
        }
        let v = b.cell_volume();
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
            d: m as f64 * self.step(),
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

    /// Maximises `J` smoothed over `±smoothing` ([`smoothed`]) for `d` in `[lo, hi]`: the
    /// lattice values, a scan of the smoothed curve at a quarter of the finer of `h` and the
    /// smoothing, then golden section on the best point's neighbours to 10 µm.
    pub fn optimise(&self, lo: f64, hi: f64, smoothing: f64) -> Result<Optimum, PlacementError> {
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
            return Err(PlacementError::BadRange { lo, hi });
        }
        if !(smoothing.is_finite() && smoothing > 0.0) {
            return Err(PlacementError::BadSmoothing(smoothing));
        }
        let h = self.step();
        // Lattice values past `hi` by the window, so the smoothing is truncated only at d = 0.
        let last = ((hi + smoothing) / h).ceil() as usize + 1;
        let curve: Vec<Terms> = (0..=last).map(|m| self.lattice_terms(m)).collect();
        let at = |d: f64| smoothed(&curve, d, smoothing);
        let dc = 0.25 * h.min(smoothing);
        let count = ((hi - lo) / dc).ceil().max(2.0) as usize;
        let dc = (hi - lo) / count as f64;
        let scan: Vec<Terms> = (0..=count).map(|i| at(lo + i as f64 * dc)).collect();
        let best = (0..scan.len())
            .max_by(|&x, &y| scan[x].objective.total_cmp(&scan[y].objective))
            .unwrap_or(0);
        let (mut a, mut b) = ((scan[best].d - dc).max(lo), (scan[best].d + dc).min(hi));
        let ratio = (5f64.sqrt() - 1.0) / 2.0;
        let mut c = b - ratio * (b - a);
        let mut e = a + ratio * (b - a);
        let (mut fc, mut fe) = (at(c).objective, at(e).objective);
        let mut evaluations = scan.len() + 2;
        while b - a > 1e-5 && evaluations < scan.len() + 200 {
            if fc >= fe {
                b = e;
                e = c;
                fe = fc;
                c = b - ratio * (b - a);
                fc = at(c).objective;
            } else {
                a = c;
                c = e;
                fc = fe;
                e = a + ratio * (b - a);
                fe = at(e).objective;
            }
            evaluations += 1;
        }
        Ok(Optimum {
            at: at(0.5 * (a + b)),
            curve,
            scan,
            range: (lo, hi),
            smoothing,
            step: h,
            evaluations,
            interior: best > 0 && best < count,
        })
    }
}

/// Gauss–Legendre, 3 points on [−1, 1]: exact to degree 5, so for a hat function times the
/// (quartic) biweight kernel.
const GAUSS_3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// The terms at `d`, smoothed over `±w`: the piecewise-linear curve through `curve` (values at
/// increasing `d`) convolved with the biweight kernel `(1 − (s/w)²)²`, normalised over the part
/// of the window the curve covers. Exact (Gauss–Legendre on each piece). A property of `J` and
/// `w`: a grid's ripple of period `h ≪ w` averages out, as does the lattice's phase.
pub fn smoothed(curve: &[Terms], d: f64, w: f64) -> Terms {
    let kernel = |s: f64| {
        let u = s / w;
        if u.abs() < 1.0 {
            (1.0 - u * u).powi(2)
        } else {
            0.0
        }
    };
    let mut weights = vec![0.0; curve.len()];
    for (m, pair) in curve.windows(2).enumerate() {
        let (d0, d1) = (pair[0].d, pair[1].d);
        let (lo, hi) = (d0.max(d - w), d1.min(d + w));
        if hi <= lo || d1 <= d0 {
            continue;
        }
        for (x, g) in GAUSS_3 {
            let t = 0.5 * (lo + hi) + 0.5 * (hi - lo) * x;
            let k = kernel(t - d) * g * 0.5 * (hi - lo);
            let f = (t - d0) / (d1 - d0);
            weights[m] += k * (1.0 - f);
            weights[m + 1] += k * f;
        }
    }
    let total: f64 = weights.iter().sum();
    if total <= 0.0 {
        // No piece within the window: the nearest value.
        let near = curve
            .iter()
            .min_by(|x, y| (x.d - d).abs().total_cmp(&(y.d - d).abs()))
            .copied();
        return near.map_or_else(
            || Terms::combination(d, std::iter::empty()),
            |t| Terms { d, ..t },
        );
    }
    Terms::combination(
        d,
        weights
            .iter()
            .zip(curve)
            .filter(|(w, _)| **w > 0.0)
            .map(|(w, t)| (w / total, *t)),
    )
}

/// The result of [`TwoArms::optimise`].
#[derive(Clone, Debug)]
pub struct Optimum {
    /// The smoothed terms at the optimal `d`.
    pub at: Terms,
    /// The lattice values, at `d = m·h` from 0 to past the range's end.
    pub curve: Vec<Terms>,
    /// The smoothed curve's scan over the range.
    pub scan: Vec<Terms>,
    pub range: (f64, f64),
    /// The smoothing's half-width `w` and the lattice step `h`, m.
    pub smoothing: f64,
    pub step: f64,
    pub evaluations: usize,
    /// Whether the scan's best point was inside the range (not at an end).
    pub interior: bool,
}

impl Optimum {
    /// The lattice value nearest `d`.
    pub fn lattice_at(&self, d: f64) -> &Terms {
        let m = ((d / self.step).round().max(0.0) as usize).min(self.curve.len() - 1);
        &self.curve[m]
    }

    /// Whether the lattice is fine enough against the smoothing for `d` to be converged to
    /// 1 cm: a step of at most 0.6 half-widths (measured: docs/kinematics.md, d within 6 mm
    /// from 30 to 90 cells at w = 0.1 m, h = 0.057 m at 30; at 24 cells, h = 0.072 m, off by
    /// up to 1.7 cm).
    pub fn converged_grid(&self) -> bool {
        self.step <= 0.6 * self.smoothing
    }
}
