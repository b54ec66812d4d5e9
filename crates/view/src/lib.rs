//! The live view: a small HTTP server that shows an avatar in a browser page, frame by frame, as
//! the frames are pushed to it.
//!
//! [`serve`] starts an axum server on a tokio runtime of its own thread ([`http::start`], the
//! bootstrap the chat uses too), so callers stay synchronous. It serves the page (`/` and its
//! script `/view.js`), the avatar's description (`/avatar.json`), every
//! picture of the avatar (`/key/{k}.png`, `/strip/{a}-{b}.png`, `/eyes/{pose}.png`, encoded
//! once from the loaded [`Avatar`]) and a WebSocket (`/ws`) that pushes one JSON message per
//! frame to every connected page. Frames come in through a [`FrameSender`]
//! ([`ViewServer::sender`]), from any thread; [`play_paced`] pushes a whole animation at
//! real-time pace.
//!
//! The WebSocket messages: first a hello,
//!
//! ```text
//! {"sync": 1834.5, "fps": 30.0, "delay_d_ms": 150.0}
//! ```
//!
//! - `sync`: the stream clock (milliseconds since [`serve`] started) when the page connected;
//! - `fps`: the frame rate of the frames to come;
//! - `delay_d_ms`: the pipeline's fixed delay D between the audio and the mouth, as stated with
//!   [`ViewConfig::with_delay`] (the live engine emits frame n when its audio is D old), or
//!   `null` when none was stated (offline playback). The page shows it as "delay D = 150 ms".
//!
//! then one message per frame:
//!
//! ```text
//! {"frame": 120, "from": 1, "to": 1, "offset": 0, "eyes": "open", "emotion": null,
//!  "pose": "shrug", "idle": {"kind": "shrug", "phase": 0.5, "lift_px": 8},
//!  "time": 4.0, "due_ms": 4612.0, "lead_ms": 0.0}
//! ```
//!
//! - `frame`, `from`, `to`, `offset`, `eyes`, `emotion`: the [`Frame`] (keys 1 to 8, the
//!   offset in the strip from `from` to `to`, the eyes as [`xsheet_core::Eyes::name`], the
//!   emotion's name or `null`);
//! - `pose`: the eyes/brows layer to draw over the mouth, an `eyes/{pose}.png` of the avatar:
//!   the offline renderer's choice ([`xsheet_render::Drawer::pose`]: emotion, then blink, then
//!   idle glance or shrug, else `open`), so the page and a render draw the same face;
//! - `idle`: the idle motion that shows on this frame, or `null`, from the render crate's own
//!   schedule ([`xsheet_render::Drawer::idle_at`], [`xsheet_render::idle_motion`]): `kind` is
//!   `glance_left`, `glance_right` or `shrug`, `phase` how far through it the frame is (0 to
//!   1), and `lift_px` how many whole pixels the whole picture is moved up (a shrug lifts the
//!   head by `sin(π·phase) × shrug_lift × height`, rounded; 0 for a glance, whose look is all
//!   in its pose);
//! - `time`: the frame's time in the animation, in seconds (`frame / fps`);
//! - `due_ms`: when the page should draw the frame, in milliseconds of the stream clock;
//! - `lead_ms`: how far ahead of `due_ms` the frame was pushed (about 0 for live frames, which
//!   go out at their deadline; this is not D).
//!
//! The page keeps what it did in `window.xsheetView` (read by the tests): `delayDMs` (D as
//! received), `leadMs`, `lastDrawnFrame`, `drawn`, `late` (frames drawn more than a frame period
//! after their due time), `dropped` (frame numbers it never received), `lastIdle` (the last idle
//! motion drawn: `frame`, `kind`, `phase`, `liftPx`, `pose`) and `idleDrawn` (how many frames it
//! drew with an idle motion).

