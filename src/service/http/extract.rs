//! Extractors whose rejections are [`ApiError`]s, so that a malformed body or query
//! gets the same problem-details answer as every other error.

use axum::extract::FromRequest;
use axum::extract::FromRequestParts;

use crate::service::error::ApiError;

/// `Json` whose rejections are [`ApiError`]s (400 malformed, 415 not JSON, 413 too
/// large, 422 wrong shape).
#[derive(FromRequest)]
#[from_request(via(axum::Json), rejection(ApiError))]
pub struct AppJson<T>(pub T);

/// `Query` whose rejections are [`ApiError`]s (400).
#[derive(FromRequestParts)]
#[from_request(via(axum::extract::Query), rejection(ApiError))]
pub struct AppQuery<T>(pub T);
