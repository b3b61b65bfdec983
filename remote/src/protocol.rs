//! Between the protocol's own terms and the driver's: a hello's scheme, downsampling rule and
//! velocity estimator, and a stop's reason. (The frames carry the driver's records as they
//! are: a VE's report is its `VeOutput`, a control step its `TickSample`.)

use haptic_driver::link::Parameter;
use haptic_driver::runner::RunError;
use haptic_driver::scheme::{DownMessage, SchemeConfig, SchemeKind};
use haptic_hal::{encoder, motor};
use haptic_wire::StopReason;

/// Whether every number of a down frame is finite (a VE that blew up answers NaN).
#[must_use]
pub fn report_is_finite(down: &haptic_wire::Down) -> bool {
    let message = match down.message {
        DownMessage::Wave { v, emitted_before } => v.is_finite() && emitted_before.is_finite(),
        DownMessage::Power { force_nm } => force_nm.is_finite(),
        DownMessage::Model { surface_rad, stiffness_nm_per_rad, damping_nms_per_rad } => {
            surface_rad.is_finite() && stiffness_nm_per_rad.is_finite() && damping_nms_per_rad.is_finite()
        }
    };
    message && down.report.is_finite()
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
        Some(RunError::Tripped { tick, trip }) => StopReason::Tripped { tick, trip },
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
        StopReason::Tripped { tick, trip } => Some(RunError::Tripped { tick, trip }),
    }
}

/// The scheme a hello asks for, checked (`Err`: the parameter out of range).
///
/// # Errors
/// The [`Parameter`] that is out of range.
pub fn scheme_config(hello: &haptic_wire::Hello) -> Result<SchemeConfig, Parameter> {
    let period_s = hello.period_ns as f64 * 1e-9;
    let downsample = match hello.downsample {
        haptic_wire::Downsample::Mean => haptic_driver::rate::DownsampleRule::Mean,
        haptic_wire::Downsample::First => haptic_driver::rate::DownsampleRule::First,
        haptic_wire::Downsample::Lowpass => haptic_driver::rate::DownsampleRule::Lowpass,
    };
    let tuning = &hello.tuning;
    // each scheme takes (and checks) its own parameters; the others' are carried unread
    let scheme =
        SchemeConfig::new(hello.scheme, period_s, hello.n, hello.b, hello.damping_nms_per_rad, downsample)
            .and_then(|s| match s.kind {
                SchemeKind::Eba | SchemeKind::Pspm => {
                    s.with_energy_bounds(tuning.device_damping_nms_per_rad, tuning.coupling_nm_per_rad)
                }
                SchemeKind::WaveFilterBank => {
                    s.with_local_model(tuning.local_stiffness_nm_per_rad, tuning.local_damping_nms_per_rad)
                }
                SchemeKind::Tdpa if tuning.max_pc_damping_nms_per_rad != f64::INFINITY => {
                    s.with_max_pc_damping(tuning.max_pc_damping_nms_per_rad)
                }
                _ => Ok(s),
            })
            .map_err(|e| match e.name {
                "period" => Parameter::Period,
                "n" => Parameter::Ratio,
                "b" => Parameter::Impedance,
                "device-damping" => Parameter::DeviceDamping,
                "coupling" => Parameter::Coupling,
                "local-stiffness" => Parameter::LocalStiffness,
                "local-damping" => Parameter::LocalDamping,
                "max-pc-damping" => Parameter::MaxPcDamping,
                _ => Parameter::Damping,
            })?;
    scheme.with_velocity(velocity_filter(hello.velocity)).map_err(|_| Parameter::Velocity)
}

