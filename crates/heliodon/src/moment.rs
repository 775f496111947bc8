//! Moments of a day (an instant, or a named one such as sunrise) and day spans: the frames
//! between two moments.

use std::fmt;
use std::str::FromStr;

use chrono::{DateTime, Duration, FixedOffset, NaiveDate};
use heliodon_sky::sun_events::SunEvent;

use crate::error::{input, Error, Result};
use crate::place::{parse_time, Place};
use crate::spec::FRAME_COUNT;

/// A moment: a given instant, or a named moment of the day.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Moment {
    /// This instant.
    At(DateTime<FixedOffset>),
    /// A named moment of the date at the place.
    Named(SunEvent),
}

/// The accepted keywords of a named moment, and what each means.
pub const MOMENT_KEYWORDS: &str = "sunrise, sunset, solar_noon (or noon), civil_dawn (or dawn), \
civil_dusk (or dusk), nautical_dawn, nautical_dusk, astronomical_dawn, astronomical_dusk";

impl FromStr for Moment {
    type Err = Error;

    /// A keyword of [`MOMENT_KEYWORDS`] or an RFC 3339 time with offset.
    fn from_str(text: &str) -> Result<Moment> {
        let word = text.trim().to_ascii_lowercase().replace('-', "_");
        let named = match word.as_str() {
            "noon" => Some(SunEvent::SolarNoon),
            "dawn" => Some(SunEvent::CivilDawn),
            "dusk" => Some(SunEvent::CivilDusk),
            w => SunEvent::ALL.into_iter().find(|e| e.name() == w),
        };
        if let Some(event) = named {
            return Ok(Moment::Named(event));
        }
        if text.contains('T') || text.contains(':') {
            return parse_time("time", text).map(Moment::At);
        }
        Err(input(format!(
            "'{text}' is neither an RFC 3339 time (e.g. 2026-06-21T12:00:00+02:00) nor a named moment: {MOMENT_KEYWORDS}"
        )))
    }
}

impl fmt::Display for Moment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Moment::At(t) => write!(f, "{}", t.to_rfc3339()),
            Moment::Named(e) => f.write_str(e.name()),
        }
    }
}

/// A moment made concrete, with a warning when the named event does not happen that day.
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    /// The instant.
    pub time: DateTime<FixedOffset>,
    /// Why the instant is not the event itself (polar day or night), if so.
    pub warning: Option<String>,
}

impl Moment {
    /// The instant of this moment on `date` at `place`.
    ///
    /// One rule for days without the event (midnight sun, polar night, a twilight that
    /// never ends): a rising event (sunrise, dawns) becomes the local midnight starting the
    /// day, a setting event (sunset, dusks) the midnight ending it, with a warning saying so.
    pub fn resolve(&self, place: Option<&Place>, date: Option<NaiveDate>) -> Result<Resolved> {
        let event = match *self {
            Moment::At(time) => {
                return Ok(Resolved {
                    time,
                    warning: None,
                })
            }
            Moment::Named(event) => event,
        };
        let (Some(place), Some(date)) = (place, date) else {
            return Err(input(format!(
                "'{}' needs a place and a date ([sun] latitude_deg, longitude_deg and time)",
                event.name()
            )));
        };
        let times = place.sun_times(date)?;
        if let Some(time) = times.get(event) {
            return Ok(Resolved {
                time,
                warning: None,
            });
        }
        let rising = event.crossing().is_some_and(|(_, rising)| rising);
        let (time, boundary) = if rising {
            (times.midnight, "starts at 00:00")
        } else {
            (times.midnight_next(), "ends at 24:00")
        };
        let why = if times.polar_day {
            "midnight sun"
        } else if times.polar_night {
            "polar night"
        } else {
            "the sun does not cross that elevation"
        };
        Ok(Resolved {
            time,
            warning: Some(format!(
                "no {} at {} on {date} ({why}): the span {boundary}",
                event.name().replace('_', " "),
                place.describe()
            )),
        })
    }
}

/// Frames between two instants of a day: `frames` instants at the centres of equal
/// intervals of `[start, end]` — the one spacing rule of every sequence, so that a frame
/// stands for its interval and a sunrise-to-sunset span never shows the sun on the horizon.
#[derive(Clone, Debug, PartialEq)]
pub struct DaySpan {
    /// Start of the span.
    pub start: DateTime<FixedOffset>,
    /// End of the span.
    pub end: DateTime<FixedOffset>,
    /// Number of frames.
    pub frames: u32,
    /// Warnings of the moments (polar day or night).
    pub warnings: Vec<String>,
}

