//! The HTTP server loop: hyper's HTTP/1.1 on every accepted connection, under limits
//! that keep the service reachable when clients misbehave.
//!
//! * **A connection cap.** At most `max_connections` are open. At the cap, the
//!   connection that has been idle the longest (no request in progress: a keep-alive
//!   connection, or one still sending its headers) is closed to make room before the
//!   next one is accepted, so a flood of slow or idle connections cannot lock probes
//!   and clients out. When every connection is busy answering, the next one waits in the
//!   kernel's backlog until one finishes (requests are bounded by the request timeout).
//! * **A header timeout.** A connection that has started a request must finish sending
//!   its headers within `header_timeout`, or it is closed (slowloris).
//! * **An idle timeout.** A connection with no request in progress and nothing received
//!   is closed after `idle_timeout`.
//! * **Accept errors back off** (10 ms doubling to 1 s) instead of spinning, and are
//!   logged at most once a second.
//! * **Drain.** When `shutdown` resolves the loop stops accepting, asks every connection
//!   to finish its request in progress and close, and waits for them (at most `grace`).
//!
//! Requests themselves are bounded by the router's request timeout.

use std::collections::HashMap;
use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::Router;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, Notify};
use tower::ServiceExt;

use crate::service::metrics::RateLimited;

/// The connection limits.
#[derive(Debug, Clone, Copy)]
pub struct ConnLimits {
    /// Most connections open at once.
    pub max_connections: usize,
    /// Time a client has to send a request's headers once it has started.
    pub header_timeout: Duration,
    /// Time an open connection may sit with no request in progress.
    pub idle_timeout: Duration,
    /// After shutdown, how long connections may take to finish before they are dropped.
    pub grace: Duration,
}

/// Why the server closed a connection (the `reason` label of
/// `sead_connections_closed_total`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CloseReason {
    /// Idle past the idle timeout.
    Idle,
    /// Headers not finished within the header timeout.
    SlowHeaders,
    /// Closed to make room under the cap.
    Evicted,
}

impl CloseReason {
    fn as_str(self) -> &'static str {
        match self {
            CloseReason::Idle => "idle",
            CloseReason::SlowHeaders => "slow_headers",
            CloseReason::Evicted => "evicted",
        }
    }
}

/// What the server knows of one connection, shared by its task, its I/O wrapper and
/// the accept loop.
struct Conn {
    /// Reference instant of the millisecond offsets below.
    opened: Instant,
    /// Requests being answered (HTTP/1.1 without pipelining: 0 or 1).
    active: AtomicUsize,
    /// Bytes received since the connection last became idle.
    pending_bytes: AtomicU64,
    /// When the first of those bytes arrived, ms after `opened`.
    first_byte_ms: AtomicU64,
    /// When the connection last became idle (accepted, or an answer finished), ms
    /// after `opened`.
    idle_since_ms: AtomicU64,
    /// Set once the accept loop chose to close it (evicted).
    closing: AtomicBool,
    /// Wakes the connection's task to close it.
    close: Notify,
}

impl Conn {
    fn new() -> Conn {
        Conn {
            opened: Instant::now(),
            active: AtomicUsize::new(0),
            pending_bytes: AtomicU64::new(0),
            first_byte_ms: AtomicU64::new(0),
            idle_since_ms: AtomicU64::new(0),
            closing: AtomicBool::new(false),
            close: Notify::new(),
        }
    }

    fn now_ms(&self) -> u64 {
        self.opened.elapsed().as_millis() as u64
    }

    fn received(&self, n: usize) {
        if self.pending_bytes.fetch_add(n as u64, Ordering::Relaxed) == 0 {
            self.first_byte_ms.store(self.now_ms(), Ordering::Relaxed);
        }
    }

    fn request_started(&self) {
        self.active.fetch_add(1, Ordering::Relaxed);
    }

    fn request_finished(&self) {
        self.pending_bytes.store(0, Ordering::Relaxed);
        self.idle_since_ms.store(self.now_ms(), Ordering::Relaxed);
        self.active.fetch_sub(1, Ordering::Relaxed);
    }

    fn is_idle(&self) -> bool {
        self.active.load(Ordering::Relaxed) == 0
    }

