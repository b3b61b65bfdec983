//! A minimal Foxglove WebSocket client: connects to a live view, subscribes to every channel,
//! reads for a while and prints what arrived per topic.
//!
//! `cargo run -p haptic-live --example watch -- ws://127.0.0.1:8765 60`

use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::Message;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let url = args.next().unwrap_or_else(|| format!("ws://{}", haptic_live::DEFAULT_ADDRESS));
    let seconds: f64 = args.next().map_or(Ok(10.0), |s| s.parse())?;
    let mut request = url.as_str().into_client_request()?;
    request.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse()?);
    let started = Instant::now();
    let (mut socket, _) = loop {
        match tungstenite::connect(request.clone()) {
            Ok(connected) => break connected,
            Err(_) if started.elapsed() < Duration::from_secs(10) => {
                std::thread::sleep(Duration::from_millis(50))
            }
            Err(e) => return Err(e.into()),
        }
    };
    let mut topics = BTreeMap::new();
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let until = Instant::now() + Duration::from_secs_f64(seconds);
    while Instant::now() < until {
        match socket.read() {
            Ok(Message::Text(text)) => {
                let message: serde_json::Value = serde_json::from_str(&text)?;
                if message["op"] == "advertise" {
                    let mut subscriptions = Vec::new();
                    for channel in message["channels"].as_array().into_iter().flatten() {
                        let id = channel["id"].as_u64().unwrap_or(0);
                        topics.insert(id, channel["topic"].as_str().unwrap_or("?").to_owned());
                        subscriptions.push(serde_json::json!({ "id": id, "channelId": id }));
                    }
                    let subscribe = serde_json::json!({ "op": "subscribe", "subscriptions": subscriptions });
                    socket.send(Message::Text(subscribe.to_string().into()))?;
                }
            }
            Ok(Message::Binary(frame)) if frame.len() > 13 && frame[0] == 1 => {
                let id = u64::from(u32::from_le_bytes(frame[1..5].try_into()?));
                *counts.entry(topics.get(&id).cloned().unwrap_or_default()).or_default() += 1;
            }
            Ok(Message::Close(_)) | Err(_) => break,
            Ok(_) => {}
        }
    }
    let elapsed = started.elapsed().as_secs_f64();
    for (topic, n) in &counts {
        println!("{topic:<10} {n:>8} messages, {:>7.1} Hz", *n as f64 / elapsed);
    }
    Ok(())
}
