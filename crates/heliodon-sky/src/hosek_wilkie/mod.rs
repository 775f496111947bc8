//! Hosek & Wilkie 2012, "An Analytic Model for Full Spectral Sky-Dome Radiance", ACM TOG
//! 31(4) 95, doi:10.1145/2185520.2185591, with the solar radiance of Hosek & Wilkie 2013,
//! "Adding a Solar-Radiance Function to the Hošek–Wilkie Skylight Model", IEEE CG&A 33(3),
//! pp. 44–52, doi:10.1109/MCG.2013.18.
//!
//! | parameter | unit | range | default |
//! | --- | --- | --- | --- |
//! | turbidity T | – | [1, 10]; linear between the integer levels | 3 (CLI) |
//! | ground albedo a | – | [0, 1]; linear between the fits for 0 and 1 | 0 |
//! | sun elevation e | rad | fitted for [0, π/2]; below the horizon see the guards | – |
//! | wavelength λ | nm | 11 bands 320, 360, …, 720; linear between them, zero outside | – |
//!
//! * [`HosekWilkieSky`]: per band, the extended Perez formula (2012 eq. 9/10)
//!   `F(θ, γ) = (1 + A e^{B/(cos θ + 0.01)}) (C + D e^{Eγ} + F cos²γ + G χ(H, γ) + I √cos θ)`
//!   with `χ(g, α) = (1 + cos²α) / (1 + g² − 2g cos α)^{3/2}`, times the mean radiance L_M,
//!   `L = F · L_M`. Each of A…I and L_M is a quintic Bézier (2012 §5, eq. 11) in
//!   `x = (e / (π/2))^{1/3}` over 6 control points, linear in T and in a.
//! * [`HosekWilkieSun`]: the 2013 solar radiance, a piecewise cubic in e per band and
//!   turbidity, with the quintic limb darkening in μ; [`SkyModel::sun_spectral_radiance`] is
//!   its disk average, [`HosekWilkieSky::sun_spectral_radiance_at`] the value across the disk.
//!
//! # Data and units
//! The coefficients are Hosek & Wilkie's spectral datasets (BSD-3-Clause,
//! `data/hosek_wilkie/LICENSE`), taken bit for bit from the copy that ships with Mitsuba 3 by
//! `data/hosek_wilkie/extract.py` (format and axes in that folder's README.md), about 265 kB in
//! all, embedded with `include_bytes!` and checked once on first use. Radiances are in
//! W·m⁻²·sr⁻¹·nm⁻¹: the sun's disk-averaged radiance × [`crate::solar_disk`]'s solid angle,
//! integrated over 320–720 nm at air mass 1.5 and T = 2, is within 10 % of ASTM G173's
//! direct spectrum (427 W/m²; a test checks it).
//!
//! # Colour
//! The spectrum between two bands is linear, so XYZ is linear in the 11 band radiances:
//! `XYZ = Σ_b L_b W_b` with `W_b = 683 ∫ h_b(λ) x̄(λ) dλ`, `h_b` the hat function of band b, on
//! the same 1 nm trapezoidal grid as [`crate::model::absolute_xyz_of`]. The model computes
//! `W_b` (and their Rec.709 images) once per instance, so `xyz` and `rgb_radiance` cost 11
//! band evaluations and no spectral integral, and equal the full spectral integration to
//! rounding (a test checks 1e-9). The datasets' separate RGB fit is not used: it is a fit of
//! its own (Mitsuba's `scalar_rgb` uses it) and differs from the projected spectrum by up to
//! 1.7 % in luminance and 4.8 % per channel on the test's 20 directions; one spectral source
//! keeps spectral, XYZ and RGB consistent. The spectral evaluation itself agrees with
//! Mitsuba's `scalar_spectral` sunsky to 7e-6 (its f32 rounding), the sun to 1.3e-5. Because the spectrum is zero above 720 nm, X lacks the 720–830 nm tail of
//! x̄ (about 0.4 % of ∫x̄ for a flat spectrum; Y about 0.2 %).
//!
//! # Known failures and the guards against them
//! * **Sun below the horizon.** The fit stops at e = 0 (and Mitsuba's sunsky goes black
//!   there). heliodon keeps the sky continuous: for −18° < e < 0 it evaluates the fit at
//!   e = 0 and scales it by `10^{e/2.5°} (1 + e/18°)`, a decade per 2.5° of depression, the
//!   rough rate at which the twilight zenith luminance falls (about 10³ cd/m² at sunset,
//!   a few cd/m² at −6°, ~10⁻² at −12°); the last factor brings it to exactly 0 at −18°
//!   (astronomical twilight). The coefficients (hence the colour) stay those of e = 0 while
//!   γ is measured to the true, depressed sun, so the glow follows the sun down: a
//!   continuity guard, not a twilight model (that is the physical atmosphere's job). The
//!   fit's variable `x = (e/90°)^{1/3}` makes the sky steep near e = 0 (2.5 % between 0.01°
//!   and 0°) but continuous.
//!   The sun is read at e = 0 and scaled by the fraction of its disk above the horizon,
//!   so it is black once the whole disk has set.
//! * **Negative lobes.** The Perez fit can dip below zero for some bands near the horizon at
//!   low sun and the sun polynomial at low elevation: each band radiance is clamped at 0
//!   (and a non-finite value set to 0) before wavelength interpolation, so spectral, XYZ and
//!   RGB never go negative; RGB outside the Rec.709 gamut is clipped at 0 (trait contract).
//! * **Horizon.** `cos θ` enters as `cos θ + 0.01` in the exponent (B < 0, so the term
//!   tends to 0) and as `√cos θ`, both finite at θ = 90°; views below the horizon are 0.
//! * **Parameters.** T outside [1, 10] or NaN: [`SkyError::Turbidity`]; albedo outside
//!   [0, 1] or NaN: [`SkyError::GroundAlbedo`].

