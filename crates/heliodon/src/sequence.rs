//! A scene's frames on disk: each frame's layers and a record of what made them, the
//! contact sheet and the animation; resumable, and shardable across machines.
//!
//! Files, for `film.output = "out/day.exr"` and a sequence (a single frame drops `_NNNN`):
//!
//! | file | what |
//! | --- | --- |
//! | `out/day_0007.exr` | radiance, W·m⁻²·sr⁻¹ (not for a `.png` output) |
//! | `out/day_0007.png` | tone mapped, 8-bit sRGB |
//! | `out/day_0007_alpha.png` | coverage of the synthetic objects |
//! | `out/day_0007_shadow.exr` | shadow matte, with holdouts only |
//! | `out/day_0007_spp.png` | samples each pixel took over the most it could (white), with adaptive or spread sampling only |
//! | `out/day_0007.json` | the frame's record: fingerprint, layers, time, sun; written last |
//! | `out/day_sheet.png`, `out/day_anim.png` | contact sheet and animated PNG of all frames |
//! | `out/day.mp4` | H.264 video of all frames, the local time burnt into each |
//!
//! A frame is reused only when its record exists, its fingerprint — a SHA-256 of the heliodon
//! version, the parsed scene, the bytes of every mesh and map it reads, the sampling
//! settings, the exposure and the frame's time — matches, and every layer it lists exists.
//! `--preview` writes `out/day_preview_0007.png` and so on, never a real frame.

use std::path::{Path, PathBuf};
use std::time::Instant;

use heliodon_image::codec::{read_with, write, write_png, ReadOptions, WriteOptions};
use heliodon_image::codecs::apng::write_apng;
use heliodon_image::contact_sheet::{contact_sheet, SheetOptions};
use heliodon_image::resize::downsample_to_width;
use heliodon_image::{write_atomic, PngTransfer, RgbImage};
use heliodon_render::integrator::RenderSettings;
use heliodon_render::scene::description::ExposureMode;
use heliodon_video::{Mp4Writer, MAX_HEIGHT, MAX_WIDTH, MIN_SIZE};
use serde_json::json;
use sha2::{Digest, Sha256};

use crate::display::Meter;
use crate::error::{failed, input, Error, Result};
use crate::scene::{
    canonical, extension, read_bounded, FrameInfo, Refinement, RenderOptions, Scene,
};
use crate::spec::{FrameRange, Shard};

/// Largest input file hashed into a fingerprint, bytes.
const MAX_INPUT_BYTES: u64 = 4 << 30;

/// Width of a contact-sheet tile, px.
const SHEET_TILE_WIDTH: u32 = 240;

/// Delay between animation frames, ms.
const ANIMATION_DELAY_MS: u16 = 250;

/// Frame rate of the video, frames per second: the animation's pace.
const VIDEO_FPS: f64 = 1000.0 / ANIMATION_DELAY_MS as f64;

/// What a sequence does beyond the scene file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SequenceOptions {
    /// Sampling.
    pub render: RenderOptions,
    /// Only these frames.
    pub frames: Option<FrameRange>,
    /// Only this shard of the (selected) frames; a shard never assembles.
    pub shard: Option<Shard>,
    /// Re-render frames even when their record matches.
    pub force: bool,
    /// Exposure mode instead of `[tonemap] exposure_mode`.
    pub exposure_mode: Option<ExposureMode>,
    /// Camera exposure instead of `[tonemap] ev100`.
    pub ev100: Option<f64>,
    /// Output instead of `[film] output` (given by the user, so it may lie anywhere).
    pub output: Option<PathBuf>,
    /// Create every missing folder of the output (without it, only the last one).
    pub mkdir: bool,
}

/// What a sequence reports as it works.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Work is planned: this many image rows will be rendered in all.
    Planned {
        /// Rows of all frames to render.
        rows: u64,
    },
    /// One more row is done.
    Row,
    /// A frame is written.
    FrameDone {
        /// Its number.
        index: usize,
    },
}

