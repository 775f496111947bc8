//! The render worker: one OS thread per connected page (never the async runtime), which
//! renders progressive passes of the current view and accumulates them. A new view
//! abandons the pass in flight (the renderer asks between rows) and the accumulation; the
//! worker ends when its page goes.
//!
//! A new scene loads with coarse lights ([`LightDetail::Preview`]: a 64 × 32 sky map, the
//! atmosphere's coarse sky-view table), which the quick first look uses at once; the full
//! lights are built next on the worker's light thread (one build at a time, the newest
//! view's, in a thread pool of its own so that it shares the cores with a newer view's
//! first look instead of queueing it behind the table's rows), and the accumulating passes
//! wait for them. So a dragged slider gets a first look per change while the full tables
//! follow.
//!
//! Pass `k` takes sample index `k` of every pixel's stream with the scene's seed
//! ([`heliodon::ProgressiveFilm`]), so the view after `n` passes is bit for bit what
//! `heliodon render` of the saved scene (`[film] spp = n`) gives.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::mpsc::{RecvTimeoutError, Sender};
use std::sync::{Arc, Condvar, Mutex, OnceLock, PoisonError};
use std::time::{Duration, Instant};

use axum::body::Bytes;
use heliodon::{LightDetail, Lights, ProgressiveFilm, RenderOptions, RenderSettings, Scene};
use heliodon_image::RgbImage;
use serde_json::json;
use tokio::sync::{mpsc, watch};

use crate::error::{Error, Result};
use crate::frame::encode_frame;
use crate::hud::hud;
use crate::params::ViewParams;
use crate::save::{save, SaveRequest};

/// What the page asks of its worker.
pub enum Command {
    /// Render this view from scratch (a new generation).
    View {
        /// The page's generation id, echoed in every frame of this view.
        generation: u32,
        /// The view's parameters.
        params: ViewParams,
    },
    /// Save the image accumulated so far, or the scene that reproduces it.
    Save(SaveRequest),
}

/// The scene file the viewer was started on, shared by its workers.
pub struct Source {
    /// The scene file, parsed.
    pub table: toml::Table,
    /// Its folder: the base of its relative paths, and the only folder the page may read
    /// or write.
    pub folder: PathBuf,
    /// The scene file's stem, for saved files' names.
    pub stem: String,
    /// Samples per pixel after which a view stops refining.
    pub max_spp: u32,
}

/// Counts the workers alive (for tests and the status line).
pub struct Alive(Arc<AtomicUsize>);

impl Alive {
    fn new(counter: &Arc<AtomicUsize>) -> Alive {
        counter.fetch_add(1, Ordering::SeqCst);
        Alive(counter.clone())
    }
}

