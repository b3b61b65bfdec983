//! Between the driver's records and their wire forms.

use haptic_driver::energy::EnergySample;
use haptic_driver::runner::RunError;
use haptic_driver::scheme::{SchemeConfig, VeOutput};
use haptic_driver::telemetry::TickSample;
use haptic_driver::wave::Wave;
use haptic_hal::{encoder, motor, HandleTruth};
use haptic_ve::EnvironmentState;
use haptic_wire::{Energy, Report, StopReason, Telemetry, Truth, WavePair};

fn pair(wave: Option<Wave>) -> Option<WavePair> {
    wave.map(|w| WavePair { u: w.u, v: w.v })
}

fn wave(pair: Option<WavePair>) -> Option<Wave> {
    pair.map(|p| Wave { u: p.u, v: p.v })
}

/// What a VE update computed, as the wire carries it (its planar bodies are not sent).
#[must_use]
pub fn report(ve: &VeOutput) -> Report {
    Report {
        position_rad: ve.position_rad,
        velocity_rad_s: ve.velocity_rad_s,
        force_nm: ve.force_nm,
        penetration_rad: ve.penetration_rad,
        wave: pair(ve.wave),
        work_j: ve.work_j,
        replayed: ve.replayed,
        stored_j: ve.stored_j,
        stored_before_j: ve.stored_before_j,
        tank_j: ve.tank_j,
        correction_rad: ve.correction_rad,
        surface_rad: ve.state.surface_rad,
        body_rad: ve.state.body_rad,
        body_velocity_rad_s: ve.state.body_velocity_rad_s,
    }
}

/// Whether every number of a down frame is finite (a VE that blew up answers NaN).
#[must_use]
pub fn report_is_finite(down: &haptic_wire::Down) -> bool {
    let message = match down.message {
        haptic_wire::DownMessage::Wave { v, emitted_before } => v.is_finite() && emitted_before.is_finite(),
        haptic_wire::DownMessage::Power { force_nm } => force_nm.is_finite(),
    };
    message && ve_output(&down.report).is_finite()
}

/// The VE update a report describes.
#[must_use]
pub fn ve_output(report: &Report) -> VeOutput {
    VeOutput {
        position_rad: report.position_rad,
        velocity_rad_s: report.velocity_rad_s,
        force_nm: report.force_nm,
        penetration_rad: report.penetration_rad,
        wave: wave(report.wave),
        work_j: report.work_j,
        replayed: report.replayed,
        stored_j: report.stored_j,
        stored_before_j: report.stored_before_j,
        tank_j: report.tank_j,
        correction_rad: report.correction_rad,
        state: EnvironmentState {
            surface_rad: report.surface_rad,
            body_rad: report.body_rad,
            body_velocity_rad_s: report.body_velocity_rad_s,
            ..EnvironmentState::default()
        },
        tuned: None,
    }
}

/// Energy accounts on the wire.
#[must_use]
pub fn energy(sample: &EnergySample) -> Energy {
    Energy {
        device_j: sample.device_j,
        estimate_j: sample.estimate_j,
        true_j: sample.true_j,
        ve_j: sample.ve_j,
        transform_j: sample.transform_j,
        hold_j: sample.hold_j,
    }
}

/// Energy accounts from the wire.
#[must_use]
pub fn energy_sample(energy: &Energy) -> EnergySample {
    EnergySample {
        device_j: energy.device_j,
        estimate_j: energy.estimate_j,
        true_j: energy.true_j,
        ve_j: energy.ve_j,
        transform_j: energy.transform_j,
        hold_j: energy.hold_j,
    }
}

/// A control step on the wire.
#[must_use]
pub fn telemetry(sample: &TickSample, lateness_ns: u64) -> Telemetry {
    Telemetry {
        tick: sample.tick,
        time_ns: sample.time_ns,
        angle_rad: sample.angle_rad,
        velocity_rad_s: sample.velocity_rad_s,
        force_nm: sample.force_nm,
        torque_nm: sample.torque_nm,
        saturated: sample.saturated,
        wave: pair(sample.wave),
        truth: sample.truth.map(|t| Truth {
            angle_rad: t.angle_rad,
            velocity_rad_s: t.velocity_rad_s,
            hand_torque_nm: t.hand_torque_nm,
            motor_torque_nm: t.motor_torque_nm,
        }),
        energy: energy(&sample.energy),
        lateness_ns,
    }
}

