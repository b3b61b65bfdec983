//! A real-time run streamed live to Foxglove: a [`LiveOutput`] serves the recording's
//! channels (same topics, same schemas, same messages) over the Foxglove WebSocket protocol
//! with Foxglove's own SDK, so the shipped layout works on the live connection unchanged.
//!
//! It is an [`Output`] of the logger's writer thread: `RecordSink::<LiveOutput>::spawn` puts it
//! beside the recorder, fed by its own bounded queue that drops (and counts) when full, so the
//! haptic loop never waits for it. The per-step channels are decimated for the view
//! ([`RecordingOptions::step_decimation`](haptic_logger::writer::RecordingOptions)); `/ve`,
//! `/events`, `/tf`, `/scene` go out as they come. Each client has its own bounded queue in
//! the SDK, which drops the oldest messages of a client that does not keep up: clients may
//! connect, lag and leave without touching the run. A `/stop` service ends the run like Ctrl-C.
//!
//! The server binds `127.0.0.1:8765` unless told another address.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use foxglove::websocket::service::{Request, Service, ServiceSchema};
use foxglove::websocket::{
    AnyClient, GetParametersResponder, Parameter, ParameterHandler, ParameterValue, SetParametersResponder,
};
use foxglove::{Context, FoxgloveError, PartialMetadata, RawChannel, Schema, WebSocketServerHandle};
use haptic_driver::tuning::TuningSource;
use haptic_logger::channels;
use haptic_logger::json::JsonMessage;
use haptic_logger::messages::Time;
use haptic_logger::writer::{LogError, Output};
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// The default address of the live view.
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:8765";

/// Why the live view could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The address is taken, or cannot be bound.
    #[error("cannot serve the live view on {address}: {reason}")]
    Bind {
        /// The address.
        address: SocketAddr,
        /// Why, in words.
        reason: String,
    },
    /// The SDK refused a channel or the service.
    #[error("the live view could not be set up: {0}")]
    Setup(String),
}

/// The environment's parameters as Foxglove parameters: a client gets and sets them; a set
/// one is queued for the VE, which applies it at an update (see [`haptic_driver::tuning`]).
#[derive(Debug, Default)]
pub struct LiveParameters {
    /// The values as last set (or at the start).
    values: Mutex<BTreeMap<String, f64>>,
    /// Sets not yet taken by the VE.
    requests: Mutex<Vec<(String, f64)>>,
}

impl LiveParameters {
    /// The parameters `values` (name and value at the start).
    #[must_use]
    pub fn new(values: impl IntoIterator<Item = (String, f64)>) -> Self {
        Self { values: Mutex::new(values.into_iter().collect()), requests: Mutex::default() }
    }

    fn current(&self, names: &[String]) -> Vec<Parameter> {
        let values = self.values.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        values
            .iter()
            .filter(|(name, _)| names.is_empty() || names.contains(name))
            .map(|(name, &value)| Parameter::float64(name.clone(), value))
            .collect()
    }

    /// Takes a set from a client: a known parameter with a finite, non-negative number.
    fn set(&self, parameter: &Parameter) {
        let value = match parameter.value {
            Some(ParameterValue::Float64(x)) => x,
            Some(ParameterValue::Integer(i)) => i as f64,
            _ => return,
        };
        let mut values = self.values.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(current) = values.get_mut(&parameter.name) {
            if value.is_finite() && value >= 0.0 {
                *current = value;
                let mut requests = self.requests.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                requests.push((parameter.name.clone(), value));
            }
        }
    }
}

impl TuningSource for LiveParameters {
    /// Never waits: if a client is setting a parameter right now, its request is taken at the
    /// next update.
    fn poll(&self, request: &mut dyn FnMut(&str, f64)) {
        if let Ok(mut requests) = self.requests.try_lock() {
            for (name, value) in requests.drain(..) {
                request(&name, value);
            }
        }
    }
}

/// Serves [`LiveParameters`] to the SDK.
struct Handler(Arc<LiveParameters>);

impl ParameterHandler for Handler {
    fn get(&self, _: AnyClient, names: Vec<String>, _: Option<String>, responder: GetParametersResponder) {
        responder.respond(self.0.current(&names));
    }

    fn set(
        &self,
        _: AnyClient,
        parameters: Vec<Parameter>,
        _: Option<String>,
        responder: SetParametersResponder,
    ) {
        for parameter in &parameters {
            self.0.set(parameter);
        }
        let names: Vec<String> = parameters.into_iter().map(|p| p.name).collect();
        responder.respond(self.0.current(&names));
    }
}

