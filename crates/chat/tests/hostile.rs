//! Hostile input: every limit and every malformed thing gets its error, the connection that sent
//! it closes when it is malformed, and the server stays up for a participant who behaves: they
//! are in the room from the start and still get a spoken message at the end.
//!
//! Skipped, with a message, when eSpeak NG is not installed.

mod common;

use std::io::Write;
use std::net::TcpStream;
use std::time::{Duration, Instant};

use common::{espeak_or_skip, http, raw_http, Client};
use serde_json::{json, Value};
use tungstenite::Message;
use xsheet_chat::{serve, ChatConfig, Limits};

/// A WAV file of `secs` seconds of a quiet tone at 16 kHz.
fn wav(secs: f64) -> Vec<u8> {
    let n = (secs * 16_000.0) as u32;
    let mut out = Vec::with_capacity(44 + 2 * n as usize);
    out.extend_from_slice(b"RIFF");
    out.extend_from_slice(&(36 + 2 * n).to_le_bytes());
    out.extend_from_slice(b"WAVEfmt ");
    out.extend_from_slice(&16u32.to_le_bytes());
    out.extend_from_slice(&1u16.to_le_bytes());
    out.extend_from_slice(&1u16.to_le_bytes());
    out.extend_from_slice(&16_000u32.to_le_bytes());
    out.extend_from_slice(&32_000u32.to_le_bytes());
    out.extend_from_slice(&2u16.to_le_bytes());
    out.extend_from_slice(&16u16.to_le_bytes());
    out.extend_from_slice(b"data");
    out.extend_from_slice(&(2 * n).to_le_bytes());
    for i in 0..n {
        let s = ((i as f64 * 0.05).sin() * 800.0) as i16;
        out.extend_from_slice(&s.to_le_bytes());
    }
    out
}

fn error_code(v: &Value) -> &str {
    assert_eq!(v["type"], "error", "{v}");
    assert!(
        v["error"].as_str().is_some_and(|e| e.len() > 10),
        "an error says what is wrong: {v}"
    );
    v["code"].as_str().unwrap_or("")
}

