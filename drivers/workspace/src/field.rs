//! One arm's workspace fields over a grid of tool positions in its base frame: normalised
//! reachability (the fraction of an orientation set the arm reaches within its limits) and, at
//! the best solution, Yoshikawa's `w`, Dubey's `P` and the paper's `w* = w/P`.

use arm_kinematics::{
    ArmModel, DOF, JointLimits, JointVector, Pose, dubey_penalty, manipulability,
};
use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

/// The tool orientations tried at each position, in the arm's base frame (z up). Each approach
/// direction of the tool's z axis is tried at four spins about it (0, 90, 180, 270°).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Orientations {
    /// The tool pointing straight down, as in the pin insertion: 4 orientations.
    Down,
    /// Down, tilted 45° from down towards ±x and ±y, and horizontal along ±x and ±y: 9
    /// approach directions, 36 orientations.
    Sampled,
    /// `k` orientations spread evenly over the same cone (approach within 90° of down) and
    /// every spin: approach directions on a Fibonacci spiral over the lower hemisphere (equal
    /// area), spins from the golden ratio's sequence. Deterministic; for measuring how `d`
    /// depends on the orientation set's size.
    Hemisphere(usize),
}

impl Orientations {
    /// The rotations of the tool frame in the base frame.
    pub fn rotations(self) -> Vec<UnitQuaternion<f64>> {
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
        if let Orientations::Hemisphere(k) = self {
            let golden = (5f64.sqrt() - 1.0) / 2.0;
            let turn = PI * (3.0 - 5f64.sqrt());
            return (0..k)
                .map(|i| {
                    // The tool's z axis at angle `tilt` from down (cos uniform in [0, 1]:
                    // equal area), azimuth on the golden-angle spiral, spin by the golden ratio.
                    let tilt = (1.0 - (i as f64 + 0.5) / k as f64).acos();
                    let azimuth = i as f64 * turn;
                    let spin = TAU * ((i as f64 * golden).fract());
                    let axis =
                        Unit::new_normalize(Vector3::new(-azimuth.sin(), azimuth.cos(), 0.0));
                    UnitQuaternion::from_axis_angle(&axis, tilt)
                        * down
                        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spin)
                })
                .collect();
        }
        let mut approaches = vec![down];
        if self == Orientations::Sampled {
            // Tilting "down" about a horizontal axis by 45° and 90°.
            for tilt in [FRAC_PI_4, FRAC_PI_2] {
                for k in 0..4 {
                    let heading = k as f64 * FRAC_PI_2;
                    let axis = Unit::new_normalize(Vector3::new(heading.cos(), heading.sin(), 0.0));
                    approaches.push(UnitQuaternion::from_axis_angle(&axis, tilt) * down);
                }
            }
        }
        approaches
            .iter()
            .flat_map(|r| {
                (0..4).map(move |k| {
                    r * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), k as f64 * FRAC_PI_2)
                })
            })
            .collect()
    }

    pub fn name(self) -> &'static str {
        match self {
            Orientations::Down => "down",
            Orientations::Sampled => "sampled",
            Orientations::Hemisphere(_) => "hemisphere",
        }
    }
}

/// The grid, in the arm's base frame: `n × n` cells over a square centred on the base's z axis
/// (side `2·half_width`), its first axis at `heading` from the base's x axis, and `nz` cells
/// over `z_range`. Samples are at the cells' centres.
///
/// Two arms' grids are *paired* ([`crate::TwoArms::grids`]) when they have the same spacing,
/// the same world heights and an axis along the line between the bases: moving the bases apart
/// by a whole cell then maps every sample of one lattice onto a sample of the other, and the
/// objective needs no interpolation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridSpec {
    pub n: usize,
    pub nz: usize,
    pub z_range: (f64, f64),
    /// Half the square's side, m; `None`: the model's reach bound plus its shoulder's
    /// horizontal offset from the base's axis, which holds every reachable position.
    pub half_width: Option<f64>,
    /// The grid's first axis, as an angle about z from the base's x axis (rad).
    pub heading: f64,
}

impl GridSpec {
    /// A square holding the arm's whole reach, along the base's axes.
    pub fn new(n: usize, nz: usize, z_range: (f64, f64)) -> Self {
        Self {
            n,
            nz,
            z_range,
            half_width: None,
            heading: 0.0,
        }
    }

    /// The half-width `model` needs: its reach bound plus its shoulder's horizontal offset.
    pub fn covering_half_width(model: &ArmModel) -> f64 {
        model.max_reach() + model.shoulder().xy().norm()
    }
}

/// What the arm achieves at one tool position.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NodeValue {
    /// Fraction of the orientation set with an in-limit solution, in [0, 1].
    pub reachability: f64,
    /// `w/P` at the best solution over the orientations and branches (0 when unreachable).
    pub quality: f64,
    /// Yoshikawa's `w` at that solution (m³; 0 when unreachable).
    pub manipulability: f64,
    /// Dubey's `P` at that solution (∞ when unreachable).
    pub penalty: f64,
}