impl Drop for Alive {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// One view being refined.
struct Accumulation {
    generation: u32,
    params: ViewParams,
    scene: Scene,
    /// The scene file text with the view written in (what "Save scene" writes).
    table: toml::Table,
    settings: RenderSettings,
    /// The passes so far: the per-pixel sums of the batch render's film.
    film: ProgressiveFilm,
    preview_sent: bool,
    hud_sent: bool,
    /// The HUD's numbers once computed: they depend on the place, time and sky, not on the
    /// camera, so an orbit sends them again without the sky model's integral.
    hud: Arc<OnceLock<serde_json::Value>>,
    started: Instant,
    /// How long loading the view's scene took (meshes, BVH, sky), ms.
    build_ms: f64,
    /// How long the quick first look took to render, ms.
    preview_ms: f64,
    /// Where the scene's full lights are.
    lights: LightState,
    /// From the start to the full lights installed, ms.
    lights_ms: f64,
}

/// Where an accumulation's full lights are.
#[derive(Clone, Copy, PartialEq)]
enum LightState {
    /// To be built once the first look is out.
    Wanted,
    /// Being built: the build's ticket.
    Pending(u64),
    /// In the scene.
    Full,
}

/// A build of a scene's full lights (or, in tests, of anything), run on the light thread.
type LightJob<T> = Box<dyn FnOnce() -> T + Send>;

/// The worker's light thread: builds the newest view's full lights while the render thread
/// shows its first look (an atmosphere's sky-view table takes a few hundred ms). One build
/// runs at a time; the jobs queued behind it are superseded by the newest, which runs
/// next, and results carry their ticket, so a stale result is recognised and dropped.
/// During a time-of-day drag at most one build runs, and the last view's is the one that
/// runs last. (A build already running finishes: the library's light build has no stop.)
struct LightBuilder<T = heliodon::Result<Lights>> {
    jobs: Sender<(u64, LightJob<T>)>,
    results: Receiver<(u64, T)>,
    next_ticket: u64,
}

impl<T: Send + 'static> LightBuilder<T> {
    fn new() -> std::io::Result<LightBuilder<T>> {
        let (jobs, job_rx) = std::sync::mpsc::channel::<(u64, LightJob<T>)>();
        let (result_tx, results) = std::sync::mpsc::channel();
        std::thread::Builder::new()
            .name("heliodon-view-lights".into())
            .spawn(move || {
                let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
                // Without a pool (no threads left) the build runs on the global one.
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|i| format!("heliodon-view-lights-{i}"))
                    .build()
                    .ok();
                while let Ok(mut job) = job_rx.recv() {
                    while let Ok(newer) = job_rx.try_recv() {
                        job = newer;
                    }
                    let (ticket, build) = job;
                    let built = match &pool {
                        Some(pool) => pool.install(build),
                        None => build(),
                    };
                    if result_tx.send((ticket, built)).is_err() {
                        return;
                    }
                }
            })?;
        Ok(LightBuilder {
            jobs,
            results,
            next_ticket: 0,
        })
    }

    /// Queues `job`, superseding any job not started yet; the ticket its result will carry.
    fn submit_job(&mut self, job: LightJob<T>) -> u64 {
        self.next_ticket += 1;
        // A closed thread shows as a missing result (the wait below reports it).
        let _ = self.jobs.send((self.next_ticket, job));
        self.next_ticket
    }
}

impl LightBuilder {
    /// Queues `scene`'s full lights; the ticket its result will carry.
    fn submit(&mut self, scene: &Scene) -> u64 {
        self.submit_job(Box::new(scene.lights_builder(LightDetail::Full)))
    }
}

/// An image to encode and send: the image, its generation, spp and whether it is the quick
/// first look.
struct Unsent {
    image: RgbImage,
    generation: u32,
    spp: u32,
    preview: bool,
}

/// The worker's frame encoder: encodes the newest image in RGBE and hands it to the page's
/// socket on a thread of its own, so that the render thread starts the next pass at once
/// instead of leaving the cores idle while it encodes (a few ms a frame at 480 × 270).
/// It holds one image: a newer one replaces an image not yet encoded (the page shows only
/// the newest frame anyway); every frame goes through it, so frames leave in order.
struct Encoder {
    slot: Arc<(Mutex<EncoderSlot>, Condvar)>,
}

/// What the render thread and the encoder share.
#[derive(Default)]
struct EncoderSlot {
    next: Option<Unsent>,
    closed: bool,
}

impl Encoder {
    fn new(frames: Arc<watch::Sender<Option<Bytes>>>) -> std::io::Result<Encoder> {
        let slot = Arc::new((Mutex::new(EncoderSlot::default()), Condvar::new()));
        let shared = slot.clone();
        std::thread::Builder::new()
            .name("heliodon-view-encode".into())
            .spawn(move || {
                let (lock, ready) = &*shared;
                loop {
                    let unsent = {
                        let mut s = lock.lock().unwrap_or_else(PoisonError::into_inner);
                        loop {
                            if s.closed {
                                return;
                            }
                            if let Some(u) = s.next.take() {
                                break u;
                            }
                            s = ready.wait(s).unwrap_or_else(PoisonError::into_inner);
                        }
                    };
                    let frame =
                        encode_frame(&unsent.image, unsent.generation, unsent.spp, unsent.preview);
                    frames.send_replace(Some(Bytes::from(frame)));
                }
            })?;
        Ok(Encoder { slot })
    }

    /// Queues `unsent`, replacing an image not encoded yet.
    fn send(&self, unsent: Unsent) {
        let (lock, ready) = &*self.slot;
        lock.lock().unwrap_or_else(PoisonError::into_inner).next = Some(unsent);
        ready.notify_one();
    }
}

impl Drop for Encoder {
    fn drop(&mut self) {
        let (lock, ready) = &*self.slot;
        lock.lock().unwrap_or_else(PoisonError::into_inner).closed = true;
        ready.notify_one();
    }
}

