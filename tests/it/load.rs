//! The same plan under any load, and the last protocol gaps (issue "Same plan under any
//! load"): a search's budget is work, never time, so its plan does not depend on the
//! threads, the batching or the requests beside it; slow bodies time out and make room
//! at the connection cap; probes have a listener of their own; hyper's own errors are
//! problem details; unknown codings are refused; SIGHUP reloads the tokens; a client
//! that hangs up never ends the service; ONNX
//! Runtime writes nothing under the home; the engine's gauge is summed over its threads.

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use reqwest::StatusCode;
use serde_json::{json, Value};

use crate::api::{models_dir, nominal, problem, spawn_app, spawn_app_with, TestApp};
use crate::hardening::{loiter_model, raw_exchange};
use crate::helpers::ort_lib;

/// A plan's answer with the one part that may differ between identical requests (the
/// search's wall time) taken out.
fn without_time(mut v: Value) -> Value {
    if let Some(s) = v.get_mut("search").and_then(Value::as_object_mut) {
        s.remove("compute_ms");
    }
    v
}

/// A small maximal-style search on the fixed-wing decoy mission (the issue's
/// reproducer, scaled to a debug build).
fn search_request(seed: u64) -> Value {
    let mut body = nominal("fighter-decoy-fixed-wing");
    body["search"] = json!({"mode": "best", "candidates": 32, "iterations": 6, "seed": seed});
    body
}

