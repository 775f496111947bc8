//! Latency of `heliodon view` through its WebSocket API: the time from a change of the
//! view (a new time of day, a new turbidity, an orbit step) to the first image (the quick
//! first look) and to the first full-size image, and refinements (full-size frames) per
//! second while a view converges, each change kind measured separately; and, as the peer of
//! the refinements, the renderer's own one-sample passes per second on the same scene with
//! no viewer around them (the ratio says what the viewer costs).
//! The server runs in this process exactly as `heliodon view` runs it; the client is a
//! plain WebSocket client on loopback.
//!
//! `cargo bench -p heliodon-view --bench latency -- SCENE.toml [--runs N] [--seconds S]`;
//! prints one JSON object (bench/view/run.sh writes it to bench/view/results.json).

use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use heliodon_view::{Server, ServerOptions};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::Message;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn load_average() -> Option<[f64; 3]> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    let v: Vec<f64> = text
        .split_whitespace()
        .take(3)
        .filter_map(|w| w.parse().ok())
        .collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

/// Header words 1..8 of a frame: version, generation, width, height, spp, flags, 0.
fn words(b: &[u8]) -> Vec<u32> {
    (1..8)
        .map(|i| u32::from_le_bytes(b[4 * i..4 * i + 4].try_into().unwrap()))
        .collect()
}

/// The peer of the viewer's refinements: the renderer alone, one-sample passes of the same
/// scene through the facade (`Scene::render_progressive_pass`, what the worker calls), with
/// no server, socket, frame encoding or HUD around them. Passes per second over `seconds`
/// after one warm-up pass, for each of `runs` runs.
fn renderer_passes_per_second(scene: &str, runs: usize, seconds: f64) -> Vec<f64> {
    let scene = heliodon::Scene::load(scene).expect("the scene loads");
    let mut settings = scene
        .settings(&heliodon::RenderOptions::default())
        .expect("settings");
    settings.spp = 1;
    let mut film = heliodon::ProgressiveFilm::new(&settings);
    (0..runs)
        .map(|_| {
            film.clear();
            scene.render_progressive_pass(&mut film, &|| false).unwrap();
            let start = Instant::now();
            let mut passes = 0u32;
            while start.elapsed().as_secs_f64() < seconds {
                scene.render_progressive_pass(&mut film, &|| false).unwrap();
                passes += 1;
            }
            f64::from(passes) / start.elapsed().as_secs_f64()
        })
        .collect()
}

/// The changes measured, each `--runs` times after a warm-up.
const CHANGES: [&str; 3] = ["time_of_day", "turbidity", "orbit"];

