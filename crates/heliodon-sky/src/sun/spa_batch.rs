//! NREL SPA for many timestamps at once.
//!
//! Most of SPA's cost is the observer-independent part (Reda & Andreas 2004, steps 3.1–3.8:
//! the VSOP87 series for L, B, R, nutation, obliquity, aberration, sidereal time, the sun's
//! right ascension α and declination δ). It is a smooth function of time, so for a dense set
//! of timestamps (a year of minutes, a day of seconds) this module evaluates it exactly on an
//! hourly grid of nodes — only the nodes next to a requested time — and interpolates the
//! four node values around each time with a cubic Lagrange polynomial. The observer part
//! (steps 3.9–3.14: hour angle, parallax, zenith, azimuth) is then evaluated exactly per
//! timestamp and place.
//!
//! Interpolated quantities, per node: the Greenwich hour angle of the sun `ν − α` minus the
//! Earth's mean rotation, δ, the Earth–sun distance R and the equation of time E. Their
//! fastest terms are nutation's short-period ones (periods of days, amplitudes below 0.25″ ≈
//! 7 × 10⁻⁵°); a cubic through 1-hour nodes errs by about `A (ω h)⁴ / 24`, below 10⁻¹⁰° for
//! them, and the tests check the grid against exact evaluation to 10⁻⁸°. When the timestamps
//! are sparse (more nodes needed than a quarter of the timestamps) or ΔT differs per
//! timestamp, every time is evaluated exactly instead.
//!
//! The steps 3.1–3.8 come from `solar-positioning` (its `PreparedPositions`, which exposes
//! α, δ and R); the Greenwich hour angle, which the crate keeps private, is recovered from
//! its topocentric answer for an observer on the equator at the Greenwich meridian's
//! quarter-day point (see [`geocentric`]).
//!
//! # References
//! 1. I. Reda, A. Andreas, "Solar position algorithm for solar radiation applications",
//!    Solar Energy 76(5), 577–589, 2004. <https://doi.org/10.1016/j.solener.2003.12.003>

use solar_positioning::time::JulianDate;
use solar_positioning::{Location, SolarPositions};

use super::{apparent_zenith, wrap_azimuth, Observer, SunError, SunPosition};

/// The Julian date of the Unix epoch, 1970-01-01T00:00:00 UTC.
const UNIX_EPOCH_JD: f64 = 2_440_587.5;
/// Nanoseconds per day.
const NS_PER_DAY: i64 = 86_400_000_000_000;
/// The grid's spacing, days (one hour; see the module documentation for the error bound).
const NODE_STEP_DAYS: f64 = 1.0 / 24.0;
/// The Earth flattening factor of SPA's parallax, b/a (Reda & Andreas 2004, eq. 34).
const FLATTENING: f64 = 0.99664719;
/// The Earth's equatorial radius of SPA's parallax, m (ibid., eq. 35–36).
const EARTH_RADIUS_M: f64 = 6_378_140.0;

/// A continuous UT Julian date from nanoseconds since the Unix epoch (UTC standing in for
/// UT1), split so the day count is exact before it is added.
#[must_use]
pub fn julian_date_from_unix_ns(ns: i64) -> f64 {
    let days = ns.div_euclid(NS_PER_DAY);
    let rest = ns.rem_euclid(NS_PER_DAY);
    UNIX_EPOCH_JD + days as f64 + rest as f64 / NS_PER_DAY as f64
}

/// SPA's observer-independent quantities at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeocentricSun {
    /// Greenwich hour angle of the sun, `H₀ = ν − α`, degrees in [0, 360) (Reda & Andreas
    /// 2004, eq. 11 with longitude 0).
    pub greenwich_hour_angle_deg: f64,
    /// Geocentric declination δ, degrees (eq. 25).
    pub declination_deg: f64,
    /// Earth–sun distance R, astronomical units (eq. 9).
    pub radius_au: f64,
    /// The equation of time E, minutes, in [−20, 20] (Reda & Andreas 2004, Appendix A.1,
    /// eq. A.1: `E = 4 (M − 0.0057183° − α + Δψ cos ε)`; the meaning and range of pvlib's
    /// `equation_of_time`).
    pub equation_of_time_min: f64,
}

