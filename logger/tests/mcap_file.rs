//! The MCAP file writer read back by the `mcap` crate's reader: every message in order and
//! intact, the summary's statistics and indexes pointing at what they describe and saying
//! what it is (each chunk index against its chunk record and the message indexes after it,
//! each summary offset against its group), every CRC the format has, a file finished on drop,
//! a failed write refused from then on; on the calling thread and on a thread of its own.

use haptic_logger::mcap_file::{ChunkOptions, McapFile};
use mcap::read::{footer, parse_record, LinearReader, MessageStream, Options, Summary};
use mcap::records::{Metadata, Record};
use mcap::Attachment;
use proptest::prelude::*;
use std::collections::BTreeMap;

/// A message to write: channel (1-based), log time, data.
type Written = (u16, u64, Vec<u8>);

fn options(chunk_bytes: usize, threads: u32) -> ChunkOptions {
    ChunkOptions { chunk_bytes, level: 1, own_thread: threads > 0 }
}

/// A file of two schemas, three channels, `messages`, and halfway through them the third
/// channel, a metadata record and an attachment; its chunks compressed on the calling thread
/// (`threads` 0) or on a thread of their own.
fn write_file(messages: &[Written], chunk_bytes: usize, threads: u32) -> Vec<u8> {
    let mut file = McapFile::new(Vec::new(), "", "test", options(chunk_bytes, threads)).expect("header");
    let a = file.add_schema("A", "jsonschema", b"{\"type\":\"object\"}").expect("schema");
    let b = file.add_schema("B", "protobuf", &[1, 2, 3]).expect("schema");
    for (k, schema) in [a, b].into_iter().enumerate() {
        let id = file.add_channel(schema, &format!("/c{k}"), "json").expect("channel");
        assert_eq!(usize::from(id), k + 1);
    }
    let mut sequences = [0_u32; 4];
    for k in 0..=messages.len() {
        if k == messages.len() / 2 {
            assert_eq!(file.add_channel(a, "/c2", "json").expect("a channel added late"), 3);
            let metadata = BTreeMap::from([("b".to_owned(), "0.5".to_owned())]);
            file.write_metadata(&Metadata { name: "run".into(), metadata }).expect("metadata");
            file.attach(&Attachment {
                log_time: 7,
                create_time: 8,
                name: "config.toml".into(),
                media_type: "application/toml".into(),
                data: std::borrow::Cow::Borrowed(b"b = 0.5\n"),
            })
            .expect("attachment");
        }
        let Some((channel, time, data)) = messages.get(k) else { break };
        sequences[usize::from(*channel)] += 1;
        file.write_message(*channel, sequences[usize::from(*channel)], *time, *time + 1, data)
            .expect("message");
    }
    let counts = file.finish().expect("finish");
    for channel in 1..=3_u16 {
        let expected = messages.iter().filter(|(c, _, _)| *c == channel).count() as u64;
        assert_eq!(counts[&channel], expected);
    }
    file.into_inner().expect("the output back")
}

fn some_messages(n: u64) -> Vec<Written> {
    let messages = (0..n).map(|k| {
        let channel = 1 + (k % 3) as u16;
        let data = format!("{{\"k\":{k},\"x\":{}}}", (k as f64 * 0.37).sin()).into_bytes();
        (channel, 1_000 + k * 10, data)
    });
    late_channel_late(messages.collect())
}

/// `messages` with the third channel's in the first half moved to the first (the third is
/// added halfway).
fn late_channel_late(mut messages: Vec<Written>) -> Vec<Written> {
    let half = messages.len() / 2;
    for message in &mut messages[..half] {
        if message.0 == 3 {
            message.0 = 1;
        }
    }
    messages
}

