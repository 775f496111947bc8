//! `heliodon sun` (a position) and `heliodon sun emitter` (the lecture's radiometry exercise).

use heliodon_sky::sun::diffuse_emitter::{DiffuseEmitterSun, PATCH_1_CM2_M2};
use heliodon_sky::sun::orientation::to_scene_frame;
use heliodon_sky::sun::solar_time::solar_time;
use heliodon_sky::sun::{
    default_delta_t_s, lecture, position as sun_position, Algorithm, Observer, SunPosition,
};
use serde_json::{json, Map, Value};

use super::angles::{finite_rad, latitude_rad, longitude_rad};
use super::sky_model;
use super::time::parse_time;
use crate::cli::{AlgorithmArg, AtmosphereArgs, EmitterArgs, SunPositionArgs};
use crate::report::{input_error, print_json};

/// The library's algorithm for a command-line choice.
pub fn algorithm(arg: AlgorithmArg) -> Algorithm {
    match arg {
        AlgorithmArg::Spa => Algorithm::Spa,
        AlgorithmArg::Lecture => Algorithm::Lecture,
    }
}

pub fn position(args: &SunPositionArgs) -> anyhow::Result<()> {
    let lat = args
        .lat
        .ok_or_else(|| input_error("--lat is required (degrees, north-positive)"))?;
    let latitude = latitude_rad(lat)?;
    let orientation = finite_rad("--orientation", args.orientation)?;
    let mut report = Map::new();
    let sun: SunPosition = match (&args.time, args.day, args.solar_time) {
        (Some(time), None, None) => {
            let lon = args
                .lon
                .ok_or_else(|| input_error("--lon is required with --time (degrees, east-positive)"))?;
            let observer = Observer::new(latitude, longitude_rad(lon)?)
                .and_then(|o| o.with_elevation_m(args.elevation))
                .and_then(|o| o.with_pressure_hpa(args.pressure))
                .and_then(|o| o.with_temperature_c(args.temperature))
                .map_err(input_error)?;
            let time = parse_time("--time", time)?;
            let delta_t = match args.delta_t {
                Some(d) if d.is_finite() && d.abs() <= 10_000.0 => d,
                Some(d) => return Err(input_error(format!("--delta-t {d} s is outside [−10000, 10000]"))),
                None => default_delta_t_s(time),
            };
            let solar = solar_time(&time, observer.longitude).map_err(input_error)?;
            report.insert("time".into(), json!(time.to_rfc3339()));
            report.insert("delta_t_s".into(), json!(delta_t));
            report.insert("day_of_year".into(), json!(solar.day_of_year));
            report.insert("solar_time_h".into(), json!(solar.solar_time_h));
            sun_position(algorithm(args.algorithm), &observer, time, delta_t).map_err(input_error)?
        }
        (None, Some(day), Some(solar_time_h)) => {
            if args.algorithm != AlgorithmArg::Lecture {
                return Err(input_error(
                    "--day and --solar-time are the lecture's inputs: add --algorithm lecture, or give --lon and --time",
                ));
            }
            report.insert("day_of_year".into(), json!(day));
            report.insert("solar_time_h".into(), json!(solar_time_h));
            lecture::position_solar_time(latitude, day, solar_time_h).map_err(input_error)?
        }
        _ => {
            return Err(input_error(
                "give either --lon and --time (civil time, RFC 3339) or --day and --solar-time (with --algorithm lecture)",
            ))
        }
    };
    let direction = sun.direction();
    let scene = to_scene_frame(direction, orientation);
    report.insert(
        "algorithm".into(),
        json!(match args.algorithm {
            AlgorithmArg::Spa => "spa",
            AlgorithmArg::Lecture => "lecture",
        }),
    );
    report.insert("zenith_deg".into(), json!(sun.zenith.to_degrees()));
    report.insert(
        "apparent_zenith_deg".into(),
        json!(sun.apparent_zenith.to_degrees()),
    );
    report.insert("elevation_deg".into(), json!(sun.elevation().to_degrees()));
    report.insert("azimuth_deg".into(), json!(sun.azimuth.to_degrees()));
    report.insert(
        "declination_deg".into(),
        json!(sun.declination.to_degrees()),
    );
    report.insert(
        "direction".into(),
        json!([direction.x, direction.y, direction.z]),
    );
    report.insert("scene_direction".into(), json!([scene.x, scene.y, scene.z]));
    if let Some(turbidity) = args.turbidity {
        let sky = sky_model::build(
            &args.sun_model,
            direction,
            Some(turbidity),
            0.2,
            &AtmosphereArgs::default(),
            true,
        )?;
        report.insert("turbidity".into(), json!(turbidity));
        report.insert("illuminance_lux".into(), json!(sky.sun_illuminance_lux()));
        report.insert("rgb_irradiance".into(), json!(sky.sun_rgb_irradiance()));
        report.insert(
            "direct_normal_irradiance_380_750nm_w_m2".into(),
            json!(sky.sun_irradiance_w_m2(380.0, 750.0)),
        );
        report.insert("sun_model".into(), json!(sky.name()));
    }
    let report = Value::Object(report);
    if args.json {
        print_json(&report)
    } else {
        print_text(&report);
        Ok(())
    }
}

/// One `key value` line per entry, for people.
fn print_text(report: &Value) {
    if let Value::Object(map) = report {
        let width = map.keys().map(String::len).max().unwrap_or(0);
        for (key, value) in map {
            println!("{key:>width$}  {value}");
        }
    }
}

pub fn emitter(args: &EmitterArgs) -> anyhow::Result<()> {
    let sun = DiffuseEmitterSun {
        power_w: args.power,
        surface_area_m2: args.area,
        distance_m: args.distance,
    };
    let report = json!({
        "power_w": sun.power_w,
        "surface_area_m2": sun.surface_area_m2,
        "distance_m": sun.distance_m,
        "radiance_w_m2_sr": sun.radiance_w_m2_sr().map_err(input_error)?,
        "radius_m": sun.radius_m().map_err(input_error)?,
        "angular_radius_deg": sun.angular_radius_rad().map_err(input_error)?.to_degrees(),
        "solid_angle_sr": sun.solid_angle_sr().map_err(input_error)?,
        "solid_angle_small_angle_sr": sun.solid_angle_small_angle_sr().map_err(input_error)?,
        "irradiance_w_m2": sun.irradiance_w_m2().map_err(input_error)?,
        "power_on_1cm2_w": sun.power_on_patch_w(PATCH_1_CM2_M2).map_err(input_error)?,
    });
    if args.json {
        print_json(&report)
    } else {
        print_text(&report);
        Ok(())
    }
}
