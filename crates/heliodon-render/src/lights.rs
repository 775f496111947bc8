//! Light sources of an outdoor scene: the sun as a disk of its real angular size, and the sky
//! or a photographed environment as an importance-sampled environment map.
//!
//! Radiance in W·m⁻²·sr⁻¹, linear Rec.709; pdfs per steradian.

use glam::Vec3A;
use heliodon_envmap::sampling::{EnvironmentDraw, EnvironmentSampleF32, EnvironmentSampler};

use crate::rng::Rng;
use crate::sampling::{uniform_cone, uniform_cone_pdf, Frame};

/// A light sample: direction towards the light, radiance arriving along it, solid-angle pdf.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit world direction towards the light.
    pub wi: Vec3A,
    /// Radiance arriving from `wi`.
    pub radiance: Vec3A,
    /// Solid-angle pdf of `wi`.
    pub pdf: f32,
    /// The pdf for multiple-importance-sampling weights: `pdf`, or for an environment
    /// light the density that [`EnvironmentLight::eval_pdf`] gives for `wi`, which may
    /// differ from it by binary16 rounding (`heliodon_envmap`'s
    /// `EnvironmentSampleF32::mis_pdf_solid_angle`). Weight with this, divide by `pdf`.
    pub mis_pdf: f32,
}

/// The sun as a uniform disk (a cone of directions) of radiance L, sampled uniformly in the
/// cone: pdf = 1 / (2π (1 − cos α)). Its irradiance at normal incidence is E = L · Ω.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunDisk {
    frame: Frame,
    cos_max: f32,
    radiance: Vec3A,
}

impl SunDisk {
    /// A disk centred on unit `direction` with angular radius `angular_radius_rad` and
    /// uniform `radiance`.
    pub fn new(direction: Vec3A, angular_radius_rad: f32, radiance: Vec3A) -> Self {
        Self {
            frame: Frame::new(direction.normalize()),
            cos_max: angular_radius_rad.cos(),
            radiance,
        }
    }

    /// A disk of the given angular radius whose irradiance at normal incidence is
    /// `irradiance` (W/m²): L = E / Ω.
    pub fn from_irradiance(direction: Vec3A, angular_radius_rad: f32, irradiance: Vec3A) -> Self {
        let omega = std::f32::consts::TAU * (1.0 - angular_radius_rad.cos());
        Self::new(direction, angular_radius_rad, irradiance / omega)
    }

    /// Unit direction to the disk's centre.
    pub fn direction(&self) -> Vec3A {
        self.frame.n
    }

    /// Disk radiance.
    pub fn radiance(&self) -> Vec3A {
        self.radiance
    }

    /// Solid angle of the disk, sr.
    pub fn solid_angle_sr(&self) -> f32 {
        std::f32::consts::TAU * (1.0 - self.cos_max)
    }

    /// Samples a direction in the disk.
    pub fn sample(&self, u: [f32; 2]) -> LightSample {
        LightSample {
            wi: self.frame.to_world(uniform_cone(u, self.cos_max)),
            radiance: self.radiance,
            pdf: uniform_cone_pdf(self.cos_max),
            mis_pdf: uniform_cone_pdf(self.cos_max),
        }
    }

