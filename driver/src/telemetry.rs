//! Plain telemetry records the runner emits, and the sinks that take them.
//!
//! Sinks are called from the control step, so they must not block: the in-memory
//! [`Recorder`] appends to a pre-reserved buffer; a file writer belongs on its own thread
//! behind a channel (the logger crate).

use crate::energy::EnergySample;
use crate::error::RunError;
use crate::scheme::{SchemeState, VeOutput};
use crate::wave::Wave;
use haptic_hal::HandleTruth;

/// Everything about one control step.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TickSample {
    /// Control step index from the start of the run.
    pub tick: u64,
    /// Time of the measurement, ns since the run's start.
    pub time_ns: u64,
    /// Measured (encoder) angle, rad.
    pub angle_rad: f64,
    /// The controller's velocity estimate, rad/s.
    pub velocity_rad_s: f64,
    /// The reaction force the controller decided, N·m.
    pub force_nm: f64,
    /// The torque commanded to the motor after saturation, N·m (`−force`, clamped).
    pub torque_nm: f64,
    /// Whether the command was clamped at the motor's torque limit.
    pub saturated: bool,
    /// Haptic-side waves `(u_l, v_l)`, for wave schemes.
    pub wave: Option<Wave>,
    /// Ground truth, when the device knows it.
    pub truth: Option<HandleTruth>,
    /// Energy totals after the measurement of this step.
    pub energy: EnergySample,
    /// The scheme's own state after the step (its observer, reservoir, bound or local
    /// model), for schemes that have one.
    pub scheme: Option<SchemeState>,
}

/// One VE update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VeSample {
    /// Control step during which the VE updated.
    pub tick: u64,
    /// Its time, ns since the run's start.
    pub time_ns: u64,
    /// What the VE computed.
    pub ve: VeOutput,
}

/// How one real-time step kept time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TimingSample {
    /// Control step.
    pub tick: u64,
    /// Its deadline, ns since the run's start.
    pub time_ns: u64,
    /// How late the step started, ns.
    pub lateness_ns: u64,
    /// `|period − T|` since the previous step's start, ns.
    pub period_error_ns: u64,
    /// Records the sink had queued after the step.
    pub sink_queue: u64,
}

/// Something that happened in a run, reported by the runner at the step it happened in
/// (not inferred from the samples afterwards).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunEvent {
    /// The environment's force on the handle became positive (environments with a surface).
    ContactBegin,
    /// It dropped back to zero.
    ContactEnd,
    /// The first step whose torque was clamped at the motor's limit.
    FirstSaturation,
    /// The first step at which the device's energy fell below
    /// [`GENERATING_J`](crate::energy::GENERATING_J): the interface is generating energy.
    Generating {
        /// The device's energy then, J.
        energy_j: f64,
        /// Whether it is the ground-truth energy (else the estimate from the encoder).
        true_basis: bool,
    },
    /// An environment's parameter was tuned, or a tuning request has to wait.
    Tuned(crate::scheme::Tuned),
    /// The VE answered a non-finite number; the answer was not used or recorded, and the run
    /// stops at this step.
    NonFiniteVe,
}

/// A [`RunEvent`] and when it happened.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventSample {
    /// Control step.
    pub tick: u64,
    /// Time of the step, ns since the run's start.
    pub time_ns: u64,
    /// What happened.
    pub event: RunEvent,
}

/// How a run ended, told to the sink once, after the motor was disabled.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunEnd {
    /// Control steps completed.
    pub ticks: u64,
    /// Time of the final measurement, ns since the run's start.
    pub time_ns: u64,
    /// The angle measured one period after the last completed step (`None` if it could not
    /// be measured: the encoder failed). The device energy in `energy` includes the
    /// displacement to it.
    pub final_angle_rad: Option<f64>,
    /// Energy totals at the end.
    pub energy: EnergySample,
    /// Whether the run was stopped before its last step.
    pub interrupted: bool,
    /// The failure that ended the run, if one did.
    pub error: Option<RunError>,
}

