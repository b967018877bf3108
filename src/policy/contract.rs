//! The policy contract: what an exported ONNX policy must look like for the planner to
//! serve it, and the metadata it carries in `metadata_props`.
//!
//! Graph: input `obs` float32 `[N, obs_dim]` (dynamic `N`); outputs `action` float32
//! `[N, act_dim]` (the deterministic action in [-1, 1], heading then speed per UAV in
//! scenario order) and `value` float32 `[N, 1]`. Observation normalisation is inside
//! the graph, so the planner feeds raw observations. Under a layout with one row per UAV
//! (`unit`), a row is one UAV's observation and its action that UAV's heading and speed:
//! `N` is environments × UAVs, and one model flies a package of any size.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::sim::{ActionFrame, ObsLayout, Scenario};

/// Version of this contract, stored under [`keys::CONTRACT`].
pub const CONTRACT_VERSION: &str = "sead-policy/1";
/// Name of the graph input.
pub const INPUT_OBS: &str = "obs";
/// Name of the action output.
pub const OUTPUT_ACTION: &str = "action";
/// Name of the value output.
pub const OUTPUT_VALUE: &str = "value";

/// Metadata keys.
pub mod keys {
    /// Contract version.
    pub const CONTRACT: &str = "sead.contract";
    /// Model name (how clients select it).
    pub const MODEL_NAME: &str = "sead.model_name";
    /// Model version string.
    pub const MODEL_VERSION: &str = "sead.model_version";
    /// Scenario name the policy was trained on.
    pub const SCENARIO: &str = "sead.scenario";
    /// Observation layout name.
    pub const OBS_LAYOUT: &str = "sead.obs_layout";
    /// Observation layout version.
    pub const OBS_LAYOUT_VERSION: &str = "sead.obs_layout_version";
    /// Observation length.
    pub const OBS_DIM: &str = "sead.obs_dim";
    /// Action layout description (see [`super::action_layout`]).
    pub const ACTION_LAYOUT: &str = "sead.action_layout";
    /// Action length.
    pub const ACT_DIM: &str = "sead.act_dim";
    /// Training algorithm.
    pub const ALGORITHM: &str = "sead.algorithm";
    /// Training seed.
    pub const TRAIN_SEED: &str = "sead.train_seed";
    /// Environment steps of training.
    pub const TRAIN_STEPS: &str = "sead.train_steps";
    /// Evaluation results (JSON).
    pub const EVAL: &str = "sead.eval";
    /// Training configuration (JSON).
    pub const CONFIG: &str = "sead.config";
    /// The Gaussian policy's log standard deviations (JSON array), for sampled plans.
    pub const LOG_STD: &str = "sead.log_std";
}

/// The action layout string of a scenario: its action frame's version tag, then the
/// outputs, e.g. `v1:fighter.heading,fighter.speed,jammer.heading,jammer.speed` (the
/// absolute frame) or `v2:fighter.heading_to_sam,fighter.speed,…` (headings relative to
/// the bearing to the nearest live SAM; see [`crate::sim::action`]).
pub fn action_layout(scenario: &Scenario) -> String {
    let frame = scenario.action_frame;
    if scenario.policy_rows() > 1 {
        // One row per UAV, whatever its role: the same two values for every row.
        return format!(
            "{}:uav.{},uav.{}",
            frame.layout_version(),
            frame.heading_name(),
            frame.speed_name()
        );
    }
    let parts: Vec<String> = scenario
        .uavs
        .iter()
        .flat_map(|u| {
            [
                format!("{}.{}", u.role.as_str(), frame.heading_name()),
                format!("{}.{}", u.role.as_str(), frame.speed_name()),
            ]
        })
        .collect();
    format!("{}:{}", frame.layout_version(), parts.join(","))
}

