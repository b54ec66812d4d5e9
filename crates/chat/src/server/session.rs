//! One page's WebSocket: the join, the requests it may send, and the answers to them.

use std::collections::VecDeque;
use std::sync::atomic::Ordering;
use std::sync::Arc;

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::response::Response;
use serde_json::{json, Value};
use tokio::sync::mpsc;

use super::flow::{participant_json, submit, tell};
use super::hub::{error_text, fatal, refuse, shown, Hub, Out, Participant, Refusal};
use crate::speech::Work;
use crate::token::Secret;
use crate::Limits;

pub(super) async fn ws(State(hub): State<Arc<Hub>>, upgrade: WebSocketUpgrade) -> Response {
    let max = hub.limits.ws_message_bytes;
    upgrade
        .max_message_size(max)
        .max_frame_size(max)
        .on_failed_upgrade(|_| {})
        .on_upgrade(move |socket| session(hub, socket))
}

/// A message's text within the limits: not too long, its emotion tags known, something to say.
pub(super) fn check_text(limits: &Limits, text: &str) -> Result<(), Refusal> {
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

/// Checks a join and puts the participant in the room: their id, their outbox, and the
/// welcome.
pub(super) fn join(hub: &Hub, v: &Value) -> Result<(String, u32, mpsc::Receiver<Out>), Refusal> {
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

pub(super) fn leave(hub: &Hub, room: &str, pid: u32) {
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
pub(super) async fn answer(hub: &Hub, socket: &mut WebSocket, r: Refusal) -> bool {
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
pub(super) async fn session(hub: Arc<Hub>, mut socket: WebSocket) {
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
    }
}
