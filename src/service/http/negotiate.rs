//! Content negotiation: which form of a plan an answer takes, from the query's `format`
//! and the `Accept` header.

use axum::http::{header, HeaderMap};
use serde::Deserialize;
use utoipa::ToSchema;

use crate::api::ground::{End, Firmware};
use crate::service::error::ApiError;

/// Media type of GeoJSON (RFC 7946).
pub const GEO_JSON: &str = "application/geo+json";
/// Media type of a QGroundControl `.plan` file (JSON; QGroundControl registers none, so
/// a vendor type of this service's own, RFC 6838 §3.2).
pub const QGC_PLAN: &str = "application/vnd.qgroundcontrol.plan+json";

/// The form of a plan's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnswerForm {
    /// The plan as JSON (`PlanResponse`).
    Json,
    /// A GeoJSON FeatureCollection; needs the request's `origin`.
    GeoJson,
    /// An SVG picture.
    Svg,
    /// A PNG picture.
    Png,
    /// A QGroundControl `.plan` file of one UAV; needs an origin.
    Qgc,
    /// A MAVLink `QGC WPL 110` waypoint file of one UAV; needs an origin.
    Wpl,
}

impl AnswerForm {
    /// Whether the request must give a geographic origin for this form.
    pub fn needs_origin(self) -> bool {
        matches!(
            self,
            AnswerForm::GeoJson | AnswerForm::Qgc | AnswerForm::Wpl
        )
    }

    /// The media type of the answer.
    pub fn media_type(self) -> &'static str {
        match self {
            AnswerForm::Json => "application/json",
            AnswerForm::GeoJson => GEO_JSON,
            AnswerForm::Svg => "image/svg+xml",
            AnswerForm::Png => "image/png",
            // QGroundControl's plan files are JSON, but not the plan's JSON: their own
            // (vendor) media type, so that one media type means one schema.
            AnswerForm::Qgc => QGC_PLAN,
            AnswerForm::Wpl => "text/plain; charset=utf-8",
        }
    }
}

/// Output format of `POST /plan`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum PlanFormat {
    /// The plan as JSON ([`crate::api::PlanResponse`]).
    #[default]
    Json,
    /// The plan as a GeoJSON FeatureCollection (RFC 7946); needs `origin`.
    #[serde(rename = "geojson")]
    GeoJson,
    /// One UAV's QGroundControl `.plan` file; needs `origin` (or units in degrees).
    Qgc,
    /// One UAV's MAVLink waypoint file (`QGC WPL 110`, `.waypoints`); needs `origin`
    /// (or units in degrees).
    Wpl,
}

impl From<PlanFormat> for AnswerForm {
    /// The one spelling of each choice: a `format` names the form it asks for.
    fn from(f: PlanFormat) -> AnswerForm {
        match f {
            PlanFormat::Json => AnswerForm::Json,
            PlanFormat::GeoJson => AnswerForm::GeoJson,
            PlanFormat::Qgc => AnswerForm::Qgc,
            PlanFormat::Wpl => AnswerForm::Wpl,
        }
    }
}

/// Query parameters of `POST /plan`.
#[derive(Debug, Clone, Default, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PlanQuery {
    /// `json` (default), `geojson` (a FeatureCollection), `qgc` (a QGroundControl
    /// `.plan` of one UAV) or `wpl` (a `QGC WPL 110` waypoint file of one UAV). All but
    /// `json` need the request's `origin`, or units given in degrees.
    /// `Accept: application/geo+json` asks for GeoJSON too.
    pub format: Option<PlanFormat>,
    /// For `qgc` and `wpl`: the UAV, by index (`0`) or role (`fighter`); default 0.
    /// Refused (400) with the other formats. No example value: a client filling the
    /// form from examples would send it with the default format and be refused.
    #[param(pattern = "^([0-9]+|fighter|jammer|decoy)$")]
    pub uav: Option<String>,
    /// For `qgc`: the autopilot firmware, `px4` (default) or `ardupilot`.
    pub firmware: Option<Firmware>,
    /// For `qgc` and `wpl`: how the UAV's mission ends after its last waypoint: `rtl`
    /// (return to launch; the default for fighters and jammers), `loiter` (circle the
    /// last point; the default for a decoy, at its expected loss point) or `none`.
    /// No effect on the other formats (nor have the three below).
    pub end: Option<End>,
    /// For `qgc` and `wpl`: give the file of a plan that does not succeed (failure or
    /// truncated; its file name then ends with the outcome) instead of a 409.
    pub allow_unsuccessful: Option<bool>,
    /// For `qgc` and `wpl`: the acceptance radius of every waypoint, m (default 100,
    /// 10 to 5000). No leg of the file is shorter: closer turn points are merged, the
    /// plan's timing kept by the legs' speeds and holds.
    #[param(minimum = 10.0, maximum = 5000.0)]
    pub acceptance_radius_m: Option<f64>,
    /// For `qgc` and `wpl`: start the mission with a takeoff at home to this altitude,
    /// m above home (10 to 20000); without it the file starts in the air, where the
    /// plan starts.
    #[param(minimum = 10.0, maximum = 20000.0)]
    pub takeoff_alt_m: Option<f64>,
    /// For `qgc` and `wpl`: home, the launch point, as `lat,lon` degrees (WGS 84):
    /// where a return to launch goes and a takeoff starts. Default: where the plan
    /// starts, which on a re-plan from a state is the UAV's position then.
    #[param(
        pattern = r"^-?(90(\.0+)?|[1-8]?[0-9](\.[0-9]+)?),-?(180(\.0+)?|(1[0-7][0-9]|[1-9]?[0-9])(\.[0-9]+)?)$"
    )]
    pub home: Option<String>,
}

