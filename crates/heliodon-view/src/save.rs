//! "Save EXR", "Save PNG", "Save scene": files written atomically in the scene's folder,
//! under fresh names (`<scene>-view-<n>.<ext>`), never over an existing file.

use std::collections::BTreeMap;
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

/// At most this many tone-mapping parameters in one request (the most an operator has is 8).
const MAX_TONEMAP_PARAMS: usize = 16;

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
    /// The operator's parameters as the page set them (`heliodon tonemap --param` names;
    /// numbers or words; null or absent: the operator's default).
    #[serde(default)]
    pub params: BTreeMap<String, serde_json::Value>,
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
    let (params, exposure) = operator_params(request)?;
    let params: Vec<(&str, &str)> = params
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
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
    let (params, exposure) = operator_params(request)?;
    tonemap.insert("exposure".into(), Value::Float(f64::from(exposure)));
    if !params.is_empty() {
        let table: Table = params
            .iter()
            .map(|(k, v)| {
                let value = v
                    .parse::<f64>()
                    .map_or_else(|_| Value::String(v.clone()), Value::Float);
                (k.clone(), value)
            })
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

/// The operator's parameters and exposure that give what the page shows (web/tonemap.js
/// `effective`): the page's parameters; the lecture's operators take γ 1.8 while `*` is on
/// (else their γ control, 1 = linear, by default); Reinhard 2002's operators, which meter
/// each image themselves, take the exposure as their key, `a · 2^EV`. Values are checked
/// by the operator ([`ToneMap::new`]); here only their form.
pub fn operator_params(request: &SaveRequest) -> Result<(Vec<(String, String)>, f32)> {
    if request.params.len() > MAX_TONEMAP_PARAMS {
        return Err(bad(format!(
            "tone mapping: {} parameters, at most {MAX_TONEMAP_PARAMS}",
            request.params.len()
        )));
    }
    let mut params = Vec::new();
    for (key, value) in &request.params {
        let text = match value {
            serde_json::Value::Null => continue,
            serde_json::Value::Number(n) => n.to_string(),
            serde_json::Value::String(s) if s.len() <= 32 => s.clone(),
            other => {
                return Err(bad(format!(
                    "tone mapping parameter {key}: {other} is not a number or a short word"
                )))
            }
        };
        params.push((key.clone(), text));
    }
    let set = |params: &mut Vec<(String, String)>, key: &str, value: String| {
        params.retain(|(k, _)| k != key);
        params.push((key.to_string(), value));
    };
    let mut exposure = request.exposure_ev;
    let operator = request.operator.as_str();
    if crate::LECTURE_OPERATORS.contains(&operator) {
        if request.gamma18 {
            set(&mut params, "gamma", LECTURE_GAMMA.to_string());
        } else if !params.iter().any(|(k, _)| k == "gamma") {
            set(&mut params, "gamma", "1".into());
        }
    }
    if operator == "reinhard2002" || operator == "reinhard2002-local" {
        let key = match params.iter().find(|(k, _)| k == "key") {
            Some((_, v)) => v
                .parse::<f64>()
                .map_err(|_| bad(format!("tone mapping parameter key: {v} is not a number")))?,
            None => 0.18,
        };
        set(
            &mut params,
            "key",
            format!("{}", key * f64::from(request.exposure_ev).exp2()),
        );
        exposure = 0.0;
    }
    Ok((params, exposure))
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

/// The scene file's `[tonemap]` as the page's tone-mapping controls, `{"operator", "params",
/// "exposure_ev"}`, so that the page starts as `heliodon render` of the scene tone maps it
/// (the inverse of [`operator_params`]): the operator (`reinhard2002` without one), its
/// parameters (numbers stay numbers, words words; booleans and others as TOML writes them)
/// and the exposure in EV; Reinhard 2002's operators meter each image themselves, so the
/// scene's exposure does not change their output and the page's EV, their key's factor,
/// starts at 0 with the scene's key.
pub fn page_tonemap(table: &Table) -> serde_json::Value {
    let tonemap = table.get("tonemap").and_then(Value::as_table);
    let operator = tonemap
        .and_then(|t| t.get("operator"))
        .and_then(Value::as_str)
        .unwrap_or("reinhard2002");
    let params: serde_json::Map<String, serde_json::Value> = tonemap
        .and_then(|t| t.get("params"))
        .and_then(Value::as_table)
        .map(|p| {
            p.iter()
                .map(|(k, v)| {
                    let value = match v {
                        Value::Integer(i) => serde_json::json!(i),
                        Value::Float(f) => serde_json::json!(f),
                        Value::String(s) => serde_json::json!(s),
                        other => serde_json::json!(other.to_string()),
                    };
                    (k.clone(), value)
                })
                .collect()
        })
        .unwrap_or_default();
    let exposure = tonemap
        .and_then(|t| t.get("exposure"))
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .unwrap_or(0.0);
    let self_metering = operator == "reinhard2002" || operator == "reinhard2002-local";
    serde_json::json!({
        "operator": operator,
        "params": params,
        "exposure_ev": if self_metering { 0.0 } else { exposure },
    })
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

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn request(operator: &str, params: serde_json::Value, ev: f32, gamma18: bool) -> SaveRequest {
        SaveRequest {
            what: "png".into(),
            operator: operator.into(),
            exposure_ev: ev,
            gamma18,
            params: serde_json::from_value(params).unwrap(),
        }
    }

    #[test]
    fn the_page_starts_with_the_scene_s_tone_mapping_and_saves_it_back() {
        let scene: Table = toml::from_str(
            "[tonemap]\noperator = \"drago2003\"\nexposure = 1.5\nparams = { bias = 0.7, ld_max = 200 }\n",
        )
        .unwrap();
        let page = page_tonemap(&scene);
        assert_eq!(
            page,
            json!({"operator": "drago2003", "params": {"bias": 0.7, "ld_max": 200}, "exposure_ev": 1.5})
        );
        // What the page then saves is the scene's [tonemap] again.
        let saved = request("drago2003", page["params"].clone(), 1.5, false);
        let (params, exposure) = operator_params(&saved).unwrap();
        assert_eq!(exposure, 1.5);
        let mut params: Vec<_> = params;
        params.sort();
        assert_eq!(
            params,
            [
                ("bias".to_string(), "0.7".to_string()),
                ("ld_max".into(), "200".into())
            ]
        );
        // Reinhard 2002 keeps its key; its EV starts at 0 (it meters itself).
        let scene: Table = toml::from_str(
            "[tonemap]\noperator = \"reinhard2002\"\nexposure = 2\nparams = { key = 0.36 }\n",
        )
        .unwrap();
        let page = page_tonemap(&scene);
        assert_eq!(page["exposure_ev"], 0.0);
        let (params, _) =
            operator_params(&request("reinhard2002", page["params"].clone(), 0.0, false)).unwrap();
        assert_eq!(params, [("key".to_string(), "0.36".to_string())]);
        // No [tonemap]: heliodon render's default operator.
        assert_eq!(page_tonemap(&Table::new())["operator"], "reinhard2002");
    }

    #[test]
    fn the_page_parameters_become_the_operator_s() {
        // The lecture's operators: γ 1 until '*', then 1.8 whatever the control says.
        let (p, ev) =
            operator_params(&request("scale-gamma", json!({"scale": 0.05}), 1.0, false)).unwrap();
        assert_eq!(ev, 1.0);
        assert!(p.contains(&("scale".into(), "0.05".into())));
        assert!(p.contains(&("gamma".into(), "1".into())));
        let (p, _) =
            operator_params(&request("exponential", json!({"gamma": 2.2}), 0.0, true)).unwrap();
        assert_eq!(p, vec![("gamma".to_string(), "1.8".to_string())]);
        // Reinhard: the exposure becomes the key, 0.36 · 2² = 1.44.
        let (p, ev) = operator_params(&request(
            "reinhard2002-local",
            json!({"key": 0.36, "phi": 4}),
            2.0,
            false,
        ))
        .unwrap();
        assert_eq!(ev, 0.0);
        assert!(p.contains(&("key".into(), "1.44".into())), "{p:?}");
        assert!(p.contains(&("phi".into(), "4".into())));
        // Words pass as words; null is the default.
        let (p, _) = operator_params(&request(
            "aces",
            json!({"variant": "narkowicz", "x": null}),
            0.0,
            false,
        ))
        .unwrap();
        assert_eq!(p, vec![("variant".to_string(), "narkowicz".to_string())]);
        // Every operator accepts its parameters' form; ToneMap::new checks the values.
        for name in crate::TONEMAP_OPERATORS {
            let (p, ev) = operator_params(&request(name, json!({}), 0.0, false)).unwrap();
            let p: Vec<(&str, &str)> = p.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
            ToneMap::new(name, &p, ev).unwrap();
        }
    }

    #[test]
    fn bad_parameters_are_refused() {
        assert!(operator_params(&request("aces", json!({"variant": [1]}), 0.0, false)).is_err());
        assert!(operator_params(&request(
            "aces",
            json!({"variant": "x".repeat(40)}),
            0.0,
            false
        ))
        .is_err());
        let many: serde_json::Map<String, serde_json::Value> =
            (0..20).map(|i| (format!("k{i}"), json!(1))).collect();
        assert!(operator_params(&request(
            "aces",
            serde_json::Value::Object(many),
            0.0,
            false
        ))
        .is_err());
        let (p, ev) =
            operator_params(&request("drago2003", json!({"bias": 1.5}), 0.0, false)).unwrap();
        let p: Vec<(&str, &str)> = p.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        let err = ToneMap::new("drago2003", &p, ev).unwrap_err().to_string();
        assert!(err.contains("bias"), "{err}");
    }
}
