//! The HTTP routes: the page and its scripts, the lists, the avatars' pictures, making a room,
//! and a voice message's upload.

use std::sync::atomic::Ordering;
use std::sync::Arc;

use axum::body::{Body, Bytes};
use axum::extract::{DefaultBodyLimit, Path, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use serde_json::{json, Value};

use super::flow::submit;
use super::hub::Hub;
use super::session::{check_text, ws};
use crate::speech::Work;

const PAGE: &str = include_str!("../page.html");

const CHAT_JS: &str = include_str!("../chat.js");

/// Every route, on the hub.
pub(super) fn router(hub: Arc<Hub>) -> Router {
    let upload_limit = hub.limits.upload_bytes;
    Router::new()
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
        .with_state(hub)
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
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], PAGE).into_response()
}

async fn chat_js() -> Response {
    xsheet_view::http::javascript(CHAT_JS)
}

async fn draw_js() -> Response {
    xsheet_view::http::javascript(xsheet_view::DRAW_JS)
}

async fn lists_route(State(hub): State<Arc<Hub>>) -> Response {
    xsheet_view::http::json(hub.lists.clone())
}

async fn avatar_json(State(hub): State<Arc<Hub>>, Path(name): Path<String>) -> Response {
    match hub.avatars.get(&name) {
        Some(a) => xsheet_view::http::json(a.info.clone()),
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
    let seconds = match xsheet_decode::WavSource::from_reader(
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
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
}
