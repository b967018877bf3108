//! The loaded models, by name, and the default model of each scenario.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::policy::OnnxPolicy;
use crate::service::error::ApiError;

/// The loaded models, by name, and the default model of each scenario.
#[derive(Debug, Default)]
pub struct Registry {
    /// Models by name.
    pub models: BTreeMap<String, Arc<OnnxPolicy>>,
    /// Scenario name → default model name (the model named like the scenario, else the
    /// first by name).
    pub defaults: BTreeMap<String, String>,
}

impl Registry {
    /// Adds a model; a second model with the same name is an error.
    pub fn insert(&mut self, policy: OnnxPolicy) -> Result<(), String> {
        let name = policy.meta().model_name.clone();
        let scenario = policy.meta().scenario.clone();
        if self.models.contains_key(&name) {
            return Err(format!(
                "two models are named `{name}` ({})",
                policy.origin()
            ));
        }
        self.models.insert(name.clone(), Arc::new(policy));
        let current = self.defaults.get(&scenario).cloned();
        let better = match current {
            None => true,
            Some(c) => c != scenario && (name == scenario || name < c),
        };
        if better {
            self.defaults.insert(scenario, name);
        }
        Ok(())
    }
}

impl Registry {
    /// The model a request names, or the default model of the scenario it names; 404
    /// when there is none, listing what is served.
    pub fn resolve(
        &self,
        model: Option<&str>,
        scenario: Option<&str>,
    ) -> Result<Option<Arc<OnnxPolicy>>, ApiError> {
        let name = match (model, scenario) {
            (Some(m), _) => m.to_string(),
            (None, Some(s)) => self.defaults.get(s).cloned().ok_or_else(|| {
                let known: Vec<&String> = self.defaults.keys().collect();
                ApiError::NotFound(format!(
                    "no model for scenario `{s}` (scenarios served: {known:?})"
                ))
            })?,
            (None, None) => return Ok(None),
        };
        self.models.get(&name).cloned().map(Some).ok_or_else(|| {
            let known: Vec<&String> = self.models.keys().collect();
            ApiError::NotFound(format!("no model named `{name}` (loaded: {known:?})"))
        })
    }
}
