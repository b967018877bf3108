//! The OpenAPI document, generated from the handlers and wire types by utoipa. The
//! committed `openapi/openapi.json` must equal it (a test checks); regenerate with
//! `cargo run -- openapi > openapi/openapi.json`.

use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};

use crate::api::geojson::{Feature, Geometry, PlanGeoJson, Properties};
use crate::api::ground::Firmware;
use crate::api::plan::{
    AltitudeDto, CommandDto, DecisionDto, EventDto, GeoOriginDto, MissionStateDto, ModelRef,
    OutcomeDto, PlanRequest, PlanResponse, PositionGeo, PositionKm, RouteDto, SamStateDto,
    SituationDto, TrackDto, TrackPoint, UavStateDto, UnitPosition, Waypoint,
};
use crate::api::scenario::{FlightLimitsInfo, SamInfo, ScenarioInfo, ScenarioList, UavInfo};
use crate::fields::FieldError;
use crate::service::error::Problem;
use crate::service::http::dto::{Health, ModelInfoDto, ModelList};
use crate::service::http::negotiate::PlanFormat;
use crate::service::http::routes;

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
        description = "UAV SEAD mission planning: post an initial situation (or the state of a mission under way, to re-plan the rest of it), get the decision sequence a trained policy flies in the simulator. Pictures of plans (SVG/PNG) from /plan/render, GeoJSON from /plan?format=geojson, a planning page at /. Bearer authentication of /plan, /plan/render, /scenarios and /models is optional (off unless the server is given tokens).",
        license(name = "MIT OR Apache-2.0")
    ),
    paths(
        routes::plan::post_plan,
        routes::plan::post_plan_render,
        routes::scenarios::list_scenarios,
        routes::models::list_models,
        routes::models::get_model,
        routes::health::healthz,
        routes::health::readyz,
        routes::health::metrics_text,
        routes::page::index,
        routes::page::asset
    ),
    components(schemas(
        PlanRequest, SituationDto, PositionKm, PlanResponse, ModelRef, OutcomeDto, DecisionDto, CommandDto, TrackDto,
        TrackPoint, RouteDto, Waypoint, EventDto, ModelList, ModelInfoDto, Health, Problem, FieldError,
        GeoOriginDto, PlanFormat, PlanGeoJson, Feature, Geometry, Properties, ScenarioList,
        ScenarioInfo, UavInfo, SamInfo, UnitPosition, PositionGeo, AltitudeDto, Firmware,
        MissionStateDto, UavStateDto, SamStateDto, FlightLimitsInfo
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
