//! The recorder: a [`TelemetrySink`] that hands records to a writer thread over a bounded
//! channel, so the control step never waits on serialization, compression or the disk.
//!
//! In virtual time the channel applies backpressure (a full queue blocks the runner, nothing
//! is dropped). The file is chunked, zstd-compressed, indexed, with summary and statistics.
//! It is finalized when the sink is [finished](McapSink::finish) or dropped (an error, a
//! panic unwinding through the run): either way a reader gets a complete file. Completed
//! chunks go straight to the file, so a killed process leaves every one of them recoverable.
//!
//! The thread's work, each record turned into messages, is in the `encoder` module; where
//! the messages go, in [`output`](crate::output); what `/events` says, in
//! [`events`](crate::events).

pub use crate::output::{ChannelWriter, Output, HANDLE};

use crate::encoder::Encoder;
use crossbeam_channel::{bounded, Sender};
use haptic_driver::telemetry::{EventSample, RunEnd, TelemetrySink, TickSample, TimingSample, VeSample};
use haptic_driver::ve::EnvironmentState;
use mcap::Attachment;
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
pub(crate) enum Record {
    Tick(TickSample),
    Timing(TimingSample),
    Ve(VeSample),
    Event(EventSample),
    End(RunEnd),
    Log(u8, String),
    Metadata(String, BTreeMap<String, String>),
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
        self.send(Record::Log(level, message.into()));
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
    fn event(&mut self, event: &EventSample) {
        self.send(Record::Event(*event));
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
