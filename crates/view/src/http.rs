//! The one way xsheet's servers start (the live view, [`crate::serve`], and the chat): the
//! loopback rule, the bind and its warning, a tokio runtime on a thread of its own, the same
//! security headers on every answer, a cap on open connections, and a graceful stop when the
//! [`Server`] is stopped or dropped.
//!
//! The cap counts every TCP connection the server holds open: HTTP connections (kept alive or
//! not) and the WebSockets upgraded from them. A connection past the cap is answered at once
//! with `503 Service Unavailable` and closed, and the server goes on; the cap frees as soon as a
//! connection closes.
//!
//! ```
//! use axum::routing::get;
//! use xsheet_view::http::{self, Listen};
//!
//! let (stop, _stopping) = tokio::sync::watch::channel(false);
//! let router = axum::Router::new().route("/", get(|| async { "hello" }));
//! let server = http::start(&Listen::new("xsheet-doc", "the example"), stop, router, Vec::new())?;
//! assert!(server.addr().ip().is_loopback());
//! server.stop();
//! # Ok::<(), xsheet_view::http::ServeError>(())
//! ```

use std::future::Future;
use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::pin::Pin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};
use std::thread::JoinHandle;

use axum::http::{header, HeaderValue};
use axum::response::Response;
use axum::Router;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, OwnedSemaphorePermit, Semaphore};

/// The pages' security policy: scripts from this server only (none inline), pictures and the
/// speech from here or from data: URLs, and the WebSocket back to here.
pub const CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self' 'unsafe-inline'; \
    img-src 'self'; media-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; \
    form-action 'none'; frame-ancestors 'none'";

/// The default cap on open connections ([`Listen::max_connections`]).
pub const MAX_CONNECTIONS: usize = 256;

/// The answer to a connection past the cap.
const REFUSAL: &[u8] = b"HTTP/1.1 503 Service Unavailable\r\n\
    Content-Type: text/plain; charset=utf-8\r\n\
    Content-Length: 42\r\n\
    Retry-After: 5\r\n\
    Connection: close\r\n\
    \r\n\
    too many open connections; try again soon\n";

/// A background task run on the server's runtime beside the routes (the chat's idle frames).
pub type Task = Pin<Box<dyn Future<Output = ()> + Send + 'static>>;

/// Why a server did not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServeError {
    /// The bind address is not loopback and [`Listen::allow_remote`] is not set.
    #[error("refusing to listen on {0} (not loopback) without allow_remote")]
    NotLoopback(SocketAddr),
    /// The socket, the runtime or the thread could not be made.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// Why it failed.
        #[source]
        source: io::Error,
    },
    /// The server's thread ended before it listened.
    #[error("the server thread did not start")]
    NoThread,
}

fn io_error(what: impl Into<String>) -> impl FnOnce(io::Error) -> ServeError {
    move |source| ServeError::Io {
        what: what.into(),
        source,
    }
}

/// Where and how a server listens.
#[derive(Debug, Clone)]
pub struct Listen {
    /// The name of its threads (`xsheet-view`).
    pub name: &'static str,
    /// What it is, for the warning printed when it is reachable from other machines ("the live
    /// view").
    pub what: &'static str,
    /// What that exposes, the end of the warning (", with no authentication").
    pub risk: &'static str,
    /// Where to listen; 127.0.0.1 on a free port by default.
    pub bind: SocketAddr,
    /// Allow a bind address other than loopback (a warning is printed on stderr).
    pub allow_remote: bool,
    /// Connections held open at once, WebSockets included (at least 1); past it, a connection
    /// gets `503` and is closed.
    pub max_connections: usize,
}

impl Listen {
    /// 127.0.0.1 on a free port, [`MAX_CONNECTIONS`], and no risk stated.
    pub fn new(name: &'static str, what: &'static str) -> Listen {
        Listen {
            name,
            what,
            risk: "",
            bind: SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 0),
            allow_remote: false,
            max_connections: MAX_CONNECTIONS,
        }
    }

    /// The loopback rule: a bind address other than loopback needs [`Listen::allow_remote`].
    /// [`start`] checks it too; call it to refuse before slower set-up.
    pub fn check(&self) -> Result<(), ServeError> {
        if self.bind.ip().is_loopback() || self.allow_remote {
            Ok(())
        } else {
            Err(ServeError::NotLoopback(self.bind))
        }
    }
}

/// A running server. Dropping it stops it: its stop signal turns true (open WebSockets that
/// watch it close), it finishes the requests under way, and its thread is waited for.
#[derive(Debug)]
pub struct Server {
    addr: SocketAddr,
    open: Arc<Semaphore>,
    max: usize,
    refused: Arc<AtomicU64>,
    stop: Option<watch::Sender<bool>>,
    thread: Option<JoinHandle<()>>,
}

impl Server {
    /// The address the server listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Its address as a URL, `http://ADDR/`.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Connections open now, WebSockets included.
    pub fn connections(&self) -> usize {
        self.max.saturating_sub(self.open.available_permits())
    }

    /// Connections refused so far because the cap was reached.
    pub fn refused(&self) -> u64 {
        self.refused.load(Ordering::Relaxed)
    }

