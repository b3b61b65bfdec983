//! Where the writer thread puts the messages it builds: the [`Output`] trait, and
//! [`ChannelWriter`], the MCAP file with one channel per topic of [`channels::ALL`] (or of
//! another list: the multi-axis recordings' [`crate::axes::CHANNELS`]).

use crate::channels;
use crate::json::JsonMessage;
use crate::mcap_file::{ChunkOptions, McapFile};
use crate::messages::Time;
use crate::options::Encoding;
use crate::options::{LogError, RecordingOptions};
use crate::protobuf::ProtobufMessage;
use std::collections::BTreeMap;

/// A message of a recording: it encodes itself in either [`Encoding`].
pub trait Message: JsonMessage + ProtobufMessage {}

impl<T: JsonMessage + ProtobufMessage> Message for T {}

/// Where the writer thread puts the messages it builds: an MCAP file ([`ChannelWriter`]), or a
/// live connection (the `haptic-live` crate's Foxglove WebSocket server).
pub trait Output: Send + 'static {
    /// Writes `message` on channel `channel` (an index into [`channels::ALL`]) at run time
    /// `time_ns`; in JSON, a message holding a non-finite number (JSON has none, the schema
    /// says number) is left out and counted in [`left_out`](Self::left_out).
    ///
    /// # Errors
    /// [`LogError`] if writing fails.
    fn write<T: Message>(&mut self, channel: usize, time_ns: u64, message: &T) -> Result<(), LogError>;
    /// The `{sec, nsec}` stamp of run time `time_ns`.
    fn stamp(&self, time_ns: u64) -> Time;
    /// Messages left out so far because they held a non-finite number.
    fn left_out(&self) -> u64;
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

/// Index of `/handle` in [`channels::ALL`].
pub const HANDLE: usize = 0;
pub(crate) const VE: usize = 1;
pub(crate) const WAVE: usize = 2;
pub(crate) const ENERGY: usize = 3;
pub(crate) const EVENTS: usize = 4;
pub(crate) const TF: usize = 5;
pub(crate) const SCENE: usize = 6;
pub(crate) const TIMING: usize = 7;

/// Messages onto the recording's channels in one [`Encoding`]: the MCAP writer, channel ids,
/// sequence numbers and a reused serialization buffer. Public for the writer benchmark.
pub struct ChannelWriter<W: std::io::Write + Send + 'static> {
    writer: McapFile<W>,
    start_epoch_ns: u64,
    channels: &'static [channels::ChannelSpec],
    ids: Vec<u16>,
    sequences: Vec<u32>,
    buffer: Vec<u8>,
    left_out: u64,
    encoding: Encoding,
}

