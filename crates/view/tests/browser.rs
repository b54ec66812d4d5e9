//! The live view in a real headless Chromium, driven over the Chrome DevTools Protocol: the page
//! loads the default avatar, a fixture plays at real-time pace, and the page must keep up, draw
//! every frame and none late, and its canvas must change. It must show the delay D it was given,
//! and draw the idle motions the server sends, to the pixel as the offline renderer does.
//!
//! Skipped, with a message, when no `chromium` is installed (`XSHEET_CHROMIUM` names another).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use xsheet_avatar::Avatar;
use xsheet_core::{Eyes, Frame, Key, Phone};
use xsheet_render::{DrawOptions, Drawer, IdleKind};
use xsheet_test_support::devtools::{find_chromium, max_diff, Browser, Cdp};
use xsheet_view::{play_paced, serve, FrameSender, ViewConfig, ViewServer};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// What the tests read of the page.
trait ViewPage {
    /// `window.xsheetView`, parsed (null before the page has set it).
    fn view_state(&mut self) -> Value;
    /// The canvas's pixels.
    fn view_canvas(&mut self) -> image::RgbaImage;
    /// A screenshot, saved.
    fn shot(&mut self, path: &Path) -> image::RgbaImage;
    /// A JavaScript expression's value.
    fn value(&mut self, expression: &str) -> Value;
}

impl ViewPage for Cdp {
    fn view_state(&mut self) -> Value {
        self.json("window.xsheetView").unwrap_or(Value::Null)
    }
    fn view_canvas(&mut self) -> image::RgbaImage {
        self.canvas("document.getElementById('view')")
            .expect("read the canvas")
    }
    fn shot(&mut self, path: &Path) -> image::RgbaImage {
        self.screenshot(path).expect("screenshot")
    }
    fn value(&mut self, expression: &str) -> Value {
        self.eval(expression).expect("evaluate")
    }
}

fn num(v: &Value, field: &str) -> i64 {
    v[field].as_i64().unwrap_or(-1)
}

/// A pause frame, eyes open, no emotion: the avatar at rest, where idle motions show.
fn rest(index: u32) -> Frame {
    let k = Key::new(1).expect("key");
    Frame {
        index,
        from: k,
        to: k,
        offset: 0,
        phone: Phone::Pau,
        phone_index: 0,
        eyes: Eyes::Open,
        emotion: None,
    }
}

fn idle_name(kind: IdleKind) -> &'static str {
    match kind {
        IdleKind::GlanceLeft => "glance_left",
        IdleKind::GlanceRight => "glance_right",
        IdleKind::Shrug => "shrug",
    }
}

