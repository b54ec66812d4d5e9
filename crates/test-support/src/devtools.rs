//! A headless Chromium driven over the Chrome DevTools Protocol, for tests of the pages the view
//! and the chat serve: the browser is started with a profile of its own, a page opened at a
//! URL, JavaScript evaluated in it, and its canvases read back to compare with
//! `xsheet_render::Drawer::draw`.

use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// What can go wrong driving the browser.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DevtoolsError {
    /// The browser did not start, or its profile folder could not be made.
    #[error("cannot start {program}: {source}")]
    Launch {
        /// The program.
        program: String,
        /// Why.
        source: std::io::Error,
    },
    /// The browser started but never said where its DevTools socket is.
    #[error("chromium wrote no DevToolsActivePort within 30 s")]
    NoPort,
    /// The DevTools socket failed.
    #[error("devtools connection: {0}")]
    Connection(String),
    /// A DevTools call was answered with an error, or with something unexpected.
    #[error("devtools {method}: {detail}")]
    Call {
        /// The method called.
        method: String,
        /// The error or what was wrong.
        detail: String,
    },
}

type Result<T> = std::result::Result<T, DevtoolsError>;

/// The `chromium` program: `$XSHEET_CHROMIUM`, else `chromium` or `chromium-browser` on the
/// `PATH`; `None` when there is none.
pub fn find_chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("XSHEET_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser"] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// A headless browser process and its profile folder, both gone on drop.
#[derive(Debug)]
pub struct Browser {
    child: Child,
    dir: PathBuf,
    port: u16,
    path: String,
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

impl Browser {
    /// Starts `exe` headless with a fresh profile in `dir` (made if missing, removed on drop),
    /// timers at full rate and audio allowed to start without a user gesture.
    pub fn launch(exe: &Path, dir: &Path) -> Result<Browser> {
        let launch_error = |source| DevtoolsError::Launch {
            program: exe.display().to_string(),
            source,
        };
        let profile = dir.join("profile");
        std::fs::create_dir_all(&profile).map_err(launch_error)?;
        let child = Command::new(exe)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--no-first-run",
                // Keep timers at full rate: the pages schedule every frame with setTimeout.
                "--disable-background-timer-throttling",
                "--disable-renderer-backgrounding",
                "--disable-backgrounding-occluded-windows",
                // Speech plays without a click.
                "--autoplay-policy=no-user-gesture-required",
                "--remote-debugging-port=0",
            ])
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg("about:blank")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map_err(launch_error)?;
        let mut browser = Browser {
            child,
            dir: profile.clone(),
            port: 0,
            path: String::new(),
        };
        let file = profile.join("DevToolsActivePort");
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            if let Ok(text) = std::fs::read_to_string(&file) {
                let mut lines = text.lines();
                if let (Some(port), Some(path)) = (lines.next(), lines.next()) {
                    if let Ok(port) = port.trim().parse::<u16>() {
                        browser.port = port;
                        browser.path = path.trim().to_string();
                        return Ok(browser);
                    }
                }
            }
            if Instant::now() >= deadline {
                return Err(DevtoolsError::NoPort);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// A new page (tab) of `width` × `height` CSS pixels, with its own DevTools connection,
    /// navigated to `url`.
    pub fn open(&self, url: &str, width: u32, height: u32) -> Result<Cdp> {
        let mut cdp = Cdp::connect(self.port, &self.path)?;
        let target = cdp.call("Target.createTarget", json!({ "url": "about:blank" }))?;
        let target_id = target["targetId"]
            .as_str()
            .ok_or_else(|| call_error("Target.createTarget", "no targetId"))?
            .to_string();
        let attached = cdp.call(
            "Target.attachToTarget",
            json!({ "targetId": target_id, "flatten": true }),
        )?;
        cdp.session = Some(
            attached["sessionId"]
                .as_str()
                .ok_or_else(|| call_error("Target.attachToTarget", "no sessionId"))?
                .to_string(),
        );
        cdp.call(
            "Emulation.setDeviceMetricsOverride",
            json!({ "width": width, "height": height, "deviceScaleFactor": 1, "mobile": false }),
        )?;
        cdp.call("Page.navigate", json!({ "url": url }))?;
        Ok(cdp)
    }

    /// The DevTools port and the browser's socket path, for [`Cdp::connect`].
    pub fn endpoint(&self) -> (u16, &str) {
        (self.port, &self.path)
    }
}

fn call_error(method: &str, detail: impl Into<String>) -> DevtoolsError {
    DevtoolsError::Call {
        method: method.to_string(),
        detail: detail.into(),
    }
}

/// A DevTools Protocol client on the browser's socket, in flat session mode.
#[derive(Debug)]
pub struct Cdp {
    ws: tungstenite::WebSocket<TcpStream>,
    next: u64,
    /// The page session the calls go to (`None`: the browser itself).
    pub session: Option<String>,
}

impl Cdp {
    /// Connects to the browser's DevTools socket.
    pub fn connect(port: u16, path: &str) -> Result<Cdp> {
        let stream = TcpStream::connect(("127.0.0.1", port))
            .map_err(|e| DevtoolsError::Connection(e.to_string()))?;
        stream
            .set_read_timeout(Some(Duration::from_secs(30)))
            .map_err(|e| DevtoolsError::Connection(e.to_string()))?;
        let url = format!("ws://127.0.0.1:{port}{path}");
        let (ws, _) = tungstenite::client(url.as_str(), stream)
            .map_err(|e| DevtoolsError::Connection(e.to_string()))?;
        Ok(Cdp {
            ws,
            next: 1,
            session: None,
        })
    }