/// Checks `bytes` whole against `messages`.
fn check(bytes: &[u8], messages: &[Written]) {
    // In order, intact, on the right channel and schema, chunk CRCs validated.
    let stream = MessageStream::new_with_options(bytes, Options::ValidateChunkCrcs.into()).expect("stream");
    let read: Vec<_> = stream.map(|m| m.expect("message")).collect();
    assert_eq!(read.len(), messages.len());
    for (m, (channel, time, data)) in read.iter().zip(messages) {
        assert_eq!(m.channel.id, *channel);
        assert_eq!(m.channel.topic, format!("/c{}", channel - 1));
        assert_eq!(m.channel.message_encoding, "json");
        let schema = m.channel.schema.as_ref().expect("schema");
        let (name, encoding, schema_data) = if *channel == 2 {
            ("B", "protobuf", &[1_u8, 2, 3][..])
        } else {
            ("A", "jsonschema", &b"{\"type\":\"object\"}"[..])
        };
        assert_eq!(
            (schema.name.as_str(), schema.encoding.as_str(), &schema.data[..]),
            (name, encoding, schema_data)
        );
        assert_eq!((m.log_time, m.publish_time), (*time, *time + 1));
        assert_eq!(&m.data[..], &data[..]);
    }
    // The summary: statistics, every index.
    let summary = Summary::read(bytes).expect("summary").expect("a summary section");
    let stats = summary.stats.as_ref().expect("statistics");
    assert_eq!(stats.message_count, messages.len() as u64);
    assert_eq!((stats.schema_count, stats.channel_count), (2, 3));
    assert_eq!((stats.attachment_count, stats.metadata_count), (1, 1));
    assert_eq!(stats.chunk_count as usize, summary.chunk_indexes.len());
    let first_last = |times: &mut dyn Iterator<Item = u64>| {
        times.fold(None, |range: Option<(u64, u64)>, t| {
            Some(range.map_or((t, t), |(a, b)| (a.min(t), b.max(t))))
        })
    };
    let range = first_last(&mut messages.iter().map(|m| m.1)).unwrap_or((0, 0));
    assert_eq!((stats.message_start_time, stats.message_end_time), range);
    for channel in 1..=3_u16 {
        let expected = messages.iter().filter(|(c, _, _)| *c == channel).count() as u64;
        assert_eq!(stats.channel_message_counts.get(&channel).copied().unwrap_or(0), expected);
    }
    let mut through_indexes = Vec::new();
    for index in &summary.chunk_indexes {
        let by_channel = summary.read_message_indexes(bytes, index).expect("message indexes");
        let mut entries: Vec<_> = by_channel.values().flatten().cloned().collect();
        entries.sort_by_key(|e| e.offset);
        let times = first_last(&mut entries.iter().map(|e| e.log_time)).expect("a chunk has messages");
        assert_eq!(
            (index.message_start_time, index.message_end_time),
            times,
            "the chunk's time range, exactly"
        );
        for entry in entries {
            let message = summary.seek_message(bytes, index, &entry).expect("seek");
            assert_eq!(message.log_time, entry.log_time);
            through_indexes.push((message.channel.id, message.log_time, message.data.into_owned()));
        }
        check_chunk_index(bytes, index);
    }
    assert_eq!(through_indexes, messages, "the message indexes reach every message once, in order");
    let metadata_index = &summary.metadata_indexes[0];
    assert_eq!(metadata_index.name, "run");
    let metadata = mcap::read::metadata(bytes, metadata_index).expect("metadata");
    assert_eq!((metadata.name.as_str(), metadata.metadata["b"].as_str()), ("run", "0.5"));
    let index = &summary.attachment_indexes[0];
    assert_eq!((index.log_time, index.create_time, index.data_size), (7, 8, 8));
    assert_eq!((index.name.as_str(), index.media_type.as_str()), ("config.toml", "application/toml"));
    let attachment = mcap::read::attachment(bytes, index).expect("attachment");
    assert_eq!((attachment.name.as_str(), &attachment.data[..]), ("config.toml", &b"b = 0.5\n"[..]));
    check_crcs(bytes);
    check_summary_offsets(bytes);
}

/// A chunk index against what it indexes: the chunk record at its offset, of its length,
/// with its sizes, compression and time range; then exactly its message indexes.
fn check_chunk_index(bytes: &[u8], index: &mcap::records::ChunkIndex) {
    let start = index.chunk_start_offset as usize;
    assert_eq!(bytes[start], 0x06, "a chunk record at the index's offset");
    assert_eq!(record_length(bytes, start) as u64, index.chunk_length, "the chunk's length");
    let body = &bytes[start + 9..start + index.chunk_length as usize];
    let Ok(Record::Chunk { header, data }) = parse_record(0x06, body) else { panic!("not a chunk") };
    assert_eq!((header.compression.as_str(), index.compression.as_str()), ("zstd", "zstd"));
    assert_eq!((header.compressed_size, data.len() as u64), (index.compressed_size, index.compressed_size));
    assert_eq!(header.uncompressed_size, index.uncompressed_size);
    let plain = zstd::bulk::decompress(&data, header.uncompressed_size as usize).expect("zstd");
    assert_eq!(plain.len() as u64, header.uncompressed_size);
    assert_eq!(header.uncompressed_crc, crc32fast::hash(&plain));
    assert_eq!(
        (header.message_start_time, header.message_end_time),
        (index.message_start_time, index.message_end_time)
    );
    // The message indexes: one record after another, right after the chunk, each where the
    // chunk index says, covering message_index_length bytes.
    let mut at = start + index.chunk_length as usize;
    let end = at + index.message_index_length as usize;
    let mut found = BTreeMap::new();
    while at < end {
        assert_eq!(bytes[at], 0x07, "a message index record");
        let channel = u16::from_le_bytes([bytes[at + 9], bytes[at + 10]]);
        found.insert(channel, at as u64);
        at += record_length(bytes, at);
    }
    assert_eq!(at, end, "message_index_length ends on a record boundary");
    assert_eq!(found, index.message_index_offsets);
}

