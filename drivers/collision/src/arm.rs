//! One arm's links: shapes from its URDF's collision elements, placed by forward kinematics.

use arm_kinematics::urdf::{UrdfArm, UrdfGeometry, UrdfLocation};
use arm_kinematics::{ArmModel, DOF, JointVector, Pose, VS060_URDF};
use parry3d_f64::math::{Pose as GPose, Rotation as GRot, Vector as GVec};
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, SharedShape};

/// The number of bodies of an arm: the base and one per joint.
pub const BODIES: usize = DOF + 1;

/// A URDF whose collision geometry cannot be modelled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{location}: link `{link}`: {what}")]
pub struct CollisionModelError {
    /// The `<collision>` element.
    pub location: UrdfLocation,
    /// The body's link name.
    pub link: String,
    /// What is wrong.
    pub what: String,
}

/// One collision shape fixed to one body.
#[derive(Clone)]
pub struct BodyShape {
    /// 0 the base, `i + 1` joint `i`'s child link.
    pub body: usize,
    /// The shape in its own frame.
    pub shape: SharedShape,
    /// The shape's frame in the body's frame.
    pub in_body: GPose,
}

impl std::fmt::Debug for BodyShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BodyShape")
            .field("body", &self.body)
            .field("shape", &self.shape.shape_type())
            .field("in_body", &self.in_body)
            .finish()
    }
}

/// Two bodies that collide, by body index (`a < b`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BodyPair {
    /// The lower body index.
    pub a: usize,
    /// The higher one.
    pub b: usize,
}

/// The result of [`ArmCollisionModel::self_distance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelfDistance {
    /// The smallest distance between the shapes of any checked pair (m); 0 when touching or
    /// overlapping, `f64::INFINITY` when no pair has shapes.
    pub distance: f64,
    /// The pair it is between, if any.
    pub pair: Option<BodyPair>,
}

/// The collision model of one arm: its kinematics, its shapes and the pairs to check.
#[derive(Debug, Clone)]
pub struct ArmCollisionModel {
    kinematics: ArmModel,
    names: [String; BODIES],
    shapes: Vec<BodyShape>,
    /// Shape index pairs whose bodies are not adjacent.
    pairs: Vec<(usize, usize)>,
}

impl ArmCollisionModel {
    /// The VS060 from its shipped URDF.
    pub fn vs060() -> Self {
        let urdf = UrdfArm::parse(VS060_URDF).expect("the shipped VS060 URDF is valid");
        Self::from_urdf(&urdf).expect("the shipped VS060 URDF has only supported shapes")
    }

    /// The model of an arm read from URDF. Capsules, cylinders, spheres and boxes are exact
    /// parry shapes; a mesh is refused (approximate it with capsules in the URDF).
    pub fn from_urdf(urdf: &UrdfArm) -> Result<Self, CollisionModelError> {
        let mut shapes = Vec::new();
        for (body, link) in urdf.links.iter().enumerate() {
            for c in &link.collisions {
                let in_body = GPose::from(c.origin);
                let (shape, in_body) = match &c.geometry {
                    UrdfGeometry::Capsule { radius, length } => (
                        SharedShape::new(Capsule::new_z(0.5 * length, *radius)),
                        in_body,
                    ),
                    // parry's cylinder is along y; URDF's along z.
                    UrdfGeometry::Cylinder { radius, length } => (
                        SharedShape::new(Cylinder::new(0.5 * length, *radius)),
                        in_body
                            * GPose::from_rotation(GRot::from_rotation_x(
                                std::f64::consts::FRAC_PI_2,
                            )),
                    ),
                    UrdfGeometry::Sphere { radius } => {
                        (SharedShape::new(Ball::new(*radius)), in_body)
                    }
                    UrdfGeometry::Box { size } => (
                        SharedShape::new(Cuboid::new(GVec::new(
                            0.5 * size[0],
                            0.5 * size[1],
                            0.5 * size[2],
                        ))),
                        in_body,
                    ),
                    UrdfGeometry::Mesh { filename, .. } => {
                        return Err(CollisionModelError {
                            location: c.location,
                            link: link.name.clone(),
                            what: format!(
                                "mesh `{filename}` is not supported as collision geometry; approximate the link with capsules"
                            ),
                        });
                    }
                };
                shapes.push(BodyShape {
                    body,
                    shape,
                    in_body,
                });
            }
        }
        let mut pairs = Vec::new();
        for i in 0..shapes.len() {
            for j in i + 1..shapes.len() {
                // Bodies joined by a joint touch by construction; skip them.
                if shapes[i].body.abs_diff(shapes[j].body) > 1 {
                    pairs.push((i, j));
                }
            }
        }
        Ok(ArmCollisionModel {
            kinematics: urdf.model(),
            names: std::array::from_fn(|i| urdf.links[i].name.clone()),
            shapes,
            pairs,
        })
    }

