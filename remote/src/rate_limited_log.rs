//! Saying what a peer did wrong without letting the peer fill the log: refused hellos,
//! dropped frames and the like, at a bounded rate.
//!
//! The rule: of each kind of event (a refused hello, an invalid frame, …), the first
//! [`FIRST_IN_FULL`] are said in full, one line each; after that, events are only counted,
//! and at most one summary line per [`SUMMARY_EVERY`] says how many of each kind came since
//! the last line, and how many in all. Whatever a peer sends, a log therefore grows by at
//! most `FIRST_IN_FULL` lines per kind plus one line a second. A summary still owed when the
//! events stop is said by [`RateLimitedLog::flush`] (the process-wide [`refused`] log flushes
//! itself within a second, from a thread of its own).
//!
//! `haptic serve-ve`, `haptic device` and the host of a device run (`haptic run --backend`)
//! all say their refusals and drops through here.

use std::fmt::Write as _;
use std::sync::{Mutex, MutexGuard, Once, PoisonError};
use std::time::{Duration, Instant};

/// How many events of each kind are said in full before they are only counted.
pub const FIRST_IN_FULL: u64 = 3;

/// The least time between two summary lines.
pub const SUMMARY_EVERY: Duration = Duration::from_secs(1);

/// The events of one kind.
#[derive(Clone, Debug)]
struct Kind {
    name: &'static str,
    total: u64,
    said: u64,
    /// Counted since the last line that covered this kind.
    unsaid: u64,
}

/// A log of a peer's misdeeds at a bounded rate (see the module's documentation); its lines
/// go to `W` (stderr unless told).
pub struct RateLimitedLog<W = fn(&str)> {
    kinds: Vec<Kind>,
    last_summary: Instant,
    out: W,
}

impl<W> core::fmt::Debug for RateLimitedLog<W> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("RateLimitedLog").field("kinds", &self.kinds).finish_non_exhaustive()
    }
}

/// One line on stderr.
fn to_stderr(line: &str) {
    eprintln!("{line}");
}

impl RateLimitedLog {
    /// A log to stderr.
    #[must_use]
    pub fn stderr() -> Self {
        Self::new(to_stderr)
    }
}

impl<W: FnMut(&str)> RateLimitedLog<W> {
    /// A log whose lines go to `out`.
    pub fn new(out: W) -> Self {
        Self { kinds: Vec::new(), last_summary: Instant::now(), out }
    }

    /// `count` events of `kind` (a short noun phrase: "refused hellos", "invalid frames"); the
    /// first few of the kind are said as `message` makes them (built only when said).
    pub fn note(&mut self, kind: &'static str, count: u64, message: impl FnOnce() -> String) {
        self.note_at(Instant::now(), kind, count, message);
    }

    /// [`note`](Self::note) at `now`.
    fn note_at(&mut self, now: Instant, kind: &'static str, count: u64, message: impl FnOnce() -> String) {
        if count == 0 {
            return;
        }
        let index = match self.kinds.iter().position(|k| k.name == kind) {
            Some(index) => index,
            None => {
                self.kinds.push(Kind { name: kind, total: 0, said: 0, unsaid: 0 });
                self.kinds.len() - 1
            }
        };
        let entry = &mut self.kinds[index];
        entry.total += count;
        if entry.said < FIRST_IN_FULL {
            entry.said += 1;
            entry.unsaid += count - 1;
            let mut line = message();
            if entry.said == FIRST_IN_FULL {
                let _ = write!(line, " (further {kind}: at most one summary a second)");
            }
            (self.out)(&line);
        } else {
            entry.unsaid += count;
        }
        if now.duration_since(self.last_summary) >= SUMMARY_EVERY {
            self.summarize(now);
        }
    }

    /// Says the summary still owed, if any: the events counted and not said since the last
    /// line.
    pub fn flush(&mut self) {
        self.summarize(Instant::now());
    }

    /// Whether a summary is owed.
    #[must_use]
    pub fn owes(&self) -> bool {
        self.kinds.iter().any(|k| k.unsaid > 0)
    }

