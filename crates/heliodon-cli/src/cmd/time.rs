//! Times and dates from the command line.

use chrono::{DateTime, FixedOffset};

use crate::report::input_error;

/// An RFC 3339 time with UTC offset.
pub fn parse_time(flag: &str, text: &str) -> anyhow::Result<DateTime<FixedOffset>> {
    DateTime::parse_from_rfc3339(text).map_err(|e| {
        input_error(format!(
            "{flag} '{text}' is not an RFC 3339 time with UTC offset (e.g. 2026-06-21T12:00:00+02:00): {e}"
        ))
    })
}

/// A UTC offset `±HH:MM` (or `Z`); without one, the longitude's nominal zone round(lon/15°) h.
pub fn parse_offset(text: Option<&str>, longitude_deg: f64) -> anyhow::Result<FixedOffset> {
    let Some(text) = text else {
        let hours = (longitude_deg / 15.0).round() as i32;
        return FixedOffset::east_opt(hours * 3600)
            .ok_or_else(|| input_error(format!("no UTC offset for longitude {longitude_deg}°")));
    };
    if text == "Z" || text == "z" {
        return Ok(FixedOffset::east_opt(0).expect("zero offset is valid"));
    }
    let bad = || input_error(format!("--utc-offset '{text}' is not ±HH:MM"));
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
