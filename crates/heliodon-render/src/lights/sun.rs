//! The sun as a disk of its real angular size, limb-darkened.
//!
//! Radiance in W·m⁻²·sr⁻¹, linear Rec.709; pdfs per steradian.

use glam::Vec3A;

use super::LightSample;
use crate::sampling::{uniform_cone, uniform_cone_pdf, Frame};

/// Nodes of the limb-darkening table, evenly spaced in the disk's solid angle.
const LIMB_NODES: usize = 33;

/// The sun as a disk (a cone of directions) of angular radius α and disk-averaged radiance
/// L̄, sampled uniformly in the cone: pdf = 1 / Ω, Ω = 2π (1 − cos α). Across the disk the
/// radiance is L̄ times a limb-darkening profile whose mean over the disk is 1 (uniform
/// unless [`SunDisk::with_limb_darkening`]), so the irradiance at normal incidence is
/// E = L̄ Ω either way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunDisk {
    frame: Frame,
    cos_max: f32,
    radiance: Vec3A,
    /// Relative radiance at `s = (1 − cos θ) / (1 − cos α)`, `s = k / (LIMB_NODES − 1)`,
    /// linear between nodes, mean 1 over `s ∈ [0, 1]` (the disk's solid angle).
    limb: Option<[Vec3A; LIMB_NODES]>,
}

impl SunDisk {
    /// A disk centred on unit `direction` with angular radius `angular_radius_rad` and
    /// uniform `radiance`.
    pub fn new(direction: Vec3A, angular_radius_rad: f32, radiance: Vec3A) -> Self {
        Self {
            frame: Frame::new(direction.normalize()),
            cos_max: angular_radius_rad.cos(),
            radiance,
            limb: None,
        }
    }

    /// A disk of the given angular radius whose irradiance at normal incidence is
    /// `irradiance` (W/m²): L̄ = E / Ω.
    pub fn from_irradiance(direction: Vec3A, angular_radius_rad: f32, irradiance: Vec3A) -> Self {
        let omega = std::f32::consts::TAU * (1.0 - angular_radius_rad.cos());
        Self::new(direction, angular_radius_rad, irradiance / omega)
    }

    /// The same disk, its radiance varying across it as `profile(r)` (relative RGB radiance
    /// at the fraction `r ∈ [0, 1]` of the disk's radius from its centre, any scale), with
    /// the same disk average and so the same power: the table is normalised so that its
    /// mean over the disk's solid angle, which the uniform cone samples, is exactly 1 per
    /// channel. A profile that is zero or not finite leaves the disk uniform.
    pub fn with_limb_darkening(mut self, profile: impl Fn(f64) -> [f64; 3]) -> Self {
        let one_minus_cos = 1.0 - f64::from(self.cos_max);
        let alpha = f64::from(self.cos_max).acos();
        let mut table = [Vec3A::ZERO; LIMB_NODES];
        for (k, node) in table.iter_mut().enumerate() {
            let s = k as f64 / (LIMB_NODES - 1) as f64;
            let theta = (1.0 - s * one_minus_cos).clamp(-1.0, 1.0).acos();
            let r = if alpha > 0.0 {
                (theta / alpha).min(1.0)
            } else {
                0.0
            };
            let p = profile(r);
            *node = Vec3A::new(p[0] as f32, p[1] as f32, p[2] as f32).max(Vec3A::ZERO);
        }
        // Mean of the piecewise-linear profile over s ∈ [0, 1] (the trapezoidal rule is
        // exact for it).
        let mean =
            table.windows(2).map(|w| 0.5 * (w[0] + w[1])).sum::<Vec3A>() / (LIMB_NODES - 1) as f32;
        if mean.is_finite() && mean.min_element() > 0.0 {
            for node in &mut table {
                *node /= mean;
            }
            self.limb = Some(table);
        }
        self
    }

    /// Unit direction to the disk's centre.
    pub fn direction(&self) -> Vec3A {
        self.frame.n
    }

    /// Disk-averaged radiance L̄.
    pub fn radiance(&self) -> Vec3A {
        self.radiance
    }

    /// Solid angle of the disk, sr.
    pub fn solid_angle_sr(&self) -> f32 {
        std::f32::consts::TAU * (1.0 - self.cos_max)
    }

    /// Power the sun delivers to a scene of bounding radius `scene_radius_m` (m), W: its
    /// irradiance at normal incidence over the scene's disk, `π r² L̄ Ω` (pbrt-v4,
    /// `DistantLight::Phi`).
    pub fn power(&self, scene_radius_m: f32) -> Vec3A {
        std::f32::consts::PI
            * scene_radius_m
            * scene_radius_m
            * self.radiance
            * self.solid_angle_sr()
    }

    /// Radiance at cosine `cos_theta` from the disk's centre (inside the disk).
    #[inline]
    fn radiance_at(&self, cos_theta: f32) -> Vec3A {
        let Some(table) = &self.limb else {
            return self.radiance;
        };
        let s = ((1.0 - cos_theta) / (1.0 - self.cos_max)).clamp(0.0, 1.0);
        let x = s * (LIMB_NODES - 1) as f32;
        let k = (x as usize).min(LIMB_NODES - 2);
        let f = x - k as f32;
        self.radiance * (table[k] + f * (table[k + 1] - table[k]))
    }

    /// Samples a direction in the disk.
    pub fn sample(&self, u: [f32; 2]) -> LightSample {
        let local = uniform_cone(u, self.cos_max);
        LightSample {
            wi: self.frame.to_world(local),
            radiance: self.radiance_at(local.z),
            pdf: uniform_cone_pdf(self.cos_max),
            mis_pdf: uniform_cone_pdf(self.cos_max),
            distance: f32::INFINITY,
        }
    }

