//! Multiple-scattering table Ψ_ms (Hillaire 2020, *A Scalable and Production Ready Sky and
//! Atmosphere Rendering Technique*, EGSR, §5.5, eq. 5–10).
//!
//! For a point at altitude `h` lit by a sun of unit illuminance at zenith cosine `μ_s`, with
//! an isotropic phase function `p_u = 1/(4π)` for every order above the first:
//!
//! - `L_2nd(x) = ∫_Ω L′(x, −ω) p_u dω` (eq. 6), where `L′` is the single-scattered radiance
//!   arriving along `ω` (ray-marched, with the sun's transmittance and the planet's shadow)
//!   plus the sun-lit Lambertian ground `ρ/π · T_sun · max(μ_g, 0)` where the ray meets it;
//! - `f_ms(x) = ∫_Ω (∫ σ_s T dt) p_u dω` (eq. 7–8), the fraction of light transferred by one
//!   more scattering;
//! - `Ψ_ms = L_2nd / (1 − f_ms)` (eq. 9–10), the sum of the geometric series of all orders.
//!
//! The water vapour and O₂ bands weigh each step by the band transmittance of the path from
//! the point ([`crate::constituents::gases`]).
//!
//! The sky then adds `σ_s(x) Ψ_ms(x)` to the in-scattering integrand (eq. 11). Units: Ψ_ms is
//! radiance per unit solar illuminance, sr⁻¹. The sphere integral uses a Fibonacci lattice
//! of directions (a uniform, deterministic cover of the sphere); each ray is marched with
//! the analytic integral of the in-scattering over a step of constant extinction
//! (Hillaire 2015, *Physically Based and Unified Volumetric Rendering in Frostbite*, §5.6.3):
//! `∫₀^Δ S e^{−σ_t t} dt = S (1 − e^{−σ_t Δ}) / σ_t`, on steps quadratic in distance
//! (Hillaire 2020 §5.3), finest where the ray is lowest: `t_k = L (k/N)²` from the point
//! for a ray that leaves the atmosphere, `t_k = L (1 − (1 − k/N)²)` (finest at the ground)
//! for one that meets the ground, so that the 1.2 km aerosol layer is resolved.
//!
//! Table layout (our own, after the non-linear mappings of Bruneton 2017 and Hillaire 2020
//! §5.3): the altitude `h` on nodes `y = √(h / H_top)`, dense near the ground like the
//! transmittance table's `x_r`; the sun zenith cosine `μ_s` on nodes `u` centred on the
//! local horizon `μ_h(h) = −√(1 − (R/(R+h))²)` (≈ −√(2h/R)), where the point's sunlight
//! is cut off and Ψ_ms falls by orders of magnitude within a few hundredths of `μ_s`:
//! `u = ½ (1 + √((μ_s − μ_h)/(1 − μ_h)))` above it, `u = ½ (1 − √((μ_h − μ_s)/(1 + μ_h)))`
//! below, so the nodes crowd at every altitude's own terminator. `ln(Ψ_ms + ε)` is
//! interpolated bilinearly in these coordinates (ε = 10⁻¹⁵ sr⁻¹): below the terminator
//! Ψ_ms falls roughly exponentially, and linear interpolation there fills the shadow with
//! light (+16 % at the zenith with the sun at −9° on the default nodes, +22 % at −12°).

use std::f64::consts::PI;

use glam::DVec3;
use rayon::prelude::*;

use crate::constituents::Medium;
use crate::lut::SpectralTable;
use crate::planet::Planet;
use crate::spectral::{Spectrum, WAVELENGTH_COUNT};
use crate::transmittance::TransmittanceLut;

/// The Ψ_ms table: `width` nodes of `μ_s` in [−1, 1] × `height` nodes of altitude (see the
/// module documentation for the coordinates), and `ln(Ψ_ms + PSI_FLOOR_SR)` at the same
/// nodes, which is what is interpolated.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MultipleScatteringLut {
    /// Ψ_ms, sr⁻¹ (what the cache stores).
    pub table: SpectralTable,
    log_table: SpectralTable,
}

