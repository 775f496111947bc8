//! Times and dates from the command line: the facade's parsers, errors as exit-2 input errors.

use chrono::{DateTime, FixedOffset};
use heliodon::place::{parse_utc_offset, Place};

use crate::report::facade;

/// An RFC 3339 time with UTC offset (`flag` names the flag in the error).
pub fn parse_time(flag: &str, text: &str) -> anyhow::Result<DateTime<FixedOffset>> {
    heliodon::place::parse_time(flag, text).map_err(facade)
}

/// A UTC offset `±HH:MM` (or `Z`); without one, the longitude's nominal zone round(lon/15°) h.
pub fn parse_offset(text: Option<&str>, longitude_deg: f64) -> anyhow::Result<FixedOffset> {
    match text {
        Some(text) => parse_utc_offset(text).map_err(facade),
        None => Ok(Place::new(0.0, longitude_deg).map_err(facade)?.utc_offset),
    }
}
