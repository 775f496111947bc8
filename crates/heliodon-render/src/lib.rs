//! The heliodon renderer: geometry, acceleration structure and mesh input.
//!
//! # Conventions
//!
//! As everywhere in heliodon (`docs/conventions.md`): lengths in **metres**, a
//! right-handed world frame with **+y up**, **−z North**, **+x East**. Geometry is single
//! precision (`f32`, [`glam::Vec3A`]). Triangles are counter-clockwise seen from their
//! front; normals are not face-forwarded (the integrator decides which side a ray is on).
//!
//! # Pieces
//!
//! - [`geometry`]: [`Ray`], [`Hit`], [`TriangleMesh`], [`Sphere`], [`Plane`],
//!   [`Transform`], the watertight ray–triangle test (Woop et al. 2013) and robust ray
//!   origins (Hanika 2021 shadow-terminator displacement, Wächter & Binder 2019 offset).
//! - [`bvh`]: a binned-SAH bounding volume hierarchy collapsed to 8-wide nodes.
//! - [`mesh_io`]: bounded OBJ and PLY readers.
//! - [`integrator`]: the per-ray core (path tracing, lights, MIS), free of threads and
//!   CPU-only types; [`film`]: pixel accumulation and layers; [`filter`]: pixel
//!   reconstruction filters; [`cpu`]: the multi-core driver ([`integrator::render`]).
//! - [`SceneGeometry`]: all shapes of a scene behind one `intersect` / `occluded` pair.
//!   Triangles of every mesh are flattened into one BVH (with shape ids); spheres, which
//!   are few, go into a second BVH so the triangle loop stays branch-free. Triangles are
//!   stored in leaf order as packets of eight (a whole leaf) and tested eight at a time
//!   (256-bit operations with AVX2, two halves of four otherwise). Coherent rays can
//!   also be traced eight at a time ([`SceneGeometry::intersect_packet`]).

#![deny(missing_docs)]

pub mod bsdf;
pub mod bvh;
pub mod camera;
pub mod cpu;
pub mod denoise;
pub mod film;
pub mod filter;
pub mod geometry;
pub mod integrator;
pub mod lights;
pub mod mesh_io;
#[cfg(target_arch = "x86_64")]
mod packet;
pub mod rng;
pub mod sampling;
pub mod scene;
mod visibility_cache;

use glam::{Vec2, Vec3, Vec3A};

pub use bvh::{Bvh, Isa};
use geometry::triangle::{PacketHit, PacketTest, TrianglePacket, WatertightRay, LANES};
use geometry::HitPrimitive;
pub use geometry::{
    Aabb, GeometryError, Hit, Plane, PreliminaryHit, Ray, Sphere, Transform, TriangleMesh,
};

/// Rays traced together by [`SceneGeometry::intersect_packet`] and
/// [`SceneGeometry::occluded_packet`]: eight, one per lane of a 256-bit AVX register.
pub const PACKET_SIZE: usize = 8;

/// One shape of a scene. Its id is its position in the list given to
/// [`SceneGeometry::new`]. A [`Plane`] enters as `Shape::Mesh(plane.to_mesh()?)`.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A triangle mesh in world space.
    Mesh(TriangleMesh),
    /// An analytic sphere in world space.
    Sphere(Sphere),
}

/// Errors building a [`SceneGeometry`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// More shapes or triangles than a `u32` id can address (for triangles: more than
    /// about `u32::MAX / 10`, as each may be in up to 1¼ leaf entries on average, each taking
    /// up to eight padded packet slots).
    #[error("{what}: {count} exceeds the u32 id range")]
    TooMany {
        /// `"shapes"` or `"triangles"`.
        what: &'static str,
        /// How many were given.
        count: usize,
    },
}

/// Which shape and triangle a flattened triangle came from, with its vertex normals, so a
/// hit reads one record instead of the mesh's index and normal arrays.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TriangleId {
    shape: u32,
    primitive: u32,
    /// Unit vertex normals of `p0, p1, p2`.
    normals: [Vec3; 3],
}

/// The geometry of a whole scene, ready for ray queries from any number of threads
/// (`Sync`, immutable after [`SceneGeometry::new`]).
#[derive(Debug, Clone)]
pub struct SceneGeometry {
    shapes: Vec<Shape>,
    triangle_bvh: Bvh,
    /// The triangles in BVH leaf order (padded to whole packets), [`LANES`] per packet.
    packets: Vec<TrianglePacket>,
    /// Number of (non-degenerate) triangles.
    triangle_count: usize,
    /// Shape and primitive of each triangle slot of `packets` (padding slots included).
    triangle_ids: Vec<TriangleId>,
    sphere_bvh: Bvh,
    /// Spheres with their shape ids, in BVH leaf order.
    spheres: Vec<(Sphere, u32)>,
    /// Whether the triangle BVH and its triangles are larger than [`INTERLEAVE_BYTES`], so
    /// that incoherent packets trace interleaved ([`SceneGeometry::intersect_packet`]).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    interleave: bool,
}

/// Size of the triangle BVH and triangles beyond which incoherent packets are traced
/// interleaved: above the 0.5–2 MiB L2 cache of one core of current x86-64 CPUs, where
/// rays wait for memory. Below it interleaving has no waits to hide and cost 13 % (the
/// 3.7k-triangle bunny of benches/rays.rs, 0.24 MiB, against one ray after another).
const INTERLEAVE_BYTES: usize = 1 << 20;