    /// Why the watchdog should close the connection now, if it should.
    fn overdue(&self, limits: &ConnLimits) -> Option<CloseReason> {
        if !self.is_idle() {
            return None;
        }
        let now = self.now_ms();
        let since = |at: &AtomicU64| Duration::from_millis(now - at.load(Ordering::Relaxed));
        if self.pending_bytes.load(Ordering::Relaxed) > 0 {
            (since(&self.first_byte_ms) >= limits.header_timeout)
                .then_some(CloseReason::SlowHeaders)
        } else {
            (since(&self.idle_since_ms) >= limits.idle_timeout).then_some(CloseReason::Idle)
        }
    }

    /// When it became idle, as an instant (for choosing whom to evict).
    fn idle_since(&self) -> Instant {
        self.opened + Duration::from_millis(self.idle_since_ms.load(Ordering::Relaxed))
    }
}

/// The open connections.
#[derive(Default)]
struct Table {
    conns: Mutex<HashMap<u64, Arc<Conn>>>,
    next_id: AtomicU64,
    /// Notified whenever a connection is removed.
    removed: Notify,
    /// Notified when the last connection is removed.
    emptied: Notify,
}

impl Table {
    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<u64, Arc<Conn>>> {
        // A panic while holding this lock leaves the map consistent (one insert or
        // remove), so a poisoned lock is still usable.
        self.conns.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits until fewer than `cap` connections are open, closing the longest-idle one
    /// when at the cap (and waiting for it to be gone, so that the descriptors in use
    /// never exceed the cap).
    async fn wait_for_room(&self, cap: usize) {
        loop {
            let removed = self.removed.notified();
            tokio::pin!(removed);
            removed.as_mut().enable();
            {
                let conns = self.lock();
                if conns.len() < cap {
                    return;
                }
                let evicting = conns.values().any(|c| c.closing.load(Ordering::Relaxed));
                let victim = conns
                    .values()
                    .filter(|c| c.is_idle())
                    .min_by_key(|c| c.idle_since());
                if let (false, Some(c)) = (evicting, victim) {
                    c.closing.store(true, Ordering::Relaxed);
                    c.close.notify_one();
                }
            }
            // Woken by a removal; the tick catches a busy connection turning idle.
            let _ = tokio::time::timeout(Duration::from_millis(10), removed).await;
        }
    }

    fn insert(&self, conn: Arc<Conn>) -> u64 {
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let mut conns = self.lock();
        conns.insert(id, conn);
        metrics::gauge!("sead_connections_open").set(conns.len() as f64);
        id
    }

    fn remove(&self, id: u64) {
        let mut conns = self.lock();
        conns.remove(&id);
        metrics::gauge!("sead_connections_open").set(conns.len() as f64);
        self.removed.notify_waiters();
        if conns.is_empty() {
            self.emptied.notify_waiters();
        }
    }

    async fn wait_empty(&self) {
        loop {
            let emptied = self.emptied.notified();
            tokio::pin!(emptied);
            emptied.as_mut().enable();
            if self.lock().is_empty() {
                return;
            }
            emptied.await;
        }
    }
}

fn closed(reason: CloseReason) {
    metrics::counter!("sead_connections_closed_total", "reason" => reason.as_str()).increment(1);
}

/// Serves `router` on `listener` under `limits` until `shutdown` resolves, then drains
/// (see the module docs).
pub async fn serve(
    listener: TcpListener,
    router: Router,
    limits: ConnLimits,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> io::Result<()> {
    let table = Arc::new(Table::default());
    let (stop_tx, stop_rx) = watch::channel(false);
    let accept_errors = RateLimited::new(Duration::from_secs(1));
    let mut backoff = Duration::ZERO;
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            _ = table.wait_for_room(limits.max_connections) => {}
        }
        let accepted = tokio::select! {
            _ = &mut shutdown => break,
            r = listener.accept() => r,
        };
        let stream = match accepted {
            Ok((stream, _)) => {
                backoff = Duration::ZERO;
                stream
            }
            Err(e) if is_per_connection(&e) => continue,
            Err(e) => {
                metrics::counter!("sead_accept_errors_total").increment(1);
                backoff = (backoff * 2).clamp(Duration::from_millis(10), Duration::from_secs(1));
                if let Some(n) = accept_errors.tick() {
                    tracing::warn!(error = %e, errors = n, backoff_ms = backoff.as_millis() as u64, "accept failed; backing off");
                }
                tokio::time::sleep(backoff).await;
                continue;
            }
        };
        spawn_connection(&table, stream, &router, limits, Some(stop_rx.clone()));
    }
    // Open connections finish the request they are answering, then close.
    let _ = stop_tx.send(true);
    // Connections the kernel completed but the loop had not accepted yet would be
    // reset when the listener closes: accept them and answer one request each.
    while let Ok(Ok((stream, _))) = tokio::time::timeout(Duration::ZERO, listener.accept()).await {
        spawn_connection(&table, stream, &router, limits, None);
    }
    drop(listener);
    if tokio::time::timeout(limits.grace, table.wait_empty())
        .await
        .is_err()
    {
        tracing::warn!(
            open = table.lock().len(),
            "connections still open after the grace period; dropping them"
        );
    }
    Ok(())
}

