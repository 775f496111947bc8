//! The sky or a photographed environment as an importance-sampled environment map.
//!
//! Radiance in W·m⁻²·sr⁻¹, linear Rec.709; pdfs per steradian.

use glam::{DVec3, Vec3A};
use heliodon_envmap::environment::gauss_legendre_4;
use heliodon_envmap::sampling::{EnvironmentDraw, EnvironmentSampleF32, EnvironmentSampler};

use super::LightSample;
use crate::rng::Rng;

/// An environment light: radiance from every direction, importance sampled in proportion to
/// luminance × solid angle (`heliodon_envmap::sampling`).
pub struct EnvironmentLight {
    sampler: EnvironmentSampler,
    horizon: Option<HorizonBand>,
    /// [`EnvironmentLight::upward_irradiance`].
    upward_irradiance: Option<Vec3A>,
}

/// The radiance of a sky model in a thin band just above the horizon, where it replaces
/// the baked map ([`EnvironmentLight::with_horizon_band`]), tabulated on a grid fine enough
/// to follow the sky's turn there: plain data evaluated by the light code (no closure, no
/// model object), which a GPU back end could upload as it is.
///
/// Rows are uniform in `t = 1 / (d_y + 0.01)`, the variable of Hosek & Wilkie's horizon
/// term `exp(B / (cos θ + 0.01))` (2012, Eq. 9; `cos θ = d_y`), in which that term is
/// smooth, so that linear interpolation follows it within a few parts in 10⁴ where a grid
/// uniform in elevation would need hundreds of rows; columns are uniform in azimuth
/// `φ = atan2(d_x, d_z)`, wrapping around.
struct HorizonBand {
    /// `sin` of the band's top elevation: the band is `0 ≤ d_y < max_dy`.
    max_dy: f32,
    /// `t` at the horizon (`1 / 0.01`) and its step per row (negative: `t` falls upwards).
    t_horizon: f32,
    t_step: f32,
    /// RGB radiance, W·m⁻²·sr⁻¹, at the grid's nodes: [`BAND_ROWS`] rows from the horizon
    /// up, [`BAND_COLUMNS`] columns each, row-major.
    radiance: Vec<[f32; 3]>,
}

/// Rows of the horizon band's grid (nodes, the horizon and the band's top included).
const BAND_ROWS: usize = 33;
/// Columns of the horizon band's grid, a node every `360° / 1024`.
const BAND_COLUMNS: usize = 1024;
/// Hosek & Wilkie's horizon offset, the `0.01` of `exp(B / (cos θ + 0.01))`.
const BAND_T_OFFSET: f32 = 0.01;

impl HorizonBand {
    /// Tabulates `radiance` (along unit directions) over the band from the horizon to
    /// `sin` elevation `max_dy`.
    fn new(max_dy: f32, radiance: impl Fn(Vec3A) -> Vec3A) -> Self {
        let t_horizon = 1.0 / BAND_T_OFFSET;
        let t_top = 1.0 / (max_dy + BAND_T_OFFSET);
        let t_step = (t_top - t_horizon) / (BAND_ROWS - 1) as f32;
        let mut grid = Vec::with_capacity(BAND_ROWS * BAND_COLUMNS);
        for row in 0..BAND_ROWS {
            let t = t_horizon + t_step * row as f32;
            let dy = (1.0 / t - BAND_T_OFFSET).clamp(0.0, max_dy);
            let cos_e = (1.0 - dy * dy).max(0.0).sqrt();
            for column in 0..BAND_COLUMNS {
                let phi = std::f32::consts::TAU * (column as f32 / BAND_COLUMNS as f32 - 0.5);
                let (sin_p, cos_p) = phi.sin_cos();
                let rgb = radiance(Vec3A::new(cos_e * sin_p, dy, cos_e * cos_p));
                grid.push(rgb.to_array());
            }
        }
        Self {
            max_dy,
            t_horizon,
            t_step,
            radiance: grid,
        }
    }

    /// The band's share of the irradiance on an upward plane, `∫ L d_y dω` over `0 ≤ d_y <
    /// max_dy`, W·m⁻²: with `dω = dd_y dφ` and the columns' periodic linear interpolant
    /// integrating to `2π` times a row's mean, `2π ∫ d_y M(d_y) dd_y`, `M` the blend of the
    /// row means that [`Self::eval`] makes (linear in `t`), taken between node rows by
    /// Gauss–Legendre quadrature.
    fn upward_irradiance(&self) -> DVec3 {
        let means: Vec<DVec3> = self
            .radiance
            .chunks_exact(BAND_COLUMNS)
            .map(|row| {
                row.iter()
                    .map(|&rgb| Vec3A::from(rgb).as_dvec3())
                    .sum::<DVec3>()
                    / BAND_COLUMNS as f64
            })
            .collect();
        let (t_horizon, t_step) = (f64::from(self.t_horizon), f64::from(self.t_step));
        let dy_at = |row: usize| 1.0 / (t_horizon + t_step * row as f64) - f64::from(BAND_T_OFFSET);
        let blend = |dy: f64| {
            let r = ((1.0 / (dy + f64::from(BAND_T_OFFSET)) - t_horizon) / t_step)
                .clamp(0.0, (BAND_ROWS - 1) as f64);
            let row = (r as usize).min(BAND_ROWS - 2);
            means[row].lerp(means[row + 1], r - row as f64)
        };
        let mut e = DVec3::ZERO;
        for row in 0..BAND_ROWS - 1 {
            let (a, b) = (
                dy_at(row).max(0.0),
                dy_at(row + 1).min(f64::from(self.max_dy)),
            );
            if b > a {
                e += DVec3::from_array(std::array::from_fn(|c| {
                    gauss_legendre_4(a, b, |dy| dy * blend(dy)[c])
                }));
            }
        }
        e * std::f64::consts::TAU
    }

