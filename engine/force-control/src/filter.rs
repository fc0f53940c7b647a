//! Explicit signal conditioning: a 2nd-order Butterworth low-pass (bilinear transform with
//! frequency prewarping) and a filtered backward-difference derivative.
//!
//! Both are plain structs with `step(x) -> y`: no allocation, no clock, deterministic.

use crate::error::{ConfigError, positive};
use std::f64::consts::{PI, SQRT_2};

/// Largest cutoff accepted, as a fraction of the sample rate. The prewarped bilinear transform
/// is exact at the cutoff for any fc < fs/2, but near Nyquist the filter is useless; 0.45 fs
/// keeps `tan` well conditioned.
pub const MAX_CUTOFF_FRACTION: f64 = 0.45;

/// 2nd-order Butterworth low-pass, direct form II transposed.
///
/// Design: the analog prototype `H(s) = wc^2 / (s^2 + sqrt(2) wc s + wc^2)` is mapped with the
/// bilinear transform `s = (2/T) (z-1)/(z+1)`, with the analog cutoff prewarped to
/// `wc = (2/T) tan(pi fc T)` so that the digital filter is exactly -3 dB at `fc`.
/// With `K = tan(pi fc T)` and `n = 1 / (1 + sqrt(2) K + K^2)`:
/// `b0 = K^2 n, b1 = 2 b0, b2 = b0, a1 = 2 (K^2 - 1) n, a2 = (1 - sqrt(2) K + K^2) n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2 {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
    s1: f64,
    s2: f64,
}

impl Butterworth2 {
    /// A low-pass with cutoff `cutoff_hz` for samples taken every `period_s` seconds.
    pub fn low_pass(cutoff_hz: f64, period_s: f64) -> Result<Self, ConfigError> {
        let period_s =
            positive("period", period_s).map_err(|_| ConfigError::BadPeriod(period_s))?;
        let max_hz = MAX_CUTOFF_FRACTION / period_s;
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < max_hz) {
            return Err(ConfigError::BadCutoff {
                got_hz: cutoff_hz,
                max_hz,
            });
        }
        let k = (PI * cutoff_hz * period_s).tan();
        let k2 = k * k;
        let n = 1.0 / (1.0 + SQRT_2 * k + k2);
        let b0 = k2 * n;
        Ok(Self {
            b0,
            b1: 2.0 * b0,
            b2: b0,
            a1: 2.0 * (k2 - 1.0) * n,
            a2: (1.0 - SQRT_2 * k + k2) * n,
            s1: 0.0,
            s2: 0.0,
        })
    }

    /// Filters one sample.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let y = self.b0 * x + self.s1;
        self.s1 = self.b1 * x - self.a1 * y + self.s2;
        self.s2 = self.b2 * x - self.a2 * y;
        y
    }

    /// Puts the filter in the steady state of a constant input `value` (bumpless start).
    pub fn reset(&mut self, value: f64) {
        // Steady state of DF-II transposed with y = x = value.
        self.s2 = (self.b2 - self.a2) * value;
        self.s1 = (self.b1 - self.a1) * value + self.s2;
    }

    /// Magnitude of the frequency response at `freq_hz` (for tests and documentation).
    pub fn gain_at(&self, freq_hz: f64, period_s: f64) -> f64 {
        let w = 2.0 * PI * freq_hz * period_s;
        let (c1, s1) = (w.cos(), -w.sin());
        let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
        let num_re = self.b0 + self.b1 * c1 + self.b2 * c2;
        let num_im = self.b1 * s1 + self.b2 * s2;
        let den_re = 1.0 + self.a1 * c1 + self.a2 * c2;
        let den_im = self.a1 * s1 + self.a2 * s2;
        (num_re.hypot(num_im)) / (den_re.hypot(den_im))
    }

    /// The (b0, b1, b2, a1, a2) coefficients, a0 = 1.
    pub fn coefficients(&self) -> [f64; 5] {
        [self.b0, self.b1, self.b2, self.a1, self.a2]
    }
}

