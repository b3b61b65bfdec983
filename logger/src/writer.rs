//! The recorder: a [`TelemetrySink`] that hands records to a writer thread over a bounded
//! channel, so the control step never waits on serialization, compression or the disk.
//!
//! In virtual time the channel applies backpressure (a full queue blocks the runner, nothing
//! is dropped). The file is chunked, zstd-compressed, indexed, with summary and statistics.
//! It is finalized when the sink is [finished](McapSink::finish) or dropped (an error, a
//! panic unwinding through the run): either way a reader gets a complete file. Completed
//! chunks go straight to the file, so a killed process leaves every one of them recoverable.

use crate::channels;
use crate::json::JsonMessage;
use crate::messages::{
    level, BodyMessage, EnergyMessage, FrameTransform, HandleMessage, Log, Quaternion, Time, TimingMessage,
    VeMessage, Vector3, WaveMessage,
};
use crate::scene::scene;
use crossbeam_channel::{bounded, Receiver, Sender};
use haptic_driver::telemetry::{RunEnd, TelemetrySink, TickSample, TimingSample, VeSample};
use haptic_driver::ve::EnvironmentState;
use mcap::records::MessageHeader;
use mcap::{Attachment, Compression, WriteOptions};
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be created.
    #[error("cannot create recording {path}: {source}")]
    Create {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// Writing failed (disk full, ...).
    #[error("writing the recording failed: {0}")]
    Write(#[from] mcap::McapError),
    /// The writer thread died.
    #[error("the recording's writer thread panicked")]
    WriterPanicked,
}

/// How the file is written. Defaults chosen by measurement (`cargo bench -p haptic-logger`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use]
pub struct RecordingOptions {
    /// zstd level. Default 1.
    pub compression_level: u32,
    /// Uncompressed chunk size that closes a chunk, bytes. Default 1 MiB.
    pub chunk_size: u64,
    /// zstd worker threads (0: compress on the writer thread). Default 0.
    pub compression_threads: u32,
    /// Records the control loop may queue ahead of the writer. Default 16 384.
    pub queue_capacity: usize,
    /// Rate of the purely visual channels `/tf` and `/scene`, Hz. Default 60.
    pub display_rate_hz: f64,
    /// Drop records when the queue is full instead of waiting (real time: the control loop
    /// must never wait on the writer). Drops are counted, reported and logged. Default off
    /// (virtual time: backpressure, nothing dropped).
    pub drop_when_full: bool,
    /// Write the per-step channels (`/handle`, `/wave`, `/energy`, `/timing`) every this many
    /// control steps (a live view decimates; a recording keeps every step). Default 1.
    pub step_decimation: u32,
}

impl Default for RecordingOptions {
    fn default() -> Self {
        Self {
            compression_level: 1,
            chunk_size: 1 << 20,
            compression_threads: 0,
            queue_capacity: 16_384,
            display_rate_hz: 60.0,
            drop_when_full: false,
            step_decimation: 1,
        }
    }
}

/// A file attached to the recording (the scenario, say).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AttachedFile {
    /// File name.
    pub name: String,
    /// Media type, e.g. `application/toml`.
    pub media_type: String,
    /// Contents.
    pub data: Vec<u8>,
}

/// What the recording says about its run besides the telemetry.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// Wall-clock time of the run's start, ns since the Unix epoch: log times are this plus
    /// the run's own time, so none is zero.
    pub start_epoch_ns: u64,
    /// Scheme name, for the start event.
    pub scheme: String,
    /// The environment as it is at the start, for the 3D scene until its first update.
    pub initial_state: EnvironmentState,
    /// The environment's fixed marks (detents, a set point), rad, for the 3D scene.
    pub marks_rad: Vec<f64>,
    /// Every parameter of the run, written as the MCAP metadata record `run`.
    pub parameters: BTreeMap<String, String>,
    /// Files to attach.
    pub attachments: Vec<AttachedFile>,
}

/// What was written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WriteStats {
    /// The file.
    pub path: PathBuf,
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
    /// Records the control loop could not queue (always 0 with backpressure).
    pub dropped: u64,
}

// A VE update carries the environment's planar bodies (a few hundred bytes): boxing it would
// allocate in the control loop, so every slot of the queue (reserved once) is that large.
#[allow(clippy::large_enum_variant)]
enum Record {
    Tick(TickSample),
    Timing(TimingSample),
    Ve(VeSample),
    End(RunEnd),
    Event(u8, String),
    Metadata(String, BTreeMap<String, String>),
}

