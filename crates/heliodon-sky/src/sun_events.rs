//! The named moments of a day: sunrise, sunset, solar noon and the three twilights, by the
//! conventions of almanacs and of NREL SPA.
//!
//! * Sunrise and sunset: the sun's upper limb on the refracted horizon, i.e. the true
//!   (unrefracted, topocentric) elevation of the sun's centre at h₀′ = −0.8333°: 0.5667° of
//!   standard refraction at the horizon plus the 0.2667° semidiameter (Reda & Andreas 2004,
//!   NREL/TP-560-34302, appendix A.2, "h₀′ = −0.8333°"; the USNO and timeanddate.com use the
//!   same rule).
//! * Civil, nautical and astronomical dawn and dusk: the true elevation of the centre at −6°,
//!   −12° and −18° (the USNO's definitions).
//! * Solar noon: the sun's highest true elevation of the day (transit; SPA's "sun transit",
//!   local hour angle 0, differs from it by the seconds the declination moves in a day).
//!
//! Every event is found the same way: the true elevation sampled every 10 minutes from 12 h
//! before solar noon to 12 h after it, each crossing refined by bisection to 1 s: a rising
//! event is the last crossing in the 12 h before noon, a setting event the first in the 12 h
//! after (so a sunset just past midnight is that day's, as in SPA's A.2); an event that does
//! not happen then (polar day, polar night) is `None`.
//!
//! These are the crossings of SPA's own position algorithm, exact to a second. SPA's
//! appendix A.2 finds them instead with one Newton step from interpolated positions, which
//! is not always that close: for its own test case (Golden, 2003-10-17) A.2 gives sunset
//! 17:20:19, when SPA's position puts the sun's centre at −1.11°, not −0.833° (pvlib's
//! `spa_python` agrees); the crossing is at 17:18:51.

use chrono::{DateTime, Duration, FixedOffset, NaiveDate, NaiveTime, TimeZone};

use crate::sun::{position, Algorithm, Observer, SunError};

/// True elevation of the sun's centre at sunrise and sunset, degrees (SPA's h₀′).
pub const SUNRISE_ELEVATION_DEG: f64 = -0.8333;

/// A named moment of the day.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SunEvent {
    /// Upper limb on the refracted horizon, rising.
    Sunrise,
    /// Upper limb on the refracted horizon, setting.
    Sunset,
    /// Highest sun of the day.
    SolarNoon,
    /// Centre at −6°, rising.
    CivilDawn,
    /// Centre at −6°, setting.
    CivilDusk,
    /// Centre at −12°, rising.
    NauticalDawn,
    /// Centre at −12°, setting.
    NauticalDusk,
    /// Centre at −18°, rising.
    AstronomicalDawn,
    /// Centre at −18°, setting.
    AstronomicalDusk,
}

impl SunEvent {
    /// Every event, in the order of the `sun times` report.
    pub const ALL: [SunEvent; 9] = [
        SunEvent::Sunrise,
        SunEvent::Sunset,
        SunEvent::SolarNoon,
        SunEvent::CivilDawn,
        SunEvent::CivilDusk,
        SunEvent::NauticalDawn,
        SunEvent::NauticalDusk,
        SunEvent::AstronomicalDawn,
        SunEvent::AstronomicalDusk,
    ];