    fn summarize(&mut self, now: Instant) {
        if !self.owes() {
            return;
        }
        let seconds = now.duration_since(self.last_summary).as_secs_f64();
        let mut line = String::new();
        for kind in self.kinds.iter_mut().filter(|k| k.unsaid > 0) {
            let sep = if line.is_empty() { "" } else { "; " };
            let _ = write!(line, "{sep}{} more {} ({} in all)", kind.unsaid, kind.name, kind.total);
            kind.unsaid = 0;
        }
        let _ = write!(line, " in the last {seconds:.1} s");
        (self.out)(&line);
        self.last_summary = now;
    }
}

/// The process-wide log, and whether its flushing thread runs.
static GLOBAL: Mutex<Option<RateLimitedLog>> = Mutex::new(None);
static FLUSHER: Once = Once::new();

fn global() -> MutexGuard<'static, Option<RateLimitedLog>> {
    GLOBAL.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Notes `count` events of `kind` in the process-wide log to stderr (see
/// [`RateLimitedLog::note`]); a summary still owed is said within about a second, from a
/// thread this starts the first time.
pub fn refused(kind: &'static str, count: u64, message: impl FnOnce() -> String) {
    global().get_or_insert_with(RateLimitedLog::stderr).note(kind, count, message);
    FLUSHER.call_once(|| {
        let _ = std::thread::Builder::new().name("rate-limited-log".into()).spawn(|| loop {
            std::thread::sleep(SUMMARY_EVERY);
            let mut log = global();
            if let Some(log) =
                log.as_mut().filter(|log| log.owes() && log.last_summary.elapsed() >= SUMMARY_EVERY)
            {
                log.flush();
            }
        });
    });
}

/// Notes a refused hello in the process-wide log: `refused a hello: {reason}` (the first
/// few in full), under the kind "refused hellos".
pub fn refused_hello(reason: &dyn core::fmt::Display) {
    refused("refused hellos", 1, || format!("refused a hello: {reason}"));
}

/// Says the summary the process-wide log owes now (before a process exits).
pub fn flush_refused() {
    if let Some(log) = global().as_mut() {
        log.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_few_of_each_kind_are_said_then_one_summary_a_second() {
        let mut lines = Vec::new();
        {
            let mut log = RateLimitedLog::new(|line: &str| lines.push(line.to_owned()));
            let start = log.last_summary;
            // 10 000 refused hellos and 500 invalid frames over 2.5 s
            for i in 0..10_000_u64 {
                let at = start + Duration::from_micros(i * 250);
                log.note_at(at, "refused hellos", 1, || format!("refused hello {i}"));
                if i % 20 == 0 {
                    log.note_at(at, "invalid frames", 1, || format!("invalid frame {i}"));
                }
            }
            log.summarize(start + Duration::from_millis(2_600));
        }
        assert_eq!(lines.len(), 3 + 3 + 3, "{lines:#?}");
        assert!(lines[0] == "refused hello 0" && lines[1] == "invalid frame 0", "{lines:#?}");
        assert!(lines[3].starts_with("refused hello 2 (further refused hellos"), "{lines:#?}");
        let summaries: Vec<_> = lines.iter().filter(|l| l.contains(" more ")).collect();
        assert_eq!(summaries.len(), 3, "at 1 s, 2 s and the flush: {lines:#?}");
        assert!(
            summaries[2].contains("(10000 in all)") && summaries[2].contains("(500 in all)"),
            "{lines:#?}"
        );
        let counted: u64 = summaries
            .iter()
            .flat_map(|l| l.split("; "))
            .filter(|part| part.contains("refused hellos"))
            .map(|part| part.split(' ').next().unwrap().parse::<u64>().unwrap())
            .sum();
        assert_eq!(counted, 10_000 - 3, "every refusal counted once: {lines:#?}");
    }

    #[test]
    fn a_batch_counts_all_its_events_and_nothing_is_owed_after_a_flush() {
        let mut lines = Vec::new();
        let mut log = RateLimitedLog::new(|line: &str| lines.push(line.to_owned()));
        log.note("dropped frames", 0, || unreachable!("nothing to say"));
        log.note("dropped frames", 7, || "7 dropped".into());
        assert!(log.owes());
        log.flush();
        assert!(!log.owes());
        log.flush();
        drop(log);
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(lines[1].starts_with("6 more dropped frames (7 in all)"), "{lines:?}");
    }
}
