//! The planning engine: every planning job of every request — plain rollouts, search
//! candidates, Monte-Carlo samples — stepped together on a few threads, with one ONNX
//! Runtime inference per model per step over the rows of all of them (continuous
//! batching across requests, as inference servers batch dynamically).
//!
//! Each engine thread owns the jobs it was given and loops: take the jobs that
//! arrived, ask every job for the observation rows it needs actions for
//! ([`Stepper::next_rows`]), run one inference per model over those rows (in chunks of
//! at most `max_batch`), hand each job its actions ([`Stepper::feed`]), and answer the
//! jobs that finished. A job alone is stepped at once (no waiting); with others in
//! flight, a thread may wait up to `batch_wait` for newcomers to join the step. The
//! number of CPU threads is bounded by `threads`. A job whose request was dropped
//! (timeout, client gone) is cancelled and stops at its next step. A row's actions do
//! not depend on the other rows of its batch (a test checks), so a plan is the same,
//! bit for bit, whatever else is in flight.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use tokio::sync::oneshot;

use super::tally::{count_outcome, Stats};
use crate::planner::robust::Robustness;
use crate::planner::search::{SearchJob, Searched};
use crate::planner::step::{Need, Stepper};
use crate::planner::PlanError;
use crate::policy::{OnnxPolicy, RuntimeError};

/// What a finished job gives back.
pub type JobOutput = Result<(Searched, Option<Robustness>), PlanError>;

/// How the engine runs.
#[derive(Debug, Clone, Copy)]
pub struct EngineConfig {
    /// Engine threads (the CPU they use is bounded by this).
    pub threads: usize,
    /// Most rows in one inference call.
    pub max_batch: usize,
    /// With other jobs in flight, how long a step may wait for newcomers to join it.
    pub batch_wait: Duration,
}

struct Submitted {
    job: Box<SearchJob>,
    model: Arc<OnnxPolicy>,
    done: oneshot::Sender<JobOutput>,
    at: Instant,
}

/// A job on an engine thread.
struct Active {
    job: Option<Box<SearchJob>>,
    model: Arc<OnnxPolicy>,
    done: Option<oneshot::Sender<JobOutput>>,
    submitted: Instant,
    started: bool,
}

/// The engine: its threads and their queues.
pub struct Engine {
    queues: Vec<Sender<Submitted>>,
    load: Arc<Vec<AtomicUsize>>,
    threads: Vec<JoinHandle<()>>,
}

impl Engine {
    /// Starts `cfg.threads` engine threads, counting finished and cancelled jobs in
    /// `stats`.
    pub fn start(cfg: EngineConfig, stats: Arc<Stats>) -> std::io::Result<Engine> {
        let n = cfg.threads.max(1);
        let load = Arc::new((0..n).map(|_| AtomicUsize::new(0)).collect::<Vec<_>>());
        let mut queues = Vec::with_capacity(n);
        let mut threads = Vec::with_capacity(n);
        for k in 0..n {
            let (tx, rx) = mpsc::channel();
            let (load, stats) = (load.clone(), stats.clone());
            let handle = std::thread::Builder::new()
                .name(format!("sead-engine-{k}"))
                .spawn(move || run(rx, cfg, &load[k], &stats))?;
            queues.push(tx);
            threads.push(handle);
        }
        Ok(Engine {
            queues,
            load,
            threads,
        })
    }

    /// Hands `job` (planning with `model`) to the least-loaded thread; its output
    /// comes on the receiver.
    pub fn submit(&self, job: SearchJob, model: Arc<OnnxPolicy>) -> oneshot::Receiver<JobOutput> {
        let (tx, rx) = oneshot::channel();
        let k = (0..self.queues.len())
            .min_by_key(|&k| self.load[k].load(Ordering::Relaxed))
            .unwrap_or(0);
        self.load[k].fetch_add(1, Ordering::Relaxed);
        let sent = self.queues[k].send(Submitted {
            job: Box::new(job),
            model,
            done: tx,
            at: Instant::now(),
        });
        if let Err(mpsc::SendError(s)) = sent {
            self.load[k].fetch_sub(1, Ordering::Relaxed);
            let _ = s.done.send(Err(PlanError::Cancelled { steps: 0 }));
        }
        rx
    }
}

