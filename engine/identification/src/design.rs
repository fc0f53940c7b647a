//! The d-optimality criterion of an excitation trajectory and its constraints.
//!
//! **Criterion.** One period is sampled at `K` instants `t_i = i T/K`. At each, the regressor
//! of the ten inertial parameters ([`force_control::regressor`], from [`crate::sensor_motion`])
//! is stacked with a 6×6 identity for the sensor's bias (16 unknowns), each row weighted by
//! `1/σ` of its sensor axis: `B_i = W^{1/2} [A_i | I]`. The information matrix is
//! `M = Σ B_iᵀ B_i` and the planner maximises `log det M`. Rescaling a column changes
//! `log det M` by a constant, so the design does not depend on the parameters' units; the
//! condition number does, so it is reported after scaling every column of the stacked `B` to
//! unit norm (`cond(B D) = sqrt(cond(D M D))`, `D = diag(M_ii^{-1/2})`), and also raw.
//!
//! **Prediction.** A recording of one period at `r` Hz has `N = r T` samples, so its
//! information is about `(N/K) M` and the predicted covariance of the least-squares estimate
//! is its inverse (white noise of the stated σ, an exact model). Each parameter's standard
//! error is reported against the nominal payload ([`nominal_payload`]).
//!
//! **Constraints** at every sample: joint positions inside the limits less a margin, joint
//! speeds and accelerations inside the arm's limits, and the flange origin and the tool point
//! at least `clearance` above the table plane. The planner enforces them with a small guard
//! ([`SAMPLING_GUARD`]) so that they still hold between its samples.
//!
//! **Collisions** ([`CollisionConstraint`], optional): the cell's collision model
//! (`arm-collision`: the arm's links from its URDF, its tool, the table, the obstacles and the
//! other arms standing at their rest configurations) keeps every pair it checks for the arm
//! at least `margin` apart. A distance query is the costly part of an evaluation, so the
//! planner measures it on a coarse sampling only (every `stride`-th of its samples, each pair
//! only when nearer than the margin plus a guard, [`CellCollisionModel::arm_clearance`]), and
//! the final trajectory is certified on a fine sampling by [`certify_clearance`]: the exact
//! clearance at each fine sample, and a lower bound between samples from how far the arm can
//! move in between (the joints' travel, bounded with the trajectory's analytic acceleration
//! bound, times the links' reach, [`arm_collision::CellArm::motion_bound`]), intervals bisected
//! until the bound is decided.

use crate::excitation::FourierTrajectory;
use crate::motion::{GRAVITY_IN_BASE, sensor_motion};
use arm_collision::{ArmClearance, CellCollisionModel, CellModelError, Contact};
use arm_kinematics::{ArmModel, DOF, JointLimits, JointVector, Pose};
use driver_api::ArmLimits;
use force_control::{INERTIAL_PARAMETERS, InertialParameters, PARAMETER_NAMES, regressor};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Ten inertial parameters and six sensor biases.
pub const UNKNOWNS: usize = INERTIAL_PARAMETERS + 6;
/// `M`, 16×16.
pub type Information = SMatrix<f64, UNKNOWNS, UNKNOWNS>;

/// The names of the 16 unknowns, in order.
pub const UNKNOWN_NAMES: [&str; UNKNOWNS] = [
    PARAMETER_NAMES[0],
    PARAMETER_NAMES[1],
    PARAMETER_NAMES[2],
    PARAMETER_NAMES[3],
    PARAMETER_NAMES[4],
    PARAMETER_NAMES[5],
    PARAMETER_NAMES[6],
    PARAMETER_NAMES[7],
    PARAMETER_NAMES[8],
    PARAMETER_NAMES[9],
    "bias Fx",
    "bias Fy",
    "bias Fz",
    "bias Tx",
    "bias Ty",
    "bias Tz",
];

/// How the planner's constraints are tightened at its samples so that they hold in between:
/// speeds and accelerations to this fraction of the limit, positions this much (rad) further
/// inside, heights this much (m) higher, collision clearance this much (m) wider. At 150
/// samples per 10 s period the fifth harmonic (0.5 Hz) has 30 samples per cycle, so a peak
/// between samples is at most `1 − cos(π/30) ≈ 0.55 %` above the sampled maximum. The
/// clearance's guard does not cover the motion between its coarse samples (that is
/// [`certify_clearance`]'s job); it makes a plan that fails the certificate rare.
pub const SAMPLING_GUARD: Guard = Guard {
    rate_fraction: 0.98,
    position: 0.01,
    height: 0.005,
    clearance: 0.015,
};