impl SceneGeometry {
    /// Builds the acceleration structures over all shapes (in parallel for large meshes).
    /// Degenerate triangles (zero area) are left out: no ray ever hits them.
    pub fn new(shapes: Vec<Shape>) -> Result<Self, SceneError> {
        if u32::try_from(shapes.len()).is_err() {
            return Err(SceneError::TooMany {
                what: "shapes",
                count: shapes.len(),
            });
        }
        let mut tris = Vec::new();
        let mut ids = Vec::new();
        let mut spheres = Vec::new();
        for (shape_id, shape) in shapes.iter().enumerate() {
            match shape {
                Shape::Mesh(mesh) => {
                    if u32::try_from(mesh.triangle_count()).is_err() {
                        return Err(SceneError::TooMany {
                            what: "triangles",
                            count: mesh.triangle_count(),
                        });
                    }
                    for (prim, tri) in mesh.indices().iter().enumerate() {
                        let v = tri.map(|i| mesh.positions()[i as usize]);
                        if (v[1] - v[0]).cross(v[2] - v[0]) == Vec3A::ZERO {
                            continue;
                        }
                        tris.push(v);
                        ids.push(TriangleId {
                            shape: shape_id as u32,
                            primitive: prim as u32,
                            normals: tri.map(|i| mesh.normals()[i as usize].into()),
                        });
                    }
                }
                Shape::Sphere(s) => spheres.push((*s, shape_id as u32)),
            }
        }
        // Leaves padded to whole packets take up to LANES slots per leaf entry (spatial splits
        // put some triangles in more than one leaf); slots are u32.
        if bvh::max_references(tris.len()).saturating_mul(LANES) > u32::MAX as usize {
            return Err(SceneError::TooMany {
                what: "triangles",
                count: tris.len(),
            });
        }
        let triangle_bvh = Bvh::build_triangles(&tris, LANES);
        let order = triangle_bvh.primitive_order();
        // Each triangle's first slot, which its hits report wherever a ray meets it.
        let mut first_slot = vec![u32::MAX; tris.len()];
        for (k, &i) in order.iter().enumerate() {
            if let Some(first) = first_slot.get_mut(i as usize) {
                if *first == u32::MAX {
                    *first = k as u32;
                }
            }
        }
        let packets: Vec<TrianglePacket> = order
            .chunks(LANES)
            .map(|chunk| {
                let v: Vec<([Vec3A; 3], u32)> = chunk
                    .iter()
                    .filter(|&&i| i != Bvh::PADDING)
                    .map(|&i| (tris[i as usize], first_slot[i as usize]))
                    .collect();
                TrianglePacket::with_ids(&v)
            })
            .collect();
        let triangle_ids = order
            .iter()
            .map(|&i| {
                ids.get(i as usize).copied().unwrap_or(TriangleId {
                    shape: u32::MAX,
                    primitive: u32::MAX,
                    normals: [Vec3::ZERO; 3],
                })
            })
            .collect();
        let sphere_bounds: Vec<Aabb> = spheres.iter().map(|(s, _)| s.bounds()).collect();
        let sphere_bvh = Bvh::build(&sphere_bounds, 1);
        let spheres = sphere_bvh
            .primitive_order()
            .iter()
            .map(|&i| spheres[i as usize])
            .collect();
        let bytes = triangle_bvh.node_count() * std::mem::size_of::<bvh::Node>()
            + packets.len() * std::mem::size_of::<TrianglePacket>();
        Ok(Self {
            interleave: bytes > INTERLEAVE_BYTES,
            shapes,
            triangle_count: tris.len(),
            triangle_bvh,
            packets,
            triangle_ids,
            sphere_bvh,
            spheres,
        })
    }

    /// Runs the box tests of both hierarchies with `isa` (e.g. [`Isa::Baseline`], to
    /// compare the two compilations of the traversal); the hits do not change.
    pub fn set_isa(&mut self, isa: Isa) {
        self.triangle_bvh.set_isa(isa);
        self.sphere_bvh.set_isa(isa);
    }

    /// The instruction set the traversal runs with ([`Isa::detect`] unless set).
    pub(crate) fn isa(&self) -> Isa {
        self.triangle_bvh.isa()
    }

    /// The shapes, indexed by shape id.
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// Number of (non-degenerate) triangles in the triangle BVH.
    pub fn triangle_count(&self) -> usize {
        self.triangle_count
    }

    /// The triangle BVH (for statistics).
    pub fn triangle_bvh(&self) -> &Bvh {
        &self.triangle_bvh
    }

    /// Bounding box of the whole scene, m.
    pub fn bounds(&self) -> Aabb {
        self.triangle_bvh.bounds().union(self.sphere_bvh.bounds())
    }

