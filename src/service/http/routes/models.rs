//! `GET /models` and `GET /models/{name}`: the loaded policies, their contract and
//! held-out evaluation.

use axum::extract::State;
use axum::Json;

use crate::policy::OnnxPolicy;
use crate::service::app::app_state::AppState;
use crate::service::error::{ApiError, Problem};
use crate::service::http::dto::{ModelInfoDto, ModelList};
use crate::service::http::extract::AppPath;

fn model_info(state: &AppState, p: &OnnxPolicy) -> ModelInfoDto {
    let m = p.meta();
    ModelInfoDto {
        name: m.model_name.clone(),
        version: m.model_version.clone(),
        scenario: m.scenario.clone(),
        default_for_scenario: state.registry.defaults.get(&m.scenario) == Some(&m.model_name),
        algorithm: m.algorithm.clone(),
        sha256: p.sha256().to_string(),
        observation: format!("{}/{}", m.obs_layout.name(), m.obs_layout.version()),
        obs_dim: m.obs_dim,
        action_layout: m.action_layout.clone(),
        act_dim: m.act_dim,
        train_seed: m.train_seed,
        train_steps: m.train_steps,
        eval: m.eval.clone(),
    }
}

/// List the loaded models with their contract and evaluation.
#[utoipa::path(get, path = "/models", tag = "models",
    responses(
        (status = 200, description = "Loaded models", body = ModelList),
        (status = 401, description = "Missing or wrong bearer token", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn list_models(State(state): State<AppState>) -> Json<ModelList> {
    Json(ModelList {
        models: state
            .registry
            .models
            .values()
            .map(|p| model_info(&state, p))
            .collect(),
    })
}

/// One loaded model.
#[utoipa::path(get, path = "/models/{name}", tag = "models",
    params(("name" = String, Path, description = "Model name")),
    responses(
        (status = 200, description = "The model", body = ModelInfoDto),
        (status = 400, description = "The name does not decode (not UTF-8)", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or wrong bearer token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such model", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn get_model(
    State(state): State<AppState>,
    AppPath(name): AppPath<String>,
) -> Result<Json<ModelInfoDto>, ApiError> {
    state
        .registry
        .models
        .get(&name)
        .map(|p| Json(model_info(&state, p)))
        .ok_or_else(|| ApiError::NotFound(format!("no model named `{name}`")))
}
