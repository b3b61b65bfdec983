//! The MCAP file a recording is written to, framed here rather than by the `mcap` crate's
//! writer: each chunk's records are framed into memory, and the chunk is compressed once,
//! whole, with a reused zstd context, then written with its message indexes.
//!
//! The `mcap` crate's writer hands each of a message record's seven pieces to a streaming
//! compressor by its own call; at the sizes a recording's messages have (60–100 bytes), those
//! calls cost about as much as the compression itself (`cargo bench -p haptic-logger --bench
//! writer`). The format is the MCAP specification's, every part a reader uses:
//!
//! * the data section: magic, header, the schemas and channels (outside chunks, as they are
//!   added), zstd chunks each followed by one message index per channel it holds, metadata and
//!   attachments (each closes the open chunk), and the data end with the section's CRC;
//! * the summary: the schemas and channels again, statistics, chunk, attachment and metadata
//!   indexes, a summary offset per group, and the footer with the summary's CRC;
//! * every CRC the format has: each chunk's uncompressed records, each attachment, the data
//!   section, the summary.
//!
//! The chunks are compressed on the calling thread, or ([`ChunkOptions::own_thread`]) on a
//! thread of their own, which writes them too: the next chunk is framed while the last is
//! compressed. A chunk is written once compressed: a killed process leaves every chunk
//! written so far readable (`mcap recover`), and loses the one being framed (and, on the
//! thread, the one being compressed). Errors of the thread's writes come back with the next
//! chunk or record handed to it, or from [`finish`](McapFile::finish).
//!
//! The file is finished when [`finish`](McapFile::finish) is called or, failing that, when it
//! is dropped (errors then unseen), so a run that ends in an error or a panic still leaves a
//! complete file. Only [`Write`] is needed (no seeking): the file can go to a pipe.
//!
//! Read back in the tests by the `mcap` crate's reader (and in CI by the PyPI `mcap` reader).

mod records;
mod sink;

use crossbeam_channel::{bounded, Receiver, Sender};
use mcap::records::Metadata;
use mcap::{Attachment, McapError};
use records::{bytes32, frame, message_header, op, string, string_map, widen, Le};
use sink::{Chunk, Indexed, Sink, Totals};
use std::collections::BTreeMap;
use std::io::Write;
use std::thread::JoinHandle;

/// How the chunks are made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChunkOptions {
    /// Uncompressed bytes that close a chunk (1 to [`MAX_CHUNK_BYTES`]: 0 is taken as 1, more
    /// as the maximum).
    pub chunk_bytes: usize,
    /// zstd level.
    pub level: i32,
    /// Chunks compressed and written on a thread of their own (else on the calling thread).
    /// zstd's own workers are not offered: a chunk of a few MiB is one zstd job.
    pub own_thread: bool,
}

/// The largest chunk size [`ChunkOptions::chunk_bytes`] takes: a chunk closes at its first
/// message past it, and the project's reader refuses chunks of more than 256 MiB.
pub const MAX_CHUNK_BYTES: usize = 64 << 20;

/// Bytes of a chunk buffer reserved up front (a larger chunk grows its buffer).
const RESERVED_CHUNK_BYTES: usize = 4 << 20;

/// An MCAP file being written: schemas and channels added, messages written into chunks,
/// metadata and attachments between them; see the [module](self) for the layout.
pub struct McapFile<W: Write + Send + 'static> {
    back: Back<W>,
    chunk_bytes: usize,
    /// The open chunk.
    chunk: Chunk,
    chunk_times: Option<(u64, u64)>,
    totals: Totals,
    /// A write failed, or the summary is written: nothing more is written.
    closed: bool,
    /// A write failed: the file is not whole.
    failed: bool,
}

/// Where chunks and records go: a sink on this thread, or a thread of its own.
enum Back<W: Write + Send + 'static> {
    Here(Box<Sink<W>>),
    Thread(Worker<W>),
    /// Between the two, or after the thread failed to hand its sink back.
    Gone,
}

/// The sink's thread: jobs to it, emptied chunks back for reuse.
struct Worker<W: Write + Send + 'static> {
    jobs: Sender<Job>,
    spare: Receiver<Chunk>,
    handle: JoinHandle<Ended<W>>,
}