    /// The nearest hit in `(0, ray.t_max)`, if any. Invalid rays (NaN, zero direction) hit
    /// nothing. [`SceneGeometry::intersect_preliminary`] and then
    /// [`SceneGeometry::surface`].
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.intersect_preliminary(ray)
            .and_then(|hit| self.surface(ray, &hit))
    }

    /// The distance to the nearest hit in `(0, ray.t_max)` and what it hit, if any, without
    /// the hit's surface ([`PreliminaryHit`]). Invalid rays hit nothing.
    pub fn intersect_preliminary(&self, ray: &Ray) -> Option<PreliminaryHit> {
        if !ray.is_valid() {
            return None;
        }
        let mut best: Option<(usize, f32, f32)> = None;
        let t_tri = self.trace_triangles::<false>(ray, |k, h| best = Some((k, h.b1, h.b2)));
        self.nearest(ray, t_tri.zip(best).map(|(t, (k, b1, b2))| (k, t, b1, b2)))
    }

    /// The preliminary hit of `ray` given its nearest triangle hit `(slot, t, b1, b2)`: a
    /// sphere's when one is nearer.
    #[inline(always)]
    fn nearest(
        &self,
        ray: &Ray,
        triangle: Option<(usize, f32, f32, f32)>,
    ) -> Option<PreliminaryHit> {
        let triangle_hit = |(k, t, b1, b2): (usize, f32, f32, f32)| PreliminaryHit {
            t,
            primitive: HitPrimitive::Triangle {
                slot: self
                    .packets
                    .get(k / LANES)
                    .map_or(k as u32, |p| p.id(k % LANES)),
                b1,
                b2,
            },
        };
        if !self.has_spheres() {
            return triangle.map(triangle_hit);
        }
        let mut sphere_ray = *ray;
        if let Some((_, t, _, _)) = triangle {
            sphere_ray.t_max = t;
        }
        let mut best_sphere = None;
        self.sphere_bvh
            .traverse::<false, _>(&sphere_ray, |start, count, mut t_max| {
                let mut found = None;
                for k in start..start + count {
                    if let Some(t) = self.spheres[k].0.intersect_t(&Ray { t_max, ..*ray }) {
                        best_sphere = Some((k, t));
                        found = Some(t);
                        t_max = t;
                    }
                }
                found
            });
        if let Some((k, t)) = best_sphere {
            return Some(PreliminaryHit {
                t,
                primitive: HitPrimitive::Sphere { index: k as u32 },
            });
        }
        triangle.map(triangle_hit)
    }

    /// The surface at a hit of `ray` found in this scene: point, error bound, normals, uv
    /// and ids. A hit found in another scene names that scene's primitive: it gives a
    /// wrong surface, or `None` where this scene has no such primitive (never a panic).
    ///
    /// Inlined into its callers, so that packet queries compile it for AVX2 with the rest.
    #[inline(always)]
    pub fn surface(&self, ray: &Ray, hit: &PreliminaryHit) -> Option<Hit> {
        let t = hit.t;
        match hit.primitive {
            HitPrimitive::Sphere { index } => {
                let &(s, shape) = self.spheres.get(index as usize)?;
                let point = ray.at(t);
                let n = s.normal_at(point);
                Some(Hit {
                    t,
                    point,
                    point_error: gamma(5) * point.abs().max_element(),
                    geometric_normal: n,
                    shading_normal: n,
                    uv: s.uv_at(point),
                    primitive: 0,
                    shape,
                })
            }
            HitPrimitive::Triangle { slot, b1, b2 } => self.triangle_hit(slot as usize, t, b1, b2),
        }
    }

    /// [`SceneGeometry::intersect`] of eight rays at once: the same hits, bit for bit.
    ///
    /// Where the CPU has AVX2 ([`Isa`]), rays whose directions share their signs and
    /// dominant axis (a camera's neighbouring pixels, rays towards one light) are traced as
    /// one packet: each BVH node is fetched and tested once for all eight, which is faster
    /// when they visit much the same nodes. Other rays are traced each on its own in the
    /// same AVX2 function: on a scene of more than 1 MiB of nodes and triangles interleaved
    /// (each takes a step in turn, and their waits for memory overlap), otherwise one after
    /// another. Without AVX2, one by one.
    pub fn intersect_packet(&self, rays: &[Ray; PACKET_SIZE]) -> [Option<Hit>; PACKET_SIZE] {
        self.packet_query(rays, |r| self.intersect(r))
    }

    /// [`SceneGeometry::intersect_preliminary`] of eight rays at once, traced as
    /// [`SceneGeometry::intersect_packet`] traces them: the same hits, bit for bit.
    pub fn intersect_packet_preliminary(
        &self,
        rays: &[Ray; PACKET_SIZE],
    ) -> [Option<PreliminaryHit>; PACKET_SIZE] {
        self.packet_query(rays, |r| self.intersect_preliminary(r))
    }

    /// The nearest hits of eight rays as `H` (a [`PreliminaryHit`] or a [`Hit`]): as one
    /// packet or each on its own with AVX2, or else one by one with `single`.
    #[inline(always)]
    fn packet_query<H: PacketOutput>(
        &self,
        rays: &[Ray; PACKET_SIZE],
        single: impl Fn(&Ray) -> Option<H>,
    ) -> [Option<H>; PACKET_SIZE] {
        #[cfg(target_arch = "x86_64")]
        if let Isa::Avx2(v3) = self.triangle_bvh.isa() {
            let mut hits = [None; PACKET_SIZE];
            if v3.vectorize(packet::Nearest {
                scene: self,
                rays,
                hits: &mut hits,
                v3,
            }) {
                return hits;
            }
            bvh::with_interleaved_stacks(|stacks| {
                v3.vectorize(packet::NearestIncoherent {
                    scene: self,
                    rays,
                    hits: &mut hits,
                    stacks,
                    v3,
                })
            });
            return hits;
        }
        rays.each_ref().map(single)
    }

    /// [`SceneGeometry::occluded`] of eight rays at once, traced as one packet when they
    /// are coherent ([`SceneGeometry::intersect_packet`]).
    pub fn occluded_packet(&self, rays: &[Ray; PACKET_SIZE]) -> [bool; PACKET_SIZE] {
        #[cfg(target_arch = "x86_64")]
        if let Isa::Avx2(v3) = self.triangle_bvh.isa() {
            if let Some(blocked) = v3.vectorize(packet::Occluded {
                scene: self,
                rays,
                v3,
            }) {
                return blocked;
            }
            return bvh::with_interleaved_stacks(|stacks| {
                v3.vectorize(packet::OccludedIncoherent {
                    scene: self,
                    rays,
                    stacks,
                    v3,
                })
            });
        }
        rays.each_ref().map(|r| self.occluded(r))
    }

    /// Traces the triangle BVH: `on_hit(slot, hit)` is called for each hit accepted (each
    /// nearer than the last; only the first with `ANY_HIT`). Returns the last hit distance.
    #[inline(always)]
    fn trace_triangles<const ANY_HIT: bool>(
        &self,
        ray: &Ray,
        mut on_hit: impl FnMut(usize, PacketHit),
    ) -> Option<f32> {
        match self.isa() {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2(v3) => v3.vectorize(packet::TraceTriangles::<ANY_HIT, _> {
                scene: self,
                ray,
                on_hit,
                v3,
            }),
            Isa::Baseline => {
                // The shear of the watertight test is set up at the first leaf reached: most
                // camera rays of a framed object reach none.
                let mut wt: Option<WatertightRay> = None;
                self.triangle_bvh.traverse_baseline::<ANY_HIT, _>(
                    ray,
                    #[inline(always)]
                    |start, count, t_max| {
                        let wt = wt.get_or_insert_with(|| WatertightRay::new(ray));
                        self.leaf_hit::<ANY_HIT>(wt, start, count, t_max, &mut on_hit)
                    },
                )
            }
        }
    }

    /// The triangle BVH's leaf test: the triangles at slots `start..start + count` against
    /// the ray, a packet of eight at a time (one for a leaf of the 8-wide BVH), with the
    /// packet test `wt`. `on_hit(slot, hit)` is called for each hit accepted (each nearer
    /// than the last; only the first with `ANY_HIT`); returns the last one's distance.
    #[inline(always)]
    fn leaf_hit<const ANY_HIT: bool>(
        &self,
        wt: &impl PacketTest,
        start: usize,
        count: usize,
        mut t_max: f32,
        on_hit: &mut impl FnMut(usize, PacketHit),
    ) -> Option<f32> {
        let mut found = None;
        let end = start + count;
        let mut first = start;
        while first < end {
            // Lanes holding triangles of this leaf (the last packet may be partial).
            let lanes = (1u32 << (end - first).min(LANES)) - 1;
            if let Some(h) = wt.intersect8(&self.packets[first / LANES], lanes, t_max) {
                on_hit(first + h.lane, h);
                found = Some(h.t);
                if ANY_HIT {
                    break;
                }
                t_max = h.t;
            }
            first += LANES;
        }
        found
    }

    /// Where the triangles of the leaf starting at slot `start` lie (its first packet, the
    /// common leaf): an address to prefetch ([`Bvh::traverse_interleaved`]), never read.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn leaf_lines(&self, start: usize) -> *const i8 {
        const _: () = assert!(std::mem::size_of::<TrianglePacket>() == 320);
        const _: () = assert!(std::mem::align_of::<TrianglePacket>() == 64);
        self.packets.as_ptr().wrapping_add(start / LANES).cast()
    }

    /// Asks the cache for the record of triangle slot `k`, which a hit there reads.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn prefetch_triangle_id(&self, v3: pulp::x86::V3, k: usize) {
        use core::arch::x86_64::_MM_HINT_T0;
        if let Some(id) = self.triangle_ids.get(k) {
            v3.sse
                ._mm_prefetch::<_MM_HINT_T0>((id as *const TriangleId).cast());
        }
    }

    /// The surface at a hit of triangle slot `k`; `None` when the scene has no such slot.
    #[inline(always)]
    fn triangle_hit(&self, k: usize, t: f32, b1: f32, b2: f32) -> Option<Hit> {
        let [p0, p1, p2] = self.packets.get(k / LANES)?.vertices(k % LANES);
        let id = self.triangle_ids.get(k)?;
        let b0 = 1.0 - b1 - b2;
        let point = b0 * p0 + b1 * p1 + b2 * p2;
        let point_error =
            gamma(7) * ((b0 * p0).abs() + (b1 * p1).abs() + (b2 * p2).abs()).max_element();
        let ng = (p1 - p0).cross(p2 - p0).normalize_or(Vec3A::Y);
        let [n0, n1, n2] = id.normals.map(Vec3A::from);
        let shading_normal = (b0 * n0 + b1 * n1 + b2 * n2).normalize_or(ng);
        Some(Hit {
            t,
            point,
            point_error,
            geometric_normal: ng,
            shading_normal,
            uv: Vec2::new(b1, b2),
            primitive: id.primitive,
            shape: id.shape,
        })
    }

    /// Whether anything blocks the ray in `(0, ray.t_max)` (any hit, stops at the first).
    /// Invalid rays are not occluded.
    pub fn occluded(&self, ray: &Ray) -> bool {
        if !ray.is_valid() {
            return false;
        }
        self.trace_triangles::<true>(ray, |_, _| {}).is_some() || self.sphere_occludes(ray)
    }

    /// Whether the scene has spheres, whose test a packet's rays skip when not.
    #[inline(always)]
    fn has_spheres(&self) -> bool {
        !self.spheres.is_empty()
    }

    /// Whether a sphere blocks the ray in `(0, ray.t_max)`.
    #[inline(always)]
    fn sphere_occludes(&self, ray: &Ray) -> bool {
        self.sphere_bvh
            .traverse::<true, _>(ray, |start, count, t_max| {
                self.spheres[start..start + count]
                    .iter()
                    .find_map(|(s, _)| s.intersect_t(&Ray { t_max, ..*ray }))
            })
            .is_some()
    }

    /// Origin for shadow (and other secondary) rays from a hit, with the shadow-terminator
    /// fix: for triangles, Hanika's shading point displacement
    /// ([`geometry::terminator::shading_point_displacement`]) with the mesh's vertex
    /// normals; for spheres (exact surfaces) the hit point itself. Returns metres. Apply
    /// [`geometry::terminator::offset_ray_origin`] along the face-forwarded geometric
    /// normal afterwards to avoid self-intersection.
    pub fn shadow_ray_origin(&self, hit: &Hit) -> Vec3A {
        match self.shapes.get(hit.shape as usize) {
            Some(Shape::Mesh(m)) => {
                let Some(&tri) = m.indices().get(hit.primitive as usize) else {
                    return hit.point;
                };
                let v = tri.map(|i| m.positions()[i as usize]);
                let n = tri.map(|i| m.normals()[i as usize]);
                geometry::terminator::shading_point_displacement(
                    hit.point,
                    v,
                    n,
                    hit.barycentrics(),
                )
            }
            _ => hit.point,
        }
    }
}