/// Where the writer thread puts the messages it builds: an MCAP file ([`ChannelWriter`]), or a
/// live connection (the `haptic-live` crate's Foxglove WebSocket server).
pub trait Output: Send + 'static {
    /// Writes `message` on channel `channel` (an index into [`channels::ALL`]) at run time
    /// `time_ns`, a non-finite number as `null` (counted in [`non_finite`](Self::non_finite)).
    ///
    /// # Errors
    /// [`LogError`] if writing fails.
    fn write<T: JsonMessage>(&mut self, channel: usize, time_ns: u64, message: &T) -> Result<(), LogError>;
    /// The `{sec, nsec}` stamp of run time `time_ns`.
    fn stamp(&self, time_ns: u64) -> Time;
    /// Messages written so far that held a non-finite number.
    fn non_finite(&self) -> u64;
    /// Writes a metadata record (outputs without metadata drop it).
    ///
    /// # Errors
    /// [`LogError`] if writing fails.
    fn metadata(&mut self, metadata: mcap::records::Metadata) -> Result<(), LogError> {
        let _ = metadata;
        Ok(())
    }
    /// Finishes; returns the message count per topic.
    ///
    /// # Errors
    /// [`LogError`] if finishing fails.
    fn finish(&mut self) -> Result<BTreeMap<String, u64>, LogError>;
}

/// A [`TelemetrySink`] that hands records to a thread writing them to an [`Output`]: an MCAP
/// file by default ([`McapSink`]).
#[derive(Debug)]
pub struct RecordSink<O> {
    sender: Option<Sender<Record>>,
    writer: Option<JoinHandle<Result<WriteStats, LogError>>>,
    drop_when_full: bool,
    step_decimation: u64,
    dropped: std::sync::Arc<std::sync::atomic::AtomicU64>,
    output: std::marker::PhantomData<fn() -> O>,
}

/// A [`TelemetrySink`] that records to an MCAP file on its own thread.
pub type McapSink = RecordSink<ChannelWriter<File>>;

impl McapSink {
    /// Creates the file and starts the writer thread.
    ///
    /// # Errors
    /// [`LogError`] if the file cannot be created or its header written.
    pub fn create(path: &Path, info: RunInfo, options: RecordingOptions) -> Result<Self, LogError> {
        let file = File::create(path)
            .map_err(|source| LogError::Create { path: path.display().to_string(), source })?;
        let out = ChannelWriter::new(file, info.start_epoch_ns, &options, |writer| {
            writer.write_metadata(&mcap::records::Metadata {
                name: "run".into(),
                metadata: info.parameters.clone(),
            })?;
            for file in &info.attachments {
                writer.attach(&Attachment {
                    log_time: info.start_epoch_ns,
                    create_time: info.start_epoch_ns,
                    name: file.name.clone(),
                    media_type: file.media_type.clone(),
                    data: std::borrow::Cow::Borrowed(&file.data),
                })?;
            }
            Ok(())
        })?;
        Self::spawn(out, path.to_path_buf(), info, options)
    }
}

impl<O: Output> RecordSink<O> {
    /// Starts the writer thread on `out`, named `path` in its [`WriteStats`].
    ///
    /// # Errors
    /// [`LogError::Create`] if the thread cannot be started.
    pub fn spawn(out: O, path: PathBuf, info: RunInfo, options: RecordingOptions) -> Result<Self, LogError> {
        let dropped = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        let name = path.display().to_string();
        let mut encoder = Encoder::new(out, path, info, options, std::sync::Arc::clone(&dropped));
        let (sender, receiver) = bounded(options.queue_capacity);
        let writer = std::thread::Builder::new()
            .name("telemetry-writer".into())
            .spawn(move || encoder.run(&receiver))
            .map_err(|source| LogError::Create { path: name, source })?;
        Ok(Self {
            sender: Some(sender),
            writer: Some(writer),
            drop_when_full: options.drop_when_full,
            step_decimation: u64::from(options.step_decimation.max(1)),
            dropped,
            output: std::marker::PhantomData,
        })
    }
}

impl<O> RecordSink<O> {
    fn send(&self, record: Record) {
        if let Some(sender) = &self.sender {
            // A closed channel means the writer already failed; finish() reports why.
            if self.drop_when_full {
                if let Err(crossbeam_channel::TrySendError::Full(_)) = sender.try_send(record) {
                    self.dropped.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                }
            } else {
                let _ = sender.send(record);
            }
        }
    }

