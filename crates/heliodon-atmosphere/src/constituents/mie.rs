//! Aerosols (Mie scattering): spectral optical depth, profile and phase function.
//!
//! | parameter | unit | range | default |
//! | --- | --- | --- | --- |
//! | optical depth at 550 nm, `τ₅₅₀` | – | 0..=5 | 0.1 |
//! | Ångström exponent α | – | 0..=3 | 1.3 |
//! | single-scattering albedo ω | – | 0..=1 | 0.841 (OPAC continental) |
//! | scale height `H_M` | m | > 0 | 1200 |
//! | phase function | sr⁻¹ | | double Henyey–Greenstein fit of OPAC continental's Mie phase ([`AerosolType`]) |
//! | Cornette–Shanks asymmetry g (with [`AerosolPhase::CornetteShanks`]) | – | −1 < g < 1 | 0.8 |
//!
//! The default is OPAC's continental average ([`AerosolType::Continental`]); H_M = 1.2 km
//! after Bruneton 2017 (*A Qualitative and Quantitative Evaluation of 8 Clear Sky Models*, §4),
//! α = 1.3 after Preetham et al. 1999. Bruneton 2017's Cornette–Shanks aerosol (g = 0.8,
//! ω = 0.9), the previous default, is [`crate::AerosolConfig::bruneton_2017`].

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

/// Henyey–Greenstein phase function (sr⁻¹), `(1 − g²) / (4π (1 + g² − 2g cos θ)^{3/2})`
/// (Henyey & Greenstein 1941, ApJ 93, 70).
pub fn henyey_greenstein_phase(cos_theta: f64, g: f64) -> f64 {
    let g2 = g * g;
    let d = (1.0 + g2 - 2.0 * g * cos_theta).max(1e-12);
    (1.0 - g2) / (4.0 * PI * d * d.sqrt())
}

/// The aerosol phase function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AerosolPhase {
    /// Cornette–Shanks with the parameter [`crate::AerosolConfig::asymmetry`]
    /// ([`crate::AerosolConfig::bruneton_2017`]).
    CornetteShanks,
    /// `w HG(g₁) + (1 − w) HG(g₂)`, fitted to a Mie phase function ([`AerosolType`]).
    DoubleHenyeyGreenstein {
        /// Weight `w` of the first lobe, 0..=1.
        weight: f64,
        /// Asymmetry `g₁` of the first (forward) lobe.
        g_forward: f64,
        /// Asymmetry `g₂` of the second (backward, negative) lobe.
        g_backward: f64,
    },
}

impl AerosolPhase {
    /// Phase function (sr⁻¹) at the scattering-angle cosine, `asymmetry` for Cornette–Shanks.
    #[inline]
    pub fn eval(&self, cos_theta: f64, asymmetry: f64) -> f64 {
        match *self {
            AerosolPhase::CornetteShanks => cornette_shanks_phase(cos_theta, asymmetry),
            AerosolPhase::DoubleHenyeyGreenstein {
                weight,
                g_forward,
                g_backward,
            } => {
                weight * henyey_greenstein_phase(cos_theta, g_forward)
                    + (1.0 - weight) * henyey_greenstein_phase(cos_theta, g_backward)
            }
        }
    }

    /// Mean cosine `⟨cos θ⟩` of the phase function (HG: g).
    pub fn mean_cosine(&self, asymmetry: f64) -> f64 {
        match *self {
            AerosolPhase::CornetteShanks => cornette_shanks_mean_cosine(asymmetry),
            AerosolPhase::DoubleHenyeyGreenstein {
                weight,
                g_forward,
                g_backward,
            } => weight * g_forward + (1.0 - weight) * g_backward,
        }
    }
}