use std::collections::HashMap;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::atomic::{AtomicI64, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use tokio::sync::{broadcast, watch};
use xsheet_avatar::manifest::strip_pairs;
use xsheet_avatar::{raster, Avatar, Png, Pose};
use xsheet_core::{Animation, Error, Frame, Key, Location, STRIP_LEN};
use xsheet_render::Drawer;
pub use xsheet_render::{DrawOptions, Idle, IdleKind};

pub mod http;

/// The page, embedded.
const PAGE: &str = include_str!("page.html");

/// The page's own script (`/view.js`): a file, not inline, for the Content Security Policy.
const VIEW_JS: &str = include_str!("view.js");

/// The drawing code of the page (`/draw.js`): an avatar's pictures loaded from a server, and
/// frame messages drawn on a canvas as [`Drawer::draw`] draws them. The chat's page uses it too.
pub const DRAW_JS: &str = include_str!("draw.js");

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
    /// The pipeline's fixed delay D between the audio and the mouth, shown on the page; `None`
    /// (the default) for offline playback, where there is none.
    pub delay: Option<Duration>,
    /// How frames are drawn: the same options as the offline renderer (idle motions on or off,
    /// how far a shrug lifts the head).
    pub draw: DrawOptions,
    /// Connections held open at once (pages, their picture loads and WebSockets); past it, a
    /// connection is refused with `503` ([`http::Listen::max_connections`]).
    pub max_connections: usize,
}

impl ViewConfig {
    /// The defaults for an avatar at `fps`: 127.0.0.1 on a free port, a queue of 256 frames, no
    /// delay D stated, idle motions as the offline renderer draws them by default, at most
    /// [`http::MAX_CONNECTIONS`] connections.
    pub fn new(avatar: Arc<Avatar>, fps: f64) -> ViewConfig {
        ViewConfig {
            avatar,
            fps,
            bind: SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 0),
            allow_remote: false,
            queue: 256,
            delay: None,
            draw: DrawOptions::default(),
            max_connections: http::MAX_CONNECTIONS,
        }
    }

    /// States the pipeline's delay D (the live engine emits frame n when its audio is D old),
    /// for the page to show as "delay D = 150 ms".
    pub fn with_delay(mut self, delay: Duration) -> ViewConfig {
        self.delay = Some(delay);
        self
    }
}

/// What the server and every [`FrameSender`] share.
#[derive(Debug)]
struct Shared {
    start: Instant,
    fps: f64,
    /// The delay D, for the hello message.
    delay: Option<Duration>,
    /// For the pose and the idle motion of each frame, as the offline renderer picks them.
    avatar: Arc<Avatar>,
    draw: DrawOptions,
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
        let look = self.shared.look(&frame);
        let message = frame_message(&frame, self.shared.fps, due, now, &look);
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

/// How a frame looks beyond its mouth: the eyes/brows layer and the idle motion, as the
/// offline renderer draws it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    /// The name of the pose drawn (one the avatar has).
    pub pose: &'static str,
    /// The idle motion that shows.
    pub idle: Option<IdleShown>,
}

/// The look of a frame of `avatar` at `fps`, from the render crate's [`Drawer`]: what the page
/// is told to draw over the mouth.
pub fn look(avatar: &Avatar, fps: f64, draw: DrawOptions, frame: &Frame) -> Look {
    let drawer = Drawer::new(avatar, fps, draw);
    let pose = drawer.pose(frame);
    // The renderer falls back to the open eyes for a pose the avatar lacks.
    let pose = if avatar.pose(pose).is_some() {
        pose.name()
    } else {
        "open"
    };
    let (_, height) = avatar.size();
    let idle = drawer.idle_at(frame).map(|idle| IdleShown {
        idle,
        lift_px: idle.lift_px(&draw, height),
    });
    Look { pose, idle }
}

/// An idle motion as the page is told to draw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdleShown {
    /// The motion and how far through it the frame is.
    pub idle: Idle,
    /// How many whole pixels the whole picture moves up (a shrug's head lift; 0 for a glance).
    pub lift_px: u32,
}

impl Shared {
    /// The look of a frame, from the render crate's [`Drawer`].
    fn look(&self, frame: &Frame) -> Look {
        look(&self.avatar, self.fps, self.draw, frame)
    }
}

/// The name of an idle motion in the messages.
fn idle_name(kind: IdleKind) -> &'static str {
    match kind {
        IdleKind::GlanceLeft => "glance_left",
        IdleKind::GlanceRight => "glance_right",
        IdleKind::Shrug => "shrug",
    }
}

/// Milliseconds, rounded to the microsecond.
fn ms(d: f64) -> f64 {
    (d * 1000.0).round() / 1000.0
}

/// The JSON message of one frame.
fn frame_message(frame: &Frame, fps: f64, due: Duration, now: Duration, look: &Look) -> String {
    frame_json(frame, fps, due, now, look).to_string()
}