/// The form of a `POST /plan` answer: the query's `format` if given, else the one of
/// JSON and GeoJSON the `Accept` header prefers (JSON on a tie or with no header); 406
/// if it allows neither.
pub fn plan_form(query: &PlanQuery, headers: &HeaderMap) -> Result<AnswerForm, ApiError> {
    match query.format {
        Some(f) => Ok(f.into()),
        None => choose(headers, &[AnswerForm::Json, AnswerForm::GeoJson]).ok_or(
            ApiError::NotAcceptable("application/json, application/geo+json"),
        ),
    }
}

/// The form of a `POST /plan/render` answer: the one of SVG and PNG the `Accept` header
/// prefers (SVG on a tie or with no header); 406 if it allows neither.
pub fn picture_form(headers: &HeaderMap) -> Result<AnswerForm, ApiError> {
    choose(headers, &[AnswerForm::Svg, AnswerForm::Png])
        .ok_or(ApiError::NotAcceptable("image/svg+xml, image/png"))
}

/// Proactive negotiation (RFC 9110 §12.5.1): the offer with the highest quality
/// (`q`, default 1) under the most specific media range that matches it (`type/sub`
/// over `type/*` over `*/*`); ties go to the earlier offer; `q=0` refuses. No `Accept`
/// header accepts anything (the first offer). `None`: nothing offered is acceptable.
fn choose(headers: &HeaderMap, offers: &[AnswerForm]) -> Option<AnswerForm> {
    let ranges = media_ranges(headers);
    if ranges.is_empty() {
        return offers.first().copied();
    }
    let mut best: Option<(AnswerForm, f32)> = None;
    for &offer in offers {
        let q = quality(&ranges, offer.media_type());
        if q > 0.0 && best.is_none_or(|(_, bq)| q > bq) {
            best = Some((offer, q));
        }
    }
    best.map(|(offer, _)| offer)
}

/// One media range of an `Accept` header.
#[derive(Debug, PartialEq)]
struct MediaRange {
    kind: String,
    subtype: String,
    q: f32,
}

/// Every media range of the `Accept` headers, lower-cased, with its quality (an
/// unreadable `q` counts as 1, as if absent; it is clamped to [0, 1]).
fn media_ranges(headers: &HeaderMap) -> Vec<MediaRange> {
    headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .filter_map(|item| {
            let mut parts = item.split(';').map(str::trim);
            let media = parts.next()?.to_ascii_lowercase();
            let (kind, subtype) = media.split_once('/')?;
            let q = parts
                .filter_map(|p| p.split_once('='))
                .find(|(k, _)| k.trim().eq_ignore_ascii_case("q"))
                .and_then(|(_, v)| v.trim().parse::<f32>().ok())
                .filter(|q| q.is_finite())
                .map_or(1.0, |q| q.clamp(0.0, 1.0));
            Some(MediaRange {
                kind: kind.trim().to_string(),
                subtype: subtype.trim().to_string(),
                q,
            })
        })
        .collect()
}

/// The quality of `media` (`type/sub`) under the most specific range that matches it; 0
/// if none does.
fn quality(ranges: &[MediaRange], media: &str) -> f32 {
    let (kind, subtype) = media.split_once('/').unwrap_or((media, ""));
    ranges
        .iter()
        .filter_map(|r| {
            let specificity = match (r.kind.as_str(), r.subtype.as_str()) {
                (k, s) if k == kind && s == subtype => 2,
                (k, "*") if k == kind => 1,
                ("*", "*") => 0,
                _ => return None,
            };
            Some((specificity, r.q))
        })
        .max_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)))
        .map_or(0.0, |(_, q)| q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    fn with(accept: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::ACCEPT, HeaderValue::from_str(accept).unwrap());
        h
    }

    #[test]
    fn pictures_follow_the_q_values() {
        use AnswerForm::{Png, Svg};
        for (accept, want) in [
            ("", Some(Svg)),
            ("*/*", Some(Svg)),
            ("image/*", Some(Svg)),
            ("image/png", Some(Png)),
            ("image/png;q=0.5, image/svg+xml;q=0.9", Some(Svg)),
            ("image/svg+xml;q=0.4, image/png", Some(Png)),
            ("image/svg+xml;q=0", None),
            ("*/*;q=0", None),
            ("image/*;q=0, image/png", Some(Png)),
            ("*/*;q=0.1, image/svg+xml;q=0", Some(Png)),
            ("text/html", None),
            ("IMAGE/PNG; Q=1", Some(Png)),
        ] {
            let h = if accept.is_empty() {
                HeaderMap::new()
            } else {
                with(accept)
            };
            assert_eq!(picture_form(&h).ok(), want, "{accept}");
        }
    }

    #[test]
    fn plans_follow_the_q_values_unless_the_query_says() {
        use AnswerForm::{GeoJson, Json};
        let none = PlanQuery::default();
        for (accept, want) in [
            (
                "application/json;q=0.5, application/geo+json",
                Some(GeoJson),
            ),
            ("application/geo+json", Some(GeoJson)),
            ("application/json, application/geo+json", Some(Json)),
            ("application/*", Some(Json)),
            (
                "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8",
                Some(Json),
            ),
            ("application/json;q=0", None),
        ] {
            assert_eq!(plan_form(&none, &with(accept)).ok(), want, "{accept}");
        }
        let geo = PlanQuery {
            format: Some(PlanFormat::GeoJson),
            ..PlanQuery::default()
        };
        assert_eq!(
            plan_form(&geo, &with("application/json;q=0")).ok(),
            Some(GeoJson)
        );
    }
}