/// The Earth's mean rotation since J2000.0 plus the epoch's mean sidereal time, degrees mod
/// 360 (the linear and constant terms of Reda & Andreas 2004 eq. 12), with the whole turns
/// taken out before multiplying so it keeps its precision decades from J2000.
fn mean_rotation_deg(jd: f64) -> f64 {
    let d = jd - 2_451_545.0;
    (360.0 * d.fract() + 0.985_647_366_29 * d + 280.460_618_37).rem_euclid(360.0)
}

/// The mean sidereal time at Greenwich ν₀, degrees mod 360 (Reda & Andreas 2004, eq. 12).
fn mean_sidereal_time_deg(jd: f64) -> f64 {
    let jc = (jd - 2_451_545.0) / 36_525.0;
    (mean_rotation_deg(jd) + 0.000_387_933 * jc * jc - jc * jc * jc / 38_710_000.0)
        .rem_euclid(360.0)
}

/// The sun's mean longitude M, degrees (Reda & Andreas 2004, eq. A.2), for the Julian
/// ephemeris millennium `jme`.
fn sun_mean_longitude_deg(jme: f64) -> f64 {
    280.466_456_7
        + jme
            * (360_007.698_277_9
                + jme
                    * (0.030_320_28
                        + jme * (1.0 / 49_931.0 + jme * (-1.0 / 15_300.0 - jme / 2_000_000.0))))
}

/// The topocentric parallax in right ascension Δα, rad (Reda & Andreas 2004, eq. 37), for
/// a geocentric hour angle `h` and declination `delta` (rad), the parallax sine `sin_xi`
/// and the observer's `x` (eq. 35).
fn parallax_right_ascension(h: f64, delta: f64, sin_xi: f64, x: f64) -> f64 {
    (-x * sin_xi * h.sin()).atan2(delta.cos() - x * sin_xi * h.cos())
}

/// The observer-independent SPA quantities at UT Julian date `jd` with ΔT `delta_t_s`.
///
/// α, δ and R come from `solar-positioning`. The Greenwich hour angle H₀ = ν − α is not
/// exposed by it, so it is recovered from the crate's topocentric zenith θ and azimuth Φ
/// (no refraction) for an observer at sea level on the equator (where eq. 34–36 give x = 1,
/// y = 0): there the sun's topocentric hour angle is `H′ = atan2(−sin θ sin Φ, cos θ)`,
/// and H = H′ + Δα(H) (eq. 37, 40) is solved by fixed-point iteration (|∂Δα/∂H| ≤ sin ξ ≈
/// 4 × 10⁻⁵, so three steps reach rounding). The observer sits at the longitude that puts
/// the sun near H = 90°, where θ ≈ 90° ± 23° and the inversion is well conditioned.
///
/// # Errors
/// [`SunError::Spa`] for a time outside SPA's years, [`SunError::DeltaT`] for a
/// non-finite ΔT.
pub fn geocentric(jd: f64, delta_t_s: f64) -> Result<GeocentricSun, SunError> {
    if !delta_t_s.is_finite() {
        return Err(SunError::DeltaT { seconds: delta_t_s });
    }
    let julian = JulianDate::new(jd, delta_t_s)?;
    let prepared = SolarPositions::new().for_time_from_julian(julian)?;
    let delta = prepared.declination().to_radians();
    let radius_au = prepared
        .earth_radius_vector()
        .ok_or_else(|| SunError::Spa {
            message: "SPA gave no Earth–sun distance".into(),
        })?;
    let sin_xi = (8.794 / (3600.0 * radius_au)).to_radians().sin();
    let hour_angle_at = |longitude_deg: f64| -> Result<f64, SunError> {
        let location = Location {
            latitude: 0.0,
            longitude: longitude_deg,
        };
        let topocentric = prepared.at(location, 0.0, None)?;
        let (zenith, azimuth) = (
            topocentric.zenith_angle().to_radians(),
            topocentric.azimuth().to_radians(),
        );
        let h_prime = (-zenith.sin() * azimuth.sin()).atan2(zenith.cos());
        let mut h = h_prime;
        for _ in 0..3 {
            h = h_prime + parallax_right_ascension(h, delta, sin_xi, 1.0);
        }
        // Greenwich hour angle = local hour angle − east longitude (eq. 11).
        Ok((h.to_degrees() - longitude_deg).rem_euclid(360.0))
    };
    let rough = hour_angle_at(0.0)?;
    let quarter = (90.0 - rough + 180.0).rem_euclid(360.0) - 180.0;
    let greenwich_hour_angle_deg = hour_angle_at(quarter)?;
    // E = 4 (M − 0.0057183 − α + Δψ cos ε) with ν = ν₀ + Δψ cos ε (eq. 15), so
    // −α + Δψ cos ε = H₀ − ν₀.
    let jme = julian.julian_ephemeris_millennium();
    let e_deg = sun_mean_longitude_deg(jme) - 0.005_718_3 + greenwich_hour_angle_deg
        - mean_sidereal_time_deg(jd);
    let mut e_min = 4.0 * e_deg.rem_euclid(360.0);
    if e_min > 20.0 {
        e_min -= 1440.0;
    }
    Ok(GeocentricSun {
        greenwich_hour_angle_deg,
        declination_deg: delta.to_degrees(),
        radius_au,
        equation_of_time_min: e_min,
    })
}

