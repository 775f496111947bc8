//! Times through a day from sunrise to sunset: the frames of a sky (and later a render)
//! sequence, "the sun rising in front of the bunny and setting behind it".

use chrono::{DateTime, Datelike, Duration, FixedOffset, NaiveDate, NaiveTime, TimeZone};

use crate::sun::{position, Algorithm, Observer, SunError};

/// Sunrise and sunset of one civil day, by the apparent centre of the sun crossing the
/// horizon (apparent zenith 90°, refraction included) — or another elevation, such as −6° for
/// civil twilight ([`daylight_above`]) — to within one second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Daylight {
    /// The sun rises and sets within the day.
    RiseSet {
        /// Sunrise.
        rise: DateTime<FixedOffset>,
        /// Sunset.
        set: DateTime<FixedOffset>,
    },
    /// The sun stays up all day (polar day): the span is the whole civil day.
    AllDay {
        /// Local midnight starting the day.
        from: DateTime<FixedOffset>,
        /// The next local midnight.
        to: DateTime<FixedOffset>,
    },
    /// The sun stays down all day (polar night).
    NoDaylight,
}

impl Daylight {
    /// The time the sun is up, sunrise to sunset (the whole day in polar day); `None` in
    /// polar night.
    pub fn span(&self) -> Option<(DateTime<FixedOffset>, DateTime<FixedOffset>)> {
        match *self {
            Daylight::RiseSet { rise, set } => Some((rise, set)),
            Daylight::AllDay { from, to } => Some((from, to)),
            Daylight::NoDaylight => None,
        }
    }
}

/// Scan step of the horizon search; a day holds no two crossings this close, so none is
/// missed (the shortest day between crossings is far longer, even near the poles).
const SCAN_STEP_MIN: i64 = 10;

/// Finds sunrise and sunset on `date` (local civil date at `offset`): the sun's apparent
/// centre crossing the horizon, [`daylight_above`] with elevation 0.
pub fn daylight(
    observer: &Observer,
    date: NaiveDate,
    offset: FixedOffset,
    algorithm: Algorithm,
    delta_t_s: f64,
) -> Result<Daylight, SunError> {
    daylight_above(observer, date, offset, algorithm, delta_t_s, 0.0)
}

/// Finds when on `date` (local civil date at `offset`) the sun's apparent centre rises above
/// and sinks below the elevation `elevation_rad` (radians; 0 for sunrise and sunset,
/// −6° for the start and end of civil twilight, −18° for astronomical twilight).
///
/// The search samples the apparent elevation every 10 minutes from local midnight to the
/// next and refines each crossing by bisection to 1 s, so it relies on nothing but the
/// position algorithm and works for either algorithm. On a day with more than one rise (only
/// possible near the polar circles) the first rise and the last set are returned. A
/// non-finite elevation or one outside [−90°, 90°] is refused.
pub fn daylight_above(
    observer: &Observer,
    date: NaiveDate,
    offset: FixedOffset,
    algorithm: Algorithm,
    delta_t_s: f64,
    elevation_rad: f64,
) -> Result<Daylight, SunError> {
    if !(elevation_rad.is_finite() && elevation_rad.abs() <= std::f64::consts::FRAC_PI_2) {
        return Err(SunError::ElevationThreshold {
            value_deg: elevation_rad.to_degrees(),
        });
    }
    // Near the ends of the calendar's range (chrono: years ±262 142) the day or the next
    // midnight may not be representable: an error, not a panic.
    let out_of_range = || SunError::Year { year: date.year() };
    let midnight = offset
        .from_local_datetime(&date.and_time(NaiveTime::MIN))
        .single()
        .ok_or_else(out_of_range)?;
    midnight
        .checked_add_signed(Duration::days(1))
        .ok_or_else(out_of_range)?;
    // Elevation above the threshold, so that every crossing is a sign change.
    let elevation = |t: DateTime<FixedOffset>| -> Result<f64, SunError> {
        Ok(std::f64::consts::FRAC_PI_2
            - position(algorithm, observer, t, delta_t_s)?.apparent_zenith
            - elevation_rad)
    };
    let steps = 24 * 60 / SCAN_STEP_MIN;
    let mut rise = None;
    let mut set = None;
    let mut any_up = false;
    let mut prev_t = midnight;
    let mut prev_e = elevation(prev_t)?;
    any_up |= prev_e > 0.0;
    for i in 1..=steps {
        let t = midnight + Duration::minutes(i * SCAN_STEP_MIN);
        let e = elevation(t)?;
        any_up |= e > 0.0;
        if (prev_e <= 0.0) != (e <= 0.0) {
            let crossing = bisect(prev_t, t, prev_e <= 0.0, &elevation)?;
            if prev_e <= 0.0 {
                rise.get_or_insert(crossing);
            } else {
                set = Some(crossing);
            }
        }
        prev_t = t;
        prev_e = e;
    }
    Ok(match (rise, set) {
        (Some(rise), Some(set)) if rise < set => Daylight::RiseSet { rise, set },
        // Up at midnight and setting, or rising and up at the next midnight: daylight runs
        // to the day's boundary.
        (Some(rise), _) => Daylight::RiseSet {
            rise,
            set: midnight + Duration::days(1),
        },
        (None, Some(set)) => Daylight::RiseSet {
            rise: midnight,
            set,
        },
        (None, None) if any_up => Daylight::AllDay {
            from: midnight,
            to: midnight + Duration::days(1),
        },
        (None, None) => Daylight::NoDaylight,
    })
}

