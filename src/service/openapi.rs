//! The OpenAPI document, generated from the handlers and wire types by utoipa. The
//! committed `openapi/openapi.json` must equal it (a test checks); regenerate with
//! `cargo run -- openapi > openapi/openapi.json`.

use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};

use super::dto::{
    CommandDto, DecisionDto, EventDto, GeoOriginDto, Health, ModelInfoDto, ModelList, ModelRef,
    OutcomeDto, PlanFormat, PlanGeoJson, PlanRequest, PlanResponse, PositionKm, RouteDto, SamInfo,
    ScenarioInfo, ScenarioList, SituationDto, TrackDto, TrackPoint, UavInfo, Waypoint,
};
use super::error::{FieldError, Problem};

struct BearerAuth;

impl Modify for BearerAuth {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
        );
    }
}

/// The API description.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "sead-planner",
        description = "UAV SEAD mission planning: post an initial situation, get the decision sequence a trained PPO policy flies in the simulator. Pictures of plans (SVG/PNG) from /plan/render, GeoJSON from /plan?format=geojson, a planning page at /. Bearer authentication of /plan, /plan/render, /scenarios and /models is optional (off unless the server is given tokens).",
        license(name = "MIT OR Apache-2.0")
    ),
    paths(
        super::routes::post_plan,
        super::routes::post_plan_render,
        super::routes::list_scenarios,
        super::routes::list_models,
        super::routes::get_model,
        super::routes::healthz,
        super::routes::readyz,
        super::routes::metrics_text,
        super::page::index,
        super::page::asset
    ),
    components(schemas(
        PlanRequest, SituationDto, PositionKm, PlanResponse, ModelRef, OutcomeDto, DecisionDto, CommandDto, TrackDto,
        TrackPoint, RouteDto, Waypoint, EventDto, ModelList, ModelInfoDto, Health, Problem, FieldError,
        GeoOriginDto, PlanFormat, PlanGeoJson, ScenarioList, ScenarioInfo, UavInfo, SamInfo
    )),
    modifiers(&BearerAuth),
    tags(
        (name = "planning", description = "Mission planning"),
        (name = "models", description = "Loaded policies"),
        (name = "health", description = "Probes and metrics"),
        (name = "page", description = "The planning page for browsers")
    )
)]
pub struct ApiDoc;

/// The document as pretty JSON with a trailing newline (the committed file's form).
pub fn openapi_json() -> String {
    let mut s = ApiDoc::openapi()
        .to_pretty_json()
        .expect("the document serialises");
    s.push('\n');
    s
}
