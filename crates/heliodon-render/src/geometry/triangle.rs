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
#[cfg(target_arch = "x86_64")]
use crate::bvh::isa::{Avx8, F8};

/// Lanes of a [`TrianglePacket`]: eight, a whole leaf of the 8-wide BVH (at most eight
/// triangles), tested at once in 256-bit operations where the CPU has AVX2 and in two
/// 4-wide halves otherwise. Against packets of four (two for a leaf of up to eight): leaves
/// of eight for the price of one test make the SAH build's tree shallower (the 3.7k bunny's
/// 170 nodes become 96, its random rays' node tests 3.3 → 3.0 a ray, the 100k's 4.5 → 4.2).
pub(crate) const LANES: usize = 8;
/// Lanes of one half of a packet on 4-wide SIMD (SSE2 / NEON).
const HALF: usize = LANES / 2;

/// Up to eight triangles as a structure of arrays, `v[vertex][axis]` with lane `i` for
/// triangle `i`, m, so that [`PacketTest::intersect8`] tests them with 8-wide (or two
/// sets of 4-wide) operations, and an id per triangle that the caller gives (the scene's:
/// the slot its hits report). Unused lanes hold zeros and are masked off by the caller.
/// 320 bytes, five whole cache lines.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct TrianglePacket {
    v: [[[f32; LANES]; 3]; 3],
    ids: [u32; LANES],
}

impl TrianglePacket {
    /// Packs up to [`LANES`] triangles `[p0, p1, p2]` (further ones are ignored), with ids
    /// 0, 1, 2, ….
    #[cfg(test)]
    pub fn new(tris: &[[Vec3A; 3]]) -> Self {
        let with: Vec<([Vec3A; 3], u32)> = (0..).zip(tris).map(|(i, t)| (*t, i)).collect();
        Self::with_ids(&with)
    }

    /// Packs up to [`LANES`] triangles `[p0, p1, p2]` with their ids (further ones are
    /// ignored).
    pub fn with_ids(tris: &[([Vec3A; 3], u32)]) -> Self {
        let mut v = [[[0.0; LANES]; 3]; 3];
        let mut ids = [0; LANES];
        for (lane, (tri, id)) in tris.iter().take(LANES).enumerate() {
            for (vertex, p) in tri.iter().enumerate() {
                for (axis, plane) in v[vertex].iter_mut().enumerate() {
                    plane[lane] = p[axis];
                }
            }
            ids[lane] = *id;
        }
        Self { v, ids }
    }

    /// The id of the triangle in `lane`.
    #[inline(always)]
    pub fn id(&self, lane: usize) -> u32 {
        self.ids[lane & (LANES - 1)]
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

    /// Lanes `HALF·h .. HALF·(h + 1)` of coordinate row `v[vertex][axis]`.
    #[inline(always)]
    fn half(&self, vertex: usize, axis: usize, h: usize) -> Vec4 {
        Vec4::from_slice(&self.v[vertex][axis][HALF * h..HALF * (h + 1)])
    }
}

/// A hit found by [`PacketTest::intersect8`]: distance, lane, and the barycentric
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

/// [`shear`]'s choice of `kz` for eight directions (lanes of x, y and z): the lanes where it
/// is x (|dx| > |dy| and |dx| > |dz|), and those where it is y (|dy| ≥ |dx| and
/// |dy| > |dz|); z in the others.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn dominant_axis8(x8: Avx8, dir: &[F8; 3]) -> (F8, F8) {
    let [ax, ay, az] = [x8.abs(dir[0]), x8.abs(dir[1]), x8.abs(dir[2])];
    let x_over_y = x8.gt(ax, ay);
    (
        x8.and(x_over_y, x8.gt(ax, az)),
        x8.and_not(x_over_y, x8.gt(ay, az)),
    )
}

/// The watertight test's per-ray frames ([`shear`]) of eight rays, worked out together in
/// 8-lane operations, the same IEEE operations as [`shear`] lane for lane, so that a ray's
/// [`WatertightRay`] is a few loads when it reaches its first leaf, not a division and the
/// frame's choice on the chain of operations its traversal waits on.
#[cfg(target_arch = "x86_64")]
pub(crate) struct WatertightLanes {
    origin: [[f32; LANES]; 3],
    /// Shear constants `Sx`, `Sy`, `Sz` per ray.
    s: [[f32; LANES]; 3],
    /// Bit `i` set where ray `i`'s `kz` is x, or y (else z).
    kz_x: u32,
    kz_y: u32,
    /// Bit `i` set where ray `i`'s `kx` and `ky` are swapped (`d[kz] < 0`).
    flip: u32,
}

