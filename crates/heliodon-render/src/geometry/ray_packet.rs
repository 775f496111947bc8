//! The watertight ray–triangle test of [`super::triangle`] for eight rays at once, one per
//! 256-bit AVX lane (x86-64 with AVX2, found at run time: [`crate::Isa`]).
//!
//! The same test as [`WatertightRay::intersect8`](super::triangle::WatertightRay), with the
//! lanes swapped: there one ray meets eight triangles, here one triangle meets eight rays.
//! The eight rays must share the axis permutation `kx, ky, kz` (Woop, Benthin & Wald 2013,
//! JCGT 2(1), Listing 1), as coherent rays such as a camera's neighbouring pixels do; their
//! origins and shear constants are per lane. Every lane does the single-ray test's IEEE
//! single-precision operations in the same order (no FMA), and the double-precision
//! fallback on edges is the same function, so a ray gets the same `t` and barycentrics
//! from both, bit for bit (tested in `crate::tests` of the scene).

use pulp::x86::V3;

use super::triangle::{dominant_axis8, edges_in_double, TrianglePacket};
use super::Ray;
use crate::bvh::isa::{Avx8, F8};
use crate::PACKET_SIZE;

/// Hits of one triangle by the rays of a [`WatertightPacket`]: the lanes hit, with their
/// distances and barycentric weights `b1`, `b2` of `p1`, `p2` (meaningful in hit lanes).
#[derive(Clone, Copy)]
pub(crate) struct PacketHits {
    /// All bits of lane `i` set when ray `i` hits (a blend mask).
    pub hit: F8,
    /// Ray parameters of the hits (m for unit directions).
    pub t: F8,
    /// Barycentric weights of `p1`.
    pub b1: F8,
    /// Barycentric weights of `p2`.
    pub b2: F8,
}

/// Eight rays as lanes: origins and directions per axis, and `t_max`.
#[derive(Clone, Copy)]
pub(crate) struct PacketRays {
    pub origin: [F8; 3],
    pub dir: [F8; 3],
    pub t_max: F8,
}

impl PacketRays {
    /// The rays as lanes, or `None` when one of them is invalid ([`Ray::is_valid`]: a
    /// non-finite origin or direction, a zero direction, `t_max` not > 0).
    #[inline(always)]
    pub fn new(x8: Avx8, rays: &[Ray; PACKET_SIZE]) -> Option<Self> {
        let (lanes, valid) = Self::with_validity(x8, rays);
        (valid == 0xff).then_some(lanes)
    }

    /// The rays as lanes, and a mask with bit `i` set when ray `i` is valid
    /// ([`Ray::is_valid`], for eight rays in one set of 8-lane tests).
    #[inline(always)]
    pub fn with_validity(x8: Avx8, rays: &[Ray; PACKET_SIZE]) -> (Self, u32) {
        // Each ray's fields by value (`each_ref`), not `rays[i]`: no index checks.
        let rays = rays.each_ref();
        let origin = transpose(x8, rays.map(|r| r.origin.into()));
        let dir = transpose(x8, rays.map(|r| r.dir.into()));
        let t_max = pulp::cast(rays.map(|r| r.t_max));
        let infinity = x8.splat(f32::INFINITY);
        let zero = x8.zero();
        let mut valid = x8.gt(t_max, zero);
        for a in 0..3 {
            let finite = x8.and(
                x8.lt(x8.abs(origin[a]), infinity),
                x8.lt(x8.abs(dir[a]), infinity),
            );
            valid = x8.and(valid, finite);
        }
        let nonzero = x8.or(
            x8.or(x8.ne(dir[0], zero), x8.ne(dir[1], zero)),
            x8.ne(dir[2], zero),
        );
        (Self { origin, dir, t_max }, x8.bits(x8.and(valid, nonzero)))
    }
}

/// The x, y and z lanes of eight 3-vectors (SSE registers, the fourth lane ignored): a 4 × 4
/// transpose in each 128-bit half, rays 0–3 in the lower half and 4–7 in the upper.
#[inline(always)]
fn transpose(x8: Avx8, v: [core::arch::x86_64::__m128; PACKET_SIZE]) -> [F8; 3] {
    let avx = x8.0.avx;
    let (r04, r15) = (
        avx._mm256_set_m128(v[4], v[0]),
        avx._mm256_set_m128(v[5], v[1]),
    );
    let (r26, r37) = (
        avx._mm256_set_m128(v[6], v[2]),
        avx._mm256_set_m128(v[7], v[3]),
    );
    // Per half: x0 x1 y0 y1, z0 z1 · ·, x2 x3 y2 y3, z2 z3 · ·.
    let (xy01, zw01) = (
        avx._mm256_unpacklo_ps(r04, r15),
        avx._mm256_unpackhi_ps(r04, r15),
    );
    let (xy23, zw23) = (
        avx._mm256_unpacklo_ps(r26, r37),
        avx._mm256_unpackhi_ps(r26, r37),
    );
    [
        avx._mm256_shuffle_ps::<0b01_00_01_00>(xy01, xy23),
        avx._mm256_shuffle_ps::<0b11_10_11_10>(xy01, xy23),
        avx._mm256_shuffle_ps::<0b01_00_01_00>(zw01, zw23),
    ]
}

