//! The policy contract end to end: export with known weights, the official ONNX
//! checker, loading through ort, equality with the Rust forward pass, refusals.

use sead_planner::policy::contract::{keys, PolicyMeta};
use sead_planner::policy::export::{inspect, to_onnx};
use sead_planner::policy::network::{ActorCritic, MeanHead, NetShape};
use sead_planner::policy::{ContractError, OnnxPolicy, RuntimeError};
use sead_planner::rng::Rng;
use sead_planner::sim::{ObsLayout, Scenario};

use crate::helpers::{ort_env, python};

/// A network with known (seeded) weights and non-trivial normalisation.
fn known_net(sc: &Scenario, shared: bool) -> ActorCritic {
    let mut rng = Rng::seed_from_u64(2024);
    let shape = NetShape {
        hidden: vec![64, 64],
        shared,
    };
    let mut net = ActorCritic::new(sc.obs_dim(), sc.act_dim(), &shape, true, &mut rng);
    // Larger head weights than the 0.01 init so the actions are far from zero.
    net.mu_head.w.iter_mut().for_each(|w| *w *= 100.0);
    for i in 0..net.obs_dim {
        net.obs_mean[i] = rng.range(-0.5, 0.5) as f32;
        net.obs_std[i] = rng.range(0.1, 2.0) as f32;
    }
    net.value_scale = 3.5;
    net.value_offset = -0.25;
    net
}

fn random_obs(n: usize, d: usize, seed: u64) -> Vec<f32> {
    let mut rng = Rng::seed_from_u64(seed);
    // Some values beyond the ±10 clip after normalisation.
    (0..n * d).map(|_| rng.range(-3.0, 3.0) as f32).collect()
}

fn check_with_onnx_checker(bytes: &[u8]) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.onnx");
    std::fs::write(&path, bytes).unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_onnx.py");
    let out = std::process::Command::new(python())
        .arg(script)
        .arg(&path)
        .output()
        .expect("python with the onnx package (run scripts/setup-python.sh)");
    assert!(
        out.status.success(),
        "onnx checker rejected the export:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn export_passes_the_onnx_checker_and_matches_the_rust_forward_pass() {
    for (sc, shared, head) in [
        (Scenario::fighter_jammer(), true, MeanHead::Tanh),
        (Scenario::fighter_decoy(), false, MeanHead::Tanh),
        (Scenario::fighter_jammer(), true, MeanHead::Linear),
    ] {
        let mut net = known_net(&sc, shared);
        net.mean_head = head;
        let meta = PolicyMeta::for_scenario(&sc, "known-weights", "fixture");
        let bytes = to_onnx(&net, &meta);
        check_with_onnx_checker(&bytes);
        let policy = OnnxPolicy::from_bytes(ort_env(), &bytes, "known-weights", 2).unwrap();
        assert_eq!(policy.meta(), &meta);
        for n in [1usize, 256] {
            let obs = random_obs(n, sc.obs_dim(), n as u64);
            let (action, value) = policy.infer(&obs).unwrap();
            let reference = net.forward(&obs);
            assert_eq!(action.len(), n * sc.act_dim());
            assert_eq!(value.len(), n);
            let da = action
                .iter()
                .zip(&reference.action)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            let dv = value
                .iter()
                .zip(&reference.value)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            assert!(
                da <= 1e-5,
                "{} {head:?} batch {n}: max |Δaction| = {da}",
                sc.name
            );
            assert!(
                dv <= 1e-5,
                "{} {head:?} batch {n}: max |Δvalue| = {dv}",
                sc.name
            );
            // The actions are not trivially zero: the test could fail.
            assert!(action.iter().any(|a| a.abs() > 0.1));
            // Either head keeps the action inside the layout's range; the linear head's
            // large weights reach the bounds, so its clip is exercised.
            assert!(action.iter().all(|a| (-1.0..=1.0).contains(a)));
            if head == MeanHead::Linear && n == 256 {
                assert!(action.iter().any(|a| a.abs() == 1.0));
            }
        }
    }
}

fn refusal(bytes: &[u8]) -> String {
    match OnnxPolicy::check(bytes, "bad.onnx") {
        Ok(_) => panic!("model accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn models_that_break_the_contract_are_refused_with_the_mismatch_named() {
    let sc = Scenario::fighter_jammer();
    let net = known_net(&sc, true);

    // Unknown observation layout version.
    let meta = PolicyMeta::for_scenario(&sc, "m", "fixture");
    let mut props: std::collections::BTreeMap<_, _> = meta.to_props().into_iter().collect();
    props.insert(keys::OBS_LAYOUT_VERSION.into(), "2".into());
    assert_eq!(
        PolicyMeta::from_props(&props),
        Err(ContractError::UnknownLayout {
            name: "markov".into(),
            version: 2
        })
    );

    // Metadata says the paper layout (6 features) but the graph takes 22.
    let mut paper = sc.clone();
    paper.observation = ObsLayout::Paper;
    let mut meta = PolicyMeta::for_scenario(&paper, "m", "fixture");
    let msg = refusal(&to_onnx(&net, &meta));
    assert!(
        msg.contains("input `obs` has shape") && msg.contains("[batch, 6]"),
        "{msg}"
    );

    // Declared obs_dim disagrees with the layout.
    meta.obs_dim = 22;
    let msg = refusal(&to_onnx(&net, &meta));
    assert!(
        msg.contains("sead.obs_dim is 22, but layout `paper` on scenario `fighter-jammer` needs 6"),
        "{msg}"
    );

    // Action layout of another scenario.
    let mut meta = PolicyMeta::for_scenario(&sc, "m", "fixture");
    meta.action_layout = "v1:fighter.heading,fighter.speed,decoy.heading,decoy.speed".into();
    let msg = refusal(&to_onnx(&net, &meta));
    assert!(
        msg.contains("action layout") && msg.contains("jammer.heading"),
        "{msg}"
    );

    // Unknown scenario; not ONNX at all.
    let mut meta = PolicyMeta::for_scenario(&sc, "m", "fixture");
    meta.scenario = "two-sams".into();
    assert!(refusal(&to_onnx(&net, &meta)).contains("scenario `two-sams` is unknown"));
    assert!(refusal(b"definitely not protobuf").contains("not a valid ONNX model"));

    // No metadata: the first missing key is named.
    let bare = sead_planner::policy::export::ModelInfo {
        props: Default::default(),
        inputs: vec![],
        outputs: vec![],
    };
    assert_eq!(
        PolicyMeta::from_props(&bare.props),
        Err(ContractError::MissingKey(keys::CONTRACT))
    );
    let info = inspect(&to_onnx(
        &net,
        &PolicyMeta::for_scenario(&sc, "m", "fixture"),
    ))
    .unwrap();
    assert_eq!(info.inputs[0].1, vec![None, Some(22)]);
}

#[test]
fn a_missing_runtime_library_is_a_clear_error() {
    let err =
        sead_planner::policy::init_runtime(std::path::Path::new("/nonexistent/libonnxruntime.so"))
            .unwrap_err();
    assert!(matches!(err, RuntimeError::LibraryMissing(_)));
    assert!(
        err.to_string().contains("scripts/fetch-onnxruntime.sh"),
        "{err}"
    );
}
