//! Live inspection: the tactile samples in the event stream, the `/inspect`
//! JSON API beside gRPC on the same port (and its token), and the page itself
//! rendered by headless Chromium, twice, with the tree's nodes and statuses in
//! the DOM and a plot whose data grows between the two renderings.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cablebt::security::SecurityConfig;
use cablebt_proto::v1;
use cablebt_proto::v1::execution_event::Event as E;
use tokio::io::{AsyncReadExt, AsyncWriteExt};

use crate::harness::{
    TestServer, example_task, fast, realtime, scripted_mock, start_request_for, temp_dir,
};

/// Longest one Chromium rendering may take, wall time.
const CHROMIUM_TIMEOUT: Duration = Duration::from_secs(20);

/// One HTTP/1.1 GET: the status code and the body.
async fn http_get(address: std::net::SocketAddr, path: &str, token: Option<&str>) -> (u16, String) {
    let mut stream = tokio::net::TcpStream::connect(address).await.unwrap();
    let auth = token.map_or(String::new(), |t| format!("authorization: Bearer {t}\r\n"));
    let request =
        format!("GET {path} HTTP/1.1\r\nhost: {address}\r\n{auth}connection: close\r\n\r\n");
    stream.write_all(request.as_bytes()).await.unwrap();
    let mut raw = Vec::new();
    tokio::time::timeout(Duration::from_secs(10), stream.read_to_end(&mut raw))
        .await
        .expect("the HTTP answer did not come within 10 s")
        .unwrap();
    let raw = String::from_utf8_lossy(&raw).into_owned();
    let (head, body) = raw.split_once("\r\n\r\n").unwrap_or((&raw, ""));
    let code = head
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("not an HTTP answer: {head:?}"));
    // Chunked bodies (axum's JSON has a length; be lenient anyway).
    let body = if head
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked")
    {
        dechunk(body)
    } else {
        body.to_owned()
    };
    (code, body)
}

fn dechunk(mut body: &str) -> String {
    let mut out = String::new();
    while let Some((size, rest)) = body.split_once("\r\n") {
        let Ok(size) = usize::from_str_radix(size.trim(), 16) else {
            break;
        };
        if size == 0 || rest.len() < size {
            break;
        }
        out.push_str(&rest[..size]);
        body = rest[size..].trim_start_matches("\r\n");
    }
    out
}

/// Chromium's binary, or why there is none: under CI (`CI=true`) a missing
/// browser fails the test; elsewhere it is skipped.
fn chromium() -> Option<String> {
    let candidates = [
        std::env::var("CHROMIUM").unwrap_or_default(),
        "chromium".to_owned(),
        "chromium-browser".to_owned(),
    ];
    for candidate in candidates.iter().filter(|c| !c.is_empty()) {
        let found = Command::new(candidate)
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if found {
            return Some(candidate.clone());
        }
    }
    let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
    assert!(
        !ci,
        "chromium is not installed (Debian's `chromium` package): scripts/setup installs it; \
         the /inspect page test cannot run without it"
    );
    println!("SKIPPED: chromium is not installed (scripts/setup installs it); not under CI");
    None
}

/// The DOM of `url` after Chromium ran its scripts for `budget_ms` of virtual
/// time.
fn dump_dom(chromium: &str, url: &str, profile: &std::path::Path, budget_ms: u32) -> String {
    let mut child = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--no-first-run",
            "--no-default-browser-check",
            "--disable-extensions",
            &format!("--user-data-dir={}", profile.display()),
            &format!("--virtual-time-budget={budget_ms}"),
            "--dump-dom",
            url,
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut dom = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut dom).map(|_| dom)
    });
    let deadline = Instant::now() + CHROMIUM_TIMEOUT;
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not render {url} within {CHROMIUM_TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    reader.join().unwrap().unwrap()
}

/// The value of the first `name="..."` attribute in `dom`.
fn attribute<'a>(dom: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("{name}=\"");
    let start = dom.find(&key)? + key.len();
    let end = dom[start..].find('"')? + start;
    Some(&dom[start..end])
}