/// The observer's terms of SPA's parallax that do not depend on time (Reda & Andreas 2004,
/// eq. 34–36), kept for the next timestamp at the same place.
#[derive(Debug, Clone, Copy)]
struct Site {
    observer: Observer,
    sin_phi: f64,
    cos_phi: f64,
    x: f64,
    y: f64,
}

impl Site {
    fn new(observer: Observer) -> Self {
        let phi = observer.latitude;
        let u = (FLATTENING * phi.tan()).atan();
        let height = observer.elevation_m / EARTH_RADIUS_M;
        let (sin_phi, cos_phi) = phi.sin_cos();
        Self {
            observer,
            sin_phi,
            cos_phi,
            x: u.cos() + height * cos_phi,
            y: FLATTENING * u.sin() + height * sin_phi,
        }
    }

    /// Eq. 11 (local hour angle), 37–40 (parallax), 41–46 (zenith and azimuth, here by
    /// `atan2` of the local horizontal vector, which keeps its precision near the zenith),
    /// 42–43 (refraction, [`super::refraction_rad`]).
    fn position(&self, sun: &GeocentricSun) -> SunPosition {
        let o = &self.observer;
        let h = (sun.greenwich_hour_angle_deg + o.longitude.to_degrees()).to_radians();
        let delta = sun.declination_deg.to_radians();
        let sin_xi = (8.794 / (3600.0 * sun.radius_au)).to_radians().sin();
        let (sin_delta, cos_delta) = delta.sin_cos();
        let (sin_h, cos_h) = h.sin_cos();
        let below = cos_delta - self.x * sin_xi * cos_h;
        let delta_alpha = (-self.x * sin_xi * sin_h).atan2(below);
        let delta_prime = ((sin_delta - self.y * sin_xi) * delta_alpha.cos()).atan2(below);
        let h_prime = h - delta_alpha;
        let (sin_d, cos_d) = delta_prime.sin_cos();
        let (sin_hp, cos_hp) = h_prime.sin_cos();
        let up = self.sin_phi * sin_d + self.cos_phi * cos_d * cos_hp;
        let east = -cos_d * sin_hp;
        let north = self.cos_phi * sin_d - self.sin_phi * cos_d * cos_hp;
        let zenith = east.hypot(north).atan2(up);
        SunPosition {
            zenith,
            apparent_zenith: apparent_zenith(zenith, o.pressure_hpa, o.temperature_c),
            azimuth: wrap_azimuth(east.atan2(north)),
            declination: delta,
        }
    }
}

