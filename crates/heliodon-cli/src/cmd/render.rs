//! `heliodon render SCENE.toml`: parse, build, render each frame, write the layers.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use chrono::{DateTime, FixedOffset};
use heliodon_image::codec::{read_with, write, write_png, ReadOptions, WriteOptions};
use heliodon_image::codecs::apng::write_apng;
use heliodon_image::contact_sheet::{contact_sheet, SheetOptions};
use heliodon_image::resize::downsample_to_width;
use heliodon_image::{PngTransfer, RgbImage};
use heliodon_render::integrator::{
    render, EnvironmentEstimator, HoldoutMode, RenderScene, RenderSettings,
};
use heliodon_render::scene::build::{build_lights, build_static, parse_time};
use heliodon_render::scene::description::{read as read_scene, SceneDescription, SceneFileError};
use heliodon_sky::day_sequence::{daylight_above, frame_times, frame_times_inclusive};
use heliodon_sky::sun::{default_delta_t_s, Algorithm, Observer};
use serde_json::json;

use super::tonemapping::{choose, ChosenToneMapper};
use crate::cli::{HoldoutArg, RenderArgs};
use crate::report::{input_error, print_json, progress_bar};

/// A frame of the sequence: its number and the time it shows (None: the scene's own time).
struct FrameSpec {
    index: usize,
    time: Option<DateTime<FixedOffset>>,
}

pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    if let Some(n) = args.threads {
        if n == 0 || n > 1024 {
            return Err(input_error(format!("--threads {n} is outside [1, 1024]")));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("setting up the thread pool")?;
    }
    let scene_path = &args.scene;
    let desc = read_scene(scene_path).map_err(|e| match e {
        SceneFileError::File(e) => input_error(e),
        SceneFileError::Parse(e) => input_error(format!("{}: {e}", scene_path.display())),
    })?;
    let base = scene_path.parent().unwrap_or(Path::new("."));
    let in_file = |e: &dyn std::fmt::Display| input_error(format!("{}: {e}", scene_path.display()));

    let settings = settings(&desc, args)?;
    let tonemapper = tonemapper(&desc).map_err(|e| in_file(&e))?;
    let all_frames = frames(&desc).map_err(|e| in_file(&e))?;
    let selected = select(&all_frames, args.frames.as_deref())?;
    let output = base.join(&desc.film.output);
    let sequence = all_frames.len() > 1;
    let linear_ext = output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if !["exr", "hdr", "pfm", "png"].contains(&linear_ext.as_str()) {
        return Err(in_file(&format!(
            "film.output: '{}' must end in .exr, .hdr, .pfm or .png",
            desc.film.output
        )));
    }
    if let Some(parent) = output.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }

    let todo: Vec<&FrameSpec> = selected
        .iter()
        .filter(|f| args.overwrite || !frame_path(&output, f.index, sequence, "png").exists())
        .copied()
        .collect();
    let started = Instant::now();
    let stat = build_static(&desc, base).map_err(|e| in_file(&e))?;
    let has_holdout = stat.holdout.iter().any(|&h| h);
    let mut scene = RenderScene {
        geometry: stat.geometry,
        materials: stat.materials,
        holdout: stat.holdout,
        camera: stat.camera,
        environment: None,
        background: None,
        sun: None,
        lights: stat.lights,
    };
    let bar = progress_bar(u64::from(settings.height) * todo.len() as u64, "render");
    let mut report = Vec::new();
    for frame in &todo {
        let lights = build_lights(&desc, base, frame.time).map_err(|e| in_file(&e))?;
        scene.environment = lights.environment;
        scene.background = lights.background;
        scene.sun = lights.sun;
        let t0 = Instant::now();
        let out = render(&scene, &settings, &|_| bar.inc(1));
        let seconds = t0.elapsed().as_secs_f64();
        let write_layer = |path: PathBuf, image: &RgbImage| -> anyhow::Result<()> {
            write(&path, image, &WriteOptions::default())
                .with_context(|| format!("writing {}", path.display()))
        };
        if linear_ext != "png" {
            write_layer(
                frame_path(&output, frame.index, sequence, &linear_ext),
                &out.image,
            )?;
        }
        let display = tonemapper.map(&out.image);
        let png = frame_path(&output, frame.index, sequence, "png");
        write_png(&png, &display, Default::default())
            .with_context(|| format!("writing {}", png.display()))?;
        let mut alpha = RgbImage::new(out.image.width(), out.image.height());
        for (px, a) in alpha.data_mut().chunks_exact_mut(3).zip(&out.alpha) {
            px.fill(*a);
        }
        let alpha_path = layer_path(&output, frame.index, sequence, "alpha", "png");
        write_png(&alpha_path, &alpha, Default::default())
            .with_context(|| format!("writing {}", alpha_path.display()))?;
        if has_holdout {
            let ext = if linear_ext == "png" {
                "exr"
            } else {
                &linear_ext
            };
            write_layer(
                layer_path(&output, frame.index, sequence, "shadow", ext),
                &out.shadow,
            )?;
        }
        report.push(json!({
            "frame": frame.index,
            "time": frame.time.map(|t| t.to_rfc3339()),
            "sun_direction": lights.sun_direction.map(|d| [d.x, d.y, d.z]),
            "seconds": seconds,
            "discarded_samples": out.discarded_samples,
            "output": png.display().to_string(),
        }));
    }
    bar.finish_and_clear();
    let skipped = selected.len() - todo.len();
    if sequence {
        let labels: Vec<String> = all_frames
            .iter()
            .map(|f| match f.time {
                Some(t) => t.format("%H:%M").to_string(),
                None => format!("frame {}", f.index),
            })
            .collect();
        assemble_sequence(&output, &labels)?;
    }
    let total = started.elapsed().as_secs_f64();
    if args.json {
        print_json(&json!({
            "scene": scene_path.display().to_string(),
            "width": settings.width,
            "height": settings.height,
            "spp": settings.spp,
            "max_depth": settings.max_depth,
            "frames_rendered": report,
            "frames_skipped": skipped,
            "seconds": total,
        }))?;
    } else {
        eprintln!(
            "rendered {} frame(s) ({} skipped) at {}×{}, {} spp, in {:.1} s → {}",
            todo.len(),
            skipped,
            settings.width,
            settings.height,
            settings.spp,
            total,
            frame_path(
                &output,
                todo.first().map_or(0, |f| f.index),
                sequence,
                "png"
            )
            .display()
        );
    }
    Ok(())
}

