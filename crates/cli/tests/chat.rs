//! `xsheet chat`, run for real: it refuses a remote address without --allow-remote, and with a
//! --room it listens on loopback, prints the room's link with its token, and serves the page.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::Duration;

#[test]
fn a_remote_address_is_refused_without_the_flag() {
    let out = Command::new(env!("CARGO_BIN_EXE_xsheet"))
        .args(["chat", "--bind", "0.0.0.0:0"])
        .output()
        .expect("run xsheet");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not loopback") && err.contains("allow_remote"),
        "{err}"
    );
}

#[test]
fn chat_prints_the_rooms_link_and_serves_the_page() {
    if Command::new("sh")
        .args(["-c", "command -v espeak-ng"])
        .output()
        .map_or(true, |o| !o.status.success())
    {
        eprintln!("skipping: espeak-ng is not installed");
        return;
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_xsheet"))
        .args([
            "chat",
            "--bind",
            "127.0.0.1:0",
            "--room",
            "lobby",
            "--engine",
            "espeak",
            "--avatar",
            "default",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("run xsheet chat");
    let out = child.stdout.take().expect("stdout");
    let mut link = None;
    for line in BufReader::new(out).lines().map_while(Result::ok) {
        if let Some(rest) = line.strip_prefix("room lobby: ") {
            link = Some(rest.to_string());
            break;
        }
    }
    let link = link.expect("a room link");
    // http://127.0.0.1:PORT/#room=lobby&token=<32 hex digits>
    let (base, token) = link
        .split_once("#room=lobby&token=")
        .expect("link with token");
    assert_eq!(token.len(), 32, "{link}");
    assert!(token.chars().all(|c| c.is_ascii_hexdigit()), "{link}");
    let addr = base
        .strip_prefix("http://")
        .and_then(|a| a.strip_suffix('/'))
        .expect("address");
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    write!(
        s,
        "GET / HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .expect("request");
    let mut page = String::new();
    let _ = s.read_to_string(&mut page);
    let _ = child.kill();
    let _ = child.wait();
    assert!(page.starts_with("HTTP/1.1 200"), "{page}");
    assert!(page
        .to_lowercase()
        .contains("content-security-policy: default-src 'none'"));
    assert!(page.contains("<script src=\"/chat.js\">"), "{page}");
}
