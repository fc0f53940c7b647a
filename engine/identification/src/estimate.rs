//! The end-effector's inertial parameters and the sensor's bias from a recording of the
//! excitation (paper III-D, issue 14 §3).
//!
//! Per sample `i`: the joint motion by [`crate::differentiate`], the sensor frame's motion
//! and gravity by [`sensor_motion`], the regressor `A_i` ([`force_control::regressor`]) and
//! the raw wrench `y_i`, so that `y_i = [A_i | I₆] x + e_i` with `x = [φ; bias]` (16 unknowns).
//!
//! **Weighted least squares, two passes.** The first solves with unit weights; its residuals
//! give each sensor axis's `σ_k`. The second weights every row by `1/σ_k` (forces and torques
//! then count alike, as noise) and its solution is the estimate. Each pass scales the stacked
//! matrix's columns to unit norm (`C = B D`, so the tolerance below does not depend on units),
//! reduces it by Householder QR (`C = Q R`; the 6N × 16 matrix is never squared) and solves
//! through the SVD of `R = U Σ Vᵀ`: `x = D V Σ⁻¹ Uᵀ Qᵀ y`. The covariance is
//! `s² (BᵀWB)⁻¹ = s² D V Σ⁻² Vᵀ D` with `s²` the weighted residual variance (≈ 1).
//!
//! **Residuals that are not white** ([`EstimationSetup::correlation_window`]): the covariance
//! above assumes white residuals. On the wall clock they are not (the servo's ripple at its
//! cycle, the stamps' jitter, model error at the motion's frequencies), and `s² (BᵀWB)⁻¹`
//! misstates the scatter. With a window `L`, the covariance is Newey–West's instead:
//! `D P S P D` with `P = V Σ⁻² Vᵀ` and `S` the long-run covariance of the per-sample scores
//! `g_i = C_iᵀ W r_i` (`C = W B D`), summed in 10-sample blocks and their products weighted by
//! Bartlett's `1 − l/(L_b + 1)` up to `L` apart (lags counted on the grid, so masked stretches
//! stay gaps).
//!
//! **Refusals** ([`Identification::check`]): a direction whose singular value is below
//! `singular_tolerance` of the largest was not excited, and the unknowns that make it up are
//! named (their components in `V`'s column above 0.2); a parameter whose standard error is
//! above `max_relative_error` of its scale (see [`Identification::relative_errors`]) was too
//! weakly excited; and a result no body can have: mass not positive, inertia about the centre
//! of mass not positive definite or its principal moments breaking the triangle inequality.

use crate::design::{UNKNOWN_NAMES, UNKNOWNS};
use crate::differentiate::{Butterworth2, differentiate};
use crate::motion::sensor_motion;
use arm_kinematics::{ArmModel, JointVector, Pose};
use driver_api::Wrench;
use force_control::{INERTIAL_PARAMETERS, InertialParameters, regressor};
use nalgebra::{DMatrix, DVector, SMatrix, SVector, Vector3};

/// One recorded period: joint positions and the raw wrench at the same instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordedSample {
    /// s, on the recording's clock.
    pub t: f64,
    pub q: JointVector,
    /// The sensor's raw reading (bias, noise and all), sensor frame.
    pub wrench: Wrench,
}

/// What a recording is interpreted with.
#[derive(Debug, Clone)]
pub struct EstimationSetup {
    pub model: ArmModel,
    pub sensor_in_flange: Pose,
    /// Gravity in the arm's base frame, m/s².
    pub gravity_in_base: Vector3<f64>,
    /// The joint positions' zero-phase low-pass, Hz (20 by default).
    pub cutoff_hz: f64,
    /// Refusal thresholds.
    pub thresholds: Thresholds,
    /// [`validate`]: low-pass the residual at this frequency (zero phase) before its RMS, Hz.
    /// `None` on the simulated cell; on the wall clock the servo's ripple at its cycle is in
    /// the residual whatever the payload, and a wrong payload shows in the excitation's band.
    pub residual_cutoff_hz: Option<f64>,
    /// `None`: the residuals are white (the simulated cell's noise at its control rate);
    /// `Some(L)`: the covariance is Newey–West's over residual correlations up to `L` s apart
    /// (see the module's doc).
    pub correlation_window: Option<f64>,
}

/// When a result is refused as not excited.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// A singular value of the column-scaled, weighted regressor below this fraction of the
    /// largest: that direction was not excited.
    pub singular_tolerance: f64,
    /// A parameter's standard error above this fraction of its scale.
    pub max_relative_error: f64,
}

impl Thresholds {
    /// 1e-6 (a well-excited plan's smallest is about 0.25, see `docs/force-control.md`) and 5 %.
    pub const DEFAULT: Thresholds = Thresholds {
        singular_tolerance: 1e-6,
        max_relative_error: 0.05,
    };
}

impl EstimationSetup {
    pub fn new(model: ArmModel, sensor_in_flange: Pose, gravity_in_base: Vector3<f64>) -> Self {
        Self {
            model,
            sensor_in_flange,
            gravity_in_base,
            cutoff_hz: 20.0,
            thresholds: Thresholds::DEFAULT,
            correlation_window: None,
            residual_cutoff_hz: None,
        }
    }
}