/// The best in-limit solution of one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BestSolution {
    pub q: JointVector,
    pub manipulability: f64,
    pub penalty: f64,
}

impl BestSolution {
    pub fn quality(&self) -> f64 {
        self.manipulability / self.penalty
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FieldError {
    #[error(
        "the arm has no closed-form IK branches (a spherical wrist and meeting shoulder axes): the workspace analysis enumerates them"
    )]
    NoClosedForm,
    #[error("the grid needs 2 ≤ n ≤ 400 and 1 ≤ nz ≤ 400 cells, got {n} × {n} × {nz}")]
    BadGrid { n: usize, nz: usize },
    #[error("the z range [{lo}, {hi}] m is empty or not finite")]
    BadZRange { lo: f64, hi: f64 },
    #[error(
        "the grid's half-width {half_width} m does not hold the arm's reach ({needed:.4} m) or the heading {heading} is not finite"
    )]
    BadExtent {
        half_width: f64,
        needed: f64,
        heading: f64,
    },
    #[error("the orientation set is empty")]
    NoOrientations,
}

/// `q` with each joint shifted by 2π to the in-limit value nearest its range's middle (which
/// minimises that joint's term of `P`), or `None` if a joint fits nowhere.
fn nearest_mid_in_limits(q: &JointVector, limits: &[JointLimits; DOF]) -> Option<JointVector> {
    let mut out = *q;
    for i in 0..DOF {
        let l = &limits[i];
        let mid = l.mid();
        let base = q[i] + TAU * ((mid - q[i]) / TAU).round();
        out[i] = [base, base - TAU, base + TAU]
            .into_iter()
            .filter(|v| l.contains(*v))
            .min_by(|a, b| (a - mid).abs().total_cmp(&(b - mid).abs()))?;
    }
    Some(out)
}

/// The in-limit solution of `target` with the largest `w/P`, over every closed-form branch and
/// its 2π shifts, or `None` if no branch fits the limits (or the pose is out of reach).
pub fn best_solution(model: &ArmModel, target: &Pose) -> Result<Option<BestSolution>, FieldError> {
    let sols = model
        .closed_form_solutions(target)
        .ok_or(FieldError::NoClosedForm)?;
    let limits = model.limits();
    let mut best: Option<BestSolution> = None;
    for raw in sols.as_slice() {
        let Some(q) = nearest_mid_in_limits(raw, limits) else {
            continue;
        };
        let penalty = dubey_penalty(&q, limits);
        if !penalty.is_finite() {
            continue;
        }
        let candidate = BestSolution {
            q,
            manipulability: manipulability(&model.jacobian(&q)),
            penalty,
        };
        if best.is_none_or(|b| candidate.quality() > b.quality()) {
            best = Some(candidate);
        }
    }
    Ok(best)
}

/// One arm's fields on its grid (base frame).
#[derive(Clone, Debug)]
pub struct ArmField {
    /// The first sample (cell centre), in the grid's axes: the base frame turned by `heading`
    /// about z.
    pub origin: Vector3<f64>,
    pub spacing: Vector3<f64>,
    /// Samples along x, y, z.
    pub dims: [usize; 3],
    /// x fastest, then y, then z.
    pub values: Vec<NodeValue>,
    pub orientations: Orientations,
    /// The model's reach bound from its shoulder (m), and the shoulder (base frame).
    pub reach: f64,
    pub shoulder: Vector3<f64>,
    /// The grid's first axis from the base's x axis, about z (rad).
    pub heading: f64,
}

