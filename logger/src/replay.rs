//! A recording played back as the telemetry it was written from, so that any
//! [`TelemetrySink`] (the run summary, above all) judges a recorded run, from the simulator or
//! from hardware, exactly as it would have judged it live.
//!
//! `/handle` and `/energy` give every control step (the last pair, written one period after
//! the last step with the motor off, is the run's end), `/ve` every VE update, delivered
//! before the step it happened in, as the runner does. What a recording does not hold is left
//! at its default: the controller's force before saturation (the applied torque stands for
//! it) and the waves.

use crate::channels;
use crate::messages::{EnergyMessage, HandleMessage, VeMessage};
use crate::read::{Decoded, Recording};
use haptic_driver::energy::{EnergyMinima, EnergySample};
use haptic_driver::scheme::VeOutput;
use haptic_driver::telemetry::{RunEnd, TelemetrySink, TickSample, VeSample};
use haptic_hal::HandleTruth;

/// What replaying a recording found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Replayed {
    /// Control steps delivered.
    pub ticks: u64,
    /// VE updates delivered.
    pub ve_updates: u64,
}

fn decode<T: serde::de::DeserializeOwned>(message: &Decoded) -> Option<T> {
    serde_json::from_value(message.value.clone()).ok()
}

fn energy(message: &EnergyMessage) -> EnergySample {
    EnergySample {
        device_j: message.device_j,
        estimate_j: message.device_estimate_j,
        true_j: (!message.device_true_j.is_nan()).then_some(message.device_true_j),
        ve_j: message.ve_j,
        transform_j: message.transform_j,
        hold_j: message.hold_j,
    }
}

/// Feeds `sink` every step and VE update of `recording`, then its end. A step whose
/// `/handle` or `/energy` message does not decode ends the replay there. The failure of a
/// run that faulted is not rebuilt (the `/events` say what it was): its end carries no error.
pub fn replay<S: TelemetrySink>(recording: &Recording, sink: &mut S) -> Replayed {
    let handles: Vec<HandleMessage> = recording.topic(channels::HANDLE.topic).map_while(decode).collect();
    let energies: Vec<EnergyMessage> = recording.topic(channels::ENERGY.topic).map_while(decode).collect();
    let ves: Vec<VeMessage> = recording.topic(channels::VE.topic).filter_map(decode).collect();
    let origin = recording.topic(channels::HANDLE.topic).next().map_or(0, |m| m.log_time_ns);
    let times: Vec<u64> =
        recording.topic(channels::HANDLE.topic).map(|m| m.log_time_ns.saturating_sub(origin)).collect();
    let steps = handles.len().min(energies.len());
    let event = |prefix: &str| {
        recording
            .topic(channels::EVENTS.topic)
            .any(|m| m.value["message"].as_str().is_some_and(|t| t.starts_with(prefix)))
    };
    // a run that ended (not one that faulted) wrote its end: one more /handle–/energy pair,
    // one period after the last step
    let faulted = event("fault:");
    let ticks = if faulted { steps } else { steps.saturating_sub(1) };
    let mut minima = EnergyMinima { true_j: Some(0.0), ..EnergyMinima::default() };
    let mut next_ve = ves.iter().peekable();
    let mut ve_updates = 0;
    for k in 0..steps {
        let (handle, e) = (&handles[k], energy(&energies[k]));
        minima.device_j = minima.device_j.min(e.device_j);
        minima.estimate_j = minima.estimate_j.min(e.estimate_j);
        minima.true_j = match (minima.true_j, e.true_j) {
            (Some(m), Some(t)) => Some(m.min(t)),
            _ => None,
        };
        if k == ticks {
            break;
        }
        while let Some(ve) = next_ve.next_if(|ve| ve.tick <= k as u64) {
            ve_updates += 1;
            sink.ve(&VeSample {
                tick: ve.tick,
                time_ns: times[k],
                ve: VeOutput {
                    position_rad: ve.position_rad,
                    velocity_rad_s: ve.velocity_rad_s,
                    force_nm: ve.force_nm,
                    penetration_rad: ve.penetration_rad,
                    ..VeOutput::default()
                },
            });
        }
        let truth = (!handle.true_angle_rad.is_nan()).then_some(HandleTruth {
            angle_rad: handle.true_angle_rad,
            velocity_rad_s: handle.true_velocity_rad_s,
            hand_torque_nm: handle.hand_torque_nm,
            motor_torque_nm: handle.torque_nm,
        });
        sink.tick(&TickSample {
            tick: k as u64,
            time_ns: times[k],
            angle_rad: handle.angle_rad,
            velocity_rad_s: handle.velocity_rad_s,
            force_nm: -handle.torque_nm,
            torque_nm: handle.torque_nm,
            saturated: handle.saturated,
            wave: None,
            truth,
            energy: e,
        });
    }
    let last = (steps > 0).then(|| steps - 1);
    sink.end(&RunEnd {
        ticks: ticks as u64,
        time_ns: last.map_or(0, |k| times[k]),
        final_angle_rad: last.filter(|_| !faulted).map(|k| handles[k].angle_rad),
        energy: last.map_or_else(EnergySample::default, |k| energy(&energies[k])),
        minima,
        interrupted: event("run interrupted"),
        error: None,
    });
    Replayed { ticks: ticks as u64, ve_updates }
}
