//! Light sources, a file per light: the sun as a limb-darkened disk of its real angular
//! size ([`sun`]), the sky or a photographed environment as an importance-sampled
//! environment map ([`environment`]), and the scene's own lights ([`local`]): point
//! ([`point`]) and spot ([`spot`]) lamps with photometric brightness, and emissive meshes
//! ([`area`]), chosen by power.
//!
//! Every light has the same interface, after pbrt-v4's `Light` (`base/light.h`): a sample
//! of the incident radiance at a point (`sample_li`: direction, radiance, solid-angle pdf,
//! distance), the pdf of a direction that reaches it (`pdf`, `pdf_li`), its power
//! (`power`; the environment's is not computed yet), and the radiance it emits along a ray that meets it (`eval`, `emitted`).
//! Delta lights (point, spot) report pdf 1 and an infinite MIS pdf: only light sampling
//! reaches them. Nothing here depends on threads or CPU-only types, so a wavefront or GPU
//! back end can share it.
//!
//! Radiance in W·m⁻²·sr⁻¹, linear Rec.709; intensity W·sr⁻¹; power W; pdfs per steradian.

pub mod area;
pub mod environment;
pub mod local;
pub mod point;
pub mod spot;
pub mod sun;

use glam::Vec3A;

pub use environment::EnvironmentLight;
pub use sun::SunDisk;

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
    /// Distance to the point sampled on the light, m: the shadow ray's length
    /// (`f32::INFINITY` for the sun and the environment).
    pub distance: f32,
}

#[cfg(test)]
pub(crate) mod tests {
    use super::LightSample;
    use crate::rng::Rng;
    use glam::Vec3A;

    /// Radiant flux (W) through the sphere of radius `radius` around `centre` from a light
    /// inside it, by Monte Carlo (pbrt-v4's light power tests): points `x` uniform on the
    /// sphere, one light sample each, `Φ = 4π r² E[L (wᵢ · −n)⁺ / pdf]` with `n` the
    /// outward normal at `x`.
    pub(crate) fn flux_through_sphere(
        centre: Vec3A,
        radius: f32,
        n: u32,
        mut sample: impl FnMut(Vec3A, [f32; 3]) -> Option<LightSample>,
    ) -> Vec3A {
        let mut rng = Rng::for_sample(21, 22, 23);
        let mut sum = glam::DVec3::ZERO;
        for _ in 0..n {
            let [a, b] = rng.next_2d();
            let z = 1.0 - 2.0 * a;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = std::f32::consts::TAU * b;
            let normal = Vec3A::new(r * phi.cos(), r * phi.sin(), z);
            let x = centre + radius * normal;
            let u = [rng.next_f32(), rng.next_f32(), rng.next_f32()];
            if let Some(s) = sample(x, u) {
                let cos = s.wi.dot(-normal).max(0.0);
                sum += (s.radiance * (cos / s.pdf)).as_dvec3();
            }
        }
        let area = 4.0 * std::f64::consts::PI * f64::from(radius * radius);
        (sum * area / f64::from(n)).as_vec3a()
    }
}
