//! Rayleigh scattering by the air molecules.
//!
//! | quantity | unit | value |
//! | --- | --- | --- |
//! | number density of standard air at sea level, `N_s` | m⁻³ | 2.547 43 × 10²⁵ (288.15 K, 1013.25 hPa) |
//! | density profile | – | `exp(−h / H_R)` |
//! | scale height `H_R` (default) | m | 8434.5 = R T₀ / (M g₀) |
//!
//! The cross-section per molecule is the classical one (Bucholtz 1995, *Rayleigh-scattering
//! calculations for the terrestrial atmosphere*, Appl. Opt. 34(15), eq. 2; Bodhaine et al.
//! 1999, J. Atmos. Ocean. Tech. 16, eq. 2):
//!
//! `σ(λ) = 24π³ (n²−1)² / (λ⁴ N_s² (n²+2)²) · F(λ)`, `F = (6+3ρ)/(6−7ρ)`,
//!
//! with `n` the refractive index of standard air (Peck & Reeder 1972, as Bucholtz 1995 eq. 4)
//! and `F` the King correction factor for the depolarisation ρ of air (Bates 1984, as
//! Bodhaine et al. 1999 eq. 23). With `n` constant and `F = 1` it is the lecture's λ⁻⁴ law.
//!
//! The default scale height is the isothermal one at the US Standard Atmosphere 1976 sea
//! level (T₀ = 288.15 K, M = 28.9644 g/mol, g₀ = 9.80665 m/s²), which makes the column
//! `N_s H_R` equal to the standard column `p₀ / (m g₀)` = 2.148 × 10²⁹ m⁻² and so reproduces
//! Bucholtz's optical depths; Bruneton 2017 uses 8000 m (5 % less column).

use std::f64::consts::PI;

/// Number density of standard air (288.15 K, 1013.25 hPa), molecules per m³
/// (Bucholtz 1995, after eq. 2: 2.547 43 × 10¹⁹ cm⁻³).
pub const SEA_LEVEL_NUMBER_DENSITY_M3: f64 = 2.547_43e25;

/// Isothermal scale height R T₀ / (M g₀) of the US Standard Atmosphere 1976 sea level, m
/// (8.314 462 × 288.15 / (0.028 964 4 × 9.806 65)).
pub const DEFAULT_SCALE_HEIGHT_M: f64 = 8_434.5;

/// `n − 1` of standard air (15 °C, 1013.25 hPa, 300 ppm CO₂) at `wavelength_nm` (vacuum),
/// Peck & Reeder 1972, J. Opt. Soc. Am. 62, 958, as Bucholtz 1995 eq. 4:
/// `(n − 1) 10⁸ = 8060.51 + 2 480 990 / (132.274 − σ²) + 17 455.7 / (39.329 57 − σ²)`,
/// `σ = 1/λ` in µm⁻¹.
pub fn refractivity(wavelength_nm: f64) -> f64 {
    let s2 = (1000.0 / wavelength_nm).powi(2);
    (8060.51 + 2_480_990.0 / (132.274 - s2) + 17_455.7 / (39.329_57 - s2)) * 1e-8
}

/// King correction factor `F = (6 + 3ρ)/(6 − 7ρ)` of air, as the volume-weighted mean of its
/// gases (Bodhaine et al. 1999 eq. 23, from Bates 1984): `F(N₂) = 1.034 + 3.17×10⁻⁴ λ⁻²`,
/// `F(O₂) = 1.096 + 1.385×10⁻³ λ⁻² + 1.448×10⁻⁴ λ⁻⁴` (λ in µm), `F(Ar) = 1`, `F(CO₂) = 1.15`,
/// with 78.084 % N₂, 20.946 % O₂, 0.934 % Ar and 0.036 % CO₂.
pub fn king_factor(wavelength_nm: f64) -> f64 {
    let l2 = (wavelength_nm / 1000.0).powi(2);
    let f_n2 = 1.034 + 3.17e-4 / l2;
    let f_o2 = 1.096 + 1.385e-3 / l2 + 1.448e-4 / (l2 * l2);
    (78.084 * f_n2 + 20.946 * f_o2 + 0.934 + 0.036 * 1.15) / (78.084 + 20.946 + 0.934 + 0.036)
}

