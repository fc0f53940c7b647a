//! The cell's collision model as the host's [`MotionGuard`]: the `collision:` section of a
//! cell file (obstacles, held parts, resolution, planner settings), the straight-motion check
//! every arm motion passes, and planned moves (RRT-Connect, shortcut, a checked spline,
//! TOPP-RA with the tool's speed limited).

use arm_collision::{
    ArmCollisionModel, CellCollisionModel, FixedObject, HeldPart, PartShape, Scope, ToolGeometry,
};
use arm_kinematics::{IkParams, JointVector, Pose, ToolStack};
use bt_host::{MotionGuard, MotionRequest, MotionTarget, PlannedMotion};
use driver_sim::PoseConfig;
use motion_planning::{ArmScene, PlannerParams, Validity, edge_free, free_spline, plan};
use schemars::JsonSchema;
use serde::Deserialize;
use std::sync::Arc;

/// The cell's collision model: what the host checks every motion against, and what a planned
/// move avoids (`docs/planning.md`, "In the tree").
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CollisionConfig {
    /// Check every motion against the model. Default: on for simulated and real arms, off for
    /// mock arms (whose joints are not a real arm's).
    #[serde(default)]
    pub check: Option<bool>,
    /// The largest joint step between two checked states of a motion, rad.
    #[serde(default = "default_resolution")]
    pub resolution: f64,
    /// The table's top surface box in the world frame, m. Default: the paper's table.
    #[serde(default)]
    pub table: Option<ObstacleConfig>,
    /// Fixed obstacles in the world frame.
    #[serde(default)]
    pub obstacles: Vec<ObstacleConfig>,
    /// What each gripper carries while it holds an object (closed on contact): a shape in the
    /// flange frame, which then moves with the arm.
    #[serde(default)]
    pub held: HeldConfig,
    /// The planner of moves with `plan: auto | always`.
    #[serde(default)]
    pub planner: PlannerConfig,
    /// Per role, the arm's URDF (a serial 6-revolute chain with collision elements; relative
    /// to the cell file). Default: the VS060 (`drivers/kinematics/urdf/vs060.urdf`).
    #[serde(default)]
    pub arms: ArmUrdfs,
}

/// Per role, an arm's URDF file.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmUrdfs {
    #[serde(default)]
    pub left: Option<String>,
    #[serde(default)]
    pub right: Option<String>,
}

fn default_resolution() -> f64 {
    0.02
}

impl Default for CollisionConfig {
    fn default() -> Self {
        CollisionConfig {
            check: None,
            resolution: default_resolution(),
            table: None,
            obstacles: Vec::new(),
            held: HeldConfig::default(),
            planner: PlannerConfig::default(),
            arms: ArmUrdfs::default(),
        }
    }
}

/// An axis-aligned box by its world corners, m.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObstacleConfig {
    /// For messages: "the straight motion collides: link 3 of `left` touches `shelf`".
    pub name: String,
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// Per role, the part its gripper carries.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HeldConfig {
    #[serde(default)]
    pub left: Option<HeldPartConfig>,
    #[serde(default)]
    pub right: Option<HeldPartConfig>,
}

/// A held part: a box or a cylinder (along its z), placed in the flange frame.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HeldPartConfig {
    pub name: String,
    /// Full edge lengths of a box, m.
    #[serde(default)]
    pub size: Option<[f64; 3]>,
    /// A cylinder's radius and length, m.
    #[serde(default)]
    pub cylinder: Option<[f64; 2]>,
    /// The part's frame in the flange frame.
    pub in_flange: PoseConfig,
}

/// The planner's settings.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// The longest tree extension per iteration, rad.
    pub step: f64,
    /// Iterations before a plan is given up.
    pub max_iterations: usize,
    /// Shortcut attempts on a found path.
    pub shortcut_attempts: usize,
    /// The planner's seed (plans are a function of the request and the seed).
    pub seed: u64,
    /// The fraction (0, 1] of each joint's velocity and acceleration limits a planned move uses.
    pub joint_limit_scale: f64,
    /// TOPP-RA's grid stages.
    pub stages: usize,
    /// Within this distance of a move's start or end (m, the tool point), the tool may touch
    /// the table, as it does where the task works; elsewhere a planned path keeps off it.
    pub end_zone: f64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            step: 0.3,
            max_iterations: 5000,
            shortcut_attempts: 200,
            seed: 1,
            joint_limit_scale: 0.5,
            stages: 400,
            end_zone: 0.05,
        }
    }
}