/// Pushes one frame due now, waits until the page has drawn it, and returns the page's state.
fn show(cdp: &mut Cdp, sender: &FrameSender, frame: Frame) -> Value {
    sender.push(frame, sender.now());
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let s = cdp.view_state();
        if num(&s, "lastDrawnFrame") == i64::from(frame.index) {
            return s;
        }
        assert!(
            Instant::now() < deadline,
            "frame {} never drawn: {s}",
            frame.index
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A frame at rest in the first idle motion `kind` from frame `from` on: the one with the highest
/// lift (for a shrug, its top), else the motion's first frame.
fn find_idle(server: &ViewServer, from: u32, kind: IdleKind) -> Frame {
    let mut best: Option<(u32, Frame)> = None;
    for i in from..from + 30 * 120 {
        let f = rest(i);
        let Some(shown) = server.idle_at(&f).filter(|s| s.idle.kind == kind) else {
            if best.is_some() {
                break;
            }
            continue;
        };
        if best.is_none_or(|(lift, _)| shown.lift_px > lift) {
            best = Some((shown.lift_px, f));
        }
    }
    best.map(|(_, f)| f).expect("an idle motion of that kind")
}

#[test]
fn the_page_keeps_up_in_headless_chromium() {
    let Some(exe) = find_chromium() else {
        println!("skipped: no chromium on PATH (apt-get install chromium, or set XSHEET_CHROMIUM)");
        return;
    };
    let root = root();
    let avatar = Avatar::load(&root.join("models/avatars/default")).expect("default avatar");
    let cuts = xsheet_cuts::read_file(
        &root.join("fixtures/love.segs"),
        None,
        &xsheet_cuts::ReadOptions::default(),
    )
    .expect("love.segs")
    .cuts;
    let mut cuts = cuts;
    // The closing pause held to 4.5 s, for idle motions.
    if let Some(last) = cuts.phones.last_mut() {
        last.end = last.end.max(4.5);
    }
    let config = xsheet_rules::Config::default();
    let animation = xsheet_rules::animate(&cuts, &config).expect("animate");
    let n = animation.frames.len();
    let fps = animation.fps;
    // The push lead of play_paced; D, the pipeline's delay, is stated apart.
    let delay = Duration::from_millis(100);
    let delay_d = Duration::from_millis(150);
    let avatar = Arc::new(avatar);

    let server = serve(ViewConfig::new(avatar.clone(), fps).with_delay(delay_d)).expect("serve");
    let drawer = Drawer::new(&avatar, fps, DrawOptions::default());
    let idle_sent: Vec<(u32, &'static str, u32)> = animation
        .frames
        .iter()
        .filter_map(|f| {
            server
                .idle_at(f)
                .map(|s| (f.index, idle_name(s.idle.kind), s.lift_px))
        })
        .collect();
    assert!(!idle_sent.is_empty(), "no idle motion in the animation");
    // The middle of the speech, for a screenshot while talking.
    let speech: Vec<i64> = animation
        .frames
        .iter()
        .filter(|f| !f.phone.is_pause())
        .map(|f| i64::from(f.index))
        .collect();
    let speech_mid = speech[speech.len() / 2];
    let tmp = std::env::temp_dir().join(format!(
        "xsheet-view-test-{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos())
    ));
    std::fs::create_dir_all(&tmp).expect("temp dir");
    let browser = Browser::launch(&exe, &tmp).expect("start chromium");
    let mut cdp = browser
        .open(&server.url(), 480, 340)
        .expect("open the page");

    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let s = cdp.view_state();
        if s["ready"] == json!(true) && s["connected"] == json!(true) && server.clients() > 0 {
            break;
        }
        assert!(Instant::now() < deadline, "page never got ready: {s}");
        std::thread::sleep(Duration::from_millis(50));
    }
    let shot_start = cdp.shot(&tmp.join("start.png"));
    // D is shown as soon as the page is connected.
    let s = cdp.view_state();
    assert_eq!(s["delayDMs"].as_f64(), Some(150.0), "{s}");
    let shown_d = cdp.value("document.getElementById('s-d').textContent");
    assert_eq!(shown_d, json!("150 ms"));

    let sender = server.sender();
    let frames = animation.clone();
    let player = std::thread::spawn(move || play_paced(&frames, &sender, delay));
    let clock = server.sender();
    let delay_frames = (delay.as_secs_f64() * fps).ceil() as i64;
    let (mut max_lag, mut max_raw_lag, mut samples) = (0i64, 0i64, 0usize);
    let mut shot_mid = None;
    let mut shot_idle = None;
    while !player.is_finished() {
        let now = clock.now();
        // The last frame due by now: pushed at least `delay` ago.
        let due = server
            .sent_times()
            .iter()
            .filter(|(_, at)| *at + delay <= now)
            .map(|(i, _)| i64::from(*i))
            .max()
            .unwrap_or(-1);
        let sent = server.last_sent().map_or(-1, i64::from);
        let s = cdp.view_state();
        let drawn = num(&s, "lastDrawnFrame");
        max_lag = max_lag.max(due - drawn);
        max_raw_lag = max_raw_lag.max(sent - drawn);
        samples += 1;
        if shot_mid.is_none() && drawn >= speech_mid {
            shot_mid = Some((drawn, cdp.shot(&tmp.join("mid.png"))));
        }
        if shot_idle.is_none() && s["lastIdle"]["frame"].as_i64() == Some(drawn) {
            cdp.shot(&tmp.join("idle-live.png"));
            shot_idle = Some(s["lastIdle"].clone());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let delivered = player.join().expect("player");
    std::thread::sleep(delay + Duration::from_millis(300));
    let end = cdp.view_state();
    println!(
        "frames {n} at {fps} fps, delivered {delivered}, samples {samples}, max lag behind due {max_lag}, \
         max lag behind last_sent {max_raw_lag} (delay = {delay_frames} frames), page {end}, \
         screenshots in {}",
        tmp.display()
    );
    assert_eq!(delivered, n, "every frame reached the page");
    assert_eq!(server.last_sent(), Some((n - 1) as u32));
    assert!(max_lag <= 2, "the page fell {max_lag} frames behind");
    assert!(
        max_raw_lag <= 2 + delay_frames,
        "{max_raw_lag} behind last_sent"
    );
    assert_eq!(num(&end, "drawn"), n as i64, "drew every frame: {end}");
    assert_eq!(num(&end, "lastDrawnFrame"), (n - 1) as i64);
    assert_eq!(num(&end, "late"), 0, "frames drawn late: {end}");
    assert_eq!(num(&end, "dropped"), 0, "frames dropped: {end}");
    assert_eq!(server.dropped(), 0);
    let (mid_frame, shot_mid) = shot_mid.expect("a screenshot mid-stream");
    assert_eq!(shot_mid.dimensions(), shot_start.dimensions());
    // Only the canvas counts (the numbers under it change anyway).
    let rect = cdp.value(
        "(() => { const r = document.getElementById('view').getBoundingClientRect(); \
         return [r.left, r.top, r.width, r.height]; })()",
    );
    let side = |i: usize| rect[i].as_f64().unwrap_or(0.0).round() as u32;
    let (x0, y0, w, h) = (side(0), side(1), side(2), side(3));
    assert!(w > 0 && h > 0, "no canvas on the page: {rect}");
    let changed = (y0..y0 + h)
        .flat_map(|y| (x0..x0 + w).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            x < shot_mid.width()
                && y < shot_mid.height()
                && shot_mid.get_pixel(x, y) != shot_start.get_pixel(x, y)
        })
        .count();
    println!("mid-stream screenshot (frame {mid_frame}): {changed} pixels differ from the start");
    assert!(changed > 100, "the canvas did not change");

    // Every idle motion the server sent was drawn; the last one as it was sent.
    println!(
        "idle frames sent {}, drawn {}; last drawn {}; screenshot mid-idle {:?}",
        idle_sent.len(),
        end["idleDrawn"],
        end["lastIdle"],
        shot_idle
    );
    assert_eq!(num(&end, "idleDrawn"), idle_sent.len() as i64, "{end}");
    let (last, kind, lift) = idle_sent[idle_sent.len() - 1];
    assert_eq!(end["lastIdle"]["frame"], json!(last), "{end}");
    assert_eq!(end["lastIdle"]["kind"], json!(kind), "{end}");
    assert_eq!(end["lastIdle"]["liftPx"], json!(lift), "{end}");
    assert_eq!(end["delayDMs"].as_f64(), Some(150.0), "{end}");

    // A full shrug, a glance and a talking frame, one at a time: the canvas must be what the
    // offline renderer draws for the same frame (within the browser's alpha rounding).
    let sender = server.sender();
    let after = n as u32 + 30;
    let shrug = find_idle(&server, after, IdleKind::Shrug);
    let glance = find_idle(&server, after, IdleKind::GlanceLeft);
    let talking = animation
        .frames
        .iter()
        .copied()
        .filter(|f| !f.phone.is_pause() && f.emotion.is_none() && f.eyes == Eyes::Open)
        .max_by_key(|f| (f.from.get() != 1) as u8 + (f.to.get() != 1) as u8)
        .expect("a talking frame");
    for (name, frame) in [("shrug", shrug), ("glance", glance), ("talking", talking)] {
        let s = show(&mut cdp, &sender, frame);
        let want = server.idle_at(&frame);
        match want {
            Some(w) => {
                assert_eq!(s["lastIdle"]["frame"], json!(frame.index), "{name}: {s}");
                assert_eq!(
                    s["lastIdle"]["kind"],
                    json!(idle_name(w.idle.kind)),
                    "{name}: {s}"
                );
                assert_eq!(s["lastIdle"]["liftPx"], json!(w.lift_px), "{name}: {s}");
            }
            None => assert_ne!(s["lastIdle"]["frame"], json!(frame.index), "{name}: {s}"),
        }
        assert_eq!(
            s["lastPose"],
            json!(drawer.pose(&frame).name()),
            "{name}: {s}"
        );
        let canvas = cdp.view_canvas();
        let rendered = drawer.draw(&frame);
        let diff = max_diff(&canvas, &rendered);
        let shot = tmp.join(format!("{name}.png"));
        cdp.shot(&shot);
        canvas
            .save(tmp.join(format!("{name}-canvas.png")))
            .expect("save canvas");
        println!(
            "{name}: frame {} ({:?}), pose {}, canvas vs renderer max channel difference {diff}, screenshot {}",
            frame.index,
            want,
            s["lastPose"],
            shot.display()
        );
        assert!(
            diff <= 2,
            "{name}: the page drew frame {} unlike the renderer (by {diff})",
            frame.index
        );
    }
    // Drawn the other way: the shrug is not its unlifted self.
    let unlifted = Drawer::new(
        &avatar,
        fps,
        DrawOptions {
            shrug_lift: 0.0,
            ..DrawOptions::default()
        },
    )
    .draw(&shrug);
    assert!(
        max_diff(&drawer.draw(&shrug), &unlifted) > 50,
        "the shrug lifts nothing"
    );
}
