//! Aerosols (Mie scattering): spectral optical depth, profile and phase function.
//!
//! | parameter | unit | range | default |
//! | --- | --- | --- | --- |
//! | optical depth at 550 nm, `τ₅₅₀` | – | 0..=5 | 0.1 |
//! | Ångström exponent α | – | 0..=3 | 1.3 |
//! | single-scattering albedo ω | – | 0..=1 | 0.9 |
//! | scale height `H_M` | m | > 0 | 1200 |
//! | Cornette–Shanks asymmetry g | – | −1 < g < 1 | 0.8 |
//!
//! Defaults after Bruneton 2017 (*A Qualitative and Quantitative Evaluation of 8 Clear Sky
//! Models*, §4: H_M = 1.2 km, ω = 0.9, g = 0.8) and Preetham et al. 1999 (α = 1.3).

use std::f64::consts::PI;

/// Ångström's law `τ(λ) = τ₅₅₀ (λ / 550 nm)^(−α)` (Ångström 1929; Iqbal 1983 §6.8).
pub fn angstrom_optical_depth(
    optical_depth_550: f64,
    angstrom_exponent: f64,
    wavelength_nm: f64,
) -> f64 {
    optical_depth_550 * (wavelength_nm / 550.0).powf(-angstrom_exponent)
}

/// Aerosol optical depth at 550 nm for a Linke-style turbidity `T`, after Preetham et al.
/// 1999 (Appendix A.6 / the lecture): Ångström's turbidity coefficient (the optical depth at
/// 1 µm) `β = 0.046 08 T − 0.045 86` with α = 1.3, so `τ₅₅₀ = β · 0.55^(−1.3)`.
/// T = 1 gives almost no aerosol (β = 2.2 × 10⁻⁴), T = 3 gives τ₅₅₀ = 0.201.
pub fn optical_depth_550_from_turbidity(turbidity: f64) -> f64 {
    (0.046_08 * turbidity - 0.045_86) * 0.55f64.powf(-1.3)
}

/// Cornette–Shanks phase function (sr⁻¹, normalised over the sphere),
/// `p(θ) = 3/(8π) (1−g²)(1+cos²θ) / ((2+g²)(1+g²−2g cosθ)^{3/2})`
/// (Cornette & Shanks 1992, Appl. Opt. 31(16), eq. 4; Bruneton 2017 eq. 3).
pub fn cornette_shanks_phase(cos_theta: f64, g: f64) -> f64 {
    let g2 = g * g;
    let d = (1.0 + g2 - 2.0 * g * cos_theta).max(1e-12);
    3.0 / (8.0 * PI) * (1.0 - g2) * (1.0 + cos_theta * cos_theta) / ((2.0 + g2) * d * d.sqrt())
}

/// Mean cosine `⟨cos θ⟩ = 3g(4 + g²) / (5(2 + g²))` of the Cornette–Shanks phase function
/// with parameter `g` (the integral of eq. 4 against cos θ; 1.2 g for small g, 0.844 for
/// g = 0.8).
pub fn cornette_shanks_mean_cosine(g: f64) -> f64 {
    3.0 * g * (4.0 + g * g) / (5.0 * (2.0 + g * g))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cornette_shanks_is_normalised_for_any_g() {
        for g in [0.0, 0.5, 0.76, 0.8, -0.3] {
            let n = 20_000;
            let integral: f64 = (0..n)
                .map(|i| {
                    let mu = -1.0 + (i as f64 + 0.5) * 2.0 / n as f64;
                    cornette_shanks_phase(mu, g) * 2.0 / n as f64
                })
                .sum::<f64>()
                * 2.0
                * PI;
            assert!((integral - 1.0).abs() < 1e-3, "g = {g}: {integral}");
        }
        // Mean cosine by the same midpoint rule.
        for g in [0.3, 0.8] {
            let n = 20_000;
            let mean: f64 = (0..n)
                .map(|i| {
                    let mu = -1.0 + (i as f64 + 0.5) * 2.0 / n as f64;
                    mu * cornette_shanks_phase(mu, g) * 2.0 / n as f64
                })
                .sum::<f64>()
                * 2.0
                * PI;
            assert!(
                (mean - cornette_shanks_mean_cosine(g)).abs() < 1e-3,
                "{g}: {mean}"
            );
        }
        // g = 0 is the Rayleigh phase function 3/(16π)(1 + cos²θ).
        assert!((cornette_shanks_phase(0.3, 0.0) - 3.0 / (16.0 * PI) * 1.09).abs() < 1e-12);
    }

    #[test]
    fn angstrom_law_and_turbidity_mapping() {
        // G173 (SMARTS 2.9.5 run "USSA_AOD=0.084"): τ₅₀₀ = 0.084 and τ₅₅₀ = 0.0764 imply
        // α = ln(0.084/0.0764)/ln(550/500) = 0.995 between those wavelengths.
        let a = (0.084f64 / 0.0764).ln() / (550.0f64 / 500.0).ln();
        assert!((angstrom_optical_depth(0.0764, a, 500.0) - 0.084).abs() < 1e-9);
        // Preetham 1999: T = 3 → β = 0.09238 at 1 µm; α = 1.3 → ×0.55^−1.3 = 2.1755.
        assert!((optical_depth_550_from_turbidity(3.0) - 0.2010).abs() < 1e-3);
        assert!(optical_depth_550_from_turbidity(1.0) < 1e-3);
    }
}