impl CollisionConfig {
    /// The field at fault and why.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !(positive(self.resolution) && self.resolution <= 0.2) {
            return Err((
                "resolution".into(),
                format!("{} rad is not in (0, 0.2]", self.resolution),
            ));
        }
        let boxes = self.table.iter().map(|t| ("table".to_string(), t)).chain(
            self.obstacles
                .iter()
                .enumerate()
                .map(|(i, o)| (format!("obstacles[{i}]"), o)),
        );
        for (at, b) in boxes {
            let ok =
                (0..3).all(|i| b.min[i].is_finite() && b.max[i].is_finite() && b.max[i] > b.min[i]);
            if !ok || b.min.iter().chain(&b.max).any(|v| v.abs() > 100.0) {
                return Err((
                    at,
                    format!(
                        "`{}`: needs finite min < max on every axis (within 100 m)",
                        b.name
                    ),
                ));
            }
        }
        for (role, h) in [("left", &self.held.left), ("right", &self.held.right)] {
            let Some(h) = h else { continue };
            let at = format!("held.{role}");
            match (h.size, h.cylinder) {
                (Some(s), None) if s.iter().all(|&v| positive(v) && v < 5.0) => {}
                (None, Some([r, l])) if positive(r) && positive(l) && r < 5.0 && l < 5.0 => {}
                _ => {
                    return Err((
                        at,
                        "give either `size: [x, y, z]` or `cylinder: [radius, length]`, \
                         positive and under 5 m"
                            .into(),
                    ));
                }
            }
            if !h
                .in_flange
                .xyz
                .iter()
                .chain(&h.in_flange.rpy)
                .all(|v| v.is_finite())
            {
                return Err((format!("{at}.in_flange"), "must be finite".into()));
            }
        }
        let p = &self.planner;
        let checks: [(&str, bool, String); 6] = [
            (
                "end_zone",
                p.end_zone.is_finite() && (0.0..=0.5).contains(&p.end_zone),
                format!("{} m is not in [0, 0.5]", p.end_zone),
            ),
            (
                "step",
                positive(p.step) && p.step >= self.resolution && p.step <= 3.2,
                format!("{} rad is not in [resolution, 3.2]", p.step),
            ),
            (
                "max_iterations",
                (1..=1_000_000).contains(&p.max_iterations),
                format!("{} is not in 1 ..= 1000000", p.max_iterations),
            ),
            (
                "shortcut_attempts",
                p.shortcut_attempts <= 100_000,
                format!("{} is over 100000", p.shortcut_attempts),
            ),
            (
                "joint_limit_scale",
                positive(p.joint_limit_scale) && p.joint_limit_scale <= 1.0,
                format!("{} is not in (0, 1]", p.joint_limit_scale),
            ),
            (
                "stages",
                (10..=100_000).contains(&p.stages),
                format!("{} is not in 10 ..= 100000", p.stages),
            ),
        ];
        for (field, ok, why) in checks {
            if !ok {
                return Err((format!("planner.{field}"), why));
            }
        }
        Ok(())
    }
}

/// An arm's collision model from its URDF file, `path` relative to `dir`.
pub fn arm_from_urdf(dir: &std::path::Path, path: &str) -> Result<ArmCollisionModel, String> {
    let file = dir.join(path);
    let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    let urdf =
        arm_kinematics::UrdfArm::parse(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    ArmCollisionModel::from_urdf(&urdf).map_err(|e| format!("{}: {e}", file.display()))
}

/// Whether two arm models put the flange at the same place (within 0.1 mm) over a fixed set of
/// configurations: a URDF given for a simulated arm must be the simulator's arm.
pub fn same_kinematics(a: &arm_kinematics::ArmModel, b: &arm_kinematics::ArmModel) -> bool {
    (0..32).all(|k| {
        let q = JointVector::from_fn(|j, _| ((k * 7 + j * 3) % 11) as f64 * 0.25 - 1.25);
        let (pa, pb) = (a.flange_pose(&q), b.flange_pose(&q));
        (pa.translation.vector - pb.translation.vector).norm() < 1e-4
            && pa.rotation.angle_to(&pb.rotation) < 1e-4
    })
}

/// A motion's scene: the model for who holds what, the arm's index, the other arms' states.
type Scene<'a> = (&'a CellCollisionModel, usize, Vec<(usize, JointVector)>);

