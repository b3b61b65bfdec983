//! The file's back end: it compresses each chunk once, whole, writes it with its message
//! indexes, writes the records between chunks, keeps the summary's indexes and the data
//! section's CRC, and writes the summary at the end. It runs on the thread that writes the
//! messages, or on a thread of its own (pipelined: the next chunk is framed while this one
//! is compressed).

use super::records::{frame, op, string, widen, Le};
use mcap::McapError;
use std::io::Write;

/// A chunk's records and their message index entries, handed to the sink whole.
pub(super) struct Chunk {
    /// The records, uncompressed.
    pub records: Vec<u8>,
    /// Per channel id, each message's (log time, offset in `records`).
    pub entries: Vec<Vec<(u64, u64)>>,
    /// The first and last log times.
    pub times: (u64, u64),
}

impl Chunk {
    /// An empty chunk with room for `bytes` and `channels` channel ids.
    pub fn with_capacity(bytes: usize, channels: usize) -> Self {
        Self { records: Vec::with_capacity(bytes), entries: vec![Vec::new(); channels], times: (0, 0) }
    }

    /// Emptied for reuse, its allocations kept.
    pub fn clear(&mut self) {
        self.records.clear();
        self.entries.iter_mut().for_each(Vec::clear);
    }
}

/// What the summary's index of a record between chunks says about it.
pub(super) enum Indexed {
    /// Nothing: a schema or a channel record (the summary repeats those whole).
    Not,
    /// A metadata record of this name.
    Metadata(String),
    /// An attachment record: log and create times, data bytes, name, media type.
    Attachment { log_time: u64, create_time: u64, data_bytes: u64, name: String, media_type: String },
}

/// What the front end counted, for the summary.
pub(super) struct Totals {
    /// The schema records, as written.
    pub schemas: Vec<u8>,
    /// The channel records, as written.
    pub channels: Vec<u8>,
    pub schema_count: u16,
    pub channel_count: u16,
    /// Messages per channel id (index 0 unused).
    pub message_counts: Vec<u64>,
}

/// The output and everything the summary needs of what went to it.
pub(super) struct Sink<W: Write> {
    pub out: W,
    /// Bytes written so far (the next record's offset).
    position: u64,
    /// CRC of the bytes written so far.
    crc: crc32fast::Hasher,
    compressor: zstd::bulk::Compressor<'static>,
    compressed: Vec<u8>,
    scratch: Vec<u8>,
    chunk_indexes: Vec<u8>,
    attachment_indexes: Vec<u8>,
    metadata_indexes: Vec<u8>,
    chunk_count: u32,
    attachment_count: u32,
    metadata_count: u32,
    times: Option<(u64, u64)>,
}

impl<W: Write> Sink<W> {
    /// A sink on `out` compressing at zstd `level`.
    pub fn new(out: W, level: i32) -> Result<Self, McapError> {
        let compressor = zstd::bulk::Compressor::new(level)?;
        Ok(Self {
            out,
            position: 0,
            crc: crc32fast::Hasher::new(),
            compressor,
            compressed: Vec::new(),
            scratch: Vec::with_capacity(256),
            chunk_indexes: Vec::new(),
            attachment_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            chunk_count: 0,
            attachment_count: 0,
            metadata_count: 0,
            times: None,
        })
    }

    /// Writes `bytes`, counted and hashed.
    pub fn emit(&mut self, bytes: &[u8]) -> Result<(), McapError> {
        self.out.write_all(bytes)?;
        self.crc.update(bytes);
        self.position += bytes.len() as u64;
        Ok(())
    }