/// See [`SAMPLING_GUARD`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guard {
    pub rate_fraction: f64,
    pub position: f64,
    pub height: f64,
    pub clearance: f64,
}

impl Guard {
    /// No tightening: the constraints as stated.
    pub const NONE: Guard = Guard {
        rate_fraction: 1.0,
        position: 0.0,
        height: 0.0,
        clearance: 0.0,
    };
}

/// The cell's collision model as a constraint of the design (see the module's doc).
#[derive(Debug, Clone)]
pub struct CollisionConstraint {
    /// The cell (arms placed in the world with their tools, the table, the obstacles), the
    /// planned arm (its joints are the trajectory's) and every other arm standing still at
    /// its configuration (its rest) while the arm moves.
    pub model: ArmClearance,
    /// Every checked pair stays at least this far apart, m.
    pub margin: f64,
    /// The planner measures the clearance at every `stride`-th of its samples (1: all).
    pub stride: usize,
    /// Samples per period of [`certify_clearance`] (before its bisections).
    pub certify_samples: usize,
}

impl CollisionConstraint {
    /// 2 cm between every pair, the clearance measured at every 3rd of the planner's samples
    /// (50 of 150 per period), certified at 600 samples per period.
    /// Errors: an arm that does not exist, a rest configuration that is not finite.
    pub fn new(
        cell: CellCollisionModel,
        arm: usize,
        others: Vec<(usize, JointVector)>,
    ) -> Result<Self, CellModelError> {
        Ok(Self {
            model: ArmClearance::new(cell, arm, others)?,
            margin: 0.02,
            stride: 3,
            certify_samples: 600,
        })
    }

    /// The clearance at `q`, measuring only pairs nearer than `within` (infinite when none).
    pub fn clearance(
        &self,
        q: &JointVector,
        within: f64,
    ) -> Result<arm_collision::Proximity, CellModelError> {
        self.model.clearance(q, within)
    }
}

/// What [`certify_clearance`] found over one period.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceReport {
    /// Samples per period (evenly spaced, before bisections).
    pub samples: usize,
    /// Intervals bisected to decide the bound, and the extra samples that took.
    pub bisected_samples: usize,
    /// The smallest clearance over the samples (exact, m), where (s) and between which pair.
    pub min_sampled: f64,
    pub at: f64,
    pub between: Option<Contact>,
    /// The pair in words ([`CellCollisionModel::describe`]).
    pub between_text: String,
    /// A lower bound on the clearance over the whole period, m: between two samples `D_i`
    /// and `D_{i+1}` apart with the arm moving at most `M` in between, no pair is nearer
    /// than `(D_i + D_{i+1} − M) / 2`.
    pub certified: f64,
}

impl ClearanceReport {
    /// Whether the period keeps `margin` at every sample and is certified to keep at least
    /// `floor` everywhere in between.
    pub fn holds(&self, margin: f64, floor: f64) -> bool {
        self.min_sampled >= margin && self.certified >= floor
    }
}