    /// Radiance seen along unit `dir`: the disk's inside it, 0 outside.
    pub fn eval(&self, dir: Vec3A) -> Vec3A {
        let c = dir.dot(self.frame.n);
        if c >= self.cos_max {
            self.radiance_at(c)
        } else {
            Vec3A::ZERO
        }
    }

    /// pdf of [`SunDisk::sample`] for `dir`.
    pub fn pdf(&self, dir: Vec3A) -> f32 {
        if dir.dot(self.frame.n) >= self.cos_max {
            uniform_cone_pdf(self.cos_max)
        } else {
            0.0
        }
    }
}

pub use heliodon_sky::hosek_wilkie::solar_limb_darkening;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn sun_disk_irradiance_is_radiance_times_solid_angle() {
        // E⊥ = ∫_disk L cos dω ≈ L Ω for a small disk; Monte Carlo over the disk's samples.
        let radius = 0.2666f32.to_radians();
        let sun = SunDisk::from_irradiance(Vec3A::Y, radius, Vec3A::splat(1000.0));
        let mut rng = Rng::for_sample(1, 2, 3);
        let n = 10_000;
        let mut e = 0.0f64;
        for _ in 0..n {
            let s = sun.sample(rng.next_2d());
            assert!(sun.eval(s.wi).x > 0.0);
            assert!((sun.pdf(s.wi) - s.pdf).abs() < 1e-3 * s.pdf);
            e += f64::from(s.radiance.x * s.wi.y / s.pdf);
        }
        assert!((e / n as f64 - 1000.0).abs() < 0.1, "{}", e / n as f64);
        assert_eq!(sun.eval(Vec3A::X), Vec3A::ZERO);
    }

    /// The limb-darkened disk keeps the uniform disk's power: the Monte Carlo irradiance
    /// (the uniform cone's samples, as the integrator draws them) and a quadrature of
    /// `eval` over the disk both give L̄ Ω, per channel.
    #[test]
    fn limb_darkening_conserves_the_disk_power() {
        let radius = 0.2666f32.to_radians();
        let profile = solar_limb_darkening(0.6, 3.0).unwrap();
        let sun = SunDisk::from_irradiance(Vec3A::Y, radius, Vec3A::new(900.0, 800.0, 700.0))
            .with_limb_darkening(profile);
        let mut rng = Rng::for_sample(3, 2, 1);
        let n = 200_000;
        let mut e = glam::DVec3::ZERO;
        for _ in 0..n {
            let s = sun.sample(rng.next_2d());
            e += (s.radiance * (s.wi.y / s.pdf)).as_dvec3();
        }
        let e = e / f64::from(n);
        for (got, want) in e.to_array().iter().zip([900.0, 800.0, 700.0]) {
            // cos θ ≤ 1 over the disk loses 1.1·10⁻⁵; the rest is noise (≈ 0.05 %).
            assert!((got / want - 1.0).abs() < 2e-3, "{got} vs {want}");
        }
        // Quadrature in θ: ∫₀^α L(θ) 2π sin θ dθ = L̄ Ω.
        let steps = 4000;
        let mut q = Vec3A::ZERO;
        for i in 0..steps {
            let theta = radius * (i as f32 + 0.5) / steps as f32;
            let dir = Vec3A::new(theta.sin(), theta.cos(), 0.0);
            q += sun.eval(dir) * std::f32::consts::TAU * theta.sin() * (radius / steps as f32);
        }
        let want = sun.radiance() * sun.solid_angle_sr();
        assert!(
            ((q / want) - Vec3A::ONE).abs().max_element() < 2e-3,
            "{q} vs {want}"
        );
    }

    /// The Sun's observed limb darkening: at μ = 0.5 the visible intensity is about 0.7 of
    /// the centre's (near the linear law `1 − u (1 − μ)` with u ≈ 0.6 at 550 nm; Neckel &
    /// Labs 1994, "Solar limb darkening 1986–1990 (λλ 303 to 1099 nm)", Solar Physics
    /// 153), deeper in blue than in red; near the limb (r = 0.99, μ = 0.14) well under
    /// two thirds of the centre in every channel.
    #[test]
    fn solar_limb_darkening_matches_the_observed_sun() {
        let profile = solar_limb_darkening(0.8, 2.5).unwrap();
        let centre = profile(0.0);
        let half_mu = profile(0.75f64.sqrt());
        let limb = profile(0.99);
        let ratio = |c: usize, p: [f64; 3]| p[c] / centre[c];
        assert!(
            (0.62..0.8).contains(&ratio(1, half_mu)),
            "{half_mu:?} / {centre:?}"
        );
        assert!(ratio(2, half_mu) < ratio(1, half_mu) && ratio(1, half_mu) < ratio(0, half_mu));
        for c in 0..3 {
            assert!(ratio(c, limb) < 0.65, "{limb:?} / {centre:?}");
        }
        // The disk seen by the renderer: centre brighter than the average, limb darker.
        let sun = SunDisk::new(Vec3A::Y, 0.0047, Vec3A::ONE).with_limb_darkening(profile);
        assert!(sun.eval(Vec3A::Y).y > 1.1);
        let edge = Vec3A::new(0.00465f32.sin(), 0.00465f32.cos(), 0.0);
        assert!(sun.eval(edge).y < 0.7);
    }
}
