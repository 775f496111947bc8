//! The sun: where it is in the sky, and how much light it sends.
//!
//! Two position algorithms sit behind one function, [`position`]:
//!
//! | [`Algorithm`] | source | accuracy | module |
//! | --- | --- | --- | --- |
//! | [`Algorithm::Spa`] | NREL Solar Position Algorithm, Reda & Andreas 2004 \[1\] | ±0.0003° for years −2000…6000 \[1\] | [`spa`] |
//! | [`Algorithm::Lecture`] | Preetham et al. 1999, Appendix A.6 \[2\] (the lecture) | median 0.23°, worst 0.88° against SPA (measured in [`lecture`]) | [`lecture`] |
//!
//! Both return a [`SunPosition`] in the world frame of `docs/conventions.md`: zenith angle
//! from +y, azimuth clockwise from North (North 0, East π/2, South π, West 3π/2), all in
//! radians. The *true* zenith is the geometric topocentric one; the *apparent* zenith has
//! atmospheric refraction applied with SPA's own rule ([`refraction_rad`]), for the
//! observer's pressure and temperature, whichever algorithm produced the true zenith.
//!
//! The other modules are [`solar_time`] (civil to solar time, Preetham App. A.6),
//! [`orientation`] (the lecture's "scene angle with South") and [`diffuse_emitter`] (the
//! lecture's exercise on the sun's radiance, solid angle and irradiance).
//!
//! ```
//! use heliodon_sky::sun::{position, Algorithm, Observer};
//! let denver = Observer::new(39.742476_f64.to_radians(), (-105.1786_f64).to_radians())?
//!     .with_elevation_m(1830.14)?
//!     .with_pressure_hpa(820.0)?
//!     .with_temperature_c(11.0)?;
//! let time = chrono::DateTime::parse_from_rfc3339("2003-10-17T12:30:30-07:00").unwrap();
//! let sun = position(Algorithm::Spa, &denver, time, 67.0)?;
//! assert!((sun.apparent_zenith.to_degrees() - 50.11162).abs() < 1e-4);
//! # Ok::<(), heliodon_sky::sun::SunError>(())
//! ```
//!
//! # References
//!
//! 1. I. Reda, A. Andreas, "Solar position algorithm for solar radiation applications",
//!    Solar Energy 76(5), 577–589, 2004. <https://doi.org/10.1016/j.solener.2003.12.003>
//!    (also NREL/TP-560-34302).
//! 2. A. J. Preetham, P. Shirley, B. Smits, "A practical analytic model for daylight",
//!    SIGGRAPH 1999, Appendix A.6. <https://doi.org/10.1145/311535.311545>
//! 3. F. Espenak, J. Meeus, "Five Millennium Canon of Solar Eclipses: −1999 to +3000",
//!    NASA/TP-2006-214141, 2006, section 2.6 (ΔT polynomials).

pub mod diffuse_emitter;
pub mod lecture;
pub mod orientation;
pub mod solar_time;
pub mod spa;
pub mod spa_batch;

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::fmt;
use std::str::FromStr;

use chrono::{DateTime, Datelike, FixedOffset, Timelike};
use glam::DVec3;

/// Where the sun is, seen by one observer at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunPosition {
    /// True (geometric) topocentric zenith angle, without refraction, rad.
    pub zenith: f64,
    /// Apparent zenith angle, with atmospheric refraction applied ([`refraction_rad`]), rad.
    pub apparent_zenith: f64,
    /// Azimuth, clockwise from North (North 0, East π/2), rad, in [0, 2π).
    pub azimuth: f64,
    /// Solar declination, rad. Geocentric for [`Algorithm::Spa`] (Reda & Andreas 2004
    /// eq. 25); the lecture's δ for [`Algorithm::Lecture`].
    pub declination: f64,
}

impl SunPosition {
    /// Unit vector towards the sun in the world frame (+y up, −z North, +x East), using the
    /// apparent zenith: `d = (sin θ sin φ, cos θ, −sin θ cos φ)` (`docs/conventions.md`).
    pub fn direction(&self) -> DVec3 {
        direction_from_angles(self.apparent_zenith, self.azimuth)
    }

    /// Unit vector towards the sun using the true (unrefracted) zenith.
    pub fn true_direction(&self) -> DVec3 {
        direction_from_angles(self.zenith, self.azimuth)
    }

    /// Apparent elevation above the horizon, `π/2 − apparent_zenith`, rad.
    pub fn elevation(&self) -> f64 {
        FRAC_PI_2 - self.apparent_zenith
    }

