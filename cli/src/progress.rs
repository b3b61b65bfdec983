//! A long simulated run's progress bar: on a terminal only, and only once the run has taken
//! more than [`SHOWN_AFTER`] of wall time (a default 5-s run ends long before, and prints
//! nothing more than it did). Virtual time only: a real-time run's steps run on the haptic
//! thread, which draws nothing.

use haptic_driver::telemetry::{RunEnd, TelemetrySink, TickSample};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Wall time after which a run shows its progress.
pub const SHOWN_AFTER: Duration = Duration::from_secs(2);

/// Steps between two looks at the clock (a few µs of wall time in virtual time).
const CHECK_EVERY: u64 = 1 << 14;

/// The progress of one run, as a telemetry sink: it counts steps.
pub struct RunProgress {
    total_steps: u64,
    steps: u64,
    started: Instant,
    target: Option<ProgressDrawTarget>,
    bar: Option<ProgressBar>,
}

impl RunProgress {
    /// The progress of a run of `total_steps`, drawn on stderr if it is a terminal and the
    /// run is in virtual time; otherwise a sink that never draws.
    #[must_use]
    pub fn on_stderr(total_steps: u64, realtime: bool) -> Self {
        let target = (!realtime && std::io::stderr().is_terminal()).then(ProgressDrawTarget::stderr);
        Self::drawn_on(target, total_steps, Instant::now())
    }

    /// The progress of a run of `total_steps` started at `started`, drawn on `target`.
    fn drawn_on(target: Option<ProgressDrawTarget>, total_steps: u64, started: Instant) -> Self {
        Self { total_steps, steps: 0, started, target, bar: None }
    }

    /// Steps counted so far that the bar shows (`None`: no bar yet).
    #[must_use]
    pub fn shown(&self) -> Option<u64> {
        self.bar.as_ref().map(ProgressBar::position)
    }
}

impl TelemetrySink for RunProgress {
    #[inline]
    fn tick(&mut self, _sample: &TickSample) {
        self.steps += 1;
        if !self.steps.is_multiple_of(CHECK_EVERY) {
            return;
        }
        if let Some(bar) = &self.bar {
            bar.set_position(self.steps);
        } else if self.started.elapsed() > SHOWN_AFTER {
            if let Some(target) = self.target.take() {
                let bar = ProgressBar::with_draw_target(Some(self.total_steps), target);
                bar.set_style(
                    ProgressStyle::with_template("{bar:40} {percent}% of the run, {elapsed} (eta {eta})")
                        .unwrap_or_else(|_| ProgressStyle::default_bar()),
                );
                bar.set_position(self.steps);
                self.bar = Some(bar);
            }
        }
    }

    fn end(&mut self, _end: &RunEnd) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(progress: &mut RunProgress, steps: u64) {
        for _ in 0..steps {
            progress.tick(&TickSample::default());
        }
    }

    #[test]
    fn a_run_shows_its_progress_only_after_two_seconds_and_only_where_it_can_draw() {
        let long_ago = Instant::now() - Duration::from_secs(3);
        let mut drawn = RunProgress::drawn_on(Some(ProgressDrawTarget::hidden()), 100_000, long_ago);
        run(&mut drawn, CHECK_EVERY - 1);
        assert_eq!(drawn.shown(), None, "between two looks at the clock");
        run(&mut drawn, 1);
        assert_eq!(drawn.shown(), Some(CHECK_EVERY));
        run(&mut drawn, CHECK_EVERY);
        assert_eq!(drawn.shown(), Some(2 * CHECK_EVERY));
        drawn.end(&RunEnd::default());
        assert_eq!(drawn.shown(), None, "cleared at the end");
        // a run younger than two seconds, and one with nowhere to draw, show nothing
        let mut young = RunProgress::drawn_on(Some(ProgressDrawTarget::hidden()), 100_000, Instant::now());
        run(&mut young, 2 * CHECK_EVERY);
        assert_eq!(young.shown(), None);
        let mut piped = RunProgress::drawn_on(None, 100_000, long_ago);
        run(&mut piped, 2 * CHECK_EVERY);
        assert_eq!(piped.shown(), None);
    }
}
