//! A wall-clock recording onto the uniform grid [`crate::estimate`] needs.
//!
//! On real devices the two streams come apart: the arm's joint states at its controller's
//! rate (an RC8 in slave mode: every 8 ms, each reply's joints), the F/T readings at the
//! sensor's (a Net F/T over RDT: ~1 kHz), each stamped by its driver on one clock when it
//! arrived. A loop that polls both sees each reading once or not at all (the drivers keep
//! only the latest), and a loaded host delays whatever it likes. So the recording is
//! resampled on the drivers' stamps, never on when the polling loop woke:
//!
//! - **the grid**: every `period` (1 ms) from the later of the two streams' first stamps to
//!   the earlier of their last;
//! - **joints**: a natural cubic spline through the joint states at their stamps, per joint
//!   (C², so the accelerations the estimator differentiates out of it have no steps at the
//!   knots; natural ends are exact for a recording that starts and ends at rest);
//! - **wrench**: linear between the two F/T readings around each grid instant.
//!
//! **Masked** instants (kept in the grid, so the positions stay uniform for the
//! differentiation, but not used as rows of the least squares): those in a stretch where the
//! data cannot be trusted, or near one:
//! - two F/T readings more than `max_wrench_gap` apart (readings lost: the wrench between
//!   them would be a straight line), masked from one to the other and `wrench_guard` around
//!   (the wrench is not differentiated, so only the gap itself is unknown);
//! - two joint states more than `max_joint_gap` apart, masked with `guard` around: the
//!   spline across the gap is a guess, and the positions' low-pass spreads its error over a
//!   few of its time constants (`guard` should be about `1 / cutoff`);
//! - `frozen_run` or more consecutive F/T readings with bit-identical wrenches (the source
//!   stopped updating: a stalled box, or the emulated cell's simulation held up, whose joint
//!   states froze with it and jumped after), masked with `guard` around. A real sensor's
//!   noise makes three identical readings in a row vanishingly rare;
//! - a short run of bit-identical joint states in the middle of a motion (2 to
//!   `max_frozen_joints` of them, the states before and after different): the controller's
//!   reply repeated a stale position and the next one jumped (a stall of the controller, or
//!   of the emulated cell's simulation), masked with `guard` around. A longer run is the arm at
//!   rest, not a stall.

use crate::estimate::RecordedSample;
use arm_kinematics::{DOF, JointVector};
use driver_api::Wrench;

/// A joint state as its driver stamped it (s on the recording's clock).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampedJoints {
    pub t: f64,
    pub q: JointVector,
}

/// An F/T reading as its driver stamped it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampedWrench {
    pub t: f64,
    pub wrench: Wrench,
}

/// The resampler's knobs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResampleSettings {
    /// The grid's step, s.
    pub period: f64,
    /// Longest trusted spacing of two F/T readings, s.
    pub max_wrench_gap: f64,
    /// Longest trusted spacing of two joint states, s.
    pub max_joint_gap: f64,
    /// This many identical consecutive wrenches or more are a frozen source.
    pub frozen_run: usize,
    /// Masked on each side of a joint gap or a frozen run, s.
    pub guard: f64,
    /// Masked on each side of an F/T gap, s.
    pub wrench_guard: f64,
    /// The longest run of identical joint states that is a stall, not a rest.
    pub max_frozen_joints: usize,
}

impl ResampleSettings {
    /// A 1 kHz grid; a ~1 kHz sensor (gaps over 3.5 ms, 1 ms around them), a controller at
    /// `joint_period` (gaps over 2.5 of its periods), 3 identical wrenches; `guard` around a
    /// joint gap or a frozen run.
    pub fn new(joint_period: f64, guard: f64) -> Self {
        Self {
            period: 1e-3,
            max_wrench_gap: 3.5e-3,
            max_joint_gap: 2.5 * joint_period,
            frozen_run: 3,
            guard,
            wrench_guard: 1e-3,
            max_frozen_joints: 25,
        }
    }
}

/// What the resampler made of a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Resampled {
    /// The uniform grid, stamps relative to its first instant.
    pub samples: Vec<RecordedSample>,
    /// Per sample: a row of the least squares (true) or masked (false).
    pub used: Vec<bool>,
    /// The grid's first instant on the recording's clock, s.
    pub start: f64,
    pub stats: ResampleStats,
}

/// The recording's figures, for the report.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ResampleStats {
    pub joint_states: usize,
    pub wrenches: usize,
    /// Largest spacing of consecutive joint states and F/T readings, s.
    pub max_joint_spacing: f64,
    pub max_wrench_spacing: f64,
    /// Untrusted stretches found: F/T gaps, joint gaps, frozen F/T runs, frozen joint runs.
    pub wrench_gaps: usize,
    pub joint_gaps: usize,
    pub frozen_runs: usize,
    pub frozen_joint_runs: usize,
    /// Grid instants masked.
    pub masked: usize,
}