#[test]
fn hostile_input_gets_its_error_and_the_server_goes_on() {
    if !espeak_or_skip() {
        return;
    }
    let limits = Limits {
        messages_per_minute: 3,
        participants_per_room: 3,
        rooms: 2,
        upload_seconds: 1.0,
        ..Limits::default()
    };
    let server = serve(ChatConfig {
        limits: limits.clone(),
        ..ChatConfig::default()
    })
    .expect("serve");
    let addr = server.addr();
    let token = server.create_room("lobby").expect("room");
    let voice = "espeak/en-us";
    // The one who behaves, in the room throughout.
    let (mut good, welcome) = Client::join(addr, "lobby", &token, "Good", "default", voice);
    assert_eq!(welcome["type"], "welcome", "{welcome}");

    // A wrong token, and a room that does not exist: the same answer, and the door closes.
    let wrong = if token.starts_with('0') { "1" } else { "0" }.repeat(32);
    for (room, tok) in [
        ("lobby", wrong.as_str()),
        ("lobby", ""),
        ("nowhere", token.as_str()),
    ] {
        let (mut c, answer) = Client::join(addr, room, tok, "Eve", "default", voice);
        assert_eq!(error_code(&answer), "bad_token", "{room} {tok}: {answer}");
        assert!(c.closed_within(5), "the connection closes");
    }
    println!(
        "wrong token: {}",
        Client::join(addr, "lobby", &wrong, "Eve", "default", voice).1
    );

    // Path-like avatar and voice names: refused by name, nothing looked up on disk.
    for bad in [
        "../horsie",
        "/etc/passwd",
        "default/../../Cargo.toml",
        "..",
        "horsie\u{0}",
    ] {
        let (mut c, answer) = Client::join(addr, "lobby", &token, "Eve", bad, voice);
        assert_eq!(error_code(&answer), "bad_avatar", "{bad:?}: {answer}");
        assert!(c.closed_within(5));
    }
    for bad in [
        "espeak/../../../bin/sh",
        "/usr/bin/espeak-ng",
        "festival/`id`",
    ] {
        let (_, answer) = Client::join(addr, "lobby", &token, "Eve", "default", bad);
        assert_eq!(error_code(&answer), "bad_voice", "{bad:?}: {answer}");
    }
    for path in [
        "/avatars/..%2F..%2FCargo.toml/avatar.json",
        "/avatars/../../Cargo.toml",
        "/avatars/default/..%2F..%2F..%2FCargo.toml/x",
        "/avatars/default/key/..%2F..%2Favatar.toml",
    ] {
        let (code, body, _) = http(addr, &format!("GET {path} HTTP/1.1"), b"");
        assert_eq!(code, 404, "{path}: {body}");
        assert!(!body.contains("[workspace]"), "{path} read a file");
    }
    let bad_name = "x".repeat(limits.name_chars + 1);
    let (_, answer) = Client::join(addr, "lobby", &token, &bad_name, "default", voice);
    assert_eq!(error_code(&answer), "bad_name");

    // A participant who tries everything, message by message.
    let (mut eve, w) = Client::join(addr, "lobby", &token, "Eve", "default", voice);
    assert_eq!(w["type"], "welcome", "{w}");
    // Oversized: refused, the connection stays.
    let long = "la ".repeat(200);
    eve.send(json!({ "type": "say", "text": long }));
    let e = eve.wait_for("error", 10);
    assert_eq!(error_code(&e), "too_long", "{e}");
    println!("oversized message: {e}");
    // An unknown emotion tag.
    eve.send(json!({ "type": "say", "text": "I am <happy> today" }));
    assert_eq!(error_code(&eve.wait_for("error", 10)), "bad_text");
    // A flood past the rate limit: three go through, the rest are refused.
    for i in 0..6 {
        eve.send(
            json!({ "type": "say", "text": format!("flood number {i}"), "ref": format!("f{i}") }),
        );
    }
    let mut accepted = 0;
    let mut limited = 0;
    while accepted + limited < 6 {
        let v = eve.next_not_frame().expect("an answer");
        match v["type"].as_str() {
            Some("accepted") => accepted += 1,
            Some("error") => {
                assert_eq!(error_code(&v), "rate_limited", "{v}");
                if limited == 0 {
                    println!("flood: {v}");
                }
                limited += 1;
            }
            _ => {}
        }
    }
    assert_eq!((accepted, limited), (3, 3));
    // Voice uploads: a wrong key, too long, not a WAV, a 10 GB Content-Length.
    let upload = w["upload"].as_str().expect("upload key").to_string();
    let (room_id, _) = upload.rsplit_once(':').expect("ROOM:ID:KEY");
    let post = |auth: &str, len: usize| {
        format!("POST /api/voice HTTP/1.1\r\nAuthorization: Bearer {auth}\r\nContent-Type: audio/wav\r\nContent-Length: {len}")
    };
    let short = wav(0.5);
    let (code, body, _) = http(
        addr,
        &post(&format!("{room_id}:{wrong}"), short.len()),
        &short,
    );
    assert_eq!(code, 401, "{body}");
    let long_wav = wav(2.0);
    let (code, body, _) = http(addr, &post(&upload, long_wav.len()), &long_wav);
    assert_eq!(code, 413, "{body}");
    assert!(body.contains("2.0 s"), "{body}");
    let (code, body, _) = http(addr, &post(&upload, 11), b"hello world");
    assert_eq!(code, 400, "{body}");
    let over = limits.upload_bytes + 1;
    let (code, body, _) = http(addr, &post(&upload, over), &vec![0u8; over]);
    assert_eq!(code, 413, "{body}");
    // 10 GB declared: refused at once, without reading (only 5 bytes are sent).
    for head in [
        post(&upload, 10_000_000_000),
        "POST /api/rooms HTTP/1.1\r\nContent-Type: application/json\r\nContent-Length: 10000000000"
            .to_string(),
    ] {
        let (code, body, took) = http(addr, &head, b"hello");
        println!("10 GB Content-Length: {code} {body} in {took:?}");
        assert_eq!(code, 413, "{body}");
        assert!(took < Duration::from_secs(3), "{took:?}");
    }
    // Malformed JSON: an error, and this connection closes.
    eve.send_raw(Message::Text("{\"type\": \"say\", \"text\": ".into()))
        .expect("send");
    let e = eve.wait_for("error", 10);
    assert_eq!(error_code(&e), "bad_json", "{e}");
    assert!(eve.closed_within(5));

    // Binary garbage, a frame over the size limit, an unknown type, a bad first message.
    let (mut c, _) = Client::join(addr, "lobby", &token, "Mallory", "default", voice);
    c.send_raw(Message::Binary(
        vec![0xff, 0x00, 0x13, 0x37, 0xde, 0xad].into(),
    ))
    .expect("send");
    assert_eq!(error_code(&c.wait_for("error", 10)), "binary");
    assert!(c.closed_within(5));
    let (mut c, _) = Client::join(addr, "lobby", &token, "Mallory", "default", voice);
    let _ = c.send_raw(Message::Text(
        "x".repeat(limits.ws_message_bytes + 10).into(),
    ));
    assert!(
        c.closed_within(5),
        "a frame over the limit closes the connection"
    );
    let (mut c, _) = Client::join(addr, "lobby", &token, "Mallory", "default", voice);
    c.send(json!({ "type": "sudo", "text": "rm -rf /" }));
    assert_eq!(error_code(&c.wait_for("error", 10)), "bad_message");
    assert!(c.closed_within(5));
    let mut c = Client::connect(addr);
    c.send_raw(Message::Binary(vec![1, 2, 3].into()))
        .expect("send");
    assert_eq!(error_code(&c.next_not_frame().expect("answer")), "binary");
    // Garbage on the socket that is not WebSocket at all, and a broken frame after the
    // handshake.
    let mut raw = TcpStream::connect(addr).expect("connect");
    let _ = raw.write_all(&[0x16, 0x03, 0x01, 0x02, 0x00, 0x01, 0x00, 0xfc, 0x03, 0x03]);
    drop(raw);
    let mut c = Client::connect(addr);
    let stream = c.ws.get_mut();
    let _ = stream.write_all(&[0x83, 0xfe, 0xff, 0xff, 0x00, 0x00, 0x00, 0x00]);
    assert!(
        c.closed_within(5),
        "a reserved opcode closes the connection"
    );

    // The limits on participants and rooms.
    let (_second, w2) = Client::join(addr, "lobby", &token, "Second", "default", voice);
    assert_eq!(w2["type"], "welcome", "{w2}");
    let (_third, w3) = Client::join(addr, "lobby", &token, "Third", "default", voice);
    assert_eq!(w3["type"], "welcome", "{w3}");
    let (_, full) = Client::join(addr, "lobby", &token, "Fourth", "default", voice);
    assert_eq!(error_code(&full), "room_full", "{full}");
    let create = |name: &str| {
        let body = json!({ "name": name }).to_string();
        http(
            addr,
            &format!(
                "POST /api/rooms HTTP/1.1\r\nContent-Type: application/json\r\nContent-Length: {}",
                body.len()
            ),
            body.as_bytes(),
        )
    };
    let (code, body, _) = create("second");
    assert_eq!(code, 201, "{body}");
    let made: Value = serde_json::from_str(&body).expect("json");
    assert_eq!(made["token"].as_str().map(str::len), Some(32));
    assert_ne!(made["token"], json!(token));
    let (code, body, _) = create("third");
    assert_eq!(code, 429, "{body}");
    let (code, body, _) = create("../etc");
    assert!(code == 400 || code == 429, "{code} {body}");
    let (code, body, _) = http(
        addr,
        "POST /api/rooms HTTP/1.1\r\nContent-Length: 9",
        b"not json!",
    );
    assert_eq!(code, 400, "{body}");

    // Through all of it, the one who behaved is still there and hears the flood's three
    // messages and a message of their own.
    good.send(json!({ "type": "say", "text": "I am still here <shrug>.", "ref": "good" }));
    let mut ids = Vec::new();
    let mut own = None;
    while own.is_none() {
        let v = good.next_not_frame().expect("the server is up");
        match v["type"].as_str() {
            Some("message") => {
                ids.push(v["id"].as_u64().unwrap_or(0));
                if v["from"] == welcome["you"] {
                    own = Some(v);
                }
            }
            Some("error") => panic!("the good participant got an error: {v}"),
            _ => {}
        }
    }
    let own = own.unwrap_or_default();
    assert_eq!(own["text"], "I am still here <shrug>.");
    assert_eq!(ids.len(), 4, "the flood's three and their own: {ids:?}");
    let stats = server.stats();
    println!("good participant got messages {ids:?}; server {stats:?}");
    assert!(stats.errors >= 20, "{stats:?}");
}

