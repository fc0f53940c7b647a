//! Closed-form IK branches for arms whose first two axes meet (a shoulder point) and whose last
//! three axes meet (a spherical wrist), such as the VS060: Paden–Kahan subproblems on the
//! product-of-exponentials form `FK(q) = e^{ξ1 q1}···e^{ξ6 q6}·M`.
//!
//! The numerical IK uses these branches as seeds and refines them; they also make the claim
//! "reachable only outside the joint limits" exhaustive: every branch is enumerated.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::{ArmModel, DOF, JointVector, Pose};

/// At most 2 (elbow) × 2 (shoulder) × 2 (wrist) branches.
pub(crate) const MAX_BRANCHES: usize = 8;

/// How far two axes may miss each other and still count as meeting (m).
const MEET_TOLERANCE: f64 = 1e-9;
/// How far a subproblem may be from having an exact solution before the branch is dropped: a
/// cosine or a squared length of about 1e-9 absorbs round-off at the edge of the workspace, and
/// the refinement that follows decides whether the branch really converges.
const EXISTENCE_SLACK: f64 = 1e-9;

/// The zero-configuration screw axes and the two meeting points.
#[derive(Clone, Debug)]
pub(crate) struct Decoupled {
    axes: [Unit<Vector3<f64>>; DOF],
    points: [Vector3<f64>; DOF],
    shoulder: Vector3<f64>,
    wrist: Vector3<f64>,
    flange_at_zero: Pose,
}

/// Up to [`MAX_BRANCHES`] joint vectors, without allocating.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Branches {
    pub(crate) q: [JointVector; MAX_BRANCHES],
    pub(crate) len: usize,
}

impl Branches {
    pub(crate) fn as_slice(&self) -> &[JointVector] {
        &self.q[..self.len]
    }

    fn push(&mut self, q: JointVector) {
        self.q[self.len] = q;
        self.len += 1;
    }
}

/// The closest points of two lines `p + s·u` and `q + t·v`, or `None` if they are parallel.
fn closest_points(
    p: &Vector3<f64>,
    u: &Vector3<f64>,
    q: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let n = u.cross(v);
    let n2 = n.norm_squared();
    if n2 < 1e-18 {
        return None;
    }
    let d = q - p;
    let s = d.cross(v).dot(&n) / n2;
    let t = d.cross(u).dot(&n) / n2;
    Some((p + s * u, q + t * v))
}

/// The point where two axes meet, if they do.
fn meeting_point(
    p: &Vector3<f64>,
    u: &Vector3<f64>,
    q: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let (a, b) = closest_points(p, u, q, v)?;
    ((a - b).norm() < MEET_TOLERANCE).then_some(0.5 * (a + b))
}

/// Subproblem 1: the angle that rotates `p` onto `q` about `w` (vectors from a point on the
/// axis). 0 when `p` lies on the axis (any angle will do).
fn rotation_onto(w: &Vector3<f64>, p: &Vector3<f64>, q: &Vector3<f64>) -> f64 {
    let u = p - w * w.dot(p);
    let v = q - w * w.dot(q);
    w.dot(&u.cross(&v)).atan2(u.dot(&v))
}

/// Subproblem 2: `(θ1, θ2)` with `Rot(w1, θ1)·Rot(w2, θ2)·p = q` (vectors from the axes' meeting
/// point): zero, one or two pairs.
fn two_rotations(
    w1: &Vector3<f64>,
    w2: &Vector3<f64>,
    p: &Vector3<f64>,
    q: &Vector3<f64>,
) -> ([(f64, f64); 2], usize) {
    let c12 = w1.dot(w2);
    let den = c12 * c12 - 1.0;
    let alpha = (c12 * w2.dot(p) - w1.dot(q)) / den;
    let beta = (c12 * w1.dot(q) - w2.dot(p)) / den;
    let cross = w1.cross(w2);
    let gamma2 = (p.norm_squared() - alpha * alpha - beta * beta - 2.0 * alpha * beta * c12)
        / cross.norm_squared();
    let scale = p.norm_squared().max(1e-12);
    if gamma2 < -EXISTENCE_SLACK * scale {
        return ([(0.0, 0.0); 2], 0);
    }
    let gamma = gamma2.max(0.0).sqrt();
    let mut out = [(0.0, 0.0); 2];
    let signs: &[f64] = if gamma == 0.0 { &[1.0] } else { &[1.0, -1.0] };
    for (k, s) in signs.iter().enumerate() {
        let z = alpha * w1 + beta * w2 + s * gamma * cross;
        out[k] = (rotation_onto(w1, &z, q), rotation_onto(w2, p, &z));
    }
    (out, signs.len())
}