    /// Compresses `chunk` and writes it, then its message indexes (one per channel it holds,
    /// in channel order).
    pub fn chunk(&mut self, chunk: &Chunk) -> Result<(), McapError> {
        let (start_time, end_time) = chunk.times;
        let uncompressed_crc = crc32fast::hash(&chunk.records);
        self.compressed.clear();
        self.compressed.reserve(zstd::compress_bound(chunk.records.len()));
        self.compressor.compress_to_buffer(&chunk.records, &mut self.compressed)?;
        let chunk_start = self.position;
        let mut header = std::mem::take(&mut self.scratch);
        header.clear();
        let content = 8 + 8 + 8 + 4 + (4 + 4) + 8 + self.compressed.len() as u64;
        header.put(op::CHUNK);
        header.put(content);
        header.put(start_time);
        header.put(end_time);
        header.put(chunk.records.len() as u64);
        header.put(uncompressed_crc);
        string(&mut header, "zstd");
        header.put(self.compressed.len() as u64);
        let written = self.emit(&header);
        self.scratch = header;
        written?;
        let compressed = std::mem::take(&mut self.compressed);
        let written = self.emit(&compressed);
        self.compressed = compressed;
        written?;
        let chunk_length = self.position - chunk_start;
        let mut indexes = std::mem::take(&mut self.scratch);
        indexes.clear();
        let mut offsets = Vec::new();
        for (id, entries) in chunk.entries.iter().enumerate().filter(|(_, e)| !e.is_empty()) {
            offsets.push((id as u16, self.position + indexes.len() as u64));
            frame(&mut indexes, op::MESSAGE_INDEX, |b| {
                b.put(id as u16);
                b.put((entries.len() * 16) as u32);
                for &(time, offset) in entries {
                    b.put(time);
                    b.put(offset);
                }
            });
        }
        let written = self.emit(&indexes);
        let index_length = indexes.len() as u64;
        self.scratch = indexes;
        written?;
        let compressed_size = self.compressed.len() as u64;
        frame(&mut self.chunk_indexes, op::CHUNK_INDEX, |b| {
            b.put(start_time);
            b.put(end_time);
            b.put(chunk_start);
            b.put(chunk_length);
            b.put((offsets.len() * 10) as u32);
            for &(id, offset) in &offsets {
                b.put(id);
                b.put(offset);
            }
            b.put(index_length);
            string(b, "zstd");
            b.put(compressed_size);
            b.put(chunk.records.len() as u64);
        });
        self.chunk_count += 1;
        self.times = Some(widen(Some(widen(self.times, start_time)), end_time));
        Ok(())
    }

    /// Writes a record between chunks, `record` whole, and indexes it as `indexed` says.
    pub fn record(&mut self, record: &[u8], indexed: Indexed) -> Result<(), McapError> {
        let offset = self.position;
        self.emit(record)?;
        let length = record.len() as u64;
        match indexed {
            Indexed::Not => {}
            Indexed::Metadata(name) => {
                frame(&mut self.metadata_indexes, op::METADATA_INDEX, |b| {
                    b.put(offset);
                    b.put(length);
                    string(b, &name);
                });
                self.metadata_count += 1;
            }
            Indexed::Attachment { log_time, create_time, data_bytes, name, media_type } => {
                frame(&mut self.attachment_indexes, op::ATTACHMENT_INDEX, |b| {
                    b.put(offset);
                    b.put(length);
                    b.put(log_time);
                    b.put(create_time);
                    b.put(data_bytes);
                    string(b, &name);
                    string(b, &media_type);
                });
                self.attachment_count += 1;
            }
        }
        Ok(())
    }

    /// The data end, the summary, the footer and the closing magic; then the output flushed.
    pub fn finish(&mut self, totals: &Totals) -> Result<(), McapError> {
        let mut data_end = Vec::with_capacity(13);
        frame(&mut data_end, op::DATA_END, |b| b.put(self.crc.clone().finalize()));
        self.emit(&data_end)?;
        let summary_start = self.position;
        let (start_time, end_time) = self.times.unwrap_or((0, 0));
        let counted: Vec<(u16, u64)> = totals
            .message_counts
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, &n)| n > 0)
            .map(|(id, &n)| (id as u16, n))
            .collect();
        let mut statistics = Vec::new();
        frame(&mut statistics, op::STATISTICS, |b| {
            b.put(totals.message_counts.iter().sum::<u64>());
            b.put(totals.schema_count);
            b.put(u32::from(totals.channel_count));
            b.put(self.attachment_count);
            b.put(self.metadata_count);
            b.put(self.chunk_count);
            b.put(start_time);
            b.put(end_time);
            b.put((counted.len() * 10) as u32);
            for &(id, count) in &counted {
                b.put(id);
                b.put(count);
            }
        });
        let mut summary = Vec::new();
        let mut offsets = Vec::new();
        let groups = [
            (op::SCHEMA, &totals.schemas),
            (op::CHANNEL, &totals.channels),
            (op::STATISTICS, &statistics),
            (op::CHUNK_INDEX, &self.chunk_indexes),
            (op::ATTACHMENT_INDEX, &self.attachment_indexes),
            (op::METADATA_INDEX, &self.metadata_indexes),
        ];
        for (opcode, group) in groups.into_iter().filter(|(_, g)| !g.is_empty()) {
            frame(&mut offsets, op::SUMMARY_OFFSET, |b| {
                b.put(opcode);
                b.put(summary_start + summary.len() as u64);
                b.put(group.len() as u64);
            });
            summary.extend_from_slice(group);
        }
        let summary_offset_start = summary_start + summary.len() as u64;
        summary.extend_from_slice(&offsets);
        // The footer's CRC covers the summary and the footer up to the CRC itself.
        summary.put(op::FOOTER);
        summary.put(20_u64);
        summary.put(summary_start);
        summary.put(summary_offset_start);
        let summary_crc = crc32fast::hash(&summary);
        summary.put(summary_crc);
        summary.extend_from_slice(mcap::MAGIC);
        self.emit(&summary)?;
        self.out.flush()?;
        Ok(())
    }
}
