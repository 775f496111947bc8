//! "Render day": the day's sequence of the current view, rendered in the background as
//! `heliodon render` renders a scene with `[animation]` (the facade's [`Sequence`]: frame
//! files, contact sheet, animated PNG and the H.264 video), into a fresh folder under the
//! scene's folder, `<scene>-day-<n>/`, with progress and cancellation over the page's socket.
//!
//! Sharing the cores: the job renders on a rayon pool of its own with [`DAY_THREADS`]
//! thread, while the page's render worker keeps the global pool (one thread per core), so
//! on 2 cores the interactive view keeps about two thirds of the machine while a day
//! renders. It renders one frame per [`Sequence::run`] and checks for a cancel between
//! frames, so a cancel or the page leaving stops it within one small frame. A cancelled (or
//! failed) day removes the frames it wrote, and its folder.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use heliodon::{FrameRange, Progress, Scene, Sequence, SequenceOptions};
use serde::Deserialize;
use serde_json::json;
use tokio::sync::mpsc;
use toml::{Table, Value};

use crate::error::{bad, Error, Result};
use crate::params::ViewParams;
use crate::worker::Source;

/// Frame width of a day render, pixels (the height keeps the scene's aspect).
pub const DAY_WIDTH: (u32, u32) = (16, 960);
/// Frames from sunrise to sunset.
pub const DAY_FRAMES: (u32, u32) = (2, 96);
/// Samples per pixel of each frame.
pub const DAY_SPP: (u32, u32) = (1, 256);
/// Threads of the day job's own rayon pool.
pub const DAY_THREADS: usize = 1;
/// Day folders tried per scene.
const MAX_DAYS: u32 = 999;
/// Videos the server serves at most (the page's "Render day" results).
const MAX_VIDEOS: usize = 256;
/// Largest video served, bytes.
const MAX_VIDEO_BYTES: u64 = 512 << 20;
/// Least time between two progress messages.
const PROGRESS_INTERVAL: Duration = Duration::from_millis(100);

/// What the page asks: `{"type": "render_day", "width", "frames", "spp"}`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DayRequest {
    /// Frame width, pixels, in [`DAY_WIDTH`].
    pub width: u32,
    /// Frames from sunrise to sunset, in [`DAY_FRAMES`].
    pub frames: u32,
    /// Samples per pixel, in [`DAY_SPP`].
    pub spp: u32,
}

impl DayRequest {
    /// Checks every value (one line naming it).
    pub fn check(&self) -> Result<()> {
        for (what, v, (lo, hi)) in [
            ("day width", self.width, DAY_WIDTH),
            ("day frames", self.frames, DAY_FRAMES),
            ("day spp", self.spp, DAY_SPP),
        ] {
            if !(lo..=hi).contains(&v) {
                return Err(bad(format!("{what} {v} is outside [{lo}, {hi}]")));
            }
        }
        Ok(())
    }
}

/// The files the server wrote and may serve (`/video/<id>`): nothing else is served.
#[derive(Default)]
pub struct Videos(Mutex<Vec<PathBuf>>);

impl Videos {
    /// Registers `path`; its id, or `None` when the list is full.
    pub fn add(&self, path: PathBuf) -> Option<usize> {
        let mut list = self.0.lock().ok()?;
        if list.len() >= MAX_VIDEOS {
            return None;
        }
        list.push(path);
        Some(list.len() - 1)
    }

    /// The bytes of video `id`, when the server wrote it and it is still a regular file of
    /// bounded size.
    pub fn read(&self, id: usize) -> Option<Vec<u8>> {
        let path = self.0.lock().ok()?.get(id)?.clone();
        let meta = std::fs::symlink_metadata(&path).ok()?;
        if !meta.is_file() || meta.len() > MAX_VIDEO_BYTES {
            return None;
        }
        std::fs::read(path).ok()
    }
}

/// A day render in the background; cancelled when dropped (the page left).
pub struct DayJob {
    cancel: Arc<AtomicBool>,
    /// Set before the job's last message (`day_done`, `day_cancelled` or `error`), so that
    /// a client answering that message at once with a new day is not refused while the
    /// thread is still winding down.
    finished: Arc<AtomicBool>,
    thread: std::thread::JoinHandle<()>,
}