impl Accumulation {
    /// Samples per pixel so far.
    fn spp(&self) -> u32 {
        self.film.samples()
    }
}

/// The page's commands: the channel, and those taken off it while a pass was asking
/// whether to stop.
struct Inbox {
    channel: Mutex<Receiver<Command>>,
    taken: Mutex<VecDeque<Command>>,
}

/// The page's channel closed.
struct Gone;

impl Inbox {
    fn new(channel: Receiver<Command>) -> Inbox {
        Inbox {
            channel: Mutex::new(channel),
            taken: Mutex::new(VecDeque::new()),
        }
    }

    /// The next command, waiting for one when `wait`.
    fn next(&self, wait: bool) -> std::result::Result<Option<Command>, Gone> {
        if let Some(c) = self
            .taken
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .pop_front()
        {
            return Ok(Some(c));
        }
        let channel = self.channel.lock().unwrap_or_else(PoisonError::into_inner);
        if wait {
            return channel.recv().map(Some).map_err(|_| Gone);
        }
        match channel.try_recv() {
            Ok(c) => Ok(Some(c)),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => Err(Gone),
        }
    }

    /// Whether a new view (or the page's leaving) waits: what abandons a pass. Called
    /// from the render threads between rows.
    fn view_waiting(&self) -> bool {
        let mut taken = self.taken.lock().unwrap_or_else(PoisonError::into_inner);
        let channel = self.channel.lock().unwrap_or_else(PoisonError::into_inner);
        loop {
            match channel.try_recv() {
                Ok(c) => taken.push_back(c),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => return true,
            }
        }
        taken.iter().any(|c| matches!(c, Command::View { .. }))
    }
}

