//! The planner: a (1+1) evolution strategy with the 1/5 success rule and restarts
//! (Rechenberg; Auger & Hansen's restarts), over the 66 Fourier parameters, with Deb's
//! feasibility rules instead of a penalty weight ([`Evaluation::is_better_than`]).
//!
//! - Each restart draws a start around `centre` (the coefficients uniform in
//!   `±start_amplitude · v_j / N`, `v_j` the joint's speed limit; `q0 = centre`), projected to
//!   rest-to-rest.
//! - A step adds `σ · s ⊙ z` (`z` standard normal, `s` per parameter: `v_j / N` for the
//!   coefficients, a quarter of the joint's range for `q0`), projected again, and keeps the
//!   child when it is not worse. `σ` grows by `e^{0.8/3}` on a success and shrinks by
//!   `e^{−0.2/3}` on a failure, so it is stable at a 1/5 success rate.
//! - A restart ends after its budget or when `σ` falls below `1e-4`; the best over restarts wins.
//! - With the cell's collision model ([`crate::design::CollisionConstraint`]), the candidates
//!   keep clear of it at a coarse sampling; the winner must then pass
//!   [`crate::design::certify_clearance`] (the margin at the fine samples and certified in
//!   between). If it does not, the next restart's best is tried, and so on.
//!
//! Deterministic per seed: one ChaCha8 stream, no threads, no clock.

use crate::design::{ClearanceReport, DesignSetup, Evaluation, Guard, certify_clearance, evaluate};
use crate::excitation::{FourierTrajectory, project_rest_to_rest};
use arm_kinematics::{DOF, JointVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The planner's knobs.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerSettings {
    pub seed: u64,
    pub restarts: usize,
    /// Criterion evaluations per restart.
    pub evaluations_per_restart: usize,
    /// The configuration the trajectory oscillates about at the start of each restart.
    pub centre: JointVector,
    /// Start coefficients in `±start_amplitude · v_j / N`.
    pub start_amplitude: f64,
    pub base_frequency_hz: f64,
    pub harmonics: usize,
    /// Tightening of the constraints at the samples ([`crate::design::SAMPLING_GUARD`]).
    pub guard: Guard,
}

impl PlannerSettings {
    /// The paper's series (5 harmonics of 0.1 Hz), 4 restarts of 4000 evaluations, started
    /// about a configuration with the tool pointing down in front of the arm.
    pub fn paper(seed: u64) -> Self {
        Self {
            seed,
            restarts: 4,
            evaluations_per_restart: 4000,
            centre: JointVector::new(0.0, 0.3, 1.4, 0.0, 1.2, 0.0),
            start_amplitude: 0.1,
            base_frequency_hz: crate::DEFAULT_BASE_FREQUENCY_HZ,
            harmonics: crate::DEFAULT_HARMONICS,
            guard: crate::design::SAMPLING_GUARD,
        }
    }
}

/// What the planner found.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerOutcome {
    pub best: FourierTrajectory,
    pub best_evaluation: Evaluation,
    /// The first restart's start (the "initial guess").
    pub initial: FourierTrajectory,
    pub initial_evaluation: Evaluation,
    /// Each restart's best, in order.
    pub restart_bests: Vec<Evaluation>,
    pub evaluations: usize,
    /// The certified clearance of `best` (with a collision constraint).
    pub clearance: Option<ClearanceReport>,
    /// Restarts' bests, better than `best`, that failed the clearance certificate.
    pub failed_certificates: Vec<ClearanceReport>,
}

/// Why the planner could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlannerError {
    #[error("the planner needs at least one restart and one evaluation")]
    NoBudget,
    #[error("the noise σ must be finite and positive on every axis")]
    BadNoise,
    #[error("at least 12 samples per period are needed, got {0}")]
    TooFewSamples(usize),
    #[error("the series is not valid: {0}")]
    Series(#[from] crate::SeriesError),
    #[error("no restart found a trajectory that meets every constraint (best violation {0:.3e})")]
    Infeasible(f64),
    #[error("the collision constraint: {0}")]
    Collision(String),
    #[error(
        "no feasible restart's best keeps the {margin} m clearance when certified at {samples} samples per period (the nearest: {min:.4} m sampled, {certified:.4} m certified, between {between} at t = {at:.3} s)"
    )]
    NotCertified {
        margin: f64,
        samples: usize,
        min: f64,
        certified: f64,
        between: String,
        at: f64,
    },
}