mod dataset;
mod sky;
mod sun;

pub use dataset::BANDS;
pub use sky::{twilight_factor, HosekWilkieSky, TWILIGHT_DEGREES_PER_DECADE, TWILIGHT_END_DEG};
pub use sun::{solar_limb_darkening, HosekWilkieSun};

use crate::error::SkyError;
#[cfg(doc)]
use crate::model::SkyModel;

/// Smallest turbidity of the fit.
pub const MIN_TURBIDITY: f64 = 1.0;
/// Largest turbidity of the fit.
pub const MAX_TURBIDITY: f64 = 10.0;
/// Wavelength of the first band, nm.
pub const FIRST_BAND_NM: f64 = 320.0;
/// Spacing of the bands, nm.
pub const BAND_STEP_NM: f64 = 40.0;

pub(crate) fn check_turbidity(turbidity: f64) -> Result<(), SkyError> {
    if (MIN_TURBIDITY..=MAX_TURBIDITY).contains(&turbidity) {
        Ok(())
    } else {
        Err(SkyError::Turbidity {
            model: "hosek",
            turbidity,
            min: MIN_TURBIDITY,
            max: MAX_TURBIDITY,
        })
    }
}

pub(crate) fn check_albedo(albedo: f64) -> Result<(), SkyError> {
    if (0.0..=1.0).contains(&albedo) {
        Ok(())
    } else {
        Err(SkyError::GroundAlbedo(albedo))
    }
}

/// The two turbidity levels (0-based indices of T = 1…10) around `turbidity` and the weight
/// of the upper one.
fn turbidity_levels(turbidity: f64) -> ((usize, usize), f64) {
    let lower = (turbidity.floor() - 1.0).clamp(0.0, 8.0);
    (
        (lower as usize, lower as usize + 1),
        turbidity - 1.0 - lower,
    )
}

/// Band index and weight of the next band for `wavelength_nm`, or `None` outside 320–720 nm.
fn band_position(wavelength_nm: f64) -> Option<(usize, f64)> {
    let x = (wavelength_nm - FIRST_BAND_NM) / BAND_STEP_NM;
    if !(0.0..=(BANDS - 1) as f64).contains(&x) {
        return None;
    }
    let b = (x.floor() as usize).min(BANDS - 2);
    Some((b, x - b as f64))
}

/// Linear interpolation of per-band values at `wavelength_nm`; zero outside 320–720 nm.
fn interpolate_bands(values: &[f64; BANDS], wavelength_nm: f64) -> f64 {
    match band_position(wavelength_nm) {
        Some((b, f)) => (1.0 - f) * values[b] + f * values[b + 1],
        None => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_interpolate_linearly_and_vanish_outside() {
        let v: [f64; BANDS] = std::array::from_fn(|b| b as f64);
        assert_eq!(interpolate_bands(&v, 320.0), 0.0);
        assert_eq!(interpolate_bands(&v, 720.0), 10.0);
        assert!((interpolate_bands(&v, 550.0) - 5.75).abs() < 1e-12);
        assert_eq!(interpolate_bands(&v, 319.9), 0.0);
        assert_eq!(interpolate_bands(&v, 720.1), 0.0);
        assert_eq!(interpolate_bands(&v, f64::NAN), 0.0);
    }

    #[test]
    fn turbidity_levels_bracket_the_value() {
        assert_eq!(turbidity_levels(1.0), ((0, 1), 0.0));
        assert_eq!(turbidity_levels(3.25), ((2, 3), 0.25));
        assert_eq!(turbidity_levels(10.0), ((8, 9), 1.0));
    }
}