/// The exact clearance at `samples` instants of one period and a certified lower bound over
/// the whole period (see [`ClearanceReport::certified`]). An interval whose bound is below
/// `floor` is bisected (at most 12 times deep) until every piece is at least `floor`, or the
/// smallest piece's bound is the answer. The joints' travel over an interval of length `h`
/// is bounded by `h·max(|q̇(t_i)|, |q̇(t_{i+1})|) + A h²/4`, with `A` the trajectory's
/// analytic bound on `|q̈|` ([`FourierTrajectory::acceleration_bound`]).
pub fn certify_clearance(
    constraint: &CollisionConstraint,
    tr: &FourierTrajectory,
    samples: usize,
    floor: f64,
) -> Result<ClearanceReport, CellModelError> {
    let arm = constraint.model.cell().arm(constraint.model.arm())?;
    let samples = samples.max(2);
    let period = tr.period();
    let h = period / samples as f64;
    let acc = tr.acceleration_bound();
    let measure = |t: f64| -> Result<(f64, Option<Contact>), CellModelError> {
        let p = constraint.clearance(&tr.sample(t).q, f64::INFINITY)?;
        Ok((p.distance, p.between))
    };
    let bound = |t0: f64, d0: f64, t1: f64, d1: f64| {
        let (s0, s1) = (tr.sample(t0).qd, tr.sample(t1).qd);
        let dt = t1 - t0;
        let travel =
            JointVector::from_fn(|j, _| dt * s0[j].abs().max(s1[j].abs()) + acc[j] * dt * dt / 4.0);
        (0.5 * (d0 + d1 - arm.motion_bound(&travel)))
            .min(d0)
            .min(d1)
    };
    let mut report = ClearanceReport {
        samples,
        bisected_samples: 0,
        min_sampled: f64::INFINITY,
        at: 0.0,
        between: None,
        between_text: String::new(),
        certified: f64::INFINITY,
    };
    let mut prev = (0.0, measure(0.0)?);
    let note = |report: &mut ClearanceReport, t: f64, d: f64, c: Option<Contact>| {
        if d < report.min_sampled {
            report.min_sampled = d;
            report.at = t;
            report.between = c;
        }
    };
    note(&mut report, prev.0, prev.1.0, prev.1.1);
    for i in 1..=samples {
        // The period's end is its start (periodic): measured again all the same.
        let t = i as f64 * h;
        let cur = (t, measure(t)?);
        note(&mut report, cur.0, cur.1.0, cur.1.1);
        // Bisect while the bound is undecided; a stack of (t0, d0, t1, d1, depth).
        let mut stack = vec![(prev.0, prev.1.0, cur.0, cur.1.0, 0u32)];
        while let Some((t0, d0, t1, d1, depth)) = stack.pop() {
            let b = bound(t0, d0, t1, d1);
            if b >= floor || depth >= 12 {
                report.certified = report.certified.min(b);
                continue;
            }
            let tm = 0.5 * (t0 + t1);
            let (dm, cm) = measure(tm)?;
            report.bisected_samples += 1;
            note(&mut report, tm, dm, cm);
            stack.push((t0, d0, tm, dm, depth + 1));
            stack.push((tm, dm, t1, d1, depth + 1));
        }
        prev = cur;
    }
    report.certified = report.certified.min(report.min_sampled);
    report.between_text = match report.between {
        Some(c) => format!(
            "{} and {}",
            constraint.model.cell().describe(c.a),
            constraint.model.cell().describe(c.b)
        ),
        None => "no pair".into(),
    };
    Ok(report)
}

/// The sensor's noise, σ per axis (N, N·m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    pub force: Vector3<f64>,
    pub torque: Vector3<f64>,
}

impl SensorNoise {
    /// Round figures of the simulated ATI Gamma (`driver-sim`'s `FtConfig`).
    pub const GAMMA: SensorNoise = SensorNoise {
        force: Vector3::new(0.02, 0.02, 0.02),
        torque: Vector3::new(3e-4, 3e-4, 3e-4),
    };

    /// `1/σ` per axis, forces first. `None` when a σ is not finite and positive.
    pub fn weights(&self) -> Option<[f64; 6]> {
        let s = [
            self.force.x,
            self.force.y,
            self.force.z,
            self.torque.x,
            self.torque.y,
            self.torque.z,
        ];
        s.iter()
            .all(|v| v.is_finite() && *v > 0.0)
            .then(|| s.map(|v| 1.0 / v))
    }
}

/// The table top as a plane in the arm's base frame: a point `p` is `normal·p − height` above it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorPlane {
    /// Unit, pointing up, base frame.
    pub normal: Vector3<f64>,
    /// m.
    pub height: f64,
}

impl FloorPlane {
    /// The table top `z = top_z` of the world, seen from an arm whose base is `base_in_world`
    /// (world z up).
    pub fn table(base_in_world: &Pose, top_z: f64) -> Self {
        let normal = base_in_world.rotation.inverse() * Vector3::z();
        Self {
            normal,
            height: top_z - base_in_world.translation.vector.z,
        }
    }

    /// How far `p` (base frame) is above the plane, m.
    pub fn height_of(&self, p: &Vector3<f64>) -> f64 {
        self.normal.dot(p) - self.height
    }
}

