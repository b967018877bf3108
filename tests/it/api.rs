//! The planning service over real HTTP: the real server on a random port, the shipped
//! ONNX models through ort, the real simulator.

use std::time::Duration;

use reqwest::StatusCode;
use sead_planner::service::{Application, ServeConfig};
use serde_json::{json, Value};
use tokio::sync::oneshot;

use crate::helpers::ort_lib;

/// A running server and a client for it.
pub struct TestApp {
    pub base: String,
    pub port: u16,
    pub client: reqwest::Client,
    pub stop: Option<oneshot::Sender<()>>,
    pub handle: tokio::task::JoinHandle<std::io::Result<()>>,
    pub state: sead_planner::service::app::app_state::AppState,
}

impl TestApp {
    pub async fn post_plan(&self, body: &Value) -> reqwest::Response {
        self.client
            .post(format!("{}/plan", self.base))
            .json(body)
            .send()
            .await
            .unwrap()
    }
    pub async fn get(&self, path: &str) -> reqwest::Response {
        self.client
            .get(format!("{}{path}", self.base))
            .send()
            .await
            .unwrap()
    }
}

pub fn models_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models")
}

pub async fn spawn_app_with(f: impl FnOnce(&mut ServeConfig)) -> TestApp {
    let mut cfg = ServeConfig::with_models(vec![models_dir()]);
    cfg.ort_lib = Some(ort_lib());
    cfg.workers = 2;
    f(&mut cfg);
    let app = Application::build(cfg).await.expect("app builds");
    let port = app.port();
    let base = format!("http://127.0.0.1:{port}");
    let state = app.state().clone();
    let (tx, rx) = oneshot::channel::<()>();
    let handle = tokio::spawn(app.run(async {
        let _ = rx.await;
    }));
    TestApp {
        base,
        port,
        client: reqwest::Client::new(),
        stop: Some(tx),
        handle,
        state,
    }
}

pub async fn spawn_app() -> TestApp {
    spawn_app_with(|_| {}).await
}

pub fn nominal(scenario: &str) -> Value {
    json!({
        "scenario": scenario,
        "situation": {
            "uavs": [{"x_km": 40.0, "y_km": 40.0}, {"x_km": 30.0, "y_km": 30.0}],
            "sams": [{"x_km": 80.0, "y_km": 80.0}]
        }
    })
}

/// Scenario `name`'s entry in a `GET /scenarios` answer.
pub fn scenario_info(scenarios: &Value, name: &str) -> Value {
    scenarios["scenarios"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == name)
        .unwrap_or_else(|| panic!("no scenario {name}"))
        .clone()
}