/// What the sink's thread hands back: its sink, and how its work ended.
type Ended<W> = (Box<Sink<W>>, Result<(), McapError>);

/// Work for the sink's thread.
enum Job {
    Chunk(Chunk),
    Record(Vec<u8>, Indexed),
    Finish(Box<Totals>),
}

impl<W: Write + Send + 'static> McapFile<W> {
    /// Starts the file on `out`: magic and header.
    ///
    /// # Errors
    /// [`McapError`] if writing fails, zstd refuses `options`, or the thread cannot start.
    pub fn new(out: W, profile: &str, library: &str, options: ChunkOptions) -> Result<Self, McapError> {
        let mut sink = Box::new(Sink::new(out, options.level)?);
        sink.emit(mcap::MAGIC)?;
        let mut header = Vec::new();
        frame(&mut header, op::HEADER, |b| {
            string(b, profile);
            string(b, library);
        });
        sink.emit(&header)?;
        let back = if options.own_thread { Back::Thread(Worker::start(sink)?) } else { Back::Here(sink) };
        let chunk_bytes = options.chunk_bytes.clamp(1, MAX_CHUNK_BYTES);
        Ok(Self {
            back,
            chunk_bytes,
            chunk: Chunk::with_capacity(reserved(chunk_bytes), 1),
            chunk_times: None,
            totals: Totals {
                schemas: Vec::new(),
                channels: Vec::new(),
                schema_count: 0,
                channel_count: 0,
                message_counts: vec![0],
            },
            closed: false,
            failed: false,
        })
    }

    /// Adds a schema; returns its id (1, 2, …).
    ///
    /// # Errors
    /// [`McapError`] if writing fails.
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> Result<u16, McapError> {
        let id = self.totals.schema_count.checked_add(1).ok_or(McapError::TooManySchemas)?;
        let mut record = Vec::new();
        frame(&mut record, op::SCHEMA, |b| {
            b.put(id);
            string(b, name);
            string(b, encoding);
            bytes32(b, data);
        });
        self.outside_chunks(&record)?;
        self.totals.schema_count = id;
        self.totals.schemas.extend_from_slice(&record);
        Ok(id)
    }

    /// Adds a channel on topic `topic` with schema `schema_id` (0: none), its messages
    /// encoded as `encoding`; returns its id (1, 2, …).
    ///
    /// # Errors
    /// [`McapError`] if writing fails, or `schema_id` was not added.
    pub fn add_channel(&mut self, schema_id: u16, topic: &str, encoding: &str) -> Result<u16, McapError> {
        if schema_id > self.totals.schema_count {
            return Err(McapError::UnknownSchema(topic.to_owned(), schema_id));
        }
        let id = self.totals.channel_count.checked_add(1).ok_or(McapError::TooManyChannels)?;
        let mut record = Vec::new();
        frame(&mut record, op::CHANNEL, |b| {
            b.put(id);
            b.put(schema_id);
            string(b, topic);
            string(b, encoding);
            string_map(b, &BTreeMap::new());
        });
        self.outside_chunks(&record)?;
        self.totals.channel_count = id;
        self.totals.channels.extend_from_slice(&record);
        self.totals.message_counts.push(0);
        self.chunk.entries.push(Vec::new());
        Ok(id)
    }

    /// Writes a message on channel `channel` (an id [`add_channel`](Self::add_channel)
    /// returned) into the open chunk; a chunk that reaches its size is compressed and written.
    ///
    /// # Errors
    /// [`McapError`] if writing fails, the file is finished, or `channel` was not added.
    pub fn write_message(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), McapError> {
        if self.closed {
            return Err(McapError::AttemptedWriteAfterFailure);
        }
        let id = usize::from(channel);
        let Some(entries) = self.chunk.entries.get_mut(id).filter(|_| id > 0) else {
            return Err(McapError::UnknownChannel(sequence, channel));
        };
        entries.push((log_time, self.chunk.records.len() as u64));
        self.totals.message_counts[id] += 1;
        let header = message_header(channel, sequence, log_time, publish_time, data.len());
        self.chunk.records.extend_from_slice(&header);
        self.chunk.records.extend_from_slice(data);
        self.chunk_times = Some(widen(self.chunk_times, log_time));
        if self.chunk.records.len() >= self.chunk_bytes {
            self.close_chunk()?;
        }
        Ok(())
    }

    /// Writes a metadata record (after closing the open chunk).
    ///
    /// # Errors
    /// [`McapError`] if writing fails.
    pub fn write_metadata(&mut self, metadata: &Metadata) -> Result<(), McapError> {
        let mut record = Vec::new();
        frame(&mut record, op::METADATA, |b| {
            string(b, &metadata.name);
            string_map(b, &metadata.metadata);
        });
        self.between_chunks(record, Indexed::Metadata(metadata.name.clone()))
    }

    /// Writes an attachment record with its CRC (after closing the open chunk).
    ///
    /// # Errors
    /// [`McapError`] if writing fails.
    pub fn attach(&mut self, attachment: &Attachment) -> Result<(), McapError> {
        let mut record = Vec::with_capacity(attachment.data.len() + 128);
        frame(&mut record, op::ATTACHMENT, |b| {
            b.put(attachment.log_time);
            b.put(attachment.create_time);
            string(b, &attachment.name);
            string(b, &attachment.media_type);
            b.put(attachment.data.len() as u64);
            b.extend_from_slice(&attachment.data);
            let crc = crc32fast::hash(&b[9..]);
            b.put(crc);
        });
        let indexed = Indexed::Attachment {
            log_time: attachment.log_time,
            create_time: attachment.create_time,
            data_bytes: attachment.data.len() as u64,
            name: attachment.name.clone(),
            media_type: attachment.media_type.clone(),
        };
        self.between_chunks(record, indexed)
    }

    /// Closes the open chunk, writes the data end and the summary, and flushes; returns the
    /// messages written per channel id. Once finished, a second call returns the counts;
    /// after a failed write, an error.
    ///
    /// # Errors
    /// [`McapError`] if writing fails.
    pub fn finish(&mut self) -> Result<BTreeMap<u16, u64>, McapError> {
        if self.failed {
            return Err(McapError::AttemptedWriteAfterFailure);
        }
        if !self.closed {
            self.close_chunk()?;
            self.closed = true;
            match &mut self.back {
                Back::Here(sink) => {
                    let result = sink.finish(&self.totals);
                    self.failed_if(result)?;
                }
                Back::Thread(worker) => {
                    let totals = Box::new(Totals {
                        schemas: self.totals.schemas.clone(),
                        channels: self.totals.channels.clone(),
                        message_counts: self.totals.message_counts.clone(),
                        ..self.totals
                    });
                    let _ = worker.jobs.send(Job::Finish(totals));
                    self.join()?;
                }
                Back::Gone => return Err(McapError::AttemptedWriteAfterFailure),
            }
        }
        Ok(self.counts())
    }

    /// Messages written so far per channel id.
    #[must_use]
    pub fn counts(&self) -> BTreeMap<u16, u64> {
        let counts = self.totals.message_counts.iter().enumerate().skip(1);
        counts.map(|(id, &n)| (id as u16, n)).collect()
    }

    /// The output, the file finished first if that had not been done (errors ignored: call
    /// [`finish`](Self::finish) to see them); `None` if the sink's thread died with it.
    pub fn into_inner(mut self) -> Option<W> {
        let _ = self.finish();
        let _ = self.join();
        match std::mem::replace(&mut self.back, Back::Gone) {
            Back::Here(sink) => Some(sink.out),
            _ => None,
        }
    }

    /// A schema or channel record, to the data section between chunks (the spec asks only
    /// that it come before the messages that use it).
    fn outside_chunks(&mut self, record: &[u8]) -> Result<(), McapError> {
        self.between_chunks(record.to_vec(), Indexed::Not)
    }

    /// Closes the open chunk, then writes `record` (indexed as `indexed` says).
    fn between_chunks(&mut self, record: Vec<u8>, indexed: Indexed) -> Result<(), McapError> {
        if self.closed {
            return Err(McapError::AttemptedWriteAfterFailure);
        }
        self.close_chunk()?;
        let result = match &mut self.back {
            Back::Here(sink) => sink.record(&record, indexed),
            Back::Thread(worker) => {
                if worker.jobs.send(Job::Record(record, indexed)).is_ok() {
                    return Ok(());
                }
                self.join()
            }
            Back::Gone => Err(McapError::AttemptedWriteAfterFailure),
        };
        self.failed_if(result)
    }

    /// Hands the open chunk (if it holds anything) to the sink.
    fn close_chunk(&mut self) -> Result<(), McapError> {
        let Some(times) = self.chunk_times.take() else {
            return Ok(());
        };
        self.chunk.times = times;
        let result = match &mut self.back {
            Back::Here(sink) => {
                let result = sink.chunk(&self.chunk);
                self.chunk.clear();
                result
            }
            Back::Thread(worker) => {
                let channels = self.chunk.entries.len();
                let fresh = worker
                    .spare
                    .try_recv()
                    .unwrap_or_else(|_| Chunk::with_capacity(reserved(self.chunk_bytes), channels));
                let full = std::mem::replace(&mut self.chunk, fresh);
                self.chunk.entries.resize_with(channels, Vec::new);
                if worker.jobs.send(Job::Chunk(full)).is_ok() {
                    return Ok(());
                }
                self.join()
            }
            Back::Gone => Err(McapError::AttemptedWriteAfterFailure),
        };
        self.failed_if(result)
    }

    /// `result`, the file closed if it is an error.
    fn failed_if(&mut self, result: Result<(), McapError>) -> Result<(), McapError> {
        if result.is_err() {
            self.closed = true;
            self.failed = true;
        }
        result
    }

    /// Waits for the sink's thread to end (it has finished the file, or failed) and takes
    /// its sink back; its result.
    fn join(&mut self) -> Result<(), McapError> {
        if !matches!(self.back, Back::Thread(_)) {
            return Ok(());
        }
        let Back::Thread(worker) = std::mem::replace(&mut self.back, Back::Gone) else {
            return Ok(());
        };
        let Worker { jobs, spare, handle } = worker;
        drop((jobs, spare));
        self.closed = true;
        let result = match handle.join() {
            Ok((sink, result)) => {
                self.back = Back::Here(sink);
                result
            }
            Err(_) => {
                Err(McapError::Io(std::io::Error::other("the recording's compression thread panicked")))
            }
        };
        self.failed_if(result)
    }
}

