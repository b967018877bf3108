//! A round's experience: [`Transitions`] collected from the vectorised environments with
//! actions sampled from the network, and what is computed on them before an update:
//! GAE (eq. 11) and the advantage normalisation (eq. 18).

// Index loops mirror the maths (sample i, feature k) in the numeric kernels.
#![allow(clippy::needless_range_loop)]

use super::grad::{forward, Tape};
use super::loss::gaussian_logp;
use crate::policy::network::ActorCritic;
use crate::rng::Rng;
use crate::sim::{vec_env::EpisodeEnd, VecEnv};

/// Transitions of one round, time-major (`t × num_envs + e`).
#[derive(Clone, Debug, Default)]
pub struct Transitions {
    /// Environments.
    pub num_envs: usize,
    /// Steps per environment.
    pub num_steps: usize,
    /// Raw observations, `T·N × obs_dim`.
    pub obs: Vec<f32>,
    /// Sampled (unclipped) actions, `T·N × act_dim`.
    pub actions: Vec<f32>,
    /// log π_old(a|s).
    pub logp: Vec<f64>,
    /// V_old(s), in return units.
    pub values: Vec<f32>,
    /// Rewards.
    pub rewards: Vec<f32>,
    /// Terminal transitions.
    pub terminated: Vec<bool>,
    /// Truncated transitions.
    pub truncated: Vec<bool>,
    /// V(final observation) for truncated transitions (the bootstrap), else 0.
    pub bootstrap: Vec<f32>,
    /// V(s_T) of the observation after the last step.
    pub last_values: Vec<f32>,
    /// Episodes that ended during the round.
    pub ended: Vec<EpisodeEnd>,
}

/// Real-unit values of a tape.
pub fn tape_values(net: &ActorCritic, tape: &Tape) -> Vec<f32> {
    tape.v
        .iter()
        .map(|v| v * net.value_scale + net.value_offset)
        .collect()
}

/// Runs `num_steps` steps of every environment with actions sampled from `net`.
/// `obs` holds the current observations and is advanced.
///
/// Under a layout with one row per UAV (`unit`), every UAV's row is a sample of its
/// own: the transitions hold `environments × UAVs` rows, each paid its package's
/// reward and ending with its package's episode, and each row's value is the package's
/// return seen from that UAV (a critic per row whose inputs include the package's
/// state, as MAPPO's agent-specific global state).
pub fn collect(
    net: &ActorCritic,
    venv: &mut VecEnv,
    obs: &mut Vec<f32>,
    num_steps: usize,
    rng: &mut Rng,
) -> Transitions {
    let (d, a_dim) = (net.obs_dim, net.act_dim);
    let rows = venv.obs_dim() / d.max(1);
    debug_assert_eq!(rows * a_dim, venv.act_dim());
    let n = venv.len() * rows;
    let mut r = Transitions {
        num_envs: n,
        num_steps,
        ..Transitions::default()
    };
    let std: Vec<f32> = net.log_std.iter().map(|l| l.exp()).collect();
    let per_row = |v: &[f32]| {
        v.iter()
            .flat_map(|&x| std::iter::repeat_n(x, rows))
            .collect::<Vec<_>>()
    };
    for _ in 0..num_steps {
        let tape = forward(net, obs);
        let values = tape_values(net, &tape);
        let mut actions = vec![0.0f32; n * a_dim];
        for e in 0..n {
            let mu = &tape.mu[e * a_dim..(e + 1) * a_dim];
            let a = &mut actions[e * a_dim..(e + 1) * a_dim];
            for k in 0..a_dim {
                a[k] = mu[k] + std[k] * rng.normal() as f32;
            }
            r.logp.push(gaussian_logp(a, mu, &net.log_std));
        }
        let step = venv
            .step(&actions)
            .expect("action length matches the environments");
        r.obs.extend_from_slice(obs);
        r.actions.extend_from_slice(&actions);
        r.values.extend_from_slice(&values);
        r.rewards.extend(per_row(&step.rewards));
        let flags = |v: &[bool]| {
            v.iter()
                .flat_map(|&x| std::iter::repeat_n(x, rows))
                .collect::<Vec<_>>()
        };
        r.terminated.extend(flags(&step.terminated));
        r.truncated.extend(flags(&step.truncated));
        let finals: Vec<(usize, &Vec<f32>)> = step
            .final_obs
            .iter()
            .enumerate()
            .filter_map(|(e, o)| o.as_ref().map(|o| (e, o)))
            .collect();
        let mut boot = vec![0.0f32; n];
        if !finals.is_empty() {
            let flat: Vec<f32> = finals.iter().flat_map(|(_, o)| o.iter().copied()).collect();
            let vt = tape_values(net, &forward(net, &flat));
            for ((e, _), v) in finals.iter().zip(vt.chunks_exact(rows)) {
                boot[e * rows..(e + 1) * rows].copy_from_slice(v);
            }
        }
        r.bootstrap.extend_from_slice(&boot);
        r.ended.extend(step.ended);
        *obs = step.obs;
        debug_assert_eq!(obs.len(), n * d);
    }
    r.last_values = tape_values(net, &forward(net, obs));
    r
}