/// A recording that cannot be estimated from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimateError {
    #[error("the recording has {0} samples; at least 100 are needed")]
    TooFewSamples(usize),
    #[error("sample {index}: {what} is not finite")]
    NotFinite { index: usize, what: &'static str },
    #[error(
        "sample {index}: the sampling is not uniform (step {step:.6} s, the first was {dt:.6} s)"
    )]
    NotUniform { index: usize, step: f64, dt: f64 },
    #[error("the low-pass cut-off {cutoff} Hz must be in (0, {nyquist}) Hz at this sampling")]
    Cutoff { cutoff: f64, nyquist: f64 },
    #[error("the mask has {mask} entries for {samples} samples")]
    MaskLength { mask: usize, samples: usize },
    #[error("the correlation window must be finite and positive, got {0} s")]
    Window(f64),
}

/// Why an estimate is refused.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// Directions of the unknowns the recording did not excite.
    NotExcited(NotExcited),
    /// Excited, but too weakly for the threshold.
    WeaklyExcited {
        parameter: &'static str,
        relative_error: f64,
    },
    /// Not a rigid body.
    Impossible(String),
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::NotExcited(n) => write!(
                f,
                "the trajectory did not excite {} ({} of 16 directions with a singular value below the tolerance, the smallest {:.1e} of the largest)",
                n.parameters.join(", "),
                n.directions,
                n.smallest_singular_value
            ),
            Refusal::WeaklyExcited {
                parameter,
                relative_error,
            } => write!(
                f,
                "the trajectory excited {parameter} too weakly: standard error {:.1} % of its scale",
                100.0 * relative_error
            ),
            Refusal::Impossible(why) => write!(f, "physically impossible: {why}"),
        }
    }
}

/// What a recording did not excite.
#[derive(Debug, Clone, PartialEq)]
pub struct NotExcited {
    pub parameters: Vec<&'static str>,
    /// How many directions of the 16 unknowns.
    pub directions: usize,
    /// The smallest singular value over the largest.
    pub smallest_singular_value: f64,
}

/// The estimate and what it is worth.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// `[m, m·c, I_o]` (the inertia at the sensor origin).
    pub phi: SVector<f64, INERTIAL_PARAMETERS>,
    /// The sensor's bias (its offset), sensor frame.
    pub bias: Wrench,
    /// Standard error of each of the 16 unknowns (`UNKNOWN_NAMES` order); infinite for a
    /// direction that was not excited.
    pub std_errors: [f64; UNKNOWNS],
    /// The covariance of `[φ; bias]` (infinite entries are not computed: see `not_excited`).
    pub covariance: SMatrix<f64, UNKNOWNS, UNKNOWNS>,
    /// Residual σ per axis of the second pass (N, N·m).
    pub sigma: [f64; 6],
    /// The weighted residual variance `s²` (≈ 1 when the weights are right).
    pub weighted_variance: f64,
    /// The window of a Newey–West covariance, s (`None`: white residuals).
    pub correlation_window: Option<f64>,
    /// Singular values of the column-scaled weighted regressor over the largest, descending.
    pub singular_values: [f64; UNKNOWNS],
    /// The directions below the tolerance, if any, and the unknowns in their span.
    pub not_excited: Option<NotExcited>,
    pub samples: usize,
    pub thresholds: Thresholds,
}

/// The stacked problem of a recording: rows `[A_i | I₆]` and the wrenches, for the samples
/// `used` (all when `None`). Every sample is differentiated (the positions must stay uniform);
/// only the used ones become rows.
fn stack(
    rec: &[RecordedSample],
    used: Option<&[bool]>,
    setup: &EstimationSetup,
) -> Result<(DMatrix<f64>, DVector<f64>), EstimateError> {
    let n = rec.len();
    if let Some(u) = used
        && u.len() != n
    {
        return Err(EstimateError::MaskLength {
            mask: u.len(),
            samples: n,
        });
    }
    let is_used = |i: usize| used.is_none_or(|u| u[i]);
    let rows = (0..n).filter(|&i| is_used(i)).count();
    if n < 100 || rows < 100 {
        return Err(EstimateError::TooFewSamples(rows.min(n)));
    }
    for (index, s) in rec.iter().enumerate() {
        if !s.t.is_finite() {
            return Err(EstimateError::NotFinite { index, what: "t" });
        }
        if !s.q.iter().all(|v| v.is_finite()) {
            return Err(EstimateError::NotFinite { index, what: "q" });
        }
        if !s.wrench.to_vector6().iter().all(|v| v.is_finite()) {
            return Err(EstimateError::NotFinite {
                index,
                what: "the wrench",
            });
        }
    }
    let dt = rec[1].t - rec[0].t;
    for (index, w) in rec.windows(2).enumerate() {
        let step = w[1].t - w[0].t;
        if !(dt > 0.0 && (step - dt).abs() <= 1e-3 * dt) {
            return Err(EstimateError::NotUniform {
                index: index + 1,
                step,
                dt,
            });
        }
    }
    let filter =
        Butterworth2::low_pass(setup.cutoff_hz, 1.0 / dt).ok_or(EstimateError::Cutoff {
            cutoff: setup.cutoff_hz,
            nyquist: 0.5 / dt,
        })?;
    let q: Vec<JointVector> = rec.iter().map(|s| s.q).collect();
    let (qf, qd, qdd) = differentiate(&q, dt, &filter);
    let mut b = DMatrix::zeros(6 * rows, UNKNOWNS);
    let mut y = DVector::zeros(6 * rows);
    for (k, i) in (0..n).filter(|&i| is_used(i)).enumerate() {
        let a = regressor_at(setup, &qf[i], &qd[i], &qdd[i]);
        let w = rec[i].wrench.to_vector6();
        for r in 0..6 {
            for c in 0..INERTIAL_PARAMETERS {
                b[(6 * k + r, c)] = a[(r, c)];
            }
            b[(6 * k + r, INERTIAL_PARAMETERS + r)] = 1.0;
            y[6 * k + r] = w[r];
        }
    }
    Ok((b, y))
}