/// Floor (sr⁻¹) added to Ψ_ms before its logarithm is interpolated, 13 orders of magnitude
/// below the ~10⁻² sr⁻¹ of daylight, so that only cells next to nodes where Ψ_ms is exactly
/// zero (no sunlit air in reach, deep night) feel it.
const PSI_FLOOR_SR: f64 = 1e-15;

/// `n` directions of a Fibonacci lattice on the unit sphere.
pub(crate) fn fibonacci_sphere(n: usize) -> Vec<DVec3> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|k| {
            let y = 1.0 - (2 * k + 1) as f64 / n as f64;
            let s = (1.0 - y * y).max(0.0).sqrt();
            let (sin_p, cos_p) = (golden * k as f64).sin_cos();
            DVec3::new(s * cos_p, y, s * sin_p)
        })
        .collect()
}

/// `(1 − e^{−σΔ}) / σ`, the integral of the transmittance over a step of length `dt`.
#[inline]
pub(crate) fn step_integral(extinction: f64, dt: f64, segment_transmittance: f64) -> f64 {
    if extinction * dt > 1e-9 {
        (1.0 - segment_transmittance) / extinction
    } else {
        dt
    }
}

/// End `t_k` (m) of step `k` of `steps` along a ray of `length` (module documentation):
/// quadratic, finest at the start, or at the end for a ray that meets the ground.
#[inline]
fn step_end(length: f64, k: usize, steps: usize, hits_ground: bool) -> f64 {
    let x = k as f64 / steps as f64;
    if hits_ground {
        length * (1.0 - (1.0 - x) * (1.0 - x))
    } else {
        length * x * x
    }
}

/// Inputs shared by the builders.
pub(crate) struct Scene<'a> {
    pub planet: &'a Planet,
    pub medium: &'a Medium,
    pub transmittance: &'a TransmittanceLut,
    /// Lambertian albedo of the ground per wavelength.
    pub ground_albedo: Spectrum,
    pub sun_radius_rad: f64,
}

impl MultipleScatteringLut {
    pub fn build(
        scene: &Scene,
        width: usize,
        height: usize,
        directions: usize,
        steps: usize,
    ) -> Self {
        let dirs = fibonacci_sphere(directions);
        let p = scene.planet;
        let mut data = vec![0.0f32; width * height * WAVELENGTH_COUNT];
        data.par_chunks_mut(WAVELENGTH_COUNT)
            .enumerate()
            .for_each(|(n, texel)| {
                let (i, j) = (n % width, n / width);
                let y = j as f64 / (height - 1) as f64;
                let nominal = y * y * p.thickness_m();
                let mu_s = mu_s_of(
                    i as f64 / (width - 1) as f64,
                    p.horizon_mu(p.ground_radius_m + nominal),
                );
                // Keep the point just inside the shell so rays have a well-defined length.
                let altitude = nominal.clamp(1.0, p.thickness_m() - 1.0);
                let psi = psi_ms(scene, &dirs, steps, altitude, mu_s);
                for (t, v) in texel.iter_mut().zip(psi) {
                    *t = v as f32;
                }
            });
        Self::from_table(SpectralTable {
            width,
            height,
            data,
        })
    }

    /// The look-up table of the Ψ_ms values `table` (sr⁻¹, non-negative).
    pub fn from_table(table: SpectralTable) -> Self {
        let log_table = SpectralTable {
            data: table
                .data
                .iter()
                .map(|&v| (v as f64 + PSI_FLOOR_SR).ln() as f32)
                .collect(),
            ..table
        };
        MultipleScatteringLut { table, log_table }
    }

