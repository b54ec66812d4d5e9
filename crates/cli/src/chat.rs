//! `xsheet chat`: the chat server (xsheet-chat), from the command line.

use std::net::SocketAddr;
use std::time::Duration;

use anyhow::Result;
use clap::Args;
use xsheet::chat::{ChatConfig, Limits};

/// `xsheet chat` arguments.
#[derive(Args)]
pub struct ChatArgs {
    /// Where to listen. Anything but loopback needs --allow-remote.
    #[arg(long, default_value = "127.0.0.1:8080", value_name = "ADDR:PORT")]
    pub bind: SocketAddr,
    /// Listen on a non-loopback address (a warning is printed: put TLS in front of it).
    #[arg(long)]
    pub allow_remote: bool,
    /// A room to make at start; its link, with its token, is printed. Repeatable.
    #[arg(long = "room", value_name = "NAME")]
    pub rooms: Vec<String>,
    /// Visitors may not make rooms on the page: only the --room rooms exist.
    #[arg(long)]
    pub closed: bool,
    /// An avatar to offer, by name (repeatable; default: every installed one).
    #[arg(long = "avatar", value_name = "NAME")]
    pub avatars: Vec<String>,
    /// A speech engine whose voices to offer (repeatable; default: espeak, festival, piper,
    /// those installed).
    #[arg(long = "engine", value_name = "NAME")]
    pub engines: Vec<String>,
    /// Speech worker threads.
    #[arg(long, default_value_t = 2)]
    pub workers: usize,
    /// Characters of a typed message.
    #[arg(long, default_value_t = Limits::default().text_chars)]
    pub max_chars: usize,
    /// Messages a participant may send a minute.
    #[arg(long, default_value_t = Limits::default().messages_per_minute)]
    pub per_minute: usize,
    /// Participants in a room.
    #[arg(long, default_value_t = Limits::default().participants_per_room)]
    pub max_participants: usize,
    /// Rooms on the server.
    #[arg(long, default_value_t = Limits::default().rooms)]
    pub max_rooms: usize,
    /// Seconds of a voice message.
    #[arg(long, default_value_t = Limits::default().upload_seconds)]
    pub max_seconds: f64,
    /// Messages a room keeps for late joiners.
    #[arg(long, default_value_t = Limits::default().history)]
    pub history: usize,
    /// Connections open at once (pages and their WebSockets); past it, a connection is refused.
    #[arg(long, default_value_t = Limits::default().connections)]
    pub max_connections: usize,
}

/// Runs `xsheet chat` until it is interrupted.
pub fn chat(args: ChatArgs) -> Result<()> {
    let avatars = if args.avatars.is_empty() {
        xsheet::avatar::avatar_names()
    } else {
        args.avatars
    };
    let engines = if args.engines.is_empty() {
        ["espeak", "festival", "piper"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        args.engines
    };
    let limits = Limits {
        text_chars: args.max_chars,
        messages_per_minute: args.per_minute,
        participants_per_room: args.max_participants,
        rooms: args.max_rooms,
        upload_seconds: args.max_seconds,
        history: args.history,
        connections: args.max_connections,
        ..Limits::default()
    };
    let server = xsheet::chat::serve(ChatConfig {
        bind: args.bind,
        allow_remote: args.allow_remote,
        avatars,
        engines,
        limits,
        workers: args.workers,
        open_rooms: !args.closed,
        ..ChatConfig::default()
    })?;
    println!("xsheet chat on {}", server.url());
    println!("voices: {}", server.voices().join(", "));
    for room in &args.rooms {
        let token = server.create_room(room)?;
        println!("room {room}: {}", server.join_url(room, &token));
    }
    if args.rooms.is_empty() && !args.closed {
        println!("make a room on the page, or start with --room NAME");
    }
    if !server.wait_warm(Duration::from_secs(120)) {
        crate::warn("the speech workers are still loading their engines; messages wait for them");
    }
    println!("Ctrl-C stops it.");
    loop {
        std::thread::sleep(Duration::from_secs(3600));
    }
}