    /// The event's name: the scene file's keyword and the report's key.
    pub fn name(self) -> &'static str {
        match self {
            SunEvent::Sunrise => "sunrise",
            SunEvent::Sunset => "sunset",
            SunEvent::SolarNoon => "solar_noon",
            SunEvent::CivilDawn => "civil_dawn",
            SunEvent::CivilDusk => "civil_dusk",
            SunEvent::NauticalDawn => "nautical_dawn",
            SunEvent::NauticalDusk => "nautical_dusk",
            SunEvent::AstronomicalDawn => "astronomical_dawn",
            SunEvent::AstronomicalDusk => "astronomical_dusk",
        }
    }

    /// The true elevation of the sun's centre that defines the event, degrees, and whether
    /// the sun rises through it; `None` for solar noon.
    pub fn crossing(self) -> Option<(f64, bool)> {
        match self {
            SunEvent::Sunrise => Some((SUNRISE_ELEVATION_DEG, true)),
            SunEvent::Sunset => Some((SUNRISE_ELEVATION_DEG, false)),
            SunEvent::SolarNoon => None,
            SunEvent::CivilDawn => Some((-6.0, true)),
            SunEvent::CivilDusk => Some((-6.0, false)),
            SunEvent::NauticalDawn => Some((-12.0, true)),
            SunEvent::NauticalDusk => Some((-12.0, false)),
            SunEvent::AstronomicalDawn => Some((-18.0, true)),
            SunEvent::AstronomicalDusk => Some((-18.0, false)),
        }
    }
}

/// The named moments of one civil day at one place.
#[derive(Clone, Debug, PartialEq)]
pub struct SunEvents {
    /// Local midnight starting the day.
    pub midnight: DateTime<FixedOffset>,
    /// Each event of [`SunEvent::ALL`], in that order, or `None` where it does not happen.
    pub times: [Option<DateTime<FixedOffset>>; 9],
    /// The upper limb stays above the refracted horizon all day (midnight sun).
    pub polar_day: bool,
    /// The upper limb stays below the refracted horizon all day.
    pub polar_night: bool,
}

impl SunEvents {
    /// The time of `event`, `None` where it does not happen that day.
    pub fn get(&self, event: SunEvent) -> Option<DateTime<FixedOffset>> {
        let i = SunEvent::ALL
            .iter()
            .position(|&e| e == event)
            .expect("ALL holds every event");
        self.times[i]
    }

    /// The local midnight ending the day.
    pub fn midnight_next(&self) -> DateTime<FixedOffset> {
        self.midnight + Duration::days(1)
    }
}

/// When the sun's centre crosses one elevation on one day ([`crossings`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossings {
    /// Rising through it, `None` where it does not happen.
    pub rise: Option<DateTime<FixedOffset>>,
    /// Sinking through it, `None` where it does not happen.
    pub set: Option<DateTime<FixedOffset>>,
    /// The centre stays above it all that solar day.
    pub always_above: bool,
}

/// When the sun's centre rises above and sinks below `threshold_deg` (true elevation) on
/// `date`, by the rule of [`sun_events`].
pub fn crossings(
    observer: &Observer,
    date: NaiveDate,
    offset: FixedOffset,
    algorithm: Algorithm,
    delta_t_s: f64,
    threshold_deg: f64,
) -> Result<Crossings, SunError> {
    if !(threshold_deg.is_finite() && threshold_deg.abs() <= 90.0) {
        return Err(SunError::ElevationThreshold {
            value_deg: threshold_deg,
        });
    }
    let day = Day::scan(observer, date, offset, algorithm, delta_t_s)?;
    let elevation = day.elevation();
    let rise = crossing(&day.before, threshold_deg, true, &elevation)?;
    let set = crossing(&day.after, threshold_deg, false, &elevation)?;
    Ok(Crossings {
        rise,
        set,
        always_above: day.samples.iter().all(|&(_, e)| e > threshold_deg),
    })
}

/// The true elevation sampled through one solar day.
struct Day<'a> {
    observer: &'a Observer,
    algorithm: Algorithm,
    delta_t_s: f64,
    midnight: DateTime<FixedOffset>,
    noon: DateTime<FixedOffset>,
    samples: Vec<(DateTime<FixedOffset>, f64)>,
    before: Vec<(DateTime<FixedOffset>, f64)>,
    after: Vec<(DateTime<FixedOffset>, f64)>,
}