/// The recording's channels served live; see the crate's documentation.
pub struct LiveOutput {
    /// Kept alive: the server and the channels hold only weak references to it.
    _context: Arc<Context>,
    channels: Vec<Arc<RawChannel>>,
    server: Option<WebSocketServerHandle>,
    start_epoch_ns: u64,
    buffer: Vec<u8>,
    counts: Vec<u64>,
    left_out: u64,
    address: SocketAddr,
}

impl core::fmt::Debug for LiveOutput {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LiveOutput").field("address", &self.address).finish_non_exhaustive()
    }
}

impl LiveOutput {
    /// Serves the recording's channels on `address`, log times counted from `start_epoch_ns`;
    /// a client calling the `/stop` service sets `stop`; `parameters` are the environment's.
    ///
    /// # Errors
    /// [`LiveError::Bind`] if the address is in use or cannot be bound.
    pub fn serve(
        address: SocketAddr,
        start_epoch_ns: u64,
        stop: Arc<AtomicBool>,
        parameters: Arc<LiveParameters>,
    ) -> Result<Self, LiveError> {
        let context = Context::new();
        let channels = channels::ALL
            .iter()
            .map(|spec| {
                context
                    .channel_builder(spec.topic)
                    .message_encoding("json")
                    .schema(Schema::new(spec.schema_name, "jsonschema", (spec.schema)()))
                    .build_raw()
                    .map_err(|e| LiveError::Setup(e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let empty = || Schema::new("haptic.Empty", "jsonschema", br#"{"type":"object"}"#.as_slice());
        let stop_schema =
            ServiceSchema::new("haptic.Stop").with_request("json", empty()).with_response("json", empty());
        let stop_service = Service::builder("/stop", stop_schema).handler_fn(
            move |_request: Request| -> Result<Vec<u8>, String> {
                stop.store(true, Ordering::Relaxed);
                Ok(br#"{"stopping":true}"#.to_vec())
            },
        );
        let host = match address.ip() {
            std::net::IpAddr::V4(ip) => ip.to_string(),
            std::net::IpAddr::V6(ip) => format!("[{ip}]"),
        };
        let server = context
            .websocket_server()
            .name("haptic")
            .bind(host, address.port())
            .supported_encodings(["json"])
            .services([stop_service])
            .parameter_handler(Arc::new(Handler(parameters)))
            .start_blocking()
            .map_err(|e| match e {
                FoxgloveError::Bind(io) => LiveError::Bind { address, reason: io.to_string() },
                other => LiveError::Setup(other.to_string()),
            })?;
        let address = SocketAddr::new(address.ip(), server.port());
        Ok(Self {
            _context: context,
            counts: vec![0; channels.len()],
            channels,
            server: Some(server),
            start_epoch_ns,
            buffer: Vec::with_capacity(1024),
            left_out: 0,
            address,
        })
    }

    /// The address served (with the port the system chose, if it was 0).
    #[must_use]
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// The clients connected now.
    #[must_use]
    pub fn clients(&self) -> usize {
        self.server.as_ref().map_or(0, WebSocketServerHandle::client_count)
    }
}

impl Output for LiveOutput {
    fn write<T: JsonMessage>(&mut self, channel: usize, time_ns: u64, message: &T) -> Result<(), LogError> {
        self.buffer.clear();
        if message.encode(&mut self.buffer) {
            self.left_out += 1;
            return Ok(());
        }
        let log_time = self.start_epoch_ns + time_ns;
        if let Some(ch) = self.channels.get(channel) {
            ch.log_with_meta(&self.buffer, PartialMetadata::with_log_time(log_time));
            self.counts[channel] += 1;
        }
        Ok(())
    }

    fn stamp(&self, time_ns: u64) -> Time {
        Time::from_ns(self.start_epoch_ns + time_ns)
    }

    fn left_out(&self) -> u64 {
        self.left_out
    }

    /// Stops the server (its clients see the connection close) and returns the messages sent
    /// per topic.
    fn finish(&mut self) -> Result<BTreeMap<String, u64>, LogError> {
        if let Some(server) = self.server.take() {
            server.stop().wait_blocking();
        }
        Ok(channels::ALL.iter().zip(&self.counts).map(|(spec, &n)| (spec.topic.to_owned(), n)).collect())
    }
}