/// A control step from the wire.
#[must_use]
pub fn tick_sample(t: &Telemetry) -> TickSample {
    TickSample {
        tick: t.tick,
        time_ns: t.time_ns,
        angle_rad: t.angle_rad,
        velocity_rad_s: t.velocity_rad_s,
        force_nm: t.force_nm,
        torque_nm: t.torque_nm,
        saturated: t.saturated,
        wave: wave(t.wave),
        truth: t.truth.map(|t| HandleTruth {
            angle_rad: t.angle_rad,
            velocity_rad_s: t.velocity_rad_s,
            hand_torque_nm: t.hand_torque_nm,
            motor_torque_nm: t.motor_torque_nm,
        }),
        energy: energy_sample(&t.energy),
    }
}

const ENCODER_KINDS: [encoder::ErrorKind; 4] = [
    encoder::ErrorKind::IllegalTransition,
    encoder::ErrorKind::Overflow,
    encoder::ErrorKind::NotResponding,
    encoder::ErrorKind::Other,
];
const MOTOR_KINDS: [motor::ErrorKind; 5] = [
    motor::ErrorKind::DriverFault,
    motor::ErrorKind::InvalidCommand,
    motor::ErrorKind::Disabled,
    motor::ErrorKind::Io,
    motor::ErrorKind::Other,
];

fn kind_at<T: Copy>(all: &[T], index: u8) -> Option<T> {
    all.get(usize::from(index)).copied()
}

fn index_of<T: PartialEq>(all: &[T], kind: &T) -> u8 {
    all.iter().position(|k| k == kind).map_or(u8::MAX, |i| i as u8)
}

/// How a run ended, on the wire (`None`: it completed, or `interrupted`).
#[must_use]
pub fn stop_reason(result: Option<RunError>, interrupted: bool) -> StopReason {
    match result {
        None if interrupted => StopReason::Interrupted,
        None => StopReason::Finished,
        Some(RunError::Encoder { tick, kind }) => {
            StopReason::Encoder { tick, kind: index_of(&ENCODER_KINDS, &kind) }
        }
        Some(RunError::Motor { tick, kind }) => {
            StopReason::Motor { tick, kind: index_of(&MOTOR_KINDS, &kind) }
        }
        Some(RunError::NonFiniteForce { tick }) => StopReason::NonFiniteForce { tick },
        Some(RunError::NonFiniteVe { tick }) => StopReason::NonFiniteVe { tick },
        Some(RunError::Watchdog { tick, velocity_rad_s }) => StopReason::Watchdog { tick, velocity_rad_s },
        Some(RunError::Link { tick, .. }) => StopReason::LinkTimeout { tick },
    }
}

/// The failure a device's stop reports (`None` for a finished or interrupted run).
#[must_use]
pub fn run_error(reason: StopReason, timeout_ms: u32) -> Option<RunError> {
    match reason {
        StopReason::Finished | StopReason::Interrupted => None,
        StopReason::Leaving => Some(RunError::Link { tick: 0, fault: super::LinkFault::PeerLeft }),
        StopReason::LinkTimeout { tick } => {
            Some(RunError::Link { tick, fault: super::LinkFault::DeviceTimeout { timeout_ms } })
        }
        StopReason::Encoder { tick, kind } => Some(RunError::Encoder {
            tick,
            kind: kind_at(&ENCODER_KINDS, kind).unwrap_or(encoder::ErrorKind::Other),
        }),
        StopReason::Motor { tick, kind } => Some(RunError::Motor {
            tick,
            kind: kind_at(&MOTOR_KINDS, kind).unwrap_or(motor::ErrorKind::Other),
        }),
        StopReason::NonFiniteForce { tick } => Some(RunError::NonFiniteForce { tick }),
        StopReason::NonFiniteVe { tick } => Some(RunError::NonFiniteVe { tick }),
        StopReason::Watchdog { tick, velocity_rad_s } => Some(RunError::Watchdog { tick, velocity_rad_s }),
    }
}

/// The scheme a hello asks for, checked (`Err`: the parameter out of range).
///
/// # Errors
/// The [`haptic_wire::Parameter`] that is out of range.
pub fn scheme_config(hello: &haptic_wire::Hello) -> Result<SchemeConfig, haptic_wire::Parameter> {
    use haptic_wire::Parameter;
    let period_s = hello.period_ns as f64 * 1e-9;
    let downsample = match hello.downsample {
        haptic_wire::Downsample::Mean => haptic_driver::rate::DownsampleRule::Mean,
        haptic_wire::Downsample::First => haptic_driver::rate::DownsampleRule::First,
    };
    SchemeConfig::new(hello.scheme.into(), period_s, hello.n, hello.b, hello.damping_nms_per_rad, downsample)
        .map_err(|e| match e.name {
            "period" => Parameter::Period,
            "n" => Parameter::Ratio,
            "b" => Parameter::Impedance,
            _ => Parameter::Damping,
        })?
        .with_velocity(velocity_filter(hello.velocity))
        .map_err(|_| Parameter::Velocity)
}

