//! The engagement rules of `sead-model.md`, one function per rule, in the order the
//! engine ([`super::engine`]) applies them each step: (1) move, (2) jamming, (3) SAM
//! fire, (4) fighter fire, (5) the outcome. Each reads and changes the state and adds
//! its events; the engine numbers the events with the step.

use super::action::{arc, command_for};
use super::clearance::{too_close, StepStart};
use super::events::{Event, EventKind, Failure, Outcome};
use super::scenario::{Scenario, UavRole};
use super::state::State;

/// An event of the current step; `step` and `time_s` are filled in when it ends.
pub(super) fn event(kind: EventKind) -> Event {
    Event {
        step: 0,
        time_s: 0.0,
        kind,
    }
}

/// Rule 1, kinematics (eq. 12): every live UAV flies its command, x' = v cos φ,
/// y' = v sin φ over dt; one that leaves the map takes no further part. Under flight
/// limits the step is a circular arc instead: the heading turns steadily from the old
/// to the new one at the step's mean speed (see [`arc`](super::action::arc)).
pub(super) fn move_uavs(sc: &Scenario, st: &mut State, action: &[f32], events: &mut Vec<Event>) {
    let l = sc.map_size_km;
    for i in 0..st.uavs.len() {
        if !st.uavs[i].alive {
            continue;
        }
        // A relative frame's reference depends on this UAV's own position (not yet
        // moved) and on the SAMs (which do not move), so the order of the moves is moot.
        let cmd = command_for(sc, st, i, action[2 * i], action[2 * i + 1]);
        let u = &mut st.uavs[i];
        u.pos += match sc.flight {
            None => cmd.direction() * (cmd.speed_mps * sc.dt_s / 1000.0),
            Some(_) => arc(u.last_command, cmd, sc.dt_s),
        };
        u.last_command = cmd;
        if u.pos.x < 0.0 || u.pos.x > l || u.pos.y < 0.0 || u.pos.y > l {
            u.alive = false;
            u.left_map = true;
            events.push(event(EventKind::LeftMap { uav: i }));
        }
    }
}

/// Rule 2 without its events, for a state put together mid-mission.
pub fn update_jamming_quietly(sc: &Scenario, st: &mut State) {
    update_jamming(sc, st, &mut Vec::new());
}

/// Rule 2, jamming: a live SAM is jammed while a live jammer is within its jam range.
pub(super) fn update_jamming(sc: &Scenario, st: &mut State, events: &mut Vec<Event>) {
    for (j, s) in st.sams.iter_mut().enumerate() {
        if !s.alive {
            continue;
        }
        let jammed = st.uavs.iter().zip(&sc.uavs).any(|(u, spec)| {
            spec.role == UavRole::Jammer && u.alive && (u.pos - s.pos).norm() <= spec.range_km
        });
        if jammed != s.jammed {
            events.push(event(if jammed {
                EventKind::JammingOn { sam: j }
            } else {
                EventKind::JammingOff { sam: j }
            }));
        }
        s.jammed = jammed;
    }
}