/// The roles the model's arms serve, in model order.
const ROLES: [&str; 2] = ["left", "right"];

/// The guard: one collision model per combination of held parts (index: bit 0 the left arm
/// holds, bit 1 the right), the settings, and the control period planned moves are sampled at.
pub struct CellGuard {
    models: Vec<CellCollisionModel>,
    resolution: f64,
    planner: PlannerConfig,
    dt: f64,
    /// The live check's buffers (the force loop's thread is the only one that takes it).
    scratch: std::sync::Mutex<arm_collision::QueryScratch>,
}

impl std::fmt::Debug for CellGuard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CellGuard")
            .field("resolution", &self.resolution)
            .field("obstacles", &self.models[0].obstacles().len())
            .finish()
    }
}

impl CellGuard {
    /// The model of a cell whose arms stand at `bases` (world frame, by role), with the tool
    /// stack `tool`, sampled at the control period `dt` (s).
    pub fn new(
        config: &CollisionConfig,
        bases: [Pose; 2],
        tool: &ToolStack,
        dt: f64,
    ) -> Result<Self, String> {
        Self::with_arms(
            config,
            bases,
            tool,
            dt,
            [ArmCollisionModel::vs060(), ArmCollisionModel::vs060()],
        )
    }

    /// [`Self::new`] with each arm's links and joints given (from its URDF).
    pub fn with_arms(
        config: &CollisionConfig,
        bases: [Pose; 2],
        tool: &ToolStack,
        dt: f64,
        arms: [ArmCollisionModel; 2],
    ) -> Result<Self, String> {
        let mut base_model = CellCollisionModel::new();
        for ((role, base), links) in ROLES.iter().zip(bases).zip(arms) {
            base_model
                .add_arm(role, base, links, tool, ToolGeometry::lab_default())
                .map_err(|e| format!("arm `{role}`: {e}"))?;
        }
        let table = match &config.table {
            Some(t) => FixedObject::aabb(&t.name, t.min, t.max),
            None => FixedObject::aabb("table", [-0.3, -1.2, -0.05], [1.2, 1.2, 0.0]),
        };
        base_model.set_table(table).map_err(|e| e.to_string())?;
        for o in &config.obstacles {
            base_model
                .add_obstacle(FixedObject::aabb(&o.name, o.min, o.max))
                .map_err(|e| format!("obstacle `{}`: {e}", o.name))?;
        }
        let held = [&config.held.left, &config.held.right].map(|h| {
            h.as_ref().map(|h| HeldPart {
                name: h.name.clone(),
                shape: match (h.size, h.cylinder) {
                    (Some(size), _) => PartShape::Box { size },
                    (None, Some([radius, length])) => PartShape::Cylinder { radius, length },
                    (None, None) => PartShape::Box { size: [0.0; 3] },
                },
                in_flange: h.in_flange.pose(),
            })
        });
        let mut models = Vec::with_capacity(4);
        for bits in 0..4usize {
            let mut m = base_model.clone();
            for (arm, part) in held.iter().enumerate() {
                if bits & (1 << arm) != 0
                    && let Some(p) = part
                {
                    m.set_held_part(arm, Some(p.clone()))
                        .map_err(|e| format!("held part `{}`: {e}", p.name))?;
                }
            }
            models.push(m);
        }
        Ok(CellGuard {
            models,
            resolution: config.resolution,
            planner: config.planner,
            dt,
            scratch: std::sync::Mutex::new(arm_collision::QueryScratch::default()),
        })
    }

    fn arm_index(role: &str) -> Result<usize, String> {
        ROLES
            .iter()
            .position(|r| *r == role)
            .ok_or_else(|| format!("no arm `{role}` in the collision model"))
    }

