//! `heliodon sky compare`: sky models side by side, one row per model, one column per sun
//! position, with a table of what each model predicts.

use std::path::{Path, PathBuf};

use anyhow::Context;
use glam::DVec3;
use heliodon_color::rgb::luminance;
use heliodon_envmap::projection::ProjectionKind;
use heliodon_image::codec::{read, write, write_png, WriteOptions};
use heliodon_image::contact_sheet::{contact_sheet, SheetOptions};
use heliodon_image::tonemap::{Exponential, ToneMapper};
use heliodon_image::{Limits, RgbImage};
use heliodon_sky::model::direction_from_angles;
use heliodon_sky::SkyModel;
use serde_json::json;

use super::angles::azimuth_rad;
use super::sky_model;
use super::sun::algorithm;
use crate::cli::{ProjectionArg, SkyCompareArgs};
use crate::report::{facade, input_error, print_json, progress_bar, warn};
use heliodon::place::parse_date;
use heliodon::sky::{add_sun_in_haze, bake_sky, day_frames};

/// Display gamma of the sheet (the exponential operator's `1/γ` encoding).
const SHEET_GAMMA: f32 = 2.2;
/// View elevation of the "horizon" luminances, degrees: one degree up, because at exactly 0°
/// the analytic models' `1/cos θ` terms are at their guards, not their physics.
const HORIZON_VIEW_ELEVATION_DEG: f64 = 1.0;

/// One column: a sun position and its label.
struct Column {
    sun_direction: DVec3,
    elevation_deg: f64,
    azimuth_deg: f64,
    label: String,
}

/// What one model predicts for one sun position (the table's cells).
struct Prediction {
    zenith_luminance_cd_m2: f64,
    zenith_xy: Option<(f64, f64)>,
    horizon_sunward_cd_m2: f64,
    horizon_antisolar_cd_m2: f64,
    sun_normal_illuminance_lux: f64,
    diffuse_horizontal_lux: f64,
}

impl Prediction {
    fn of(sky: &dyn SkyModel, column: &Column) -> Self {
        let horizon_zenith = (90.0 - HORIZON_VIEW_ELEVATION_DEG).to_radians();
        let az = column.azimuth_deg.to_radians();
        let zenith = sky.xyz(DVec3::Y);
        Self {
            zenith_luminance_cd_m2: zenith.y,
            zenith_xy: zenith.chromaticity().map(|c| (c.x, c.y)),
            horizon_sunward_cd_m2: sky.xyz(direction_from_angles(horizon_zenith, az)).y,
            horizon_antisolar_cd_m2: sky
                .xyz(direction_from_angles(
                    horizon_zenith,
                    az + std::f64::consts::PI,
                ))
                .y,
            sun_normal_illuminance_lux: sky.sun_illuminance_lux(),
            diffuse_horizontal_lux: sky.diffuse_horizontal_illuminance_lux(),
        }
    }

    /// Direct normal × cos(sun zenith) + diffuse: the illuminance on level ground, lux.
    fn global_horizontal_lux(&self, column: &Column) -> f64 {
        let cos_zenith = column.elevation_deg.to_radians().sin().max(0.0);
        self.sun_normal_illuminance_lux * cos_zenith + self.diffuse_horizontal_lux
    }

    fn to_json(&self, column: &Column) -> serde_json::Value {
        json!({
            "sun_elevation_deg": column.elevation_deg,
            "zenith_luminance_cd_m2": self.zenith_luminance_cd_m2,
            "zenith_x": self.zenith_xy.map(|c| c.0),
            "zenith_y": self.zenith_xy.map(|c| c.1),
            "horizon_sunward_cd_m2": self.horizon_sunward_cd_m2,
            "horizon_antisolar_cd_m2": self.horizon_antisolar_cd_m2,
            "sun_normal_illuminance_lux": self.sun_normal_illuminance_lux,
            "diffuse_horizontal_lux": self.diffuse_horizontal_lux,
            "global_horizontal_lux": self.global_horizontal_lux(column),
        })
    }
}