/// Runs the planner.
pub fn plan(
    setup: &DesignSetup,
    settings: &PlannerSettings,
) -> Result<PlannerOutcome, PlannerError> {
    if settings.restarts == 0 || settings.evaluations_per_restart == 0 {
        return Err(PlannerError::NoBudget);
    }
    if setup.noise.weights().is_none() {
        return Err(PlannerError::BadNoise);
    }
    if setup.samples < 12 {
        return Err(PlannerError::TooFewSamples(setup.samples));
    }
    if let Some(c) = &setup.collision {
        if !(c.margin.is_finite() && c.margin >= 0.0) {
            return Err(PlannerError::Collision(format!(
                "the margin must be finite and not negative, got {}",
                c.margin
            )));
        }
        if c.stride == 0 || c.certify_samples < 2 {
            return Err(PlannerError::Collision(format!(
                "the stride must be at least 1 and the certificate's samples at least 2, got {} and {}",
                c.stride, c.certify_samples
            )));
        }
    }
    let n = settings.harmonics;
    let template = FourierTrajectory::constant(settings.base_frequency_hz, n, &settings.centre)?;
    let per = template.parameters_per_joint();
    let scale: Vec<f64> = (0..DOF * per)
        .map(|i| {
            let (j, p) = (i / per, i % per);
            let l = &setup.limits[j];
            if p == 2 * n {
                0.25 * (l.upper - l.lower)
            } else {
                l.velocity / n as f64
            }
        })
        .collect();
    let project = |x: &mut [f64]| {
        for j in 0..DOF {
            let p = &mut x[j * per..(j + 1) * per];
            let (a, rest) = p.split_at_mut(n);
            project_rest_to_rest(a, &mut rest[..n]);
        }
    };
    let to_traj = |x: &[f64]| template.with_parameters(x);

    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut bests: Vec<(FourierTrajectory, Evaluation)> = Vec::with_capacity(settings.restarts);
    let mut initial = None;
    let mut restart_bests = Vec::with_capacity(settings.restarts);
    let mut evaluations = 0;
    for _ in 0..settings.restarts {
        let mut x = template.to_parameters();
        for (i, v) in x.iter_mut().enumerate() {
            if i % per != 2 * n {
                *v = settings.start_amplitude * scale[i] * rng.random_range(-1.0..=1.0);
            }
        }
        project(&mut x);
        let Some(mut tr) = to_traj(&x) else { continue };
        let mut ev = evaluate(setup, &tr, &settings.guard);
        evaluations += 1;
        if initial.is_none() {
            initial = Some((tr.clone(), ev));
        }
        let mut sigma = 0.1;
        let mut child = x.clone();
        for _ in 1..settings.evaluations_per_restart {
            if sigma < 1e-4 {
                break;
            }
            for i in 0..child.len() {
                child[i] = x[i] + sigma * scale[i] * standard_normal(&mut rng);
            }
            project(&mut child);
            evaluations += 1;
            let Some(candidate) = to_traj(&child) else {
                sigma *= (-0.2f64 / 3.0).exp();
                continue;
            };
            let cev = evaluate(setup, &candidate, &settings.guard);
            if !ev.is_better_than(&cev) {
                x.copy_from_slice(&child);
                tr = candidate;
                ev = cev;
                sigma = (sigma * (0.8f64 / 3.0).exp()).min(1.0);
            } else {
                sigma *= (-0.2f64 / 3.0).exp();
            }
        }
        restart_bests.push(ev);
        bests.push((tr, ev));
    }
    // Best first (Deb's rule; a stable sort keeps the earlier restart on a tie).
    bests.sort_by(|(_, a), (_, b)| {
        if a.is_better_than(b) {
            std::cmp::Ordering::Less
        } else if b.is_better_than(a) {
            std::cmp::Ordering::Greater
        } else {
            std::cmp::Ordering::Equal
        }
    });
    let top = bests
        .first()
        .map(|(_, e)| *e)
        .ok_or(PlannerError::NoBudget)?;
    if !top.is_feasible() {
        return Err(PlannerError::Infeasible(top.violation));
    }
    let (initial, initial_evaluation) = initial.ok_or(PlannerError::NoBudget)?;
    let mut failed_certificates = Vec::new();
    for (tr, ev) in bests.into_iter().filter(|(_, e)| e.is_feasible()) {
        let clearance = match &setup.collision {
            None => None,
            Some(c) => {
                let r = certify_clearance(c, &tr, c.certify_samples, c.margin)
                    .map_err(|e| PlannerError::Collision(e.to_string()))?;
                if !r.holds(c.margin, c.margin) {
                    failed_certificates.push(r);
                    continue;
                }
                Some(r)
            }
        };
        return Ok(PlannerOutcome {
            best: tr,
            best_evaluation: ev,
            initial,
            initial_evaluation,
            restart_bests,
            evaluations,
            clearance,
            failed_certificates,
        });
    }
    let c = setup
        .collision
        .as_ref()
        .ok_or(PlannerError::Infeasible(top.violation))?;
    let nearest = failed_certificates
        .iter()
        .max_by(|a, b| a.certified.total_cmp(&b.certified))
        .ok_or(PlannerError::Infeasible(top.violation))?;
    Err(PlannerError::NotCertified {
        margin: c.margin,
        samples: c.certify_samples,
        min: nearest.min_sampled,
        certified: nearest.certified,
        between: nearest.between_text.clone(),
        at: nearest.at,
    })
}

/// Box–Muller (rand without rand_distr).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]: ln is finite
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
