//! Opening a recording: checks, inspection, the energy audit, CSV export.
//!
//! A file is checked whole when it is opened (magic, summary, every chunk's CRC, every
//! message decoded: JSON, or protobuf through its schema's descriptors, into the same JSON
//! value), so a truncated, corrupt or foreign file is refused with one line instead
//! of failing half-way through a command.
//!
//! The messages are then decoded again as they are read ([`Recording::messages`],
//! [`Recording::topic`]: iterators, a topic's messages picked before they are decoded): the
//! memory a recording takes is its file's size, not that of every message as a JSON value
//! (a 600-s recording, 67 MB and 1.9 million messages, took 4.6 GB held as values).

use crate::channels;
use crate::flat::{flatten, to_csv};
use crate::messages::HandleMessage;
use crate::protobuf_read::ProtobufDecoder;
use mcap::read::{MessageStream, Options, Summary};
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why a recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be read at all.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// A file or folder could not be written.
    #[error("cannot {action} {path}: {source}")]
    Write {
        /// What was tried: `create the folder`, `write`.
        action: &'static str,
        /// The file or folder.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// It does not start like an MCAP file.
    #[error("{path} is not an MCAP file")]
    NotMcap {
        /// The file.
        path: String,
    },
    /// It starts like one but is damaged.
    #[error("{path} is truncated or corrupt: {detail}")]
    Corrupt {
        /// The file.
        path: String,
        /// What is wrong.
        detail: String,
    },
}

/// One message, decoded.
#[derive(Clone, Debug, PartialEq)]
pub struct Decoded {
    /// Topic.
    pub topic: String,
    /// Log time, ns since the Unix epoch.
    pub log_time_ns: u64,
    /// The payload as JSON (a protobuf message decoded to the value its JSON encoding holds).
    pub value: Value,
}

/// A checked recording in memory: its bytes, its messages decoded as they are read.
pub struct Recording {
    path: String,
    bytes: Vec<u8>,
    summary: Summary,
    /// Each channel's decoder, by channel id (every message of the file decoded once at open).
    decoders: BTreeMap<u16, MessageDecoder>,
    /// Messages in the file.
    message_count: u64,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    attachments: Vec<AttachmentInfo>,
    attachment_data: BTreeMap<String, Vec<u8>>,
}

/// A channel as `inspect` reports it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ChannelInfo {
    /// Topic.
    pub topic: String,
    /// Schema name.
    pub schema: String,
    /// Schema encoding.
    pub schema_encoding: String,
    /// Message encoding.
    pub message_encoding: String,
    /// Messages on the channel.
    pub messages: u64,
}

/// An attachment as `inspect` reports it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct AttachmentInfo {
    /// File name.
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Size, bytes.
    pub bytes: usize,
}

/// The device energy recomputed from `/handle`, against what the run reported.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnergyAudit {
    /// The topic the audit recomputed the device energy from: `/handle`, or `/axes/joints`
    /// in a multi-axis recording (`Σ` over the joints).
    pub from_topic: &'static str,
    /// `min Σ f·Δθ` recomputed from the recorded angles and torques, J.
    pub device_energy_min_j: f64,
    /// `Σ f·Δθ` at the end, recomputed, J.
    pub device_energy_final_j: f64,
    /// What the run reported (metadata `summary`), if it did.
    pub reported_min_j: Option<f64>,
    /// What the run reported, if it did.
    pub reported_final_j: Option<f64>,
    /// Whether both agree to 1e-12 J.
    pub matches: bool,
}

/// Everything `haptic inspect` reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Inspection {
    /// The file.
    pub path: String,
    /// Channels in id order.
    pub channels: Vec<ChannelInfo>,
    /// All messages.
    pub message_count: u64,
    /// First log time, ns since the epoch.
    pub start_ns: u64,
    /// Last log time, ns since the epoch.
    pub end_ns: u64,
    /// `end − start`, s.
    pub duration_s: f64,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Attachments.
    pub attachments: Vec<AttachmentInfo>,
    /// The energy audit.
    pub energy_audit: EnergyAudit,
}

