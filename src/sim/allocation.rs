//! The `strike` family's allocation level: which jammer or decoy goes with which
//! fighter (a *pair*, led by its fighter), and which SAMs each pair strikes, in what
//! order. The `unit_target` observation layout ([`super::unit_obs`]) shows every row its
//! pair's current target first, so that one network flies every pair against its own
//! SAM while going round the others; the planner searches allocations with the
//! simulator as judge (the policy flies each, the fastest success wins).
//!
//! An allocation is fixed for an episode, and re-decided by the state on events: a
//! pair's target is the first live SAM of its order (so it moves on when its SAM is
//! struck, by whichever pair); a pair whose SAMs are all struck helps at the live SAM
//! nearest its fighter; a support whose fighter is lost (or out of weapons) joins the
//! live armed fighter nearest it.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::observation::ObsLayout;
use super::scenario::{Scenario, UavRole};
use super::state::State;
use crate::rng::Rng;

/// What one strike adds to a pair's busy time in the proposal, km of flight: holding,
/// jamming, the decoy's crossing. Makes the proposal spread SAMs over pairs rather than
/// chain them all behind the nearest one.
const STRIKE_OVERHEAD_KM: f64 = 40.0;

/// The pairs and their SAM orders for one episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Allocation {
    /// Per UAV, the fighter leading its pair (a fighter leads its own; a support is
    /// given to one fighter; with no armed fighter at the start, its own index).
    pub lead: Vec<usize>,
    /// Per UAV, the SAMs its pair strikes, first first: filled for pair leaders, empty
    /// for the others.
    pub order: Vec<Vec<usize>>,
}

impl Allocation {
    /// The proposal for `state`: supports given to fighters nearest first, jammers
    /// before decoys, no fighter a second support while another has none; the SAMs
    /// dealt by list scheduling — each to the pair that would reach it first, counting
    /// the flights and strikes already dealt to it — within each fighter's weapons.
    /// `noise` (a generator and a spread) multiplies every cost by a log-normal factor:
    /// the search's other candidates, and the trainer's variety.
    pub fn propose(sc: &Scenario, st: &State, noise: Option<(&mut Rng, f64)>) -> Allocation {
        let mut noise = noise;
        let mut jitter = move || match noise.as_mut() {
            Some((rng, s)) => (*s * rng.normal()).exp(),
            None => 1.0,
        };
        let n = sc.uavs.len();
        let armed = |i: usize| {
            st.uavs[i].alive && sc.uavs[i].role == UavRole::Fighter && st.uavs[i].weapons != Some(0)
        };
        let fighters: Vec<usize> = (0..n).filter(|&i| armed(i)).collect();
        let mut lead: Vec<usize> = (0..n).collect();
        let mut supports_of = vec![0usize; n];
        for role in [UavRole::Jammer, UavRole::Decoy] {
            let mut left: Vec<usize> = (0..n)
                .filter(|&i| st.uavs[i].alive && sc.uavs[i].role == role)
                .collect();
            while !left.is_empty() && !fighters.is_empty() {
                let fewest = fighters.iter().map(|&f| supports_of[f]).min().unwrap_or(0);
                let best = left
                    .iter()
                    .enumerate()
                    .flat_map(|(k, &s)| {
                        fighters
                            .iter()
                            .filter(|&&f| supports_of[f] == fewest)
                            .map(move |&f| (k, f, (st.uavs[s].pos - st.uavs[f].pos).norm()))
                    })
                    .map(|(k, f, d)| (k, f, d * jitter()))
                    .min_by(|a, b| a.2.total_cmp(&b.2));
                let Some((k, f, _)) = best else { break };
                lead[left.remove(k)] = f;
                supports_of[f] += 1;
            }
        }
        let mut order = vec![Vec::new(); n];
        let mut busy: Vec<(f64, Vector2<f64>)> =
            fighters.iter().map(|&f| (0.0, st.uavs[f].pos)).collect();
        let mut weapons: Vec<Option<u32>> = fighters.iter().map(|&f| st.uavs[f].weapons).collect();
        let mut sams: Vec<usize> = (0..st.sams.len()).filter(|&j| st.sams[j].alive).collect();
        while !sams.is_empty() {
            let best = sams
                .iter()
                .enumerate()
                .flat_map(|(k, &j)| (0..fighters.len()).map(move |m| (k, j, m)))
                .filter(|&(_, _, m)| weapons[m] != Some(0))
                .map(|(k, j, m)| {
                    let reach = busy[m].0 + (st.sams[j].pos - busy[m].1).norm();
                    (k, j, m, reach * jitter())
                })
                .min_by(|a, b| a.3.total_cmp(&b.3));
            let Some((k, j, m, _)) = best else { break };
            sams.remove(k);
            let at = st.sams[j].pos;
            busy[m] = (busy[m].0 + (at - busy[m].1).norm() + STRIKE_OVERHEAD_KM, at);
            if let Some(w) = weapons[m].as_mut() {
                *w -= 1;
            }
            order[fighters[m]].push(j);
        }
        Allocation { lead, order }
    }

    /// Whether it can be flown in `sc`: a layout that reads it, an entry per UAV, a
    /// fighter leading every pair, SAMs that exist.
    pub fn fits(&self, sc: &Scenario) -> bool {
        let n = sc.uavs.len();
        sc.observation == ObsLayout::UnitTarget
            && self.lead.len() == n
            && self.order.len() == n
            && self.lead.iter().all(|&f| f < n)
            && self.order.iter().flatten().all(|&j| j < sc.sams.len())
    }

    /// The fighter UAV `i` follows now: its pair's, while that one is alive and armed;
    /// else the live armed fighter nearest it (none: no fighter can strike).
    pub fn leader(&self, sc: &Scenario, st: &State, i: usize) -> Option<usize> {
        let armed = |f: usize| {
            st.uavs[f].alive && sc.uavs[f].role == UavRole::Fighter && st.uavs[f].weapons != Some(0)
        };
        let f = *self.lead.get(i)?;
        if armed(f) {
            return Some(f);
        }
        if sc.uavs[i].role == UavRole::Fighter {
            return None;
        }
        let at = st.uavs[i].pos;
        (0..sc.uavs.len()).filter(|&k| armed(k)).min_by(|&a, &b| {
            let d = |k: usize| (st.uavs[k].pos - at).norm();
            d(a).total_cmp(&d(b)).then(a.cmp(&b))
        })
    }

    /// UAV `i`'s target now: its leader's first live SAM, or once those are all struck
    /// the live SAM nearest that leader. `None` when `i` follows no fighter or no SAM
    /// lives.
    pub fn target(&self, sc: &Scenario, st: &State, i: usize) -> Option<usize> {
        let f = self.leader(sc, st, i)?;
        if let Some(&j) = self.order[f].iter().find(|&&j| st.sams[j].alive) {
            return Some(j);
        }
        st.nearest_live_sam(st.uavs[f].pos).map(|(j, _)| j)
    }
}
