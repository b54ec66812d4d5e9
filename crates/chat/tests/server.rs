//! The chat server without a browser: the bind rule, the history a late joiner gets, one
//! speech after another on an avatar, and a voice message recognised without its text.
//!
//! The speaking tests are skipped, with a message, when eSpeak NG is not installed.

mod common;

use std::net::{IpAddr, Ipv4Addr, SocketAddr};

use common::{espeak_or_skip, http, Client};
use serde_json::json;
use xsheet_chat::{serve, ChatConfig, ChatError, Limits};

#[test]
fn a_remote_address_needs_allow_remote() {
    let any = SocketAddr::new(IpAddr::V4(Ipv4Addr::UNSPECIFIED), 0);
    let e = serve(ChatConfig {
        bind: any,
        ..ChatConfig::default()
    })
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(e.contains("not loopback"), "{e}");
    if !espeak_or_skip() {
        return;
    }
    let server = serve(ChatConfig {
        bind: any,
        allow_remote: true,
        ..ChatConfig::default()
    })
    .expect("serve with allow_remote");
    assert!(!server.addr().ip().is_loopback());
    // Room names are names, and tokens are not derived from them.
    let a = server.create_room("same").expect("room");
    assert!(matches!(
        server.create_room("same"),
        Err(ChatError::Room(_))
    ));
    assert!(matches!(
        server.create_room("../x"),
        Err(ChatError::Room(_))
    ));
    let b = server.create_room("same2").expect("room");
    assert_ne!(a, b);
    assert!(a.chars().all(|c| c.is_ascii_hexdigit()) && a.len() == 32);
}

#[test]
fn a_late_joiner_sees_recent_history_and_speech_does_not_overlap() {
    if !espeak_or_skip() {
        return;
    }
    let server = serve(ChatConfig {
        limits: Limits {
            history: 2,
            ..Limits::default()
        },
        idle: false,
        ..ChatConfig::default()
    })
    .expect("serve");
    let token = server.create_room("r").expect("room");
    let (mut ann, _) = Client::join(server.addr(), "r", &token, "Ann", "default", "espeak/en-us");
    let texts = [
        "First of all.",
        "Then a second one <question>?",
        "And the third.",
    ];
    for t in texts {
        ann.send(json!({ "type": "say", "text": t }));
    }
    let mut messages = Vec::new();
    while messages.len() < 3 {
        let m = ann.wait_for("message", 60);
        messages.push(m);
    }
    // One after another on the same avatar: each starts when the one before has ended.
    for w in messages.windows(2) {
        // The last frame of the one before is due by then.
        let end = w[0]["start_ms"].as_f64().unwrap_or(0.0)
            + 1000.0 * (w[0]["frames"].as_f64().unwrap_or(0.0) - 1.0)
                / w[0]["fps"].as_f64().unwrap_or(30.0);
        let next = w[1]["start_ms"].as_f64().unwrap_or(0.0);
        assert!(next + 1.0 >= end, "{next} starts before {end}");
    }
    let (_bob, welcome) =
        Client::join(server.addr(), "r", &token, "Bob", "default", "espeak/en-us");
    let history = welcome["history"].as_array().cloned().unwrap_or_default();
    let shown: Vec<&str> = history.iter().filter_map(|h| h["text"].as_str()).collect();
    println!("late joiner's history: {shown:?}");
    assert_eq!(shown, texts[1..]);
    assert!(history.iter().all(|h| h["name"] == "Ann"));
}

#[test]
fn a_voice_message_without_text_is_recognised() {
    if !espeak_or_skip() {
        return;
    }
    let server = serve(ChatConfig {
        idle: false,
        ..ChatConfig::default()
    })
    .expect("serve");
    let token = server.create_room("r").expect("room");
    let (mut ann, welcome) =
        Client::join(server.addr(), "r", &token, "Ann", "default", "espeak/en-us");
    let upload = welcome["upload"].as_str().expect("upload key");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let wav = std::fs::read(root.join("fixtures/love.wav")).expect("love.wav");
    let (code, body, _) = http(
        server.addr(),
        &format!(
            "POST /api/voice HTTP/1.1\r\nAuthorization: Bearer {upload}\r\nContent-Length: {}",
            wav.len()
        ),
        &wav,
    );
    assert_eq!(code, 202, "{body}");
    let m = ann.wait_for("message", 120);
    println!("recognised: {:?} ({} frames)", m["text"], m["frames"]);
    assert_eq!(m["kind"], "voice");
    let words = m["words"].as_str().unwrap_or("").to_lowercase();
    assert!(words.contains("love"), "{words}");
    assert!(m["frames"].as_u64().unwrap_or(0) > 10);
    assert!(m["audio"]
        .as_str()
        .unwrap_or("")
        .starts_with("data:audio/wav;base64,"));
}
