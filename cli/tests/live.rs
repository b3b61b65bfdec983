//! `haptic run --realtime --live`: a Foxglove WebSocket client (subprotocol `foxglove.sdk.v1`)
//! sees the recording's channels with the recording's schemas, receives messages that
//! validate against them during a real-time run, and stops the run through the `/stop`
//! service; a taken address or a virtual-time run is refused with one line.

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
    let mut stiffened = false;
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
        }
    }
    let all = &replies["all"];
    assert!(
        all.as_array().unwrap().iter().any(|p| p["name"] == "stiffness_nm_per_rad" && p["value"] == 100.0),
        "{all}"
    );
    assert_eq!(replies["soft"][0]["value"], 50.0, "{replies:?}");
    assert!(events.iter().any(|e| e == "tuned: stiffness_nm_per_rad = 50 from this VE update"), "{events:?}");
    assert!(
        events.iter().any(|e| e.starts_with("tuning requested: stiffness_nm_per_rad = 300 waits")),
        "in contact, a stiffer wall waits: {events:?}"
    );
    let settled = walls.last().copied().unwrap();
    assert!((settled - 50.0).abs() < 5.0, "the VE's force over its penetration: {walls:?}");
    // the /stop service ends the run like Ctrl-C
    let mut call = vec![2_u8];
    call.extend_from_slice(&(stop_service.unwrap() as u32).to_le_bytes());
    call.extend_from_slice(&1_u32.to_le_bytes());
    call.extend_from_slice(&4_u32.to_le_bytes());
    call.extend_from_slice(b"json{}");
    socket.send(Message::Binary(call.into())).unwrap();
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
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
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
    let child = Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(&args)
        .current_dir(scratch())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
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
    // building beside it) hundreds were seen with and without: the bound is a tenth of the
    // steps beyond the run without. A loop that waited
    // on the client would miss every step from the moment the socket's buffers filled. The
    // lateness percentiles are measured over 60 s with and without a client (README), not
    // asserted here.
    assert!(
        misses_with <= misses_without + 300,
        "deadline misses {misses_with} with a stalled client, {misses_without} without"
    );
}