    /// The model for who holds what, the arm's index, and the other arms' states: where each
    /// stands and every state its running motion still passes through.
    fn scene_for<'a>(&'a self, request: &MotionRequest) -> Result<Scene<'a>, String> {
        let arm = Self::arm_index(&request.role)?;
        let mut bits = usize::from(request.holding) << arm;
        let mut others = Vec::new();
        for o in &request.others {
            let k = Self::arm_index(&o.role)?;
            bits |= usize::from(o.holding) << k;
            others.push((k, o.q));
            if let Some(path) = &o.path {
                others.extend(path.iter().map(|q| (k, *q)));
            }
        }
        Ok((&self.models[bits], arm, others))
    }

    /// The joint states of the straight Cartesian line from `from` to `target` as the arm runs
    /// it (position interpolated, orientation slerped, each state's IK seeded by the last),
    /// no joint moving more than the resolution between states.
    fn cartesian_line(
        &self,
        model: &CellCollisionModel,
        arm: usize,
        from: &JointVector,
        target: &Pose,
    ) -> Result<Vec<JointVector>, String> {
        let kin = model.arm(arm).map_err(|e| e.to_string())?.kinematics();
        let start = kin.tool_pose(from);
        let distance = (target.translation.vector - start.translation.vector).norm();
        let angle = start.rotation.angle_to(&target.rotation);
        // A first cut of 5 mm / 0.02 rad; a step whose joints move more than the resolution
        // is split again.
        let n = ((distance / 0.005).max(angle / 0.02).ceil() as usize).clamp(1, 20_000);
        // A servo's tolerance (0.01 mm, 0.1 mrad), not a target's: each state only has to
        // follow the line as the arm's own servo IK does.
        let params = IkParams {
            restarts: 0,
            position_tolerance: 1e-5,
            orientation_tolerance: 1e-4,
            max_iterations: 300,
            ..IkParams::default()
        };
        let pose_at = |u: f64| {
            Pose::from_parts(
                start
                    .translation
                    .vector
                    .lerp(&target.translation.vector, u)
                    .into(),
                start.rotation.slerp(&target.rotation, u),
            )
        };
        let mut states = vec![*from];
        let mut u = 0.0;
        let mut du = 1.0 / n as f64;
        while u < 1.0 {
            let next = (u + du).min(1.0);
            let last = states[states.len() - 1];
            let target_pose = pose_at(next);
            // Newton steps first, as the arm's servo solves it (the simulator's `ik_near`).
            let q = kin
                .newton_steps(&target_pose, &last, 6)
                .map(Ok)
                .unwrap_or_else(|| {
                    kin.inverse_kinematics(&target_pose, &last, &params)
                        .map(|s| s.q)
                })
                .map_err(|e| {
                    format!(
                        "leaves the arm's reach {:.0} % of the way: {e}",
                        next * 100.0
                    )
                })?;
            if (q - last).amax() > self.resolution && du > 1e-6 {
                du *= 0.5;
                continue;
            }
            if (q - last).amax() > 0.2 {
                return Err(format!(
                    "passes a singularity {:.0} % of the way",
                    next * 100.0
                ));
            }
            states.push(q);
            u = next;
            du = (du * 2.0).min(1.0 / n as f64);
        }
        Ok(states)
    }
}

impl CellGuard {
    /// A free joint configuration of the target pose: the one the straight line would end in
    /// (the arm's own branch), else the closed-form branches nearest the start first.
    fn free_goal(
        &self,
        model: &CellCollisionModel,
        scene: &NearEnds<'_>,
        arm: usize,
        from: &JointVector,
        target: &Pose,
    ) -> Result<JointVector, String> {
        let kin = model.arm(arm).map_err(|e| e.to_string())?.kinematics();
        let mut candidates = Vec::new();
        if let Ok(line) = self.cartesian_line(model, arm, from, target) {
            candidates.extend(line.last().copied());
        }
        if let Some(branches) = kin.closed_form_solutions(target) {
            let mut b = branches.as_slice().to_vec();
            b.sort_by(|x, y| (x - from).norm().total_cmp(&(y - from).norm()));
            candidates.extend(b);
        }
        if candidates.is_empty() {
            let params = IkParams {
                restarts: 32,
                ..IkParams::default()
            };
            let q = kin
                .inverse_kinematics(target, from, &params)
                .map_err(|e| format!("the target is not reachable: {e}"))?
                .q;
            candidates.push(q);
        }
        let limits = kin.limits();
        let within =
            |q: &JointVector| (0..6).all(|j| limits[j].lower <= q[j] && q[j] <= limits[j].upper);
        candidates
            .iter()
            .find(|q| within(q) && scene.is_free(q))
            .copied()
            .ok_or_else(|| {
                format!(
                    "every joint solution of the target collides (the nearest: {})",
                    self.explain(model, scene.strict, &candidates[0])
                )
            })
    }

