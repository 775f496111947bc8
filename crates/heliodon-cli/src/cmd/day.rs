//! Sun positions through one day at a place: the frames of `sky render --date` and
//! `sky compare --date`.

use chrono::{DateTime, FixedOffset};
use glam::DVec3;
use heliodon_sky::day_sequence::{daylight_above, frame_times, frame_times_inclusive};
use heliodon_sky::sun::{default_delta_t_s, position, Algorithm, Observer};

use super::angles::{latitude_rad, longitude_rad};
use super::time::{parse_date, parse_offset};
use crate::report::input_error;

/// One moment of the day and where the sun is then.
pub struct DayFrame {
    /// Civil time at the day's UTC offset.
    pub time: DateTime<FixedOffset>,
    /// World-frame unit vector towards the sun's apparent centre (docs/conventions.md).
    pub sun_direction: DVec3,
    /// Apparent elevation of the sun's centre, degrees (negative below the horizon).
    pub elevation_deg: f64,
}

/// Which part of the day a sequence covers.
#[derive(Clone, Copy)]
pub struct Span {
    /// The sun's centre stands above this elevation, degrees (0: sunrise to sunset).
    pub lowest_elevation_deg: f64,
    /// Frames include the span's ends (else they sit at interval centres).
    pub include_ends: bool,
}

/// The span of `--lowest-elevation DEG`: sunrise to sunset at 0 (frames at interval centres,
/// the sun never exactly on the horizon), twilight included with both ends below 0.
pub fn span(lowest_elevation_deg: f64) -> anyhow::Result<Span> {
    if !(-18.0..=0.0).contains(&lowest_elevation_deg) {
        return Err(input_error(format!(
            "--lowest-elevation {lowest_elevation_deg}° is outside [−18°, 0°]"
        )));
    }
    Ok(Span {
        lowest_elevation_deg,
        include_ends: lowest_elevation_deg < 0.0,
    })
}

/// `frames` moments spread over the part of `date` (YYYY-MM-DD at `utc_offset`, default the
/// longitude's nominal zone) when the sun's centre stands above `span.lowest_elevation_deg`
/// (0: sunrise to sunset; −6: civil dawn to dusk): at the centres of equal intervals, or
/// with both ends included when `span.include_ends` (the ends of a twilight span are its
/// point).
pub fn day_frames(
    lat_deg: f64,
    lon_deg: f64,
    date: &str,
    utc_offset: Option<&str>,
    algorithm: Algorithm,
    frames: u32,
    span: Span,
) -> anyhow::Result<Vec<DayFrame>> {
    let lowest_elevation_deg = span.lowest_elevation_deg;
    let observer =
        Observer::new(latitude_rad(lat_deg)?, longitude_rad(lon_deg)?).map_err(input_error)?;
    let date = parse_date("--date", date)?;
    let offset = parse_offset(utc_offset, lon_deg)?;
    // At the ends of the calendar (years ±262 142) noon at the offset may not exist.
    let noon = date
        .and_hms_opt(12, 0, 0)
        .and_then(|noon| noon.and_local_timezone(offset).single())
        .ok_or_else(|| input_error(format!("--date {date} is outside the calendar's range")))?;
    let (start, end) = daylight_above(
        &observer,
        date,
        offset,
        algorithm,
        default_delta_t_s(noon),
        lowest_elevation_deg.to_radians(),
    )
    .map_err(input_error)?
    .span()
    .ok_or_else(|| {
        input_error(format!(
            "the sun does not rise above {lowest_elevation_deg}° at latitude {lat_deg}° on {date}"
        ))
    })?;
    let times = if span.include_ends {
        frame_times_inclusive(start, end, frames)
    } else {
        frame_times(start, end, frames)
    };
    times
        .into_iter()
        .map(|time| {
            let sun = position(algorithm, &observer, time, default_delta_t_s(time))
                .map_err(input_error)?;
            Ok(DayFrame {
                time,
                sun_direction: sun.direction(),
                elevation_deg: 90.0 - sun.apparent_zenith.to_degrees(),
            })
        })
        .collect()
}