/// What the trajectory is planned for.
#[derive(Debug, Clone)]
pub struct DesignSetup {
    pub model: ArmModel,
    pub sensor_in_flange: Pose,
    /// Position, speed and acceleration limits per joint (rad, rad/s, rad/s²).
    pub limits: [JointLimits; DOF],
    /// Kept inside each joint's position range, rad.
    pub position_margin: f64,
    pub floor: FloorPlane,
    /// Gravity in the arm's base frame (`GRAVITY_IN_BASE` for an upright arm), m/s².
    pub gravity_in_base: Vector3<f64>,
    /// The flange origin and the tool point stay this far above the floor, m.
    pub clearance: f64,
    pub noise: SensorNoise,
    /// An optional bound on the tool point's linear speed, m/s. The joint limits alone let
    /// the lab's VS060 swing the tool at over 2 m/s; a cell's Cartesian policy (0.25 m/s for
    /// fine assembly) may want less, at the price of weaker inertial excitation.
    pub max_tool_speed: Option<f64>,
    /// `K`, samples per period for the criterion and the constraints.
    pub samples: usize,
    /// The cell's collision model, if the design keeps clear of it.
    pub collision: Option<CollisionConstraint>,
    /// The box (arm base frame, m) the tool point must stay in: the cell's workspace box,
    /// which the host and the arm enforce on every setpoint.
    pub workspace: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl DesignSetup {
    /// Position limits from the model, speed and acceleration limits from the arm's declared
    /// limits (`ArmLimits::denso_vs060_lab()` for the lab's arm); 0.05 rad margin, 5 cm above a
    /// table through the base, the Gamma's noise, 150 samples.
    pub fn new(model: ArmModel, arm_limits: &ArmLimits, sensor_in_flange: Pose) -> Self {
        let limits = std::array::from_fn(|j| {
            let (m, a) = (model.limits()[j], arm_limits.joints[j]);
            JointLimits {
                lower: m.lower.max(a.min),
                upper: m.upper.min(a.max),
                velocity: m.velocity.min(a.max_velocity),
                acceleration: m.acceleration.min(a.max_acceleration),
            }
        });
        Self {
            model,
            sensor_in_flange,
            limits,
            position_margin: 0.05,
            floor: FloorPlane::table(&Pose::identity(), 0.0),
            gravity_in_base: GRAVITY_IN_BASE,
            clearance: 0.05,
            noise: SensorNoise::GAMMA,
            max_tool_speed: None,
            samples: 150,
            collision: None,
            workspace: None,
        }
    }

    /// The arm placed at `base_in_world` in a cell whose table top is `z = table_top_z` (world
    /// z up): the floor plane and gravity in the base frame.
    pub fn placed(mut self, base_in_world: &Pose, table_top_z: f64) -> Self {
        self.floor = FloorPlane::table(base_in_world, table_top_z);
        self.gravity_in_base = base_in_world.rotation.inverse() * GRAVITY_IN_BASE;
        self
    }

    /// `K` instants over one period.
    pub fn times(&self, tr: &FourierTrajectory, samples: usize) -> impl Iterator<Item = f64> {
        let dt = tr.period() / samples as f64;
        (0..samples).map(move |i| i as f64 * dt)
    }
}

/// The criterion and the constraint violation of one trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// `log det M`; `−∞` when `M` is singular.
    pub log_det: f64,
    /// Sum over samples of each guarded constraint's excess, normalised (0: feasible).
    pub violation: f64,
}

impl Evaluation {
    pub fn is_feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Deb's rule: feasible beats infeasible; two feasible by the criterion; two infeasible by
    /// the smaller violation.
    pub fn is_better_than(&self, other: &Evaluation) -> bool {
        match (self.is_feasible(), other.is_feasible()) {
            (true, true) => self.log_det > other.log_det,
            (true, false) => true,
            (false, true) => false,
            (false, false) => self.violation < other.violation,
        }
    }
}

/// The extremes of a trajectory over a sampling, for reports and checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Usage {
    pub max_speed: JointVector,
    pub max_acceleration: JointVector,
    pub min_position: JointVector,
    pub max_position: JointVector,
    /// Lowest flange origin and tool point above the floor, m.
    pub min_flange_height: f64,
    pub min_tool_height: f64,
    /// Fastest sensor origin and tool point, m/s (the cell's Cartesian limits are not
    /// constraints unless `max_tool_speed` is set).
    pub max_sensor_speed: f64,
    pub max_tool_speed: f64,
    /// The tool point's extent over the period, arm base frame, m.
    pub min_tool: Vector3<f64>,
    pub max_tool: Vector3<f64>,
}

