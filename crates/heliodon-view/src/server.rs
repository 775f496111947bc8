//! The HTTP and WebSocket server: the page's files, and one WebSocket per page that carries
//! its controls in (JSON text) and its frames out (binary, [`crate::frame`]).

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::body::Bytes;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use heliodon::SunEvent;
use serde::Deserialize;
use serde_json::{json, Value};
use tokio::sync::{mpsc, watch};

use crate::day::{DayJob, DayRequest, Videos};
use crate::error::{bad, Error, Result};
use crate::params::{ViewParams, SKY_MODELS};
use crate::save::SaveRequest;
use crate::security::{resolve_under, Hosts, Token};
use crate::worker::{self, Command, Source};

/// Largest message a page may send, bytes (a view is under 1 KiB).
pub const MAX_MESSAGE_BYTES: usize = 16 * 1024;
/// Messages a page may send in a burst, and per second after it.
pub const RATE_BURST: f64 = 120.0;
/// Sustained messages per second (a slider dragged fires about 60).
pub const RATE_PER_SECOND: f64 = 60.0;
/// Pages rendering at once.
pub const MAX_PAGES: usize = 4;
/// Panoramas listed at most.
const MAX_PANORAMAS: usize = 200;
/// Folder depth searched for panoramas.
const PANORAMA_DEPTH: usize = 3;

const INDEX_HTML: &str = include_str!("../web/index.html");
const APP_JS: &str = include_str!("../web/app.js");
const TONEMAP_JS: &str = include_str!("../web/tonemap.js");
const STYLE_CSS: &str = include_str!("../web/style.css");

/// How the server is started.
#[derive(Clone, Debug)]
pub struct ServerOptions {
    /// The scene file.
    pub scene: PathBuf,
    /// Port; 0 picks any free one.
    pub port: u16,
    /// Address to listen on; `None`: 127.0.0.1 only.
    pub bind: Option<IpAddr>,
    /// Samples per pixel after which a view stops refining.
    pub max_spp: u32,
}

impl ServerOptions {
    /// Loopback, any port, refining to 1024 spp.
    pub fn new(scene: impl Into<PathBuf>) -> ServerOptions {
        ServerOptions {
            scene: scene.into(),
            port: 0,
            bind: None,
            max_spp: 1024,
        }
    }
}

/// What every request handler shares.
struct AppState {
    token: Token,
    hosts: Hosts,
    source: Arc<Source>,
    cookie: String,
    pages: AtomicUsize,
    workers: Arc<AtomicUsize>,
    /// The day videos this server wrote: the only files `/video/<id>` serves.
    videos: Arc<Videos>,
}

/// A server bound to its port, not yet serving.
pub struct Server {
    listener: std::net::TcpListener,
    addr: SocketAddr,
    state: Arc<AppState>,
}

impl Server {
    /// Loads and checks the scene, makes the token and binds the port.
    pub fn bind(options: &ServerOptions) -> Result<Server> {
        if !(1..=heliodon::spec::SPP.max as u32).contains(&options.max_spp) {
            return Err(bad(format!(
                "max spp {} is outside [1, 65536]",
                options.max_spp
            )));
        }
        let text = heliodon_read_scene(&options.scene)?;
        let table: toml::Table = toml::from_str(&text).map_err(|e| {
            bad(format!(
                "{}: {}",
                options.scene.display(),
                first_line(&e.to_string())
            ))
        })?;
        let folder = match options.scene.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let folder = folder
            .canonicalize()
            .map_err(|e| Error::Failed(format!("{}: {e}", folder.display())))?;
        let stem = options
            .scene
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        let source = Source {
            table,
            folder,
            stem,
            max_spp: options.max_spp,
        };
        // The first view must load: a bad scene is an error now, not in the page.
        let params = ViewParams::from_scene(&source.table)
            .map_err(|e| bad(format!("{}: {e}", options.scene.display())))?;
        let first = params.apply(&source.table)?;
        let first = toml::to_string(&first).map_err(|e| Error::Failed(e.to_string()))?;
        heliodon::Scene::from_toml_str(&first, &source.folder)
            .map_err(|e| bad(format!("{}: {e}", options.scene.display())))?;
        let ip = options.bind.unwrap_or(IpAddr::V4(Ipv4Addr::LOCALHOST));
        let listener = std::net::TcpListener::bind((ip, options.port))
            .map_err(|e| Error::Failed(format!("listening on {ip}:{}: {e}", options.port)))?;
        listener
            .set_nonblocking(true)
            .map_err(|e| Error::Failed(e.to_string()))?;
        let addr = listener
            .local_addr()
            .map_err(|e| Error::Failed(e.to_string()))?;
        let token = Token::random()?;
        Ok(Server {
            listener,
            addr,
            state: Arc::new(AppState {
                cookie: format!("heliodon_token_{}", addr.port()),
                token,
                hosts: Hosts::for_address(addr),
                source: Arc::new(source),
                pages: AtomicUsize::new(0),
                workers: Arc::new(AtomicUsize::new(0)),
                videos: Arc::new(Videos::default()),
            }),
        })
    }