impl DaySpan {
    /// The span from `start` to `end` on `date` at `place` (either needed only for named
    /// moments), with `frames` frames. Refuses a start after the end.
    pub fn new(
        place: Option<&Place>,
        date: Option<NaiveDate>,
        start: &Moment,
        end: &Moment,
        frames: u32,
    ) -> Result<DaySpan> {
        FRAME_COUNT.check_count(u64::from(frames))?;
        let a = start.resolve(place, date)?;
        let b = end.resolve(place, date)?;
        if a.time > b.time {
            return Err(input(format!(
                "animation: start {start} ({}) comes after end {end} ({})",
                a.time.to_rfc3339(),
                b.time.to_rfc3339()
            )));
        }
        Ok(DaySpan {
            start: a.time,
            end: b.time,
            frames,
            warnings: a.warning.into_iter().chain(b.warning).collect(),
        })
    }

    /// The frames' instants, at interval centres, to the millisecond.
    pub fn times(&self) -> Vec<DateTime<FixedOffset>> {
        let span_ms = (self.end - self.start).num_milliseconds() as f64;
        let n = f64::from(self.frames);
        (0..self.frames)
            .map(|i| {
                let fraction = (f64::from(i) + 0.5) / n;
                self.start + Duration::milliseconds((span_ms * fraction).round() as i64)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use chrono::TimeZone;

    #[test]
    fn keywords_and_times_parse_and_a_typo_lists_the_keywords() {
        assert_eq!(
            "sunrise".parse::<Moment>().unwrap(),
            Moment::Named(SunEvent::Sunrise)
        );
        assert_eq!(
            "dawn".parse::<Moment>().unwrap(),
            Moment::Named(SunEvent::CivilDawn)
        );
        assert!(matches!(
            "2026-03-20T12:00:00+01:00".parse::<Moment>().unwrap(),
            Moment::At(_)
        ));
        let err = "sunup".parse::<Moment>().unwrap_err().to_string();
        assert!(
            err.contains("sunup") && err.contains("astronomical_dusk"),
            "{err}"
        );
    }

    #[test]
    fn frames_sit_at_interval_centres() {
        let utc = FixedOffset::east_opt(0).unwrap();
        let start = Moment::At(utc.with_ymd_and_hms(2026, 1, 1, 6, 0, 0).unwrap());
        let end = Moment::At(utc.with_ymd_and_hms(2026, 1, 1, 18, 0, 0).unwrap());
        let span = DaySpan::new(None, None, &start, &end, 4).unwrap();
        let hours: Vec<f64> = span
            .times()
            .iter()
            .map(|t| (*t - span.start).num_minutes() as f64 / 60.0 + 6.0)
            .collect();
        assert_eq!(hours, [7.5, 10.5, 13.5, 16.5]);
        let err = DaySpan::new(None, None, &end, &start, 4).unwrap_err();
        assert!(err.to_string().contains("comes after"), "{err}");
        assert!(DaySpan::new(None, None, &start, &end, 0).is_err());
    }

    #[test]
    fn a_day_without_sunrise_spans_the_whole_day_with_a_warning() {
        // Longyearbyen (78.22° N) at midsummer: midnight sun.
        let place = Place::new(78.22, 15.65).unwrap();
        let date = NaiveDate::from_ymd_opt(2026, 6, 21).unwrap();
        let sunrise = Moment::Named(SunEvent::Sunrise);
        let sunset = Moment::Named(SunEvent::Sunset);
        let span = DaySpan::new(Some(&place), Some(date), &sunrise, &sunset, 3).unwrap();
        assert_eq!((span.end - span.start).num_hours(), 24);
        assert_eq!(span.warnings.len(), 2);
        assert!(
            span.warnings[0].contains("midnight sun"),
            "{:?}",
            span.warnings
        );
        // Copenhagen in March has both.
        let cph = Place::new(55.6761, 12.5683).unwrap();
        let march = NaiveDate::from_ymd_opt(2026, 3, 20).unwrap();
        let span = DaySpan::new(Some(&cph), Some(march), &sunrise, &sunset, 3).unwrap();
        assert!(span.warnings.is_empty());
        let hours = (span.end - span.start).num_minutes() as f64 / 60.0;
        assert!((12.0..12.5).contains(&hours), "{hours} h");
        assert!(Moment::Named(SunEvent::Sunrise)
            .resolve(None, None)
            .is_err());
    }
}
