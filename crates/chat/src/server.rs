//! The server: routes, rooms, participants and the WebSocket sessions.

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use axum::body::{Body, Bytes};
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{DefaultBodyLimit, Path, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use base64::Engine as _;
use serde_json::{json, Value};
use tokio::sync::{mpsc, watch};
use xsheet_avatar::Avatar;
use xsheet_core::{Animation, Emotion, Eyes, Frame, Key, Phone};
use xsheet_render::DrawOptions;

use crate::speech::{Job, Speakers, Spoken, Work};
use crate::token::Secret;
use crate::{ChatConfig, ChatError, Limits};

const PAGE: &str = include_str!("page.html");
const CHAT_JS: &str = include_str!("chat.js");

/// One avatar as the pages load it.
#[derive(Debug)]
struct AvatarAssets {
    avatar: Arc<Avatar>,
    info: String,
    files: HashMap<String, Vec<u8>>,
}

/// One voice on offer.
#[derive(Debug, Clone)]
struct VoiceChoice {
    /// `engine/voice`, as the page names it.
    id: String,
    engine: String,
    voice: String,
    description: String,
}

/// Counters, for the load test and for `xsheet chat` to print.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Messages spoken and delivered to their room.
    pub messages: u64,
    /// Frame messages put in pages' outboxes.
    pub frames: u64,
    /// Errors sent to pages (every refused message, limit or malformed frame).
    pub errors: u64,
    /// Connections closed for a malformed or hostile frame, or for falling behind.
    pub closed: u64,
    /// Pages connected now.
    pub connected: u64,
}

#[derive(Debug, Default)]
struct Counters {
    messages: AtomicU64,
    frames: AtomicU64,
    errors: AtomicU64,
    closed: AtomicU64,
    connected: AtomicU64,
}

/// A participant, as the room knows them.
#[derive(Debug)]
struct Participant {
    name: String,
    avatar: String,
    voice: String,
    key: Secret,
    tx: mpsc::Sender<Out>,
    /// When their recent messages came, for the rate limit.
    recent: VecDeque<Instant>,
    /// The stream time (ms) their avatar's current speech ends.
    busy_until_ms: f64,
    /// The stream time (ms) up to which idle frames have been sent.
    idle_until_ms: f64,
    /// The look of the last idle frame sent (only changes are sent).
    idle_last: Option<(u8, u8, &'static str, u32)>,
}

/// What goes to one page: WebSocket texts, in order.
type Out = Arc<Vec<String>>;

/// A message kept for late joiners.
#[derive(Debug, Clone)]
struct Entry {
    id: u64,
    from: u32,
    name: String,
    avatar: String,
    kind: &'static str,
    text: String,
    at_ms: f64,
    animation: Arc<Animation>,
}

#[derive(Debug)]
struct Room {
    token: Secret,
    participants: BTreeMap<u32, Participant>,
    next_pid: u32,
    next_msg: u64,
    history: VecDeque<Entry>,
}

/// What every route and session shares.
#[derive(Debug)]
struct Hub {
    start: Instant,
    limits: Limits,
    lead: Duration,
    fps: f64,
    draw: DrawOptions,
    rules: xsheet_rules::Config,
    open_rooms: bool,
    idle: bool,
    avatars: HashMap<String, AvatarAssets>,
    voices: Vec<VoiceChoice>,
    lists: String,
    rooms: Mutex<HashMap<String, Room>>,
    speakers: Speakers,
    counters: Counters,
    stop: watch::Receiver<bool>,
}

/// An error answered to a page: a code the page can act on and a sentence to show.
#[derive(Debug)]
struct Refusal {
    code: &'static str,
    message: String,
    /// The connection closes after it.
    fatal: bool,
}

fn refuse(code: &'static str, message: impl Into<String>) -> Refusal {
    Refusal {
        code,
        message: message.into(),
        fatal: false,
    }
}

fn fatal(code: &'static str, message: impl Into<String>) -> Refusal {
    Refusal {
        code,
        message: message.into(),
        fatal: true,
    }
}

fn error_text(code: &str, message: &str) -> String {
    json!({ "type": "error", "code": code, "error": message }).to_string()
}

impl Hub {
    fn now_ms(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * 1000.0
    }

    fn rooms(&self) -> MutexGuard<'_, HashMap<String, Room>> {
        // A panic while holding the lock cannot leave a room half-changed in a way that
        // matters more than stopping the chat would.
        self.rooms.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn create_room(&self, name: &str) -> Result<Secret, ChatError> {
        if !is_name(name, 32) {
            return Err(ChatError::Room(format!(
                "'{}' is not a room name (1 to 32 letters, digits, '-' and '_')",
                shown(name)
            )));
        }
        let token = Secret::random().map_err(|e| ChatError::Random(e.to_string()))?;
        let mut rooms = self.rooms();
        if rooms.contains_key(name) {
            return Err(ChatError::Room(format!("a room '{name}' exists already")));
        }
        if rooms.len() >= self.limits.rooms {
            return Err(ChatError::Room(format!(
                "the server holds its limit of {} rooms",
                self.limits.rooms
            )));
        }
        rooms.insert(
            name.to_string(),
            Room {
                token: token.clone(),
                participants: BTreeMap::new(),
                next_pid: 1,
                next_msg: 1,
                history: VecDeque::new(),
            },
        );
        Ok(token)
    }

    fn stats(&self) -> Stats {
        let c = &self.counters;
        Stats {
            messages: c.messages.load(Ordering::Relaxed),
            frames: c.frames.load(Ordering::Relaxed),
            errors: c.errors.load(Ordering::Relaxed),
            closed: c.closed.load(Ordering::Relaxed),
            connected: c.connected.load(Ordering::Relaxed),
        }
    }

