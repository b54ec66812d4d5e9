//! The view server without a browser: its routes, the bind rule, and the WebSocket messages.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use serde_json::Value;
use xsheet_avatar::{raster, Avatar, Pose};
use xsheet_core::{Animation, Emotion, Eyes, Frame, Key, Phone};
use xsheet_render::{DrawOptions, Drawer, IdleKind};
use xsheet_view::{play_paced, serve, ViewConfig, ViewServer};

/// The default avatar, loaded once for every test here.
fn avatar() -> Arc<Avatar> {
    static AVATAR: OnceLock<Arc<Avatar>> = OnceLock::new();
    AVATAR
        .get_or_init(|| {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/avatars/default");
            Arc::new(Avatar::load(&dir).expect("default avatar"))
        })
        .clone()
}

/// A plain HTTP/1.1 GET: the status code and the body.
fn get(addr: SocketAddr, path: &str) -> (u16, Vec<u8>) {
    let (code, _, body) = fetch(addr, path);
    assert_ne!(code, 0, "no answer to {path}");
    (code, body)
}

/// A plain HTTP/1.1 GET: the status code, the head (status line and headers) and the body;
/// status 0 when the server closed without an answer (past its cap).
fn fetch(addr: SocketAddr, path: &str) -> (u16, String, Vec<u8>) {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    let mut raw = Vec::new();
    // A refused connection may be closed before the request is written or read.
    let _ = write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    );
    let _ = s.read_to_end(&mut raw);
    let Some(split) = raw.windows(4).position(|w| w == b"\r\n\r\n") else {
        return (0, String::new(), Vec::new());
    };
    let head = String::from_utf8_lossy(&raw[..split]).to_string();
    let code = head
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .expect("status");
    let mut body = raw[split + 4..].to_vec();
    if head
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked")
    {
        body = unchunk(&body);
    }
    (code, head, body)
}

fn unchunk(mut data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    while let Some(end) = data.windows(2).position(|w| w == b"\r\n") {
        let size = usize::from_str_radix(String::from_utf8_lossy(&data[..end]).trim(), 16)
            .expect("chunk size");
        if size == 0 {
            break;
        }
        out.extend_from_slice(&data[end + 2..end + 2 + size]);
        data = &data[end + 2 + size + 2..];
    }
    out
}

fn server() -> ViewServer {
    serve(ViewConfig::new(avatar(), 30.0)).expect("serve")
}

/// "I love you" (fixtures/love.segs), its closing pause held until `until` seconds.
fn love(until: f64) -> Animation {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut cuts = xsheet_cuts::read_file(
        &root.join("fixtures/love.segs"),
        None,
        &xsheet_cuts::ReadOptions::default(),
    )
    .expect("love.segs")
    .cuts;
    if let Some(last) = cuts.phones.last_mut() {
        last.end = last.end.max(until);
    }
    xsheet_rules::animate(&cuts, &xsheet_rules::Config::default()).expect("animate")
}

/// A pause frame, eyes open, no emotion: the avatar at rest, where idle motions show.
fn rest(index: u32) -> Frame {
    let k = Key::new(1).expect("key");
    Frame {
        index,
        from: k,
        to: k,
        offset: 0,
        phone: Phone::Pau,
        phone_index: 0,
        eyes: Eyes::Open,
        emotion: None,
    }
}

#[test]
fn serves_the_page_the_avatar_and_every_picture() {
    let server = server();
    assert!(server.addr().ip().is_loopback());
    let addr = server.addr();
    let (code, page) = get(addr, "/");
    assert_eq!(code, 200);
    // The page's script is a file of its own, for the Content Security Policy.
    assert!(String::from_utf8_lossy(&page).contains("<script src=\"/view.js\">"));
    let (code, script) = get(addr, "/view.js");
    assert_eq!(code, 200);
    assert!(String::from_utf8_lossy(&script).contains("window.xsheetView"));
    let (code, info) = get(addr, "/avatar.json");
    assert_eq!(code, 200);
    let info: Value = serde_json::from_slice(&info).expect("json");
    assert_eq!(info["name"], "default");
    assert_eq!(info["size"], serde_json::json!([256, 256]));
    let mut paths: Vec<String> = (1..=8).map(|k| format!("/key/{k}.png")).collect();
    for a in 1..=8 {
        for b in a + 1..=8 {
            paths.push(format!("/strip/{a}-{b}.png"));
        }
    }
    for p in info["poses"].as_array().expect("poses") {
        paths.push(format!("/eyes/{}.png", p.as_str().expect("pose")));
    }
    assert_eq!(paths.len(), 8 + 28 + 13);
    for p in &paths {
        let (code, body) = get(addr, p);
        assert_eq!(code, 200, "{p}");
        assert!(body.starts_with(b"\x89PNG"), "{p}");
    }
    assert_eq!(get(addr, "/strip/2-1.png").0, 404);
    assert_eq!(get(addr, "/key/../avatar.toml").0, 404);
}

