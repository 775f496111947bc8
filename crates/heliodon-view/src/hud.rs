//! The heads-up display's numbers: the local time, where the sun is, and the illuminance
//! the sky model gives on a horizontal plane.

use heliodon_sky::atmosphere::{AtmosphereOverrides, AtmosphereSky};
use heliodon_sky::haze::aerosol_type;
use heliodon_sky::model::direction_from_angles;
use heliodon_sky::{SkyModel, SkyModelKind, SkyParams};
use serde_json::{json, Value};

use crate::params::ViewParams;

/// Ground albedo for the HUD's sky (the scene's own `[sky] ground_albedo` is used for
/// rendering; the illuminance above the ground depends on it only weakly).
const HUD_GROUND_ALBEDO: f64 = 0.2;

/// `{"type": "hud", …}`: local time, the sun's true elevation and compass azimuth
/// (degrees), and the sky model's direct normal, direct horizontal and diffuse horizontal
/// illuminance (lux; `null` with the sun below the horizon or where the model has none).
///
/// The atmosphere's sky is its coarse sky-view table ([`AtmosphereSky::preview_with_overrides`],
/// about 18 times cheaper than the full one the renderer builds, within about 2 % of it in
/// luminance down to −9°, heliodon-atmosphere's `TableResolution::coarse`), on the view's
/// aerosol: the transmittance and multiple-scattering tables are those the light build
/// has just made, so the HUD costs the render passes next to nothing.
pub fn hud(params: &ViewParams) -> Value {
    let (Ok(place), Ok(date), Ok(clock)) = (params.place(), params.date(), params.clock()) else {
        return json!({"type": "hud"});
    };
    let time = place.local(date, clock);
    let Ok(sun) = place.sun(time) else {
        return json!({"type": "hud", "time": time.to_rfc3339()});
    };
    let elevation_deg = 90.0 - sun.zenith.to_degrees();
    let model: Option<SkyModelKind> = params.sky_model.parse().ok();
    let illuminance = model
        .filter(|_| sun.apparent_zenith < std::f64::consts::FRAC_PI_2)
        .and_then(|kind| {
            let sky_params = SkyParams {
                sun_direction: direction_from_angles(sun.apparent_zenith, sun.azimuth),
                turbidity: params.turbidity,
                ground_albedo: HUD_GROUND_ALBEDO,
            };
            let sky: Box<dyn SkyModel> = match kind {
                SkyModelKind::Atmosphere => Box::new(
                    AtmosphereSky::preview_with_overrides(&sky_params, &overrides(params)?).ok()?,
                ),
                _ => kind.build(&sky_params).ok()?,
            };
            let normal = sky.sun_illuminance_lux();
            let horizontal = normal * sun.apparent_zenith.cos().max(0.0);
            Some((normal, horizontal, sky.diffuse_horizontal_illuminance_lux()))
        });
    json!({
        "type": "hud",
        "time": time.format("%Y-%m-%d %H:%M %:z").to_string(),
        "sun_elevation_deg": elevation_deg,
        "sun_azimuth_deg": sun.azimuth.to_degrees(),
        "direct_normal_lux": illuminance.map(|i| i.0),
        "direct_horizontal_lux": illuminance.map(|i| if params.sun { i.1 } else { 0.0 }),
        "diffuse_horizontal_lux": illuminance.map(|i| i.2),
    })
}

/// The view's aerosol as the atmosphere's overrides (`None`: an unknown type, refused
/// when the scene loaded).
fn overrides(params: &ViewParams) -> Option<AtmosphereOverrides> {
    let aerosol_type = match &params.aerosol {
        Some(name) => Some(aerosol_type("sky.aerosol", name).ok()?),
        None => None,
    };
    Some(AtmosphereOverrides {
        aerosol_type,
        aerosol_optical_depth_550: params.aerosol_optical_depth,
        angstrom_exponent: params.angstrom_exponent,
        ..AtmosphereOverrides::default()
    })
}

/// `{"type": "scene_sun", …}`: where the loaded scene's sun is (the sky's, or the one
/// heliodon-envmap found in the panorama, `from: "environment"`): its elevation and compass
/// azimuth, degrees. `direction` is the scene-frame unit vector towards it (+y up, −z the
/// scene's front, docs/conventions.md); the compass azimuth adds the scene's orientation.
pub fn scene_sun(direction: Option<[f32; 3]>, params: &ViewParams, generation: u32) -> Value {
    let from = if params.environment.is_some() {
        "environment"
    } else {
        "sky"
    };
    let Some(d) = direction else {
        return json!({"type": "scene_sun", "generation": generation, "from": from, "found": false});
    };
    let [x, y, z] = d.map(f64::from);
    let scene_azimuth = x.atan2(-z).to_degrees();
    let azimuth = (scene_azimuth + params.orientation_deg).rem_euclid(360.0);
    json!({
        "type": "scene_sun",
        "generation": generation,
        "from": from,
        "found": true,
        "elevation_deg": y.clamp(-1.0, 1.0).asin().to_degrees(),
        "azimuth_deg": azimuth,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_sun_angles() {
        let table: toml::Table =
            toml::from_str("[sun]\nzenith_deg = 30\nazimuth_deg = 90\n").unwrap();
        let mut params = ViewParams::from_scene(&table).unwrap();
        params.environment = Some("sky.hdr".into());
        // Towards +x (the scene's East at orientation 0), 30° up.
        let (s, c) = (30f32.to_radians().sin(), 30f32.to_radians().cos());
        let v = scene_sun(Some([c, s, 0.0]), &params, 7);
        assert_eq!(v["from"], "environment");
        assert!((v["elevation_deg"].as_f64().unwrap() - 30.0).abs() < 1e-4);
        assert!((v["azimuth_deg"].as_f64().unwrap() - 90.0).abs() < 1e-4);
        // The scene turned 20° towards West: the same scene direction is 20° further round.
        params.orientation_deg = 20.0;
        let v = scene_sun(Some([c, s, 0.0]), &params, 7);
        assert!((v["azimuth_deg"].as_f64().unwrap() - 110.0).abs() < 1e-4);
        assert_eq!(scene_sun(None, &params, 7)["found"], false);
    }
}