    /// Ψ_ms (sr⁻¹) at `altitude_m` for a sun at zenith cosine `mu_s`: the bilinear
    /// interpolation of `ln(Ψ_ms + PSI_FLOOR_SR)`, exact for the exponential fall of Ψ_ms
    /// below the terminator, where a linear one fills the shadow with light.
    #[inline]
    pub fn sample(&self, p: &Planet, altitude_m: f64, mu_s: f64) -> Spectrum {
        let h = altitude_m.clamp(0.0, p.thickness_m());
        let mu_h = p.horizon_mu(p.ground_radius_m + h);
        self.log_table
            .sample(u_of(mu_s, mu_h), (h / p.thickness_m()).sqrt())
            .map(|v| (v.exp() - PSI_FLOOR_SR).max(0.0))
    }
}

/// Sun zenith cosine of the table coordinate `u` ∈ [0, 1] at an altitude whose horizon is
/// at `mu_h` (module documentation).
fn mu_s_of(u: f64, mu_h: f64) -> f64 {
    if u >= 0.5 {
        let s = 2.0 * u - 1.0;
        mu_h + (1.0 - mu_h) * s * s
    } else {
        let s = 1.0 - 2.0 * u;
        mu_h - (1.0 + mu_h) * s * s
    }
}

/// Inverse of [`mu_s_of`] (`μ_s` clamped to [−1, 1]; NaN stays NaN, which the table maps to
/// its first node).
#[inline]
fn u_of(mu_s: f64, mu_h: f64) -> f64 {
    let mu_s = mu_s.clamp(-1.0, 1.0);
    if mu_s >= mu_h {
        0.5 * (1.0 + ((mu_s - mu_h) / (1.0 - mu_h)).sqrt())
    } else {
        0.5 * (1.0 - ((mu_h - mu_s) / (1.0 + mu_h)).sqrt())
    }
}

fn psi_ms(scene: &Scene, dirs: &[DVec3], steps: usize, altitude: f64, mu_s: f64) -> Spectrum {
    let p = scene.planet;
    let m = scene.medium;
    let r0 = p.ground_radius_m + altitude;
    let origin = DVec3::new(0.0, r0, 0.0);
    let sun = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), mu_s, 0.0);
    let isotropic = 1.0 / (4.0 * PI);
    let mut l2 = [0.0; WAVELENGTH_COUNT];
    let mut fms = [0.0; WAVELENGTH_COUNT];
    for &dir in dirs {
        let (length, hits_ground) = p.ray_length(r0, dir.y);
        let mut throughput = [1.0f64; WAVELENGTH_COUNT];
        let (mut air_column, mut water_column) = (0.0, 0.0);
        let mut t_prev = 0.0;
        for k in 1..=steps {
            let t_next = step_end(length, k, steps, hits_ground);
            let dt = t_next - t_prev;
            let pos = origin + dir * (0.5 * (t_prev + t_next));
            t_prev = t_next;
            let r = pos.length();
            let altitude = r - p.ground_radius_m;
            let d = m.densities(altitude);
            let water = m.water_density(altitude);
            let mut gas = [1.0; WAVELENGTH_COUNT];
            m.apply_gas_transmittance(
                &mut gas,
                air_column + 0.5 * d[0] * dt,
                water_column + 0.5 * water * dt,
            );
            air_column += d[0] * dt;
            water_column += water * dt;
            let sunlight =
                scene
                    .transmittance
                    .sunlight(p, r, pos.dot(sun) / r, scene.sun_radius_rad);
            for l in 0..WAVELENGTH_COUNT {
                let ext = m.ms_extinction(l, d);
                let scat = m.ms_scattering(l, d);
                let seg = (-ext * dt).exp();
                let w = throughput[l] * gas[l] * step_integral(ext, dt, seg) * scat;
                l2[l] += w * sunlight[l] * isotropic;
                fms[l] += w;
                throughput[l] *= seg;
            }
        }
        if hits_ground {
            let pos = origin + dir * length;
            let normal = pos.normalize();
            let mu_g = normal.dot(sun);
            let sunlight =
                scene
                    .transmittance
                    .sunlight(p, p.ground_radius_m, mu_g, scene.sun_radius_rad);
            let lambert = mu_g.max(0.0) / PI;
            let mut gas = [1.0; WAVELENGTH_COUNT];
            m.apply_gas_transmittance(&mut gas, air_column, water_column);
            for l in 0..WAVELENGTH_COUNT {
                l2[l] += throughput[l] * gas[l] * scene.ground_albedo[l] * lambert * sunlight[l];
            }
        }
    }
    // The sphere integrals with p_u = 1/(4π) are the means over the lattice times 4π p_u = 1.
    let n = dirs.len() as f64;
    std::array::from_fn(|l| {
        let f = (fms[l] / n * 4.0 * PI * isotropic).min(MAX_TRANSFER);
        (l2[l] / n) / (1.0 - f)
    })
}