    /// Records dropped so far because the queue was full.
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.dropped.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Records an event on `/events` at the current end of the recording.
    pub fn log(&self, level: u8, message: impl Into<String>) {
        self.send(Record::Event(level, message.into()));
    }

    /// Writes an MCAP metadata record.
    pub fn metadata(&self, name: impl Into<String>, values: BTreeMap<String, String>) {
        self.send(Record::Metadata(name.into(), values));
    }

    /// Waits for the writer to drain the queue and finalize the file.
    ///
    /// # Errors
    /// The first [`LogError`] the writer met.
    pub fn finish(mut self) -> Result<WriteStats, LogError> {
        self.close()
    }

    fn close(&mut self) -> Result<WriteStats, LogError> {
        drop(self.sender.take());
        match self.writer.take() {
            Some(writer) => writer.join().map_err(|_| LogError::WriterPanicked)?,
            None => Err(LogError::WriterPanicked),
        }
    }
}

impl<O> Drop for RecordSink<O> {
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = self.close();
        }
    }
}

impl<O> TelemetrySink for RecordSink<O> {
    fn tick(&mut self, sample: &TickSample) {
        if sample.tick % self.step_decimation == 0 {
            self.send(Record::Tick(*sample));
        }
    }
    fn ve(&mut self, sample: &VeSample) {
        self.send(Record::Ve(*sample));
    }
    fn end(&mut self, end: &RunEnd) {
        // the end must get through, dropping or not
        if let Some(sender) = &self.sender {
            let _ = sender.send(Record::End(*end));
        }
    }
    fn queued(&self) -> Option<usize> {
        self.sender.as_ref().map(Sender::len)
    }
    fn timing(&mut self, sample: &TimingSample) {
        if sample.tick % self.step_decimation == 0 {
            self.send(Record::Timing(*sample));
        }
    }
}

/// Index of `/handle` in [`channels::ALL`].
pub const HANDLE: usize = 0;
const VE: usize = 1;
const WAVE: usize = 2;
const ENERGY: usize = 3;
const EVENTS: usize = 4;
const TF: usize = 5;
const SCENE: usize = 6;
const TIMING: usize = 7;

/// JSON messages onto the recording's channels: the MCAP writer, channel ids, sequence
/// numbers and a reused serialization buffer. Public for the writer benchmark.
pub struct ChannelWriter<W: std::io::Write + std::io::Seek> {
    writer: mcap::Writer<W>,
    start_epoch_ns: u64,
    ids: [u16; 8],
    sequences: [u32; 8],
    buffer: Vec<u8>,
    non_finite: u64,
}

impl<W: std::io::Write + std::io::Seek> ChannelWriter<W> {
    /// Starts a recording on `w`: `preamble` writes what precedes the messages (metadata,
    /// attachments), then every channel of [`channels::ALL`] is added.
    ///
    /// The order matters: metadata and attachments close the current chunk, and a chunk that
    /// held only schema and channel records would have no messages, no time range and no
    /// message index, which Foxglove refuses.
    ///
    /// # Errors
    /// [`LogError`] if the header cannot be written.
    pub fn new(
        w: W,
        start_epoch_ns: u64,
        options: &RecordingOptions,
        preamble: impl FnOnce(&mut mcap::Writer<W>) -> Result<(), mcap::McapError>,
    ) -> Result<Self, LogError> {
        let mut writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_level(options.compression_level)
            .compression_threads(options.compression_threads)
            .chunk_size(Some(options.chunk_size))
            .profile("")
            .library(concat!("haptic-logger ", env!("CARGO_PKG_VERSION")))
            .create(w)?;
        preamble(&mut writer)?;
        let mut ids = [0; 8];
        for (id, spec) in ids.iter_mut().zip(channels::ALL) {
            let schema = writer.add_schema(spec.schema_name, "jsonschema", &(spec.schema)())?;
            *id = writer.add_channel(schema, spec.topic, "json", &BTreeMap::new())?;
        }
        Ok(Self {
            writer,
            start_epoch_ns,
            ids,
            sequences: [0; 8],
            buffer: Vec::with_capacity(512),
            non_finite: 0,
        })
    }

    /// The `{sec, nsec}` stamp of run time `time_ns`.
    #[must_use]
    pub fn stamp(&self, time_ns: u64) -> Time {
        Time::from_ns(self.start_epoch_ns + time_ns)
    }