/// The velocity estimator a hello names.
#[must_use]
pub fn velocity_filter(velocity: haptic_wire::Velocity) -> haptic_driver::velocity::VelocityFilter {
    use haptic_driver::velocity::VelocityFilter;
    match velocity {
        haptic_wire::Velocity::Backward => VelocityFilter::Backward,
        haptic_wire::Velocity::LowPass { cutoff_hz } => VelocityFilter::LowPass { cutoff_hz },
        haptic_wire::Velocity::AdaptiveWindow { max_window, noise_rad } => {
            VelocityFilter::Foaw { max_window, noise_rad }
        }
    }
}

/// A scheme's downsampling rule and velocity estimator, as a hello carries them.
#[must_use]
pub fn haptic_options(scheme: &SchemeConfig) -> (haptic_wire::Downsample, haptic_wire::Velocity) {
    use haptic_driver::velocity::VelocityFilter;
    let downsample = match scheme.downsample {
        haptic_driver::rate::DownsampleRule::Mean => haptic_wire::Downsample::Mean,
        haptic_driver::rate::DownsampleRule::First => haptic_wire::Downsample::First,
    };
    let velocity = match scheme.velocity {
        VelocityFilter::Backward => haptic_wire::Velocity::Backward,
        VelocityFilter::LowPass { cutoff_hz } => haptic_wire::Velocity::LowPass { cutoff_hz },
        VelocityFilter::Foaw { max_window, noise_rad } => {
            haptic_wire::Velocity::AdaptiveWindow { max_window, noise_rad }
        }
    };
    (downsample, velocity)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_run_error_survives_the_wire() {
        let errors = [
            RunError::Encoder { tick: 3, kind: encoder::ErrorKind::NotResponding },
            RunError::Motor { tick: 4, kind: motor::ErrorKind::Io },
            RunError::NonFiniteForce { tick: 5 },
            RunError::NonFiniteVe { tick: 6 },
            RunError::Watchdog { tick: 7, velocity_rad_s: 12.5 },
            RunError::Link {
                tick: 8,
                fault: haptic_driver::link::LinkFault::DeviceTimeout { timeout_ms: 250 },
            },
        ];
        for error in errors {
            assert_eq!(run_error(stop_reason(Some(error), false), 250), Some(error));
        }
        assert_eq!(run_error(stop_reason(None, true), 0), None);
        assert_eq!(stop_reason(None, true), StopReason::Interrupted);
        assert_eq!(stop_reason(None, false), StopReason::Finished);
    }

    #[test]
    fn a_report_and_a_tick_survive_the_wire() {
        let ve = VeOutput {
            position_rad: 1.0,
            velocity_rad_s: 2.0,
            force_nm: 3.0,
            penetration_rad: 4.0,
            wave: Some(Wave { u: 5.0, v: 6.0 }),
            work_j: 7.0,
            replayed: 8,
            stored_j: 9.0,
            stored_before_j: 10.0,
            tank_j: Some(11.0),
            correction_rad: 12.0,
            state: EnvironmentState {
                surface_rad: Some(13.0),
                body_rad: Some(14.0),
                body_velocity_rad_s: Some(15.0),
                ..EnvironmentState::default()
            },
            tuned: None,
        };
        assert_eq!(ve_output(&report(&ve)), ve);
        let tick = TickSample {
            tick: 1,
            time_ns: 2,
            angle_rad: 3.0,
            velocity_rad_s: 4.0,
            force_nm: 5.0,
            torque_nm: -5.0,
            saturated: true,
            wave: Some(Wave { u: 6.0, v: 7.0 }),
            truth: Some(HandleTruth {
                angle_rad: 8.0,
                velocity_rad_s: 9.0,
                hand_torque_nm: 10.0,
                motor_torque_nm: 11.0,
            }),
            energy: EnergySample {
                device_j: 1.0,
                estimate_j: 2.0,
                true_j: Some(3.0),
                ve_j: 4.0,
                transform_j: 5.0,
                hold_j: 6.0,
            },
        };
        assert_eq!(tick_sample(&telemetry(&tick, 0)), tick);
    }
}
