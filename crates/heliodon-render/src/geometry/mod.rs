//! Geometric primitives: rays, hits, bounding boxes, triangle meshes, spheres and planes.
//!
//! All lengths are in metres in the world frame of `docs/conventions.md` (+y up, −z North,
//! +x East, right-handed). Single precision (`f32`, [`glam::Vec3A`]) throughout, as in
//! Embree and Mitsuba's `llvm_ad_rgb` variant.

mod aabb;
mod mesh;
mod plane;
mod ray;
#[cfg(target_arch = "x86_64")]
pub(crate) mod ray_packet;
mod sphere;
pub mod terminator;
mod transform;
pub(crate) mod triangle;

pub use aabb::Aabb;
pub use mesh::TriangleMesh;
pub use plane::Plane;
pub(crate) use ray::HitPrimitive;
pub use ray::{Hit, PreliminaryHit, Ray};
pub use sphere::Sphere;
pub use transform::Transform;

/// Errors raised when building or transforming geometry from user data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle}: vertex index {index} out of range ({vertex_count} vertices)")]
    IndexOutOfRange {
        /// Triangle number (0-based).
        triangle: usize,
        /// The offending vertex index.
        index: u32,
        /// Number of vertices in the mesh.
        vertex_count: usize,
    },
    /// A per-vertex attribute array does not have one entry per vertex.
    #[error("{attribute}: {len} entries for {vertex_count} vertices")]
    AttributeLength {
        /// `"normals"` or `"texcoords"`.
        attribute: &'static str,
        /// Entries given.
        len: usize,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// A vertex position, normal or parameter is NaN or infinite.
    #[error("{what} {index} is not finite")]
    NotFinite {
        /// What is not finite (`"position"`, `"normal"`, `"texcoord"`, `"sphere"`, …).
        what: &'static str,
        /// Its index (0 for a single value).
        index: usize,
    },
    /// The mesh has more vertices than a `u32` index can address.
    #[error("{count} vertices exceed the u32 index range")]
    TooManyVertices {
        /// Number of vertices.
        count: usize,
    },
    /// A sphere radius or plane size is not strictly positive.
    #[error("{what} must be positive and finite, got {value}")]
    NotPositive {
        /// The parameter name (`"radius"`, `"plane width"`, …).
        what: &'static str,
        /// The value given.
        value: f32,
    },
    /// A transform is singular (a zero scale) or not finite.
    #[error("transform is singular or not finite (determinant {determinant})")]
    SingularTransform {
        /// Determinant of its linear part.
        determinant: f32,
    },
}
