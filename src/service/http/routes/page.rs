//! The planning page at `/`: one HTML page, its script and its style sheet, compiled
//! into the binary with `include_str!` so the page works offline and behind any proxy
//! (no CDN, no web fonts). The page talks to the same API as any front end
//! (`GET /scenarios`, `POST /plan`, `POST /plan?format=geojson`).

use axum::extract::Path;
use axum::http::header;
use axum::response::{IntoResponse, Response};

use crate::service::error::{ApiError, Problem};

const INDEX_HTML: &str = include_str!("page/index.html");
const PLANNER_JS: &str = include_str!("page/planner.js");
const PLANNER_CSS: &str = include_str!("page/planner.css");

/// Only our own scripts, styles and API; pictures may be data/blob URLs (downloads).
const CSP: &str = "default-src 'self'; img-src 'self' data: blob:; style-src 'self'; \
                   script-src 'self'; connect-src 'self'; frame-ancestors 'none'";

/// The planning page: set up a situation on the map, plan, play back, download.
#[utoipa::path(get, path = "/", tag = "page",
    responses((status = 200, description = "The planning page (HTML; its script and style sheet are under /assets/)",
        body = String, content_type = "text/html", example = json!("<!doctype html><html lang=\"en\">…</html>"))))]
pub async fn index() -> Response {
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CONTENT_SECURITY_POLICY, CSP),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        INDEX_HTML,
    )
        .into_response()
}

/// The planning page's script (`planner.js`) and style sheet (`planner.css`).
#[utoipa::path(get, path = "/assets/{file}", tag = "page",
    params(("file" = String, Path, description = "`planner.js` or `planner.css`", example = "planner.js")),
    responses(
        (status = 200, description = "The asset", content(
            (String = "text/javascript", example = json!("\"use strict\"; …")),
            (String = "text/css", example = json!(":root { … }"))
        )),
        (status = 404, description = "No such asset", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn asset(Path(file): Path<String>) -> Result<Response, ApiError> {
    let (body, media) = match file.as_str() {
        "planner.js" => (PLANNER_JS, "text/javascript; charset=utf-8"),
        "planner.css" => (PLANNER_CSS, "text/css; charset=utf-8"),
        _ => return Err(ApiError::NotFound(format!("no asset named `{file}`"))),
    };
    Ok((
        [
            (header::CONTENT_TYPE, media),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response())
}
