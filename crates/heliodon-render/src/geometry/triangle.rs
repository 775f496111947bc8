//! Watertight ray–triangle intersection.
//!
//! Woop, Benthin & Wald 2013, "Watertight Ray/Triangle Intersection", JCGT 2(1), 65–82,
//! §3 and its Listing 1. Chosen over Möller–Trumbore because it is *watertight*: a ray
//! through a shared edge or vertex of a closed mesh always hits at least one of the
//! triangles around it, so light cannot leak through a closed mesh, and it needs no
//! epsilon. Möller–Trumbore computes each triangle's barycentrics from its own edge
//! vectors, so the two triangles of an edge round differently and a ray can slip between.
//!
//! The ray is transformed once into a sheared frame where it starts at the origin and
//! runs along +z (the paper's `kx, ky, kz` permutation and shear `Sx, Sy, Sz`); there the
//! test is a 2-D one with 2-D edge functions whose values for a shared edge are exactly
//! negated between the two triangles. The shear is applied as a matrix whose entries are
//! 0, 1, −Sx, −Sy, Sz, which rounds exactly as the paper's `A[kx] − Sx·A[kz]`.

use glam::{BVec4A, Vec3A, Vec4};

use super::Ray;

/// Lanes of a [`TrianglePacket`].
pub(crate) const LANES: usize = 4;

/// Up to four triangles as a structure of arrays, `v[vertex][axis]` with lane `i` for
/// triangle `i`, m, so that [`WatertightRay::intersect4`] tests them with 4-wide
/// operations. Unused lanes hold zeros and are masked off by the caller.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(16))]
pub(crate) struct TrianglePacket {
    v: [[Vec4; 3]; 3],
}

impl TrianglePacket {
    /// Packs up to [`LANES`] triangles `[p0, p1, p2]` (further ones are ignored).
    pub fn new(tris: &[[Vec3A; 3]]) -> Self {
        let mut v = [[Vec4::ZERO; 3]; 3];
        for (lane, tri) in tris.iter().take(LANES).enumerate() {
            for (vertex, p) in tri.iter().enumerate() {
                for (axis, plane) in v[vertex].iter_mut().enumerate() {
                    plane[lane] = p[axis];
                }
            }
        }
        Self { v }
    }

    /// Coordinate `axis` of vertex `vertex` of the triangle in `lane`, m.
    #[inline(always)]
    pub fn coordinate(&self, vertex: usize, axis: usize, lane: usize) -> f32 {
        self.v[vertex][axis][lane]
    }

    /// Vertices `[p0, p1, p2]` of the triangle in `lane`, m.
    pub fn vertices(&self, lane: usize) -> [Vec3A; 3] {
        self.v
            .map(|p| Vec3A::new(p[0][lane], p[1][lane], p[2][lane]))
    }
}

/// A hit found by [`WatertightRay::intersect4`]: distance, lane, and the barycentric
/// weights `b1`, `b2` of `p1` and `p2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PacketHit {
    /// Ray parameter of the hit (m for a unit direction).
    pub t: f32,
    /// Lane of the triangle hit.
    pub lane: usize,
    /// Barycentric weight of `p1`.
    pub b1: f32,
    /// Barycentric weight of `p2`.
    pub b2: f32,
}

/// The watertight test's per-ray frame (paper Listing 1): the axis permutation
/// `[kx, ky, kz]`, with `kz` the axis where the direction is largest in magnitude, and the
/// shear constants `[Sx, Sy, Sz]`. Chosen by arithmetic on comparisons, not by branches:
/// on incoherent rays the choice is as random as the directions, and a branch on it was
/// mispredicted about every other ray.
#[inline]
pub(crate) fn shear(d: Vec3A) -> ([usize; 3], [f32; 3]) {
    let a = d.abs();
    // kz = 0 when |dx| is largest (> |dy| and > |dz|), 1 when |dy| is (≥ |dx|, > |dz|),
    // 2 otherwise: the paper's choice, ties included.
    let x_largest = usize::from(a.x > a.y) & usize::from(a.x > a.z);
    let y_largest = (1 - usize::from(a.x > a.y)) & usize::from(a.y > a.z);
    let kz = 2 - 2 * x_largest - y_largest;
    // kx, ky follow kz cyclically, swapped where d[kz] < 0 to preserve the winding (and so
    // the sign of the edge functions).
    const NEXT: [[usize; 3]; 2] = [[1, 2, 0], [2, 0, 1]];
    // An array, indexed by address: `Vec3A`'s index is a match, compiled to branches.
    let d = d.to_array();
    let flip = usize::from(d[kz] < 0.0);
    let kx = NEXT[flip][kz];
    let ky = NEXT[1 - flip][kz];
    let sz = 1.0 / d[kz];
    ([kx, ky, kz], [d[kx] * sz, d[ky] * sz, sz])
}