fn settings(desc: &SceneDescription, args: &RenderArgs) -> anyhow::Result<RenderSettings> {
    let f = &desc.film;
    let mut s = RenderSettings {
        width: f.width,
        height: f.height,
        spp: args.spp.unwrap_or(f.spp),
        max_depth: f.max_depth,
        seed: args.seed.unwrap_or(f.seed),
        mis: !args.no_mis,
        holdout: match args.holdout {
            HoldoutArg::Differential => HoldoutMode::Differential,
            HoldoutArg::Lecture => HoldoutMode::Lecture,
        },
        environment_estimator: match args.lecture_estimator {
            Some(n) if (1..=4096).contains(&n) => EnvironmentEstimator::Lecture { directions: n },
            Some(n) => {
                return Err(input_error(format!(
                    "--lecture-estimator {n} is outside [1, 4096]"
                )))
            }
            None => EnvironmentEstimator::ImportanceSampled,
        },
        terminator_fix: !args.no_terminator_fix,
        rr_depth: RenderSettings::default().rr_depth,
    };
    if s.spp == 0 || s.spp > 1 << 20 {
        return Err(input_error(format!("spp {} is outside [1, 2^20]", s.spp)));
    }
    if s.max_depth == 0 || s.max_depth > 1024 {
        return Err(input_error(format!(
            "film.max_depth {} is outside [1, 1024]",
            s.max_depth
        )));
    }
    if args.preview {
        s.width = (s.width / 2).max(1);
        s.height = (s.height / 2).max(1);
        s.spp = s.spp.min(4);
    }
    Ok(s)
}

fn tonemapper(desc: &SceneDescription) -> anyhow::Result<ChosenToneMapper> {
    let values = desc.tonemap.param_strings();
    let params: Vec<(&str, &str)> = values
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    choose(&desc.tonemap.operator, &params, desc.tonemap.exposure)
        .map_err(|e| input_error(format!("tonemap: {e}")))
}

/// The frames of the scene: one, or the animation's times.
fn frames(desc: &SceneDescription) -> anyhow::Result<Vec<FrameSpec>> {
    let Some(anim) = &desc.animation else {
        return Ok(vec![FrameSpec {
            index: 0,
            time: None,
        }]);
    };
    if !(1..=100_000).contains(&anim.frames) {
        return Err(input_error(format!(
            "animation.frames {} is outside [1, 100000]",
            anim.frames
        )));
    }
    // The day's named moments: the sun's centre crossing the horizon, or −6° (civil twilight).
    // (elevation in degrees, whether the sun is rising).
    let named = |word: &str| match word {
        "sunrise" => Some((0.0, true)),
        "sunset" => Some((0.0, false)),
        "dawn" => Some((-6.0, true)),
        "dusk" => Some((-6.0, false)),
        _ => None,
    };
    let needs_daylight = named(&anim.start).is_some() || named(&anim.end).is_some();
    let times = if needs_daylight {
        let need = "animation: sunrise/sunset/dawn/dusk need [sun] latitude_deg, longitude_deg and time (for the date)";
        let sun = desc.sun.as_ref().ok_or_else(|| input_error(need))?;
        let (Some(lat), Some(lon), Some(time)) = (sun.latitude_deg, sun.longitude_deg, &sun.time)
        else {
            return Err(input_error(need));
        };
        let t = parse_time("sun.time", time).map_err(input_error)?;
        let observer = Observer::new(lat.to_radians(), lon.to_radians()).map_err(input_error)?;
        let moment = |word: &str, key: &str| -> anyhow::Result<_> {
            let Some((elevation_deg, rising)) = named(word) else {
                return parse_time(key, word).map_err(input_error);
            };
            let (up, down) = daylight_above(
                &observer,
                t.date_naive(),
                *t.offset(),
                Algorithm::Spa,
                default_delta_t_s(t),
                f64::to_radians(elevation_deg),
            )
            .map_err(input_error)?
            .span()
            .ok_or_else(|| {
                input_error(format!(
                    "animation: the sun does not rise above {elevation_deg}° on {}",
                    t.date_naive()
                ))
            })?;
            Ok(if rising { up } else { down })
        };
        let start = moment(&anim.start, "animation.start")?;
        let end = moment(&anim.end, "animation.end")?;
        // Sunrise/sunset frames sit at interval centres, so the sun is never exactly on the
        // horizon; a span from dawn or to dusk includes its ends, the deepest twilight.
        if anim.start == "dawn" || anim.end == "dusk" {
            frame_times_inclusive(start, end, anim.frames)
        } else {
            frame_times(start, end, anim.frames)
        }
    } else {
        let start = parse_time("animation.start", &anim.start).map_err(input_error)?;
        let end = parse_time("animation.end", &anim.end).map_err(input_error)?;
        frame_times_inclusive(start, end, anim.frames)
    };
    Ok(times
        .into_iter()
        .enumerate()
        .map(|(index, t)| FrameSpec {
            index,
            time: Some(t),
        })
        .collect())
}