fn bisect(
    mut below: DateTime<FixedOffset>,
    mut above: DateTime<FixedOffset>,
    rising: bool,
    elevation: &impl Fn(DateTime<FixedOffset>) -> Result<f64, SunError>,
) -> Result<DateTime<FixedOffset>, SunError> {
    if !rising {
        std::mem::swap(&mut below, &mut above);
    }
    // `below` has the sun down, `above` up; halve until they are within a second.
    while (above - below).num_milliseconds().abs() > 1000 {
        let mid = below + (above - below) / 2;
        if elevation(mid)? > 0.0 {
            above = mid;
        } else {
            below = mid;
        }
    }
    Ok(if rising { above } else { below })
}

/// `frames` times spread evenly over `[start, end]` at the centres of equal intervals, so
/// the first and last frame have the sun just above the horizon rather than on it.
pub fn frame_times(
    start: DateTime<FixedOffset>,
    end: DateTime<FixedOffset>,
    frames: u32,
) -> Vec<DateTime<FixedOffset>> {
    spread(start, end, frames, |i| {
        (f64::from(i) + 0.5) / f64::from(frames)
    })
}

/// `frames` times spread evenly over `[start, end]` with both ends included (one frame:
/// `start`): for spans whose ends are worth seeing, such as civil dawn and dusk.
pub fn frame_times_inclusive(
    start: DateTime<FixedOffset>,
    end: DateTime<FixedOffset>,
    frames: u32,
) -> Vec<DateTime<FixedOffset>> {
    spread(start, end, frames, |i| {
        if frames == 1 {
            0.0
        } else {
            f64::from(i) / f64::from(frames - 1)
        }
    })
}

