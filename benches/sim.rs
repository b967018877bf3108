//! Criterion benchmarks of the simulator (single and vectorised env steps) and of policy
//! inference per step (ONNX Runtime through ort at batch 1 and 256, and the Rust
//! reference forward pass), of whole nominal plans, and of drawing them (SVG, PNG) and
//! turning them into GeoJSON. Numbers go to docs/benchmarks.md.
//!
//! Run: `scripts/fetch-onnxruntime.sh && cargo bench --bench sim`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sead_planner::api::PlanGeoJson;
use sead_planner::policy::contract::PolicyMeta;
use sead_planner::policy::export::to_onnx;
use sead_planner::policy::network::{ActorCritic, NetShape};
use sead_planner::policy::{init_runtime, OnnxPolicy};
use sead_planner::rng::Rng;
use sead_planner::sim::{Env, Mission, Scenario, VecEnv};

/// The ONNX Runtime environment: `SEAD_ORT_LIB`, else the fetch script's location.
fn ort_env() -> &'static ort::environment::Environment {
    let lib = std::env::var_os("SEAD_ORT_LIB")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join(".cache/onnxruntime/libonnxruntime.so")
        });
    init_runtime(&lib).expect("run scripts/fetch-onnxruntime.sh")
}

/// A shipped model, `models/<name>.onnx`.
fn shipped(env: &'static ort::environment::Environment, name: &str) -> OnnxPolicy {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("models/{name}.onnx"));
    OnnxPolicy::load(env, &path, 1).unwrap()
}

fn env_steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("env");
    for sc in [Scenario::fighter_jammer(), Scenario::fighter_decoy()] {
        let mut env = Env::new(sc.clone()).unwrap();
        env.reset(Some(1));
        // A slow orbit: never terminates, exercises every rule each step.
        let action = vec![0.3f32, -1.0, -0.7, -1.0];
        g.throughput(Throughput::Elements(1));
        g.bench_function(format!("step/{}", sc.name), |b| {
            b.iter(|| {
                let r = env.step(black_box(&action)).unwrap();
                if r.terminated || r.truncated {
                    env.reset(None);
                }
                r.reward
            })
        });
        let n = 64;
        let mut venv = VecEnv::new(&sc, n).unwrap();
        venv.reset(1);
        let actions: Vec<f32> = (0..n).flat_map(|_| action.clone()).collect();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("vec_step_64/{}", sc.name), |b| {
            b.iter(|| venv.step(black_box(&actions)).unwrap().rewards.len())
        });
    }
    g.finish();
}

fn inference(c: &mut Criterion) {
    let sc = Scenario::fighter_jammer();
    let net = ActorCritic::new(
        sc.obs_dim(),
        sc.act_dim(),
        &NetShape::default(),
        true,
        &mut Rng::seed_from_u64(3),
    );
    let bytes = to_onnx(&net, &PolicyMeta::for_scenario(&sc, "bench", "fixture"));
    let env = ort_env();
    let policy = OnnxPolicy::from_bytes(env, &bytes, "bench", 1).unwrap();
    let mut rng = Rng::seed_from_u64(9);
    let mut g = c.benchmark_group("inference");
    for n in [1usize, 16, 64, 256] {
        let obs: Vec<f32> = (0..n * sc.obs_dim())
            .map(|_| rng.range(-1.0, 1.0) as f32)
            .collect();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("ort/batch_{n}"), |b| {
            b.iter(|| policy.infer(black_box(&obs)).unwrap().1[0])
        });
        g.bench_function(format!("rust_forward/batch_{n}"), |b| {
            b.iter(|| net.forward(black_box(&obs)).value[0])
        });
    }
    g.finish();
}