impl<W: std::io::Write + Send + 'static> ChannelWriter<W> {
    /// Starts a recording on `w`: `preamble` writes what precedes the messages (metadata,
    /// attachments), then every channel of [`channels::ALL`] is added, with its schema in
    /// `options.encoding`.
    ///
    /// Metadata and attachments are written between chunks (each closes the open one), the
    /// schemas and channels outside chunks too: no chunk is ever without messages, which
    /// Foxglove refuses.
    ///
    /// # Errors
    /// [`LogError`] if the header cannot be written.
    pub fn new(
        w: W,
        start_epoch_ns: u64,
        options: &RecordingOptions,
        preamble: impl FnOnce(&mut McapFile<W>) -> Result<(), mcap::McapError>,
    ) -> Result<Self, LogError> {
        Self::with_channels(w, start_epoch_ns, options, &channels::ALL, preamble)
    }

    /// [`new`](Self::new) with the channels `list` (written to by their index in it).
    ///
    /// # Errors
    /// [`LogError`] if the header cannot be written.
    pub fn with_channels(
        w: W,
        start_epoch_ns: u64,
        options: &RecordingOptions,
        list: &'static [channels::ChannelSpec],
        preamble: impl FnOnce(&mut McapFile<W>) -> Result<(), mcap::McapError>,
    ) -> Result<Self, LogError> {
        let chunks = ChunkOptions {
            chunk_bytes: usize::try_from(options.chunk_size).unwrap_or(usize::MAX),
            level: i32::try_from(options.compression_level).unwrap_or(i32::MAX),
            own_thread: options.compression_threads > 0,
        };
        let library = concat!("haptic-logger ", env!("CARGO_PKG_VERSION"));
        let mut writer = McapFile::new(w, "", library, chunks)?;
        preamble(&mut writer)?;
        let mut ids = vec![0; list.len()];
        for (id, spec) in ids.iter_mut().zip(list) {
            let encoding = options.encoding;
            let schema = writer.add_schema(
                spec.schema_name,
                encoding.schema_encoding(),
                &spec.schema_data(encoding),
            )?;
            *id = writer.add_channel(schema, spec.topic, encoding.name())?;
        }
        Ok(Self {
            writer,
            start_epoch_ns,
            channels: list,
            ids,
            sequences: vec![0; list.len()],
            buffer: Vec::with_capacity(512),
            left_out: 0,
            encoding: options.encoding,
        })
    }

    /// The `{sec, nsec}` stamp of run time `time_ns`.
    #[must_use]
    pub fn stamp(&self, time_ns: u64) -> Time {
        Time::from_ns(self.start_epoch_ns.saturating_add(time_ns))
    }

    /// Writes `message` on channel `channel` (an index into the writer's channels) at run
    /// time `time_ns`.
    ///
    /// In JSON, a message holding a non-finite number (JSON has none, and its schema says
    /// number) is left out and counted in [`left_out`](Self::left_out): a recording always
    /// validates against its schemas, and the writer says on `/events` what it left out.
    /// Protobuf holds every number: nothing is left out.
    ///
    /// # Errors
    /// [`LogError`] if writing fails.
    pub fn write<T: Message>(&mut self, channel: usize, time_ns: u64, message: &T) -> Result<(), LogError> {
        self.buffer.clear();
        match self.encoding {
            Encoding::Json => {
                if message.encode(&mut self.buffer) {
                    self.left_out += 1;
                    return Ok(());
                }
            }
            Encoding::Protobuf => message.encode_protobuf(&mut self.buffer),
        }
        self.put(channel, time_ns)
    }

    /// Writes the encoded message in the buffer on `channel` at run time `time_ns`.
    fn put(&mut self, channel: usize, time_ns: u64) -> Result<(), LogError> {
        let log_time = self.start_epoch_ns.saturating_add(time_ns);
        self.sequences[channel] += 1;
        self.writer.write_message(
            self.ids[channel],
            self.sequences[channel],
            log_time,
            log_time,
            &self.buffer,
        )?;
        Ok(())
    }

    /// Finishes the file; returns the message count per topic.
    ///
    /// # Errors
    /// [`LogError`] if writing the summary fails.
    pub fn finish(&mut self) -> Result<BTreeMap<String, u64>, LogError> {
        let counts = self.writer.finish()?;
        Ok(self
            .channels
            .iter()
            .zip(self.ids.iter().copied())
            .map(|(spec, id)| (spec.topic.to_owned(), counts.get(&id).copied().unwrap_or(0)))
            .collect())
    }

    /// Messages left out so far because they held a non-finite number.
    #[must_use]
    pub fn left_out(&self) -> u64 {
        self.left_out
    }

    /// The underlying MCAP file, for metadata and attachments.
    pub fn mcap(&mut self) -> &mut McapFile<W> {
        &mut self.writer
    }
}

impl<W: std::io::Write + Send + 'static> Output for ChannelWriter<W> {
    fn write<T: Message>(&mut self, channel: usize, time_ns: u64, message: &T) -> Result<(), LogError> {
        ChannelWriter::write(self, channel, time_ns, message)
    }
    fn stamp(&self, time_ns: u64) -> Time {
        ChannelWriter::stamp(self, time_ns)
    }
    fn left_out(&self) -> u64 {
        ChannelWriter::left_out(self)
    }
    fn metadata(&mut self, metadata: mcap::records::Metadata) -> Result<(), LogError> {
        self.mcap().write_metadata(&metadata)?;
        Ok(())
    }
    fn finish(&mut self) -> Result<BTreeMap<String, u64>, LogError> {
        ChannelWriter::finish(self)
    }
}