/// The topocentric position for `observer` (already validated) from the geocentric
/// quantities: Reda & Andreas 2004 eq. 11 (local hour angle), 33–40 (parallax), 41–46
/// (zenith and azimuth), 42–43 (refraction).
#[must_use]
pub fn topocentric(sun: &GeocentricSun, observer: &Observer) -> SunPosition {
    Site::new(*observer).position(sun)
}

/// The sun's transit (upper culmination) at east longitude `longitude_deg` nearest to UT
/// Julian date `jd_guess`: the instant when the geocentric local hour angle `H = H₀ + λ`
/// (Reda & Andreas 2004 eq. 11) is 0, by Newton steps on H at the sun's mean rate of
/// 360.9856° − 0.9856° ≈ 360° per day (four steps reach milliseconds). SPA's own transit
/// (ibid., Appendix A.2, eq. A.3) is the same instant, from interpolated daily α.
///
/// # Errors
/// As [`geocentric`].
pub fn transit(jd_guess: f64, longitude_deg: f64, delta_t_s: f64) -> Result<f64, SunError> {
    let mut jd = jd_guess;
    for _ in 0..4 {
        let sun = geocentric(jd, delta_t_s)?;
        let h = (sun.greenwich_hour_angle_deg + longitude_deg + 180.0).rem_euclid(360.0) - 180.0;
        jd -= h / 360.0;
    }
    Ok(jd)
}

/// ΔT for a batch of timestamps.
#[derive(Debug, Clone, Copy)]
pub enum DeltaT<'a> {
    /// One ΔT for every timestamp, s.
    Constant(f64),
    /// [`super::default_delta_t_s`] at each timestamp.
    Estimated,
    /// A ΔT per timestamp, s (always evaluated exactly, never on the grid).
    PerTime(&'a [f64]),
}

/// One position of a batch: the [`SunPosition`] and SPA's equation of time, minutes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchPosition {
    /// Zeniths, azimuth and declination, rad.
    pub position: SunPosition,
    /// E, minutes ([`GeocentricSun::equation_of_time_min`]).
    pub equation_of_time_min: f64,
}

/// ΔT at a UT Julian date by the default estimate.
fn estimated_delta_t(jd: f64) -> f64 {
    let ns = ((jd - UNIX_EPOCH_JD) * NS_PER_DAY as f64).round();
    // Outside chrono's ±262 000 years the estimate's parabola is moot: SPA refuses anyway.
    let seconds = (ns / 1e9).floor();
    let time = chrono::DateTime::from_timestamp(seconds as i64, 0)
        .unwrap_or_default()
        .fixed_offset();
    super::default_delta_t_s(time)
}

fn delta_t_at(delta_t: DeltaT<'_>, i: usize, jd: f64) -> f64 {
    match delta_t {
        DeltaT::Constant(s) => s,
        DeltaT::Estimated => estimated_delta_t(jd),
        DeltaT::PerTime(s) => s[i],
    }
}

/// Cubic Lagrange interpolation through values at nodes −1, 0, 1, 2 at fraction `t` ∈ [0, 1).
fn cubic(v: [f64; 4], t: f64) -> f64 {
    let (a, b, c, d) = ((t + 1.0), t, (t - 1.0), (t - 2.0));
    -v[0] * b * c * d / 6.0 + v[1] * a * c * d / 2.0 - v[2] * a * b * d / 2.0
        + v[3] * a * b * c / 6.0
}

/// The hourly grid of [`GeocentricSun`] values next to a set of timestamps.
struct Grid {
    /// Sorted node indices (node k sits at `k × NODE_STEP_DAYS` days after JD 0).
    index: Vec<i64>,
    /// The node values, in the order of `index`; their `greenwich_hour_angle_deg` holds H₀
    /// minus [`mean_rotation_deg`] at the node.
    nodes: Vec<GeocentricSun>,
}