/// Subproblem 3: the angles `θ` with `|Rot(w, θ)·p − q| = delta` (vectors from a point on the
/// axis): zero, one or two.
fn rotation_to_distance(
    w: &Vector3<f64>,
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    delta: f64,
) -> ([f64; 2], usize) {
    let u = p - w * w.dot(p);
    let v = q - w * w.dot(q);
    let along = w.dot(&(p - q));
    let delta2 = delta * delta - along * along;
    let (nu, nv) = (u.norm(), v.norm());
    if nu < 1e-12 || nv < 1e-12 {
        // The distance does not depend on θ: either every angle or none.
        return ([0.0; 2], usize::from(delta2.abs() < 1e-12));
    }
    let theta0 = w.dot(&u.cross(&v)).atan2(u.dot(&v));
    let cos = (nu * nu + nv * nv - delta2) / (2.0 * nu * nv);
    if cos.abs() > 1.0 + EXISTENCE_SLACK {
        return ([0.0; 2], 0);
    }
    let phi = cos.clamp(-1.0, 1.0).acos();
    if phi == 0.0 {
        ([theta0, 0.0], 1)
    } else {
        ([theta0 - phi, theta0 + phi], 2)
    }
}

fn wrap_pi(x: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    x - tau * ((x + std::f64::consts::PI) / tau).floor()
}

impl Decoupled {
    /// The decomposition of `model`, if its axes 1 and 2 meet, its axes 4, 5 and 6 meet in one
    /// point, and the subproblems are well posed (axes 4 ∦ 5 ∦ 6, the wrist centre off axis 3).
    pub(crate) fn of(model: &ArmModel) -> Option<Self> {
        let zero = model.joint_frames(&JointVector::zeros());
        let axes: [Unit<Vector3<f64>>; DOF] =
            std::array::from_fn(|i| Unit::new_normalize(zero.axes[i]));
        let points: [Vector3<f64>; DOF] = std::array::from_fn(|i| zero.origin(i));
        let line = |i: usize| (points[i], axes[i].into_inner());
        let ((p1, w1), (p2, w2)) = (line(0), line(1));
        let shoulder = meeting_point(&p1, &w1, &p2, &w2)?;
        let ((p4, w4), (p5, w5), (p6, w6)) = (line(3), line(4), line(5));
        let wrist = meeting_point(&p4, &w4, &p5, &w5)?;
        let wrist_56 = meeting_point(&p5, &w5, &p6, &w6)?;
        if (wrist - wrist_56).norm() > MEET_TOLERANCE {
            return None;
        }
        let (p3, w3) = line(2);
        let off_axis_3 = (wrist - p3) - w3 * w3.dot(&(wrist - p3));
        if off_axis_3.norm() < 1e-9 {
            return None;
        }
        Some(Decoupled {
            axes,
            points,
            shoulder,
            wrist,
            flange_at_zero: *zero.flange(),
        })
    }

    /// `e^{ξi θ}`: the rotation by `θ` about joint `i`'s zero-configuration axis.
    fn screw(&self, i: usize, theta: f64) -> Isometry3<f64> {
        let r = UnitQuaternion::from_axis_angle(&self.axes[i], theta);
        let p = self.points[i];
        Isometry3::from_parts(Translation3::from(p - r * p), r)
    }

