//! `GET /scenarios`: what a front end needs to set up a situation.

use axum::extract::State;
use axum::Json;

use crate::api::scenarios::{ScenarioInfo, ScenarioList};
use crate::service::app::app_state::AppState;
use crate::service::error::Problem;

/// The scenarios served, with their units, ranges and nominal starts (what a front end
/// needs to set up a situation).
#[utoipa::path(get, path = "/scenarios", tag = "planning",
    responses(
        (status = 200, description = "Scenarios served", body = ScenarioList),
        (status = 401, description = "Missing or wrong bearer token", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn list_scenarios(State(state): State<AppState>) -> Json<ScenarioList> {
    Json(ScenarioList {
        scenarios: state
            .registry
            .defaults
            .values()
            .filter_map(|m| state.registry.models.get(m))
            .map(|p| ScenarioInfo::new(p.scenario(), &p.meta().model_name, &state.limits.package))
            .collect(),
    })
}
