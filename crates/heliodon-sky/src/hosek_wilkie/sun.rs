//! The solar radiance function of Hosek & Wilkie 2013 with its limb darkening.

use super::dataset::{dataset, BANDS, LIMB_DARKENING_COEFFS, SUN_SEGMENTS};
use super::{check_turbidity, interpolate_bands, turbidity_levels};
use crate::error::SkyError;

/// The sun seen through the Hosek & Wilkie atmosphere for one sun elevation and turbidity.
///
/// Hosek & Wilkie 2013, "Adding a Solar-Radiance Function to the Hošek–Wilkie Skylight
/// Model", IEEE CG&A 33(3), doi:10.1109/MCG.2013.18: per band and turbidity level the
/// radiance at the centre of the disk is a piecewise cubic in the sun elevation e (radians),
/// with 45 pieces whose breaks lie at `e_k = (π/2) (k/45)³`; within piece k,
/// `L(e) = Σᵢ cᵢ (e − e_k)ⁱ`, i = 0…3. The limb darkening is a quintic in `μ = cos` of the
/// angle on the solar surface, `D(μ) = Σⱼ aⱼ μʲ` with `D(1) = 1`, per band.
#[derive(Clone, Debug)]
pub struct HosekWilkieSun {
    /// Disk-centre radiance per band, W·m⁻²·sr⁻¹·nm⁻¹.
    centre: [f64; BANDS],
    /// Limb-darkening coefficients `aⱼ` per band.
    limb: [[f64; LIMB_DARKENING_COEFFS]; BANDS],
    /// Disk average of the limb darkening per band, `Σⱼ aⱼ 2/(j + 2)`.
    mean_darkening: [f64; BANDS],
    /// Fraction of the disk's area above the horizon.
    visible_fraction: f64,
}

impl HosekWilkieSun {
    /// The sun at elevation `sun_elevation` (radians, of the disk's centre) for `turbidity`
    /// in [1, 10]. Below the horizon the dataset is read at elevation 0 and the radiance is
    /// scaled by the fraction of the disk still above the horizon (zero once the whole disk
    /// has set).
    pub fn new(sun_elevation: f64, turbidity: f64) -> Result<Self, SkyError> {
        check_turbidity(turbidity)?;
        if !sun_elevation.is_finite() {
            return Err(SkyError::Angle {
                name: "sun elevation",
                value_deg: sun_elevation.to_degrees(),
                min_deg: -90.0,
                max_deg: 90.0,
            });
        }
        let data = dataset()?;
        let e = sun_elevation.clamp(0.0, std::f64::consts::FRAC_PI_2);
        // Piece k holds e in [(π/2)(k/45)³, (π/2)((k+1)/45)³).
        let scaled = (e / std::f64::consts::FRAC_PI_2).cbrt() * SUN_SEGMENTS as f64;
        let piece = (scaled.floor() as usize).min(SUN_SEGMENTS - 1);
        let x = e - std::f64::consts::FRAC_PI_2 * (piece as f64 / SUN_SEGMENTS as f64).powi(3);
        let ((t0, t1), tf) = turbidity_levels(turbidity);
        let mut centre = [0.0; BANDS];
        let mut limb = [[0.0; LIMB_DARKENING_COEFFS]; BANDS];
        let mut mean_darkening = [0.0; BANDS];
        for b in 0..BANDS {
            let cubic = |t: usize| {
                data.sun_segment(t, piece, b)
                    .iter()
                    .rev()
                    .fold(0.0, |acc, c| acc * x + c)
            };
            let l = (1.0 - tf) * cubic(t0) + tf * cubic(t1);
            centre[b] = if l.is_finite() { l.max(0.0) } else { 0.0 };
            limb[b].copy_from_slice(data.limb_darkening(b));
            mean_darkening[b] = limb[b]
                .iter()
                .enumerate()
                .map(|(j, a)| a * 2.0 / (j as f64 + 2.0))
                .sum();
        }
        Ok(Self {
            centre,
            limb,
            mean_darkening,
            visible_fraction: visible_fraction(sun_elevation),
        })
    }

    /// Disk-averaged spectral radiance (W·m⁻²·sr⁻¹·nm⁻¹): the centre radiance times the mean
    /// of `D(μ)` over the disk's area, `∫₀¹ D(√(1 − r²)) 2r dr = Σⱼ aⱼ 2/(j + 2)`, times the
    /// fraction of the disk above the horizon. Linear between the bands (both factors are
    /// interpolated, as in [`Self::spectral_radiance_at`]); zero outside 320–720 nm.
    pub fn spectral_radiance(&self, wavelength_nm: f64) -> f64 {
        interpolate_bands(&self.centre, wavelength_nm)
            * interpolate_bands(&self.mean_darkening, wavelength_nm)
            * self.visible_fraction
    }

