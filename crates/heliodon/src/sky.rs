//! The sky on its own: the sun's positions through a day and the sky dome baked into an
//! image (what `heliodon sky render` and `sky compare` show).

use chrono::{DateTime, FixedOffset, NaiveDate};
use glam::DVec3;
use heliodon_envmap::disk::add_disk_with_profile;
use heliodon_envmap::projection::ProjectionKind;
use heliodon_image::RgbImage;
use heliodon_sky::haze::DEFAULT_TURBIDITY;
use heliodon_sky::hosek_wilkie::solar_limb_darkening;
use heliodon_sky::model::{absolute_xyz_of, xyz_to_rgb_radiance};
use heliodon_sky::solar_disk::mean_angular_radius_rad;
use heliodon_sky::sun::{default_delta_t_s, position, Algorithm};
use heliodon_sky::sun_events::{crossings, SUNRISE_ELEVATION_DEG};
use heliodon_sky::SkyModel;

use crate::error::{input, Result};
use crate::moment::{DaySpan, Moment};
use crate::place::Place;

/// One moment of a day and where the sun is then.
#[derive(Clone, Debug, PartialEq)]
pub struct SkyFrame {
    /// Civil time on the place's clock.
    pub time: DateTime<FixedOffset>,
    /// World-frame unit vector towards the sun's apparent centre (docs/conventions.md).
    pub sun_direction: DVec3,
    /// Apparent elevation of the sun's centre, degrees.
    pub elevation_deg: f64,
}

/// `frames` moments of `date` at `place` while the sun's centre stands above
/// `lowest_elevation_deg` (true elevation, in [−18°, 0°]; 0 means sunrise to sunset by the
/// upper limb, −6 civil dawn to dusk), at the centres of equal intervals ([`DaySpan`]),
/// positions by `algorithm`. A day on which the sun does not cross that elevation spans
/// 00:00–24:00, with a warning.
pub fn day_frames(
    place: &Place,
    date: NaiveDate,
    algorithm: Algorithm,
    frames: u32,
    lowest_elevation_deg: f64,
) -> Result<(Vec<SkyFrame>, Vec<String>)> {
    if !(lowest_elevation_deg.is_finite() && (-18.0..=0.0).contains(&lowest_elevation_deg)) {
        return Err(input(format!(
            "--lowest-elevation {lowest_elevation_deg}° is outside [-18°, 0°]"
        )));
    }
    let threshold = if lowest_elevation_deg == 0.0 {
        SUNRISE_ELEVATION_DEG
    } else {
        lowest_elevation_deg
    };
    let noon = place.noon(date);
    let c = crossings(
        &place.observer(),
        date,
        place.utc_offset,
        algorithm,
        default_delta_t_s(noon),
        threshold,
    )
    .map_err(input)?;
    let (rise, set, all_above) = (c.rise, c.set, c.always_above);
    let midnight = place.local(date, chrono::NaiveTime::MIN);
    let mut warnings = Vec::new();
    if rise.is_none() || set.is_none() {
        let why = if all_above {
            "it stays above all day"
        } else {
            "it does not cross it that day"
        };
        warnings.push(format!(
            "the sun's centre does not rise above and set below {threshold}° at {} on {date} ({why}): the day spans 00:00–24:00 where it lacks them",
            place.describe()
        ));
    }
    let start = Moment::At(rise.unwrap_or(midnight));
    let end = Moment::At(set.unwrap_or(midnight + chrono::Duration::days(1)));
    let span = DaySpan::new(None, None, &start, &end, frames)?;
    let observer = place.observer();
    let frames = span
        .times()
        .into_iter()
        .map(|time| {
            let sun =
                position(algorithm, &observer, time, default_delta_t_s(time)).map_err(input)?;
            Ok(SkyFrame {
                time,
                sun_direction: sun.direction(),
                elevation_deg: 90.0 - sun.apparent_zenith.to_degrees(),
            })
        })
        .collect::<Result<_>>()?;
    Ok((frames, warnings))
}

/// The sky dome of `model` in `projection`, `width` px wide (the height follows from the
/// projection): RGB radiance, W·m⁻²·sr⁻¹, without the solar disk. `progress` gets each row.
pub fn bake_sky(
    model: &dyn SkyModel,
    projection: ProjectionKind,
    width: u32,
    progress: &(dyn Fn(u32) + Sync),
) -> RgbImage {
    let (width, height) = projection.default_size(width);
    heliodon_envmap::bake::bake_with_progress(
        projection.projection(),
        width,
        height,
        |view| model.rgb_radiance(view).map(|c| c as f32),
        progress,
    )
}

/// Paints the solar disk of `model` (its spectral radiance through the model's atmosphere,
/// the mean angular radius) into a baked sky, towards `sun_direction`, limb-darkened
/// through a clear atmosphere ([`add_sun_in_haze`] with the default turbidity).
pub fn add_sun(
    image: &mut RgbImage,
    projection: ProjectionKind,
    model: &dyn SkyModel,
    sun_direction: DVec3,
) {
    add_sun_in_haze(image, projection, model, sun_direction, DEFAULT_TURBIDITY);
}

