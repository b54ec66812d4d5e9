//! The live view: a small HTTP server that shows an avatar in a browser page, frame by frame, as
//! the frames are pushed to it.
//!
//! [`serve`] starts an axum server on a tokio runtime of its own thread, so callers stay
//! synchronous. It serves the page (`/`), the avatar's description (`/avatar.json`), every
//! picture of the avatar (`/key/{k}.png`, `/strip/{a}-{b}.png`, `/eyes/{pose}.png`, encoded
//! once from the loaded [`Avatar`]) and a WebSocket (`/ws`) that pushes one JSON message per
//! frame to every connected page. Frames come in through a [`FrameSender`]
//! ([`ViewServer::sender`]), from any thread; [`play_paced`] pushes a whole animation at
//! real-time pace.
//!
//! The WebSocket messages: first `{"sync": now_ms}` (the stream clock when the page connected),
//! then one per frame:
//!
//! ```text
//! {"frame": 12, "from": 1, "to": 8, "offset": 3, "eyes": "open", "emotion": null,
//!  "time": 0.5, "due_ms": 612.0, "delay_ms": 100.0}
//! ```
//!
//! `due_ms` is when the frame should be drawn, in milliseconds of the stream clock (started by
//! [`serve`]); `delay_ms` is how far ahead of that the frame was pushed.

use std::collections::HashMap;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::atomic::{AtomicI64, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use tokio::sync::{broadcast, watch};
use xsheet_avatar::manifest::strip_pairs;
use xsheet_avatar::{raster, Avatar, Png, Pose};
use xsheet_core::{Animation, Error, Frame, Key, Location, STRIP_LEN};

/// The page, embedded.
const PAGE: &str = include_str!("page.html");

/// How the view is served.
#[derive(Debug, Clone)]
pub struct ViewConfig {
    /// The avatar to show.
    pub avatar: Arc<Avatar>,
    /// Frames per second of the frames that will be pushed.
    pub fps: f64,
    /// Where to listen; 127.0.0.1 on a free port by default.
    pub bind: SocketAddr,
    /// Allow a bind address other than loopback (a warning is printed on stderr).
    pub allow_remote: bool,
    /// How many frames a slow page may fall behind before it loses the oldest ones.
    pub queue: usize,
}

impl ViewConfig {
    /// The defaults for an avatar at `fps`: 127.0.0.1 on a free port, a queue of 256 frames.
    pub fn new(avatar: Arc<Avatar>, fps: f64) -> ViewConfig {
        ViewConfig {
            avatar,
            fps,
            bind: SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 0),
            allow_remote: false,
            queue: 256,
        }
    }
}

/// What the server and every [`FrameSender`] share.
#[derive(Debug)]
struct Shared {
    start: Instant,
    fps: f64,
    tx: broadcast::Sender<Arc<str>>,
    /// The last frame number sent, or -1.
    last_sent: AtomicI64,
    /// Frame number and stream time of every send.
    sent: Mutex<Vec<(u32, Duration)>>,
    /// Frames that a page lost because it fell behind, or pushed while no page listened.
    dropped: AtomicU64,
    clients: AtomicUsize,
}

/// A handle to push frames to the view, from any thread. Cheap to clone.
#[derive(Debug, Clone)]
pub struct FrameSender {
    shared: Arc<Shared>,
}

impl FrameSender {
    /// The stream clock: the time since [`serve`] started the server.
    pub fn now(&self) -> Duration {
        self.shared.start.elapsed()
    }

    /// Sends a frame to every connected page, to be drawn at `due` on the stream clock
    /// ([`FrameSender::now`]). Never blocks: a page that has fallen `queue` frames behind loses
    /// its oldest ones, and a frame pushed while no page is connected is lost; both are counted
    /// ([`ViewServer::dropped`]). Returns whether any page was connected.
    pub fn push(&self, frame: Frame, due: Duration) -> bool {
        let now = self.now();
        let message = frame_message(&frame, self.shared.fps, due, now);
        let sent = self.shared.tx.send(Arc::from(message)).is_ok();
        if !sent {
            self.shared.dropped.fetch_add(1, Ordering::Relaxed);
        }
        self.shared
            .last_sent
            .store(i64::from(frame.index), Ordering::SeqCst);
        if let Ok(mut v) = self.shared.sent.lock() {
            v.push((frame.index, now));
        }
        sent
    }
}