/// Cap on the transfer fraction `f_ms` of eq. 7–8, which keeps `1/(1 − f_ms)` finite.
const MAX_TRANSFER: f64 = 0.999;

/// Upper bound (sr⁻¹) of any Ψ_ms the builder can produce for a ground albedo `ρ`
/// (Hillaire 2020 eq. 6–10). Per direction `∫ σ_s T dt ≤ 1 − T_end` (σ_s ≤ σ_t, the
/// steps telescope) and the sunlight factor is ≤ 1, so the means over the sphere give
/// `L_2nd ≤ f_ms/(4π) + ρ/π · (1 − f_ms)`, hence with the cap `c` ([`MAX_TRANSFER`])
/// `Ψ_ms = L_2nd / (1 − min(f_ms, c)) ≤ 1/(4π(1 − c)) + ρ/π` = 79.6 sr⁻¹ + ρ/π. Real
/// values are ~10⁻² sr⁻¹; the cache refuses anything above the bound.
pub(crate) fn psi_ms_bound_sr(ground_albedo: &Spectrum) -> f64 {
    let brightest = ground_albedo.iter().fold(0.0f64, |a, &b| a.max(b));
    1.0 / (4.0 * PI * (1.0 - MAX_TRANSFER)) + brightest / PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fibonacci_lattice_is_uniform() {
        // The mean of y² over the sphere is 1/3, of y is 0.
        let d = fibonacci_sphere(256);
        let m2: f64 = d.iter().map(|v| v.y * v.y).sum::<f64>() / 256.0;
        let m1: f64 = d.iter().map(|v| v.y).sum::<f64>() / 256.0;
        assert!(
            (m2 - 1.0 / 3.0).abs() < 1e-3 && m1.abs() < 1e-9,
            "{m2} {m1}"
        );
        assert!(d.iter().all(|v| (v.length() - 1.0).abs() < 1e-12));
    }

    #[test]
    fn step_integral_is_exact_for_constant_extinction() {
        let (s, dt) = (0.3f64, 2.0f64);
        let exact = (1.0 - (-s * dt).exp()) / s;
        assert!((step_integral(s, dt, (-s * dt).exp()) - exact).abs() < 1e-15);
        assert_eq!(step_integral(0.0, dt, 1.0), dt);
    }
}

#[cfg(test)]
mod table_tests {
    use super::*;
    use crate::config::AtmosphereConfig;

    struct Fixture {
        planet: Planet,
        medium: Medium,
        transmittance: TransmittanceLut,
        albedo: Spectrum,
        sun_radius: f64,
    }