/// `A` at one joint state: the sensor's motion and gravity in its frame.
pub fn regressor_at(
    setup: &EstimationSetup,
    q: &JointVector,
    qd: &JointVector,
    qdd: &JointVector,
) -> force_control::Regressor {
    let (motion, rotation) = sensor_motion(&setup.model, q, qd, qdd, &setup.sensor_in_flange);
    regressor(&(rotation.inverse() * setup.gravity_in_base), &motion)
}

/// One weighted solve: `x`, the residuals, and the SVD pieces for the covariance.
struct Solve {
    x: SVector<f64, UNKNOWNS>,
    residual: DVector<f64>,
    d: SVector<f64, UNKNOWNS>,
    singular: SVector<f64, UNKNOWNS>,
    v: SMatrix<f64, UNKNOWNS, UNKNOWNS>,
}

fn solve(b: &DMatrix<f64>, y: &DVector<f64>, weights: &[f64; 6], tolerance: f64) -> Solve {
    let rows = b.nrows();
    let mut c = b.clone();
    let mut yw = y.clone();
    for i in 0..rows {
        let w = weights[i % 6];
        c.row_mut(i).scale_mut(w);
        yw[i] *= w;
    }
    let d = SVector::<f64, UNKNOWNS>::from_fn(|j, _| {
        let n = c.column(j).norm();
        if n > 0.0 { 1.0 / n } else { 1.0 }
    });
    for j in 0..UNKNOWNS {
        c.column_mut(j).scale_mut(d[j]);
    }
    let qr = c.qr();
    let r_full = qr.r();
    let r = SMatrix::<f64, UNKNOWNS, UNKNOWNS>::from_fn(|i, j| r_full[(i, j)]);
    let mut qty = yw.clone();
    qr.q_tr_mul(&mut qty);
    let qty = SVector::<f64, UNKNOWNS>::from_fn(|i, _| qty[i]);
    let svd = r.svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let s = svd.singular_values;
    let smax = s.max();
    let uty = u.transpose() * qty;
    let z = SVector::<f64, UNKNOWNS>::from_fn(|i, _| {
        if s[i] > tolerance * smax {
            uty[i] / s[i]
        } else {
            0.0
        }
    });
    let x_scaled = vt.transpose() * z;
    let x = x_scaled.component_mul(&d);
    let residual = y - b * DVector::from_column_slice(x.as_slice());
    Solve {
        x,
        residual,
        d,
        singular: s,
        v: vt.transpose(),
    }
}

/// Samples per block of the long-run covariance's scores.
const SCORE_BLOCK: usize = 10;

/// `S`, the long-run covariance of the scores `g_k = C_kᵀ W r_k` (Newey–West, Bartlett
/// weights, in blocks of [`SCORE_BLOCK`] grid samples; `index[k]` is row block `k`'s sample).
fn long_run_scores(
    b: &DMatrix<f64>,
    solve: &Solve,
    weights: &[f64; 6],
    index: &[usize],
    window: f64,
    dt: f64,
) -> SMatrix<f64, UNKNOWNS, UNKNOWNS> {
    let blocks = index.last().map_or(0, |&i| i / SCORE_BLOCK + 1);
    let mut g = vec![SVector::<f64, UNKNOWNS>::zeros(); blocks];
    for (k, &i) in index.iter().enumerate() {
        let sum = &mut g[i / SCORE_BLOCK];
        for (r, w) in weights.iter().enumerate() {
            let row = 6 * k + r;
            let e = w * w * solve.residual[row];
            for c in 0..UNKNOWNS {
                sum[c] += b[(row, c)] * solve.d[c] * e;
            }
        }
    }
    let lags = (window / (dt * SCORE_BLOCK as f64)).ceil().max(1.0) as usize;
    let mut s = SMatrix::<f64, UNKNOWNS, UNKNOWNS>::zeros();
    for (a, ga) in g.iter().enumerate() {
        s += ga * ga.transpose();
        for l in 1..=lags.min(a) {
            let w = 1.0 - l as f64 / (lags + 1) as f64;
            let gb = &g[a - l];
            s += (ga * gb.transpose() + gb * ga.transpose()) * w;
        }
    }
    s
}

