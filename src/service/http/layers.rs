//! Router-wide middleware that is not error mapping or metrics: the security headers
//! every answer carries, and the refusal of a body declared too large before any of it
//! is read.

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{header, HeaderValue};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::service::error::ApiError;

/// The interactive docs' policy: Swagger UI's own scripts and styles (it styles inline),
/// nothing from elsewhere, never in a frame.
const DOCS_CSP: &str = "default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'; \
                        script-src 'self' 'unsafe-inline'; connect-src 'self'; frame-ancestors 'none'";

/// `X-Content-Type-Options: nosniff` and `Referrer-Policy: no-referrer` on every answer;
/// a content security policy that forbids framing on the docs.
pub async fn security_headers(req: Request<Body>, next: Next) -> Response {
    let docs = req.uri().path().starts_with("/docs");
    let mut resp = next.run(req).await;
    let h = resp.headers_mut();
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    if docs && !h.contains_key(header::CONTENT_SECURITY_POLICY) {
        h.insert(
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static(DOCS_CSP),
        );
        h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    }
    resp
}

/// 413 at once when the declared `Content-Length` is over `max` bytes: nothing is read,
/// and a client sending `Expect: 100-continue` gets the 413 instead of `100 Continue`.
pub async fn refuse_oversized(
    State(max): State<usize>,
    req: Request<Body>,
    next: Next,
) -> Response {
    let declared = req
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse::<u64>().ok());
    if declared.is_some_and(|n| n > max as u64) {
        return ApiError::TooLarge.into_response();
    }
    next.run(req).await
}
