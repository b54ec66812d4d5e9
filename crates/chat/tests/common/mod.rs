//! A WebSocket participant and a plain HTTP client for the chat's tests.
#![allow(dead_code)]

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use tungstenite::{Message, WebSocket};

/// A participant on a WebSocket.
pub struct Client {
    pub ws: WebSocket<TcpStream>,
    /// Messages read but not yet asked for.
    pub seen: Vec<Value>,
}

impl Client {
    /// Connects to `/ws` without joining.
    pub fn connect(addr: SocketAddr) -> Client {
        let stream = TcpStream::connect(addr).expect("connect");
        stream
            .set_read_timeout(Some(Duration::from_secs(30)))
            .expect("timeout");
        let (ws, _) =
            tungstenite::client(format!("ws://{addr}/ws").as_str(), stream).expect("handshake");
        Client {
            ws,
            seen: Vec::new(),
        }
    }

    /// Sends a join and returns the first answer (a welcome or an error).
    pub fn join(
        addr: SocketAddr,
        room: &str,
        token: &str,
        name: &str,
        avatar: &str,
        voice: &str,
    ) -> (Client, Value) {
        let mut c = Client::connect(addr);
        c.send(
            json!({ "type": "join", "room": room, "token": token, "name": name,
                       "avatar": avatar, "voice": voice }),
        );
        let first = c.next_not_frame().expect("an answer to the join");
        (c, first)
    }

    pub fn send(&mut self, v: Value) {
        self.ws
            .send(Message::Text(v.to_string().into()))
            .expect("send");
    }

    pub fn send_raw(&mut self, m: Message) -> Result<(), tungstenite::Error> {
        self.ws.send(m)
    }

    /// The next message that is not a frame; `None` when the server closed.
    pub fn next_not_frame(&mut self) -> Option<Value> {
        loop {
            let v = self.next()?;
            if v["type"] != "frame" {
                return Some(v);
            }
        }
    }

    /// The next message of any kind; `None` when the server closed.
    pub fn next(&mut self) -> Option<Value> {
        if !self.seen.is_empty() {
            return Some(self.seen.remove(0));
        }
        loop {
            match self.ws.read() {
                Ok(Message::Text(t)) => {
                    return Some(serde_json::from_str(t.as_str()).expect("the server sends JSON"))
                }
                Ok(Message::Close(_)) => {}
                Ok(_) => {}
                Err(_) => return None,
            }
        }
    }

    /// Reads until a message of type `kind` (others kept in `seen`, frames dropped).
    pub fn wait_for(&mut self, kind: &str, secs: u64) -> Value {
        let deadline = Instant::now() + Duration::from_secs(secs);
        let mut kept = Vec::new();
        loop {
            assert!(Instant::now() < deadline, "no {kind} within {secs} s");
            let Some(v) = self.next() else {
                panic!("the server closed before a {kind}; kept {kept:?}");
            };
            if v["type"] == kind {
                kept.append(&mut self.seen);
                self.seen = kept;
                return v;
            }
            if v["type"] != "frame" {
                kept.push(v);
            }
        }
    }

    /// Whether the server has closed the connection (reads until it does, or `secs` pass).
    pub fn closed_within(&mut self, secs: u64) -> bool {
        let deadline = Instant::now() + Duration::from_secs(secs);
        while Instant::now() < deadline {
            match self.ws.read() {
                Ok(Message::Close(_)) => {}
                Ok(_) => {}
                Err(_) => return true,
            }
        }
        false
    }
}

/// A raw HTTP/1.1 request (`head` without the blank line) and `body`; the status and the body
/// of the answer, and how long it took.
pub fn http(addr: SocketAddr, head: &str, body: &[u8]) -> (u16, String, Duration) {
    let (text, took) = raw_http(addr, head, body);
    let code = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let body = text
        .split_once("\r\n\r\n")
        .map_or(String::new(), |(_, b)| b.to_string());
    (code, body, took)
}

/// The same request; the whole answer (status line, headers and body), and how long it took.
pub fn raw_http(addr: SocketAddr, head: &str, body: &[u8]) -> (String, Duration) {
    let t = Instant::now();
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(20)))
        .expect("timeout");
    s.write_all(format!("{head}\r\nHost: {addr}\r\nConnection: close\r\n\r\n").as_bytes())
        .expect("request");
    // The server may answer and close before the body is all sent.
    let _ = s.write_all(body);
    let mut raw = Vec::new();
    let _ = s.read_to_end(&mut raw);
    (String::from_utf8_lossy(&raw).to_string(), t.elapsed())
}

/// Whether eSpeak NG is installed; prints why the test is skipped when not.
pub fn espeak_or_skip() -> bool {
    match xsheet_tts::engine("espeak", None) {
        Ok(_) => true,
        Err(e) => {
            println!("skipped: no eSpeak NG ({e}); apt-get install espeak-ng");
            false
        }
    }
}