    /// True (unrefracted) elevation above the horizon, `π/2 − zenith`, rad.
    pub fn true_elevation(&self) -> f64 {
        FRAC_PI_2 - self.zenith
    }
}

/// World direction for a zenith angle θ and a clockwise-from-North azimuth φ (rad):
/// `(sin θ sin φ, cos θ, −sin θ cos φ)` (`docs/conventions.md`, "World frame").
pub(crate) fn direction_from_angles(zenith: f64, azimuth: f64) -> DVec3 {
    let (st, ct) = zenith.sin_cos();
    let (sp, cp) = azimuth.sin_cos();
    DVec3::new(st * sp, ct, -st * cp)
}

/// Wraps an azimuth (rad) into [0, 2π), guarding against `rem_euclid` rounding up to 2π.
pub(crate) fn wrap_azimuth(azimuth: f64) -> f64 {
    let a = azimuth.rem_euclid(TAU);
    if a >= TAU {
        0.0
    } else {
        a
    }
}

/// Standard sea-level pressure, hPa (the ISO standard atmosphere).
pub const STANDARD_PRESSURE_HPA: f64 = 1013.25;
/// Standard sea-level temperature, °C (the ISO standard atmosphere).
pub const STANDARD_TEMPERATURE_C: f64 = 15.0;
/// Highest pressure accepted, hPa (the limit `solar-positioning` also uses).
pub const MAX_PRESSURE_HPA: f64 = 2000.0;
/// Temperatures must lie above this, °C: SPA's refraction divides by `273 + T`.
pub const MIN_TEMPERATURE_C: f64 = -273.0;
/// Highest temperature accepted, °C (the limit `solar-positioning` also uses).
pub const MAX_TEMPERATURE_C: f64 = 100.0;

/// An observer on the Earth: position and the air that bends the sunlight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observer {
    /// Geodetic latitude, rad, north-positive, in [−π/2, π/2].
    pub latitude: f64,
    /// Longitude, rad, **east-positive**, in [−π, π].
    pub longitude: f64,
    /// Elevation above sea level, m (SPA's parallax, Reda & Andreas 2004 eq. 34–35).
    pub elevation_m: f64,
    /// Local air pressure, hPa, in (0, 2000] (refraction only).
    pub pressure_hpa: f64,
    /// Local air temperature, °C, in (−273, 100] (refraction only).
    pub temperature_c: f64,
}

impl Observer {
    /// An observer at sea level in the standard atmosphere (1013.25 hPa, 15 °C).
    ///
    /// # Errors
    /// [`SunError::Latitude`] unless `|latitude_rad| ≤ π/2`, [`SunError::Longitude`] unless
    /// `|longitude_rad| ≤ π` (both must be finite).
    pub fn new(latitude_rad: f64, longitude_rad: f64) -> Result<Self, SunError> {
        check_latitude(latitude_rad)?;
        check_longitude(longitude_rad)?;
        Ok(Self {
            latitude: latitude_rad,
            longitude: longitude_rad,
            elevation_m: 0.0,
            pressure_hpa: STANDARD_PRESSURE_HPA,
            temperature_c: STANDARD_TEMPERATURE_C,
        })
    }

    /// Sets the elevation above sea level, m.
    ///
    /// # Errors
    /// [`SunError::Elevation`] if `elevation_m` is not finite.
    pub fn with_elevation_m(mut self, elevation_m: f64) -> Result<Self, SunError> {
        check_elevation(elevation_m)?;
        self.elevation_m = elevation_m;
        Ok(self)
    }

    /// Sets the air pressure, hPa.
    ///
    /// # Errors
    /// [`SunError::Pressure`] unless `0 < pressure_hpa ≤ 2000`.
    pub fn with_pressure_hpa(mut self, pressure_hpa: f64) -> Result<Self, SunError> {
        check_pressure(pressure_hpa)?;
        self.pressure_hpa = pressure_hpa;
        Ok(self)
    }

    /// Sets the air temperature, °C.
    ///
    /// # Errors
    /// [`SunError::Temperature`] unless `−273 < temperature_c ≤ 100`.
    pub fn with_temperature_c(mut self, temperature_c: f64) -> Result<Self, SunError> {
        check_temperature(temperature_c)?;
        self.temperature_c = temperature_c;
        Ok(self)
    }