impl DayJob {
    /// Asks the job to stop after the frame in progress.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::SeqCst);
    }

    /// Whether it is still working.
    pub fn running(&self) -> bool {
        !self.finished.load(Ordering::SeqCst) && !self.thread.is_finished()
    }
}

impl Drop for DayJob {
    fn drop(&mut self) {
        self.cancel();
    }
}

/// The scene file of the day: the view (`params` written into the source scene), the
/// `[animation]` from sunrise to sunset at its place and date, small frames, the output
/// in `folder_name` under the scene's folder.
pub fn day_table(
    source: &Source,
    params: &ViewParams,
    request: &DayRequest,
    folder_name: &str,
) -> Result<Table> {
    request.check()?;
    let mut table = params.apply(&source.table)?;
    let film = table
        .entry("film")
        .or_insert_with(|| Value::Table(Table::new()))
        .as_table_mut()
        .ok_or_else(|| bad("[film] is not a table"))?;
    let size =
        |key: &str, default: i64| film.get(key).and_then(Value::as_integer).unwrap_or(default);
    let (w, h) = (size("width", 640).max(1), size("height", 480).max(1));
    let width = i64::from(request.width);
    let height = ((width * h) as f64 / w as f64).round().max(1.0) as i64;
    film.insert("width".into(), Value::Integer(width));
    film.insert("height".into(), Value::Integer(height));
    film.insert("spp".into(), Value::Integer(i64::from(request.spp)));
    film.insert(
        "output".into(),
        Value::String(format!("{folder_name}/day.png")),
    );
    let mut animation = Table::new();
    animation.insert("start".into(), Value::String("sunrise".into()));
    animation.insert("end".into(), Value::String("sunset".into()));
    animation.insert("frames".into(), Value::Integer(i64::from(request.frames)));
    table.insert("animation".into(), Value::Table(animation));
    Ok(table)
}

/// Makes the first `<stem>-day-<n>` folder that does not exist in the scene's folder
/// (`create_dir`, so it is this server's own even with another writer about) and returns
/// its name.
fn fresh_folder(source: &Source) -> Result<String> {
    for n in 1..=MAX_DAYS {
        let name = format!("{}-day-{n}", source.stem);
        match std::fs::create_dir(source.folder.join(&name)) {
            Ok(()) => return Ok(name),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => {
                return Err(Error::Failed(format!(
                    "making the day's folder {name}: {e}"
                )))
            }
        }
    }
    Err(bad(format!(
        "{MAX_DAYS} day renders already: clear some out"
    )))
}