    /// The rules' settings with the avatar's keymap.
    fn rules_for(&self, avatar: &str) -> xsheet_rules::Config {
        match self.avatars.get(avatar) {
            Some(a) => self.rules.clone().with_keymap(a.avatar.keymap().clone()),
            None => self.rules.clone(),
        }
    }
}

/// A name, not a path or markup: 1 to `max` letters, digits, `-` and `_`.
fn is_name(name: &str, max: usize) -> bool {
    !name.is_empty()
        && name.len() <= max
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// A user's string, cut short and without control characters, for an error message.
fn shown(s: &str) -> String {
    let mut out: String = s
        .chars()
        .take(40)
        .map(|c| if c.is_control() { '?' } else { c })
        .collect();
    if s.chars().count() > 40 {
        out.push('…');
    }
    out
}

/// A running chat server. Dropping it stops the server, closes every connection and waits for
/// its threads.
#[derive(Debug)]
pub struct ChatServer {
    /// Stopped first (its thread holds the routes' hub), then the hub and its speech workers.
    server: xsheet_view::http::Server,
    hub: Arc<Hub>,
}

impl ChatServer {
    /// The address the server listens on.
    pub fn addr(&self) -> SocketAddr {
        self.server.addr()
    }

    /// The page's address, `http://ADDR/`.
    pub fn url(&self) -> String {
        self.server.url()
    }

    /// Makes a room and returns its token (32 hex digits).
    pub fn create_room(&self, name: &str) -> Result<String, ChatError> {
        Ok(self.hub.create_room(name)?.hex())
    }

    /// The address that opens a room's page with its token filled in. The token is in the
    /// fragment (after `#`), which browsers never send to a server or in a `Referer`.
    pub fn join_url(&self, room: &str, token: &str) -> String {
        format!("{}#room={room}&token={token}", self.server.url())
    }

    /// Waits until every speech worker has loaded its engines (each says a word at start, so
    /// that the first message is as quick as the rest), or `timeout` has passed; returns
    /// whether they all have. Messages sent before are taken, and wait.
    pub fn wait_warm(&self, timeout: Duration) -> bool {
        self.hub.speakers.wait_warm(timeout)
    }

    /// The counters.
    pub fn stats(&self) -> Stats {
        self.hub.stats()
    }

    /// The connections open now, HTTP and WebSocket, joined or not ([`Limits::connections`]
    /// at most).
    pub fn connections(&self) -> usize {
        self.server.connections()
    }

    /// The voices on offer, as `engine/voice`.
    pub fn voices(&self) -> Vec<String> {
        self.hub.voices.iter().map(|v| v.id.clone()).collect()
    }

    /// The frames of message `id` of `room`, while the room keeps it in its history.
    pub fn message_frames(&self, room: &str, id: u64) -> Option<Arc<Animation>> {
        let rooms = self.hub.rooms();
        rooms
            .get(room)?
            .history
            .iter()
            .find(|e| e.id == id)
            .map(|e| e.animation.clone())
    }

    /// The avatar of this name, as the pages draw it.
    pub fn avatar(&self, name: &str) -> Option<Arc<Avatar>> {
        self.hub.avatars.get(name).map(|a| a.avatar.clone())
    }

    /// The idle frame of an avatar at a stream time, as the server sends it (a rest frame whose
    /// index is the stream time in frames; its eyes blink by the rules' idle blinks).
    pub fn idle_frame(&self, index: u32) -> Frame {
        idle_frame(index, self.hub.fps)
    }

    /// Stops the server and waits for its threads.
    pub fn stop(self) {
        self.server.stop();
    }
}

/// Starts the chat server on its own thread and returns once it listens.
///
/// The bind address must be loopback unless `allow_remote` is set; with it, a warning is printed
/// on stderr. The avatars are loaded and the engines' voices listed before it listens. It is
/// started by [`xsheet_view::http::start`], as the live view is: the same security headers on
/// every answer, and at most [`Limits::connections`] connections open at once.
pub fn serve(config: ChatConfig) -> Result<ChatServer, ChatError> {
    let listen = xsheet_view::http::Listen {
        bind: config.bind,
        allow_remote: config.allow_remote,
        max_connections: config.limits.connections,
        risk: ": anyone with a room's token can enter it, and the traffic is not encrypted \
               (put it behind TLS)",
        ..xsheet_view::http::Listen::new("xsheet-chat", "the chat")
    };
    listen.check()?;
    config
        .rules
        .validate()
        .map_err(|e| ChatError::Config(e.to_string()))?;
    let fps = config.rules.fps;
    let mut avatars = HashMap::new();
    for name in &config.avatars {
        let avatar = xsheet_avatar::find_avatar(name).map_err(|source| ChatError::Avatar {
            name: name.clone(),
            source,
        })?;
        let info = xsheet_view::avatar_info(&avatar, fps).to_string();
        let files = xsheet_view::encode_avatar(&avatar).map_err(|source| ChatError::Avatar {
            name: name.clone(),
            source,
        })?;
        avatars.insert(
            name.clone(),
            AvatarAssets {
                avatar: Arc::new(avatar),
                info,
                files,
            },
        );
    }
    if avatars.is_empty() {
        return Err(ChatError::Config("no avatar to offer".into()));
    }
    let mut voices = Vec::new();
    for engine in &config.engines {
        match xsheet_tts::engine(engine).and_then(|e| e.voices()) {
            Ok(list) => voices.extend(list.into_iter().map(|v| VoiceChoice {
                id: format!("{}/{}", v.engine, v.name),
                engine: v.engine.to_string(),
                voice: v.name,
                description: v.description,
            })),
            Err(e) => eprintln!("warning: chat: the {engine} engine is left out: {e}"),
        }
    }
    if voices.is_empty() {
        return Err(ChatError::Config(format!(
            "no voice to offer: none of the engines {} is installed",
            config.engines.join(", ")
        )));
    }
    // Each engine's first voice, to load the engine on every worker before the first message.
    let mut warm: Vec<(String, String)> = Vec::new();
    for v in &voices {
        if !warm.iter().any(|(e, _)| *e == v.engine) {
            warm.push((v.engine.clone(), v.voice.clone()));
        }
    }
    let mut avatar_names: Vec<&String> = avatars.keys().collect();
    avatar_names.sort();
    let l = &config.limits;
    let lists = json!({
        "avatars": avatar_names,
        "voices": voices.iter().map(|v| json!({
            "id": v.id, "engine": v.engine, "voice": v.voice, "description": v.description,
        })).collect::<Vec<_>>(),
        "emotions": Emotion::ALL.iter().map(|e| e.name()).collect::<Vec<_>>(),
        "limits": {
            "text_chars": l.text_chars,
            "name_chars": l.name_chars,
            "upload_bytes": l.upload_bytes,
            "upload_seconds": l.upload_seconds,
            "messages_per_minute": l.messages_per_minute,
            "participants_per_room": l.participants_per_room,
        },
        "fps": fps,
    })
    .to_string();

    let (stop, stopping) = watch::channel(false);
    let hub = Arc::new(Hub {
        start: Instant::now(),
        limits: config.limits.clone(),
        lead: config.lead,
        fps,
        draw: DrawOptions::default(),
        rules: config.rules.clone(),
        open_rooms: config.open_rooms,
        idle: config.idle,
        avatars,
        voices,
        lists,
        rooms: Mutex::new(HashMap::new()),
        speakers: Speakers::start(
            config.workers,
            config.limits.queue,
            config.ears.clone(),
            warm,
        ),
        counters: Counters::default(),
        stop: stopping,
    });
    let upload_limit = config.limits.upload_bytes;
    let router = Router::new()
        .route("/", get(page))
        .route("/chat.js", get(chat_js))
        .route("/draw.js", get(draw_js))
        .route("/api/lists", get(lists_route))
        .route("/api/rooms", post(create_room))
        .route("/api/voice", post(voice))
        .route("/avatars/{name}/avatar.json", get(avatar_json))
        .route("/avatars/{name}/{dir}/{file}", get(avatar_file))
        .route("/ws", get(ws))
        .layer(DefaultBodyLimit::max(upload_limit))
        .with_state(hub.clone());
    let mut tasks: Vec<xsheet_view::http::Task> = Vec::new();
    if hub.idle {
        tasks.push(Box::pin(idle_loop(hub.clone())));
    }
    let server = xsheet_view::http::start(&listen, stop, router, tasks)?;
    Ok(ChatServer { server, hub })
}

fn text(content_type: &'static str, body: &'static str) -> Response {
    ([(header::CONTENT_TYPE, content_type)], body).into_response()
}

fn json_response(status: StatusCode, body: Value) -> Response {
    (
        status,
        [(header::CONTENT_TYPE, "application/json")],
        body.to_string(),
    )
        .into_response()
}

fn http_error(hub: &Hub, status: StatusCode, message: impl Into<String>) -> Response {
    hub.counters.errors.fetch_add(1, Ordering::Relaxed);
    json_response(status, json!({ "error": message.into() }))
}

async fn page() -> Response {
    text("text/html; charset=utf-8", PAGE)
}

async fn chat_js() -> Response {
    text("text/javascript; charset=utf-8", CHAT_JS)
}

async fn draw_js() -> Response {
    text("text/javascript; charset=utf-8", xsheet_view::DRAW_JS)
}

async fn lists_route(State(hub): State<Arc<Hub>>) -> Response {
    (
        [(header::CONTENT_TYPE, "application/json")],
        hub.lists.clone(),
    )
        .into_response()
}

async fn avatar_json(State(hub): State<Arc<Hub>>, Path(name): Path<String>) -> Response {
    match hub.avatars.get(&name) {
        Some(a) => ([(header::CONTENT_TYPE, "application/json")], a.info.clone()).into_response(),
        None => http_error(&hub, StatusCode::NOT_FOUND, "no such avatar"),
    }
}

async fn avatar_file(
    State(hub): State<Arc<Hub>>,
    Path((name, dir, file)): Path<(String, String, String)>,
) -> Response {
    // A lookup in the pictures encoded at start: the names never reach the file system.
    match hub
        .avatars
        .get(&name)
        .and_then(|a| a.files.get(&format!("{dir}/{file}")))
    {
        Some(bytes) => xsheet_view::http::png(bytes.clone()),
        None => http_error(&hub, StatusCode::NOT_FOUND, "no such picture"),
    }
}

/// The declared length of a request's body, if it says one.
fn content_length(headers: &HeaderMap) -> Option<u64> {
    headers
        .get(header::CONTENT_LENGTH)?
        .to_str()
        .ok()?
        .trim()
        .parse()
        .ok()
}

/// Reads a body of at most `limit` bytes: a declared length over it is refused before anything
/// is read, and a body that runs past it (chunked) is cut off with the same answer.
async fn read_body(
    hub: &Hub,
    headers: &HeaderMap,
    body: Body,
    limit: usize,
) -> Result<Bytes, Response> {
    if let Some(n) = content_length(headers) {
        if n > limit as u64 {
            return Err(http_error(
                hub,
                StatusCode::PAYLOAD_TOO_LARGE,
                format!("the body is {n} bytes; at most {limit} are taken"),
            ));
        }
    }
    axum::body::to_bytes(body, limit).await.map_err(|_| {
        http_error(
            hub,
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("the body is over {limit} bytes, or broke off"),
        )
    })
}

async fn create_room(State(hub): State<Arc<Hub>>, headers: HeaderMap, body: Body) -> Response {
    if !hub.open_rooms {
        return http_error(
            &hub,
            StatusCode::FORBIDDEN,
            "this server makes no rooms for visitors",
        );
    }
    let bytes = match read_body(&hub, &headers, body, 1024).await {
        Ok(b) => b,
        Err(r) => return r,
    };
    let name = serde_json::from_slice::<Value>(&bytes)
        .ok()
        .and_then(|v| v["name"].as_str().map(str::to_string));
    let Some(name) = name else {
        return http_error(
            &hub,
            StatusCode::BAD_REQUEST,
            "send {\"name\": \"ROOM\"} as JSON",
        );
    };
    match hub.create_room(&name) {
        Ok(token) => json_response(
            StatusCode::CREATED,
            json!({ "room": name, "token": token.hex() }),
        ),
        Err(e) => {
            let status = if e.to_string().contains("limit") {
                StatusCode::TOO_MANY_REQUESTS
            } else if e.to_string().contains("exists") {
                StatusCode::CONFLICT
            } else {
                StatusCode::BAD_REQUEST
            };
            http_error(&hub, status, e.to_string())
        }
    }
}

/// `%XX` decoded (UTF-8), `+` left as it is; `None` for a broken escape or bad UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// `POST /api/voice`: a recorded message. `Authorization: Bearer ROOM:ID:KEY` (the welcome's
/// `upload`), the WAV as the body, its text (optional, percent-encoded) in `X-Xsheet-Text`.
async fn voice(State(hub): State<Arc<Hub>>, headers: HeaderMap, body: Body) -> Response {
    let auth = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .map(str::to_string);
    let Some((room, pid, key)) = auth.as_deref().and_then(|a| {
        let mut it = a.splitn(3, ':');
        Some((it.next()?, it.next()?.parse::<u32>().ok()?, it.next()?))
    }) else {
        return http_error(
            &hub,
            StatusCode::UNAUTHORIZED,
            "a voice message needs Authorization: Bearer ROOM:ID:KEY",
        );
    };
    let known = {
        let rooms = hub.rooms();
        rooms
            .get(room)
            .and_then(|r| r.participants.get(&pid))
            .is_some_and(|p| p.key.matches(key))
    };
    if !known {
        return http_error(&hub, StatusCode::UNAUTHORIZED, "unknown participant or key");
    }
    let transcript = match headers.get("x-xsheet-text") {
        None => None,
        Some(v) => match v.to_str().ok().and_then(percent_decode) {
            Some(t) if t.trim().is_empty() => None,
            Some(t) => Some(t),
            None => {
                return http_error(
                    &hub,
                    StatusCode::BAD_REQUEST,
                    "X-Xsheet-Text is not percent-encoded UTF-8",
                )
            }
        },
    };
    if let Some(t) = &transcript {
        if let Err(r) = check_text(&hub.limits, t) {
            return http_error(&hub, StatusCode::BAD_REQUEST, r.message);
        }
    }
    let bytes = match read_body(&hub, &headers, body, hub.limits.upload_bytes).await {
        Ok(b) => b,
        Err(r) => return r,
    };
    let wav = bytes.to_vec();
    // The header only, to check the length before any decoding.
    let seconds = match xsheet_capture::WavSource::from_reader(
        std::io::Cursor::new(wav.clone()),
        "the voice message",
    ) {
        Ok(s) => s.info().duration_secs(),
        Err(e) => {
            return http_error(
                &hub,
                StatusCode::BAD_REQUEST,
                format!("not a WAV file: {e}"),
            )
        }
    };
    if seconds > hub.limits.upload_seconds {
        return http_error(
            &hub,
            StatusCode::PAYLOAD_TOO_LARGE,
            format!(
                "the recording is {seconds:.1} s long; at most {} s are taken",
                hub.limits.upload_seconds
            ),
        );
    }
    let shown_text = transcript.clone();
    match submit(
        &hub,
        room,
        pid,
        Work::Voice { wav, transcript },
        "voice",
        shown_text,
        None,
    ) {
        Ok(id) => json_response(StatusCode::ACCEPTED, json!({ "id": id })),
        Err(r) => {
            let status = match r.code {
                "rate_limited" | "busy" => StatusCode::TOO_MANY_REQUESTS,
                _ => StatusCode::BAD_REQUEST,
            };
            http_error(&hub, status, r.message)
        }
    }
}

async fn ws(State(hub): State<Arc<Hub>>, upgrade: WebSocketUpgrade) -> Response {
    let max = hub.limits.ws_message_bytes;
    upgrade
        .max_message_size(max)
        .max_frame_size(max)
        .on_failed_upgrade(|_| {})
        .on_upgrade(move |socket| session(hub, socket))
}

/// A message's text within the limits: not too long, its emotion tags known, something to say.
fn check_text(limits: &Limits, text: &str) -> Result<(), Refusal> {
    let n = text.chars().count();
    if n > limits.text_chars {
        return Err(refuse(
            "too_long",
            format!(
                "the message is {n} characters; at most {} are taken",
                limits.text_chars
            ),
        ));
    }
    let plain =
        xsheet_cuts::transcript::strip_tags(text).map_err(|e| refuse("bad_text", e.to_string()))?;
    if !plain.chars().any(char::is_alphanumeric) {
        return Err(refuse("bad_text", "there is nothing to say"));
    }
    Ok(())
}

/// Sends `text` to one participant, if they are still there.
fn tell(hub: &Hub, room: &str, pid: u32, text: String) {
    let rooms = hub.rooms();
    if let Some(p) = rooms.get(room).and_then(|r| r.participants.get(&pid)) {
        let _ = p.tx.try_send(Arc::new(vec![text]));
    }
}

/// Queues a message for the speech workers; when it is spoken, it goes to the whole room.
/// Returns its id.
fn submit(
    hub: &Arc<Hub>,
    room: &str,
    pid: u32,
    work: Work,
    kind: &'static str,
    shown_text: Option<String>,
    client_ref: Option<String>,
) -> Result<u64, Refusal> {
    let (id, avatar) = {
        let mut rooms = hub.rooms();
        let r = rooms
            .get_mut(room)
            .ok_or_else(|| fatal("gone", "the room is gone"))?;
        let p = r
            .participants
            .get_mut(&pid)
            .ok_or_else(|| fatal("gone", "you are not in the room"))?;
        let now = Instant::now();
        while p
            .recent
            .front()
            .is_some_and(|t| now.duration_since(*t) >= Duration::from_secs(60))
        {
            p.recent.pop_front();
        }
        if p.recent.len() >= hub.limits.messages_per_minute {
            let wait = p
                .recent
                .front()
                .map_or(60.0, |t| 60.0 - now.duration_since(*t).as_secs_f64());
            return Err(refuse(
                "rate_limited",
                format!(
                    "at most {} messages a minute; the next one in {:.0} s",
                    hub.limits.messages_per_minute,
                    wait.ceil()
                ),
            ));
        }
        p.recent.push_back(now);
        let id = r.next_msg;
        r.next_msg += 1;
        let work = match work {
            Work::Say { text, .. } => {
                let (engine, voice) = hub
                    .voices
                    .iter()
                    .find(|v| v.id == p.voice)
                    .map(|v| (v.engine.clone(), v.voice.clone()))
                    .unwrap_or_default();
                Work::Say {
                    text,
                    engine,
                    voice,
                }
            }
            other => other,
        };
        (id, (p.name.clone(), p.avatar.clone(), work))
    };
    let (name, avatar, work) = avatar;
    let rules = hub.rules_for(&avatar);
    let rx = hub.speakers.submit(Job { work, rules }).map_err(|_| {
        refuse(
            "busy",
            "the speech workers are busy; send it again in a moment",
        )
    })?;
    tell(
        hub,
        room,
        pid,
        json!({ "type": "accepted", "id": id, "ref": client_ref, "kind": kind }).to_string(),
    );
    let hub = hub.clone();
    let room = room.to_string();
    let speaker = (name, avatar);
    tokio::spawn(async move {
        match rx.await {
            Ok(Ok(spoken)) => deliver(
                &hub,
                Accepted {
                    room,
                    pid,
                    id,
                    kind,
                    shown_text,
                    speaker,
                },
                spoken,
            ),
            Ok(Err(e)) => {
                hub.counters.errors.fetch_add(1, Ordering::Relaxed);
                tell(
                    &hub,
                    &room,
                    pid,
                    json!({ "type": "error", "code": "speech_failed", "id": id,
                            "error": format!("message {id} could not be spoken: {e}") })
                    .to_string(),
                );
            }
            Err(_) => {}
        }
    });
    Ok(id)
}

/// The frame message of a frame of `who`'s avatar, due at `start_ms` + its time.
fn frame_text(
    hub: &Hub,
    avatar: &Avatar,
    who: u32,
    msg: Option<u64>,
    frame: &Frame,
    start_ms: f64,
    now_ms: f64,
) -> String {
    let look = xsheet_view::look(avatar, hub.fps, hub.draw, frame);
    let due = Duration::from_secs_f64(((start_ms / 1000.0) + frame.time(hub.fps)).max(0.0));
    let now = Duration::from_secs_f64((now_ms / 1000.0).max(0.0));
    let mut v = xsheet_view::frame_json(frame, hub.fps, due, now, &look);
    v["type"] = json!("frame");
    v["msg"] = json!(msg);
    v["who"] = json!(who);
    v.to_string()
}

/// A message accepted for speaking: where it goes, and who said it.
#[derive(Debug)]
struct Accepted {
    room: String,
    pid: u32,
    id: u64,
    kind: &'static str,
    shown_text: Option<String>,
    /// The speaker's name and avatar when they sent it.
    speaker: (String, String),
}

/// Sends a spoken message and its frames to every page of the room, and keeps it in the
/// history.
fn deliver(hub: &Hub, m: Accepted, spoken: Spoken) {
    let Accepted {
        room,
        pid,
        id,
        kind,
        shown_text,
        speaker,
    } = m;
    let room = room.as_str();
    let now_ms = hub.now_ms();
    let lead_ms = hub.lead.as_secs_f64() * 1000.0;
    let length_ms = spoken.animation.duration * 1000.0;
    let (name, avatar_name) = speaker;
    let start_ms = {
        let mut rooms = hub.rooms();
        match rooms
            .get_mut(room)
            .and_then(|r| r.participants.get_mut(&pid))
        {
            Some(p) => {
                // One speech after another on the same avatar.
                let start_ms = (now_ms + lead_ms).max(p.busy_until_ms);
                p.busy_until_ms = start_ms + length_ms;
                start_ms
            }
            // The speaker has left: what they said still goes to the room.
            None => now_ms + lead_ms,
        }
    };
    let Some(assets) = hub.avatars.get(&avatar_name) else {
        return;
    };
    let text = shown_text.unwrap_or_else(|| spoken.words.clone());
    let audio = format!(
        "data:audio/wav;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&spoken.wav)
    );
    let n = spoken.animation.frames.len();
    let mut batch = Vec::with_capacity(n + 1);
    batch.push(
        json!({
            "type": "message", "id": id, "from": pid, "name": name, "avatar": avatar_name,
            "kind": kind, "text": text, "words": spoken.words,
            "start_ms": start_ms, "duration_s": spoken.duration, "frames": n,
            "fps": hub.fps, "audio": audio, "warnings": spoken.warnings,
        })
        .to_string(),
    );
    for f in &spoken.animation.frames {
        batch.push(frame_text(
            hub,
            &assets.avatar,
            pid,
            Some(id),
            f,
            start_ms,
            now_ms,
        ));
    }
    let batch = Arc::new(batch);
    let entry = Entry {
        id,
        from: pid,
        name,
        avatar: avatar_name,
        kind,
        text,
        at_ms: start_ms,
        animation: Arc::new(spoken.animation),
    };
    let mut rooms = hub.rooms();
    let Some(r) = rooms.get_mut(room) else {
        return;
    };
    r.history.push_back(entry);
    while r.history.len() > hub.limits.history {
        r.history.pop_front();
    }
    hub.counters.messages.fetch_add(1, Ordering::Relaxed);
    broadcast(hub, r, batch, n as u64);
}

/// Puts a batch in every participant's outbox; a participant whose outbox is full is taken out
/// of the room (their session closes with an error) instead of silently losing it.
fn broadcast(hub: &Hub, r: &mut Room, batch: Out, frames: u64) {
    let mut slow = Vec::new();
    for (pid, p) in &r.participants {
        match p.tx.try_send(batch.clone()) {
            Ok(()) => {
                hub.counters.frames.fetch_add(frames, Ordering::Relaxed);
            }
            Err(_) => slow.push(*pid),
        }
    }
    for pid in slow {
        r.participants.remove(&pid);
        let left = Arc::new(vec![json!({ "type": "left", "id": pid }).to_string()]);
        for p in r.participants.values() {
            let _ = p.tx.try_send(left.clone());
        }
    }
}

/// The participant's public face.
fn participant_json(pid: u32, p: &Participant) -> Value {
    json!({ "id": pid, "name": p.name, "avatar": p.avatar, "voice": p.voice })
}

/// Checks a join and puts the participant in the room: their id, their outbox, and the
/// welcome.
fn join(hub: &Hub, v: &Value) -> Result<(String, u32, mpsc::Receiver<Out>), Refusal> {
    let field = |k: &str| v[k].as_str().unwrap_or("");
    let (room, token, name, avatar, voice) = (
        field("room"),
        field("token"),
        field("name").trim(),
        field("avatar"),
        field("voice"),
    );
    let n = name.chars().count();
    if n == 0 || n > hub.limits.name_chars || name.chars().any(char::is_control) {
        return Err(fatal(
            "bad_name",
            format!(
                "a name is 1 to {} characters, none of them control characters",
                hub.limits.name_chars
            ),
        ));
    }
    if !hub.avatars.contains_key(avatar) {
        let mut known: Vec<&str> = hub.avatars.keys().map(String::as_str).collect();
        known.sort_unstable();
        return Err(fatal(
            "bad_avatar",
            format!(
                "no avatar '{}' (known: {})",
                shown(avatar),
                known.join(", ")
            ),
        ));
    }
    if !hub.voices.iter().any(|x| x.id == voice) {
        return Err(fatal(
            "bad_voice",
            format!("no voice '{}' (see /api/lists)", shown(voice)),
        ));
    }
    let key = Secret::random().map_err(|e| fatal("internal", e.to_string()))?;
    let mut rooms = hub.rooms();
    let wrong = || fatal("bad_token", "no such room, or the token is wrong");
    let r = rooms.get_mut(room).ok_or_else(wrong)?;
    if !r.token.matches(token) {
        return Err(wrong());
    }
    if r.participants.len() >= hub.limits.participants_per_room {
        return Err(fatal(
            "room_full",
            format!(
                "the room is full ({} participants)",
                hub.limits.participants_per_room
            ),
        ));
    }
    if r.participants.values().any(|p| p.name == name) {
        return Err(fatal(
            "name_taken",
            format!("someone in the room is called {name} already"),
        ));
    }
    let (tx, rx) = mpsc::channel(hub.limits.outbox.max(1));
    let pid = r.next_pid;
    r.next_pid += 1;
    let now_ms = hub.now_ms();
    let p = Participant {
        name: name.to_string(),
        avatar: avatar.to_string(),
        voice: voice.to_string(),
        key: key.clone(),
        tx,
        recent: VecDeque::new(),
        busy_until_ms: 0.0,
        idle_until_ms: now_ms,
        idle_last: None,
    };
    let joined = Arc::new(vec![json!({
        "type": "joined", "participant": participant_json(pid, &p),
    })
    .to_string()]);
    for other in r.participants.values() {
        let _ = other.tx.try_send(joined.clone());
    }
    let welcome = json!({
        "type": "welcome",
        "you": pid,
        "room": room,
        "upload": format!("{room}:{pid}:{}", key.hex()),
        "sync": now_ms,
        "fps": hub.fps,
        "lead_ms": hub.lead.as_secs_f64() * 1000.0,
        "participants": r.participants.iter().map(|(id, q)| participant_json(*id, q))
            .chain(std::iter::once(participant_json(pid, &p))).collect::<Vec<_>>(),
        "history": r.history.iter().map(|e| json!({
            "id": e.id, "from": e.from, "name": e.name, "avatar": e.avatar, "kind": e.kind,
            "text": e.text, "at_ms": e.at_ms,
        })).collect::<Vec<_>>(),
    })
    .to_string();
    let _ = p.tx.try_send(Arc::new(vec![welcome]));
    r.participants.insert(pid, p);
    Ok((room.to_string(), pid, rx))
}

fn leave(hub: &Hub, room: &str, pid: u32) {
    let mut rooms = hub.rooms();
    if let Some(r) = rooms.get_mut(room) {
        if r.participants.remove(&pid).is_some() {
            let left = Arc::new(vec![json!({ "type": "left", "id": pid }).to_string()]);
            for p in r.participants.values() {
                let _ = p.tx.try_send(left.clone());
            }
        }
    }
}

/// What a joined page may send.
#[derive(Debug, PartialEq)]
enum Request {
    /// A typed message, within the limits, and the page's label for it.
    Say {
        text: String,
        client_ref: Option<String>,
    },
    /// A clock check.
    Ping,
}

/// Reads one text frame from a joined page: a request within the limits, or why not.
fn parse_request(limits: &Limits, text: &str) -> Result<Request, Refusal> {
    let v: Value = serde_json::from_str(text)
        .map_err(|e| fatal("bad_json", format!("the message is not JSON: {e}")))?;
    match v["type"].as_str() {
        Some("say") => {
            let Some(t) = v["text"].as_str() else {
                return Err(fatal("bad_message", "a say message has a text string"));
            };
            let client_ref = match &v["ref"] {
                Value::Null => None,
                Value::String(s) if s.chars().count() <= 64 => Some(s.clone()),
                _ => {
                    return Err(fatal(
                        "bad_message",
                        "ref is a string of up to 64 characters",
                    ))
                }
            };
            check_text(limits, t)?;
            Ok(Request::Say {
                text: t.to_string(),
                client_ref,
            })
        }
        Some("ping") => Ok(Request::Ping),
        Some(other) => Err(fatal(
            "bad_message",
            format!("unknown message type '{}'", shown(other)),
        )),
        None => Err(fatal("bad_message", "a message has a type")),
    }
}

/// One text frame from a joined page.
fn handle(hub: &Arc<Hub>, room: &str, pid: u32, text: &str) -> Result<(), Refusal> {
    match parse_request(&hub.limits, text)? {
        Request::Say { text, client_ref } => submit(
            hub,
            room,
            pid,
            Work::Say {
                text: text.clone(),
                engine: String::new(),
                voice: String::new(),
            },
            "text",
            Some(text),
            client_ref,
        )
        .map(|_| ()),
        Request::Ping => {
            tell(
                hub,
                room,
                pid,
                json!({ "type": "pong", "now": hub.now_ms() }).to_string(),
            );
            Ok(())
        }
    }
}

/// Sends an error; closes the socket after a fatal one. Returns whether the session goes on.
async fn answer(hub: &Hub, socket: &mut WebSocket, r: Refusal) -> bool {
    hub.counters.errors.fetch_add(1, Ordering::Relaxed);
    let _ = socket
        .send(Message::Text(error_text(r.code, &r.message).into()))
        .await;
    if r.fatal {
        hub.counters.closed.fetch_add(1, Ordering::Relaxed);
        let _ = socket.send(Message::Close(None)).await;
    }
    !r.fatal
}

/// One page's WebSocket: the join, then messages both ways until either side closes.
async fn session(hub: Arc<Hub>, mut socket: WebSocket) {
    let wait = hub.limits.join_wait;
    let first = tokio::time::timeout(wait, socket.recv()).await;
    let joined = match first {
        Ok(Some(Ok(Message::Text(t)))) => match serde_json::from_str::<Value>(t.as_str()) {
            Ok(v) if v["type"] == "join" => join(&hub, &v),
            Ok(_) => Err(fatal("bad_message", "the first message is a join")),
            Err(e) => Err(fatal("bad_json", format!("the message is not JSON: {e}"))),
        },
        Ok(Some(Ok(Message::Binary(_)))) => Err(fatal(
            "binary",
            "binary frames are not taken; send JSON text",
        )),
        Ok(Some(Err(e))) => Err(fatal("bad_frame", format!("broken frame: {e}"))),
        Ok(_) => return,
        Err(_) => Err(fatal(
            "timeout",
            format!("no join within {} s", wait.as_secs_f64()),
        )),
    };
    let (room, pid, mut rx) = match joined {
        Ok(j) => j,
        Err(r) => {
            answer(&hub, &mut socket, r).await;
            return;
        }
    };
    hub.counters.connected.fetch_add(1, Ordering::Relaxed);
    let mut stop = hub.stop.clone();
    loop {
        tokio::select! {
            out = rx.recv() => match out {
                Some(batch) => {
                    let mut ok = true;
                    for t in batch.iter() {
                        if socket.send(Message::Text(t.as_str().into())).await.is_err() {
                            ok = false;
                            break;
                        }
                    }
                    if !ok {
                        break;
                    }
                }
                None => {
                    answer(&hub, &mut socket, fatal(
                        "too_slow",
                        "your page fell too far behind and was taken out of the room; join again",
                    )).await;
                    break;
                }
            },
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Text(t))) => {
                    if let Err(r) = handle(&hub, &room, pid, t.as_str()) {
                        if !answer(&hub, &mut socket, r).await {
                            break;
                        }
                    }
                }
                Some(Ok(Message::Binary(_))) => {
                    answer(&hub, &mut socket, fatal("binary", "binary frames are not taken; send JSON text")).await;
                    break;
                }
                Some(Ok(_)) => {}
                Some(Err(e)) => {
                    // Too big, not UTF-8, a broken frame, or the page went away without a
                    // close. Only an error that can still be told to the page counts as one.
                    let text = error_text("bad_frame", &format!("broken frame: {e}"));
                    if socket.send(Message::Text(text.into())).await.is_ok() {
                        hub.counters.errors.fetch_add(1, Ordering::Relaxed);
                        hub.counters.closed.fetch_add(1, Ordering::Relaxed);
                        let _ = socket.send(Message::Close(None)).await;
                    }
                    break;
                }
                None => break,
            },
            _ = stop.changed() => {
                let _ = socket.send(Message::Close(None)).await;
                break;
            }
        }
    }
    leave(&hub, &room, pid);
    hub.counters.connected.fetch_sub(1, Ordering::Relaxed);
}

