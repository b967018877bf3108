//! A planning job: the request's model resolved (404 for an unknown model or scenario)
//! and the request checked against it by the one entrance,
//! [`PlanRequest::check`](crate::api::plan::PlanRequest::check), under the server's
//! limits.

use std::sync::Arc;

use crate::api::plan::{CheckedPlan, Limits, ModelFacts, PlanRequest};
use crate::fields::FieldErrors;
use crate::policy::OnnxPolicy;
use crate::service::app::registry::Registry;
use crate::service::error::ApiError;

/// A checked planning request with the model that plans it.
pub struct PlanJob {
    /// The model that plans.
    pub policy: Arc<OnnxPolicy>,
    /// The checked request.
    pub plan: CheckedPlan,
}

impl PlanJob {
    /// Resolves the model of `req` in `registry` and checks every field of it under
    /// `limits`; `needs_origin` when the answer asked for is geographic. 404 for an
    /// unknown model or scenario, else 422 naming every bad field at once.
    pub fn new(
        registry: &Registry,
        limits: &Limits,
        req: &PlanRequest,
        needs_origin: bool,
    ) -> Result<PlanJob, ApiError> {
        let field = |name: &str, message: String| {
            let mut e = FieldErrors::new();
            e.push(name, message);
            ApiError::from(e)
        };
        let Some(policy) = registry.resolve(req.model.as_deref(), req.scenario.as_deref())? else {
            return Err(field("scenario", "give `scenario` or `model`".into()));
        };
        if let Some(s) = &req.scenario {
            policy
                .meta()
                .expect_scenario(s)
                .map_err(|m| field("model", m))?;
        }
        let meta = policy.meta();
        let model = ModelFacts {
            name: &meta.model_name,
            scenario: policy.scenario(),
            sha256: policy.sha256(),
            log_std: meta.log_std.as_deref(),
        };
        let plan = req.check(&model, limits, needs_origin)?;
        tracing::Span::current().record("plan_id", plan.plan_id.as_str());
        Ok(PlanJob { policy, plan })
    }
}