impl<W: Write + Send + 'static> Worker<W> {
    /// Starts the thread on `sink`. A job is handed over only when the thread takes it (no
    /// queue): one chunk is compressed while the next is framed, and one emptied chunk waits
    /// to be reused, so three chunk buffers at most.
    fn start(sink: Box<Sink<W>>) -> Result<Self, McapError> {
        let (jobs, inbox) = bounded::<Job>(0);
        let (give_back, spare) = bounded::<Chunk>(1);
        let handle = std::thread::Builder::new().name("mcap-compress".into()).spawn(move || {
            let mut sink = sink;
            let result = run(&mut sink, &inbox, &give_back);
            (sink, result)
        })?;
        Ok(Self { jobs, spare, handle })
    }
}

/// The sink's thread: each job done in order until the file is finished, a write fails, or
/// the front end is gone (dropped without finishing: it finishes on drop, so this is a
/// panic, and the file stays as far as it got).
fn run<W: Write>(
    sink: &mut Sink<W>,
    inbox: &Receiver<Job>,
    give_back: &Sender<Chunk>,
) -> Result<(), McapError> {
    for job in inbox {
        match job {
            Job::Chunk(mut chunk) => {
                sink.chunk(&chunk)?;
                chunk.clear();
                let _ = give_back.try_send(chunk);
            }
            Job::Record(record, indexed) => sink.record(&record, indexed)?,
            Job::Finish(totals) => return sink.finish(&totals),
        }
    }
    Ok(())
}

/// The bytes reserved for a chunk buffer that closes at `chunk_bytes`.
fn reserved(chunk_bytes: usize) -> usize {
    chunk_bytes.min(RESERVED_CHUNK_BYTES) + 4096
}

impl<W: Write + Send + 'static> Drop for McapFile<W> {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