/// `params` changed by `kind` for run `run`: a new time of day (10:00, 10:20, …), a new
/// turbidity (each a new atmosphere configuration, whose tables are built: what an aerosol
/// change costs), or the camera 7° further round its orbit.
fn change(kind: &str, params: &mut serde_json::Value, run: usize) {
    let r = run as f64;
    match kind {
        "time_of_day" => params["minutes"] = serde_json::json!(600.0 + 20.0 * r),
        "turbidity" => params["turbidity"] = serde_json::json!(2.5 + 0.25 * r),
        "orbit" => {
            let a = params["camera"]["azimuth_deg"].as_f64().unwrap_or(0.0);
            params["camera"]["azimuth_deg"] = serde_json::json!(a + 7.0);
        }
        _ => unreachable!("a change kind of CHANGES"),
    }
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let Some(scene) = args.first().filter(|a| !a.starts_with("--")).cloned() else {
        eprintln!("usage: cargo bench -p heliodon-view --bench latency -- SCENE.toml [--runs N] [--seconds S]");
        return;
    };
    let flag = |name: &str, default: f64| -> f64 {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let runs = flag("--runs", 7.0) as usize;
    let seconds = flag("--seconds", 3.0);
    let load_before = load_average();
    let mut options = ServerOptions::new(&scene);
    options.max_spp = 100_000;
    let server = Server::bind(&options).expect("the scene loads");
    let addr = server.local_addr();
    let token = server.token().to_string();
    let workers = server.workers();
    tokio::spawn(server.serve(std::future::pending()));
    let mut request = format!("ws://{addr}/ws?token={token}")
        .into_client_request()
        .unwrap();
    request.headers_mut().insert(
        "Origin",
        HeaderValue::from_str(&format!("http://127.0.0.1:{}", addr.port())).unwrap(),
    );
    let (mut ws, _) = tokio_tungstenite::connect_async(request).await.unwrap();
    let hello: serde_json::Value = loop {
        if let Some(Ok(Message::Text(t))) = ws.next().await {
            break serde_json::from_str(&t).unwrap();
        }
    };
    let start = hello["params"].clone();
    let mut generation = 0u32;
    let mut sizes = (0, 0);
    let mut changes = serde_json::Map::new();
    for kind in CHANGES {
        let mut params = start.clone();
        let (mut first, mut full, mut rates) = (vec![], vec![], vec![]);
        let (mut build, mut look, mut lights) = (vec![], vec![], vec![]);
        // Run 0 warms up (the sky's tables, the page cache); runs 1.. are measured.
        for run in 0..=runs {
            generation += 1;
            change(kind, &mut params, run);
            let message =
                serde_json::json!({"type": "view", "generation": generation, "params": params});
            let sent = Instant::now();
            ws.send(Message::Text(message.to_string().into()))
                .await
                .unwrap();
            let (mut t_first, mut t_full) = (None, None);
            let mut spp_at_full = 0;
            let last_spp = loop {
                let Some(Ok(msg)) = tokio::time::timeout(Duration::from_secs(120), ws.next())
                    .await
                    .expect("a frame within 120 s")
                else {
                    panic!("the socket closed");
                };
                if let Message::Text(t) = &msg {
                    let m: serde_json::Value = serde_json::from_str(t).unwrap_or_default();
                    if m["type"] == "hud" && m["generation"] == generation && run > 0 {
                        let timing = |k: &str| m["timing_ms"][k].as_f64().unwrap_or(f64::NAN);
                        build.push(timing("scene"));
                        look.push(timing("first_look"));
                        lights.push(timing("full_lights"));
                    }
                    if m["type"] == "error" {
                        panic!("the server: {m}");
                    }
                }
                let Message::Binary(b) = msg else { continue };
                let w = words(&b);
                if w[1] != generation {
                    continue;
                }
                let now = sent.elapsed().as_secs_f64();
                t_first.get_or_insert(now);
                if w[5] & 1 == 0 {
                    sizes = (w[2], w[3]);
                    if t_full.is_none() {
                        t_full = Some(now);
                        spp_at_full = w[4];
                    }
                    if now - t_full.unwrap() >= seconds {
                        break w[4];
                    }
                }
            };
            if run == 0 {
                continue;
            }
            let span = sent.elapsed().as_secs_f64() - t_full.unwrap();
            first.push(1e3 * t_first.unwrap());
            full.push(1e3 * t_full.unwrap());
            // Refinements: passes accumulated (the spp counter) per second, which counts a
            // pass even where the client saw only the newest of two.
            rates.push(f64::from(last_spp - spp_at_full) / span);
        }
        changes.insert(
            kind.to_string(),
            serde_json::json!({
                "first_image_ms_median": median(first.clone()),
                "first_full_image_ms_median": median(full.clone()),
                "refinements_per_second_median": median(rates.clone()),
                "scene_load_ms_median": median(build),
                "first_look_render_ms_median": median(look),
                "full_lights_ms_median": median(lights),
                "first_image_ms": first,
                "first_full_image_ms": full,
                "refinements_per_second": rates,
            }),
        );
    }
    // The same passes without the viewer, in the same process, once the page has left and
    // its worker has stopped refining.
    let _ = ws.close(None).await;
    drop(ws);
    while workers.load(std::sync::atomic::Ordering::SeqCst) > 0 {
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let renderer = renderer_passes_per_second(&scene, runs, seconds);
    let renderer_median = median(renderer.clone());
    for change in changes.values_mut() {
        let rate = change["refinements_per_second_median"]
            .as_f64()
            .unwrap_or(f64::NAN);
        change["ratio_to_renderer"] = serde_json::json!(rate / renderer_median);
    }
    let report = serde_json::json!({
        "scene": scene,
        "width": sizes.0,
        "height": sizes.1,
        "runs": runs,
        "seconds_per_run": seconds,
        "changes": changes,
        "renderer_passes_per_second_median": renderer_median,
        "renderer_passes_per_second": renderer,
        "threads": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "load_average_before": load_before,
        "load_average_after": load_average(),
        "targets": {"first_image_ms": 100, "refinements_per_second": 10},
    });
    println!("{}", serde_json::to_string_pretty(&report).unwrap());
}
