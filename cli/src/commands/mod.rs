//! The subcommands, each returning what went wrong as a [`Failure`] with its exit status.

pub mod analyze;
pub mod device;
pub mod export;
pub mod impedance;
pub mod inspect;
pub mod plot;
pub mod run;
pub mod serve_ve;
pub mod shootout;
pub mod space;
pub mod sweep;
pub mod sweep_space;

use haptic_lab::sweep::{Parallelism, Progress};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::{Mutex, MutexGuard, PoisonError};

/// Why a command did not succeed.
#[derive(Debug)]
pub enum Failure {
    /// Bad input: a parameter, a file that cannot be read or is not a valid recording. Exit 2.
    BadInput(String),
    /// The run itself failed (a device fault, a recording that could not be written). Exit 1.
    Failed(String),
    /// Stopped by a signal: exit 130 (SIGINT) or 143 (SIGTERM).
    Interrupted(u8),
}

impl Failure {
    /// The process exit status.
    #[must_use]
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::BadInput(_) => 2,
            Self::Failed(_) => 1,
            Self::Interrupted(code) => *code,
        }
    }

    /// The one-line message for stderr, if any, [in plain words](in_plain_words).
    #[must_use]
    pub fn message(&self) -> Option<String> {
        match self {
            Self::BadInput(m) | Self::Failed(m) => Some(in_plain_words(m)),
            Self::Interrupted(_) => None,
        }
    }
}

/// `message` as a user reads it: the ` (os error N)` that Rust appends to the system's
/// description of an I/O error dropped (the description says what happened; the number is
/// for a programmer, who has the library's error).
#[must_use]
pub fn in_plain_words(message: &str) -> String {
    const CODE: &str = " (os error ";
    let mut words = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(at) = rest.find(CODE) {
        let after = &rest[at + CODE.len()..];
        let digits = after.bytes().take_while(u8::is_ascii_digit).count();
        if digits > 0 && after[digits..].starts_with(')') {
            words.push_str(&rest[..at]);
            rest = &after[digits + 1..];
        } else {
            words.push_str(&rest[..at + CODE.len()]);
            rest = after;
        }
    }
    words.push_str(rest);
    words
}

/// What went wrong writing the recording at `path`, naming the file (an error creating it
/// names it already).
#[must_use]
pub fn recording_error(path: &std::path::Path, error: &haptic_logger::writer::LogError) -> String {
    match error {
        haptic_logger::writer::LogError::Create { .. } => error.to_string(),
        other => format!("{}: {other}", path.display()),
    }
}

/// Opens a recording, or says in one line why not.
///
/// # Errors
/// [`Failure::BadInput`] for a missing, truncated, corrupt or non-MCAP file.
pub fn open(path: &std::path::Path) -> Result<haptic_logger::read::Recording, Failure> {
    haptic_logger::read::Recording::open(path).map_err(|e| Failure::BadInput(e.to_string()))
}

/// Resolves `scenario` (the file `config`, if one was given, under the flags): an error that
/// the file alone makes, and the flags alone (`flags_alone`: the same flags over the
/// defaults) do not, names the file.
///
/// # Errors
/// [`Failure::BadInput`] with the reason, in one line.
pub fn resolve(
    scenario: &haptic_lab::scenario::Scenario,
    config: Option<&std::path::Path>,
    flags_alone: impl FnOnce() -> Option<haptic_lab::scenario::Scenario>,
) -> Result<haptic_lab::scenario::Resolved, Failure> {
    scenario.clone().resolve().map_err(|error| {
        let said = error.to_string();
        let says =
            |s: haptic_lab::scenario::Scenario| s.resolve().err().is_some_and(|e| e.to_string() == said);
        let from_file = config
            .and_then(|path| Some((path, haptic_lab::scenario_file::load_scenario(path).ok()?)))
            .filter(|(_, alone)| says(alone.clone()) && !flags_alone().is_some_and(says));
        Failure::BadInput(match from_file {
            Some((path, _)) => format!("{}: {said}", path.display()),
            None => said,
        })
    })
}