/// Why a recording cannot be resampled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResampleError {
    #[error("{what}: {got} readings, at least {need} are needed")]
    TooFew {
        what: &'static str,
        got: usize,
        need: usize,
    },
    #[error("{what} {index}: the stamp {t} s is not after the previous one ({prev} s)")]
    NotIncreasing {
        what: &'static str,
        index: usize,
        t: f64,
        prev: f64,
    },
    #[error("{what} {index}: not finite")]
    NotFinite { what: &'static str, index: usize },
    #[error(
        "the joint states ({j0:.3} .. {j1:.3} s) and the F/T readings ({w0:.3} .. {w1:.3} s) do not overlap"
    )]
    NoOverlap { j0: f64, j1: f64, w0: f64, w1: f64 },
    #[error("the settings must be positive and finite: {0:?}")]
    Settings(ResampleSettings),
}

/// Resamples a recording (see the module's doc).
pub fn resample(
    joints: &[StampedJoints],
    wrenches: &[StampedWrench],
    settings: &ResampleSettings,
) -> Result<Resampled, ResampleError> {
    let s = settings;
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let not_negative = |v: f64| v.is_finite() && v >= 0.0;
    if !(positive(s.period)
        && positive(s.max_wrench_gap)
        && positive(s.max_joint_gap)
        && not_negative(s.guard)
        && not_negative(s.wrench_guard)
        && s.frozen_run >= 2)
    {
        return Err(ResampleError::Settings(*s));
    }
    check_stream("joint state", joints.len(), 4, |i| {
        let j = &joints[i];
        (j.t, j.q.iter().all(|v| v.is_finite()))
    })?;
    check_stream("F/T reading", wrenches.len(), 2, |i| {
        let w = &wrenches[i];
        (w.t, w.wrench.to_vector6().iter().all(|v| v.is_finite()))
    })?;
    let (j0, j1) = (joints[0].t, joints[joints.len() - 1].t);
    let (w0, w1) = (wrenches[0].t, wrenches[wrenches.len() - 1].t);
    let (start, end) = (j0.max(w0), j1.min(w1));
    if end - start < 2.0 * s.period {
        return Err(ResampleError::NoOverlap { j0, j1, w0, w1 });
    }
    let mut stats = ResampleStats {
        joint_states: joints.len(),
        wrenches: wrenches.len(),
        ..ResampleStats::default()
    };

    // Untrusted stretches on the recording's clock.
    let mut bad: Vec<(f64, f64)> = Vec::new();
    for w in joints.windows(2) {
        let gap = w[1].t - w[0].t;
        stats.max_joint_spacing = stats.max_joint_spacing.max(gap);
        if gap > s.max_joint_gap {
            stats.joint_gaps += 1;
            bad.push((w[0].t - s.guard, w[1].t + s.guard));
        }
    }
    for w in wrenches.windows(2) {
        let gap = w[1].t - w[0].t;
        stats.max_wrench_spacing = stats.max_wrench_spacing.max(gap);
        if gap > s.max_wrench_gap {
            stats.wrench_gaps += 1;
            bad.push((w[0].t - s.wrench_guard, w[1].t + s.wrench_guard));
        }
    }
    let mut i = 0;
    while i < wrenches.len() {
        let mut k = i + 1;
        while k < wrenches.len() && wrenches[k].wrench == wrenches[i].wrench {
            k += 1;
        }
        if k - i >= s.frozen_run {
            stats.frozen_runs += 1;
            // Frozen from the first repeat to the first fresh reading.
            let after = wrenches.get(k).map_or(wrenches[k - 1].t, |w| w.t);
            bad.push((wrenches[i].t - s.guard, after + s.guard));
        }
        i = k;
    }

    let mut i = 1;
    while i + 1 < joints.len() {
        let mut k = i + 1;
        while k < joints.len() && joints[k].q == joints[i].q {
            k += 1;
        }
        let run = k - i;
        if run >= 2
            && run <= s.max_frozen_joints
            && k < joints.len()
            && joints[i - 1].q != joints[i].q
        {
            stats.frozen_joint_runs += 1;
            bad.push((joints[i].t - s.guard, joints[k].t + s.guard));
        }
        i = k;
    }

    let spline = NaturalSpline::new(joints);
    let n = ((end - start) / s.period).floor() as usize + 1;
    let mut samples = Vec::with_capacity(n);
    let mut used = Vec::with_capacity(n);
    let mut w_at = 0; // wrenches[w_at].t <= t < wrenches[w_at + 1].t
    let mut j_at = 0;
    bad.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut bad_at = 0;
    for k in 0..n {
        let t = start + k as f64 * s.period;
        while w_at + 2 < wrenches.len() && wrenches[w_at + 1].t <= t {
            w_at += 1;
        }
        while j_at + 2 < joints.len() && joints[j_at + 1].t <= t {
            j_at += 1;
        }
        let (a, b) = (&wrenches[w_at], &wrenches[w_at + 1]);
        let u = ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
        let wrench =
            Wrench::from_vector6(&(a.wrench.to_vector6() * (1.0 - u) + b.wrench.to_vector6() * u));
        let q = spline.at(j_at, t);
        while bad_at < bad.len() && bad[bad_at].1 < t {
            bad_at += 1;
        }
        let masked = bad[bad_at..]
            .iter()
            .take_while(|(b0, _)| *b0 <= t)
            .any(|(b0, b1)| t >= *b0 && t <= *b1);
        if masked {
            stats.masked += 1;
        }
        used.push(!masked);
        samples.push(RecordedSample {
            t: k as f64 * s.period,
            q,
            wrench,
        });
    }
    Ok(Resampled {
        samples,
        used,
        start,
        stats,
    })
}

