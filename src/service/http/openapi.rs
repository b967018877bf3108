//! The OpenAPI document, generated from the handlers and wire types by utoipa. The
//! committed `openapi/openapi.json` must equal it (a test checks); regenerate with
//! `cargo run -- openapi > openapi/openapi.json`.

use utoipa::openapi::schema::{AllOfBuilder, AnyOfBuilder, ObjectBuilder, OneOfBuilder, Type};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{Ref, RefOr, Schema};
use utoipa::{Modify, OpenApi};

use crate::api::geojson::{Feature, Geometry, PlanGeoJson, Properties};
use crate::api::ground::{End, Firmware};
use crate::api::plan::package_answer::{PackageDto, PackageSamDto, PackageUavDto, StrikeDto};
use crate::api::plan::units::{SamStartSchema, UavStartSchema};
use crate::api::plan::{
    AltitudeDto, CommandDto, DecisionDto, EventDto, GeoOriginDto, MissionStateDto, ModelRef,
    OutcomeDto, PlanRequest, PlanResponse, PositionGeo, PositionKm, RouteDto, SamSpecDto,
    SamStateDto, SituationDto, TrackDto, TrackPoint, UavSpecDto, UavStateDto, UnitPosition,
    Waypoint,
};
use crate::api::scenarios::{
    FlightLimitsInfo, PackageLimitsInfo, SamInfo, ScenarioInfo, ScenarioList, UavInfo,
};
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

/// The two choices of a plan request that its fields alone cannot state: exactly one
/// of `situation` and `state` (a plan from t = 0, or the rest of a mission under way),
/// and at least one of `scenario` and `model`. The check (`api::plan::check`) enforces
/// both; stated here, generated clients and fuzzers send requests it accepts. A field
/// given as `null` counts as absent, as it does in the check: each branch requires its
/// field to be present *and* of its type.
struct PlanRequestChoices;

impl Modify for PlanRequestChoices {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        let Some(RefOr::T(fields)) = components.schemas.remove("PlanRequest") else {
            unreachable!("PlanRequest is a component schema")
        };
        let present = |field: &str, schema: RefOr<Schema>| -> Schema {
            ObjectBuilder::new()
                .required(field)
                .property(field, schema)
                .build()
                .into()
        };
        let text = || -> RefOr<Schema> { ObjectBuilder::new().schema_type(Type::String).into() };
        let start = OneOfBuilder::new()
            .item(present(
                "situation",
                Ref::from_schema_name("SituationDto").into(),
            ))
            .item(present(
                "state",
                Ref::from_schema_name("MissionStateDto").into(),
            ));
        let who = AnyOfBuilder::new()
            .item(present("scenario", text()))
            .item(present("model", text()));
        let description = match &fields {
            Schema::Object(o) => o.description.clone(),
            _ => unreachable!("PlanRequest is an object"),
        };
        let request = AllOfBuilder::new()
            .item(fields)
            .item(start)
            .item(who)
            .description(description);
        components
            .schemas
            .insert("PlanRequest".into(), Schema::from(request).into());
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
        ScenarioInfo, UavInfo, SamInfo, PackageLimitsInfo, UavStartSchema, SamStartSchema, UavSpecDto, SamSpecDto, PackageDto, PackageUavDto, PackageSamDto, StrikeDto, UnitPosition, PositionGeo, AltitudeDto, Firmware, End,
        MissionStateDto, UavStateDto, SamStateDto, FlightLimitsInfo
    )),
    modifiers(&BearerAuth, &PlanRequestChoices),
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