/// A figure's caption: the scenario a sweep or an analysis starts from (its swept or driven
/// values replace the matching ones). `driven`: how a command that drives the handle itself
/// does it and for how long (the scenario and its duration without it).
pub fn scenario_caption(base: &haptic_lab::scenario::Scenario, driven: Option<&str>) -> String {
    let ve = base.ve.name();
    let run = match driven {
        None => format!("{}, VE {ve}, {} s a run", base.scenario.name(), base.duration_s),
        Some(_) => format!("VE {ve}"),
    };
    let caption = format!(
        "base scenario: {run}, seed {}; {} scheme, T = {} ms, n = {}, b = {} N·m·s/rad, damper B = {} N·m·s/rad;\n\
         wall K = {} N·m/rad, D = {} N·m·s/rad; velocity estimator {}, drift compensation {} (swept values replace these)",
        base.seed,
        base.scheme.name(),
        base.period_s * 1e3,
        base.n,
        base.b,
        base.damping_nms_per_rad,
        base.wall.stiffness_nm_per_rad,
        base.wall.damping_nms_per_rad,
        base.velocity,
        base.drift_compensation,
    );
    match driven {
        Some(driven) => format!("{caption}\n{driven}"),
        None => caption,
    }
}

/// Checks, before any computation, that every output can be written: a figure's name ends in
/// `.png` or `.svg`, and each file's folder exists and takes a new file (tried, and the trial
/// file removed).
///
/// # Errors
/// [`Failure::BadInput`] naming the first output that cannot be written.
pub fn check_outputs<'a>(
    data: impl IntoIterator<Item = &'a std::path::Path>,
    figure: Option<&'a std::path::Path>,
) -> Result<(), Failure> {
    if let Some(plot) = figure {
        if !crate::figures::is_figure(plot) {
            return Err(Failure::BadInput(format!(
                "{}: the figure must end in .png or .svg",
                plot.display()
            )));
        }
    }
    for path in data.into_iter().chain(figure) {
        let existed = path.exists();
        std::fs::OpenOptions::new()
            .append(true)
            .create(true)
            .open(path)
            .map_err(|e| Failure::BadInput(format!("cannot write {}: {e}", path.display())))?;
        if !existed {
            let _ = std::fs::remove_file(path);
        }
    }
    Ok(())
}

impl crate::args::Report {
    /// Checks that the CSV and the figure can be written, before any computation.
    ///
    /// # Errors
    /// [`Failure::BadInput`] naming the output.
    pub fn check(&self) -> Result<(), Failure> {
        check_outputs(self.csv.as_deref(), self.plot.as_deref())
    }
}

/// Rows of serializable records as CSV, one column per field, in declaration order.
///
/// # Errors
/// [`Failure::Failed`] if a record does not serialize (it always does).
pub fn table<T: serde::Serialize>(rows: &[T]) -> Result<String, Failure> {
    let rows = rows
        .iter()
        .map(|r| serde_json::to_value(r).map(|v| haptic_logger::flat::flatten(&v)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Failure::Failed(e.to_string()))?;
    Ok(haptic_logger::flat::to_csv(&rows, &[]))
}

/// A sweep's progress bar on stderr: `start` draws a new one, `finish` clears it.
struct Bar(Mutex<Option<ProgressBar>>);

impl Bar {
    fn bar(&self) -> MutexGuard<'_, Option<ProgressBar>> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl Progress for Bar {
    fn start(&self, runs: u64) {
        let bar = ProgressBar::new(runs);
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} (eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        *self.bar() = Some(bar);
    }

    fn advance(&self) {
        if let Some(bar) = &*self.bar() {
            bar.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(bar) = self.bar().take() {
            bar.finish_and_clear();
        }
    }
}

/// The one progress bar of the process (a command runs one sweep at a time).
static BAR: Bar = Bar(Mutex::new(None));

/// How a sweep runs: on `threads` workers (`None`: one per core), with a progress bar on
/// stderr when it is a terminal.
#[must_use]
pub fn parallelism(threads: Option<usize>) -> Parallelism<'static> {
    let progress: Option<&'static dyn Progress> =
        if std::io::stderr().is_terminal() { Some(&BAR) } else { None };
    Parallelism { threads, progress }
}

#[cfg(test)]
mod tests {
    use super::in_plain_words;

    #[test]
    fn an_io_errors_code_is_dropped_and_nothing_else() {
        assert_eq!(
            in_plain_words("cannot read a.toml: No such file or directory (os error 2)"),
            "cannot read a.toml: No such file or directory"
        );
        assert_eq!(
            in_plain_words("x: Invalid argument (os error 22); y: Busy (os error 16)"),
            "x: Invalid argument; y: Busy"
        );
        for kept in ["no code here", "a (os error x) stays", "(os error 2 unclosed", "ends with (os error "] {
            assert_eq!(in_plain_words(kept), kept);
        }
    }
}