/// Per-ray data of the watertight test for eight rays with one axis permutation.
#[derive(Clone, Copy)]
pub(crate) struct WatertightPacket {
    origin: [F8; 3],
    /// The permutation `kx, ky, kz` the rays share.
    k: [usize; 3],
    /// Shear constants `Sx`, `Sy`, `Sz`, per lane.
    s: [F8; 3],
    v3: V3,
}

impl WatertightPacket {
    /// The packet's test data, or `None` when the rays' axis permutations differ. Each
    /// lane's `kz` and shear are [`shear`](super::triangle::shear)'s for its ray, computed with the same
    /// operations.
    #[inline(always)]
    pub fn new(v3: V3, rays: &PacketRays) -> Option<Self> {
        let x8 = Avx8(v3);
        let d = rays.dir;
        let (is_x, is_y) = dominant_axis8(x8, &d);
        let kz = match (x8.bits(is_x), x8.bits(is_y)) {
            (0xff, _) => 0,
            (0, 0xff) => 1,
            (0, 0) => 2,
            _ => return None,
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Swap to preserve the winding; the packet's rays share their direction signs.
        match x8.bits(x8.lt(d[kz], x8.zero())) {
            0xff => std::mem::swap(&mut kx, &mut ky),
            0 => {}
            _ => return None,
        }
        let sz = x8.div(x8.splat(1.0), d[kz]);
        Some(Self {
            origin: rays.origin,
            k: [kx, ky, kz],
            s: [x8.mul(d[kx], sz), x8.mul(d[ky], sz), sz],
            v3,
        })
    }

    /// The hits of triangle `lane` of `packet` with `0 < t < t_max` (per ray). Both faces
    /// are hit; degenerate (zero-area) triangles never are.
    #[inline(always)]
    pub fn intersect(&self, packet: &TrianglePacket, lane: usize, t_max: F8) -> Option<PacketHits> {
        let x8 = Avx8(self.v3);
        // Vertices relative to each origin, sheared (Listing 1, as in `intersect8`).
        let (ax, ay, az) = self.sheared(packet, 0, lane);
        let (bx, by, bz) = self.sheared(packet, 1, lane);
        let (cx, cy, cz) = self.sheared(packet, 2, lane);
        // 2-D edge functions (paper eq. 5).
        let mut u = x8.sub(x8.mul(cx, by), x8.mul(cy, bx));
        let mut v = x8.sub(x8.mul(ax, cy), x8.mul(ay, cx));
        let mut w = x8.sub(x8.mul(bx, ay), x8.mul(by, ax));
        let zero = x8.zero();
        let on_edge = x8.bits(x8.or(x8.or(x8.eq(u, zero), x8.eq(v, zero)), x8.eq(w, zero)));
        if on_edge != 0 {
            let mut uvw: [[f32; PACKET_SIZE]; 3] = [u, v, w].map(pulp::cast);
            edges_in_double(on_edge, [ax, ay, bx, by, cx, cy].map(pulp::cast), &mut uvw);
            [u, v, w] = uvw.map(pulp::cast);
        }
        let negative = x8.or(x8.or(x8.lt(u, zero), x8.lt(v, zero)), x8.lt(w, zero));
        let positive = x8.or(x8.or(x8.gt(u, zero), x8.gt(v, zero)), x8.gt(w, zero));
        let det = x8.add(x8.add(u, v), w);
        // Scaled hit distance (paper eq. 7), tested against (0, t_max·det) without dividing.
        let t_scaled = x8.add(x8.add(x8.mul(u, az), x8.mul(v, bz)), x8.mul(w, cz));
        let flip = x8.lt(det, zero);
        let ts = x8.select(t_scaled, x8.neg(t_scaled), flip);
        let ds = x8.select(det, x8.neg(det), flip);
        let accepted = x8.and(
            x8.and(x8.ne(det, zero), x8.gt(ts, zero)),
            x8.lt(ts, x8.mul(ds, t_max)),
        );
        let inside = x8.and_not(x8.and(negative, positive), accepted);
        if x8.bits(inside) == 0 {
            return None;
        }
        let rcp = x8.div(x8.splat(1.0), det);
        let t = x8.mul(t_scaled, rcp);
        let hit = x8.and(inside, x8.lt(t, t_max));
        (x8.bits(hit) != 0).then_some(PacketHits {
            hit,
            t,
            b1: x8.mul(v, rcp),
            b2: x8.mul(w, rcp),
        })
    }

    /// Vertex `vertex` of triangle `lane` relative to each ray's origin, sheared:
    /// `(A[kx] − Sx·A[kz], A[ky] − Sy·A[kz], Sz·A[kz])` (paper Listing 1).
    #[inline(always)]
    fn sheared(&self, packet: &TrianglePacket, vertex: usize, lane: usize) -> (F8, F8, F8) {
        let x8 = Avx8(self.v3);
        let [kx, ky, kz] = self.k;
        let [sx, sy, sz] = self.s;
        let x = x8.sub(
            x8.splat(packet.coordinate(vertex, kx, lane)),
            self.origin[kx],
        );
        let y = x8.sub(
            x8.splat(packet.coordinate(vertex, ky, lane)),
            self.origin[ky],
        );
        let z = x8.sub(
            x8.splat(packet.coordinate(vertex, kz, lane)),
            self.origin[kz],
        );
        (
            x8.sub(x, x8.mul(sx, z)),
            x8.sub(y, x8.mul(sy, z)),
            x8.mul(sz, z),
        )
    }
}