    /// Writes `message` on channel `channel` (an index into [`channels::ALL`]) at run time
    /// `time_ns`.
    ///
    /// A non-finite number (JSON has none) is written as `null` and counted in
    /// [`non_finite`](Self::non_finite), so it never reaches the file silently.
    ///
    /// # Errors
    /// [`LogError`] if writing fails.
    pub fn write<T: JsonMessage>(
        &mut self,
        channel: usize,
        time_ns: u64,
        message: &T,
    ) -> Result<(), LogError> {
        self.buffer.clear();
        self.non_finite += u64::from(message.encode(&mut self.buffer));
        let log_time = self.start_epoch_ns + time_ns;
        self.sequences[channel] += 1;
        let header = MessageHeader {
            channel_id: self.ids[channel],
            sequence: self.sequences[channel],
            log_time,
            publish_time: log_time,
        };
        self.writer.write_to_known_channel(&header, &self.buffer)?;
        Ok(())
    }

    /// Finishes the file; returns the message count per topic.
    ///
    /// # Errors
    /// [`LogError`] if writing the summary fails.
    pub fn finish(&mut self) -> Result<BTreeMap<String, u64>, LogError> {
        let summary = self.writer.finish()?;
        let stats = summary.stats.unwrap_or_default();
        Ok(channels::ALL
            .iter()
            .zip(self.ids)
            .map(|(spec, id)| {
                (spec.topic.to_owned(), stats.channel_message_counts.get(&id).copied().unwrap_or(0))
            })
            .collect())
    }

    /// Messages written so far that held a non-finite number.
    #[must_use]
    pub fn non_finite(&self) -> u64 {
        self.non_finite
    }

    /// The underlying MCAP writer, for metadata and attachments.
    pub fn mcap(&mut self) -> &mut mcap::Writer<W> {
        &mut self.writer
    }
}

impl<W: std::io::Write + std::io::Seek + Send + 'static> Output for ChannelWriter<W> {
    fn write<T: JsonMessage>(&mut self, channel: usize, time_ns: u64, message: &T) -> Result<(), LogError> {
        ChannelWriter::write(self, channel, time_ns, message)
    }
    fn stamp(&self, time_ns: u64) -> Time {
        ChannelWriter::stamp(self, time_ns)
    }
    fn non_finite(&self) -> u64 {
        ChannelWriter::non_finite(self)
    }
    fn metadata(&mut self, metadata: mcap::records::Metadata) -> Result<(), LogError> {
        self.mcap().write_metadata(&metadata)?;
        Ok(())
    }
    fn finish(&mut self) -> Result<BTreeMap<String, u64>, LogError> {
        ChannelWriter::finish(self)
    }
}

/// The writer thread's state: the output, and what it remembers between records.
struct Encoder<O> {
    out: O,
    path: PathBuf,
    info: RunInfo,
    display_period_ns: u64,
    next_display_ns: u64,
    /// The VE update of the current step, written with the step (it needs the step's angle).
    pending_ve: Option<VeSample>,
    wave_r: (f64, f64),
    in_contact: bool,
    state: EnvironmentState,
    last_tick: Option<TickSample>,
    warned_saturation: bool,
    warned_energy: bool,
    warned_non_finite: bool,
    period_ns: u64,
    dropped: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

/// Device energy below which the run is reported as generating energy, J.
const ACTIVE_ENERGY_J: f64 = -1e-3;

impl<O: Output> Encoder<O> {
    fn new(
        out: O,
        path: PathBuf,
        info: RunInfo,
        options: RecordingOptions,
        dropped: std::sync::Arc<std::sync::atomic::AtomicU64>,
    ) -> Self {
        let display_period_ns = (1e9 / options.display_rate_hz.max(1e-3)) as u64;
        let state = info.initial_state;
        Self {
            out,
            path,
            info,
            display_period_ns,
            next_display_ns: 0,
            pending_ve: None,
            wave_r: (0.0, 0.0),
            in_contact: false,
            state,
            last_tick: None,
            warned_saturation: false,
            warned_energy: false,
            warned_non_finite: false,
            period_ns: 0,
            dropped,
        }
    }

    fn run(&mut self, receiver: &Receiver<Record>) -> Result<WriteStats, LogError> {
        let started = format!("run start: scheme {}", self.info.scheme);
        let mut result = self.event(0, level::INFO, &started);
        for record in receiver {
            if result.is_ok() {
                result = self.record(record);
            }
        }
        result?;
        let messages = self.out.finish()?;
        let dropped = self.dropped.load(std::sync::atomic::Ordering::Relaxed);
        Ok(WriteStats { path: self.path.clone(), messages, dropped })
    }

