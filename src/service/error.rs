//! The HTTP boundary's one error type, mapped to RFC 9457 problem details in one place;
//! the conversions into it from the extractors' rejections, field checks and planning;
//! and a layer that gives every other error response (axum's rejections, unknown
//! routes, tower-http's timeout and body limit) the same shape.

use axum::body::Body;
use axum::extract::rejection::{JsonRejection, PathRejection, QueryRejection};
use axum::http::{header, HeaderValue, Request, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::fields::{FieldError, FieldErrors};
use crate::planner::PlanError;

/// Media type of problem details.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// RFC 9457 problem details: the body of every error response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "type": "urn:sead-planner:problem:invalid-situation",
    "title": "Invalid situation",
    "status": 422,
    "detail": "1 field is invalid",
    "errors": [{"field": "situation.uavs[0]", "message": "starts 28.28 km from sams[0], inside its 40 km range at t = 0"}]
}))]
pub struct Problem {
    /// A URI naming the kind of problem.
    #[serde(rename = "type")]
    pub kind: String,
    /// Short summary of the kind.
    pub title: String,
    /// HTTP status.
    pub status: u16,
    /// What went wrong in this request.
    pub detail: String,
    /// Field-level errors (for 422).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
}

/// Every way a request can fail.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    /// The body is not JSON (or not UTF-8).
    #[error("malformed JSON: {0}")]
    MalformedJson(String),
    /// JSON of the wrong shape (missing or mistyped fields).
    #[error("request body does not match the schema: {0}")]
    Schema(String),
    /// A path segment does not decode (e.g. percent-encoded bytes that are not UTF-8).
    #[error("invalid path: {0}")]
    BadPath(String),
    /// A query parameter is malformed or unknown.
    #[error("invalid query: {0}")]
    BadQuery(String),
    /// None of the media types the client accepts can be produced.
    #[error("cannot produce any media type the Accept header allows; available: {0}")]
    NotAcceptable(&'static str),
    /// The content type is not JSON.
    #[error("expected Content-Type: application/json")]
    UnsupportedMediaType,
    /// The body comes in a content coding the server does not decode (RFC 9110
    /// §15.5.16: 415, with `Accept-Encoding: identity`).
    #[error("the body's content coding `{0}` is not supported: send it uncompressed (identity)")]
    ContentCoding(String),
    /// A transfer coding other than `chunked` (RFC 9112 §6.1: 501).
    #[error("transfer coding `{0}` is not implemented: only chunked")]
    TransferCoding(String),
    /// The body is over the limit.
    #[error("request body is over the size limit")]
    TooLarge,
    /// The body did not arrive within the body timeout.
    #[error("{0}")]
    BodyTimeout(BodyTimeout),
    /// The situation or options are invalid: every bad field, named (the first
    /// [`MAX_FIELD_ERRORS`] listed).
    #[error("{} invalid{}", if .0.len() == 1 { "1 field is".to_string() } else { format!("{} fields are", .0.len()) },
        if .0.len() > MAX_FIELD_ERRORS { format!(" (the first {MAX_FIELD_ERRORS} are listed)") } else { String::new() })]
    Invalid(FieldErrors),
    /// Unknown scenario or model.
    #[error("{0}")]
    NotFound(String),
    /// A ground-station file of a plan that does not succeed, not asked for with
    /// `allow_unsuccessful=true`.
    #[error("the plan's outcome is {0}: a ground-station file of it would fly a mission that fails; fix the situation, or ask with allow_unsuccessful=true to get the file anyway (its name says the outcome)")]
    Unsuccessful(String),
    /// Missing or wrong bearer token.
    #[error("a valid bearer token is required")]
    Unauthorized,
    /// Too many plans in flight.
    #[error("too many plans in flight ({0}); retry shortly")]
    Overloaded(usize),
    /// The service is draining or has no models.
    #[error("the service is not ready")]
    NotReady,
    /// Something failed on our side; the cause is logged, not returned.
    #[error("internal error")]
    Internal(String),
}

