//! Shared state of the service.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use sha2::{Digest, Sha256};
use subtle::ConstantTimeEq;
use tokio::sync::Semaphore;

use crate::policy::OnnxPolicy;

/// The loaded models, by name, and the default model of each scenario.
#[derive(Debug, Default)]
pub struct Registry {
    /// Models by name.
    pub models: BTreeMap<String, Arc<OnnxPolicy>>,
    /// Scenario name → default model name (the model named like the scenario, else the
    /// first by name).
    pub defaults: BTreeMap<String, String>,
}

impl Registry {
    /// Adds a model; a second model with the same name is an error.
    pub fn insert(&mut self, policy: OnnxPolicy) -> Result<(), String> {
        let name = policy.meta().model_name.clone();
        let scenario = policy.meta().scenario.clone();
        if self.models.contains_key(&name) {
            return Err(format!(
                "two models are named `{name}` ({})",
                policy.origin()
            ));
        }
        self.models.insert(name.clone(), Arc::new(policy));
        let current = self.defaults.get(&scenario).cloned();
        let better = match current {
            None => true,
            Some(c) => c != scenario && (name == scenario || name < c),
        };
        if better {
            self.defaults.insert(scenario, name);
        }
        Ok(())
    }
}

/// Hashes of the accepted bearer tokens. Compared in constant time.
#[derive(Debug, Clone)]
pub struct Tokens(Vec<[u8; 32]>);

impl Tokens {
    /// From the tokens themselves (blank lines and `#` comments skipped).
    pub fn new<'a>(tokens: impl IntoIterator<Item = &'a str>) -> Tokens {
        Tokens(
            tokens
                .into_iter()
                .map(str::trim)
                .filter(|t| !t.is_empty() && !t.starts_with('#'))
                .map(|t| Sha256::digest(t.as_bytes()).into())
                .collect(),
        )
    }

    /// Whether there are any tokens.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Whether `token` is one of them. Every stored hash is compared (no early exit),
    /// each in constant time, so timing says nothing about which or how much matched.
    pub fn accepts(&self, token: &str) -> bool {
        let h: [u8; 32] = Sha256::digest(token.as_bytes()).into();
        let mut ok = subtle::Choice::from(0);
        for t in &self.0 {
            ok |= t.ct_eq(&h);
        }
        ok.into()
    }
}

/// Everything the handlers share.
#[derive(Clone)]
pub struct AppState {
    /// The models (read-only after start-up, so no lock).
    pub registry: Arc<Registry>,
    /// False before start-up completes and once draining begins; `/readyz` reports it.
    pub ready: Arc<AtomicBool>,
    /// Admission control: one permit per plan admitted (running or waiting for a
    /// worker). `try_acquire` failing means overload, answered 503 at once rather than
    /// queueing without bound.
    pub admission: Arc<Semaphore>,
    /// One permit per worker thread: caps the rollouts running on the blocking pool
    /// at the number of ONNX sessions per model, so none waits on a session lock.
    pub workers: Arc<Semaphore>,
    /// Largest step cap a request may ask for.
    pub max_steps: u32,
    /// Admission limit (for messages).
    pub max_in_flight: usize,
    /// Bearer tokens; `None` = authentication off.
    pub tokens: Option<Tokens>,
}

impl AppState {
    /// Whether the service should receive traffic.
    pub fn is_ready(&self) -> bool {
        self.ready.load(Ordering::SeqCst) && !self.registry.models.is_empty()
    }
}
