//! The cell's collision model: arms placed in the world frame, each with its tool and
//! optionally a held part, the table, and fixed obstacles (boxes).
//!
//! Pairs checked:
//! - within an arm, shapes on bodies not joined by a joint (`|i − j| > 1`); the tool and a held
//!   part ride on the flange body (6), so they are checked against bodies 0–4;
//! - an arm against the table and the obstacles, except an arm's base on the table it stands on;
//! - every shape of one arm against every shape of another.
//!
//! A bounding-sphere test skips pairs that are far apart before parry's exact query runs.

use arm_kinematics::{ArmModel, IkParams, JointVector, Pose, ToolStack};
use nalgebra::{Translation3, UnitQuaternion};
use parry3d_f64::math::{Pose as GPose, Vector as GVec};
use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;

use crate::BODIES;
use crate::arm::ArmCollisionModel;
use crate::parts::{
    CellModelError, Contact, FixedObject, HeldPart, PartShape, Proximity, Scope, Where, finite_pose,
};
use crate::tool::ToolGeometry;

/// The distance between the paper's two arm bases (m); the same figure as
/// `driver_sim::ARM_BASE_DISTANCE` and `driver_mock::ARM_BASE_DISTANCE` (drift-tested).
pub const ARM_BASE_DISTANCE: f64 = 1.042;

/// The simulator's home tool pose in each arm's base frame (`SimConfig::paper`'s `home_tool`):
/// 0.35 m in front, 0.30 m up, pointing down. Position (m) and roll-pitch-yaw (rad).
pub const PAPER_HOME_TOOL: ([f64; 3], [f64; 3]) =
    ([0.35, 0.0, 0.30], [std::f64::consts::PI, 0.0, 0.0]);

/// A shape's world pose and its bounding sphere's world centre.
type PosedShape = (GPose, GVec);

#[derive(Clone)]
struct Placed {
    what: Where,
    /// Link body it rides on (tool and held part: 6, the flange).
    body: usize,
    shape: SharedShape,
    /// In the body frame (arm shapes) or the world (fixed ones).
    local: GPose,
    /// Bounding sphere centre in the shape frame, and radius.
    centre: GVec,
    radius: f64,
}

impl Placed {
    fn new(what: Where, body: usize, shape: SharedShape, local: GPose) -> Self {
        let s = shape.compute_local_bounding_sphere();
        Placed {
            what,
            body,
            shape,
            local,
            centre: s.center,
            radius: s.radius,
        }
    }
}

/// One arm of the cell.
#[derive(Clone)]
pub struct CellArm {
    /// For reports.
    pub name: String,
    base: Pose,
    links: ArmCollisionModel,
    tool: ToolGeometry,
    held: Option<HeldPart>,
    /// The kinematics with the tool point as the tool.
    kinematics: ArmModel,
    shapes: Vec<Placed>,
    /// `reach[k][b]`: the largest distance from joint k's axis to a point of body b (0 when
    /// joint k does not move body b).
    reach: [[f64; BODIES]; 6],
}

impl std::fmt::Debug for CellArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CellArm")
            .field("name", &self.name)
            .field("base", &self.base)
            .field("opening", &self.tool.opening())
            .field("held", &self.held)
            .finish()
    }
}

impl CellArm {
    /// The arm base in the world.
    pub fn base(&self) -> &Pose {
        &self.base
    }

    /// The kinematics, with the flange → tool point transform as its tool.
    pub fn kinematics(&self) -> &ArmModel {
        &self.kinematics
    }

    /// The tool geometry.
    pub fn tool(&self) -> &ToolGeometry {
        &self.tool
    }

    /// The held part, if any.
    pub fn held(&self) -> Option<&HeldPart> {
        self.held.as_ref()
    }

    /// A bound on how far any point of this arm's links, tool and held part moves, in the
    /// world and relative to any other of its bodies, while each joint `k` travels at most
    /// `travel[k]` (its total variation, rad): per body, the sum over the joints that move it
    /// of the travel times the largest distance from that joint's axis to the body, and the
    /// largest over the bodies. So along such a motion the distance of any pair the cell checks
    /// for this arm (against itself, the fixed objects or an arm at rest) changes by at most
    /// this much.
    pub fn motion_bound(&self, travel: &JointVector) -> f64 {
        let m = self.motion(travel);
        (0..BODIES).map(|b| m.body(b)).fold(0.0, f64::max)
    }

