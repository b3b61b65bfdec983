//! The recorder: a [`TelemetrySink`] that hands records to a writer thread over a bounded
//! channel, so the control step never waits on serialization, compression or the disk.
//!
//! In virtual time the channel applies backpressure (a full queue blocks the runner, nothing
//! is dropped). The file is chunked, zstd-compressed, indexed, with summary and statistics.
//! It is finalized when the sink is [finished](McapSink::finish) or dropped (an error, a
//! panic unwinding through the run): either way a reader gets a complete file. A chunk goes
//! to the file once compressed, so a killed process leaves every chunk written so far
//! recoverable; it loses the one being filled and the one being compressed (a few seconds of
//! a 1-kHz run each), and the records still queued for the writer thread.
//!
//! The recording's configuration, records and errors are in the `options` module (re-exported
//! here); the thread's work, each record turned into messages, is in the `encoder` module;
//! where the messages go, in [`output`](crate::output); what `/events` says, in
//! [`events`](crate::events).

pub use crate::options::{AttachedFile, Encoding, LogError, RecordingOptions, RunInfo, WriteStats};
pub use crate::output::{ChannelWriter, Message, Output, HANDLE};

use crate::encoder::Encoder;
use crate::options::Record;
use crossbeam_channel::{bounded, Sender};
use haptic_driver::telemetry::{EventSample, RunEnd, TelemetrySink, TickSample, TimingSample, VeSample};
use mcap::Attachment;
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;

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
        if sample.tick.is_multiple_of(self.step_decimation) {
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
        if sample.tick.is_multiple_of(self.step_decimation) {
            self.send(Record::Timing(*sample));
        }
    }
}