    /// The address listened on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's URL with the token: `http://127.0.0.1:PORT/?token=…`.
    pub fn url(&self) -> String {
        let host = if self.addr.ip().is_unspecified() || self.addr.ip().is_loopback() {
            format!("127.0.0.1:{}", self.addr.port())
        } else {
            self.addr.to_string()
        };
        format!("http://{host}/?token={}", self.state.token.as_str())
    }

    /// The token.
    pub fn token(&self) -> &str {
        self.state.token.as_str()
    }

    /// Whether the server listens beyond this machine (`--bind` to a non-loopback address).
    pub fn is_exposed(&self) -> bool {
        !self.addr.ip().is_loopback()
    }

    /// The number of render workers alive (one per connected page, ended when it leaves).
    pub fn workers(&self) -> Arc<AtomicUsize> {
        self.state.workers.clone()
    }

    /// Serves until `shutdown` completes.
    pub async fn serve(
        self,
        shutdown: impl std::future::Future<Output = ()> + Send + 'static,
    ) -> Result<()> {
        let listener = tokio::net::TcpListener::from_std(self.listener)
            .map_err(|e| Error::Failed(e.to_string()))?;
        let app = router(self.state);
        axum::serve(listener, app)
            .with_graceful_shutdown(shutdown)
            .await
            .map_err(|e| Error::Failed(format!("serving: {e}")))
    }

    /// Serves until the process is stopped (the command line's Ctrl-C), on a small
    /// runtime of its own; rendering runs on its own threads.
    pub fn run(self) -> Result<()> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .map_err(|e| Error::Failed(format!("starting the server's runtime: {e}")))?;
        runtime.block_on(self.serve(std::future::pending()))
    }
}

/// The scene file's text: a regular file of at most the scene files' bound, UTF-8.
fn heliodon_read_scene(path: &Path) -> Result<String> {
    heliodon_fs::read_to_string(path, heliodon::MAX_SCENE_BYTES).map_err(|e| bad(e.to_string()))
}

fn first_line(text: &str) -> String {
    text.lines().next().unwrap_or("").trim().to_string()
}

fn router(state: Arc<AppState>) -> Router {
    Router::new()
        .route("/", get(index))
        .route(
            "/app.js",
            get(|| async { asset(APP_JS, "text/javascript") }),
        )
        .route(
            "/tonemap.js",
            get(|| async { asset(TONEMAP_JS, "text/javascript") }),
        )
        .route("/style.css", get(|| async { asset(STYLE_CSS, "text/css") }))
        .route("/ws", get(socket))
        .route("/video/{id}", get(video))
        .layer(middleware::from_fn_with_state(state.clone(), guard))
        .with_state(state)
}

fn asset(body: &'static str, kind: &'static str) -> Response {
    ([(header::CONTENT_TYPE, kind)], body).into_response()
}

/// A day video this server wrote (by its id in [`Videos`]), nothing else.
async fn video(
    State(state): State<Arc<AppState>>,
    axum::extract::Path(id): axum::extract::Path<String>,
) -> Response {
    let id = id.strip_suffix(".mp4").unwrap_or(&id);
    let bytes = id
        .parse::<usize>()
        .ok()
        .and_then(|id| state.videos.read(id));
    match bytes {
        Some(b) => ([(header::CONTENT_TYPE, "video/mp4")], b).into_response(),
        None => refuse(StatusCode::NOT_FOUND, "no such video"),
    }
}

/// The page; sets the token cookie so the page's modules and socket carry it.
async fn index(State(state): State<Arc<AppState>>) -> Response {
    let cookie = format!(
        "{}={}; Path=/; HttpOnly; SameSite=Strict",
        state.cookie,
        state.token.as_str()
    );
    let mut response = asset(INDEX_HTML, "text/html; charset=utf-8");
    if let Ok(v) = HeaderValue::from_str(&cookie) {
        response.headers_mut().insert(header::SET_COOKIE, v);
    }
    response
}