/// Rayleigh scattering cross-section of one air molecule (m²) at `wavelength_nm`
/// (Bucholtz 1995 eq. 2, see the module documentation).
pub fn cross_section_m2(wavelength_nm: f64) -> f64 {
    let n = 1.0 + refractivity(wavelength_nm);
    let n2 = n * n;
    let lambda_m = wavelength_nm * 1e-9;
    let ns = SEA_LEVEL_NUMBER_DENSITY_M3;
    24.0 * PI.powi(3) * (n2 - 1.0).powi(2) / (lambda_m.powi(4) * ns * ns * (n2 + 2.0).powi(2))
        * king_factor(wavelength_nm)
}

/// Layers of the US Standard Atmosphere 1976 (NOAA/NASA/USAF, Table 4; geopotential base
/// altitude km, base temperature K, lapse rate K/km), up to 84.852 km (86 km geometric).
const US76_LAYERS: [(f64, f64, f64); 7] = [
    (0.0, 288.15, -6.5),
    (11.0, 216.65, 0.0),
    (20.0, 216.65, 1.0),
    (32.0, 228.65, 2.8),
    (47.0, 270.65, 0.0),
    (51.0, 270.65, -2.8),
    (71.0, 214.65, -2.0),
];

/// `g₀ M₀ / R*` of the US Standard Atmosphere 1976, K per km of geopotential altitude
/// (9.806 65 × 28.964 4 / 8.314 32).
const US76_HYDROSTATIC_K_PER_KM: f64 = 9.806_65 * 28.964_4 / 8.314_32;

/// Effective Earth radius of the US Standard Atmosphere 1976's geopotential altitude, km.
const US76_EARTH_RADIUS_KM: f64 = 6356.766;

/// Air density relative to sea level in the US Standard Atmosphere 1976 at the geometric
/// `altitude_m` (≥ 0): `ρ/ρ₀ = (P/P₀)(T₀/T)` with, in each layer of lapse rate `L` from
/// `(H_b, T_b, P_b)`, `P = P_b (T_b/T)^{g₀M₀/(R*L)}` or, isothermal, `P = P_b e^{−g₀M₀(H−H_b)/(R*T_b)}`
/// (US76 eq. 33a, 33b), `H` the geopotential altitude (eq. 18). Above 86 km the last layer's
/// isothermal fall goes on (the densities there are below 10⁻⁵).
///
/// The exponential profile with the sea-level scale height puts 1.3× too much air at 20 km,
/// 2.3× at 35 km and 3.2× at 50 km — the air that lights the twilight sky.
pub fn us_standard_1976_relative_density(altitude_m: f64) -> f64 {
    let z = altitude_m.max(0.0) * 1e-3;
    let h = US76_EARTH_RADIUS_KM * z / (US76_EARTH_RADIUS_KM + z);
    let t0 = US76_LAYERS[0].1;
    let mut ln_p = 0.0; // ln(P/P₀) at the current layer's base
    for (k, &(hb, tb, lapse)) in US76_LAYERS.iter().enumerate() {
        let top = US76_LAYERS.get(k + 1).map_or(f64::INFINITY, |l| l.0);
        let hh = h.min(top) - hb;
        let t = tb + lapse * hh;
        let d_ln_p = if lapse == 0.0 {
            -US76_HYDROSTATIC_K_PER_KM * hh / tb
        } else {
            US76_HYDROSTATIC_K_PER_KM / lapse * (tb / t).ln()
        };
        if h <= top {
            return (ln_p + d_ln_p).exp() * t0 / t;
        }
        ln_p += d_ln_p;
    }
    unreachable!("the last layer has no top")
}

