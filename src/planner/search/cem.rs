//! The cross-entropy method's maths: how candidates are ranked (`Rank`), the
//! offsets' time-correlated Gaussian (`Distribution`) refitted to the elites, and the
//! `Sampler` that draws each candidate's offsets as it flies.

use crate::planner::step::Perturb;
use crate::planner::Summary;
use crate::rng::Rng;
use crate::sim::action::{add_offset, ActionFrame};
use crate::sim::Outcome;

/// Correlation of a candidate's offsets from one step to the next.
pub const RHO: f32 = 0.9;
/// Weight of the elites when the distribution is refitted.
pub const ALPHA: f32 = 0.7;
/// Each candidate's spread relative to the distribution's, in turn: a mix of bolder and
/// more careful candidates in every iteration, so that no single temperature has to be
/// right for every start.
pub const SPREAD: [f32; 4] = [1.0, 2.0, 0.5, 4.0];
/// Standard deviation of the first distribution without a policy prior (action units).
pub const NO_PRIOR_STD: f32 = 0.6;
/// Policy noise assumed when a model records none (action units).
pub const DEFAULT_POLICY_STD: f32 = 0.1;

/// A candidate's rank key: smaller is better.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Rank {
    pub(super) class: u8,
    pub(super) keys: [f64; 3],
}

impl Rank {
    pub(super) fn of(s: &Summary, robust_p: Option<f64>) -> Rank {
        match &s.outcome {
            Some(Outcome::Success) => Rank {
                class: 0,
                keys: [-robust_p.unwrap_or(1.0), s.steps as f64, -s.margin_km],
            },
            // Stopped at the horizon: the earliest it could still have succeeded.
            None => Rank {
                class: 1,
                keys: [s.steps as f64 + s.remaining, -s.ret, 0.0],
            },
            Some(_) => Rank {
                class: 2,
                keys: [-s.ret, 0.0, 0.0],
            },
        }
    }

    pub(super) fn better_than(&self, other: &Rank) -> bool {
        (self.class, self.keys)
            .partial_cmp(&(other.class, other.keys))
            .is_some_and(|o| o.is_lt())
    }
}

/// The offsets' distribution: per step a mean and a standard deviation per action value.
pub(super) struct Distribution {
    pub(super) mean: Vec<Vec<f32>>,
    pub(super) std: Vec<Vec<f32>>,
    pub(super) floor: Vec<f32>,
}

impl Distribution {
    pub(super) fn new(steps: usize, std0: Vec<f32>) -> Distribution {
        Distribution {
            mean: vec![vec![0.0; std0.len()]; steps],
            std: vec![std0.clone(); steps],
            floor: std0.iter().map(|s| 0.1 * s).collect(),
        }
    }

    /// Moves the distribution toward the elites' offsets, step by step where at least
    /// two elites reached that step.
    pub(super) fn refit(&mut self, elites: &[&Vec<Vec<f32>>]) {
        for t in 0..self.mean.len() {
            let at: Vec<&Vec<f32>> = elites.iter().filter_map(|e| e.get(t)).collect();
            if at.len() < 2 {
                continue;
            }
            for j in 0..self.floor.len() {
                let n = at.len() as f32;
                let mu = at.iter().map(|d| d[j]).sum::<f32>() / n;
                let var = at.iter().map(|d| (d[j] - mu).powi(2)).sum::<f32>() / n;
                self.mean[t][j] = (1.0 - ALPHA) * self.mean[t][j] + ALPHA * mu;
                self.std[t][j] =
                    ((1.0 - ALPHA) * self.std[t][j] + ALPHA * var.sqrt()).max(self.floor[j]);
            }
        }
    }
}

/// One iteration's candidates: their offsets, drawn as they fly.
pub(super) struct Sampler {
    pub(super) dist: Distribution,
    pub(super) rngs: Vec<Rng>,
    pub(super) noise: Vec<Vec<f32>>,
    pub(super) offsets: Vec<Vec<Vec<f32>>>,
    /// Candidate 0 flies the controller unchanged.
    pub(super) keep_first: bool,
    /// How an offset is added (a heading wraps, a turn does not).
    pub(super) frame: ActionFrame,
}

impl Perturb for Sampler {
    fn perturb(&mut self, i: usize, step: u32, action: &mut [f32]) {
        let t = step as usize;
        let mut d = vec![0.0f32; action.len()];
        if !(self.keep_first && i == 0) && t < self.dist.mean.len() {
            let c = (1.0 - RHO * RHO).sqrt();
            for (j, dj) in d.iter_mut().enumerate() {
                let z = self.rngs[i].normal() as f32;
                let e = &mut self.noise[i][j];
                *e = if t == 0 { z } else { RHO * *e + c * z };
                let spread = SPREAD[i % SPREAD.len()];
                *dj = self.dist.mean[t][j] + spread * self.dist.std[t][j] * *e;
            }
        }
        add_offset(self.frame, action, &d);
        self.offsets[i].push(d);
    }
}
