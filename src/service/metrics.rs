//! Prometheus metrics: request counts and latencies per route, plans by outcome, steps
//! simulated, rollout and inference time per plan, plans in flight. The recorder is process-wide (the
//! `metrics` facade allows one), installed once and shared by every `Application`.

use std::sync::OnceLock;
use std::time::Instant;

use axum::body::Body;
use axum::extract::MatchedPath;
use axum::http::Request;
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
            handle
        })
        .clone()
}

/// Records every request's route, status and latency.
pub async fn track(req: Request<Body>, next: Next) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|p| p.as_str().to_string())
        .unwrap_or_else(|| "unmatched".into());
    let method = req.method().to_string();
    let t0 = Instant::now();
    let resp = next.run(req).await;
    let status = resp.status().as_u16().to_string();
    metrics::counter!("sead_http_requests_total", "route" => route.clone(), "method" => method, "status" => status).increment(1);
    metrics::histogram!("sead_http_request_duration_seconds", "route" => route)
        .record(t0.elapsed().as_secs_f64());
    resp
}