    /// Spectral radiance (W·m⁻²·sr⁻¹·nm⁻¹) at `fraction_of_disk_radius` r ∈ [0, 1] from the
    /// centre of the unobstructed disk: centre radiance × `D(μ)`, `μ = √(1 − r²)` (the
    /// disk is far, so the angle across it is proportional to the distance on the sphere's
    /// projection). Zero outside the disk (r > 1, r < 0 or NaN) and outside 320–720 nm. The
    /// horizon's occultation of a setting sun is not applied here (only to the average).
    pub fn spectral_radiance_at(&self, wavelength_nm: f64, fraction_of_disk_radius: f64) -> f64 {
        let r = fraction_of_disk_radius;
        if !(0.0..=1.0).contains(&r) {
            return 0.0;
        }
        let mu = (1.0 - r * r).sqrt();
        let Some((b, f)) = super::band_position(wavelength_nm) else {
            return 0.0;
        };
        let hi = (b + 1).min(BANDS - 1);
        let darkening = (0..LIMB_DARKENING_COEFFS)
            .rev()
            .fold(0.0, |acc, j| {
                acc * mu + (1.0 - f) * self.limb[b][j] + f * self.limb[hi][j]
            })
            .max(0.0);
        interpolate_bands(&self.centre, wavelength_nm) * darkening
    }

    /// Fraction of the solar disk's area above the horizon (0 to 1).
    pub fn visible_fraction(&self) -> f64 {
        self.visible_fraction
    }
}

/// Fraction of a uniform disk of angular radius α ([`crate::solar_disk`]) above the horizon
/// when its centre is at elevation e: with `h = e/α` clamped to [−1, 1], the area of the unit
/// disk above the chord at −h is `π/2 + h √(1 − h²) + asin h` (a circular segment), divided
/// by π.
fn visible_fraction(sun_elevation: f64) -> f64 {
    let h = (sun_elevation / crate::solar_disk::mean_angular_radius_rad()).clamp(-1.0, 1.0);
    (std::f64::consts::FRAC_PI_2 + h * (1.0 - h * h).sqrt() + h.asin()) / std::f64::consts::PI
}

