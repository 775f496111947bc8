//! A spot light: a point light whose intensity falls off smoothly towards the edge of a cone
//! (pbrt-v4's `SpotLight`: full intensity inside `cone − delta`, a smoothstep in `cos θ`
//! down to zero at `cone`).
//!
//! Power Φ = 2π I ((1 − cos θ_start) + (cos θ_start − cos θ_end) / 2) (pbrt-v4,
//! `SpotLight::Phi`; the smoothstep's integral over its interval is exactly half of it).

use glam::Vec3A;

use super::LightSample;
use crate::sampling::Frame;

/// A spot light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotLight {
    position: Vec3A,
    frame: Frame,
    /// Peak radiant intensity, W·sr⁻¹.
    intensity: Vec3A,
    cos_falloff_start: f32,
    cos_falloff_end: f32,
}

impl SpotLight {
    /// A spot at `position` (m) aiming along `direction` with peak intensity `intensity`
    /// (W·sr⁻¹), `cone_rad` the half-angle where the light ends and `delta_rad` the width of
    /// the falloff inside it (both clamped to `[0, π/2]`, the delta to the cone).
    pub fn new(
        position: Vec3A,
        direction: Vec3A,
        intensity: Vec3A,
        cone_rad: f32,
        delta_rad: f32,
    ) -> Self {
        let cone = cone_rad.clamp(0.0, std::f32::consts::FRAC_PI_2);
        let start = (cone - delta_rad.clamp(0.0, cone)).max(0.0);
        Self {
            position,
            frame: Frame::new(direction.normalize()),
            intensity,
            cos_falloff_start: start.cos(),
            cos_falloff_end: cone.cos(),
        }
    }

    /// The solid angle the peak intensity would need to give the same power, sr:
    /// Φ = I × this.
    pub fn effective_solid_angle(cone_rad: f32, delta_rad: f32) -> f32 {
        let cone = cone_rad.clamp(0.0, std::f32::consts::FRAC_PI_2);
        let (cs, ce) = ((cone - delta_rad.clamp(0.0, cone)).cos(), cone.cos());
        std::f32::consts::TAU * ((1.0 - cs) + (cs - ce) / 2.0)
    }

    /// Relative intensity towards unit `w` (world), in [0, 1].
    fn falloff(&self, w: Vec3A) -> f32 {
        let c = w.dot(self.frame.n);
        if c >= self.cos_falloff_start {
            return 1.0;
        }
        if c <= self.cos_falloff_end || self.cos_falloff_start <= self.cos_falloff_end {
            return 0.0;
        }
        let t = (c - self.cos_falloff_end) / (self.cos_falloff_start - self.cos_falloff_end);
        t * t * (3.0 - 2.0 * t)
    }

    /// Position, m.
    pub fn position(&self) -> Vec3A {
        self.position
    }

    /// Whether the spot sheds any light on `p` (inside its cone).
    pub fn illuminates(&self, p: Vec3A) -> bool {
        let w = (p - self.position).normalize_or_zero();
        w != Vec3A::ZERO && self.falloff(w) > 0.0
    }

    /// Incident radiance at `p` (a delta in direction, as [`super::point::PointLight`]);
    /// `None` outside the cone or at the light.
    pub fn sample_li(&self, p: Vec3A) -> Option<LightSample> {
        let to = self.position - p;
        let d2 = to.length_squared();
        if !(d2 > 0.0 && d2.is_finite()) {
            return None;
        }
        let wi = to / d2.sqrt();
        let k = self.falloff(-wi);
        (k > 0.0).then(|| LightSample {
            wi,
            radiance: self.intensity * (k / d2),
            pdf: 1.0,
            mis_pdf: f32::INFINITY,
            distance: d2.sqrt(),
        })
    }

    /// Radiant flux, W.
    pub fn power(&self) -> Vec3A {
        let (cs, ce) = (self.cos_falloff_start, self.cos_falloff_end);
        self.intensity * (std::f32::consts::TAU * ((1.0 - cs) + (cs - ce) / 2.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lights::tests::flux_through_sphere;

    /// pbrt's power test: the flux through a sphere around the spot, by Monte Carlo, is
    /// the analytic power; nothing leaves outside the cone.
    #[test]
    fn spot_light_power_matches_its_flux() {
        let light = SpotLight::new(
            Vec3A::new(0.0, 2.0, 0.0),
            Vec3A::new(0.2, -1.0, 0.1),
            Vec3A::new(30.0, 20.0, 10.0),
            40f32.to_radians(),
            15f32.to_radians(),
        );
        let flux = flux_through_sphere(Vec3A::new(0.05, 2.1, 0.0), 2.5, 200_000, |p, _| {
            light.sample_li(p)
        });
        let want = light.power();
        assert!(
            (flux / want - Vec3A::ONE).abs().max_element() < 0.015,
            "{flux} vs {want}"
        );
        assert!(light.sample_li(Vec3A::new(0.0, 3.0, 0.0)).is_none());
        let omega = SpotLight::effective_solid_angle(40f32.to_radians(), 15f32.to_radians());
        assert!((light.power().x / 30.0 / omega - 1.0).abs() < 1e-5);
    }
}