    /// Checks every field (the fields are public, so [`position`] checks again).
    ///
    /// # Errors
    /// The first field out of range, as in the constructor and setters.
    pub fn validate(&self) -> Result<(), SunError> {
        check_latitude(self.latitude)?;
        check_longitude(self.longitude)?;
        check_elevation(self.elevation_m)?;
        check_pressure(self.pressure_hpa)?;
        check_temperature(self.temperature_c)
    }
}

fn check_latitude(latitude_rad: f64) -> Result<(), SunError> {
    if latitude_rad.is_finite() && latitude_rad.abs() <= FRAC_PI_2 {
        Ok(())
    } else {
        Err(SunError::Latitude {
            degrees: latitude_rad.to_degrees(),
        })
    }
}

fn check_longitude(longitude_rad: f64) -> Result<(), SunError> {
    if longitude_rad.is_finite() && longitude_rad.abs() <= PI {
        Ok(())
    } else {
        Err(SunError::Longitude {
            degrees: longitude_rad.to_degrees(),
        })
    }
}

fn check_elevation(elevation_m: f64) -> Result<(), SunError> {
    if elevation_m.is_finite() {
        Ok(())
    } else {
        Err(SunError::Elevation {
            metres: elevation_m,
        })
    }
}

fn check_pressure(pressure_hpa: f64) -> Result<(), SunError> {
    if pressure_hpa.is_finite() && pressure_hpa > 0.0 && pressure_hpa <= MAX_PRESSURE_HPA {
        Ok(())
    } else {
        Err(SunError::Pressure { hpa: pressure_hpa })
    }
}

fn check_temperature(temperature_c: f64) -> Result<(), SunError> {
    if temperature_c.is_finite()
        && temperature_c > MIN_TEMPERATURE_C
        && temperature_c <= MAX_TEMPERATURE_C
    {
        Ok(())
    } else {
        Err(SunError::Temperature {
            celsius: temperature_c,
        })
    }
}

/// Formats an angle in degrees for a message: rounded to 10⁻⁶°, so `95°` reads `95`.
struct Deg(f64);

impl fmt::Display for Deg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_finite() {
            write!(f, "{}", (self.0 * 1e6).round() / 1e6)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// What can go wrong computing the sun's position or radiometry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SunError {
    /// Latitude outside [−90°, 90°] or not finite.
    #[error("latitude {}° is outside [−90°, 90°]", Deg(*.degrees))]
    Latitude {
        /// The rejected latitude, degrees.
        degrees: f64,
    },
    /// Longitude outside [−180°, 180°] or not finite.
    #[error("longitude {}° is outside [−180°, 180°]", Deg(*.degrees))]
    Longitude {
        /// The rejected longitude, degrees.
        degrees: f64,
    },
    /// Observer elevation not finite.
    #[error("observer elevation {metres} m is not a finite number")]
    Elevation {
        /// The rejected elevation, m.
        metres: f64,
    },
    /// A sun-elevation threshold (for twilight searches) outside [−90°, 90°] or not finite.
    #[error("sun elevation threshold {value_deg}° is outside [−90°, 90°]")]
    ElevationThreshold {
        /// The rejected threshold, degrees.
        value_deg: f64,
    },
    /// Pressure outside (0, 2000] hPa.
    #[error("pressure {hpa} hPa is outside (0, 2000] hPa")]
    Pressure {
        /// The rejected pressure, hPa.
        hpa: f64,
    },
    /// Temperature outside (−273, 100] °C.
    #[error("temperature {celsius} °C is outside (−273, 100] °C")]
    Temperature {
        /// The rejected temperature, °C.
        celsius: f64,
    },
    /// ΔT not finite.
    #[error("ΔT {seconds} s is not a finite number")]
    DeltaT {
        /// The rejected ΔT, s.
        seconds: f64,
    },
    /// Day of the year outside 1..=366.
    #[error("day of year {day} is outside 1..=366")]
    DayOfYear {
        /// The rejected ordinal day.
        day: u32,
    },
    /// Solar time outside [0, 24) h or not finite.
    #[error("solar time {hours} h is outside [0, 24) h")]
    SolarTime {
        /// The rejected solar time, h.
        hours: f64,
    },
    /// A date that the calendar cannot represent (e.g. a year out of chrono's range).
    #[error("year {year} cannot be represented")]
    Year {
        /// The rejected year.
        year: i32,
    },
    /// An algorithm name that [`Algorithm::from_str`] does not know.
    #[error("unknown sun position algorithm {name:?} (expected \"spa\" or \"lecture\")")]
    UnknownAlgorithm {
        /// The rejected name.
        name: String,
    },
    /// A diffuse-emitter parameter that is not a positive finite number, or a distance
    /// inside the sun.
    #[error("diffuse emitter: {what} {value} is invalid ({reason})")]
    Emitter {
        /// Which parameter.
        what: &'static str,
        /// Its value, in the parameter's unit.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// An error reported by the `solar-positioning` SPA implementation (e.g. a time
    /// outside its years −2000…6000).
    #[error("SPA: {message}")]
    Spa {
        /// The crate's message.
        message: String,
    },
}

impl From<solar_positioning::Error> for SunError {
    fn from(error: solar_positioning::Error) -> Self {
        Self::Spa {
            message: error.to_string(),
        }
    }
}

/// Which sun position algorithm [`position`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Algorithm {
    /// NREL SPA (Reda & Andreas 2004), via [`spa`]. The default.
    #[default]
    Spa,
    /// The lecture's formulas (Preetham et al. 1999, App. A.6), via [`lecture`].
    Lecture,
}

