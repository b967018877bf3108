//! `metrics.csv`: one row per round, under CleanRL's metric names.

use serde::Serialize;

/// One row of `metrics.csv`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Metrics {
    /// Environment steps so far.
    pub global_step: u64,
    /// Rounds so far.
    pub round: usize,
    /// `losses/policy_loss`.
    pub policy_loss: f64,
    /// `losses/value_loss`.
    pub value_loss: f64,
    /// `losses/entropy`.
    pub entropy: f64,
    /// `losses/approx_kl`.
    pub approx_kl: f64,
    /// `losses/clipfrac`.
    pub clipfrac: f64,
    /// `charts/episodic_return`: mean over training episodes ended this round.
    pub episodic_return: Option<f64>,
    /// `charts/success_rate`: fraction of training episodes ended this round that succeeded.
    pub success_rate: Option<f64>,
    /// `charts/eval_success_local` (deterministic, in-training set).
    pub eval_success_local: Option<f64>,
    /// `charts/eval_success_wide`.
    pub eval_success_wide: Option<f64>,
    /// `charts/learning_rate`.
    pub learning_rate: f64,
    /// `charts/SPS`: environment steps per second in this round.
    pub sps: f64,
    /// Wall time since the start of the run, s.
    pub wall_time_s: f64,
    /// `eval/<set>_…`: the failure breakdown of the evaluation on each set (`local`,
    /// `wide`), so a run's CSV says how its policy fails, not only how often.
    pub eval_breakdown: [Option<Breakdown>; 2],
    /// `exit/searched`: starts of this round's search round the policy did not win.
    pub exit_searched: Option<usize>,
    /// `exit/solved`: of those, the ones the search solved.
    pub exit_solved: Option<usize>,
    /// `exit/buffer`: labelled transitions held.
    pub exit_buffer: Option<usize>,
    /// `exit/imitation_loss`: mean loss of this round's supervised steps on the buffer.
    pub exit_imitation_loss: Option<f64>,
    /// `improve/…`: this round's policy improvement, if one ran.
    pub improve: Option<crate::train::improve::ImproveRound>,
    /// `improve/buffer`: labels held.
    pub improve_buffer: Option<usize>,
    /// `improve/replayed`: failed starts replayed at resets.
    pub improve_replayed: Option<usize>,
    /// `improve/imitation_loss`: mean imitation term of this round's PPO minibatches.
    pub improve_imitation_loss: Option<f64>,
}

/// How an evaluation set's episodes failed.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Breakdown {
    /// Fighters or jammers shot down.
    pub shot_down: usize,
    /// UAVs off the map.
    pub left_map: usize,
    /// Episodes at the step cap.
    pub truncated: usize,
    /// Failed episodes by the UAV lost, in scenario order.
    pub failed_by_uav: Vec<usize>,
    /// Hold starts (the fighter must wait for its partner) and how many succeeded.
    pub hold_starts: usize,
    /// Hold starts that succeeded.
    pub hold_solved: usize,
    /// Mean steps of the successes (the mission time the bar compares).
    pub mean_steps: Option<f64>,
}

impl Breakdown {
    /// The breakdown of one set's report.
    pub fn of(r: &crate::evaluation::SetReport) -> Breakdown {
        Breakdown {
            shot_down: r.shot_down,
            left_map: r.left_map,
            truncated: r.truncated,
            failed_by_uav: r.failed_by_uav.clone(),
            hold_starts: r.hold_starts,
            hold_solved: r.hold_solved,
            mean_steps: r.mean_steps_to_success,
        }
    }

    /// Its CSV cells: the counts, the per-UAV failures joined by `;`, the hold starts'
    /// success rate (empty without any), the successes' mean steps.
    fn cells(b: Option<&Breakdown>) -> String {
        match b {
            None => ",,,,,,".to_string(),
            Some(b) => {
                let by_uav: Vec<String> = b.failed_by_uav.iter().map(|n| n.to_string()).collect();
                let rate = if b.hold_starts > 0 {
                    format!("{:.6}", b.hold_solved as f64 / b.hold_starts as f64)
                } else {
                    String::new()
                };
                let steps = b.mean_steps.map(|m| format!("{m:.2}")).unwrap_or_default();
                format!(
                    "{},{},{},{},{},{rate},{steps}",
                    b.shot_down,
                    b.left_map,
                    b.truncated,
                    by_uav.join(";"),
                    b.hold_starts
                )
            }
        }
    }
}