impl Grid {
    /// The node indices a set of Julian dates needs (the two on each side), sorted, or
    /// `None` when there are more than `limit`.
    fn needed(jds: &[f64], limit: usize) -> Option<Vec<i64>> {
        let mut cells: Vec<i64> = jds
            .iter()
            .map(|jd| (jd / NODE_STEP_DAYS).floor() as i64)
            .collect();
        cells.sort_unstable();
        cells.dedup();
        if cells.len() > limit {
            return None;
        }
        let mut index: Vec<i64> = cells.iter().flat_map(|c| c - 1..=c + 2).collect();
        index.sort_unstable();
        index.dedup();
        (index.len() <= limit).then_some(index)
    }

    /// The node values at `index`, ΔT by `delta_t` (constant or estimated).
    fn build(index: Vec<i64>, delta_t: DeltaT<'_>) -> Result<Self, SunError> {
        let nodes = index
            .iter()
            .map(|&k| {
                let jd = k as f64 * NODE_STEP_DAYS;
                let mut sun = geocentric(jd, delta_t_at(delta_t, 0, jd))?;
                sun.greenwich_hour_angle_deg -= mean_rotation_deg(jd);
                Ok(sun)
            })
            .collect::<Result<Vec<_>, SunError>>()?;
        Ok(Self { index, nodes })
    }

    /// The interpolated quantities at `jd` (whose nodes are in the grid).
    fn at(&self, jd: f64) -> GeocentricSun {
        let cell = (jd / NODE_STEP_DAYS).floor() as i64;
        let t = jd / NODE_STEP_DAYS - cell as f64;
        let first = self.index.partition_point(|&k| k < cell - 1);
        let n: [&GeocentricSun; 4] = std::array::from_fn(|j| &self.nodes[first + j]);
        // The nodes hold H₀ minus the mean rotation (slow); unwrap it around node 0.
        let r0 = n[1].greenwich_hour_angle_deg;
        let residual =
            n.map(|s| r0 + ((s.greenwich_hour_angle_deg - r0 + 180.0).rem_euclid(360.0) - 180.0));
        GeocentricSun {
            greenwich_hour_angle_deg: (cubic(residual, t) + mean_rotation_deg(jd))
                .rem_euclid(360.0),
            declination_deg: cubic(n.map(|s| s.declination_deg), t),
            radius_au: cubic(n.map(|s| s.radius_au), t),
            equation_of_time_min: cubic(n.map(|s| s.equation_of_time_min), t),
        }
    }
}