/// Every request: the Host must be this server, the Origin (when sent; always for the
/// socket) this server's page, and the token in the query or the cookie.
async fn guard(State(state): State<Arc<AppState>>, request: Request, next: Next) -> Response {
    let headers = request.headers();
    let text = |name: header::HeaderName| headers.get(name).and_then(|v| v.to_str().ok());
    if !state.hosts.host_ok(text(header::HOST)) {
        return refuse(
            StatusCode::FORBIDDEN,
            "the Host header does not name this server",
        );
    }
    let is_socket = request.uri().path() == "/ws";
    if !state.hosts.origin_ok(text(header::ORIGIN), is_socket) {
        return refuse(
            StatusCode::FORBIDDEN,
            "the Origin is not this server's page",
        );
    }
    let from_query = request
        .uri()
        .query()
        .into_iter()
        .flat_map(|q| q.split('&'))
        .filter_map(|kv| kv.strip_prefix("token="))
        .any(|t| state.token.matches(t));
    if !(from_query
        || cookie_token(headers, &state.cookie).is_some_and(|t| state.token.matches(&t)))
    {
        return refuse(
            StatusCode::UNAUTHORIZED,
            "a valid token is required (use the URL heliodon view printed)",
        );
    }
    let mut response = next.run(request).await;
    let h = response.headers_mut();
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static("default-src 'self'; img-src 'self' data: blob:; connect-src 'self'; frame-ancestors 'none'"),
    );
    response
}

fn cookie_token(headers: &HeaderMap, name: &str) -> Option<String> {
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|kv| kv.trim().split_once('='))
        .find(|(k, _)| *k == name)
        .map(|(_, v)| v.to_string())
}

fn refuse(status: StatusCode, message: &str) -> Response {
    (
        status,
        [(header::CONTENT_TYPE, "text/plain")],
        format!("{message}\n"),
    )
        .into_response()
}

async fn socket(State(state): State<Arc<AppState>>, upgrade: WebSocketUpgrade) -> Response {
    if state.pages.fetch_add(1, Ordering::SeqCst) >= MAX_PAGES {
        state.pages.fetch_sub(1, Ordering::SeqCst);
        return refuse(
            StatusCode::SERVICE_UNAVAILABLE,
            "too many pages open on this server",
        );
    }
    upgrade
        .max_message_size(MAX_MESSAGE_BYTES)
        .max_frame_size(MAX_MESSAGE_BYTES)
        .on_upgrade(move |ws| async move {
            session(ws, &state).await;
            state.pages.fetch_sub(1, Ordering::SeqCst);
        })
        .into_response()
}

/// What a page sends.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum ClientMessage {
    /// Render this view (a new generation; the old one is dropped).
    View { generation: u32, params: ViewParams },
    /// Save the image or the scene.
    Save {
        what: String,
        operator: String,
        exposure_ev: f32,
        gamma18: bool,
        /// The operator's parameters (see [`SaveRequest::params`]).
        #[serde(default)]
        params: std::collections::BTreeMap<String, Value>,
    },
    /// The panoramas under the scene's folder.
    ListPanoramas,
    /// Render the current view's day in the background, then serve its video.
    RenderDay {
        /// Frame width, px.
        width: u32,
        /// Frames from sunrise to sunset.
        frames: u32,
        /// Samples per pixel.
        spp: u32,
    },
    /// Stop the day render after its current frame.
    CancelDay,
}

/// Tokens of a token bucket: `RATE_BURST` at once, `RATE_PER_SECOND` after.
struct Bucket {
    tokens: f64,
    at: Instant,
}