impl<'a> Day<'a> {
    fn scan(
        observer: &'a Observer,
        date: NaiveDate,
        offset: FixedOffset,
        algorithm: Algorithm,
        delta_t_s: f64,
    ) -> Result<Day<'a>, SunError> {
        let midnight = offset
            .from_local_datetime(&date.and_time(NaiveTime::MIN))
            .single()
            .expect("a fixed offset maps every local time to one instant");
        let mut day = Day {
            observer,
            algorithm,
            delta_t_s,
            midnight,
            noon: midnight,
            samples: Vec::new(),
            before: Vec::new(),
            after: Vec::new(),
        };
        let noon = {
            let civil_day = day.sample_from(midnight)?;
            let elevation = day.elevation();
            highest(&civil_day, &elevation)?
        };
        day.noon = noon;
        // The solar day around this noon: a rise in the 12 h before it, a set in the 12 h
        // after (so a set just past midnight belongs to the day before, as in SPA's A.2).
        day.samples = day.sample_from(day.noon - Duration::hours(12))?;
        let half = day.samples.len() / 2;
        day.before = day.samples[..=half].to_vec();
        day.after = day.samples[half..].to_vec();
        Ok(day)
    }

    fn elevation(&self) -> impl Fn(DateTime<FixedOffset>) -> Result<f64, SunError> + '_ {
        move |t| {
            Ok(position(self.algorithm, self.observer, t, self.delta_t_s)?
                .true_elevation()
                .to_degrees())
        }
    }

    fn sample_from(
        &self,
        from: DateTime<FixedOffset>,
    ) -> Result<Vec<(DateTime<FixedOffset>, f64)>, SunError> {
        let elevation = self.elevation();
        (0..=24 * 60 / SCAN_STEP_MIN)
            .map(|i| {
                let t = from + Duration::minutes(i * SCAN_STEP_MIN);
                elevation(t).map(|e| (t, e))
            })
            .collect()
    }
}

/// Scan step; no two crossings of one threshold lie this close on any day.
const SCAN_STEP_MIN: i64 = 10;

/// The events of `date` (local civil date at `offset`) for `observer`.
pub fn sun_events(
    observer: &Observer,
    date: NaiveDate,
    offset: FixedOffset,
    algorithm: Algorithm,
    delta_t_s: f64,
) -> Result<SunEvents, SunError> {
    let day = Day::scan(observer, date, offset, algorithm, delta_t_s)?;
    let elevation = day.elevation();
    let mut times = [None; 9];
    for (slot, event) in times.iter_mut().zip(SunEvent::ALL) {
        *slot = match event.crossing() {
            Some((threshold, true)) => crossing(&day.before, threshold, true, &elevation)?,
            Some((threshold, false)) => crossing(&day.after, threshold, false, &elevation)?,
            None => Some(day.noon),
        };
    }
    Ok(SunEvents {
        midnight: day.midnight,
        times,
        polar_day: day.samples.iter().all(|&(_, e)| e > SUNRISE_ELEVATION_DEG),
        polar_night: day.samples.iter().all(|&(_, e)| e <= SUNRISE_ELEVATION_DEG),
    })
}