/// How far ahead idle frames are sent.
const IDLE_AHEAD_MS: f64 = 2000.0;

/// An idle frame: the avatar at rest (keyframe 1, a pause, no emotion) at stream frame
/// `index`; its eyes blink for 4 frames (half, closed, closed, half) once in every 4 s, at a
/// place in the middle half of each 4 s that varies from one to the next (blinks 2 to 6 s
/// apart, "at irregular intervals", METHOD.md 6.3).
fn idle_frame(index: u32, fps: f64) -> Frame {
    let rest = Key::REST;
    let period = (4.0 * fps).round().max(8.0) as u32;
    let slot = index / period;
    // In the middle half of its 4 s, so two blinks are at least 2 s apart.
    let at = period / 4 + (slot.wrapping_mul(2_654_435_761) >> 8) % (period / 2);
    let into = index % period;
    let eyes = if into >= at && into < at + 4 {
        if into == at || into == at + 3 {
            Eyes::Half
        } else {
            Eyes::Blink
        }
    } else {
        Eyes::Open
    };
    Frame {
        index,
        from: rest,
        to: rest,
        offset: 0,
        phone: Phone::Pau,
        phone_index: 0,
        eyes,
        emotion: None,
    }
}

/// Every 250 ms, for every participant whose avatar is not speaking, the idle frames of the
/// next seconds that change what shows (a blink, a glance, a shrug and their ends) go to every
/// page of the room.
async fn idle_loop(hub: Arc<Hub>) {
    let mut tick = tokio::time::interval(Duration::from_millis(250));
    let mut stop = hub.stop.clone();
    loop {
        tokio::select! {
            _ = tick.tick() => {}
            _ = stop.changed() => return,
        }
        let now_ms = hub.now_ms();
        let lead_ms = hub.lead.as_secs_f64() * 1000.0;
        let mut rooms = hub.rooms();
        for r in rooms.values_mut() {
            let mut batch = Vec::new();
            for (pid, p) in r.participants.iter_mut() {
                let Some(assets) = hub.avatars.get(&p.avatar) else {
                    continue;
                };
                let from = p
                    .idle_until_ms
                    .max(p.busy_until_ms)
                    .max(now_ms + lead_ms.min(200.0));
                let to = now_ms + IDLE_AHEAD_MS;
                if to <= from {
                    continue;
                }
                let period = 1000.0 / hub.fps;
                let first = (from / period).ceil() as u32;
                let last = (to / period).floor() as u32;
                if p.busy_until_ms > p.idle_until_ms {
                    // After speech, the rest pose is drawn again first.
                    p.idle_last = None;
                }
                for i in first..=last {
                    let f = idle_frame(i, hub.fps);
                    let look = xsheet_view::look(&assets.avatar, hub.fps, hub.draw, &f);
                    let key = (
                        f.eyes as u8,
                        look.idle.map_or(0, |s| s.idle.kind as u8 + 1),
                        look.pose,
                        look.idle.map_or(0, |s| s.lift_px),
                    );
                    if p.idle_last != Some(key) {
                        p.idle_last = Some(key);
                        batch.push(frame_text(
                            &hub,
                            &assets.avatar,
                            *pid,
                            None,
                            &f,
                            0.0,
                            now_ms,
                        ));
                    }
                }
                p.idle_until_ms = (f64::from(last) + 1.0) * period;
            }
            if !batch.is_empty() {
                let n = batch.len() as u64;
                broadcast(&hub, r, Arc::new(batch), n);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Any text from a page is a request within the limits or a refusal that says what is
        /// wrong; never a panic.
        #[test]
        fn any_frame_is_a_request_or_a_refusal(text in any::<String>()) {
            let limits = Limits::default();
            match parse_request(&limits, &text) {
                Ok(Request::Say { text, client_ref }) => {
                    prop_assert!(text.chars().count() <= limits.text_chars);
                    prop_assert!(client_ref.is_none_or(|r| r.chars().count() <= 64));
                }
                Ok(Request::Ping) => {}
                Err(r) => prop_assert!(!r.code.is_empty() && r.message.len() > 10),
            }
        }

        /// Say requests with any text: within the limits and with known tags, taken as they
        /// are; else refused, and kept open unless malformed.
        #[test]
        fn say_requests_are_checked(t in ".{0,400}", r in proptest::option::of(".{0,80}")) {
            let limits = Limits::default();
            let frame = json!({ "type": "say", "text": t, "ref": r }).to_string();
            match parse_request(&limits, &frame) {
                Ok(Request::Say { text, client_ref }) => {
                    prop_assert_eq!(&text, &t);
                    prop_assert_eq!(client_ref, r);
                }
                Ok(Request::Ping) => prop_assert!(false, "a say became a ping"),
                Err(e) => {
                    let long_ref = r.is_some_and(|r| r.chars().count() > 64);
                    // A text that cannot be said is refused; the connection stays.
                    prop_assert!(long_ref || !e.fatal, "{} {}", e.code, e.message);
                    prop_assert!(long_ref || t.chars().count() > limits.text_chars
                        || xsheet_cuts::transcript::strip_tags(&t)
                            .map_or(true, |p| !p.chars().any(char::is_alphanumeric)),
                        "{t:?} refused: {} {}", e.code, e.message);
                }
            }
        }

        /// Percent-encoded UTF-8 decodes back to itself.
        #[test]
        fn percent_encoding_round_trips(t in any::<String>()) {
            let encoded: String = t
                .bytes()
                .map(|b| if b.is_ascii_alphanumeric() { (b as char).to_string() } else { format!("%{b:02X}") })
                .collect();
            prop_assert_eq!(percent_decode(&encoded), Some(t));
        }
    }

    #[test]
    fn percent_decoding_round_trips_and_refuses_broken_escapes() {
        assert_eq!(
            percent_decode("I%20%3Clove%3E%20you").as_deref(),
            Some("I <love> you")
        );
        assert_eq!(percent_decode("caf%C3%A9").as_deref(), Some("café"));
        assert_eq!(percent_decode("plain").as_deref(), Some("plain"));
        assert_eq!(percent_decode("%"), None);
        assert_eq!(percent_decode("%4"), None);
        assert_eq!(percent_decode("%zz"), None);
        assert_eq!(percent_decode("%FF%FE"), None, "not UTF-8");
        assert_eq!(percent_decode("%C3"), None, "cut UTF-8");
        assert_eq!(percent_decode("é%"), None);
    }

    #[test]
    fn names_are_names() {
        for good in ["lobby", "room-1", "A_b"] {
            assert!(is_name(good, 32), "{good}");
        }
        for bad in ["", "..", "a/b", "a b", "<b>", "x\0", "é", &"a".repeat(33)] {
            assert!(!is_name(bad, 32), "{bad:?}");
        }
        assert_eq!(shown("a\u{7}b"), "a?b");
        assert_eq!(shown(&"x".repeat(50)).chars().count(), 41);
    }

    #[test]
    fn idle_frames_blink_once_in_every_four_seconds() {
        let fps = 30.0;
        let frames: Vec<Frame> = (0..30 * 40).map(|i| idle_frame(i, fps)).collect();
        assert!(frames
            .iter()
            .all(|f| f.phone.is_pause() && f.emotion.is_none() && f.from == Key::REST));
        let starts: Vec<u32> = frames
            .windows(2)
            .filter(|w| w[0].eyes == Eyes::Open && w[1].eyes != Eyes::Open)
            .map(|w| w[1].index)
            .collect();
        assert_eq!(starts.len(), 10, "{starts:?}");
        let gaps: Vec<u32> = starts.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.iter().any(|g| *g != gaps[0]), "regular: {gaps:?}");
        // Half, closed, closed, half.
        let s = starts[0] as usize;
        let eyes: Vec<Eyes> = frames[s..s + 5].iter().map(|f| f.eyes).collect();
        assert_eq!(
            eyes,
            [Eyes::Half, Eyes::Blink, Eyes::Blink, Eyes::Half, Eyes::Open]
        );
    }
}