impl Recording {
    /// Reads and checks a recording.
    ///
    /// # Errors
    /// [`ReadError`] naming the file and what is wrong.
    pub fn open(path: &Path) -> Result<Self, ReadError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| ReadError::Io { path: shown.clone(), source })?;
        Self::from_vec(&shown, bytes)
    }

    /// Checks a recording held in memory; `path` is only for messages.
    ///
    /// # Errors
    /// [`ReadError`] naming the file and what is wrong.
    pub fn from_bytes(path: &str, bytes: &[u8]) -> Result<Self, ReadError> {
        Self::from_vec(path, bytes.to_vec())
    }

    /// [`from_bytes`](Self::from_bytes), keeping `bytes`.
    fn from_vec(path: &str, bytes: Vec<u8>) -> Result<Self, ReadError> {
        let parts = Self::check(path, &bytes)?;
        let (summary, decoders, message_count, metadata, attachments, attachment_data) = parts;
        Ok(Self {
            path: path.into(),
            bytes,
            summary,
            decoders,
            message_count,
            metadata,
            attachments,
            attachment_data,
        })
    }

    /// Checks `bytes` whole: their summary, each channel's decoder, the messages counted.
    #[allow(clippy::type_complexity)]
    fn check(
        path: &str,
        bytes: &[u8],
    ) -> Result<
        (
            Summary,
            BTreeMap<u16, MessageDecoder>,
            u64,
            BTreeMap<String, BTreeMap<String, String>>,
            Vec<AttachmentInfo>,
            BTreeMap<String, Vec<u8>>,
        ),
        ReadError,
    > {
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(ReadError::NotMcap { path: path.into() });
        }
        let corrupt = |detail: String| ReadError::Corrupt { path: path.into(), detail };
        if bytes.len() < 2 * mcap::MAGIC.len() || !bytes.ends_with(mcap::MAGIC) {
            let detail = "it ends before its footer (was the writer killed? `mcap recover` salvages the chunks written)";
            return Err(corrupt(detail.into()));
        }
        let summary = Summary::read(bytes).map_err(|e| corrupt(e.to_string()))?.ok_or_else(|| {
            corrupt(
                "no summary section (its writer wrote none; `mcap recover` rewrites the file with one)"
                    .into(),
            )
        })?;
        check_chunks(bytes).map_err(corrupt)?;
        let mut message_count = 0_u64;
        let stream = MessageStream::new_with_options(bytes, Options::ValidateChunkCrcs.into())
            .map_err(|e| corrupt(e.to_string()))?;
        let mut decoders = BTreeMap::new();
        for message in stream {
            let message = message.map_err(|e| corrupt(e.to_string()))?;
            let channel = &message.channel;
            let decoder = match decoders.entry(channel.id) {
                std::collections::btree_map::Entry::Occupied(entry) => entry.into_mut(),
                std::collections::btree_map::Entry::Vacant(entry) => entry.insert(
                    MessageDecoder::new(channel).map_err(|e| corrupt(format!("{}: {e}", channel.topic)))?,
                ),
            };
            decoder.check(&message.data).map_err(|e| {
                corrupt(format!(
                    "message {} on {} is not {}: {e}",
                    message.sequence,
                    channel.topic,
                    decoder.what()
                ))
            })?;
            message_count += 1;
        }
        let mut metadata = BTreeMap::new();
        for index in &summary.metadata_indexes {
            let record = mcap::read::metadata(bytes, index).map_err(|e| corrupt(e.to_string()))?;
            metadata.insert(record.name, record.metadata);
        }
        let mut attachments = Vec::new();
        let mut attachment_data = BTreeMap::new();
        for index in &summary.attachment_indexes {
            let attachment = mcap::read::attachment(bytes, index).map_err(|e| corrupt(e.to_string()))?;
            attachments.push(AttachmentInfo {
                name: attachment.name.clone(),
                media_type: attachment.media_type,
                bytes: attachment.data.len(),
            });
            attachment_data.insert(attachment.name, attachment.data.into_owned());
        }
        Ok((summary, decoders, message_count, metadata, attachments, attachment_data))
    }

    /// Every message, in file order, decoded as it is read.
    pub fn messages(&self) -> impl Iterator<Item = Decoded> + '_ {
        self.decoded(|_| true)
    }

    /// The messages of one topic, in file order, decoded as they are read (the others
    /// skipped undecoded).
    pub fn topic<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = Decoded> + 'a {
        self.decoded(move |t| t == topic)
    }

    /// Every message's log time, in file order (nothing decoded).
    pub fn log_times_ns(&self) -> impl Iterator<Item = u64> + '_ {
        MessageStream::new(&self.bytes).into_iter().flatten().map_while(Result::ok).map(|m| m.log_time)
    }

    /// Whether the recording holds a message on `topic` (from its summary's statistics, or,
    /// without them, its first message).
    #[must_use]
    pub fn has_messages(&self, topic: &str) -> bool {
        match &self.summary.stats {
            Some(stats) => self.summary.channels.iter().any(|(id, channel)| {
                channel.topic == topic && stats.channel_message_counts.get(id).is_some_and(|&n| n > 0)
            }),
            None => self.decoded(|t| t == topic).next().is_some(),
        }
    }

    /// The messages whose topic `wanted` takes, decoded. The file was checked whole when it
    /// was opened, so every message decodes here; one that did not would end the iteration.
    fn decoded<'a>(&'a self, wanted: impl Fn(&str) -> bool + 'a) -> impl Iterator<Item = Decoded> + 'a {
        MessageStream::new(&self.bytes)
            .into_iter()
            .flatten()
            .map_while(Result::ok)
            .filter(move |message| wanted(&message.channel.topic))
            .map_while(move |message| {
                let value = self.decoders.get(&message.channel.id)?.decode(&message.data).ok()?;
                Some(Decoded { topic: message.channel.topic.clone(), log_time_ns: message.log_time, value })
            })
    }

    /// Metadata records by name.
    #[must_use]
    pub fn metadata(&self) -> &BTreeMap<String, BTreeMap<String, String>> {
        &self.metadata
    }

    /// The contents of the attachment named `name`, if there is one.
    #[must_use]
    pub fn attachment(&self, name: &str) -> Option<&[u8]> {
        self.attachment_data.get(name).map(Vec::as_slice)
    }

    /// The channels, in id order.
    #[must_use]
    pub fn channels(&self) -> Vec<ChannelInfo> {
        let counts =
            self.summary.stats.as_ref().map(|s| s.channel_message_counts.clone()).unwrap_or_default();
        let mut ids: Vec<_> = self.summary.channels.keys().copied().collect();
        ids.sort_unstable();
        ids.into_iter()
            .map(|id| {
                let channel = &self.summary.channels[&id];
                let (schema, schema_encoding) = channel
                    .schema
                    .as_ref()
                    .map_or((String::new(), String::new()), |s| (s.name.clone(), s.encoding.clone()));
                ChannelInfo {
                    topic: channel.topic.clone(),
                    schema,
                    schema_encoding,
                    message_encoding: channel.message_encoding.clone(),
                    messages: counts.get(&id).copied().unwrap_or(0),
                }
            })
            .collect()
    }

    /// Recomputes the device energy from `/handle` (from `/axes/joints`, joint by joint, in a
    /// multi-axis recording) and compares it with the run's report.
    #[must_use]
    pub fn energy_audit(&self) -> EnergyAudit {
        let mut device = 0.0_f64;
        let mut minimum = 0.0_f64;
        let multi_axis = self.topic(crate::axes::JOINTS.topic).next().is_some();
        let from_topic = if multi_axis { crate::axes::JOINTS.topic } else { channels::HANDLE.topic };
        // each step's angles and the torques then commanded, joint by joint
        let steps = self.topic(from_topic).filter_map(|message| {
            if multi_axis {
                let numbers = |key: &str| -> Option<Vec<f64>> {
                    message.value.get(key)?.as_array()?.iter().map(serde_json::Value::as_f64).collect()
                };
                Some((numbers("angle_rad")?, numbers("torque_nm")?))
            } else {
                let handle = serde_json::from_value::<HandleMessage>(message.value).ok()?;
                Some((vec![handle.angle_rad], vec![handle.torque_nm]))
            }
        });
        let mut previous: Option<(Vec<f64>, Vec<f64>)> = None;
        for (angles, torques) in steps {
            if let Some((p_angles, p_torques)) = &previous {
                for ((q, p), tau) in angles.iter().zip(p_angles).zip(p_torques) {
                    device += -tau * (q - p);
                }
                minimum = minimum.min(device);
            }
            previous = Some((angles, torques));
        }
        let reported = |key: &str| {
            self.metadata.get("summary").and_then(|m| m.get(key)).and_then(|v| v.parse::<f64>().ok())
        };
        let (reported_min_j, reported_final_j) =
            (reported("device_energy_min_j"), reported("device_energy_final_j"));
        let close = |a: f64, b: Option<f64>| b.is_some_and(|b| (a - b).abs() <= 1e-12);
        EnergyAudit {
            from_topic,
            device_energy_min_j: minimum,
            device_energy_final_j: device,
            reported_min_j,
            reported_final_j,
            matches: close(minimum, reported_min_j) && close(device, reported_final_j),
        }
    }

    /// Everything `haptic inspect` reports.
    #[must_use]
    pub fn inspect(&self) -> Inspection {
        let stats = self.summary.stats.as_ref();
        let (start_ns, end_ns) = stats.map_or((0, 0), |s| (s.message_start_time, s.message_end_time));
        Inspection {
            path: self.path.clone(),
            channels: self.channels(),
            message_count: stats.map_or(self.message_count, |s| s.message_count),
            start_ns,
            end_ns,
            duration_s: end_ns.saturating_sub(start_ns) as f64 * 1e-9,
            metadata: self.metadata.clone(),
            attachments: self.attachments.clone(),
            energy_audit: self.energy_audit(),
        }
    }

    /// Writes one CSV per channel into `dir` (created if needed), columns flattened from the
    /// JSON (`timestamp.sec`, `entities.0.cubes.0.size.x`, ...), `log_time_ns` first.
    ///
    /// # Errors
    /// An I/O error, with the file it concerns.
    pub fn export_csv(&self, dir: &Path) -> Result<Vec<PathBuf>, ReadError> {
        let io = |action: &'static str, path: &Path| {
            let shown = path.display().to_string();
            move |source| ReadError::Write { action, path: shown, source }
        };
        std::fs::create_dir_all(dir).map_err(io("create the folder", dir))?;
        let mut written = Vec::new();
        for channel in self.channels() {
            let rows: Vec<Vec<(String, String)>> = self
                .topic(&channel.topic)
                .map(|m| {
                    let mut cells = vec![("log_time_ns".to_owned(), m.log_time_ns.to_string())];
                    cells.extend(flatten(&m.value));
                    cells
                })
                .collect();
            let text = to_csv(&rows, &["log_time_ns"]);
            let name = channel.topic.trim_start_matches('/').replace('/', "_");
            let path = dir.join(format!("{}.csv", if name.is_empty() { "root" } else { &name }));
            std::fs::write(&path, text).map_err(io("write", &path))?;
            written.push(path);
        }
        Ok(written)
    }
}