fn plans(c: &mut Criterion) {
    use sead_planner::planner::{plan, Scripted};
    use sead_planner::sim::Situation;
    let env = ort_env();
    let mut g = c.benchmark_group("plan");
    for name in ["fighter-jammer", "fighter-decoy"] {
        let policy = shipped(env, name);
        let sc = policy.scenario().clone();
        let situation = Situation::nominal(&sc);
        let steps = plan(&sc, &situation, &policy).unwrap().steps;
        eprintln!("plan/{name}: nominal plan has {steps} steps");
        g.bench_function(format!("onnx_nominal/{name}"), |b| {
            b.iter(|| plan(&sc, black_box(&situation), &policy).unwrap().steps)
        });
        g.bench_function(format!("scripted_nominal/{name}"), |b| {
            b.iter(|| plan(&sc, black_box(&situation), &Scripted).unwrap().steps)
        });
        // The pictures and GeoJSON of the nominal plan (POST /plan/render, ?format=geojson).
        let p = plan(&sc, &situation, &policy).unwrap();
        let mission = Mission::new(sc.clone(), situation.clone()).unwrap();
        let svg = sead_planner::render::plan_svg(&mission, &p, name);
        g.bench_function(format!("svg_nominal/{name}"), |b| {
            b.iter(|| sead_planner::render::plan_svg(black_box(&mission), &p, name).len())
        });
        g.bench_function(format!("png_nominal/{name}"), |b| {
            b.iter(|| {
                sead_planner::render::svg_to_png(black_box(&svg))
                    .unwrap()
                    .len()
            })
        });
        let origin = sead_planner::geo::GeoOrigin::new(54.3, 10.1).unwrap();
        g.bench_function(format!("geojson_nominal/{name}"), |b| {
            b.iter(|| {
                let doc = PlanGeoJson::new(black_box(&mission), &p, origin, None, "id");
                serde_json::to_string(&doc).unwrap().len()
            })
        });
    }
    g.finish();
}

/// The batched engine against one rollout at a time, and a search at the default
/// budget from a start the shipped model's deterministic rollout fails.
fn search(c: &mut Criterion) {
    use sead_planner::planner::search::{plan_with_search, SearchOptions};
    use sead_planner::planner::{plan_mission, Cancel};
    use sead_planner::planner::{run_lockstep, Horizon};
    use sead_planner::sim::{Mission, Situation};
    let env = ort_env();
    let policy = shipped(env, "fighter-jammer");
    let sc = policy.scenario().clone();
    let mission = Mission::new(sc.clone(), Situation::nominal(&sc)).unwrap();
    let cancel = Cancel::new();
    let mut g = c.benchmark_group("search");
    for k in [16usize, 64, 256] {
        g.throughput(Throughput::Elements(k as u64));
        g.bench_function(format!("lockstep_{k}/fighter-jammer"), |b| {
            b.iter(|| {
                let starts = (0..k)
                    .map(|_| {
                        let (e, o, _) = Env::start(&mission);
                        (e, o)
                    })
                    .collect();
                run_lockstep(
                    starts,
                    &policy,
                    &mut |_, _, _| {},
                    Horizon::Episode,
                    &cancel,
                )
                .unwrap()
                .len()
            })
        });
        g.bench_function(format!("sequential_{k}/fighter-jammer"), |b| {
            b.iter(|| {
                (0..k)
                    .map(|_| plan_mission(&mission, &policy).unwrap().steps)
                    .sum::<u32>()
            })
        });
    }
    // The first start of the trainer's evaluation set that the shipped model fails.
    let failing = sead_planner::evaluation::eval_sets(
        &sc,
        1000,
        sead_planner::evaluation::TRAINING_EVAL_SEED,
    )[1]
    .situations
    .iter()
    .map(|s| Mission::new(sc.clone(), s.clone()).unwrap())
    .find(|m| !plan_mission(m, &policy).unwrap().outcome.is_success());
    if let Some(m) = failing {
        let log_std = policy.meta().log_std.clone();
        g.throughput(Throughput::Elements(1));
        g.bench_function("auto_default_budget/fighter-jammer-failing-start", |b| {
            b.iter(|| {
                plan_with_search(
                    &m,
                    &policy,
                    log_std.as_deref(),
                    &SearchOptions::default(),
                    &cancel,
                )
                .unwrap()
                .plan
                .steps
            })
        });
    }
    g.finish();
}