/// Rule 3, SAM fire, simultaneous: each ready SAM picks the nearest UAV within its
/// current range among those alive when the fire phase began (ties: lowest index), so
/// two SAMs may fire at one UAV; every pick is destroyed, and every SAM that fired is
/// then busy for its re-engagement; a busy SAM counts its reload down. Returns the first
/// non-expendable UAV lost (by SAM index), else the first that broke the clearance.
pub(super) fn sam_fire(
    sc: &Scenario,
    st: &mut State,
    events: &mut Vec<Event>,
    start: Option<&StepStart>,
) -> Option<Failure> {
    let mut shot_down = None;
    // The targets are those alive at the start of the phase (with one SAM, as before).
    let targets: Vec<bool> = st.uavs.iter().map(|u| u.alive).collect();
    for (j, (s, spec)) in st.sams.iter_mut().zip(&sc.sams).enumerate() {
        if !s.alive {
            continue;
        }
        if s.cooldown > 0 {
            s.cooldown -= 1;
            if s.cooldown == 0 {
                events.push(event(EventKind::SamReady { sam: j }));
            }
            continue;
        }
        let range = s.current_range(spec);
        let mut best: Option<(usize, f64)> = None;
        for (i, u) in st.uavs.iter().enumerate() {
            if !targets[i] {
                continue;
            }
            let d = (u.pos - s.pos).norm();
            // Strict `<` keeps the lowest index on ties.
            if d <= range && best.is_none_or(|(_, bd)| d < bd) {
                best = Some((i, d));
            }
        }
        if let Some((i, _)) = best {
            s.cooldown = spec.reengage_steps.unwrap_or(sc.reengage_steps);
            events.push(event(EventKind::SamEngaged { sam: j, uav: i }));
            // A UAV two SAMs fired at is destroyed once, by the first of them.
            if st.uavs[i].alive {
                st.uavs[i].alive = false;
                events.push(event(EventKind::UavDestroyed { uav: i, by_sam: j }));
                if !sc.uavs[i].role.expendable() && shot_down.is_none() {
                    shot_down = Some(Failure::ShotDown { uav: i, by_sam: j });
                }
            }
        }
    }
    shot_down.or_else(|| start.and_then(|start| too_close(sc, st, start)))
}

/// Rule 4, fighter fire, simultaneous: each live fighter with a weapon left picks the
/// nearest SAM within its attack range among those alive when the phase began (ties:
/// lowest SAM index) and destroys it. A SAM several fighters pick costs only the
/// lowest-index one a weapon.
pub(super) fn fighter_fire(sc: &Scenario, st: &mut State, events: &mut Vec<Event>) {
    let targets: Vec<bool> = st.sams.iter().map(|s| s.alive).collect();
    for i in 0..st.uavs.len() {
        let (u, spec) = (&st.uavs[i], &sc.uavs[i]);
        if !u.alive || spec.role != UavRole::Fighter || u.weapons == Some(0) {
            continue;
        }
        let mut best: Option<(usize, f64)> = None;
        for (j, s) in st.sams.iter().enumerate() {
            let d = (u.pos - s.pos).norm();
            // Strict `<` keeps the lowest index on ties.
            if targets[j] && d <= spec.range_km && best.is_none_or(|(_, bd)| d < bd) {
                best = Some((j, d));
            }
        }
        let Some((j, _)) = best else { continue };
        if !st.sams[j].alive {
            continue; // a lower-index fighter destroyed it this step
        }
        let s = &mut st.sams[j];
        s.alive = false;
        s.jammed = false;
        events.push(event(EventKind::SamDestroyed { sam: j, by_uav: i }));
        if let Some(w) = st.uavs[i].weapons.as_mut() {
            *w -= 1;
        }
    }
}

/// Weapons the live fighters have left (`None`: unlimited, or no live fighter).
pub fn weapons_left(sc: &Scenario, st: &State) -> Option<u64> {
    let mut total = None;
    for (u, _) in st.live_units(sc, UavRole::Fighter) {
        *total.get_or_insert(0) += u64::from(u.weapons?);
    }
    // No live fighter: the loss itself is the failure, not the weapons.
    total
}

/// Rule 5, the outcome: leaving the map, then a lost fighter or jammer (failure beats
/// success within one step), then every SAM destroyed, then the step cap.
pub(super) fn outcome(sc: &Scenario, st: &State, shot_down: Option<Failure>) -> Option<Outcome> {
    if let Some(uav) = st.uavs.iter().position(|u| u.left_map) {
        Some(Outcome::Failure {
            failure: Failure::LeftMap { uav },
        })
    } else if let Some(failure) = shot_down {
        Some(Outcome::Failure { failure })
    } else if st.sams.iter().all(|s| !s.alive) {
        Some(Outcome::Success)
    } else if weapons_left(sc, st)
        .is_some_and(|w| w < st.sams.iter().filter(|s| s.alive).count() as u64)
    {
        Some(Outcome::Failure {
            failure: Failure::OutOfWeapons,
        })
    } else if st.step >= sc.max_steps {
        Some(Outcome::Truncated)
    } else {
        None
    }
}