/// The data section's CRC (every byte before the data end record) and the summary's (the
/// summary and the footer up to the CRC).
fn check_crcs(bytes: &[u8]) {
    let mut offset = mcap::MAGIC.len();
    let mut data_end = None;
    for record in LinearReader::new(bytes).expect("linear") {
        let record = record.expect("record");
        if let Record::DataEnd(end) = &record {
            data_end = Some((offset, end.data_section_crc));
            break;
        }
        offset += record_length(bytes, offset);
    }
    let (at, crc) = data_end.expect("a data end record");
    assert_eq!(crc, crc32fast::hash(&bytes[..at]), "data section CRC");
    let footer = footer(bytes).expect("footer");
    let crc_at = bytes.len() - mcap::MAGIC.len() - 4;
    assert_eq!(footer.summary_crc, crc32fast::hash(&bytes[footer.summary_start as usize..crc_at]));
}

/// Each summary offset against the summary: one per group of records of one opcode, in
/// order, each starting and ending where the records do; the offsets where the footer says.
fn check_summary_offsets(bytes: &[u8]) {
    let footer = footer(bytes).expect("footer");
    let mut groups: Vec<(u8, u64, u64)> = Vec::new();
    let mut at = footer.summary_start as usize;
    while at < footer.summary_offset_start as usize {
        let length = record_length(bytes, at) as u64;
        match groups.last_mut() {
            Some((opcode, _, group_length)) if *opcode == bytes[at] => *group_length += length,
            _ => groups.push((bytes[at], at as u64, length)),
        }
        at += length as usize;
    }
    assert_eq!(at as u64, footer.summary_offset_start);
    let opcodes: Vec<u8> = groups.iter().map(|g| g.0).collect();
    assert!(
        opcodes.windows(2).all(|w| w[0] != w[1]) && opcodes.starts_with(&[0x03, 0x04, 0x0B]),
        "{opcodes:?}"
    );
    let mut offsets = Vec::new();
    while bytes[at] == 0x0E {
        let length = record_length(bytes, at);
        let Ok(Record::SummaryOffset(offset)) = parse_record(0x0E, &bytes[at + 9..at + length]) else {
            panic!("not a summary offset")
        };
        offsets.push((offset.group_opcode, offset.group_start, offset.group_length));
        at += length;
    }
    assert_eq!(bytes[at], 0x02, "the footer after the summary offsets");
    assert_eq!(offsets, groups);
}

/// Bytes of the record at `offset`: opcode, length, content.
fn record_length(bytes: &[u8], offset: usize) -> usize {
    let length = u64::from_le_bytes(bytes[offset + 1..offset + 9].try_into().expect("8 bytes"));
    9 + length as usize
}

#[test]
fn a_file_of_many_chunks_reads_back_whole() {
    let messages = some_messages(5_000);
    for threads in [0, 1] {
        let bytes = write_file(&messages, 4_096, threads);
        let summary = Summary::read(&bytes).expect("summary").expect("summary section");
        assert!(summary.chunk_indexes.len() > 20, "{} chunks", summary.chunk_indexes.len());
        check(&bytes, &messages);
    }
}

#[test]
fn the_file_is_the_same_whichever_thread_compresses() {
    let messages = some_messages(3_000);
    assert_eq!(write_file(&messages, 2_000, 0), write_file(&messages, 2_000, 1));
}

#[test]
fn a_file_without_messages_is_whole() {
    for threads in [0, 1] {
        check(&write_file(&[], 1 << 20, threads), &[]);
    }
}

