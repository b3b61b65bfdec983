//! The virtual-time runner: the whole loop on one thread, as fast as the CPU allows.
//!
//! Time is integer ticks: step `k` happens at exactly `k·T` ns on a [`VirtualClock`] that
//! the runner advances and the device reads, so a run is bit-for-bit deterministic. The
//! link between the halves is ideal: a message sent is delivered within the same step,
//! which runs the VE half inside the haptic step once per VE period.
//!
//! The control step is allocation-free and statically dispatched: device, halves and sink
//! are generic parameters.

use crate::energy::EnergyLedger;
use crate::link::{IdealLink, Link};
use crate::scheme::{HapticHalf, Port, VeHalf};
use crate::telemetry::{RunEnd, TelemetrySink, TickSample, VeSample};
use core::sync::atomic::{AtomicBool, Ordering};
use haptic_hal::{encoder, motor, Clock, Encoder, GroundTruth, Motor, NewtonMeters, VirtualClock};

/// Why a run stopped early. The motor has been disabled in every case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunError {
    /// The encoder failed at control step `tick`.
    Encoder {
        /// Control step.
        tick: u64,
        /// What failed.
        kind: encoder::ErrorKind,
    },
    /// The motor failed at control step `tick`.
    Motor {
        /// Control step.
        tick: u64,
        /// What failed.
        kind: motor::ErrorKind,
    },
    /// The controller produced a non-finite force at control step `tick`.
    NonFiniteForce {
        /// Control step.
        tick: u64,
    },
    /// The velocity watchdog tripped at control step `tick`.
    Watchdog {
        /// Control step.
        tick: u64,
        /// The velocity estimate that tripped it, rad/s.
        velocity_rad_s: f64,
    },
}

impl core::fmt::Display for RunError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Encoder { tick, kind } => write!(f, "{kind} at control step {tick}"),
            Self::Motor { tick, kind } => write!(f, "{kind} at control step {tick}"),
            Self::NonFiniteForce { tick } => write!(f, "non-finite force at control step {tick}"),
            Self::Watchdog { tick, velocity_rad_s } => {
                write!(f, "velocity watchdog tripped at control step {tick} ({velocity_rad_s:.2} rad/s)")
            }
        }
    }
}

impl core::error::Error for RunError {}

/// What a completed run reports besides its telemetry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOutcome {
    /// Control steps run.
    pub ticks: u64,
    /// Energy totals, including the displacement after the last step.
    pub energy: EnergyLedger,
    /// Control steps whose torque was clamped at the motor's limit.
    pub saturated_ticks: u64,
    /// The last measured angle (one period after the last step), rad.
    pub final_angle_rad: f64,
    /// Whether the run was stopped before its last step.
    pub interrupted: bool,
}

/// Runs a scheme's halves against a device in virtual time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirtualTimeRunner {
    period_ns: u64,
    ticks: u64,
    velocity_limit_rad_s: f64,
}

/// The haptic half's port in virtual time: what it sends goes onto the link; when it asks
/// for an answer, every message that has reached the VE half by now is handled there first
/// (so over an ideal link the VE runs within the step that sent to it).
struct LinkPort<'a, V: VeHalf, L, S> {
    ve: &'a mut V,
    link: &'a mut L,
    sink: &'a mut S,
    energy: &'a mut EnergyLedger,
    tick: u64,
    time_ns: u64,
}

impl<V: VeHalf, L: Link<V::Up, V::Down>, S: TelemetrySink> Port<V::Up, V::Down> for LinkPort<'_, V, L, S> {
    #[inline]
    fn send(&mut self, message: V::Up) {
        self.link.send_up(self.tick, message);
    }

    #[inline]
    fn recv(&mut self) -> Option<V::Down> {
        while let Some(message) = self.link.take_up(self.tick) {
            let (down, ve) = self.ve.step(message);
            self.energy.ve_update(ve.velocity_rad_s, ve.force_nm, self.ve.period_s());
            self.sink.ve(&VeSample { tick: self.tick, time_ns: self.time_ns, ve });
            self.link.send_down(self.tick, down);
        }
        self.link.take_down(self.tick)
    }
}

impl VirtualTimeRunner {
    /// A runner of `ticks` control steps of `period_ns` each.
    #[must_use]
    pub fn new(period_ns: u64, ticks: u64) -> Self {
        Self { period_ns, ticks, velocity_limit_rad_s: f64::INFINITY }
    }

    /// Stops the run safely (motor disabled, [`RunError::Watchdog`]) when the velocity
    /// estimate exceeds `limit_rad_s` in magnitude. Default: no limit.
    #[must_use]
    pub fn with_velocity_limit(mut self, limit_rad_s: f64) -> Self {
        self.velocity_limit_rad_s = limit_rad_s;
        self
    }

    /// A runner lasting `duration_s` (rounded down to whole periods).
    #[must_use]
    pub fn for_duration(period_ns: u64, duration_s: f64) -> Self {
        Self::new(period_ns, (duration_s * 1e9 / period_ns as f64) as u64)
    }

