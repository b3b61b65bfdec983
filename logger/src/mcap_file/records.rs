//! The MCAP specification's record opcodes and its field encodings (little-endian integers,
//! strings and byte arrays prefixed by their length, maps by their byte length).

use std::collections::BTreeMap;

/// Record opcodes.
pub(super) mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const ATTACHMENT: u8 = 0x09;
    pub const ATTACHMENT_INDEX: u8 = 0x0A;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// Bytes of a message record before its data: opcode, length, channel id, sequence, log and
/// publish times.
pub(super) const MESSAGE_HEADER_BYTES: usize = 1 + 8 + 2 + 4 + 8 + 8;

/// A message record's bytes before its `data_len` bytes of data.
pub(super) fn message_header(
    channel: u16,
    sequence: u32,
    log_time: u64,
    publish_time: u64,
    data_len: usize,
) -> [u8; MESSAGE_HEADER_BYTES] {
    let length = (MESSAGE_HEADER_BYTES - 9 + data_len) as u64;
    let mut header = [0_u8; MESSAGE_HEADER_BYTES];
    header[0] = op::MESSAGE;
    header[1..9].copy_from_slice(&length.to_le_bytes());
    header[9..11].copy_from_slice(&channel.to_le_bytes());
    header[11..15].copy_from_slice(&sequence.to_le_bytes());
    header[15..23].copy_from_slice(&log_time.to_le_bytes());
    header[23..31].copy_from_slice(&publish_time.to_le_bytes());
    header
}

/// Appends a record: `opcode`, its content's length, the content `body` appends.
pub(super) fn frame(buffer: &mut Vec<u8>, opcode: u8, body: impl FnOnce(&mut Vec<u8>)) {
    buffer.push(opcode);
    let length_at = buffer.len();
    buffer.extend_from_slice(&[0; 8]);
    body(buffer);
    let length = (buffer.len() - length_at - 8) as u64;
    buffer[length_at..length_at + 8].copy_from_slice(&length.to_le_bytes());
}

/// Appends little-endian integers.
pub(super) trait Le {
    /// Appends `value`'s little-endian bytes.
    fn put(&mut self, value: impl LeBytes);
}

impl Le for Vec<u8> {
    fn put(&mut self, value: impl LeBytes) {
        value.append_to(self);
    }
}

/// An integer of the format.
pub(super) trait LeBytes {
    /// Appends the little-endian bytes.
    fn append_to(self, buffer: &mut Vec<u8>);
}

macro_rules! le_bytes {
    ($($t:ty),*) => {$(
        impl LeBytes for $t {
            fn append_to(self, buffer: &mut Vec<u8>) {
                buffer.extend_from_slice(&self.to_le_bytes());
            }
        }
    )*};
}
le_bytes!(u8, u16, u32, u64);

/// An MCAP string: its byte length (u32) and its UTF-8 bytes.
pub(super) fn string(buffer: &mut Vec<u8>, text: &str) {
    bytes32(buffer, text.as_bytes());
}

/// Bytes prefixed by their length as a u32.
pub(super) fn bytes32(buffer: &mut Vec<u8>, bytes: &[u8]) {
    buffer.put(bytes.len() as u32);
    buffer.extend_from_slice(bytes);
}

/// An MCAP map of strings: its byte length (u32), then each key and value.
pub(super) fn string_map(buffer: &mut Vec<u8>, map: &BTreeMap<String, String>) {
    let length_at = buffer.len();
    buffer.put(0_u32);
    for (key, value) in map {
        string(buffer, key);
        string(buffer, value);
    }
    let length = (buffer.len() - length_at - 4) as u32;
    buffer[length_at..length_at + 4].copy_from_slice(&length.to_le_bytes());
}

/// `range` widened to hold `time`.
pub(super) fn widen(range: Option<(u64, u64)>, time: u64) -> (u64, u64) {
    range.map_or((time, time), |(start, end)| (start.min(time), end.max(time)))
}
