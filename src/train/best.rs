//! Checkpoint selection (`keep_best`): the network kept for scoring best on the
//! in-training evaluation set, the score it is ranked by, and (`select_episodes`) the
//! final choice among the few best on a larger draw of the same set.

use serde::{Deserialize, Serialize};

use crate::evaluation::EvalReport;
use crate::policy::network::ActorCritic;

/// A network kept for scoring best on the in-training evaluation set.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BestNet {
    /// The round after which it was evaluated.
    pub round: usize,
    /// Its score: (successes over both sets, −mean steps of the successes).
    pub score: (usize, f64),
    /// The network, normalisation frozen in.
    pub net: ActorCritic,
}

/// The score [`BestNet`] ranks by, from an in-training evaluation.
pub fn eval_score(report: &EvalReport) -> (usize, f64) {
    let sets: Vec<&crate::evaluation::SetReport> = ["local", "wide"]
        .iter()
        .filter_map(|n| report.set(n))
        .collect();
    let success: usize = sets.iter().map(|s| s.success).sum();
    if success == 0 {
        // No mission to time: the lowest score (and never NaN, which compares false).
        return (0, f64::NEG_INFINITY);
    }
    let steps: f64 = sets
        .iter()
        .filter(|s| s.success > 0)
        .map(|s| s.mean_steps_to_success.unwrap_or(0.0) * s.success as f64)
        .sum::<f64>()
        / success as f64;
    (success, -steps)
}

/// Puts `c` among the `top` best `candidates`, best first (a tie keeps the earlier).
pub fn keep_candidate(candidates: &mut Vec<BestNet>, c: BestNet, top: usize) {
    let at = candidates
        .iter()
        .position(|b| c.score > b.score)
        .unwrap_or(candidates.len());
    candidates.insert(at, c);
    candidates.truncate(top);
}

/// The final selection: every candidate scored again by `rescore` (the trainer's set,
/// `select_episodes` starts per set); the best, with its new score (a tie keeps the
/// better-ranked on the small set), or `None` without candidates.
pub fn select<E>(
    candidates: &[BestNet],
    mut rescore: impl FnMut(&ActorCritic) -> Result<(usize, f64), E>,
) -> Result<Option<BestNet>, E> {
    let mut best: Option<BestNet> = None;
    for c in candidates {
        let score = rescore(&c.net)?;
        if best.as_ref().is_none_or(|b| score > b.score) {
            best = Some(BestNet {
                round: c.round,
                score,
                net: c.net.clone(),
            });
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::network::NetShape;
    use crate::rng::Rng;

    fn net(k: u64) -> ActorCritic {
        let shape = NetShape {
            hidden: vec![2],
            shared: true,
        };
        ActorCritic::new(2, 2, &shape, true, &mut Rng::seed_from_u64(k))
    }

    #[test]
    fn the_top_candidates_stay_best_first_and_the_rescore_decides() {
        let mut top = Vec::new();
        for (round, score) in [
            (1, (5, -40.0)),
            (2, (7, -45.0)),
            (3, (7, -42.0)),
            (4, (6, 0.0)),
        ] {
            let c = BestNet {
                round,
                score,
                net: net(round as u64),
            };
            keep_candidate(&mut top, c, 3);
        }
        let rounds: Vec<usize> = top.iter().map(|c| c.round).collect();
        assert_eq!(rounds, [3, 2, 4]);
        // On the larger set, round 4's network wins: it is chosen with its new score.
        let rescored = select(&top, |n: &ActorCritic| {
            Ok::<_, ()>(if *n == net(4) {
                (90, -41.0)
            } else {
                (88, -39.0)
            })
        })
        .unwrap()
        .unwrap();
        assert_eq!((rescored.round, rescored.score), (4, (90, -41.0)));
        assert!(select(&[], |_: &ActorCritic| Ok::<_, ()>((0, 0.0)))
            .unwrap()
            .is_none());
    }
}
