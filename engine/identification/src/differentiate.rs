//! Joint velocities and accelerations from recorded joint positions: a zero-phase low-pass
//! (a 2nd-order Butterworth run forward then backward) and central differences.
//!
//! Why this and not the trajectory's analytic derivatives: what the sensor reacts to is the
//! arm's *actual* motion, and the servo follows the commanded one with a lag (the simulated
//! VS060's is first order, 15 ms; a real RC8's is its own); differentiating the measured
//! positions needs no model of that lag. Why Butterworth forward-backward rather than
//! Savitzky–Golay: the excitation's highest harmonic is 0.5 Hz, so a 2nd-order low-pass at
//! 20 Hz leaves it untouched (gain 1 − 4·10⁻⁷ squared, zero phase) while removing encoder
//! quantisation that a second difference at 1 kHz would otherwise amplify by 10⁶; run both
//! ways its phase cancels exactly, and its start-up transient does not exist when the state
//! starts at the first sample, which is exact because a recording starts and ends at rest.

use arm_kinematics::JointVector;

/// A 2nd-order Butterworth low-pass's coefficients (bilinear transform, prewarped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2 {
    b: [f64; 3],
    a: [f64; 2],
}

impl Butterworth2 {
    /// Cut-off `cutoff_hz` at sampling rate `rate_hz`; `None` unless `0 < cutoff < rate/2`.
    pub fn low_pass(cutoff_hz: f64, rate_hz: f64) -> Option<Self> {
        if !(cutoff_hz.is_finite() && rate_hz.is_finite() && cutoff_hz > 0.0)
            || cutoff_hz >= rate_hz / 2.0
        {
            return None;
        }
        let k = (std::f64::consts::PI * cutoff_hz / rate_hz).tan();
        let s2 = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + s2 * k + k * k);
        let b0 = k * k * norm;
        Some(Self {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - s2 * k + k * k) * norm],
        })
    }

    /// One pass over `x` in place, the state starting at rest at `x[0]` (DC gain 1).
    fn pass(&self, x: &mut [f64]) {
        let Some(&x0) = x.first() else { return };
        let (mut x1, mut x2, mut y1, mut y2) = (x0, x0, x0, x0);
        for v in x.iter_mut() {
            let y =
                self.b[0] * *v + self.b[1] * x1 + self.b[2] * x2 - self.a[0] * y1 - self.a[1] * y2;
            x2 = x1;
            x1 = *v;
            y2 = y1;
            y1 = y;
            *v = y;
        }
    }

    /// Forward then backward: zero phase, the magnitude squared.
    pub fn filtfilt(&self, x: &mut [f64]) {
        self.pass(x);
        x.reverse();
        self.pass(x);
        x.reverse();
    }
}

/// Filtered positions and their first and second central differences, per sample (`dt` the
/// uniform sampling period). The first and last samples get one-sided neighbours (their own
/// value), which is exact at rest.
pub fn differentiate(
    q: &[JointVector],
    dt: f64,
    filter: &Butterworth2,
) -> (Vec<JointVector>, Vec<JointVector>, Vec<JointVector>) {
    let n = q.len();
    let mut qf = vec![JointVector::zeros(); n];
    let mut column = vec![0.0; n];
    for j in 0..6 {
        for (c, s) in column.iter_mut().zip(q) {
            *c = s[j];
        }
        filter.filtfilt(&mut column);
        for (s, c) in qf.iter_mut().zip(&column) {
            s[j] = *c;
        }
    }
    let mut qd = vec![JointVector::zeros(); n];
    let mut qdd = vec![JointVector::zeros(); n];
    for i in 0..n {
        let prev = qf[i.saturating_sub(1)];
        let next = qf[(i + 1).min(n - 1)];
        qd[i] = (next - prev) / (2.0 * dt);
        qdd[i] = (next - qf[i] * 2.0 + prev) / (dt * dt);
    }
    (qf, qd, qdd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_filter_passes_the_excitation_and_stops_quantisation() {
        let f = Butterworth2::low_pass(20.0, 1000.0).unwrap();
        assert!(Butterworth2::low_pass(500.0, 1000.0).is_none());
        assert!(Butterworth2::low_pass(0.0, 1000.0).is_none());
        assert!(Butterworth2::low_pass(f64::NAN, 1000.0).is_none());
        // 0.5 Hz, zero phase: the filtered signal is the signal (away from the ends).
        let dt = 1e-3;
        let w = std::f64::consts::TAU * 0.5;
        let mut x: Vec<f64> = (0..4000).map(|i| (w * i as f64 * dt).sin()).collect();
        let orig = x.clone();
        f.filtfilt(&mut x);
        let worst = (1000..3000)
            .map(|i| (x[i] - orig[i]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-5, "{worst}");
        // A 1e-6 rad encoder step quantisation (a staircase) differentiates smoothly.
        let q: Vec<JointVector> = (0..4000)
            .map(|i| {
                let v = 0.3 * (w * i as f64 * dt).sin();
                JointVector::repeat((v / 1e-6).round() * 1e-6)
            })
            .collect();
        let (_, qd, qdd) = differentiate(&q, dt, &f);
        for i in 1000..3000 {
            let t = i as f64 * dt;
            assert!(
                (qd[i][0] - 0.3 * w * (w * t).cos()).abs() < 1e-3,
                "qd at {t}"
            );
            assert!(
                (qdd[i][0] + 0.3 * w * w * (w * t).sin()).abs() < 0.02,
                "qdd at {t}: {}",
                qdd[i][0]
            );
        }
    }
}
