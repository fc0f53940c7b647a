//! A fixed latency histogram: recording never allocates, so it can sit in a 1 kHz loop or a
//! driver's streaming thread.

use std::time::Duration;

/// Resolution and range: 1 µs bins up to 20 ms; longer samples go to the last bin (the
/// maximum is kept exactly).
const BIN_NS: u64 = 1_000;
const BINS: usize = 20_000;

/// Durations counted in 1 µs bins (0..20 ms), with the exact maximum.
#[derive(Clone, PartialEq, Eq)]
pub struct LatencyHistogram {
    bins: Box<[u32]>,
    count: u64,
    max: Duration,
}

impl std::fmt::Debug for LatencyHistogram {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LatencyHistogram({})", self.summary_ms())
    }
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyHistogram {
    pub fn new() -> Self {
        Self {
            bins: vec![0; BINS].into_boxed_slice(),
            count: 0,
            max: Duration::ZERO,
        }
    }

    pub fn record(&mut self, d: Duration) {
        let bin = ((d.as_nanos() as u64) / BIN_NS).min(BINS as u64 - 1) as usize;
        self.bins[bin] = self.bins[bin].saturating_add(1);
        self.count += 1;
        self.max = self.max.max(d);
    }

    /// Samples recorded.
    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn max(&self) -> Duration {
        self.max
    }

    /// The duration below which a fraction `q` (0..=1) of the samples lie, to 1 µs (rounded
    /// up to the bin's end, bounded by the maximum). Zero with no samples.
    pub fn quantile(&self, q: f64) -> Duration {
        let total: u64 = self.bins.iter().map(|&c| c as u64).sum();
        if total == 0 {
            return Duration::ZERO;
        }
        let want = ((q.clamp(0.0, 1.0) * total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, &c) in self.bins.iter().enumerate() {
            seen += c as u64;
            if seen >= want {
                if i == BINS - 1 {
                    return self.max;
                }
                return Duration::from_nanos((i as u64 + 1) * BIN_NS).min(self.max);
            }
        }
        self.max
    }

    /// Adds another histogram's samples.
    pub fn merge(&mut self, other: &LatencyHistogram) {
        for (a, b) in self.bins.iter_mut().zip(other.bins.iter()) {
            *a = a.saturating_add(*b);
        }
        self.count += other.count;
        self.max = self.max.max(other.max);
    }

    /// `p50 0.412 ms, p99 0.981 ms, max 2.113 ms (n = 29880)`.
    pub fn summary_ms(&self) -> String {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        format!(
            "p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms (n = {})",
            ms(self.quantile(0.5)),
            ms(self.quantile(0.99)),
            ms(self.max),
            self.count
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_a_known_spread() {
        let mut h = LatencyHistogram::new();
        for us in 1..=1000 {
            h.record(Duration::from_micros(us));
        }
        assert_eq!(h.count(), 1000);
        assert_eq!(h.quantile(0.5), Duration::from_micros(501));
        assert_eq!(h.quantile(0.99), Duration::from_micros(991));
        assert_eq!(h.quantile(1.0), Duration::from_micros(1000));
        // Beyond the range: the last bin, bounded by the exact maximum.
        h.record(Duration::from_millis(75));
        assert_eq!(h.quantile(1.0), Duration::from_millis(75));
        let mut other = LatencyHistogram::new();
        other.record(Duration::from_micros(3));
        h.merge(&other);
        assert_eq!(h.count(), 1002);
        assert_eq!(LatencyHistogram::new().quantile(0.5), Duration::ZERO);
    }
}
