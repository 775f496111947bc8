//! The constituents of the atmosphere and the medium they make together.
//!
//! Each constituent has an extinction (scattering + absorption) coefficient at a reference
//! altitude and a relative density profile (Bruneton 2017, §2; Hillaire 2020, §4):
//!
//! | constituent | coefficient at reference | profile |
//! | --- | --- | --- |
//! | air molecules ([`rayleigh`]) | `β_R = σ(λ) N_s` at sea level, scattering only | US Standard Atmosphere 1976, or `exp(−h/H_R)` |
//! | aerosols ([`mie`]) | `β_M,ext = τ(λ) / H_M` at sea level, scattering `ω β_M,ext` | `exp(−h/H_M)` |
//! | ozone ([`ozone`]) | `β_O = k_o l / 15 km` at 25 km, absorption only | tent 10–40 km |
//! | water vapour, O₂ ([`gases`]) | Leckner's band transmittances (not Beer–Lambert) | water `exp(−h/2 km)`, O₂ as the air |

pub mod gases;
pub mod mie;
pub mod ozone;
pub mod rayleigh;

use crate::config::{AirProfile, AtmosphereConfig, MultipleScattering};
use crate::error::AtmosphereError;
use crate::spectral::{wavelength_nm, Spectrum, WAVELENGTH_COUNT};

/// Optical properties of the atmosphere on the wavelength grid.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Medium {
    /// Rayleigh scattering coefficient at sea level, m⁻¹.
    pub rayleigh_scattering: Spectrum,
    /// Aerosol scattering coefficient at sea level, m⁻¹.
    pub mie_scattering: Spectrum,
    /// Aerosol extinction coefficient at sea level, m⁻¹.
    pub mie_extinction: Spectrum,
    /// Ozone absorption coefficient at the layer's peak, m⁻¹.
    pub ozone_absorption: Spectrum,
    /// Fraction of each aerosol scattering that the multiple scattering counts as
    /// unscattered ([`MultipleScattering::Similarity`]: the mean cosine of the phase function).
    pub ms_forward_fraction: f64,
    /// The water vapour and O₂ band transmittances ([`gases`]).
    gas_bands: gases::BandTables,
    /// Precipitable water `w` from sea level, cm, per metre of the water density's column.
    water_cm_per_column_m: f64,
    /// Column (m) of the relative air density from sea level to the top, which makes a
    /// path's air column its pressure-corrected air mass.
    air_vertical_column_m: f64,
    air_profile: AirProfile,
    rayleigh_scale_height_m: f64,
    mie_scale_height_m: f64,
}

impl Medium {
    pub fn new(config: &AtmosphereConfig) -> Result<Self, AtmosphereError> {
        let a = &config.aerosol;
        let column_atm_cm = config.ozone_column_du * 1e-3;
        let mut ozone_absorption = [0.0; WAVELENGTH_COUNT];
        for (i, o) in ozone_absorption.iter_mut().enumerate() {
            *o = ozone::absorption_coefficient_per_cm(wavelength_nm(i))? * column_atm_cm
                / ozone::LAYER_THICKNESS_M;
        }
        let mie_extinction: Spectrum = std::array::from_fn(|i| {
            mie::angstrom_optical_depth(a.optical_depth_550, a.angstrom_exponent, wavelength_nm(i))
                / a.scale_height_m
        });
        let mut k_wa = [0.0; WAVELENGTH_COUNT];
        let mut k_g = [0.0; WAVELENGTH_COUNT];
        for i in 0..WAVELENGTH_COUNT {
            k_wa[i] = gases::water_coefficient_per_cm(wavelength_nm(i))?;
            k_g[i] = gases::mixed_gas_coefficient(wavelength_nm(i))?;
        }
        let gas_bands = gases::BandTables::new(&k_wa, &k_g);
        let thickness = config.top_radius_m - config.ground_radius_m;
        let air_at = |h: f64| match config.air_profile {
            AirProfile::UsStandard1976 => rayleigh::us_standard_1976_relative_density(h),
            AirProfile::Exponential => (-h / config.rayleigh_scale_height_m).exp(),
        };
        // Midpoint rule on 10 m steps: 0.01 % on the 1976 profile's column.
        let n = (thickness / 10.0).ceil().max(1.0) as usize;
        let dz = thickness / n as f64;
        let air_vertical_column_m = (0..n).map(|k| air_at((k as f64 + 0.5) * dz) * dz).sum();
        let water_column_m =
            gases::WATER_SCALE_HEIGHT_M * (1.0 - (-thickness / gases::WATER_SCALE_HEIGHT_M).exp());
        Ok(Medium {
            gas_bands,
            water_cm_per_column_m: config.precipitable_water_cm / water_column_m,
            air_vertical_column_m,
            rayleigh_scattering: std::array::from_fn(|i| {
                rayleigh::cross_section_m2(wavelength_nm(i)) * rayleigh::SEA_LEVEL_NUMBER_DENSITY_M3
            }),
            mie_scattering: mie_extinction.map(|e| e * a.single_scattering_albedo),
            mie_extinction,
            ozone_absorption,
            ms_forward_fraction: match config.multiple_scattering {
                MultipleScattering::Similarity => a.phase.mean_cosine(a.asymmetry),
                MultipleScattering::Isotropic => 0.0,
            },
            air_profile: config.air_profile,
            rayleigh_scale_height_m: config.rayleigh_scale_height_m,
            mie_scale_height_m: a.scale_height_m,
        })
    }