/// Per-axis RMS of stacked residuals (`6N`, axis `i % 6`).
fn axis_rms(r: &DVector<f64>, dof_correction: f64) -> [f64; 6] {
    let n = (r.len() / 6) as f64;
    std::array::from_fn(|k| {
        let ss: f64 = r.iter().skip(k).step_by(6).map(|v| v * v).sum();
        (ss / (n - dof_correction).max(1.0)).sqrt()
    })
}

/// Estimates `φ` and the bias from a recording.
pub fn estimate(
    rec: &[RecordedSample],
    setup: &EstimationSetup,
) -> Result<Identification, EstimateError> {
    estimate_masked(rec, None, setup)
}

/// [`estimate`] from the samples `used` only (all when `None`): a wall-clock recording masks
/// the samples around its gaps ([`crate::resample`]). The positions of every sample are still
/// differentiated, so the sampling stays uniform.
pub fn estimate_masked(
    rec: &[RecordedSample],
    used: Option<&[bool]>,
    setup: &EstimationSetup,
) -> Result<Identification, EstimateError> {
    if let Some(w) = setup.correlation_window
        && !(w.is_finite() && w > 0.0)
    {
        return Err(EstimateError::Window(w));
    }
    let (b, y) = stack(rec, used, setup)?;
    let tol = setup.thresholds.singular_tolerance;
    let first = solve(&b, &y, &[1.0; 6], tol);
    // 16 unknowns over 6 axes: each axis's share of the degrees of freedom.
    let sigma0 = axis_rms(&first.residual, UNKNOWNS as f64 / 6.0);
    // A noise-free axis (a test) would get an infinite weight: floor it.
    let floor = sigma0.iter().cloned().fold(0.0, f64::max) * 1e-9 + f64::MIN_POSITIVE;
    let weights = sigma0.map(|s| 1.0 / s.max(floor));
    let second = solve(&b, &y, &weights, tol);
    let rows = y.len() as f64;
    let weighted_variance = second
        .residual
        .iter()
        .enumerate()
        .map(|(i, r)| (r * weights[i % 6]).powi(2))
        .sum::<f64>()
        / (rows - UNKNOWNS as f64).max(1.0);
    let smax = second.singular.max();
    // Descending, with their columns of V.
    let mut order: Vec<usize> = (0..UNKNOWNS).collect();
    order.sort_by(|&i, &j| second.singular[j].total_cmp(&second.singular[i]));
    let singular_values = std::array::from_fn(|k| second.singular[order[k]] / smax);
    // The unknowns that have a share (a projection of norm above 0.2) in the span of the
    // unexcited directions: within a null space of several dimensions the SVD's basis is
    // arbitrary, so the span, not each vector, says what is missing.
    let mut null_projection = SVector::<f64, UNKNOWNS>::zeros();
    let mut directions = 0;
    let mut smallest = f64::INFINITY;
    let mut cov_scaled = SMatrix::<f64, UNKNOWNS, UNKNOWNS>::zeros();
    for k in 0..UNKNOWNS {
        let s = second.singular[k];
        let v = second.v.column(k);
        if s <= tol * smax {
            directions += 1;
            smallest = smallest.min(s / smax);
            null_projection += v.component_mul(&v);
        } else {
            cov_scaled += v * v.transpose() / (s * s);
        }
    }
    let unexcited: [bool; UNKNOWNS] = std::array::from_fn(|i| null_projection[i].sqrt() > 0.2);
    let not_excited = (directions > 0).then(|| NotExcited {
        parameters: (0..UNKNOWNS)
            .filter(|&i| unexcited[i])
            .map(|i| UNKNOWN_NAMES[i])
            .collect(),
        directions,
        smallest_singular_value: smallest,
    });
    let cov_z = match setup.correlation_window {
        None => cov_scaled * weighted_variance,
        Some(window) => {
            // Which grid sample each row block is, for the lags.
            let index: Vec<usize> = (0..rec.len())
                .filter(|&i| used.is_none_or(|u| u[i]))
                .collect();
            let dt = rec[1].t - rec[0].t;
            let s = long_run_scores(&b, &second, &weights, &index, window, dt);
            cov_scaled * s * cov_scaled
        }
    };
    let covariance = SMatrix::<f64, UNKNOWNS, UNKNOWNS>::from_fn(|i, j| {
        cov_z[(i, j)] * second.d[i] * second.d[j]
    });
    let std_errors = std::array::from_fn(|i| {
        if unexcited[i] {
            f64::INFINITY
        } else {
            covariance[(i, i)].max(0.0).sqrt()
        }
    });
    let x = second.x;
    Ok(Identification {
        phi: x.fixed_rows::<INERTIAL_PARAMETERS>(0).into_owned(),
        bias: Wrench::new(
            Vector3::new(x[10], x[11], x[12]),
            Vector3::new(x[13], x[14], x[15]),
        ),
        std_errors,
        covariance,
        sigma: axis_rms(&second.residual, UNKNOWNS as f64 / 6.0),
        weighted_variance,
        correlation_window: setup.correlation_window,
        singular_values,
        not_excited,
        samples: y.len() / 6,
        thresholds: setup.thresholds,
    })
}

