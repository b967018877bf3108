//! The plan id: a hash of the canonical request and the model, so the same input gives
//! the same id, whether the units were given in km or in the degrees they convert to.

use sha2::{Digest, Sha256};

use super::request::PlanRequest;

/// The id of the plan that `request` asks of the model whose ONNX file has SHA-256
/// `model_sha256`: a hash of both, so the same input gives the same id.
pub fn plan_id(request: &PlanRequest, model_sha256: &str) -> String {
    let mut hasher = Sha256::new();
    // A struct of plain fields always serialises.
    hasher.update(serde_json::to_vec(request).unwrap_or_default());
    hasher.update(model_sha256.as_bytes());
    format!("{:x}", hasher.finalize())[..32].to_string()
}
