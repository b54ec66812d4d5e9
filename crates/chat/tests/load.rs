//! The load test: N simulated participants in M rooms on loopback, each sending typed messages
//! (with an emotion tag) at a steady pace, against a chat server in a process of its own (this
//! test binary, run again as `chat_server_child`), speaking with eSpeak NG.
//!
//! Checked: every message is delivered to every participant of its room, once, with every one of
//! its frames once; none lost or duplicated. Measured: the time from a message sent to its first
//! frame received by each participant of the room (p50, p95, max), and the server process's CPU
//! (its own and its eSpeak NG children's) and peak memory.
//!
//! `load_short` runs in the normal tests (4 participants in 2 rooms, about 20 s). `load_table`
//! is ignored by default: `cargo test -p xsheet-chat --release --test load -- --ignored
//! --nocapture load_table` runs N = 4, 8, 16, 24 and 48 for 75 s each and prints the table.
//! Skipped, with a message, when eSpeak NG is not installed.

mod common;

use std::collections::{HashMap, HashSet};
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use tungstenite::Message;

use common::espeak_or_skip;

/// The server half: when `XSHEET_CHAT_CHILD` is set (to the number of rooms), serves the chat,
/// prints `READY {addr, tokens}`, and when its standard input closes prints `STATS ...` and
/// returns. Without it, does nothing.
#[test]
#[ignore = "the server half of the load test, started by it"]
fn chat_server_child() {
    let Some(rooms) = std::env::var("XSHEET_CHAT_CHILD")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    else {
        println!("only the load test runs this");
        return;
    };
    let workers = std::env::var("XSHEET_CHAT_WORKERS")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .unwrap_or(2);
    let server = xsheet_chat::serve(xsheet_chat::ChatConfig {
        workers,
        limits: xsheet_chat::Limits {
            messages_per_minute: 1000,
            participants_per_room: 64,
            rooms: rooms + 1,
            queue: 1024,
            outbox: 4096,
            ..xsheet_chat::Limits::default()
        },
        ..xsheet_chat::ChatConfig::default()
    })
    .expect("serve");
    assert!(
        server.wait_warm(Duration::from_secs(120)),
        "the speech workers did not warm up"
    );
    let tokens: Vec<String> = (0..rooms)
        .map(|r| server.create_room(&format!("room{r}")).expect("room"))
        .collect();
    println!(
        "READY {}",
        json!({ "addr": server.addr().to_string(), "tokens": tokens })
    );
    let _ = std::io::stdout().flush();
    let mut line = String::new();
    while std::io::stdin().read_line(&mut line).is_ok_and(|n| n > 0) {
        line.clear();
    }
    println!("STATS {:?}", server.stats());
}

/// The server process.
struct ServerProcess {
    child: Child,
    addr: std::net::SocketAddr,
    tokens: Vec<String>,
}

impl ServerProcess {
    fn start(rooms: usize) -> ServerProcess {
        let exe = std::env::current_exe().expect("the test binary");
        let mut child = Command::new(exe)
            .args([
                "chat_server_child",
                "--exact",
                "--ignored",
                "--nocapture",
                "--test-threads=1",
            ])
            .env("XSHEET_CHAT_CHILD", rooms.to_string())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start the server process");
        let out = child.stdout.take().expect("stdout");
        let mut lines = BufReader::new(out).lines();
        let ready = loop {
            let line = lines
                .next()
                .expect("the server process said nothing")
                .expect("read");
            // After libtest's "test chat_server_child ... ".
            if let Some((_, rest)) = line.split_once("READY ") {
                break serde_json::from_str::<Value>(rest).expect("json");
            }
        };
        std::thread::spawn(move || {
            for line in lines.map_while(Result::ok) {
                if line.contains("STATS") {
                    println!("server process: {line}");
                }
            }
        });
        ServerProcess {
            addr: ready["addr"].as_str().expect("addr").parse().expect("addr"),
            tokens: ready["tokens"]
                .as_array()
                .expect("tokens")
                .iter()
                .map(|t| t.as_str().unwrap_or("").to_string())
                .collect(),
            child,
        }
    }

