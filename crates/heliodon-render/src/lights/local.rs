//! The scene's own lights (point, spot, emissive meshes) behind one interface, and a
//! light sampler that picks one of them per shading point in proportion to its power
//! (pbrt-v4's `PowerLightSampler`), so many lamps cost one shadow ray.

use glam::Vec3A;

use super::area::AreaLight;
use super::point::PointLight;
use super::spot::SpotLight;
use super::LightSample;

/// One local light.
#[derive(Clone, Debug, PartialEq)]
pub enum LocalLight {
    /// An isotropic point light.
    Point(PointLight),
    /// A spot light.
    Spot(SpotLight),
    /// An emissive mesh; `shape` is its shape id in the scene geometry.
    Area {
        /// The emitter.
        light: AreaLight,
        /// Shape id of the emitting mesh.
        shape: u32,
    },
}

impl LocalLight {
    /// Incident radiance at `p` from a point of the light chosen with `u`.
    pub fn sample_li(&self, p: Vec3A, u: [f32; 3]) -> Option<LightSample> {
        match self {
            LocalLight::Point(l) => l.sample_li(p),
            LocalLight::Spot(l) => l.sample_li(p),
            LocalLight::Area { light, .. } => light.sample_li(p, u[0], [u[1], u[2]]),
        }
    }

    /// Radiant flux, W.
    pub fn power(&self) -> Vec3A {
        match self {
            LocalLight::Point(l) => l.power(),
            LocalLight::Spot(l) => l.power(),
            LocalLight::Area { light, .. } => light.power(),
        }
    }
}

/// The local lights of a scene with their power-proportional sampler.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LocalLights {
    lights: Vec<LocalLight>,
    /// Selection probability of each light.
    probability: Vec<f32>,
    /// Running sums of `probability` (the last is 1).
    cdf: Vec<f32>,
    /// Index of the area light of each shape id, if it emits.
    by_shape: Vec<Option<u32>>,
}

/// Rec.709 luminance weights (docs/conventions.md "Colour").
fn luminance(rgb: Vec3A) -> f32 {
    0.2126 * rgb.x + 0.7152 * rgb.y + 0.0722 * rgb.z
}

impl LocalLights {
    /// The lights, each chosen with probability proportional to the luminance of its power
    /// (all alike when none has any).
    pub fn new(lights: Vec<LocalLight>) -> Self {
        let weights: Vec<f32> = lights
            .iter()
            .map(|l| luminance(l.power()).max(0.0))
            .map(|w| if w.is_finite() { w } else { 0.0 })
            .collect();
        let total: f32 = weights.iter().sum();
        let probability: Vec<f32> = if total > 0.0 {
            weights.iter().map(|w| w / total).collect()
        } else {
            vec![1.0 / lights.len().max(1) as f32; lights.len()]
        };
        let mut sum = 0.0;
        let cdf = probability
            .iter()
            .map(|p| {
                sum += p;
                sum
            })
            .collect();
        let mut by_shape = Vec::new();
        for (i, l) in lights.iter().enumerate() {
            if let LocalLight::Area { shape, .. } = l {
                let s = *shape as usize;
                if by_shape.len() <= s {
                    by_shape.resize(s + 1, None);
                }
                by_shape[s] = Some(i as u32);
            }
        }
        Self {
            lights,
            probability,
            cdf,
            by_shape,
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    /// The lights.
    pub fn lights(&self) -> &[LocalLight] {
        &self.lights
    }

    /// Probability that [`Self::sample_li`] picks light `i`.
    pub fn probability(&self, i: usize) -> f32 {
        self.probability.get(i).copied().unwrap_or(0.0)
    }

    /// One light chosen with `u_light`, then a sample of it at `p`; the pdf includes the
    /// choice.
    pub fn sample_li(&self, p: Vec3A, u_light: f32, u: [f32; 3]) -> Option<LightSample> {
        if self.lights.is_empty() {
            return None;
        }
        let i = self
            .cdf
            .partition_point(|&c| c <= u_light)
            .min(self.lights.len() - 1);
        let pick = self.probability[i];
        if pick <= 0.0 {
            return None;
        }
        let mut s = self.lights[i].sample_li(p, u)?;
        s.pdf *= pick;
        s.mis_pdf *= pick;
        Some(s)
    }

    /// The area light of shape `shape`, with its index, if the shape emits.
    pub fn emitter(&self, shape: u32) -> Option<(usize, &AreaLight)> {
        let i = (*self.by_shape.get(shape as usize)?)? as usize;
        match &self.lights[i] {
            LocalLight::Area { light, .. } => Some((i, light)),
            _ => None,
        }
    }

    /// Solid-angle density with which [`Self::sample_li`] at `p` reaches the point `point`
    /// (geometric normal `ng`) of area light `i`, for MIS weights of rays that hit it.
    pub fn pdf_li_area(&self, i: usize, p: Vec3A, point: Vec3A, ng: Vec3A) -> f32 {
        match self.lights.get(i) {
            Some(LocalLight::Area { light, .. }) => {
                self.probability(i) * light.pdf_li(p, point, ng)
            }
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sampler picks each light in proportion to its power, the probabilities sum to 1,
    /// and the sample's pdf carries the choice.
    #[test]
    fn power_sampler_follows_power() {
        let bright = PointLight {
            position: Vec3A::new(0.0, 3.0, 0.0),
            intensity: Vec3A::splat(30.0),
        };
        let dim = PointLight {
            position: Vec3A::new(5.0, 3.0, 0.0),
            intensity: Vec3A::splat(10.0),
        };
        let lights = LocalLights::new(vec![LocalLight::Point(bright), LocalLight::Point(dim)]);
        assert!((lights.probability(0) - 0.75).abs() < 1e-6);
        assert!((lights.probability(0) + lights.probability(1) - 1.0).abs() < 1e-6);
        let mut picked_bright = 0;
        for k in 0..1000 {
            let s = lights
                .sample_li(Vec3A::ZERO, (k as f32 + 0.5) / 1000.0, [0.5; 3])
                .unwrap();
            if s.wi.x == 0.0 {
                picked_bright += 1;
                assert!((s.pdf - 0.75).abs() < 1e-6);
            } else {
                assert!((s.pdf - 0.25).abs() < 1e-6);
            }
        }
        assert_eq!(picked_bright, 750);
        assert!(LocalLights::default()
            .sample_li(Vec3A::ZERO, 0.5, [0.5; 3])
            .is_none());
    }
}