impl ApiError {
    fn parts(&self) -> (StatusCode, &'static str, &'static str) {
        match self {
            ApiError::MalformedJson(_) => {
                (StatusCode::BAD_REQUEST, "malformed-json", "Malformed JSON")
            }
            ApiError::Schema(_) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-request",
                "Invalid request",
            ),
            ApiError::BadQuery(_) => (StatusCode::BAD_REQUEST, "invalid-query", "Invalid query"),
            ApiError::BadPath(_) => (StatusCode::BAD_REQUEST, "invalid-path", "Invalid path"),
            ApiError::NotAcceptable(_) => (
                StatusCode::NOT_ACCEPTABLE,
                "not-acceptable",
                "Not acceptable",
            ),
            ApiError::UnsupportedMediaType => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                "Unsupported media type",
            ),
            ApiError::ContentCoding(_) => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-content-coding",
                "Unsupported content coding",
            ),
            ApiError::TransferCoding(_) => (
                StatusCode::NOT_IMPLEMENTED,
                "unsupported-transfer-coding",
                "Transfer coding not implemented",
            ),
            ApiError::BodyTimeout(_) => (
                StatusCode::REQUEST_TIMEOUT,
                "body-timeout",
                "Request body too slow",
            ),
            ApiError::TooLarge => (
                StatusCode::PAYLOAD_TOO_LARGE,
                "body-too-large",
                "Request body too large",
            ),
            ApiError::Invalid(_) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-situation",
                "Invalid situation",
            ),
            ApiError::NotFound(_) => (StatusCode::NOT_FOUND, "not-found", "Not found"),
            ApiError::Unsuccessful(_) => (
                StatusCode::CONFLICT,
                "unsuccessful-plan",
                "The plan does not succeed",
            ),
            ApiError::Unauthorized => (StatusCode::UNAUTHORIZED, "unauthorized", "Unauthorized"),
            ApiError::Overloaded(_) => {
                (StatusCode::SERVICE_UNAVAILABLE, "overloaded", "Overloaded")
            }
            ApiError::NotReady => (StatusCode::SERVICE_UNAVAILABLE, "not-ready", "Not ready"),
            ApiError::Internal(_) => (
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                "Internal error",
            ),
        }
    }
}

/// A request body that had not fully arrived when the server's body timeout passed:
/// the error the server's body wrapper raises, which a body extractor's rejection
/// carries in its source chain.
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("the request body did not arrive within {:.1} s (the server's body timeout): send it at once", .0.as_secs_f64())]
pub struct BodyTimeout(pub std::time::Duration);

