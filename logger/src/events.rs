//! What `/events` says: the text and level of each event of a run. The events themselves come
//! from where things happen (the runner's [`RunEvent`]s, the run's end, the writer's own
//! drops and left-out messages); nothing here is inferred from the samples.

use crate::messages::level;
use haptic_driver::telemetry::{RunEnd, RunEvent};
use haptic_driver::tuning::TuningOutcome;

/// The level and text of a runner's event.
#[must_use]
pub fn describe(event: &RunEvent) -> (u8, String) {
    match *event {
        RunEvent::ContactBegin => (level::INFO, "contact begin".into()),
        RunEvent::ContactEnd => (level::INFO, "contact end".into()),
        RunEvent::FirstSaturation => (level::WARNING, "torque saturated at the motor's limit".into()),
        RunEvent::Generating { energy_j, true_basis } => {
            let basis = if true_basis { "true" } else { "estimated" };
            let text = format!(
                "instability detected: {basis} device energy {energy_j:.4} J < 0, the interface is generating energy"
            );
            (level::WARNING, text)
        }
        RunEvent::Tuned(tuned) => match tuned.outcome {
            TuningOutcome::Applied => {
                (level::INFO, format!("tuned: {} = {} from this VE update", tuned.name, tuned.value))
            }
            TuningOutcome::Waiting => (
                level::INFO,
                format!(
                    "tuning requested: {} = {} waits until it adds no energy (out of contact)",
                    tuned.name, tuned.value
                ),
            ),
            TuningOutcome::Refused(why) => {
                (level::WARNING, format!("tuning refused: {} = {}: {why}", tuned.name, tuned.value))
            }
        },
        RunEvent::NonFiniteVe => (
            level::ERROR,
            "the VE answered a non-finite value: the answer is not used or recorded, and the run stops"
                .into(),
        ),
    }
}

/// The level and text of the run's last event: how it ended.
#[must_use]
pub fn end(end: &RunEnd) -> (u8, String) {
    match (&end.error, end.interrupted) {
        (Some(error), _) => {
            (level::ERROR, format!("fault: {error}; motor disabled after {} steps", end.ticks))
        }
        (None, true) => {
            (level::WARNING, format!("run interrupted after {} steps; motor disabled", end.ticks))
        }
        (None, false) => (level::INFO, format!("run end: {} steps completed", end.ticks)),
    }
}

/// Records the control loop could not queue.
#[must_use]
pub fn dropped(count: u64) -> String {
    format!("{count} telemetry records dropped: the writer fell behind the control loop")
}

/// The first message of `topic` left out for a non-finite number.
#[must_use]
pub fn left_out(topic: &str) -> String {
    format!(
        "a message on {topic} held a non-finite value (NaN or ∞) and was left out: its schema says number"
    )
}

/// Every message left out, per topic, said once at the end.
#[must_use]
pub fn left_out_in_all<'a>(counts: impl IntoIterator<Item = (&'a str, u64)>) -> String {
    let counts: Vec<String> =
        counts.into_iter().filter(|&(_, n)| n > 0).map(|(topic, n)| format!("{n} on {topic}")).collect();
    format!("messages left out for non-finite values: {}", counts.join(", "))
}