/// The OPAC standard aerosol types (Hess, Koepke & Schult 1998, *Optical Properties of
/// Aerosols and Clouds: The Software Package OPAC*, BAMS 79(5), 831: lognormal components,
/// dry, and their number densities per type), their Mie phase function at 550 nm fitted by a
/// double Henyey–Greenstein (`bench/validation/aerosol_mie.py`, miepython). Checked: the
/// components' σ and number mode radii against BAMS98's Table 1c as GEISA's OPAC page
/// (geisa.aeris-data.fr/opac) reproduces it, and the continental-average number densities
/// (water-soluble 7000, insoluble 0.4, soot 8300 cm⁻³) against OPAC's defaults as the ALG
/// tool's manual (Zenodo 3555575) lists them; the 550 nm refractive indices were not found
/// in a source we could read and remain as entered. The types are dry (0 % humidity).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AerosolType {
    /// Continental average (water-soluble, insoluble, soot).
    Continental,
    /// Urban (more soot: absorbing).
    Urban,
    /// Maritime clean (sea salt: large, non-absorbing).
    Maritime,
    /// Desert (mineral dust: large).
    Desert,
}

impl AerosolType {
    /// Every type, in the order of [`Self::name`]'s table.
    pub const ALL: [AerosolType; 4] = [
        AerosolType::Continental,
        AerosolType::Urban,
        AerosolType::Maritime,
        AerosolType::Desert,
    ];

    /// The name (`continental`, `urban`, `maritime`, `desert`).
    pub fn name(self) -> &'static str {
        match self {
            AerosolType::Continental => "continental",
            AerosolType::Urban => "urban",
            AerosolType::Maritime => "maritime",
            AerosolType::Desert => "desert",
        }
    }

    /// The type of a name (case-insensitive), `None` if unknown.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|t| t.name().eq_ignore_ascii_case(name))
    }

    /// `(ω, Ångström α between 450 and 650 nm, phase)` at 550 nm from aerosol_mie.py:
    ///
    /// | type | ω | α | w | g₁ | g₂ | ⟨cos θ⟩ Mie | ⟨cos θ⟩ fit |
    /// | --- | --- | --- | --- | --- | --- | --- | --- |
    /// | continental | 0.841 | 1.32 | 0.9699 | 0.6881 | −0.5220 | 0.623 | 0.652 |
    /// | urban | 0.667 | 1.33 | 0.9563 | 0.6756 | −0.4539 | 0.597 | 0.626 |
    /// | maritime | 0.992 | 0.27 | 0.9554 | 0.7631 | −0.6394 | 0.677 | 0.700 |
    /// | desert | 0.879 | 0.10 | 0.9598 | 0.8200 | −0.6777 | 0.724 | 0.760 |
    ///
    /// The fits miss the Mie forward peak below a few degrees (the log error reaches 2 at
    /// 0.5°; the sun's own disk is 0.27°), which is inside the sun's glare.
    pub fn optics(self) -> (f64, f64, AerosolPhase) {
        let (ssa, alpha, weight, g_forward, g_backward) = match self {
            AerosolType::Continental => (0.841, 1.318, 0.9699, 0.6881, -0.5220),
            AerosolType::Urban => (0.667, 1.330, 0.9563, 0.6756, -0.4539),
            AerosolType::Maritime => (0.9915, 0.273, 0.9554, 0.7631, -0.6394),
            AerosolType::Desert => (0.8787, 0.095, 0.9598, 0.8200, -0.6777),
        };
        (
            ssa,
            alpha,
            AerosolPhase::DoubleHenyeyGreenstein {
                weight,
                g_forward,
                g_backward,
            },
        )
    }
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
        // The double Henyey–Greenstein of every type is normalised and has its mean cosine.
        for t in AerosolType::ALL {
            let phase = t.optics().2;
            let n = 200_000;
            let (mut norm, mut mean) = (0.0, 0.0);
            for i in 0..n {
                let mu = -1.0 + (i as f64 + 0.5) * 2.0 / n as f64;
                let p = phase.eval(mu, 0.0) * 2.0 / n as f64 * 2.0 * PI;
                norm += p;
                mean += mu * p;
            }
            assert!((norm - 1.0).abs() < 2e-3, "{t:?}: {norm}");
            assert!(
                (mean - phase.mean_cosine(0.0)).abs() < 2e-3,
                "{t:?}: {mean}"
            );
            assert_eq!(AerosolType::from_name(&t.name().to_uppercase()), Some(t));
        }
        assert_eq!(AerosolType::from_name("volcanic"), None);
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
