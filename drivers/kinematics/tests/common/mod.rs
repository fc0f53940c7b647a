#![allow(dead_code)]
use arm_kinematics::{ArmModel, JointVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Uniform within the limits, shrunk by `margin` rad from each limit.
pub fn random_q(model: &ArmModel, rng: &mut ChaCha8Rng, margin: f64) -> JointVector {
    JointVector::from_fn(|i, _| {
        let l = model.limits()[i];
        rng.random_range((l.lower + margin)..(l.upper - margin))
    })
}