impl Identification {
    /// The parameters as a person states them; `None` when the mass is not positive.
    pub fn parameters(&self) -> Option<InertialParameters> {
        InertialParameters::from_vector(&self.phi)
    }

    /// Each inertial parameter's standard error over its scale: the mass over `|m|`; a first
    /// moment over `m·max(|c|, 1 cm)`; an entry of `I_o` over `max(tr I_o / 3, m·(1 cm)²)`.
    /// The floors keep a centre of mass at the sensor origin from reading as unexcited.
    pub fn relative_errors(&self) -> [f64; INERTIAL_PARAMETERS] {
        let m = self.phi[0].abs().max(1e-9);
        let c = Vector3::new(self.phi[1], self.phi[2], self.phi[3]) / m;
        let moment = m * c.norm().max(0.01);
        let inertia = ((self.phi[4] + self.phi[7] + self.phi[9]) / 3.0).max(m * 1e-4);
        std::array::from_fn(|i| {
            let scale = match i {
                0 => m,
                1..=3 => moment,
                _ => inertia,
            };
            self.std_errors[i] / scale
        })
    }

    /// Every reason to refuse this result; empty when it stands.
    pub fn refusals(&self) -> Vec<Refusal> {
        let mut out: Vec<Refusal> = self
            .not_excited
            .iter()
            .map(|n| Refusal::NotExcited(n.clone()))
            .collect();
        let named = |name: &str| {
            self.not_excited
                .as_ref()
                .is_some_and(|n| n.parameters.contains(&name))
        };
        for (i, r) in self.relative_errors().iter().enumerate() {
            // NaN counts as too weak.
            if (r.is_nan() || *r > self.thresholds.max_relative_error) && !named(UNKNOWN_NAMES[i]) {
                out.push(Refusal::WeaklyExcited {
                    parameter: UNKNOWN_NAMES[i],
                    relative_error: *r,
                });
            }
        }
        match self.parameters() {
            None => out.push(Refusal::Impossible(format!(
                "mass {:.4} kg is not positive",
                self.phi[0]
            ))),
            Some(p) => {
                if let Err(why) = p.check_physical() {
                    out.push(Refusal::Impossible(why));
                }
            }
        }
        out
    }

    /// `Ok` when nothing refuses it.
    pub fn check(&self) -> Result<InertialParameters, Vec<Refusal>> {
        let r = self.refusals();
        match (r.is_empty(), self.parameters()) {
            (true, Some(p)) => Ok(p),
            _ => Err(r),
        }
    }

    /// The payload section a cell file reads (`devices.<role>.payload`), with the bias and
    /// the standard errors as comments. `header` lines are written as comments first.
    pub fn to_yaml(&self, p: &InertialParameters, header: &[String]) -> String {
        let i = &p.inertia_at_com;
        let mut s = String::new();
        for h in header {
            s += &format!("# {h}\n");
        }
        s += "# Sensor frame; the centre of mass in m, the inertia about it in kg·m²\n";
        s += "# ([Ixx, Iyy, Izz, Ixy, Ixz, Iyz]).\n";
        s += "payload:\n";
        s += &format!("  mass: {:.6}\n", p.mass);
        s += &format!("  com: [{:.6}, {:.6}, {:.6}]\n", p.com.x, p.com.y, p.com.z);
        s += &format!(
            "  inertia: [{:.6e}, {:.6e}, {:.6e}, {:.6e}, {:.6e}, {:.6e}]\n",
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 2)]
        );
        let b = &self.bias;
        s += &format!(
            "# sensor bias: force [{:.4}, {:.4}, {:.4}] N, torque [{:.5}, {:.5}, {:.5}] N·m\n",
            b.force.x, b.force.y, b.force.z, b.torque.x, b.torque.y, b.torque.z
        );
        s += &format!(
            "# residual σ per axis: [{:.4}, {:.4}, {:.4}] N, [{:.2e}, {:.2e}, {:.2e}] N·m; {} samples\n",
            self.sigma[0],
            self.sigma[1],
            self.sigma[2],
            self.sigma[3],
            self.sigma[4],
            self.sigma[5],
            self.samples
        );
        s += &match self.correlation_window {
            None => "# standard errors (white residuals; φ = [m, m·c, I at the sensor origin], then the bias):\n".to_string(),
            Some(w) => format!("# standard errors (Newey–West over {w} s; φ = [m, m·c, I at the sensor origin], then the bias):\n"),
        };
        for (k, name) in UNKNOWN_NAMES.iter().enumerate() {
            let v = if k < INERTIAL_PARAMETERS {
                self.phi[k]
            } else {
                b.to_vector6()[k - INERTIAL_PARAMETERS]
            };
            s += &format!("#   {name:8} {v:+.6e} ± {:.2e}\n", self.std_errors[k]);
        }
        s
    }
}

