//! `heliodon sky render`: the sky dome as an image, or a day of them with a contact sheet.

use std::path::{Path, PathBuf};

use anyhow::Context;
use glam::DVec3;
use heliodon::place::{parse_date, parse_utc_offset};
use heliodon::sky::{add_sun_in_haze, bake_sky, day_frames};
use heliodon::{Meter, Place, ToneMap};
use heliodon_envmap::projection::ProjectionKind;
use heliodon_image::codec::{write, write_png, Format, WriteOptions};
use heliodon_image::contact_sheet::{contact_sheet, SheetOptions};
use heliodon_image::RgbImage;
use heliodon_sky::sun::orientation::to_scene_frame;
use heliodon_sky::sun::{default_delta_t_s, position, Observer};

use super::angles::{azimuth_rad, finite_rad, latitude_rad, longitude_rad, zenith_rad};
use super::sky_model;
use super::sun::algorithm;
use super::time::parse_time;
use crate::cli::{ExposureModeArg, ProjectionArg, SkyRenderArgs};
use crate::report::{facade, input_error, progress_bar, warn};

/// One frame to render: the sun's world direction and a label for the contact sheet.
struct Frame {
    sun_direction: DVec3,
    label: String,
}

pub fn run(args: &SkyRenderArgs) -> anyhow::Result<()> {
    // Refuse a bad model name or parameter before any work.
    sky_model::build(
        &args.model.model,
        DVec3::Y,
        args.model.turbidity,
        args.model.albedo,
        &args.model.atmosphere,
        true,
    )?;
    let projection = match args.projection {
        ProjectionArg::Latlong => ProjectionKind::LatLong,
        ProjectionArg::Angular => ProjectionKind::Angular,
        ProjectionArg::Fisheye => ProjectionKind::Fisheye,
    };
    if !(1..=16384).contains(&args.width) {
        return Err(input_error(format!(
            "--width {} is outside [1, 16384]",
            args.width
        )));
    }
    if !(1..=1000).contains(&args.frames) {
        return Err(input_error(format!(
            "--frames {} is outside [1, 1000]",
            args.frames
        )));
    }
    let format = Format::from_path(&args.output).map_err(input_error)?;
    let tonemapper = tonemapper(args)?;
    let orientation = finite_rad("--orientation", args.orientation)?;
    let frames = frames(args)?;
    let (width, height) = projection.default_size(args.width);
    // Each frame: the linear image, its tone-mapped copy and a contact-sheet tile.
    heliodon_fs::memory::check(
        || format!("a {width} × {height} sky image"),
        3 * heliodon_fs::memory::image_bytes(u64::from(width), u64::from(height), 3),
    )?;
    if let Some(parent) = args.output.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }

    let bar = progress_bar(u64::from(height) * frames.len() as u64, "sky");
    let bake = |frame: &Frame| -> anyhow::Result<RgbImage> {
        let sun = to_scene_frame(frame.sun_direction, orientation);
        let sky = sky_model::build(
            &args.model.model,
            sun,
            args.model.turbidity,
            args.model.albedo,
            &args.model.atmosphere,
            true,
        )?;
        let mut image = bake_sky(sky.as_ref(), projection, args.width, &|_| bar.inc(1));
        if !args.no_sun {
            let turbidity =
                sky_model::haze(args.model.turbidity, &args.model.atmosphere)?.turbidity;
            add_sun_in_haze(&mut image, projection, sky.as_ref(), sun, turbidity);
        }
        Ok(image)
    };
    // One camera exposure for a day (by default): metered on the frame with the highest sun.
    let one_exposure = frames.len() > 1 && args.exposure_mode != ExposureModeArg::PerFrame;
    let mut metered = None;
    let meter = if one_exposure {
        let brightest = (0..frames.len())
            .max_by(|&a, &b| {
                frames[a]
                    .sun_direction
                    .y
                    .total_cmp(&frames[b].sun_direction.y)
            })
            .expect("a day has frames");
        let image = bake(&frames[brightest])?;
        let meter = Meter::of(&image);
        metered = Some((brightest, image));
        Some(meter)
    } else {
        None
    };
    let mut tiles = Vec::with_capacity(frames.len());
    for (i, frame) in frames.iter().enumerate() {
        let image = match metered.take() {
            Some((index, image)) if index == i => image,
            other => {
                metered = other;
                bake(frame)?
            }
        };
        let path = frame_path(&args.output, i, frames.len());
        let display = match &meter {
            Some(m) => tonemapper.map_at(m, &image).map_err(facade)?,
            None => tonemapper.map(&image),
        };
        match format {
            Format::Png => write_png(&path, &display, Default::default()),
            _ => write(&path, &image, &WriteOptions::default()),
        }
        .with_context(|| format!("writing {}", path.display()))?;
        tiles.push((display, frame.label.clone()));
    }
    bar.finish_and_clear();

    if frames.len() > 1 {
        let sheet_path = sibling(&args.output, "sheet", "png");
        let refs: Vec<(&RgbImage, &str)> = tiles.iter().map(|(t, l)| (t, l.as_str())).collect();
        let columns = (frames.len() as f64).sqrt().ceil() as u32;
        let sheet = contact_sheet(&refs, columns, &SheetOptions::default())?;
        write_png(&sheet_path, &sheet, Default::default())
            .with_context(|| format!("writing {}", sheet_path.display()))?;
        eprintln!(
            "wrote {} frames {} … and the contact sheet {}",
            frames.len(),
            frame_path(&args.output, 0, frames.len()).display(),
            sheet_path.display()
        );
    } else {
        eprintln!("wrote {}", args.output.display());
    }
    Ok(())
}