impl Drop for Engine {
    /// Closes the queues; each thread finishes the jobs it has, then exits.
    fn drop(&mut self) {
        self.queues.clear();
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// The rows of one model in this step: whose, and how many.
struct Group {
    model: Arc<OnnxPolicy>,
    rows: Vec<f32>,
    owners: Vec<(usize, usize)>,
}

/// The engine thread's loop: admit jobs, collect every active job's rows per model,
/// one inference per model, hand each job its actions, retire the finished ones.
///
/// Long because that cycle is one batched step: its parts share the groups and the
/// owners' row offsets, and the batching invariant (a row's actions do not depend on the
/// batch) is easiest to check when the whole step reads in one place.
fn run(rx: Receiver<Submitted>, cfg: EngineConfig, load: &AtomicUsize, stats: &Stats) {
    let mut active: Vec<Active> = Vec::new();
    let mut open = true;
    let mut actions = Vec::new();
    while open || !active.is_empty() {
        if active.is_empty() {
            match rx.recv() {
                Ok(s) => active.push(admit(s)),
                Err(_) => break,
            }
        }
        loop {
            match rx.try_recv() {
                Ok(s) => active.push(admit(s)),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    open = false;
                    break;
                }
            }
        }
        if open && active.len() > 1 && !cfg.batch_wait.is_zero() {
            match rx.recv_timeout(cfg.batch_wait) {
                Ok(s) => active.push(admit(s)),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => open = false,
            }
        }
        // Every job's rows, by model; jobs that finish (or fail) are answered.
        let mut groups: Vec<Group> = Vec::new();
        let mut finished: Vec<(usize, JobOutput)> = Vec::new();
        for (i, a) in active.iter_mut().enumerate() {
            if !a.started {
                a.started = true;
                metrics::histogram!("sead_batch_wait_seconds")
                    .record(a.submitted.elapsed().as_secs_f64());
            }
            let g = match groups.iter().position(|g| Arc::ptr_eq(&g.model, &a.model)) {
                Some(g) => g,
                None => {
                    groups.push(Group {
                        model: a.model.clone(),
                        rows: Vec::new(),
                        owners: Vec::new(),
                    });
                    groups.len() - 1
                }
            };
            let Some(job) = a.job.as_mut() else { continue };
            let before = groups[g].rows.len();
            match job.next_rows(&mut groups[g].rows) {
                // Counted in the model's rows: an environment of the `unit` layout
                // brings one per UAV.
                Ok(Need::Rows(_)) => {
                    let d = a.model.meta().obs_dim.max(1);
                    let n = (groups[g].rows.len() - before) / d;
                    groups[g].owners.push((i, n))
                }
                Ok(Need::Done) => {
                    let out = a
                        .job
                        .take()
                        .and_then(|j| j.into_result())
                        .ok_or(PlanError::Cancelled { steps: 0 });
                    finished.push((i, out));
                }
                Err(e) => finished.push((i, Err(e))),
            }
        }
        for g in &groups {
            let d = g.model.meta().obs_dim;
            let act_dim = g.model.meta().act_dim;
            let total = g.rows.len() / d.max(1);
            if total == 0 {
                continue;
            }
            actions.clear();
            let mut failed = None;
            for chunk in g.rows.chunks(cfg.max_batch.max(1) * d) {
                let t0 = Instant::now();
                match g.model.infer(chunk) {
                    Ok((a, _)) => actions.extend(a),
                    Err(e) => {
                        failed = Some(e);
                        break;
                    }
                }
                metrics::histogram!("sead_inference_call_seconds")
                    .record(t0.elapsed().as_secs_f64());
                metrics::histogram!("sead_batch_rows").record((chunk.len() / d) as f64);
                stats
                    .largest_batch
                    .fetch_max(chunk.len() / d, Ordering::Relaxed);
            }
            let mut at = 0;
            for &(i, n) in &g.owners {
                let out = match (&failed, active[i].job.as_mut()) {
                    (Some(e), _) => Err(PlanError::Runtime(RuntimeError::Ort(e.to_string()))),
                    (None, Some(job)) => job.feed(&actions[at * act_dim..(at + n) * act_dim]),
                    (None, None) => Ok(()),
                };
                at += n;
                if let Err(e) = out {
                    finished.push((i, Err(e)));
                }
            }
        }
        // Answer and drop the finished jobs, highest index first so the rest stay put.
        finished.sort_by_key(|f| std::cmp::Reverse(f.0));
        finished.dedup_by_key(|f| f.0);
        for (i, out) in finished {
            let mut a = active.swap_remove(i);
            load.fetch_sub(1, Ordering::Relaxed);
            metrics::gauge!("sead_rollouts_in_flight").decrement(1.0);
            count_outcome(stats, &out.as_ref().map(|_| ()));
            if let Some(done) = a.done.take() {
                let _ = done.send(out);
            }
        }
    }
}

/// A job taken on by an engine thread. Each thread adds its own jobs to the one gauge
/// (and takes them off as they finish), so the gauge is the sum over the threads.
fn admit(s: Submitted) -> Active {
    metrics::gauge!("sead_rollouts_in_flight").increment(1.0);
    Active {
        job: Some(s.job),
        model: s.model,
        done: Some(s.done),
        submitted: s.at,
        started: false,
    }
}