    fn record(&mut self, record: Record) -> Result<(), LogError> {
        match record {
            Record::Tick(tick) => self.tick(&tick),
            Record::Timing(t) => {
                let message = TimingMessage {
                    timestamp: self.stamp(t.time_ns),
                    lateness_us: t.lateness_ns as f64 * 1e-3,
                    period_error_us: t.period_error_ns as f64 * 1e-3,
                    sink_queue: t.sink_queue,
                };
                self.write(TIMING, t.time_ns, &message)
            }
            Record::Ve(ve) => {
                self.wave_r = ve.ve.wave.map_or((0.0, 0.0), |w| (w.u, w.v));
                self.pending_ve = Some(ve);
                Ok(())
            }
            Record::End(end) => self.end(&end),
            Record::Event(level, message) => {
                let at = self.last_tick.map_or(0, |t| t.time_ns + self.period_ns);
                self.event(at, level, &message)
            }
            Record::Metadata(name, metadata) => self.out.metadata(mcap::records::Metadata { name, metadata }),
        }
    }

    fn write<T: JsonMessage>(&mut self, channel: usize, time_ns: u64, message: &T) -> Result<(), LogError> {
        let before = self.out.non_finite();
        self.out.write(channel, time_ns, message)?;
        if self.out.non_finite() > before && !self.warned_non_finite {
            self.warned_non_finite = true;
            let log = Log {
                timestamp: self.out.stamp(time_ns),
                level: level::ERROR,
                message: format!("non-finite value on {} written as null", channels::ALL[channel].topic),
                name: "haptic".into(),
                file: String::new(),
                line: 0,
            };
            self.out.write(EVENTS, time_ns, &log)?;
        }
        Ok(())
    }

    fn stamp(&self, time_ns: u64) -> Time {
        self.out.stamp(time_ns)
    }

    fn event(&mut self, time_ns: u64, level: u8, message: &str) -> Result<(), LogError> {
        let log = Log {
            timestamp: self.stamp(time_ns),
            level,
            message: message.to_owned(),
            name: "haptic".into(),
            file: String::new(),
            line: 0,
        };
        self.write(EVENTS, time_ns, &log)
    }

    fn tick(&mut self, tick: &TickSample) -> Result<(), LogError> {
        if let Some(previous) = self.last_tick {
            self.period_ns = tick.time_ns - previous.time_ns;
        }
        let t = tick.time_ns;
        let truth = tick.truth;
        let handle = HandleMessage {
            timestamp: self.stamp(t),
            angle_rad: tick.angle_rad,
            velocity_rad_s: tick.velocity_rad_s,
            torque_nm: tick.torque_nm,
            saturated: tick.saturated,
            true_angle_rad: truth.map_or(f64::NAN, |x| x.angle_rad),
            true_velocity_rad_s: truth.map_or(f64::NAN, |x| x.velocity_rad_s),
            hand_torque_nm: truth.map_or(f64::NAN, |x| x.hand_torque_nm),
        };
        self.write(HANDLE, t, &handle)?;
        if let Some(ve) = self.pending_ve.take() {
            self.ve(&ve, tick.angle_rad)?;
        }
        if let Some(wave) = tick.wave {
            let (u_r, v_r) = self.wave_r;
            self.write(
                WAVE,
                t,
                &WaveMessage { timestamp: self.stamp(t), u_l: wave.u, v_l: wave.v, u_r, v_r },
            )?;
        }
        let e = tick.energy;
        self.write(ENERGY, t, &energy_message(self.stamp(t), &e))?;
        if t >= self.next_display_ns {
            while self.next_display_ns <= t {
                self.next_display_ns += self.display_period_ns;
            }
            self.display(t, tick.angle_rad)?;
        }
        if tick.saturated && !self.warned_saturation {
            self.warned_saturation = true;
            self.event(t, level::WARNING, "torque saturated at the motor's limit")?;
        }
        if e.passivity_j() < ACTIVE_ENERGY_J && !self.warned_energy {
            self.warned_energy = true;
            let basis = if e.true_j.is_some() { "true" } else { "estimated" };
            let text = format!(
                "instability detected: {basis} device energy {:.4} J < 0, the interface is generating energy",
                e.passivity_j()
            );
            self.event(t, level::WARNING, &text)?;
        }
        self.last_tick = Some(*tick);
        Ok(())
    }