/// Removes what a cancelled or failed day wrote into its fresh `folder`: the regular files
/// named as the sequence names its outputs (`day_0003.png`, `day_0003_alpha.png`,
/// `day_0003.json`, `day.mp4` …, all starting with `day`), then the folder if nothing else
/// is left in it. Whether the folder is gone.
fn remove_day(folder: &Path) -> bool {
    if let Ok(entries) = std::fs::read_dir(folder) {
        for entry in entries.flatten() {
            let ours = entry.file_name().to_string_lossy().starts_with("day");
            if ours && entry.file_type().is_ok_and(|t| t.is_file()) {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
    std::fs::remove_dir(folder).is_ok()
}

/// Starts the day render of `params`; messages go to `texts`: `day_started`,
/// `day_progress` (`done` and `total` image rows), then `day_done` (the video's id for
/// `/video/<id>` and its file), `day_cancelled` or `error`.
pub fn start(
    source: Arc<Source>,
    params: ViewParams,
    request: DayRequest,
    texts: mpsc::Sender<String>,
    videos: Arc<Videos>,
) -> Result<DayJob> {
    request.check()?;
    let folder_name = fresh_folder(&source)?;
    let folder = source.folder.join(&folder_name);
    let text = day_table(&source, &params, &request, &folder_name).and_then(|table| {
        toml::to_string(&table).map_err(|e| Error::Failed(format!("scene TOML: {e}")))
    });
    let text = match text {
        Ok(t) => t,
        Err(e) => {
            remove_day(&folder);
            return Err(e);
        }
    };
    let cancel = Arc::new(AtomicBool::new(false));
    let stop = cancel.clone();
    let finished = Arc::new(AtomicBool::new(false));
    let finishing = finished.clone();
    let thread = std::thread::Builder::new()
        .name("heliodon-view-day".into())
        .spawn(move || {
            let say = |v: serde_json::Value| {
                let _ = texts.blocking_send(v.to_string());
            };
            let progress_say = |v: serde_json::Value| {
                let _ = texts.try_send(v.to_string());
            };
            let result = rayon::ThreadPoolBuilder::new()
                .num_threads(DAY_THREADS)
                .thread_name(|_| "heliodon-view-day-render".into())
                .build()
                .map_err(|e| Error::Failed(format!("day render threads: {e}")))
                .and_then(|pool| {
                    pool.install(|| render(&source, &text, &folder_name, &stop, &say, &progress_say))
                });
            finishing.store(true, Ordering::SeqCst);
            match result {
                Ok(Some(video)) => {
                    let file = format!("{folder_name}/day.mp4");
                    match videos.add(video) {
                        Some(id) => say(json!({"type": "day_done", "video": id, "file": file})),
                        None => say(json!({"type": "error", "message": "too many videos served: restart heliodon view"})),
                    }
                }
                Ok(None) => {
                    let removed = remove_day(&folder);
                    say(json!({"type": "day_cancelled", "folder": folder_name, "removed": removed}));
                }
                Err(e) => {
                    remove_day(&folder);
                    say(json!({"type": "error", "message": format!("render day: {e}")}));
                }
            }
        })
        .map_err(|e| Error::Failed(format!("starting the day render: {e}")))?;
    Ok(DayJob {
        cancel,
        finished,
        thread,
    })
}

/// Renders the day frame by frame (each a [`Sequence::run`] of one frame, so a cancel
/// takes effect between frames); the last run assembles the video. `None` when cancelled.
fn render(
    source: &Source,
    text: &str,
    folder_name: &str,
    cancel: &AtomicBool,
    say: &(dyn Fn(serde_json::Value) + Sync),
    progress_say: &(dyn Fn(serde_json::Value) + Sync),
) -> Result<Option<PathBuf>> {
    let scene = Scene::from_toml_str(text, &source.folder)?;
    let frames = scene.frames().len();
    let rows_per_frame = scene.description().film.height as u64;
    let total = rows_per_frame * frames as u64;
    say(json!({"type": "day_started", "folder": folder_name, "frames": frames, "total": total}));
    let done = AtomicU64::new(0);
    let last = Mutex::new(Instant::now());
    let started = Instant::now();
    for index in 0..frames {
        if cancel.load(Ordering::SeqCst) {
            return Ok(None);
        }
        let options = SequenceOptions {
            frames: Some(FrameRange {
                first: index,
                last: index,
            }),
            // The page's own folder under the scene's (a scene from text has no folder of
            // its own for the output policy).
            output: Some(source.folder.join(folder_name).join("day.png")),
            ..SequenceOptions::default()
        };
        let sequence = Sequence::new(&scene, options)?;
        let progress = |p: Progress| {
            if let Progress::Row = p {
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Ok(mut at) = last.try_lock() {
                    if at.elapsed() >= PROGRESS_INTERVAL {
                        *at = Instant::now();
                        // A full queue: the page gets the next one.
                        progress_say(json!({"type": "day_progress", "done": n, "total": total}));
                    }
                }
            }
        };
        let report = sequence.run(&progress)?;
        if index + 1 == frames {
            let video = report
                .assembled
                .map(|a| a.video)
                .ok_or_else(|| Error::Failed("the day's video was not assembled".into()))?;
            say(
                json!({"type": "day_progress", "done": total, "total": total, "seconds": started.elapsed().as_secs_f64()}),
            );
            return Ok(Some(video));
        }
    }
    Err(Error::Failed("the day has no frames".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_are_checked() {
        let ok = DayRequest {
            width: 64,
            frames: 4,
            spp: 2,
        };
        ok.check().unwrap();
        for bad in [
            DayRequest { width: 8, ..ok },
            DayRequest { width: 5000, ..ok },
            DayRequest { frames: 1, ..ok },
            DayRequest { frames: 1000, ..ok },
            DayRequest { spp: 0, ..ok },
        ] {
            assert!(bad.check().is_err(), "{bad:?}");
        }
    }
}