/// How the messages of one channel are decoded, by its message encoding.
enum MessageDecoder {
    Json,
    Protobuf(ProtobufDecoder),
}

impl MessageDecoder {
    fn new(channel: &mcap::Channel) -> Result<Self, String> {
        match channel.message_encoding.as_str() {
            "json" => Ok(Self::Json),
            "protobuf" => {
                let schema = channel.schema.as_ref().ok_or("a protobuf channel without a schema")?;
                if schema.encoding != "protobuf" {
                    return Err(format!("a protobuf channel with a {:?} schema", schema.encoding));
                }
                ProtobufDecoder::new(&schema.name, &schema.data)
                    .map(Self::Protobuf)
                    .map_err(|e| format!("schema {}: {e}", schema.name))
            }
            other => Err(format!("message encoding {other:?} is not json or protobuf")),
        }
    }

    fn decode(&self, data: &[u8]) -> Result<Value, String> {
        match self {
            Self::Json => serde_json::from_slice(data).map_err(|e| e.to_string()),
            Self::Protobuf(decoder) => decoder.decode(data),
        }
    }

    /// Whether `data` decodes (a JSON message parsed without building its value).
    fn check(&self, data: &[u8]) -> Result<(), String> {
        match self {
            Self::Json => {
                serde_json::from_slice::<serde::de::IgnoredAny>(data).map(drop).map_err(|e| e.to_string())
            }
            Self::Protobuf(decoder) => decoder.decode(data).map(drop),
        }
    }

