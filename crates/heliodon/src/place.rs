//! A place on Earth and its clock.

use chrono::{DateTime, Datelike, FixedOffset, NaiveDate, NaiveTime, TimeZone};
use heliodon_sky::sun::{default_delta_t_s, position, Algorithm, Observer, SunPosition};
use heliodon_sky::sun_events::{sun_events, SunEvents};

use crate::error::{input, Result};
use crate::spec::{ELEVATION, LATITUDE, LONGITUDE};

/// Where the observer stands, and the UTC offset its clock keeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Place {
    /// Latitude, degrees north-positive.
    pub latitude_deg: f64,
    /// Longitude, degrees east-positive.
    pub longitude_deg: f64,
    /// Elevation above sea level, m.
    pub elevation_m: f64,
    /// The local clock's offset from UTC.
    pub utc_offset: FixedOffset,
}

impl Place {
    /// A place at sea level, its clock the longitude's nominal zone, round(lon / 15°) hours.
    pub fn new(latitude_deg: f64, longitude_deg: f64) -> Result<Place> {
        let latitude_deg = LATITUDE.check(latitude_deg)?;
        let longitude_deg = LONGITUDE.check(longitude_deg)?;
        let hours = (longitude_deg / 15.0).round() as i32;
        let utc_offset = FixedOffset::east_opt(hours * 3600).expect("|round(lon/15)| ≤ 12 h");
        Ok(Place {
            latitude_deg,
            longitude_deg,
            elevation_m: 0.0,
            utc_offset,
        })
    }

    /// The same place with its clock at `offset`.
    pub fn with_utc_offset(self, offset: FixedOffset) -> Place {
        Place {
            utc_offset: offset,
            ..self
        }
    }

    /// The same place at `elevation_m` above sea level.
    pub fn with_elevation_m(self, elevation_m: f64) -> Result<Place> {
        Ok(Place {
            elevation_m: ELEVATION.check(elevation_m)?,
            ..self
        })
    }

    /// The sun library's observer (standard air for refraction).
    pub fn observer(&self) -> Observer {
        Observer::new(
            self.latitude_deg.to_radians(),
            self.longitude_deg.to_radians(),
        )
        .and_then(|o| o.with_elevation_m(self.elevation_m))
        .expect("a Place holds checked coordinates")
    }

    /// Local noon of `date` on this place's clock.
    pub fn noon(&self, date: NaiveDate) -> DateTime<FixedOffset> {
        self.local(
            date,
            NaiveTime::from_hms_opt(12, 0, 0).expect("noon exists"),
        )
    }

    /// `date` at `time` on this place's clock.
    pub fn local(&self, date: NaiveDate, time: NaiveTime) -> DateTime<FixedOffset> {
        self.utc_offset
            .from_local_datetime(&date.and_time(time))
            .single()
            .expect("a fixed offset maps every local time to one instant")
    }

    /// Where the sun is at `time` (NREL SPA, ΔT estimated for the date).
    pub fn sun(&self, time: DateTime<FixedOffset>) -> Result<SunPosition> {
        position(
            Algorithm::Spa,
            &self.observer(),
            time,
            default_delta_t_s(time),
        )
        .map_err(input)
    }

    /// Sunrise, sunset, solar noon and the twilights of `date` (NREL SPA positions; the
    /// conventions of [`heliodon_sky::sun_events`]).
    pub fn sun_times(&self, date: NaiveDate) -> Result<SunEvents> {
        let noon = self.noon(date);
        sun_events(
            &self.observer(),
            date,
            self.utc_offset,
            Algorithm::Spa,
            default_delta_t_s(noon),
        )
        .map_err(input)
    }

    /// `40.0° N, 105.2° W`.
    pub fn describe(&self) -> String {
        let ns = if self.latitude_deg >= 0.0 { 'N' } else { 'S' };
        let ew = if self.longitude_deg >= 0.0 { 'E' } else { 'W' };
        format!(
            "{:.2}° {ns}, {:.2}° {ew}",
            self.latitude_deg.abs(),
            self.longitude_deg.abs()
        )
    }
}

/// A UTC offset `±HH:MM` or `Z`.
pub fn parse_utc_offset(text: &str) -> Result<FixedOffset> {
    if text == "Z" || text == "z" {
        return Ok(FixedOffset::east_opt(0).expect("zero offset is valid"));
    }
    let bad = || {
        input(format!(
            "UTC offset '{text}' is not ±HH:MM (e.g. +02:00) or Z"
        ))
    };
    let (sign, rest) = match text.as_bytes().first() {
        Some(b'+') => (1, &text[1..]),
        Some(b'-') => (-1, &text[1..]),
        _ => return Err(bad()),
    };
    let (h, m) = rest.split_once(':').ok_or_else(bad)?;
    let h: i32 = h.parse().map_err(|_| bad())?;
    let m: i32 = m.parse().map_err(|_| bad())?;
    if !(0..=14).contains(&h) || !(0..60).contains(&m) {
        return Err(bad());
    }
    FixedOffset::east_opt(sign * (h * 3600 + m * 60)).ok_or_else(bad)
}

/// A calendar date, YYYY-MM-DD.
pub fn parse_date(text: &str) -> Result<NaiveDate> {
    let date = NaiveDate::parse_from_str(text, "%Y-%m-%d")
        .map_err(|e| input(format!("date '{text}' is not YYYY-MM-DD: {e}")))?;
    check_year(text, date.year())?;
    Ok(date)
}

/// Years NREL SPA is valid for (Reda & Andreas 2004, §1: −2000 to 6000). Refusing the rest
/// also keeps every day's local midnight and its neighbours inside the calendar library's
/// range, so day spans never overflow it.
pub const YEARS: std::ops::RangeInclusive<i32> = -2000..=6000;

fn check_year(text: &str, year: i32) -> Result<()> {
    if YEARS.contains(&year) {
        Ok(())
    } else {
        Err(input(format!(
            "'{text}': year {year} is outside [{}, {}], the years NREL SPA is valid for",
            YEARS.start(),
            YEARS.end()
        )))
    }
}

/// An RFC 3339 time with UTC offset; `what` names the key or flag in the error.
pub fn parse_time(what: &str, text: &str) -> Result<DateTime<FixedOffset>> {
    let time = DateTime::parse_from_rfc3339(text).map_err(|e| {
        input(format!(
            "{what}: '{text}' is not an RFC 3339 time with UTC offset (e.g. 2026-06-21T12:00:00+02:00): {e}"
        ))
    })?;
    check_year(text, time.year()).map_err(|e| input(format!("{what}: {e}")))?;
    Ok(time)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_outside_spa_years_are_refused() {
        assert!(parse_date("6000-12-31").is_ok());
        assert!(parse_date("-2000-01-01").is_ok());
        let err = parse_date("+262142-12-31").unwrap_err().to_string();
        assert!(err.contains("year 262142") && err.contains("SPA"), "{err}");
        assert!(parse_time("sun.time", "6001-01-01T00:00:00Z")
            .unwrap_err()
            .to_string()
            .starts_with("sun.time: "));
    }

    #[test]
    fn places_check_their_coordinates_and_default_the_clock() {
        let p = Place::new(55.7858, 12.5233).unwrap();
        assert_eq!(p.utc_offset, FixedOffset::east_opt(3600).unwrap());
        assert!(Place::new(91.0, 0.0)
            .unwrap_err()
            .to_string()
            .contains("--lat"));
        assert_eq!(
            parse_utc_offset("-07:00").unwrap(),
            FixedOffset::west_opt(7 * 3600).unwrap()
        );
        assert!(parse_utc_offset("7").is_err());
    }
}
