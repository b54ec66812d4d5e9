//! The onnxruntime process: [`super::RUNNER`] in the voice's venv, one sentence at a time.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::Duration;

use xsheet_core::Error;

use super::config::Config;
use super::RUNNER;

/// The seed of every sentence's noise.
const SEED: u64 = 0;

/// How long one sentence may take.
const LIMIT: Duration = Duration::from_secs(120);

/// How long the voice may take to load.
const START_LIMIT: Duration = Duration::from_secs(300);

/// The onnxruntime threads (the machine's other work keeps its cores).
const THREADS: u32 = 1;

/// The onnxruntime process.
pub(super) struct Runner {
    pub(super) voice: String,
    pub(super) config: Config,
    child: Child,
    stdin: ChildStdin,
    answers: Receiver<Result<Answer, String>>,
    stderr: std::sync::Arc<std::sync::Mutex<String>>,
}

impl Drop for Runner {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One line the runner wrote, and the audio after it.
struct Answer {
    json: serde_json::Value,
    audio: Vec<f32>,
}

/// Reads the runner's answers: a JSON line, then `4 × samples` bytes when it says `ok`.
fn read_answers(stdout: impl Read + Send + 'static) -> Receiver<Result<Answer, String>> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let mut reader = BufReader::new(stdout);
        loop {
            let mut line = String::new();
            match reader.read_line(&mut line) {
                Ok(0) => break,
                Ok(_) => {}
                Err(e) => {
                    let _ = send.send(Err(e.to_string()));
                    break;
                }
            }
            let json: serde_json::Value = match serde_json::from_str(&line) {
                Ok(j) => j,
                Err(e) => {
                    let _ = send.send(Err(format!("it wrote something not JSON ({e})")));
                    break;
                }
            };
            let samples = if json["ok"].as_bool() == Some(true) {
                json["samples"].as_u64().unwrap_or(0)
            } else {
                0
            };
            // At most an hour of audio: anything bigger is not an answer.
            let Some(len) = usize::try_from(samples)
                .ok()
                .filter(|&n| n <= 48_000 * 3600)
                .map(|n| n * 4)
            else {
                let _ = send.send(Err(format!("it announced {samples} samples")));
                break;
            };
            let mut bytes = vec![0u8; len];
            if let Err(e) = reader.read_exact(&mut bytes) {
                let _ = send.send(Err(format!("its audio was cut short: {e}")));
                break;
            }
            let audio = bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            if send.send(Ok(Answer { json, audio })).is_err() {
                break;
            }
        }
    });
    receive
}

impl Runner {
    pub(super) fn start(
        python: &Path,
        model: &Path,
        voice: &str,
        config: Config,
    ) -> Result<Runner, Error> {
        // Isolated (-I): no PYTHON* variable or user site-packages reaches it; the venv's do.
        let mut child = Command::new(python)
            .args(["-I", "-c"])
            .arg(RUNNER)
            .arg(model)
            .arg(THREADS.to_string())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| Error::engine_message(format!("cannot run {}: {e}", python.display())))?;
        let (Some(stdin), Some(stdout), Some(mut stderr)) =
            (child.stdin.take(), child.stdout.take(), child.stderr.take())
        else {
            return Err(Error::engine_message("piper: no pipes".to_string()));
        };
        // Its standard error is kept (the end of it) for the message when it fails.
        let said = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
        let keep = std::sync::Arc::clone(&said);
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = stderr.read(&mut buf) {
                if n == 0 {
                    break;
                }
                if let Ok(mut s) = keep.lock() {
                    s.push_str(&String::from_utf8_lossy(&buf[..n]));
                    if s.len() > 8192 {
                        let cut = s.len() - 4096;
                        let cut = (cut..s.len()).find(|&i| s.is_char_boundary(i)).unwrap_or(0);
                        s.drain(..cut);
                    }
                }
            }
        });
        let mut runner = Runner {
            voice: voice.to_string(),
            config,
            child,
            stdin,
            answers: read_answers(stdout),
            stderr: said,
        };
        let ready = runner.answer(START_LIMIT, "loading the voice")?;
        if ready.json["ready"].as_bool() != Some(true) {
            return Err(Error::engine_message(format!(
                "piper's runner did not say it was ready: {}",
                ready.json
            )));
        }
        Ok(runner)
    }

    fn said(&self) -> String {
        self.stderr
            .lock()
            .map(|s| s.trim().lines().last().unwrap_or("").to_string())
            .unwrap_or_default()
    }

    fn answer(&mut self, limit: Duration, what: &str) -> Result<Answer, Error> {
        match self.answers.recv_timeout(limit) {
            Ok(Ok(a)) => Ok(a),
            Ok(Err(e)) => Err(Error::engine_message(format!(
                "piper, {what}: {e} {}",
                self.said()
            ))),
            Err(RecvTimeoutError::Timeout) => Err(Error::engine_message(format!(
                "piper did not finish {what} within {} s, and was stopped",
                limit.as_secs()
            ))),
            Err(RecvTimeoutError::Disconnected) => {
                // Its output closed: it stopped. Give it a moment to be reaped for the message.
                std::thread::sleep(Duration::from_millis(50));
                let status = self
                    .child
                    .try_wait()
                    .ok()
                    .flatten()
                    .map_or("it stopped".to_string(), |s| format!("it stopped ({s})"));
                Err(Error::engine_message(format!(
                    "piper, {what}: {status}: {}",
                    self.said()
                )))
            }
        }
    }

    /// Speaks one sentence's ids: its audio and the frames of each id.
    pub(super) fn synthesize(&mut self, ids: &[i64]) -> Result<(Vec<f32>, Vec<u32>), Error> {
        let request = serde_json::json!({
            "ids": ids,
            "scales": self.config.scales,
            "seed": SEED,
        });
        writeln!(self.stdin, "{request}")
            .and_then(|()| self.stdin.flush())
            .map_err(|e| Error::engine_message(format!("piper: {e} {}", self.said())))?;
        let answer = self.answer(LIMIT, "a sentence")?;
        if answer.json["ok"].as_bool() != Some(true) {
            return Err(Error::engine_message(format!(
                "piper failed on a sentence: {}",
                answer.json["error"].as_str().unwrap_or("(no reason given)")
            )));
        }
        let frames: Option<Vec<u32>> = answer.json["frames"].as_array().and_then(|a| {
            a.iter()
                .map(|f| f.as_u64().and_then(|f| u32::try_from(f).ok()))
                .collect()
        });
        let Some(frames) = frames else {
            return Err(Error::engine_message(
                "piper gave no durations for a sentence".to_string(),
            ));
        };
        Ok((answer.audio, frames))
    }
}
