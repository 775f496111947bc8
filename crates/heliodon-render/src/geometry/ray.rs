//! Rays and ray hits.

use glam::{Vec2, Vec3A};

/// A ray `origin + t dir`, `0 < t < t_max`, in metres (world frame).
///
/// `dir` need not be unit length: `t` is measured in units of `|dir|`. Its components may
/// be zero (the slab test uses IEEE infinities for them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Origin, m.
    pub origin: Vec3A,
    /// Direction (any non-zero length).
    pub dir: Vec3A,
    /// Largest parameter accepted (exclusive), in units of `|dir|`; `f32::INFINITY` for none.
    pub t_max: f32,
}

impl Ray {
    /// A ray with the given origin, direction and `t_max`.
    pub fn new(origin: Vec3A, dir: Vec3A, t_max: f32) -> Self {
        Self { origin, dir, t_max }
    }

    /// An unbounded ray (`t_max = ∞`).
    pub fn infinite(origin: Vec3A, dir: Vec3A) -> Self {
        Self {
            origin,
            dir,
            t_max: f32::INFINITY,
        }
    }

    /// The point at parameter `t`, m.
    pub fn at(&self, t: f32) -> Vec3A {
        self.origin + t * self.dir
    }

    /// Whether the ray can hit anything: finite origin and direction, non-zero direction,
    /// `t_max > 0` (NaN `t_max` is refused).
    pub fn is_valid(&self) -> bool {
        // o·0 + d·0 is 0 in every lane exactly when both are finite (∞·0 and NaN give
        // NaN): one vector test for the six components, on every ray traced.
        let finite = (self.origin * 0.0 + self.dir * 0.0)
            .cmpeq(Vec3A::ZERO)
            .all();
        finite && self.dir.cmpne(Vec3A::ZERO).any() && self.t_max > 0.0
    }
}

/// The nearest intersection of a ray with the scene before its surface is worked out: the
/// distance and what was hit, what Embree's `rtcIntersect` and Mitsuba 3's
/// `ray_intersect_preliminary` give. [`crate::SceneGeometry::surface`] completes it to a
/// [`Hit`] (point, error bound, normals, uv, ids); a caller that needs only the distance
/// (a depth or distance query) saves that work, two square roots and a lookup per hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreliminaryHit {
    /// Ray parameter of the hit, in units of `|ray.dir|`.
    pub t: f32,
    /// What was hit, in the scene's own numbering.
    pub(crate) primitive: HitPrimitive,
}

/// The primitive of a [`PreliminaryHit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum HitPrimitive {
    /// A triangle: its slot in the scene's triangle packets and the barycentrics `b1`, `b2`
    /// of its vertices 1 and 2.
    Triangle { slot: u32, b1: f32, b2: f32 },
    /// A sphere: its position in the scene's spheres.
    Sphere { index: u32 },
}

/// The nearest intersection of a ray with the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit, in units of `|ray.dir|`.
    pub t: f32,
    /// Hit point, m (interpolated from the triangle's vertices with `uv`, or on the sphere).
    pub point: Vec3A,
    /// Bound on the rounding error of `point` along any unit direction, m: for a triangle
    /// γ₇ · max component of Σ |bᵢ pᵢ| (Pharr, Jakob & Humphreys, *Physically Based
    /// Rendering* 4th ed., §6.8.4, the barycentric interpolation's error), for a sphere
    /// γ₅ · max component of |p|. It grows with the vertices' magnitude, not the point's: a
    /// point near the origin on a kilometre-wide triangle is uncertain by the far vertices'
    /// ulps.
    pub point_error: f32,
    /// Unit geometric normal: for a triangle `normalize((p1 − p0) × (p2 − p0))` (the side
    /// given by the winding, counter-clockwise seen from the front), for a sphere the
    /// outward normal. Not flipped towards the ray: the integrator face-forwards.
    pub geometric_normal: Vec3A,
    /// Unit shading normal: the vertex normals interpolated with `uv`, normalised (equal to
    /// the geometric normal for spheres). Same side as the mesh's vertex normals.
    pub shading_normal: Vec3A,
    /// For a triangle the barycentrics `(b1, b2)` of vertices 1 and 2 (`b0 = 1 − b1 − b2`);
    /// for a sphere `(φ / 2π, θ / π)` with θ from +y and φ = atan2(x, −z) in [0, 2π)
    /// (clockwise from North, as azimuths in `docs/conventions.md`).
    pub uv: Vec2,
    /// Triangle index within its mesh (0 for spheres).
    pub primitive: u32,
    /// Id of the shape (the shape's position in the list given to
    /// [`crate::SceneGeometry::new`]).
    pub shape: u32,
}

impl Hit {
    /// The three barycentrics `(b0, b1, b2)` of a triangle hit.
    pub fn barycentrics(&self) -> [f32; 3] {
        [1.0 - self.uv.x - self.uv.y, self.uv.x, self.uv.y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validity_is_finite_nonzero_and_positive_reach() {
        // Every component of origin and direction taken in turn to ∞, −∞ and NaN, and
        // the reach to 0, −1, NaN: each is invalid; the same ray without them is valid,
        // also with a direction of one non-zero component and tiny or huge values.
        let ok = Ray::new(
            Vec3A::new(1.0, -2.0, 3.0),
            Vec3A::new(0.0, 0.0, -1e-30),
            5.0,
        );
        assert!(ok.is_valid());
        assert!(Ray::infinite(Vec3A::splat(f32::MAX), Vec3A::splat(f32::MIN)).is_valid());
        for bad in [f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            for axis in 0..3 {
                let mut r = ok;
                r.origin[axis] = bad;
                assert!(!r.is_valid(), "{r:?}");
                let mut r = ok;
                r.dir[axis] = bad;
                assert!(!r.is_valid(), "{r:?}");
            }
        }
        assert!(!Ray::infinite(ok.origin, Vec3A::ZERO).is_valid());
        assert!(!Ray::infinite(ok.origin, Vec3A::new(-0.0, 0.0, -0.0)).is_valid());
        for reach in [0.0, -1.0, f32::NAN] {
            assert!(!Ray::new(ok.origin, ok.dir, reach).is_valid());
        }
        assert!(Ray::new(ok.origin, ok.dir, f32::INFINITY).is_valid());
    }
}
