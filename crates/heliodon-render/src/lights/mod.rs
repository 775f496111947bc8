//! Light sources: the sun as a limb-darkened disk of its real angular size ([`sun`]), the
//! sky or a photographed environment as an importance-sampled environment map
//! ([`environment`]).
//!
//! Radiance in W·m⁻²·sr⁻¹, linear Rec.709; pdfs per steradian.

pub mod environment;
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
