//! Transmittance table: the spectral transmittance from a point to the top of the
//! atmosphere, for rays that do not meet the ground (Hillaire 2020, *A Scalable and
//! Production Ready Sky and Atmosphere Rendering Technique*, EGSR, §4.1; parameterisation of
//! Bruneton 2017, *Precomputed Atmospheric Scattering: a New Implementation*,
//! "GetTransmittanceTextureUvFromRMu").
//!
//! With `H = √(R_t² − R²)`, `ρ = √(r² − R²)` and `d` the distance to the top along `μ`,
//! the table coordinates are `x_r = ρ / H` and `x_μ = (d − d_min) / (d_max − d_min)`,
//! `d_min = R_t − r`, `d_max = ρ + H`: `x_μ = 0` is the zenith, `x_μ = 1` the horizon, which
//! puts resolution where the transmittance changes fastest. `T = exp(−τ)` with the optical
//! depth `τ(λ) = Σ_k β_k(λ) ∫ d_k(h(s)) ds` (Beer–Lambert; Hillaire 2020 eq. 2), the column
//! integrals by the trapezoidal rule; times the water vapour and O₂ band transmittances of
//! the same path's air and water columns ([`crate::constituents::gases`], not Beer–Lambert).

use rayon::prelude::*;

use crate::constituents::Medium;
use crate::lut::SpectralTable;
use crate::planet::Planet;
use crate::spectral::{Spectrum, WAVELENGTH_COUNT};
use crate::sun::visible_fraction;

/// The transmittance table ([`crate::TableResolution`] sets its size).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TransmittanceLut {
    pub table: SpectralTable,
}

fn horizon_extent(p: &Planet) -> f64 {
    (p.top_radius_m * p.top_radius_m - p.ground_radius_m * p.ground_radius_m).sqrt()
}