/// Paints the solar disk of `model` as [`add_sun`] does, with the Sun's limb darkening
/// seen through an atmosphere of Linke-style `turbidity` (Hosek & Wilkie 2013's solar
/// radiance function, the profile the renderer's sun uses,
/// [`heliodon_sky::hosek_wilkie::solar_limb_darkening`]), keeping the model's disk-averaged
/// radiance and so its irradiance. The disk is uniform where the profile cannot be built.
pub fn add_sun_in_haze(
    image: &mut RgbImage,
    projection: ProjectionKind,
    model: &dyn SkyModel,
    sun_direction: DVec3,
    turbidity: f64,
) {
    let radiance = xyz_to_rgb_radiance(absolute_xyz_of(|l| model.sun_spectral_radiance(l)));
    let elevation = sun_direction.normalize_or_zero().y.clamp(-1.0, 1.0).asin();
    let uniform = |_: f64| [1.0; 3];
    let darkening = solar_limb_darkening(elevation, turbidity);
    let profile: &(dyn Fn(f64) -> [f64; 3] + Sync) = match &darkening {
        Some(p) => p,
        None => &uniform,
    };
    add_disk_with_profile(
        image,
        projection.projection(),
        sun_direction,
        mean_angular_radius_rad(),
        radiance,
        profile,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_day_of_sky_frames_between_sunrise_and_sunset() {
        let place = Place::new(55.7858, 12.5233).unwrap();
        let date = NaiveDate::from_ymd_opt(2026, 3, 20).unwrap();
        let (frames, warnings) = day_frames(&place, date, Algorithm::Spa, 4, 0.0).unwrap();
        assert!(warnings.is_empty());
        assert_eq!(frames.len(), 4);
        // Interval centres: the sun is up in every frame, highest in the middle two.
        assert!(frames.iter().all(|f| f.elevation_deg > 2.0));
        assert!(frames[1].elevation_deg > frames[0].elevation_deg);
        // Civil twilight: a longer day, the first frame's sun lower.
        let (twilight, _) = day_frames(&place, date, Algorithm::Spa, 4, -6.0).unwrap();
        assert!(twilight[0].elevation_deg < frames[0].elevation_deg);
        assert!(day_frames(&place, date, Algorithm::Spa, 4, -30.0).is_err());
        let polar = Place::new(78.22, 15.65).unwrap();
        let june = NaiveDate::from_ymd_opt(2026, 6, 21).unwrap();
        let (_, warnings) = day_frames(&polar, june, Algorithm::Spa, 2, 0.0).unwrap();
        assert!(warnings[0].contains("stays above"), "{warnings:?}");
    }

    /// `sky render` paints the Sun limb-darkened: on a 4096-wide latitude-longitude sky
    /// (0.088° pixels, the disk's radius 3 px) with the sun on a pixel centre at 30°, the
    /// centre pixel over the one two rows below (r ≈ 0.66, fully inside the disk) is the
    /// profile's ratio within 2 % and above 1.05 (the observed Sun: 0.8–0.9 of the centre
    /// at that radius in the visible, Neckel & Labs 1994). Before, the disk was uniform
    /// (ratio 1).
    #[test]
    fn the_painted_sun_is_limb_darkened() {
        use heliodon_sky::preetham1999::PreethamSky;
        use heliodon_sky::SkyParams;
        let projection = ProjectionKind::LatLong;
        let (w, h) = projection.default_size(4096);
        let (x0, y0) = (1000u32, h / 2 - 341);
        let sun = projection
            .projection()
            .uv_to_direction(
                (f64::from(x0) + 0.5) / f64::from(w),
                (f64::from(y0) + 0.5) / f64::from(h),
            )
            .unwrap();
        let elevation = sun.y.asin();
        assert!(
            (elevation.to_degrees() - 30.0).abs() < 0.1,
            "{}",
            elevation.to_degrees()
        );
        let model = PreethamSky::new(&SkyParams {
            sun_direction: sun,
            turbidity: 3.0,
            ground_albedo: 0.0,
        })
        .unwrap();
        let mut image = RgbImage::new(w, h);
        add_sun_in_haze(&mut image, projection, &model, sun, 3.0);
        let (centre, inner) = (image.get(x0, y0), image.get(x0, y0 + 2));
        let profile = solar_limb_darkening(elevation, 3.0).unwrap();
        let r = 2.0 * 180.0 / f64::from(h) / mean_angular_radius_rad().to_degrees();
        for c in 0..3 {
            let painted = f64::from(centre[c]) / f64::from(inner[c]);
            let expected = profile(0.0)[c] / profile(r)[c];
            assert!(painted > 1.05, "channel {c}: {painted}");
            assert!(
                (painted / expected - 1.0).abs() < 0.02,
                "channel {c}: {painted} vs {expected}"
            );
        }
    }
}