/// The parameters of `eba`, `pspm`, `tdpa` and the filter bank a hello carries for `scheme`.
#[must_use]
pub fn tuning(scheme: &SchemeConfig) -> haptic_wire::Tuning {
    haptic_wire::Tuning {
        device_damping_nms_per_rad: scheme.device_damping_nms_per_rad,
        coupling_nm_per_rad: scheme.coupling_nm_per_rad,
        max_pc_damping_nms_per_rad: scheme.max_pc_damping_nms_per_rad,
        local_stiffness_nm_per_rad: scheme.local_model.0,
        local_damping_nms_per_rad: scheme.local_model.1,
    }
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
        haptic_driver::rate::DownsampleRule::Lowpass => haptic_wire::Downsample::Lowpass,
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
    fn a_schemes_parameters_survive_the_hello_and_bad_ones_are_named() {
        use haptic_driver::rate::DownsampleRule;
        let hello_of = |scheme: &SchemeConfig| haptic_wire::Hello {
            nonce: 1,
            scheme: scheme.kind,
            period_ns: scheme.period_ns,
            n: scheme.effective_n(),
            b: scheme.b.b(),
            damping_nms_per_rad: scheme.damping_nms_per_rad,
            tuning: tuning(scheme),
            downsample: haptic_options(scheme).0,
            velocity: haptic_options(scheme).1,
            position_rad: None,
            ticks: 1,
            timeout_ms: 100,
            telemetry_every: 0,
            velocity_limit_rad_s: f64::INFINITY,
            config_len: 0,
            config_crc: 0,
        };
        let base = |kind| SchemeConfig::new(kind, 1e-3, 50, 1.5, 0.5, DownsampleRule::Mean).unwrap();
        let tuned = [
            base(SchemeKind::Pspm).with_energy_bounds(0.02, 30.0).unwrap(),
            base(SchemeKind::Eba).with_energy_bounds(0.3, 1000.0).unwrap(),
            base(SchemeKind::Tdpa).with_max_pc_damping(5.0).unwrap(),
            base(SchemeKind::Tdpa),
            base(SchemeKind::WaveFilterBank).with_local_model(50.0, 0.25).unwrap(),
        ];
        for scheme in tuned {
            assert_eq!(scheme_config(&hello_of(&scheme)), Ok(scheme), "{scheme:?}");
        }
        let t = haptic_wire::Tuning::DEFAULT;
        let cases = [
            (
                SchemeKind::Pspm,
                haptic_wire::Tuning { device_damping_nms_per_rad: -1.0, ..t },
                Parameter::DeviceDamping,
            ),
            (SchemeKind::Eba, haptic_wire::Tuning { coupling_nm_per_rad: 0.0, ..t }, Parameter::Coupling),
            (
                SchemeKind::Tdpa,
                haptic_wire::Tuning { max_pc_damping_nms_per_rad: f64::NAN, ..t },
                Parameter::MaxPcDamping,
            ),
            (
                SchemeKind::Tdpa,
                haptic_wire::Tuning { max_pc_damping_nms_per_rad: 0.0, ..t },
                Parameter::MaxPcDamping,
            ),
            (
                SchemeKind::WaveFilterBank,
                haptic_wire::Tuning { local_stiffness_nm_per_rad: f64::NAN, ..t },
                Parameter::LocalStiffness,
            ),
            (
                SchemeKind::WaveFilterBank,
                haptic_wire::Tuning { local_damping_nms_per_rad: -0.5, ..t },
                Parameter::LocalDamping,
            ),
        ];
        for (kind, tuning, parameter) in cases {
            let hello = haptic_wire::Hello { tuning, ..hello_of(&base(kind)) };
            assert_eq!(scheme_config(&hello), Err(parameter), "{kind} {tuning:?}");
        }
        // a scheme does not read (or refuse) the others' parameters: zeros from a host that
        // leaves them unset
        let zeros = haptic_wire::Tuning {
            device_damping_nms_per_rad: 0.0,
            coupling_nm_per_rad: 0.0,
            max_pc_damping_nms_per_rad: 0.0,
            local_stiffness_nm_per_rad: f64::NAN,
            local_damping_nms_per_rad: 0.0,
        };
        for kind in [SchemeKind::Wave, SchemeKind::Conventional, SchemeKind::SingleRate] {
            let plain = hello_of(&base(kind));
            let hello = haptic_wire::Hello { tuning: zeros, ..plain };
            assert!(scheme_config(&hello).is_ok(), "{kind}");
            assert_eq!(scheme_config(&hello), scheme_config(&plain), "{kind}");
        }
    }

    #[test]
    fn every_run_error_survives_the_wire() {
        let errors = [
            RunError::Encoder { tick: 3, kind: encoder::ErrorKind::NotResponding },
            RunError::Motor { tick: 4, kind: motor::ErrorKind::Io },
            RunError::NonFiniteForce { tick: 5 },
            RunError::NonFiniteVe { tick: 6 },
            RunError::Watchdog { tick: 7, velocity_rad_s: 12.5 },
            RunError::Tripped {
                tick: 9,
                trip: haptic_driver::safety::Trip::Channel { excess_j: 2.5e10, budget_j: 50.0 },
            },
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
}