/// Runs the worker until `commands` closes or nobody watches `frames`.
pub fn run(
    source: Arc<Source>,
    commands: Receiver<Command>,
    frames: watch::Sender<Option<Bytes>>,
    texts: mpsc::Sender<String>,
    alive: &Arc<AtomicUsize>,
) {
    let _alive = Alive::new(alive);
    let inbox = Inbox::new(commands);
    let frames = Arc::new(frames);
    let (Ok(mut lights), Ok(encoder)) = (LightBuilder::new(), Encoder::new(frames.clone())) else {
        let _ = texts.try_send(
            json!({"type": "error", "message": "no thread for the lights or frames could be started"})
                .to_string(),
        );
        return;
    };
    let mut current: Option<Accumulation> = None;
    let say = |value: serde_json::Value| {
        // A full queue means the page is not reading: it gets the next message or none.
        let _ = texts.try_send(value.to_string());
    };
    loop {
        if frames.is_closed() {
            return;
        }
        let refining = current
            .as_ref()
            .is_some_and(|c| !c.preview_sent || c.spp() < source.max_spp);
        let Ok(command) = inbox.next(!refining) else {
            return;
        };
        match command {
            Some(Command::View { generation, params }) => {
                // Only the newest of several queued views is worth starting.
                let mut newest = (generation, params);
                let mut saves = Vec::new();
                loop {
                    match inbox.next(false) {
                        Ok(Some(Command::View { generation, params })) => {
                            newest = (generation, params)
                        }
                        Ok(Some(Command::Save(s))) => saves.push(s),
                        Ok(None) => break,
                        Err(Gone) => return,
                    }
                }
                // An orbit keeps the loaded scene and its lights; anything else loads anew.
                let moved = match current.take() {
                    Some(acc) if acc.params.same_but_camera(&newest.1) => {
                        Some(orbit(&source, acc, newest.0, newest.1.clone()))
                    }
                    _ => None,
                };
                let started = match moved {
                    Some(Ok(acc)) => Ok(acc),
                    _ => start(&source, newest.0, newest.1),
                };
                match started {
                    Ok(acc) => {
                        say(crate::hud::scene_sun(
                            acc.scene.sun_direction(),
                            &acc.params,
                            acc.generation,
                        ));
                        current = Some(acc);
                    }
                    Err(e) => say(
                        json!({"type": "error", "generation": newest.0, "message": e.to_string()}),
                    ),
                }
                for s in saves {
                    say(save_reply(&source, current.as_ref(), s));
                }
                continue;
            }
            Some(Command::Save(request)) => {
                say(save_reply(&source, current.as_ref(), request));
                continue;
            }
            None => {}
        }
        let Some(acc) = current.as_mut() else {
            continue;
        };
        if acc.preview_sent && acc.lights == LightState::Wanted {
            acc.lights = LightState::Pending(lights.submit(&acc.scene));
        }
        if let (true, LightState::Pending(ticket)) = (acc.preview_sent, acc.lights) {
            // The first look is out; the passes need the full lights. Wait a little for
            // them, then look at the page's commands again.
            match lights.results.recv_timeout(Duration::from_millis(2)) {
                Ok((t, Ok(built))) if t == ticket => {
                    acc.lights = LightState::Full;
                    acc.lights_ms = acc.started.elapsed().as_secs_f64() * 1e3;
                    if let Err(e) = acc.scene.set_lights(built) {
                        say(
                            json!({"type": "error", "generation": acc.generation, "message": e.to_string()}),
                        );
                        current = None;
                    }
                }
                Ok((t, Err(e))) if t == ticket => {
                    say(
                        json!({"type": "error", "generation": acc.generation, "message": e.to_string()}),
                    );
                    current = None;
                }
                Ok(_) | Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
            continue;
        }
        let stop = || frames.is_closed() || inbox.view_waiting();
        match step(acc, &stop) {
            Ok(Some(frame)) => encoder.send(frame),
            // Abandoned for a new view: the loop takes it next.
            Ok(None) => continue,
            Err(e) => {
                say(
                    json!({"type": "error", "generation": acc.generation, "message": e.to_string()}),
                );
                current = None;
                continue;
            }
        }
        if acc.spp() >= 1 && !acc.hud_sent {
            acc.hud_sent = true;
            // Where the time to the first images goes (the benchmark reports it).
            let timing = json!({
                "scene": acc.build_ms,
                "first_look": acc.preview_ms,
                "full_lights": acc.lights_ms,
                "to_first_full_pass": acc.started.elapsed().as_secs_f64() * 1e3,
            });
            let generation = acc.generation;
            let with_view = move |mut value: serde_json::Value| {
                value["generation"] = json!(generation);
                value["timing_ms"] = timing;
                value.to_string()
            };
            if let Some(known) = acc.hud.get() {
                let _ = texts.try_send(with_view(known.clone()));
            } else {
                // The sky model's illuminance integral takes a while: off the render thread.
                let (params, texts, cache) = (acc.params.clone(), texts.clone(), acc.hud.clone());
                let _ = std::thread::Builder::new()
                    .name("heliodon-view-hud".into())
                    .spawn(move || {
                        let value = cache.get_or_init(|| hud(&params)).clone();
                        let _ = texts.try_send(with_view(value));
                    });
            }
        }
    }
}

/// Loads the view's scene: the source scene file with the view's parameters written in.
fn start(source: &Source, generation: u32, params: ViewParams) -> Result<Accumulation> {
    let started = Instant::now();
    if let Some(file) = &params.environment {
        crate::security::resolve_under(&source.folder, file)?;
    }
    let table = batch_equivalent(params.apply(&source.table)?);
    let text = toml::to_string(&table).map_err(|e| Error::Failed(format!("scene TOML: {e}")))?;
    let scene = Scene::from_toml_str_with(&text, &source.folder, LightDetail::Preview)?;
    let mut settings = scene.settings(&RenderOptions::default())?;
    settings.spp = 1;
    Ok(Accumulation {
        generation,
        params,
        scene,
        table,
        film: ProgressiveFilm::new(&settings),
        settings,
        preview_sent: false,
        hud_sent: false,
        hud: Arc::new(OnceLock::new()),
        started,
        build_ms: started.elapsed().as_secs_f64() * 1e3,
        preview_ms: 0.0,
        lights: LightState::Wanted,
        lights_ms: 0.0,
    })
}

/// `table` without what the passes do not do (adaptive sampling and denoising, batch
/// only), so that the saved scene renders the view's very pixels.
fn batch_equivalent(mut table: toml::Table) -> toml::Table {
    if let Some(film) = table.get_mut("film").and_then(toml::Value::as_table_mut) {
        film.remove("adaptive_error");
        film.remove("spread");
        film.remove("denoise");
    }
    table
}

/// The same scene seen from another point of its orbit: the camera moved, the
/// accumulation started again.
fn orbit(
    source: &Source,
    mut acc: Accumulation,
    generation: u32,
    params: ViewParams,
) -> Result<Accumulation> {
    let started = Instant::now();
    let p = params.camera_position(&source.table);
    let t = params.look_at(&source.table);
    acc.scene.aim_camera(
        [p[0] as f32, p[1] as f32, p[2] as f32],
        [t[0] as f32, t[1] as f32, t[2] as f32],
    )?;
    acc.table = batch_equivalent(params.apply(&source.table)?);
    acc.params = params;
    acc.generation = generation;
    acc.film.clear();
    acc.preview_sent = false;
    acc.hud_sent = false;
    acc.started = started;
    acc.build_ms = started.elapsed().as_secs_f64() * 1e3;
    if acc.lights == LightState::Full {
        acc.lights_ms = 0.0;
    }
    Ok(acc)
}

/// Side of the first pass's pixels in full-resolution pixels: the first image comes at a
/// sixteenth of a full pass's cost.
const PREVIEW_DIVISOR: u32 = 4;

/// Renders one pass and returns the image to send, or `None` where `stop` abandoned the
/// pass (the accumulation starts again).
fn step(acc: &mut Accumulation, stop: &(dyn Fn() -> bool + Sync)) -> Result<Option<Unsent>> {
    if !acc.preview_sent {
        acc.preview_sent = true;
        let mut quick = acc.settings;
        quick.width = (quick.width / PREVIEW_DIVISOR).max(1);
        quick.height = (quick.height / PREVIEW_DIVISOR).max(1);
        let t = Instant::now();
        let image = acc.scene.render_pass(&quick)?;
        acc.preview_ms = t.elapsed().as_secs_f64() * 1e3;
        return Ok(Some(Unsent {
            image,
            generation: acc.generation,
            spp: 0,
            preview: true,
        }));
    }
    // Sample index spp of every pixel, the scene's seed: the batch render's next sample.
    if !acc.scene.render_progressive_pass(&mut acc.film, stop)? {
        return Ok(None);
    }
    Ok(Some(Unsent {
        image: acc.film.image(),
        generation: acc.generation,
        spp: acc.spp(),
        preview: false,
    }))
}

/// Answers a save request (written atomically under the scene's folder).
fn save_reply(
    source: &Source,
    current: Option<&Accumulation>,
    request: SaveRequest,
) -> serde_json::Value {
    let Some(acc) = current.filter(|a| a.spp() > 0) else {
        return json!({"type": "error", "message": "nothing rendered yet to save"});
    };
    let what = request.what.clone();
    match save(source, &acc.table, &acc.film.image(), acc.spp(), &request) {
        Ok(path) => json!({
            "type": "saved",
            "what": what,
            "file": relative(&source.folder, &path),
            "spp": acc.spp(),
            "generation": acc.generation,
        }),
        Err(e) => json!({"type": "error", "message": e.to_string()}),
    }
}

/// `path` relative to `folder` where it is inside, for the page.
fn relative(folder: &Path, path: &Path) -> String {
    path.strip_prefix(folder)
        .unwrap_or(path)
        .display()
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc::channel;

    #[test]
    fn a_drag_runs_the_build_in_progress_and_then_only_the_newest() {
        let mut builder = LightBuilder::<u64>::new().unwrap();
        let (started_tx, started) = channel();
        let (release, gate) = channel::<()>();
        let ran = Arc::new(Mutex::new(Vec::new()));
        let log = ran.clone();
        let first = builder.submit_job(Box::new(move || {
            log.lock().unwrap().push(1);
            started_tx.send(()).unwrap();
            gate.recv().unwrap();
            1
        }));
        // The first build is running; three more views come while it does.
        started.recv().unwrap();
        let mut last = 0;
        for n in 2..=4 {
            let log = ran.clone();
            last = builder.submit_job(Box::new(move || {
                log.lock().unwrap().push(n);
                n
            }));
        }
        release.send(()).unwrap();
        let results: Vec<(u64, u64)> = (0..2).map(|_| builder.results.recv().unwrap()).collect();
        // The running build finishes with its own ticket (the worker drops it as stale);
        // of the queued ones only the newest ran.
        assert_eq!(results, vec![(first, 1), (last, 4)]);
        assert_eq!(*ran.lock().unwrap(), vec![1, 4]);
    }
}