/// Receives telemetry. Every method defaults to doing nothing.
pub trait TelemetrySink {
    /// Called once per control step.
    fn tick(&mut self, _sample: &TickSample) {}
    /// Called once per VE update.
    fn ve(&mut self, _sample: &VeSample) {}
    /// Called when something happens, after that step's [`tick`](Self::tick) (or, for
    /// [`RunEvent::NonFiniteVe`], instead of the step's).
    fn event(&mut self, _event: &EventSample) {}
    /// Called once when the run ends, however it ends.
    fn end(&mut self, _end: &RunEnd) {}
    /// Records waiting to be written, for sinks that queue them (`None`: not a queue).
    fn queued(&self) -> Option<usize> {
        None
    }
    /// Called once per real-time step.
    fn timing(&mut self, _sample: &TimingSample) {}
}

impl<T: TelemetrySink + ?Sized> TelemetrySink for &mut T {
    fn tick(&mut self, sample: &TickSample) {
        T::tick(self, sample);
    }
    fn ve(&mut self, sample: &VeSample) {
        T::ve(self, sample);
    }
    fn event(&mut self, event: &EventSample) {
        T::event(self, event);
    }
    fn end(&mut self, end: &RunEnd) {
        T::end(self, end);
    }
    fn queued(&self) -> Option<usize> {
        T::queued(self)
    }
    fn timing(&mut self, sample: &TimingSample) {
        T::timing(self, sample);
    }
}

/// `None` records nothing.
impl<T: TelemetrySink> TelemetrySink for Option<T> {
    fn tick(&mut self, sample: &TickSample) {
        if let Some(sink) = self {
            sink.tick(sample);
        }
    }
    fn ve(&mut self, sample: &VeSample) {
        if let Some(sink) = self {
            sink.ve(sample);
        }
    }
    fn event(&mut self, event: &EventSample) {
        if let Some(sink) = self {
            sink.event(event);
        }
    }
    fn end(&mut self, end: &RunEnd) {
        if let Some(sink) = self {
            sink.end(end);
        }
    }
    fn queued(&self) -> Option<usize> {
        self.as_ref().and_then(T::queued)
    }
    fn timing(&mut self, sample: &TimingSample) {
        if let Some(sink) = self {
            sink.timing(sample);
        }
    }
}

/// Both sinks receive everything, `A` first.
impl<A: TelemetrySink, B: TelemetrySink> TelemetrySink for (A, B) {
    fn tick(&mut self, sample: &TickSample) {
        self.0.tick(sample);
        self.1.tick(sample);
    }
    fn ve(&mut self, sample: &VeSample) {
        self.0.ve(sample);
        self.1.ve(sample);
    }
    fn event(&mut self, event: &EventSample) {
        self.0.event(event);
        self.1.event(event);
    }
    fn end(&mut self, end: &RunEnd) {
        self.0.end(end);
        self.1.end(end);
    }
    fn queued(&self) -> Option<usize> {
        match (self.0.queued(), self.1.queued()) {
            (None, None) => None,
            (a, b) => Some(a.unwrap_or(0).max(b.unwrap_or(0))),
        }
    }
    fn timing(&mut self, sample: &TimingSample) {
        self.0.timing(sample);
        self.1.timing(sample);
    }
}

/// A sink that drops everything (benchmarks, fast sweeps).
#[derive(Clone, Copy, Debug, Default)]
pub struct NullSink;

impl TelemetrySink for NullSink {}

/// A sink that keeps every record in memory.
#[cfg(feature = "alloc")]
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    /// Every control step.
    pub ticks: alloc::vec::Vec<TickSample>,
    /// Every VE update.
    pub ve: alloc::vec::Vec<VeSample>,
    /// Every event.
    pub events: alloc::vec::Vec<EventSample>,
}

#[cfg(feature = "alloc")]
impl Recorder {
    /// A recorder with room for `ticks` control steps and `ve` VE updates.
    #[must_use]
    pub fn with_capacity(ticks: usize, ve: usize) -> Self {
        Self {
            ticks: alloc::vec::Vec::with_capacity(ticks),
            ve: alloc::vec::Vec::with_capacity(ve),
            events: alloc::vec::Vec::with_capacity(16),
        }
    }
}

#[cfg(feature = "alloc")]
impl TelemetrySink for Recorder {
    fn tick(&mut self, sample: &TickSample) {
        self.ticks.push(*sample);
    }
    fn ve(&mut self, sample: &VeSample) {
        self.ve.push(*sample);
    }
    fn event(&mut self, event: &EventSample) {
        self.events.push(*event);
    }
}