/// The status the DOM gives the node with id `id`.
fn dom_status(dom: &str, id: u32) -> Option<&str> {
    let key = format!("data-node-id=\"{id}\"");
    let at = dom.find(&key)?;
    let tag_end = dom[at..].find('>')? + at;
    attribute(&dom[at..tag_end], "data-status")
}

#[tokio::test(flavor = "multi_thread")]
async fn the_event_stream_carries_tactile_samples_ten_times_a_second_of_rig_time() {
    let server = TestServer::start_with(scripted_mock(), fast()).await;
    let mut client = server.client().await;
    let id = client
        .start_execution(start_request_for(example_task()))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    // Follow 3 s of rig time, then cancel.
    let mut stream = client
        .watch_execution(v1::WatchExecutionRequest {
            execution_id: id.clone(),
            from_sequence: 0,
        })
        .await
        .unwrap()
        .into_inner();
    let mut samples = Vec::new();
    let mut cancelled = false;
    let mut last_sequence = None;
    let collect = async {
        while let Some(event) = stream.message().await.unwrap() {
            if let Some(previous) = last_sequence {
                assert_eq!(event.sequence, previous + 1, "no gaps");
            }
            last_sequence = Some(event.sequence);
            if let Some(E::TactileSample(s)) = &event.event {
                samples.push((event.time_s, *s));
            }
            if event.time_s > 3.0 && !cancelled {
                cancelled = true;
                let mut other = server.client().await;
                other
                    .cancel_execution(v1::CancelExecutionRequest {
                        execution_id: id.clone(),
                    })
                    .await
                    .unwrap();
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(120), collect)
        .await
        .expect("the execution did not end within 120 s");
    let gaps: Vec<f64> = samples.windows(2).map(|w| w[1].0 - w[0].0).collect();
    let (min, max) = gaps.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), g| {
        (lo.min(*g), hi.max(*g))
    });
    println!(
        "{} samples over {:.2} s of rig time, gaps {min:.4}..{max:.4} s, first {:?}",
        samples.len(),
        samples.last().map_or(0.0, |s| s.0),
        samples.first()
    );
    assert!(
        samples.len() >= 28,
        "about 10 a second over 3 s: {}",
        samples.len()
    );
    assert!(
        min > 0.099 && max < 0.101,
        "one every 0.1 s of rig time (25 ticks at 250 Hz): {min}..{max}"
    );
    let s = samples.last().unwrap().1;
    assert!(s.gripper_width_m.is_some() && s.tcp_z_m.is_some(), "{s:?}");
    assert_eq!(s.markers_tracked, 63, "the mock's scripted readout: {s:?}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread")]
async fn the_inspect_api_shares_the_grpc_port_and_requires_the_token() {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    let security = SecurityConfig {
        token: Some("s3cret".to_owned()),
        ..SecurityConfig::default()
    };
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(async move {
        cablebt::server::run_on_rig_secured(
            listener,
            scripted_mock().rig(),
            cablebt::plan::SkillSet::standard().unwrap(),
            fast(),
            &security,
            async {
                let _ = stopped.await;
            },
        )
        .await
    });
    let (code, page) = http_get(address, "/inspect", None).await;
    assert_eq!(code, 200, "the page is open: {page}");
    assert!(page.contains("<html") && page.contains("/inspect/api/executions"));
    assert!(
        !page.contains("<script src"),
        "self-contained, no external scripts"
    );
    let (code, body) = http_get(address, "/inspect/api/executions", None).await;
    println!("without a token: {code} {body}");
    assert_eq!(code, 401);
    assert!(body.contains("missing bearer token"), "{body}");
    let (code, _) = http_get(address, "/inspect/api/executions", Some("guess")).await;
    assert_eq!(code, 401, "a wrong token");
    let (code, _) = http_get(address, "/inspect/api/executions/x/tree", None).await;
    assert_eq!(code, 401, "every API route");
    let (code, body) = http_get(address, "/inspect/api/executions", Some("s3cret")).await;
    assert_eq!(code, 200, "{body}");
    let (code, body) = http_get(address, "/inspect/api/executions/nope/tree", Some("s3cret")).await;
    assert_eq!(code, 404, "{body}");
    let _ = stop.send(());
    server.await.unwrap().unwrap();
}

