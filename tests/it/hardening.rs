//! The service against misbehaving clients and operators' expectations (issue
//! "Hardening"): bounded metrics labels, slow and idle connections, the connection cap,
//! timeouts that stop their rollout, load shedding that is counted, content
//! negotiation by q-value, oversized bodies refused before they are read, the bearer
//! scheme, security headers, bounded error details and start-up messages.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::atomic::Ordering;
use std::time::Duration;

use reqwest::StatusCode;
use sead_planner::policy::contract::PolicyMeta;
use sead_planner::policy::export::to_onnx;
use sead_planner::policy::network::{ActorCritic, NetShape};
use sead_planner::rng::Rng;
use sead_planner::sim::Scenario;
use serde_json::{json, Value};

use crate::api::{models_dir, nominal, post_with, problem, spawn_app, spawn_app_with};
use crate::helpers::ort_lib;

/// A raw TCP connection to the app.
fn connect(port: u16) -> TcpStream {
    let s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s
}

/// Whether the server closes `s` (a read sees end of file or a reset) before the
/// stream's read timeout.
fn closed_by_server(s: &mut TcpStream) -> bool {
    let mut buf = [0u8; 256];
    loop {
        match s.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => continue,
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => return true,
            Err(_) => return false,
        }
    }
}

/// One raw HTTP/1.1 exchange: writes `request`, returns what the server sent back
/// until it closed the connection or went quiet for two seconds.
pub fn raw_exchange(port: u16, request: &[u8]) -> String {
    let mut s = connect(port);
    s.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    s.write_all(request).unwrap();
    let mut out = Vec::new();
    let mut buf = [0u8; 4096];
    while let Ok(n) = s.read(&mut buf) {
        if n == 0 {
            break;
        }
        out.extend_from_slice(&buf[..n]);
    }
    String::from_utf8_lossy(&out).into_owned()
}

async fn metrics_text(app: &crate::api::TestApp) -> String {
    app.get("/metrics").await.text().await.unwrap()
}

