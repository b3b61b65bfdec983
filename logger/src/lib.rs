//! MCAP recordings of haptic runs, readable by Foxglove and any MCAP reader.
//!
//! * [`writer::McapSink`]: a telemetry sink that records on its own thread;
//! * [`axes`]: the recordings of the multi-axis runs (`/axes/joints`, `/axes/task`, `/energy`);
//! * [`channels`]: the channels (`/handle`, `/ve`, `/wave`, `/energy`, `/events`, `/tf`,
//!   `/scene`) and their schemas, derived from [`messages`] by [`schema`];
//! * [`protobuf`]: the protobuf encoding (`--encoding protobuf`) and its descriptors;
//!   [`protobuf_read`]: any protobuf message decoded through its descriptors into the value
//!   its JSON encoding holds;
//! * [`mcap_file`]: the MCAP file itself, each chunk compressed once, whole;
//! * [`read`]: opening, checking and auditing a recording (either encoding), and exporting it
//!   to CSV;
//! * [`replay`]: a recording fed back to any telemetry sink, so a recorded run is judged as a
//!   live one is.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod axes;
pub mod channels;
mod encoder;
pub mod events;
pub mod flat;
pub mod json;
pub mod mcap_file;
pub mod messages;
mod options;
pub mod output;
pub mod protobuf;
pub mod protobuf_read;
pub mod read;
pub mod replay;
pub mod scene;
pub mod schema;
pub mod writer;