/// Why a model does not meet the contract. Every variant names the mismatch.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ContractError {
    /// A required metadata key is absent.
    #[error("metadata key `{0}` is missing")]
    MissingKey(&'static str),
    /// A metadata value does not parse.
    #[error("metadata key `{key}` has value `{value}`: {why}")]
    BadValue {
        /// The key.
        key: &'static str,
        /// The value found.
        value: String,
        /// Why it is rejected.
        why: String,
    },
    /// The contract version is not one this build serves.
    #[error("contract `{0}` is not supported (this build serves `{CONTRACT_VERSION}`)")]
    UnknownContract(String),
    /// The observation layout (or its version) is unknown.
    #[error(
        "observation layout `{name}` version {version} is unknown (known: paper v1, markov v1, ego v1, ego_flight v1, unit v1, unit_target v1)"
    )]
    UnknownLayout {
        /// Layout name.
        name: String,
        /// Layout version.
        version: u32,
    },
    /// The scenario is not a built-in one.
    #[error("scenario `{0}` is unknown (known: {known})", known = crate::sim::scenario::SCENARIO_NAMES.join(", "))]
    UnknownScenario(String),
    /// A dimension disagrees with what the layout and scenario imply.
    #[error("{what} is {found}, but layout `{layout}` on scenario `{scenario}` needs {expected}")]
    DimMismatch {
        /// Which dimension.
        what: &'static str,
        /// Declared or found.
        found: usize,
        /// Implied by layout and scenario.
        expected: usize,
        /// Layout name.
        layout: String,
        /// Scenario name.
        scenario: String,
    },
    /// The action layout's version tag is not one this build knows.
    #[error(
        "action layout `{0}` has an unknown version (known: v1, headings in the map's frame; \
         v2, headings relative to the bearing to the nearest live SAM; v3, turns and speed \
         changes within fixed-wing flight limits)"
    )]
    UnknownActionLayout(String),
    /// The action layout differs from the scenario's.
    #[error("action layout `{found}` does not match scenario `{scenario}` (`{expected}`)")]
    ActionLayout {
        /// Declared.
        found: String,
        /// Expected.
        expected: String,
        /// Scenario name.
        scenario: String,
    },
    /// The graph's inputs or outputs are not the contract's.
    #[error("graph: {0}")]
    Graph(String),
}

/// The metadata every exported policy carries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyMeta {
    /// Model name.
    pub model_name: String,
    /// Model version.
    pub model_version: String,
    /// Scenario the policy was trained on.
    pub scenario: String,
    /// Observation layout.
    pub obs_layout: ObsLayout,
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub act_dim: usize,
    /// Action layout string.
    pub action_layout: String,
    /// `ppo`, `a2c`, `trpo` or `fixture`.
    pub algorithm: String,
    /// Training seed.
    pub train_seed: u64,
    /// Environment steps of training.
    pub train_steps: u64,
    /// Held-out evaluation results, if any.
    pub eval: Option<serde_json::Value>,
    /// Training configuration, if any.
    pub config: Option<serde_json::Value>,
    /// Log standard deviations of the trained Gaussian policy, if recorded.
    pub log_std: Option<Vec<f32>>,
}

impl PolicyMeta {
    /// Metadata for a policy of `scenario` (dimensions and layouts filled in).
    pub fn for_scenario(scenario: &Scenario, model_name: &str, algorithm: &str) -> PolicyMeta {
        PolicyMeta {
            model_name: model_name.to_string(),
            model_version: "1".to_string(),
            scenario: scenario.name.clone(),
            obs_layout: scenario.observation,
            obs_dim: scenario.policy_obs_dim(),
            act_dim: scenario.policy_act_dim(),
            action_layout: action_layout(scenario),
            algorithm: algorithm.to_string(),
            train_seed: 0,
            train_steps: 0,
            eval: None,
            config: None,
            log_std: None,
        }
    }

    /// The `metadata_props` entries.
    pub fn to_props(&self) -> Vec<(String, String)> {
        let mut p = vec![
            (keys::CONTRACT, CONTRACT_VERSION.to_string()),
            (keys::MODEL_NAME, self.model_name.clone()),
            (keys::MODEL_VERSION, self.model_version.clone()),
            (keys::SCENARIO, self.scenario.clone()),
            (keys::OBS_LAYOUT, self.obs_layout.name().to_string()),
            (
                keys::OBS_LAYOUT_VERSION,
                self.obs_layout.version().to_string(),
            ),
            (keys::OBS_DIM, self.obs_dim.to_string()),
            (keys::ACTION_LAYOUT, self.action_layout.clone()),
            (keys::ACT_DIM, self.act_dim.to_string()),
            (keys::ALGORITHM, self.algorithm.clone()),
            (keys::TRAIN_SEED, self.train_seed.to_string()),
            (keys::TRAIN_STEPS, self.train_steps.to_string()),
        ];
        if let Some(e) = &self.eval {
            p.push((keys::EVAL, e.to_string()));
        }
        if let Some(c) = &self.config {
            p.push((keys::CONFIG, c.to_string()));
        }
        if let Some(l) = &self.log_std {
            p.push((keys::LOG_STD, serde_json::to_string(l).unwrap_or_default()));
        }
        p.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
    }

