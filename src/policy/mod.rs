//! The policy contract between offline training and online planning.
//!
//! # Layout
//! * [`network`] — the actor-critic network and its reference forward pass.
//! * [`contract`] — the ONNX signature and metadata every policy carries, and checks.
//! * [`export`] — writing a network to ONNX, and reading a model's signature back.
//! * [`runtime`] — ONNX Runtime (via `ort`): loading, checking and running policies.
//! * [`onnx_proto`] — protobuf types generated from the official `onnx.proto`.

pub mod contract;
pub mod export;
pub mod network;
#[rustfmt::skip]
pub mod onnx_proto;
pub mod runtime;

pub use contract::{ContractError, PolicyMeta};
pub use network::{ActorCritic, NetShape};
pub use runtime::{init_runtime, OnnxPolicy, RuntimeError};
