//! What a run plays on: its environments' scenarios (the start randomisation of each)
//! and the deterministic evaluation on the trainer's own sets.

use anyhow::Result;

use super::config::{base_scenario, TrainConfig, TrainRandomisation};
use crate::evaluation::{eval_sets, evaluate, EvalReport};
use crate::policy::network::ActorCritic;
use crate::sim::{Randomisation, Scenario};

/// One scenario per environment: the base scenario with the start randomisation that
/// environment draws from (`mixed`: even environments `local`, odd `wide`).
pub fn env_scenarios(cfg: &TrainConfig, base: &Scenario) -> Vec<Scenario> {
    let local = Randomisation::Local {
        radius_km: cfg.local_radius_km,
    };
    (0..cfg.num_envs)
        .map(|i| {
            let mut sc = base.clone();
            sc.randomisation = if !cfg.tricks.domain_randomisation {
                Randomisation::None
            } else {
                match cfg.randomisation {
                    TrainRandomisation::None => Randomisation::None,
                    TrainRandomisation::Local => local,
                    TrainRandomisation::Wide => Randomisation::Wide,
                    TrainRandomisation::Mixed if i % 2 == 0 => local,
                    TrainRandomisation::Mixed => Randomisation::Wide,
                }
            };
            sc
        })
        .collect()
}

/// Evaluates a network deterministically on `n` local + `n` wide situations from `seed`.
pub fn evaluate_net(
    cfg: &TrainConfig,
    net: &ActorCritic,
    n: usize,
    seed: u64,
) -> Result<EvalReport> {
    let sc = base_scenario(cfg)?;
    let sets = eval_sets(&sc, n, seed);
    Ok(evaluate(&sc, net, &sets, cfg.algorithm.as_str(), seed)?)
}