    /// CPU seconds so far: the process's own and its waited-for children's (eSpeak NG).
    fn cpu_seconds(&self) -> f64 {
        let stat =
            std::fs::read_to_string(format!("/proc/{}/stat", self.child.id())).unwrap_or_default();
        // The fields after the command name, which is in parentheses.
        let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
        let f: Vec<f64> = rest
            .split_whitespace()
            .map(|x| x.parse().unwrap_or(0.0))
            .collect();
        // utime, stime, cutime, cstime are fields 14 to 17; here 12 to 15 (0-based, after the
        // name and the state). Linux counts them in 1/100 s (USER_HZ).
        f.get(11..15).map_or(0.0, |v| v.iter().sum::<f64>() / 100.0)
    }

    /// The resident memory and its peak, in MB.
    fn memory_mb(&self) -> (f64, f64) {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id()))
            .unwrap_or_default();
        let field = |name: &str| {
            status
                .lines()
                .find(|l| l.starts_with(name))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<f64>().ok())
                .map_or(0.0, |kb| kb / 1024.0)
        };
        (field("VmRSS:"), field("VmHWM:"))
    }
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        // Closing its standard input ends it.
        drop(self.child.stdin.take());
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// What one participant saw of one message.
#[derive(Debug, Default, Clone)]
struct Seen {
    headers: usize,
    frames_announced: usize,
    frames: Vec<u32>,
    first_frame: Option<Instant>,
}

/// Everything the participants saw and sent.
#[derive(Debug, Default)]
struct Log {
    /// (room, id) -> when it was sent.
    sent: HashMap<(usize, u64), Instant>,
    /// (participant, room, id) -> what they saw.
    seen: HashMap<(usize, usize, u64), Seen>,
    /// Errors any participant got.
    errors: Vec<String>,
}

