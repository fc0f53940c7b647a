//! The serial-chain model: URDF-style joint data, the tool stack, and the Denso VS060.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::{DOF, Pose};

/// A URDF `<origin>`: a translation (m) and fixed-axis roll-pitch-yaw angles (rad), of a child
/// frame in its parent. The rotation is `Rz(yaw)·Ry(pitch)·Rx(roll)`, as in URDF.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Origin {
    /// Translation in the parent frame, metres.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw in radians (fixed X, Y, Z axes).
    #[serde(default)]
    pub rpy: [f64; 3],
}

impl Origin {
    /// An origin with a translation only.
    pub const fn xyz(x: f64, y: f64, z: f64) -> Self {
        Origin {
            xyz: [x, y, z],
            rpy: [0.0; 3],
        }
    }

    /// The rigid transform parent → child.
    pub fn to_isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            UnitQuaternion::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2]),
        )
    }
}

/// Position, velocity and acceleration limits of one revolute joint (rad, rad/s, rad/s²).
/// Velocity and acceleration limits are symmetric magnitudes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct JointLimits {
    /// Lower position limit, rad.
    pub lower: f64,
    /// Upper position limit, rad.
    pub upper: f64,
    /// Maximum speed, rad/s (> 0).
    pub velocity: f64,
    /// Maximum acceleration magnitude, rad/s² (> 0).
    pub acceleration: f64,
}

impl JointLimits {
    /// Symmetric position limits `±range`.
    pub const fn symmetric(range: f64, velocity: f64, acceleration: f64) -> Self {
        JointLimits {
            lower: -range,
            upper: range,
            velocity,
            acceleration,
        }
    }

    /// `q` clamped into `[lower, upper]`.
    pub fn clamp(&self, q: f64) -> f64 {
        q.clamp(self.lower, self.upper)
    }

    /// Whether `lower <= q <= upper`.
    pub fn contains(&self, q: f64) -> bool {
        q >= self.lower && q <= self.upper
    }

    /// The midpoint of the position range.
    pub fn mid(&self) -> f64 {
        0.5 * (self.lower + self.upper)
    }
}

/// One revolute joint as a URDF describes it: the joint frame's origin in the parent link frame,
/// the rotation axis in the joint frame, and the limits. The child link frame is the joint frame
/// rotated by `q` about `axis`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct JointSpec {
    /// The joint's name (used in error messages).
    pub name: String,
    /// Joint frame in the parent link frame.
    pub origin: Origin,
    /// Rotation axis in the joint frame; need not be normalised, must be non-zero.
    pub axis: [f64; 3],
    /// Limits.
    pub limits: JointLimits,
}

/// One rigid element of the tool stack (sensor, coupler, gripper, ...).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ToolSegment {
    /// What the segment is, for documentation and logs.
    pub name: String,
    /// The segment's output frame in its input frame.
    pub origin: Origin,
}

/// The tool stack from the flange to the tool point, as data: the product of its segments.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ToolStack {
    /// Segments from the flange outwards.
    pub segments: Vec<ToolSegment>,
}

impl ToolStack {
    /// No tool: the tool point is the flange.
    pub fn none() -> Self {
        ToolStack::default()
    }

    /// The lab's stack on a VS060: an ATI Gamma F/T sensor with its two couplers (0.039 m, the
    /// upper end of the 24–39 mm figure), then a Robotiq 2F-85 whose tool point is 0.144 m from
    /// the coupler, all along the flange z axis. The tool point is 0.183 m from the flange.
    pub fn lab_default() -> Self {
        ToolStack {
            segments: vec![
                ToolSegment {
                    name: "ft_sensor_and_couplers".into(),
                    origin: Origin::xyz(0.0, 0.0, 0.039),
                },
                ToolSegment {
                    name: "gripper_tool_point".into(),
                    origin: Origin::xyz(0.0, 0.0, 0.144),
                },
            ],
        }
    }

    /// Flange → tool point.
    pub fn transform(&self) -> Pose {
        self.segments
            .iter()
            .fold(Pose::identity(), |acc, s| acc * s.origin.to_isometry())
    }
}

/// Which set of VS060 joint limits to use.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
pub enum Vs060Limits {
    /// The public URDF / MoveIt limits (J5 ±120°, J6 ±360°).
    #[default]
    Urdf,
    /// The lab's narrower wrist: J5 ±1.6581 rad (±95°), J6 ±3.2288 rad (±185°).
    Lab,
}