#[cfg(target_arch = "x86_64")]
impl WatertightLanes {
    #[inline(always)]
    pub fn new(x8: Avx8, rays: &super::ray_packet::PacketRays) -> Self {
        let [dx, dy, dz] = rays.dir;
        let (kz_x, kz_y) = dominant_axis8(x8, &rays.dir);
        // d[kz], d[kz + 1 mod 3], d[kz + 2 mod 3]. (A macro, not a closure: a closure is
        // not always inlined into the AVX2 function.)
        macro_rules! pick {
            ($x:expr, $y:expr, $z:expr) => {
                x8.select(x8.select($z, $y, kz_y), $x, kz_x)
            };
        }
        let d_kz = pick!(dx, dy, dz);
        let d_next = pick!(dy, dz, dx);
        let d_after = pick!(dz, dx, dy);
        let flip = x8.lt(d_kz, x8.zero());
        let d_kx = x8.select(d_next, d_after, flip);
        let d_ky = x8.select(d_after, d_next, flip);
        let sz = x8.div(x8.splat(1.0), d_kz);
        Self {
            origin: rays.origin.map(pulp::cast),
            s: [x8.mul(d_kx, sz), x8.mul(d_ky, sz), sz].map(pulp::cast),
            kz_x: x8.bits(kz_x),
            kz_y: x8.bits(kz_y),
            flip: x8.bits(flip),
        }
    }

    /// Ray `i`'s test.
    #[inline(always)]
    pub fn ray(&self, i: usize) -> WatertightRay {
        const NEXT: [[usize; 3]; 2] = [[1, 2, 0], [2, 0, 1]];
        let i = i & (LANES - 1);
        let bit = |mask: u32| (mask >> i) as usize & 1;
        let kz = 2 - 2 * bit(self.kz_x) - bit(self.kz_y);
        let flip = bit(self.flip);
        WatertightRay {
            origin: [self.origin[0][i], self.origin[1][i], self.origin[2][i]],
            k: [NEXT[flip][kz], NEXT[1 - flip][kz], kz],
            s: [self.s[0][i], self.s[1][i], self.s[2][i]],
        }
    }
}

/// The test of a packet of triangles against one ray: [`WatertightRay`] in 4-wide
/// operations, or [`Avx2WatertightRay`] in 8-wide ones. Both make the same IEEE
/// single-precision operations lane for lane (no FMA), so they find the same hits bit for
/// bit. Two types, not one with a run-time choice, so that each traversal is compiled with
/// only its own test (with both, the render's instruction cache misses rose by a fifth).
pub(crate) trait PacketTest {
    /// The nearest hit with `0 < t < t_max` among the triangles of `packet` in the lanes
    /// set in `lanes` (bit `i` for lane `i`), the lowest lane among equally near ones. Both
    /// faces are hit; degenerate (zero-area) triangles never are.
    fn intersect8(&self, packet: &TrianglePacket, lanes: u32, t_max: f32) -> Option<PacketHit>;
}

/// Per-ray data of the watertight test (paper §3, "per-ray precomputation"); its packet
/// test runs as two halves of 4-wide operations (SSE2 / NEON).
#[derive(Debug, Clone, Copy)]
pub(crate) struct WatertightRay {
    origin: [f32; 3],
    /// The permutation `kx, ky, kz` of the axes (paper Listing 1).
    k: [usize; 3],
    /// Shear constants `Sx`, `Sy`, `Sz` (paper Listing 1).
    s: [f32; 3],
}

impl PacketTest for WatertightRay {
    #[inline(always)]
    fn intersect8(&self, packet: &TrianglePacket, lanes: u32, t_max: f32) -> Option<PacketHit> {
        let low = self.intersect_half(packet, 0, lanes & 0xf, t_max);
        if lanes >> HALF == 0 {
            return low;
        }
        let high = self.intersect_half(packet, 1, lanes >> HALF, t_max);
        match (low, high) {
            (Some(l), Some(h)) if h.t < l.t => Some(h),
            (Some(l), _) => Some(l),
            (None, h) => h,
        }
    }
}

