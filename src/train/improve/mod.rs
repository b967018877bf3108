//! Policy improvement at the policy's own states (beyond the paper; issue 25): the
//! per-state target of Bertsekas's rollout algorithm and of expert iteration, with the
//! simulator as judge and no hand tactic anywhere.
//!
//! Every `every` rounds the deterministic policy flies fresh starts and the failures
//! kept for replay; along the rollouts it fails or flies slowly, K candidate actions
//! are tried at a few of its own states ([`round`]); where one beats the policy's own
//! continuation, its action is labelled, weighted by the gain, into a recent window
//! ([`buffer`]). The labels enter PPO's loss as a λ-weighted imitation term of every
//! minibatch step (one optimiser, one schedule), and the failed starts are replayed
//! at a share of the training resets. Off unless `improve.every > 0`.
//!
//! Unlike [`super::exit`], which labels whole noisy plans found from t = 0, every
//! label here is one state and the action that did better there than the policy.

pub mod buffer;
pub mod params;
pub mod round;

pub use buffer::{BackwardPlan, Imitation, ImproveState};
pub use params::ImproveConfig;
pub use round::{improve_round, ImproveRound};