/// Per-ray data of the watertight test (paper §3, "per-ray precomputation"), splatted
/// over the lanes of a [`TrianglePacket`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct WatertightRay {
    origin: [Vec4; 3],
    /// The permutation `kx, ky, kz` of the axes (paper Listing 1).
    k: [usize; 3],
    /// Shear constants `Sx`, `Sy`, `Sz` (paper Listing 1).
    s: [Vec4; 3],
}

impl WatertightRay {
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let (k, s) = shear(ray.dir);
        Self {
            origin: [0, 1, 2].map(|i| Vec4::splat(ray.origin[i])),
            k,
            s: s.map(Vec4::splat),
        }
    }

    /// The nearest hit with `0 < t < t_max` among the triangles of `packet` in the lanes
    /// set in `lanes` (bit `i` for lane `i`). Both faces are hit; degenerate (zero-area)
    /// triangles never are.
    #[inline(always)]
    pub fn intersect4(&self, packet: &TrianglePacket, lanes: u32, t_max: f32) -> Option<PacketHit> {
        let [kx, ky, kz] = self.k;
        let [sx, sy, sz] = self.s;
        // Vertices relative to the origin, sheared (paper Listing 1:
        // Ax = A[kx] − Sx·A[kz], Ay = A[ky] − Sy·A[kz], Az = Sz·A[kz]).
        let shear = |p: &[Vec4; 3]| {
            let x = p[kx] - self.origin[kx];
            let y = p[ky] - self.origin[ky];
            let z = p[kz] - self.origin[kz];
            (x - sx * z, y - sy * z, sz * z)
        };
        let (ax, ay, az) = shear(&packet.v[0]);
        let (bx, by, bz) = shear(&packet.v[1]);
        let (cx, cy, cz) = shear(&packet.v[2]);
        // 2-D edge functions (paper eq. 5).
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        // On an edge, the single-precision sign is not reliable: recompute in double, where
        // the products of two f32 are exact (paper §3, "fallback to double precision").
        let zero = Vec4::ZERO;
        let on_edge = (u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero)).bitmask() & lanes;
        if on_edge != 0 {
            let mut uvw = [u, v, w].map(|q| q.to_array());
            edges_in_double(
                on_edge,
                [ax, ay, bx, by, cx, cy].map(|q| q.to_array()),
                &mut uvw,
            );
            [u, v, w] = uvw.map(Vec4::from_array);
        }
        // Outside where the edge functions have both signs (paper Listing 1): some is
        // negative and some positive, that is the least negative and the greatest positive.
        let both_signs = u.min(v).min(w).cmplt(zero) & u.max(v).max(w).cmpgt(zero);
        let det = u + v + w;
        // Scaled hit distance (paper eq. 7), tested against (0, t_max·|det|) without
        // dividing, its sign flipped where det's is set (the paper's `xorf`): the sign of
        // its product with det, which is exact in sign even where the product overflows
        // or underflows (a NaN product needs a NaN distance or det, rejected anyway). A
        // zero det needs no test of its own: then t_max·|det| is 0 (or NaN for an infinite
        // t_max), below every positive scaled distance.
        let t_scaled = u * az + v * bz + w * cz;
        let ts = t_scaled.copysign(t_scaled * det);
        let ds = det.abs();
        let inside: BVec4A = !both_signs & ts.cmpgt(zero) & ts.cmplt(ds * t_max);
        let mut m = inside.bitmask() & lanes;
        if m == 0 {
            return None;
        }
        let rcp = Vec4::ONE / det;
        let t = t_scaled * rcp;
        m &= t.cmplt(Vec4::splat(t_max)).bitmask();
        if m == 0 {
            return None;
        }
        // The nearest of the lanes left, the lowest lane among equals, without branches:
        // the least distance of the lanes in `m`, then the first of them at it. (Indexing
        // a `Vec4` by a run-time lane is a match, which LLVM compiles to an indirect jump,
        // mispredicted about every other hit on incoherent rays.)
        let open = Vec4::select(bits_mask(m), t, Vec4::INFINITY);
        let least = open.min(Vec4::new(open.y, open.x, open.w, open.z));
        let least = least.min(Vec4::new(least.z, least.w, least.x, least.y));
        let lane = (open.cmpeq(least).bitmask() & m).trailing_zeros() as usize & (LANES - 1);
        let (t, b1, b2) = (t.to_array(), (v * rcp).to_array(), (w * rcp).to_array());
        Some(PacketHit {
            t: t[lane],
            lane,
            b1: b1[lane],
            b2: b2[lane],
        })
    }
}

