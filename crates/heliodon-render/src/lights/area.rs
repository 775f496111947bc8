//! An emissive mesh (an area light): a lit window, a lamp's glass. Each triangle emits the
//! same radiance `L` (W·m⁻²·sr⁻¹) from its front face (counter-clockwise), or from both
//! faces, like a Lambertian emitter (pbrt-v4's `DiffuseAreaLight`).
//!
//! Sampling picks a triangle in proportion to its area and a uniform point on it
//! (Turk 1990, "Generating random points in triangles", Graphics Gems, by the square-root
//! map), so the density over the mesh's area is `1 / A`; as a solid angle at the shading
//! point, `p_ω = d² / (|cos θ_l| A)` (pbrt-v4 §12.2.1 and §4.2.3). Power Φ = π L A one-sided,
//! 2π L A two-sided.

use glam::Vec3A;

use super::LightSample;

/// An emissive triangle mesh in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct AreaLight {
    /// Triangles' vertices, m.
    triangles: Vec<[Vec3A; 3]>,
    /// Running sums of the triangles' areas, m² (the last is the total area).
    cumulative_area: Vec<f32>,
    /// Emitted radiance, W·m⁻²·sr⁻¹.
    radiance: Vec3A,
    two_sided: bool,
}

impl AreaLight {
    /// An emitter of radiance `radiance` over `triangles` (degenerate ones emit nothing);
    /// `None` if the mesh has no area.
    pub fn new(triangles: Vec<[Vec3A; 3]>, radiance: Vec3A, two_sided: bool) -> Option<Self> {
        let mut total = 0.0f32;
        let cumulative_area = triangles
            .iter()
            .map(|[a, b, c]| {
                total += 0.5 * (*b - *a).cross(*c - *a).length();
                total
            })
            .collect();
        (total > 0.0 && total.is_finite()).then_some(Self {
            triangles,
            cumulative_area,
            radiance,
            two_sided,
        })
    }