#[test]
fn refuses_a_remote_bind_unless_allowed() {
    let mut config = ViewConfig::new(avatar(), 30.0);
    config.bind = "0.0.0.0:0".parse().expect("addr");
    let err = serve(config.clone()).expect_err("refused");
    assert!(err.to_string().contains("allow_remote"), "{err}");
    config.allow_remote = true;
    let server = serve(config).expect("allowed");
    assert!(server.addr().ip().is_unspecified());
}

#[test]
fn the_websocket_pushes_every_frame_paced() {
    let server = server();
    let url = format!("ws://{}/ws", server.addr());
    let (mut ws, _) = tungstenite::connect(url.as_str()).expect("ws");
    let first = ws.read().expect("sync");
    let sync: Value = serde_json::from_str(first.to_text().expect("text")).expect("json");
    assert!(sync["sync"].as_f64().is_some(), "{sync}");
    assert!(sync["delay_d_ms"].is_null(), "no D stated: {sync}");
    // Long enough for idle motions on the closing pause.
    let animation = love(4.5);
    let avatar = avatar();
    let drawer = Drawer::new(&avatar, animation.fps, DrawOptions::default());
    let sender = server.sender();
    let delivered = play_paced(&animation, &sender, Duration::from_millis(50));
    assert_eq!(delivered, animation.frames.len());
    let mut idle_frames = 0;
    let mut min_lead = f64::INFINITY;
    for frame in &animation.frames {
        let msg = ws.read().expect("frame");
        let v: Value = serde_json::from_str(msg.to_text().expect("text")).expect("json");
        assert_eq!(v["frame"], frame.index);
        assert_eq!(v["from"], frame.from.get());
        assert_eq!(v["to"], frame.to.get());
        assert_eq!(v["offset"], frame.offset);
        assert_eq!(v["eyes"], frame.eyes.name());
        assert_eq!(v["emotion"].as_str(), frame.emotion.map(|e| e.name()));
        // Pushed 50 ms ahead of its time: never earlier, and still ahead however late the
        // (shared, loaded) machine let the pusher run. How close to 50 it came is printed, not
        // asserted: a timing figure, not behaviour.
        let lead = v["lead_ms"].as_f64().expect("lead");
        assert!(lead > 0.0 && lead <= 50.5, "lead {lead}");
        min_lead = min_lead.min(lead);
        // The pose and the idle motion are the offline renderer's.
        assert_eq!(
            v["pose"],
            drawer.pose(frame).name(),
            "frame {}",
            frame.index
        );
        match drawer.idle_at(frame) {
            None => assert!(v["idle"].is_null(), "{v}"),
            Some(idle) => {
                let phase = v["idle"]["phase"].as_f64().expect("phase");
                assert!((phase - f64::from(idle.phase)).abs() < 1e-3, "{v}");
                let kind = match idle.kind {
                    IdleKind::GlanceLeft => "glance_left",
                    IdleKind::GlanceRight => "glance_right",
                    IdleKind::Shrug => "shrug",
                };
                assert_eq!(v["idle"]["kind"], kind, "{v}");
                idle_frames += 1;
            }
        }
    }
    assert!(idle_frames > 0, "no idle motion in the closing pause");
    eprintln!("frames pushed 50 ms ahead arrived at least {min_lead:.1} ms ahead");
    assert_eq!(server.last_sent(), Some(animation.frames.len() as u32 - 1));
    // Absolute deadlines: frame i went out at i/fps after the first, within a few ms.
    let times = server.sent_times();
    let t0 = times[0].1;
    for (i, at) in &times {
        let want = f64::from(*i) / animation.fps;
        let got = (*at - t0).as_secs_f64();
        assert!(
            (got - want).abs() < 0.01,
            "frame {i} sent at {got}, not {want}"
        );
    }
    assert_eq!(server.dropped(), 0);
}

