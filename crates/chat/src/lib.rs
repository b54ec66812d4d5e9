//! The xsheet chat: rooms in the browser where every message is spoken and lip-synced.
//!
//! [`serve`] starts an axum server on a tokio runtime of its own thread and returns a
//! [`ChatServer`] handle. Each participant enters a room with its token, picks a name, an avatar
//! and a voice from the server's lists, and types messages with emotion tags (`"I <love> it"`).
//! Each message becomes speech on the server (a TTS engine of `xsheet-tts`, run on speech worker
//! threads), its phone cuts become frames (the rule engine, with the speaker's avatar keymap),
//! and every page of the room gets the speech and the frames ahead of their time, plays the
//! speech and draws the speaker's mouth in sync, the emotions over the speech and at sentence
//! ends. Between messages the avatars idle: blinks, glances and shrugs (METHOD.md 6.3), sent as
//! idle frames. A voice message recorded in the page (a WAV upload) is aligned with its text, or
//! recognised without it. A room keeps its last messages for late joiners.
//!
//! # Security
//!
//! - Loopback by default; another address only with [`ChatConfig::allow_remote`], and a warning
//!   on stderr.
//! - A room is entered with its token: 128 bits from the operating system's CSPRNG, compared in
//!   constant time ([`token::Secret`]), unrelated to the room's name. A wrong token and an
//!   unknown room get the same answer.
//! - Every limit of [`Limits`] is answered with a clear error, and the server goes on.
//! - Avatars and voices are looked up by name in lists made at start; nothing a user sends
//!   reaches the file system.
//! - The page shows everything with `textContent` (never `innerHTML`), under a Content Security
//!   Policy that allows no inline script.
//! - A malformed frame on the socket (not JSON, binary, too big, a join that is not one) gets an
//!   error and closes that connection only.
//! - At most [`Limits::connections`] connections are open at once (a connection past it gets
//!   `503` and is closed), and a WebSocket that sends no join within [`Limits::join_wait`] is
//!   closed. Every answer carries `X-Content-Type-Options: nosniff`, `Referrer-Policy:
//!   no-referrer` and the policy ([`xsheet_view::http`], the live view's bootstrap too).
//! - Request bodies are limited: a `Content-Length` over the limit is refused before the body is
//!   read.
//!
//! # The WebSocket protocol (`/ws`, JSON text frames)
//!
//! The page first sends
//! `{"type":"join","room":R,"token":T,"name":N,"avatar":A,"voice":V}`, then
//! `{"type":"say","text":"...","ref":"..."}` for each message (`ref`, optional, up to 64
//! characters, comes back in the `accepted` reply). The server sends `welcome` (the
//! participant's id and upload key, the stream clock, the participants, the history),
//! `joined`/`left`, `accepted`, `message` (the speech as a `data:audio/wav` URL, when it starts
//! on the stream clock, how many frames), `frame` (one per frame, the fields of
//! [`xsheet_view::frame_json`] plus `msg` and `who`) and `error` (`code`, `error`).

pub mod token;

mod server;
mod speech;

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::time::Duration;

pub use server::{serve, ChatServer, Stats};