/// The lanes set in the low four bits of `mask` as a vector mask: one load and one
/// comparison (from a table of 1s and 0s), where building it from four bools is a dozen
/// operations.
#[inline(always)]
fn bits_mask(mask: u32) -> BVec4A {
    const ONES: [[f32; LANES]; 1 << LANES] = {
        let mut table = [[0.0; LANES]; 1 << LANES];
        let mut m = 0;
        while m < 1 << LANES {
            let mut lane = 0;
            while lane < LANES {
                if m & (1 << lane) != 0 {
                    table[m][lane] = 1.0;
                }
                lane += 1;
            }
            m += 1;
        }
        table
    };
    Vec4::from_array(ONES[mask as usize & ((1 << LANES) - 1)]).cmpgt(Vec4::ZERO)
}

/// The edge functions `u, v, w` of the lanes in `on_edge`, recomputed in double precision
/// from the sheared vertices `[ax, ay, bx, by, cx, cy]`, where the products of two f32 are
/// exact (paper §3). Rare (a ray through an edge or vertex), so kept out of line: the
/// packet tests stay small enough to inline into the traversal loop.
#[cold]
#[inline(never)]
pub(crate) fn edges_in_double<const N: usize>(
    on_edge: u32,
    sheared: [[f32; N]; 6],
    [u, v, w]: &mut [[f32; N]; 3],
) {
    let [ax, ay, bx, by, cx, cy] = sheared;
    let f = f64::from;
    let mut m = on_edge;
    while m != 0 {
        let i = m.trailing_zeros() as usize;
        m &= m - 1;
        u[i] = (f(cx[i]) * f(by[i]) - f(cy[i]) * f(bx[i])) as f32;
        v[i] = (f(ax[i]) * f(cy[i]) - f(ay[i]) * f(cx[i])) as f32;
        w[i] = (f(bx[i]) * f(ay[i]) - f(by[i]) * f(ax[i])) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shear_frame_is_the_papers() {
        // The branch-free choice of the frame against Listing 1's nested branches, on
        // directions with every sign and with ties between the largest components.
        let reference = |d: Vec3A| {
            let a = d.abs();
            let kz = if a.x > a.y {
                if a.x > a.z {
                    0
                } else {
                    2
                }
            } else if a.y > a.z {
                1
            } else {
                2
            };
            let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
            if d[kz] < 0.0 {
                std::mem::swap(&mut kx, &mut ky);
            }
            [kx, ky, kz]
        };
        let values = [-2.0f32, -1.0, -0.5, -0.0, 0.0, 0.5, 1.0, 2.0];
        let mut tested = 0;
        for &x in &values {
            for &y in &values {
                for &z in &values {
                    let d = Vec3A::new(x, y, z);
                    if d.abs().max_element() == 0.0 {
                        continue;
                    }
                    let (k, s) = shear(d);
                    assert_eq!(k, reference(d), "{d}");
                    assert_eq!(s[2], 1.0 / d[k[2]], "{d}");
                    assert_eq!([s[0], s[1]], [d[k[0]] * s[2], d[k[1]] * s[2]], "{d}");
                    tested += 1;
                }
            }
        }
        assert_eq!(tested, 8 * 8 * 8 - 8);
    }

    /// The single-triangle test: the triangle alone in lane 0 of a packet.
    fn hit1(ray: &Ray, p0: Vec3A, p1: Vec3A, p2: Vec3A, t_max: f32) -> Option<(f32, f32, f32)> {
        WatertightRay::new(ray)
            .intersect4(&TrianglePacket::new(&[[p0, p1, p2]]), 1, t_max)
            .map(|h| (h.t, h.b1, h.b2))
    }

    #[test]
    fn hit_t_and_barycentrics() {
        // Triangle in the plane z = −2; a ray along −z through (0.25, 0.25).
        let (p0, p1, p2) = (
            Vec3A::new(0.0, 0.0, -2.0),
            Vec3A::new(1.0, 0.0, -2.0),
            Vec3A::new(0.0, 1.0, -2.0),
        );
        let ray = Ray::infinite(Vec3A::new(0.25, 0.25, 0.0), -Vec3A::Z);
        let (t, b1, b2) = hit1(&ray, p0, p1, p2, f32::INFINITY).unwrap();
        // p = 0.5 p0 + 0.25 p1 + 0.25 p2 = (0.25, 0.25, −2): t = 2, b1 = b2 = 0.25.
        assert!((t - 2.0).abs() < 1e-6 && (b1 - 0.25).abs() < 1e-6 && (b2 - 0.25).abs() < 1e-6);
        // Through vertex p1 exactly: b1 = 1 (the double-precision fallback decides).
        let ray = Ray::infinite(Vec3A::new(1.0, 0.0, 0.0), -Vec3A::Z);
        let (_, b1, b2) = hit1(&ray, p0, p1, p2, f32::INFINITY).unwrap();
        assert_eq!((b1, b2), (1.0, 0.0));
        // Back face (ray along +z from behind), oblique, negative-axis directions.
        for (o, d) in [
            (Vec3A::new(0.2, 0.3, -5.0), Vec3A::Z),
            (Vec3A::new(-1.0, 0.2, 1.0), Vec3A::new(1.2, 0.0, -3.0)),
            (Vec3A::new(0.2, 3.0, -1.0), Vec3A::new(0.0, -2.9, -1.0)),
        ] {
            let r = Ray::infinite(o, d);
            let (t, b1, b2) = hit1(&r, p0, p1, p2, f32::INFINITY).unwrap();
            let p = r.at(t);
            let q = (1.0 - b1 - b2) * p0 + b1 * p1 + b2 * p2;
            assert!(
                (p - q).length() < 1e-5 && (p.z + 2.0).abs() < 1e-5,
                "{p} {q}"
            );
        }
        // Misses: outside, behind the origin, beyond t_max.
        let r = Ray::infinite(Vec3A::new(0.6, 0.6, 0.0), -Vec3A::Z);
        assert!(hit1(&r, p0, p1, p2, f32::INFINITY).is_none());
        let r = Ray::infinite(Vec3A::new(0.2, 0.2, 0.0), Vec3A::Z);
        assert!(hit1(&r, p0, p1, p2, f32::INFINITY).is_none());
        let r = Ray::infinite(Vec3A::new(0.2, 0.2, 0.0), -Vec3A::Z);
        assert!(hit1(&r, p0, p1, p2, 1.9).is_none());
    }

    #[test]
    fn degenerate_never_hit() {
        let r = Ray::infinite(Vec3A::new(0.5, 0.0, 1.0), -Vec3A::Z);
        // Collinear vertices and a repeated vertex.
        let (a, b, c) = (Vec3A::ZERO, Vec3A::X, Vec3A::new(2.0, 0.0, 0.0));
        assert!(hit1(&r, a, b, c, f32::INFINITY).is_none());
        assert!(hit1(&r, a, a, a, f32::INFINITY).is_none());
    }

    #[test]
    fn packet_nearest_lane_and_mask() {
        // Parallel unit right triangles in planes z = const and a ray along −z from z = 0
        // through (0.25, 0.25): the one at depth d m is hit at t = d, b1 = b2 = 0.25.
        let tri = |z: f32| {
            [
                Vec3A::new(0.0, 0.0, z),
                Vec3A::new(1.0, 0.0, z),
                Vec3A::new(0.0, 1.0, z),
            ]
        };
        // Lanes at depths 3, 1, 4, 2 m, so the nearest is not lane 0.
        let packet = TrianglePacket::new(&[tri(-3.0), tri(-1.0), tri(-4.0), tri(-2.0)]);
        assert_eq!(packet.vertices(2), tri(-4.0));
        let w = WatertightRay::new(&Ray::infinite(Vec3A::new(0.25, 0.25, 0.0), -Vec3A::Z));
        let h = w.intersect4(&packet, 0b1111, f32::INFINITY).unwrap();
        assert_eq!((h.t, h.lane), (1.0, 1));
        assert!((h.b1 - 0.25).abs() < 1e-6 && (h.b2 - 0.25).abs() < 1e-6);
        // Lane 1 masked off: lane 3 at t = 2 is next; with t_max = 2 (exclusive) nothing is
        // left.
        assert_eq!(
            w.intersect4(&packet, 0b1101, f32::INFINITY).unwrap().lane,
            3
        );
        assert!(w.intersect4(&packet, 0b1101, 2.0).is_none());
        // Equal distances: the lowest lane of them, whatever lanes are enabled.
        let ties = TrianglePacket::new(&[tri(-2.0), tri(-1.0), tri(-3.0), tri(-1.0)]);
        assert_eq!(w.intersect4(&ties, 0b1111, f32::INFINITY).unwrap().lane, 1);
        assert_eq!(w.intersect4(&ties, 0b1001, f32::INFINITY).unwrap().lane, 3);
        assert_eq!(w.intersect4(&ties, 0b0101, f32::INFINITY).unwrap().lane, 0);
        // Zero-filled (unused) lanes never hit even when enabled.
        let one = TrianglePacket::new(&[tri(-3.0)]);
        assert_eq!(w.intersect4(&one, 0b1111, f32::INFINITY).unwrap().lane, 0);
    }
}