    /// Relative densities `[Rayleigh, aerosol, ozone]` at `altitude_m`.
    #[inline]
    pub fn densities(&self, altitude_m: f64) -> [f64; 3] {
        let h = altitude_m.max(0.0);
        let air = match self.air_profile {
            AirProfile::UsStandard1976 => rayleigh::us_standard_1976_relative_density(h),
            AirProfile::Exponential => (-h / self.rayleigh_scale_height_m).exp(),
        };
        [
            air,
            (-h / self.mie_scale_height_m).exp(),
            ozone::relative_density(h),
        ]
    }

    /// Extinction coefficient (m⁻¹) at wavelength index `i` for relative densities `d`.
    #[inline]
    pub fn extinction(&self, i: usize, d: [f64; 3]) -> f64 {
        self.rayleigh_scattering[i] * d[0]
            + self.mie_extinction[i] * d[1]
            + self.ozone_absorption[i] * d[2]
    }

    /// Scattering coefficient (m⁻¹) that the orders above the first see: the aerosols'
    /// forward fraction removed ([`MultipleScattering`]).
    #[inline]
    pub fn ms_scattering(&self, i: usize, d: [f64; 3]) -> f64 {
        self.rayleigh_scattering[i] * d[0]
            + (1.0 - self.ms_forward_fraction) * self.mie_scattering[i] * d[1]
    }

    /// Extinction coefficient (m⁻¹) of diffuse light in the orders above the first.
    #[inline]
    pub fn ms_extinction(&self, i: usize, d: [f64; 3]) -> f64 {
        self.extinction(i, d) - self.ms_forward_fraction * self.mie_scattering[i] * d[1]
    }

    /// The δ-scaled medium (forward fraction moved from the aerosol extinction into the
    /// transmitted light) whose transmittance is the sunlight the multiple scattering sees;
    /// `None` without forward fraction.
    pub fn delta_scaled(&self) -> Option<Self> {
        let f = self.ms_forward_fraction;
        (f > 0.0).then(|| Medium {
            mie_extinction: std::array::from_fn(|i| {
                self.mie_extinction[i] - f * self.mie_scattering[i]
            }),
            mie_scattering: self.mie_scattering.map(|s| (1.0 - f) * s),
            ms_forward_fraction: 0.0,
            ..self.clone()
        })
    }

    /// Relative water vapour density (1 at the ground) at `altitude_m`.
    #[inline]
    pub fn water_density(&self, altitude_m: f64) -> f64 {
        gases::relative_water_density(altitude_m)
    }

    /// Multiplies `t` by the band transmittances ([`gases`]) of a path whose columns (m) of
    /// the relative air and water vapour densities are `air_column_m` and `water_column_m`.
    #[inline]
    pub fn apply_gas_transmittance(
        &self,
        t: &mut Spectrum,
        air_column_m: f64,
        water_column_m: f64,
    ) {
        self.gas_bands.apply(
            t,
            water_column_m * self.water_cm_per_column_m,
            air_column_m / self.air_vertical_column_m,
        );
    }

    /// Spectral optical depth of a path with the column integrals `c` (m) of the three
    /// relative densities.
    pub fn optical_depth(&self, c: [f64; 3]) -> Spectrum {
        std::array::from_fn(|i| self.extinction(i, c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertical_optical_depths_add_up() {
        let config = AtmosphereConfig::default();
        let m = Medium::new(&config).unwrap();
        // Column integrals of the profiles: H_R, H_M and the 15 km tent.
        let tau = m.optical_depth([
            config.rayleigh_scale_height_m,
            config.aerosol.scale_height_m,
            ozone::LAYER_THICKNESS_M,
        ]);
        let i550 = 19; // 550 nm
        let expected = 0.0973 // Bucholtz 1995 Rayleigh τ(550)
            + config.aerosol.optical_depth_550
            + 0.085 * config.ozone_column_du * 1e-3; // Iqbal k_o(550) × l
        assert!(
            (tau[i550] / expected - 1.0).abs() < 0.01,
            "{} {expected}",
            tau[i550]
        );
    }
}