    impl Fixture {
        fn new() -> Self {
            let c = AtmosphereConfig::from_turbidity(3.0, 0.2).unwrap();
            let planet = Planet {
                ground_radius_m: c.ground_radius_m,
                top_radius_m: c.top_radius_m,
            };
            let medium = Medium::new(&c).unwrap();
            let transmittance = TransmittanceLut::build(&planet, &medium, 64, 16, 40);
            Fixture {
                planet,
                medium,
                transmittance,
                albedo: c.ground_albedo_on_grid(),
                sun_radius: c.sun_angular_radius_rad,
            }
        }
        fn scene(&self) -> Scene<'_> {
            Scene {
                planet: &self.planet,
                medium: &self.medium,
                transmittance: &self.transmittance,
                ground_albedo: self.albedo,
                sun_radius_rad: self.sun_radius,
            }
        }
    }

    #[test]
    fn sun_axis_round_trips_and_centres_on_the_local_horizon() {
        for mu_h in [0.0, -0.056, -0.17] {
            assert!((mu_s_of(0.0, mu_h) + 1.0).abs() < 1e-15);
            assert!((mu_s_of(1.0, mu_h) - 1.0).abs() < 1e-15);
            assert_eq!(mu_s_of(0.5, mu_h), mu_h);
            assert_eq!(u_of(mu_h, mu_h), 0.5);
            for mu in [-1.0, -0.7, mu_h - 0.01, mu_h, mu_h + 0.01, 0.3, 1.0] {
                let u = u_of(mu, mu_h);
                assert!((mu_s_of(u, mu_h) - mu).abs() < 1e-12, "{mu} {mu_h}");
            }
        }
        // 48 nodes: the two around the terminator at 10 km are 0.004 apart in μ_s, where the
        // uniform axis had 2/47 = 0.043.
        let mu_h = -0.056;
        let gap = mu_s_of(24.0 / 47.0, mu_h) - mu_s_of(23.0 / 47.0, mu_h);
        assert!(gap < 0.005, "{gap}");
    }

    /// Relative error of the table against Ψ_ms computed directly at off-node points.
    fn worst_interpolation_error(points: &[(f64, f64)], width: usize, height: usize) -> f64 {
        let f = Fixture::new();
        let scene = f.scene();
        let (dirs, steps) = (48, 12);
        let lut = MultipleScatteringLut::build(&scene, width, height, dirs, steps);
        let lattice = fibonacci_sphere(dirs);
        let i = 19; // 550 nm
        points
            .iter()
            .map(|&(h, mu)| {
                let direct = psi_ms(&scene, &lattice, steps, h, mu)[i];
                let table = lut.sample(&f.planet, h, mu)[i];
                (table / direct - 1.0).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn table_follows_psi_ms_across_the_terminator() {
        // Off-node points around the terminator μ_h(h) ≈ −√(2h/R) at 10 km (−0.056) and
        // 50 km (−0.125), where Ψ_ms falls by orders of magnitude, and in the aerosol layer.
        // At the default 48 × 24 nodes the worst measured error is 3 % (the table is low in
        // the shadow); linear in μ_s on 48 uniform nodes (spacing 0.043) and in altitude on
        // 24 (4.3 km apart) it was wrong by factors there.
        let points = [
            (10_000.0, -0.04),
            (10_000.0, -0.075),
            (10_000.0, -0.11),
            (50_000.0, -0.11),
            (50_000.0, -0.15),
            (600.0, 0.3),
            (2_500.0, 0.05),
        ];
        let e = worst_interpolation_error(&points, 48, 24);
        assert!(e < 0.05, "{e}");
    }

    #[test]
    fn steps_resolve_the_aerosol_layer() {
        // Ψ_ms at the ground (sun at 60°) with 12 quadratic steps vs 400: measured −1.6 %.
        // Uniform 12-step midpoints (the first sample of an upward ray at 4 km, 3 aerosol
        // scale heights up) gave −18 %, and −7 % with 20 steps.
        let f = Fixture::new();
        let scene = f.scene();
        let dirs = fibonacci_sphere(32);
        let i = 19; // 550 nm
        let coarse = psi_ms(&scene, &dirs, 12, 1.0, 0.5)[i];
        let fine = psi_ms(&scene, &dirs, 400, 1.0, 0.5)[i];
        assert!((coarse / fine - 1.0).abs() < 0.025, "{coarse} {fine}");
    }

    #[test]
    fn built_values_respect_the_cache_bound() {
        let f = Fixture::new();
        let lut = MultipleScatteringLut::build(&f.scene(), 8, 4, 16, 6);
        let bound = psi_ms_bound_sr(&f.albedo);
        assert!((79.5..80.0).contains(&bound), "{bound}");
        assert!(lut
            .table
            .data
            .iter()
            .all(|&v| v >= 0.0 && (v as f64) < 1e-2 * bound));
    }
}