fn check_stream(
    what: &'static str,
    len: usize,
    need: usize,
    at: impl Fn(usize) -> (f64, bool),
) -> Result<(), ResampleError> {
    if len < need {
        return Err(ResampleError::TooFew {
            what,
            got: len,
            need,
        });
    }
    let mut prev = f64::NEG_INFINITY;
    for index in 0..len {
        let (t, finite) = at(index);
        if !(finite && t.is_finite()) {
            return Err(ResampleError::NotFinite { what, index });
        }
        if t <= prev {
            return Err(ResampleError::NotIncreasing {
                what,
                index,
                t,
                prev,
            });
        }
        prev = t;
    }
    Ok(())
}

/// Per joint, a natural cubic spline through the joint states: the second derivatives at
/// the knots, from the tridiagonal system (Thomas' algorithm), zero at both ends.
struct NaturalSpline<'a> {
    knots: &'a [StampedJoints],
    m: Vec<JointVector>,
}

impl<'a> NaturalSpline<'a> {
    fn new(knots: &'a [StampedJoints]) -> Self {
        let n = knots.len();
        let mut m = vec![JointVector::zeros(); n];
        if n >= 3 {
            let h = |i: usize| knots[i + 1].t - knots[i].t;
            // Rows 1..n-1: h_{i-1} m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_i m_{i+1} = r_i.
            let mut c = vec![0.0; n];
            let mut d = vec![JointVector::zeros(); n];
            for i in 1..n - 1 {
                let (h0, h1) = (h(i - 1), h(i));
                let r =
                    ((knots[i + 1].q - knots[i].q) / h1 - (knots[i].q - knots[i - 1].q) / h0) * 6.0;
                let diag = 2.0 * (h0 + h1) - h0 * c[i - 1];
                c[i] = h1 / diag;
                d[i] = (r - d[i - 1] * h0) / diag;
            }
            for i in (1..n - 1).rev() {
                m[i] = d[i] - m[i + 1] * c[i];
            }
        }
        Self { knots, m }
    }

    /// The spline at `t` in the interval from knot `i` (clamped to the knots' span).
    fn at(&self, i: usize, t: f64) -> JointVector {
        let (a, b) = (&self.knots[i], &self.knots[i + 1]);
        let h = b.t - a.t;
        let t = t.clamp(a.t, b.t);
        let (u, v) = ((b.t - t) / h, (t - a.t) / h);
        let (ma, mb) = (self.m[i], self.m[i + 1]);
        JointVector::from_fn(|j, _| {
            u * a.q[j]
                + v * b.q[j]
                + ((u * u * u - u) * ma[j] + (v * v * v - v) * mb[j]) * h * h / 6.0
        })
    }
}