impl FromStr for Algorithm {
    type Err = SunError;

    /// Parses `"spa"` or `"lecture"` (ASCII case and surrounding blanks ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "spa" => Ok(Self::Spa),
            "lecture" => Ok(Self::Lecture),
            _ => Err(SunError::UnknownAlgorithm { name: s.to_owned() }),
        }
    }
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Spa => "spa",
            Self::Lecture => "lecture",
        })
    }
}

/// The sun's position for `observer` at civil `time`.
///
/// `delta_t_s` is ΔT = TT − UT1 in seconds (see [`default_delta_t_s`]); the lecture's
/// formulas ignore it but it must still be finite. UTC stands in for UT1 (|UT1 − UTC| <
/// 0.9 s, i.e. < 0.004° of Earth rotation).
///
/// # Errors
/// An observer field out of range ([`Observer::validate`]), a non-finite `delta_t_s`
/// ([`SunError::DeltaT`]), or a time SPA cannot handle ([`SunError::Spa`]).
pub fn position(
    algorithm: Algorithm,
    observer: &Observer,
    time: DateTime<FixedOffset>,
    delta_t_s: f64,
) -> Result<SunPosition, SunError> {
    observer.validate()?;
    if !delta_t_s.is_finite() {
        return Err(SunError::DeltaT { seconds: delta_t_s });
    }
    match algorithm {
        Algorithm::Spa => spa::position(observer, &time, delta_t_s),
        Algorithm::Lecture => lecture::position(observer, &time),
    }
}

/// An estimate of ΔT = TT − UT1 at `time`, s.
///
/// Model: the polynomials of Espenak & Meeus (2006, §2.6) \[3\] as implemented by
/// `solar-positioning` 0.7 (`delta_t::estimate`), whose branches from 2015 on are refitted
/// to IERS observations through mid-2026 and continue with a quadratic fitted to Agnew's
/// (2026) simulations. It is evaluated at the exact decimal year of `time` (UTC). Years the
/// crate does not cover (before −500, after 3000) use Espenak & Meeus' long-term parabola
/// `ΔT = −20 + 32 u²`, `u = (y − 1820)/100` (ibid.).
///
/// Error: about 1 s against the observed ΔT for 1955–2026; an extrapolation, uncertain by
/// seconds to minutes, in the future and before 1600. For the sun this hardly matters: ΔT
/// only shifts the time at which SPA evaluates the sun's ecliptic longitude (which moves
/// ≈ 1°/day), so 1 s of ΔT error moves the sun by ≈ 1.1 × 10⁻⁵°.
pub fn default_delta_t_s(time: DateTime<FixedOffset>) -> f64 {
    let utc = time.naive_utc();
    let year = utc.year();
    let days_in_year =
        if chrono::NaiveDate::from_ymd_opt(year, 12, 31).is_some_and(|d| d.ordinal() == 366) {
            366.0
        } else {
            365.0
        };
    let seconds_of_day =
        f64::from(utc.num_seconds_from_midnight()) + f64::from(utc.nanosecond()) * 1e-9;
    let decimal_year =
        f64::from(year) + (f64::from(utc.ordinal0()) + seconds_of_day / 86_400.0) / days_in_year;
    solar_positioning::delta_t::estimate(decimal_year).unwrap_or_else(|_| {
        let u = (decimal_year - 1820.0) / 100.0;
        -20.0 + 32.0 * u * u
    })
}

