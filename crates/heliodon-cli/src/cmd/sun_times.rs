//! `heliodon sun times`: the named moments of a date at a place.

use chrono::SubsecRound;
use heliodon::place::{parse_date, parse_utc_offset};
use heliodon::{Place, SunEvent};
use serde_json::{json, Map, Value};

use crate::cli::SunTimesArgs;
use crate::report::{facade, print_json};

pub fn run(args: &SunTimesArgs) -> anyhow::Result<()> {
    let mut place = Place::new(args.lat, args.lon)
        .and_then(|p| p.with_elevation_m(args.elevation))
        .map_err(facade)?;
    if let Some(offset) = &args.utc_offset {
        place = place.with_utc_offset(parse_utc_offset(offset).map_err(facade)?);
    }
    let date = parse_date(&args.date).map_err(facade)?;
    let times = place.sun_times(date).map_err(facade)?;
    if args.json {
        let mut report = Map::new();
        for event in SunEvent::ALL {
            let value = times
                .get(event)
                .map_or(Value::Null, |t| json!(t.round_subsecs(0).to_rfc3339()));
            report.insert(event.name().into(), value);
        }
        report.insert("polar_day".into(), json!(times.polar_day));
        report.insert("polar_night".into(), json!(times.polar_night));
        return print_json(&Value::Object(report));
    }
    println!("{} on {date}:", place.describe());
    for event in SunEvent::ALL {
        let when = times.get(event).map_or_else(
            || "—".to_string(),
            |t| {
                t.round_subsecs(0)
                    .format("%Y-%m-%d %H:%M:%S %:z")
                    .to_string()
            },
        );
        println!("  {:<18} {when}", event.name());
    }
    if times.polar_day {
        println!("  polar day: the sun does not set");
    }
    if times.polar_night {
        println!("  polar night: the sun does not rise");
    }
    Ok(())
}
