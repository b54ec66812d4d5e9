//! The chat in a real headless Chromium: two participants in one room, on two pages. A message
//! typed on one page is spoken by eSpeak NG on the server and plays on both: each page decodes
//! the speech and starts it in its AudioContext, gets every frame ahead of its time, draws the
//! speaker's canvas exactly as `Drawer::draw` draws the server's frames (sampled frames compared
//! pixel by pixel), and shows the message's emotion on the face. Between messages both pages
//! draw idle frames, also as `Drawer::draw` draws them.
//!
//! Skipped, with a message, when no `chromium` or no `espeak-ng` is installed.

use std::time::{Duration, Instant};

use serde_json::{json, Value};
use xsheet_chat::{serve, ChatConfig};
use xsheet_render::{DrawOptions, Drawer};
use xsheet_test_support::devtools::{base64, find_chromium, max_diff, Browser, Cdp};

fn wait_for(cdp: &mut Cdp, what: &str, expression: &str, secs: u64) -> Value {
    let deadline = Instant::now() + Duration::from_secs(secs);
    loop {
        let v = cdp.json(expression).unwrap_or(Value::Null);
        if !v.is_null() && v != json!(false) {
            return v;
        }
        let state = cdp.json("window.xsheetChat").unwrap_or(Value::Null);
        assert!(
            Instant::now() < deadline,
            "{what}: not within {secs} s; the page: {}",
            abridged(&state)
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The page's state without the sampled pictures.
fn abridged(state: &Value) -> String {
    let mut s = state.clone();
    if let Some(samples) = s.get_mut("samples") {
        *samples = json!(samples.as_array().map_or(0, Vec::len));
    }
    s.to_string()
}

fn png(data_url: &str) -> image::RgbaImage {
    let data = data_url.split_once(',').map_or("", |(_, d)| d);
    image::load_from_memory(&base64(data))
        .expect("decode a canvas")
        .to_rgba8()
}

#[test]
fn two_pages_play_a_message_in_sync() {
    let Some(exe) = find_chromium() else {
        println!("skipped: no chromium on PATH (apt-get install chromium, or set XSHEET_CHROMIUM)");
        return;
    };
    if let Err(e) = xsheet_tts::engine("espeak", None) {
        println!("skipped: no eSpeak NG ({e}); apt-get install espeak-ng");
        return;
    }
    let server = serve(ChatConfig::default()).expect("serve");
    let token = server.create_room("lobby").expect("room");
    let url = server.join_url("lobby", &token);
    let tmp = std::env::temp_dir().join(format!("xsheet-chat-browser-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("temp dir");
    let browser = Browser::launch(&exe, &tmp).expect("start chromium");
    let mut pages = Vec::new();
    // Bob's name is markup: it must show as text.
    let bob = "<b>Bob</b> &amp; <img src=x>";
    for name in ["Ann", bob] {
        let mut cdp = browser.open(&url, 800, 700).expect("open a page");
        wait_for(
            &mut cdp,
            "the page is ready",
            "window.xsheetChat && window.xsheetChat.ready",
            30,
        );
        // The token came through the URL's fragment into the form.
        let filled = cdp
            .eval("document.getElementById('token').value")
            .expect("eval");
        assert_eq!(filled, json!(token));
        cdp.eval(&format!(
            "document.getElementById('name').value = {name:?}; \
             document.getElementById('join-button').click(); true"
        ))
        .expect("join");
        wait_for(&mut cdp, "joined", "window.xsheetChat.joined", 20);
        cdp.eval("window.xsheetChat.sampleEvery = 7; true")
            .expect("eval");
        pages.push(cdp);
    }
    for cdp in pages.iter_mut() {
        wait_for(
            cdp,
            "both participants shown",
            "Object.keys(window.xsheetChat.participants).length === 2 && document.querySelectorAll('#people canvas').length === 2",
            20,
        );
    }
    let ann = pages[0]
        .json("window.xsheetChat.you")
        .expect("eval")
        .as_u64()
        .expect("Ann's id");

    // Ann types a message with an emotion tag and presses Say.
    let text = "Hello Bob. This movie is wonderful <love>! Do you like it? <question>";
    pages[0]
        .eval(&format!(
            "document.getElementById('text').value = {text:?}; \
             document.getElementById('send').click(); true"
        ))
        .expect("say");
    let mut id = 0;
    for cdp in pages.iter_mut() {
        let m = wait_for(
            cdp,
            "the message arrives",
            "window.xsheetChat.messages[0]",
            60,
        );
        id = m["id"].as_u64().expect("id");
        assert_eq!(m["from"], json!(ann));
        assert_eq!(m["text"], json!(text));
        let frames = m["frames"].as_u64().expect("frames");
        wait_for(
            cdp,
            "every frame drawn",
            &format!("window.xsheetChat.perMsg[{id}].drawn === {frames}"),
            30,
        );
        wait_for(
            cdp,
            "the speech ends",
            &format!("window.xsheetChat.audio[{id}].ended"),
            20,
        );
    }
    let animation = server
        .message_frames("lobby", id)
        .expect("the message's frames");
    let avatar = server.avatar("default").expect("avatar");
    let drawer = Drawer::new(&avatar, animation.fps, DrawOptions::default());
    assert!(
        animation
            .frames
            .iter()
            .any(|f| f.emotion == Some(xsheet_core::Emotion::Love)),
        "the rules put the emotion on frames: words {:?}",
        animation.words
    );
    for (who, cdp) in ["Ann", "Bob"].iter().zip(pages.iter_mut()) {
        let s = cdp.json("window.xsheetChat").expect("state");
        let m = &s["messages"][0];
        let audio = &s["audio"][id.to_string()];
        let per = &s["perMsg"][id.to_string()];
        println!(
            "{who}: audio {audio}; frames received {} drawn {} min lead {:.0} ms; poses {}; \
             samples {}; errors {}",
            per["received"],
            per["drawn"],
            per["minLeadMs"].as_f64().unwrap_or(f64::NAN),
            s["poses"],
            s["samples"].as_array().map_or(0, Vec::len),
            s["errors"]
        );
        assert_eq!(s["errors"], json!([]), "{who}");
        // The speech reached the page and started in its AudioContext, on time.
        assert!(
            audio["bytes"].as_u64().unwrap_or(0) > 10_000,
            "{who}: {audio}"
        );
        assert_eq!(audio["started"], json!(true), "{who}: {audio}");
        assert_eq!(audio["late"], json!(false), "{who}: {audio}");
        assert_eq!(audio["contextState"], json!("running"), "{who}: {audio}");
        assert_eq!(audio["ended"], json!(true), "{who}: {audio}");
        let speech = audio["duration"].as_f64().unwrap_or(0.0);
        assert!(
            speech > 1.0 && speech <= animation.duration + 0.05,
            "{who}: {speech} s"
        );
        // Every frame arrived, ahead of its time.
        assert_eq!(per["received"], json!(animation.frames.len()), "{who}");
        assert_eq!(m["frames"], json!(animation.frames.len()), "{who}");
        let lead = per["minLeadMs"].as_f64().unwrap_or(-1.0);
        assert!(
            lead > 0.0,
            "{who}: a frame arrived {lead} ms before its time"
        );
        assert_eq!(s["frames"]["arrivedLate"], json!(0), "{who}");
        // The emotion shows on the face.
        assert!(
            s["poses"]["love"].as_u64().unwrap_or(0) > 0,
            "{who}: {}",
            s["poses"]
        );
        // The canvas is what the renderer draws, for every sampled frame.
        let samples = s["samples"].as_array().cloned().unwrap_or_default();
        let mut compared = 0;
        let mut love_seen = false;
        for sample in &samples {
            if sample["msg"] != json!(id) {
                continue;
            }
            assert_eq!(sample["who"], json!(ann), "{who}: only Ann speaks");
            let i = sample["frame"].as_u64().expect("frame") as usize;
            let frame = animation.frames[i];
            let canvas = png(sample["png"].as_str().unwrap_or(""));
            let want = drawer.draw(&frame);
            let diff = max_diff(&canvas, &want);
            assert!(
                diff <= 2,
                "{who}: frame {i} ({:?}, pose {}) drawn unlike the renderer, by {diff}",
                frame.emotion,
                sample["pose"]
            );
            assert_eq!(
                sample["pose"],
                json!(drawer.pose(&frame).name()),
                "{who}: frame {i}"
            );
            love_seen |= sample["pose"] == json!("love");
            compared += 1;
        }
        println!(
            "{who}: {compared} sampled frames equal Drawer::draw (max channel difference <= 2)"
        );
        assert!(compared >= 5, "{who}: only {compared} samples");
        assert!(love_seen, "{who}: no sampled frame shows the emotion");
        // The message is in the log, as text.
        let shown = cdp
            .eval("document.querySelector('#log li:last-child span:last-child').textContent")
            .expect("eval");
        assert_eq!(shown, json!(text), "{who}");
    }

    // Everything shown is text: Bob's name is in the captions as he wrote it, and no element
    // came of it.
    for cdp in pages.iter_mut() {
        let captions = cdp
            .json("Array.from(document.querySelectorAll('figcaption')).map((c) => c.textContent)")
            .expect("captions");
        assert!(
            captions.as_array().is_some_and(|c| c
                .iter()
                .any(|t| t.as_str().is_some_and(|t| t.starts_with(bob)))),
            "{captions}"
        );
        let markup = cdp
            .json("document.querySelectorAll('#people b, #people img, #log b, #log img').length")
            .expect("eval");
        assert_eq!(markup, json!(0));
    }

    // Bob sends a voice message: the page encodes samples (the fixture love.wav) as WAV and
    // uploads it with its text; the server aligns it, and it plays on both pages.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let audio = xsheet_decode::read_all_16k(root.join("fixtures/love.wav")).expect("love.wav");
    let samples: Vec<String> = audio.samples.iter().map(|s| format!("{s:.5}")).collect();
    let answer = pages[1]
        .eval(&format!(
            "(async () => {{ const api = window.xsheetChatApi; \
               const wav = api.encodeWav(api.to16k(new Float32Array([{}]), 16000), 16000); \
               return await api.sendVoice(wav, 'I love <love> you'); }})()",
            samples.join(",")
        ))
        .expect("upload");
    println!("voice upload: {answer}");
    assert_eq!(answer["status"], json!(202), "{answer}");
    let bob_id = pages[1].json("window.xsheetChat.you").expect("eval");
    for (who, cdp) in ["Ann", "Bob"].iter().zip(pages.iter_mut()) {
        let m = wait_for(
            cdp,
            "the voice message arrives",
            "window.xsheetChat.messages[1]",
            90,
        );
        assert_eq!(m["kind"], json!("voice"), "{who}: {m}");
        assert_eq!(m["from"], bob_id, "{who}: {m}");
        assert_eq!(m["text"], json!("I love <love> you"), "{who}: {m}");
        let vid = m["id"].as_u64().expect("id");
        let frames = m["frames"].as_u64().expect("frames");
        wait_for(
            cdp,
            "every frame of the voice message drawn",
            &format!("window.xsheetChat.perMsg[{vid}].drawn === {frames}"),
            30,
        );
        let audio = wait_for(
            cdp,
            "the voice plays",
            &format!("window.xsheetChat.audio[{vid}].started && window.xsheetChat.audio[{vid}]"),
            10,
        );
        let per = cdp
            .json(&format!("window.xsheetChat.perMsg[{vid}]"))
            .expect("eval");
        println!("{who}: voice message {vid}: audio {audio}; frames {per}");
        assert_eq!(audio["late"], json!(false), "{who}");
        assert!(
            per["minLeadMs"].as_f64().unwrap_or(-1.0) > 0.0,
            "{who}: {per}"
        );
        let animation = server.message_frames("lobby", vid).expect("frames");
        assert_eq!(animation.frames.len() as u64, frames);
        assert!(
            animation
                .words
                .iter()
                .any(|w| w.word.eq_ignore_ascii_case("love")),
            "{:?}",
            animation.words
        );
        let samples = cdp
            .json(&format!(
                "window.xsheetChat.samples.filter((s) => s.msg === {vid})"
            ))
            .expect("samples");
        let mut compared = 0;
        for sample in samples.as_array().cloned().unwrap_or_default() {
            let i = sample["frame"].as_u64().expect("frame") as usize;
            let frame = animation.frames[i];
            let diff = max_diff(
                &png(sample["png"].as_str().unwrap_or("")),
                &drawer.draw(&frame),
            );
            assert!(diff <= 2, "{who}: voice frame {i} differs by {diff}");
            compared += 1;
        }
        println!("{who}: {compared} sampled frames of the voice message equal Drawer::draw");
        assert!(compared >= 2, "{who}");
    }

    // Between messages both avatars idle, drawn as the renderer draws the server's idle frames.
    for (who, cdp) in ["Ann", "Bob"].iter().zip(pages.iter_mut()) {
        let s = wait_for(
            cdp,
            "idle frames drawn for both",
            "window.xsheetChat.idle.drawn >= 4 && Object.keys(window.xsheetChat.lastDrawn).length === 2 && window.xsheetChat.idle",
            10,
        );
        println!("{who}: idle {s}");
        for pid in cdp
            .json("Object.keys(window.xsheetChat.participants)")
            .expect("ids")
            .as_array()
            .cloned()
            .unwrap_or_default()
        {
            let pid = pid.as_str().unwrap_or("0").to_string();
            let got = cdp
                .json(&format!(
                    "({{ last: window.xsheetChat.lastDrawn[{pid}], png: document.getElementById('avatar-{pid}').toDataURL('image/png') }})"
                ))
                .expect("idle canvas");
            if got["last"]["msg"] != Value::Null {
                continue;
            }
            let index = got["last"]["frame"].as_u64().expect("frame") as u32;
            let frame = server.idle_frame(index);
            let diff = max_diff(
                &png(got["png"].as_str().unwrap_or("")),
                &drawer.draw(&frame),
            );
            println!(
                "{who}: participant {pid} idle frame {index} ({:?}): difference {diff}",
                got["last"]
            );
            assert!(
                diff <= 2,
                "{who}: idle frame {index} drawn unlike the renderer, by {diff}"
            );
        }
    }
    let stats = server.stats();
    println!("server: {stats:?}");
    assert_eq!(stats.messages, 2);
    assert_eq!(stats.connected, 2);
}