/// Constraint excess and the information matrix in one pass (the planner's inner loop).
pub fn evaluate(setup: &DesignSetup, tr: &FourierTrajectory, guard: &Guard) -> Evaluation {
    let weights = setup.noise.weights().unwrap_or([0.0; 6]);
    let mut m = Information::zeros();
    let mut violation = 0.0;
    for (i, t) in setup.times(tr, setup.samples).enumerate() {
        let s = tr.sample(t);
        violation += excess(setup, &s.q, &s.qd, &s.qdd, guard);
        if let Some(c) = &setup.collision
            && i % c.stride.max(1) == 0
        {
            violation += collision_excess(c, &s.q, guard);
        }
        accumulate(&mut m, setup, &s.q, &s.qd, &s.qdd, &weights);
    }
    Evaluation {
        log_det: log_det(&m),
        violation,
    }
}

/// `M` over `samples` instants of one period.
pub fn information(setup: &DesignSetup, tr: &FourierTrajectory, samples: usize) -> Information {
    let weights = setup.noise.weights().unwrap_or([0.0; 6]);
    let mut m = Information::zeros();
    for t in setup.times(tr, samples) {
        let s = tr.sample(t);
        accumulate(&mut m, setup, &s.q, &s.qd, &s.qdd, &weights);
    }
    m
}

fn accumulate(
    m: &mut Information,
    setup: &DesignSetup,
    q: &JointVector,
    qd: &JointVector,
    qdd: &JointVector,
    weights: &[f64; 6],
) {
    let (motion, rotation) = sensor_motion(&setup.model, q, qd, qdd, &setup.sensor_in_flange);
    let a = regressor(&(rotation.inverse() * setup.gravity_in_base), &motion);
    let mut b = SMatrix::<f64, 6, UNKNOWNS>::zeros();
    b.fixed_view_mut::<6, INERTIAL_PARAMETERS>(0, 0)
        .copy_from(&a);
    for r in 0..6 {
        b[(r, INERTIAL_PARAMETERS + r)] = 1.0;
        b.row_mut(r).scale_mut(weights[r]);
    }
    *m += b.transpose() * b;
}

/// `log det` of a symmetric positive semi-definite matrix, `−∞` when it is singular.
pub fn log_det(m: &Information) -> f64 {
    match m.cholesky() {
        Some(c) => 2.0 * c.l_dirty().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::NEG_INFINITY,
    }
}

/// How far one sample is inside the guarded clearance, per 10 cm (0 when clear). A query
/// that fails (a non-finite joint) counts as deep inside.
fn collision_excess(c: &CollisionConstraint, q: &JointVector, guard: &Guard) -> f64 {
    let within = c.margin + guard.clearance;
    match c.clearance(q, within) {
        Ok(p) if p.distance.is_finite() => (within - p.distance).max(0.0) / 0.1,
        Ok(_) => 0.0,
        Err(_) => 10.0,
    }
}

/// The normalised excess of one sample over the guarded constraints.
fn excess(
    setup: &DesignSetup,
    q: &JointVector,
    qd: &JointVector,
    qdd: &JointVector,
    guard: &Guard,
) -> f64 {
    let mut e = 0.0;
    for j in 0..DOF {
        let l = &setup.limits[j];
        let inset = setup.position_margin + guard.position;
        let range = (l.upper - l.lower).max(1e-3);
        e += ((l.lower + inset - q[j]).max(0.0) + (q[j] - (l.upper - inset)).max(0.0)) / range;
        e += (qd[j].abs() / (guard.rate_fraction * l.velocity) - 1.0).max(0.0);
        e += (qdd[j].abs() / (guard.rate_fraction * l.acceleration) - 1.0).max(0.0);
    }
    let frames = setup.model.joint_frames(q);
    let tool = frames.tool.translation.vector;
    let floor = setup.clearance + guard.height;
    for p in [frames.flange().translation.vector, tool] {
        // Per 10 cm below: comparable with the other terms.
        e += (floor - setup.floor.height_of(&p)).max(0.0) / 0.1;
    }
    if let Some(v) = setup.max_tool_speed {
        let speed = tool_speed(&frames, qd);
        e += (speed / (guard.rate_fraction * v) - 1.0).max(0.0);
    }
    if let Some((lo, hi)) = &setup.workspace {
        // Per 10 cm outside. The walls are met sideways at speed, not approached from above
        // as the table is: 15 mm more inset than the heights' guard while planning.
        let inset = guard.height + if guard.height > 0.0 { 0.015 } else { 0.0 };
        for i in 0..3 {
            e += ((lo[i] + inset - tool[i]).max(0.0) + (tool[i] - (hi[i] - inset)).max(0.0)) / 0.1;
        }
    }
    e
}