#[test]
fn stopping_closes_open_websockets() {
    let server = server();
    let url = format!("ws://{}/ws", server.addr());
    let (mut ws, _) = tungstenite::connect(url.as_str()).expect("ws");
    ws.read().expect("sync");
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        server.stop();
        let _ = done_tx.send(());
    });
    done_rx
        .recv_timeout(Duration::from_secs(10))
        .expect("the server stopped with a page connected");
    drop(ws);
}

#[test]
fn the_hello_states_the_delay_d() {
    let mut config = ViewConfig::new(avatar(), 30.0).with_delay(Duration::from_millis(150));
    assert_eq!(config.delay, Some(Duration::from_millis(150)));
    config.draw.idle = false;
    let server = serve(config).expect("serve");
    assert_eq!(server.delay(), Some(Duration::from_millis(150)));
    // Idle motions off in the options: none is sent.
    assert!((0..30 * 60).all(|i| server.idle_at(&rest(i)).is_none()));
    let url = format!("ws://{}/ws", server.addr());
    let (mut ws, _) = tungstenite::connect(url.as_str()).expect("ws");
    let hello: Value =
        serde_json::from_str(ws.read().expect("hello").to_text().expect("text")).expect("json");
    assert_eq!(hello["delay_d_ms"], 150.0, "{hello}");
    assert_eq!(hello["fps"], 30.0, "{hello}");
}

/// Moves `img` up by `dy` rows, the bottom row repeated: what the renderer does for a shrug.
fn lifted(img: &image::RgbaImage, dy: u32) -> image::RgbaImage {
    let (w, h) = img.dimensions();
    image::RgbaImage::from_fn(w, h, |x, y| *img.get_pixel(x, (y + dy).min(h - 1)))
}

#[test]
fn idle_motions_are_the_renderers_to_the_pixel() {
    let avatar = avatar();
    let fps = 30.0;
    let server = server();
    let drawer = Drawer::new(&avatar, fps, DrawOptions::default());
    let (mut shrugs, mut glances) = (0, 0);
    // One drawing per distinct look (kind and lift), to keep the test quick.
    let mut compared = std::collections::HashSet::new();
    for index in 0..30 * 60 {
        let frame = rest(index);
        let shown = server.idle_at(&frame);
        assert_eq!(
            shown.map(|s| s.idle),
            drawer.idle_at(&frame),
            "frame {index}"
        );
        let Some(shown) = shown else { continue };
        let pose = match shown.idle.kind {
            IdleKind::Shrug => {
                shrugs += 1;
                assert!(shown.lift_px <= 8, "{shown:?}");
                Pose::Emotion(Emotion::Shrug)
            }
            IdleKind::GlanceLeft => {
                glances += 1;
                assert_eq!(shown.lift_px, 0);
                Pose::GlanceLeft
            }
            IdleKind::GlanceRight => {
                glances += 1;
                assert_eq!(shown.lift_px, 0);
                Pose::GlanceRight
            }
        };
        if !compared.insert((pose.name(), shown.lift_px)) {
            continue;
        }
        // The mouth, the layer the pose names, lifted by what the page is told.
        let rendered = drawer.draw(&frame);
        let mut expected = avatar.image(frame.image()).clone();
        raster::over(&mut expected, avatar.pose(pose).expect("pose"));
        let expected = lifted(&expected, shown.lift_px);
        assert!(
            rendered == expected,
            "frame {index}: {shown:?} is not drawn as the renderer draws it"
        );
    }
    assert!(
        shrugs > 0 && glances > 0,
        "{shrugs} shrugs, {glances} glances"
    );
    assert!(
        compared.iter().any(|(_, lift)| *lift >= 7),
        "no full shrug compared: {compared:?}"
    );
}