    /// Bilinear radiance along unit direction `n` (in the band: `0 ≤ n.y < max_dy`).
    fn eval(&self, n: Vec3A) -> Vec3A {
        let t = 1.0 / (n.y + BAND_T_OFFSET);
        let r = ((t - self.t_horizon) / self.t_step).clamp(0.0, (BAND_ROWS - 1) as f32);
        let row = (r as usize).min(BAND_ROWS - 2);
        let fy = r - row as f32;
        let c = (n.x.atan2(n.z) / std::f32::consts::TAU + 0.5) * BAND_COLUMNS as f32;
        let c = c.rem_euclid(BAND_COLUMNS as f32);
        let column = (c as usize).min(BAND_COLUMNS - 1);
        let fx = c - column as f32;
        let next = (column + 1) % BAND_COLUMNS;
        let at =
            |row: usize, column: usize| Vec3A::from(self.radiance[row * BAND_COLUMNS + column]);
        let low = at(row, column).lerp(at(row, next), fx);
        let high = at(row + 1, column).lerp(at(row + 1, next), fx);
        low.lerp(high, fy)
    }
}

impl EnvironmentLight {
    /// Wraps a sampler (which owns its map).
    pub fn new(sampler: EnvironmentSampler) -> Self {
        let upward_irradiance = sampler
            .map()
            .upward_irradiance(0.0, std::f64::consts::FRAC_PI_2)
            .map(|e| DVec3::from_array(e).as_vec3a());
        Self {
            sampler,
            horizon: None,
            upward_irradiance,
        }
    }

    /// The same light with `radiance` (W·m⁻²·sr⁻¹ along a unit direction; the sky model
    /// the map was baked from) instead of the map from the horizon up to `band_rad`
    /// above it, for every use alike (what is seen, light samples, MIS), so that the
    /// estimate stays unbiased for the one radiance function. A map of a sky's
    /// `0.7°` rows cannot follow the last fraction of a degree above the horizon, where
    /// the clear sky is brightest and Hosek & Wilkie's model (2012, Eq. 9's
    /// `exp(B / (cos θ + 0.01))` term) turns steeply; a band of two rows costs a model
    /// lookup in a fine table of the model (`HorizonBand`, tabulated here) for the few
    /// rays that pass through it. The light-sampling density stays the map's, which is
    /// positive there.
    pub fn with_horizon_band(mut self, band_rad: f32, radiance: impl Fn(Vec3A) -> Vec3A) -> Self {
        let max_dy = band_rad.clamp(0.0, std::f32::consts::FRAC_PI_2).sin();
        self.horizon = (max_dy > 0.0).then(|| HorizonBand::new(max_dy, radiance));
        if let Some(band) = &self.horizon {
            // The map up to the band's top, the band's model radiance below it.
            let top = std::f64::consts::FRAC_PI_2 - f64::from(band.max_dy).asin();
            self.upward_irradiance = self
                .sampler
                .map()
                .upward_irradiance(0.0, top)
                .map(|e| (DVec3::from_array(e) + band.upward_irradiance()).as_vec3a());
        }
        self
    }

    /// The model's radiance along `dir` if it lies in the horizon band.
    #[inline]
    fn in_band(&self, dir: Vec3A) -> Option<Vec3A> {
        let band = self.horizon.as_ref()?;
        let dy = dir.y / dir.length();
        (dy >= 0.0 && dy < band.max_dy).then(|| band.eval(dir.normalize()))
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
    /// With `upper`, the pdf of [`EnvironmentLight::start_sample`]'s upper distribution.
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
        self.sample_u32(rng.next_2d_bits())
    }

    /// Samples a direction from two 32-bit uniforms (a named sample dimension,
    /// [`Rng::get_2d_bits`]), as [`EnvironmentLight::sample_rng`] does.
    pub fn sample_u32(&self, bits: [u32; 2]) -> Option<LightSample> {
        self.sample_bits(bits, |_| true)
    }

