//! Router-wide middleware that is not error mapping or metrics: the security headers
//! every answer carries, the refusal of a body declared too large before any of it is
//! read, and of content and transfer codings the server does not decode.

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::service::error::{clip, ApiError};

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

/// 415 for a body in a content coding other than `identity` (the server decodes none:
/// a gzip body read as JSON would be nonsense, and a plain body labelled gzip is a
/// client bug), 501 for a transfer coding other than `chunked` (hyper decodes only
/// that one), before anything reads the body.
pub async fn refuse_codings(req: Request<Body>, next: Next) -> Response {
    if let Some(refusal) = unsupported_coding(req.headers()) {
        return refusal.into_response();
    }
    next.run(req).await
}

fn unsupported_coding(headers: &HeaderMap) -> Option<ApiError> {
    let first_other = |name: header::HeaderName, known: &str| -> Option<String> {
        headers
            .get_all(name)
            .iter()
            .flat_map(|v| {
                String::from_utf8_lossy(v.as_bytes())
                    .split(',')
                    .map(|c| c.trim().to_ascii_lowercase())
                    .collect::<Vec<_>>()
            })
            .find(|c| !c.is_empty() && c != known)
    };
    if let Some(c) = first_other(header::CONTENT_ENCODING, "identity") {
        return Some(ApiError::ContentCoding(clip(&c)));
    }
    first_other(header::TRANSFER_ENCODING, "chunked").map(|c| ApiError::TransferCoding(clip(&c)))
}