/// The JSON of one frame, as the page draws it (the fields are described in the crate's
/// documentation): due at `due` on a stream clock that reads `now`.
pub fn frame_json(
    frame: &Frame,
    fps: f64,
    due: Duration,
    now: Duration,
    look: &Look,
) -> serde_json::Value {
    let due_ms = due.as_secs_f64() * 1000.0;
    let lead_ms = due_ms - now.as_secs_f64() * 1000.0;
    let idle = look.idle.map(|shown| {
        serde_json::json!({
            "kind": idle_name(shown.idle.kind),
            "phase": (f64::from(shown.idle.phase) * 1e4).round() / 1e4,
            "lift_px": shown.lift_px,
        })
    });
    serde_json::json!({
        "frame": frame.index,
        "from": frame.from.get(),
        "to": frame.to.get(),
        "offset": frame.offset,
        "eyes": frame.eyes.name(),
        "emotion": frame.emotion.map(|e| e.name()),
        "pose": look.pose,
        "idle": idle,
        "time": frame.time(fps),
        "due_ms": ms(due_ms),
        "lead_ms": ms(lead_ms),
    })
}

/// The JSON hello a page gets when it connects.
fn hello_message(now: Duration, fps: f64, delay: Option<Duration>) -> String {
    serde_json::json!({
        "sync": now.as_secs_f64() * 1000.0,
        "fps": fps,
        "delay_d_ms": delay.map(|d| ms(d.as_secs_f64() * 1000.0)),
    })
    .to_string()
}

/// A running view server. Dropping it stops the server and waits for its thread.
#[derive(Debug)]
pub struct ViewServer {
    server: http::Server,
    shared: Arc<Shared>,
}

impl ViewServer {
    /// The address the server listens on.
    pub fn addr(&self) -> SocketAddr {
        self.server.addr()
    }

