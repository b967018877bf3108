//! What the server knows of each open connection, and the table of them all: the
//! record the accept loop, the connection's task and its I/O wrapper share, and the
//! rules that pick a connection to close (timeouts, eviction at the cap).

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::Notify;

/// The connection limits.
#[derive(Debug, Clone, Copy)]
pub struct ConnLimits {
    /// Most connections open at once.
    pub max_connections: usize,
    /// Time a client has to send a request's headers once it has started.
    pub header_timeout: Duration,
    /// Time a client has to send a request's body once its headers are in.
    pub body_timeout: Duration,
    /// Time an open connection may sit with no request in progress.
    pub idle_timeout: Duration,
    /// After shutdown, how long connections may take to finish before they are dropped.
    pub grace: Duration,
}

/// Why the server closed a connection (the `reason` label of
/// `sead_connections_closed_total`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum CloseReason {
    /// Idle past the idle timeout.
    Idle,
    /// Headers not finished within the header timeout.
    SlowHeaders,
    /// A body nobody read, not finished a second past the body timeout.
    SlowBody,
    /// Closed to make room under the cap.
    Evicted,
}

impl CloseReason {
    pub(super) fn as_str(self) -> &'static str {
        match self {
            CloseReason::Idle => "idle",
            CloseReason::SlowHeaders => "slow_headers",
            CloseReason::SlowBody => "slow_body",
            CloseReason::Evicted => "evicted",
        }
    }
}

/// What the server knows of one connection, shared by its task, its I/O wrapper and
/// the accept loop.
pub(super) struct Conn {
    /// Reference instant of the millisecond offsets below.
    opened: Instant,
    /// Requests being answered (HTTP/1.1 without pipelining: 0 or 1), from the end of
    /// their headers to the end of their answer's body.
    active: AtomicUsize,
    /// Answers of the router's still to be written: one per request that reached it.
    answers_due: AtomicUsize,
    /// When the request being answered started to send its body, ms after `opened`;
    /// [`NO_BODY`] when no body is on its way.
    body_since_ms: AtomicU64,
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
    pub(super) close: Notify,
}

impl Conn {
    pub(super) fn new() -> Conn {
        Conn {
            opened: Instant::now(),
            active: AtomicUsize::new(0),
            pending_bytes: AtomicU64::new(0),
            first_byte_ms: AtomicU64::new(0),
            idle_since_ms: AtomicU64::new(0),
            body_since_ms: AtomicU64::new(NO_BODY),
            answers_due: AtomicUsize::new(0),
            closing: AtomicBool::new(false),
            close: Notify::new(),
        }
    }

    pub(super) fn now_ms(&self) -> u64 {
        self.opened.elapsed().as_millis() as u64
    }

    pub(super) fn received(&self, n: usize) {
        if self.pending_bytes.fetch_add(n as u64, Ordering::Relaxed) == 0 {
            self.first_byte_ms.store(self.now_ms(), Ordering::Relaxed);
        }
    }

    pub(super) fn request_started(&self) {
        self.active.fetch_add(1, Ordering::Relaxed);
        self.answers_due.fetch_add(1, Ordering::Relaxed);
        self.body_since_ms.store(self.now_ms(), Ordering::Relaxed);
    }