/// The JSON message of one frame.
fn frame_message(frame: &Frame, fps: f64, due: Duration, now: Duration) -> String {
    let due_ms = due.as_secs_f64() * 1000.0;
    let delay_ms = due_ms - now.as_secs_f64() * 1000.0;
    serde_json::json!({
        "frame": frame.index,
        "from": frame.from.get(),
        "to": frame.to.get(),
        "offset": frame.offset,
        "eyes": frame.eyes.name(),
        "emotion": frame.emotion.map(|e| e.name()),
        "time": frame.time(fps),
        "due_ms": (due_ms * 1000.0).round() / 1000.0,
        "delay_ms": (delay_ms * 1000.0).round() / 1000.0,
    })
    .to_string()
}

/// A running view server. Dropping it stops the server and waits for its thread.
#[derive(Debug)]
pub struct ViewServer {
    addr: SocketAddr,
    shared: Arc<Shared>,
    stop: Option<watch::Sender<bool>>,
    thread: Option<JoinHandle<()>>,
}

impl ViewServer {
    /// The address the server listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address, `http://ADDR/`.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// A handle to push frames from any thread.
    pub fn sender(&self) -> FrameSender {
        FrameSender {
            shared: self.shared.clone(),
        }
    }

    /// The number of the last frame pushed, if any.
    pub fn last_sent(&self) -> Option<u32> {
        u32::try_from(self.shared.last_sent.load(Ordering::SeqCst)).ok()
    }

    /// Every frame pushed so far, with the stream time it was sent at.
    pub fn sent_times(&self) -> Vec<(u32, Duration)> {
        self.shared
            .sent
            .lock()
            .map(|v| v.clone())
            .unwrap_or_default()
    }

    /// Frames lost: pushed while no page was connected, or dropped for a page too far behind.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// The number of pages connected to `/ws`.
    pub fn clients(&self) -> usize {
        self.shared.clients.load(Ordering::SeqCst)
    }