/// Waits until the server holds `n` connections open (a closed one frees its place a moment
/// after the client sees it close).
fn wait_until_open(server: &xsheet_chat::ChatServer, n: usize) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while server.connections() != n {
        assert!(Instant::now() < deadline, "{} open", server.connections());
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn connections_past_the_cap_are_refused_and_a_socket_that_never_joins_is_closed() {
    if !espeak_or_skip() {
        return;
    }
    let limits = Limits {
        connections: 3,
        ..Limits::default()
    };
    assert_eq!(limits.join_wait, Duration::from_secs(5), "the default wait");
    let server = serve(ChatConfig {
        limits,
        idle: false,
        ..ChatConfig::default()
    })
    .expect("serve");
    let addr = server.addr();
    let token = server.create_room("lobby").expect("room");
    // Every answer carries the same headers: the page, its scripts, the API, a 404.
    for path in [
        "/",
        "/chat.js",
        "/draw.js",
        "/api/lists",
        "/avatars/nobody/avatar.json",
    ] {
        let (text, _) = raw_http(addr, &format!("GET {path} HTTP/1.1"), b"");
        let head = text.split_once("\r\n\r\n").map_or("", |(h, _)| h);
        let head = head.to_ascii_lowercase();
        for want in [
            "x-content-type-options: nosniff",
            "referrer-policy: no-referrer",
            "content-security-policy: default-src 'none'; script-src 'self';",
        ] {
            assert!(head.contains(want), "{path} lacks {want}: {head}");
        }
    }
    // Three sockets that never join hold the cap.
    wait_until_open(&server, 0);
    let opened = Instant::now();
    let mut silent: Vec<Client> = (0..3).map(|_| Client::connect(addr)).collect();
    // Past it: a page gets 503 (or only the close), a WebSocket no handshake.
    for _ in 0..3 {
        let (code, body, _) = http(addr, "GET / HTTP/1.1", b"");
        assert!(code == 503 || code == 0, "{code} {body}");
    }
    assert!(
        tungstenite::connect(format!("ws://{addr}/ws").as_str()).is_err(),
        "a WebSocket past the cap"
    );
    // After the join wait, each silent socket gets its error and is closed.
    for c in &mut silent {
        let e = c.next_not_frame().expect("an error");
        assert_eq!(error_code(&e), "timeout", "{e}");
        assert!(c.closed_within(5));
    }
    let waited = opened.elapsed();
    println!("sockets that never joined were closed after {waited:?}");
    assert!(
        waited >= Duration::from_millis(4900) && waited < Duration::from_secs(15),
        "{waited:?}"
    );
    // Their places free, a participant who behaves joins and is heard.
    wait_until_open(&server, 0);
    let (mut good, welcome) =
        Client::join(addr, "lobby", &token, "Good", "default", "espeak/en-us");
    assert_eq!(welcome["type"], "welcome", "{welcome}");
    good.send(json!({ "type": "say", "text": "Still here." }));
    let m = good.wait_for("message", 60);
    assert_eq!(m["text"], "Still here.", "{m}");
}