    /// Which shapes touch at `q`, by name.
    fn explain(&self, model: &CellCollisionModel, scene: &ArmScene<'_>, q: &JointVector) -> String {
        match scene.contact(q) {
            Ok(Some(c)) => format!("{} touches {}", model.describe(c.a), model.describe(c.b)),
            Ok(None) => "free".into(),
            Err(e) => e.to_string(),
        }
    }
}

/// The planner's state check: free of everything ([`Scope::ToolsMeet`]), or, with the tool
/// point within `radius` of a move's end, free of everything but the task's own contacts
/// ([`Scope::Guard`]: the tool on the table), as a straight move there would be.
struct NearEnds<'a> {
    strict: &'a ArmScene<'a>,
    relaxed: &'a ArmScene<'a>,
    kinematics: &'a arm_kinematics::ArmModel,
    ends: Vec<nalgebra::Vector3<f64>>,
    radius: f64,
}

impl NearEnds<'_> {
    fn near(&self, q: &JointVector) -> bool {
        let p = self.kinematics.tool_pose(q).translation.vector;
        self.ends.iter().any(|e| (p - e).norm() <= self.radius)
    }
}

impl Validity for NearEnds<'_> {
    fn limits(&self) -> &[arm_kinematics::JointLimits; 6] {
        self.strict.limits()
    }

    fn is_free(&self, q: &JointVector) -> bool {
        self.strict.is_free(q) || (self.near(q) && self.relaxed.is_free(q))
    }

    fn is_free_swept(&self, q: &JointVector, step: &JointVector) -> bool {
        self.strict.is_free_swept(q, step) || (self.near(q) && self.relaxed.is_free_swept(q, step))
    }

    fn explain(&self, q: &JointVector) -> String {
        self.strict.explain(q)
    }
}

/// At most this many states of a path are kept for other arms' checks.
const PATH_STATES: usize = 48;

fn thin(states: &[JointVector]) -> Arc<[JointVector]> {
    if states.len() <= PATH_STATES {
        return states.into();
    }
    let last = states.len() - 1;
    (0..PATH_STATES)
        .map(|i| states[i * last / (PATH_STATES - 1)])
        .collect()
}

impl MotionGuard for CellGuard {
    fn watch(&self, arms: &[(&str, JointVector, bool)]) -> Option<String> {
        let mut qs = [JointVector::zeros(); 2];
        let mut bits = 0usize;
        let mut seen = 0;
        for (role, q, holding) in arms {
            let Some(k) = ROLES.iter().position(|r| r == role) else {
                continue;
            };
            qs[k] = *q;
            bits |= usize::from(*holding) << k;
            seen |= 1 << k;
        }
        if seen != 0b11 {
            return None; // the model has both arms; a cell without one is not watched
        }
        let model = &self.models[bits];
        let mut scratch = self.scratch.lock().unwrap_or_else(|p| p.into_inner());
        match model.cell_contact(&qs, Scope::Guard, &mut scratch) {
            Ok(None) => None,
            Ok(Some(c)) => Some(format!(
                "{} touches {}",
                model.describe(c.a),
                model.describe(c.b)
            )),
            Err(e) => Some(format!("the collision model refused the arms' state: {e}")),
        }
    }

