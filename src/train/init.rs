//! Fine-tuning from a finished run (`init_from`): the source run's exported network and
//! normalisation, checked against this run's (scenario, layouts, depth, sharing,
//! tricks; every mismatch named), and widened to this run's hidden sizes without
//! changing its function (Net2Net).

use anyhow::Result;

use super::config::TrainConfig;
use super::stats::RunningStats;
use crate::policy::network::ActorCritic;
use crate::rng::Rng;
use crate::sim::observation::ObsLayout;

/// What a fine-tuning run needs of its source run.
pub struct Source<'a> {
    /// Its configuration.
    pub cfg: &'a TrainConfig,
    /// Whether it ran all its rounds.
    pub finished: bool,
    /// Rounds it ran.
    pub round: usize,
    /// Its network as last trained (for the dimensions).
    pub trained: &'a ActorCritic,
    /// Its exported network (the best one with `keep_best`), normalisation frozen in.
    pub net: ActorCritic,
    /// Samples behind its observation statistics.
    pub obs_count: f64,
    /// Samples behind its return statistics.
    pub ret_count: f64,
}

/// The network and normalisation statistics a fine-tuning run starts from: the exported
/// network of the finished run in `dir`, checked against the fresh network `fresh` this
/// run would otherwise start with (same scenario, layouts, depth and sharing). The
/// statistics are rebuilt from the normalisation frozen into that network, so the first
/// round sees exactly the inputs and value scale the exported network was evaluated
/// with; their sample counts are the source's at its end (not at its best round), which
/// only sets how slowly they move on.
///
/// Long because it names every mismatch at once, one check after another.
pub fn initial_from(
    cfg: &TrainConfig,
    dir: &str,
    src: Source<'_>,
    fresh: &ActorCritic,
) -> Result<(ActorCritic, RunningStats, RunningStats)> {
    let mut p = Vec::new();
    if src.cfg.scenario != cfg.scenario {
        p.push(format!(
            "it played `{}`, this run plays `{}`",
            src.cfg.scenario, cfg.scenario
        ));
    }
    if !src.finished {
        p.push(format!(
            "it stopped at round {} of {}",
            src.round,
            src.cfg.num_rounds()
        ));
    }
    // `unit_target` is `unit` about a row's target: a `unit` network fine-tunes on it.
    let widens_to_target =
        src.cfg.observation == ObsLayout::Unit && cfg.observation == ObsLayout::UnitTarget;
    if src.cfg.observation != cfg.observation && !widens_to_target {
        p.push(format!(
            "its observation is `{}`, this run's `{}`",
            src.cfg.observation.name(),
            cfg.observation.name()
        ));
    }
    if src.cfg.action_frame != cfg.action_frame {
        p.push(format!(
            "its action frame is `{}`, this run's `{}`",
            src.cfg.action_frame.as_str(),
            cfg.action_frame.as_str()
        ));
    }
    if (src.trained.obs_dim, src.trained.act_dim) != (fresh.obs_dim, fresh.act_dim) {
        p.push(format!(
            "its network maps {} inputs to {} actions, this scenario's {} to {}",
            src.trained.obs_dim, src.trained.act_dim, fresh.obs_dim, fresh.act_dim
        ));
    }
    let net = src.net.widened(&cfg.hidden, &mut Rng::derive(cfg.seed, 6));
    if let Err(e) = &net {
        p.push(e.clone());
    }
    if src.cfg.tricks.shared_trunk != cfg.tricks.shared_trunk {
        p.push(format!(
            "its actor and critic {} a trunk, this run's {}",
            if src.cfg.tricks.shared_trunk {
                "share"
            } else {
                "do not share"
            },
            if cfg.tricks.shared_trunk {
                "do"
            } else {
                "do not"
            }
        ));
    }
    if src.net.mean_head != cfg.mean_head {
        p.push(format!(
            "its mean head is `{}`, this run's `{}`",
            src.net.mean_head.as_str(),
            cfg.mean_head.as_str()
        ));
    }
    if src.cfg.tricks.obs_norm != cfg.tricks.obs_norm
        || src.cfg.tricks.value_norm != cfg.tricks.value_norm
    {
        p.push("its normalisation tricks differ from this run's".into());
    }
    if !p.is_empty() {
        anyhow::bail!(
            "init_from = {}: cannot fine-tune from it: {}",
            dir,
            p.join("; ")
        );
    }
    let net = net.map_err(anyhow::Error::msg)?;
    // `RunningStats::std_f32` adds 1e-8 to the variance; taken off here, the first
    // round's standard deviations come back as the frozen ones.
    let stats = |mean: &[f32], std: &[f32], count: f64| RunningStats {
        mean: mean.iter().map(|&m| m as f64).collect(),
        var: std
            .iter()
            .map(|&s| ((s as f64).powi(2) - 1e-8).max(0.0))
            .collect(),
        count,
    };
    let obs_stats = stats(&net.obs_mean, &net.obs_std, src.obs_count);
    let ret_stats = stats(&[net.value_offset], &[net.value_scale], src.ret_count);
    Ok((net, obs_stats, ret_stats))
}