    /// The first half of [`EnvironmentLight::sample_u32`] (from the same two 32-bit
    /// uniforms `bits`): the table reads, which the caller overlaps with independent work before
    /// [`EnvironmentLight::finish_sample`]. With `upper`, from the distribution weighted by
    /// the cosine to the zenith (`heliodon_envmap`'s `EnvironmentSampler::start_draw`),
    /// for a surface facing up; weight with [`EnvironmentLight::eval_pdf`]'s same `upper`.
    pub fn start_sample(&self, bits: [u32; 2], upper: bool) -> EnvironmentDraw {
        self.sampler.start_draw(bits, upper)
    }

    /// [`EnvironmentLight::start_sample`], asking the cache (`prefetch`, the prefetch
    /// instruction) for the tables' cells it searches and the texels that
    /// [`EnvironmentLight::finish_sample`] reads as soon as the draw knows where they lie
    /// (`heliodon_envmap`'s `EnvironmentSampler::start_draw_prefetching`). The same draw.
    pub fn start_sample_prefetching(
        &self,
        bits: [u32; 2],
        upper: bool,
        prefetch: &mut impl FnMut(*const u8),
    ) -> EnvironmentDraw {
        self.sampler.start_draw_prefetching(bits, upper, prefetch)
    }

    /// Whether [`EnvironmentLight::start_sample`] can draw from the upper distribution (else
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
            distance: f32::INFINITY,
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
            distance: f32::INFINITY,
        })
    }

    /// The irradiance this light puts on an unoccluded upward plane, `∫ L max(d_y, 0) dω`,
    /// RGB, W·m⁻² (exact up to rounding: `EnvironmentMap::upward_irradiance` and the
    /// horizon band's own integral); `None` for maps other than latlong.
    pub fn upward_irradiance(&self) -> Option<Vec3A> {
        self.upward_irradiance
    }

    /// pdf of [`EnvironmentLight::sample`] for `dir`.
    pub fn pdf(&self, dir: Vec3A) -> f32 {
        self.sampler.pdf_f32(dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The upward irradiance of a light with a horizon band is `∫ L max(d_y, 0) dω` of what
    /// it shows: the map above the band, the model in it. A midpoint sum of `eval` over a
    /// grid uniform in `d_y` (fine enough for the band's steep turn) agrees within 10⁻⁶ (7 ×
    /// 10⁻⁸).
    #[test]
    fn upward_irradiance_counts_the_horizon_band() {
        use heliodon_envmap::environment::EnvironmentMap;
        use heliodon_envmap::projection::ProjectionKind;
        let sky = |d: Vec3A| {
            let glow = (-4.0 * d.y.max(0.0)).exp() * (1.0 + 0.3 * d.x);
            Vec3A::new(0.5 + 2.0 * glow, 0.7 + glow, 1.0 + 0.5 * glow)
        };
        let image = heliodon_envmap::bake(&heliodon_envmap::projection::LatLong, 64, 32, |d| {
            let rgb = sky(d.as_vec3a());
            if d.y > 0.0 {
                rgb.to_array()
            } else {
                [0.0; 3]
            }
        });
        let (map, _) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
        let map = map.with_horizon_edge().unwrap();
        let light =
            EnvironmentLight::new(EnvironmentSampler::new(map)).with_horizon_band(0.06, sky);
        let (n_y, n_phi) = (10_000, 2048);
        let mut e = glam::DVec3::ZERO;
        for i in 0..n_y {
            let dy = (i as f64 + 0.5) / n_y as f64;
            let horizontal = (1.0 - dy * dy).sqrt();
            for j in 0..n_phi {
                let phi = std::f64::consts::TAU * (j as f64 + 0.5) / n_phi as f64;
                let d = glam::DVec3::new(horizontal * phi.cos(), dy, horizontal * phi.sin());
                // dω = dd_y dφ.
                e += light.eval(d.as_vec3a()).as_dvec3()
                    * dy
                    * (std::f64::consts::TAU / (n_y as f64 * n_phi as f64));
            }
        }
        let exact = light.upward_irradiance().unwrap().as_dvec3();
        let no_band = EnvironmentLight::new(light.sampler.clone())
            .upward_irradiance()
            .unwrap();
        assert!(
            ((exact - e) / e).abs().max_element() < 1e-6,
            "{exact} vs {e}"
        );
        // The map alone misses the band's turn by 3.6 × 10⁻⁴.
        assert!(
            ((no_band.as_dvec3() - e) / e).abs().max_element() > 1e-4,
            "{no_band} vs {e}"
        );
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
        let (mut e, mut e2) = (0.0f64, 0.0f64);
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
            let value = f64::from(s.radiance.x * s.wi.y.max(0.0) / s.pdf);
            e += value;
            e2 += value * value;
        }
        let e = e / f64::from(n);
        let sigma = ((e2 / f64::from(n) - e * e) / f64::from(n)).sqrt();
        // The density is near uniform over the sphere, so half the samples fall below the
        // plane: one standard error is about 0.9 % of π · 2 (independent PCG numbers).
        let want = std::f64::consts::PI * 2.0;
        assert!((e - want).abs() < 4.0 * sigma, "{e} ± {sigma} vs {want}");
        assert!(sigma / want < 0.012, "{sigma}");
    }
}
