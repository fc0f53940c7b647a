//! What can go wrong with a planning request.

/// Which end of a request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Endpoint {
    /// The start configuration.
    Start,
    /// The goal configuration.
    Goal,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Endpoint::Start => "start",
            Endpoint::Goal => "goal",
        })
    }
}

/// A request the planner refuses, or could not solve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A parameter is not usable (non-finite, not positive, inconsistent).
    #[error("bad planner parameter: {0}")]
    BadParams(String),
    /// A joint value is NaN or infinite.
    #[error("the {which} configuration is not finite: {q:?}")]
    NonFinite {
        /// Which end.
        which: Endpoint,
        /// The values.
        q: [f64; 6],
    },
    /// A joint value outside the model's limits.
    #[error(
        "the {which} configuration has joint {index} (`{name}`) at {value} rad, outside its limits {lower} ..= {upper}"
    )]
    OutsideLimits {
        /// Which end.
        which: Endpoint,
        /// Joint index (0-based).
        index: usize,
        /// Joint name.
        name: String,
        /// The value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// The start or goal itself collides: no path can exist.
    #[error("the {which} configuration is in collision: {what}")]
    InCollision {
        /// Which end.
        which: Endpoint,
        /// What touches what.
        what: String,
    },
    /// The iteration budget ran out.
    #[error(
        "no path found in {iterations} iterations ({nodes} tree nodes); the goal may be unreachable, or raise max_iterations"
    )]
    NoPath {
        /// Iterations spent.
        iterations: usize,
        /// Nodes in the trees.
        nodes: usize,
    },
    /// The spline through a free path still collides after refining it.
    #[error(
        "the spline through the path still collides at s = {s:.4} (span {span}) after {refinements} refinements: {what}"
    )]
    SplineCollides {
        /// Path parameter.
        s: f64,
        /// The span (index of its first knot).
        span: usize,
        /// Refinements made.
        refinements: usize,
        /// What touches what.
        what: String,
    },
    /// The collision model refused a query (an unknown arm, say).
    #[error("collision model: {0}")]
    Model(String),
}
