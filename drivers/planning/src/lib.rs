//! `motion-planning`: collision-free joint-space motion for the cell's arms, and its timing.
//!
//! - [`plan`] (`rrt.rs`): RRT-Connect in joint space (Kuffner & LaValle 2000), seeded and
//!   deterministic, with [`shortcut`] (`smooth.rs`) to smooth the result.
//! - [`path_free`] (`path.rs`): a path checked at a stated resolution (the largest joint step
//!   between two checked states).
//! - [`plan_prioritised`] (`bimanual.rs`): one arm, then the other against the first's timed
//!   trajectory (space-time search), and [`first_conflict`], the coordinated-mode check of two
//!   simultaneous trajectories.
//!
//! - [`CubicSpline`] (`spline.rs`) and [`toppra`] (`toppra.rs`): a C2 path through the
//!   waypoints and its time-optimal timing under joint velocity and acceleration limits.
//!
//! The state checks come from `arm-collision` through [`Validity`] (`scene.rs`), so any checker
//! (a test's box world, the cell) plugs in. See `docs/planning.md`.

mod bimanual;
mod error;
mod path;
mod rrt;
mod scene;
mod smooth;
mod spline;
mod toppra;

pub use bimanual::{
    BimanualPlan, TimedConflict, first_conflict, plan_against_trajectory, plan_prioritised,
};
pub use error::{Endpoint, PlanError};
pub use path::{TimedPath, edge_free, path_free};
pub use rrt::{Plan, PlanStats, PlannerParams, plan};
pub use scene::{ArmScene, Validity};
pub use smooth::shortcut;
pub use spline::{CubicSpline, FreeSpline, free_spline};
pub use toppra::{
    MAX_STAGES, Timing, TimingError, TrajectorySample, toppra, toppra_tool_speed, toppra_with,
    trapezoidal_duration,
};