/// The times `start + fraction(i) (end − start)` for `i` in `0..frames`, to the millisecond.
fn spread(
    start: DateTime<FixedOffset>,
    end: DateTime<FixedOffset>,
    frames: u32,
    fraction: impl Fn(u32) -> f64,
) -> Vec<DateTime<FixedOffset>> {
    let span_ms = (end - start).num_milliseconds() as f64;
    (0..frames)
        .map(|i| start + Duration::milliseconds((span_ms * fraction(i)).round() as i64))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_day_at_the_end_of_the_calendar_is_an_error_not_a_panic() {
        // chrono's last day; its next midnight (and, 12 h west, its own) cannot be represented.
        let obs = Observer::new(0.0, (-179f64).to_radians()).unwrap();
        let offset = FixedOffset::west_opt(12 * 3600).unwrap();
        let date = NaiveDate::MAX;
        assert!(matches!(
            daylight(&obs, date, offset, Algorithm::Lecture, 69.0),
            Err(SunError::Year { .. })
        ));
    }

    #[test]
    fn copenhagen_midsummer_sunrise_and_sunset() {
        // Copenhagen (55.6761° N, 12.5683° E), 2026-06-21 at UTC+2: sunrise 04:25 and sunset
        // 21:57 local (timeanddate.com / USNO for this date give 04:25 and 21:57; they use the
        // upper limb, 0.2667° earlier at rise and later at set than the centre: ~2 min here).
        let obs = Observer::new(55.6761f64.to_radians(), 12.5683f64.to_radians()).unwrap();
        let offset = FixedOffset::east_opt(2 * 3600).unwrap();
        let date = NaiveDate::from_ymd_opt(2026, 6, 21).unwrap();
        let Daylight::RiseSet { rise, set } =
            daylight(&obs, date, offset, Algorithm::Spa, 69.0).unwrap()
        else {
            panic!("the sun rises and sets in Copenhagen in June");
        };
        let minutes = |t: DateTime<FixedOffset>| {
            use chrono::Timelike;
            t.hour() as f64 * 60.0 + t.minute() as f64 + t.second() as f64 / 60.0
        };
        assert!((minutes(rise) - (4.0 * 60.0 + 25.0)).abs() < 4.0, "{rise}");
        assert!((minutes(set) - (21.0 * 60.0 + 57.0)).abs() < 4.0, "{set}");
    }

    #[test]
    fn civil_twilight_brackets_the_day() {
        // Copenhagen, 2026-03-20 (equinox), UTC+1: civil twilight (centre at −6°) starts about
        // 35 min before sunrise and ends about 35 min after sunset (USNO tables for 55.7° N
        // near the equinox: dawn 05:43, rise 06:18; set 18:26, dusk 19:01 local).
        let obs = Observer::new(55.6761f64.to_radians(), 12.5683f64.to_radians()).unwrap();
        let offset = FixedOffset::east_opt(3600).unwrap();
        let date = NaiveDate::from_ymd_opt(2026, 3, 20).unwrap();
        let (rise, set) = daylight(&obs, date, offset, Algorithm::Spa, 69.0)
            .unwrap()
            .span()
            .unwrap();
        let (dawn, dusk) = daylight_above(
            &obs,
            date,
            offset,
            Algorithm::Spa,
            69.0,
            (-6f64).to_radians(),
        )
        .unwrap()
        .span()
        .unwrap();
        let before = (rise - dawn).num_minutes();
        let after = (dusk - set).num_minutes();
        assert!((30..=40).contains(&before), "{before} min");
        assert!((30..=40).contains(&after), "{after} min");
        assert!(daylight_above(&obs, date, offset, Algorithm::Spa, 69.0, f64::NAN).is_err());
    }

    #[test]
    fn polar_day_and_night() {
        let tromso = Observer::new(80f64.to_radians(), 15f64.to_radians()).unwrap();
        let utc = FixedOffset::east_opt(0).unwrap();
        let june = NaiveDate::from_ymd_opt(2026, 6, 21).unwrap();
        let december = NaiveDate::from_ymd_opt(2026, 12, 21).unwrap();
        let all_day = daylight(&tromso, june, utc, Algorithm::Spa, 69.0).unwrap();
        let (from, to) = all_day.span().unwrap();
        assert!(matches!(all_day, Daylight::AllDay { .. }));
        assert_eq!((to - from).num_hours(), 24);
        assert_eq!(
            daylight(&tromso, december, utc, Algorithm::Spa, 69.0).unwrap(),
            Daylight::NoDaylight
        );
    }

    #[test]
    fn frames_sit_at_interval_centres() {
        let utc = FixedOffset::east_opt(0).unwrap();
        let start = utc.with_ymd_and_hms(2026, 1, 1, 6, 0, 0).unwrap();
        let end = utc.with_ymd_and_hms(2026, 1, 1, 18, 0, 0).unwrap();
        let times = frame_times(start, end, 4);
        let expected = [7.5, 10.5, 13.5, 16.5];
        for (t, h) in times.iter().zip(expected) {
            assert_eq!((*t - start).num_minutes() as f64, (h - 6.0) * 60.0);
        }
        let ends = frame_times_inclusive(start, end, 4);
        for (t, h) in ends.iter().zip([6.0, 10.0, 14.0, 18.0]) {
            assert_eq!((*t - start).num_minutes() as f64, (h - 6.0) * 60.0);
        }
        assert_eq!(frame_times_inclusive(start, end, 1), vec![start]);
    }
}