    /// The number of control steps.
    #[must_use]
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Runs the loop from the clock's current time to the end. Enables the motor first and
    /// disables it last, also when a step fails.
    ///
    /// # Errors
    /// [`RunError`] on a device failure or a non-finite force.
    pub fn run<D, H, V, S>(
        &self,
        device: &mut D,
        clock: &VirtualClock,
        haptic: &mut H,
        ve: &mut V,
        sink: &mut S,
    ) -> Result<RunOutcome, RunError>
    where
        D: Encoder + Motor + GroundTruth,
        H: HapticHalf,
        V: VeHalf<Up = H::Up, Down = H::Down>,
        S: TelemetrySink,
    {
        self.run_until(device, clock, haptic, ve, &mut IdealLink::default(), sink, &AtomicBool::new(false))
    }

    /// As [`run`](Self::run), over `link`, and stopping early, after the current step, once
    /// `stop` is set (by a signal handler, say); the outcome then says it was interrupted.
    /// The sink's [`end`](TelemetrySink::end) is called last in every case, failures
    /// included.
    ///
    /// # Errors
    /// [`RunError`] on a device failure, a non-finite force, or the velocity watchdog.
    #[allow(clippy::too_many_arguments)]
    pub fn run_until<D, H, V, L, S>(
        &self,
        device: &mut D,
        clock: &VirtualClock,
        haptic: &mut H,
        ve: &mut V,
        link: &mut L,
        sink: &mut S,
        stop: &AtomicBool,
    ) -> Result<RunOutcome, RunError>
    where
        D: Encoder + Motor + GroundTruth,
        H: HapticHalf,
        V: VeHalf<Up = H::Up, Down = H::Down>,
        L: Link<H::Up, H::Down>,
        S: TelemetrySink,
    {
        let origin_ns = clock.now_ns();
        let period_s = self.period_ns as f64 * 1e-9;
        let mut energy = EnergyLedger::new(0.0);
        let mut ticks_done = 0;
        let mut saturated_ticks = 0;
        let mut enabled = || -> Result<f64, RunError> {
            let read = |device: &mut D, tick| {
                device.read_angle().map_err(|e| RunError::Encoder { tick, kind: encoder::Error::kind(&e) })
            };
            let motor_error = |tick| {
                move |e: <D as motor::ErrorType>::Error| RunError::Motor {
                    tick,
                    kind: motor::Error::kind(&e),
                }
            };
            device.enable().map_err(motor_error(0))?;
            let start = read(device, 0)?.0;
            haptic.start(start);
            ve.start(start);
            energy = EnergyLedger::new(start);
            let limit = device.torque_limit();
            for tick in 0..self.ticks {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let time_ns = tick * self.period_ns;
                clock.set_ns(origin_ns + time_ns);
                let angle_rad = if tick == 0 { start } else { read(device, tick)?.0 };
                energy.measure(angle_rad);
                let mut port = LinkPort {
                    ve: &mut *ve,
                    link: &mut *link,
                    sink: &mut *sink,
                    energy: &mut energy,
                    tick,
                    time_ns,
                };
                let out = haptic.step(angle_rad, &mut port);
                if !out.force_nm.is_finite() {
                    return Err(RunError::NonFiniteForce { tick });
                }
                if out.velocity_rad_s.abs() > self.velocity_limit_rad_s {
                    return Err(RunError::Watchdog { tick, velocity_rad_s: out.velocity_rad_s });
                }
                let torque = NewtonMeters(-out.force_nm).saturate(limit);
                let saturated = torque.0 != -out.force_nm;
                saturated_ticks += u64::from(saturated);
                device.set_torque(torque).map_err(motor_error(tick))?;
                energy.apply(out.force_nm, -torque.0, out.velocity_rad_s, period_s);
                ticks_done = tick + 1;
                sink.tick(&TickSample {
                    tick,
                    time_ns,
                    angle_rad,
                    velocity_rad_s: out.velocity_rad_s,
                    force_nm: out.force_nm,
                    torque_nm: torque.0,
                    saturated,
                    wave: out.wave,
                    truth: device.truth(),
                    energy: energy.sample(),
                });
            }
            clock.set_ns(origin_ns + ticks_done * self.period_ns);
            let final_angle_rad = read(device, ticks_done)?.0;
            energy.measure(final_angle_rad);
            Ok(final_angle_rad)
        };
        let result = enabled();
        let disabled =
            device.disable().map_err(|e| RunError::Motor { tick: ticks_done, kind: motor::Error::kind(&e) });
        let result = result.and_then(|angle| disabled.map(|()| angle));
        let interrupted = ticks_done < self.ticks && result.is_ok();
        sink.end(&RunEnd {
            ticks: ticks_done,
            time_ns: ticks_done * self.period_ns,
            final_angle_rad: result.as_ref().ok().copied(),
            energy: energy.sample(),
            device_min_j: energy.device_min_j(),
            interrupted,
            error: result.as_ref().err().copied(),
        });
        let final_angle_rad = result?;
        Ok(RunOutcome { ticks: ticks_done, energy, saturated_ticks, final_angle_rad, interrupted })
    }
}