    /// The tool point's pose in the world at `q`.
    pub fn tool_pose_world(&self, q: &JointVector) -> Pose {
        self.base * self.kinematics.tool_pose(q)
    }

    fn rebuild(&mut self, arm: usize) -> Result<(), CellModelError> {
        let mut shapes = Vec::new();
        for s in self.links.shapes() {
            shapes.push(Placed::new(
                Where::Link { arm, body: s.body },
                s.body,
                s.shape.clone(),
                s.in_body,
            ));
        }
        let flange = crate::BODIES - 1;
        for (part, shape, pose) in self.tool.shapes() {
            shapes.push(Placed::new(
                Where::Tool { arm, part },
                flange,
                shape,
                GPose::from(pose),
            ));
        }
        if let Some(h) = &self.held {
            let (shape, local) = h.shape.build(&h.name)?;
            finite_pose(&h.name, &h.in_flange)?;
            shapes.push(Placed::new(
                Where::Held { arm },
                flange,
                shape,
                GPose::from(h.in_flange) * local,
            ));
        }
        // A point of body b is reached from joint k's frame origin (on its axis) through the
        // joint origins k+1 .. b-1 and then its place on the body: the sum bounds the distance.
        let offsets: Vec<f64> = self
            .kinematics
            .joints()
            .iter()
            .map(|j| nalgebra::Vector3::from(j.origin.xyz).norm())
            .collect();
        let mut reach = [[0.0f64; BODIES]; 6];
        for sh in &shapes {
            let far = sh.local.transform_point(sh.centre).length() + sh.radius;
            for (k, row) in reach.iter_mut().enumerate().take(sh.body) {
                let chain: f64 = offsets[k + 1..sh.body].iter().sum();
                row[sh.body] = row[sh.body].max(chain + far);
            }
        }
        self.reach = reach;
        self.shapes = shapes;
        Ok(())
    }

    fn motion(&self, step: &JointVector) -> Motion {
        Motion {
            reach: self.reach,
            step: std::array::from_fn(|i| step[i].abs()),
        }
    }

    /// Every shape's world pose and bounding-sphere centre at `q`.
    fn posed(&self, q: &JointVector) -> Vec<(GPose, GVec)> {
        let mut out = Vec::with_capacity(self.shapes.len());
        self.posed_into(q, &mut out);
        out
    }

    /// [`Self::posed`] into a reused buffer (no allocation once it has grown).
    fn posed_into(&self, q: &JointVector, out: &mut Vec<(GPose, GVec)>) {
        let base = GPose::from(self.base);
        let bodies = self.links.body_poses(q).map(|p| base * GPose::from(p));
        out.clear();
        out.extend(self.shapes.iter().map(|s| {
            let pose = bodies[s.body] * s.local;
            (pose, pose.transform_point(s.centre))
        }));
    }
}

/// Reused buffers for [`CellCollisionModel::cell_contact`]: once they have grown to the cell's
/// size, a query allocates nothing (the host's force loop runs it).
#[derive(Clone, Debug, Default)]
pub struct QueryScratch {
    arms: Vec<Vec<PosedShape>>,
    fixed: Vec<PosedShape>,
}

/// The collision model of a cell.
#[derive(Clone, Debug, Default)]
pub struct CellCollisionModel {
    arms: Vec<CellArm>,
    fixed: Vec<Placed>,
    /// Which `fixed` entry is the table (it carries the arms' bases).
    table: Option<usize>,
    obstacles: Vec<FixedObject>,
}

impl std::fmt::Debug for Placed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Placed").field("what", &self.what).finish()
    }
}

/// One side of a pair in a query: the posed shapes of an arm or the fixed objects, and how far
/// each body may move (for swept queries; all 0 for a plain one).
struct Side<'a> {
    shapes: &'a [Placed],
    posed: &'a [(GPose, GVec)],
    motion: Motion,
    /// Which of the task's own contacts to skip; read on the first side of a pair.
    task_contacts: TaskContacts,
}

impl<'a> Side<'a> {
    /// Shapes standing still, every pair counted.
    fn still(shapes: &'a [Placed], posed: &'a [PosedShape]) -> Self {
        Side {
            shapes,
            posed,
            motion: Motion::NONE,
            task_contacts: TaskContacts::None,
        }
    }
}

/// The contacts an assembly task makes on purpose, skipped by [`Scope::Guard`] (both) and
/// [`Scope::ToolsMeet`] (tool against tool).
#[derive(Clone, Copy, PartialEq, Eq)]
enum TaskContacts {
    None,
    ToolTool,
    Both,
}

