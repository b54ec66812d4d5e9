//! The server: routes, rooms, participants and the WebSocket sessions.
//!
//! - `mod.rs`: [`ChatServer`] and [`serve`], started on [`xsheet_view::http`];
//! - `hub`: what every route and session shares (avatars, voices, rooms, counters, refusals);
//! - `routes`: the HTTP routes (page, scripts, lists, pictures, rooms, voice uploads);
//! - `session`: one page's WebSocket (the join, the requests, the answers);
//! - `flow`: a message's way through the speech workers to every page of its room;
//! - `idle`: the idle frames between messages.

mod flow;
mod hub;
mod idle;
mod routes;
mod session;

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::json;
use tokio::sync::watch;
use xsheet_avatar::Avatar;
use xsheet_core::{Animation, Emotion, Frame};
use xsheet_render::DrawOptions;

use crate::speech::Speakers;
use crate::{ChatConfig, ChatError, Limits};
use hub::{AvatarAssets, Counters, Hub, VoiceChoice};
use idle::{idle_frame, idle_loop};

pub use hub::Stats;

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
    let avatars = load_avatars(&config.avatars, fps)?;
    let voices = offered_voices(&config.engines)?;
    let warm = warm_voices(&voices);
    let lists = lists_json(&avatars, &voices, &config.limits, fps);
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
    let router = routes::router(hub.clone());
    let mut tasks: Vec<xsheet_view::http::Task> = Vec::new();
    if hub.idle {
        tasks.push(Box::pin(idle_loop(hub.clone())));
    }
    let server = xsheet_view::http::start(&listen, stop, router, tasks)?;
    Ok(ChatServer { server, hub })
}

/// The avatars offered, by name, loaded and their pictures encoded once.
fn load_avatars(names: &[String], fps: f64) -> Result<HashMap<String, AvatarAssets>, ChatError> {
    let mut avatars = HashMap::new();
    for name in names {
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
    Ok(avatars)
}

/// Every voice of the engines that are installed; an engine that is not is left out with a
/// warning.
fn offered_voices(engines: &[String]) -> Result<Vec<VoiceChoice>, ChatError> {
    let mut voices = Vec::new();
    for engine in engines {
        match xsheet_tts::engine(engine, None).and_then(|e| e.voices()) {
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
            engines.join(", ")
        )));
    }
    Ok(voices)
}

/// Each engine's first voice, to load the engine on every worker before the first message.
fn warm_voices(voices: &[VoiceChoice]) -> Vec<(String, String)> {
    let mut warm: Vec<(String, String)> = Vec::new();
    for v in voices {
        if !warm.iter().any(|(e, _)| *e == v.engine) {
            warm.push((v.engine.clone(), v.voice.clone()));
        }
    }
    warm
}

/// `/api/lists`: the avatars, voices, emotions and limits, for the page.
fn lists_json(
    avatars: &HashMap<String, AvatarAssets>,
    voices: &[VoiceChoice],
    l: &Limits,
    fps: f64,
) -> String {
    let mut avatar_names: Vec<&String> = avatars.keys().collect();
    avatar_names.sort();
    json!({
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
    .to_string()
}