/// What a packet query writes per ray: the preliminary hit itself, or the hit with its
/// surface, worked out inside the AVX2 function with the rest of the query (a call out of
/// it, or after it, made packets of camera rays 18 % slower on the 3.7k bunny).
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
trait PacketOutput: Copy {
    fn from_preliminary(scene: &SceneGeometry, ray: &Ray, hit: PreliminaryHit) -> Option<Self>;
}

impl PacketOutput for PreliminaryHit {
    #[inline(always)]
    fn from_preliminary(_: &SceneGeometry, _: &Ray, hit: PreliminaryHit) -> Option<Self> {
        Some(hit)
    }
}

impl PacketOutput for Hit {
    #[inline(always)]
    fn from_preliminary(scene: &SceneGeometry, ray: &Ray, hit: PreliminaryHit) -> Option<Self> {
        scene.surface(ray, &hit)
    }
}

/// γₙ = nε / (1 − nε) with ε = 2⁻²⁴, the f32 unit roundoff: the bound on the relative error
/// of n chained roundings (Higham 2002, *Accuracy and Stability of Numerical Algorithms*
/// §3.1; pbrt-v4 §6.8.1).
fn gamma(n: u32) -> f32 {
    let e = f32::EPSILON * 0.5;
    n as f32 * e / (1.0 - n as f32 * e)
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::mesh_io::{load_mesh, MeshLimits};

    #[test]
    fn preliminary_hits_complete_in_their_scene_only() {
        // A hit completes to `intersect`'s in its own scene; in a scene without its
        // primitive (a sphere's or a triangle's from a larger scene) it gives None, and
        // never a panic.
        let sphere = Sphere::new(Vec3A::new(0.0, 0.0, -3.0), 1.0).expect("valid sphere");
        let big = TriangleMesh::new(
            vec![
                Vec3A::new(-5.0, -5.0, -6.0),
                Vec3A::new(5.0, -5.0, -6.0),
                Vec3A::new(0.0, 5.0, -6.0),
            ],
            None,
            None,
            vec![[0, 1, 2]],
        )
        .expect("valid mesh");
        let with_sphere =
            SceneGeometry::new(vec![Shape::Mesh(big.clone()), Shape::Sphere(sphere)]).unwrap();
        let empty = SceneGeometry::new(Vec::new()).unwrap();
        let to_sphere = Ray::infinite(Vec3A::ZERO, -Vec3A::Z);
        let to_triangle = Ray::infinite(Vec3A::new(3.0, -3.0, 0.0), -Vec3A::Z);
        for ray in [to_sphere, to_triangle] {
            let p = with_sphere.intersect_preliminary(&ray).expect("hits");
            assert_eq!(with_sphere.surface(&ray, &p), with_sphere.intersect(&ray));
            assert_eq!(empty.surface(&ray, &p), None);
        }
        assert_eq!(
            with_sphere.intersect_preliminary(&to_sphere).unwrap().t,
            2.0
        );
    }

    /// SplitMix64 (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number
    /// generators", OOPSLA), for reproducible test rays.
    struct Rng(u64);

    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }
        fn f32(&mut self) -> f32 {
            (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
        }
        fn in_box(&mut self, b: &Aabb) -> Vec3A {
            b.min + Vec3A::new(self.f32(), self.f32(), self.f32()) * b.extent()
        }
        fn unit(&mut self) -> Vec3A {
            loop {
                let v = Vec3A::new(self.f32(), self.f32(), self.f32()) * 2.0 - 1.0;
                if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                    return v.normalize();
                }
            }
        }
    }

    /// Independent reference: Möller & Trumbore 1997 ("Fast, minimum storage ray-triangle
    /// intersection", JGT 2(1)) in f64, returning `(t, smallest barycentric)`.
    fn moller_trumbore(ray: &Ray, v: [Vec3A; 3]) -> Option<(f64, f64)> {
        let d = |a: Vec3A| a.as_dvec3();
        let (o, dir) = (d(ray.origin), d(ray.dir));
        let (e1, e2) = (d(v[1]) - d(v[0]), d(v[2]) - d(v[0]));
        let p = dir.cross(e2);
        let det = e1.dot(p);
        if det == 0.0 {
            return None;
        }
        let s = o - d(v[0]);
        let u = s.dot(p) / det;
        let q = s.cross(e1);
        let w = dir.dot(q) / det;
        let t = e2.dot(q) / det;
        let margin = u.min(w).min(1.0 - u - w);
        (margin >= 0.0 && t > 0.0 && t < f64::from(ray.t_max)).then_some((t, margin))
    }

    /// Nearest reference hit over all triangles: `(t, primitive, margin)`; also whether some
    /// hit was so near an edge that f32 may decide otherwise.
    fn brute_force(mesh: &TriangleMesh, ray: &Ray) -> (Option<(f64, u32)>, bool) {
        let mut best: Option<(f64, u32)> = None;
        let mut grazing = false;
        for i in 0..mesh.triangle_count() {
            if let Some((t, margin)) = moller_trumbore(ray, mesh.triangle(i).unwrap()) {
                grazing |= margin < 1e-5;
                if best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, i as u32));
                }
            }
        }
        (best, grazing)
    }

    fn bunny(name: &str) -> Option<TriangleMesh> {
        let p = crate::mesh_io::tests::shared_mesh(name)?;
        Some(load_mesh(&p, &MeshLimits::default()).unwrap())
    }

    fn check_against_brute_force(mesh: TriangleMesh, n_rays: usize, seed: u64) {
        let scene = SceneGeometry::new(vec![Shape::Mesh(mesh.clone())]).unwrap();
        let b = mesh.bounds();
        let (c, r) = (b.centre(), 0.5 * b.extent().length());
        let mut rng = Rng(seed);
        let mut hits = 0;
        for i in 0..n_rays {
            // Half from the bounding sphere inwards, half from inside the box outwards.
            let origin = if i % 2 == 0 {
                c + r * rng.unit()
            } else {
                rng.in_box(&b)
            };
            let ray = Ray::infinite(origin, rng.in_box(&b) - origin);
            let (reference, grazing) = brute_force(&mesh, &ray);
            let hit = scene.intersect(&ray);
            assert_eq!(scene.occluded(&ray), hit.is_some());
            match (hit, reference) {
                (Some(h), Some((t, prim))) => {
                    hits += 1;
                    let rel = (f64::from(h.t) - t).abs() / t;
                    assert!(rel < 1e-4, "ray {i}: t {} vs {t}", h.t);
                    // The same triangle, unless two are hit at the same distance (a shared edge).
                    if h.primitive != prim {
                        assert!(
                            grazing || rel < 1e-6,
                            "ray {i}: triangle {} vs {prim}",
                            h.primitive
                        );
                    }
                    let expect = ray.at(h.t);
                    assert!((h.point - expect).length() < 1e-4 * r);
                    assert!((h.geometric_normal.length() - 1.0).abs() < 1e-5);
                    assert!((h.shading_normal.length() - 1.0).abs() < 1e-5);
                }
                (None, None) => {}
                (h, r) => assert!(grazing, "ray {i}: BVH {h:?}, brute force {r:?}"),
            }
        }
        // The rays aim into the bunny's box: a good share must hit, or the test is empty.
        assert!(hits > n_rays / 4, "{hits}");
    }

    #[test]
    fn matches_brute_force_bunny_3k() {
        let Some(m) = bunny("bunny.obj") else { return };
        check_against_brute_force(m, 400, 1);
    }

    #[test]
    fn matches_brute_force_bunny_100k() {
        let Some(m) = bunny("bunny_100k.ply") else {
            return;
        };
        check_against_brute_force(m, 60, 2);
    }

    #[test]
    fn closed_bunny_does_not_leak() {
        // bunny.obj is closed: each of its 5511 edges is shared by exactly two triangles
        // (counted when the file was added). Rays from an inside point towards every vertex,
        // every edge midpoint and random directions must all hit.
        let Some(mesh) = bunny("bunny.obj") else {
            return;
        };
        let scene = SceneGeometry::new(vec![Shape::Mesh(mesh.clone())]).unwrap();
        let b = mesh.bounds();
        let mut rng = Rng(7);
        // Inside points: odd number of crossings along three axes (reference crossings).
        let crossings = |o: Vec3A, d: Vec3A| {
            let ray = Ray::infinite(o, d);
            (0..mesh.triangle_count())
                .filter(|&i| moller_trumbore(&ray, mesh.triangle(i).unwrap()).is_some())
                .count()
        };
        let mut inside = Vec::new();
        while inside.len() < 3 {
            let p = rng.in_box(&b);
            if [Vec3A::X, Vec3A::Y, -Vec3A::Z]
                .iter()
                .all(|&d| crossings(p, d) % 2 == 1)
            {
                inside.push(p);
            }
        }
        let mut targets: Vec<Vec3A> = mesh.positions().to_vec();
        for t in mesh.indices() {
            for k in 0..3 {
                targets.push(
                    0.5 * (mesh.positions()[t[k] as usize]
                        + mesh.positions()[t[(k + 1) % 3] as usize]),
                );
            }
        }
        for &o in &inside {
            for &t in &targets {
                let ray = Ray::infinite(o, t - o);
                assert!(scene.intersect(&ray).is_some(), "leak from {o} towards {t}");
                assert!(scene.occluded(&ray));
            }
            for _ in 0..2000 {
                assert!(scene.intersect(&Ray::infinite(o, rng.unit())).is_some());
            }
        }
    }

    #[test]
    fn shared_edge_is_watertight() {
        // A square of two triangles sharing the diagonal (0,0,0)–(1,0,1). Rays aimed exactly at
        // points of the diagonal from random origins: one of the two must be hit every time.
        let p = vec![
            Vec3A::ZERO,
            Vec3A::new(0.0, 0.0, 1.0),
            Vec3A::new(1.0, 0.0, 1.0),
            Vec3A::new(1.0, 0.0, 0.0),
        ];
        let mesh = TriangleMesh::new(p, None, None, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
        let scene = SceneGeometry::new(vec![Shape::Mesh(mesh)]).unwrap();
        let mut rng = Rng(3);
        for _ in 0..20000 {
            let s = rng.f32();
            let o = Vec3A::new(
                rng.f32() * 6.0 - 3.0,
                rng.f32() * 4.0 - 2.0,
                rng.f32() * 6.0 - 3.0,
            );
            if o.y.abs() < 1e-3 {
                continue;
            }
            let ray = Ray::infinite(o, Vec3A::new(s, 0.0, s) - o);
            assert!(scene.occluded(&ray), "leak at s = {s} from {o}");
        }
    }

    #[test]
    fn sphere_and_plane_analytic() {
        let plane = Plane {
            size: [10.0, 10.0],
            transform: Transform::translate(Vec3::new(0.0, -1.0, 0.0)),
        };
        let sphere = Sphere::new(Vec3A::new(0.0, 1.0, -5.0), 1.0).unwrap();
        let scene = SceneGeometry::new(vec![
            Shape::Mesh(plane.to_mesh().unwrap()),
            Shape::Sphere(sphere),
        ])
        .unwrap();
        // Straight down from y = 3 onto the plane at y = −1: t = 4, normal +y, shape 0.
        let h = scene
            .intersect(&Ray::infinite(Vec3A::new(1.0, 3.0, 2.0), -Vec3A::Y))
            .unwrap();
        assert!((h.t - 4.0).abs() < 1e-6 && h.shape == 0);
        assert!((h.geometric_normal - Vec3A::Y).length() < 1e-6);
        assert_eq!(scene.shadow_ray_origin(&h), h.point);
        // Down onto the sphere top at y = 2 from y = 3: t = 1, shape 1, outward normal +y.
        let h = scene
            .intersect(&Ray::infinite(Vec3A::new(0.0, 3.0, -5.0), -Vec3A::Y))
            .unwrap();
        assert!((h.t - 1.0).abs() < 1e-6 && h.shape == 1, "{h:?}");
        assert!((h.shading_normal - Vec3A::Y).length() < 1e-6);
        // North (−z) from the origin at height 1: the sphere is entered at z = −4.
        let h = scene
            .intersect(&Ray::infinite(Vec3A::new(0.0, 1.0, 0.0), -Vec3A::Z))
            .unwrap();
        assert!((h.t - 4.0).abs() < 1e-5 && h.shape == 1);
        // The plane is finite: a ray past its edge (|x| > 5) misses.
        assert!(scene
            .intersect(&Ray::infinite(Vec3A::new(5.5, 3.0, 0.0), -Vec3A::Y))
            .is_none());
        // Occlusion respects t_max: the plane is 4 m below.
        assert!(!scene.occluded(&Ray::new(Vec3A::new(1.0, 3.0, 2.0), -Vec3A::Y, 3.9)));
        assert!(scene.occluded(&Ray::new(Vec3A::new(1.0, 3.0, 2.0), -Vec3A::Y, 4.1)));
        // A sphere behind the plane's hit is not reported.
        assert!(
            scene
                .intersect(&Ray::infinite(Vec3A::new(0.0, 3.0, -5.0), -Vec3A::Y))
                .unwrap()
                .t
                < 1.5
        );
    }

    #[test]
    fn transformed_mesh_hit_where_expected() {
        // The unit right triangle in the xy plane, scaled ×2 in x, rotated 90° about y (so its
        // plane becomes the yz plane, the +z normal becomes +x) and moved 3 m East.
        let m = TriangleMesh::new(
            vec![Vec3A::ZERO, Vec3A::X, Vec3A::Y],
            None,
            None,
            vec![[0, 1, 2]],
        )
        .unwrap();
        let t = Transform {
            scale: Vec3::new(2.0, 1.0, 1.0),
            rotation_deg: Vec3::new(0.0, 90.0, 0.0),
            translation: Vec3::new(3.0, 0.0, 0.0),
        };
        let scene = SceneGeometry::new(vec![Shape::Mesh(m.transformed(&t).unwrap())]).unwrap();
        // Vertex (1,0,0) → (2,0,0) → Ry(90°) → (0,0,−2) → (3,0,−2). A ray along −x from x = 10
        // through (3, 0.25, −1) hits at t = 7.
        let h = scene
            .intersect(&Ray::infinite(Vec3A::new(10.0, 0.25, -1.0), -Vec3A::X))
            .unwrap();
        assert!((h.t - 7.0).abs() < 1e-5);
        assert!((h.geometric_normal - Vec3A::X).length() < 1e-5);
        // (3, 0.25, −1.9) is outside: the hypotenuse there is at z = −2(1 − 0.25) = −1.5.
        assert!(scene
            .intersect(&Ray::infinite(Vec3A::new(10.0, 0.25, -1.9), -Vec3A::X))
            .is_none());
    }

    #[test]
    fn degenerate_triangles_ignored() {
        let p = vec![
            Vec3A::ZERO,
            Vec3A::X,
            Vec3A::new(2.0, 0.0, 0.0),
            Vec3A::new(0.0, 0.0, 1.0),
        ];
        // Triangle 0 collinear, 1 repeated vertex, 2 valid.
        let m = TriangleMesh::new(p, None, None, vec![[0, 1, 2], [1, 1, 3], [0, 3, 1]]).unwrap();
        let scene = SceneGeometry::new(vec![Shape::Mesh(m)]).unwrap();
        assert_eq!(scene.triangle_count(), 1);
        let h = scene
            .intersect(&Ray::infinite(Vec3A::new(0.2, 1.0, 0.2), -Vec3A::Y))
            .unwrap();
        assert_eq!(h.primitive, 2);
        // Along the collinear triangle's line: nothing.
        assert!(scene
            .intersect(&Ray::infinite(Vec3A::new(-1.0, 0.0, 0.0), Vec3A::X))
            .is_none());
    }

    #[test]
    fn empty_scene_and_invalid_rays() {
        let scene = SceneGeometry::new(Vec::new()).unwrap();
        let ray = Ray::infinite(Vec3A::ZERO, Vec3A::Y);
        assert!(scene.intersect(&ray).is_none());
        assert!(!scene.occluded(&ray));
        assert!(scene.bounds().is_empty());
        let sphere =
            SceneGeometry::new(vec![Shape::Sphere(Sphere::new(Vec3A::ZERO, 1.0).unwrap())])
                .unwrap();
        for bad in [
            Ray::infinite(Vec3A::NAN, Vec3A::Y),
            Ray::infinite(Vec3A::ZERO, Vec3A::ZERO),
            Ray::new(Vec3A::ZERO, Vec3A::Y, f32::NAN),
        ] {
            assert!(sphere.intersect(&bad).is_none());
            assert!(!sphere.occluded(&bad));
        }
    }

    #[test]
    fn nearest_of_several_shapes_and_sync() {
        fn assert_sync<T: Sync + Send>() {}
        assert_sync::<SceneGeometry>();
        let quad = |z: f32| Plane {
            size: [2.0, 2.0],
            transform: Transform {
                rotation_deg: Vec3::new(90.0, 0.0, 0.0),
                translation: Vec3::new(0.0, 0.0, z),
                ..Transform::IDENTITY
            },
        };
        let shapes = vec![
            Shape::Mesh(quad(-8.0).to_mesh().unwrap()),
            Shape::Mesh(quad(-3.0).to_mesh().unwrap()),
            Shape::Sphere(Sphere::new(Vec3A::new(0.0, 0.0, -6.0), 0.5).unwrap()),
        ];
        let scene = SceneGeometry::new(shapes).unwrap();
        let h = scene
            .intersect(&Ray::infinite(Vec3A::new(0.1, 0.2, 0.0), -Vec3A::Z))
            .unwrap();
        assert_eq!(h.shape, 1);
        assert!((h.t - 3.0).abs() < 1e-6);
        // Starting behind the first quad: the sphere (entered at z = −5.5) comes next.
        let h = scene
            .intersect(&Ray::infinite(Vec3A::new(0.0, 0.0, -4.0), -Vec3A::Z))
            .unwrap();
        assert_eq!(h.shape, 2);
        assert!((h.t - 1.5).abs() < 1e-5);
    }

    #[test]
    fn shadow_origin_lifted_on_curved_mesh() {
        // An octahedron with vertex normals = positions (a coarse sphere): hits on a face are
        // displaced outwards, towards the sphere the normals describe.
        let p = vec![
            Vec3A::X,
            -Vec3A::X,
            Vec3A::Y,
            -Vec3A::Y,
            Vec3A::Z,
            -Vec3A::Z,
        ];
        let idx = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let m = TriangleMesh::new(p.clone(), Some(p), None, idx).unwrap();
        let scene = SceneGeometry::new(vec![Shape::Mesh(m)]).unwrap();
        let h = scene
            .intersect(&Ray::infinite(Vec3A::splat(3.0), -Vec3A::ONE))
            .unwrap();
        let q = scene.shadow_ray_origin(&h);
        assert!((q - h.point).dot(h.geometric_normal) > 0.0);
        // Centre of face (1,0,0),(0,1,0),(0,0,1): p′ = (5/9)(1,1,1) as in terminator.rs.
        assert!((q - Vec3A::splat(5.0 / 9.0)).length() < 1e-5);
    }
}