/// A bound on how far an arm's bodies move during a joint step of `step` (|Δq| per joint):
/// `reach[k][b]` is the largest distance from joint k's axis to a point of body b.
#[derive(Clone, Copy)]
struct Motion {
    reach: [[f64; BODIES]; 6],
    step: [f64; 6],
}

impl Motion {
    const NONE: Motion = Motion {
        reach: [[0.0; BODIES]; 6],
        step: [0.0; 6],
    };

    /// How far a point of body `b` moves in the world.
    fn body(&self, b: usize) -> f64 {
        (0..b).map(|k| self.reach[k][b] * self.step[k]).sum()
    }

    /// How far a point of body `b` moves relative to body `a < b` (only joints a..b move it).
    fn relative(&self, a: usize, b: usize) -> f64 {
        (a..b).map(|k| self.reach[k][b] * self.step[k]).sum()
    }
}

/// Whether two shapes are nearer than `margin` (intersect, for a margin of 0).
fn pair_within(
    a: &Placed,
    pa: &(GPose, GVec),
    b: &Placed,
    pb: &(GPose, GVec),
    margin: f64,
) -> bool {
    if (pa.1 - pb.1).length() > a.radius + b.radius + margin {
        return false;
    }
    if margin > 0.0 {
        return pair_distance(a, pa, b, pb) < margin;
    }
    query::intersection_test(&pa.0, &*a.shape, &pb.0, &*b.shape)
        .map(|r| r.intersecting)
        // Every shape built here is supported by parry's dispatcher; an unsupported pair counts
        // as colliding, the safe answer.
        .unwrap_or(true)
}

/// The distance of two shapes if it is below `cap` (a finite cap lets parry stop early).
fn pair_distance_below(
    a: &Placed,
    pa: &(GPose, GVec),
    b: &Placed,
    pb: &(GPose, GVec),
    cap: f64,
) -> Option<f64> {
    if !cap.is_finite() {
        return Some(pair_distance(a, pa, b, pb));
    }
    match query::closest_points(&pa.0, &*a.shape, &pb.0, &*b.shape, cap) {
        Ok(query::ClosestPoints::Intersecting) => Some(0.0),
        Ok(query::ClosestPoints::WithinMargin(p, q)) => Some((p - q).length()),
        Ok(query::ClosestPoints::Disjoint) => None,
        // Unsupported pairs do not occur here (see `pair_within`); the safe answer is "touching".
        Err(_) => Some(0.0),
    }
}

fn pair_distance(a: &Placed, pa: &(GPose, GVec), b: &Placed, pb: &(GPose, GVec)) -> f64 {
    query::distance(&pa.0, &*a.shape, &pb.0, &*b.shape)
        .map(|r| r.distance)
        .unwrap_or(0.0)
}

impl CellCollisionModel {
    /// An empty cell: no arms, no table.
    pub fn new() -> Self {
        Self::default()
    }

    /// The paper's cell: two VS060 (shipped URDF) with the lab's tool, `left` at y = +0.521 m
    /// and `right` at −0.521 m facing +x, and the table, top z = 0 over x ∈ [−0.3, 1.2],
    /// y ∈ [−1.2, 1.2] (the simulator's `table.extent`), 0.05 m thick.
    pub fn paper() -> Self {
        let mut cell = Self::new();
        let y = 0.5 * ARM_BASE_DISTANCE;
        for (name, y) in [("left", y), ("right", -y)] {
            cell.add_arm(
                name,
                Pose::translation(0.0, y, 0.0),
                ArmCollisionModel::vs060(),
                &ToolStack::lab_default(),
                ToolGeometry::lab_default(),
            )
            .expect("the paper's arms are valid");
        }
        cell.set_table(FixedObject::aabb(
            "table",
            [-0.3, -1.2, -0.05],
            [1.2, 1.2, 0.0],
        ))
        .expect("the paper's table is valid");
        cell
    }

    /// Adds an arm standing at `base` (world), with its links, the tool stack its kinematics
    /// use, and the tool's shapes. Returns its index.
    pub fn add_arm(
        &mut self,
        name: &str,
        base: Pose,
        links: ArmCollisionModel,
        stack: &ToolStack,
        tool: ToolGeometry,
    ) -> Result<usize, CellModelError> {
        finite_pose(name, &base)?;
        let index = self.arms.len();
        let kinematics = links.kinematics().clone().with_tool_stack(stack);
        let mut arm = CellArm {
            name: name.into(),
            base,
            links,
            tool,
            held: None,
            kinematics,
            shapes: Vec::new(),
            reach: [[0.0; BODIES]; 6],
        };
        arm.rebuild(index)?;
        self.arms.push(arm);
        Ok(index)
    }

