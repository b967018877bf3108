//! [`Learner`], what an algorithm's update reads and changes: the run's configuration,
//! the network, its optimiser, the random stream and the normalisation statistics. The
//! algorithms (`ppo`, `a2c`, `trpo`, `bc`, `exit`) take this small value, never the
//! whole trainer state, so the training loop calls them and they never call back.

use super::config::TrainConfig;
use super::optim::Adam;
use super::stats::RunningStats;
use crate::policy::network::ActorCritic;
use crate::rng::Rng;

/// The parts of a run an update works on, borrowed from the trainer's state for one
/// call.
pub struct Learner<'a> {
    /// The run's configuration.
    pub cfg: &'a TrainConfig,
    /// The network being trained.
    pub net: &'a mut ActorCritic,
    /// Its optimiser.
    pub adam: &'a mut Adam,
    /// Action sampling and minibatch shuffling.
    pub rng: &'a mut Rng,
    /// Observation statistics (eq. 17).
    pub obs_stats: &'a mut RunningStats,
    /// Return statistics (eq. 19).
    pub ret_stats: &'a mut RunningStats,
}

impl Learner<'_> {
    /// The network as it would be exported now (see [`frozen`]).
    pub fn export_net(&self) -> ActorCritic {
        frozen(self.cfg, self.net, self.obs_stats)
    }
}

/// `net` with the current observation normalisation frozen in (when the run
/// normalises observations): what an export of it computes.
pub fn frozen(cfg: &TrainConfig, net: &ActorCritic, obs_stats: &RunningStats) -> ActorCritic {
    let mut net = net.clone();
    if cfg.tricks.obs_norm {
        net.obs_mean = obs_stats.mean_f32();
        net.obs_std = obs_stats.std_f32();
    }
    net
}