const _: () = assert!(DOF == 6);

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn joints_at(t: f64) -> JointVector {
        let w = std::f64::consts::TAU * 0.5;
        JointVector::from_fn(|j, _| 0.3 * (w * t + j as f64).sin())
    }

    fn wrench_at(t: f64) -> Wrench {
        Wrench::new(
            Vector3::new(t, 2.0 * t, -t),
            Vector3::new(0.1 * t, 0.0, 1.0),
        )
    }

    /// Joint states every ~8 ms and readings every ~1 ms, both with stamp jitter.
    fn recording(seconds: f64) -> (Vec<StampedJoints>, Vec<StampedWrench>) {
        let jitter = |k: usize| ((k * 7919) % 13) as f64 / 13.0 - 0.5;
        let joints = (0..)
            .map(|k| k as f64 * 0.008 + 0.0004 * jitter(k))
            .take_while(|t| *t < seconds)
            .map(|t| StampedJoints { t, q: joints_at(t) })
            .collect();
        let wrenches = (0..)
            .map(|k| 0.0005 + k as f64 * 0.001 + 0.0002 * jitter(k + 3))
            .take_while(|t| *t < seconds)
            .map(|t| StampedWrench {
                t,
                wrench: wrench_at(t),
            })
            .collect();
        (joints, wrenches)
    }

    #[test]
    fn a_clean_recording_is_interpolated_on_a_uniform_grid() {
        let (j, w) = recording(2.0);
        let r = resample(&j, &w, &ResampleSettings::new(0.008, 0.1)).unwrap();
        assert_eq!(r.stats.masked, 0, "{:?}", r.stats);
        assert!(r.used.iter().all(|u| *u));
        for (k, s) in r.samples.iter().enumerate() {
            let t = r.start + s.t;
            assert!((s.t - k as f64 * 1e-3).abs() < 1e-12);
            // The wrench is linear in t: interpolated exactly.
            assert!((s.wrench.to_vector6() - wrench_at(t).to_vector6()).amax() < 1e-9);
            // A cubic spline through 8 ms knots of a 0.5 Hz sine: within 1e-6 rad away from
            // the natural ends.
            if t > 0.1 && t < 1.9 {
                assert!((s.q - joints_at(t)).amax() < 1e-6, "at {t}");
            }
        }
    }

    #[test]
    fn gaps_and_frozen_readings_are_masked_with_the_guard() {
        let (mut j, mut w) = recording(3.0);
        // F/T readings lost between 1.0 and 1.01 s, the joints between 2.0 and 2.05 s, and the
        // readings frozen from 0.5 s for 10 readings.
        w.retain(|r| !(r.t > 1.0 && r.t < 1.01));
        j.retain(|r| !(r.t > 2.0 && r.t < 2.05));
        let frozen = w.iter().position(|r| r.t > 0.5).unwrap();
        for k in frozen + 1..frozen + 10 {
            w[k].wrench = w[frozen].wrench;
        }
        // Three joint states repeated from 2.6 s (a 24 ms stall of the controller).
        let stall = j.iter().position(|r| r.t > 2.6).unwrap();
        for k in stall + 1..stall + 3 {
            j[k].q = j[stall].q;
        }
        let s = ResampleSettings::new(0.008, 0.1);
        let r = resample(&j, &w, &s).unwrap();
        assert_eq!(
            (
                r.stats.wrench_gaps,
                r.stats.joint_gaps,
                r.stats.frozen_runs,
                r.stats.frozen_joint_runs
            ),
            (1, 1, 1, 1)
        );
        let used_at = |t: f64| {
            let k = ((t - r.start) / 1e-3).round() as usize;
            r.used[k]
        };
        for t in [
            0.45, 0.52, 0.6, 1.002, 1.008, 1.95, 2.02, 2.14, 2.55, 2.62, 2.7,
        ] {
            assert!(!used_at(t), "{t} should be masked");
        }
        for t in [
            0.3, 0.65, 0.75, 0.95, 0.995, 1.015, 1.1, 1.85, 2.2, 2.8, 2.9,
        ] {
            assert!(used_at(t), "{t} should be used");
        }
        assert!(
            r.stats.masked > 650 && r.stats.masked < 800,
            "{:?}",
            r.stats
        );
    }

    #[test]
    fn an_arm_at_rest_is_not_a_stall() {
        // At rest for 0.5 s (62 identical states), then moving.
        let (mut j, w) = recording(2.0);
        for s in j.iter_mut().filter(|s| s.t < 0.5) {
            s.q = joints_at(0.0);
        }
        let r = resample(&j, &w, &ResampleSettings::new(0.008, 0.1)).unwrap();
        assert_eq!(r.stats.frozen_joint_runs, 0, "{:?}", r.stats);
    }

    #[test]
    fn bad_streams_are_errors_not_panics() {
        let (j, w) = recording(1.0);
        let s = ResampleSettings::new(0.008, 0.1);
        assert!(matches!(
            resample(&j[..2], &w, &s),
            Err(ResampleError::TooFew { .. })
        ));
        let mut back = j.clone();
        back[5].t = back[4].t;
        assert!(matches!(
            resample(&back, &w, &s),
            Err(ResampleError::NotIncreasing { index: 5, .. })
        ));
        let mut nan = w.clone();
        nan[3].wrench.force.x = f64::NAN;
        assert!(matches!(
            resample(&j, &nan, &s),
            Err(ResampleError::NotFinite { index: 3, .. })
        ));
        let late: Vec<_> = w
            .iter()
            .map(|r| StampedWrench { t: r.t + 5.0, ..*r })
            .collect();
        assert!(matches!(
            resample(&j, &late, &s),
            Err(ResampleError::NoOverlap { .. })
        ));
        let bad = ResampleSettings { period: 0.0, ..s };
        assert!(matches!(
            resample(&j, &w, &bad),
            Err(ResampleError::Settings(_))
        ));
    }
}