    fn fixed_shape(what: Where, object: &FixedObject) -> Result<Placed, CellModelError> {
        finite_pose(&object.name, &object.pose)?;
        let (shape, local) = PartShape::Box { size: object.size }.build(&object.name)?;
        Ok(Placed::new(
            what,
            0,
            shape,
            GPose::from(object.pose) * local,
        ))
    }

    /// Sets the table (an arm's base may touch it; everything else may not).
    pub fn set_table(&mut self, table: FixedObject) -> Result<(), CellModelError> {
        let placed = Self::fixed_shape(Where::Table, &table)?;
        match self.table {
            Some(i) => self.fixed[i] = placed,
            None => {
                self.table = Some(self.fixed.len());
                self.fixed.push(placed);
            }
        }
        Ok(())
    }

    /// Adds a fixed box; returns its index in [`Where::Obstacle`].
    pub fn add_obstacle(&mut self, obstacle: FixedObject) -> Result<usize, CellModelError> {
        let index = self.obstacles.len();
        self.fixed
            .push(Self::fixed_shape(Where::Obstacle(index), &obstacle)?);
        self.obstacles.push(obstacle);
        Ok(index)
    }

    /// A shape of the cell in words, for reports: `left link J3`, `left tool gripper body`,
    /// ``right held part `stick` ``, `table`, ``obstacle `wall` ``.
    pub fn describe(&self, what: Where) -> String {
        let arm = |i: usize| {
            self.arms
                .get(i)
                .map_or_else(|| format!("arm {i}"), |a| a.name.clone())
        };
        match what {
            Where::Link { arm: i, body } => {
                let link = self
                    .arms
                    .get(i)
                    .and_then(|a| a.links.body_names().get(body).cloned())
                    .unwrap_or_else(|| format!("body {body}"));
                format!("{} link {link}", arm(i))
            }
            Where::Tool { arm: i, part } => {
                let part = match part {
                    crate::ToolPart::Sensor => "F/T sensor".to_string(),
                    crate::ToolPart::GripperBody => "gripper body".to_string(),
                    crate::ToolPart::Finger(k) => format!("finger {k}"),
                };
                format!("{} tool {part}", arm(i))
            }
            Where::Held { arm: i } => match self.arms.get(i).and_then(|a| a.held.as_ref()) {
                Some(h) => format!("{} held part `{}`", arm(i), h.name),
                None => format!("{} held part", arm(i)),
            },
            Where::Table => "table".to_string(),
            Where::Obstacle(k) => self.obstacles.get(k).map_or_else(
                || format!("obstacle {k}"),
                |o| format!("obstacle `{}`", o.name),
            ),
        }
    }

    /// The obstacles, in the order added.
    pub fn obstacles(&self) -> &[FixedObject] {
        &self.obstacles
    }

    /// The arms.
    pub fn arms(&self) -> &[CellArm] {
        &self.arms
    }

    /// One arm.
    pub fn arm(&self, index: usize) -> Result<&CellArm, CellModelError> {
        self.arms.get(index).ok_or(CellModelError::NoSuchArm {
            index,
            arms: self.arms.len(),
        })
    }

    fn arm_mut(&mut self, index: usize) -> Result<&mut CellArm, CellModelError> {
        let arms = self.arms.len();
        self.arms
            .get_mut(index)
            .ok_or(CellModelError::NoSuchArm { index, arms })
    }

    /// Sets an arm's finger opening (m).
    pub fn set_finger_opening(&mut self, arm: usize, opening: f64) -> Result<(), CellModelError> {
        let a = self.arm_mut(arm)?;
        a.tool.set_opening(opening)?;
        a.rebuild(arm)
    }

    /// Attaches a part to an arm's gripper (replacing any), or detaches with `None`.
    pub fn set_held_part(
        &mut self,
        arm: usize,
        part: Option<HeldPart>,
    ) -> Result<(), CellModelError> {
        let a = self.arm_mut(arm)?;
        let before = a.held.clone();
        a.held = part;
        if let Err(e) = a.rebuild(arm) {
            a.held = before;
            a.rebuild(arm)?;
            return Err(e);
        }
        Ok(())
    }