/// The limits the server holds every participant to.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Characters of a typed message (tags included).
    pub text_chars: usize,
    /// Characters of a participant's name.
    pub name_chars: usize,
    /// Bytes of a voice message's WAV upload.
    pub upload_bytes: usize,
    /// Seconds of a voice message.
    pub upload_seconds: f64,
    /// Messages (typed or recorded) a participant may send in any 60 seconds.
    pub messages_per_minute: usize,
    /// Participants in one room.
    pub participants_per_room: usize,
    /// Rooms on the server.
    pub rooms: usize,
    /// Bytes of one WebSocket message from a page.
    pub ws_message_bytes: usize,
    /// Messages a room keeps for late joiners.
    pub history: usize,
    /// Messages waiting for the speech workers, server-wide; past it, a message is refused as
    /// "busy".
    pub queue: usize,
    /// Messages (batches of frames) waiting to be sent to one page; a page that falls this far
    /// behind is disconnected with an error rather than silently losing frames.
    pub outbox: usize,
    /// Connections open at once, server-wide: HTTP connections and WebSockets, joined or not
    /// ([`xsheet_view::http::Listen::max_connections`]); past it, a connection is refused with
    /// `503` and closed.
    pub connections: usize,
    /// How long a new WebSocket may take to send its join; past it, it gets a `timeout` error
    /// and is closed.
    pub join_wait: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            text_chars: 300,
            name_chars: 32,
            upload_bytes: 2_000_000,
            upload_seconds: 30.0,
            messages_per_minute: 12,
            participants_per_room: 12,
            rooms: 32,
            ws_message_bytes: 16 * 1024,
            history: 50,
            queue: 64,
            outbox: 256,
            connections: xsheet_view::http::MAX_CONNECTIONS,
            join_wait: Duration::from_secs(5),
        }
    }
}

/// How the chat is served.
#[derive(Debug, Clone)]
pub struct ChatConfig {
    /// Where to listen; 127.0.0.1 on a free port by default.
    pub bind: SocketAddr,
    /// Allow a bind address other than loopback (a warning is printed on stderr).
    pub allow_remote: bool,
    /// The avatars offered, by name (`xsheet_avatar::find_avatar`); loaded at start.
    pub avatars: Vec<String>,
    /// The speech engines whose voices are offered (`espeak`, `festival`, `piper`); an engine
    /// that is not installed is left out with a warning.
    pub engines: Vec<String>,
    /// The limits.
    pub limits: Limits,
    /// How long after the speech is ready it starts on every page: the time the pages have to
    /// receive and decode it.
    pub lead: Duration,
    /// Speech worker threads (each runs one engine call at a time).
    pub workers: usize,
    /// The rule engine's settings (fps, rules); each avatar's keymap replaces the keymap.
    pub rules: xsheet_rules::Config,
    /// The recogniser and aligner for voice messages.
    pub ears: xsheet_pipeline::EarsOptions,
    /// Whether visitors may create rooms (`POST /api/rooms`); the server's owner can always
    /// ([`ChatServer::create_room`]).
    pub open_rooms: bool,
    /// Idle frames (blinks, glances, shrugs) between messages.
    pub idle: bool,
}

impl Default for ChatConfig {
    fn default() -> Self {
        ChatConfig {
            bind: SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 0),
            allow_remote: false,
            avatars: vec!["default".to_string()],
            engines: vec!["espeak".to_string()],
            limits: Limits::default(),
            lead: Duration::from_millis(500),
            workers: 1,
            rules: xsheet_rules::Config::default(),
            // A voice message's own text is taken as it is (not checked against what Whisper
            // hears): the speaker knows what they said.
            ears: xsheet_pipeline::EarsOptions {
                no_check: true,
                ..xsheet_pipeline::EarsOptions::default()
            },
            open_rooms: true,
            idle: true,
        }
    }
}

/// What can stop the chat from starting, or a room from being made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ChatError {
    /// A setting is wrong (no avatar, no voice, the rules' settings).
    #[error("chat: {0}")]
    Config(String),
    /// An avatar did not load.
    #[error("chat: avatar '{name}': {source}")]
    Avatar {
        /// Its name.
        name: String,
        /// Why.
        source: xsheet_core::Error,
    },
    /// The socket or the runtime.
    #[error("chat: {0}")]
    Io(#[from] std::io::Error),
    /// The server did not start: a remote address without `allow_remote`, the socket, the
    /// runtime or its thread.
    #[error("chat: {0}")]
    Serve(#[from] xsheet_view::http::ServeError),
    /// The random source failed.
    #[error("chat: no random numbers from the operating system: {0}")]
    Random(String),
    /// A room cannot be made: its name is taken or not a name, or the server holds its limit.
    #[error("{0}")]
    Room(String),
}