    /// Stops the server and waits for its thread.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(true);
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for ViewServer {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// What the routes read.
#[derive(Debug)]
struct App {
    shared: Arc<Shared>,
    /// `/avatar.json`.
    info: String,
    /// Every picture, by path without the leading slash: `key/1.png`, `strip/1-2.png`, …
    files: HashMap<String, Vec<u8>>,
    /// Turns true when the server stops: open WebSockets close then.
    stop: watch::Receiver<bool>,
}

fn io(e: std::io::Error) -> Error {
    Error::Io {
        at: Location::default(),
        source: e,
    }
}

/// Encodes every picture of the avatar as PNG, by its path on the server.
fn encode_avatar(avatar: &Avatar) -> Result<HashMap<String, Vec<u8>>, Error> {
    let mut files = HashMap::new();
    for k in Key::all() {
        files.insert(
            format!("key/{k}.png"),
            raster::encode_png(avatar.key(k), Png::Fast)?,
        );
    }
    for (a, b) in strip_pairs() {
        let frames: Vec<_> = (0..STRIP_LEN)
            .map(|i| avatar.strip(a, b, i).clone())
            .collect();
        files.insert(
            format!("strip/{a}-{b}.png"),
            raster::encode_png(&raster::join_strip(&frames), Png::Fast)?,
        );
    }
    for pose in Pose::all() {
        if let Some(img) = avatar.pose(pose) {
            files.insert(
                format!("eyes/{pose}.png"),
                raster::encode_png(img, Png::Fast)?,
            );
        }
    }
    Ok(files)
}

/// Starts the view server on its own thread and returns once it listens.
///
/// The bind address must be loopback unless `allow_remote` is set; with it, a warning is printed
/// on stderr (the view has no authentication).
pub fn serve(config: ViewConfig) -> Result<ViewServer, Error> {
    if !(config.fps.is_finite() && config.fps > 0.0) {
        return Err(Error::Config(format!(
            "view: fps must be positive, not {}",
            config.fps
        )));
    }
    if !config.bind.ip().is_loopback() && !config.allow_remote {
        return Err(Error::Config(format!(
            "view: refusing to listen on {} (not loopback) without allow_remote",
            config.bind
        )));
    }
    let avatar = &config.avatar;
    let (w, h) = avatar.size();
    let poses: Vec<&str> = Pose::all()
        .filter(|p| avatar.pose(*p).is_some())
        .map(|p| p.name())
        .collect();
    let info = serde_json::json!({
        "name": avatar.name(),
        "size": [w, h],
        "fps": config.fps,
        "strip_len": STRIP_LEN,
        "poses": poses,
    })
    .to_string();
    let files = encode_avatar(avatar)?;
    let listener = std::net::TcpListener::bind(config.bind).map_err(io)?;
    listener.set_nonblocking(true).map_err(io)?;
    let addr = listener.local_addr().map_err(io)?;
    if !addr.ip().is_loopback() {
        eprintln!(
            "warning: the live view listens on {addr}, reachable from other machines, with no authentication"
        );
    }
    let (tx, _) = broadcast::channel(config.queue.max(1));
    let shared = Arc::new(Shared {
        start: Instant::now(),
        fps: config.fps,
        tx,
        last_sent: AtomicI64::new(-1),
        sent: Mutex::new(Vec::new()),
        dropped: AtomicU64::new(0),
        clients: AtomicUsize::new(0),
    });
    let (stop_tx, mut stop_rx) = watch::channel(false);
    let app = Arc::new(App {
        shared: shared.clone(),
        info,
        files,
        stop: stop_rx.clone(),
    });
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("xsheet-view")
        .enable_all()
        .build()
        .map_err(io)?;
    let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(), std::io::Error>>();
    let thread = std::thread::Builder::new()
        .name("xsheet-view".into())
        .spawn(move || {
            runtime.block_on(async move {
                let listener = match tokio::net::TcpListener::from_std(listener) {
                    Ok(l) => {
                        let _ = ready_tx.send(Ok(()));
                        l
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                let router = Router::new()
                    .route("/", get(page))
                    .route("/avatar.json", get(avatar_json))
                    .route("/key/{file}", get(key_file))
                    .route("/strip/{file}", get(strip_file))
                    .route("/eyes/{file}", get(eyes_file))
                    .route("/ws", get(ws))
                    .with_state(app);
                let _ = axum::serve(listener, router)
                    .with_graceful_shutdown(async move {
                        let _ = stop_rx.wait_for(|stop| *stop).await;
                    })
                    .await;
            });
        })
        .map_err(io)?;
    match ready_rx.recv() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(io(e)),
        Err(_) => {
            return Err(Error::Config(
                "view: the server thread did not start".into(),
            ));
        }
    }
    Ok(ViewServer {
        addr,
        shared,
        stop: Some(stop_tx),
        thread: Some(thread),
    })
}

async fn page() -> Html<&'static str> {
    Html(PAGE)
}

async fn avatar_json(State(app): State<Arc<App>>) -> Response {
    (
        [(header::CONTENT_TYPE, "application/json")],
        app.info.clone(),
    )
        .into_response()
}

fn picture(app: &App, dir: &str, file: &str) -> Response {
    match app.files.get(&format!("{dir}/{file}")) {
        Some(bytes) => (
            [
                (header::CONTENT_TYPE, "image/png"),
                (header::CACHE_CONTROL, "max-age=3600"),
            ],
            bytes.clone(),
        )
            .into_response(),
        None => (StatusCode::NOT_FOUND, "no such picture").into_response(),
    }
}

async fn key_file(State(app): State<Arc<App>>, Path(file): Path<String>) -> Response {
    picture(&app, "key", &file)
}

async fn strip_file(State(app): State<Arc<App>>, Path(file): Path<String>) -> Response {
    picture(&app, "strip", &file)
}

async fn eyes_file(State(app): State<Arc<App>>, Path(file): Path<String>) -> Response {
    picture(&app, "eyes", &file)
}

async fn ws(State(app): State<Arc<App>>, upgrade: WebSocketUpgrade) -> Response {
    upgrade.on_upgrade(move |socket| stream(app, socket))
}

/// One page's WebSocket: the sync message, then every frame pushed until either side closes.
async fn stream(app: Arc<App>, mut socket: WebSocket) {
    let shared = &app.shared;
    let mut rx = shared.tx.subscribe();
    let mut stop = app.stop.clone();
    let now_ms = shared.start.elapsed().as_secs_f64() * 1000.0;
    let hello = serde_json::json!({ "sync": now_ms, "fps": shared.fps }).to_string();
    if socket.send(Message::Text(hello.into())).await.is_err() {
        return;
    }
    shared.clients.fetch_add(1, Ordering::SeqCst);
    loop {
        tokio::select! {
            got = rx.recv() => match got {
                Ok(text) => {
                    if socket.send(Message::Text(text.as_ref().into())).await.is_err() {
                        break;
                    }
                }
                Err(broadcast::error::RecvError::Lagged(n)) => {
                    shared.dropped.fetch_add(n, Ordering::Relaxed);
                }
                Err(broadcast::error::RecvError::Closed) => break,
            },
            _ = stop.changed() => {
                let _ = socket.send(Message::Close(None)).await;
                break;
            }
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                Some(Ok(_)) => {}
            },
        }
    }
    shared.clients.fetch_sub(1, Ordering::SeqCst);
}

/// Pushes every frame of `animation` at real-time pace: frame `i` at `start + i / fps` (absolute
/// deadlines, so sleeping late never adds up), to be drawn `delay` after it is pushed. Blocks
/// until the last frame is pushed; returns how many frames reached at least one page.
pub fn play_paced(animation: &Animation, sender: &FrameSender, delay: Duration) -> usize {
    let start = Instant::now();
    let base = sender.now();
    let mut delivered = 0;
    for frame in &animation.frames {
        let at = Duration::from_secs_f64(frame.time(animation.fps).max(0.0));
        let deadline = start + at;
        let now = Instant::now();
        if deadline > now {
            std::thread::sleep(deadline - now);
        }
        if sender.push(*frame, base + at + delay) {
            delivered += 1;
        }
    }
    delivered
}

#[cfg(test)]
mod tests {
    use super::*;
    use xsheet_core::{Emotion, Eyes, Phone};

    fn key(n: u8) -> Key {
        Key::new(n).expect("key")
    }

    #[test]
    fn frame_messages_carry_every_field() {
        let frame = Frame {
            index: 12,
            from: key(8),
            to: key(2),
            offset: 3,
            phone: Phone::from_arpabet("aa").expect("phone"),
            phone_index: 4,
            eyes: Eyes::Half,
            emotion: Some(Emotion::Love),
        };
        let text = frame_message(
            &frame,
            24.0,
            Duration::from_millis(600),
            Duration::from_millis(500),
        );
        let v: serde_json::Value = serde_json::from_str(&text).expect("json");
        assert_eq!(v["frame"], 12);
        assert_eq!(v["from"], 8);
        assert_eq!(v["to"], 2);
        assert_eq!(v["offset"], 3);
        assert_eq!(v["eyes"], "half");
        assert_eq!(v["emotion"], "love");
        assert_eq!(v["time"], 0.5);
        assert_eq!(v["due_ms"], 600.0);
        assert_eq!(v["delay_ms"], 100.0);
    }
}