    /// Every branch that puts the flange at `flange` exactly (to round-off), each joint in
    /// (−π, π]. Wrist and shoulder singularities give one representative of the continuum.
    pub(crate) fn solve(&self, flange: &Pose) -> Branches {
        let mut out = Branches {
            q: [JointVector::zeros(); MAX_BRANCHES],
            len: 0,
        };
        let g = flange * self.flange_at_zero.inverse();
        let wrist_target = g * nalgebra::Point3::from(self.wrist);
        let wrist_target = wrist_target.coords;
        let reach = (wrist_target - self.shoulder).norm();
        let w = |i: usize| self.axes[i].into_inner();

        let (elbows, n_elbow) = rotation_to_distance(
            &w(2),
            &(self.wrist - self.points[2]),
            &(self.shoulder - self.points[2]),
            reach,
        );
        for &q3 in &elbows[..n_elbow] {
            let wrist_3 = self.screw(2, q3) * nalgebra::Point3::from(self.wrist);
            let (arms, n_arm) = two_rotations(
                &w(0),
                &w(1),
                &(wrist_3.coords - self.shoulder),
                &(wrist_target - self.shoulder),
            );
            for &(q1, q2) in &arms[..n_arm] {
                let arm = self.screw(0, q1) * self.screw(1, q2) * self.screw(2, q3);
                // What the wrist must do: a pure rotation about the wrist centre.
                let h = (arm.inverse() * g).rotation;
                let (wrists, n_wrist) = two_rotations(&w(3), &w(4), &w(5), &(h * w(5)));
                for &(q4, q5) in &wrists[..n_wrist] {
                    let r45 = UnitQuaternion::from_axis_angle(&self.axes[3], q4)
                        * UnitQuaternion::from_axis_angle(&self.axes[4], q5);
                    let r6 = r45.inverse() * h;
                    let probe = w(5).cross(&w(4)).normalize();
                    let q6 = rotation_onto(&w(5), &probe, &(r6 * probe));
                    out.push(JointVector::from_fn(|i, _| {
                        wrap_pi([q1, q2, q3, q4, q5, q6][i])
                    }));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::{ToolStack, Vs060Limits};

    fn gap(a: &Pose, b: &Pose) -> f64 {
        (a.translation.vector - b.translation.vector).norm() + a.rotation.angle_to(&b.rotation)
    }

    #[test]
    fn every_branch_reproduces_the_pose_and_one_is_the_original() {
        let m = ArmModel::vs060_with_limits(Vs060Limits::Urdf)
            .with_tool_stack(&ToolStack::lab_default());
        let d = Decoupled::of(&m).expect("the VS060 decouples");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(40);
        let mut eight = 0;
        for _ in 0..1000 {
            let q = JointVector::from_fn(|i, _| {
                let l = m.limits()[i];
                rng.random_range(l.lower..l.upper)
            });
            let flange = m.flange_pose(&q);
            let b = d.solve(&flange);
            assert!(b.len >= 1);
            eight += usize::from(b.len == 8);
            for s in b.as_slice() {
                assert!(gap(&m.flange_pose(s), &flange) < 1e-9, "{q:?}: {s:?}");
            }
            let same = |s: &JointVector| (0..DOF).all(|i| wrap_pi(s[i] - q[i]).abs() < 1e-6);
            assert!(
                b.as_slice().iter().any(same),
                "{q:?} not among {:?}",
                b.as_slice()
            );
        }
        // Generic poses have all 2 × 2 × 2 branches.
        assert!(eight > 990, "{eight}");
    }

    #[test]
    fn a_wrist_centre_out_of_reach_has_no_branch() {
        let m = ArmModel::vs060();
        let d = Decoupled::of(&m).unwrap();
        let far = Pose::translation(0.9, 0.0, 0.345);
        assert_eq!(d.solve(&far).len, 0);
    }

    #[test]
    fn an_arm_without_a_spherical_wrist_has_no_closed_form() {
        let mut joints = crate::vs060_joints(Vs060Limits::Urdf);
        // Offset J6 sideways: the J5 and J6 axes no longer meet.
        joints[5].origin.xyz = [0.02, 0.0, 0.07];
        let m = ArmModel::from_joints(joints, Pose::identity()).unwrap();
        assert!(!m.has_closed_form_branches());
        assert!(ArmModel::vs060().has_closed_form_branches());
    }
}