/// One frame's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameReport {
    /// Which frame.
    pub info: FrameInfo,
    /// Its PNG.
    pub png: PathBuf,
    /// Whether the frame on disk was up to date and kept.
    pub reused: bool,
    /// Rendering time, s (0 when reused).
    pub seconds: f64,
    /// Samples discarded as not finite.
    pub discarded_samples: u64,
    /// Mean samples a pixel took (fewer than the spp with adaptive sampling; 0 when reused).
    pub mean_spp: f64,
    /// Direction towards the sun in the scene frame.
    pub sun_direction: Option<[f32; 3]>,
}

/// The outputs made from all frames.
#[derive(Clone, Debug, PartialEq)]
pub struct Assembled {
    /// The contact sheet.
    pub sheet: PathBuf,
    /// The animated PNG.
    pub animation: PathBuf,
    /// The H.264 MP4 video.
    pub video: PathBuf,
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct SequenceReport {
    /// The frames this run was to make (after `frames` and `shard`), in order.
    pub frames: Vec<FrameReport>,
    /// The camera exposure of the sequence, when it has one.
    pub exposure: Option<Meter>,
    /// Sheet and animation, when this run made them.
    pub assembled: Option<Assembled>,
    /// The sampling used.
    pub settings: RenderSettings,
    /// The adaptive sampling and denoising used.
    pub refinement: Refinement,
    /// Wall-clock time, s.
    pub seconds: f64,
}

/// A scene's frames on disk.
pub struct Sequence<'a> {
    scene: &'a Scene,
    options: SequenceOptions,
    settings: RenderSettings,
    refinement: Refinement,
    output: PathBuf,
    linear_ext: String,
    selected: Vec<usize>,
    mode: ExposureMode,
    ev100: Option<f64>,
    inputs_digest: String,
}