fn tool_speed(frames: &arm_kinematics::JointFrames, qd: &JointVector) -> f64 {
    let j = arm_kinematics::jacobian_from_frames(frames, &frames.tool.translation.vector);
    (j * qd).fixed_rows::<3>(0).norm()
}

/// The extremes over `samples` instants of one period.
pub fn usage(setup: &DesignSetup, tr: &FourierTrajectory, samples: usize) -> Usage {
    let mut u = Usage {
        max_speed: JointVector::zeros(),
        max_acceleration: JointVector::zeros(),
        min_position: JointVector::repeat(f64::INFINITY),
        max_position: JointVector::repeat(f64::NEG_INFINITY),
        min_flange_height: f64::INFINITY,
        min_tool_height: f64::INFINITY,
        max_sensor_speed: 0.0,
        max_tool_speed: 0.0,
        min_tool: Vector3::repeat(f64::INFINITY),
        max_tool: Vector3::repeat(f64::NEG_INFINITY),
    };
    for t in setup.times(tr, samples) {
        let s = tr.sample(t);
        u.max_speed = u.max_speed.sup(&s.qd.abs());
        u.max_acceleration = u.max_acceleration.sup(&s.qdd.abs());
        u.min_position = u.min_position.inf(&s.q);
        u.max_position = u.max_position.sup(&s.q);
        let frames = setup.model.joint_frames(&s.q);
        u.min_flange_height = u
            .min_flange_height
            .min(setup.floor.height_of(&frames.flange().translation.vector));
        u.min_tool_height = u
            .min_tool_height
            .min(setup.floor.height_of(&frames.tool.translation.vector));
        u.max_tool_speed = u.max_tool_speed.max(tool_speed(&frames, &s.qd));
        u.min_tool = u.min_tool.inf(&frames.tool.translation.vector);
        u.max_tool = u.max_tool.sup(&frames.tool.translation.vector);
        let v = crate::motion::sensor_velocity(&setup.model, &s.q, &s.qd, &setup.sensor_in_flange);
        u.max_sensor_speed = u.max_sensor_speed.max(v.norm());
    }
    u
}

impl Usage {
    /// The first stated constraint (no guard) this usage breaks, in words; `None` if none.
    pub fn first_violation(&self, setup: &DesignSetup) -> Option<String> {
        for j in 0..DOF {
            let l = &setup.limits[j];
            let n = j + 1;
            if self.min_position[j] < l.lower + setup.position_margin
                || self.max_position[j] > l.upper - setup.position_margin
            {
                return Some(format!(
                    "joint {n} spans [{:.4}, {:.4}] rad, limits less the margin [{:.4}, {:.4}]",
                    self.min_position[j],
                    self.max_position[j],
                    l.lower + setup.position_margin,
                    l.upper - setup.position_margin
                ));
            }
            if self.max_speed[j] > l.velocity {
                return Some(format!(
                    "joint {n} speed {:.4} rad/s > {:.4}",
                    self.max_speed[j], l.velocity
                ));
            }
            if self.max_acceleration[j] > l.acceleration {
                return Some(format!(
                    "joint {n} acceleration {:.4} rad/s² > {:.4}",
                    self.max_acceleration[j], l.acceleration
                ));
            }
        }
        for (what, h) in [
            ("flange", self.min_flange_height),
            ("tool point", self.min_tool_height),
        ] {
            if h < setup.clearance {
                return Some(format!(
                    "the {what} comes {h:.4} m above the table, clearance {:.4} m",
                    setup.clearance
                ));
            }
        }
        if let Some(v) = setup.max_tool_speed
            && self.max_tool_speed > v
        {
            return Some(format!(
                "the tool point moves at {:.4} m/s > {v:.4}",
                self.max_tool_speed
            ));
        }
        if let Some((lo, hi)) = &setup.workspace {
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                if self.min_tool[i] < lo[i] || self.max_tool[i] > hi[i] {
                    return Some(format!(
                        "the tool point spans {axis} [{:.4}, {:.4}] m, outside the workspace box [{:.4}, {:.4}]",
                        self.min_tool[i], self.max_tool[i], lo[i], hi[i]
                    ));
                }
            }
        }
        None
    }
}

