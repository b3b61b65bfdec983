//! How well a real-time loop kept time: percentiles of lateness, period error and VE latency.

use super::sched::SchedulingReport;

/// Percentiles of a distribution of durations, µs.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Percentiles {
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// Largest.
    pub max_us: f64,
}

/// A distribution of durations in constant memory: a histogram with three significant
/// digits (relative error at most 0.1 %) from 1 ns to one hour, longer durations counted as
/// one hour. 33 792 counters (about 270 KB, by the crate's layout) whatever the run's length
/// or rate; recording never allocates.
#[derive(Clone, Debug)]
pub struct Durations(hdrhistogram::Histogram<u64>);

impl Durations {
    /// The longest duration told apart, ns (one hour).
    pub const MAX_NS: u64 = 3_600_000_000_000;

    /// An empty distribution.
    #[must_use]
    pub fn new() -> Self {
        // bounds and precision are constants hdrhistogram accepts (1 <= 2·low <= high, 3 digits)
        let histogram = hdrhistogram::Histogram::new_with_bounds(1, Self::MAX_NS, 3)
            .unwrap_or_else(|_| unreachable!("constant histogram bounds"));
        Self(histogram)
    }

    /// Counts one duration of `ns` nanoseconds (clamped to [`MAX_NS`](Self::MAX_NS)).
    pub fn record(&mut self, ns: u64) {
        self.0.saturating_record(ns.min(Self::MAX_NS));
    }

    /// Durations counted.
    #[must_use]
    pub fn len(&self) -> u64 {
        self.0.len()
    }

    /// Whether none was counted.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Its percentiles, µs (all zero when empty).
    #[must_use]
    pub fn percentiles(&self) -> Percentiles {
        if self.0.is_empty() {
            return Percentiles::default();
        }
        let at = |q: f64| self.0.value_at_quantile(q) as f64 * 1e-3;
        Percentiles {
            p50_us: at(0.5),
            p99_us: at(0.99),
            p999_us: at(0.999),
            max_us: self.0.max() as f64 * 1e-3,
        }
    }
}

impl Default for Durations {
    fn default() -> Self {
        Self::new()
    }
}

/// How well the loop kept time.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct TimingStats {
    /// Control steps run.
    pub steps: u64,
    /// How late each step started after its deadline.
    pub lateness: Percentiles,
    /// `|period − T|` between consecutive step starts (the jitter).
    pub period_error: Percentiles,
    /// Steps that started a whole period or more late.
    pub deadline_misses: u64,
    /// From sending a message to the VE to taking its answer.
    pub ve_latency: Percentiles,
    /// VE periods whose answer was not back when the next message was due.
    pub ve_stalls: u64,
    /// Messages the VE thread's queue had no room for (lost, as on a congested link).
    pub ve_queue_full: u64,
    /// The most records the telemetry sink had queued.
    pub max_sink_queue: u64,
    /// The real-time service the haptic thread asked for and got.
    pub scheduling: SchedulingReport,
    /// The link to the other half in another process, if the run had one.
    pub link: Option<LinkStats>,
    /// Whether these are a device's figures as its telemetry told them (the steps, their
    /// lateness and deadline misses, and the link; nothing else is measured).
    pub from_device: bool,
}

/// How a wire to the other half behaved.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct LinkStats {
    /// From sending an up message to taking the answer that echoes it.
    pub round_trip: Percentiles,
    /// Frames sent.
    pub sent: u64,
    /// Frames the transport could not send (dropped).
    pub send_failed: u64,
    /// Valid frames taken.
    pub received: u64,
    /// Frames missing from the peer's sequence (lost on the way, or overtaken).
    pub lost: u64,
    /// Frames dropped for arriving after a newer one (reordered, duplicated).
    pub reordered: u64,
    /// Answers that arrived after the next message had been sent (late).
    pub late: u64,
    /// Frames dropped as garbage (framing, checksum, version, length, malformed).
    pub invalid: u64,
    /// Frames dropped for another connection or address.
    pub foreign: u64,
    /// The longest time without a valid frame from the peer, ms (what the link timeout must
    /// exceed for the run to go on).
    pub longest_silence_ms: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_within_a_tenth_of_a_percent_and_the_maximum_is_kept() {
        let mut d = Durations::new();
        assert_eq!(d.percentiles(), Percentiles::default());
        // 1, 2, …, 100 000 ns
        for ns in 1..=100_000 {
            d.record(ns);
        }
        assert_eq!(d.len(), 100_000);
        assert_eq!(d.0.distinct_values(), 33_792, "the counters, whatever the run's length");
        let p = d.percentiles();
        for (got_us, want_us) in [(p.p50_us, 50.0), (p.p99_us, 99.0), (p.p999_us, 99.9), (p.max_us, 100.0)] {
            assert!((got_us - want_us).abs() <= want_us * 1e-3, "{got_us} µs, want {want_us} µs");
        }
    }

    #[test]
    fn a_duration_beyond_an_hour_counts_as_an_hour() {
        let mut d = Durations::new();
        d.record(0);
        d.record(u64::MAX);
        let max_us = d.percentiles().max_us;
        assert!((max_us - 3.6e9).abs() <= 3.6e9 * 1e-3, "{max_us}");
    }
}
