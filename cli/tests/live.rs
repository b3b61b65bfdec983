//! `haptic run --realtime --live`: a Foxglove WebSocket client (subprotocol `foxglove.sdk.v1`)
//! sees the recording's channels with the recording's schemas, receives messages that
//! validate against them during a real-time run, and stops the run through the `/stop`
//! service; a taken address or a virtual-time run is refused with one line. No client holds
//! the process after the run (a half-open connection, one that never reads); a parameter set
//! by one client is pushed to every subscribed one, the value in effect apart from the one
//! requested; a client that joins late gets the run's start, configuration and events so far;
//! `/stop` exits 0 where Ctrl-C exits 130; the shipped layout's 3D panel is at the device's
//! scale.

mod common;
use common::*;

use haptic_logger::channels;
use serde_json::Value;
use std::collections::BTreeMap;
use std::net::{TcpListener, TcpStream};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Held by each test that runs in real time, so the timing test does not share the two cores
/// with another real-time run of this file.
fn real_time() -> std::sync::MutexGuard<'static, ()> {
    static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    REAL_TIME.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Connects to the live view, retrying while the run starts.
fn connect(port: u16) -> WebSocket<TcpStream> {
    let started = Instant::now();
    loop {
        let mut request = format!("ws://127.0.0.1:{port}").into_client_request().unwrap();
        request.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
        if let Ok(stream) = TcpStream::connect(("127.0.0.1", port)) {
            stream.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
            if let Ok((socket, response)) = tungstenite::client(request, stream) {
                assert_eq!(response.headers()["Sec-WebSocket-Protocol"], "foxglove.sdk.v1");
                return socket;
            }
        }
        assert!(started.elapsed() < Duration::from_secs(20), "the live view never came up");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The value of the parameter `name` in a `parameterValues` message's `parameters`.
fn parameter(parameters: &Value, name: &str) -> Option<f64> {
    parameters.as_array()?.iter().find(|p| p["name"] == name)?["value"].as_f64()
}

fn text(socket: &mut WebSocket<TcpStream>) -> Value {
    loop {
        match socket.read().expect("the server talks") {
            Message::Text(text) => return serde_json::from_str(&text).unwrap(),
            Message::Binary(_) | Message::Ping(_) | Message::Pong(_) => {}
            other => panic!("unexpected {other:?}"),
        }
    }
}

#[test]
fn a_foxglove_client_sees_the_recordings_channels_live_and_can_stop_the_run() {
    let _alone = real_time();
    let port = free_port();
    let address = format!("127.0.0.1:{port}");
    let child = Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args([
            "run",
            "--realtime",
            "--duration",
            "8",
            "--no-record",
            "--rt-priority",
            "0",
            "--json",
            "--live",
            &address,
        ])
        .current_dir(scratch())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut socket = connect(port);
    let info = text(&mut socket);
    assert_eq!(info["op"], "serverInfo", "{info}");
    assert_eq!(info["name"], "haptic");
    assert!(info["capabilities"].as_array().unwrap().contains(&"services".into()), "{info}");
    // the advertised channels are the recording's, with the recording's schemas
    let mut schemas = BTreeMap::new();
    let mut ids = BTreeMap::new();
    let mut stop_service = None;
    while ids.len() < channels::ALL.len() || stop_service.is_none() {
        let message = text(&mut socket);
        match message["op"].as_str() {
            Some("advertise") => {
                for channel in message["channels"].as_array().unwrap() {
                    let topic = channel["topic"].as_str().unwrap().to_owned();
                    let spec = channels::ALL.iter().find(|c| c.topic == topic).expect("a recording topic");
                    assert_eq!(channel["encoding"], "json");
                    assert_eq!(channel["schemaName"], spec.schema_name);
                    assert_eq!(channel["schemaEncoding"], "jsonschema");
                    let schema = channel["schema"].as_str().unwrap();
                    assert_eq!(schema.as_bytes(), (spec.schema)().as_slice(), "{topic}");
                    schemas.insert(topic.clone(), serde_json::from_str::<Value>(schema).unwrap());
                    ids.insert(channel["id"].as_u64().unwrap(), topic);
                }
            }
            Some("advertiseServices") => {
                let services = message["services"].as_array().unwrap();
                let stop = services.iter().find(|s| s["name"] == "/stop").expect("a /stop service");
                stop_service = stop["id"].as_u64();
            }
            _ => {}
        }
    }
    // (the check can fail: a number that is a string, a key the schema does not know)
    assert!(conforms(&serde_json::json!({ "angle_rad": "1.5" }), &schemas["/handle"]).is_err());
    assert!(conforms(&serde_json::json!({ "bogus": 1 }), &schemas["/energy"]).is_err());
    let subscriptions: Vec<Value> =
        ids.keys().map(|&id| serde_json::json!({ "id": id, "channelId": id })).collect();
    let subscribe = serde_json::json!({ "op": "subscribe", "subscriptions": subscriptions });
    socket.send(Message::Text(subscribe.to_string().into())).unwrap();
    // two seconds of messages, each validated against its channel's schema
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let until = Instant::now() + Duration::from_secs(2);
    while Instant::now() < until {
        if let Message::Binary(frame) = socket.read().unwrap() {
            assert_eq!(frame[0], 1, "message data");
            let subscription = u64::from(u32::from_le_bytes(frame[1..5].try_into().unwrap()));
            let log_time = u64::from_le_bytes(frame[5..13].try_into().unwrap());
            assert!(log_time > 1_600_000_000_000_000_000, "log times are wall-clock ns");
            let topic = &ids[&subscription];
            let payload: Value = serde_json::from_slice(&frame[13..]).unwrap();
            if let Err(e) = conforms(&payload, &schemas[topic]) {
                panic!("{topic}: {e}: {payload}");
            }
            *counts.entry(topic.clone()).or_default() += 1;
        }
    }
    // decimated to 100 Hz, the VE at 20 Hz, the display at 60 Hz (generous floors: a loaded
    // machine delays the client, not the run)
    for (topic, floor) in
        [("/handle", 60), ("/energy", 60), ("/wave", 60), ("/ve", 10), ("/tf", 30), ("/scene", 30)]
    {
        let n = counts.get(topic).copied().unwrap_or(0);
        assert!(n >= floor, "{topic}: {n} messages in 2 s: {counts:?}");
    }
    assert!(counts["/handle"] <= 2 * 110, "decimated: {counts:?}");
    // the wall's K as a Foxglove parameter: the client softens it, the VE renders the new wall
    // (its force over its penetration at rest) and the change is logged; a stiffer wall waits
    // while the handle is in contact
    let get = serde_json::json!({ "op": "getParameters", "parameterNames": [], "id": "all" });
    socket.send(Message::Text(get.to_string().into())).unwrap();
    let set = |k: f64, id: &str| {
        serde_json::json!({ "op": "setParameters", "id": id,
            "parameters": [{ "name": "stiffness_nm_per_rad", "type": "float64", "value": k }] })
        .to_string()
    };
    socket.send(Message::Text(set(50.0, "soft").into())).unwrap();
    let (mut replies, mut events, mut walls) = (BTreeMap::new(), Vec::new(), Vec::new());
    let mut penetrations = Vec::new();
    let until = Instant::now() + Duration::from_millis(2500);
    let (mut stiffened, mut asked) = (false, false);
    // the VE update at which the stiffer wall was asked for
    let mut stiffened_at = usize::MAX;
    while Instant::now() < until {
        match socket.read().unwrap() {
            Message::Text(text) => {
                let message: Value = serde_json::from_str(&text).unwrap();
                if message["op"] == "parameterValues" {
                    replies.insert(
                        message["id"].as_str().unwrap_or("").to_owned(),
                        message["parameters"].clone(),
                    );
                }
            }
            Message::Binary(frame) => {
                let topic = &ids[&u64::from(u32::from_le_bytes(frame[1..5].try_into().unwrap()))];
                let payload: Value = serde_json::from_slice(&frame[13..]).unwrap();
                match topic.as_str() {
                    "/events" => events.push(payload["message"].as_str().unwrap().to_owned()),
                    "/ve" => {
                        let penetration = payload["penetration_rad"].as_f64().unwrap();
                        walls.push(payload["force_nm"].as_f64().unwrap() / penetration);
                        penetrations.push(penetration);
                    }
                    _ => {}
                }
            }
            _ => {}
        }
        // stiffen once the soft wall is in and the hand is on it: the request must wait
        let in_contact = penetrations.last().is_some_and(|&p| p > 0.0);
        if !stiffened
            && in_contact
            && events.iter().any(|e| e.starts_with("tuned: stiffness_nm_per_rad = 50"))
        {
            socket.send(Message::Text(set(300.0, "stiff").into())).unwrap();
            stiffened = true;
            stiffened_at = penetrations.len();
        }
        // once the VE said the stiffer wall waits: what is in effect, and what is pending
        if !asked && events.iter().any(|e| e.starts_with("tuning requested: stiffness_nm_per_rad = 300")) {
            let get = serde_json::json!({ "op": "getParameters", "id": "pending",
                "parameterNames": ["stiffness_nm_per_rad", "stiffness_nm_per_rad.requested"] });
            socket.send(Message::Text(get.to_string().into())).unwrap();
            asked = true;
        }
    }
    let all = &replies["all"];
    assert!(
        all.as_array().unwrap().iter().any(|p| p["name"] == "stiffness_nm_per_rad" && p["value"] == 100.0),
        "{all}"
    );
    // the setter's answer: the wall in effect is still the old one, the softer one requested
    assert_eq!(parameter(&replies["soft"], "stiffness_nm_per_rad"), Some(100.0), "{replies:?}");
    assert_eq!(parameter(&replies["soft"], "stiffness_nm_per_rad.requested"), Some(50.0), "{replies:?}");
    // while the stiffer wall waits, the wall in effect is the soft one
    let pending = &replies["pending"];
    assert_eq!(parameter(pending, "stiffness_nm_per_rad"), Some(50.0), "{pending}");
    assert_eq!(parameter(pending, "stiffness_nm_per_rad.requested"), Some(300.0), "{pending}");
    assert!(events.iter().any(|e| e == "tuned: stiffness_nm_per_rad = 50 from this VE update"), "{events:?}");
    assert!(
        events.iter().any(|e| e.starts_with("tuning requested: stiffness_nm_per_rad = 300 waits")),
        "in contact, a stiffer wall waits: {events:?}"
    );
    // the stiffer wall waits while the handle is in contact: the soft one stays in effect,
    // unless the handle left the wall (a loaded machine can bounce it off), and then the
    // stiffer one may apply from the first update out of contact, never before
    match walls.iter().position(|&k| k > 200.0) {
        None => {
            let settled = walls.last().copied().unwrap();
            assert!((settled - 50.0).abs() < 5.0, "the VE's force over its penetration: {walls:?}");
        }
        Some(stiff) => assert!(
            penetrations[stiffened_at.min(stiff)..stiff].iter().any(|&p| p <= 0.0),
            "the stiffer wall was applied in contact: walls {walls:?}, penetrations {penetrations:?}"
        ),
    }
    // the /stop service ends the run like Ctrl-C
    call_stop(&mut socket, stop_service.unwrap(), "json", b"{}");
    let stopped_at = Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(stopped_at.elapsed() < Duration::from_secs(3), "the run ended within the bound");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["interrupted"], true, "{summary}");
    assert!(summary["live_dropped"].is_u64(), "the live view's drops are reported: {summary}");
    assert!(summary["sim_seconds"].as_f64().unwrap() < 7.5, "{summary}");
}

#[test]
fn a_taken_address_or_a_virtual_time_run_is_refused_with_one_line() {
    let _alone = real_time();
    let taken = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = taken.local_addr().unwrap().to_string();
    for (args, says) in [
        (
            vec!["run", "--realtime", "--duration", "1", "--no-record", "--live", &address],
            "cannot serve the live view on",
        ),
        (vec!["run", "--duration", "1", "--no-record", "--live", &address], "--live needs --realtime"),
        (vec!["run", "--realtime", "--live", "localhost"], "--live"),
        (vec!["run", "--realtime", "--live", &address, "--live-rate", "0"], "live-rate = 0"),
    ] {
        let out = haptic(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_one_error(&stderr, &format!("{args:?}"));
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}

/// A real-time run's deadline misses and the live view's drops, with `--live` and a client
/// connected that subscribes to everything and then never reads, or without the live view.
fn timing_with(stalled_client: bool) -> (u64, Option<u64>) {
    let port = free_port();
    let address = format!("127.0.0.1:{port}");
    let mut args =
        vec!["run", "--realtime", "--duration", "3", "--no-record", "--rt-priority", "0", "--json"];
    if stalled_client {
        args.extend(["--live", &address]);
    }
    let child = spawn_haptic(&args);
    let _client = stalled_client.then(|| {
        let mut socket = connect(port);
        let mut ids = Vec::new();
        while ids.len() < channels::ALL.len() {
            let message = text(&mut socket);
            if message["op"] == "advertise" {
                ids.extend(message["channels"].as_array().unwrap().iter().map(|c| c["id"].as_u64().unwrap()));
            }
        }
        let subscriptions: Vec<Value> =
            ids.iter().map(|&id| serde_json::json!({ "id": id, "channelId": id })).collect();
        let subscribe = serde_json::json!({ "op": "subscribe", "subscriptions": subscriptions });
        socket.send(Message::Text(subscribe.to_string().into())).unwrap();
        socket // held, never read again
    });
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["interrupted"], false, "{summary}");
    (summary["timing"]["deadline_misses"].as_u64().unwrap(), summary["live_dropped"].as_u64())
}

#[test]
fn a_client_that_never_reads_does_not_disturb_the_run() {
    let _alone = real_time();
    let (misses_without, dropped_without) = timing_with(false);
    let (misses_with, dropped_with) = timing_with(true);
    assert_eq!(dropped_without, None, "no live view, no drops to report");
    eprintln!(
        "misses {misses_without} without, {misses_with} with a stalled client ({dropped_with:?} dropped)"
    );
    // 3 000 steps. On an idle machine both were a few misses; on a loaded one (cargo-mutants
    // building beside it) hundreds were seen with and without, at different times: the bound
    // is half the steps. A loop that waited on the client would miss every step from the
    // moment the socket's buffers filled. The lateness percentiles are measured over 60 s
    // with and without a client (README), not asserted here.
    assert!(
        misses_with < 1500,
        "deadline misses {misses_with} with a stalled client, {misses_without} without"
    );
}

/// Starts a real-time run of `duration` s served live on a free port, with `extra` arguments.
fn live_run(duration: &str, extra: &[&str]) -> (std::process::Child, u16) {
    let port = free_port();
    let address = format!("127.0.0.1:{port}");
    let mut args =
        vec!["run", "--realtime", "--duration", duration, "--no-record", "--rt-priority", "0", "--json"];
    args.extend(["--live", &address]);
    args.extend(extra);
    (spawn_haptic(&args), port)
}

/// What a client learns when it connects: the channels (id to topic, topic to schema) and the
/// `/stop` service.
struct Advertised {
    topics: BTreeMap<u64, String>,
    schemas: BTreeMap<String, String>,
    stop: u64,
    supported_encodings: Vec<Value>,
    stop_advertisement: Value,
}

impl Advertised {
    fn id(&self, topic: &str) -> u64 {
        *self.topics.iter().find(|(_, t)| *t == topic).expect("an advertised topic").0
    }
}

fn advertised(socket: &mut WebSocket<TcpStream>) -> Advertised {
    advertised_of(socket, channels::ALL.len())
}

/// [`advertised`], for a server of `count` channels.
fn advertised_of(socket: &mut WebSocket<TcpStream>, count: usize) -> Advertised {
    let (mut topics, mut stop, mut supported_encodings) = (BTreeMap::new(), None, Vec::new());
    let mut schemas = BTreeMap::new();
    while topics.len() < count || stop.is_none() {
        let message = text(socket);
        match message["op"].as_str() {
            Some("serverInfo") => {
                supported_encodings = message["supportedEncodings"].as_array().unwrap().clone()
            }
            Some("advertise") => {
                for channel in message["channels"].as_array().unwrap() {
                    let topic = channel["topic"].as_str().unwrap().to_owned();
                    schemas.insert(topic.clone(), channel["schema"].as_str().unwrap().to_owned());
                    topics.insert(channel["id"].as_u64().unwrap(), topic);
                }
            }
            Some("advertiseServices") => {
                let services = message["services"].as_array().unwrap();
                stop = services.iter().find(|s| s["name"] == "/stop").cloned();
            }
            _ => {}
        }
    }
    let stop_advertisement = stop.unwrap();
    Advertised {
        topics,
        schemas,
        stop: stop_advertisement["id"].as_u64().unwrap(),
        supported_encodings,
        stop_advertisement,
    }
}

fn subscribe(socket: &mut WebSocket<TcpStream>, ids: impl IntoIterator<Item = u64>) {
    let subscriptions: Vec<Value> =
        ids.into_iter().map(|id| serde_json::json!({ "id": id, "channelId": id })).collect();
    let subscribe = serde_json::json!({ "op": "subscribe", "subscriptions": subscriptions });
    socket.send(Message::Text(subscribe.to_string().into())).unwrap();
}

/// The channel id and JSON payload of a message-data frame.
fn message_data(frame: &[u8]) -> Option<(u64, Value)> {
    if frame.first() != Some(&1) || frame.len() < 13 {
        return None;
    }
    let id = u64::from(u32::from_le_bytes(frame[1..5].try_into().unwrap()));
    Some((id, serde_json::from_slice(&frame[13..]).unwrap()))
}

/// A client that reads `/events` in a thread until its connection closes, and gives back when
/// it saw the run's end (`run end: …`) and every event text it got.
fn watch_events(port: u16) -> std::thread::JoinHandle<(Option<Instant>, Vec<String>)> {
    let mut socket = connect(port);
    let advertised = advertised(&mut socket);
    let events = advertised.id("/events");
    subscribe(&mut socket, [events]);
    // events come seconds apart (nothing between the first contact and the end)
    socket.get_ref().set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    std::thread::spawn(move || {
        let (mut run_end, mut texts) = (None, Vec::new());
        while let Ok(message) = socket.read() {
            if let Message::Binary(frame) = message {
                if let Some((id, payload)) = message_data(&frame) {
                    if id == events {
                        let text = payload["message"].as_str().unwrap().to_owned();
                        if text.starts_with("run end") || text.starts_with("run interrupted") {
                            run_end.get_or_insert_with(Instant::now);
                        }
                        texts.push(text);
                    }
                }
            }
        }
        (run_end, texts)
    })
}

/// Holds `client` (whatever it does) while a run of `duration` s ends, and checks that the
/// process exits within 3 s of the run's end as another client saw it on `/events`.
fn exits_soon_after_the_runs_end<C>(duration: &str, extra: &[&str], client: impl FnOnce(u16) -> C) {
    let (mut child, port) = live_run(duration, extra);
    let watcher = watch_events(port);
    let held = client(port);
    let exited = exited_within(&mut child, Duration::from_secs(duration.parse::<u64>().unwrap() + 15));
    drop(held);
    let (run_end, events) = watcher.join().unwrap();
    let run_end = run_end.unwrap_or_else(|| panic!("the watcher saw the run's end: {events:?}"));
    let (status, at) = exited.expect("the process exited while the client held on");
    assert!(status.success(), "{status}");
    let after = at.saturating_duration_since(run_end);
    eprintln!("exited {} ms after the run's end", after.as_millis());
    // 350 ms of it by design (the shutdown's grace and drain); a client that held the
    // process would keep it until the 60-s read timeout or the guard above
    assert!(after < Duration::from_secs(3), "exited {after:?} after the run's end");
}

#[test]
fn a_half_open_connection_does_not_hold_the_process_after_the_run() {
    let _alone = real_time();
    // a TCP connection that never says a word: the WebSocket handshake never completes
    exits_soon_after_the_runs_end("3", &[], |port| TcpStream::connect(("127.0.0.1", port)).unwrap());
}

#[test]
fn a_client_that_never_reads_does_not_hold_the_process_after_the_run() {
    let _alone = real_time();
    // every step on every channel, so that within the run the stalled connection's socket
    // buffers fill (about 4 MB here) and the server's last writes to it would block
    exits_soon_after_the_runs_end("8", &["--live-rate", "1000"], |port| {
        let mut socket = connect(port);
        let advertised = advertised(&mut socket);
        subscribe(&mut socket, advertised.topics.keys().copied());
        socket // held, never read again
    });
}

/// Sends `message` and reads until the `parameterValues` answer with `id`; returns it and the
/// `parameterValues` without an id (pushed updates) read meanwhile.
fn ask(socket: &mut WebSocket<TcpStream>, message: Value, id: &str) -> (Value, Vec<Value>) {
    socket.send(Message::Text(message.to_string().into())).unwrap();
    let mut pushed = Vec::new();
    loop {
        let reply = text(socket);
        if reply["op"] == "parameterValues" {
            if reply["id"] == id {
                return (reply["parameters"].clone(), pushed);
            }
            pushed.push(reply["parameters"].clone());
        }
    }
}

#[test]
fn a_parameter_set_by_one_client_is_pushed_to_every_subscribed_client() {
    let _alone = real_time();
    let (mut child, port) = live_run("10", &[]);
    let names = ["stiffness_nm_per_rad", "stiffness_nm_per_rad.requested"];
    let mut clients: Vec<_> = (0..2).map(|_| connect(port)).collect();
    let mut stop = 0;
    for socket in &mut clients {
        stop = advertised(socket).stop;
        let subscribe = serde_json::json!({ "op": "subscribeParameterUpdates", "parameterNames": names });
        socket.send(Message::Text(subscribe.to_string().into())).unwrap();
        // answered after the subscription was taken (a client's messages are handled in order)
        let get = serde_json::json!({ "op": "getParameters", "id": "before", "parameterNames": names });
        let (before, _) = ask(socket, get, "before");
        assert_eq!(parameter(&before, "stiffness_nm_per_rad"), Some(100.0), "{before}");
        assert_eq!(
            parameter(&before, "stiffness_nm_per_rad.requested"),
            Some(100.0),
            "nothing pending: {before}"
        );
    }
    // the first client softens the wall; the second never asked for anything
    let set = serde_json::json!({ "op": "setParameters", "id": "soft",
        "parameters": [{ "name": "stiffness_nm_per_rad", "type": "float64", "value": 50.0 }] });
    let (answer, _) = ask(&mut clients[0], set, "soft");
    assert_eq!(parameter(&answer, "stiffness_nm_per_rad"), Some(100.0), "not in effect yet: {answer}");
    assert_eq!(parameter(&answer, "stiffness_nm_per_rad.requested"), Some(50.0), "{answer}");
    for (i, socket) in clients.iter_mut().enumerate() {
        // pushed: the request (the old wall still in effect), then the change once the VE
        // made it (at its next update)
        let (mut pushed, mut changed) = (Vec::new(), false);
        let until = Instant::now() + Duration::from_secs(3);
        while !changed && Instant::now() < until {
            let message = text(socket);
            if message["op"] == "parameterValues" && message["id"].is_null() {
                let parameters = &message["parameters"];
                let values = (
                    parameter(parameters, "stiffness_nm_per_rad"),
                    parameter(parameters, "stiffness_nm_per_rad.requested"),
                );
                changed = values.0 == Some(50.0);
                pushed.push(values);
            }
        }
        assert_eq!(pushed.first(), Some(&(Some(100.0), Some(50.0))), "client {i} was pushed the request");
        assert_eq!(pushed.last(), Some(&(Some(50.0), Some(50.0))), "client {i} was pushed the change");
        let get = serde_json::json!({ "op": "getParameters", "id": "after", "parameterNames": [] });
        let (after, _) = ask(socket, get, "after");
        assert_eq!(parameter(&after, "stiffness_nm_per_rad"), Some(50.0), "client {i}: {after}");
        assert_eq!(parameter(&after, "stiffness_nm_per_rad.requested"), Some(50.0), "client {i}: {after}");
    }
    call_stop(&mut clients[1], stop, "json", b"{}");
    assert!(exited_within(&mut child, Duration::from_secs(5)).is_some_and(|(s, _)| s.success()));
}

/// Calls the `/stop` service (id `stop`) with a request in `encoding`.
fn call_stop(socket: &mut WebSocket<TcpStream>, stop: u64, encoding: &str, payload: &[u8]) {
    let mut call = vec![2_u8];
    call.extend_from_slice(&(stop as u32).to_le_bytes());
    call.extend_from_slice(&7_u32.to_le_bytes());
    call.extend_from_slice(&(encoding.len() as u32).to_le_bytes());
    call.extend_from_slice(encoding.as_bytes());
    call.extend_from_slice(payload);
    socket.send(Message::Binary(call.into())).unwrap();
}

#[test]
fn a_client_that_joins_late_gets_the_runs_start_configuration_and_events_so_far() {
    let _alone = real_time();
    let (mut child, port) = live_run("10", &[]);
    // an early client waits for the contact (0.2 s into the run) ...
    let mut early = connect(port);
    let advertised_early = advertised(&mut early);
    subscribe(&mut early, [advertised_early.id("/events")]);
    let mut seen = Vec::new();
    while !seen.iter().any(|e: &String| e == "contact begin") {
        if let Message::Binary(frame) = early.read().unwrap() {
            if let Some((_, payload)) = message_data(&frame) {
                seen.push(payload["message"].as_str().unwrap().to_owned());
            }
        }
    }
    // ... and a late one comes after it
    std::thread::sleep(Duration::from_millis(500));
    let mut late = connect(port);
    let advertised_late = advertised(&mut late);
    let events = advertised_late.id("/events");
    subscribe(&mut late, advertised_late.topics.keys().copied());
    let mut got: Vec<(u64, String)> = Vec::new();
    let until = Instant::now() + Duration::from_secs(1);
    while Instant::now() < until {
        if let Message::Binary(frame) = late.read().unwrap() {
            let log_time = u64::from_le_bytes(frame[5..13].try_into().unwrap());
            if let Some((id, payload)) = message_data(&frame) {
                if id == events {
                    got.push((log_time, payload["message"].as_str().unwrap().to_owned()));
                }
            }
        }
    }
    let texts: Vec<&str> = got.iter().map(|(_, t)| t.as_str()).collect();
    assert!(texts.len() >= 3, "{texts:?}");
    assert_eq!(texts[0], "run start: scheme wave", "{texts:?}");
    let configuration = texts[1];
    assert!(configuration.starts_with("run configuration ("), "{texts:?}");
    for line in ["scheme = wave", "wall.stiffness_nm_per_rad = 100.0", "realtime = true"] {
        assert!(configuration.lines().any(|l| l == line), "{line}: {configuration}");
    }
    // the events so far, each once, in order, with the times they happened
    assert_eq!(texts[..seen.len()], seen.iter().map(String::as_str).collect::<Vec<_>>()[..], "{texts:?}");
    // (each once: a replayed event would repeat one; a bounce off the wall, seen on a loaded
    // machine, is an end and a new begin)
    let contacts: Vec<&str> = texts.iter().copied().filter(|t| t.starts_with("contact ")).collect();
    let alternate = |k: usize| if k.is_multiple_of(2) { "contact begin" } else { "contact end" };
    assert!(contacts.iter().enumerate().all(|(k, t)| *t == alternate(k)), "{texts:?}");
    assert!(got.windows(2).all(|w| w[0].0 <= w[1].0), "log times in order: {got:?}");
    call_stop(&mut late, advertised_late.stop, "json", b"{}");
    assert!(exited_within(&mut child, Duration::from_secs(5)).is_some_and(|(s, _)| s.success()));
}

/// The service call response to `call` (op 3): its encoding and payload.
fn service_response(socket: &mut WebSocket<TcpStream>) -> (String, Vec<u8>) {
    loop {
        if let Message::Binary(frame) = socket.read().unwrap() {
            if frame[0] == 3 {
                let length = u32::from_le_bytes(frame[9..13].try_into().unwrap()) as usize;
                let encoding = String::from_utf8(frame[13..13 + length].to_vec()).unwrap();
                return (encoding, frame[13 + length..].to_vec());
            }
        }
    }
}

#[cfg(unix)]
#[test]
fn stop_exits_0_with_the_run_interrupted_where_ctrl_c_exits_130() {
    let _alone = real_time();
    // /stop, called as Foxglove Studio calls it: the first encoding the server offers that
    // Studio 1.48 supports, ros1, whose empty message definition Studio can parse (a JSON
    // schema comes to Studio 1.48 empty from this SDK and gives no datatype)
    let (child, port) = live_run("20", &[]);
    let mut socket = connect(port);
    let offered = advertised(&mut socket);
    let first_known =
        offered.supported_encodings.iter().find(|e| ["json", "ros1", "cdr"].contains(&e.as_str().unwrap()));
    assert_eq!(first_known.and_then(Value::as_str), Some("ros1"), "{:?}", offered.supported_encodings);
    assert_eq!(offered.stop_advertisement["type"], "haptic.Stop");
    assert_eq!(offered.stop_advertisement["requestSchema"], "", "{}", offered.stop_advertisement);
    assert_eq!(offered.stop_advertisement["responseSchema"], "", "{}", offered.stop_advertisement);
    call_stop(&mut socket, offered.stop, "ros1", b"");
    assert_eq!(service_response(&mut socket), ("ros1".to_owned(), Vec::new()), "an empty ros1 message");
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["interrupted"], true, "{summary}");
    // Ctrl-C on the same run: 130
    let (child, port) = live_run("20", &[]);
    let mut socket = connect(port);
    advertised(&mut socket);
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["interrupted"], true, "{summary}");
}