/// The Sun's limb darkening in linear Rec.709: the relative RGB radiance at the fraction
/// `r` of the disk's radius, from Hosek & Wilkie's solar radiance function (2013, per band
/// a quintic in μ = cos of the angle on the solar surface, `μ = √(1 − r²)`) for the sun at
/// `sun_elevation_rad` through an atmosphere of `turbidity` (clamped to the model's 1–10),
/// integrated against the CIE 1931 observer. The darkening is the Sun's own, so it shapes
/// the disk of every sky model, each keeping its own disk average (the renderer's sun and
/// the painted disk of a baked sky alike). `None` if the model cannot be built.
pub fn solar_limb_darkening(
    sun_elevation_rad: f64,
    turbidity: f64,
) -> Option<impl Fn(f64) -> [f64; 3] + Sync> {
    let sun = HosekWilkieSun::new(sun_elevation_rad, turbidity.clamp(1.0, 10.0)).ok()?;
    Some(move |r: f64| {
        crate::model::xyz_to_rgb_radiance(crate::model::absolute_xyz_of(|l| {
            sun.spectral_radiance_at(l, r)
        }))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mitsuba 3.9.1 `sunsky` (scalar_spectral, complex_sun = true, sky_scale = 0) at the
    /// centre of the sun, by data/hosek_wilkie/mitsuba_reference.py: (sun elevation °,
    /// turbidity, radiance at 360, 450, 550, 633, 700 nm in W·m⁻²·sr⁻¹·nm⁻¹).
    const MITSUBA_SUN_CENTRE: [(f64, f64, [f64; 5]); 4] = [
        (
            45.0,
            3.0,
            [
                4.448182e+03,
                1.772521e+04,
                2.082446e+04,
                2.044902e+04,
                1.867568e+04,
            ],
        ),
        (
            10.0,
            2.0,
            [
                2.432586e+02,
                5.424340e+03,
                1.195690e+04,
                1.480595e+04,
                1.496983e+04,
            ],
        ),
        (
            70.0,
            6.5,
            [
                5.307779e+03,
                1.791735e+04,
                1.984950e+04,
                1.925722e+04,
                1.757959e+04,
            ],
        ),
        (
            2.0,
            10.0,
            [
                1.807185e-04,
                9.600479e-04,
                1.123710e-02,
                8.122526e-02,
                3.479725e-01,
            ],
        ),
    ];
    const WAVELENGTHS: [f64; 5] = [360.0, 450.0, 550.0, 633.0, 700.0];

    #[test]
    fn centre_radiance_matches_mitsuba() {
        for (elev, t, expected) in MITSUBA_SUN_CENTRE {
            let sun = HosekWilkieSun::new(elev.to_radians(), t).unwrap();
            for (l, e) in WAVELENGTHS.iter().zip(expected) {
                let got = sun.spectral_radiance_at(*l, 0.0);
                // Mitsuba evaluates in f32: 1e-4 relative covers its rounding.
                assert!(
                    (got / e - 1.0).abs() < 1e-4,
                    "e={elev} T={t} λ={l}: {got} vs {e}"
                );
            }
        }
    }

    #[test]
    fn limb_darkening_averages_to_the_disk_radiance() {
        let sun = HosekWilkieSun::new(50f64.to_radians(), 3.0).unwrap();
        for l in [330.0, 420.0, 555.0, 700.0] {
            let centre = sun.spectral_radiance_at(l, 0.0);
            let edge = sun.spectral_radiance_at(l, 0.999);
            assert!(centre > 1.5 * edge, "λ={l}: centre {centre}, edge {edge}");
            // ∫₀¹ L(r) 2r dr by the midpoint rule in u = r² (dA ∝ du).
            let n = 4000;
            let mean = (0..n)
                .map(|i| sun.spectral_radiance_at(l, ((i as f64 + 0.5) / n as f64).sqrt()))
                .sum::<f64>()
                / n as f64;
            let avg = sun.spectral_radiance(l);
            assert!((mean / avg - 1.0).abs() < 1e-5, "λ={l}: {mean} vs {avg}");
            // The Sun's limb darkening in the visible follows roughly a linear law
            // 1 − u (1 − μ) with u ≈ 0.5–0.9, whose disk mean is 1 − u/3 ≈ 0.7–0.83.
            assert!((0.65..0.9).contains(&(avg / centre)), "{}", avg / centre);
        }
        assert_eq!(sun.spectral_radiance_at(550.0, 1.01), 0.0);
        assert_eq!(sun.spectral_radiance_at(550.0, f64::NAN), 0.0);
    }

    #[test]
    fn direct_irradiance_is_a_plausible_fraction_of_astm_g173() {
        // ASTM G173-03 direct + circumsolar, integrated 320–720 nm with the trapezoidal rule
        // from /work/shared/data/astm_g173_solar_spectra.csv: 427.15 W/m². Its conditions
        // (air mass 1.5, i.e. sun elevation 41.81°, aerosol optical depth 0.084 at 500 nm)
        // correspond to a turbidity of about 2 (Preetham 1999's β = 0.04608 T − 0.04586).
        // The dataset gives 362 W/m² (0.85 of G173) at T = 2, 367 at T = 1, 353 at T = 3;
        // part of the gap is G173's circumsolar ring (2.5° half-angle), the rest is the
        // dataset's own (Mitsuba, evaluating the same numbers, agrees with us to 1e-5).
        let omega = crate::solar_disk::mean_solid_angle_sr();
        let irradiance = |t: f64| {
            let sun = HosekWilkieSun::new(41.81f64.to_radians(), t).unwrap();
            let n = 400;
            (0..=n)
                .map(|i| {
                    let w = if i == 0 || i == n { 0.5 } else { 1.0 };
                    w * sun.spectral_radiance(320.0 + i as f64) * omega
                })
                .sum::<f64>()
        };
        let e2 = irradiance(2.0);
        assert!((0.8..0.9).contains(&(e2 / 427.15)), "{e2} W/m²");
        assert!(irradiance(1.0) > e2 && e2 > irradiance(3.0));
    }

    #[test]
    fn a_setting_sun_fades_with_its_visible_area() {
        let alpha = crate::solar_disk::mean_angular_radius_rad();
        assert_eq!(visible_fraction(alpha), 1.0);
        assert_eq!(visible_fraction(-alpha), 0.0);
        assert!((visible_fraction(0.0) - 0.5).abs() < 1e-12);
        let below = HosekWilkieSun::new(-0.01, 3.0).unwrap();
        assert_eq!(below.spectral_radiance(550.0), 0.0);
        let at = HosekWilkieSun::new(0.0, 3.0).unwrap();
        let just_below = HosekWilkieSun::new(-1e-6, 3.0).unwrap();
        let a = at.spectral_radiance(650.0);
        assert!(a > 0.0 && (just_below.spectral_radiance(650.0) / a - 1.0).abs() < 1e-3);
    }
}
