//! The HTTP server loop: hyper's HTTP/1.1 on every accepted connection, under limits
//! that keep the service reachable when clients misbehave.
//!
//! * **A connection cap.** At most `max_connections` are open. At the cap, the
//!   connection that has waited for its client the longest (idle: a keep-alive
//!   connection, or one still sending its headers; or one still sending its request
//!   body) is closed to make room before the next one is accepted. So a flood of slow
//!   or idle connections, or of slow bodies, cannot lock probes and clients out: a
//!   probe that has just connected has waited least. When every connection is busy answering, the next one
//!   waits in the kernel's backlog until one finishes (requests are bounded by the
//!   request timeout).
//! * **A header timeout.** A connection that has started a request must finish sending
//!   its headers within `header_timeout`, or it is closed (slowloris).
//! * **A body timeout.** A request's body must have arrived `body_timeout` after its
//!   headers: reading it then fails with [`BodyTimeout`](crate::service::error::BodyTimeout), which the JSON extractor
//!   answers with a 408 problem; a body nobody reads closes the connection one second
//!   later.
//! * **Problem details below the router.** The errors hyper answers itself, before any
//!   request reaches the router (a bad request line, a URI or headers over hyper's
//!   limits, a bad `Content-Length`), are rewritten on their way out as RFC 9457
//!   problem details with the security headers every answer carries, and counted in
//!   `sead_http_requests_total` under the route `unparsed`.
//! * **An idle timeout.** A connection with no request in progress and nothing received
//!   is closed after `idle_timeout`.
//! * **Accept errors back off** (10 ms doubling to 1 s) instead of spinning, and are
//!   logged at most once a second.
//! * **Drain.** When `shutdown` resolves the loop stops accepting, asks every connection
//!   to finish its request in progress and close, and waits for them (at most `grace`).
//!
//! Requests themselves are bounded by the router's request timeout.

mod body;
mod conn;
mod wire;

use std::future::Future;
use std::io;
use std::sync::Arc;
use std::time::Duration;

use axum::body::Body;
use axum::Router;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;
use tower::ServiceExt;

use crate::service::metrics::RateLimited;
use body::DeadlineBody;
pub use conn::ConnLimits;
use conn::{closed, CloseReason, Conn, Table};
use wire::Counted;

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
        let _listed = Listed(table, id);
        serve_connection(stream, conn, router, limits, stop).await;
    });
}

/// A connection's entry in the table, removed when its task ends, a panic included
/// (a stale entry chosen for eviction would block every later eviction).
struct Listed(Arc<Table>, u64);

impl Drop for Listed {
    fn drop(&mut self) {
        self.0.remove(self.1);
    }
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
    let io = TokioIo::new(Counted::new(stream, conn.clone()));
    let svc_conn = conn.clone();
    let body_timeout = limits.body_timeout;
    let service = hyper::service::service_fn(move |req: hyper::Request<hyper::body::Incoming>| {
        let active = Active::start(svc_conn.clone());
        let req = req.map(|b| Body::new(DeadlineBody::new(b, svc_conn.clone(), body_timeout)));
        let router = router.clone();
        async move {
            let _active = active;
            router.oneshot(req).await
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
