//! "Save EXR", "Save PNG", "Save scene": files written atomically in the scene's folder,
//! under fresh names (`<scene>-view-<n>.<ext>`), never over an existing file.

use std::io::Write;
use std::path::PathBuf;

use heliodon::ToneMap;
use heliodon_color::transfer::srgb_decode_f32;
use heliodon_image::{PngBitDepth, RgbImage, WriteOptions};
use serde::Deserialize;
use toml::{Table, Value};

use crate::error::{bad, Error, Result};
use crate::worker::Source;

/// The lecture's display gamma (the `*` key): `v^(1/1.8)` instead of the sRGB curve.
pub const LECTURE_GAMMA: f32 = 1.8;

/// Fresh names tried per save.
const MAX_SAVES: u32 = 9999;

/// What to save and how the page shows it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SaveRequest {
    /// `exr` (linear radiance), `png` (as the page shows it) or `scene` (TOML).
    pub what: String,
    /// The page's tone-mapping operator.
    pub operator: String,
    /// The page's exposure adjustment, EV.
    pub exposure_ev: f32,
    /// The lecture's γ 1.8 instead of sRGB.
    pub gamma18: bool,
}

/// Writes what `request` asks for; returns the file written.
pub fn save(
    source: &Source,
    table: &Table,
    image: &RgbImage,
    spp: u32,
    request: &SaveRequest,
) -> Result<PathBuf> {
    let lecture = crate::LECTURE_OPERATORS.contains(&request.operator.as_str());
    if !crate::TONEMAP_OPERATORS.contains(&request.operator.as_str()) {
        return Err(bad(format!(
            "tone mapping '{}' is not one of {}",
            request.operator,
            crate::TONEMAP_OPERATORS.join(", ")
        )));
    }
    let (params, exposure) = operator_params(request);
    let params: Vec<(&str, &str)> = params.iter().map(|(k, v)| (*k, v.as_str())).collect();
    let tonemap = ToneMap::new(&request.operator, &params, exposure)?;
    let ext = match request.what.as_str() {
        "exr" => "exr",
        "png" => "png",
        "scene" => "toml",
        other => return Err(bad(format!("save '{other}': say exr, png or scene"))),
    };
    let (n, path) = fresh(source, ext)?;
    let failed = |e: &dyn std::fmt::Display| Error::Failed(format!("{}: {e}", path.display()));
    match ext {
        "exr" => {
            heliodon_image::write(&path, image, &WriteOptions::default()).map_err(|e| failed(&e))?
        }
        "png" => {
            let mut shown = tonemap.map(image);
            if request.gamma18 && !lecture {
                for v in shown.data_mut() {
                    *v = srgb_decode_f32(*v).max(0.0).powf(1.0 / LECTURE_GAMMA);
                }
            }
            heliodon_image::write_png(&path, &shown, PngBitDepth::Eight).map_err(|e| failed(&e))?
        }
        _ => {
            let text = scene_text(source, table, spp, request, n)?;
            write_atomic_text(&path, &text).map_err(|e| failed(&e))?
        }
    }
    Ok(path)
}

/// The scene file that reproduces the view: the view's scene with `[film] spp` the samples
/// accumulated, `[tonemap]` the page's, and its own output name.
pub fn scene_text(
    source: &Source,
    table: &Table,
    spp: u32,
    request: &SaveRequest,
    n: u32,
) -> Result<String> {
    let mut out = table.clone();
    let film = out
        .entry("film")
        .or_insert_with(|| Value::Table(Table::new()))
        .as_table_mut()
        .ok_or_else(|| bad("[film] is not a table"))?;
    film.insert("spp".into(), Value::Integer(i64::from(spp)));
    film.insert(
        "output".into(),
        Value::String(format!("{}-view-{n}-render.exr", source.stem)),
    );
    let mut tonemap = Table::new();
    tonemap.insert("operator".into(), Value::String(request.operator.clone()));
    let lecture = crate::LECTURE_OPERATORS.contains(&request.operator.as_str());
    let (params, exposure) = operator_params(request);
    tonemap.insert("exposure".into(), Value::Float(f64::from(exposure)));
    if !params.is_empty() {
        let table: Table = params
            .iter()
            .map(|(k, v)| (k.to_string(), Value::Float(v.parse().unwrap_or(1.0))))
            .collect();
        tonemap.insert("params".into(), Value::Table(table));
    }
    out.insert("tonemap".into(), Value::Table(tonemap));
    let body = toml::to_string(&out).map_err(|e| Error::Failed(format!("scene TOML: {e}")))?;
    Ok(format!(
        "# Saved by `heliodon view` from {}.toml: `heliodon render` of this file renders the view\n# ({spp} samples per pixel{}).\n\n{body}",
        source.stem,
        if request.gamma18 && !lecture {
            "; the page showed it with the lecture's γ 1.8, which a scene file has no key for"
        } else {
            ""
        }
    ))
}

/// The operator's parameters and exposure that give what the page shows (web/tonemap.js):
/// the lecture's operators get γ 1 (linear) until `*`, then 1.8; Reinhard 2002, which
/// meters each image itself, takes the exposure as its key `0.18 · 2^EV`.
fn operator_params(request: &SaveRequest) -> (Vec<(&'static str, String)>, f32) {
    match request.operator.as_str() {
        "scale-gamma" | "exponential" => (
            vec![(
                "gamma",
                if request.gamma18 { "1.8" } else { "1" }.to_string(),
            )],
            request.exposure_ev,
        ),
        "reinhard2002" => (
            vec![(
                "key",
                format!("{}", 0.18 * f64::from(request.exposure_ev).exp2()),
            )],
            0.0,
        ),
        _ => (Vec::new(), request.exposure_ev),
    }
}

/// The first `<stem>-view-<n>.<ext>` in the scene's folder that does not exist.
fn fresh(source: &Source, ext: &str) -> Result<(u32, PathBuf)> {
    (1..=MAX_SAVES)
        .map(|n| {
            (
                n,
                source
                    .folder
                    .join(format!("{}-view-{n}.{ext}", source.stem)),
            )
        })
        .find(|(_, p)| !p.exists())
        .ok_or_else(|| bad(format!("{MAX_SAVES} saved views already: clear some out")))
}

/// Writes `text` to a temporary file beside `path`, then renames it over `path`.
fn write_atomic_text(path: &std::path::Path, text: &str) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let temp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut file = std::fs::File::create(&temp)?;
        file.write_all(text.as_bytes())?;
        file.sync_all()?;
        std::fs::rename(&temp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result
}
