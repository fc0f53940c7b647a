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
use parry3d_f64::math::{Pose as GPose, Rotation as GRot, Vector as GVec};
use parry3d_f64::query;
use parry3d_f64::shape::{Cuboid, Cylinder, SharedShape};

use crate::arm::ArmCollisionModel;
use crate::tool::{ToolGeometry, ToolPart};

/// The distance between the paper's two arm bases (m); the same figure as
/// `driver_sim::ARM_BASE_DISTANCE` and `driver_mock::ARM_BASE_DISTANCE` (drift-tested).
pub const ARM_BASE_DISTANCE: f64 = 1.042;

/// The simulator's home tool pose in each arm's base frame (`SimConfig::paper`'s `home_tool`):
/// 0.35 m in front, 0.30 m up, pointing down. Position (m) and roll-pitch-yaw (rad).
pub const PAPER_HOME_TOOL: ([f64; 3], [f64; 3]) =
    ([0.35, 0.0, 0.30], [std::f64::consts::PI, 0.0, 0.0]);

/// A bad cell description or query.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CellModelError {
    /// An arm index past the arms of the cell.
    #[error("arm {index} does not exist; the cell has {arms} arms")]
    NoSuchArm {
        /// The index asked for.
        index: usize,
        /// How many arms there are.
        arms: usize,
    },
    /// A query gave a joint vector per arm, but not as many as there are arms.
    #[error("{given} joint vectors given for {arms} arms")]
    WrongArmCount {
        /// How many were given.
        given: usize,
        /// How many arms there are.
        arms: usize,
    },
    /// A joint value is NaN or infinite.
    #[error("arm {arm}: joint vector {q:?} is not finite")]
    NonFiniteJoints {
        /// The arm.
        arm: usize,
        /// The joint values.
        q: [f64; 6],
    },
    /// A finger opening outside the gripper's stroke.
    #[error("finger opening {opening} m is outside the gripper's stroke 0 ..= {max} m")]
    BadOpening {
        /// The opening asked for.
        opening: f64,
        /// The stroke.
        max: f64,
    },
    /// A shape with a size that is not positive and finite, or a pose that is not finite.
    #[error("`{name}`: {what}")]
    BadShape {
        /// The object.
        name: String,
        /// What is wrong.
        what: String,
    },
    /// A tool stack the tool geometry cannot be built from.
    #[error("tool: {0}")]
    BadTool(String),
    /// An inverse-kinematics failure while placing an arm.
    #[error("arm {arm}: {reason}")]
    Ik {
        /// The arm.
        arm: usize,
        /// Why.
        reason: String,
    },
}

/// A part's shape, in its own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PartShape {
    /// A box of this full size, centred on the frame.
    Box {
        /// Full edge lengths along x, y, z (m).
        size: [f64; 3],
    },
    /// A cylinder along z, centred on the frame.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length along z (m).
        length: f64,
    },
}

impl PartShape {
    fn build(&self, name: &str) -> Result<(SharedShape, GPose), CellModelError> {
        let bad = |what: String| CellModelError::BadShape {
            name: name.to_string(),
            what,
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        match *self {
            PartShape::Box { size } => {
                if !size.iter().all(|&v| positive(v)) {
                    return Err(bad(format!("box size {size:?} must be positive")));
                }
                let half = GVec::new(0.5 * size[0], 0.5 * size[1], 0.5 * size[2]);
                Ok((SharedShape::new(Cuboid::new(half)), GPose::IDENTITY))
            }
            PartShape::Cylinder { radius, length } => {
                if !(positive(radius) && positive(length)) {
                    return Err(bad(format!(
                        "cylinder radius {radius} and length {length} must be positive"
                    )));
                }
                // parry's cylinder is along y; ours along z.
                Ok((
                    SharedShape::new(Cylinder::new(0.5 * length, radius)),
                    GPose::from_rotation(GRot::from_rotation_x(std::f64::consts::FRAC_PI_2)),
                ))
            }
        }
    }
}

/// A part held by a gripper: it moves with the flange.
#[derive(Clone, Debug, PartialEq)]
pub struct HeldPart {
    /// For reports.
    pub name: String,
    /// Its shape.
    pub shape: PartShape,
    /// The part's frame in the flange frame.
    pub in_flange: Pose,
}

/// A fixed box in the world (the table is one).
#[derive(Clone, Debug, PartialEq)]
pub struct FixedObject {
    /// For reports.
    pub name: String,
    /// Full edge lengths (m).
    pub size: [f64; 3],
    /// The box centre's pose in the world.
    pub pose: Pose,
}

impl FixedObject {
    /// An axis-aligned box from its world corners.
    pub fn aabb(name: &str, min: [f64; 3], max: [f64; 3]) -> Self {
        FixedObject {
            name: name.into(),
            size: std::array::from_fn(|i| max[i] - min[i]),
            pose: Pose::from_parts(
                Translation3::new(
                    0.5 * (min[0] + max[0]),
                    0.5 * (min[1] + max[1]),
                    0.5 * (min[2] + max[2]),
                ),
                UnitQuaternion::identity(),
            ),
        }
    }
}

/// Which shape of the cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Where {
    /// A link body of an arm (0 the base, `i + 1` joint `i`'s child).
    Link {
        /// The arm.
        arm: usize,
        /// The body.
        body: usize,
    },
    /// A piece of an arm's tool.
    Tool {
        /// The arm.
        arm: usize,
        /// Which piece.
        part: ToolPart,
    },
    /// The part an arm holds.
    Held {
        /// The arm.
        arm: usize,
    },
    /// The table.
    Table,
    /// A fixed obstacle, by index in the order added.
    Obstacle(usize),
}