/// [`WatertightRay`] tested in 256-bit operations, for code compiled with AVX2 (inside
/// `pulp`'s `vectorize`; elsewhere its operations become calls).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Avx2WatertightRay {
    pub ray: WatertightRay,
    pub x8: Avx8,
}

#[cfg(target_arch = "x86_64")]
impl PacketTest for Avx2WatertightRay {
    #[inline(always)]
    fn intersect8(&self, packet: &TrianglePacket, lanes: u32, t_max: f32) -> Option<PacketHit> {
        self.ray.intersect_avx2(self.x8, packet, lanes, t_max)
    }
}

impl WatertightRay {
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let (k, s) = shear(ray.dir);
        Self {
            origin: ray.origin.to_array(),
            k,
            s,
        }
    }

    /// [`PacketTest::intersect8`] of half `h` of the packet, in 4-wide operations;
    /// `lanes` has one bit for each of the half's lanes.
    #[inline(always)]
    fn intersect_half(
        &self,
        packet: &TrianglePacket,
        h: usize,
        lanes: u32,
        t_max: f32,
    ) -> Option<PacketHit> {
        if lanes == 0 {
            return None;
        }
        let [kx, ky, kz] = self.k;
        let [sx, sy, sz] = self.s.map(Vec4::splat);
        let [ox, oy, oz] = [kx, ky, kz].map(|a| Vec4::splat(self.origin[a]));
        // Vertices relative to the origin, sheared (paper Listing 1:
        // Ax = A[kx] − Sx·A[kz], Ay = A[ky] − Sy·A[kz], Az = Sz·A[kz]).
        let shear = |vertex: usize| {
            let x = packet.half(vertex, kx, h) - ox;
            let y = packet.half(vertex, ky, h) - oy;
            let z = packet.half(vertex, kz, h) - oz;
            (x - sx * z, y - sy * z, sz * z)
        };
        let (ax, ay, az) = shear(0);
        let (bx, by, bz) = shear(1);
        let (cx, cy, cz) = shear(2);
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
        let lane = (open.cmpeq(least).bitmask() & m).trailing_zeros() as usize & (HALF - 1);
        let (t, b1, b2) = (t.to_array(), (v * rcp).to_array(), (w * rcp).to_array());
        Some(PacketHit {
            t: t[lane],
            lane: HALF * h + lane,
            b1: b1[lane],
            b2: b2[lane],
        })
    }

    /// [`PacketTest::intersect8`] in one set of 256-bit operations: those of
    /// [`WatertightRay::intersect_half`], lane for lane.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn intersect_avx2(
        &self,
        x8: Avx8,
        packet: &TrianglePacket,
        lanes: u32,
        t_max: f32,
    ) -> Option<PacketHit> {
        let [kx, ky, kz] = self.k;
        // Written out, not `.map(..)`: that closure is not inlined into the AVX2 function.
        let (sx, sy, sz) = (
            x8.splat(self.s[0]),
            x8.splat(self.s[1]),
            x8.splat(self.s[2]),
        );
        let (ox, oy, oz) = (
            x8.splat(self.origin[kx]),
            x8.splat(self.origin[ky]),
            x8.splat(self.origin[kz]),
        );
        let (mut sheared, mut az_bz_cz) = ([x8.zero(); 6], [x8.zero(); 3]);
        for (vertex, p) in packet.v.iter().enumerate() {
            let x = x8.sub(pulp::cast(p[kx]), ox);
            let y = x8.sub(pulp::cast(p[ky]), oy);
            let z = x8.sub(pulp::cast(p[kz]), oz);
            sheared[2 * vertex] = x8.sub(x, x8.mul(sx, z));
            sheared[2 * vertex + 1] = x8.sub(y, x8.mul(sy, z));
            az_bz_cz[vertex] = x8.mul(sz, z);
        }
        let [ax, ay, bx, by, cx, cy] = sheared;
        let [az, bz, cz] = az_bz_cz;
        let mut u = x8.sub(x8.mul(cx, by), x8.mul(cy, bx));
        let mut v = x8.sub(x8.mul(ax, cy), x8.mul(ay, cx));
        let mut w = x8.sub(x8.mul(bx, ay), x8.mul(by, ax));
        let zero = x8.zero();
        let on_edge = x8.bits(x8.or(x8.or(x8.eq(u, zero), x8.eq(v, zero)), x8.eq(w, zero))) & lanes;
        if on_edge != 0 {
            let mut uvw = [u, v, w].map(|q| -> [f32; LANES] { pulp::cast(q) });
            edges_in_double(on_edge, sheared.map(pulp::cast), &mut uvw);
            [u, v, w] = uvw.map(|q| -> F8 { pulp::cast(q) });
        }
        let both_signs = x8.and(
            x8.lt(x8.min(x8.min(u, v), w), zero),
            x8.gt(x8.max(x8.max(u, v), w), zero),
        );
        let det = x8.add(x8.add(u, v), w);
        let t_scaled = x8.add(x8.add(x8.mul(u, az), x8.mul(v, bz)), x8.mul(w, cz));
        let ts = x8.copysign(t_scaled, x8.mul(t_scaled, det));
        let ds = x8.abs(det);
        let t_max8 = x8.splat(t_max);
        let inside = x8.and_not(
            both_signs,
            x8.and(x8.gt(ts, zero), x8.lt(ts, x8.mul(ds, t_max8))),
        );
        let mut m = x8.bits(inside) & lanes;
        if m == 0 {
            return None;
        }
        let rcp = x8.div(x8.splat(1.0), det);
        let t = x8.mul(t_scaled, rcp);
        m &= x8.bits(x8.lt(t, t_max8));
        if m == 0 {
            return None;
        }
        let open = x8.select(x8.splat(f32::INFINITY), t, x8.lanes(m));
        let least = x8.splat(x8.min_lane(open));
        let lane = (x8.bits(x8.eq(open, least)) & m).trailing_zeros() as usize & (LANES - 1);
        let t: [f32; LANES] = pulp::cast(t);
        let b1: [f32; LANES] = pulp::cast(x8.mul(v, rcp));
        let b2: [f32; LANES] = pulp::cast(x8.mul(w, rcp));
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
    const ONES: [[f32; HALF]; 1 << HALF] = {
        let mut table = [[0.0; HALF]; 1 << HALF];
        let mut m = 0;
        while m < 1 << HALF {
            let mut lane = 0;
            while lane < HALF {
                if m & (1 << lane) != 0 {
                    table[m][lane] = 1.0;
                }
                lane += 1;
            }
            m += 1;
        }
        table
    };
    Vec4::from_array(ONES[mask as usize & ((1 << HALF) - 1)]).cmpgt(Vec4::ZERO)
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
    use crate::bvh::Isa;

    /// [`PacketTest::intersect8`] of `ray` run with `isa`.
    fn test8(
        ray: &Ray,
        isa: Isa,
        packet: &TrianglePacket,
        lanes: u32,
        t_max: f32,
    ) -> Option<PacketHit> {
        let w = WatertightRay::new(ray);
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2(v3) => Avx2WatertightRay {
                ray: w,
                x8: Avx8(v3),
            }
            .intersect8(packet, lanes, t_max),
            Isa::Baseline => w.intersect8(packet, lanes, t_max),
        }
    }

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

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn eight_frames_at_once_are_shears() {
        use crate::geometry::ray_packet::PacketRays;
        let Isa::Avx2(v3) = Isa::detect() else {
            return;
        };
        // Every direction of the shear test's grid (ties between the largest components
        // included), eight at a time.
        let values = [-2.0f32, -1.0, -0.5, -0.0, 0.0, 0.5, 1.0, 2.0];
        let dirs: Vec<Vec3A> = values
            .iter()
            .flat_map(|&x| {
                values
                    .iter()
                    .flat_map(move |&y| values.map(|z| Vec3A::new(x, y, z)))
            })
            .filter(|d| d.abs().max_element() > 0.0)
            .collect();
        for (n, chunk) in dirs.chunks(LANES).enumerate() {
            let rays: [Ray; LANES] = std::array::from_fn(|i| {
                let origin = Vec3A::new(n as f32, -0.5 * i as f32, 3.0);
                Ray::infinite(origin, chunk[i % chunk.len()])
            });
            let (lanes, _) = PacketRays::with_validity(Avx8(v3), &rays);
            let frames = WatertightLanes::new(Avx8(v3), &lanes);
            for (i, ray) in rays.iter().enumerate() {
                let (one, eight) = (WatertightRay::new(ray), frames.ray(i));
                assert_eq!(one.k, eight.k, "{}", ray.dir);
                assert_eq!(
                    one.s.map(f32::to_bits),
                    eight.s.map(f32::to_bits),
                    "{}",
                    ray.dir
                );
                assert_eq!(one.origin, eight.origin);
            }
        }
    }

    /// The instruction sets this CPU runs the packet test with.
    fn isas() -> Vec<Isa> {
        let mut isas = vec![Isa::Baseline];
        if !matches!(Isa::detect(), Isa::Baseline) {
            isas.push(Isa::detect());
        }
        isas
    }

    /// The single-triangle test: the triangle alone in lane 0 of a packet (and alone in
    /// lane 6, the upper half's), the same on every instruction set.
    fn hit1(ray: &Ray, p0: Vec3A, p1: Vec3A, p2: Vec3A, t_max: f32) -> Option<(f32, f32, f32)> {
        let first = TrianglePacket::new(&[[p0, p1, p2]]);
        let mut upper = [[Vec3A::ZERO; 3]; 7];
        upper[6] = [p0, p1, p2];
        let upper = TrianglePacket::new(&upper);
        let found = WatertightRay::new(ray)
            .intersect8(&first, 1, t_max)
            .map(|h| (h.t, h.b1, h.b2));
        for isa in isas() {
            let h = test8(ray, isa, &first, 1, t_max).map(|h| (h.t, h.b1, h.b2));
            assert_eq!(h, found, "{isa:?}");
            let h = test8(ray, isa, &upper, 1 << 6, t_max);
            assert_eq!(h.map(|h| (h.t, h.b1, h.b2)), found, "{isa:?}");
            assert!(h.is_none_or(|h| h.lane == 6));
        }
        found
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
        let ray = Ray::infinite(Vec3A::new(0.25, 0.25, 0.0), -Vec3A::Z);
        for isa in isas() {
            let w = |packet: &TrianglePacket, lanes: u32, t_max: f32| {
                test8(&ray, isa, packet, lanes, t_max)
            };
            // Lanes at depths 3, 5, 4, 6, 7, 1.5, 8, 2 m, so the nearest is in the upper half.
            let depths = [3.0, 5.0, 4.0, 6.0, 7.0, 1.5, 8.0, 2.0];
            let packet = TrianglePacket::new(&depths.map(|d| tri(-d)));
            assert_eq!(packet.vertices(2), tri(-4.0));
            let h = w(&packet, 0xff, f32::INFINITY).unwrap();
            assert_eq!((h.t, h.lane), (1.5, 5), "{isa:?}");
            assert!((h.b1 - 0.25).abs() < 1e-6 && (h.b2 - 0.25).abs() < 1e-6);
            // Lane 5 masked off: lane 7 at t = 2 is next; with t_max = 2 (exclusive) lane 0
            // at 3 is not within it, and nothing is left.
            assert_eq!(w(&packet, 0xdf, f32::INFINITY).unwrap().lane, 7);
            assert!(w(&packet, 0xdf, 2.0).is_none());
            // Only the lower half enabled: lane 0 at t = 3.
            assert_eq!(w(&packet, 0x0f, f32::INFINITY).unwrap().lane, 0);
            // Equal distances: the lowest lane of them, whatever lanes are enabled, within a
            // half and across the halves.
            let ties =
                TrianglePacket::new(&[2.0, 1.0, 3.0, 1.0, 1.0, 4.0, 1.0, 2.0].map(|d| tri(-d)));
            for (mask, lane) in [
                (0xff, 1),
                (0b1000_1001, 3),
                (0b0101, 0),
                (0xf0, 4),
                (0xc4, 6),
            ] {
                let h = w(&ties, mask, f32::INFINITY).unwrap();
                assert_eq!(h.lane, lane, "{isa:?} {mask:#b}");
            }
            // Zero-filled (unused) lanes never hit even when enabled.
            let one = TrianglePacket::new(&[tri(-3.0)]);
            assert_eq!(w(&one, 0xff, f32::INFINITY).unwrap().lane, 0);
        }
    }
}