async fn answers(app: &TestApp, body: &Value, copies: usize) -> Vec<(StatusCode, Value)> {
    let tasks: Vec<_> = (0..copies)
        .map(|_| {
            let (client, url, body) = (
                app.client.clone(),
                format!("{}/plan", app.base),
                body.clone(),
            );
            tokio::spawn(async move {
                let r = client.post(url).json(&body).send().await.unwrap();
                (r.status(), r.json::<Value>().await.unwrap())
            })
        })
        .collect();
    let mut out = Vec::new();
    for t in tasks {
        let (status, v) = t.await.unwrap();
        out.push((status, without_time(v)));
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_search_gives_one_plan_whatever_the_threads_and_the_load() {
    // A step budget small enough to cut the search short part-way, and none.
    for budget in [4_000u64, 0] {
        let one = spawn_app_with(|c| {
            c.workers = 1;
            c.max_search_steps = budget;
        })
        .await;
        let two = spawn_app_with(|c| {
            c.workers = 2;
            c.max_search_steps = budget;
            c.max_batch = 7;
        })
        .await;
        let body = search_request(5);
        let alone = answers(&one, &body, 1).await.remove(0);
        assert_eq!(alone.0, StatusCode::OK, "budget {budget}");
        let search = &alone.1["search"];
        assert_eq!(
            search["cut_short"],
            json!(budget > 0),
            "budget {budget}: {search}"
        );
        if budget > 0 {
            let iterations = search["iterations"].as_u64().unwrap();
            assert!(
                (1..6).contains(&iterations),
                "a budget of {budget} steps stops the search part-way: {search}"
            );
        }
        // Beside other searches, other seeds and plain plans, on another thread count
        // and batch size: the same answer, byte for byte.
        let mut crowd = Vec::new();
        for seed in 0..3 {
            let (client, url, other) = (
                two.client.clone(),
                format!("{}/plan", two.base),
                search_request(seed),
            );
            crowd.push(tokio::spawn(async move {
                client.post(url).json(&other).send().await.unwrap().status()
            }));
        }
        let loaded = answers(&two, &body, 4).await;
        for t in crowd {
            assert_eq!(t.await.unwrap(), StatusCode::OK);
        }
        for (status, v) in loaded {
            assert_eq!(status, StatusCode::OK);
            assert!(
                v == alone.1,
                "budget {budget}: the plan changed under load (plan {} vs {})",
                v["plan_id"],
                alone.1["plan_id"]
            );
        }
    }
}

/// `sead_<name>` in the metrics text, summed over its label sets.
fn metric(text: &str, name: &str) -> f64 {
    text.lines()
        .filter(|l| l.starts_with(name) && l[name.len()..].starts_with([' ', '{']))
        .filter_map(|l| l.split_whitespace().last()?.parse::<f64>().ok())
        .sum()
}

/// The real binary serving on a port of its own; its stderr (the log) is read until it
/// says where it serves, then kept.
struct Served {
    child: Child,
    port: u16,
    log: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

impl Served {
    fn start(args: &[&str], envs: &[(&str, &str)]) -> Served {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_sead-planner"));
        cmd.arg("serve")
            .args([
                "--addr",
                "127.0.0.1:0",
                "--drain-s",
                "0",
                "--log-format",
                "human",
            ])
            .arg("--ort-lib")
            .arg(ort_lib())
            .args(args)
            .env_remove("RUST_LOG")
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        for (k, v) in envs {
            cmd.env(k, v);
        }
        let mut child = cmd.spawn().unwrap();
        let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
        let log = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let mut port = None;
        for line in lines.by_ref() {
            let line = line.unwrap();
            log.lock().unwrap().push(line.clone());
            if line.contains("serving") {
                port = line
                    .split_whitespace()
                    .find_map(|w| w.strip_prefix("port=")?.parse().ok());
                break;
            }
        }
        let port =
            port.unwrap_or_else(|| panic!("the server did not start: {:?}", log.lock().unwrap()));
        let keep = log.clone();
        std::thread::spawn(move || {
            for line in lines.map_while(Result::ok) {
                keep.lock().unwrap().push(line);
            }
        });
        Served { child, port, log }
    }

    fn url(&self, path: &str) -> String {
        format!("http://127.0.0.1:{}{path}", self.port)
    }

    fn logged(&self, what: &str) -> bool {
        self.log.lock().unwrap().iter().any(|l| l.contains(what))
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_rollouts_gauge_is_summed_over_the_engine_threads() {
    // A process of its own: the metrics are per process, and other tests plan too.
    let dir = tempfile::tempdir().unwrap();
    let model = loiter_model(dir.path());
    let models = format!("{},{}", models_dir().display(), model.display());
    // The request timeout is long: the plans are long on purpose, and on a busy
    // machine the default 10 s cuts them (408) before the gauge is read.
    let served = Served::start(
        &[
            "--workers",
            "2",
            "--models",
            &models,
            "--request-timeout-s",
            "300",
        ],
        &[],
    );
    let client = reqwest::Client::new();
    let metrics = || async {
        client
            .get(served.url("/metrics"))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap()
    };
    // Long plans (the loiter model leaves the map after 1,200 steps, and every search
    // candidate does too): four of them on two engine threads.
    let mut body = nominal("fighter-decoy");
    body["model"] = json!("loiter");
    body["search"] = json!({"mode": "best", "candidates": 256, "iterations": 4});
    let plans: Vec<_> = (0..4)
        .map(|_| {
            let (client, url, body) = (client.clone(), served.url("/plan"), body.clone());
            tokio::spawn(async move { client.post(url).json(&body).send().await.unwrap().status() })
        })
        .collect();
    let mut seen = Vec::new();
    let t0 = Instant::now();
    while !plans.iter().all(|p| p.is_finished()) && t0.elapsed() < Duration::from_secs(300) {
        let text = metrics().await;
        seen.push((
            metric(&text, "sead_plans_in_flight"),
            metric(&text, "sead_rollouts_in_flight"),
        ));
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    for p in plans {
        assert_eq!(p.await.unwrap(), StatusCode::OK);
    }
    // Each engine thread once set the one gauge to its own count: with plans on both
    // threads it read about half of them. Summed, it counts every job on the engine
    // (a plan is on the engine from just after it is counted in flight to just before
    // it is answered).
    assert!(
        seen.iter().any(|&(plans, rollouts)| plans >= 3.0 && rollouts == plans),
        "with three or four plans on the engine the gauge counts them all: (plans, rollouts) seen {seen:?}"
    );
    assert!(
        seen.iter()
            .all(|&(plans, rollouts)| (0.0..=plans).contains(&rollouts)),
        "{seen:?}"
    );
    let idle = metrics().await;
    assert_eq!(
        metric(&idle, "sead_rollouts_in_flight"),
        0.0,
        "idle: {idle}"
    );
    assert_eq!(metric(&idle, "sead_plans_in_flight"), 0.0);
}

/// The service process, not the in-process app: SIGPIPE's disposition is the binary's.
/// It was once left at the default (for `simulate | head`), and the first client to hang
/// up while its answer was being written ended the whole service (CI saw four plans die
/// with `IncompleteMessage` on a busy machine).
#[test]
fn a_client_that_hangs_up_costs_its_connection_never_the_service() {
    let served = Served::start(&[], &[]);
    let pid = served.child.id() as i32;
    // The signal a write into a reset connection raises, delivered outright.
    for _ in 0..3 {
        // SAFETY: kill(2) on the child's own pid.
        assert_eq!(unsafe { libc::kill(pid, libc::SIGPIPE) }, 0);
    }
    // And clients that really hang up mid-answer: the page's script is read in part,
    // then the connection is reset (SO_LINGER 0) with the rest still coming.
    for _ in 0..20 {
        let mut s = TcpStream::connect(("127.0.0.1", served.port)).unwrap();
        s.write_all(b"GET /assets/planner.js HTTP/1.1\r\nhost: x\r\n\r\n")
            .unwrap();
        let mut first = [0u8; 1];
        let _ = std::io::Read::read(&mut s, &mut first);
        let linger = libc::linger {
            l_onoff: 1,
            l_linger: 0,
        };
        // SAFETY: setsockopt(2) on a socket we own, with a `linger` of the size given.
        let set = unsafe {
            libc::setsockopt(
                std::os::fd::AsRawFd::as_raw_fd(&s),
                libc::SOL_SOCKET,
                libc::SO_LINGER,
                (&linger as *const libc::linger).cast(),
                std::mem::size_of::<libc::linger>() as libc::socklen_t,
            )
        };
        assert_eq!(set, 0);
    }
    std::thread::sleep(Duration::from_millis(200));
    let answer = raw_exchange(
        served.port,
        b"GET /healthz HTTP/1.1\r\nhost: x\r\nconnection: close\r\n\r\n",
    );
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    let mut child = served;
    assert!(
        child.child.try_wait().unwrap().is_none(),
        "the service ended: {:?}",
        child.log.lock().unwrap()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sighup_reloads_the_tokens_and_a_bad_file_keeps_them() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tokens");
    std::fs::write(&file, "first\n").unwrap();
    let served = Served::start(&["--auth-tokens-file", file.to_str().unwrap()], &[]);
    let client = reqwest::Client::new();
    let models_with = |token: &'static str| {
        let (client, url) = (client.clone(), served.url("/models"));
        async move {
            client
                .get(url)
                .bearer_auth(token)
                .send()
                .await
                .unwrap()
                .status()
        }
    };
    let hangup = |served: &Served| {
        // SAFETY: kill(2) on the child's own pid.
        assert_eq!(
            unsafe { libc::kill(served.child.id() as i32, libc::SIGHUP) },
            0
        );
    };
    let wait_logged = |served: &Served, what: &str, n: usize| {
        // Generous: the reload is at once; a loaded machine may take its time to say so.
        for _ in 0..6000 {
            if served
                .log
                .lock()
                .unwrap()
                .iter()
                .filter(|l| l.contains(what))
                .count()
                >= n
            {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        panic!(
            "not logged: {what}; the log: {:?}",
            served.log.lock().unwrap()
        );
    };
    assert_eq!(models_with("second").await, StatusCode::UNAUTHORIZED);
    std::fs::write(&file, "first\nsecond\n").unwrap();
    hangup(&served);
    wait_logged(&served, "tokens reloaded", 1);
    assert_eq!(models_with("second").await, StatusCode::OK);
    // A file with no token, then no file: the tokens in use stay, and it says so.
    std::fs::write(&file, "\n").unwrap();
    hangup(&served);
    wait_logged(&served, "tokens not reloaded", 1);
    std::fs::remove_file(&file).unwrap();
    hangup(&served);
    wait_logged(&served, "tokens not reloaded", 2);
    assert_eq!(models_with("first").await, StatusCode::OK);
    assert_eq!(models_with("second").await, StatusCode::OK);
    let mut served = served;
    assert!(
        served.child.try_wait().unwrap().is_none(),
        "SIGHUP does not end the service"
    );
    assert!(served.logged("SIGHUP"));
}

#[test]
fn onnx_runtime_writes_nothing_under_the_home() {
    let home = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sead-planner"))
        .arg("check-model")
        .arg(models_dir().join("fighter-jammer.onnx"))
        .env("SEAD_ORT_LIB", ort_lib())
        .env("HOME", home.path())
        .env("XDG_CACHE_HOME", home.path().join(".cache"))
        // What the binary must turn off by itself.
        .env_remove("ORT_DISABLE_TELEMETRY")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let written: Vec<_> = walk(home.path());
    assert!(
        written.is_empty(),
        "ONNX Runtime wrote under the home: {written:?}"
    );
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        out.push(e.path());
        if e.path().is_dir() {
            out.extend(walk(&e.path()));
        }
    }
    out
}

/// The status, lower-cased head and JSON body of a raw answer.
fn parse_answer(raw: &str) -> (u16, String, Value) {
    let (head, body) = raw
        .split_once("\r\n\r\n")
        .unwrap_or_else(|| panic!("no head in {raw:?}"));
    let status = head.split(' ').nth(1).unwrap().parse().unwrap();
    (
        status,
        head.to_ascii_lowercase(),
        serde_json::from_str(body).unwrap_or(Value::Null),
    )
}

// Blocking socket reads: the server needs threads of its own.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn errors_hyper_answers_itself_are_problem_details_and_counted() {
    let app = spawn_app().await;
    let long_uri = format!("GET /{} HTTP/1.1\r\nHost: t\r\n\r\n", "a".repeat(70_000));
    let many_headers = format!(
        "GET /healthz HTTP/1.1\r\nHost: t\r\n{}\r\n",
        (0..101)
            .map(|i| format!("X-{i}: y\r\n"))
            .collect::<String>()
    );
    let cases: Vec<(&str, Vec<u8>, u16)> = vec![
        ("a 70 kB URI", long_uri.into_bytes(), 414),
        ("101 headers", many_headers.into_bytes(), 431),
        (
            "a bad Content-Length",
            b"POST /plan HTTP/1.1\r\nHost: t\r\nContent-Length: abc\r\n\r\n".to_vec(),
            400,
        ),
        (
            "a bad method",
            b"G(T /healthz HTTP/1.1\r\nHost: t\r\n\r\n".to_vec(),
            400,
        ),
        (
            "a raw non-ASCII path",
            b"GET /\xff\xfe HTTP/1.1\r\nHost: t\r\n\r\n".to_vec(),
            400,
        ),
        (
            "a TLS ClientHello",
            [&[0x16, 0x03, 0x01, 0x02, 0x00, 0x01][..], &[0u8; 64]].concat(),
            400,
        ),
    ];
    for (what, request, status) in cases {
        let (got, head, body) = parse_answer(&raw_exchange(app.port, &request));
        assert_eq!(got, status, "{what}");
        assert!(
            head.contains("content-type: application/problem+json"),
            "{what}: {head}"
        );
        assert!(
            head.contains("x-content-type-options: nosniff"),
            "{what}: {head}"
        );
        assert!(
            head.contains("referrer-policy: no-referrer"),
            "{what}: {head}"
        );
        assert_eq!(body["status"], json!(status), "{what}: {body}");
        assert!(
            body["type"]
                .as_str()
                .unwrap()
                .starts_with("urn:sead-planner:problem:"),
            "{what}"
        );
        assert!(!body["detail"].as_str().unwrap().is_empty(), "{what}");
    }
    // A good answer on a keep-alive connection, then hyper's refusal of the next
    // request: the first passes untouched, the second is rewritten.
    let raw = raw_exchange(
        app.port,
        format!(
            "GET /healthz HTTP/1.1\r\nHost: t\r\n\r\nGET /{} HTTP/1.1\r\n\r\n",
            "b".repeat(70_000)
        )
        .as_bytes(),
    );
    assert!(
        raw.starts_with("HTTP/1.1 200"),
        "{}",
        &raw[..raw.len().min(200)]
    );
    assert!(raw.contains(r#"{"status":"ok""#));
    assert!(
        raw.contains("HTTP/1.1 414"),
        "{}",
        &raw[..raw.len().min(400)]
    );
    let text = app.get("/metrics").await.text().await.unwrap();
    for status in ["414", "431", "400"] {
        assert!(
            text.lines()
                .any(|l| l.starts_with("sead_http_requests_total")
                    && l.contains(r#"route="unparsed""#)
                    && l.contains(&format!(r#"status="{status}""#))),
            "hyper's {status} is counted"
        );
    }
    // A path segment that does not decode: the router's own problem.
    let (status, _, body) = parse_answer(&raw_exchange(
        app.port,
        b"GET /models/%ff HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n",
    ));
    assert_eq!(status, 400);
    assert_eq!(
        body["type"],
        json!("urn:sead-planner:problem:invalid-path"),
        "{body}"
    );
}

// Blocking socket reads: the server needs threads of its own.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn codings_the_server_does_not_implement_are_refused() {
    let app = spawn_app().await;
    let plan = serde_json::to_vec(&nominal("fighter-jammer")).unwrap();
    let with = |extra: &str, body: &[u8]| {
        let mut r = format!(
            "POST /plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n{extra}Connection: close\r\n\r\n"
        )
        .into_bytes();
        r.extend_from_slice(body);
        r
    };
    let cl = |n: usize| format!("Content-Length: {n}\r\n");
    for coding in ["gzip", "br", "deflate, gzip"] {
        let raw = raw_exchange(
            app.port,
            &with(
                &format!("Content-Encoding: {coding}\r\n{}", cl(plan.len())),
                &plan,
            ),
        );
        let (status, head, body) = parse_answer(&raw);
        assert_eq!(status, 415, "Content-Encoding: {coding}");
        assert!(head.contains("accept-encoding: identity"), "{head}");
        assert_eq!(
            body["type"],
            json!("urn:sead-planner:problem:unsupported-content-coding")
        );
    }
    let chunked = [
        format!("{:x}\r\n", plan.len()).into_bytes(),
        plan.clone(),
        b"\r\n0\r\n\r\n".to_vec(),
    ]
    .concat();
    let (status, _, body) = parse_answer(&raw_exchange(
        app.port,
        &with("Transfer-Encoding: gzip, chunked\r\n", &chunked),
    ));
    assert_eq!(status, 501);
    assert_eq!(
        body["type"],
        json!("urn:sead-planner:problem:unsupported-transfer-coding")
    );
    // What it does implement still plans.
    let (status, _, _) = parse_answer(&raw_exchange(
        app.port,
        &with(
            &format!("Content-Encoding: identity\r\n{}", cl(plan.len())),
            &plan,
        ),
    ));
    assert_eq!(status, 200);
    let (status, _, _) = parse_answer(&raw_exchange(
        app.port,
        &with("Transfer-Encoding: chunked\r\n", &chunked),
    ));
    assert_eq!(status, 200);
}

// Blocking socket reads: the server needs threads of its own.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_body_times_out_and_slow_bodies_make_room_at_the_cap() {
    let app = spawn_app_with(|c| {
        c.body_timeout_s = 0.5;
        c.max_connections = 8;
        c.header_timeout_s = 60.0;
        c.idle_timeout_s = 60.0;
    })
    .await;
    let head = b"POST /plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\nContent-Length: 60000\r\n\r\n{";
    // One slow body: a 408 problem once the body timeout has passed.
    let t0 = Instant::now();
    let (status, head_text, body) = parse_answer(&raw_exchange(app.port, head));
    assert_eq!(status, 408, "{head_text}");
    assert_eq!(
        body["type"],
        json!("urn:sead-planner:problem:body-timeout"),
        "{body}"
    );
    assert!(head_text.contains("retry-after: 1"));
    assert!(t0.elapsed() >= Duration::from_millis(500));
    // Twice the cap of connections sending their bodies a byte at a time: a probe
    // still gets in, and the oldest of them were closed to make room.
    let mut hogs: Vec<TcpStream> = (0..16)
        .map(|_| {
            let mut s = TcpStream::connect(("127.0.0.1", app.port)).unwrap();
            s.write_all(head).unwrap();
            s
        })
        .collect();
    let client = reqwest::Client::builder()
        .timeout(Duration::from_secs(5))
        .build()
        .unwrap();
    for _ in 0..3 {
        for h in &mut hogs {
            let _ = h.write_all(b" ");
        }
        let r = client
            .get(format!("{}/healthz", app.base))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::OK);
    }
    let text = app.get("/metrics").await.text().await.unwrap();
    assert!(
        text.contains(r#"reason="evicted""#),
        "slow bodies were evicted"
    );
}

#[tokio::test]
async fn probes_have_a_listener_of_their_own() {
    let free = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = free.local_addr().unwrap();
    drop(free);
    let app = spawn_app_with(|c| c.health_addr = Some(addr)).await;
    let client = reqwest::Client::new();
    for path in ["/healthz", "/readyz", "/metrics"] {
        let r = client
            .get(format!("http://{addr}{path}"))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::OK, "{path}");
        assert_eq!(r.headers()["x-content-type-options"], "nosniff");
    }
    // Only those: planning stays on the main listener.
    let r = client
        .post(format!("http://{addr}/plan"))
        .json(&nominal("fighter-jammer"))
        .send()
        .await
        .unwrap();
    problem(r, StatusCode::NOT_FOUND).await;
    assert_eq!(
        app.post_plan(&nominal("fighter-jammer")).await.status(),
        StatusCode::OK
    );
}

#[tokio::test]
async fn minor_gaps_are_closed() {
    let app = spawn_app().await;
    // A positional array is not a request.
    let r = app
        .client
        .post(format!("{}/plan", app.base))
        .header("content-type", "application/json")
        .body(r#"[null, "fighter-jammer"]"#)
        .send()
        .await
        .unwrap();
    let p = problem(r, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert!(
        p["detail"].as_str().unwrap().contains("a JSON object"),
        "{p}"
    );
    // Headings far outside a turn are refused, naming the field.
    let live = |heading: f64| json!({"position": {"x_km": 40.0, "y_km": 40.0}, "heading_compass_deg": heading, "speed_mps": 150.0});
    let state = |heading: f64, t_s: f64| {
        json!({"scenario": "fighter-decoy-fixed-wing", "state": {
        "t_s": t_s,
        "uavs": [live(heading), {"position": {"x_km": 30.0, "y_km": 30.0}, "heading_compass_deg": 45.0, "speed_mps": 150.0}],
        "sams": [{"position": {"x_km": 80.0, "y_km": 80.0}}]}})
    };
    for heading in [1e308, -720.0] {
        let p = problem(
            app.post_plan(&state(heading, 80.0)).await,
            StatusCode::UNPROCESSABLE_ENTITY,
        )
        .await;
        assert_eq!(
            crate::api::error_fields(&p),
            vec!["state.uavs[0].heading_compass_deg"],
            "{heading}: {p}"
        );
    }
    // A time the check snaps to a whole step names the plan of that step.
    let exact: Value = app
        .post_plan(&state(45.0, 80.0))
        .await
        .json()
        .await
        .unwrap();
    let near: Value = app
        .post_plan(&state(45.0, 80.00001))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(exact["plan_id"], near["plan_id"]);
    assert_eq!(without_time(exact), without_time(near));
}