#[tokio::test]
async fn metrics_labels_stay_bounded_whatever_the_method() {
    let app = spawn_app_with(|c| c.auth_token = Some("t".into())).await;
    for method in ["ZZZQ1", "ZZZQ2-LONG-METHOD-NAME", "GETX"] {
        let m = reqwest::Method::from_bytes(method.as_bytes()).unwrap();
        for path in ["/healthz", "/plan", "/nowhere"] {
            let r = app
                .client
                .request(m.clone(), format!("{}{path}", app.base))
                .send()
                .await
                .unwrap();
            assert!(
                r.status().is_client_error(),
                "{method} {path}: {}",
                r.status()
            );
        }
    }
    let text = metrics_text(&app).await;
    assert!(!text.contains("ZZZQ"), "a client's method is not a label");
    assert!(!text.contains("GETX"));
    assert!(text.contains(r#"method="other""#), "{text}");
    assert!(
        !text.contains("/nowhere"),
        "an unmatched path is not a label"
    );
}

// Blocking socket reads: the server needs threads of its own.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_connections_are_closed_after_the_idle_timeout() {
    let app = spawn_app_with(|c| {
        c.idle_timeout_s = 0.3;
        c.header_timeout_s = 60.0;
    })
    .await;
    // Nothing sent at all.
    let mut idle = connect(app.port);
    assert!(closed_by_server(&mut idle));
    // A keep-alive connection after its answer.
    let mut kept = connect(app.port);
    kept.write_all(b"GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n")
        .unwrap();
    let mut head = [0u8; 12];
    kept.read_exact(&mut head).unwrap();
    assert_eq!(&head, b"HTTP/1.1 200");
    assert!(closed_by_server(&mut kept));
    assert!(metrics_text(&app).await.contains(r#"reason="idle""#));
}

// Blocking socket reads: the server needs threads of its own.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_headers_are_closed_after_the_header_timeout() {
    let app = spawn_app_with(|c| {
        c.header_timeout_s = 0.3;
        c.idle_timeout_s = 60.0;
    })
    .await;
    let mut slow = connect(app.port);
    slow.write_all(b"POST /plan HTTP/1.1\r\nHost: t\r\nContent-Ty")
        .unwrap();
    assert!(
        closed_by_server(&mut slow),
        "a request whose headers never end is closed well before the idle timeout"
    );
    assert!(metrics_text(&app)
        .await
        .contains(r#"reason="slow_headers""#));
}

// Blocking socket reads: the server needs threads of its own.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn at_the_connection_cap_the_longest_idle_connection_makes_room() {
    let app = spawn_app_with(|c| {
        c.max_connections = 8;
        c.idle_timeout_s = 60.0;
        c.header_timeout_s = 60.0;
    })
    .await;
    // Twice the cap of connections that send nothing, or half a request.
    let mut hogs: Vec<TcpStream> = (0..16)
        .map(|i| {
            let mut s = connect(app.port);
            if i % 2 == 1 {
                s.write_all(b"GET /readyz HTTP/1.1\r\n").unwrap();
            }
            s
        })
        .collect();
    // A probe still gets in and is answered.
    let client = reqwest::Client::builder()
        .timeout(Duration::from_secs(5))
        .build()
        .unwrap();
    for _ in 0..3 {
        let r = client
            .get(format!("{}/readyz", app.base))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::OK);
    }
    // The oldest hogs were closed to make room.
    for h in hogs.iter_mut().take(4) {
        h.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        assert!(
            closed_by_server(h),
            "the longest-idle connections were evicted"
        );
    }
    assert!(metrics_text(&app).await.contains(r#"reason="evicted""#));
}

/// A model of `fighter-decoy` that flies both UAVs east at the minimum speed: the
/// fighter leaves the map after 1,200 steps, a long rollout whatever the machine.
pub fn loiter_model(dir: &std::path::Path) -> std::path::PathBuf {
    let sc = Scenario::fighter_decoy();
    let shape = NetShape {
        hidden: vec![8],
        shared: false,
    };
    let mut net = ActorCritic::new(
        sc.obs_dim(),
        sc.act_dim(),
        &shape,
        true,
        &mut Rng::seed_from_u64(1),
    );
    net.mu_head.w.iter_mut().for_each(|w| *w = 0.0);
    net.mu_head.b = vec![0.0, -10.0, 0.0, -10.0];
    let meta = PolicyMeta::for_scenario(&sc, "loiter", "test");
    let path = dir.join("loiter.onnx");
    std::fs::write(&path, to_onnx(&net, &meta)).unwrap();
    path
}

#[tokio::test]
async fn a_timed_out_plan_is_counted_and_its_rollout_stops() {
    let dir = tempfile::tempdir().unwrap();
    let model = loiter_model(dir.path());
    let app = spawn_app_with(|c| {
        c.models = vec![models_dir(), model.clone()];
        c.workers = 1;
        c.request_timeout_s = 0.002;
        c.max_steps = 5000;
    })
    .await;
    let mut body = nominal("fighter-decoy");
    body["model"] = json!("loiter");
    body["max_steps"] = json!(5000);
    let r = app.post_plan(&body).await;
    problem(r, StatusCode::REQUEST_TIMEOUT).await;
    // The rollout notices at its next step and frees the worker.
    let stats = &app.state.stats;
    for _ in 0..500 {
        if stats.plans_cancelled.load(Ordering::Relaxed) > 0 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert_eq!(stats.plans_cancelled.load(Ordering::Relaxed), 1);
    assert_eq!(stats.plans_completed.load(Ordering::Relaxed), 0);
    let text = metrics_text(&app).await;
    assert!(
        text.lines()
            .any(|l| l.starts_with("sead_http_requests_total")
                && l.contains(r#"route="/plan""#)
                && l.contains(r#"status="408""#)),
        "408s are counted: {text}"
    );
    assert!(text.contains("sead_plans_cancelled_total"));
}

#[tokio::test]
async fn load_shedding_is_counted() {
    let app = spawn_app_with(|c| {
        c.max_in_flight = 1;
        c.workers = 1;
    })
    .await;
    let mut tasks = Vec::new();
    for _ in 0..32 {
        let (client, url, body) = (
            app.client.clone(),
            format!("{}/plan", app.base),
            nominal("fighter-decoy"),
        );
        tasks.push(tokio::spawn(async move {
            client.post(url).json(&body).send().await.unwrap().status()
        }));
    }
    let mut shed = 0;
    for t in tasks {
        if t.await.unwrap() == StatusCode::SERVICE_UNAVAILABLE {
            shed += 1;
        }
    }
    assert!(shed > 0);
    let text = metrics_text(&app).await;
    let counted: f64 = text
        .lines()
        .find(|l| l.starts_with("sead_requests_shed_total"))
        .and_then(|l| l.split_whitespace().last())
        .and_then(|v| v.parse().ok())
        .expect("the shed counter");
    assert!(counted >= shed as f64, "{counted} counted, {shed} seen");
}

#[tokio::test]
async fn accept_is_negotiated_by_quality() {
    let app = spawn_app().await;
    let body = nominal("fighter-jammer");
    for (path, accept, status, media) in [
        ("/plan/render", "image/svg+xml;q=0", 406, ""),
        ("/plan/render", "*/*;q=0", 406, ""),
        (
            "/plan/render",
            "image/png;q=0.5, image/svg+xml;q=0.9",
            200,
            "image/svg+xml",
        ),
        (
            "/plan/render",
            "image/svg+xml;q=0.2, image/png",
            200,
            "image/png",
        ),
        (
            "/plan",
            "application/json;q=0.5, application/geo+json",
            422,
            "",
        ),
        (
            "/plan",
            "application/geo+json;q=0.5, application/json",
            200,
            "application/json",
        ),
        ("/plan", "text/csv", 406, ""),
    ] {
        let r = post_with(&app, path, Some(accept), &body).await;
        assert_eq!(r.status().as_u16(), status, "{path} {accept}");
        if status == 200 {
            assert_eq!(crate::api::content_type(&r), media, "{path} {accept}");
        } else if status == 422 {
            // GeoJSON was chosen: it asks for the origin.
            let v = problem(r, StatusCode::UNPROCESSABLE_ENTITY).await;
            assert_eq!(v["errors"][0]["field"], "origin");
        }
    }
}

// Blocking socket reads: the server needs threads of its own.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_oversized_declared_body_is_refused_before_it_is_read() {
    let app = spawn_app().await;
    let answer = raw_exchange(
        app.port,
        b"POST /plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n\
          Content-Length: 1000000000000\r\nExpect: 100-continue\r\n\r\n",
    );
    assert!(
        answer.starts_with("HTTP/1.1 413"),
        "413 at once, not 100 Continue or a timeout: {answer}"
    );
    assert!(answer.contains("application/problem+json"));
}

#[tokio::test]
async fn the_bearer_scheme_is_case_insensitive() {
    let app = spawn_app_with(|c| c.auth_token = Some("s3cret".into())).await;
    for value in [
        "Bearer s3cret",
        "bearer s3cret",
        "BEARER s3cret",
        "Bearer   s3cret",
    ] {
        let r = app
            .client
            .get(format!("{}/models", app.base))
            .header("authorization", value)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::OK, "{value}");
    }
    for value in ["Bearer", "Bearers3cret", "Basic s3cret", "bearer wrong"] {
        let r = app
            .client
            .get(format!("{}/models", app.base))
            .header("authorization", value)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::UNAUTHORIZED, "{value}");
    }
}

#[tokio::test]
async fn every_answer_carries_the_security_headers() {
    let app = spawn_app().await;
    let answers = [
        app.get("/healthz").await,
        app.get("/nowhere").await,
        app.post_plan(&nominal("fighter-decoy")).await,
        app.get("/docs/").await,
        app.get("/").await,
    ];
    for r in &answers {
        let h = r.headers();
        assert_eq!(h["x-content-type-options"], "nosniff", "{}", r.url());
        assert_eq!(h["referrer-policy"], "no-referrer", "{}", r.url());
    }
    let docs = &answers[3];
    let csp = docs.headers()["content-security-policy"].to_str().unwrap();
    assert!(csp.contains("frame-ancestors 'none'"), "{csp}");
    let page = &answers[4];
    let csp = page.headers()["content-security-policy"].to_str().unwrap();
    assert!(
        csp.contains("script-src 'self'"),
        "the page keeps its own policy: {csp}"
    );
}

#[tokio::test]
async fn error_details_do_not_echo_megabytes() {
    let app = spawn_app_with(|c| c.max_body_bytes = 12 << 20).await;
    let mut body = nominal("fighter-jammer");
    body["scenario"] = json!("x".repeat(10 << 20));
    let r = app.post_plan(&body).await;
    assert_eq!(r.status(), StatusCode::NOT_FOUND);
    let text = r.text().await.unwrap();
    assert!(text.len() < 2048, "{} bytes", text.len());
    let v: Value = serde_json::from_str(&text).unwrap();
    assert!(v["detail"].as_str().unwrap().ends_with('…'));
    // A flood of bad fields lists the first hundred and counts them all.
    let mut many = nominal("fighter-jammer");
    many["situation"]["uavs"] = json!(vec![json!({"x_km": -1.0, "y_km": 0.0}); 500]);
    let v = problem(app.post_plan(&many).await, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_eq!(v["errors"].as_array().unwrap().len(), 100);
    assert!(
        v["detail"]
            .as_str()
            .unwrap()
            .starts_with("501 fields are invalid"),
        "{v}"
    );
}

#[test]
fn start_up_errors_say_the_cause_once_and_name_the_library() {
    let bin = env!("CARGO_BIN_EXE_sead-planner");
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.onnx");
    std::fs::write(&bad, b"x").unwrap();
    let out = std::process::Command::new(bin)
        .args(["serve", "--addr", "127.0.0.1:0", "--models"])
        .arg(&bad)
        .env("SEAD_ORT_LIB", ort_lib())
        .env("SEAD_LOG_FORMAT", "human")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err.lines().last().unwrap();
    assert!(line.contains("bad.onnx"), "{line}");
    let mut parts: Vec<&str> = line.split(": ").collect();
    let n = parts.len();
    parts.sort();
    parts.dedup();
    assert_eq!(parts.len(), n, "no cause repeated: {line}");
    assert!(
        !err.contains('\u{1b}'),
        "no colour escapes into a pipe: {err}"
    );
    // A file that is not a shared library: the path and the loader's own reason.
    let out = std::process::Command::new(bin)
        .args(["check-model", "--ort-lib"])
        .arg(&bad)
        .arg(models_dir().join("fighter-jammer.onnx"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&bad.display().to_string()), "{err}");
    assert!(
        !err.contains("dlopen failed") && (err.contains("ELF") || err.contains("too short")),
        "the OS's reason: {err}"
    );
}

#[tokio::test]
async fn the_spec_says_what_the_server_accepts() {
    let spec: Value = spawn_app()
        .await
        .get("/openapi.json")
        .await
        .json()
        .await
        .unwrap();
    let request = &spec["components"]["schemas"]["PlanRequest"]["allOf"];
    let max_steps = &request[0]["properties"]["max_steps"];
    assert_eq!(max_steps["minimum"], 1, "{max_steps}");
    // The two choices the fields alone cannot state: situation xor state, and scenario
    // or model, each branch requiring its field.
    let required = |branches: &Value| -> Vec<String> {
        branches
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b["required"][0].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(required(&request[1]["oneOf"]), ["situation", "state"]);
    assert_eq!(required(&request[2]["anyOf"]), ["scenario", "model"]);
    let situation = &spec["components"]["schemas"]["SituationDto"]["properties"];
    // A strike package lists as many units as the limits `GET /scenarios` states allow.
    assert_eq!(situation["uavs"]["minItems"], 1, "{situation}");
    assert_eq!(
        situation["uavs"]["maxItems"], 22,
        "the engine's largest package"
    );
    assert_eq!(situation["sams"]["minItems"], 1, "{situation}");
    assert!(situation.get("map_size_km").is_some(), "{situation}");
}

/// JSON Schema's `integer` is a number with no fraction, `383.0` included: the server
/// accepts what the document promises, as the same plan, and refuses a fraction.
#[tokio::test]
async fn integral_numbers_are_integers() {
    let app = spawn_app().await;
    let with = |steps: Value| {
        let mut r = nominal("fighter-jammer");
        r["max_steps"] = steps;
        r["search"] = json!({"mode": "best", "candidates": 4.0, "iterations": 2});
        r
    };
    let answer = |r: reqwest::Response| async move {
        assert_eq!(r.status(), 200);
        let mut a: Value = r.json().await.unwrap();
        a["search"]["compute_ms"] = Value::Null; // the one part that is not the plan
        a
    };
    let whole = answer(app.post_plan(&with(json!(20))).await).await;
    let float = answer(app.post_plan(&with(json!(20.0))).await).await;
    assert!(float == whole, "20.0 plans as 20");
    for bad in [json!(20.5), json!(-1), json!(1e10)] {
        let p = problem(
            app.post_plan(&with(bad.clone())).await,
            StatusCode::UNPROCESSABLE_ENTITY,
        )
        .await;
        let detail = p["detail"].as_str().unwrap();
        assert!(
            detail.contains("max_steps: expected a whole number from 0 to 4294967295"),
            "{bad}: {detail}"
        );
    }
}