#[test]
fn every_answer_carries_the_security_headers_and_the_page_no_inline_script() {
    let server = server();
    let addr = server.addr();
    for path in [
        "/",
        "/view.js",
        "/draw.js",
        "/avatar.json",
        "/key/1.png",
        "/key/9.png",
    ] {
        let (code, head, _) = fetch(addr, path);
        let head = head.to_ascii_lowercase();
        assert!(code == 200 || path == "/key/9.png", "{path}: {code}");
        for want in [
            "x-content-type-options: nosniff",
            "referrer-policy: no-referrer",
            "content-security-policy: default-src 'none'; script-src 'self';",
        ] {
            assert!(head.contains(want), "{path} lacks {want}: {head}");
        }
    }
    let (_, _, page) = fetch(addr, "/");
    let page = String::from_utf8_lossy(&page);
    let scripts: Vec<&str> = page.split("<script").skip(1).collect();
    assert_eq!(scripts.len(), 2, "{page}");
    assert!(
        scripts.iter().all(|s| s.starts_with(" src=\"/")),
        "an inline script: {page}"
    );
    let handler = page.split_whitespace().find(|w| {
        w.strip_prefix("on")
            .and_then(|w| w.split_once('='))
            .is_some_and(|(name, _)| {
                !name.is_empty() && name.chars().all(|c| c.is_ascii_lowercase())
            })
    });
    assert!(handler.is_none(), "an inline event handler: {handler:?}");
}

/// Waits until the server holds `n` connections open (a closed one frees its place a moment
/// after the client sees it close).
fn wait_for_connections(server: &ViewServer, n: usize) {
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while server.connections() != n {
        assert!(
            std::time::Instant::now() < deadline,
            "{} connections open, not {n}",
            server.connections()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Reads what the server says on a connection it refused: its 503, or nothing but the close.
fn refused(mut s: TcpStream) -> String {
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    let mut raw = Vec::new();
    let _ = s.read_to_end(&mut raw);
    String::from_utf8_lossy(&raw).to_string()
}

#[test]
fn connections_past_the_cap_are_refused_and_the_server_goes_on() {
    let mut config = ViewConfig::new(avatar(), 30.0);
    config.max_connections = 4;
    let server = serve(config).expect("serve");
    let addr = server.addr();
    // Three connections that say nothing and a page's WebSocket: the cap is reached.
    let mut idle: Vec<TcpStream> = (0..3)
        .map(|_| TcpStream::connect(addr).expect("connect"))
        .collect();
    let url = format!("ws://{addr}/ws");
    let (mut ws, _) = tungstenite::connect(url.as_str()).expect("ws");
    ws.read().expect("hello");
    wait_for_connections(&server, 4);
    // Past the cap: a connection gets a 503 and is closed, again and again; a request too (or
    // no answer, when the close comes before the answer is read); a WebSocket handshake fails.
    for _ in 0..3 {
        let answer = refused(TcpStream::connect(addr).expect("connect"));
        assert!(answer.starts_with("HTTP/1.1 503 "), "{answer}");
        assert!(answer.contains("too many open connections"), "{answer}");
    }
    let (code, _, _) = fetch(addr, "/");
    assert!(code == 503 || code == 0, "{code}");
    assert!(
        tungstenite::connect(url.as_str()).is_err(),
        "a WebSocket past the cap"
    );
    // The WebSocket held its place throughout, and still gets frames.
    let sender = server.sender();
    assert!(sender.push(rest(0), sender.now()));
    let v: Value =
        serde_json::from_str(ws.read().expect("frame").to_text().expect("text")).expect("json");
    assert_eq!(v["frame"], 0, "{v}");
    // Once the others close, a well-behaved client gets its page again.
    idle.clear();
    drop(ws);
    wait_for_connections(&server, 0);
    let (code, page) = get(addr, "/");
    assert_eq!(code, 200);
    assert!(String::from_utf8_lossy(&page).contains("/view.js"));
    // All four places are free again, and the fifth is refused again.
    wait_for_connections(&server, 0);
    let held: Vec<TcpStream> = (0..4)
        .map(|_| TcpStream::connect(addr).expect("connect"))
        .collect();
    wait_for_connections(&server, 4);
    let answer = refused(TcpStream::connect(addr).expect("connect"));
    assert!(answer.starts_with("HTTP/1.1 503 "), "{answer}");
    drop(held);
}