/// One row of the table.
#[derive(Debug)]
struct Row {
    n: usize,
    m: usize,
    sent: usize,
    expected: usize,
    delivered: usize,
    lost: usize,
    duplicated: usize,
    p50: f64,
    p95: f64,
    max: f64,
    cpu: f64,
    rss: f64,
    seconds: f64,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// Runs N participants in M rooms for `secs`, each sending one message every `every`.
fn run(n: usize, m: usize, secs: f64, every: Duration) -> Row {
    let server = ServerProcess::start(m);
    let cpu0 = server.cpu_seconds();
    let t0 = Instant::now();
    let log = Arc::new(Mutex::new(Log::default()));
    let stop_sending = t0 + Duration::from_secs_f64(secs);
    let mut threads = Vec::new();
    let peak = Arc::new(Mutex::new(0.0f64));
    let memory = {
        let pid = server.child.id();
        let peak = peak.clone();
        let stop = stop_sending + Duration::from_secs(90);
        std::thread::spawn(move || {
            while Instant::now() < stop {
                let status =
                    std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
                if status.is_empty() {
                    return;
                }
                if let Some(kb) = status
                    .lines()
                    .find(|l| l.starts_with("VmHWM:"))
                    .and_then(|l| l.split_whitespace().nth(1))
                    .and_then(|v| v.parse::<f64>().ok())
                {
                    if let Ok(mut p) = peak.lock() {
                        *p = p.max(kb / 1024.0);
                    }
                }
                std::thread::sleep(Duration::from_millis(500));
            }
        })
    };
    for i in 0..n {
        let room = i % m;
        let token = server.tokens[room].clone();
        let addr = server.addr;
        let log = log.clone();
        // Senders start spread over one interval, so messages do not come in bursts.
        let offset = every.mul_f64(i as f64 / n as f64);
        threads.push(std::thread::spawn(move || {
            participant(
                i,
                room,
                addr,
                &token,
                t0 + offset,
                every,
                stop_sending,
                &log,
            )
        }));
    }
    let mut sent = 0;
    for t in threads {
        sent += t.join().expect("participant");
    }
    let seconds = t0.elapsed().as_secs_f64();
    let cpu = server.cpu_seconds() - cpu0;
    let (_, hwm) = server.memory_mb();
    let rss = hwm.max(peak.lock().map_or(0.0, |p| *p));
    drop(memory);
    let log = log.lock().expect("log");
    assert!(
        log.errors.is_empty(),
        "errors: {:?}",
        &log.errors[..log.errors.len().min(5)]
    );
    let mut expected = 0;
    let mut delivered = 0;
    let mut lost = 0;
    let mut duplicated = 0;
    let mut latencies = Vec::new();
    for (&(room, id), &at) in &log.sent {
        for p in (0..n).filter(|p| p % m == room) {
            expected += 1;
            match log.seen.get(&(p, room, id)) {
                Some(s) if s.headers >= 1 => {
                    let unique: HashSet<u32> = s.frames.iter().copied().collect();
                    if s.headers > 1 || unique.len() != s.frames.len() {
                        duplicated += 1;
                    }
                    if unique.len() == s.frames_announced
                        && unique.iter().all(|&f| (f as usize) < s.frames_announced)
                    {
                        delivered += 1;
                    } else {
                        lost += 1;
                    }
                    if let Some(first) = s.first_frame {
                        latencies.push(first.duration_since(at).as_secs_f64() * 1000.0);
                    }
                }
                _ => lost += 1,
            }
        }
    }
    // Nothing arrived that was not sent.
    for &(_, room, id) in log.seen.keys() {
        assert!(
            log.sent.contains_key(&(room, id)),
            "message {id} of room {room} came from nowhere"
        );
    }
    latencies.sort_by(f64::total_cmp);
    Row {
        n,
        m,
        sent,
        expected,
        delivered,
        lost,
        duplicated,
        p50: percentile(&latencies, 0.5),
        p95: percentile(&latencies, 0.95),
        max: latencies.last().copied().unwrap_or(f64::NAN),
        cpu: 100.0 * cpu / seconds,
        rss,
        seconds,
    }
}

/// One participant: joins, sends a message every `every` until `stop`, reads everything, and
/// after the last send waits until every message of its room is complete (or 90 s). Returns how
/// many messages it sent.
#[allow(clippy::too_many_arguments)]
fn participant(
    me: usize,
    room: usize,
    addr: std::net::SocketAddr,
    token: &str,
    first: Instant,
    every: Duration,
    stop: Instant,
    log: &Mutex<Log>,
) -> usize {
    let (mut c, welcome) = common::Client::join(
        addr,
        &format!("room{room}"),
        token,
        &format!("p{me}"),
        "default",
        "espeak/en-us",
    );
    assert_eq!(welcome["type"], "welcome", "{welcome}");
    c.ws.get_mut()
        .set_read_timeout(Some(Duration::from_millis(20)))
        .expect("timeout");
    let words = [
        "apples",
        "rivers",
        "mountains",
        "letters",
        "music",
        "gardens",
    ];
    let mut next = first;
    let mut k = 0usize;
    let mut pending: HashMap<String, Instant> = HashMap::new();
    let mut announced: HashMap<u64, usize> = HashMap::new();
    let mut done_sending = false;
    let mut quiet_since: Option<Instant> = None;
    let hard_stop = stop + Duration::from_secs(90);
    loop {
        let now = Instant::now();
        if !done_sending && now >= next {
            if now >= stop {
                done_sending = true;
            } else {
                let text = format!(
                    "Participant {me} says: I <love> {} number {k}.",
                    words[(me + k) % words.len()]
                );
                let r = format!("{me}-{k}");
                pending.insert(r.clone(), Instant::now());
                c.send(json!({ "type": "say", "text": text, "ref": r }));
                k += 1;
                next += every;
            }
        }
        match c.ws.read() {
            Ok(Message::Text(t)) => {
                let at = Instant::now();
                let v: Value = serde_json::from_str(t.as_str()).expect("json");
                let mut log = log.lock().expect("log");
                match v["type"].as_str() {
                    Some("accepted") => {
                        let r = v["ref"].as_str().unwrap_or("");
                        if let (Some(sent), Some(id)) = (pending.remove(r), v["id"].as_u64()) {
                            log.sent.insert((room, id), sent);
                        }
                    }
                    Some("message") => {
                        let id = v["id"].as_u64().unwrap_or(0);
                        let n = v["frames"].as_u64().unwrap_or(0) as usize;
                        announced.insert(id, n);
                        let s = log.seen.entry((me, room, id)).or_default();
                        s.headers += 1;
                        s.frames_announced = n;
                    }
                    Some("frame") if !v["msg"].is_null() => {
                        let id = v["msg"].as_u64().unwrap_or(0);
                        let s = log.seen.entry((me, room, id)).or_default();
                        s.frames
                            .push(v["frame"].as_u64().unwrap_or(u64::MAX) as u32);
                        s.first_frame.get_or_insert(at);
                    }
                    Some("error") => log.errors.push(format!("p{me}: {v}")),
                    _ => {}
                }
            }
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => {
                log.lock()
                    .expect("log")
                    .errors
                    .push(format!("p{me}: the connection broke: {e}"));
                return k;
            }
        }
        if done_sending {
            // Done when every message sent to this room so far is complete here, and nothing
            // new has come for 3 s (the others may still be sending).
            let log_ = log.lock().expect("log");
            let complete = log_.sent.keys().filter(|(r, _)| *r == room).all(|(_, id)| {
                log_.seen
                    .get(&(me, room, *id))
                    .is_some_and(|s| s.headers > 0 && s.frames.len() >= s.frames_announced)
            }) && pending.is_empty();
            drop(log_);
            if complete {
                let q = *quiet_since.get_or_insert(Instant::now());
                if q.elapsed() > Duration::from_secs(3) {
                    return k;
                }
            } else {
                quiet_since = None;
            }
            if Instant::now() > hard_stop {
                return k;
            }
        }
    }
}

fn table(rows: &[Row]) -> String {
    let mut out = String::from(
        "|  N |  M | sent | deliveries | lost | dup | p50 ms | p95 ms | max ms | server CPU % | peak RSS MB | run s |\n\
         |---:|---:|-----:|-----------:|-----:|----:|-------:|-------:|-------:|-------------:|------------:|------:|\n",
    );
    for r in rows {
        out.push_str(&format!(
            "| {:>2} | {:>2} | {:>4} | {:>5}/{:<5}| {:>4} | {:>3} | {:>6.0} | {:>6.0} | {:>6.0} | {:>12.0} | {:>11.0} | {:>5.0} |\n",
            r.n, r.m, r.sent, r.delivered, r.expected, r.lost, r.duplicated, r.p50, r.p95, r.max,
            r.cpu, r.rss, r.seconds
        ));
    }
    out
}

fn check(r: &Row) {
    assert!(r.sent > 0);
    assert_eq!(r.lost, 0, "{r:?}");
    assert_eq!(r.duplicated, 0, "{r:?}");
    assert_eq!(r.delivered, r.expected, "{r:?}");
    assert_eq!(r.expected, r.sent * r.n / r.m, "{r:?}");
}

#[test]
fn load_short() {
    if !espeak_or_skip() {
        return;
    }
    let row = run(4, 2, 8.0, Duration::from_secs(4));
    println!("{}", table(std::slice::from_ref(&row)));
    check(&row);
}

#[test]
#[ignore = "minutes long: cargo test -p xsheet-chat --release --test load -- --ignored --nocapture load_table"]
fn load_table() {
    if !espeak_or_skip() {
        return;
    }
    let secs = std::env::var("XSHEET_LOAD_SECS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(75.0);
    let mut rows = Vec::new();
    for (n, m) in [(4, 1), (8, 2), (16, 4), (24, 6), (48, 8)] {
        let row = run(n, m, secs, Duration::from_secs(20));
        println!("{}", table(std::slice::from_ref(&row)));
        rows.push(row);
    }
    println!(
        "each participant sends a message every 20 s; eSpeak NG (en-us) + PocketSphinx alignment \
         on 2 speech workers; loopback\n{}",
        table(&rows)
    );
    for r in &rows {
        check(r);
    }
}