impl<'a> Sequence<'a> {
    /// Plans the sequence: checks the options, the output policy (docs/render.md,
    /// "Outputs") and that no output is one of the scene's inputs.
    pub fn new(scene: &'a Scene, options: SequenceOptions) -> Result<Sequence<'a>> {
        let settings = scene.settings(&options.render)?;
        let refinement = scene.refinement(&options.render)?;
        let given = options.output.is_some();
        let mut output = options
            .output
            .clone()
            .unwrap_or_else(|| scene.output().to_path_buf());
        if given {
            let ext = extension(&output);
            if !["exr", "hdr", "pfm", "png"].contains(&ext.as_str()) {
                return Err(input(format!(
                    "--output '{}' must end in .exr, .hdr, .pfm or .png",
                    output.display()
                )));
            }
        }
        if options.render.preview {
            let name = format!("{}_preview.{}", stem(&output), extension(&output));
            output = output.with_file_name(name);
        }
        let linear_ext = extension(&output);
        let all = scene.frames().len();
        let mut selected: Vec<usize> = match options.frames {
            Some(range) => range.within(all)?.collect(),
            None => (0..all).collect(),
        };
        if let Some(shard) = options.shard {
            selected = shard.part(&selected).to_vec();
        }
        let mode = options
            .exposure_mode
            .unwrap_or(scene.description().tonemap.exposure_mode);
        let ev100 = options.ev100.or(scene.description().tonemap.ev100);
        if let Some(ev) = ev100 {
            crate::spec::EV100.check(ev)?;
        }
        let sequence = Sequence {
            scene,
            options,
            settings,
            refinement,
            output,
            linear_ext,
            selected,
            mode,
            ev100,
            inputs_digest: String::new(),
        };
        sequence.check_outputs(given)?;
        let inputs_digest = sequence.digest_inputs()?;
        Ok(Sequence {
            inputs_digest,
            ..sequence
        })
    }

    /// Whether the scene has more than one frame.
    fn is_sequence(&self) -> bool {
        self.scene.frames().len() > 1
    }

    /// The output path of frame `index`'s `layer` (`None`: the main image) with `ext`.
    pub fn layer_path(&self, index: usize, layer: Option<&str>, ext: &str) -> PathBuf {
        let mut name = stem(&self.output);
        if self.is_sequence() {
            name.push_str(&format!("_{index:04}"));
        }
        if let Some(layer) = layer {
            name.push('_');
            name.push_str(layer);
        }
        self.output.with_file_name(format!("{name}.{ext}"))
    }

    /// Frame `index`'s PNG.
    pub fn png_path(&self, index: usize) -> PathBuf {
        self.layer_path(index, None, "png")
    }

    /// Frame `index`'s record.
    pub fn record_path(&self, index: usize) -> PathBuf {
        self.layer_path(index, None, "json")
    }

    /// The contact sheet.
    pub fn sheet_path(&self) -> PathBuf {
        self.output
            .with_file_name(format!("{}_sheet.png", stem(&self.output)))
    }

    /// The animated PNG.
    pub fn animation_path(&self) -> PathBuf {
        self.output
            .with_file_name(format!("{}_anim.png", stem(&self.output)))
    }

    /// The MP4 video.
    pub fn mp4_path(&self) -> PathBuf {
        self.output
            .with_file_name(format!("{}.mp4", stem(&self.output)))
    }

    /// Every layer frame `index` writes, in the order written (the record comes after).
    fn layers(&self, index: usize) -> Vec<PathBuf> {
        let mut out = Vec::new();
        if self.linear_ext != "png" {
            out.push(self.layer_path(index, None, &self.linear_ext));
        }
        out.push(self.png_path(index));
        out.push(self.layer_path(index, Some("alpha"), "png"));
        if self.scene.has_holdout() {
            let ext = if self.linear_ext == "png" {
                "exr"
            } else {
                &self.linear_ext
            };
            out.push(self.layer_path(index, Some("shadow"), ext));
        }
        if self.refinement.adaptive.is_some() || self.refinement.spread {
            out.push(self.layer_path(index, Some("spp"), "png"));
        }
        out
    }

    /// The output policy: a `film.output` from the scene file stays inside the scene's
    /// folder or the current directory (a path given by the user may lie anywhere); only
    /// the output's own folder is created unless `mkdir`; no output is an input.
    fn check_outputs(&self, given: bool) -> Result<()> {
        let folder = self
            .output
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let target = canonical(folder);
        if !given {
            let scene_dir = canonical(
                self.scene
                    .path()
                    .and_then(Path::parent)
                    .filter(|p| !p.as_os_str().is_empty())
                    .unwrap_or(Path::new(".")),
            );
            let cwd = canonical(Path::new("."));
            if !target.starts_with(&scene_dir) && !target.starts_with(&cwd) {
                return Err(input(format!(
                    "film.output '{}' lies outside the scene's folder and the current directory; give the path on the command line (--output) to write there",
                    self.scene.description().film.output
                )));
            }
        }
        if !folder.is_dir() {
            let parent_exists = folder
                .parent()
                .map(|p| p.as_os_str().is_empty() || p.is_dir())
                .unwrap_or(true);
            if !parent_exists && !self.options.mkdir {
                return Err(input(format!(
                    "the output folder {} and its parent do not exist; create them, or pass --mkdir",
                    folder.display()
                )));
            }
        }
        let inputs: Vec<PathBuf> = self.scene.inputs().iter().map(|p| canonical(p)).collect();
        let mut outputs: Vec<PathBuf> = self
            .selected
            .iter()
            .flat_map(|&i| {
                let mut l = self.layers(i);
                l.push(self.record_path(i));
                l
            })
            .collect();
        outputs.push(self.sheet_path());
        outputs.push(self.animation_path());
        outputs.push(self.mp4_path());
        for out in outputs {
            let c = canonical(&out);
            if let Some(clash) = inputs.iter().find(|i| **i == c) {
                return Err(input(format!(
                    "film.output: {} would overwrite the input {}",
                    out.display(),
                    clash.display()
                )));
            }
        }
        Ok(())
    }

    /// SHA-256 of every input file but the scene file (whose parsed content is hashed
    /// instead, so comments and layout do not count).
    fn digest_inputs(&self) -> Result<String> {
        let mut text = String::new();
        for path in self.scene.inputs() {
            if Some(path.as_path()) == self.scene.path() {
                continue;
            }
            let bytes = read_bounded(path, MAX_INPUT_BYTES)?;
            text.push_str(&format!(
                "{} {}\n",
                path.display(),
                hex(&Sha256::digest(&bytes))
            ));
        }
        Ok(text)
    }

    /// The fingerprint of frame `index`.
    pub fn fingerprint(&self, index: usize) -> String {
        let scene = self.scene;
        let time = scene.frames()[index].time.map(|t| t.to_rfc3339());
        let text = format!(
            "heliodon {}\nscene {:?}\ninputs {}\nsettings {:?}\nrefinement {:?}\nexposure {:?} {:?} frames {}\noutput {}\nframe {index} {time:?}\n",
            env!("CARGO_PKG_VERSION"),
            scene.description(),
            self.inputs_digest,
            self.settings,
            self.refinement,
            self.mode,
            self.ev100,
            scene.frames().len(),
            self.linear_ext,
        );
        hex(&Sha256::digest(text.as_bytes()))
    }

    /// Whether frame `index` on disk is complete and made by this scene and these options.
    pub fn is_current(&self, index: usize) -> bool {
        let Ok(text) = std::fs::read_to_string(self.record_path(index)) else {
            return false;
        };
        let Ok(record) = serde_json::from_str::<serde_json::Value>(&text) else {
            return false;
        };
        record["fingerprint"].as_str() == Some(self.fingerprint(index).as_str())
            && self.layers(index).iter().all(|p| p.is_file())
    }

    /// The frames this run makes (after the frame range and the shard).
    pub fn selected(&self) -> &[usize] {
        &self.selected
    }

    /// The sequence's camera exposure: `None` for a single frame or per-frame exposure;
    /// from `ev100`; else metered on a quarter-size, 4-spp render of the frame with the
    /// highest sun (the same on every machine, so shards agree).
    pub fn exposure(&self) -> Result<Option<Meter>> {
        if !self.is_sequence() || self.mode == ExposureMode::PerFrame {
            return Ok(None);
        }
        if let Some(ev) = self.ev100 {
            return Meter::from_ev100(ev).map(Some);
        }
        let frames = self.scene.frames();
        let brightest = (0..frames.len())
            .filter_map(|i| self.scene.sun_elevation_deg(i).map(|e| (i, e)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(frames.len() / 2, |(i, _)| i);
        let meter_settings = RenderSettings {
            width: (self.settings.width / 4).max(1),
            height: (self.settings.height / 4).max(1),
            spp: self.settings.spp.min(4),
            ..self.settings
        };
        let frame =
            self.scene
                .render_with(brightest, &meter_settings, &Refinement::default(), &|_| {})?;
        Ok(Some(Meter::of(&frame.radiance)))
    }

    /// Renders every selected frame that is not current, then (without a shard, once every
    /// frame is current) the sheet and the animation.
    pub fn run(&self, progress: &(dyn Fn(Progress) + Sync)) -> Result<SequenceReport> {
        let started = Instant::now();
        self.create_folder()?;
        let todo: Vec<usize> = self
            .selected
            .iter()
            .copied()
            .filter(|&i| self.options.force || !self.is_current(i))
            .collect();
        progress(Progress::Planned {
            rows: u64::from(self.settings.height) * todo.len() as u64,
        });
        let exposure = if todo.is_empty() {
            None
        } else {
            self.exposure()?
        };
        let mut reports = Vec::new();
        for &index in &self.selected {
            let info = self.scene.frames()[index].clone();
            if !todo.contains(&index) {
                reports.push(FrameReport {
                    info,
                    png: self.png_path(index),
                    reused: true,
                    seconds: 0.0,
                    discarded_samples: 0,
                    mean_spp: 0.0,
                    sun_direction: None,
                });
                continue;
            }
            let t0 = Instant::now();
            let frame = self
                .scene
                .render_with(index, &self.settings, &self.refinement, &|_| {
                    progress(Progress::Row)
                })?;
            let seconds = t0.elapsed().as_secs_f64();
            self.write_frame(index, &frame, exposure.as_ref())?;
            progress(Progress::FrameDone { index });
            reports.push(FrameReport {
                info,
                png: self.png_path(index),
                reused: false,
                seconds,
                discarded_samples: frame.discarded_samples,
                mean_spp: frame.mean_spp,
                sun_direction: frame.sun_direction,
            });
        }
        let complete = (0..self.scene.frames().len()).all(|i| self.is_current(i));
        let assembled = if self.is_sequence() && self.options.shard.is_none() && complete {
            Some(self.assemble()?)
        } else {
            None
        };
        Ok(SequenceReport {
            frames: reports,
            exposure,
            assembled,
            settings: self.settings,
            refinement: self.refinement,
            seconds: started.elapsed().as_secs_f64(),
        })
    }

    fn create_folder(&self) -> Result<()> {
        let Some(folder) = self.output.parent().filter(|p| !p.as_os_str().is_empty()) else {
            return Ok(());
        };
        let made = if self.options.mkdir {
            std::fs::create_dir_all(folder)
        } else if folder.is_dir() {
            Ok(())
        } else {
            std::fs::create_dir(folder)
        };
        made.map_err(|e| failed(folder, format!("creating the folder: {e}")))
    }

    /// Writes frame `index`'s layers, then its record.
    fn write_frame(
        &self,
        index: usize,
        frame: &crate::scene::Frame,
        exposure: Option<&Meter>,
    ) -> Result<()> {
        // An old record goes first, so an interrupted rewrite never looks current.
        let record = self.record_path(index);
        if record.exists() {
            std::fs::remove_file(&record).map_err(|e| failed(&record, e))?;
        }
        let write_linear = |path: &Path, image: &RgbImage| {
            write(path, image, &WriteOptions::default()).map_err(|e| failed(path, e))
        };
        if self.linear_ext != "png" {
            write_linear(
                &self.layer_path(index, None, &self.linear_ext),
                &frame.radiance,
            )?;
        }
        let tonemap = self.scene.tonemap();
        let display = match exposure {
            Some(meter) => tonemap.map_at(meter, &frame.radiance)?,
            None => tonemap.map(&frame.radiance),
        };
        let png = self.png_path(index);
        write_png(&png, &display, Default::default()).map_err(|e| failed(&png, e))?;
        let alpha = self.layer_path(index, Some("alpha"), "png");
        write_png(&alpha, &frame.alpha, Default::default()).map_err(|e| failed(&alpha, e))?;
        if let Some(shadow) = &frame.shadow {
            let ext = if self.linear_ext == "png" {
                "exr"
            } else {
                &self.linear_ext
            };
            write_linear(&self.layer_path(index, Some("shadow"), ext), shadow)?;
        }
        if let Some(samples) = &frame.samples {
            let path = self.layer_path(index, Some("spp"), "png");
            write_png(&path, samples, Default::default()).map_err(|e| failed(&path, e))?;
        }
        let layers: Vec<String> = self
            .layers(index)
            .iter()
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect();
        let body = json!({
            "heliodon": env!("CARGO_PKG_VERSION"),
            "fingerprint": self.fingerprint(index),
            "frame": index,
            "time": frame.info.time.map(|t| t.to_rfc3339()),
            "layers": layers,
            "width": self.settings.width,
            "height": self.settings.height,
            "spp": self.settings.spp,
            "mean_spp": frame.mean_spp,
            "denoised": self.refinement.denoise,
            "adaptive_error": self.refinement.adaptive.map(|a| a.relative_error),
            "spread": self.refinement.spread,
            "splits": self.settings.splits,
            "light_samples": self.settings.light_samples,
            "exposure_ev100": exposure.map(Meter::ev100),
            "sun_direction": frame.sun_direction,
            "discarded_samples": frame.discarded_samples,
        });
        let text = serde_json::to_string_pretty(&body).expect("a JSON value serialises");
        write_atomic(&record, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())
                .map_err(heliodon_image::ImageError::from)
        })
        .map_err(|e| failed(&record, e))
    }

    /// Makes the contact sheet, the animated PNG and the MP4 from the frames on disk; every
    /// frame must be current.
    pub fn assemble(&self) -> Result<Assembled> {
        let count = self.scene.frames().len();
        if let Some(stale) = (0..count).find(|&i| !self.is_current(i)) {
            return Err(input(format!(
                "frame {stale} ({}) is missing or was made by another scene or options; render it first",
                self.png_path(stale).display()
            )));
        }
        let options = ReadOptions {
            png: PngTransfer::Encoded,
            ..ReadOptions::default()
        };
        let limits = heliodon_image::Limits::default();
        let frames: Vec<RgbImage> = (0..count)
            .map(|i| {
                let p = self.png_path(i);
                read_with(&p, &limits, &options)
                    .map(|d| d.image)
                    .map_err(|e| failed(&p, e))
            })
            .collect::<Result<_>>()?;
        let animation = self.animation_path();
        write_apng(&animation, &frames, ANIMATION_DELAY_MS).map_err(|e| failed(&animation, e))?;
        let labels: Vec<String> = self.scene.frames().iter().map(FrameInfo::label).collect();
        let video = self.mp4_path();
        write_video(&video, &frames, &labels).map_err(|e| failed(&video, e))?;
        let thumbs: Vec<RgbImage> = frames
            .iter()
            .map(|f| downsample_to_width(f, SHEET_TILE_WIDTH))
            .collect();
        let tiles: Vec<(&RgbImage, &str)> = thumbs
            .iter()
            .zip(&labels)
            .map(|(t, l)| (t, l.as_str()))
            .collect();
        let columns = (count as f64).sqrt().ceil() as u32;
        let sheet_image = contact_sheet(&tiles, columns, &SheetOptions::default())
            .map_err(|e| Error::Failed(format!("contact sheet: {e}")))?;
        let sheet = self.sheet_path();
        write_png(&sheet, &sheet_image, Default::default()).map_err(|e| failed(&sheet, e))?;
        Ok(Assembled {
            sheet,
            animation,
            video,
        })
    }
}

/// Writes `frames` (display-referred, all one size) as an MP4 at [`VIDEO_FPS`], each with
/// its label burnt in. Frames below the encoder's [`MIN_SIZE`] are enlarged by whole pixel
/// repeats (nothing is invented); frames above [`MAX_WIDTH`] × [`MAX_HEIGHT`] are
/// downsampled to fit. The label never fills the frame ([`video_labels`]).
fn write_video(
    path: &Path,
    frames: &[RgbImage],
    labels: &[String],
) -> std::result::Result<(), heliodon_video::VideoError> {
    let (factor, labels) = match frames.first() {
        Some(f) => video_labels(f.width(), f.height(), labels),
        None => (1, Vec::new()),
    };
    let fit = |frame: &RgbImage| {
        let (w, h) = (frame.width(), frame.height());
        if factor > 1 {
            return enlarge(frame, factor);
        }
        let scale = (f64::from(MAX_WIDTH) / f64::from(w)).min(f64::from(MAX_HEIGHT) / f64::from(h));
        if scale < 1.0 {
            return downsample_to_width(frame, (f64::from(w) * scale).floor() as u32);
        }
        frame.clone()
    };
    let mut writer = None;
    for (frame, label) in frames.iter().zip(&labels) {
        let fitted = fit(frame);
        let video = match &mut writer {
            Some(w) => w,
            None => writer.insert(Mp4Writer::create(
                path,
                fitted.width(),
                fitted.height(),
                VIDEO_FPS,
            )?),
        };
        video.push_frame(&fitted, label)?;
    }
    match writer {
        Some(w) => w.finish().map(|_| ()),
        None => Err(heliodon_video::VideoError::NoFrames),
    }
}

/// How [`write_video`] labels `w` × `h` frames: the whole-pixel enlargement factor and the
/// labels to burn in. A label whose box fits the frame's width and a quarter of its height
/// is burnt in whole; otherwise only its clock time (`06:44` of `2026-03-20 06:44 +01:00`),
/// and frames too small for that at half the width and a quarter of the height are enlarged
/// (beyond the encoder's [`MIN_SIZE`]) until it fits, or, past the encoder's largest size,
/// go without a label. So a tiny day's video shows the day, not its caption.
fn video_labels(w: u32, h: u32, labels: &[String]) -> (u32, Vec<String>) {
    let fits = |factor: u32, text: &str, share_of_width: u32| {
        let (bw, bh) = heliodon_video::label_size(h * factor, text);
        bw.saturating_mul(share_of_width) <= w * factor && 4 * bh <= h * factor
    };
    let mut factor = MIN_SIZE.div_ceil(w.min(h).max(1)).max(1);
    let longest = labels
        .iter()
        .max_by_key(|l| l.chars().count())
        .map_or("", String::as_str);
    if fits(factor, longest, 1) {
        return (factor, labels.to_vec());
    }
    let clock = |l: &str| l.split_whitespace().nth(1).unwrap_or(l).to_string();
    let clocks: Vec<String> = labels.iter().map(|l| clock(l)).collect();
    let widest = clocks
        .iter()
        .max_by_key(|l| l.chars().count())
        .map_or("", String::as_str);
    while !fits(factor, widest, 2) {
        if w * (factor + 1) > MAX_WIDTH || h * (factor + 1) > MAX_HEIGHT {
            return (factor, vec![String::new(); labels.len()]);
        }
        factor += 1;
    }
    (factor, clocks)
}

/// `image` with every pixel repeated `factor` × `factor` times.
fn enlarge(image: &RgbImage, factor: u32) -> RgbImage {
    let (w, h) = (image.width(), image.height());
    let mut out = RgbImage::new(w * factor, h * factor);
    let src = image.data();
    let width_out = (w * factor) as usize;
    for (i, px) in out.data_mut().chunks_exact_mut(3).enumerate() {
        let (x, y) = (
            i % width_out / factor as usize,
            i / width_out / factor as usize,
        );
        let j = (y * w as usize + x) * 3;
        px.copy_from_slice(&src[j..j + 3]);
    }
    out
}

/// The output's file stem.
fn stem(output: &Path) -> String {
    output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "render".into())
}

/// Lowercase hexadecimal.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_day_s_label_does_not_fill_its_frames() {
        let labels = vec![
            "2026-03-20 06:44 +01:00".to_string(),
            "2026-03-20 12:10 +01:00".to_string(),
        ];
        // 480 × 270: the whole label (font scale 1: a 23 · 8 + 6 = 190 by 14 px box).
        assert_eq!(video_labels(480, 270, &labels), (1, labels.clone()));
        // 160 × 90: the clock only, 46 of 160 px wide, 14 of 90 high.
        let (factor, short) = video_labels(160, 90, &labels);
        assert_eq!((factor, short[0].as_str()), (1, "06:44"));
        // 32 × 18: enlarged 4 times, to 128 × 72, where the clock's box is 46 × 14 px
        // (3 times: 96 × 54, it would be over a quarter of the height).
        let (factor, short) = video_labels(32, 18, &labels);
        assert_eq!((factor, short[1].as_str()), (4, "12:10"));
    }
}