    /// Counts one answer of the router's as written; false when none was due.
    pub(super) fn answer_written(&self) -> bool {
        self.answers_due
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| n.checked_sub(1))
            .is_ok()
    }

    /// The request's body has all arrived (or will not be read).
    pub(super) fn body_done(&self) {
        self.body_since_ms.store(NO_BODY, Ordering::Relaxed);
    }

    /// Since when the request's body has been on its way, if it is.
    pub(super) fn receiving_body_since(&self) -> Option<u64> {
        let at = self.body_since_ms.load(Ordering::Relaxed);
        (at != NO_BODY).then_some(at)
    }

    pub(super) fn request_finished(&self) {
        self.body_done();
        self.pending_bytes.store(0, Ordering::Relaxed);
        self.idle_since_ms.store(self.now_ms(), Ordering::Relaxed);
        self.active.fetch_sub(1, Ordering::Relaxed);
    }

    pub(super) fn is_idle(&self) -> bool {
        self.active.load(Ordering::Relaxed) == 0
    }

    /// Why the watchdog should close the connection now, if it should.
    pub(super) fn overdue(&self, limits: &ConnLimits) -> Option<CloseReason> {
        let now = self.now_ms();
        if !self.is_idle() {
            // The body wrapper answers a slow body with a 408; this catches a body
            // that nobody reads.
            let since = self.receiving_body_since()?;
            let late = Duration::from_millis(now.saturating_sub(since));
            return (late >= limits.body_timeout + Duration::from_secs(1))
                .then_some(CloseReason::SlowBody);
        }
        let since =
            |at: &AtomicU64| Duration::from_millis(now.saturating_sub(at.load(Ordering::Relaxed)));
        if self.pending_bytes.load(Ordering::Relaxed) > 0 {
            (since(&self.first_byte_ms) >= limits.header_timeout)
                .then_some(CloseReason::SlowHeaders)
        } else {
            (since(&self.idle_since_ms) >= limits.idle_timeout).then_some(CloseReason::Idle)
        }
    }

    /// Since when it has been waiting for its client, if it is: idle (no request in
    /// progress, or one still sending its headers) or still receiving its request's
    /// body. The connection that has waited the longest is the one evicted at the cap:
    /// a probe that has just connected has waited least, whatever the others do.
    pub(super) fn waiting_since(&self) -> Option<Instant> {
        let ms = if self.is_idle() {
            self.idle_since_ms.load(Ordering::Relaxed)
        } else {
            self.receiving_body_since()?
        };
        Some(self.opened + Duration::from_millis(ms))
    }
}

/// `Conn::body_since_ms` when no body is on its way.
pub(super) const NO_BODY: u64 = u64::MAX;

/// The open connections.
#[derive(Default)]
pub(super) struct Table {
    conns: Mutex<HashMap<u64, Arc<Conn>>>,
    next_id: AtomicU64,
    /// Notified whenever a connection is removed.
    removed: Notify,
    /// Notified when the last connection is removed.
    emptied: Notify,
}

impl Table {
    pub(super) fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<u64, Arc<Conn>>> {
        // A panic while holding this lock leaves the map consistent (one insert or
        // remove), so a poisoned lock is still usable.
        self.conns.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits until fewer than `cap` connections are open, closing the one that has
    /// waited for its client the longest when at the cap (and waiting for it to be
    /// gone, so that the descriptors in use never exceed the cap).
    pub(super) async fn wait_for_room(&self, cap: usize) {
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
                    .filter_map(|c| Some((c.waiting_since()?, c)))
                    .min_by_key(|(since, _)| *since)
                    .map(|(_, c)| c);
                if let (false, Some(c)) = (evicting, victim) {
                    c.closing.store(true, Ordering::Relaxed);
                    c.close.notify_one();
                }
            }
            // Woken by a removal; the tick catches a busy connection turning idle.
            let _ = tokio::time::timeout(Duration::from_millis(10), removed).await;
        }
    }

    pub(super) fn insert(&self, conn: Arc<Conn>) -> u64 {
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let mut conns = self.lock();
        conns.insert(id, conn);
        metrics::gauge!("sead_connections_open").set(conns.len() as f64);
        id
    }

    pub(super) fn remove(&self, id: u64) {
        let mut conns = self.lock();
        conns.remove(&id);
        metrics::gauge!("sead_connections_open").set(conns.len() as f64);
        self.removed.notify_waiters();
        if conns.is_empty() {
            self.emptied.notify_waiters();
        }
    }

    pub(super) async fn wait_empty(&self) {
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

pub(super) fn closed(reason: CloseReason) {
    metrics::counter!("sead_connections_closed_total", "reason" => reason.as_str()).increment(1);
}