    /// Parses and checks metadata: known contract, layout, scenario; dimensions and
    /// action layout consistent with them.
    pub fn from_props(props: &BTreeMap<String, String>) -> Result<PolicyMeta, ContractError> {
        let get = |k: &'static str| props.get(k).cloned().ok_or(ContractError::MissingKey(k));
        let num = |k: &'static str| -> Result<u64, ContractError> {
            let v = get(k)?;
            v.parse()
                .map_err(|e: std::num::ParseIntError| ContractError::BadValue {
                    key: k,
                    value: v.clone(),
                    why: e.to_string(),
                })
        };
        let json = |k: &'static str| -> Result<Option<serde_json::Value>, ContractError> {
            match props.get(k) {
                None => Ok(None),
                Some(v) => serde_json::from_str(v)
                    .map(Some)
                    .map_err(|e| ContractError::BadValue {
                        key: k,
                        value: v.clone(),
                        why: e.to_string(),
                    }),
            }
        };
        let contract = get(keys::CONTRACT)?;
        if contract != CONTRACT_VERSION {
            return Err(ContractError::UnknownContract(contract));
        }
        let layout_name = get(keys::OBS_LAYOUT)?;
        let layout_version = num(keys::OBS_LAYOUT_VERSION)? as u32;
        let obs_layout =
            ObsLayout::parse(&layout_name, layout_version).ok_or(ContractError::UnknownLayout {
                name: layout_name.clone(),
                version: layout_version,
            })?;
        let meta = PolicyMeta {
            model_name: get(keys::MODEL_NAME)?,
            model_version: get(keys::MODEL_VERSION)?,
            scenario: get(keys::SCENARIO)?,
            obs_layout,
            obs_dim: num(keys::OBS_DIM)? as usize,
            act_dim: num(keys::ACT_DIM)? as usize,
            action_layout: get(keys::ACTION_LAYOUT)?,
            algorithm: get(keys::ALGORITHM)?,
            train_seed: num(keys::TRAIN_SEED)?,
            train_steps: num(keys::TRAIN_STEPS)?,
            eval: json(keys::EVAL)?,
            config: json(keys::CONFIG)?,
            log_std: match json(keys::LOG_STD)? {
                None => None,
                Some(v) => Some(serde_json::from_value::<Vec<f32>>(v.clone()).map_err(|e| {
                    ContractError::BadValue {
                        key: keys::LOG_STD,
                        value: v.to_string(),
                        why: e.to_string(),
                    }
                })?),
            },
        };
        if let Some(l) = &meta.log_std {
            if l.len() != meta.act_dim {
                return Err(ContractError::BadValue {
                    key: keys::LOG_STD,
                    value: format!("{l:?}"),
                    why: format!("needs {} values, one per action", meta.act_dim),
                });
            }
        }
        meta.scenario()?;
        Ok(meta)
    }

    /// Checks that the model plays `scenario`; the error says what it plays instead
    /// (the one wording of this check, for the API and the CLI alike).
    pub fn expect_scenario(&self, scenario: &str) -> Result<(), String> {
        if self.scenario == scenario {
            Ok(())
        } else {
            Err(format!(
                "model `{}` plays `{}`, not `{scenario}`",
                self.model_name, self.scenario
            ))
        }
    }

    /// The built-in scenario this policy plays, with the policy's observation layout;
    /// checks that the declared dimensions and action layout fit it.
    pub fn scenario(&self) -> Result<Scenario, ContractError> {
        let mut sc = Scenario::by_name(&self.scenario)
            .ok_or_else(|| ContractError::UnknownScenario(self.scenario.clone()))?;
        sc.observation = self.obs_layout;
        sc.action_frame = ActionFrame::of_layout(&self.action_layout)
            .ok_or_else(|| ContractError::UnknownActionLayout(self.action_layout.clone()))?;
        let mismatch = |what, found, expected| ContractError::DimMismatch {
            what,
            found,
            expected,
            layout: self.obs_layout.name().to_string(),
            scenario: self.scenario.clone(),
        };
        if self.obs_dim != sc.policy_obs_dim() {
            return Err(mismatch("sead.obs_dim", self.obs_dim, sc.policy_obs_dim()));
        }
        if self.act_dim != sc.policy_act_dim() {
            return Err(mismatch("sead.act_dim", self.act_dim, sc.policy_act_dim()));
        }
        let expected = action_layout(&sc);
        if self.action_layout != expected {
            return Err(ContractError::ActionLayout {
                found: self.action_layout.clone(),
                expected,
                scenario: self.scenario.clone(),
            });
        }
        Ok(sc)
    }
}
