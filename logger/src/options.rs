//! What a recording is made of, shared by the writer thread's modules: its configuration
//! ([`RecordingOptions`], [`RunInfo`], [`AttachedFile`]), the records the control loop queues
//! for the thread ([`Record`]), and what the thread reports ([`WriteStats`], [`LogError`]).
//!
//! Public through the `writer` module, which re-exports them.

use haptic_driver::telemetry::{EventSample, RunEnd, TickSample, TimingSample, VeSample};
use haptic_ve::{EnvironmentState, PlanarBodies};
use std::collections::BTreeMap;
use std::path::PathBuf;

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
    #[error("writing the recording failed: {}", cause(.0))]
    Write(#[from] mcap::McapError),
    /// The writer thread died.
    #[error("the recording's writer thread panicked")]
    WriterPanicked,
    /// The writer thread could not be started.
    #[error("the recording's writer thread could not be started: {0}")]
    WriterNotStarted(std::io::Error),
}

/// What went wrong in `error`: the system's words for an I/O error (which the mcap crate's
/// own message leaves out), its message otherwise.
fn cause(error: &mcap::McapError) -> String {
    match error {
        mcap::McapError::Io(io) => io.to_string(),
        other => other.to_string(),
    }
}

/// How the file is written. Defaults chosen by measurement (`cargo bench -p haptic-logger`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use]
pub struct RecordingOptions {
    /// zstd level. Default 1.
    pub compression_level: u32,
    /// Uncompressed chunk size that closes a chunk, bytes (1 B to 64 MiB: 0 is taken as 1,
    /// more as 64 MiB). Default 1 MiB.
    pub chunk_size: u64,
    /// Where the chunks are compressed: 0 on the writer thread; any other number, on a
    /// thread of their own, which writes them too, while the writer thread frames the next
    /// chunk (one thread: zstd's workers would not help, a chunk is one zstd job). Default 1.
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
    /// How the messages are encoded in a recording (a live view is always JSON). Default
    /// JSON.
    pub encoding: Encoding,
}

/// How a recording's messages are encoded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Encoding {
    /// JSON with JSON schemas: readable as text, by any tool.
    #[default]
    Json,
    /// Protobuf with `FileDescriptorSet` schemas: smaller, faster to write and for Foxglove
    /// to read.
    Protobuf,
}

impl Encoding {
    /// Both encodings, by name.
    pub const ALL: [Self; 2] = [Self::Json, Self::Protobuf];

    /// Its name: `json` or `protobuf`, MCAP's message encoding.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::Protobuf => "protobuf",
        }
    }

    /// MCAP's name for the schemas' encoding.
    #[must_use]
    pub fn schema_encoding(self) -> &'static str {
        match self {
            Self::Json => "jsonschema",
            Self::Protobuf => "protobuf",
        }
    }
}

impl std::fmt::Display for Encoding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Encoding {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|e| e.name() == text)
            .ok_or_else(|| format!("encoding {text:?} is not one of json, protobuf"))
    }
}

impl Default for RecordingOptions {
    fn default() -> Self {
        Self {
            compression_level: 1,
            chunk_size: 1 << 20,
            compression_threads: 1,
            queue_capacity: 16_384,
            display_rate_hz: 60.0,
            drop_when_full: false,
            step_decimation: 1,
            encoding: Encoding::Json,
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
    /// Its planar bodies at the start, likewise.
    pub initial_bodies: PlanarBodies,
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