pub fn run(args: &SkyCompareArgs) -> anyhow::Result<()> {
    if args.models.is_empty() {
        return Err(input_error("--models names no model"));
    }
    if !(16..=2048).contains(&args.width) {
        return Err(input_error(format!(
            "--width {} is outside [16, 2048]",
            args.width
        )));
    }
    heliodon::spec::EXPOSURE
        .check(args.exposure)
        .map_err(facade)?;
    let columns = columns(args)?;
    let extras = extra_rows(&args.extra)?;
    let projection = match args.projection {
        ProjectionArg::Latlong => ProjectionKind::LatLong,
        ProjectionArg::Angular => ProjectionKind::Angular,
        ProjectionArg::Fisheye => ProjectionKind::Fisheye,
    };
    let (width, height) = projection.default_size(args.width);
    // Every model is built once up front, so a bad name or parameter fails before any work.
    for name in &args.models {
        sky_model::build(
            name,
            DVec3::Y,
            Some(args.turbidity),
            args.albedo,
            &args.atmosphere,
            false,
        )?;
    }

    let bar = progress_bar((args.models.len() * columns.len()) as u64, "sky compare");
    // rows[r][c]: linear tile and its mean sky luminance (RGB units, before the disk).
    let mut rows: Vec<(String, Vec<(RgbImage, f64)>)> = Vec::new();
    let mut table = Vec::new();
    for name in &args.models {
        let mut tiles = Vec::with_capacity(columns.len());
        let mut predictions = Vec::with_capacity(columns.len());
        let mut label = name.clone();
        for column in &columns {
            let sky = sky_model::build(
                name,
                column.sun_direction,
                Some(args.turbidity),
                args.albedo,
                &args.atmosphere,
                false,
            )?;
            label = sky.name().to_string();
            let mut image = bake_sky(sky.as_ref(), projection, args.width, &|_| {});
            let mean = mean_luminance(&image);
            let turbidity = sky_model::haze(Some(args.turbidity), &args.atmosphere)?.turbidity;
            add_sun_in_haze(
                &mut image,
                projection,
                sky.as_ref(),
                column.sun_direction,
                turbidity,
            );
            predictions.push(Prediction::of(sky.as_ref(), column));
            tiles.push((image, mean));
            bar.inc(1);
        }
        table.push((label.clone(), predictions));
        rows.push((label, tiles));
    }
    bar.finish_and_clear();
    for (name, pattern) in &extras {
        let mut tiles = Vec::with_capacity(columns.len());
        for i in 0..columns.len() {
            let path = PathBuf::from(pattern.replace("{i}", &i.to_string()));
            let image = read(&path, &Limits::default())
                .with_context(|| format!("reading the {name} row's {}", path.display()))?;
            if (image.width(), image.height()) != (width, height) {
                return Err(input_error(format!(
                    "{} is {}×{} px; the tiles are {width}×{height}",
                    path.display(),
                    image.width(),
                    image.height()
                )));
            }
            let mean = mean_luminance(&image);
            tiles.push((image, mean));
        }
        rows.push((name.clone(), tiles));
    }

    write_sheet(args, &columns, &rows)?;
    if args.save_tiles {
        for (name, tiles) in &rows {
            for (i, (image, _)) in tiles.iter().enumerate() {
                let path = sibling(&args.output, &format!("{name}_{i:03}"), "exr");
                write(&path, image, &WriteOptions::default())
                    .with_context(|| format!("writing {}", path.display()))?;
            }
        }
    }
    report(args, &columns, &table)
}

/// Mean Rec.709 luminance of a tile's pixels (W·m⁻²·sr⁻¹; × 683 for cd/m²), over the
/// pixels the projection covers.
fn mean_luminance(image: &RgbImage) -> f64 {
    let (sum, count) = image
        .data()
        .chunks_exact(3)
        .map(|p| luminance([p[0], p[1], p[2]].map(f64::from)))
        .filter(|y| y.is_finite() && *y > 0.0)
        .fold((0.0, 0usize), |(s, n), y| (s + y, n + 1));
    if count == 0 {
        0.0
    } else {
        sum / count as f64
    }
}

/// Tone maps each column with one exposure (the brightest row's mean sky luminance maps to
/// 1 − 1/e ≈ 0.63 before the display gamma) and lays the rows out as a sheet.
fn write_sheet(
    args: &SkyCompareArgs,
    columns: &[Column],
    rows: &[(String, Vec<(RgbImage, f64)>)],
) -> anyhow::Result<()> {
    let gain = 2f64.powf(args.exposure);
    let mut tiles = Vec::with_capacity(rows.len() * columns.len());
    for (name, row) in rows {
        for (c, column) in columns.iter().enumerate() {
            let key = rows.iter().map(|(_, t)| t[c].1).fold(0.0, f64::max);
            let scale = if key > 0.0 { gain / key } else { gain };
            // A key of a few 1e-30 (deep night) can still overflow f32: fall back to the gain.
            let scale = if (scale as f32).is_finite() {
                scale
            } else {
                gain
            };
            let operator = Exponential::new(scale as f32, SHEET_GAMMA)?;
            // The sun's elevation (and time) on every tile, so a column reads top to bottom.
            let label = format!("{name} {}", column.label);
            tiles.push((operator.map(&row[c].0), label));
        }
    }
    let refs: Vec<(&RgbImage, &str)> = tiles.iter().map(|(t, l)| (t, l.as_str())).collect();
    let sheet = contact_sheet(&refs, columns.len() as u32, &SheetOptions::default())?;
    if let Some(parent) = args.output.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    write_png(&args.output, &sheet, Default::default())
        .with_context(|| format!("writing {}", args.output.display()))
}

