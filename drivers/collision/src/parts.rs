//! The cell description's pieces (parts, fixed boxes, which shape is which) and the errors.

use arm_kinematics::Pose;
use nalgebra::{Translation3, UnitQuaternion};
use parry3d_f64::math::{Pose as GPose, Rotation as GRot, Vector as GVec};
use parry3d_f64::shape::{Cuboid, Cylinder, SharedShape};

use crate::tool::ToolPart;

/// Which pairs a query checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// The arm against itself, the environment and the other arms given.
    All,
    /// Only within the arm.
    SelfOnly,
    /// Only the arm against the table and the obstacles.
    EnvironmentOnly,
    /// Only the arm against the other arms given.
    OthersOnly,
    /// The host's safety check: [`Scope::All`] except the contacts an assembly task makes on
    /// purpose: an arm's tool and held part against the table, and against another arm's tool
    /// and held part. Links are checked against everything.
    Guard,
    /// A planner's check: [`Scope::All`] except an arm's tool and held part against another
    /// arm's tool and held part (where the two meet is the task's business); the tool against
    /// the table counts.
    ToolsMeet,
}

impl Where {
    /// A tool piece or a held part (what a task brings into contact).
    pub fn is_end_effector(&self) -> bool {
        matches!(self, Where::Tool { .. } | Where::Held { .. })
    }
}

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
    pub(crate) fn build(&self, name: &str) -> Result<(SharedShape, GPose), CellModelError> {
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

pub(crate) fn finite_pose(name: &str, pose: &Pose) -> Result<(), CellModelError> {
    if pose.to_homogeneous().iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(CellModelError::BadShape {
            name: name.into(),
            what: "pose is not finite".into(),
        })
    }
}