    /// Stops the server and waits for its thread.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(true);
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// Starts `router` on its own thread and returns once it listens.
///
/// `stop` turns true when the server stops; the routes that must notice (WebSockets) watch a
/// receiver of it made before. Every answer gets [`security_headers`]. `tasks` run on the
/// server's runtime until it stops.
pub fn start(
    listen: &Listen,
    stop: watch::Sender<bool>,
    router: Router,
    tasks: Vec<Task>,
) -> Result<Server, ServeError> {
    listen.check()?;
    let listener = std::net::TcpListener::bind(listen.bind)
        .map_err(io_error(format!("cannot listen on {}", listen.bind)))?;
    listener
        .set_nonblocking(true)
        .map_err(io_error("cannot make the socket non-blocking"))?;
    let addr = listener
        .local_addr()
        .map_err(io_error("the socket has no address"))?;
    if !addr.ip().is_loopback() {
        eprintln!(
            "warning: {} listens on {addr}, reachable from other machines{}",
            listen.what, listen.risk
        );
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name(listen.name)
        .enable_all()
        .build()
        .map_err(io_error("cannot start the server's runtime"))?;
    let max = listen.max_connections.max(1);
    let open = Arc::new(Semaphore::new(max));
    let refused = Arc::new(AtomicU64::new(0));
    let cap = (open.clone(), refused.clone());
    let router = router.layer(axum::middleware::map_response(security_headers));
    let mut stopping = stop.subscribe();
    let (ready_tx, ready_rx) = std::sync::mpsc::channel::<io::Result<()>>();
    let thread = std::thread::Builder::new()
        .name(listen.name.into())
        .spawn(move || {
            runtime.block_on(async move {
                let listener = match TcpListener::from_std(listener) {
                    Ok(l) => {
                        let _ = ready_tx.send(Ok(()));
                        l
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                for task in tasks {
                    tokio::spawn(task);
                }
                let capped = Capped {
                    listener,
                    open: cap.0,
                    refused: cap.1,
                };
                let _ = axum::serve(capped, router)
                    .with_graceful_shutdown(async move {
                        let _ = stopping.wait_for(|stop| *stop).await;
                    })
                    .await;
            });
        })
        .map_err(io_error("cannot start the server thread"))?;
    match ready_rx.recv() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(io_error("cannot listen on the runtime")(e)),
        Err(_) => return Err(ServeError::NoThread),
    }
    Ok(Server {
        addr,
        open,
        max,
        refused,
        stop: Some(stop),
        thread: Some(thread),
    })
}

/// The headers every answer carries: `X-Content-Type-Options: nosniff`, `Referrer-Policy:
/// no-referrer` and the [`CSP`].
pub async fn security_headers(mut r: Response) -> Response {
    let h = r.headers_mut();
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CSP),
    );
    r
}

/// A script, as the pages load it.
pub fn javascript(text: &'static str) -> Response {
    use axum::response::IntoResponse;
    (
        [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
        text,
    )
        .into_response()
}

/// JSON, already written out.
pub fn json(text: String) -> Response {
    use axum::response::IntoResponse;
    ([(header::CONTENT_TYPE, "application/json")], text).into_response()
}

/// A picture of an avatar, as the pages load it: PNG, cached for an hour.
pub fn png(bytes: Vec<u8>) -> Response {
    use axum::response::IntoResponse;
    (
        [
            (header::CONTENT_TYPE, "image/png"),
            (header::CACHE_CONTROL, "max-age=3600"),
        ],
        bytes,
    )
        .into_response()
}

/// The listener with the cap: each accepted connection holds a permit of `open` until it
/// closes; one accepted when none is left is refused.
struct Capped {
    listener: TcpListener,
    open: Arc<Semaphore>,
    refused: Arc<AtomicU64>,
}

impl axum::serve::Listener for Capped {
    type Io = Counted;
    type Addr = SocketAddr;

    async fn accept(&mut self) -> (Counted, SocketAddr) {
        loop {
            let (stream, addr) = axum::serve::Listener::accept(&mut self.listener).await;
            match self.open.clone().try_acquire_owned() {
                Ok(permit) => {
                    return (
                        Counted {
                            stream,
                            _permit: permit,
                        },
                        addr,
                    )
                }
                Err(_) => {
                    self.refused.fetch_add(1, Ordering::Relaxed);
                    // A fresh socket's send buffer is empty: this never waits. What is not
                    // written is lost, and the close says the rest.
                    let _ = stream.try_write(REFUSAL);
                }
            }
        }
    }

    fn local_addr(&self) -> io::Result<SocketAddr> {
        self.listener.local_addr()
    }
}

/// An accepted connection and its permit, released when it is dropped (the connection closed,
/// or the WebSocket made of it ended).
struct Counted {
    stream: TcpStream,
    _permit: OwnedSemaphorePermit,
}

impl AsyncRead for Counted {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().stream).poll_read(cx, buf)
    }
}

impl AsyncWrite for Counted {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.get_mut().stream).poll_write(cx, buf)
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().stream).poll_flush(cx)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().stream).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.get_mut().stream).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.stream.is_write_vectored()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_refusal_says_its_length() {
        let text = String::from_utf8_lossy(REFUSAL);
        let (head, body) = text.split_once("\r\n\r\n").expect("head and body");
        assert!(head.starts_with("HTTP/1.1 503 "), "{head}");
        assert!(
            head.contains(&format!("Content-Length: {}\r\n", body.len())),
            "{head}"
        );
    }

    #[test]
    fn only_loopback_without_allow_remote() {
        let mut listen = Listen::new("xsheet-test", "the test");
        assert!(listen.check().is_ok());
        listen.bind = "0.0.0.0:0".parse().expect("addr");
        let e = listen.check().expect_err("refused");
        assert!(e.to_string().contains("not loopback"), "{e}");
        listen.allow_remote = true;
        assert!(listen.check().is_ok());
    }
}