    /// Calls a DevTools method and returns its result (events in between are skipped).
    pub fn call(&mut self, method: &str, params: Value) -> Result<Value> {
        let id = self.next;
        self.next += 1;
        let mut msg = json!({ "id": id, "method": method, "params": params });
        if let Some(s) = &self.session {
            msg["sessionId"] = json!(s);
        }
        self.ws
            .send(tungstenite::Message::Text(msg.to_string().into()))
            .map_err(|e| DevtoolsError::Connection(e.to_string()))?;
        loop {
            let reply = self
                .ws
                .read()
                .map_err(|e| DevtoolsError::Connection(e.to_string()))?;
            let tungstenite::Message::Text(text) = reply else {
                continue;
            };
            let v: Value = serde_json::from_str(text.as_str())
                .map_err(|e| call_error(method, format!("bad JSON: {e}")))?;
            if v["id"] == json!(id) {
                if let Some(e) = v.get("error") {
                    return Err(call_error(method, e.to_string()));
                }
                return Ok(v["result"].clone());
            }
        }
    }

    /// A JavaScript expression's value, as JSON (promises awaited).
    pub fn eval(&mut self, expression: &str) -> Result<Value> {
        let r = self.call(
            "Runtime.evaluate",
            json!({ "expression": expression, "returnByValue": true, "awaitPromise": true }),
        )?;
        if let Some(e) = r.get("exceptionDetails") {
            return Err(call_error("Runtime.evaluate", e.to_string()));
        }
        Ok(r["result"]["value"].clone())
    }

    /// `JSON.stringify(EXPR)` evaluated and parsed back (`null` when it is undefined).
    pub fn json(&mut self, expression: &str) -> Result<Value> {
        let text = self.eval(&format!("JSON.stringify(({expression}) ?? null)"))?;
        let text = text.as_str().unwrap_or("null").to_string();
        serde_json::from_str(&text).map_err(|e| call_error("Runtime.evaluate", e.to_string()))
    }

    /// The pixels of a canvas (`EXPR` evaluates to the canvas element), read back as PNG.
    pub fn canvas(&mut self, expression: &str) -> Result<image::RgbaImage> {
        let url = self.eval(&format!("({expression}).toDataURL('image/png')"))?;
        let url = url
            .as_str()
            .ok_or_else(|| call_error("toDataURL", format!("no data URL: {url}")))?;
        let data = url.split_once(',').map_or("", |(_, d)| d);
        Ok(image::load_from_memory(&base64(data))
            .map_err(|e| call_error("toDataURL", e.to_string()))?
            .to_rgba8())
    }

    /// A screenshot of the page, written to `path` as PNG, and returned.
    pub fn screenshot(&mut self, path: &Path) -> Result<image::RgbaImage> {
        let r = self.call("Page.captureScreenshot", json!({ "format": "png" }))?;
        let bytes = base64(r["data"].as_str().unwrap_or(""));
        std::fs::write(path, &bytes).map_err(|e| call_error("screenshot", e.to_string()))?;
        Ok(image::load_from_memory(&bytes)
            .map_err(|e| call_error("screenshot", e.to_string()))?
            .to_rgba8())
    }
}

/// Standard base64 decoded, padding allowed, anything else skipped.
pub fn base64(text: &str) -> Vec<u8> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0u32);
    for v in text.bytes().filter_map(value) {
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}

/// The largest difference of any channel of any pixel of two pictures of one size (255 when
/// their sizes differ).
pub fn max_diff(a: &image::RgbaImage, b: &image::RgbaImage) -> u8 {
    if a.dimensions() != b.dimensions() {
        return 255;
    }
    a.as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_decodes() {
        assert_eq!(base64("aGVsbG8="), b"hello");
        assert_eq!(base64("aGk="), b"hi");
    }
}
