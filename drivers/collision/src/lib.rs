//! `arm-collision`: collision models of the arms and the cell, from the collision elements of
//! the arms' URDF (the same file `arm-kinematics` reads its joints from, so there is one source
//! of geometry), placed by forward kinematics, with parry3d-f64 queries.
//!
//! - [`ArmCollisionModel`] (`arm.rs`): one arm's links. One parry shape per collision element
//!   (capsule, cylinder, sphere, box), on its moving body; a mesh is a located error.
//!   Self-collision pairs skip bodies joined by a joint (adjacent in the chain).
//! - [`ToolGeometry`] (`tool.rs`): the F/T sensor, the gripper housing and its two fingers (the
//!   opening a parameter) on the flange, sized from the tool stack.
//! - [`CellCollisionModel`] (`cell.rs`): arms placed in the cell's world frame with their tools
//!   and held parts, the table and fixed boxes; boolean and distance queries arm vs itself, vs
//!   the environment and vs another arm; [`ArmClearance`], one arm's nearest pair over all of
//!   them with the rest of the cell placed once.
//!
//! Poses are nalgebra; parry's glam types stay inside this crate.
//!
//! ```
//! use arm_collision::{ArmCollisionModel, CellCollisionModel};
//! use arm_kinematics::JointVector;
//!
//! let arm = ArmCollisionModel::vs060();
//! assert!(arm.self_collision(&JointVector::zeros()).is_none());
//! assert!(arm.self_distance(&JointVector::zeros()).distance > 0.0);
//!
//! let cell = CellCollisionModel::paper();
//! let home = cell.paper_home().unwrap();
//! assert_eq!(cell.collision(&[home, home]).unwrap(), None);
//! ```

mod arm;
mod cell;
mod parts;
mod tool;

pub use arm::{ArmCollisionModel, BODIES, BodyPair, BodyShape, CollisionModelError, SelfDistance};
pub use cell::{
    ARM_BASE_DISTANCE, ArmClearance, CellArm, CellCollisionModel, PAPER_HOME_TOOL, QueryScratch,
};
pub use parts::{
    CellModelError, Contact, FixedObject, HeldPart, PartShape, Proximity, Scope, Where,
};
pub use tool::{GripperGeometry, ToolGeometry, ToolPart};