    fn what(&self) -> &'static str {
        match self {
            Self::Json => "JSON",
            Self::Protobuf(_) => "protobuf of its schema",
        }
    }
}

/// The largest chunk a recording may hold, uncompressed, bytes (the writer closes chunks at
/// 1 MiB).
const MAX_CHUNK_BYTES: u64 = 256 << 20;

/// Checks every chunk of the data section before the message stream parses it: its declared
/// size is bounded, it decompresses to exactly that size, and the result has its CRC. mcap's
/// reader reserves room for the record lengths it finds inside a chunk before it can know
/// they are garbage (a flipped byte in a compressed chunk made it abort on "capacity
/// overflow"); after this check the lengths are the ones written.
fn check_chunks(bytes: &[u8]) -> Result<(), String> {
    let records = mcap::read::LinearReader::new(bytes).map_err(|e| e.to_string())?;
    for (k, record) in records.enumerate() {
        let mcap::records::Record::Chunk { header, data } = record.map_err(|e| e.to_string())? else {
            continue;
        };
        let size = header.uncompressed_size;
        if size > MAX_CHUNK_BYTES {
            return Err(format!("chunk {k} claims {size} bytes uncompressed (at most {MAX_CHUNK_BYTES})"));
        }
        let plain = match header.compression.as_str() {
            "" => std::borrow::Cow::Borrowed(&data[..]),
            "zstd" => std::borrow::Cow::Owned(
                zstd::bulk::decompress(&data, size as usize)
                    .map_err(|e| format!("chunk {k} does not decompress: {e}"))?,
            ),
            other => return Err(format!("chunk {k}: compression {other:?} is not one a recording uses")),
        };
        if plain.len() as u64 != size {
            return Err(format!("chunk {k} holds {} bytes, its header says {size}", plain.len()));
        }
        if header.uncompressed_crc != 0 && crc32fast::hash(&plain) != header.uncompressed_crc {
            return Err(format!("chunk {k} fails its CRC"));
        }
    }
    Ok(())
}
