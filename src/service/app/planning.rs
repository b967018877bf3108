//! The application layer between the handlers and the planner. A planning job is
//! admitted (503 beyond `max_in_flight`; then in arrival order by the work it may do,
//! waiting while the work admitted is at its bound), handed to the engine ([`crate::service::compute::batch_engine`]),
//! which steps it with every other job in flight, and its plan counted in the metrics;
//! other CPU work (pictures) runs on tokio's blocking pool under the admission and
//! worker limits. CPU work never runs on the async threads.

use std::time::{Duration, Instant};

use tokio::sync::OwnedSemaphorePermit;

use crate::planner::robust::Robustness;
use crate::planner::search::{JobExtras, SearchJob, Searched};
use crate::planner::Cancel;
use crate::service::app::app_state::AppState;
use crate::service::app::plan_job::PlanJob;
use crate::service::error::ApiError;
use crate::service::metrics::RateLimited;

/// A finished plan with the job that produced it.
pub struct Planned {
    /// The job.
    pub job: PlanJob,
    /// Its plan and what the search did.
    pub searched: Searched,
    /// Its estimated success under the job's uncertainty, if asked.
    pub robustness: Option<Robustness>,
}

/// The permits a CPU task of a request holds while it runs on the blocking pool.
pub struct CpuPermits {
    _admitted: OwnedSemaphorePermit,
    _worker: OwnedSemaphorePermit,
}

/// Takes the permits of a CPU task: admission (refused at once with 503 beyond
/// `max_in_flight`), then a worker (waited for; `workers` of them bound the CPU in use).
pub async fn cpu_permits(state: &AppState) -> Result<CpuPermits, ApiError> {
    let admitted = admit(state)?;
    let worker = state
        .workers
        .clone()
        .acquire_owned()
        .await
        .map_err(|e| ApiError::Internal(e.to_string()))?;
    Ok(CpuPermits {
        _admitted: admitted,
        _worker: worker,
    })
}

/// Runs `work` on the blocking pool under the CPU permits. The permits move into the
/// task: if the request times out and this future is dropped, the task still runs to
/// its end and its worker stays taken until then, so timeouts cannot over-subscribe the
/// CPU.
pub async fn on_cpu<T, F>(state: &AppState, work: F) -> Result<T, ApiError>
where
    F: FnOnce() -> T + Send + 'static,
    T: Send + 'static,
{
    run_with(cpu_permits(state).await?, work).await
}

async fn run_with<T, F>(permits: CpuPermits, work: F) -> Result<T, ApiError>
where
    F: FnOnce() -> T + Send + 'static,
    T: Send + 'static,
{
    tokio::task::spawn_blocking(move || {
        let _permits = permits;
        work()
    })
    .await
    .map_err(|e| ApiError::Internal(format!("CPU task failed: {e}")))
}

/// Admission: a permit per request in flight, refused at once (503) beyond
/// `max_in_flight` rather than queued without bound.
fn admit(state: &AppState) -> Result<OwnedSemaphorePermit, ApiError> {
    state.admission.clone().try_acquire_owned().map_err(|_| {
        shed();
        ApiError::Overloaded(state.max_in_flight)
    })
}

/// Admission by work: waits, in arrival order, until the plan's worst-case steps fit
/// beside the plans running (the request timeout bounds the wait: 408). A plan never
/// asks for more than the whole capacity, so every plan the limits allow can run.
async fn admit_work(state: &AppState, job: &PlanJob) -> Result<OwnedSemaphorePermit, ApiError> {
    let steps = job.plan.actions.worst_case_steps(
        job.plan.mission.scenario().max_steps,
        job.plan.uncertainty.as_ref(),
    );
    let permits = steps.clamp(1, u64::from(state.work_capacity)) as u32;
    let t0 = Instant::now();
    let _waiting = Gauged::new("sead_plans_waiting");
    let permit = state
        .work
        .clone()
        .acquire_many_owned(permits)
        .await
        .map_err(|e| ApiError::Internal(e.to_string()))?;
    metrics::histogram!("sead_admission_wait_seconds").record(t0.elapsed().as_secs_f64());
    Ok(permit)
}