    /// Solves an arm's IK for a tool-point pose in the world.
    pub fn inverse_kinematics(
        &self,
        arm: usize,
        world_tool: &Pose,
        seed: &JointVector,
    ) -> Result<JointVector, CellModelError> {
        let a = self.arm(arm)?;
        let in_base = a.base.inverse() * world_tool;
        let params = IkParams {
            restarts: 32,
            ..IkParams::default()
        };
        a.kinematics
            .inverse_kinematics(&in_base, seed, &params)
            .map(|s| s.q)
            .map_err(|e| CellModelError::Ik {
                arm,
                reason: e.to_string(),
            })
    }

    /// The simulator's home configuration ([`PAPER_HOME_TOOL`] in the base frame, solved from
    /// the simulator's seed), for an arm of the paper's model (both arms share it).
    pub fn paper_home(&self) -> Result<JointVector, CellModelError> {
        let a = self.arm(0)?;
        let (p, r) = PAPER_HOME_TOOL;
        let in_base = Pose::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
        );
        self.inverse_kinematics(
            0,
            &(a.base * in_base),
            &JointVector::new(0.0, 0.4, 1.5, 0.0, 1.2, 0.0),
        )
    }

    fn posed(
        &self,
        arm: usize,
        q: &JointVector,
    ) -> Result<(&CellArm, Vec<PosedShape>), CellModelError> {
        let a = self.arm(arm)?;
        if !q.iter().all(|v| v.is_finite()) {
            return Err(CellModelError::NonFiniteJoints {
                arm,
                q: std::array::from_fn(|i| q[i]),
            });
        }
        Ok((a, a.posed(q)))
    }

    fn fixed_posed(&self) -> Vec<(GPose, GVec)> {
        self.fixed
            .iter()
            .map(|s| (s.local, s.local.transform_point(s.centre)))
            .collect()
    }

    /// Visits the checked pairs between `a` and `b` (`same`: one arm with itself; `env`: `b`
    /// are the fixed objects). `visit` returns true to stop.
    fn each_pair(
        &self,
        a: &Side<'_>,
        b: &Side<'_>,
        same: bool,
        env: bool,
        mut visit: impl FnMut(usize, usize) -> bool,
    ) {
        for i in 0..a.shapes.len() {
            let start = if same { i + 1 } else { 0 };
            for j in start..b.shapes.len() {
                let (sa, sb) = (&a.shapes[i], &b.shapes[j]);
                if same && sa.body.abs_diff(sb.body) <= 1 {
                    continue;
                }
                if env && sa.body == 0 && sb.what == Where::Table {
                    continue;
                }
                // Scope::Guard: the task's own contacts (tool or held part against the table,
                // or against another arm's tool or held part) are not collisions.
                if !same
                    && a.task_contacts != TaskContacts::None
                    && sa.what.is_end_effector()
                    && (sb.what.is_end_effector()
                        || (sb.what == Where::Table && a.task_contacts == TaskContacts::Both))
                {
                    continue;
                }
                if visit(i, j) {
                    return;
                }
            }
        }
    }

    /// The first checked pair nearer than half the bound on how far the two shapes move
    /// relative to each other during the sides' steps (0 for plain queries): a state that
    /// passes is free, and so is every state within half a step of it.
    fn first_contact(&self, a: &Side<'_>, b: &Side<'_>, same: bool, env: bool) -> Option<Contact> {
        let mut hit = None;
        self.each_pair(a, b, same, env, |i, j| {
            let (ba, bb) = (a.shapes[i].body, b.shapes[j].body);
            let moved = if same {
                a.motion.relative(ba.min(bb), ba.max(bb))
            } else {
                a.motion.body(ba) + b.motion.body(bb)
            };
            let found = pair_within(
                &a.shapes[i],
                &a.posed[i],
                &b.shapes[j],
                &b.posed[j],
                0.5 * moved,
            );
            if found {
                hit = Some(Contact {
                    a: a.shapes[i].what,
                    b: b.shapes[j].what,
                });
            }
            found
        });
        hit
    }

    fn nearest(&self, a: &Side<'_>, b: &Side<'_>, same: bool, env: bool) -> Proximity {
        self.nearest_within(a, b, same, env, f64::INFINITY)
    }

    /// The nearest checked pair among those nearer than `within` (pairs whose bounding spheres
    /// are `within` apart or more are never measured); `distance` infinite and no pair when
    /// none is.
    fn nearest_within(
        &self,
        a: &Side<'_>,
        b: &Side<'_>,
        same: bool,
        env: bool,
        within: f64,
    ) -> Proximity {
        let mut best = Proximity {
            distance: within,
            between: None,
        };
        self.each_pair(a, b, same, env, |i, j| {
            let (sa, sb) = (&a.shapes[i], &b.shapes[j]);
            let bound = (a.posed[i].1 - b.posed[j].1).length() - sa.radius - sb.radius;
            if bound < best.distance
                && let Some(d) =
                    pair_distance_below(sa, &a.posed[i], sb, &b.posed[j], best.distance)
                && d < best.distance
            {
                best = Proximity {
                    distance: d,
                    between: Some(Contact {
                        a: sa.what,
                        b: sb.what,
                    }),
                };
            }
            best.distance == 0.0
        });
        if best.between.is_none() {
            best.distance = f64::INFINITY;
        }
        best
    }

    /// The first intersecting pair within one arm (links, tool, held part), if any.
    pub fn self_collision(
        &self,
        arm: usize,
        q: &JointVector,
    ) -> Result<Option<Contact>, CellModelError> {
        self.arm_collision_swept(arm, q, &JointVector::zeros(), &[], Scope::SelfOnly)
    }

    /// The first intersecting pair between an arm and the table or an obstacle, if any.
    pub fn environment_collision(
        &self,
        arm: usize,
        q: &JointVector,
    ) -> Result<Option<Contact>, CellModelError> {
        self.arm_collision_swept(arm, q, &JointVector::zeros(), &[], Scope::EnvironmentOnly)
    }

    /// The first intersecting pair between two arms, if any.
    pub fn arm_arm_collision(
        &self,
        arm_a: usize,
        qa: &JointVector,
        arm_b: usize,
        qb: &JointVector,
    ) -> Result<Option<Contact>, CellModelError> {
        let zero = JointVector::zeros();
        self.arm_collision_swept(arm_a, qa, &zero, &[(arm_b, *qb, zero)], Scope::OthersOnly)
    }

    /// One arm at `q` against itself, the environment and the other arms at the given
    /// configurations: the first contact, if any.
    pub fn arm_collision(
        &self,
        arm: usize,
        q: &JointVector,
        others: &[(usize, JointVector)],
    ) -> Result<Option<Contact>, CellModelError> {
        let zero = JointVector::zeros();
        let others: Vec<_> = others.iter().map(|&(o, qo)| (o, qo, zero)).collect();
        self.arm_collision_swept(arm, q, &zero, &others, Scope::All)
    }

    /// [`Self::arm_collision`] for a state of a motion that advances by `step` (|Δq| per
    /// joint) between checked states, the other arms by theirs (`(arm, q, step)`): a pair
    /// counts as a contact when nearer than half the bound on how far its two shapes move
    /// relative to each other in one step. So `None` means `q` is free and so is every state
    /// within half a step of it, and a motion whose checked states all pass is free all along
    /// (up to parry's ~1e-5 m accuracy). The bound adds, per joint, the step times the largest
    /// distance from that joint's axis to the body; it is conservative, and 0 steps make this
    /// the exact boolean query.
    pub fn arm_collision_swept(
        &self,
        arm: usize,
        q: &JointVector,
        step: &JointVector,
        others: &[(usize, JointVector, JointVector)],
        scope: Scope,
    ) -> Result<Option<Contact>, CellModelError> {
        if !step.iter().all(|v| v.is_finite()) {
            return Err(CellModelError::NonFiniteJoints {
                arm,
                q: std::array::from_fn(|i| step[i]),
            });
        }
        let (a, p) = self.posed(arm, q)?;
        let side = Side {
            shapes: &a.shapes,
            posed: &p,
            motion: a.motion(step),
            task_contacts: match scope {
                Scope::Guard => TaskContacts::Both,
                Scope::ToolsMeet => TaskContacts::ToolTool,
                _ => TaskContacts::None,
            },
        };
        let all = matches!(scope, Scope::All | Scope::Guard | Scope::ToolsMeet);
        if (all || scope == Scope::SelfOnly)
            && let Some(c) = self.first_contact(&side, &side, true, false)
        {
            return Ok(Some(c));
        }
        if all || scope == Scope::EnvironmentOnly {
            let fixed = self.fixed_posed();
            let env = Side::still(&self.fixed, &fixed);
            if let Some(c) = self.first_contact(&side, &env, false, true) {
                return Ok(Some(c));
            }
        }
        if all || scope == Scope::OthersOnly {
            for (other, qo, so) in others {
                if *other == arm {
                    continue;
                }
                if !so.iter().all(|v| v.is_finite()) {
                    return Err(CellModelError::NonFiniteJoints {
                        arm: *other,
                        q: std::array::from_fn(|i| so[i]),
                    });
                }
                let (b, pb) = self.posed(*other, qo)?;
                let other_side = Side {
                    shapes: &b.shapes,
                    posed: &pb,
                    motion: b.motion(so),
                    task_contacts: TaskContacts::None,
                };
                if let Some(c) = self.first_contact(&side, &other_side, false, false) {
                    return Ok(Some(c));
                }
            }
        }
        Ok(None)
    }

    /// The whole cell at one joint vector per arm, the pairs of `scope` (`All`, `Guard` or
    /// `ToolsMeet`; the others are taken as `All`): the first contact, if any. Allocates
    /// nothing once `scratch` has grown (an error message aside).
    pub fn cell_contact(
        &self,
        qs: &[JointVector],
        scope: Scope,
        scratch: &mut QueryScratch,
    ) -> Result<Option<Contact>, CellModelError> {
        if qs.len() != self.arms.len() {
            return Err(CellModelError::WrongArmCount {
                given: qs.len(),
                arms: self.arms.len(),
            });
        }
        if scratch.arms.len() < self.arms.len() {
            scratch.arms.resize_with(self.arms.len(), Vec::new);
        }
        for (i, q) in qs.iter().enumerate() {
            if !q.iter().all(|v| v.is_finite()) {
                return Err(CellModelError::NonFiniteJoints {
                    arm: i,
                    q: std::array::from_fn(|k| q[k]),
                });
            }
            self.arms[i].posed_into(q, &mut scratch.arms[i]);
        }
        scratch.fixed.clear();
        scratch.fixed.extend(
            self.fixed
                .iter()
                .map(|s| (s.local, s.local.transform_point(s.centre))),
        );
        let task_contacts = match scope {
            Scope::Guard => TaskContacts::Both,
            Scope::ToolsMeet => TaskContacts::ToolTool,
            _ => TaskContacts::None,
        };
        let env = Side::still(&self.fixed, &scratch.fixed);
        for i in 0..self.arms.len() {
            let side = Side {
                shapes: &self.arms[i].shapes,
                posed: &scratch.arms[i],
                motion: Motion::NONE,
                task_contacts,
            };
            if let Some(c) = self.first_contact(&side, &side, true, false) {
                return Ok(Some(c));
            }
            if let Some(c) = self.first_contact(&side, &env, false, true) {
                return Ok(Some(c));
            }
            for j in i + 1..self.arms.len() {
                let other = Side::still(&self.arms[j].shapes, &scratch.arms[j]);
                if let Some(c) = self.first_contact(&side, &other, false, false) {
                    return Ok(Some(c));
                }
            }
        }
        Ok(None)
    }

    /// The whole cell at one joint vector per arm: the first contact, if any.
    pub fn collision(&self, qs: &[JointVector]) -> Result<Option<Contact>, CellModelError> {
        if qs.len() != self.arms.len() {
            return Err(CellModelError::WrongArmCount {
                given: qs.len(),
                arms: self.arms.len(),
            });
        }
        for (i, q) in qs.iter().enumerate() {
            let later: Vec<(usize, JointVector)> = qs
                .iter()
                .enumerate()
                .skip(i + 1)
                .map(|(j, q)| (j, *q))
                .collect();
            if let Some(c) = self.arm_collision(i, q, &later)? {
                return Ok(Some(c));
            }
        }
        Ok(None)
    }

    /// The smallest distance within one arm over the checked pairs.
    pub fn self_distance(&self, arm: usize, q: &JointVector) -> Result<Proximity, CellModelError> {
        let (a, p) = self.posed(arm, q)?;
        let side = Side::still(&a.shapes, &p);
        Ok(self.nearest(&side, &side, true, false))
    }

    /// The smallest distance between an arm and the table or an obstacle.
    pub fn environment_distance(
        &self,
        arm: usize,
        q: &JointVector,
    ) -> Result<Proximity, CellModelError> {
        let (a, p) = self.posed(arm, q)?;
        let fixed = self.fixed_posed();
        Ok(self.nearest(
            &Side::still(&a.shapes, &p),
            &Side::still(&self.fixed, &fixed),
            false,
            true,
        ))
    }

    /// The clearance of one arm at `q`: the smallest distance over every pair
    /// [`Self::arm_collision`] checks (the arm against itself without adjacent bodies, against
    /// the table and the obstacles, and against the other arms at the given configurations),
    /// counting only pairs nearer than `within`. `distance` is infinite and `between` `None`
    /// when no pair is nearer than `within`; `within = f64::INFINITY` makes it exact. A small
    /// `within` is what makes it cheap: most pairs are dismissed by their bounding spheres
    /// before parry measures anything. [`ArmClearance`] is the same query with the fixed
    /// objects and the other arms placed once, for many queries.
    pub fn arm_clearance(
        &self,
        arm: usize,
        q: &JointVector,
        others: &[(usize, JointVector)],
        within: f64,
    ) -> Result<Proximity, CellModelError> {
        let fixed = self.fixed_posed();
        let mut posed_others = Vec::with_capacity(others.len());
        for (other, qo) in others {
            if *other != arm {
                posed_others.push((*other, self.posed(*other, qo)?.1));
            }
        }
        self.clearance_with(arm, q, &fixed, &posed_others, within)
    }

    fn clearance_with(
        &self,
        arm: usize,
        q: &JointVector,
        fixed: &[PosedShape],
        others: &[(usize, Vec<PosedShape>)],
        within: f64,
    ) -> Result<Proximity, CellModelError> {
        let (a, p) = self.posed(arm, q)?;
        let side = Side::still(&a.shapes, &p);
        let mut best = self.nearest_within(&side, &side, true, false, within);
        let cap = |best: &Proximity| best.distance.min(within);
        let env = Side::still(&self.fixed, fixed);
        let e = self.nearest_within(&side, &env, false, true, cap(&best));
        if e.distance < best.distance {
            best = e;
        }
        for (other, pb) in others {
            let b = self.arm(*other)?;
            let other_side = Side::still(&b.shapes, pb);
            let o = self.nearest_within(&side, &other_side, false, false, cap(&best));
            if o.distance < best.distance {
                best = o;
            }
        }
        Ok(best)
    }

    /// The smallest distance between two arms.
    pub fn arm_arm_distance(
        &self,
        arm_a: usize,
        qa: &JointVector,
        arm_b: usize,
        qb: &JointVector,
    ) -> Result<Proximity, CellModelError> {
        let (a, pa) = self.posed(arm_a, qa)?;
        let (b, pb) = self.posed(arm_b, qb)?;
        Ok(self.nearest(
            &Side::still(&a.shapes, &pa),
            &Side::still(&b.shapes, &pb),
            false,
            false,
        ))
    }
}

