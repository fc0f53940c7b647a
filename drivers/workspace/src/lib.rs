//! Workspace analysis of a two-arm cell (the paper's III-B, issue 13 §5): per arm, over a grid
//! of tool positions and a set of tool orientations, the normalised reachability and the
//! quality fields (Yoshikawa's `w`, Dubey's `P`, `w/P`) at the best closed-form solution
//! ([`field`]); the base distance `d` that maximises a shared-workspace objective
//! ([`objective`], which says why not the paper's literal "linear combination"); and the
//! paper's Fig. 3 as SVG ([`svg`]). Pure: no cell file, no clock; `bt-cell workspace` maps a
//! cell file onto it.

pub mod field;
pub mod objective;
pub mod svg;

pub use field::{
    ArmField, BestSolution, FieldError, GridSpec, NodeValue, Orientations, best_solution,
};
pub use objective::{DEFAULT_SMOOTHING, Optimum, PlacementError, Terms, TwoArms, smoothed};
