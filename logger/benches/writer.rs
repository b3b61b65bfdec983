//! Raw writer throughput: `/handle`-kind JSON messages (six numbers and a timestamp) into a
//! zstd-chunked, indexed MCAP file, encoded on one thread (compressed on a thread of its own
//! by default). Target: at least 1 000 000 messages/s.
//!
//! Also the options the defaults were chosen from: zstd level, chunk size, compression
//! threads; and the MCAP writers alone, 60-byte messages made beforehand, nothing encoded: the
//! `mcap` crate's (`mcap_crate`, uncompressed and zstd level 1), which the recordings used
//! until its ceiling stood below issue 26's target, and the recording's own
//! [`McapFile`] (`mcap_file`, zstd level 1, each chunk compressed whole, on the writer thread
//! and on a thread of its own).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use haptic_logger::mcap_file::{ChunkOptions, McapFile};
use haptic_logger::messages::HandleMessage;
use haptic_logger::writer::{ChannelWriter, RecordingOptions, HANDLE};
use std::io::Cursor;

const MESSAGES: u64 = 300_000;

fn write_handles(options: &RecordingOptions) -> usize {
    let mut out = ChannelWriter::new(
        Cursor::new(Vec::with_capacity(16 << 20)),
        1_700_000_000_000_000_000,
        options,
        |_| Ok(()),
    )
    .expect("header");
    for k in 0..MESSAGES {
        let t = k * 1_000_000;
        let x = 1.57 + 1e-3 * (k as f64 * 0.01).sin();
        let message = HandleMessage {
            timestamp: out.stamp(t),
            angle_rad: x,
            velocity_rad_s: 0.157 * (k % 3) as f64,
            torque_nm: -0.4712 + 1e-4 * k as f64,
            saturated: false,
            true_angle_rad: x + 3.1e-5,
            true_velocity_rad_s: 0.01 * (k as f64 * 0.02).cos(),
            hand_torque_nm: 0.5,
        };
        out.write(HANDLE, t, &message).expect("write");
    }
    out.finish().expect("finish");
    black_box(out.mcap().finish().is_ok());
    0
}

fn writer(c: &mut Criterion) {
    let mut group = c.benchmark_group("mcap_writer");
    group.throughput(Throughput::Elements(MESSAGES));
    group.sample_size(10);
    group.bench_function("default", |b| b.iter(|| write_handles(&RecordingOptions::default())));
    for level in [1, 3] {
        let options = RecordingOptions { compression_level: level, ..RecordingOptions::default() };
        group.bench_with_input(BenchmarkId::new("zstd_level", level), &options, |b, o| {
            b.iter(|| write_handles(o))
        });
    }
    for chunk in [256 << 10, 4 << 20] {
        let options = RecordingOptions { chunk_size: chunk, ..RecordingOptions::default() };
        group.bench_with_input(BenchmarkId::new("chunk_bytes", chunk), &options, |b, o| {
            b.iter(|| write_handles(o))
        });
    }
    for (threads, chunk) in [(0, 1 << 20), (0, 8 << 20), (1, 8 << 20)] {
        let options = RecordingOptions {
            compression_threads: threads,
            chunk_size: chunk,
            ..RecordingOptions::default()
        };
        let name = format!("compression_threads_{threads}_chunk");
        group.bench_with_input(BenchmarkId::new(name, chunk), &options, |b, o| b.iter(|| write_handles(o)));
    }
    group.finish();
}

/// `MESSAGES` messages of 60 bytes (made beforehand) through `mcap::Writer` alone, 1-MiB
/// chunks compressed with `compression`.
fn mcap_alone(compression: Option<mcap::Compression>) -> usize {
    let payloads = payloads();
    let mut writer = mcap::WriteOptions::new()
        .compression(compression)
        .compression_level(1)
        .chunk_size(Some(1 << 20))
        .create(Cursor::new(Vec::with_capacity(64 << 20)))
        .expect("header");
    let schema = writer.add_schema("haptic.Handle", "jsonschema", b"{}").expect("schema");
    let channel =
        writer.add_channel(schema, "/handle", "json", &std::collections::BTreeMap::new()).expect("channel");
    for k in 0..MESSAGES {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: k as u32,
            log_time: k,
            publish_time: k,
        };
        writer.write_to_known_channel(&header, &payloads[(k as usize * 31) % payloads.len()]).expect("write");
    }
    writer.finish().expect("finish");
    black_box(writer.into_inner().into_inner().len())
}

/// 1 024 payloads of 60 digits.
fn payloads() -> Vec<Vec<u8>> {
    (0..1024_usize)
        .map(|k| (0..60).map(|i| b'0' + ((k * 7 + i * 13 + k * k % 17) % 10) as u8).collect())
        .collect()
}

/// The same messages through the recording's own [`McapFile`], compressed on `threads`.
fn mcap_file_alone(threads: u32) -> usize {
    let payloads = payloads();
    let options = ChunkOptions { chunk_bytes: 1 << 20, level: 1, own_thread: threads > 0 };
    let mut file = McapFile::new(Vec::with_capacity(64 << 20), "", "bench", options).expect("header");
    let schema = file.add_schema("haptic.Handle", "jsonschema", b"{}").expect("schema");
    let channel = file.add_channel(schema, "/handle", "json").expect("channel");
    for k in 0..MESSAGES {
        file.write_message(channel, k as u32, k, k, &payloads[(k as usize * 31) % payloads.len()])
            .expect("write");
    }
    file.finish().expect("finish");
    black_box(file.into_inner().map_or(0, |bytes| bytes.len()))
}

fn mcap_crate(c: &mut Criterion) {
    let mut group = c.benchmark_group("mcap_crate");
    group.throughput(Throughput::Elements(MESSAGES));
    group.sample_size(10);
    group.bench_function("uncompressed", |b| b.iter(|| mcap_alone(None)));
    group.bench_function("zstd_1", |b| b.iter(|| mcap_alone(Some(mcap::Compression::Zstd))));
    group.finish();
    let mut group = c.benchmark_group("mcap_file");
    group.throughput(Throughput::Elements(MESSAGES));
    group.sample_size(10);
    group.bench_function("zstd_1_on_the_writer_thread", |b| b.iter(|| mcap_file_alone(0)));
    group.bench_function("zstd_1_on_a_thread_of_its_own", |b| b.iter(|| mcap_file_alone(1)));
    group.finish();
}

criterion_group!(benches, writer, mcap_crate);
criterion_main!(benches);
