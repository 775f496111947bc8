//! heliodon's side of the validation suite (`bench/validation/validate.py`): reads commands
//! on stdin, one per line, and answers each on one line of stdout.
//!
//! ```text
//! model NAME T ALB    use the analytic model NAME (preetham, hosek) at turbidity T and
//!                     ground albedo ALB instead of the atmosphere (only `sun` and `dir`)
//! atm key=value ...   configure (tau550, alpha, ssa, g, ozone_du, pwat (cm), albedo, altitude_m,
//!                     aerosol=continental|urban|maritime|desert (ω and phase) or cs (Bruneton 2017),
//!                     albedo_spectrum=A1:…:A48 (the ground's albedo on the grid),
//!                     air=us76|exp, ms=similarity|isotropic, res=default|coarse, and the table sizes tmu talt tsteps msmu
//!                     msalt msdir mssteps saz sel ssteps); answers "atm <build seconds>"
//! sun ELEV AZ         build the sky view for the sun at elevation ELEV and azimuth AZ
//!                     (degrees, clockwise from North); answers "sun <build seconds>"
//! dir ELEV AZ         answers "dir Y x y L450 L550 L650": luminance (cd/m², CIE 1931 over
//!                     360–720 nm as the Kider reduction), chromaticity, spectral radiance
//!                     (W·m⁻²·sr⁻¹·nm⁻¹)
//! spec ELEV AZ        answers "spec" and the 48 spectral radiances of the grid
//! irr                 answers "irr DNI_lux DHI_lux GHI_lux DNI_W DHI_W" (W·m⁻² over 360–830 nm)
//! dnispec             answers "dnispec" and the 48 direct normal spectral irradiances
//! sunt                answers "sunt" and the 48 transmittances to the sun
//! tau                 answers "tau" and 3 × 48 vertical optical depths (Rayleigh, aerosol
//!                     extinction, ozone) of the configured atmosphere
//! etr                 answers "etr" and the 48 extraterrestrial irradiances of the grid
//! phase               answers "phase ω cs g" or "phase ω dhg w g1 g2": the aerosol
//!                     single-scattering albedo and phase function of the atmosphere
//! turbidity TAU ALPHA answers "turbidity T": Preetham's turbidity of that aerosol
//! speed N             answers "speed <evaluations per second>" of N luminance look-ups
//! ```
//!
//! Run: `cargo run --release -p heliodon-sky --example validation_eval`.

use std::io::{BufRead, Write};
use std::time::Instant;

use glam::DVec3;
use heliodon_atmosphere::spectral::{wavelength_nm, WAVELENGTH_COUNT};
use heliodon_atmosphere::{
    AerosolConfig, AerosolPhase, AerosolType, AirProfile, Atmosphere, AtmosphereConfig,
    MultipleScattering, SkyView, TableResolution,
};
use heliodon_color::cie1931_2deg;
use heliodon_sky::{SkyModel, SkyModelKind, SkyParams};

fn direction(elevation_deg: f64, azimuth_deg: f64) -> DVec3 {
    let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    DVec3::new(a.sin() * e.cos(), e.sin(), -a.cos() * e.cos())
}

/// CIE 1931 XYZ (×683) of a sampled spectrum over 360–720 nm, 1 nm trapezoids of its linear
/// interpolant: the reduction the Kider data went through.
fn xyz_360_720(s: &[f64; WAVELENGTH_COUNT]) -> [f64; 3] {
    let cmf = cie1931_2deg();
    let mut out = [0.0; 3];
    for l in 360..=720 {
        let w = if l == 360 || l == 720 { 0.5 } else { 1.0 };
        let x = (l - 360) as f64 / 10.0;
        let i = (x as usize).min(WAVELENGTH_COUNT - 2);
        let t = x - i as f64;
        let v = s[i] + t * (s[i + 1] - s[i]);
        let c = cmf.at(l as f64);
        for k in 0..3 {
            out[k] += 683.0 * w * v * c[k];
        }
    }
    out
}

