//! A message's way: queued for the speech workers, then delivered with its frames to every
//! page of the room, and kept for late joiners.

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use base64::Engine as _;
use serde_json::{json, Value};
use xsheet_avatar::Avatar;
use xsheet_core::Frame;

use super::hub::{fatal, refuse, Entry, Hub, Out, Participant, Refusal, Room};
use crate::speech::{Job, Spoken, Work};

/// Sends `text` to one participant, if they are still there.
pub(super) fn tell(hub: &Hub, room: &str, pid: u32, text: String) {
    let rooms = hub.rooms();
    if let Some(p) = rooms.get(room).and_then(|r| r.participants.get(&pid)) {
        let _ = p.tx.try_send(Arc::new(vec![text]));
    }
}

/// Queues a message for the speech workers; when it is spoken, it goes to the whole room.
/// Returns its id.
pub(super) fn submit(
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
pub(super) fn frame_text(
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
    let room = m.room.as_str();
    let (pid, id, kind) = (m.pid, m.id, m.kind);
    let now_ms = hub.now_ms();
    let lead_ms = hub.lead.as_secs_f64() * 1000.0;
    let length_ms = spoken.animation.duration * 1000.0;
    let (name, avatar_name) = m.speaker;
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
    let text = m.shown_text.unwrap_or_else(|| spoken.words.clone());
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
pub(super) fn broadcast(hub: &Hub, r: &mut Room, batch: Out, frames: u64) {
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
pub(super) fn participant_json(pid: u32, p: &Participant) -> Value {
    json!({ "id": pid, "name": p.name, "avatar": p.avatar, "voice": p.voice })
}