/// Derivative estimate: the backward difference `(x_k - x_{k-1}) / T`, smoothed by a
/// first-order low-pass with time constant `tau` (discretised exactly:
/// `d_k = a d_{k-1} + (1 - a) (x_k - x_{k-1}) / T`, `a = exp(-T / tau)`).
///
/// For a ramp of slope `s` the output converges to exactly `s`; its lag is `tau + T/2`.
/// `tau = 0` gives the raw backward difference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Differentiator {
    period: f64,
    alpha: f64,
    prev: Option<f64>,
    out: f64,
}

impl Differentiator {
    /// A derivative estimator for samples every `period_s`, smoothing time constant `tau_s`.
    pub fn new(period_s: f64, tau_s: f64) -> Result<Self, ConfigError> {
        let period = positive("period", period_s).map_err(|_| ConfigError::BadPeriod(period_s))?;
        let tau = crate::error::non_negative("derivative_time_constant", tau_s)?;
        let alpha = if tau == 0.0 {
            0.0
        } else {
            (-period / tau).exp()
        };
        Ok(Self {
            period,
            alpha,
            prev: None,
            out: 0.0,
        })
    }

    /// Feeds one sample and returns the derivative estimate (0 on the first sample).
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let raw = match self.prev {
            Some(p) => (x - p) / self.period,
            None => 0.0,
        };
        self.prev = Some(x);
        self.out = self.alpha * self.out + (1.0 - self.alpha) * raw;
        self.out
    }

    /// Forgets the history: the next sample starts a new signal with zero derivative.
    pub fn reset(&mut self) {
        self.prev = None;
        self.out = 0.0;
    }

    /// The last estimate.
    pub fn value(&self) -> f64 {
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const T: f64 = 1e-3;

    #[test]
    fn dc_gain_is_one() {
        let f = Butterworth2::low_pass(50.0, T).unwrap();
        let [b0, b1, b2, a1, a2] = f.coefficients();
        assert_relative_eq!((b0 + b1 + b2) / (1.0 + a1 + a2), 1.0, epsilon = 1e-12);
        assert_relative_eq!(f.gain_at(0.0, T), 1.0, epsilon = 1e-12);
        // And in the time domain.
        let mut f = f;
        let mut y = 0.0;
        for _ in 0..2000 {
            y = f.step(3.0);
        }
        assert_relative_eq!(y, 3.0, epsilon = 1e-9);
    }

    #[test]
    fn minus_3db_at_cutoff_thanks_to_prewarping() {
        for (fc, period) in [(2.5, 1.0 / 250.0), (50.0, T), (200.0, T), (30.0, 8e-3)] {
            let f = Butterworth2::low_pass(fc, period).unwrap();
            let db = 20.0 * f.gain_at(fc, period).log10();
            assert!((db + 3.0103).abs() < 0.01, "fc={fc} T={period}: {db} dB");
            // Measured on a sine too (time domain), not only from the formula.
            let mut g = f;
            let n = (20.0 / (fc * period)) as usize;
            let mut peak: f64 = 0.0;
            for k in 0..n {
                let y = g.step((2.0 * PI * fc * k as f64 * period).sin());
                if k > n / 2 {
                    peak = peak.max(y.abs());
                }
            }
            assert!(
                (peak - 0.5f64.sqrt()).abs() < 0.01,
                "fc={fc}: sine peak {peak}"
            );
        }
        // Second order: -40 dB/decade well above the cutoff.
        let f = Butterworth2::low_pass(10.0, T).unwrap();
        let db = 20.0 * f.gain_at(100.0, T).log10();
        assert!((-41.5..-39.0).contains(&db), "{db} dB one decade up");
    }

    #[test]
    fn step_response_is_butterworth() {
        // Continuous 2nd-order Butterworth step: overshoot 4.32 %, 10-90 % rise ~ 0.34/fc... check
        // overshoot and that it settles to 1.
        let fc = 20.0;
        let mut f = Butterworth2::low_pass(fc, T).unwrap();
        let ys: Vec<f64> = (0..1000).map(|_| f.step(1.0)).collect();
        let max = ys.iter().cloned().fold(f64::MIN, f64::max);
        assert!((max - 1.0432).abs() < 0.003, "overshoot {max}");
        assert!((ys[999] - 1.0).abs() < 1e-6);
        assert!(ys[0] < 0.01, "no feed-through jump: {}", ys[0]);
    }

    #[test]
    fn reset_is_bumpless() {
        let mut f = Butterworth2::low_pass(50.0, T).unwrap();
        f.reset(7.5);
        for _ in 0..10 {
            assert_relative_eq!(f.step(7.5), 7.5, epsilon = 1e-12);
        }
    }

    #[test]
    fn attenuates_white_noise() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut f = Butterworth2::low_pass(50.0, T).unwrap();
        let (mut var_in, mut var_out) = (0.0, 0.0);
        let n = 200_000;
        for _ in 0..n {
            let x: f64 = rng.random_range(-1.0..1.0);
            let y = f.step(x);
            var_in += x * x;
            var_out += y * y;
        }
        // Equivalent noise bandwidth of a 2nd-order Butterworth ~ 1.11 fc: variance ratio
        // ~ 1.11*50/500 = 0.11.
        let ratio = var_out / var_in;
        assert!(
            (0.08..0.14).contains(&ratio),
            "noise variance ratio {ratio}"
        );
    }

    #[test]
    fn rejects_bad_cutoffs() {
        assert!(matches!(
            Butterworth2::low_pass(0.0, T),
            Err(ConfigError::BadCutoff { .. })
        ));
        assert!(matches!(
            Butterworth2::low_pass(f64::NAN, T),
            Err(ConfigError::BadCutoff { .. })
        ));
        assert!(matches!(
            Butterworth2::low_pass(460.0, T),
            Err(ConfigError::BadCutoff { .. })
        ));
        assert!(matches!(
            Butterworth2::low_pass(10.0, 0.0),
            Err(ConfigError::BadPeriod(_))
        ));
        assert!(matches!(
            Butterworth2::low_pass(10.0, -1.0),
            Err(ConfigError::BadPeriod(_))
        ));
        assert!(Differentiator::new(T, -1.0).is_err());
        assert!(Differentiator::new(f64::NAN, 0.01).is_err());
    }

    #[test]
    fn derivative_of_a_ramp_is_its_slope() {
        for tau in [0.0, 0.002, 0.02] {
            let mut d = Differentiator::new(T, tau).unwrap();
            let mut y = 0.0;
            for k in 0..2000 {
                y = d.step(1.5 + 2.5 * k as f64 * T);
            }
            assert_relative_eq!(y, 2.5, epsilon = 1e-9);
        }
    }

    #[test]
    fn derivative_of_a_sine_has_the_right_amplitude() {
        // 2 Hz sine, amplitude 1: derivative amplitude 2*pi*2 = 12.57, barely attenuated by tau=2ms.
        let mut d = Differentiator::new(T, 0.002).unwrap();
        let mut peak: f64 = 0.0;
        for k in 0..4000 {
            let y = d.step((2.0 * PI * 2.0 * k as f64 * T).sin());
            if k > 1000 {
                peak = peak.max(y.abs());
            }
        }
        assert!((peak - 4.0 * PI).abs() / (4.0 * PI) < 0.01, "peak {peak}");
    }

    #[test]
    fn derivative_smoothing_attenuates_noise() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut raw = Differentiator::new(T, 0.0).unwrap();
        let mut smooth = Differentiator::new(T, 0.01).unwrap();
        let (mut vr, mut vs) = (0.0, 0.0);
        for _ in 0..100_000 {
            let x: f64 = rng.random_range(-0.01..0.01);
            let (a, b) = (raw.step(x), smooth.step(x));
            vr += a * a;
            vs += b * b;
        }
        assert!(vs < 0.1 * vr, "smoothed/raw variance {}", vs / vr);
    }
}