/// Serves `stream` on a task of its own, recorded in `table` while it lives. Without a
/// `stop` receiver (connections accepted after shutdown began) it answers one request
/// and closes.
fn spawn_connection(
    table: &Arc<Table>,
    stream: TcpStream,
    router: &Router,
    limits: ConnLimits,
    stop: Option<watch::Receiver<bool>>,
) {
    let _ = stream.set_nodelay(true);
    let conn = Arc::new(Conn::new());
    let id = table.insert(conn.clone());
    let (table, router) = (table.clone(), router.clone());
    tokio::spawn(async move {
        serve_connection(stream, conn, router, limits, stop).await;
        table.remove(id);
    });
}

/// Errors of one incoming connection that say nothing about the listener.
fn is_per_connection(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::ConnectionAborted
            | io::ErrorKind::ConnectionReset
            | io::ErrorKind::ConnectionRefused
            | io::ErrorKind::Interrupted
    )
}

async fn serve_connection(
    stream: TcpStream,
    conn: Arc<Conn>,
    router: Router,
    limits: ConnLimits,
    stop: Option<watch::Receiver<bool>>,
) {
    let keep_alive = stop.is_some();
    // A connection accepted after shutdown began is never asked to stop: it answers
    // its one request (keep-alive off) and closes.
    let (_never_tx, never_rx) = watch::channel(false);
    let mut stop = stop.unwrap_or(never_rx);
    let io = TokioIo::new(Counted {
        inner: stream,
        conn: conn.clone(),
    });
    let svc_conn = conn.clone();
    let service = hyper::service::service_fn(move |req: hyper::Request<hyper::body::Incoming>| {
        let active = Active::start(svc_conn.clone());
        let router = router.clone();
        async move {
            let _active = active;
            router.oneshot(req.map(Body::new)).await
        }
    });
    // hyper's own header timer is a backstop past ours: the watchdog below applies the
    // header and idle timeouts.
    let backstop = limits.header_timeout.max(limits.idle_timeout) + Duration::from_secs(1);
    let http = http1::Builder::new()
        .timer(TokioTimer::new())
        .header_read_timeout(Some(backstop))
        .keep_alive(keep_alive)
        .serve_connection(io, service);
    tokio::pin!(http);
    let tick = (limits.header_timeout.min(limits.idle_timeout) / 4)
        .clamp(Duration::from_millis(20), Duration::from_secs(1));
    let mut watchdog = tokio::time::interval(tick);
    let mut stopping = false;
    loop {
        tokio::select! {
            _ = http.as_mut() => break,
            _ = conn.close.notified() => {
                closed(CloseReason::Evicted);
                break;
            }
            _ = stop.changed(), if !stopping => {
                stopping = true;
                if conn.is_idle() {
                    break;
                }
                http.as_mut().graceful_shutdown();
            }
            _ = watchdog.tick() => {
                if let Some(reason) = conn.overdue(&limits) {
                    closed(reason);
                    break;
                }
            }
        }
    }
}

/// Marks a request in progress on its connection for as long as it lives.
struct Active(Arc<Conn>);

impl Active {
    fn start(conn: Arc<Conn>) -> Active {
        conn.request_started();
        Active(conn)
    }
}

impl Drop for Active {
    fn drop(&mut self) {
        self.0.request_finished();
    }
}

/// A TCP stream that counts the bytes it receives into its connection's record.
struct Counted {
    inner: TcpStream,
    conn: Arc<Conn>,
}

impl AsyncRead for Counted {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let before = buf.filled().len();
        let r = Pin::new(&mut self.inner).poll_read(cx, buf);
        let n = buf.filled().len() - before;
        if n > 0 {
            self.conn.received(n);
        }
        r
    }
}

impl AsyncWrite for Counted {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.inner).poll_write(cx, buf)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.inner).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }
}
