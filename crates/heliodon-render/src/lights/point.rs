//! An isotropic point light (a bulb far smaller than what it lights).
//!
//! Radiant intensity `I` in W·sr⁻¹ (linear Rec.709), power Φ = 4π I (pbrt-v4,
//! `PointLight::Phi`). Photometric input: `lumens` (Φ_v, lm) or `candela` (I_v, cd); the
//! RGB intensity is `colour / Y(colour) × I_v / 683` with `Y` the Rec.709 luminance, so
//! that `683 Y(I)` is `I_v` (docs/conventions.md "Colour").

use glam::Vec3A;

use super::LightSample;

/// An isotropic point light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    /// Position, m.
    pub position: Vec3A,
    /// Radiant intensity, W·sr⁻¹.
    pub intensity: Vec3A,
}

impl PointLight {
    /// Incident radiance at `p` as a delta in direction: the sample carries `I / d²` as its
    /// "radiance" with pdf 1 (pbrt-v4 `PointLight::SampleLi`), so `f cos L / pdf` is the
    /// reflected radiance. `None` at the light's own position.
    pub fn sample_li(&self, p: Vec3A) -> Option<LightSample> {
        let to = self.position - p;
        let d2 = to.length_squared();
        (d2 > 0.0 && d2.is_finite()).then(|| LightSample {
            wi: to / d2.sqrt(),
            radiance: self.intensity / d2,
            pdf: 1.0,
            mis_pdf: f32::INFINITY,
            distance: d2.sqrt(),
        })
    }

    /// Radiant flux, W.
    pub fn power(&self) -> Vec3A {
        4.0 * std::f32::consts::PI * self.intensity
    }
}

/// RGB intensity (W·sr⁻¹) of luminous intensity `candela` (cd) in colour `colour` (linear
/// Rec.709, any scale, not black).
pub fn rgb_from_candela(colour: Vec3A, candela: f32) -> Vec3A {
    let y = 0.2126 * colour.x + 0.7152 * colour.y + 0.0722 * colour.z;
    if y > 0.0 {
        colour * (candela / (y * heliodon_color::xyz::MAX_LUMINOUS_EFFICACY_LM_PER_W as f32))
    } else {
        Vec3A::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lights::tests::flux_through_sphere;

    /// The flux through a sphere around the light, by Monte Carlo over its points and the
    /// light's samples, is the analytic power 4π I; and 1000 lm of white light is 1000/(4π)
    /// cd, `683 Y(I) = I_v`.
    #[test]
    fn point_light_power_matches_its_flux() {
        let light = PointLight {
            position: Vec3A::new(0.3, 1.0, -0.2),
            intensity: rgb_from_candela(
                Vec3A::new(1.0, 0.8, 0.6),
                1000.0 / (4.0 * std::f32::consts::PI),
            ),
        };
        let flux = flux_through_sphere(
            light.position + Vec3A::new(0.1, -0.2, 0.05),
            3.0,
            40_000,
            |p, _| light.sample_li(p),
        );
        let want = light.power();
        assert!(
            (flux / want - Vec3A::ONE).abs().max_element() < 0.01,
            "{flux} vs {want}"
        );
        let i = light.intensity;
        let lumens =
            683.0 * (0.2126 * i.x + 0.7152 * i.y + 0.0722 * i.z) * 4.0 * std::f32::consts::PI;
        assert!((lumens / 1000.0 - 1.0).abs() < 1e-5, "{lumens}");
    }
}