/// The `field` of every entry of a problem's `errors`.
pub fn error_fields(problem: &Value) -> Vec<String> {
    problem["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["field"].as_str().unwrap().to_string())
        .collect()
}

pub async fn problem(resp: reqwest::Response, status: StatusCode) -> Value {
    assert_eq!(resp.status(), status);
    let ct = resp
        .headers()
        .get("content-type")
        .unwrap()
        .to_str()
        .unwrap()
        .to_string();
    assert!(
        ct.starts_with("application/problem+json"),
        "content type {ct}"
    );
    let v: Value = resp.json().await.unwrap();
    assert_eq!(v["status"], status.as_u16());
    assert!(v["type"]
        .as_str()
        .unwrap()
        .starts_with("urn:sead-planner:problem:"));
    assert!(!v["detail"].as_str().unwrap().is_empty());
    v
}

#[tokio::test]
async fn nominal_plans_succeed_for_both_scenarios_and_are_deterministic() {
    let app = spawn_app().await;
    for scenario in ["fighter-jammer", "fighter-decoy"] {
        let resp = app.post_plan(&nominal(scenario)).await;
        assert_eq!(resp.status(), StatusCode::OK, "{scenario}");
        let text = resp.text().await.unwrap();
        let plan: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(
            plan["outcome"]["status"], "success",
            "{scenario}: {}",
            plan["outcome"]
        );
        assert_eq!(plan["scenario"], scenario);
        assert_eq!(plan["model"]["name"], scenario);
        assert_eq!(plan["model"]["sha256"].as_str().unwrap().len(), 64);
        let steps = plan["steps"].as_u64().unwrap();
        assert_eq!(plan["decisions"].as_array().unwrap().len() as u64, steps);
        assert_eq!(plan["mission_time_s"].as_f64().unwrap(), steps as f64 * 4.0);
        let c = &plan["decisions"][0]["commands"][0];
        assert!((0.0..360.0).contains(&c["heading_compass_deg"].as_f64().unwrap()));
        assert!(
            c["speed_mps"].as_f64().unwrap() > 0.0 && c["speed_mps"].as_f64().unwrap() <= 250.0
        );
        assert!(plan["events"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["kind"] == "sam_destroyed"));
        let track = plan["trajectory"][0]["points"].as_array().unwrap();
        assert_eq!(track[0]["x_km"], 40.0);
        let wps = plan["waypoints"][0]["waypoints"].as_array().unwrap();
        assert!(wps.len() >= 2 && wps.len() <= track.len());
        assert_eq!(wps.last().unwrap()["x_km"], track.last().unwrap()["x_km"]);
        // Same input, same output, bit for bit.
        let again = app
            .post_plan(&nominal(scenario))
            .await
            .text()
            .await
            .unwrap();
        assert_eq!(text, again);
    }
}

#[tokio::test]
async fn every_error_class_answers_with_its_status_and_problem_shape() {
    let app = spawn_app_with(|c| {
        c.max_body_bytes = 4096;
        c.max_steps = 2000;
    })
    .await;
    let url = format!("{}/plan", app.base);
    // Malformed JSON → 400.
    let r = app
        .client
        .post(&url)
        .header("content-type", "application/json")
        .body("{\"scenario\": ")
        .send()
        .await
        .unwrap();
    problem(r, StatusCode::BAD_REQUEST).await;
    // Wrong content type → 415.
    let r = app
        .client
        .post(&url)
        .header("content-type", "text/plain")
        .body("hello")
        .send()
        .await
        .unwrap();
    problem(r, StatusCode::UNSUPPORTED_MEDIA_TYPE).await;
    // Wrong shape → 422.
    let r = app
        .post_plan(&json!({"scenario": "fighter-jammer", "situation": {"uavs": "no"}}))
        .await;
    problem(r, StatusCode::UNPROCESSABLE_ENTITY).await;
    // Invalid situation → 422 naming each field.
    let mut bad = nominal("fighter-jammer");
    bad["situation"]["uavs"][0] = json!({"x_km": 70.0, "y_km": 70.0});
    bad["situation"]["uavs"][1] = json!({"x_km": 130.0, "y_km": 5.0});
    bad["max_steps"] = json!(999999);
    let v = problem(app.post_plan(&bad).await, StatusCode::UNPROCESSABLE_ENTITY).await;
    let fields = error_fields(&v);
    for f in ["situation.uavs[0]", "situation.uavs[1]", "max_steps"] {
        assert!(fields.iter().any(|x| x == f), "{f} in {v}");
    }
    assert!(v["errors"].to_string().contains("inside its 40 km range"));
    // Wrong unit count → 422.
    let mut short = nominal("fighter-decoy");
    short["situation"]["uavs"] = json!([{"x_km": 40.0, "y_km": 40.0}]);
    let v = problem(
        app.post_plan(&short).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(
        v["errors"]
            .to_string()
            .contains("needs 2 UAVs (fighter, decoy)"),
        "{v}"
    );
    // Unknown scenario / model → 404.
    let mut unknown = nominal("two-sams");
    problem(app.post_plan(&unknown).await, StatusCode::NOT_FOUND).await;
    unknown["model"] = json!("nope");
    problem(app.post_plan(&unknown).await, StatusCode::NOT_FOUND).await;
    problem(app.get("/models/nope").await, StatusCode::NOT_FOUND).await;
    problem(app.get("/no/such/route").await, StatusCode::NOT_FOUND).await;
    // Body too large → 413.
    let big = format!(
        "{{\"scenario\": \"fighter-jammer\", \"pad\": \"{}\"}}",
        "x".repeat(8192)
    );
    let r = app
        .client
        .post(&url)
        .header("content-type", "application/json")
        .body(big)
        .send()
        .await
        .unwrap();
    problem(r, StatusCode::PAYLOAD_TOO_LARGE).await;
    // And the server is still fine.
    assert_eq!(
        app.post_plan(&nominal("fighter-jammer")).await.status(),
        StatusCode::OK
    );
}

#[tokio::test]
async fn overload_answers_503_with_retry_after() {
    let app = spawn_app_with(|c| {
        c.max_in_flight = 1;
        c.workers = 1;
    })
    .await;
    // Many concurrent plans against one admission slot: some must be shed.
    let mut tasks = Vec::new();
    for _ in 0..64 {
        let client = app.client.clone();
        let url = format!("{}/plan", app.base);
        let body = nominal("fighter-decoy");
        tasks.push(tokio::spawn(async move {
            client.post(url).json(&body).send().await.unwrap()
        }));
    }
    let mut ok = 0;
    let mut shed = 0;
    for t in tasks {
        let r = t.await.unwrap();
        match r.status() {
            StatusCode::OK => ok += 1,
            StatusCode::SERVICE_UNAVAILABLE => {
                assert_eq!(r.headers().get("retry-after").unwrap(), "1");
                problem(r, StatusCode::SERVICE_UNAVAILABLE).await;
                shed += 1;
            }
            s => panic!("unexpected {s}"),
        }
    }
    assert!(ok >= 1, "admitted plans are answered");
    assert!(
        shed >= 1,
        "overload is shed, not queued without bound ({ok} ok)"
    );
}

#[tokio::test]
async fn authentication_on_and_off() {
    let open = spawn_app().await;
    assert_eq!(open.get("/models").await.status(), StatusCode::OK);
    let app = spawn_app_with(|c| c.auth_token = Some("s3cret-token".into())).await;
    let r = app.get("/models").await;
    assert_eq!(
        r.headers().get("www-authenticate").unwrap(),
        "Bearer realm=\"sead-planner\""
    );
    problem(r, StatusCode::UNAUTHORIZED).await;
    let r = app
        .client
        .post(format!("{}/plan", app.base))
        .bearer_auth("wrong")
        .json(&nominal("fighter-jammer"))
        .send()
        .await
        .unwrap();
    problem(r, StatusCode::UNAUTHORIZED).await;
    let r = app
        .client
        .post(format!("{}/plan", app.base))
        .bearer_auth("s3cret-token")
        .json(&nominal("fighter-jammer"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    // The new planning routes are guarded too; the page itself is not (it asks for the
    // token).
    for path in ["/plan/render", "/plan?format=geojson"] {
        let r = app
            .client
            .post(format!("{}{path}", app.base))
            .json(&nominal("fighter-jammer"))
            .send()
            .await
            .unwrap();
        problem(r, StatusCode::UNAUTHORIZED).await;
    }
    problem(app.get("/scenarios").await, StatusCode::UNAUTHORIZED).await;
    assert_eq!(app.get("/").await.status(), StatusCode::OK);
    // Probes stay open.
    assert_eq!(app.get("/healthz").await.status(), StatusCode::OK);
    assert_eq!(app.get("/readyz").await.status(), StatusCode::OK);
    assert_eq!(app.get("/metrics").await.status(), StatusCode::OK);
}

#[tokio::test]
async fn the_named_baselines_are_served_beside_the_defaults_on_request() {
    // `models/baselines/` holds the defaults issue 25 replaced, renamed; a directory is
    // read without its subdirectories, so they are served only when named.
    let app =
        spawn_app_with(|c| c.models = vec![models_dir(), models_dir().join("baselines")]).await;
    let v: Value = app.get("/models").await.json().await.unwrap();
    let models = v["models"].as_array().unwrap();
    assert_eq!(models.len(), 10, "{v}");
    for (name, algorithm) in [
        ("fighter-jammer-clone", "ppo+bc"),
        ("fighter-decoy-clone", "ppo+bc"),
        ("fighter-jammer-fixed-wing-exit", "ppo+exit"),
        ("fighter-decoy-fixed-wing-exit", "ppo+exit"),
    ] {
        let m = models
            .iter()
            .find(|m| m["name"] == name)
            .unwrap_or_else(|| panic!("{name}: {v}"));
        assert_eq!(m["algorithm"], algorithm, "{m}");
        assert_eq!(m["default_for_scenario"], false, "{m}");
        let scenario = m["scenario"].as_str().unwrap();
        let mut body = nominal(scenario);
        body["model"] = json!(name);
        let plan: Value = app.post_plan(&body).await.json().await.unwrap();
        assert_eq!(plan["model"]["name"], name);
        assert_eq!(
            plan["outcome"]["status"], "success",
            "{name}: {}",
            plan["outcome"]
        );
    }
    // The defaults are still the learned ones.
    for m in models.iter().filter(|m| m["default_for_scenario"] == true) {
        assert_eq!(m["algorithm"], "ppo+improve", "{m}");
    }
    let only: Value = spawn_app().await.get("/models").await.json().await.unwrap();
    // The paper's four and the strike family's.
    assert_eq!(only["models"].as_array().unwrap().len(), 6, "{only}");
}

#[tokio::test]
async fn models_health_metrics_and_docs() {
    let app = spawn_app().await;
    let v: Value = app.get("/models").await.json().await.unwrap();
    let names: Vec<&str> = v["models"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert!(
        names.contains(&"fighter-jammer") && names.contains(&"fighter-decoy"),
        "{names:?}"
    );
    let m: Value = app
        .get("/models/fighter-jammer")
        .await
        .json()
        .await
        .unwrap();
    // The shipped default since issue 25: the rotation-free `ego` observation.
    assert_eq!(m["observation"], "ego/1");
    assert_eq!(m["obs_dim"], 24);
    assert_eq!(m["algorithm"], "ppo+improve");
    assert!(m["eval"]["sets"].is_array());
    let h: Value = app.get("/readyz").await.json().await.unwrap();
    assert_eq!(h["status"], "ready");
    app.post_plan(&nominal("fighter-jammer")).await;
    let text = app.get("/metrics").await.text().await.unwrap();
    assert!(text.contains("sead_plans_total"), "{text}");
    // Plans are counted by the outcome's status and failure reason, spelt as in the
    // JSON answer.
    assert!(
        text.lines().any(|l| l.starts_with("sead_plans_total")
            && l.contains(r#"outcome="success""#)
            && l.contains(r#"reason="""#)),
        "{text}"
    );
    assert!(text.contains("sead_http_request_duration_seconds"));
    let spec: Value = app.get("/openapi.json").await.json().await.unwrap();
    assert!(spec["paths"]["/plan"]["post"].is_object());
    let docs = app.get("/docs/").await;
    assert_eq!(docs.status(), StatusCode::OK);
    assert!(docs.text().await.unwrap().contains("swagger"));
}

#[tokio::test]
async fn the_committed_spec_matches_the_code() {
    let committed = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("openapi/openapi.json"),
    )
    .expect("openapi/openapi.json (regenerate: cargo run -- openapi > openapi/openapi.json)");
    assert!(
        committed == sead_planner::service::http::openapi::openapi_json(),
        "openapi/openapi.json is stale: regenerate with `cargo run -- openapi > openapi/openapi.json`"
    );
}

#[tokio::test]
async fn readiness_goes_false_during_shutdown_but_plans_are_served() {
    let mut app = spawn_app_with(|c| c.drain_s = 1.5).await;
    assert_eq!(app.get("/readyz").await.status(), StatusCode::OK);
    app.stop.take().unwrap().send(()).unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    problem(app.get("/readyz").await, StatusCode::SERVICE_UNAVAILABLE).await;
    assert_eq!(
        app.get("/healthz").await.status(),
        StatusCode::OK,
        "still alive while draining"
    );
    // Load balancers keep sending until they see the readiness fail: those plans are
    // still answered during the drain.
    let r = app.post_plan(&nominal("fighter-jammer")).await;
    assert_eq!(
        r.status(),
        StatusCode::OK,
        "plans are served while draining"
    );
    let done = tokio::time::timeout(Duration::from_secs(10), app.handle).await;
    assert!(done.is_ok(), "the server exits after draining");
    // Then the listener is closed.
    assert!(
        std::net::TcpStream::connect(("127.0.0.1", app.port)).is_err(),
        "no new connections after the drain"
    );
}

#[tokio::test]
async fn start_up_fails_fast_with_the_reason() {
    let mut cfg = ServeConfig::with_models(vec![models_dir()]);
    cfg.ort_lib = Some(ort_lib());
    cfg.models = vec!["/nonexistent/models".into()];
    let err = Application::build(cfg).await.err().unwrap();
    assert!(err.to_string().contains("does not exist"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("broken.onnx"), b"not a model").unwrap();
    let mut cfg = ServeConfig::with_models(vec![dir.path().to_path_buf()]);
    cfg.ort_lib = Some(ort_lib());
    let err = format!("{:#}", Application::build(cfg).await.err().unwrap());
    assert!(
        err.contains("broken.onnx") && err.contains("not a valid ONNX model"),
        "{err}"
    );
}

#[tokio::test]
async fn request_timeout_is_a_problem_408() {
    // A plan that cannot finish within the 5 ms timeout: the loitering test model flies
    // 1,200 steps before it leaves the map. (Ordinary plans queued behind one worker
    // no longer time out: the engine steps them together.)
    let dir = tempfile::tempdir().unwrap();
    let model = crate::hardening::loiter_model(dir.path());
    let app = spawn_app_with(|c| {
        c.models = vec![models_dir(), model.clone()];
        c.workers = 1;
        c.request_timeout_s = 0.005;
        c.max_steps = 5000;
    })
    .await;
    let mut body = nominal("fighter-decoy");
    body["model"] = json!("loiter");
    body["max_steps"] = json!(5000);
    let v = problem(app.post_plan(&body).await, StatusCode::REQUEST_TIMEOUT).await;
    assert_eq!(v["type"], "urn:sead-planner:problem:timeout");
}

#[tokio::test]
async fn sampled_plans_are_reproducible_by_seed() {
    let app = spawn_app().await;
    let mut body = nominal("fighter-jammer");
    body["deterministic"] = json!(false);
    body["seed"] = json!(7);
    let a = app.post_plan(&body).await.text().await.unwrap();
    let b = app.post_plan(&body).await.text().await.unwrap();
    assert_eq!(a, b, "same seed, same sampled plan");
    let plan: Value = serde_json::from_str(&a).unwrap();
    assert_eq!(plan["deterministic"], false);
    body["seed"] = json!(8);
    let c = app.post_plan(&body).await.text().await.unwrap();
    assert_ne!(a, c, "another seed, another sample");
    let det = app
        .post_plan(&nominal("fighter-jammer"))
        .await
        .text()
        .await
        .unwrap();
    assert_ne!(a, det);
    body["seed"] = json!(u64::MAX);
    let v = problem(app.post_plan(&body).await, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_eq!(v["errors"][0]["field"], "seed");
}

pub async fn post_with(
    app: &TestApp,
    path: &str,
    accept: Option<&str>,
    body: &Value,
) -> reqwest::Response {
    let mut r = app.client.post(format!("{}{path}", app.base)).json(body);
    if let Some(a) = accept {
        r = r.header("accept", a);
    }
    r.send().await.unwrap()
}

pub fn content_type(r: &reqwest::Response) -> String {
    r.headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default()
}

#[tokio::test]
async fn plan_render_gives_svg_png_or_406() {
    let app = spawn_app().await;
    for scenario in ["fighter-jammer", "fighter-decoy"] {
        let r = post_with(&app, "/plan/render", None, &nominal(scenario)).await;
        assert_eq!(r.status(), StatusCode::OK);
        assert_eq!(content_type(&r), "image/svg+xml");
        let svg = r.text().await.unwrap();
        resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default()).unwrap();
        assert_eq!(svg.matches("class=\"track\"").count(), 2);
        assert!(svg.contains("success after"));
        assert!(svg.contains(&format!("{scenario} — model {scenario}")));
    }
    // PNG on request; SVG wins when named first; */* means SVG.
    let r = post_with(
        &app,
        "/plan/render",
        Some("image/png"),
        &nominal("fighter-jammer"),
    )
    .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(content_type(&r), "image/png");
    let png = r.bytes().await.unwrap();
    let img = resvg::tiny_skia::Pixmap::decode_png(&png).unwrap();
    assert_eq!((img.width(), img.height()), (920, 720));
    for (accept, want) in [
        ("image/svg+xml, image/png", "image/svg+xml"),
        ("text/html, image/png;q=0.9", "image/png"),
        ("image/png;q=0, */*", "image/svg+xml"),
    ] {
        let r = post_with(
            &app,
            "/plan/render",
            Some(accept),
            &nominal("fighter-decoy"),
        )
        .await;
        assert_eq!(content_type(&r), want, "Accept: {accept}");
    }
    let v = problem(
        post_with(
            &app,
            "/plan/render",
            Some("application/pdf"),
            &nominal("fighter-jammer"),
        )
        .await,
        StatusCode::NOT_ACCEPTABLE,
    )
    .await;
    assert!(v["detail"].as_str().unwrap().contains("image/png"));
    // Bad situations get the same 422 as /plan.
    let mut bad = nominal("fighter-jammer");
    bad["situation"]["uavs"][0] = json!({"x_km": 75.0, "y_km": 75.0});
    let v = problem(
        post_with(&app, "/plan/render", None, &bad).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(v["errors"][0]["field"], "situation.uavs[0]");
}

#[tokio::test]
async fn geojson_plans_for_both_scenarios() {
    let app = spawn_app().await;
    for scenario in ["fighter-jammer", "fighter-decoy"] {
        let mut body = nominal(scenario);
        body["origin"] = json!({"lat_deg": 54.3, "lon_deg": 10.1});
        let r = post_with(&app, "/plan?format=geojson", None, &body).await;
        assert_eq!(r.status(), StatusCode::OK);
        assert_eq!(content_type(&r), "application/geo+json");
        let text = r.text().await.unwrap();
        let doc: Value = serde_json::from_str(&text).unwrap();
        let features = crate::render::check_rfc7946(&doc, 54.3, 10.1);
        assert_eq!(doc["scenario"], scenario);
        // One vocabulary: the same outcome object as the JSON answer's.
        assert_eq!(doc["outcome"]["status"], "success");
        let tracks = features
            .iter()
            .filter(|f| f["properties"]["feature"] == "track")
            .count();
        assert_eq!(tracks, 2);
        // The JSON plan of the same request has the same id; Accept works as the query.
        let plan: Value = app.post_plan(&body).await.json().await.unwrap();
        assert_eq!(plan["plan_id"], doc["plan_id"]);
        assert_eq!(plan["outcome"], doc["outcome"]);
        let again = post_with(&app, "/plan", Some("application/geo+json"), &body).await;
        assert_eq!(content_type(&again), "application/geo+json");
        assert_eq!(again.text().await.unwrap(), text, "deterministic");
    }
    // No origin, a bad origin, an unknown format.
    let v = problem(
        post_with(
            &app,
            "/plan?format=geojson",
            None,
            &nominal("fighter-decoy"),
        )
        .await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(v["errors"][0]["field"], "origin");
    let mut body = nominal("fighter-decoy");
    body["origin"] = json!({"lat_deg": 89.0, "lon_deg": -200.0});
    let v = problem(
        post_with(&app, "/plan", None, &body).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    let fields = error_fields(&v);
    assert_eq!(fields, ["origin.lat_deg", "origin.lon_deg"]);
    let v = problem(
        post_with(&app, "/plan?format=kml", None, &nominal("fighter-decoy")).await,
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert!(v["detail"].as_str().unwrap().contains("kml"));
}

#[tokio::test]
async fn scenarios_and_the_planning_page() {
    let app = spawn_app().await;
    let list: Value = app.get("/scenarios").await.json().await.unwrap();
    let scenarios = list["scenarios"].as_array().unwrap();
    let names: Vec<&str> = scenarios
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "fighter-decoy",
            "fighter-decoy-fixed-wing",
            "fighter-jammer",
            "fighter-jammer-fixed-wing",
            "strike",
            "strike-fixed-wing"
        ]
    );
    let fj = &scenarios[2];
    assert!(fj.get("flight").is_none(), "the paper's kinematics: {fj}");
    assert_eq!(fj["reengage_s"], 40.0);
    assert_eq!(
        scenarios[3]["flight"],
        json!({"max_bank_deg": 60.0, "min_speed_mps": 80.0, "max_accel_mps2": 5.0, "start_speed_mps": 150.0})
    );
    assert_eq!(fj["sams"][0]["range_km"], 40.0);
    assert_eq!(fj["sams"][0]["jammed_range_km"], 25.0);
    assert_eq!(fj["uavs"][1]["role"], "jammer");
    assert_eq!(
        fj["uavs"][1]["nominal_start"],
        json!({"x_km": 30.0, "y_km": 30.0})
    );
    // The page and every asset it names come from the binary; nothing from elsewhere.
    let r = app.get("/").await;
    assert_eq!(r.status(), StatusCode::OK);
    assert!(content_type(&r).starts_with("text/html"));
    assert!(r.headers()["content-security-policy"]
        .to_str()
        .unwrap()
        .contains("default-src 'self'"));
    let html = r.text().await.unwrap();
    let mut assets = Vec::new();
    for attr in ["src=\"", "href=\""] {
        for part in html.split(attr).skip(1) {
            let url = &part[..part.find('"').unwrap()];
            assert!(!url.contains("://"), "external reference {url}");
            if url.starts_with("/assets/") {
                assets.push(url.to_string());
            }
        }
    }
    assert_eq!(assets.len(), 2, "{assets:?}");
    for a in assets {
        let r = app.get(&a).await;
        assert_eq!(r.status(), StatusCode::OK, "{a}");
        // (The SVG namespace is a name, not a fetch.)
        let body = r
            .text()
            .await
            .unwrap()
            .replace("http://www.w3.org/2000/svg", "");
        assert!(
            !body.contains("http://") && !body.contains("https://"),
            "{a} names an outside URL"
        );
    }
    problem(app.get("/assets/nope.js").await, StatusCode::NOT_FOUND).await;
}

#[tokio::test]
async fn events_carry_where_they_happened() {
    let app = spawn_app().await;
    let mut body = nominal("fighter-jammer");
    let plan: Value = app.post_plan(&body).await.json().await.unwrap();
    let events = plan["events"].as_array().unwrap();
    let point = |uav: usize, step: u64| {
        let p = &plan["trajectory"][uav]["points"][step as usize];
        (p["x_km"].as_f64().unwrap(), p["y_km"].as_f64().unwrap())
    };
    let at = |e: &Value| (e["x_km"].as_f64().unwrap(), e["y_km"].as_f64().unwrap());
    let jam = events.iter().find(|e| e["kind"] == "jamming_on").unwrap();
    assert_eq!(
        at(jam),
        point(1, jam["step"].as_u64().unwrap()),
        "at the jammer"
    );
    let kill = events
        .iter()
        .find(|e| e["kind"] == "sam_destroyed")
        .unwrap();
    assert_eq!(at(kill), (80.0, 80.0), "at the SAM");
    assert!(kill.get("lat_deg").is_none(), "no origin, no latitude");
    // With an origin, each event is placed on the Earth as the GeoJSON places it.
    body["origin"] = json!({"lat_deg": 54.3, "lon_deg": 10.1});
    let plan: Value = app.post_plan(&body).await.json().await.unwrap();
    let doc: Value = post_with(&app, "/plan?format=geojson", None, &body)
        .await
        .json()
        .await
        .unwrap();
    let kill = plan["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == "sam_destroyed")
        .unwrap();
    let marker = doc["features"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["properties"]["kind"] == "sam_destroyed")
        .unwrap();
    assert_eq!(
        marker["geometry"]["coordinates"],
        json!([kill["lon_deg"], kill["lat_deg"]])
    );
}

/// `simulate --json` prints exactly the answer of `POST /plan` for the same situation.
#[tokio::test]
async fn simulate_json_is_the_plan_answer() {
    let app = spawn_app().await;
    let dir = tempfile::tempdir().unwrap();
    for (scenario, uavs, sams) in [
        (
            "fighter-jammer",
            [[12.5, 20.25], [30.0, 7.0]],
            [[71.5, 66.0]],
        ),
        (
            "fighter-decoy",
            [[40.0, 40.0], [30.0, 30.0]],
            [[80.0, 80.0]],
        ),
    ] {
        let file = dir.path().join(format!("{scenario}.json"));
        std::fs::write(&file, json!({"uavs": uavs, "sams": sams}).to_string()).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_sead-planner"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .env("SEAD_ORT_LIB", ort_lib())
            .args(["simulate", "--scenario", scenario, "--json", "--situation"])
            .arg(&file)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let cli: Value = serde_json::from_slice(&out.stdout).unwrap();
        let pos = |p: &[f64; 2]| json!({"x_km": p[0], "y_km": p[1]});
        let body = json!({"scenario": scenario, "situation": {
            "uavs": uavs.iter().map(pos).collect::<Vec<_>>(),
            "sams": sams.iter().map(pos).collect::<Vec<_>>()}});
        let served: Value = app.post_plan(&body).await.json().await.unwrap();
        assert_eq!(cli, served, "{scenario}");
    }
}

#[tokio::test]
async fn every_schema_example_uses_the_schema_s_own_fields() {
    // An example that names a field the schema does not have (or lacks one it requires)
    // is stale: a renamed field left behind in the documentation.
    let spec: serde_json::Value =
        serde_json::from_str(&sead_planner::service::http::openapi::openapi_json()).unwrap();
    let schemas = spec["components"]["schemas"].as_object().unwrap();
    let mut checked = 0;
    for (name, schema) in schemas {
        let (Some(example), Some(props)) = (
            schema["example"].as_object(),
            schema["properties"].as_object(),
        ) else {
            continue;
        };
        for key in example.keys() {
            assert!(
                props.contains_key(key),
                "{name}'s example has `{key}`, which {name} has not"
            );
        }
        for req in schema["required"].as_array().into_iter().flatten() {
            let req = req.as_str().unwrap();
            assert!(
                example.contains_key(req),
                "{name}'s example lacks the required `{req}`"
            );
        }
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} examples checked");
    // The plan's example is an answer this build can read.
    let example = schemas["PlanResponse"]["example"].clone();
    let plan: sead_planner::api::PlanResponse = serde_json::from_value(example).unwrap();
    assert_eq!(
        plan.schema_version,
        sead_planner::api::plan::PLAN_SCHEMA_VERSION
    );
}

/// The `curl … -d '{…}'` requests of the README's shell blocks: (path with query, body).
fn readme_requests(readme: &str) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    for block in readme.split("```sh\n").skip(1) {
        let block = block.split("```").next().unwrap_or_default();
        for part in block.split("curl ").skip(1) {
            let Some(path) = part
                .split_whitespace()
                .find_map(|w| w.trim_matches('\'').strip_prefix("localhost:8080"))
            else {
                continue;
            };
            let Some(body) = part.split("-d '").nth(1).and_then(|b| b.split('\'').next()) else {
                continue; // `-d @file`
            };
            out.push((path.to_string(), serde_json::from_str(body).expect(body)));
        }
    }
    out
}

/// `shown` is `real` where it says anything: arrays may end early with a `"…"` string.
fn shown_in(shown: &Value, real: &Value, at: &str) {
    match (shown, real) {
        (Value::Object(s), Value::Object(r)) => {
            for (k, v) in s {
                let r = r
                    .get(k)
                    .unwrap_or_else(|| panic!("{at}.{k} is not in the answer"));
                shown_in(v, r, &format!("{at}.{k}"));
            }
        }
        (Value::Array(s), Value::Array(r)) => {
            for (i, v) in s.iter().enumerate() {
                if v.as_str().is_some_and(|t| t.starts_with('…')) {
                    continue;
                }
                shown_in(v, &r[i], &format!("{at}[{i}]"));
            }
        }
        _ => assert_eq!(shown, real, "{at}"),
    }
}

#[tokio::test]
async fn the_readme_examples_are_what_the_service_does() {
    let readme =
        std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
            .unwrap();
    let app = spawn_app().await;
    let requests = readme_requests(&readme);
    assert!(requests.len() >= 4, "{requests:?}");
    for (path, body) in &requests {
        let r = post_with(&app, path, None, body).await;
        assert_eq!(r.status(), StatusCode::OK, "README's {path} {body}");
    }
    // The answer shown after the first request is that request's real answer.
    let shown = readme
        .split("```json\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .unwrap();
    let shown: Value = serde_json::from_str(shown).unwrap();
    let real: Value = app.post_plan(&requests[0].1).await.json().await.unwrap();
    shown_in(&shown, &real, "answer");
}
