//! Prometheus metrics: request counts and latencies per route, plans by outcome, steps
//! simulated, rollout and inference time per plan, plans in flight, connections, load
//! shed. The recorder is process-wide (the `metrics` facade allows one), installed once
//! and shared by every `Application`.
//!
//! Every label value comes from a bounded set, whatever clients send: the HTTP method is
//! one of the standard ones or `other`, the route is the matched route template or
//! `unmatched`, the status is a number.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::extract::MatchedPath;
use axum::http::{Method, Request};
use axum::middleware::Next;
use axum::response::Response;
use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};

static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();

/// The process's metrics handle (installed on first use).
pub fn handle() -> PrometheusHandle {
    HANDLE
        .get_or_init(|| {
            let recorder = PrometheusBuilder::new()
                .set_buckets_for_metric(
                    Matcher::Suffix("_seconds".into()),
                    &[
                        0.0001, 0.00025, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25,
                        1.0, 5.0,
                    ],
                )
                .expect("static bucket list")
                .build_recorder();
            let handle = recorder.handle();
            // Another recorder may already be installed (a host program's); then ours
            // still renders, it just sees no facade calls.
            let _ = metrics::set_global_recorder(recorder);
            metrics::describe_counter!(
                "sead_http_requests_total",
                "HTTP requests by route, method and status"
            );
            metrics::describe_histogram!(
                "sead_http_request_duration_seconds",
                "HTTP request latency by route"
            );
            metrics::describe_counter!("sead_plans_total", "Plans by scenario and outcome");
            metrics::describe_counter!(
                "sead_steps_simulated_total",
                "Simulator steps run by plans"
            );
            metrics::describe_histogram!(
                "sead_plan_compute_seconds",
                "Rollout time per plan (simulation + inference)"
            );
            metrics::describe_gauge!(
                "sead_plans_in_flight",
                "Plans admitted and not yet answered"
            );
            metrics::describe_counter!(
                "sead_plans_cancelled_total",
                "Rollouts stopped between steps because their request was gone (timeout, client closed)"
            );
            metrics::describe_counter!(
                "sead_requests_shed_total",
                "Requests refused with 503 by admission control"
            );
            metrics::describe_gauge!(
                "sead_plans_waiting",
                "Plans admitted by count, waiting for the work they may do to fit beside the plans running"
            );
            metrics::describe_histogram!(
                "sead_admission_wait_seconds",
                "Time a plan waited for admission by work"
            );
            metrics::describe_gauge!(
                "sead_rollouts_in_flight",
                "Planning jobs on the engine's threads, all threads together"
            );
            metrics::describe_gauge!("sead_connections_open", "Open client connections");
            metrics::describe_counter!(
                "sead_connections_closed_total",
                "Connections closed by the server, by reason (idle, slow_headers, evicted)"
            );
            metrics::describe_counter!(
                "sead_accept_errors_total",
                "Failed accepts of new connections (e.g. out of file descriptors)"
            );
            handle
        })
        .clone()
}

/// The method as a label: a standard method's name, else `other`.
pub fn method_label(m: &Method) -> &'static str {
    match *m {
        Method::GET => "GET",
        Method::POST => "POST",
        Method::HEAD => "HEAD",
        Method::PUT => "PUT",
        Method::DELETE => "DELETE",
        Method::PATCH => "PATCH",
        Method::OPTIONS => "OPTIONS",
        Method::TRACE => "TRACE",
        Method::CONNECT => "CONNECT",
        _ => "other",
    }
}

/// Records every request's route, method, status and latency, timeouts included (this
/// layer wraps the timeout), and logs the requests that timed out.
pub async fn track(req: Request<Body>, next: Next) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|p| p.as_str().to_string())
        .unwrap_or_else(|| "unmatched".into());
    let method = method_label(req.method());
    let t0 = Instant::now();
    let resp = next.run(req).await;
    let status = resp.status();
    if status == axum::http::StatusCode::REQUEST_TIMEOUT {
        // Expected under overload, like load shedding: at most one line a second.
        static LOG: OnceLock<RateLimited> = OnceLock::new();
        if let Some(n) = LOG
            .get_or_init(|| RateLimited::new(Duration::from_secs(1)))
            .tick()
        {
            tracing::info!(
                route,
                method,
                elapsed_ms = t0.elapsed().as_millis() as u64,
                timed_out = n,
                "request timed out"
            );
        }
    }
    metrics::counter!("sead_http_requests_total", "route" => route.clone(), "method" => method, "status" => status.as_u16().to_string()).increment(1);
    metrics::histogram!("sead_http_request_duration_seconds", "route" => route)
        .record(t0.elapsed().as_secs_f64());
    resp
}

/// Lets an event through at most once per `every`, counting the ones held back: for
/// log lines about expected, possibly very frequent events (load shedding, accept
/// errors), so they cannot flood the log.
pub struct RateLimited {
    every_ms: u64,
    start: Instant,
    /// When the last event was let through, ms after `start` (+1, so 0 means never).
    last_ms: AtomicU64,
    /// Events since then.
    held: AtomicU64,
}

impl RateLimited {
    /// At most one event per `every`.
    pub fn new(every: Duration) -> RateLimited {
        RateLimited {
            every_ms: every.as_millis() as u64,
            start: Instant::now(),
            last_ms: AtomicU64::new(0),
            held: AtomicU64::new(0),
        }
    }

    /// Records an event; `Some(n)` when it may be logged, `n` counting it and the ones
    /// held back since the last one logged.
    pub fn tick(&self) -> Option<u64> {
        let now = self.start.elapsed().as_millis() as u64 + 1;
        let held = self.held.fetch_add(1, Ordering::Relaxed) + 1;
        let last = self.last_ms.load(Ordering::Relaxed);
        let due = last == 0 || now.saturating_sub(last) >= self.every_ms;
        if due
            && self
                .last_ms
                .compare_exchange(last, now, Ordering::Relaxed, Ordering::Relaxed)
                .is_ok()
        {
            self.held.fetch_sub(held, Ordering::Relaxed);
            return Some(held);
        }
        None
    }
}