    /// Radiance seen along unit `dir`: L inside the disk, 0 outside.
    pub fn eval(&self, dir: Vec3A) -> Vec3A {
        if dir.dot(self.frame.n) >= self.cos_max {
            self.radiance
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

/// An environment light: radiance from every direction, importance sampled in proportion to
/// luminance × solid angle (`heliodon_envmap::sampling`).
pub struct EnvironmentLight {
    sampler: EnvironmentSampler,
    horizon: Option<HorizonBand>,
}

/// The radiance of a sky model in a thin band just above the horizon, where it replaces
/// the baked map ([`EnvironmentLight::with_horizon_band`]).
struct HorizonBand {
    /// `sin` of the band's top elevation: the band is `0 ≤ d_y < max_dy`.
    max_dy: f32,
    /// RGB radiance, W·m⁻²·sr⁻¹, along a unit scene direction.
    radiance: Box<dyn Fn(Vec3A) -> Vec3A + Send + Sync>,
}

impl EnvironmentLight {
    /// Wraps a sampler (which owns its map).
    pub fn new(sampler: EnvironmentSampler) -> Self {
        Self {
            sampler,
            horizon: None,
        }
    }

    /// The same light with `radiance` (W·m⁻²·sr⁻¹ along a unit direction; the sky model
    /// the map was baked from) instead of the map from the horizon up to `band_rad`
    /// above it, for every use alike (what is seen, light samples, MIS), so that the
    /// estimate stays unbiased for the one radiance function. A map of a sky's
    /// `0.7°` rows cannot follow the last fraction of a degree above the horizon, where
    /// the clear sky is brightest and Hosek & Wilkie's model (2012, Eq. 9's
    /// `exp(B / (cos θ + 0.01))` term) turns steeply; a band of two rows costs a model
    /// evaluation for the few rays that pass through it. The light-sampling density stays
    /// the map's, which is positive there.
    pub fn with_horizon_band(
        mut self,
        band_rad: f32,
        radiance: impl Fn(Vec3A) -> Vec3A + Send + Sync + 'static,
    ) -> Self {
        self.horizon = Some(HorizonBand {
            max_dy: band_rad.clamp(0.0, std::f32::consts::FRAC_PI_2).sin(),
            radiance: Box::new(radiance),
        });
        self
    }

    /// The model's radiance along `dir` if it lies in the horizon band.
    #[inline]
    fn in_band(&self, dir: Vec3A) -> Option<Vec3A> {
        let band = self.horizon.as_ref()?;
        let dy = dir.y / dir.length();
        (dy >= 0.0 && dy < band.max_dy).then(|| (band.radiance)(dir.normalize()))
    }

    /// Radiance arriving from unit direction `dir` (bilinear lookup, `f32`, of the map's
    /// own pixels: `heliodon_envmap::EnvironmentSampler::radiance_f32`; the light samples
    /// and [`EnvironmentLight::eval_pdf`] read binary16 texels, within 2⁻¹¹ of it; in the
    /// horizon band, the sky model).
    pub fn eval(&self, dir: Vec3A) -> Vec3A {
        self.in_band(dir)
            .unwrap_or_else(|| Vec3A::from(self.sampler.radiance_f32(dir)))
    }

    /// [`EnvironmentLight::eval`] and the pdf for MIS weights ([`LightSample::mis_pdf`],
    /// within 2⁻¹¹ of [`EnvironmentLight::pdf`]) of `dir` together, mapping the direction
    /// to the map once: (radiance, solid-angle pdf).
    ///
    /// With `upper`, the pdf of [`EnvironmentLight::start_sample`]'s upper table.
    pub fn eval_pdf(&self, dir: Vec3A, upper: bool) -> (Vec3A, f32) {
        let (radiance, pdf) = self.sampler.radiance_mis_pdf_f32(dir, upper);
        (self.in_band(dir).unwrap_or(Vec3A::from(radiance)), pdf)
    }

    /// Samples a direction from two uniform numbers in [0, 1). `f32` numbers carry 24
    /// random bits, of which the pixel choice uses about log₂(pixels); prefer
    /// [`EnvironmentLight::sample_rng`], which resolves the position inside the pixel too.
    pub fn sample(&self, u: [f32; 2]) -> Option<LightSample> {
        self.sample_f64(f64::from(u[0]), f64::from(u[1]), |_| true)
    }

    /// Samples a direction with two 32-bit uniforms from `rng` (one dimension,
    /// [`Rng::next_2d_bits`]; `EnvironmentSampler::sample_bits`): each picks a row or a
    /// column from its high bits and the offset inside it from the next 24.
    pub fn sample_rng(&self, rng: &mut Rng) -> Option<LightSample> {
        self.sample_bits(rng.next_2d_bits(), |_| true)
    }

    /// The first half of [`EnvironmentLight::sample_rng`] (the same draws from `rng`): the
    /// table reads, which the caller overlaps with independent work before
    /// [`EnvironmentLight::finish_sample`]. With `upper`, from the table over the
    /// directions above the horizon (`heliodon_envmap`'s `EnvironmentSampler::start_draw`),
    /// for a surface facing up; weight with [`EnvironmentLight::eval_pdf`]'s same `upper`.
    pub fn start_sample(&self, rng: &mut Rng, upper: bool) -> EnvironmentDraw {
        self.sampler.start_draw(rng.next_2d_bits(), upper)
    }

    /// Whether [`EnvironmentLight::start_sample`] can draw from the upper table (else
    /// `upper` is ignored).
    pub fn has_upper_table(&self) -> bool {
        self.sampler.has_upper_rows()
    }

    /// The second half of [`EnvironmentLight::sample_rng`]; with `Some(normal)`, for a
    /// surface that only receives light from the side `normal` points to: `None` (a zero
    /// contribution), without the radiance lookup, for a direction on the other side.
    pub fn finish_sample(
        &self,
        draw: EnvironmentDraw,
        normal: Option<Vec3A>,
    ) -> Option<LightSample> {
        let accept = |d: Vec3A| normal.is_none_or(|n| d.dot(n) > 0.0);
        self.light_sample(self.sampler.finish_draw(draw, accept)?)
    }

    fn sample_bits(
        &self,
        bits: [u32; 2],
        accept: impl FnOnce(Vec3A) -> bool,
    ) -> Option<LightSample> {
        self.light_sample(self.sampler.sample_bits(bits, accept)?)
    }

    fn light_sample(&self, s: EnvironmentSampleF32) -> Option<LightSample> {
        let pdf = s.pdf_solid_angle;
        (pdf > 0.0 && pdf.is_finite()).then(|| LightSample {
            wi: s.direction,
            radiance: self
                .in_band(s.direction)
                .unwrap_or(Vec3A::from(s.rgb_radiance)),
            pdf,
            mis_pdf: s.mis_pdf_solid_angle,
        })
    }

    fn sample_f64(
        &self,
        u1: f64,
        u2: f64,
        accept: impl FnOnce(Vec3A) -> bool,
    ) -> Option<LightSample> {
        let s = self
            .sampler
            .sample_accepting(u1, u2, |d| accept(d.as_vec3a()))?;
        let pdf = s.pdf_solid_angle as f32;
        let wi = Vec3A::from(s.direction.as_vec3());
        (pdf > 0.0 && pdf.is_finite()).then(|| LightSample {
            wi,
            radiance: self.in_band(wi).unwrap_or(Vec3A::from(s.rgb_radiance)),
            pdf,
            mis_pdf: pdf,
        })
    }

    /// pdf of [`EnvironmentLight::sample`] for `dir`.
    pub fn pdf(&self, dir: Vec3A) -> f32 {
        self.sampler.pdf_f32(dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// An environment light's samples report the pdf that `pdf` and the MIS pdf and
    /// radiance that `eval_pdf` give for the same direction (the MIS pdf within binary16
    /// rounding of the pdf), and the estimate of the irradiance on an upward plane from a
    /// constant map of radiance L is π L (∫ L cos⁺ dω over the upper hemisphere).
    #[test]
    fn environment_samples_match_eval_pdf() {
        use heliodon_envmap::environment::EnvironmentMap;
        use heliodon_envmap::projection::ProjectionKind;
        use heliodon_image::RgbImage;
        let mut image = RgbImage::new(32, 16);
        for y in 0..16 {
            for x in 0..32 {
                image.set(x, y, [2.0; 3]);
            }
        }
        let (map, _) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
        let light = EnvironmentLight::new(EnvironmentSampler::new(map));
        let mut rng = Rng::for_sample(4, 5, 6);
        let n = 20_000;
        let mut e = 0.0f64;
        for _ in 0..n {
            let Some(s) = light.sample_rng(&mut rng) else {
                continue;
            };
            let (radiance, mis_pdf) = light.eval_pdf(s.wi, false);
            assert!(
                (mis_pdf / s.pdf - 1.0).abs() < 6e-4,
                "{mis_pdf} vs {}",
                s.pdf
            );
            assert!((mis_pdf / s.mis_pdf - 1.0).abs() < 1e-4);
            assert!((radiance - s.radiance).abs().max_element() < 1e-4);
            assert!((light.pdf(s.wi) / s.pdf - 1.0).abs() < 1e-4);
            e += f64::from(s.radiance.x * s.wi.y.max(0.0) / s.pdf);
        }
        let e = e / f64::from(n);
        // The density is uniform up to the piecewise-constant sin θ of each row, so the
        // estimate is within a few tenths of a percent of π · 2.
        assert!((e / (std::f64::consts::PI * 2.0) - 1.0).abs() < 0.01, "{e}");
    }
}