    /// The page's address, `http://ADDR/`.
    pub fn url(&self) -> String {
        self.server.url()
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

    /// The delay D stated in the configuration ([`ViewConfig::with_delay`]), shown on the page.
    pub fn delay(&self) -> Option<Duration> {
        self.shared.delay
    }

    /// The idle motion the page is told to draw for a frame, if any
    /// ([`xsheet_render::Drawer::idle_at`] with this view's avatar, fps and draw options).
    pub fn idle_at(&self, frame: &Frame) -> Option<IdleShown> {
        self.shared.look(frame).idle
    }

    /// The number of pages connected to `/ws`.
    pub fn clients(&self) -> usize {
        self.shared.clients.load(Ordering::SeqCst)
    }

    /// The connections open now: pages' WebSockets and HTTP connections
    /// ([`ViewConfig::max_connections`] at most).
    pub fn connections(&self) -> usize {
        self.server.connections()
    }

    /// Stops the server and waits for its thread.
    pub fn stop(self) {
        self.server.stop();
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

/// A bootstrap error as the crate's error, its messages as before.
fn serve_error(e: http::ServeError) -> Error {
    match e {
        http::ServeError::Io { source, .. } => Error::Io {
            at: Location::default(),
            source,
        },
        other => Error::Config(format!("view: {other}")),
    }
}

/// The description of an avatar the page loads (`avatar.json`): its name, size, the fps, the
/// strip length and the poses it has.
pub fn avatar_info(avatar: &Avatar, fps: f64) -> serde_json::Value {
    let (w, h) = avatar.size();
    let poses: Vec<&str> = Pose::all()
        .filter(|p| avatar.pose(*p).is_some())
        .map(|p| p.name())
        .collect();
    serde_json::json!({
        "name": avatar.name(),
        "size": [w, h],
        "fps": fps,
        "strip_len": STRIP_LEN,
        "poses": poses,
    })
}

/// Encodes every picture of the avatar as PNG, by its path on the server (`key/1.png`,
/// `strip/1-2.png`, `eyes/open.png`, …), as [`DRAW_JS`] loads them.
pub fn encode_avatar(avatar: &Avatar) -> Result<HashMap<String, Vec<u8>>, Error> {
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
/// on stderr (the view has no authentication). Every answer carries the headers of
/// [`http::security_headers`]; at most [`ViewConfig::max_connections`] connections are open at
/// once.
pub fn serve(config: ViewConfig) -> Result<ViewServer, Error> {
    if !(config.fps.is_finite() && config.fps > 0.0) {
        return Err(Error::Config(format!(
            "view: fps must be positive, not {}",
            config.fps
        )));
    }
    let listen = http::Listen {
        bind: config.bind,
        allow_remote: config.allow_remote,
        max_connections: config.max_connections,
        risk: ", with no authentication",
        ..http::Listen::new("xsheet-view", "the live view")
    };
    listen.check().map_err(serve_error)?;
    let avatar = &config.avatar;
    let info = avatar_info(avatar, config.fps).to_string();
    let files = encode_avatar(avatar)?;
    let (tx, _) = broadcast::channel(config.queue.max(1));
    let shared = Arc::new(Shared {
        start: Instant::now(),
        fps: config.fps,
        delay: config.delay,
        avatar: config.avatar.clone(),
        draw: config.draw,
        tx,
        last_sent: AtomicI64::new(-1),
        sent: Mutex::new(Vec::new()),
        dropped: AtomicU64::new(0),
        clients: AtomicUsize::new(0),
    });
    let (stop, stopping) = watch::channel(false);
    let app = Arc::new(App {
        shared: shared.clone(),
        info,
        files,
        stop: stopping,
    });
    let router = Router::new()
        .route("/", get(page))
        .route("/view.js", get(view_js))
        .route("/draw.js", get(draw_js))
        .route("/avatar.json", get(avatar_json))
        .route("/key/{file}", get(key_file))
        .route("/strip/{file}", get(strip_file))
        .route("/eyes/{file}", get(eyes_file))
        .route("/ws", get(ws))
        .with_state(app);
    let server = http::start(&listen, stop, router, Vec::new()).map_err(serve_error)?;
    Ok(ViewServer { server, shared })
}

async fn page() -> Html<&'static str> {
    Html(PAGE)
}

async fn view_js() -> Response {
    http::javascript(VIEW_JS)
}

async fn draw_js() -> Response {
    http::javascript(DRAW_JS)
}

async fn avatar_json(State(app): State<Arc<App>>) -> Response {
    http::json(app.info.clone())
}

fn picture(app: &App, dir: &str, file: &str) -> Response {
    match app.files.get(&format!("{dir}/{file}")) {
        Some(bytes) => http::png(bytes.clone()),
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
    let hello = hello_message(shared.start.elapsed(), shared.fps, shared.delay);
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
/// deadlines, so sleeping late never adds up), to be drawn `delay` after it is pushed (the
/// frames' `lead_ms`; the pipeline's delay D is [`ViewConfig::delay`]). Blocks until the last
/// frame is pushed; returns how many frames reached at least one page.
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
        let look = Look {
            pose: "love",
            idle: None,
        };
        let text = frame_message(
            &frame,
            24.0,
            Duration::from_millis(600),
            Duration::from_millis(500),
            &look,
        );
        let v: serde_json::Value = serde_json::from_str(&text).expect("json");
        assert_eq!(v["frame"], 12);
        assert_eq!(v["from"], 8);
        assert_eq!(v["to"], 2);
        assert_eq!(v["offset"], 3);
        assert_eq!(v["eyes"], "half");
        assert_eq!(v["emotion"], "love");
        assert_eq!(v["pose"], "love");
        assert!(v["idle"].is_null());
        assert_eq!(v["time"], 0.5);
        assert_eq!(v["due_ms"], 600.0);
        assert_eq!(v["lead_ms"], 100.0);
        assert!(
            v.get("delay_ms").is_none(),
            "the lead is not called a delay"
        );

        let look = Look {
            pose: "shrug",
            idle: Some(IdleShown {
                idle: Idle {
                    kind: IdleKind::Shrug,
                    phase: 0.5,
                },
                lift_px: 8,
            }),
        };
        let text = frame_message(&frame, 24.0, Duration::ZERO, Duration::ZERO, &look);
        let v: serde_json::Value = serde_json::from_str(&text).expect("json");
        assert_eq!(
            v["idle"],
            serde_json::json!({"kind": "shrug", "phase": 0.5, "lift_px": 8})
        );
    }

    #[test]
    fn the_hello_carries_the_delay_d() {
        let text = hello_message(
            Duration::from_millis(1500),
            30.0,
            Some(Duration::from_millis(150)),
        );
        let v: serde_json::Value = serde_json::from_str(&text).expect("json");
        assert_eq!(v["sync"], 1500.0);
        assert_eq!(v["fps"], 30.0);
        assert_eq!(v["delay_d_ms"], 150.0);
        let text = hello_message(Duration::ZERO, 30.0, None);
        let v: serde_json::Value = serde_json::from_str(&text).expect("json");
        assert!(v["delay_d_ms"].is_null(), "{v}");
    }
}