/// The tone mapper of PNG frames and the contact sheet: the lecture's operators take --scale
/// and --gamma, any other operator its --param words.
fn tonemapper(args: &SkyRenderArgs) -> anyhow::Result<ToneMap> {
    let mut params = ToneMap::split_params(&args.params).map_err(facade)?;
    let (scale, gamma) = (args.scale.to_string(), args.gamma.to_string());
    if matches!(args.tonemap.as_str(), "scale-gamma" | "exponential") {
        params.push(("scale", &scale));
        params.push(("gamma", &gamma));
    }
    ToneMap::new(&args.tonemap, &params, args.exposure).map_err(facade)
}

/// The sun directions to render, from explicit angles, one time, or a day.
fn frames(args: &SkyRenderArgs) -> anyhow::Result<Vec<Frame>> {
    if let Some(zenith) = args.sun_zenith {
        if args.place.lat.is_some() || args.time.is_some() || args.place.date.is_some() {
            return Err(input_error(
                "give either --sun-zenith/--sun-azimuth or a place (--lat/--lon) with --time or --date",
            ));
        }
        if args.frames != 1 {
            return Err(input_error("--frames needs --lat, --lon and --date"));
        }
        let z = zenith_rad("--sun-zenith", zenith, 180.0)?;
        let a = azimuth_rad("--sun-azimuth", args.sun_azimuth)?;
        return Ok(vec![Frame {
            sun_direction: heliodon_sky::model::direction_from_angles(z, a),
            label: format!("sun zenith {zenith:.1}"),
        }]);
    }
    let (Some(lat), Some(lon)) = (args.place.lat, args.place.lon) else {
        return Err(input_error(
            "give the sun's angles (--sun-zenith) or a place (--lat and --lon) with --time or --date",
        ));
    };
    let algorithm = algorithm(args.place.algorithm);
    match (&args.time, &args.place.date) {
        (Some(time), None) => {
            if args.frames != 1 {
                return Err(input_error("--frames needs --date, not --time"));
            }
            let observer =
                Observer::new(latitude_rad(lat)?, longitude_rad(lon)?).map_err(input_error)?;
            let t = parse_time("--time", time)?;
            let sun =
                position(algorithm, &observer, t, default_delta_t_s(t)).map_err(input_error)?;
            Ok(vec![Frame {
                sun_direction: sun.direction(),
                label: format!(
                    "{} el {:.1}",
                    t.format("%H:%M"),
                    90.0 - sun.apparent_zenith.to_degrees()
                ),
            }])
        }
        (None, Some(date)) => {
            let place = place(lat, lon, args.place.utc_offset.as_deref())?;
            let date = parse_date(date).map_err(facade)?;
            let (day, warnings) =
                day_frames(&place, date, algorithm, args.frames, args.lowest_elevation)
                    .map_err(facade)?;
            for w in &warnings {
                warn(w);
            }
            Ok(day
                .into_iter()
                .map(|f| Frame {
                    sun_direction: f.sun_direction,
                    label: format!(
                        "{} el {:.1}",
                        f.time.format("%Y-%m-%d %H:%M %:z"),
                        f.elevation_deg
                    ),
                })
                .collect())
        }
        _ => Err(input_error(
            "with --lat/--lon give exactly one of --time (one frame) or --date (a day)",
        )),
    }
}

/// The place of --lat/--lon with the clock of --utc-offset (default the longitude's zone).
pub fn place(lat: f64, lon: f64, utc_offset: Option<&str>) -> anyhow::Result<Place> {
    let place = Place::new(lat, lon).map_err(facade)?;
    Ok(match utc_offset {
        Some(text) => place.with_utc_offset(parse_utc_offset(text).map_err(facade)?),
        None => place,
    })
}

/// `out/sky.exr` → `out/sky_007.exr` in a sequence; the path itself for a single frame.
fn frame_path(output: &Path, index: usize, count: usize) -> PathBuf {
    if count == 1 {
        return output.to_path_buf();
    }
    let ext = output
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    sibling(output, &format!("{index:03}"), &ext)
}

/// `out/sky.exr` + `sheet`, `png` → `out/sky_sheet.png`.
fn sibling(output: &Path, suffix: &str, ext: &str) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sky".into());
    output.with_file_name(format!("{stem}_{suffix}.{ext}"))
}