fn report(
    args: &SkyCompareArgs,
    columns: &[Column],
    table: &[(String, Vec<Prediction>)],
) -> anyhow::Result<()> {
    if args.json {
        let models: Vec<_> = table
            .iter()
            .map(|(name, predictions)| {
                json!({
                    "model": name,
                    "columns": predictions
                        .iter()
                        .zip(columns)
                        .map(|(p, c)| p.to_json(c))
                        .collect::<Vec<_>>(),
                })
            })
            .collect();
        return print_json(&json!({
            "turbidity": args.turbidity,
            "albedo": args.albedo,
            "horizon_view_elevation_deg": HORIZON_VIEW_ELEVATION_DEG,
            "sheet": args.output,
            "models": models,
        }));
    }
    println!(
        "turbidity {}, ground albedo {}; horizon = {HORIZON_VIEW_ELEVATION_DEG}° up; luminance cd/m², illuminance lux",
        args.turbidity, args.albedo
    );
    println!(
        "{:<11} {:>7} {:>11} {:>7} {:>7} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "model",
        "sun el",
        "zenith L",
        "x",
        "y",
        "hor. sun",
        "hor. anti",
        "E sun",
        "E diffuse",
        "E global"
    );
    for (name, predictions) in table {
        for (p, c) in predictions.iter().zip(columns) {
            let (x, y) = p.zenith_xy.map_or(("-".into(), "-".into()), |(x, y)| {
                (format!("{x:.4}"), format!("{y:.4}"))
            });
            println!(
                "{:<11} {:>7.2} {:>11.4e} {:>7} {:>7} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e}",
                name,
                c.elevation_deg,
                p.zenith_luminance_cd_m2,
                x,
                y,
                p.horizon_sunward_cd_m2,
                p.horizon_antisolar_cd_m2,
                p.sun_normal_illuminance_lux,
                p.diffuse_horizontal_lux,
                p.global_horizontal_lux(c)
            );
        }
    }
    eprintln!("wrote {}", args.output.display());
    Ok(())
}

/// The columns: explicit elevations, or frames through a day at a place.
fn columns(args: &SkyCompareArgs) -> anyhow::Result<Vec<Column>> {
    let place = (args.place.lat, args.place.lon, &args.place.date);
    if !args.sun_elevations.is_empty() {
        if place != (None, None, &None) {
            return Err(input_error(
                "give either --sun-elevations or a place and day (--lat, --lon, --date)",
            ));
        }
        if args.sun_elevations.len() > 64 {
            return Err(input_error("--sun-elevations: at most 64 columns"));
        }
        let azimuth = azimuth_rad("--sun-azimuth", args.sun_azimuth)?;
        return args
            .sun_elevations
            .iter()
            .map(|&el| {
                if !(-90.0..=90.0).contains(&el) {
                    return Err(input_error(format!(
                        "--sun-elevations: {el}° is outside [−90°, 90°]"
                    )));
                }
                Ok(Column {
                    sun_direction: direction_from_angles((90.0 - el).to_radians(), azimuth),
                    elevation_deg: el,
                    azimuth_deg: args.sun_azimuth,
                    label: format!("{el:.1}"),
                })
            })
            .collect();
    }
    let (Some(lat), Some(lon), Some(date)) = place else {
        return Err(input_error(
            "give --sun-elevations, or --lat, --lon and --date for a day",
        ));
    };
    if !(1..=64).contains(&args.frames) {
        return Err(input_error(format!(
            "--frames {} is outside [1, 64]",
            args.frames
        )));
    }
    let place = super::sky_render::place(lat, lon, args.place.utc_offset.as_deref())?;
    let date = parse_date(date).map_err(facade)?;
    let (day, warnings) = day_frames(
        &place,
        date,
        algorithm(args.place.algorithm),
        args.frames,
        args.lowest_elevation,
    )
    .map_err(facade)?;
    for w in &warnings {
        warn(w);
    }
    Ok(day
        .into_iter()
        .map(|f| {
            let (_, azimuth) = heliodon_sky::model::angles_from_direction(f.sun_direction);
            Column {
                sun_direction: f.sun_direction,
                elevation_deg: f.elevation_deg,
                azimuth_deg: azimuth.to_degrees(),
                label: format!("{} {:.0}", f.time.format("%H:%M"), f.elevation_deg),
            }
        })
        .collect())
}

/// `NAME=PATTERN` words of --extra.
fn extra_rows(words: &[String]) -> anyhow::Result<Vec<(String, String)>> {
    words
        .iter()
        .map(|w| {
            let (name, pattern) = w
                .split_once('=')
                .filter(|(n, p)| !n.trim().is_empty() && !p.trim().is_empty())
                .ok_or_else(|| input_error(format!("--extra '{w}' is not NAME=PATTERN")))?;
            Ok((name.trim().to_string(), pattern.trim().to_string()))
        })
        .collect()
}

/// `out/compare.png` + `hosek_002`, `exr` → `out/compare_hosek_002.exr`.
fn sibling(output: &Path, suffix: &str, ext: &str) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "compare".into());
    output.with_file_name(format!("{stem}_{suffix}.{ext}"))
}
