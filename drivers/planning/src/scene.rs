//! What the planner asks of the world: is this configuration free?

use arm_collision::{CellCollisionModel, Contact, Scope};
use arm_kinematics::{JointLimits, JointVector};

use crate::PlanError;

/// A state checker for one arm. Joint limits are the planner's business, not the checker's.
pub trait Validity {
    /// The arm's joint limits.
    fn limits(&self) -> &[JointLimits; 6];
    /// Whether `q` is free of collision.
    fn is_free(&self, q: &JointVector) -> bool;
    /// Whether `q` is free with room to spare for a motion that advances by `step` (|Δq| per
    /// joint) between checked states: `true` promises that every state within half a step
    /// of `q` is free too. A checker without that knowledge may answer `is_free(q)`, and the
    /// planner's paths are then free at the checked states only.
    fn is_free_swept(&self, q: &JointVector, step: &JointVector) -> bool {
        let _ = step;
        self.is_free(q)
    }
    /// Why `q` is not free, for error messages.
    fn explain(&self, q: &JointVector) -> String;
}

/// One arm of a cell, against itself, the table, the obstacles, and other arms held still.
#[derive(Debug, Clone)]
pub struct ArmScene<'a> {
    cell: &'a CellCollisionModel,
    arm: usize,
    /// Other arms' configurations; one arm may appear several times (the states it will pass
    /// through, as a conservative stand-in for its motion).
    others: Vec<(usize, JointVector)>,
    scope: Scope,
}

impl<'a> ArmScene<'a> {
    /// `arm` of `cell`, with the other arms standing at `others` (arm index, configuration).
    pub fn new(
        cell: &'a CellCollisionModel,
        arm: usize,
        others: Vec<(usize, JointVector)>,
    ) -> Result<Self, PlanError> {
        let model_error = |e: arm_collision::CellModelError| PlanError::Model(e.to_string());
        cell.arm(arm).map_err(model_error)?;
        for (other, q) in &others {
            cell.arm(*other).map_err(model_error)?;
            if !q.iter().all(|v| v.is_finite()) {
                return Err(PlanError::Model(format!(
                    "arm {other} held at a non-finite configuration {:?}",
                    q.as_slice()
                )));
            }
        }
        Ok(ArmScene {
            cell,
            arm,
            others,
            scope: Scope::All,
        })
    }

    /// Checks the pairs of `scope` instead of all of them ([`Scope::Guard`]: the host's safety
    /// check, which lets a tool touch the table and the other tool).
    pub fn with_scope(mut self, scope: Scope) -> Self {
        self.scope = scope;
        self
    }

    /// The first contact at `q`, if any, or the collision model's refusal of the query.
    pub fn contact(&self, q: &JointVector) -> Result<Option<Contact>, PlanError> {
        self.contact_swept(q, &JointVector::zeros())
    }

    fn contact_swept(
        &self,
        q: &JointVector,
        step: &JointVector,
    ) -> Result<Option<Contact>, PlanError> {
        let others: Vec<_> = self
            .others
            .iter()
            .map(|&(o, qo)| (o, qo, JointVector::zeros()))
            .collect();
        self.cell
            .arm_collision_swept(self.arm, q, step, &others, self.scope)
            .map_err(|e| PlanError::Model(e.to_string()))
    }
}

impl Validity for ArmScene<'_> {
    fn limits(&self) -> &[JointLimits; 6] {
        self.cell.arms()[self.arm].kinematics().limits()
    }

    fn is_free(&self, q: &JointVector) -> bool {
        // A refused query (a NaN the planner let through) counts as a collision: the safe answer.
        matches!(self.contact(q), Ok(None))
    }

    fn is_free_swept(&self, q: &JointVector, step: &JointVector) -> bool {
        matches!(self.contact_swept(q, step), Ok(None))
    }

    fn explain(&self, q: &JointVector) -> String {
        match self.contact(q) {
            Ok(Some(c)) => format!("{:?} touches {:?}", c.a, c.b),
            Ok(None) => "free".into(),
            Err(e) => e.to_string(),
        }
    }
}