impl BodyTimeout {
    /// The body timeout somewhere in `e`'s source chain.
    fn within(e: &(dyn std::error::Error + 'static)) -> Option<BodyTimeout> {
        let mut at = Some(e);
        while let Some(e) = at {
            if let Some(t) = e.downcast_ref::<BodyTimeout>() {
                return Some(*t);
            }
            at = e.source();
        }
        None
    }
}

impl From<JsonRejection> for ApiError {
    fn from(rejection: JsonRejection) -> Self {
        if let Some(t) = BodyTimeout::within(&rejection) {
            return ApiError::BodyTimeout(t);
        }
        match rejection {
            JsonRejection::JsonSyntaxError(e) => ApiError::MalformedJson(e.body_text()),
            JsonRejection::JsonDataError(e) => ApiError::Schema(e.body_text()),
            JsonRejection::MissingJsonContentType(_) => ApiError::UnsupportedMediaType,
            JsonRejection::BytesRejection(e) if e.status() == StatusCode::PAYLOAD_TOO_LARGE => {
                ApiError::TooLarge
            }
            e => ApiError::MalformedJson(e.body_text()),
        }
    }
}

impl From<PathRejection> for ApiError {
    fn from(rejection: PathRejection) -> Self {
        ApiError::BadPath(rejection.body_text())
    }
}

impl From<QueryRejection> for ApiError {
    fn from(rejection: QueryRejection) -> Self {
        ApiError::BadQuery(rejection.body_text())
    }
}

impl From<FieldErrors> for ApiError {
    fn from(errors: FieldErrors) -> Self {
        ApiError::Invalid(errors)
    }
}

impl From<PlanError> for ApiError {
    fn from(e: PlanError) -> Self {
        match e {
            PlanError::Situation(errors) => ApiError::Invalid(errors.under("situation")),
            // A checked mission cannot make the environment fail: a controller broke
            // its contract, or the runtime failed. Ours, not the client's.
            PlanError::Env(e) => ApiError::Internal(e.to_string()),
            PlanError::Runtime(e) => ApiError::Internal(e.to_string()),
            // Only a request that is gone cancels its rollout; nobody reads this.
            PlanError::Cancelled { .. } => ApiError::Internal(e.to_string()),
        }
    }
}

/// Longest `detail` of a problem, bytes: details may quote the request (a model name,
/// a parser's message), and an answer should not echo megabytes back.
pub const MAX_DETAIL_BYTES: usize = 512;

/// Most field errors listed in one problem (the `detail` still counts them all).
pub const MAX_FIELD_ERRORS: usize = 100;

/// `s` cut to [`MAX_DETAIL_BYTES`] (on a character boundary), with `…` when cut.
pub fn clip(s: &str) -> String {
    if s.len() <= MAX_DETAIL_BYTES {
        return s.to_string();
    }
    format!("{}…", &s[..s.floor_char_boundary(MAX_DETAIL_BYTES)])
}

/// A problem-details response.
pub fn problem_response(
    status: StatusCode,
    slug: &str,
    title: &str,
    detail: String,
    errors: Vec<FieldError>,
) -> Response {
    let body = Problem {
        kind: format!("urn:sead-planner:problem:{slug}"),
        title: title.to_string(),
        status: status.as_u16(),
        detail,
        errors,
    };
    let mut resp = (status, axum::Json(body)).into_response();
    resp.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    resp
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let (status, slug, title) = self.parts();
        if let ApiError::Internal(cause) = &self {
            tracing::error!(%cause, "internal error");
        }
        let errors = match &self {
            ApiError::Invalid(e) => e.iter().take(MAX_FIELD_ERRORS).cloned().collect(),
            _ => Vec::new(),
        };
        let mut resp = problem_response(status, slug, title, clip(&self.to_string()), errors);
        match self {
            ApiError::Unauthorized => {
                resp.headers_mut().insert(
                    header::WWW_AUTHENTICATE,
                    HeaderValue::from_static("Bearer realm=\"sead-planner\""),
                );
            }
            ApiError::ContentCoding(_) => {
                resp.headers_mut().insert(
                    header::ACCEPT_ENCODING,
                    HeaderValue::from_static("identity"),
                );
            }
            ApiError::Overloaded(_) | ApiError::NotReady | ApiError::BodyTimeout(_) => {
                resp.headers_mut()
                    .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
            }
            _ => {}
        }
        resp
    }
}

/// Turns any error response that is not already problem details (axum's 404 and 405,
/// tower-http's empty 408 and plain-text 413) into problem details.
pub async fn problem_layer(req: Request<Body>, next: Next) -> Response {
    let resp = next.run(req).await;
    let status = resp.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return resp;
    }
    let is_problem = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with(PROBLEM_JSON));
    if is_problem {
        return resp;
    }
    let (slug, title, detail) = match status {
        StatusCode::NOT_FOUND => ("not-found", "Not found", "no such route".to_string()),
        StatusCode::METHOD_NOT_ALLOWED => (
            "method-not-allowed",
            "Method not allowed",
            "method not allowed on this route".to_string(),
        ),
        StatusCode::REQUEST_TIMEOUT => (
            "timeout",
            "Request timeout",
            "the request took longer than the server's request timeout and was cancelled \
             (a plan waits for the work admitted before it to finish): retry later, or ask \
             for less work (fewer candidates, iterations or samples)"
                .to_string(),
        ),
        StatusCode::PAYLOAD_TOO_LARGE => (
            "body-too-large",
            "Request body too large",
            "request body is over the limit".to_string(),
        ),
        s => (
            "error",
            s.canonical_reason().unwrap_or("Error"),
            s.to_string(),
        ),
    };
    let mut out = problem_response(status, slug, title, detail, Vec::new());
    for (k, v) in resp.headers() {
        if k != header::CONTENT_TYPE && k != header::CONTENT_LENGTH {
            out.headers_mut().insert(k.clone(), v.clone());
        }
    }
    if status == StatusCode::REQUEST_TIMEOUT {
        out.headers_mut()
            .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
    }
    out
}