/// An output whose bytes outlive the file.
#[derive(Clone, Default)]
struct Shared(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

impl std::io::Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().expect("lock").extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_dropped_file_is_finished() {
    for threads in [0, 1] {
        let out = Shared::default();
        {
            let mut file = McapFile::new(out.clone(), "", "test", options(1 << 20, threads)).expect("header");
            let schema = file.add_schema("A", "jsonschema", b"{}").expect("schema");
            let channel = file.add_channel(schema, "/c0", "json").expect("channel");
            file.write_message(channel, 1, 5, 5, b"{}").expect("message");
        }
        let bytes = out.0.lock().expect("lock").clone();
        let stream = MessageStream::new(&bytes).expect("stream");
        assert_eq!(stream.count(), 1);
        let stats = Summary::read(&bytes).expect("summary").expect("summary").stats.expect("stats");
        assert_eq!(stats.message_count, 1);
        check_crcs(&bytes);
        check_summary_offsets(&bytes);
    }
}

#[test]
fn an_unknown_channel_or_schema_is_refused() {
    let mut file = McapFile::new(Vec::new(), "", "test", options(1 << 20, 0)).expect("header");
    assert!(file.write_message(0, 1, 0, 0, b"").is_err());
    assert!(file.write_message(1, 1, 0, 0, b"").is_err());
    assert!(matches!(file.add_channel(1, "/c0", "json"), Err(mcap::McapError::UnknownSchema(_, 1))));
    assert_eq!(file.add_channel(0, "/schemaless", "json").expect("no schema"), 1);
}

#[test]
fn a_finished_file_takes_nothing_more() {
    for threads in [0, 1] {
        let mut file = McapFile::new(Vec::new(), "", "test", options(1 << 20, threads)).expect("header");
        let schema = file.add_schema("A", "jsonschema", b"{}").expect("schema");
        let channel = file.add_channel(schema, "/c0", "json").expect("channel");
        file.write_message(channel, 1, 5, 5, b"{}").expect("message");
        assert_eq!(file.finish().expect("finish")[&channel], 1);
        assert!(file.write_message(channel, 2, 6, 6, b"{}").is_err());
        assert!(file.add_channel(schema, "/late", "json").is_err());
        assert_eq!(file.finish().expect("finished twice")[&channel], 1);
        let bytes = file.into_inner().expect("the output back");
        assert_eq!(MessageStream::new(&bytes).expect("stream").count(), 1);
        check_crcs(&bytes);
    }
}

/// A writer that fails once `left` bytes are written.
struct Full {
    left: usize,
}

impl std::io::Write for Full {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if buf.len() > self.left {
            return Err(std::io::Error::from_raw_os_error(28));
        }
        self.left -= buf.len();
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_failed_write_is_reported_and_the_file_refuses_more() {
    for threads in [0, 1] {
        let mut file =
            McapFile::new(Full { left: 2_000 }, "", "test", options(512, threads)).expect("header");
        let schema = file.add_schema("A", "jsonschema", b"{}").expect("schema");
        let channel = file.add_channel(schema, "/c0", "json").expect("channel");
        let failed =
            (0..10_000).find_map(|k| file.write_message(channel, k, u64::from(k), 0, &[7; 64]).err());
        // On a thread of its own the sink fails first; the next chunk handed to it, or the
        // finish, reports it.
        let error = failed.unwrap_or_else(|| file.finish().expect_err("the disk fills"));
        assert!(
            matches!(&error, mcap::McapError::Io(e) if e.raw_os_error() == Some(28)),
            "{threads}: {error}"
        );
        assert!(file.write_message(channel, 1, 1, 1, b"").is_err());
        assert!(file.finish().is_err());
    }
}

#[test]
fn a_failure_writing_the_summary_is_reported_by_finish() {
    // Room for the header, the schema, the channel and the one chunk, not for the summary.
    for threads in [0, 1] {
        let mut file =
            McapFile::new(Full { left: 400 }, "", "test", options(1 << 20, threads)).expect("header");
        let schema = file.add_schema("A", "jsonschema", b"{}").expect("schema");
        let channel = file.add_channel(schema, "/c0", "json").expect("channel");
        file.write_message(channel, 1, 5, 5, &[1; 40]).expect("message");
        let error = file.finish().expect_err("no room for the summary");
        assert!(
            matches!(&error, mcap::McapError::Io(e) if e.raw_os_error() == Some(28)),
            "{threads}: {error}"
        );
        assert!(file.finish().is_err(), "still not whole");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Any messages (sizes 0 to 3 000 bytes, any channel, times that never go backwards) at
    /// any chunk size read back whole.
    #[test]
    fn any_messages_read_back_whole(
        sizes in prop::collection::vec((1_u16..=3, 0_usize..3_000, 0_u64..1_000), 0..300),
        chunk_bytes in 64_usize..20_000,
        threaded in any::<bool>(),
    ) {
        let mut time = 0;
        let messages: Vec<Written> = sizes
            .iter()
            .enumerate()
            .map(|(k, &(channel, size, step))| {
                time += step;
                (channel, time, (0..size).map(|i| (i * 31 + k * 7) as u8).collect())
            })
            .collect();
        let messages = late_channel_late(messages);
        check(&write_file(&messages, chunk_bytes, u32::from(threaded)), &messages);
    }
}