/// Generalised advantage estimation (eq. 11) with the truncation bootstrap: at a
/// truncated step the next value is V(final observation), at a terminal step 0, and
/// the recursion never crosses an episode boundary. Returns (advantages, returns).
pub fn gae(r: &Transitions, gamma: f64, lambda: f64) -> (Vec<f32>, Vec<f32>) {
    let (n, t_len) = (r.num_envs, r.num_steps);
    let mut adv = vec![0.0f32; n * t_len];
    let mut running = vec![0.0f64; n];
    for t in (0..t_len).rev() {
        for e in 0..n {
            let i = t * n + e;
            let mut next_v = if t + 1 == t_len {
                r.last_values[e]
            } else {
                r.values[(t + 1) * n + e]
            } as f64;
            if r.truncated[i] {
                next_v = r.bootstrap[i] as f64;
            }
            let nonterminal = if r.terminated[i] { 0.0 } else { 1.0 };
            let cont = if r.terminated[i] || r.truncated[i] {
                0.0
            } else {
                1.0
            };
            let delta = r.rewards[i] as f64 + gamma * next_v * nonterminal - r.values[i] as f64;
            running[e] = delta + gamma * lambda * cont * running[e];
            adv[i] = running[e] as f32;
        }
    }
    let ret = adv.iter().zip(&r.values).map(|(a, v)| a + v).collect();
    (adv, ret)
}

/// Normalises advantages to zero mean and unit variance (eq. 18).
pub fn normalise_advantages(adv: &mut [f32]) {
    let n = adv.len() as f64;
    if n < 2.0 {
        return;
    }
    let mean = adv.iter().map(|&a| a as f64).sum::<f64>() / n;
    let std = (adv.iter().map(|&a| (a as f64 - mean).powi(2)).sum::<f64>() / n).sqrt();
    adv.iter_mut()
        .for_each(|a| *a = ((*a as f64 - mean) / (std + 1e-8)) as f32);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rollout(
        rewards: &[f32],
        values: &[f32],
        term: &[bool],
        trunc: &[bool],
        boot: &[f32],
        last: f32,
    ) -> Transitions {
        Transitions {
            num_envs: 1,
            num_steps: rewards.len(),
            rewards: rewards.to_vec(),
            values: values.to_vec(),
            terminated: term.to_vec(),
            truncated: trunc.to_vec(),
            bootstrap: boot.to_vec(),
            last_values: vec![last],
            ..Transitions::default()
        }
    }

    #[test]
    fn gae_by_hand_with_termination_and_truncation() {
        let (g, l) = (0.9, 0.8);
        // Steps 0-1: episode 1 terminates at 1. Step 2: episode 2 truncates (bootstrap
        // 5.0). Step 3: episode 3 continues into V(s_T) = 2.0.
        let r = rollout(
            &[1.0, 2.0, 3.0, 4.0],
            &[0.5, 0.25, 1.0, 1.5],
            &[false, true, false, false],
            &[false, false, true, false],
            &[0.0, 0.0, 5.0, 0.0],
            2.0,
        );
        let (adv, ret) = gae(&r, g, l);
        let d3 = 4.0 + g * 2.0 - 1.5;
        let d2 = 3.0 + g * 5.0 - 1.0; // bootstrap, no recursion across the boundary
        let d1 = 2.0 - 0.25; // terminal: no next value
        let d0 = 1.0 + g * 0.25 - 0.5;
        let want = [d0 + g * l * d1, d1, d2, d3];
        for i in 0..4 {
            assert!(
                (adv[i] as f64 - want[i]).abs() < 1e-5,
                "{i}: {} vs {}",
                adv[i],
                want[i]
            );
            assert!((ret[i] - (adv[i] + r.values[i])).abs() < 1e-6);
        }
    }

    #[test]
    fn truncation_bootstraps_but_termination_does_not() {
        let base = |term, trunc| rollout(&[1.0], &[0.0], &[term], &[trunc], &[10.0], 10.0);
        assert!((gae(&base(false, true), 0.5, 1.0).0[0] - 6.0).abs() < 1e-6);
        assert!((gae(&base(true, false), 0.5, 1.0).0[0] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn advantage_normalisation_gives_zero_mean_unit_std() {
        let mut a = vec![1.0, 2.0, 3.0, 10.0];
        normalise_advantages(&mut a);
        let mean: f32 = a.iter().sum::<f32>() / 4.0;
        let var: f32 = a.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / 4.0;
        assert!(mean.abs() < 1e-6 && (var - 1.0).abs() < 1e-4);
    }
}