/// SPA's atmospheric refraction correction Δe for a true (topocentric, unrefracted)
/// elevation, rad; add it to the elevation (subtract it from the zenith angle).
///
/// Reda & Andreas 2004, eq. 42–43 (in degrees, `e₀` the true elevation):
/// `Δe = (P/1010) · (283/(273 + T)) · 1.02 / (60 · tan(e₀ + 10.3/(e₀ + 5.11)))`, with the
/// tangent's argument in degrees, P in hPa and T in °C — Bennett's (1982) formula scaled
/// for pressure and temperature. As in NREL's `spa.c` (and pvlib), it applies only while
/// `e₀ ≥ −(0.26667° + 0.5667°)`, the sun's radius plus the refraction at the horizon;
/// below that Δe = 0. (`solar-positioning` uses `>` instead of `≥`; the two differ only at
/// that one elevation.)
///
/// The caller must pass a valid pressure and temperature ([`Observer::validate`]).
pub fn refraction_rad(true_elevation_rad: f64, pressure_hpa: f64, temperature_c: f64) -> f64 {
    /// The sun's angular radius assumed by SPA, degrees (Reda & Andreas 2004, §3.14).
    const SUN_RADIUS_DEG: f64 = 0.26667;
    /// SPA's default atmospheric refraction at sunrise/sunset, degrees (ibid.).
    const HORIZON_REFRACTION_DEG: f64 = 0.5667;
    let e0 = true_elevation_rad.to_degrees();
    if e0 >= -(SUN_RADIUS_DEG + HORIZON_REFRACTION_DEG) {
        let delta_e_deg = (pressure_hpa / 1010.0) * (283.0 / (273.0 + temperature_c)) * 1.02
            / (60.0 * (e0 + 10.3 / (e0 + 5.11)).to_radians().tan());
        delta_e_deg.to_radians()
    } else {
        0.0
    }
}