impl Bucket {
    fn take(&mut self) -> bool {
        let now = Instant::now();
        self.tokens = (self.tokens + now.duration_since(self.at).as_secs_f64() * RATE_PER_SECOND)
            .min(RATE_BURST);
        self.at = now;
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

async fn session(mut ws: WebSocket, state: &Arc<AppState>) {
    let (commands, commands_rx) = std::sync::mpsc::channel::<Command>();
    let (frames, mut frames_rx) = watch::channel::<Option<Bytes>>(None);
    let (texts, mut texts_rx) = mpsc::channel::<String>(64);
    let texts_for_day = texts.clone();
    let source = state.source.clone();
    let workers = state.workers.clone();
    let spawned = std::thread::Builder::new()
        .name("heliodon-view-render".into())
        .spawn(move || worker::run(source, commands_rx, frames, texts, &workers));
    if spawned.is_err() {
        let _ = close(&mut ws, 1011, "could not start a render thread").await;
        return;
    }
    let params = match ViewParams::from_scene(&state.source.table) {
        Ok(p) => p,
        Err(e) => {
            let _ = close(&mut ws, 1011, &e.to_string()).await;
            return;
        }
    };
    let hello = json!({
        "type": "hello",
        "params": params,
        "sun_times": sun_times(&params),
        "sun_path": sun_path(&params),
        "sky_models": SKY_MODELS,
        "aerosols": heliodon_atmosphere::AerosolType::ALL.map(|t| t.name()),
        "operators": crate::TONEMAP_OPERATORS,
        "tonemap": crate::save::page_tonemap(&state.source.table),
        "scene": format!("{}.toml", state.source.stem),
        "max_spp": state.source.max_spp,
        "limits": {"max_message_bytes": MAX_MESSAGE_BYTES, "messages_per_second": RATE_PER_SECOND},
    });
    if ws
        .send(Message::Text(hello.to_string().into()))
        .await
        .is_err()
    {
        return;
    }
    // The last view the page asked for (what "Render day" renders), and its day job, which
    // is cancelled when the page leaves (dropped with the session).
    let mut view: Option<ViewParams> = Some(params);
    let mut day: Option<DayJob> = None;
    let mut bucket = Bucket {
        tokens: RATE_BURST,
        at: Instant::now(),
    };
    loop {
        tokio::select! {
            incoming = ws.recv() => {
                let text = match incoming {
                    Some(Ok(Message::Text(t))) => t,
                    Some(Ok(Message::Ping(_) | Message::Pong(_))) => continue,
                    Some(Ok(Message::Binary(_))) => {
                        let _ = close(&mut ws, 1003, "binary messages are not accepted").await;
                        return;
                    }
                    // Closed, or a protocol error (an oversized message among them).
                    Some(Ok(Message::Close(_))) | Some(Err(_)) | None => return,
                };
                if !bucket.take() {
                    let _ = close(&mut ws, 1008, "too many messages: slow down").await;
                    return;
                }
                let message: ClientMessage = match serde_json::from_str(text.as_str()) {
                    Ok(m) => m,
                    Err(e) => {
                        let reason = format!("malformed message: {}", first_line(&e.to_string()));
                        let _ = ws.send(Message::Text(json!({"type": "error", "message": reason}).to_string().into())).await;
                        let _ = close(&mut ws, 1007, "malformed message").await;
                        return;
                    }
                };
                let reply = match message {
                    ClientMessage::View { generation, params } => match params.check() {
                        Ok(()) => {
                            let times = sun_times(&params);
                            let path = sun_path(&params);
                            view = Some(params.clone());
                            if commands.send(Command::View { generation, params }).is_err() {
                                return;
                            }
                            json!({"type": "sun_times", "generation": generation, "sun_times": times, "sun_path": path})
                        }
                        Err(e) => json!({"type": "error", "generation": generation, "message": e.to_string()}),
                    },
                    ClientMessage::Save { what, operator, exposure_ev, gamma18, params } => {
                        let request = SaveRequest { what, operator, exposure_ev, gamma18, params };
                        if commands.send(Command::Save(request)).is_err() {
                            return;
                        }
                        continue;
                    }
                    ClientMessage::ListPanoramas => json!({"type": "panoramas", "files": panoramas(&state.source.folder)}),
                    ClientMessage::RenderDay { width, frames, spp } => {
                        let request = DayRequest { width, frames, spp };
                        if day.as_ref().is_some_and(DayJob::running) {
                            json!({"type": "error", "message": "render day: a day is rendering already; cancel it first"})
                        } else {
                            let started = request.check().and_then(|()| {
                                let params = view.clone().ok_or_else(|| bad("no view yet"))?;
                                crate::day::start(state.source.clone(), params, request, texts_for_day.clone(), state.videos.clone())
                            });
                            match started {
                                Ok(job) => {
                                    day = Some(job);
                                    continue;
                                }
                                Err(e) => json!({"type": "error", "message": format!("render day: {e}")}),
                            }
                        }
                    }
                    ClientMessage::CancelDay => {
                        if let Some(job) = day.as_ref().filter(|j| j.running()) {
                            job.cancel();
                        }
                        continue;
                    }
                };
                if ws.send(Message::Text(reply.to_string().into())).await.is_err() {
                    return;
                }
            }
            changed = frames_rx.changed() => {
                if changed.is_err() {
                    let _ = close(&mut ws, 1011, "the render worker stopped").await;
                    return;
                }
                let frame = frames_rx.borrow_and_update().clone();
                if let Some(frame) = frame {
                    if ws.send(Message::Binary(frame)).await.is_err() {
                        return;
                    }
                }
            }
            Some(text) = texts_rx.recv() => {
                if ws.send(Message::Text(text.into())).await.is_err() {
                    return;
                }
            }
        }
    }
}

async fn close(
    ws: &mut WebSocket,
    code: u16,
    reason: &str,
) -> std::result::Result<(), axum::Error> {
    let reason: String = reason.chars().take(100).collect();
    ws.send(Message::Close(Some(CloseFrame {
        code,
        reason: reason.into(),
    })))
    .await?;
    // Give the close a moment to reach the page before the socket is dropped.
    tokio::time::sleep(Duration::from_millis(20)).await;
    Ok(())
}

/// The day's marks for the "Time of day" slider, minutes after local midnight.
fn sun_times(params: &ViewParams) -> Value {
    let (Ok(place), Ok(date)) = (params.place(), params.date()) else {
        return Value::Null;
    };
    let Ok(events) = place.sun_times(date) else {
        return Value::Null;
    };
    let minutes = |e: SunEvent| {
        events
            .get(e)
            .map(|t| (t - events.midnight).num_seconds() as f64 / 60.0)
    };
    json!({
        "civil_dawn": minutes(SunEvent::CivilDawn),
        "sunrise": minutes(SunEvent::Sunrise),
        "solar_noon": minutes(SunEvent::SolarNoon),
        "sunset": minutes(SunEvent::Sunset),
        "civil_dusk": minutes(SunEvent::CivilDusk),
        "polar_day": events.polar_day,
        "polar_night": events.polar_night,
    })
}

/// Minutes between the points of the day's sun path.
const SUN_PATH_STEP_MIN: u32 = 10;

/// The day's sun path for the HUD's dome, by NREL SPA at the view's place and date:
/// `points`, `[minutes after local midnight, true elevation °, compass azimuth °]` every
/// [`SUN_PATH_STEP_MIN`] minutes over the whole day (the page draws the part above the
/// horizon), and `sun`, `[elevation °, azimuth °]` at the view's time.
pub fn sun_path(params: &ViewParams) -> Value {
    let (Ok(place), Ok(date), Ok(clock)) = (params.place(), params.date(), params.clock()) else {
        return Value::Null;
    };
    let angles = |t| {
        place
            .sun(t)
            .ok()
            .map(|s| [90.0 - s.zenith.to_degrees(), s.azimuth.to_degrees()])
    };
    let points: Vec<[f64; 3]> = (0..=24 * 60 / SUN_PATH_STEP_MIN)
        .filter_map(|k| {
            let minutes = (k * SUN_PATH_STEP_MIN).min(24 * 60 - 1);
            let clock = chrono::NaiveTime::from_num_seconds_from_midnight_opt(minutes * 60, 0)?;
            let [el, az] = angles(place.local(date, clock))?;
            Some([f64::from(minutes), el, az])
        })
        .collect();
    json!({"points": points, "sun": angles(place.local(date, clock))})
}

/// Radiance panoramas (`.hdr`, `.exr`, `.pfm`) under `folder`, relative names; links that
/// lead out of the folder are left out.
fn panoramas(folder: &Path) -> Vec<String> {
    let mut found = Vec::new();
    let mut stack = vec![(folder.to_path_buf(), 0usize)];
    while let Some((dir, depth)) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten().take(10_000) {
            let path = entry.path();
            let Ok(kind) = entry.file_type() else {
                continue;
            };
            if kind.is_dir() && depth + 1 < PANORAMA_DEPTH {
                stack.push((path, depth + 1));
            } else if matches!(
                heliodon_image::Format::from_path(&path),
                Ok(heliodon_image::Format::Rgbe
                    | heliodon_image::Format::Exr
                    | heliodon_image::Format::Pfm)
            ) {
                if let Ok(name) = path.strip_prefix(folder) {
                    let name = name.to_string_lossy().into_owned();
                    if resolve_under(folder, &name).is_ok() && found.len() < MAX_PANORAMAS {
                        found.push(name);
                    }
                }
            }
        }
    }
    found.sort();
    found
}