/// An invalid model description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A joint axis is zero or not finite.
    #[error("joint `{name}`: axis {axis:?} must be a finite non-zero vector")]
    BadAxis {
        /// Joint name.
        name: String,
        /// The offending axis.
        axis: [f64; 3],
    },
    /// Limits are not finite, `lower > upper`, or a velocity/acceleration limit is not positive.
    #[error(
        "joint `{name}`: limits must be finite with lower <= upper and positive velocity and acceleration, got {limits:?}"
    )]
    BadLimits {
        /// Joint name.
        name: String,
        /// The offending limits.
        limits: JointLimits,
    },
    /// An origin or the tool transform is not finite.
    #[error("`{name}`: origin is not finite")]
    BadOrigin {
        /// Joint or tool-segment name.
        name: String,
    },
}

/// A 6-joint revolute serial chain with a tool transform. Poses are in the arm's base frame (the
/// URDF `base_link`); placing the arm in a cell is the caller's business (`world = base * pose`).
#[derive(Clone, Debug)]
pub struct ArmModel {
    pub(crate) specs: [JointSpec; DOF],
    pub(crate) origins: [Isometry3<f64>; DOF],
    pub(crate) axes: [Unit<Vector3<f64>>; DOF],
    pub(crate) limits: [JointLimits; DOF],
    pub(crate) tool: Pose,
    /// A point fixed in the base frame whatever the joint values (the shoulder).
    pub(crate) reach_anchor: Vector3<f64>,
    /// An upper bound on the distance from `reach_anchor` to the tool point.
    pub(crate) max_reach: f64,
    /// The closed-form branch decomposition, when the geometry has one (the VS060 does).
    pub(crate) decoupled: Option<crate::analytic::Decoupled>,
}

impl ArmModel {
    /// Builds a model from URDF-style joint data (base → flange) and a flange → tool transform.
    pub fn from_joints(joints: [JointSpec; DOF], tool: Pose) -> Result<Self, ModelError> {
        for j in &joints {
            Self::check_joint(j)?;
        }
        if !tool.to_homogeneous().iter().all(|x| x.is_finite()) {
            return Err(ModelError::BadOrigin {
                name: "tool".into(),
            });
        }
        let origins = std::array::from_fn(|i| joints[i].origin.to_isometry());
        let axes = std::array::from_fn(|i| Unit::new_normalize(Vector3::from(joints[i].axis)));
        let limits = std::array::from_fn(|i| joints[i].limits);
        let mut model = ArmModel {
            specs: joints,
            origins,
            axes,
            limits,
            tool,
            reach_anchor: Vector3::zeros(),
            max_reach: 0.0,
            decoupled: None,
        };
        model.update_reach();
        model.decoupled = crate::analytic::Decoupled::of(&model);
        Ok(model)
    }

    /// Checks one joint's data: a finite non-zero axis, finite limits with `lower <= upper` and
    /// positive velocity and acceleration, a finite origin.
    pub(crate) fn check_joint(j: &JointSpec) -> Result<(), ModelError> {
        let a = Vector3::from(j.axis);
        if !a.iter().all(|x| x.is_finite()) || a.norm() < 1e-12 {
            return Err(ModelError::BadAxis {
                name: j.name.clone(),
                axis: j.axis,
            });
        }
        let l = &j.limits;
        let finite = l.lower.is_finite()
            && l.upper.is_finite()
            && l.velocity.is_finite()
            && l.acceleration.is_finite();
        if !finite || l.lower > l.upper || l.velocity <= 0.0 || l.acceleration <= 0.0 {
            return Err(ModelError::BadLimits {
                name: j.name.clone(),
                limits: *l,
            });
        }
        if !j
            .origin
            .xyz
            .iter()
            .chain(&j.origin.rpy)
            .all(|x| x.is_finite())
        {
            return Err(ModelError::BadOrigin {
                name: j.name.clone(),
            });
        }
        Ok(())
    }

    /// The Denso VS060 from the public URDF (`vs060_description`), URDF limits, no tool.
    pub fn vs060() -> Self {
        Self::vs060_with_limits(Vs060Limits::Urdf)
    }

    /// The Denso VS060 with the chosen limit set, no tool.
    pub fn vs060_with_limits(limits: Vs060Limits) -> Self {
        Self::from_joints(vs060_joints(limits), Pose::identity()).expect("the VS060 data is valid")
    }