    fn check(&self, request: &MotionRequest) -> Result<Arc<[JointVector]>, String> {
        let (model, arm, others) = self.scene_for(request)?;
        let scene = ArmScene::new(model, arm, others)
            .map_err(|e| e.to_string())?
            .with_scope(Scope::Guard);
        let states = match &request.target {
            MotionTarget::Tool(target) => self.cartesian_line(model, arm, &request.from, target)?,
            MotionTarget::Joints(q) => vec![request.from, *q],
        };
        let mut checks = 0usize;
        for (k, pair) in states.windows(2).enumerate() {
            if !edge_free(&scene, &pair[0], &pair[1], self.resolution, &mut checks) {
                let along = |u: f64| (k as f64 + u) / (states.len() - 1) as f64 * 100.0;
                // The first state in collision from here on, sampled finer than the
                // certification's steps (the step that failed may only have come too close).
                let fine = self.resolution / 64.0;
                return Err(
                    match motion_planning::path_free(&scene, &states[k..], fine) {
                        Some((seg, q)) => {
                            let (a, b) = (states[k + seg], states[k + seg + 1]);
                            let span = (b - a).amax().max(1e-12);
                            let u = ((q - a).amax() / span).clamp(0.0, 1.0);
                            format!(
                                "collides: {} ({:.0} % of the way)",
                                self.explain(model, &scene, &q),
                                along(seg as f64 + u)
                            )
                        }
                        None => format!(
                            "collides: it passes too close to be certified free near {:.0} % of the way",
                            along(0.5)
                        ),
                    },
                );
            }
        }
        Ok(thin(&states))
    }

    fn plan(&self, request: &MotionRequest) -> Result<PlannedMotion, String> {
        let (model, arm, others) = self.scene_for(request)?;
        // The planner avoids everything, the tool's contacts with the table included, except
        // the two tools (which meet where the task brings them together), and near the move's
        // ends, where the task's own contacts are allowed as for a straight move.
        let strict = ArmScene::new(model, arm, others.clone())
            .map_err(|e| e.to_string())?
            .with_scope(Scope::ToolsMeet);
        let relaxed = ArmScene::new(model, arm, others)
            .map_err(|e| e.to_string())?
            .with_scope(Scope::Guard);
        let kin = model.arm(arm).map_err(|e| e.to_string())?.kinematics();
        let start_tool = kin.tool_pose(&request.from).translation.vector;
        let zone = |ends: Vec<nalgebra::Vector3<f64>>| NearEnds {
            strict: &strict,
            relaxed: &relaxed,
            kinematics: kin,
            ends,
            radius: self.planner.end_zone,
        };
        let goal = match &request.target {
            MotionTarget::Tool(target) => self.free_goal(
                model,
                &zone(vec![start_tool, target.translation.vector]),
                arm,
                &request.from,
                target,
            )?,
            MotionTarget::Joints(q) => *q,
        };
        let scene = zone(vec![start_tool, kin.tool_pose(&goal).translation.vector]);
        let p = &self.planner;
        let params = PlannerParams {
            step: p.step,
            resolution: self.resolution,
            max_iterations: p.max_iterations,
            seed: p.seed,
            shortcut_attempts: p.shortcut_attempts,
            speed_scale: p.joint_limit_scale,
        };
        let found = plan(&scene, &request.from, &goal, &params).map_err(|e| e.to_string())?;
        let spline =
            free_spline(&scene, &found.path, self.resolution, 4).map_err(|e| e.to_string())?;
        let limits = kin.limits();
        let vmax = JointVector::from_fn(|j, _| limits[j].velocity * p.joint_limit_scale);
        let amax = JointVector::from_fn(|j, _| limits[j].acceleration * p.joint_limit_scale);
        let timing = motion_planning::toppra_tool_speed(
            &spline.spline,
            &vmax,
            &amax,
            p.stages,
            kin,
            request.tool_speed,
        )
        .map_err(|e| format!("timing the path: {e}"))?;
        let duration = timing.duration();
        let n = (duration / self.dt).ceil() as usize;
        if n > 10_000_000 {
            return Err(format!("a {duration:.0} s trajectory is too long to run"));
        }
        let mut samples: Vec<JointVector> = (0..=n)
            .map(|k| {
                timing
                    .sample(&spline.spline, (k as f64 * self.dt).min(duration))
                    .q
            })
            .collect();
        // The spline starts and ends exactly at the path's ends; pin them against round-off.
        samples[0] = request.from;
        let last = samples.len() - 1;
        samples[last] = goal;
        let report = format!(
            "planned: {} waypoints, {:.2} s (tool at most {:.2} m/s, \
             joints at {:.0} % of their limits), {} iterations, {} state checks",
            found.path.len(),
            duration,
            request.tool_speed,
            p.joint_limit_scale * 100.0,
            found.stats.iterations,
            found.stats.checks,
        );
        Ok(PlannedMotion {
            dt: self.dt,
            path: thin(&samples),
            samples,
            report,
        })
    }
}