/// The last rising (or first setting) crossing of `threshold` degrees, refined to 1 s: the
/// one nearest noon.
fn crossing(
    samples: &[(DateTime<FixedOffset>, f64)],
    threshold: f64,
    rising: bool,
    elevation: &impl Fn(DateTime<FixedOffset>) -> Result<f64, SunError>,
) -> Result<Option<DateTime<FixedOffset>>, SunError> {
    let mut found = None;
    for pair in samples.windows(2) {
        let ((t0, e0), (t1, e1)) = (pair[0], pair[1]);
        let up = e0 <= threshold && e1 > threshold;
        let down = e0 > threshold && e1 <= threshold;
        if (rising && up) || (!rising && down) {
            found = Some((t0, t1));
            if !rising {
                break;
            }
        }
    }
    let Some((mut lo, mut hi)) = found else {
        return Ok(None);
    };
    // `lo` is on the first side of the crossing, `hi` on the other.
    let lo_above = !rising;
    while (hi - lo).num_milliseconds() > 1000 {
        let mid = lo + (hi - lo) / 2;
        if (elevation(mid)? > threshold) == lo_above {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(Some(lo + (hi - lo) / 2))
}

/// The time of the highest sample, refined by golden-section search to 1 s within one step
/// either side.
fn highest(
    samples: &[(DateTime<FixedOffset>, f64)],
    elevation: &impl Fn(DateTime<FixedOffset>) -> Result<f64, SunError>,
) -> Result<DateTime<FixedOffset>, SunError> {
    let best = samples
        .iter()
        .enumerate()
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .map(|(i, _)| i)
        .expect("a day has samples");
    let step = Duration::minutes(SCAN_STEP_MIN);
    let (mut a, mut b) = (samples[best].0 - step, samples[best].0 + step);
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let at = |a: DateTime<FixedOffset>, b: DateTime<FixedOffset>, f: f64| {
        a + Duration::milliseconds(((b - a).num_milliseconds() as f64 * f).round() as i64)
    };
    let (mut c, mut d) = (at(a, b, 1.0 - INV_PHI), at(a, b, INV_PHI));
    let (mut ec, mut ed) = (elevation(c)?, elevation(d)?);
    while (b - a).num_milliseconds() > 1000 {
        if ec > ed {
            b = d;
            d = c;
            ed = ec;
            c = at(a, b, 1.0 - INV_PHI);
            ec = elevation(c)?;
        } else {
            a = c;
            c = d;
            ec = ed;
            d = at(a, b, INV_PHI);
            ed = elevation(d)?;
        }
    }
    Ok(a + (b - a) / 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against NREL SPA's rise/transit/set (appendix A.2) as computed by pvlib 0.13
    /// `solarposition.sun_rise_set_transit_spa` (ΔT as given, times local): within a minute,
    /// except where A.2's one Newton step is itself off, checked then against the crossing
    /// of pvlib's `spa_python` elevation (−0.8333° at the time given).
    #[test]
    fn sunrise_noon_and_sunset_agree_with_nrel_spa() {
        // (lat, lon, elevation m, date, UTC offset h, ΔT s, sunrise, transit, sunset) as
        // "HH:MM:SS" local; sunset on the next day marked by a leading '+'.
        let cases = [
            // SPA's own test case (Reda & Andreas 2004, table A5.1); A.2's sunset 17:20:19 is
            // 88 s late: spa_python's elevation is −0.8335° at 17:18:51, −1.11° at 17:20:19.
            (
                39.742476,
                -105.1786,
                1830.14,
                "2003-10-17",
                -7,
                67.0,
                "06:12:43",
                "11:46:04",
                "17:18:51",
            ),
            (
                55.7858,
                12.5233,
                0.0,
                "2026-03-20",
                1,
                69.0,
                "06:12:25",
                "12:17:21",
                "18:23:27",
            ),
            (
                55.7858,
                12.5233,
                0.0,
                "2026-06-21",
                2,
                69.0,
                "04:24:40",
                "13:11:43",
                "21:58:45",
            ),
            (
                40.0,
                -74.0,
                0.0,
                "2026-12-21",
                -5,
                69.0,
                "07:14:19",
                "11:54:10",
                "16:34:00",
            ),
            // A.2's sunrise 06:00:25 is 56 s late (spa_python: −0.659° then); the crossing is
            // at 05:59:29.
            (
                -33.87,
                151.21,
                0.0,
                "2026-01-15",
                11,
                69.0,
                "05:59:29",
                "13:04:24",
                "20:08:59",
            ),
            (
                64.15,
                -21.94,
                0.0,
                "2026-06-21",
                0,
                69.0,
                "02:55:02",
                "13:29:35",
                "+00:03:55",
            ),
        ];
        for (lat, lon, elevation_m, date, hours, delta_t, rise, transit, set) in cases {
            let obs = Observer::new(f64::to_radians(lat), f64::to_radians(lon))
                .unwrap()
                .with_elevation_m(elevation_m)
                .unwrap();
            let offset = FixedOffset::east_opt(hours * 3600).unwrap();
            let day = NaiveDate::parse_from_str(date, "%Y-%m-%d").unwrap();
            let e = sun_events(&obs, day, offset, Algorithm::Spa, delta_t).unwrap();
            let check = |event, expected: &str| {
                let (next_day, hms) = match expected.strip_prefix('+') {
                    Some(rest) => (1, rest),
                    None => (0, expected),
                };
                let local = day.and_time(NaiveTime::parse_from_str(hms, "%H:%M:%S").unwrap())
                    + Duration::days(next_day);
                let want = offset.from_local_datetime(&local).single().unwrap();
                let got = e.get(event).unwrap();
                let off_s = (got - want).num_milliseconds().abs() as f64 / 1000.0;
                // Solar noon: the highest sun, which moves from hour angle 0 by the
                // declination's daily change (up to ~25 s at the equinox); rise and set to
                // 10 s (A.2's own residual: 7 s for the grazing set at 64° N).
                let tolerance = if event == SunEvent::SolarNoon {
                    30.0
                } else {
                    10.0
                };
                assert!(off_s < tolerance, "{date} {event:?}: {got} against {want}");
            };
            check(SunEvent::Sunrise, rise);
            check(SunEvent::SolarNoon, transit);
            check(SunEvent::Sunset, set);
        }
    }

    #[test]
    fn twilights_come_in_order() {
        let obs = Observer::new(39.742476f64.to_radians(), (-105.1786f64).to_radians()).unwrap();
        let offset = FixedOffset::west_opt(7 * 3600).unwrap();
        let date = NaiveDate::from_ymd_opt(2003, 10, 17).unwrap();
        let e = sun_events(&obs, date, offset, Algorithm::Spa, 67.0).unwrap();
        assert!(!e.polar_day && !e.polar_night);
        // The twilights come in order around the day.
        let order = [
            SunEvent::AstronomicalDawn,
            SunEvent::NauticalDawn,
            SunEvent::CivilDawn,
            SunEvent::Sunrise,
            SunEvent::SolarNoon,
            SunEvent::Sunset,
            SunEvent::CivilDusk,
            SunEvent::NauticalDusk,
            SunEvent::AstronomicalDusk,
        ];
        for pair in order.windows(2) {
            assert!(
                e.get(pair[0]).unwrap() < e.get(pair[1]).unwrap(),
                "{pair:?}"
            );
        }
    }

    #[test]
    fn polar_day_and_night_have_no_sunrise() {
        let obs = Observer::new(78.22f64.to_radians(), 15.65f64.to_radians()).unwrap();
        let utc1 = FixedOffset::east_opt(3600).unwrap();
        let june = sun_events(
            &obs,
            NaiveDate::from_ymd_opt(2026, 6, 21).unwrap(),
            utc1,
            Algorithm::Spa,
            69.0,
        )
        .unwrap();
        assert!(june.polar_day && !june.polar_night);
        assert_eq!(june.get(SunEvent::Sunrise), None);
        assert_eq!(june.get(SunEvent::Sunset), None);
        assert!(june.get(SunEvent::SolarNoon).is_some());
        let december = sun_events(
            &obs,
            NaiveDate::from_ymd_opt(2026, 12, 21).unwrap(),
            utc1,
            Algorithm::Spa,
            69.0,
        )
        .unwrap();
        assert!(december.polar_night && !december.polar_day);
        assert_eq!(december.get(SunEvent::Sunrise), None);
        // At 78.2° N on 21 December the centre culminates at about 90 − 78.2 − 23.4 = −11.6°
        // (declination −23.4°): above −12° (nautical twilight happens), below −6° (civil
        // twilight does not).
        assert_eq!(december.get(SunEvent::CivilDawn), None);
        assert!(december.get(SunEvent::NauticalDawn).is_some());
    }
}