    /// Centre and half-diagonal of the mesh's bounding box, m.
    pub fn bounding_sphere(&self) -> (Vec3A, f32) {
        let (mut lo, mut hi) = (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY));
        for t in &self.triangles {
            for v in t {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        (0.5 * (lo + hi), 0.5 * (hi - lo).length())
    }

    /// Total area, m².
    pub fn area(&self) -> f32 {
        self.cumulative_area.last().copied().unwrap_or(0.0)
    }

    /// Radiance leaving the surface with geometric normal `ng` (the triangle's
    /// counter-clockwise normal) towards unit direction `w`.
    pub fn emitted(&self, ng: Vec3A, w: Vec3A) -> Vec3A {
        if self.two_sided || ng.dot(w) > 0.0 {
            self.radiance
        } else {
            Vec3A::ZERO
        }
    }

    /// Solid-angle density at `p` of [`Self::sample_li`] for the direction that reaches
    /// the light at `point` with geometric normal `ng`.
    pub fn pdf_li(&self, p: Vec3A, point: Vec3A, ng: Vec3A) -> f32 {
        let to = point - p;
        let d2 = to.length_squared();
        let cos_l = ng.normalize_or_zero().dot(to / d2.sqrt()).abs();
        if cos_l <= 0.0 || !d2.is_finite() {
            return 0.0;
        }
        d2 / (cos_l * self.area())
    }

    /// A point on the light seen from `p` with numbers `u_triangle` (picks the triangle)
    /// and `u` (the point on it), all in [0, 1).
    pub fn sample_li(&self, p: Vec3A, u_triangle: f32, u: [f32; 2]) -> Option<LightSample> {
        let area = self.area();
        let target = u_triangle * area;
        let k = self
            .cumulative_area
            .partition_point(|&c| c <= target)
            .min(self.triangles.len() - 1);
        let [a, b, c] = self.triangles[k];
        let su = u[0].sqrt();
        let point = a * (1.0 - su) + b * (su * (1.0 - u[1])) + c * (su * u[1]);
        let ng = (b - a).cross(c - a).normalize_or_zero();
        let to = point - p;
        let d2 = to.length_squared();
        if !(d2 > 0.0 && d2.is_finite()) {
            return None;
        }
        let distance = d2.sqrt();
        let wi = to / distance;
        let radiance = self.emitted(ng, -wi);
        let pdf = self.pdf_li(p, point, ng);
        (pdf > 0.0 && pdf.is_finite() && radiance != Vec3A::ZERO).then_some(LightSample {
            wi,
            radiance,
            pdf,
            mis_pdf: pdf,
            distance,
        })
    }

    /// Radiant flux, W.
    pub fn power(&self) -> Vec3A {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        sides * std::f32::consts::PI * self.radiance * self.area()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Ray;
    use crate::lights::tests::flux_through_sphere;
    use crate::rng::Rng;
    use crate::sampling::{uniform_cone, Frame};
    use crate::{SceneGeometry, Shape, TriangleMesh};

    /// A 0.8 m × 0.5 m window facing +z at height 1.5 m, two triangles, and its geometry.
    fn window() -> (AreaLight, SceneGeometry) {
        let p = [
            Vec3A::new(-0.4, 1.25, 0.0),
            Vec3A::new(0.4, 1.25, 0.0),
            Vec3A::new(0.4, 1.75, 0.0),
            Vec3A::new(-0.4, 1.75, 0.0),
        ];
        let tris = vec![[p[0], p[1], p[2]], [p[0], p[2], p[3]]];
        let mesh = TriangleMesh::new(p.to_vec(), None, None, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
        let light = AreaLight::new(tris, Vec3A::new(3.0, 2.0, 1.0), false).unwrap();
        (light, SceneGeometry::new(vec![Shape::Mesh(mesh)]).unwrap())
    }

    /// pbrt's density test: at a point in front of the window, the solid-angle density of
    /// the light's samples integrates to 1 over the directions that reach the window (Monte
    /// Carlo over a cone around the window, rays traced to find where they land).
    #[test]
    fn area_light_density_integrates_to_one() {
        let (light, geometry) = window();
        let p = Vec3A::new(0.3, 1.0, 1.2);
        let axis = (Vec3A::new(0.0, 1.5, 0.0) - p).normalize();
        let frame = Frame::new(axis);
        let cos_max = 0.6f32; // the window lies well inside this cone
        let cone = std::f32::consts::TAU * (1.0 - cos_max);
        let mut rng = Rng::for_sample(9, 9, 9);
        let n = 200_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let w = frame.to_world(uniform_cone(rng.next_2d(), cos_max));
            if let Some(h) = geometry.intersect(&Ray::infinite(p, w)) {
                sum += f64::from(light.pdf_li(p, h.point, h.geometric_normal) * cone);
            }
        }
        let integral = sum / f64::from(n);
        assert!((integral - 1.0).abs() < 0.01, "{integral}");
        // Samples report the density pdf_li gives where they land.
        for _ in 0..100 {
            let s = light.sample_li(p, rng.next_f32(), rng.next_2d()).unwrap();
            let h = geometry.intersect(&Ray::infinite(p, s.wi)).unwrap();
            assert!((h.t / s.distance - 1.0).abs() < 1e-4);
            let pdf = light.pdf_li(p, h.point, h.geometric_normal);
            assert!((pdf / s.pdf - 1.0).abs() < 1e-3, "{pdf} vs {}", s.pdf);
        }
    }

    /// pbrt's power test: the flux through a sphere around the window is π L A, and only
    /// its front emits.
    #[test]
    fn area_light_power_matches_its_flux() {
        let (light, _) = window();
        let flux = flux_through_sphere(Vec3A::new(0.0, 1.5, 0.1), 2.0, 200_000, |p, u| {
            light.sample_li(p, u[0], [u[1], u[2]])
        });
        let want = light.power();
        assert!((want.x - std::f32::consts::PI * 3.0 * 0.4).abs() < 1e-4);
        assert!(
            (flux / want - Vec3A::ONE).abs().max_element() < 0.02,
            "{flux} vs {want}"
        );
        assert!(light
            .sample_li(Vec3A::new(0.0, 1.5, -1.0), 0.5, [0.5, 0.5])
            .is_none());
    }
}