/// Rayleigh phase function `p(θ) = 3/(16π) (1 + cos²θ)` (sr⁻¹, normalised over the sphere),
/// for the cosine of the scattering angle (Bruneton 2017, *A Qualitative and Quantitative
/// Evaluation of 8 Clear Sky Models*, §2 / Chandrasekhar 1960, without the small
/// depolarisation term).
pub fn phase(cos_theta: f64) -> f64 {
    3.0 / (16.0 * PI) * (1.0 + cos_theta * cos_theta)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Vertical optical depth of the exponential profile: σ N_s H_R.
    fn optical_depth(wavelength_nm: f64) -> f64 {
        cross_section_m2(wavelength_nm) * SEA_LEVEL_NUMBER_DENSITY_M3 * DEFAULT_SCALE_HEIGHT_M
    }

    #[test]
    fn optical_depths_match_bucholtz_1995() {
        // Bucholtz 1995, Table 3 (US Standard Atmosphere): τ(400 nm) ≈ 0.364,
        // τ(550 nm) ≈ 0.0973. This model: 0.3595 (−1.2 %, Bates's King factor is a little
        // lower than Bucholtz's depolarisation) and 0.0969.
        let t550 = optical_depth(550.0);
        let t400 = optical_depth(400.0);
        assert!((t550 / 0.0973 - 1.0).abs() < 0.01, "{t550}");
        assert!((t400 / 0.364 - 1.0).abs() < 0.015, "{t400}");
    }

    #[test]
    fn cross_section_matches_independent_fits() {
        // Nicolet 1984 (Planet. Space Sci. 32, 1467), a fit to Bates 1984 within ±0.5 %:
        // σ = 4.02 × 10⁻²⁸ / λ^(4+x) cm², λ in µm, x = 0.389λ + 0.094 26/λ − 0.3228 below
        // 0.55 µm and x = 0.04 from 0.55 to 1 µm.
        let nicolet = |l_um: f64| {
            let x = if l_um < 0.55 {
                0.389 * l_um + 0.094_26 / l_um - 0.3228
            } else {
                0.04
            };
            4.02e-28 / l_um.powf(4.0 + x) * 1e-4
        };
        for l in [400.0, 450.0, 550.0, 700.0] {
            let ratio = cross_section_m2(l) / nicolet(l / 1000.0);
            assert!((ratio - 1.0).abs() < 0.015, "{l} nm: {ratio}");
        }
        // E. Shettle's fit to Bodhaine et al. 1999 (σ = a λ⁻⁴ / (1 + b λ⁻² + c λ⁻⁴), λ in nm,
        // a = 3.968 15 × 10⁻¹⁶ cm², b = −1.156 82 × 10⁴, c = −3.680 73 × 10⁷): 4.511 × 10⁻²⁷ cm²
        // at 550 nm.
        let s = cross_section_m2(550.0) * 1e4;
        assert!((s / 4.511e-27 - 1.0).abs() < 0.01, "{s}");
        // Steeper than the lecture's λ⁻⁴ because n − 1 and F grow towards the blue.
        let ratio = cross_section_m2(400.0) / cross_section_m2(800.0);
        assert!(ratio > 16.0 && ratio < 18.0, "{ratio}");
    }

    #[test]
    fn us_standard_atmosphere_densities() {
        // US Standard Atmosphere 1976, Table I (geometric altitude, ρ/ρ₀ with ρ₀ = 1.2250
        // kg/m³): 5 km 0.601 17, 11 km 0.297 80, 20 km 7.2580 × 10⁻², 32 km 1.1087 × 10⁻²,
        // 50 km 8.3765 × 10⁻⁴, 80 km 1.5068 × 10⁻⁵ (measured: within 0.2 %).
        for (z_km, table) in [
            (5.0, 0.601_17),
            (11.0, 0.297_80),
            (20.0, 7.2580e-2),
            (32.0, 1.1087e-2),
            (50.0, 8.3765e-4),
            (80.0, 1.5068e-5),
        ] {
            let d = us_standard_1976_relative_density(z_km * 1000.0);
            assert!((d / table - 1.0).abs() < 3e-3, "{z_km} km: {d} vs {table}");
        }
        assert_eq!(us_standard_1976_relative_density(0.0), 1.0);
        // The column: N_s × 8.44 km, as the isothermal scale height that gives Bucholtz's
        // optical depths (midpoint rule, 10 m).
        let column: f64 = (0..10_000)
            .map(|i| us_standard_1976_relative_density(10.0 * i as f64 + 5.0) * 10.0)
            .sum();
        assert!(
            (column / DEFAULT_SCALE_HEIGHT_M - 1.0).abs() < 0.005,
            "{column}"
        );
    }

    #[test]
    fn phase_function_is_normalised() {
        // ∫ p dω = 2π ∫₋₁¹ p(μ) dμ = 1 (midpoint rule).
        let n = 2000;
        let integral: f64 = (0..n)
            .map(|i| phase(-1.0 + (i as f64 + 0.5) * 2.0 / n as f64) * 2.0 / n as f64)
            .sum::<f64>()
            * 2.0
            * PI;
        assert!((integral - 1.0).abs() < 1e-6, "{integral}");
    }
}