fn parse_config(words: &[&str]) -> Result<AtmosphereConfig, String> {
    let mut c = AtmosphereConfig::default();
    for w in words {
        let (k, v) = w.split_once('=').ok_or(format!("{w}: not key=value"))?;
        if k == "air" {
            c.air_profile = match v {
                "us76" => AirProfile::UsStandard1976,
                "exp" => AirProfile::Exponential,
                _ => return Err(format!("air={v}")),
            };
            continue;
        }
        if k == "aerosol" && v == "cs" {
            // Bruneton 2017's Cornette–Shanks aerosol, keeping τ₅₅₀ and α.
            c.aerosol = AerosolConfig {
                optical_depth_550: c.aerosol.optical_depth_550,
                angstrom_exponent: c.aerosol.angstrom_exponent,
                ..AerosolConfig::bruneton_2017()
            };
            continue;
        }
        if k == "aerosol" {
            let kind = AerosolType::from_name(v).ok_or(format!("aerosol={v}"))?;
            let (ssa, _, phase) = kind.optics();
            c.aerosol.single_scattering_albedo = ssa;
            c.aerosol.phase = phase;
            continue;
        }
        if k == "albedo_spectrum" {
            let values: Vec<f64> = v
                .split(':')
                .map(|x| {
                    x.parse::<f64>()
                        .map_err(|_| format!("albedo_spectrum: {x}"))
                })
                .collect::<Result<_, _>>()?;
            let spectrum: [f64; WAVELENGTH_COUNT] = values
                .try_into()
                .map_err(|_| format!("albedo_spectrum: {WAVELENGTH_COUNT} values wanted"))?;
            c.ground_albedo_spectrum = Some(spectrum);
            continue;
        }
        if k == "ms" {
            c.multiple_scattering = match v {
                "similarity" => MultipleScattering::Similarity,
                "isotropic" => MultipleScattering::Isotropic,
                _ => return Err(format!("ms={v}")),
            };
            continue;
        }
        if k == "res" {
            c.resolution = match v {
                "default" => TableResolution::default(),
                "coarse" => TableResolution::coarse(),
                _ => return Err(format!("res={v}")),
            };
            continue;
        }
        let x: f64 = v.parse().map_err(|_| format!("{w}: not a number"))?;
        let r = &mut c.resolution;
        match k {
            "tmu" => r.transmittance_mu = x as usize,
            "talt" => r.transmittance_altitude = x as usize,
            "tsteps" => r.transmittance_steps = x as usize,
            "msmu" => r.multiple_scattering_mu = x as usize,
            "msalt" => r.multiple_scattering_altitude = x as usize,
            "msdir" => r.multiple_scattering_directions = x as usize,
            "mssteps" => r.multiple_scattering_steps = x as usize,
            "saz" => r.sky_azimuth = x as usize,
            "sel" => r.sky_elevation = x as usize,
            "ssteps" => r.sky_steps = x as usize,
            "tau550" => c.aerosol.optical_depth_550 = x,
            "alpha" => c.aerosol.angstrom_exponent = x,
            "ssa" => c.aerosol.single_scattering_albedo = x,
            "g" => c.aerosol.asymmetry = x,
            "ozone_du" => c.ozone_column_du = x,
            "pwat" => c.precipitable_water_cm = x,
            "albedo" => c.ground_albedo = x,
            "altitude_m" => c.observer_altitude_m = x,
            _ => return Err(format!("unknown key {k}")),
        }
    }
    Ok(c)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout());
    let mut atmosphere: Option<Atmosphere> = None;
    let mut sky: Option<SkyView> = None;
    let mut analytic: Option<(SkyModelKind, f64, f64)> = None;
    let mut analytic_sky: Option<Box<dyn SkyModel>> = None;
    for line in stdin.lock().lines() {
        let line = line?;
        let words: Vec<&str> = line.split_whitespace().collect();
        let num = |k: usize| -> Result<f64, String> {
            words
                .get(k)
                .ok_or(format!("{line}: missing argument"))?
                .parse::<f64>()
                .map_err(|e| format!("{line}: {e}"))
        };
        match words.first().copied() {
            None => continue,
            Some("model") => {
                let kind: SkyModelKind = words.get(1).ok_or("model NAME")?.parse()?;
                analytic = Some((kind, num(2)?, num(3)?));
                writeln!(out, "model")?;
            }
            Some("atm") => {
                analytic = None;
                let t = Instant::now();
                atmosphere = Some(Atmosphere::new(&parse_config(&words[1..])?, None)?);
                sky = None;
                writeln!(out, "atm {:.4}", t.elapsed().as_secs_f64())?;
            }
            Some("tau") => {
                let a = atmosphere.as_ref().ok_or("tau before atm")?;
                let text: Vec<String> = a
                    .vertical_optical_depths()
                    .iter()
                    .flatten()
                    .map(|x| format!("{x:.6e}"))
                    .collect();
                writeln!(out, "tau {}", text.join(" "))?;
            }
            Some("phase") => {
                let a = atmosphere.as_ref().ok_or("phase before atm")?;
                let aerosol = &a.config().aerosol;
                match aerosol.phase {
                    AerosolPhase::CornetteShanks => writeln!(
                        out,
                        "phase {} cs {}",
                        aerosol.single_scattering_albedo, aerosol.asymmetry
                    )?,
                    AerosolPhase::DoubleHenyeyGreenstein {
                        weight,
                        g_forward,
                        g_backward,
                    } => writeln!(
                        out,
                        "phase {} dhg {weight} {g_forward} {g_backward}",
                        aerosol.single_scattering_albedo
                    )?,
                }
            }
            Some("turbidity") => {
                let haze = heliodon_sky::haze::Haze::from_optical_depth(num(1)?, num(2)?)?;
                writeln!(out, "turbidity {}", haze.preetham_turbidity())?;
            }
            Some("etr") => {
                let e =
                    heliodon_atmosphere::solar_spectrum::astm_g173()?.extraterrestrial_on_grid();
                let text: Vec<String> = e.iter().map(|x| format!("{x:.6e}")).collect();
                writeln!(out, "etr {}", text.join(" "))?;
            }
            Some("sun") if analytic.is_some() => {
                let (kind, turbidity, ground_albedo) = analytic.ok_or("no model")?;
                let params = SkyParams {
                    sun_direction: direction(num(1)?, num(2)?),
                    turbidity,
                    ground_albedo,
                };
                analytic_sky = Some(kind.build(&params)?);
                writeln!(out, "sun 0")?;
            }
            Some("dir") if analytic.is_some() => {
                let s = analytic_sky.as_ref().ok_or("dir before sun")?;
                let v = direction(num(1)?, num(2)?);
                let xyz = s.xyz(v);
                let sum = xyz.x + xyz.y + xyz.z;
                writeln!(
                    out,
                    "dir {:.6e} {:.6} {:.6} {:.6e} {:.6e} {:.6e}",
                    xyz.y,
                    xyz.x / sum,
                    xyz.y / sum,
                    s.spectral_radiance(v, 450.0),
                    s.spectral_radiance(v, 550.0),
                    s.spectral_radiance(v, 650.0)
                )?;
            }
            Some("sun") => {
                let a = atmosphere.as_ref().ok_or("sun before atm")?;
                let t = Instant::now();
                sky = Some(a.sky_view(direction(num(1)?, num(2)?))?);
                writeln!(out, "sun {:.4}", t.elapsed().as_secs_f64())?;
            }
            Some(cmd) => {
                let s = sky.as_ref().ok_or("query before sun")?;
                match cmd {
                    "dir" => {
                        let v = direction(num(1)?, num(2)?);
                        let xyz = xyz_360_720(&s.spectral_radiance_samples(v));
                        let sum = xyz[0] + xyz[1] + xyz[2];
                        writeln!(
                            out,
                            "dir {:.6e} {:.6} {:.6} {:.6e} {:.6e} {:.6e}",
                            xyz[1],
                            xyz[0] / sum,
                            xyz[1] / sum,
                            s.spectral_radiance(v, 450.0),
                            s.spectral_radiance(v, 550.0),
                            s.spectral_radiance(v, 650.0)
                        )?;
                    }
                    "spec" => {
                        let v = s.spectral_radiance_samples(direction(num(1)?, num(2)?));
                        let text: Vec<String> = v.iter().map(|x| format!("{x:.6e}")).collect();
                        writeln!(out, "spec {}", text.join(" "))?;
                    }
                    "irr" => {
                        let dhi = s.diffuse_horizontal_spectral_irradiance(64);
                        let dhi_xyz = heliodon_atmosphere::spectral::spectrum_to_xyz_weighted(&dhi);
                        let dni_lux = s.sun_xyz_irradiance().y;
                        let dhi_lux = 683.0 * dhi_xyz[1];
                        let sin_e = s.sun_direction().y.max(0.0);
                        let dni_w = s.direct_normal_irradiance_w_m2(360.0, 830.0);
                        let dhi_w: f64 = (0..WAVELENGTH_COUNT)
                            .map(|i| {
                                let w = if i == 0 || i + 1 == WAVELENGTH_COUNT {
                                    5.0
                                } else {
                                    10.0
                                };
                                w * dhi[i]
                            })
                            .sum();
                        writeln!(
                            out,
                            "irr {:.6e} {:.6e} {:.6e} {:.6e} {:.6e}",
                            dni_lux,
                            dhi_lux,
                            dni_lux * sin_e + dhi_lux,
                            dni_w,
                            dhi_w
                        )?;
                    }
                    "sunt" => {
                        let text: Vec<String> = s
                            .sun_transmittance()
                            .iter()
                            .map(|t| format!("{t:.6e}"))
                            .collect();
                        writeln!(out, "sunt {}", text.join(" "))?;
                    }
                    "dnispec" => {
                        let text: Vec<String> = (0..WAVELENGTH_COUNT)
                            .map(|i| format!("{:.6e}", s.sun_spectral_irradiance(wavelength_nm(i))))
                            .collect();
                        writeln!(out, "dnispec {}", text.join(" "))?;
                    }
                    "speed" => {
                        let n = num(1)? as usize;
                        let t = Instant::now();
                        let mut acc = 0.0;
                        for k in 0..n {
                            let f = (k as f64 + 0.5) / n as f64;
                            let (z, a) = (f * 1.5, f * 6283.0);
                            let v = DVec3::new(z.sin() * a.sin(), z.cos(), -z.sin() * a.cos());
                            acc += s.xyz(v).y;
                        }
                        let dt = t.elapsed().as_secs_f64();
                        writeln!(out, "speed {:.4e} {acc:.3e}", n as f64 / dt)?;
                    }
                    _ => return Err(format!("unknown command {cmd}").into()),
                }
            }
        }
        out.flush()?;
    }
    Ok(())
}