    fn ve(&mut self, ve: &VeSample, angle_rad: f64) -> Result<(), LogError> {
        let t = ve.time_ns;
        let out = ve.ve;
        let message = VeMessage {
            timestamp: self.stamp(t),
            tick: ve.tick,
            position_rad: out.position_rad,
            velocity_rad_s: out.velocity_rad_s,
            force_nm: out.force_nm,
            penetration_rad: out.penetration_rad,
            drift_rad: out.position_rad - angle_rad,
            stored_j: out.stored_j,
            stored_before_j: out.stored_before_j,
            tank_j: out.tank_j.unwrap_or(f64::NAN),
            correction_rad: out.tank_j.map_or(f64::NAN, |_| out.correction_rad),
            surface_rad: out.state.surface_rad.unwrap_or(f64::NAN),
            body_rad: out.state.body_rad.unwrap_or(f64::NAN),
            body_velocity_rad_s: out.state.body_velocity_rad_s.unwrap_or(f64::NAN),
            bodies: out.state.bodies().iter().map(BodyMessage::from).collect(),
        };
        self.write(VE, t, &message)?;
        self.state = out.state;
        if let Some(tuned) = out.tuned {
            let text = if tuned.applied {
                format!("tuned: {} = {} from this VE update", tuned.name, tuned.value)
            } else {
                format!(
                    "tuning requested: {} = {} waits until it adds no energy (out of contact)",
                    tuned.name, tuned.value
                )
            };
            self.event(t, level::INFO, &text)?;
        }
        // contact is with a surface: environments without one (a spring, friction) have none
        let contact = out.force_nm > 0.0 && self.info.initial_state.surface_rad.is_some();
        if contact != self.in_contact {
            self.in_contact = contact;
            let text = if contact { "contact begin" } else { "contact end" };
            self.event(t, level::INFO, text)?;
        }
        Ok(())
    }

    fn display(&mut self, t: u64, angle_rad: f64) -> Result<(), LogError> {
        let transform = FrameTransform {
            timestamp: self.stamp(t),
            parent_frame_id: "world".into(),
            child_frame_id: "handle".into(),
            translation: Vector3::default(),
            rotation: Quaternion::about_z(angle_rad),
        };
        self.write(TF, t, &transform)?;
        let scene = scene(self.stamp(t), &self.state, &self.info.marks_rad, self.in_contact);
        self.write(SCENE, t, &scene)
    }

    fn end(&mut self, end: &RunEnd) -> Result<(), LogError> {
        let t = end.time_ns;
        if let (Some(angle), Some(last)) = (end.final_angle_rad, self.last_tick) {
            // the handle one period after the last step, the motor off
            let dt_s = (t - last.time_ns) as f64 * 1e-9;
            let handle = HandleMessage {
                timestamp: self.stamp(t),
                angle_rad: angle,
                velocity_rad_s: if dt_s > 0.0 { (angle - last.angle_rad) / dt_s } else { 0.0 },
                torque_nm: 0.0,
                saturated: false,
                true_angle_rad: f64::NAN,
                true_velocity_rad_s: f64::NAN,
                hand_torque_nm: f64::NAN,
            };
            self.write(HANDLE, t, &handle)?;
            self.write(ENERGY, t, &energy_message(self.stamp(t), &end.energy))?;
        }
        let dropped = self.dropped.load(std::sync::atomic::Ordering::Relaxed);
        if dropped > 0 {
            let text =
                format!("{dropped} telemetry records dropped: the writer fell behind the control loop");
            self.event(t, level::WARNING, &text)?;
        }
        let (level, text) = match (&end.error, end.interrupted) {
            (Some(error), _) => {
                (level::ERROR, format!("fault: {error}; motor disabled after {} steps", end.ticks))
            }
            (None, true) => {
                (level::WARNING, format!("run interrupted after {} steps; motor disabled", end.ticks))
            }
            (None, false) => (level::INFO, format!("run end: {} steps completed", end.ticks)),
        };
        self.event(t, level, &text)
    }
}

fn energy_message(timestamp: Time, e: &haptic_driver::energy::EnergySample) -> EnergyMessage {
    EnergyMessage {
        timestamp,
        device_j: e.device_j,
        device_estimate_j: e.estimate_j,
        device_true_j: e.true_j.unwrap_or(f64::NAN),
        ve_j: e.ve_j,
        transform_j: e.transform_j,
        hold_j: e.hold_j,
        passivity_margin_j: e.passivity_j(),
    }
}
