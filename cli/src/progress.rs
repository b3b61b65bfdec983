//! Progress on long work, on a terminal only, and only once the work has taken more than
//! [`SHOWN_AFTER`] of wall time (a default 5-s run ends long before, and prints nothing more
//! than it did):
//!
//! * [`RunProgress`]: a long simulated run's bar, in virtual time (the run's own thread
//!   draws it). A run in real time or across a wire counts its steps with [`StepCount`] for
//!   a [`Working::counting`] bar on a thread of its own.
//! * [`Working`]: work of no known length (reading and judging a recording, exporting or
//!   plotting it): a spinner with what is being done and the time it has taken, cleared
//!   before the command prints its result; or, [`counting`](Working::counting), a bar of
//!   work whose count another thread keeps (a multi-axis run, an analysis).

use haptic_driver::telemetry::{RunEnd, TelemetrySink, TickSample};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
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

/// A sink that counts the steps it sees into an atomic that a [`Working::counting`] bar
/// reads: the progress of a run in real time or across a wire, whose sinks run on threads
/// that draw nothing (one relaxed increment a step).
pub struct StepCount(pub Arc<AtomicU64>);

impl TelemetrySink for StepCount {
    #[inline]
    fn tick(&mut self, _sample: &TickSample) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }
}

/// A spinner for work of no known length, drawn by a thread of its own from
/// [`SHOWN_AFTER`] on until [`done`](Self::done) (or the drop).
pub struct Working {
    stop: Arc<AtomicBool>,
    shown: Arc<AtomicBool>,
    /// The count a counting bar last drew.
    drawn: Arc<AtomicU64>,
    thread: Option<JoinHandle<()>>,
}

impl Working {
    /// Starts the spinner for `what` (drawn on stderr if it is a terminal).
    #[must_use]
    pub fn start(what: &str) -> Self {
        let target = std::io::stderr().is_terminal().then(ProgressDrawTarget::stderr);
        Self::drawn_on(target, what, SHOWN_AFTER)
    }

    /// A bar for `what`, work of `total` steps whose count `done` the work keeps (a
    /// multi-axis run: its steps in virtual time), drawn on stderr if it is a terminal.
    #[must_use]
    pub fn counting(what: &str, total: u64, done: Arc<AtomicU64>) -> Self {
        let target = std::io::stderr().is_terminal().then(ProgressDrawTarget::stderr);
        Self::drawn_on_counting(target, what, SHOWN_AFTER, Some((total, done)))
    }

    /// The spinner of `what` on `target`, shown from `after` on.
    fn drawn_on(target: Option<ProgressDrawTarget>, what: &str, after: Duration) -> Self {
        Self::drawn_on_counting(target, what, after, None)
    }

    /// [`drawn_on`](Self::drawn_on), a bar of `count`'s total and count if there is one.
    fn drawn_on_counting(
        target: Option<ProgressDrawTarget>,
        what: &str,
        after: Duration,
        count: Option<(u64, Arc<AtomicU64>)>,
    ) -> Self {
        let (stop, shown) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicBool::new(false)));
        let drawn = Arc::new(AtomicU64::new(0));
        let thread = target.map(|target| {
            let (stop, shown, what) = (Arc::clone(&stop), Arc::clone(&shown), what.to_owned());
            let drawn = Arc::clone(&drawn);
            std::thread::spawn(move || {
                let started = Instant::now();
                while started.elapsed() < after {
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
                let (bar, template) = match &count {
                    Some((total, _)) => (
                        ProgressBar::with_draw_target(Some(*total), target),
                        "{bar:40} {percent}% of {msg}, {elapsed} (eta {eta})",
                    ),
                    None => (ProgressBar::with_draw_target(None, target), "{spinner} {msg}, {elapsed}"),
                };
                bar.set_style(
                    ProgressStyle::with_template(template)
                        .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                );
                bar.set_message(what);
                shown.store(true, Ordering::Relaxed);
                while !stop.load(Ordering::Relaxed) {
                    match &count {
                        Some((_, done)) => {
                            let position = done.load(Ordering::Relaxed);
                            bar.set_position(position);
                            drawn.store(position, Ordering::Relaxed);
                        }
                        None => bar.tick(),
                    }
                    std::thread::sleep(Duration::from_millis(100));
                }
                bar.finish_and_clear();
                shown.store(false, Ordering::Relaxed);
            })
        });
        Self { stop, shown, drawn, thread }
    }

    /// The count a counting bar last drew (0 before it is shown).
    #[must_use]
    pub fn drawn(&self) -> u64 {
        self.drawn.load(Ordering::Relaxed)
    }

    /// Whether the spinner is on the screen.
    #[must_use]
    pub fn shown(&self) -> bool {
        self.shown.load(Ordering::Relaxed)
    }

    /// The work is done: the spinner is cleared (and its thread gone) when this returns.
    pub fn done(self) {}
}

impl Drop for Working {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_count_counts_every_step_its_sink_sees() {
        let count = Arc::new(AtomicU64::new(0));
        let mut sink = StepCount(Arc::clone(&count));
        for _ in 0..1234 {
            sink.tick(&TickSample::default());
        }
        sink.end(&RunEnd::default());
        assert_eq!(count.load(Ordering::Relaxed), 1234);
    }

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

    #[test]
    fn work_shows_a_spinner_only_once_it_takes_long_and_clears_it_when_done() {
        let long = Working::drawn_on(Some(ProgressDrawTarget::hidden()), "reading", Duration::ZERO);
        let until = Instant::now() + Duration::from_secs(5);
        while !long.shown() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(long.shown(), "shown once the work took longer than the delay");
        let shown = Arc::clone(&long.shown);
        long.done();
        assert!(!shown.load(Ordering::Relaxed), "cleared when done returns");
        // quick work, and work with nowhere to draw, show nothing
        let quick = Working::drawn_on(Some(ProgressDrawTarget::hidden()), "reading", Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(50));
        assert!(!quick.shown());
        let started = Instant::now();
        quick.done();
        assert!(started.elapsed() < Duration::from_secs(1), "done does not wait for the delay");
        let piped = Working::drawn_on(None, "reading", Duration::ZERO);
        std::thread::sleep(Duration::from_millis(50));
        assert!(!piped.shown());
    }

    #[test]
    fn counted_work_shows_a_bar_once_it_takes_long_and_nothing_when_piped() {
        let done = Arc::new(AtomicU64::new(0));
        let count = || Some((1000, Arc::clone(&done)));
        let long = Working::drawn_on_counting(
            Some(ProgressDrawTarget::hidden()),
            "the run",
            Duration::ZERO,
            count(),
        );
        let until = Instant::now() + Duration::from_secs(5);
        while !long.shown() && Instant::now() < until {
            done.fetch_add(1, Ordering::Relaxed);
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(long.shown());
        // the bar follows the count the work keeps
        done.store(700, Ordering::Relaxed);
        let until = Instant::now() + Duration::from_secs(5);
        while long.drawn() != 700 && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(10));
        }
        assert_eq!(long.drawn(), 700);
        long.done();
        let piped = Working::drawn_on_counting(None, "the run", Duration::ZERO, count());
        std::thread::sleep(Duration::from_millis(50));
        assert!(!piped.shown());
        let quick = Working::drawn_on_counting(
            Some(ProgressDrawTarget::hidden()),
            "the run",
            Duration::from_secs(60),
            count(),
        );
        std::thread::sleep(Duration::from_millis(50));
        assert!(!quick.shown());
    }
}