    /// The kinematic model the shapes are placed by.
    pub fn kinematics(&self) -> &ArmModel {
        &self.kinematics
    }

    /// Body names: the base link, then each joint's child link.
    pub fn body_names(&self) -> &[String; BODIES] {
        &self.names
    }

    /// The shapes.
    pub fn shapes(&self) -> &[BodyShape] {
        &self.shapes
    }

    /// The body pairs checked for self-collision (every pair of bodies with shapes that are not
    /// joined by a joint).
    pub fn checked_body_pairs(&self) -> Vec<BodyPair> {
        let mut out: Vec<BodyPair> = self
            .pairs
            .iter()
            .map(|&(i, j)| BodyPair {
                a: self.shapes[i].body,
                b: self.shapes[j].body,
            })
            .collect();
        out.dedup();
        out
    }

    /// Every body's pose in the base frame at `q` (index 0 the base, identity).
    pub fn body_poses(&self, q: &JointVector) -> [Pose; BODIES] {
        let frames = self.kinematics.joint_frames(q);
        std::array::from_fn(|i| {
            if i == 0 {
                Pose::identity()
            } else {
                frames.links[i - 1]
            }
        })
    }

    fn shape_poses(&self, q: &JointVector) -> Vec<GPose> {
        let bodies = self.body_poses(q).map(GPose::from);
        self.shapes
            .iter()
            .map(|s| bodies[s.body] * s.in_body)
            .collect()
    }

    /// The first pair of non-adjacent bodies whose shapes intersect at `q`, if any.
    pub fn self_collision(&self, q: &JointVector) -> Option<BodyPair> {
        let poses = self.shape_poses(q);
        self.pairs.iter().find_map(|&(i, j)| {
            let (a, b) = (&self.shapes[i], &self.shapes[j]);
            let hit = query::intersection_test(&poses[i], &*a.shape, &poses[j], &*b.shape)
                .map(|r| r.intersecting)
                // Every shape built above is supported by parry's dispatcher; a new kind
                // without support counts as colliding, the safe answer.
                .unwrap_or(true);
            hit.then_some(BodyPair {
                a: a.body,
                b: b.body,
            })
        })
    }

    /// The smallest distance over the checked pairs at `q`, and the pair.
    pub fn self_distance(&self, q: &JointVector) -> SelfDistance {
        let poses = self.shape_poses(q);
        let mut best = SelfDistance {
            distance: f64::INFINITY,
            pair: None,
        };
        for &(i, j) in &self.pairs {
            let (a, b) = (&self.shapes[i], &self.shapes[j]);
            let d = query::distance(&poses[i], &*a.shape, &poses[j], &*b.shape)
                .map(|r| r.distance)
                .unwrap_or(0.0);
            if d < best.distance {
                best = SelfDistance {
                    distance: d,
                    pair: Some(BodyPair {
                        a: a.body,
                        b: b.body,
                    }),
                };
            }
        }
        best
    }

    /// The distance between two bodies' shapes at `q` (`f64::INFINITY` if one has none).
    pub fn body_distance(&self, q: &JointVector, a: usize, b: usize) -> f64 {
        let poses = self.shape_poses(q);
        let mut best = f64::INFINITY;
        for (i, si) in self.shapes.iter().enumerate().filter(|(_, s)| s.body == a) {
            for (j, sj) in self.shapes.iter().enumerate().filter(|(_, s)| s.body == b) {
                let d = query::distance(&poses[i], &*si.shape, &poses[j], &*sj.shape)
                    .map(|r| r.distance)
                    .unwrap_or(0.0);
                best = best.min(d);
            }
        }
        best
    }
}
