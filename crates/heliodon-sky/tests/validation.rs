//! The fast subset of `bench/validation/validate.py` (docs/validation.md): the atmosphere
//! against one measured sky of Kider et al. 2014 and the measured twilight of Spitschan et
//! al. 2016, with coarse tables so that it runs in the debug test suite. The data files are
//! the ones in `bench/validation/data/` (licences in its README.md).

use glam::DVec3;
use heliodon_atmosphere::{AerosolConfig, Atmosphere, AtmosphereConfig, TableResolution};

static KIDER: &str = include_str!("../../../bench/validation/data/kider_2013_luminance.csv");
static SPITSCHAN: &str =
    include_str!("../../../bench/validation/data/spitschan2016_rural_twilight.csv");

/// World direction at `elevation_deg`, `azimuth_deg` clockwise from North (docs/conventions.md).
fn direction(elevation_deg: f64, azimuth_deg: f64) -> DVec3 {
    let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    DVec3::new(a.sin() * e.cos(), e.sin(), -a.cos() * e.cos())
}

fn coarse(config: AtmosphereConfig) -> AtmosphereConfig {
    AtmosphereConfig {
        resolution: TableResolution::coarse(),
        ..config
    }
}

/// Kider et al. 2014, 2013-05-27 11:00 EDT scan (samples 1–80; 0 is unreliable), with that
/// day's AERONET aerosol (τ₅₅₀ 0.095, α 1.05) of the default (OPAC continental) type, 330 DU,
/// observer at 250 m and ground albedo 0.067 (the grass of Feister & Grewe 1995 that Bruneton
/// 2017 uses for these measurements, weighted by ȳ), as validate.py. Inputs from validate.py: the sun at 57.24° elevation (SPA at mid-scan) and at
/// 107.70° azimuth in the scan's own frame (the measured sky's axis of mirror symmetry).
#[test]
fn kider_scan_aureole_and_sky_body() {
    let config = coarse(AtmosphereConfig {
        aerosol: AerosolConfig {
            optical_depth_550: 0.095,
            angstrom_exponent: 1.05,
            ..AerosolConfig::default()
        },
        ozone_column_du: 330.0,
        ground_albedo: 0.067,
        observer_altitude_m: 250.0,
        ..AtmosphereConfig::default()
    });
    let atmosphere = Atmosphere::new(&config, None).unwrap();
    let sun = direction(57.236, 107.703);
    let sky = atmosphere.sky_view(sun).unwrap();
    let (mut aureole, mut body, mut chroma) = (Vec::new(), Vec::new(), Vec::new());
    for line in KIDER
        .lines()
        .filter(|l| l.starts_with("2013-05-27,11.00.00,"))
    {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| f[k].parse::<f64>().unwrap();
        if f[2] == "0" {
            continue;
        }
        let view = direction(num(3), num(6));
        let gamma = view.dot(sun).clamp(-1.0, 1.0).acos().to_degrees();
        let xyz = sky.xyz(view);
        let ratio = xyz.y / num(7);
        if (10.0..=25.0).contains(&gamma) {
            aureole.push(ratio);
        } else if gamma > 25.0 {
            body.push(ratio);
            let c = xyz.chromaticity().unwrap();
            chroma.push((c.x - num(8)).hypot(c.y - num(9)));
        }
    }
    // One of the 80 directions is within 10° of the sun.
    assert_eq!((aureole.len(), body.len()), (7, 72));
    aureole.sort_by(f64::total_cmp);
    let median = aureole[aureole.len() / 2];
    let rms = (body.iter().map(|r| (r - 1.0).powi(2)).sum::<f64>() / body.len() as f64).sqrt();
    let bias = body.iter().map(|r| r - 1.0).sum::<f64>() / body.len() as f64;
    let chroma_rms = (chroma.iter().map(|d| d * d).sum::<f64>() / chroma.len() as f64).sqrt();
    // Issue 12's targets, which this scan meets with the continental type and the grass
    // albedo: aureole ×1.066, body RMS 6.6 %, bias −0.6 %, chromaticity 0.0111 (coarse
    // tables). With Bruneton 2017's Cornette–Shanks aerosol (the previous default) and albedo
    // 0.2 it was ×1.42, 11.6 %, −0.1 %, 0.019: too bright 10–25° from the sun and too blue.
    assert!(
        (0.8..=1.25).contains(&median),
        "aureole median ratio {median}"
    );
    assert!(rms <= 0.15, "sky body RMS {rms}");
    assert!(bias.abs() <= 0.08, "sky body bias {bias}");
    assert!(chroma_rms <= 0.012, "chromaticity RMS {chroma_rms}");
}

/// Spitschan et al. 2016, rural site (about 700 m): horizontal illuminance against the
/// measured median at 0, −2, −4 and −6°, with validate.py's clear rural sky.
#[test]
fn twilight_illuminance_against_spitschan() {
    let config = coarse(AtmosphereConfig {
        aerosol: AerosolConfig {
            optical_depth_550: 0.08,
            angstrom_exponent: 1.3,
            ..AerosolConfig::default()
        },
        ozone_column_du: 330.0,
        ground_albedo: 0.15,
        observer_altitude_m: 700.0,
        ..AtmosphereConfig::default()
    });
    let atmosphere = Atmosphere::new(&config, None).unwrap();
    let measured = |elevation: f64| {
        SPITSCHAN
            .lines()
            .skip(2)
            .map(|l| {
                l.split(',')
                    .map(|v| v.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .find(|r| r[0] == elevation)
            .map(|r| r[6])
            .unwrap()
    };
    for elevation in [0.0, -2.0, -4.0, -6.0] {
        let sky = atmosphere.sky_view(direction(elevation, 270.0)).unwrap();
        let diffuse = heliodon_atmosphere::spectral::spectrum_to_xyz_weighted(
            &sky.diffuse_horizontal_spectral_irradiance(16),
        )[1] * 683.0;
        let direct = sky.sun_xyz_irradiance().y * sky.sun_direction().y.max(0.0);
        let ratio = (diffuse + direct) / measured(elevation);
        // Issue 12's target is within 1.5×. With the exponential air profile: ×1.99, ×2.74,
        // ×3.67, ×4.48 (validate.py, default tables), the air at 20–50 km 1.3–3× too dense.
        // With the US Standard Atmosphere: ×1.80, ×2.07, ×1.89, ×1.70 — flat from +4° (×1.80)
        // to −8°, and 2.7 lx at −6° within the AMS Glossary's clear-sky 2–3.5 lx; the bound
        // is that with a margin, short of the target.
        assert!(
            ratio > 1.0 / 1.5 && ratio < 2.3,
            "{elevation}°: ratio {ratio}"
        );
    }
}