pub const CSV_HEADER: &str = "global_step,round,losses/policy_loss,losses/value_loss,losses/entropy,losses/approx_kl,losses/clipfrac,charts/episodic_return,charts/success_rate,charts/eval_success_local,charts/eval_success_wide,charts/learning_rate,exit/searched,exit/solved,exit/buffer,exit/imitation_loss,improve/failed,improve/slow,improve/still_failed,improve/labelled_states,improve/fixed,improve/buffer,improve/replayed,improve/imitation_loss,eval/local_shot_down,eval/local_left_map,eval/local_truncated,eval/local_failed_by_uav,eval/local_hold_starts,eval/local_hold_success,eval/local_mean_steps,eval/wide_shot_down,eval/wide_left_map,eval/wide_truncated,eval/wide_failed_by_uav,eval/wide_hold_starts,eval/wide_hold_success,eval/wide_mean_steps,charts/SPS,wall_time_s";

impl Metrics {
    /// The progress line `train` prints for this round of the run `who`
    /// (algorithm, scenario, seed) of `rounds` rounds.
    pub fn progress_line(&self, who: &str, rounds: usize) -> String {
        let pct = |x: Option<f64>| {
            x.map(|v| format!("{:.1}%", 100.0 * v))
                .unwrap_or_else(|| "-".into())
        };
        format!(
            "[{who}] round {}/{rounds} step {} | {:.0} steps/s | return {} | train success {} | eval local {} wide {} | kl {:.4}{}",
            self.round,
            self.global_step,
            self.sps,
            self.episodic_return
                .map(|r| format!("{r:.3}"))
                .unwrap_or_else(|| "-".into()),
            pct(self.success_rate),
            pct(self.eval_success_local),
            pct(self.eval_success_wide),
            self.approx_kl,
            self.exit_buffer
                .map(|b| format!(" | exit buffer {b}"))
                .unwrap_or_default()
        )
    }

    pub fn csv(&self) -> String {
        let o = |x: Option<f64>| x.map(|v| format!("{v:.6}")).unwrap_or_default();
        let u = |x: Option<usize>| x.map(|v| v.to_string()).unwrap_or_default();
        format!(
            "{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{:.8},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.1},{:.2}",
            self.global_step,
            self.round,
            self.policy_loss,
            self.value_loss,
            self.entropy,
            self.approx_kl,
            self.clipfrac,
            o(self.episodic_return),
            o(self.success_rate),
            o(self.eval_success_local),
            o(self.eval_success_wide),
            self.learning_rate,
            u(self.exit_searched),
            u(self.exit_solved),
            u(self.exit_buffer),
            o(self.exit_imitation_loss),
            u(self.improve.map(|r| r.failed)),
            u(self.improve.map(|r| r.slow)),
            u(self.improve.map(|r| r.still_failed)),
            u(self.improve.map(|r| r.labelled_states)),
            u(self.improve.map(|r| r.fixed)),
            u(self.improve_buffer),
            u(self.improve_replayed),
            o(self.improve_imitation_loss),
            Breakdown::cells(self.eval_breakdown[0].as_ref()),
            Breakdown::cells(self.eval_breakdown[1].as_ref()),
            // The wall-clock columns last, so a comparison can cut them off.
            self.sps,
            self.wall_time_s
        )
    }
}

/// `metrics.csv` of a run, opened to append rows: started afresh with its header for a
/// new run (or a resumed one that has none), else checked to have this version's
/// columns, so that rows never land under another header.
pub fn open(path: &std::path::Path, fresh: bool) -> anyhow::Result<std::fs::File> {
    use anyhow::Context;
    if fresh || !path.exists() {
        std::fs::write(path, format!("{CSV_HEADER}\n"))?;
    } else {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        if text.lines().next() != Some(CSV_HEADER) {
            anyhow::bail!(
                "{} has other columns than this version writes: move it aside to resume \
                 (a new one is started)",
                path.display()
            );
        }
    }
    Ok(std::fs::OpenOptions::new().append(true).open(path)?)
}