#[test]
fn the_layouts_3d_panel_shows_the_device_at_a_readable_scale() {
    use haptic_logger::scene::HANDLE_LENGTH_M;
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../foxglove/haptic-layout.json");
    let layout: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    let panel = &layout["configById"]["3D!handle"];
    // Foxglove draws a frame's axes 0.2 m × axisScale long (by default they hid the handle)
    let axes_m = 0.2 * panel["scene"]["transforms"]["axisScale"].as_f64().unwrap();
    assert!(axes_m <= HANDLE_LENGTH_M / 4.0, "axes {axes_m} m long");
    // straight down on the device's plane, in 2-D: the view is `distance` m high
    let camera = &panel["cameraState"];
    assert_eq!((camera["perspective"].as_bool(), camera["phi"].as_f64()), (Some(false), Some(0.0)));
    let height = camera["distance"].as_f64().unwrap();
    assert!((1.5 * HANDLE_LENGTH_M..=4.0 * HANDLE_LENGTH_M).contains(&height), "{height} m high");
    // the pivot, and the handle's tip and the wall at θ = π/2, in view (in a panel at least
    // half as wide as it is high)
    let offset: Vec<f64> =
        camera["targetOffset"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    for (x, y) in [(0.0, 0.0), (0.0, HANDLE_LENGTH_M), (-0.02, HANDLE_LENGTH_M)] {
        assert!((y - offset[1]).abs() < 0.45 * height && (x - offset[0]).abs() < 0.22 * height, "({x}, {y})");
    }
    // a grid of centimetres
    let grid = &panel["layers"]["grid"];
    assert_eq!(grid["layerId"], "foxglove.Grid");
    let cell = grid["size"].as_f64().unwrap() / grid["divisions"].as_f64().unwrap();
    assert!((cell - 0.01).abs() < 1e-9, "{cell} m cells");
}

/// Sets `values` of the wall's stiffness in one `setParameters`; returns the answer.
fn set_stiffness(socket: &mut WebSocket<TcpStream>, values: &[f64], id: &str) -> Value {
    let parameters: Vec<Value> = values
        .iter()
        .map(|v| serde_json::json!({ "name": "stiffness_nm_per_rad", "type": "float64", "value": v }))
        .collect();
    let set = serde_json::json!({ "op": "setParameters", "id": id, "parameters": parameters });
    ask(socket, set, id).0
}

/// The stiffness in effect and requested, as `getParameters` says, once the stiffness in
/// effect is `until` (or after 10 s).
fn stiffness_once(socket: &mut WebSocket<TcpStream>, until: f64) -> (Option<f64>, Option<f64>) {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let get = serde_json::json!({ "op": "getParameters", "id": "get", "parameterNames": [] });
        let (now, _) = ask(socket, get, "get");
        let values =
            (parameter(&now, "stiffness_nm_per_rad"), parameter(&now, "stiffness_nm_per_rad.requested"));
        if values.0 == Some(until) || Instant::now() > deadline {
            return values;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The tuning events of the wall's stiffness `/events` said: the value and what became of it.
fn stiffness_events(texts: &[String]) -> Vec<(f64, String)> {
    texts
        .iter()
        .filter_map(|t| {
            let (said, rest) = ["tuned: ", "tuning requested: ", "tuning refused: "]
                .iter()
                .find_map(|p| t.strip_prefix(p).map(|rest| (p.trim_end_matches(": "), rest)))?;
            let value = rest.strip_prefix("stiffness_nm_per_rad = ")?;
            let value = value.split([' ', ':']).next()?.parse().ok()?;
            Some((value, format!("{said}: {t}")))
        })
        .collect()
}

#[test]
fn twenty_stiffness_values_in_one_set_are_each_reported_and_the_last_is_what_every_answer_says() {
    let _alone = real_time();
    let (mut child, port) = live_run("20", &[]);
    let watcher = watch_events(port);
    let mut socket = connect(port);
    let stop = advertised(&mut socket).stop;
    // 50, 49, …, 31 (all softer than the wall's 100 and than the one before: each can be
    // applied at once, in contact too)
    let values: Vec<f64> = (0..20).map(|i| 50.0 - f64::from(i)).collect();
    let answer = set_stiffness(&mut socket, &values, "twenty");
    assert_eq!(parameter(&answer, "stiffness_nm_per_rad.requested"), Some(31.0), "{answer}");
    let (in_effect, requested) = stiffness_once(&mut socket, 31.0);
    assert_eq!((in_effect, requested), (Some(31.0), Some(31.0)), "what getParameters says");
    call_stop(&mut socket, stop, "json", b"{}");
    assert!(exited_within(&mut child, Duration::from_secs(10)).is_some_and(|(s, _)| s.success()));
    let (_, texts) = watcher.join().unwrap();
    let said = stiffness_events(&texts);
    // each value has its event (applied, or refused with the reason), in order; the VE
    // applied the last one
    assert_eq!(said.iter().map(|(v, _)| *v).collect::<Vec<_>>(), values, "{said:#?}");
    assert!(said.iter().all(|(_, t)| t.starts_with("tuned") || t.contains("refused")), "{said:#?}");
    assert!(said.last().unwrap().1.starts_with("tuned"), "{said:#?}");
}

#[test]
fn a_stiffness_below_the_live_minimum_is_refused_with_the_reason_and_never_shown_as_requested() {
    let _alone = real_time();
    let (mut child, port) = live_run("20", &[]);
    let watcher = watch_events(port);
    let mut socket = connect(port);
    let stop = advertised(&mut socket).stop;
    for (k, id) in [(0.0, "zero"), (5.0, "five")] {
        let answer = set_stiffness(&mut socket, &[k], id);
        assert_eq!(parameter(&answer, "stiffness_nm_per_rad"), Some(100.0), "{answer}");
        assert_eq!(
            parameter(&answer, "stiffness_nm_per_rad.requested"),
            Some(100.0),
            "not pending: {answer}"
        );
    }
    // a request within the limits then goes through: the refused ones did not hold it up
    set_stiffness(&mut socket, &[10.0], "ten");
    assert_eq!(stiffness_once(&mut socket, 10.0), (Some(10.0), Some(10.0)));
    call_stop(&mut socket, stop, "json", b"{}");
    assert!(exited_within(&mut child, Duration::from_secs(10)).is_some_and(|(s, _)| s.success()));
    let (_, texts) = watcher.join().unwrap();
    let said = stiffness_events(&texts);
    assert_eq!(said.len(), 3, "{said:#?}");
    for (k, (value, text)) in [0.0, 5.0].iter().zip(&said) {
        assert_eq!(value, k, "{said:#?}");
        assert!(text.contains("refused") && text.contains("below the live minimum 10"), "{text}");
    }
    assert!(said[2].1.starts_with("tuned"), "{said:#?}");
}

/// `haptic run --device pantograph --realtime --live`: the multi-axis recording's channels and
/// `/events` served live with the recording's schemas, the messages conforming to them, the
/// per-step ones at the live rate and the scene at the display rate; the run's start and
/// configuration said on `/events`; the `/stop` service ends the run (exit 0), saying so, its
/// recording finished.
#[test]
fn a_multi_axis_run_is_served_live_and_stopped_from_the_view() {
    let _alone = real_time();
    let port = free_port();
    let address = format!("127.0.0.1:{port}");
    let path = scratch().join("live-pantograph.mcap");
    let out = path.to_str().unwrap();
    let child = spawn_haptic(&[
        "run",
        "--device",
        "pantograph",
        "--realtime",
        "--duration",
        "30",
        "--rt-priority",
        "0",
        "--live",
        &address,
        "--out",
        out,
    ]);
    let mut socket = connect(port);
    let advertised = advertised_of(&mut socket, haptic_logger::axes::LIVE_CHANNELS.len());
    let mut schemas = BTreeMap::new();
    for spec in &haptic_logger::axes::LIVE_CHANNELS {
        let served = &advertised.schemas[spec.topic];
        assert_eq!(served.as_bytes(), (spec.schema)().as_slice(), "{}", spec.topic);
        schemas.insert(spec.topic, serde_json::from_str::<Value>(served).unwrap());
    }
    subscribe(&mut socket, advertised.topics.keys().copied());
    let (mut counts, mut events): (BTreeMap<String, u64>, Vec<String>) = (BTreeMap::new(), Vec::new());
    let until = Instant::now() + Duration::from_secs(2);
    while Instant::now() < until {
        let Message::Binary(frame) = socket.read().unwrap() else { continue };
        let Some((id, payload)) = message_data(&frame) else { continue };
        let topic = advertised.topics[&id].as_str();
        if let Err(e) = conforms(&payload, &schemas[topic]) {
            panic!("{topic}: {e}: {payload}");
        }
        if topic == "/events" {
            events.push(payload["message"].as_str().unwrap().to_owned());
        }
        *counts.entry(topic.to_owned()).or_default() += 1;
    }
    // decimated to 100 Hz, the scene at 60 Hz (floors for a loaded machine, which delays the
    // client, not the run)
    for (topic, floor) in
        [("/axes/joints", 60), ("/axes/task", 60), ("/energy", 60), ("/axes/scene", 30), ("/tf", 30)]
    {
        let n = counts.get(topic).copied().unwrap_or(0);
        assert!(n >= floor, "{topic}: {n} messages in 2 s: {counts:?}");
    }
    assert!(counts["/axes/task"] <= 2 * 110, "decimated: {counts:?}");
    // joined after the start: the start and the configuration replayed
    assert_eq!(events.first().map(String::as_str), Some("run started"), "{events:?}");
    assert!(
        events.iter().any(|e| e.starts_with("run configuration (") && e.contains("device = pantograph")),
        "{events:?}"
    );
    call_stop(&mut socket, advertised.stop, "json", b"{}");
    let stopped_at = Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(stopped_at.elapsed() < Duration::from_secs(3), "the run ended within the bound");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("stopped from the live view after"), "{stdout}");
    let steps = haptic_logger::read::Recording::open(&path).unwrap().topic("/axes/joints").count();
    assert!((1_000..30_000).contains(&steps), "{steps} steps recorded");
}