impl ArmField {
    /// Computes the fields of `model` on `grid` with `threads` worker threads (at least one).
    pub fn compute(
        model: &ArmModel,
        grid: &GridSpec,
        orientations: Orientations,
        threads: usize,
    ) -> Result<Self, FieldError> {
        if !(2..=400).contains(&grid.n) || !(1..=400).contains(&grid.nz) {
            return Err(FieldError::BadGrid {
                n: grid.n,
                nz: grid.nz,
            });
        }
        let (lo, hi) = grid.z_range;
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(FieldError::BadZRange { lo, hi });
        }
        if !model.has_closed_form_branches() {
            return Err(FieldError::NoClosedForm);
        }
        let shoulder = model.shoulder();
        let reach = model.max_reach();
        let needed = GridSpec::covering_half_width(model);
        let half = grid.half_width.unwrap_or(needed);
        if !(half.is_finite() && half >= needed * (1.0 - 1e-12) && grid.heading.is_finite()) {
            return Err(FieldError::BadExtent {
                half_width: half,
                needed,
                heading: grid.heading,
            });
        }
        let h = 2.0 * half / grid.n as f64;
        let hz = (hi - lo) / grid.nz as f64;
        let spacing = Vector3::new(h, h, hz);
        let origin = Vector3::new(-half + 0.5 * h, -half + 0.5 * h, lo + 0.5 * hz);
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), grid.heading);
        let dims = [grid.n, grid.n, grid.nz];
        let rotations = orientations.rotations();
        if rotations.is_empty() {
            return Err(FieldError::NoOrientations);
        }
        let total = dims[0] * dims[1] * dims[2];
        let mut values = vec![NodeValue::default(); total];
        let threads = threads.max(1);
        // Interleaved rows (x lines) per thread: the cost is uneven in space.
        let row = dims[0];
        let mut rows: Vec<&mut [NodeValue]> = values.chunks_mut(row).collect();
        let mut per_thread: Vec<Vec<(usize, &mut [NodeValue])>> =
            (0..threads).map(|_| Vec::new()).collect();
        for (r, chunk) in rows.drain(..).enumerate() {
            per_thread[r % threads].push((r, chunk));
        }
        std::thread::scope(|s| {
            for work in per_thread {
                let rotations = &rotations;
                s.spawn(move || {
                    for (r, chunk) in work {
                        let (j, k) = (r % dims[1], r / dims[1]);
                        for (i, out) in chunk.iter_mut().enumerate() {
                            let p = turn
                                * (origin
                                    + Vector3::new(
                                        i as f64 * spacing.x,
                                        j as f64 * spacing.y,
                                        k as f64 * spacing.z,
                                    ));
                            *out = node_value(model, &p, rotations, reach, &shoulder);
                        }
                    }
                });
            }
        });
        Ok(Self {
            origin,
            spacing,
            dims,
            values,
            orientations,
            reach,
            shoulder,
            heading: grid.heading,
        })
    }

    /// The rotation from the grid's axes to the base frame.
    pub fn turn(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.heading)
    }

    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (k * self.dims[1] + j) * self.dims[0] + i
    }

    /// The sample's position in the base frame.
    pub fn position(&self, i: usize, j: usize, k: usize) -> Vector3<f64> {
        self.turn()
            * (self.origin
                + Vector3::new(
                    i as f64 * self.spacing.x,
                    j as f64 * self.spacing.y,
                    k as f64 * self.spacing.z,
                ))
    }

    /// The largest `w/P` of the field.
    pub fn max_quality(&self) -> f64 {
        self.values.iter().map(|v| v.quality).fold(0.0, f64::max)
    }

    /// Volume of one cell, m³.
    pub fn cell_volume(&self) -> f64 {
        self.spacing.x * self.spacing.y * self.spacing.z
    }

    /// (reachability, quality) at `p` (base frame), trilinear between samples; 0 outside the
    /// samples' hull (the grid spans the reach bound, so the fields are 0 there anyway). For
    /// drawing: the objective reads the samples themselves.
    pub fn sample(&self, p: &Vector3<f64>) -> (f64, f64) {
        let f = (self.turn().inverse() * p - self.origin).component_div(&self.spacing);
        let mut base = [0usize; 3];
        let mut frac = [0.0; 3];
        for a in 0..3 {
            let x = f[a];
            let last = (self.dims[a] - 1) as f64;
            // A one-sample axis (nz = 1) is constant across its cell.
            if self.dims[a] == 1 {
                if x.abs() > 0.5 {
                    return (0.0, 0.0);
                }
                continue;
            }
            if !(x >= -1e-9 && x <= last + 1e-9) {
                return (0.0, 0.0);
            }
            let x = x.clamp(0.0, last);
            let b = (x.floor() as usize).min(self.dims[a] - 2);
            base[a] = b;
            frac[a] = x - b as f64;
        }
        let (mut r, mut q) = (0.0, 0.0);
        for corner in 0..8 {
            let mut weight = 1.0;
            let mut idx = [0usize; 3];
            for a in 0..3 {
                let up = (corner >> a) & 1 == 1;
                if self.dims[a] == 1 {
                    if up {
                        weight = 0.0;
                    }
                    idx[a] = 0;
                    continue;
                }
                idx[a] = base[a] + up as usize;
                weight *= if up { frac[a] } else { 1.0 - frac[a] };
            }
            if weight == 0.0 {
                continue;
            }
            let v = &self.values[self.index(idx[0], idx[1], idx[2])];
            r += weight * v.reachability;
            q += weight * v.quality;
        }
        (r, q)
    }
}

fn node_value(
    model: &ArmModel,
    p: &Vector3<f64>,
    rotations: &[UnitQuaternion<f64>],
    reach: f64,
    shoulder: &Vector3<f64>,
) -> NodeValue {
    let mut value = NodeValue {
        penalty: f64::INFINITY,
        ..NodeValue::default()
    };
    // The IK's own reach bound, checked once for the position.
    if (p - shoulder).norm() > reach {
        return value;
    }
    let mut reached = 0;
    for r in rotations {
        let target = Pose::from_parts(Translation3::from(*p), *r);
        // The model was checked for a closed form, so this cannot fail.
        let Ok(Some(best)) = best_solution(model, &target) else {
            continue;
        };
        reached += 1;
        if best.quality() > value.quality || value.penalty.is_infinite() {
            value.quality = best.quality();
            value.manipulability = best.manipulability;
            value.penalty = best.penalty;
        }
    }
    value.reachability = reached as f64 / rotations.len() as f64;
    value
}
