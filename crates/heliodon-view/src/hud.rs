//! The heads-up display's numbers: the local time, where the sun is, and the illuminance
//! the sky model gives on a horizontal plane.

use heliodon_sky::model::direction_from_angles;
use heliodon_sky::{SkyModelKind, SkyParams};
use serde_json::{json, Value};

use crate::params::ViewParams;

/// Ground albedo for the HUD's sky (the scene's own `[sky] ground_albedo` is used for
/// rendering; the illuminance above the ground depends on it only weakly).
const HUD_GROUND_ALBEDO: f64 = 0.2;

/// `{"type": "hud", …}`: local time, the sun's true elevation and compass azimuth
/// (degrees), and the sky model's direct normal, direct horizontal and diffuse horizontal
/// illuminance (lux; `null` with the sun below the horizon or where the model has none).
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
            let sky = kind
                .build(&SkyParams {
                    sun_direction: direction_from_angles(sun.apparent_zenith, sun.azimuth),
                    turbidity: params.turbidity,
                    ground_albedo: HUD_GROUND_ALBEDO,
                })
                .ok()?;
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