/// Load shedding is expected behaviour under overload: counted, and logged at most once
/// a second with the number refused since the last line.
fn shed() {
    static LOG: std::sync::OnceLock<RateLimited> = std::sync::OnceLock::new();
    metrics::counter!("sead_requests_shed_total").increment(1);
    if let Some(n) = LOG
        .get_or_init(|| RateLimited::new(Duration::from_secs(1)))
        .tick()
    {
        tracing::warn!(refused = n, "overloaded: shedding load with 503");
    }
}

/// Cancels its rollout when dropped before [`CancelOnDrop::disarm`]: the request's
/// future is dropped when it times out or its client goes away, and the rollout on the
/// blocking pool then stops at its next step instead of running to the end.
struct CancelOnDrop(Option<Cancel>);

impl CancelOnDrop {
    fn disarm(mut self) {
        self.0 = None;
    }
}

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if let Some(c) = self.0.take() {
            c.cancel();
        }
    }
}

/// Counts one in a gauge for as long as it lives.
struct Gauged(&'static str);

impl Gauged {
    fn new(name: &'static str) -> Gauged {
        metrics::gauge!(name).increment(1.0);
        Gauged(name)
    }
}

impl Drop for Gauged {
    fn drop(&mut self) {
        metrics::gauge!(self.0).decrement(1.0);
    }
}

/// Plans `job` on the engine, then records the metrics and the log line.
pub async fn plan(state: &AppState, job: PlanJob) -> Result<Planned, ApiError> {
    let _admitted = admit(state)?;
    // A plan admitted and not yet answered.
    let _in_flight = Gauged::new("sead_plans_in_flight");
    let _work = admit_work(state, &job).await?;
    let log_std = job.policy.meta().log_std.clone();
    let extras = JobExtras {
        uncertainty: job.plan.uncertainty.clone(),
    };
    let cancel = Cancel::new();
    let guard = CancelOnDrop(Some(cancel.clone()));
    let t0 = Instant::now();
    let work = SearchJob::new(
        job.plan.mission.clone(),
        log_std,
        job.plan.actions.clone(),
        extras,
        cancel,
    );
    let output = state
        .engine
        .submit(work, job.policy.clone())
        .await
        .map_err(|_| ApiError::Internal("the planning engine stopped".into()))?;
    guard.disarm();
    let (searched, robustness) = output?;
    let elapsed = t0.elapsed();
    let plan = &searched.plan;
    metrics::histogram!("sead_plan_compute_seconds").record(elapsed.as_secs_f64());
    let failure = plan.outcome.failure().map(|f| f.reason().as_str());
    metrics::counter!(
        "sead_plans_total",
        "scenario" => job.plan.mission.scenario().name.clone(),
        "outcome" => plan.outcome.status().as_str(),
        // The JSON answer's `reason`; absent (an empty label) unless the plan failed.
        "reason" => failure.unwrap_or(""),
    )
    .increment(1);
    // The plan's own steps and its search's candidates.
    metrics::counter!("sead_steps_simulated_total")
        .increment((plan.steps - plan.start_step) as u64 + searched.report.steps);
    if searched.report.searched {
        metrics::counter!("sead_searches_total", "mode" => searched.report.mode.as_str(),
            "outcome" => plan.outcome.status().as_str())
        .increment(1);
        metrics::histogram!("sead_search_seconds").record(searched.report.compute.as_secs_f64());
    }
    // One line per plan is for debugging (RUST_LOG=sead_planner=debug): at thousands of
    // plans a second the log would cost more than the plans.
    tracing::debug!(
        plan_id = job.plan.plan_id,
        status = plan.outcome.status().as_str(),
        reason = failure,
        steps = plan.steps,
        searched = searched.report.searched,
        compute_us = elapsed.as_micros() as u64,
        "planned"
    );
    Ok(Planned {
        job,
        searched,
        robustness,
    })
}
