//! The MCAP file writer read back by the `mcap` crate's reader: every message in order and
//! intact, the summary's statistics and indexes pointing at what they describe, every CRC
//! the format has, a file finished on drop, a failed write refused from then on.

use haptic_logger::mcap_file::{ChunkOptions, McapFile};
use mcap::read::{footer, LinearReader, MessageStream, Options, Summary};
use mcap::records::{Metadata, Record};
use mcap::Attachment;
use proptest::prelude::*;
use std::collections::BTreeMap;

/// A message to write: channel (1-based), log time, data.
type Written = (u16, u64, Vec<u8>);

fn options(chunk_bytes: usize, threads: u32) -> ChunkOptions {
    ChunkOptions { chunk_bytes, level: 1, threads }
}

/// A file of two schemas, three channels, `messages`, with a metadata record and an
/// attachment written after the first half of them.
/// Chunks compressed on the calling thread (`threads` 0) or on a thread of their own.
fn write_file(messages: &[Written], chunk_bytes: usize, threads: u32) -> Vec<u8> {
    let mut file = McapFile::new(Vec::new(), "", "test", options(chunk_bytes, threads)).expect("header");
    let a = file.add_schema("A", "jsonschema", b"{\"type\":\"object\"}").expect("schema");
    let b = file.add_schema("B", "protobuf", &[1, 2, 3]).expect("schema");
    for (k, schema) in [a, b, a].into_iter().enumerate() {
        let id = file.add_channel(schema, &format!("/c{k}"), "json").expect("channel");
        assert_eq!(usize::from(id), k + 1);
    }
    let mut sequences = [0_u32; 4];
    for k in 0..=messages.len() {
        if k == messages.len() / 2 {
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
    (0..n)
        .map(|k| {
            let channel = 1 + (k % 3) as u16;
            let data = format!("{{\"k\":{k},\"x\":{}}}", (k as f64 * 0.37).sin()).into_bytes();
            (channel, 1_000 + k * 10, data)
        })
        .collect()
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
        let schema = m.channel.schema.as_ref().expect("schema");
        assert_eq!(schema.name, if *channel == 2 { "B" } else { "A" });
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
    if let (Some(first), Some(last)) = (messages.first(), messages.last()) {
        assert_eq!((stats.message_start_time, stats.message_end_time), (first.1, last.1));
    }
    for channel in 1..=3_u16 {
        let expected = messages.iter().filter(|(c, _, _)| *c == channel).count() as u64;
        assert_eq!(stats.channel_message_counts.get(&channel).copied().unwrap_or(0), expected);
    }
    let mut through_indexes = Vec::new();
    for index in &summary.chunk_indexes {
        let by_channel = summary.read_message_indexes(bytes, index).expect("message indexes");
        let mut entries: Vec<_> = by_channel.values().flatten().cloned().collect();
        entries.sort_by_key(|e| e.offset);
        for entry in entries {
            let message = summary.seek_message(bytes, index, &entry).expect("seek");
            assert_eq!(message.log_time, entry.log_time);
            assert!(index.message_start_time <= entry.log_time && entry.log_time <= index.message_end_time);
            through_indexes.push((message.channel.id, message.log_time, message.data.into_owned()));
        }
    }
    assert_eq!(through_indexes, messages, "the message indexes reach every message once, in order");
    let metadata = mcap::read::metadata(bytes, &summary.metadata_indexes[0]).expect("metadata");
    assert_eq!((metadata.name.as_str(), metadata.metadata["b"].as_str()), ("run", "0.5"));
    let attachment = mcap::read::attachment(bytes, &summary.attachment_indexes[0]).expect("attachment");
    assert_eq!((attachment.name.as_str(), &attachment.data[..]), ("config.toml", &b"b = 0.5\n"[..]));
    // The data section's CRC: every byte before the data end record.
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
    // The summary's CRC: the summary and the footer up to the CRC.
    let footer = footer(bytes).expect("footer");
    let crc_at = bytes.len() - mcap::MAGIC.len() - 4;
    assert_eq!(footer.summary_crc, crc32fast::hash(&bytes[footer.summary_start as usize..crc_at]));
    // The attachment's CRC was checked by the reader; the chunk CRCs by the stream above.
}

/// Bytes of the record at `offset`: opcode, length, content.
fn record_length(bytes: &[u8], offset: usize) -> usize {
    let length = u64::from_le_bytes(bytes[offset + 1..offset + 9].try_into().expect("8 bytes"));
    9 + length as usize
}

#[test]
fn a_file_of_many_chunks_reads_back_whole() {
    let messages = some_messages(5_000);
    for threads in [0, 1, 2] {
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
    }
}

#[test]
fn an_unknown_channel_is_refused() {
    let mut file = McapFile::new(Vec::new(), "", "test", options(1 << 20, 0)).expect("header");
    assert!(file.write_message(0, 1, 0, 0, b"").is_err());
    assert!(file.write_message(1, 1, 0, 0, b"").is_err());
}

#[test]
fn a_finished_file_takes_nothing_more() {
    let mut file = McapFile::new(Vec::new(), "", "test", options(1 << 20, 0)).expect("header");
    let schema = file.add_schema("A", "jsonschema", b"{}").expect("schema");
    let channel = file.add_channel(schema, "/c0", "json").expect("channel");
    file.write_message(channel, 1, 5, 5, b"{}").expect("message");
    assert_eq!(file.finish().expect("finish")[&channel], 1);
    assert!(file.write_message(channel, 2, 6, 6, b"{}").is_err());
    assert!(file.add_channel(schema, "/late", "json").is_err());
    assert_eq!(file.finish().expect("finished twice")[&channel], 1);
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
fn a_failed_write_is_reported_and_nothing_more_written() {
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
        check(&write_file(&messages, chunk_bytes, u32::from(threaded)), &messages);
    }
}
