//! What every route and session shares: the avatars and voices on offer, the rooms and their
//! participants, the counters, and the refusals a page is answered with.

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use serde_json::json;
use tokio::sync::{mpsc, watch};
use xsheet_avatar::Avatar;
use xsheet_core::Animation;
use xsheet_render::DrawOptions;

use crate::speech::Speakers;
use crate::token::Secret;
use crate::{ChatError, Limits};

/// One avatar as the pages load it.
#[derive(Debug)]
pub(super) struct AvatarAssets {
    pub(super) avatar: Arc<Avatar>,
    pub(super) info: String,
    pub(super) files: HashMap<String, Vec<u8>>,
}

/// One voice on offer.
#[derive(Debug, Clone)]
pub(super) struct VoiceChoice {
    /// `engine/voice`, as the page names it.
    pub(super) id: String,
    pub(super) engine: String,
    pub(super) voice: String,
    pub(super) description: String,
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
pub(super) struct Counters {
    pub(super) messages: AtomicU64,
    pub(super) frames: AtomicU64,
    pub(super) errors: AtomicU64,
    pub(super) closed: AtomicU64,
    pub(super) connected: AtomicU64,
}

/// A participant, as the room knows them.
#[derive(Debug)]
pub(super) struct Participant {
    pub(super) name: String,
    pub(super) avatar: String,
    pub(super) voice: String,
    pub(super) key: Secret,
    pub(super) tx: mpsc::Sender<Out>,
    /// When their recent messages came, for the rate limit.
    pub(super) recent: VecDeque<Instant>,
    /// The stream time (ms) their avatar's current speech ends.
    pub(super) busy_until_ms: f64,
    /// The stream time (ms) up to which idle frames have been sent.
    pub(super) idle_until_ms: f64,
    /// The look of the last idle frame sent (only changes are sent).
    pub(super) idle_last: Option<(u8, u8, &'static str, u32)>,
}

/// What goes to one page: WebSocket texts, in order.
pub(super) type Out = Arc<Vec<String>>;

/// A message kept for late joiners.
#[derive(Debug, Clone)]
pub(super) struct Entry {
    pub(super) id: u64,
    pub(super) from: u32,
    pub(super) name: String,
    pub(super) avatar: String,
    pub(super) kind: &'static str,
    pub(super) text: String,
    pub(super) at_ms: f64,
    pub(super) animation: Arc<Animation>,
}

#[derive(Debug)]
pub(super) struct Room {
    pub(super) token: Secret,
    pub(super) participants: BTreeMap<u32, Participant>,
    pub(super) next_pid: u32,
    pub(super) next_msg: u64,
    pub(super) history: VecDeque<Entry>,
}

/// What every route and session shares.
#[derive(Debug)]
pub(super) struct Hub {
    pub(super) start: Instant,
    pub(super) limits: Limits,
    pub(super) lead: Duration,
    pub(super) fps: f64,
    pub(super) draw: DrawOptions,
    pub(super) rules: xsheet_rules::Config,
    pub(super) open_rooms: bool,
    pub(super) idle: bool,
    pub(super) avatars: HashMap<String, AvatarAssets>,
    pub(super) voices: Vec<VoiceChoice>,
    pub(super) lists: String,
    pub(super) rooms: Mutex<HashMap<String, Room>>,
    pub(super) speakers: Speakers,
    pub(super) counters: Counters,
    pub(super) stop: watch::Receiver<bool>,
}

/// An error answered to a page: a code the page can act on and a sentence to show.
#[derive(Debug)]
pub(super) struct Refusal {
    pub(super) code: &'static str,
    pub(super) message: String,
    /// The connection closes after it.
    pub(super) fatal: bool,
}

pub(super) fn refuse(code: &'static str, message: impl Into<String>) -> Refusal {
    Refusal {
        code,
        message: message.into(),
        fatal: false,
    }
}

pub(super) fn fatal(code: &'static str, message: impl Into<String>) -> Refusal {
    Refusal {
        code,
        message: message.into(),
        fatal: true,
    }
}

pub(super) fn error_text(code: &str, message: &str) -> String {
    json!({ "type": "error", "code": code, "error": message }).to_string()
}

impl Hub {
    pub(super) fn now_ms(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * 1000.0
    }

    pub(super) fn rooms(&self) -> MutexGuard<'_, HashMap<String, Room>> {
        // A panic while holding the lock cannot leave a room half-changed in a way that
        // matters more than stopping the chat would.
        self.rooms.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(super) fn create_room(&self, name: &str) -> Result<Secret, ChatError> {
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

    pub(super) fn stats(&self) -> Stats {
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
    pub(super) fn rules_for(&self, avatar: &str) -> xsheet_rules::Config {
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
pub(super) fn shown(s: &str) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