/// `--frames A..B` or `--frames N`.
fn select<'a>(all: &'a [FrameSpec], range: Option<&str>) -> anyhow::Result<Vec<&'a FrameSpec>> {
    let Some(range) = range else {
        return Ok(all.iter().collect());
    };
    let bad = || {
        input_error(format!(
            "--frames '{range}' is not A..B or N (0-based, inclusive)"
        ))
    };
    let (a, b) = match range.split_once("..") {
        Some((a, b)) => (
            a.trim().parse::<usize>().map_err(|_| bad())?,
            b.trim().parse::<usize>().map_err(|_| bad())?,
        ),
        None => {
            let n = range.trim().parse::<usize>().map_err(|_| bad())?;
            (n, n)
        }
    };
    if a > b || b >= all.len() {
        return Err(input_error(format!(
            "--frames {range}: the scene has frames 0..{}",
            all.len() - 1
        )));
    }
    Ok(all[a..=b].iter().collect())
}

fn stem(output: &Path) -> String {
    output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "render".into())
}

/// `out/day.exr` → `out/day_0007.png` in a sequence, `out/day.png` otherwise.
fn frame_path(output: &Path, index: usize, sequence: bool, ext: &str) -> PathBuf {
    let name = if sequence {
        format!("{}_{index:04}.{ext}", stem(output))
    } else {
        format!("{}.{ext}", stem(output))
    };
    output.with_file_name(name)
}

/// `out/day.exr` → `out/day_0007_alpha.png`.
fn layer_path(output: &Path, index: usize, sequence: bool, layer: &str, ext: &str) -> PathBuf {
    let name = if sequence {
        format!("{}_{index:04}_{layer}.{ext}", stem(output))
    } else {
        format!("{}_{layer}.{ext}", stem(output))
    };
    output.with_file_name(name)
}

/// Once every frame's PNG exists: a contact sheet and an animated PNG of the sequence.
fn assemble_sequence(output: &Path, labels: &[String]) -> anyhow::Result<()> {
    let count = labels.len();
    let paths: Vec<PathBuf> = (0..count)
        .map(|i| frame_path(output, i, true, "png"))
        .collect();
    if !paths.iter().all(|p| p.exists()) {
        return Ok(());
    }
    let options = ReadOptions {
        png: PngTransfer::Encoded,
        ..ReadOptions::default()
    };
    let limits = heliodon_image::Limits::default();
    let frames: Vec<RgbImage> = paths
        .iter()
        .map(|p| {
            read_with(p, &limits, &options)
                .map(|d| d.image)
                .with_context(|| format!("reading {}", p.display()))
        })
        .collect::<anyhow::Result<_>>()?;
    let anim = output.with_file_name(format!("{}_anim.png", stem(output)));
    write_apng(&anim, &frames, 250).with_context(|| format!("writing {}", anim.display()))?;
    let thumbs: Vec<RgbImage> = frames.iter().map(|f| downsample_to_width(f, 240)).collect();
    let tiles: Vec<(&RgbImage, &str)> = thumbs
        .iter()
        .zip(labels)
        .map(|(t, l)| (t, l.as_str()))
        .collect();
    let columns = (count as f64).sqrt().ceil() as u32;
    let sheet = contact_sheet(&tiles, columns, &SheetOptions::default())?;
    let sheet_path = output.with_file_name(format!("{}_sheet.png", stem(output)));
    write_png(&sheet_path, &sheet, Default::default())
        .with_context(|| format!("writing {}", sheet_path.display()))?;
    Ok(())
}