/// The apparent zenith (rad) for a true zenith (rad), with [`refraction_rad`] for the
/// observer's air (Reda & Andreas 2004, eq. 43–44).
pub(crate) fn apparent_zenith(zenith: f64, pressure_hpa: f64, temperature_c: f64) -> f64 {
    zenith - refraction_rad(FRAC_PI_2 - zenith, pressure_hpa, temperature_c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direction_follows_the_conventions() {
        // docs/conventions.md: North −z, East +x, South +z, zenith +y.
        let at = |zenith: f64, azimuth: f64| SunPosition {
            zenith,
            apparent_zenith: zenith,
            azimuth,
            declination: 0.0,
        };
        let cases = [
            (0.0, 0.0, DVec3::Y),
            (FRAC_PI_2, 0.0, -DVec3::Z),
            (FRAC_PI_2, FRAC_PI_2, DVec3::X),
            (FRAC_PI_2, PI, DVec3::Z),
            (FRAC_PI_2, 1.5 * PI, -DVec3::X),
        ];
        for (zenith, azimuth, expected) in cases {
            let d = at(zenith, azimuth).direction();
            assert!((d - expected).length() < 1e-12, "{zenith} {azimuth}: {d}");
        }
        let s = at(0.7, 2.0);
        assert!((s.direction().length() - 1.0).abs() < 1e-12);
        assert!((s.elevation() - (FRAC_PI_2 - 0.7)).abs() < 1e-15);
    }

    #[test]
    fn observer_validation() {
        let o = Observer::new(0.5, -2.0).unwrap();
        assert_eq!(o.elevation_m, 0.0);
        assert_eq!(o.pressure_hpa, 1013.25);
        assert_eq!(o.temperature_c, 15.0);
        assert!(Observer::new(FRAC_PI_2, PI).is_ok());
        assert!(Observer::new(-FRAC_PI_2, -PI).is_ok());
        let e = Observer::new(95f64.to_radians(), 0.0).unwrap_err();
        assert_eq!(e.to_string(), "latitude 95° is outside [−90°, 90°]");
        let e = Observer::new(0.0, (-181f64).to_radians()).unwrap_err();
        assert_eq!(e.to_string(), "longitude -181° is outside [−180°, 180°]");
        assert!(Observer::new(f64::NAN, 0.0).is_err());
        assert!(Observer::new(0.0, f64::INFINITY).is_err());
        assert!(o.with_elevation_m(f64::NAN).is_err());
        assert!(o.with_pressure_hpa(0.0).is_err());
        assert!(o.with_pressure_hpa(-5.0).is_err());
        assert!(o.with_pressure_hpa(2500.0).is_err());
        assert!(o.with_temperature_c(-273.0).is_err());
        assert!(o.with_temperature_c(f64::NAN).is_err());
        assert!(o.with_temperature_c(-272.0).is_ok());
        let mut bad = o;
        bad.pressure_hpa = f64::NAN;
        let time = DateTime::parse_from_rfc3339("2020-01-01T12:00:00Z").unwrap();
        assert!(matches!(
            position(Algorithm::Spa, &bad, time, 69.0),
            Err(SunError::Pressure { .. })
        ));
        assert!(matches!(
            position(Algorithm::Lecture, &o, time, f64::NAN),
            Err(SunError::DeltaT { .. })
        ));
    }

    #[test]
    fn algorithm_names() {
        assert_eq!("spa".parse::<Algorithm>().unwrap(), Algorithm::Spa);
        assert_eq!(
            " Lecture ".parse::<Algorithm>().unwrap(),
            Algorithm::Lecture
        );
        assert!("grena".parse::<Algorithm>().is_err());
        for a in [Algorithm::Spa, Algorithm::Lecture] {
            assert_eq!(a.to_string().parse::<Algorithm>().unwrap(), a);
        }
    }

    #[test]
    fn refraction_matches_spa_rule() {
        // Bennett/SPA at the horizon (e₀ = 0) for 1010 hPa, 10 °C: 1.02/(60 tan(10.3/5.11 °))
        // = 0.48303° (hand evaluation: 10.3/5.11 = 2.015656°, tan = 0.0351943).
        let r = refraction_rad(0.0, 1010.0, 10.0).to_degrees();
        assert!((r - 0.48303).abs() < 1e-5, "{r}");
        // Scaling with P/1010 and 283/(273+T).
        let r2 = refraction_rad(0.0, 505.0, 20.0).to_degrees();
        assert!((r2 - r * 0.5 * 283.0 / 293.0).abs() < 1e-9);
        // Cut-off at −0.83337°: applied just above it, not below.
        assert!(refraction_rad((-0.8333f64).to_radians(), 1010.0, 10.0) > 0.0);
        assert_eq!(refraction_rad((-0.834f64).to_radians(), 1010.0, 10.0), 0.0);
        // Small at the zenith: 1.02/(60 tan(90.1092°)) < 0.
        assert!(refraction_rad(FRAC_PI_2, 1010.0, 10.0).abs() < 1e-4);
    }

    #[test]
    fn refraction_matches_solar_positioning_crate() {
        // The crate applies the same SPA rule when given a RefractionCorrection.
        let time = DateTime::parse_from_rfc3339("2024-03-20T18:40:00+01:00").unwrap();
        let location = solar_positioning::Location {
            latitude: 48.2,
            longitude: 16.37,
        };
        for (p, t) in [(1013.25, 15.0), (820.0, -10.0), (1050.0, 35.0)] {
            let calc = solar_positioning::SolarPositions::new();
            let with = calc
                .at(
                    &time,
                    location,
                    0.0,
                    69.0,
                    Some(solar_positioning::RefractionCorrection::new(p, t).unwrap()),
                )
                .unwrap();
            let without = calc.at(&time, location, 0.0, 69.0, None).unwrap();
            let ours = apparent_zenith(without.zenith_angle().to_radians(), p, t);
            assert!(
                (ours.to_degrees() - with.zenith_angle()).abs() < 1e-10,
                "{} vs {}",
                ours.to_degrees(),
                with.zenith_angle()
            );
        }
    }

    #[test]
    fn delta_t_estimates() {
        // Observed ΔT (IERS / USNO): 2000.0: 63.83 s; 2020.0: 69.36 s; 1960.0: 33.15 s.
        let dt = |s: &str| default_delta_t_s(DateTime::parse_from_rfc3339(s).unwrap());
        assert!((dt("2000-01-01T00:00:00Z") - 63.83).abs() < 1.0);
        assert!((dt("2020-01-01T00:00:00Z") - 69.36).abs() < 1.0);
        assert!((dt("1960-01-01T00:00:00Z") - 33.15).abs() < 1.0);
        // Outside the crate's range: Espenak & Meeus parabola, u = (4000 − 1820)/100.
        let far = dt("4000-01-01T00:00:00Z");
        let u = (4000.0 - 1820.0) / 100.0;
        assert!((far - (-20.0 + 32.0 * u * u)).abs() < 0.5, "{far}");
    }
}
