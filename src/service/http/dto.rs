//! Wire types of the service's own resources (models, health) with their OpenAPI
//! schemas. The plan's vocabulary (requests, answers, GeoJSON, scenarios) is in
//! [`crate::api`], shared with the CLI.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A loaded model as `GET /models` lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "name": "fighter-decoy", "version": "1", "scenario": "fighter-decoy", "default_for_scenario": true,
    "algorithm": "ppo+improve", "sha256": "af659677c5965fad9de3ae15b234d7c1a42ea1563f631a2c22cae5496c8b280f",
    "observation": "ego/1", "obs_dim": 24,
    "action_layout": "v2:fighter.heading_to_sam,fighter.speed,decoy.heading_to_sam,decoy.speed", "act_dim": 4,
    "train_seed": 2, "train_steps": 2000896,
    "eval": {"scenario": "fighter-decoy", "policy": "ppo", "seed": 6822363689211920385_u64,
             "sets": [{"name": "local", "episodes": 1000, "success": 1000, "success_rate": 1.0,
                       "shot_down": 0, "left_map": 0, "truncated": 0, "mean_steps_to_success": 62.8}]}
}))]
pub struct ModelInfoDto {
    /// Model name.
    pub name: String,
    /// Version.
    pub version: String,
    /// Scenario it plays.
    pub scenario: String,
    /// Whether it is the scenario's default model.
    pub default_for_scenario: bool,
    /// Algorithm.
    pub algorithm: String,
    /// SHA-256 of the file.
    pub sha256: String,
    /// Observation layout and version, e.g. `ego/1`.
    pub observation: String,
    /// Observation length.
    pub obs_dim: usize,
    /// Action layout.
    pub action_layout: String,
    /// Action length.
    pub act_dim: usize,
    /// Training seed.
    pub train_seed: u64,
    /// Training environment steps.
    pub train_steps: u64,
    /// Held-out evaluation results recorded at export (null when the export recorded
    /// none).
    #[schema(value_type = Option<Object>)]
    pub eval: Option<serde_json::Value>,
}

/// `GET /models`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"models": [{"name": "fighter-jammer", "version": "1", "scenario": "fighter-jammer",
    "default_for_scenario": true, "algorithm": "ppo+improve", "sha256": "973ad3307ba0cbeb564e4d39f80a2ec9ee093ab54d4f15bc82cc65fde88e76d7",
    "observation": "ego/1", "obs_dim": 24, "action_layout": "v2:fighter.heading_to_sam,fighter.speed,jammer.heading_to_sam,jammer.speed",
    "act_dim": 4, "train_seed": 3, "train_steps": 2000896, "eval": null}]}))]
pub struct ModelList {
    /// The loaded models.
    pub models: Vec<ModelInfoDto>,
}

/// `GET /healthz` and `GET /readyz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"status": "ready", "models": 2}))]
pub struct Health {
    /// `ok`, `ready`, `draining` or `not_ready`.
    #[schema(example = "ready")]
    pub status: String,
    /// Models loaded.
    pub models: usize,
}