/// One arm's clearance in a cell whose other arms stand still
/// ([`CellCollisionModel::arm_clearance`]), with the fixed objects and the other arms placed
/// once: the query a planner runs many times.
#[derive(Clone)]
pub struct ArmClearance {
    cell: CellCollisionModel,
    arm: usize,
    others: Vec<(usize, JointVector)>,
    fixed: Vec<PosedShape>,
    posed_others: Vec<(usize, Vec<PosedShape>)>,
}

impl std::fmt::Debug for ArmClearance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArmClearance")
            .field("cell", &self.cell)
            .field("arm", &self.arm)
            .field("others", &self.others)
            .finish_non_exhaustive()
    }
}

impl ArmClearance {
    /// `arm` of `cell`, the other arms standing at the given configurations (an entry for
    /// `arm` itself is ignored). Errors: an arm that does not exist, a joint that is not finite.
    pub fn new(
        cell: CellCollisionModel,
        arm: usize,
        others: Vec<(usize, JointVector)>,
    ) -> Result<Self, CellModelError> {
        cell.arm(arm)?;
        let fixed = cell.fixed_posed();
        let mut posed_others = Vec::with_capacity(others.len());
        for (other, qo) in &others {
            if *other != arm {
                posed_others.push((*other, cell.posed(*other, qo)?.1));
            }
        }
        Ok(Self {
            cell,
            arm,
            others,
            fixed,
            posed_others,
        })
    }

    /// The cell.
    pub fn cell(&self) -> &CellCollisionModel {
        &self.cell
    }

    /// The arm whose clearance this is.
    pub fn arm(&self) -> usize {
        self.arm
    }

    /// The other arms and where they stand.
    pub fn others(&self) -> &[(usize, JointVector)] {
        &self.others
    }

    /// [`CellCollisionModel::arm_clearance`] of the arm at `q`.
    pub fn clearance(&self, q: &JointVector, within: f64) -> Result<Proximity, CellModelError> {
        self.cell
            .clearance_with(self.arm, q, &self.fixed, &self.posed_others, within)
    }
}