/// Two shapes that intersect.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Contact {
    /// One shape.
    pub a: Where,
    /// The other.
    pub b: Where,
}

/// The smallest distance over a set of pairs, and the pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity {
    /// Metres; 0 when touching or overlapping; `f64::INFINITY` when no pair was checked.
    pub distance: f64,
    /// The nearest pair.
    pub between: Option<Contact>,
}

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
        self.shapes = shapes;
        Ok(())
    }

    /// Every shape's world pose and bounding-sphere centre at `q`.
    fn posed(&self, q: &JointVector) -> Vec<(GPose, GVec)> {
        let base = GPose::from(self.base);
        let bodies = self.links.body_poses(q).map(|p| base * GPose::from(p));
        self.shapes
            .iter()
            .map(|s| {
                let pose = bodies[s.body] * s.local;
                (pose, pose.transform_point(s.centre))
            })
            .collect()
    }
}

fn finite_pose(name: &str, pose: &Pose) -> Result<(), CellModelError> {
    if pose.to_homogeneous().iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(CellModelError::BadShape {
            name: name.into(),
            what: "pose is not finite".into(),
        })
    }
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

/// One side of a pair in a query: the posed shapes of an arm or the fixed objects.
struct Side<'a> {
    shapes: &'a [Placed],
    posed: &'a [(GPose, GVec)],
}

fn pair_intersects(a: &Placed, pa: &(GPose, GVec), b: &Placed, pb: &(GPose, GVec)) -> bool {
    if (pa.1 - pb.1).length() > a.radius + b.radius {
        return false;
    }
    query::intersection_test(&pa.0, &*a.shape, &pb.0, &*b.shape)
        .map(|r| r.intersecting)
        // Every shape built here is supported by parry's dispatcher; an unsupported pair counts
        // as colliding, the safe answer.
        .unwrap_or(true)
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
                if visit(i, j) {
                    return;
                }
            }
        }
    }

    fn first_contact(&self, a: &Side<'_>, b: &Side<'_>, same: bool, env: bool) -> Option<Contact> {
        let mut hit = None;
        self.each_pair(a, b, same, env, |i, j| {
            let found = pair_intersects(&a.shapes[i], &a.posed[i], &b.shapes[j], &b.posed[j]);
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
        let mut best = Proximity {
            distance: f64::INFINITY,
            between: None,
        };
        self.each_pair(a, b, same, env, |i, j| {
            let (sa, sb) = (&a.shapes[i], &b.shapes[j]);
            let bound = (a.posed[i].1 - b.posed[j].1).length() - sa.radius - sb.radius;
            if bound < best.distance {
                let d = pair_distance(sa, &a.posed[i], sb, &b.posed[j]);
                if d < best.distance {
                    best = Proximity {
                        distance: d,
                        between: Some(Contact {
                            a: sa.what,
                            b: sb.what,
                        }),
                    };
                }
            }
            best.distance == 0.0
        });
        best
    }

    /// The first intersecting pair within one arm (links, tool, held part), if any.
    pub fn self_collision(
        &self,
        arm: usize,
        q: &JointVector,
    ) -> Result<Option<Contact>, CellModelError> {
        let (a, p) = self.posed(arm, q)?;
        let side = Side {
            shapes: &a.shapes,
            posed: &p,
        };
        Ok(self.first_contact(&side, &side, true, false))
    }

    /// The first intersecting pair between an arm and the table or an obstacle, if any.
    pub fn environment_collision(
        &self,
        arm: usize,
        q: &JointVector,
    ) -> Result<Option<Contact>, CellModelError> {
        let (a, p) = self.posed(arm, q)?;
        let fixed = self.fixed_posed();
        Ok(self.first_contact(
            &Side {
                shapes: &a.shapes,
                posed: &p,
            },
            &Side {
                shapes: &self.fixed,
                posed: &fixed,
            },
            false,
            true,
        ))
    }

    /// The first intersecting pair between two arms, if any.
    pub fn arm_arm_collision(
        &self,
        arm_a: usize,
        qa: &JointVector,
        arm_b: usize,
        qb: &JointVector,
    ) -> Result<Option<Contact>, CellModelError> {
        let (a, pa) = self.posed(arm_a, qa)?;
        let (b, pb) = self.posed(arm_b, qb)?;
        Ok(self.first_contact(
            &Side {
                shapes: &a.shapes,
                posed: &pa,
            },
            &Side {
                shapes: &b.shapes,
                posed: &pb,
            },
            false,
            false,
        ))
    }

    /// One arm at `q` against itself, the environment and the other arms at the given
    /// configurations: the first contact, if any. What a planner asks of each state.
    pub fn arm_collision(
        &self,
        arm: usize,
        q: &JointVector,
        others: &[(usize, JointVector)],
    ) -> Result<Option<Contact>, CellModelError> {
        if let Some(c) = self.self_collision(arm, q)? {
            return Ok(Some(c));
        }
        if let Some(c) = self.environment_collision(arm, q)? {
            return Ok(Some(c));
        }
        for (other, qo) in others {
            if *other != arm
                && let Some(c) = self.arm_arm_collision(arm, q, *other, qo)?
            {
                return Ok(Some(c));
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
        let side = Side {
            shapes: &a.shapes,
            posed: &p,
        };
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
            &Side {
                shapes: &a.shapes,
                posed: &p,
            },
            &Side {
                shapes: &self.fixed,
                posed: &fixed,
            },
            false,
            true,
        ))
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
            &Side {
                shapes: &a.shapes,
                posed: &pa,
            },
            &Side {
                shapes: &b.shapes,
                posed: &pb,
            },
            false,
            false,
        ))
    }
}