/// The payload the predictions are stated for: the paper's gripper stack, 0.9 kg with its
/// centre of mass 70 mm along the sensor's z, and the inertia of a uniform 85 × 75 × 140 mm box
/// (x, y, z) about it: Ixx = 1.892e-3, Iyy = 2.012e-3, Izz = 0.964e-3 kg·m².
pub fn nominal_payload() -> InertialParameters {
    let (m, x, y, z) = (0.9, 0.085, 0.075, 0.140);
    let box_inertia = |a: f64, b: f64| m / 12.0 * (a * a + b * b);
    InertialParameters {
        mass: m,
        com: Vector3::new(0.0, 0.0, 0.07),
        inertia_at_com: Matrix3::from_diagonal(&Vector3::new(
            box_inertia(y, z),
            box_inertia(x, z),
            box_inertia(x, y),
        )),
    }
}

/// One unknown's predicted standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterError {
    pub name: &'static str,
    /// The nominal value (0 for the biases).
    pub nominal: f64,
    /// Predicted standard error, in the parameter's unit.
    pub std_error: f64,
    /// `std_error` over the scale it is judged against (`|nominal|`, or for a parameter whose
    /// nominal is 0: `m·|c|` for a first moment, the mean diagonal of `I_o` for an inertia).
    /// `None` for the biases (absolute figures, N and N·m).
    pub relative: Option<f64>,
    /// Whether `relative` is against `|nominal|` (else against the scale above).
    pub of_nominal: bool,
}

/// The design's figures: criterion, conditioning and predicted errors.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignReport {
    pub log_det: f64,
    /// Of the stacked weighted regressor with unit-norm columns.
    pub condition_scaled: f64,
    /// Of the stacked weighted regressor as is (SI units).
    pub condition_raw: f64,
    /// Samples a recording of one period has at the file's rate.
    pub recorded_samples: f64,
    pub errors: [ParameterError; UNKNOWNS],
}

/// The figures of `m` (from `samples` instants), predicted for a recording of one period at
/// `sample_rate_hz`, against `payload`.
pub fn report(
    m: &Information,
    samples: usize,
    period: f64,
    sample_rate_hz: f64,
    payload: &InertialParameters,
) -> DesignReport {
    let recorded = (sample_rate_hz * period).max(1.0);
    let d = SVector::<f64, UNKNOWNS>::from_fn(|i, _| 1.0 / m[(i, i)].max(f64::MIN_POSITIVE).sqrt());
    let scaled = Information::from_fn(|i, j| m[(i, j)] * d[i] * d[j]);
    let cond = |x: &Information| {
        let e = x.symmetric_eigenvalues();
        let (lo, hi) = (e.min(), e.max());
        if lo > 0.0 {
            (hi / lo).sqrt()
        } else {
            f64::INFINITY
        }
    };
    let covariance = (m * (recorded / samples as f64)).try_inverse();
    let phi = payload.to_vector();
    let moment_scale = (phi[1] * phi[1] + phi[2] * phi[2] + phi[3] * phi[3]).sqrt();
    let inertia_scale = (phi[4] + phi[7] + phi[9]) / 3.0;
    let errors = std::array::from_fn(|i| {
        let std_error = covariance
            .as_ref()
            .map_or(f64::INFINITY, |c| c[(i, i)].max(0.0).sqrt());
        let nominal = if i < INERTIAL_PARAMETERS { phi[i] } else { 0.0 };
        let (relative, of_nominal) = if i >= INERTIAL_PARAMETERS {
            (None, false)
        } else if nominal.abs() > 1e-12 {
            (Some(std_error / nominal.abs()), true)
        } else {
            let scale = if i < 4 { moment_scale } else { inertia_scale };
            (Some(std_error / scale.max(1e-12)), false)
        };
        ParameterError {
            name: UNKNOWN_NAMES[i],
            nominal,
            std_error,
            relative,
            of_nominal,
        }
    });
    DesignReport {
        log_det: log_det(m),
        condition_scaled: cond(&scaled),
        condition_raw: cond(m),
        recorded_samples: recorded,
        errors,
    }
}
