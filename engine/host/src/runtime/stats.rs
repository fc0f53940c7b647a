//! Timing statistics of a periodic loop: a fixed histogram, so recording never allocates.

use driver_api::LatencyHistogram;
use std::time::Duration;

/// Periods and deadline misses of one periodic task.
#[derive(Debug, Clone)]
pub struct LoopStats {
    /// The nominal period.
    pub period: Duration,
    /// Cycles run.
    pub cycles: u64,
    /// Cycles that started later than the tolerance after their release time.
    pub missed: u64,
    /// The longest run of consecutive misses.
    pub max_consecutive_missed: u64,
    /// The longest time between two cycle starts.
    pub max_gap: Duration,
    gaps: LatencyHistogram,
    /// Per cycle: the wait for the cell's lock (held by a leaf's call on the tree thread).
    pub lock_wait: LatencyHistogram,
    /// Per cycle: the work under the lock (the cell's step: every device read, controller
    /// update and servo command).
    pub work: LatencyHistogram,
}

impl LoopStats {
    pub fn new(period: Duration) -> Self {
        Self {
            period,
            cycles: 0,
            missed: 0,
            max_consecutive_missed: 0,
            max_gap: Duration::ZERO,
            gaps: LatencyHistogram::new(),
            lock_wait: LatencyHistogram::new(),
            work: LatencyHistogram::new(),
        }
    }

    /// Records the time since the previous cycle started.
    pub fn record_gap(&mut self, gap: Duration) {
        self.gaps.record(gap);
        self.max_gap = self.max_gap.max(gap);
    }

    /// The gap below which a fraction `q` (0..=1) of the recorded gaps lie, to 1 µs.
    pub fn gap_quantile(&self, q: f64) -> Duration {
        self.gaps.quantile(q)
    }

    /// One line for a run summary.
    pub fn summary(&self) -> String {
        let mut line = format!(
            "{} cycles at {:.3} ms: gap p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms; {} missed deadlines (longest run {})",
            self.cycles,
            self.period.as_secs_f64() * 1e3,
            self.gap_quantile(0.5).as_secs_f64() * 1e3,
            self.gap_quantile(0.99).as_secs_f64() * 1e3,
            self.max_gap.as_secs_f64() * 1e3,
            self.missed,
            self.max_consecutive_missed
        );
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        if self.work.count() > 0 {
            line += &format!(
                "; cell lock wait p99 {:.3} ms, max {:.3} ms; step p99 {:.3} ms, max {:.3} ms",
                ms(self.lock_wait.quantile(0.99)),
                ms(self.lock_wait.max()),
                ms(self.work.quantile(0.99)),
                ms(self.work.max())
            );
        }
        line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_come_from_the_histogram() {
        let mut s = LoopStats::new(Duration::from_millis(1));
        for _ in 0..98 {
            s.record_gap(Duration::from_micros(1000));
        }
        s.record_gap(Duration::from_micros(1500));
        s.record_gap(Duration::from_millis(30));
        assert_eq!(s.gap_quantile(0.5), Duration::from_micros(1001));
        assert_eq!(s.gap_quantile(0.99), Duration::from_micros(1501));
        assert_eq!(s.gap_quantile(1.0), Duration::from_millis(30));
        assert_eq!(s.max_gap, Duration::from_millis(30));
    }
}
