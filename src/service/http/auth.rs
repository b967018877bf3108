//! Bearer-token authentication of the planning and model routes (RFC 6750), off
//! unless the server is given tokens. Tokens are kept as SHA-256 hashes and compared in
//! constant time ([`crate::service::app::tokens`]).

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::service::app::app_state::AppState;
use crate::service::error::ApiError;

/// The token of an `Authorization: Bearer <token>` value: the scheme is
/// case-insensitive (RFC 9110 §11.1) and one or more spaces follow it (RFC 6750 §2.1).
pub fn bearer_token(value: &str) -> Option<&str> {
    let (scheme, rest) = value.split_at_checked(6)?;
    if !scheme.eq_ignore_ascii_case("bearer") || !rest.starts_with(' ') {
        return None;
    }
    let token = rest.trim_start_matches(' ');
    (!token.is_empty()).then_some(token)
}

/// Requires `Authorization: Bearer <token>` when authentication is on.
pub async fn require_auth(
    State(state): State<AppState>,
    req: Request<Body>,
    next: Next,
) -> Response {
    if let Some(store) = &state.tokens {
        let tokens = store.current();
        let token = req
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(bearer_token);
        if !token.is_some_and(|t| tokens.accepts(t)) {
            return ApiError::Unauthorized.into_response();
        }
    }
    next.run(req).await
}

#[cfg(test)]
mod tests {
    use super::bearer_token;

    #[test]
    fn the_scheme_is_case_insensitive_and_takes_one_or_more_spaces() {
        for v in ["Bearer t0k", "bearer t0k", "BEARER t0k", "BeArEr    t0k"] {
            assert_eq!(bearer_token(v), Some("t0k"), "{v}");
        }
        for v in [
            "Bearer",
            "Bearer ",
            "Bearert0k",
            "Basic t0k",
            "Bear t0k",
            "",
        ] {
            assert_eq!(bearer_token(v), None, "{v}");
        }
    }
}
