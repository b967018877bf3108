//! Probes and metrics: `GET /healthz` (liveness), `GET /readyz` (readiness) and
//! `GET /metrics` (Prometheus). Open even when authentication is on.

use axum::extract::State;
use axum::http::header;
use axum::response::IntoResponse;
use axum::Json;

use crate::service::app::app_state::AppState;
use crate::service::error::{ApiError, Problem};
use crate::service::http::dto::Health;

/// Liveness: the process is up.
#[utoipa::path(get, path = "/healthz", tag = "health",
    responses((status = 200, description = "Alive", body = Health)))]
pub async fn healthz(State(state): State<AppState>) -> Json<Health> {
    Json(Health {
        status: "ok".into(),
        models: state.registry.models.len(),
    })
}

/// Readiness: models loaded and not draining (the KServe v2 live/ready split).
#[utoipa::path(get, path = "/readyz", tag = "health",
    responses(
        (status = 200, description = "Ready", body = Health),
        (status = 503, description = "Draining or no models", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Health>, ApiError> {
    if state.is_ready() {
        Ok(Json(Health {
            status: "ready".into(),
            models: state.registry.models.len(),
        }))
    } else {
        Err(ApiError::NotReady)
    }
}

/// Prometheus metrics, text format.
#[utoipa::path(get, path = "/metrics", tag = "health",
    responses((status = 200, description = "Prometheus text exposition", body = String, content_type = "text/plain")))]
pub async fn metrics_text() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/plain; version=0.0.4")],
        crate::service::metrics::handle().render(),
    )
}