/// Whole plans through the service's engine: N nominal fighter-jammer plans in flight
/// at once on one engine thread (batched), against one at a time.
fn engine(c: &mut Criterion) {
    use sead_planner::planner::search::{Actions, JobExtras, SearchJob, SearchOptions};
    use sead_planner::planner::Cancel;
    use sead_planner::service::compute::batch_engine::{Engine, EngineConfig};
    use sead_planner::sim::{Mission, Situation};
    use std::sync::Arc;
    let env = ort_env();
    let policy = Arc::new(shipped(env, "fighter-jammer"));
    let sc = policy.scenario().clone();
    let mission = Mission::new(sc.clone(), Situation::nominal(&sc)).unwrap();
    let engine = Engine::start(
        EngineConfig {
            threads: 1,
            max_batch: 1024,
            batch_wait: std::time::Duration::ZERO,
        },
        Arc::default(),
    )
    .unwrap();
    let job = || {
        SearchJob::new(
            mission.clone(),
            policy.meta().log_std.clone(),
            Actions::Mean(SearchOptions::default()),
            JobExtras::default(),
            Cancel::new(),
        )
    };
    let mut g = c.benchmark_group("engine");
    g.bench_function("job_driven_alone/fighter-jammer", |b| {
        b.iter(|| {
            let mut j = job();
            sead_planner::planner::drive(&mut j, policy.as_ref()).unwrap();
            j.into_result().unwrap().0.plan.steps
        })
    });
    for n in [1usize, 16, 64] {
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("plans_in_flight_{n}/fighter-jammer"), |b| {
            b.iter(|| {
                let rx: Vec<_> = (0..n)
                    .map(|_| engine.submit(job(), policy.clone()))
                    .collect();
                rx.into_iter()
                    .map(|r| r.blocking_recv().unwrap().unwrap().0.plan.steps)
                    .sum::<u32>()
            })
        });
    }
    g.finish();
}

/// Where a `POST /plan` request's CPU goes around the rollout, for the nominal
/// fighter-jammer situation: parsing the body, checking it into a mission, the plan id,
/// building the answer and serialising it (whole, and with `omit`).
fn request(c: &mut Criterion) {
    use sead_planner::api::plan::{
        plan_id, AnswerPart, ModelRef, Placement, PlanRequest, PlanResponse,
    };
    use sead_planner::planner::search::{plan_with_search, SearchOptions};
    use sead_planner::planner::Cancel;
    use sead_planner::sim::Mission;
    let env = ort_env();
    let policy = shipped(env, "fighter-jammer");
    let sc = policy.scenario().clone();
    let body = br#"{"scenario":"fighter-jammer","situation":{"uavs":[{"x_km":40,"y_km":40},{"x_km":30,"y_km":30}],"sams":[{"x_km":80,"y_km":80}]}}"#;
    let req: PlanRequest = serde_json::from_slice(body).unwrap();
    let start = req.situation.clone().unwrap();
    let situation = start.to_map(None, sc.map_size_km).unwrap().0;
    let mission = Mission::new(sc.clone(), situation).unwrap();
    let searched = plan_with_search(
        &mission,
        &policy,
        policy.meta().log_std.as_deref(),
        &SearchOptions::default(),
        &Cancel::new(),
    )
    .unwrap();
    let model = ModelRef::of(&policy);
    let mut g = c.benchmark_group("request");
    g.bench_function("parse/fighter-jammer", |b| {
        b.iter(|| serde_json::from_slice::<PlanRequest>(black_box(body)).unwrap())
    });
    g.bench_function("mission/fighter-jammer", |b| {
        b.iter(|| {
            let s = black_box(&start).to_map(None, sc.map_size_km).unwrap().0;
            Mission::new(sc.clone(), s).unwrap()
        })
    });
    g.bench_function("plan_id/fighter-jammer", |b| {
        b.iter(|| plan_id(black_box(&req), policy.sha256()))
    });
    let answer = |omit: &[AnswerPart]| {
        PlanResponse::without(
            "id".into(),
            &mission,
            model.clone(),
            true,
            &searched,
            &Placement::default(),
            omit,
        )
    };
    g.bench_function("answer_build/fighter-jammer", |b| b.iter(|| answer(&[])));
    let whole = answer(&[]);
    eprintln!(
        "request: the whole answer is {} bytes",
        serde_json::to_vec(&whole).unwrap().len()
    );
    g.bench_function("answer_serialise/fighter-jammer", |b| {
        b.iter(|| serde_json::to_vec(black_box(&whole)).unwrap().len())
    });
    let omit = [AnswerPart::Decisions, AnswerPart::Trajectory];
    let small = answer(&omit);
    eprintln!(
        "request: without decisions and trajectory it is {} bytes",
        serde_json::to_vec(&small).unwrap().len()
    );
    g.bench_function("answer_omit_decisions_trajectory/fighter-jammer", |b| {
        b.iter(|| serde_json::to_vec(&answer(black_box(&omit))).unwrap().len())
    });
    g.finish();
}

criterion_group!(benches, env_steps, inference, plans, search, engine, request);
criterion_main!(benches);