/// `(r, μ)` of the table coordinates `(x_μ, x_r)`.
fn r_mu_of(p: &Planet, x_mu: f64, x_r: f64) -> (f64, f64) {
    let big_h = horizon_extent(p);
    let rho = big_h * x_r;
    let r = (rho * rho + p.ground_radius_m * p.ground_radius_m).sqrt();
    let d_min = p.top_radius_m - r;
    let d_max = rho + big_h;
    let d = d_min + x_mu * (d_max - d_min);
    let mu = if d <= 0.0 {
        1.0
    } else {
        ((big_h * big_h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
    };
    (r, mu)
}

/// Table coordinates `(x_μ, x_r)` of `(r, μ)`.
#[inline]
fn coords_of(p: &Planet, r: f64, mu: f64) -> (f64, f64) {
    let big_h = horizon_extent(p);
    let r = r.clamp(p.ground_radius_m, p.top_radius_m);
    let rho = (r * r - p.ground_radius_m * p.ground_radius_m)
        .max(0.0)
        .sqrt();
    let d = p.distance_to_top(r, mu);
    let d_min = p.top_radius_m - r;
    let d_max = rho + big_h;
    let x_mu = if d_max > d_min {
        (d - d_min) / (d_max - d_min)
    } else {
        0.0
    };
    (x_mu, rho / big_h)
}

/// Column integrals (m) of the relative densities `[air, aerosol, ozone, water vapour]`
/// along `steps` segments of the ray
/// from `r` along `μ` over the distance `length`. On each segment the exponential profiles
/// are integrated exactly for a density that varies exponentially along it,
/// `Δ (ρ_a − ρ_b) / ln(ρ_a/ρ_b)` (the logarithmic mean), which stays accurate with steps
/// longer than the 1.2 km aerosol scale height; the piecewise-linear ozone tent by trapezoids.
pub(crate) fn column_integrals(
    p: &Planet,
    medium: &Medium,
    r: f64,
    mu: f64,
    length: f64,
    steps: usize,
) -> [f64; 4] {
    let dt = length / steps as f64;
    let density_at = |k: usize| {
        let t = k as f64 * dt;
        let rt = (t * t + 2.0 * r * mu * t + r * r).max(0.0).sqrt();
        let h = rt - p.ground_radius_m;
        let [air, aerosol, ozone] = medium.densities(h);
        [air, aerosol, ozone, medium.water_density(h)]
    };
    let mut sum = [0.0; 4];
    let mut a = density_at(0);
    for k in 1..=steps {
        let b = density_at(k);
        for c in [0, 1, 3] {
            sum[c] += dt * log_mean(a[c], b[c]);
        }
        sum[2] += dt * 0.5 * (a[2] + b[2]);
        a = b;
    }
    sum
}

/// Logarithmic mean `(a − b) / ln(a/b)` of two positive numbers (their mean when close).
fn log_mean(a: f64, b: f64) -> f64 {
    if a <= 0.0 || b <= 0.0 {
        return 0.5 * (a + b);
    }
    let q = a / b;
    if (q - 1.0).abs() < 1e-6 {
        0.5 * (a + b)
    } else {
        (a - b) / q.ln()
    }
}

impl TransmittanceLut {
    /// Integrates the table for `medium` with `width` (`x_μ`) × `height` (`x_r`) nodes.
    pub fn build(p: &Planet, medium: &Medium, width: usize, height: usize, steps: usize) -> Self {
        let mut data = vec![0.0f32; width * height * WAVELENGTH_COUNT];
        data.par_chunks_mut(width * WAVELENGTH_COUNT)
            .enumerate()
            .for_each(|(j, row)| {
                for i in 0..width {
                    let x_mu = i as f64 / (width - 1) as f64;
                    let x_r = j as f64 / (height - 1) as f64;
                    let (r, mu) = r_mu_of(p, x_mu, x_r);
                    let length = p.distance_to_top(r, mu);
                    let [air, aerosol, ozone, water] =
                        column_integrals(p, medium, r, mu, length, steps);
                    let mut t = medium
                        .optical_depth([air, aerosol, ozone])
                        .map(|t| (-t).exp());
                    medium.apply_gas_transmittance(&mut t, air, water);
                    for (k, t) in t.iter().enumerate() {
                        row[i * WAVELENGTH_COUNT + k] = *t as f32;
                    }
                }
            });
        TransmittanceLut {
            table: SpectralTable {
                width,
                height,
                data,
            },
        }
    }

    /// Transmittance from radius `r` along `μ` to the top of the atmosphere, for a ray that
    /// does not meet the ground (`μ` is clamped to the horizon).
    #[inline]
    pub fn to_top(&self, p: &Planet, r: f64, mu: f64) -> Spectrum {
        let (x_mu, x_r) = coords_of(p, r, mu.max(p.horizon_mu(r)));
        self.table.sample(x_mu, x_r)
    }

    /// Transmittance of sunlight reaching radius `r` with the sun at zenith cosine `μ_s`,
    /// times the fraction of the disk (angular radius `sun_radius_rad`) above the local
    /// horizon: zero once the planet hides the sun.
    #[inline]
    pub fn sunlight(&self, p: &Planet, r: f64, mu_s: f64, sun_radius_rad: f64) -> Spectrum {
        let mu_h = p.horizon_mu(r);
        let vis = visible_fraction(mu_s.clamp(-1.0, 1.0).asin() - mu_h.asin(), sun_radius_rad);
        if vis <= 0.0 {
            return [0.0; WAVELENGTH_COUNT];
        }
        self.to_top(p, r, mu_s).map(|t| t * vis)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::AtmosphereConfig;

    #[test]
    fn coordinates_round_trip() {
        let p = Planet {
            ground_radius_m: 6_360_000.0,
            top_radius_m: 6_460_000.0,
        };
        for (xm, xr) in [(0.1, 0.2), (0.9, 0.5), (0.5, 0.99)] {
            let (r, mu) = r_mu_of(&p, xm, xr);
            let (a, b) = coords_of(&p, r, mu);
            assert!((a - xm).abs() < 1e-6 && (b - xr).abs() < 1e-9, "{a} {b}");
        }
    }

    #[test]
    fn zenith_transmittance_is_beer_lambert_of_the_vertical_optical_depth() {
        let c = AtmosphereConfig::default();
        let p = Planet {
            ground_radius_m: c.ground_radius_m,
            top_radius_m: c.top_radius_m,
        };
        let m = Medium::new(&c).unwrap();
        let lut = TransmittanceLut::build(&p, &m, 32, 8, 200);
        let t = lut.to_top(&p, c.ground_radius_m, 1.0);
        // Independent vertical optical depth: τ = β_R H_R + τ_M + β_O × 15 km.
        let i = 19; // 550 nm
        let tau = m.rayleigh_scattering[i] * c.rayleigh_scale_height_m
            + c.aerosol.optical_depth_550
            + m.ozone_absorption[i] * 15_000.0;
        assert!(
            (t[i] / (-tau).exp() - 1.0).abs() < 2e-3,
            "{} {}",
            t[i],
            (-tau).exp()
        );
        // Below the horizon at 10 km the sun is hidden: no sunlight.
        let r = c.ground_radius_m + 10_000.0;
        let s = lut.sunlight(&p, r, -0.1, 0.00465);
        assert!(s.iter().all(|&v| v == 0.0));
        assert!(lut.sunlight(&p, r, 0.0, 0.00465)[i] > 0.0);
    }
}