/// How well a given payload predicts a recording (a second, different trajectory): the
/// residual after the best constant bias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Validation {
    /// The bias fitted with the payload held fixed.
    pub bias: Wrench,
    pub force_rms: f64,
    pub torque_rms: f64,
    pub force_max: f64,
    pub torque_max: f64,
    pub samples: usize,
}

/// The measured wrench less the payload's predicted one, less its mean: what the payload
/// does not explain.
pub fn validate(
    rec: &[RecordedSample],
    setup: &EstimationSetup,
    payload: &InertialParameters,
) -> Result<Validation, EstimateError> {
    validate_masked(rec, None, setup, payload)
}

/// [`validate`] over the samples `used` only (all when `None`).
pub fn validate_masked(
    rec: &[RecordedSample],
    used: Option<&[bool]>,
    setup: &EstimationSetup,
    payload: &InertialParameters,
) -> Result<Validation, EstimateError> {
    // With a residual low-pass every sample is a row (the filter needs the whole sequence);
    // the statistics are over the used ones.
    let rows = if setup.residual_cutoff_hz.is_some() {
        None
    } else {
        used
    };
    let (b, y) = stack(rec, rows, setup)?;
    if let Some(u) = used {
        if u.len() != rec.len() {
            return Err(EstimateError::MaskLength {
                mask: u.len(),
                samples: rec.len(),
            });
        }
        let count = u.iter().filter(|x| **x).count();
        if count < 100 {
            return Err(EstimateError::TooFewSamples(count));
        }
    }
    let phi = payload.to_vector();
    let n = y.len() / 6;
    let mut r = vec![SVector::<f64, 6>::zeros(); n];
    for (i, ri) in r.iter_mut().enumerate() {
        for k in 0..6 {
            let row = 6 * i + k;
            let predicted: f64 = (0..INERTIAL_PARAMETERS).map(|c| b[(row, c)] * phi[c]).sum();
            ri[k] = y[row] - predicted;
        }
    }
    let keep: Vec<bool> = match (rows, used) {
        (None, Some(u)) => u.to_vec(),
        _ => vec![true; n],
    };
    if let Some(fc) = setup.residual_cutoff_hz {
        let dt = rec[1].t - rec[0].t;
        let filter = Butterworth2::low_pass(fc, 1.0 / dt).ok_or(EstimateError::Cutoff {
            cutoff: fc,
            nyquist: 0.5 / dt,
        })?;
        let mut column = vec![0.0; n];
        for k in 0..6 {
            for (c, ri) in column.iter_mut().zip(&r) {
                *c = ri[k];
            }
            filter.filtfilt(&mut column);
            for (ri, c) in r.iter_mut().zip(&column) {
                ri[k] = *c;
            }
        }
    }
    let kept = keep.iter().filter(|k| **k).count().max(1);
    let mut mean = SVector::<f64, 6>::zeros();
    for (ri, _) in r.iter().zip(&keep).filter(|(_, k)| **k) {
        mean += *ri;
    }
    mean /= kept as f64;
    let (mut fs, mut ts, mut fm, mut tm) = (0.0, 0.0, 0.0f64, 0.0f64);
    for (ri, _) in r.iter().zip(&keep).filter(|(_, k)| **k) {
        let d = ri - mean;
        let f = d.fixed_rows::<3>(0).norm();
        let t = d.fixed_rows::<3>(3).norm();
        fs += f * f;
        ts += t * t;
        fm = fm.max(f);
        tm = tm.max(t);
    }
    Ok(Validation {
        bias: Wrench::from_vector6(&mean),
        force_rms: (fs / kept as f64).sqrt(),
        torque_rms: (ts / kept as f64).sqrt(),
        force_max: fm,
        torque_max: tm,
        samples: kept,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::{FourierTrajectory, JointSeries};
    use crate::motion::{GRAVITY_IN_BASE, sensor_on_flange_axis};
    use arm_kinematics::{ToolStack, Vs060Limits};
    use nalgebra::Matrix3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn setup() -> EstimationSetup {
        let model = ArmModel::vs060_with_limits(Vs060Limits::Lab)
            .with_tool_stack(&ToolStack::lab_default());
        EstimationSetup::new(model, sensor_on_flange_axis(0.024), GRAVITY_IN_BASE)
    }

    /// Every joint moving, from rest to rest, moderate amplitudes.
    fn trajectory(rng: &mut ChaCha8Rng) -> FourierTrajectory {
        let q0 = [0.0, 0.3, 1.4, 0.0, 1.0, 0.0];
        let joints = std::array::from_fn(|j| JointSeries {
            a: (0..5).map(|_| rng.random_range(-0.3..0.3)).collect(),
            b: (0..5).map(|_| rng.random_range(-0.3..0.3)).collect(),
            q0: q0[j],
        });
        let mut t = FourierTrajectory::new(0.1, 5, joints).unwrap();
        t.make_rest_to_rest();
        t
    }

    fn body() -> InertialParameters {
        InertialParameters {
            mass: 1.2,
            com: Vector3::new(0.01, -0.02, 0.08),
            inertia_at_com: Matrix3::new(
                4.0e-3, 2.0e-4, -1.0e-4, //
                2.0e-4, 3.5e-3, 1.5e-4, //
                -1.0e-4, 1.5e-4, 2.0e-3,
            ),
        }
    }

    /// A recording of the exact wrench of `p` plus a bias and white noise of `sigma`.
    fn record(p: &InertialParameters, sigma: [f64; 6], seed: u64) -> Vec<RecordedSample> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let tr = trajectory(&mut ChaCha8Rng::seed_from_u64(99));
        let s = setup();
        let bias = SVector::<f64, 6>::new(0.3, -0.2, 0.5, 0.01, -0.02, 0.005);
        let normal = |rng: &mut ChaCha8Rng| {
            // Box–Muller.
            let (u, v): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        (0..10_000)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let x = tr.sample(t);
                let w = regressor_at(&s, &x.q, &x.qd, &x.qdd) * p.to_vector()
                    + bias
                    + SVector::<f64, 6>::from_fn(|k, _| sigma[k] * normal(&mut rng));
                RecordedSample {
                    t,
                    q: x.q,
                    wrench: Wrench::from_vector6(&w),
                }
            })
            .collect()
    }

    #[test]
    fn a_synthetic_recording_is_recovered_within_its_standard_errors() {
        let p = body();
        let sigma = [0.01, 0.01, 0.02, 3e-4, 3e-4, 2e-4];
        let id = estimate(&record(&p, sigma, 1), &setup()).unwrap();
        let truth = p.to_vector();
        for i in 0..INERTIAL_PARAMETERS {
            let z = (id.phi[i] - truth[i]) / id.std_errors[i];
            assert!(
                z.abs() < 4.5,
                "{}: {} vs {} ({z} σ)",
                UNKNOWN_NAMES[i],
                id.phi[i],
                truth[i]
            );
        }
        let b = id.bias.to_vector6();
        for (k, want) in [0.3, -0.2, 0.5, 0.01, -0.02, 0.005].iter().enumerate() {
            assert!(
                (b[k] - want).abs() < 4.5 * id.std_errors[10 + k],
                "bias {k}"
            );
        }
        // The weights are the noise's, so σ per axis is the noise's and s² is about 1 (a little
        // under: the weights come from the unweighted pass, whose residuals are a little larger;
        // the covariance carries s², so the standard errors do not depend on it).
        assert!(
            (id.weighted_variance - 1.0).abs() < 0.1,
            "{}",
            id.weighted_variance
        );
        for (k, (got, want)) in id.sigma.iter().zip(sigma).enumerate() {
            assert!((got / want - 1.0).abs() < 0.05, "σ {k}: {got}");
        }
        let q = id.check().expect("stands");
        assert!((q.mass - 1.2).abs() < 1e-3 && (q.com - p.com).norm() < 1e-4);
        assert!(id.not_excited.is_none());
        // Its section: the header as comments, then `payload:` with the mass first.
        let yaml = id.to_yaml(&q, &["test".into()]);
        assert!(yaml.starts_with("# test\n"), "{yaml}");
        let mass: f64 = yaml
            .split_once("payload:\n  mass: ")
            .and_then(|(_, rest)| rest.lines().next())
            .and_then(|v| v.parse().ok())
            .expect("payload.mass");
        assert!((mass - q.mass).abs() < 1e-6, "{yaml}");
    }

    /// Noise at a high frequency (a servo's ripple) hardly moves a low-frequency fit: the white
    /// covariance overstates the scatter, Newey–West's does not; with white noise the two agree.
    #[test]
    fn newey_west_tells_ripple_from_white_noise() {
        let p = body();
        let truth = p.to_vector();
        let white = [0.01, 0.01, 0.02, 3e-4, 3e-4, 2e-4];
        let with = |window: Option<f64>, rec: &[RecordedSample]| {
            let mut s = setup();
            s.correlation_window = window;
            estimate(rec, &s).unwrap()
        };
        let rec = record(&p, white, 7);
        let (w, nw) = (with(None, &rec), with(Some(0.5), &rec));
        for (i, name) in UNKNOWN_NAMES.iter().enumerate() {
            let ratio = nw.std_errors[i] / w.std_errors[i];
            assert!((0.7..1.4).contains(&ratio), "{name}: {ratio}");
        }
        assert_eq!(w.phi, nw.phi);
        // A 125 Hz ripple of 0.5 N on every force axis, 0.02 N·m on the torques.
        let mut rippled = rec.clone();
        for s in &mut rippled {
            let r = (std::f64::consts::TAU * 125.0 * s.t).sin();
            s.wrench.force += Vector3::repeat(0.5 * r);
            s.wrench.torque += Vector3::repeat(0.02 * r);
        }
        let (w, nw) = (with(None, &rippled), with(Some(0.5), &rippled));
        for i in 0..INERTIAL_PARAMETERS {
            let err = (nw.phi[i] - truth[i]).abs();
            assert!(
                nw.std_errors[i] < 0.5 * w.std_errors[i],
                "{}: {} vs {}",
                UNKNOWN_NAMES[i],
                nw.std_errors[i],
                w.std_errors[i]
            );
            assert!(err < 5.0 * nw.std_errors[i], "{}: {err}", UNKNOWN_NAMES[i]);
        }
        let mut s = setup();
        s.correlation_window = Some(0.0);
        assert!(matches!(estimate(&rec, &s), Err(EstimateError::Window(_))));
        // The check: the ripple is in the residual whatever the payload, unless it is
        // low-passed; a 10 % mass error is in the excitation's band either way.
        let mut s = setup();
        let raw = validate(&rippled, &s, &p).unwrap();
        s.residual_cutoff_hz = Some(5.0);
        let low = validate(&rippled, &s, &p).unwrap();
        let heavy = InertialParameters {
            mass: 1.1 * p.mass,
            ..p
        };
        let wrong = validate(&rippled, &s, &heavy).unwrap();
        assert!(
            raw.force_rms > 0.5 && low.force_rms < 0.02,
            "{raw:?} {low:?}"
        );
        assert!(wrong.force_rms > 20.0 * low.force_rms, "{wrong:?}");
        let mut u = vec![true; rippled.len()];
        u[..5000].iter_mut().for_each(|x| *x = false);
        let half = validate_masked(&rippled, Some(&u), &s, &p).unwrap();
        assert_eq!(half.samples, rippled.len() - 5000);
        assert!(half.force_rms < 0.02, "{half:?}");
    }

    #[test]
    fn masked_rows_are_left_out_and_a_corrupted_stretch_with_them() {
        let p = body();
        let sigma = [0.01, 0.01, 0.02, 3e-4, 3e-4, 2e-4];
        let mut rec = record(&p, sigma, 4);
        // 1 s of the wrench garbled: masked, it does not count.
        for s in &mut rec[4000..5000] {
            s.wrench.force.z += 25.0;
        }
        let used: Vec<bool> = (0..rec.len()).map(|i| !(4000..5000).contains(&i)).collect();
        let id = estimate_masked(&rec, Some(&used), &setup()).unwrap();
        assert_eq!(id.samples, 9000);
        let q = id.check().expect("stands");
        assert!((q.mass - 1.2).abs() < 2e-3, "{}", q.mass);
        let v = validate_masked(&rec, Some(&used), &setup(), &p).unwrap();
        assert!(v.force_rms < 0.05 && v.samples == 9000, "{v:?}");
        // Unmasked, the garbled second spoils it.
        assert!(validate(&rec, &setup(), &p).unwrap().force_rms > 5.0);
        assert!(matches!(
            estimate_masked(&rec, Some(&used[1..]), &setup()),
            Err(EstimateError::MaskLength { .. })
        ));
        let none = vec![false; rec.len()];
        assert!(matches!(
            estimate_masked(&rec, Some(&none), &setup()),
            Err(EstimateError::TooFewSamples(0))
        ));
    }

    #[test]
    fn validation_tells_the_right_payload_from_a_wrong_one() {
        let p = body();
        let sigma = [0.01, 0.01, 0.02, 3e-4, 3e-4, 2e-4];
        let rec = record(&p, sigma, 2);
        let right = validate(&rec, &setup(), &p).unwrap();
        // The noise alone: |f| of three axes of σ 0.01, 0.01, 0.02.
        assert!(
            right.force_rms < 0.03 && right.torque_rms < 6e-4,
            "{right:?}"
        );
        assert!((right.bias.force.z - 0.5).abs() < 1e-3);
        let wrong = InertialParameters {
            mass: 1.1 * p.mass,
            ..p
        };
        let v = validate(&rec, &setup(), &wrong).unwrap();
        assert!(v.force_rms > 10.0 * right.force_rms, "{v:?}");
    }

    #[test]
    fn bad_recordings_are_errors_not_panics() {
        let rec = record(&body(), [0.01; 6], 3);
        assert_eq!(
            estimate(&rec[..50], &setup()).unwrap_err(),
            EstimateError::TooFewSamples(50)
        );
        let mut bad = rec.clone();
        bad[7].q[2] = f64::NAN;
        assert!(matches!(
            estimate(&bad, &setup()),
            Err(EstimateError::NotFinite { index: 7, .. })
        ));
        let mut bad = rec.clone();
        bad[300].t += 0.01;
        assert!(matches!(
            estimate(&bad, &setup()),
            Err(EstimateError::NotUniform { index: 300, .. })
        ));
        let mut s = setup();
        s.cutoff_hz = 600.0;
        assert!(matches!(
            estimate(&rec, &s),
            Err(EstimateError::Cutoff { .. })
        ));
    }
}