/// SPA positions for timestamps `jds` (UT Julian dates, [`julian_date_from_unix_ns`]) with
/// one observer per timestamp (`observer(i)`, validated here). Sequential: a caller with
/// threads splits the times into contiguous chunks (each builds the grid its times need).
///
/// Uses the hourly grid (module documentation) when the timestamps are dense enough and
/// ΔT is [`DeltaT::Constant`] or [`DeltaT::Estimated`]; exact evaluation otherwise.
///
/// # Errors
/// The first failing timestamp's index and error: an observer out of range, a non-finite
/// ΔT or a time outside SPA's years.
pub fn positions<F>(
    jds: &[f64],
    delta_t: DeltaT<'_>,
    observer: F,
) -> Result<Vec<BatchPosition>, (usize, SunError)>
where
    F: Fn(usize) -> Result<Observer, SunError>,
{
    if let DeltaT::PerTime(s) = delta_t {
        assert_eq!(s.len(), jds.len(), "one ΔT per timestamp");
    }
    if let DeltaT::Constant(s) = delta_t {
        if !s.is_finite() {
            return Err((0, SunError::DeltaT { seconds: s }));
        }
    }
    let grid = match delta_t {
        DeltaT::PerTime(_) => None,
        _ if jds.iter().any(|jd| !jd.is_finite()) => None,
        _ => Grid::needed(jds, jds.len() / 4).and_then(|index| Grid::build(index, delta_t).ok()),
    };
    let mut site: Option<Site> = None;
    jds.iter()
        .enumerate()
        .map(|(i, &jd)| {
            let observer = observer(i).map_err(|e| (i, e))?;
            let here = match site {
                Some(s) if s.observer == observer => s,
                _ => {
                    observer.validate().map_err(|e| (i, e))?;
                    *site.insert(Site::new(observer))
                }
            };
            let sun = match &grid {
                Some(grid) => grid.at(jd),
                None => geocentric(jd, delta_t_at(delta_t, i, jd)).map_err(|e| (i, e))?,
            };
            Ok(BatchPosition {
                position: here.position(&sun),
                equation_of_time_min: sun.equation_of_time_min,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use chrono::DateTime;

    fn observer(lat: f64, lon: f64, elev: f64) -> Observer {
        Observer::new(lat.to_radians(), lon.to_radians())
            .unwrap()
            .with_elevation_m(elev)
            .unwrap()
    }

    fn jd_of(rfc3339: &str) -> f64 {
        let t = DateTime::parse_from_rfc3339(rfc3339).unwrap();
        julian_date_from_unix_ns(t.timestamp_nanos_opt().unwrap())
    }

    #[test]
    fn julian_date_of_j2000() {
        // J2000.0 = 2000-01-01T12:00:00 TT; its UT date JD 2451545.0 by definition.
        assert_eq!(jd_of("2000-01-01T12:00:00Z"), 2_451_545.0);
        assert_eq!(julian_date_from_unix_ns(0), UNIX_EPOCH_JD);
        assert_eq!(
            julian_date_from_unix_ns(-NS_PER_DAY / 2),
            UNIX_EPOCH_JD - 0.5
        );
    }

    #[test]
    fn nrel_test_case_through_the_geocentric_split() {
        // Reda & Andreas 2004, Table A5.1: 2003-10-17 12:30:30 UTC−7, 39.742476° N,
        // 105.1786° W, 1830.14 m, 820 hPa, 11 °C, ΔT = 67 s: topocentric zenith (refracted)
        // 50.11162°, azimuth 194.34024°, geocentric δ −9.31434°.
        let jd = jd_of("2003-10-17T12:30:30-07:00");
        let sun = geocentric(jd, 67.0).unwrap();
        let o = observer(39.742476, -105.1786, 1830.14)
            .with_pressure_hpa(820.0)
            .unwrap()
            .with_temperature_c(11.0)
            .unwrap();
        let p = topocentric(&sun, &o);
        assert!((p.apparent_zenith.to_degrees() - 50.11162).abs() < 1e-5);
        assert!((p.azimuth.to_degrees() - 194.34024).abs() < 1e-5);
        assert!((sun.declination_deg - -9.31434).abs() < 1e-5);
        // pvlib 0.16.1 spa_python(...)["equation_of_time"] for this case: 14.641503 min.
        assert!(
            (sun.equation_of_time_min - 14.641503).abs() < 1e-5,
            "{}",
            sun.equation_of_time_min
        );
    }

    #[test]
    fn equals_the_crate_path_to_rounding() {
        // The split (geocentric, then topocentric here) against super::spa::position (the
        // crate's own steps 3.9–3.14, its Julian date from the calendar) on a spread of
        // places and times. One ulp of a Julian date near 2.4 × 10⁶ is 4.7 × 10⁻¹⁰ day, i.e.
        // 1.7 × 10⁻⁷° of Earth rotation: the two Julian dates may differ by that much.
        let mut worst: f64 = 0.0;
        for (k, year) in (1900..2100).step_by(7).enumerate() {
            let lat = -89.0 + (k as f64 * 37.3) % 178.0;
            let lon = -180.0 + (k as f64 * 71.9) % 360.0;
            let time = format!(
                "{year}-{:02}-{:02}T{:02}:17:42Z",
                1 + k % 12,
                1 + k % 28,
                k % 24
            );
            let t = DateTime::parse_from_rfc3339(&time).unwrap();
            let o = observer(lat, lon, (k * 300 % 4000) as f64);
            let reference = super::super::spa::position(&o, &t, 64.0).unwrap();
            let ours = topocentric(&geocentric(jd_of(&time), 64.0).unwrap(), &o);
            let d_az =
                ((ours.azimuth - reference.azimuth).to_degrees() + 540.0).rem_euclid(360.0) - 180.0;
            worst = worst
                .max((ours.zenith - reference.zenith).to_degrees().abs())
                .max(d_az.abs() * reference.zenith.sin())
                .max(
                    (ours.declination - reference.declination)
                        .to_degrees()
                        .abs(),
                );
        }
        assert!(worst < 5e-7, "{worst}");
    }

    #[test]
    fn the_grid_equals_exact_evaluation() {
        // A day of 7-second steps (dense: the grid) against the same times one by one.
        let start = jd_of("2026-06-21T00:00:00Z");
        let jds: Vec<f64> = (0..12_000)
            .map(|i| start + i as f64 * 7.0 / 86_400.0)
            .collect();
        let place = |i: usize| Ok(observer(55.7858 - (i % 7) as f64 * 20.0, 12.5233, 50.0));
        let grid = positions(&jds, DeltaT::Estimated, place).unwrap();
        assert!(
            Grid::needed(&jds, jds.len() / 4).is_some(),
            "the grid is used"
        );
        let mut worst: f64 = 0.0;
        for (i, (&jd, g)) in jds.iter().zip(&grid).enumerate().step_by(97) {
            let exact = geocentric(jd, estimated_delta_t(jd)).unwrap();
            let e = topocentric(&exact, &place(i).unwrap());
            worst = worst
                .max((g.position.zenith - e.zenith).to_degrees().abs())
                .max(
                    (g.position.apparent_zenith - e.apparent_zenith)
                        .to_degrees()
                        .abs(),
                )
                .max(((g.position.azimuth - e.azimuth).to_degrees() * e.zenith.sin()).abs() % 360.0)
                .max((g.equation_of_time_min - exact.equation_of_time_min).abs() / 4.0);
        }
        assert!(worst < 1e-8, "{worst}");
    }

    #[test]
    fn transit_matches_spa_appendix_a2() {
        // pvlib 0.16.1 sun_rise_set_transit_spa (SPA Appendix A.2): NREL's Golden case
        // 2003-10-17 (ΔT 67 s) transit 11:46:04.962 UTC−7; Lyngby 2026-06-21 (ΔT 69 s)
        // 13:11:43.008 UTC+2.
        for (guess, lon, dt, expected) in [
            (
                "2003-10-17T12:00:00-07:00",
                -105.1786,
                67.0,
                "2003-10-17T11:46:04.962-07:00",
            ),
            (
                "2026-06-21T12:00:00+02:00",
                12.5233,
                69.0,
                "2026-06-21T13:11:43.008+02:00",
            ),
        ] {
            let jd = transit(jd_of(guess), lon, dt).unwrap();
            let seconds = (jd - jd_of(expected)) * 86_400.0;
            assert!(seconds.abs() < 0.5, "{guess}: {seconds} s");
        }
    }

    #[test]
    fn sparse_times_and_per_time_delta_t_are_exact() {
        let jds = [jd_of("1960-03-01T10:00:00Z"), jd_of("2040-09-09T22:00:00Z")];
        assert!(Grid::needed(&jds, jds.len() / 4).is_none());
        let dt = [30.0, 90.0];
        let got = positions(&jds, DeltaT::PerTime(&dt), |_| {
            Ok(observer(10.0, 20.0, 0.0))
        })
        .unwrap();
        for (i, g) in got.iter().enumerate() {
            let e = topocentric(
                &geocentric(jds[i], dt[i]).unwrap(),
                &observer(10.0, 20.0, 0.0),
            );
            assert_eq!(g.position, e);
        }
    }

    #[test]
    fn errors_name_the_timestamp() {
        let jds = [jd_of("2026-01-01T00:00:00Z"); 3];
        let err = positions(&jds, DeltaT::Constant(69.0), |i| {
            Observer::new(if i == 2 { 2.0 } else { 0.0 }, 0.0)
        })
        .unwrap_err();
        assert_eq!(err.0, 2);
        assert!(err.1.to_string().contains("latitude"), "{}", err.1);
        let far = [2_451_545.0 + 1e7];
        assert!(matches!(
            positions(&far, DeltaT::Constant(69.0), |_| Observer::new(0.0, 0.0)),
            Err((0, SunError::Spa { .. }))
        ));
    }
}