#[tokio::test(flavor = "multi_thread")]
async fn the_inspect_page_in_headless_chromium_draws_the_live_tree_and_a_plot_that_updates() {
    let Some(chromium) = chromium() else {
        return;
    };
    let started = Instant::now();
    // Paced to the wall clock, so the execution is still running between the
    // two renderings (on the mock the tactile trees keep waiting for touch).
    let server = TestServer::start_with(scripted_mock(), realtime()).await;
    let mut client = server.client().await;
    let id = client
        .start_execution(start_request_for(example_task()))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    let tree = client
        .get_tree(v1::GetTreeRequest {
            execution_id: id.clone(),
        })
        .await
        .unwrap()
        .into_inner()
        .tree
        .unwrap();
    println!("the six-fixture board's tree: {} nodes", tree.nodes.len());
    assert!(tree.nodes.len() >= 100, "a tree past Groot2's free 20");
    // The JSON API the page reads.
    let (code, body) = http_get(
        server.address,
        &format!("/inspect/api/executions/{id}/tree"),
        None,
    )
    .await;
    assert_eq!(code, 200, "{body}");
    let json: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(
        json["tree"]["nodes"].as_array().map(Vec::len),
        Some(tree.nodes.len())
    );
    tokio::time::sleep(Duration::from_millis(600)).await;

    let profile = temp_dir("inspect-chromium");
    let url = format!("http://{}/inspect?execution={id}", server.address);
    let render = |budget| {
        let (chromium, url, profile) = (chromium.clone(), url.clone(), profile.clone());
        tokio::task::spawn_blocking(move || dump_dom(&chromium, &url, &profile, budget))
    };
    let first = render(2500).await.unwrap();
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let second = render(2500).await.unwrap();

    let count = |dom: &str, name: &str| -> usize {
        attribute(dom, name)
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| {
                panic!(
                    "no {name} in the page's DOM:\n{}",
                    &dom[..dom.len().min(3000)]
                )
            })
    };
    let (samples_1, samples_2) = (
        count(&first, "data-samples"),
        count(&second, "data-samples"),
    );
    let nodes_drawn = count(&second, "data-node-count");
    println!(
        "DOM sizes {} and {} bytes; nodes drawn {nodes_drawn}; samples plotted {samples_1} then {samples_2}; {:.1} s in all",
        first.len(),
        second.len(),
        started.elapsed().as_secs_f64()
    );
    assert_eq!(nodes_drawn, tree.nodes.len(), "every node, no limit");
    for node in &tree.nodes {
        assert!(
            second.contains(&format!("data-name=\"{}\"", node.name)),
            "node {} ({}) missing from the DOM",
            node.id,
            node.name
        );
        let status = dom_status(&second, node.id)
            .unwrap_or_else(|| panic!("node {} has no status in the DOM", node.id));
        assert!(
            ["IDLE", "RUNNING", "SUCCESS", "FAILURE"].contains(&status),
            "{status}"
        );
    }
    assert_eq!(
        dom_status(&second, tree.root_id),
        Some("RUNNING"),
        "the root runs"
    );
    let running = second.matches("data-status=\"RUNNING\"").count();
    assert!(running >= 2, "the running path: {running} nodes");
    assert!(second.contains("EXECUTING"), "the state is shown");
    assert!(samples_1 > 0, "samples plotted in the first rendering");
    assert!(
        samples_2 > samples_1,
        "the plot updates: {samples_1} then {samples_2} samples"
    );
    assert!(second.contains("<polyline"), "the plot is drawn");

    client
        .cancel_execution(v1::CancelExecutionRequest { execution_id: id })
        .await
        .unwrap();
    server.stop().await;
    let _ = std::fs::remove_dir_all(&profile);
}