    /// The same model with another flange → tool transform.
    pub fn with_tool(mut self, tool: Pose) -> Self {
        self.tool = tool;
        self.update_reach();
        self
    }

    /// The same model with the tool transform of a tool stack.
    pub fn with_tool_stack(self, stack: &ToolStack) -> Self {
        self.with_tool(stack.transform())
    }

    /// The joint data the model was built from.
    pub fn joints(&self) -> &[JointSpec; DOF] {
        &self.specs
    }

    /// The joint limits.
    pub fn limits(&self) -> &[JointLimits; DOF] {
        &self.limits
    }

    /// The flange → tool transform.
    pub fn tool(&self) -> &Pose {
        &self.tool
    }

    /// An upper bound on the distance from the shoulder point (see [`ArmModel::shoulder`]) to the
    /// tool point, over all joint values.
    pub fn max_reach(&self) -> f64 {
        self.max_reach
    }

    /// A point of the base frame that no joint moves (the J2 origin for the VS060), from which
    /// the reach is measured.
    pub fn shoulder(&self) -> Vector3<f64> {
        self.reach_anchor
    }

    /// Whether IK can enumerate every solution branch in closed form (axes 1 and 2 meet and the
    /// wrist is spherical), which also makes [`crate::IkError::WouldViolateLimits`] exhaustive.
    pub fn has_closed_form_branches(&self) -> bool {
        self.decoupled.is_some()
    }

    /// The midpoint of every joint range (a neutral seed).
    pub fn mid_configuration(&self) -> crate::JointVector {
        crate::JointVector::from_fn(|i, _| self.limits[i].mid())
    }

    fn update_reach(&mut self) {
        // The first joint's origin is fixed in the base frame. If the second joint's origin lies
        // on the first joint's axis, it is fixed too, and it is a tighter anchor.
        let o1 = &self.origins[0];
        let t2 = self.origins[1].translation.vector;
        let on_axis = t2.cross(&self.axes[0]).norm() < 1e-12;
        let (anchor, first) = if on_axis {
            ((o1 * Translation3::from(t2)).translation.vector, 2)
        } else {
            (o1.translation.vector, 1)
        };
        let links: f64 = self.origins[first..]
            .iter()
            .map(|o| o.translation.vector.norm())
            .sum();
        self.reach_anchor = anchor;
        self.max_reach = links + self.tool.translation.vector.norm();
    }
}

/// The VS060 joint data (URDF origins and axes; limits from the MoveIt config, or the lab's).
// The limits are the published figures (6.283185, 6.283), kept as written, not 2π.
#[allow(clippy::approx_constant)]
pub fn vs060_joints(limits: Vs060Limits) -> [JointSpec; DOF] {
    let (j5, j6) = match limits {
        Vs060Limits::Urdf => (2.094395, 6.283185),
        Vs060Limits::Lab => (1.6581, 3.2288),
    };
    let z = [0.0, 0.0, 1.0];
    let y = [0.0, 1.0, 0.0];
    let joint = |i: usize, origin: Origin, axis: [f64; 3], limits: JointLimits| JointSpec {
        name: format!("joint_{i}"),
        origin,
        axis,
        limits,
    };
    [
        joint(
            1,
            Origin::xyz(0.0, 0.0, 0.1815),
            z,
            JointLimits::symmetric(2.96706, 3.927, 19.73),
        ),
        joint(
            2,
            Origin::xyz(0.0, 0.0, 0.1635),
            y,
            JointLimits::symmetric(2.094395, 2.618, 16.84),
        ),
        joint(
            3,
            Origin::xyz(0.0, 0.0, 0.305),
            y,
            JointLimits {
                lower: -2.181662,
                upper: 2.70526,
                velocity: 2.858,
                acceleration: 20.71,
            },
        ),
        joint(
            4,
            Origin::xyz(-0.010, 0.0, 0.1645),
            z,
            JointLimits::symmetric(4.712389, 3.927, 20.97),
        ),
        joint(
            5,
            Origin::xyz(0.0, 0.0, 0.1355),
            y,
            JointLimits::symmetric(j5, 3.022, 23.72),
        ),
        joint(
            6,
            Origin::xyz(0.0, 0.0, 0.070),
            z,
            JointLimits::symmetric(j6, 6.283, 33.51),
        ),
    ]
}
