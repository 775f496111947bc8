//! Bounding volume hierarchy: binned-SAH build, collapsed to an 8-wide tree whose nodes
//! hold their eight child boxes as a structure of arrays, traversed with a stack in
//! front-to-back order.
//!
//! A [`Bvh`] indexes primitives by their bounding boxes only; the caller keeps the
//! primitives in [`Bvh::primitive_order`] so a leaf's range is contiguous in memory, and
//! supplies the leaf test as a closure at traversal time (monomorphised). Each leaf starts
//! at a multiple of the `lanes` given to [`Bvh::build`], so a caller can store a leaf's
//! primitives as packets of `lanes` and test a whole packet at once.
//!
//! Over triangles ([`Bvh::build_triangles`]) the binary tree also splits nodes by planes
//! where boxes would overlap much (spatial splits, `bvh/build.rs`).
//!
//! The binary SAH tree is collapsed into an 8-wide one (Wald, Benthin & Boulos 2008,
//! "Getting Rid of Packets – Efficient SIMD Single-Ray Traversal using Multi-branching
//! BVHs", IEEE Symposium on Interactive Ray Tracing, §3; eight wide as Embree's BVH8, Woop
//! et al. 2014): each node keeps the boxes of up to eight children as six 8-lane plane
//! arrays, so one ray meets eight boxes in one set of 256-bit AVX operations where the CPU
//! has AVX2 (chosen at run time, [`Isa`]), or two sets of 4-wide ones ([`glam::Vec4`],
//! SSE2 / NEON) otherwise, with the same results bit for bit. The near and far plane of
//! each axis are picked once per ray from the sign of its direction (Williams et al. 2005,
//! "An Efficient and Robust Ray–Box Intersection Algorithm", JGT 10(1), §3), and hit
//! children are visited nearest first; with AVX2 the descent into them has no branch on
//! how many were hit (a sorting network in one register). The structure is
//! immutable after the build and `Sync`: any number of threads may trace through one `Bvh`
//! at once.
//!
//! Eight rays at once (x86-64 with AVX2, [`crate::SceneGeometry::intersect_packet`]):
//! coherent ones traverse together, one per lane (`bvh/packet.rs`); incoherent ones each on
//! their own, visiting what they would visit alone, from slab data worked out for the eight
//! together (`SlabLanes`): one after another (`Bvh::traverse_each`), or on a tree larger
//! than the cache stepping in turn with prefetching (`Bvh::traverse_interleaved`).

mod build;
pub(crate) use build::max_references;
pub(crate) mod isa;
#[cfg(target_arch = "x86_64")]
pub(crate) mod packet;

pub use isa::Isa;

use glam::{Vec3A, Vec4};

use crate::geometry::{Aabb, Ray};

/// Deepest binary tree the build makes; the 8-wide tree is at most as deep.
const MAX_DEPTH: usize = 96;
/// Children per node.
pub(crate) const WIDTH: usize = 8;
/// Lanes of one half of a node's box test on 4-wide SIMD (SSE2 / NEON).
const HALF: usize = WIDTH / 2;
/// Traversal stack kept on the call stack; trees that may need more (deeper than 10
/// levels, which only degenerate inputs or many millions of triangles give) trace with a
/// heap stack instead.
const INLINE_STACK: usize = 71;
/// The stack of trees up to 7 levels deep (most scenes, up to a few 100 k triangles: the
/// SAH-optimal collapse makes the 100 k bunny 7 deep), so that zeroing it costs each ray
/// less than [`INLINE_STACK`].
const SMALL_STACK: usize = 50;
/// A traversal stack entry in 64 bits: the child index (low 32 bits), and the bits of the
/// entry distance (high 32 bits) with their [`COUNT_BITS`] lowest mantissa bits replaced by
/// the leaf count (0 for an inner node). Half the size of a `(u32, u32, f32)`, so the
/// stack each ray sets up costs half as much to clear. Dropping those bits rounds the
/// distance (≥ 0) down, so the pop's `t < t_max` test can only keep an entry the exact
/// distance would have culled, never cull one it needs.
#[derive(Clone, Copy)]
struct StackEntry(u64);

/// Mantissa bits of a [`StackEntry`]'s distance that hold the leaf count instead.
const COUNT_BITS: u32 = 4;
const COUNT_MASK: u32 = (1 << COUNT_BITS) - 1;
const _: () = assert!(build::MAX_LEAF as u32 <= COUNT_MASK);

impl StackEntry {
    const ZERO: Self = Self(0);

    #[inline(always)]
    fn new(child: u32, count: u32, t: f32) -> Self {
        let high = (t.to_bits() & !COUNT_MASK) | count;
        Self((u64::from(high) << 32) | u64::from(child))
    }

    /// `(child, count)`.
    #[inline(always)]
    fn item(self) -> (u32, u32) {
        (self.0 as u32, (self.0 >> 32) as u32 & COUNT_MASK)
    }

    /// The entry distance, rounded down.
    #[inline(always)]
    fn t(self) -> f32 {
        f32::from_bits((self.0 >> 32) as u32 & !COUNT_MASK)
    }
}

/// An 8-wide node: the boxes of its children as planes `planes[axis][0]` (minima) and
/// `planes[axis][1]` (maxima), lane `i` for child `i`, m (Embree's BVH8 layout: Woop et
/// al. 2014, "Embree: A Kernel Framework for Efficient CPU Ray Tracing", ACM TOG 33(4),
/// §4.1). Child `i` is an inner node at `child[i]` when `count[i] == 0`, or a leaf of
/// `count[i]` primitives starting at position `child[i]` of the primitive order. Unused
/// slots have an empty box (never hit). 256 bytes: four cache lines, the planes in three.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct Node {
    planes: [[[f32; WIDTH]; 2]; 3],
    child: [u32; WIDTH],
    count: [u32; WIDTH],
}

const _: () = assert!(std::mem::size_of::<Node>() == 256);

impl Node {
    const EMPTY: Self = Self {
        planes: [[[f32::INFINITY; WIDTH], [f32::NEG_INFINITY; WIDTH]]; 3],
        child: [0; WIDTH],
        count: [0; WIDTH],
    };

    /// Box of child slot `i` (empty for an unused slot).
    fn child_bounds(&self, i: usize) -> Aabb {
        let p = &self.planes;
        Aabb {
            min: Vec3A::new(p[0][0][i], p[1][0][i], p[2][0][i]),
            max: Vec3A::new(p[0][1][i], p[1][1][i], p[2][1][i]),
        }
    }

    fn set_child(&mut self, i: usize, b: &Aabb, child: u32, count: u32) {
        for axis in 0..3 {
            self.planes[axis][0][i] = b.min[axis];
            self.planes[axis][1][i] = b.max[axis];
        }
        self.child[i] = child;
        self.count[i] = count;
    }

    /// Lanes `HALF·h .. HALF·(h + 1)` of plane row `planes[axis][side]`.
    #[inline(always)]
    fn half(&self, axis: usize, side: usize, h: usize) -> Vec4 {
        Vec4::from_slice(&self.planes[axis][side][HALF * h..HALF * (h + 1)])
    }
}

/// `1 + 2γ₃` with `γₙ = nε / (1 − nε)`, ε = 2⁻²⁴: the factor that makes the far slab
/// distance conservative under f32 rounding (Ize 2013, "Robust BVH Ray Traversal", JCGT
/// 2(2), §3, eq. 7), so no box is culled that the exact ray would touch — otherwise the
/// watertight triangle test would be undone by the box test.
const SLAB_FAR_SCALE: f32 =
    1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// The reciprocal direction the far planes are measured with: [`safe_inv_dir`] scaled by
/// [`SLAB_FAR_SCALE`] once per ray, instead of each far distance once per node (a
/// multiplication off every node's chain of dependent operations). The far distance
/// `fl(fl(p − o) · fl(fl(1/d) · s))` has as many roundings, each within a factor 1 ± ε,
/// as Ize's `fl(fl(fl(p − o) · fl(1/d)) · s)`: the same bound, as conservative.
#[inline(always)]
pub(crate) fn far_inv_dir(inv_dir: Vec3A) -> Vec3A {
    inv_dir * SLAB_FAR_SCALE
}

/// The ray's test against the eight child boxes of a node, and the descent into them.
trait BoxTest: Copy {
    /// Tests the ray against the child boxes of `node` within `[0, t_max]`. When it enters
    /// any, pushes all but the nearest onto `stack` (farthest first, so the nearer pop
    /// first) and returns the nearest as `(child, count)`. The children are ordered by
    /// [`child_key`], the same on every instruction set, so every compilation visits the
    /// same leaves in the same order. An empty box (min = +∞, max = −∞) is never entered:
    /// its near plane distance is +∞ and its far one −∞ whatever the direction's sign.
    fn enter(
        &self,
        node: &Node,
        t_max: f32,
        stack: &mut [StackEntry],
        sp: &mut usize,
    ) -> Option<(u32, u32)>;

    /// [`BoxTest::enter`] for an any-hit query, where the order does not matter: the
    /// entered child in the lowest slot next, the others pushed from the highest slot
    /// down, with no sort (measured: as fast as nearest first on the bench's random rays,
    /// and 3 % faster than sorting on the 100k bunny).
    fn enter_any(
        &self,
        node: &Node,
        t_max: f32,
        stack: &mut [StackEntry],
        sp: &mut usize,
    ) -> Option<(u32, u32)>;
}

/// Per mask of entered children, their slots from the highest down, four bits each:
/// the lane order of [`Avx2SlabRay`]'s `enter_any`, a table instead of a sort.
#[cfg(target_arch = "x86_64")]
const DESCENDING_SLOTS: [u32; 1 << WIDTH] = {
    let mut table = [0u32; 1 << WIDTH];
    let mut mask = 0;
    while mask < 1 << WIDTH {
        let (mut packed, mut lane, mut slot) = (0u32, 0, WIDTH);
        while slot > 0 {
            slot -= 1;
            if mask & (1 << slot) != 0 {
                packed |= (slot as u32) << (4 * lane);
                lane += 1;
            }
        }
        table[mask] = packed;
        mask += 1;
    }
    table
};

/// The order in which a ray visits the children it enters: the bits of the entry distance
/// (≥ 0, so they order as the distances do) with the lowest three replaced by the slot, so
/// that entry distances within 8 ulp of each other order by slot. One key per child (the
/// slot breaks every tie), and one 32-bit integer, which AVX2 sorts eight at a time.
#[inline(always)]
fn child_key(near: f32, slot: usize) -> u32 {
    (near.to_bits() & !(WIDTH as u32 - 1)) | slot as u32
}

/// Per-ray data of the slab test (Kay & Kajiya 1986, "Ray tracing complex scenes",
/// SIGGRAPH; reciprocal direction and per-axis near/far plane choice from Williams et al.
/// 2005, §3), splatted over four lanes: a node is tested as two halves of four.
#[derive(Clone, Copy)]
struct SlabRay {
    origin: [Vec4; 3],
    inv_dir: [Vec4; 3],
    /// [`far_inv_dir`].
    far_inv_dir: [Vec4; 3],
    /// Per axis: index of the near plane (0 = minimum when the direction is ≥ 0).
    near: [usize; 3],
}

impl SlabRay {
    #[inline(always)]
    fn new(ray: &Ray) -> Self {
        let inv = safe_inv_dir(ray);
        let far = far_inv_dir(inv);
        let near = |a: usize| usize::from(inv[a] < 0.0);
        Self {
            origin: [0, 1, 2].map(|a| Vec4::splat(ray.origin[a])),
            inv_dir: [0, 1, 2].map(|a| Vec4::splat(inv[a])),
            far_inv_dir: [0, 1, 2].map(|a| Vec4::splat(far[a])),
            near: [near(0), near(1), near(2)],
        }
    }
}

/// The reciprocal of the ray's direction, 1/m. Zero components would give 0·∞ = NaN on a
/// slab plane through the origin; a tiny stand-in of the same sign keeps every product
/// finite or ±∞, never NaN.
#[inline(always)]
pub(crate) fn safe_inv_dir(ray: &Ray) -> Vec3A {
    let d = ray.dir;
    let tiny = Vec3A::splat(1e-30);
    Vec3A::select(d.abs().cmplt(tiny), tiny.copysign(d), d).recip()
}

/// [`safe_inv_dir`] of one axis of eight directions, with the same operations lane for lane.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn safe_inv_dir8(x8: isa::Avx8, d: isa::F8) -> isa::F8 {
    let tiny = x8.splat(1e-30);
    let safe = x8.select(d, x8.copysign(tiny, d), x8.lt(x8.abs(d), tiny));
    x8.div(x8.splat(1.0), safe)
}

impl SlabRay {
    /// The test of children `HALF·h .. HALF·(h + 1)`: their entry distances and the mask
    /// of those entered within `[0, t_max]` (a method, not a closure: the closure was not
    /// inlined, a call per half).
    #[inline(always)]
    fn half(&self, node: &Node, h: usize, t_max: f32) -> (u32, Vec4) {
        let t = |a: usize, side: usize, inv: &[Vec4; 3]| {
            (node.half(a, side, h) - self.origin[a]) * inv[a]
        };
        let [n0, n1, n2] = self.near;
        let (x0, y0, z0) = (
            t(0, n0, &self.inv_dir),
            t(1, n1, &self.inv_dir),
            t(2, n2, &self.inv_dir),
        );
        let (x1, y1, z1) = (
            t(0, 1 - n0, &self.far_inv_dir),
            t(1, 1 - n1, &self.far_inv_dir),
            t(2, 1 - n2, &self.far_inv_dir),
        );
        let near = x0.max(y0).max(z0.max(Vec4::ZERO));
        let far = x1.min(y1).min(z1).min(Vec4::splat(t_max));
        (near.cmple(far).bitmask(), near)
    }
}

impl SlabRay {
    /// Entry distances into the child boxes, and a bit mask of the children entered within
    /// `[0, t_max]`.
    #[inline(always)]
    fn hit(&self, node: &Node, t_max: f32) -> (u32, [f32; WIDTH]) {
        let mut near = [0.0; WIDTH];
        let (m0, n0) = self.half(node, 0, t_max);
        n0.write_to_slice(&mut near[..HALF]);
        // Children fill the slots from 0, so a node of at most four (the collapse leaves
        // many, above leaves) has an empty upper half, which no ray enters: skip it.
        if node.planes[0][0][HALF] == f32::INFINITY {
            return (m0, near);
        }
        let (m1, n1) = self.half(node, 1, t_max);
        n1.write_to_slice(&mut near[HALF..]);
        (m0 | (m1 << HALF), near)
    }
}

impl BoxTest for SlabRay {
    #[inline(always)]
    fn enter(
        &self,
        node: &Node,
        t_max: f32,
        stack: &mut [StackEntry],
        sp: &mut usize,
    ) -> Option<(u32, u32)> {
        let (mask, near) = self.hit(node, t_max);
        (mask != 0).then(|| descend(node, mask, &near, stack, sp))
    }

    #[inline(always)]
    fn enter_any(
        &self,
        node: &Node,
        t_max: f32,
        stack: &mut [StackEntry],
        sp: &mut usize,
    ) -> Option<(u32, u32)> {
        let (mask, near) = self.hit(node, t_max);
        if mask == 0 {
            return None;
        }
        let first = mask.trailing_zeros() as usize;
        for k in (first + 1..WIDTH).rev() {
            if mask & (1 << k) != 0 {
                stack[*sp] = StackEntry::new(node.child[k], node.count[k], near[k]);
                *sp += 1;
            }
        }
        Some((node.child[first], node.count[first]))
    }
}

/// The slab test of [`SlabRay`] on all eight children at once with 256-bit AVX
/// operations: the same IEEE single-precision operations in the same order (no FMA), so the
/// same masks and distances bit for bit.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx2SlabRay {
    origin: [core::arch::x86_64::__m256; 3],
    inv_dir: [core::arch::x86_64::__m256; 3],
    /// [`far_inv_dir`].
    far_inv_dir: [core::arch::x86_64::__m256; 3],
    /// Per axis: whether the near plane is the maximum (the direction is < 0); a `bool`,
    /// so that indexing a node's two planes with it needs no bounds check.
    near_is_max: [bool; 3],
    v3: pulp::x86::V3,
}

#[cfg(target_arch = "x86_64")]
impl Avx2SlabRay {
    #[inline(always)]
    fn new(ray: &Ray, v3: pulp::x86::V3) -> Self {
        let inv = safe_inv_dir(ray);
        // Written out, not `[0, 1, 2].map(..)`: that one is not inlined into the AVX2
        // function and costs two calls (each with a `vzeroupper`) per ray.
        let splat = |v: Vec3A| {
            let avx = v3.avx;
            [
                avx._mm256_set1_ps(v.x),
                avx._mm256_set1_ps(v.y),
                avx._mm256_set1_ps(v.z),
            ]
        };
        Self {
            origin: splat(ray.origin),
            inv_dir: splat(inv),
            far_inv_dir: splat(far_inv_dir(inv)),
            near_is_max: [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0],
            v3,
        }
    }
}

/// The slab test's per-ray data of eight rays, worked out together in 8-lane operations
/// (the same IEEE operations as [`Avx2SlabRay::new`], so the same values bit for bit) and
/// kept as lanes, from which each ray's [`Avx2SlabRay`] is splatted as it starts: its
/// division is then off the chain of operations that starts its traversal.
#[cfg(target_arch = "x86_64")]
pub(crate) struct SlabLanes {
    origin: [[f32; PACKET]; 3],
    inv_dir: [[f32; PACKET]; 3],
    far_inv_dir: [[f32; PACKET]; 3],
    /// Per axis: bit `i` set when ray `i`'s reciprocal direction is negative there.
    negative: [u32; 3],
    /// Bit `i` set when ray `i` is invalid ([`Ray::is_valid`]): it hits nothing.
    pub invalid: u32,
}

#[cfg(target_arch = "x86_64")]
impl SlabLanes {
    /// From the rays as lanes and the mask of those valid
    /// ([`PacketRays::with_validity`](crate::geometry::ray_packet::PacketRays)).
    #[inline(always)]
    pub fn new(
        v3: pulp::x86::V3,
        lanes: &crate::geometry::ray_packet::PacketRays,
        valid: u32,
    ) -> Self {
        let x8 = isa::Avx8(v3);
        let (mut inv_dir, mut far_inv_dir) = ([[0.0; PACKET]; 3], [[0.0; PACKET]; 3]);
        let mut negative = [0; 3];
        for a in 0..3 {
            // far_inv_dir's operation, lane for lane.
            let inv = safe_inv_dir8(x8, lanes.dir[a]);
            inv_dir[a] = pulp::cast(inv);
            far_inv_dir[a] = pulp::cast(x8.mul(inv, x8.splat(SLAB_FAR_SCALE)));
            negative[a] = x8.bits(x8.lt(inv, x8.zero()));
        }
        Self {
            origin: lanes.origin.map(pulp::cast),
            inv_dir,
            far_inv_dir,
            negative,
            invalid: !valid & ((1 << PACKET) - 1),
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl Avx2SlabRay {
    /// Ray `i`'s test data from the lanes of eight.
    #[inline(always)]
    fn from_lanes(lanes: &SlabLanes, i: usize, v3: pulp::x86::V3) -> Self {
        let i = i & (PACKET - 1);
        let avx = v3.avx;
        let splat = |rows: &[[f32; PACKET]; 3]| {
            [
                avx._mm256_set1_ps(rows[0][i]),
                avx._mm256_set1_ps(rows[1][i]),
                avx._mm256_set1_ps(rows[2][i]),
            ]
        };
        let negative = |a: usize| lanes.negative[a] & (1 << i) != 0;
        Self {
            origin: splat(&lanes.origin),
            inv_dir: splat(&lanes.inv_dir),
            far_inv_dir: splat(&lanes.far_inv_dir),
            near_is_max: [negative(0), negative(1), negative(2)],
            v3,
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl BoxTest for Avx2SlabRay {
    /// A descent without branches on how many children the ray enters (a branch the CPU
    /// mispredicts about every other node on incoherent rays): the children's
    /// [`child_key`]s are sorted farthest first in one register by a bitonic network
    /// (Batcher 1968, "Sorting networks and their applications", AFIPS SJCC; six
    /// compare-exchange steps of eight lanes), all eight stack entries are stored at once
    /// and the stack pointer moves past those of the entered children but the nearest,
    /// which a horizontal minimum finds at the same time.
    #[inline(always)]
    fn enter(
        &self,
        node: &Node,
        t_max: f32,
        stack: &mut [StackEntry],
        sp: &mut usize,
    ) -> Option<(u32, u32)> {
        use core::arch::x86_64::__m256i;
        let (avx, avx2) = (self.v3.avx, self.v3.avx2);
        let (mask, entered, near) = self.test(node, t_max);
        if mask == 0 {
            return None;
        }
        // child_key of every lane (near ≥ 0: the maximum with 0 in the test).
        let key = avx2._mm256_or_si256(
            avx2._mm256_and_si256(near, avx._mm256_set1_epi32(!(WIDTH as i32 - 1))),
            avx._mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        );
        let nearest = self.nearest(key, entered);
        // All keys farthest first, the children not entered last (−1, below every key).
        let mut sorted = avx2._mm256_or_si256(
            key,
            avx2._mm256_xor_si256(entered, avx._mm256_set1_epi32(-1)),
        );
        // One compare-exchange step: each lane meets its partner's key, and the lanes set
        // in `$larger` keep the larger of the two.
        macro_rules! exchange {
            ($v:expr, $partner:expr, $larger:literal) => {{
                let p = $partner;
                avx2._mm256_blend_epi32::<$larger>(
                    avx2._mm256_min_epi32($v, p),
                    avx2._mm256_max_epi32($v, p),
                )
            }};
        }
        let pairs = |v: __m256i| avx2._mm256_shuffle_epi32::<0b10_11_00_01>(v);
        let quads = |v: __m256i| avx2._mm256_shuffle_epi32::<0b01_00_11_10>(v);
        let halves = |v: __m256i| avx2._mm256_permute2x128_si256::<0x01>(v, v);
        // Runs of 2 alternately descending and ascending, then of 4, then all descending.
        sorted = exchange!(sorted, pairs(sorted), 0b1001_1001);
        sorted = exchange!(sorted, quads(sorted), 0b1100_0011);
        sorted = exchange!(sorted, pairs(sorted), 0b1010_0101);
        sorted = exchange!(sorted, halves(sorted), 0b0000_1111);
        sorted = exchange!(sorted, quads(sorted), 0b0011_0011);
        sorted = exchange!(sorted, pairs(sorted), 0b0101_0101);
        let slots = avx2._mm256_and_si256(sorted, avx._mm256_set1_epi32(WIDTH as i32 - 1));
        self.store_entries(node, slots, sorted, &mut stack[*sp..*sp + WIDTH]);
        *sp += mask.count_ones() as usize - 1;
        Some((node.child[nearest], node.count[nearest]))
    }

    /// With no sort: the lanes of the entered children but the first reordered by
    /// [`DESCENDING_SLOTS`], their entries stored at once as in [`BoxTest::enter`].
    #[inline(always)]
    fn enter_any(
        &self,
        node: &Node,
        t_max: f32,
        stack: &mut [StackEntry],
        sp: &mut usize,
    ) -> Option<(u32, u32)> {
        let (avx, avx2) = (self.v3.avx, self.v3.avx2);
        let (mask, _, near) = self.test(node, t_max);
        if mask == 0 {
            return None;
        }
        let first = mask.trailing_zeros() as usize;
        let rest = mask & (mask - 1);
        let slots = avx2._mm256_and_si256(
            avx2._mm256_srlv_epi32(
                avx._mm256_set1_epi32(DESCENDING_SLOTS[rest as usize & 0xff] as i32),
                avx._mm256_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28),
            ),
            avx._mm256_set1_epi32(WIDTH as i32 - 1),
        );
        let near = avx2._mm256_permutevar8x32_epi32(near, slots);
        self.store_entries(node, slots, near, &mut stack[*sp..*sp + WIDTH]);
        *sp += rest.count_ones() as usize;
        Some((node.child[first], node.count[first]))
    }
}

#[cfg(target_arch = "x86_64")]
impl Avx2SlabRay {
    /// The slab test of all eight children in one set of 256-bit operations: the mask of
    /// the children entered within `[0, t_max]`, the same as lanes of all ones, and the
    /// bits of the entry distances.
    #[inline(always)]
    fn test(
        &self,
        node: &Node,
        t_max: f32,
    ) -> (
        u32,
        core::arch::x86_64::__m256i,
        core::arch::x86_64::__m256i,
    ) {
        use core::arch::x86_64::{__m256, _CMP_LE_OQ};
        let avx = self.v3.avx;
        let slab = |a: usize| {
            let n = self.near_is_max[a];
            let t = |row: &[f32; WIDTH], inv: __m256| {
                let p: __m256 = pulp::cast(*row);
                avx._mm256_mul_ps(avx._mm256_sub_ps(p, self.origin[a]), inv)
            };
            (
                t(&node.planes[a][usize::from(n)], self.inv_dir[a]),
                t(&node.planes[a][usize::from(!n)], self.far_inv_dir[a]),
            )
        };
        let (x0, x1) = slab(0);
        let (y0, y1) = slab(1);
        let (z0, z1) = slab(2);
        let near = avx._mm256_max_ps(
            avx._mm256_max_ps(x0, y0),
            avx._mm256_max_ps(z0, avx._mm256_setzero_ps()),
        );
        let far = avx._mm256_min_ps(
            avx._mm256_min_ps(avx._mm256_min_ps(x1, y1), z1),
            avx._mm256_set1_ps(t_max),
        );
        let entered = avx._mm256_cmp_ps::<_CMP_LE_OQ>(near, far);
        let mask = avx._mm256_movemask_ps(entered) as u32;
        (
            mask,
            avx._mm256_castps_si256(entered),
            avx._mm256_castps_si256(near),
        )
    }

    /// The slot of the smallest of the `keys` in the `entered` lanes (at least one).
    #[inline(always)]
    fn nearest(
        &self,
        keys: core::arch::x86_64::__m256i,
        entered: core::arch::x86_64::__m256i,
    ) -> usize {
        let (avx, avx2) = (self.v3.avx, self.v3.avx2);
        // The others at i32::MAX, then three halving steps of minima.
        let mut least = avx2._mm256_blendv_epi8(avx._mm256_set1_epi32(i32::MAX), keys, entered);
        least = avx2._mm256_min_epi32(least, avx2._mm256_shuffle_epi32::<0b10_11_00_01>(least));
        least = avx2._mm256_min_epi32(least, avx2._mm256_shuffle_epi32::<0b01_00_11_10>(least));
        least = avx2._mm256_min_epi32(least, avx2._mm256_permute2x128_si256::<0x01>(least, least));
        (avx2._mm256_cvtsi256_si32(least) as usize) & (WIDTH - 1)
    }

    /// Writes the stack entries of the children in the lanes of `slots`, entered at the
    /// distance bits in `near` (lane for lane), to `entries`: StackEntry's layout, the
    /// child in the low half, the distance bits with the leaf count in their lowest four
    /// in the high.
    #[inline(always)]
    fn store_entries(
        &self,
        node: &Node,
        slots: core::arch::x86_64::__m256i,
        near: core::arch::x86_64::__m256i,
        entries: &mut [StackEntry],
    ) {
        let (avx, avx2) = (self.v3.avx, self.v3.avx2);
        let child = avx2._mm256_permutevar8x32_epi32(pulp::cast(node.child), slots);
        let count = avx2._mm256_permutevar8x32_epi32(pulp::cast(node.count), slots);
        let high = avx2._mm256_or_si256(
            avx2._mm256_and_si256(near, avx._mm256_set1_epi32(!(COUNT_MASK as i32))),
            count,
        );
        let low_pairs = avx2._mm256_unpacklo_epi32(child, high);
        let high_pairs = avx2._mm256_unpackhi_epi32(child, high);
        let first: [u64; 4] =
            pulp::cast(avx2._mm256_permute2x128_si256::<0x20>(low_pairs, high_pairs));
        let last: [u64; 4] =
            pulp::cast(avx2._mm256_permute2x128_si256::<0x31>(low_pairs, high_pairs));
        for (entry, bits) in entries.iter_mut().zip(first.into_iter().chain(last)) {
            *entry = StackEntry(bits);
        }
    }
}

/// A traversal run by `pulp`'s `vectorize` with AVX2 enabled: a struct with an
/// `#[inline(always)]` call, not a closure, so that the whole loop (and the leaf test) is
/// inlined into, and compiled for, the target-feature function.
#[cfg(target_arch = "x86_64")]
struct Avx2Query<'a, const ANY_HIT: bool, F> {
    bvh: &'a Bvh,
    ray: &'a Ray,
    leaf: F,
    v3: pulp::x86::V3,
}

#[cfg(target_arch = "x86_64")]
impl<const ANY_HIT: bool, F> pulp::NullaryFnOnce for Avx2Query<'_, ANY_HIT, F>
where
    F: FnMut(usize, usize, f32) -> Option<f32>,
{
    type Output = Option<f32>;

    #[inline(always)]
    fn call(self) -> Option<f32> {
        self.bvh
            .traverse_avx2::<ANY_HIT, F>(self.v3, self.ray, self.leaf)
    }
}

/// A bounding volume hierarchy over primitives given by their boxes.
#[derive(Debug, Clone, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
    bounds: Aabb,
    /// Most traversal stack entries a ray can need: `WIDTH − 1` per inner level, and one
    /// more, as the AVX2 descent stores the entries of all `WIDTH` children at once
    /// ([`Avx2SlabRay::enter`]).
    stack_size: usize,
    /// The instruction set the box tests run with.
    isa: Isa,
}

impl Bvh {
    /// Primitive-order entry of a padding slot.
    pub const PADDING: u32 = u32::MAX;

    /// Builds the hierarchy over the boxes (metres), with every leaf starting at a multiple
    /// of `lanes` (≥ 1) in the primitive order. Empty or non-finite boxes are left out
    /// (they appear in no leaf).
    pub fn build(bounds: &[Aabb], lanes: usize) -> Self {
        Self::from_built(build::build(bounds, lanes.max(1), None))
    }

    /// [`Bvh::build`] over triangles (vertices in metres), with spatial splits as well
    /// (Stich et al. 2009): where the boxes of a node's two halves would overlap much, as
    /// around long thin triangles, the node may instead be split by a plane, the triangles
    /// across it clipped into both halves. A triangle may then be in more than one leaf of
    /// [`Bvh::primitive_order`] (up to a quarter more entries in all, and once in a
    /// leaf); degenerate or non-finite ones are in none.
    pub fn build_triangles(triangles: &[[Vec3A; 3]], lanes: usize) -> Self {
        let bounds = build::triangle_bounds(triangles);
        Self::from_built(build::build(&bounds, lanes.max(1), Some(triangles)))
    }

    fn from_built(b: build::Built) -> Self {
        let mut bvh = Self {
            nodes: b.nodes,
            order: b.order,
            bounds: b.bounds,
            stack_size: 0,
            isa: Isa::detect(),
        };
        bvh.stack_size = bvh.depth() * (WIDTH - 1) + 1;
        bvh
    }

    /// Original indices of the primitives, in leaf order: store primitive
    /// `primitive_order()[k]` at position `k`. Positions that pad a leaf to the next
    /// multiple of `lanes` hold [`Bvh::PADDING`].
    pub fn primitive_order(&self) -> &[u32] {
        &self.order
    }

    /// Number of (8-wide) nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Bounds of everything in the hierarchy (empty when it is empty), m.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Depth of the deepest leaf, counting the leaf as a level (1 for a root whose children
    /// are all leaves, 0 when empty).
    pub fn depth(&self) -> usize {
        fn rec(nodes: &[Node], i: usize) -> usize {
            let n = &nodes[i];
            1 + (0..WIDTH)
                .filter(|&k| n.count[k] == 0 && !n.child_bounds(k).is_empty())
                .map(|k| rec(nodes, n.child[k] as usize))
                .max()
                .unwrap_or(0)
        }
        if self.nodes.is_empty() {
            0
        } else {
            rec(&self.nodes, 0)
        }
    }

    /// Visits the leaves the ray may reach before `t_max`, nearest box first.
    ///
    /// `leaf(start, count, t_max)` tests the `count` primitives at positions
    /// `start..start + count` of the primitive order (`start` a multiple of `lanes`) and
    /// returns the nearest hit distance within `(0, t_max)`, if any. With `ANY_HIT` the
    /// traversal stops at the first hit; otherwise `t_max` shrinks to each hit found.
    /// Returns the last accepted hit distance (the nearest, without `ANY_HIT`).
    #[inline(always)]
    pub fn traverse<const ANY_HIT: bool, F>(&self, ray: &Ray, leaf: F) -> Option<f32>
    where
        F: FnMut(usize, usize, f32) -> Option<f32>,
    {
        if self.nodes.is_empty() {
            return None;
        }
        match self.isa {
            Isa::Baseline => self.traverse_baseline::<ANY_HIT, _>(ray, leaf),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2(v3) => v3.vectorize(Avx2Query::<ANY_HIT, F> {
                bvh: self,
                ray,
                leaf,
                v3,
            }),
        }
    }

    /// [`Bvh::traverse`] with the baseline box test, whatever [`Bvh::isa`] is.
    #[inline(always)]
    pub(crate) fn traverse_baseline<const ANY_HIT: bool, F>(
        &self,
        ray: &Ray,
        leaf: F,
    ) -> Option<f32>
    where
        F: FnMut(usize, usize, f32) -> Option<f32>,
    {
        self.traverse_box::<ANY_HIT, _>(SlabRay::new(ray), ray.t_max, leaf)
    }

    /// [`Bvh::traverse`] with the AVX2 box test, for a caller compiled with AVX2 (inside
    /// `pulp`'s `vectorize`), so that its leaf test can be AVX2 code too.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) fn traverse_avx2<const ANY_HIT: bool, F>(
        &self,
        v3: pulp::x86::V3,
        ray: &Ray,
        leaf: F,
    ) -> Option<f32>
    where
        F: FnMut(usize, usize, f32) -> Option<f32>,
    {
        self.traverse_box::<ANY_HIT, _>(Avx2SlabRay::new(ray, v3), ray.t_max, leaf)
    }

    /// The instruction set the box tests run with ([`Isa::detect`] unless set).
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Runs the box tests with `isa` (e.g. [`Isa::Baseline`], to compare the two
    /// compilations of the traversal); the hits do not change.
    pub fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }

    /// [`Bvh::traverse`] with the box test `slab`: picks the stack.
    #[inline(always)]
    fn traverse_box<const ANY_HIT: bool, F>(
        &self,
        slab: impl BoxTest,
        t_max: f32,
        leaf: F,
    ) -> Option<f32>
    where
        F: FnMut(usize, usize, f32) -> Option<f32>,
    {
        if self.nodes.is_empty() {
            return None;
        }
        if self.stack_size <= SMALL_STACK {
            let mut stack = [StackEntry::ZERO; SMALL_STACK];
            self.traverse_with::<ANY_HIT, F>(slab, t_max, leaf, &mut stack)
        } else if self.stack_size <= INLINE_STACK {
            let mut stack = [StackEntry::ZERO; INLINE_STACK];
            self.traverse_with::<ANY_HIT, F>(slab, t_max, leaf, &mut stack)
        } else {
            let mut stack = vec![StackEntry::ZERO; self.stack_size];
            self.traverse_with::<ANY_HIT, F>(slab, t_max, leaf, &mut stack)
        }
    }

    /// [`Bvh::traverse`] of a non-empty tree with a stack of at least `stack_size` entries.
    #[inline(always)]
    fn traverse_with<const ANY_HIT: bool, F>(
        &self,
        slab: impl BoxTest,
        mut t_max: f32,
        mut leaf: F,
        stack: &mut [StackEntry],
    ) -> Option<f32>
    where
        F: FnMut(usize, usize, f32) -> Option<f32>,
    {
        let mut found = None;
        let mut sp = 0usize;
        let mut item = (0u32, 0u32);
        loop {
            if item.1 > 0 {
                if let Some(t) = leaf(item.0 as usize, item.1 as usize, t_max) {
                    found = Some(t);
                    if ANY_HIT {
                        return found;
                    }
                    t_max = t;
                }
            } else {
                let node = &self.nodes[item.0 as usize];
                let next = if ANY_HIT {
                    slab.enter_any(node, t_max, stack, &mut sp)
                } else {
                    slab.enter(node, t_max, stack, &mut sp)
                };
                if let Some(next) = next {
                    item = next;
                    continue;
                }
            }
            match pop::<ANY_HIT>(stack, &mut sp, t_max) {
                Some(next) => item = next,
                None => return found,
            }
        }
    }

    /// [`Bvh::traverse`] of eight rays one after another in the caller's AVX2 function,
    /// sharing one traversal stack: the same visits, hits and order as eight calls, without
    /// eight calls' entry into a target-feature function, set-up and zeroed stack (on the
    /// bench's random rays a sixth of a ray's instructions).
    ///
    /// `leaf(ray, start, count, t_max)` is [`Bvh::traverse`]'s leaf test for ray `ray`;
    /// `finish(ray, t)` takes each ray's last accepted hit distance as soon as its traversal
    /// ends (there the CPU's branch history still tells whether it hit, which a loop over
    /// the results afterwards mispredicts for every other ray). The rays' slab data come
    /// from `lanes`; rays it marks invalid are not traced.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) fn traverse_each<const ANY_HIT: bool, F, G>(
        &self,
        v3: pulp::x86::V3,
        rays: &[Ray; PACKET],
        lanes: &SlabLanes,
        leaf: F,
        finish: G,
    ) where
        F: FnMut(usize, usize, usize, f32) -> Option<f32>,
        G: FnMut(usize, Option<f32>),
    {
        if self.stack_size <= SMALL_STACK {
            let mut stack = [StackEntry::ZERO; SMALL_STACK];
            self.traverse_each_with::<ANY_HIT, F, G>(v3, rays, lanes, leaf, finish, &mut stack);
        } else if self.stack_size <= INLINE_STACK {
            let mut stack = [StackEntry::ZERO; INLINE_STACK];
            self.traverse_each_with::<ANY_HIT, F, G>(v3, rays, lanes, leaf, finish, &mut stack);
        } else {
            let mut stack = vec![StackEntry::ZERO; self.stack_size];
            self.traverse_each_with::<ANY_HIT, F, G>(v3, rays, lanes, leaf, finish, &mut stack);
        }
    }

    /// [`Bvh::traverse_each`] of a non-empty tree with a stack of at least `stack_size`
    /// entries.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn traverse_each_with<const ANY_HIT: bool, F, G>(
        &self,
        v3: pulp::x86::V3,
        rays: &[Ray; PACKET],
        lanes: &SlabLanes,
        mut leaf: F,
        mut finish: G,
        stack: &mut [StackEntry],
    ) where
        F: FnMut(usize, usize, usize, f32) -> Option<f32>,
        G: FnMut(usize, Option<f32>),
    {
        for (i, ray) in rays.iter().enumerate() {
            if lanes.invalid & (1 << i) == 0 {
                let found = if self.nodes.is_empty() {
                    None
                } else {
                    self.traverse_with::<ANY_HIT, _>(
                        Avx2SlabRay::from_lanes(lanes, i, v3),
                        ray.t_max,
                        #[inline(always)]
                        |s, c, t| leaf(i, s, c, t),
                        stack,
                    )
                };
                finish(i, found);
            }
        }
    }

    /// [`Bvh::traverse`] of eight rays at once, each on its own (the same visits, hits and
    /// order as eight calls), interleaved: each ray takes one step (a node or a leaf) in
    /// turn and asks the cache for what its next step reads (from `leaf_lines(start)` for
    /// a leaf). A ray that reaches a node or leaf not in cache waits for memory, hundreds of
    /// cycles on a large mesh; interleaved, the wait overlaps with the other rays' steps
    /// (memory-level parallelism, as a GPU gets from its many threads in flight), which
    /// incoherent rays need as a packet cannot share their nodes.
    ///
    /// `leaf(ray, start, count, t_max)` is [`Bvh::traverse`]'s leaf test for ray `ray`.
    /// Returns each ray's last accepted hit distance. The rays' slab data come from
    /// `lanes`; rays it marks invalid are not traced (`None`). Trees deeper than the small
    /// stack allows trace ray by ray.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) fn traverse_interleaved<const ANY_HIT: bool, F, P>(
        &self,
        v3: pulp::x86::V3,
        rays: &[Ray; PACKET],
        lanes: &SlabLanes,
        stacks: &mut InterleavedStacks,
        mut leaf: F,
        leaf_lines: P,
    ) -> [Option<f32>; PACKET]
    where
        F: FnMut(usize, usize, usize, f32) -> Option<f32>,
        P: Fn(usize) -> *const i8,
    {
        let mut found = [None; PACKET];
        if self.nodes.is_empty() {
            return found;
        }
        let skip = lanes.invalid;
        if self.stack_size > SMALL_STACK {
            for (i, ray) in rays.iter().enumerate() {
                if skip & (1 << i) == 0 {
                    let slab = Avx2SlabRay::from_lanes(lanes, i, v3);
                    found[i] = self
                        .traverse_box::<ANY_HIT, _>(slab, ray.t_max, |s, c, t| leaf(i, s, c, t));
                }
            }
            return found;
        }
        let new = |i: usize| Avx2SlabRay::from_lanes(lanes, i, v3);
        let slabs = [
            new(0),
            new(1),
            new(2),
            new(3),
            new(4),
            new(5),
            new(6),
            new(7),
        ];
        let mut t_max = rays.each_ref().map(|r| r.t_max);
        let stacks = &mut stacks.0;
        let mut sp = [0usize; PACKET];
        let mut item = [(0u32, 0u32); PACKET];
        let mut active = !skip & ((1 << PACKET) - 1);
        while active != 0 {
            let mut lanes = active;
            while lanes != 0 {
                // Masked to the packet, so that indexing its arrays needs no bounds checks.
                let i = lanes.trailing_zeros() as usize & (PACKET - 1);
                lanes &= lanes - 1;
                let (index, count) = item[i];
                let next = if count > 0 {
                    match leaf(i, index as usize, count as usize, t_max[i]) {
                        Some(t) if ANY_HIT => {
                            found[i] = Some(t);
                            None
                        }
                        Some(t) => {
                            found[i] = Some(t);
                            t_max[i] = t;
                            pop::<ANY_HIT>(&stacks[i], &mut sp[i], t_max[i])
                        }
                        None => pop::<ANY_HIT>(&stacks[i], &mut sp[i], t_max[i]),
                    }
                } else {
                    let node = &self.nodes[index as usize];
                    let (slab, stack, sp) = (&slabs[i], &mut stacks[i], &mut sp[i]);
                    if ANY_HIT {
                        slab.enter_any(node, t_max[i], stack, sp)
                    } else {
                        slab.enter(node, t_max[i], stack, sp)
                    }
                    .or_else(|| pop::<ANY_HIT>(stack, sp, t_max[i]))
                };
                match next {
                    Some(next) => {
                        item[i] = next;
                        // The next step's lines, a leaf's or a node's chosen without a
                        // branch: one on whether a ray's next item is a leaf, which the CPU
                        // mispredicts as the rays take turns, cost 3-8 % of the rays' rate.
                        let node_lines: *const i8 =
                            self.nodes.as_ptr().wrapping_add(next.0 as usize).cast();
                        prefetch_lines(
                            v3,
                            core::hint::select_unpredictable(
                                next.1 > 0,
                                leaf_lines(next.0 as usize),
                                node_lines,
                            ),
                        );
                    }
                    None => active &= !(1 << i),
                }
            }
        }
        found
    }
}

/// Asks the cache for the five lines from `lines` on (an address only, never read: a
/// prefetch does not fault): all of a leaf's first triangle packet (320 bytes, five whole
/// lines), or a node's four (256 bytes from a line's start) and the line after.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn prefetch_lines(v3: pulp::x86::V3, lines: *const i8) {
    use core::arch::x86_64::_MM_HINT_T0;
    const _: () = assert!(std::mem::size_of::<Node>() == 256 && std::mem::align_of::<Node>() == 64);
    // Written out: a loop over the offsets compiled to a loop of 7 instructions an offset.
    v3.sse._mm_prefetch::<_MM_HINT_T0>(lines);
    v3.sse._mm_prefetch::<_MM_HINT_T0>(lines.wrapping_add(64));
    v3.sse._mm_prefetch::<_MM_HINT_T0>(lines.wrapping_add(128));
    v3.sse._mm_prefetch::<_MM_HINT_T0>(lines.wrapping_add(192));
    v3.sse._mm_prefetch::<_MM_HINT_T0>(lines.wrapping_add(256));
}

/// Rays traced together by [`Bvh::traverse_interleaved`].
#[cfg(target_arch = "x86_64")]
const PACKET: usize = crate::PACKET_SIZE;

/// The traversal stacks of [`Bvh::traverse_interleaved`]'s eight rays.
#[cfg(target_arch = "x86_64")]
pub(crate) struct InterleavedStacks([[StackEntry; SMALL_STACK]; PACKET]);

#[cfg(target_arch = "x86_64")]
thread_local! {
    /// Each thread's [`InterleavedStacks`], kept from one packet to the next: fresh ones
    /// are 3.2 kB to zero for every eight interleaved rays (on the 100k bunny's random
    /// rays, a quarter of the instructions callgrind counts).
    static INTERLEAVED_STACKS: std::cell::RefCell<InterleavedStacks> =
        const { std::cell::RefCell::new(InterleavedStacks([[StackEntry::ZERO; SMALL_STACK]; PACKET])) };
}

/// Runs `f` with this thread's [`InterleavedStacks`] (fresh ones if they are in use, as
/// by a query made from inside a query's callback). What they hold from an earlier packet
/// is never read: a ray reads only the entries it pushed.
#[cfg(target_arch = "x86_64")]
pub(crate) fn with_interleaved_stacks<R>(f: impl FnOnce(&mut InterleavedStacks) -> R) -> R {
    INTERLEAVED_STACKS.with(|cell| match cell.try_borrow_mut() {
        Ok(mut stacks) => f(&mut stacks),
        Err(_) => f(&mut InterleavedStacks(
            [[StackEntry::ZERO; SMALL_STACK]; PACKET],
        )),
    })
}

/// The next item after a node whose children in `mask` (≠ 0) the ray enters at distances
/// `near`: the nearest by [`child_key`], with the others pushed farthest first.
#[inline(always)]
fn descend(
    node: &Node,
    mask: u32,
    near: &[f32; WIDTH],
    stack: &mut [StackEntry],
    sp: &mut usize,
) -> (u32, u32) {
    let a = mask.trailing_zeros() as usize;
    if mask & (mask - 1) == 0 {
        return (node.child[a], node.count[a]);
    }
    // Two to eight: sort their keys (insertion sort), push all but the nearest, farthest
    // first.
    let mut keys = [0u32; WIDTH];
    let mut n = 0;
    let mut m = mask;
    while m != 0 {
        let k = m.trailing_zeros() as usize;
        m &= m - 1;
        let key = child_key(near[k], k);
        let mut j = n;
        while j > 0 && keys[j - 1] > key {
            keys[j] = keys[j - 1];
            j -= 1;
        }
        keys[j] = key;
        n += 1;
    }
    let slot = |key: u32| key as usize & (WIDTH - 1);
    for &key in keys[1..n].iter().rev() {
        let k = slot(key);
        stack[*sp] = StackEntry::new(node.child[k], node.count[k], near[k]);
        *sp += 1;
    }
    let k = slot(keys[0]);
    (node.child[k], node.count[k])
}

/// Pops the next stack entry still in front of the closest hit (`t_max`), if any. An
/// any-hit query (`ANY_HIT`) pops the top entry untested: it ends at its first hit, so its
/// `t_max` never shrinks below an entry's distance, which was within it when pushed.
#[inline(always)]
fn pop<const ANY_HIT: bool>(
    stack: &[StackEntry],
    sp: &mut usize,
    t_max: f32,
) -> Option<(u32, u32)> {
    if ANY_HIT {
        *sp = sp.checked_sub(1)?;
        return Some(stack[*sp].item());
    }
    while *sp > 0 {
        *sp -= 1;
        let entry = stack[*sp];
        if entry.t() < t_max {
            return Some(entry.item());
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxes(n: usize) -> Vec<Aabb> {
        // Unit cubes on a line along x, 2 m apart.
        (0..n)
            .map(|i| {
                let c = Vec3A::new(2.0 * i as f32, 0.0, 0.0);
                Aabb {
                    min: c - 0.5,
                    max: c + 0.5,
                }
            })
            .collect()
    }

    /// Leaves as `(start, count, box)`.
    type Leaves = Vec<(u32, u32, Aabb)>;

    /// All leaves and inner children `(node, box)` of the tree.
    fn walk(bvh: &Bvh) -> (Leaves, Vec<(u32, Aabb)>) {
        let (mut leaves, mut inner) = (Vec::new(), Vec::new());
        for n in &bvh.nodes {
            for k in 0..WIDTH {
                let b = n.child_bounds(k);
                if b.is_empty() {
                    continue;
                }
                if n.count[k] > 0 {
                    leaves.push((n.child[k], n.count[k], b));
                } else {
                    inner.push((n.child[k], b));
                }
            }
        }
        (leaves, inner)
    }

    #[test]
    fn every_primitive_once_and_nodes_valid() {
        let b = boxes(1000);
        for lanes in [1, 4] {
            let bvh = Bvh::build(&b, lanes);
            let mut seen: Vec<u32> = bvh
                .primitive_order()
                .iter()
                .copied()
                .filter(|&i| i != Bvh::PADDING)
                .collect();
            seen.sort_unstable();
            assert_eq!(seen, (0..1000).collect::<Vec<u32>>());
            let contains =
                |outer: Aabb, o: Aabb| outer.min.cmple(o.min).all() && outer.max.cmpge(o.max).all();
            let (leaves, inner) = walk(&bvh);
            // Every leaf box contains its primitives, starts on a lane boundary and is
            // followed only by padding up to the next boundary.
            let mut total = 0;
            for (start, count, lb) in leaves {
                assert!(count as usize <= build::MAX_LEAF);
                assert_eq!(start as usize % lanes, 0);
                for k in start..start + count {
                    assert!(contains(lb, b[bvh.order[k as usize] as usize]));
                }
                let end = (start + count) as usize;
                let padded = end.div_ceil(lanes) * lanes;
                assert!(bvh.order[end..padded].iter().all(|&i| i == Bvh::PADDING));
                total += count;
            }
            assert_eq!(total, 1000);
            // Children fill each node's slots from 0 (the box test skips an empty upper
            // half on that promise).
            for n in &bvh.nodes {
                let used = (0..WIDTH)
                    .filter(|&k| !n.child_bounds(k).is_empty())
                    .count();
                assert!((0..WIDTH).all(|k| n.child_bounds(k).is_empty() == (k >= used)));
            }
            // Every inner child's box contains the boxes of its own children.
            for (i, cb) in inner {
                let n = &bvh.nodes[i as usize];
                for k in 0..WIDTH {
                    let g = n.child_bounds(k);
                    assert!(g.is_empty() || contains(cb, g));
                }
            }
            // Balanced enough: a binary SAH tree on equal boxes on a line is about
            // log2(1000/8) + small deep, and the 8-wide one about a third of that.
            assert!(bvh.depth() <= 5, "{}", bvh.depth());
            assert_eq!(bvh.bounds().min, Vec3A::splat(-0.5));
            assert_eq!(bvh.bounds().max, Vec3A::new(1998.5, 0.5, 0.5));
        }
    }

    #[test]
    fn traversal_finds_nearest_and_any() {
        let b = boxes(100);
        let bvh = Bvh::build(&b, 4);
        let order = bvh.primitive_order().to_vec();
        // A ray along +x from x = 10.7 (inside box 5's gap): first box entered is 6 at x = 11.5.
        let ray = Ray::infinite(Vec3A::new(10.7, 0.1, 0.0), Vec3A::X);
        let visits = std::cell::Cell::new(0);
        let mut leaf = |start: usize, count: usize, t_max: f32| {
            visits.set(visits.get() + 1);
            order[start..start + count]
                .iter()
                .map(|&i| 2.0 * i as f32 - 0.5 - 10.7)
                .filter(|&t| t > 0.0 && t < t_max)
                .min_by(f32::total_cmp)
        };
        let t = bvh.traverse::<false, _>(&ray, &mut leaf).unwrap();
        assert!((t - 0.8).abs() < 1e-5);
        // Front to back with culling: far fewer leaves than the 100 / 8 on the ray's path.
        assert!(visits.get() <= 3, "{}", visits.get());
        assert!(bvh.traverse::<true, _>(&ray, &mut leaf).is_some());
        // Backwards (−x) from the same point: box 5 is left at x = 10.5, t = 0.2.
        let back = Ray::infinite(Vec3A::new(10.7, 0.1, 0.0), -Vec3A::X);
        let mut back_leaf = |start: usize, count: usize, t_max: f32| {
            order[start..start + count]
                .iter()
                .map(|&i| 10.7 - (2.0 * i as f32 + 0.5))
                .filter(|&t| t > 0.0 && t < t_max)
                .min_by(f32::total_cmp)
        };
        let t = bvh.traverse::<false, _>(&back, &mut back_leaf).unwrap();
        assert!((t - 0.2).abs() < 1e-5);
        // Missing ray.
        let miss = Ray::infinite(Vec3A::new(0.0, 5.0, 0.0), Vec3A::X);
        assert!(bvh.traverse::<false, _>(&miss, &mut leaf).is_none());
        // Empty hierarchy.
        assert!(Bvh::build(&[], 4)
            .traverse::<false, _>(&ray, &mut leaf)
            .is_none());
    }

    #[test]
    fn stack_entries_keep_child_and_count_and_round_distances_down() {
        let mut rng = Rng(5);
        for i in 0..10_000u32 {
            let child = i.wrapping_mul(0x9e37_79b9);
            let count = i % (build::MAX_LEAF as u32 + 1);
            // Distances from 0 over many octaves, and the edge cases 0, tiny, huge and ∞.
            let t = match i {
                0 => 0.0,
                1 => f32::MIN_POSITIVE,
                2 => f32::MAX,
                3 => f32::INFINITY,
                _ => rng.f32() * 2f32.powi((i % 60) as i32 - 30),
            };
            let e = StackEntry::new(child, count, t);
            assert_eq!(e.item(), (child, count));
            // Rounded down by less than 2⁻¹⁹ relative (4 of 23 mantissa bits dropped).
            assert!(
                e.t() <= t && e.t() >= t * (1.0 - 2f32.powi(-19)),
                "{t} {}",
                e.t()
            );
        }
    }

    #[test]
    fn single_primitive_and_identical_boxes() {
        let one = Bvh::build(&boxes(1), 4);
        assert_eq!(one.depth(), 1);
        assert_eq!(
            one.primitive_order(),
            &[0, Bvh::PADDING, Bvh::PADDING, Bvh::PADDING]
        );
        // All centroids coincide: median splits keep leaves at most MAX_LEAF.
        let b = vec![
            Aabb {
                min: Vec3A::ZERO,
                max: Vec3A::ONE
            };
            100
        ];
        let bvh = Bvh::build(&b, 1);
        let (leaves, _) = walk(&bvh);
        assert!(leaves
            .iter()
            .all(|&(_, c, _)| c as usize <= build::MAX_LEAF));
        assert_eq!(bvh.primitive_order().len(), 100);
    }

    #[test]
    fn heap_stack_path_agrees() {
        // Trees deeper than about 21 levels need degenerate inputs; mark an ordinary tree
        // as needing more stack than the inline ones, so traversal takes the heap path (or
        // the 64-entry one), and compare with the small inline path on rays along ±x from every gap between the boxes.
        let b = boxes(200);
        let inline = Bvh::build(&b, 4);
        assert!(inline.stack_size <= SMALL_STACK);
        let mut heap = inline.clone();
        heap.stack_size = INLINE_STACK + 1;
        // And the middle (64-entry inline) stack.
        let mut mid = inline.clone();
        mid.stack_size = SMALL_STACK + 1;
        let order = inline.primitive_order().to_vec();
        for gap in 0..200 {
            let o = 2.0 * gap as f32 + 1.0;
            for d in [1.0f32, -1.0] {
                let ray = Ray::infinite(Vec3A::new(o, 0.0, 0.0), Vec3A::new(d, 0.0, 0.0));
                // Entry distance into box i along ±x.
                let leaf = |start: usize, count: usize, t_max: f32| {
                    order[start..start + count]
                        .iter()
                        .map(|&i| {
                            let bi = b[i as usize];
                            if d > 0.0 {
                                bi.min.x - o
                            } else {
                                o - bi.max.x
                            }
                        })
                        .filter(|&t| t > 0.0 && t < t_max)
                        .min_by(f32::total_cmp)
                };
                let t = inline.traverse::<false, _>(&ray, leaf);
                for isa in [Isa::Baseline, Isa::detect()] {
                    for tree in [&inline, &heap, &mid] {
                        let mut tree = tree.clone();
                        tree.set_isa(isa);
                        assert_eq!(tree.traverse::<false, _>(&ray, leaf), t, "{}", isa.name());
                    }
                }
                // A box 0.5 m away on both sides of each gap, except past the last box.
                let expect = d < 0.0 || gap < 199;
                assert_eq!(t.is_some(), expect, "gap {gap} dir {d}");
                if let Some(t) = t {
                    assert!((t - 0.5).abs() < 1e-4, "{t}");
                }
            }
        }
    }

    #[test]
    fn descents_push_the_entered_children_farthest_first() {
        // At every node of a tree of overlapping random boxes, for random rays and cut-offs:
        // the baseline descent and the AVX2 one (branch-free, sorting network) return the
        // nearest entered child by key and push the others farthest first, the same
        // entries on both; the any-hit descents go to the lowest slot and push the rest
        // from the highest down (AVX2: a table, no sort); entries below the stack pointer
        // stay as they were.
        let mut rng = Rng(41);
        let boxes: Vec<Aabb> = (0..600)
            .map(|_| {
                let c = 2.0 * rng.signed();
                let h = Vec3A::new(rng.f32(), rng.f32(), rng.f32()) * 0.4 + 0.01;
                Aabb {
                    min: c - h,
                    max: c + h,
                }
            })
            .collect();
        let bvh = Bvh::build(&boxes, 1);
        let below = StackEntry(0x1234_5678_9abc_def0);
        let mut entered_many = 0;
        for i in 0..400 {
            let origin = 3.0 * rng.signed();
            let ray = Ray::infinite(origin, 0.5 * rng.signed() - origin);
            let t_max = if i % 3 == 0 {
                5.0 * rng.f32()
            } else {
                f32::INFINITY
            };
            let baseline = SlabRay::new(&ray);
            for node in &bvh.nodes {
                let (mask, near) = baseline.hit(node, t_max);
                // The reference: entered children by key.
                let mut keys: Vec<u32> = (0..WIDTH)
                    .filter(|&k| mask & (1 << k) != 0)
                    .map(|k| child_key(near[k], k))
                    .collect();
                keys.sort_unstable();
                let slot = |key: u32| key as usize & (WIDTH - 1);
                let expect_next = keys
                    .first()
                    .map(|&k| (node.child[slot(k)], node.count[slot(k)]));
                let expect_pushed: Vec<(u32, u32)> = keys
                    .iter()
                    .skip(1)
                    .rev()
                    .map(|&k| (node.child[slot(k)], node.count[slot(k)]))
                    .collect();
                entered_many += usize::from(keys.len() > 2);
                let mut results = Vec::new();
                let mut check = |next: Option<(u32, u32)>, stack: &[StackEntry], sp: usize| {
                    assert_eq!(next, expect_next);
                    assert!(stack[..3].iter().all(|e| e.0 == below.0));
                    let pushed: Vec<(u32, u32)> = stack[3..sp].iter().map(|e| e.item()).collect();
                    if next.is_some() {
                        assert_eq!(pushed, expect_pushed);
                    }
                    results.push(stack[3..sp].iter().map(|e| e.0).collect::<Vec<_>>());
                };
                let mut stack = [below; 3 + WIDTH];
                let mut sp = 3;
                let next = baseline.enter(node, t_max, &mut stack, &mut sp);
                check(next, &stack, sp);
                #[cfg(target_arch = "x86_64")]
                if let Isa::Avx2(v3) = Isa::detect() {
                    let mut stack = [below; 3 + WIDTH];
                    let mut sp = 3;
                    let next = Avx2SlabRay::new(&ray, v3).enter(node, t_max, &mut stack, &mut sp);
                    check(next, &stack, sp);
                }
                // The very same entries, distances included.
                assert!(results.windows(2).all(|w| w[0] == w[1]));
                // Any hit: the lowest entered slot next, the others from the highest down,
                // each with its entry distance.
                let entered: Vec<usize> = (0..WIDTH).filter(|&k| mask & (1 << k) != 0).collect();
                let expect_next = entered.first().map(|&k| (node.child[k], node.count[k]));
                let expect_pushed: Vec<u64> = entered
                    .iter()
                    .skip(1)
                    .rev()
                    .map(|&k| StackEntry::new(node.child[k], node.count[k], near[k]).0)
                    .collect();
                let check_any = |next: Option<(u32, u32)>, stack: &[StackEntry], sp: usize| {
                    assert_eq!(next, expect_next);
                    assert!(stack[..3].iter().all(|e| e.0 == below.0));
                    let pushed: Vec<u64> = stack[3..sp].iter().map(|e| e.0).collect();
                    assert_eq!(pushed, expect_pushed);
                };
                let mut stack = [below; 3 + WIDTH];
                let mut sp = 3;
                let next = baseline.enter_any(node, t_max, &mut stack, &mut sp);
                check_any(next, &stack, sp);
                #[cfg(target_arch = "x86_64")]
                if let Isa::Avx2(v3) = Isa::detect() {
                    let mut stack = [below; 3 + WIDTH];
                    let mut sp = 3;
                    let slab = Avx2SlabRay::new(&ray, v3);
                    let next = slab.enter_any(node, t_max, &mut stack, &mut sp);
                    check_any(next, &stack, sp);
                }
            }
        }
        // Many nodes have several entered children to order.
        assert!(entered_many > 1000, "{entered_many}");
    }

    /// SplitMix64 (Steele, Lea & Flood 2014, OOPSLA), uniform in [0, 1).
    struct Rng(u64);

    impl Rng {
        fn f32(&mut self) -> f32 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
        }
        fn signed(&mut self) -> Vec3A {
            Vec3A::new(self.f32(), self.f32(), self.f32()) * 2.0 - 1.0
        }
    }

    /// A bumpy closed sphere (radius 1 ± 0.15 m, 40 × 24 quads) and 300 long thin
    /// triangles (slivers up to 3 m long) through and around it: a mesh whose boxes overlap
    /// much, as an architectural scene's do.
    fn test_mesh(rng: &mut Rng) -> crate::TriangleMesh {
        let (nu, nv) = (40u32, 24u32);
        let mut p = Vec::new();
        for j in 0..=nv {
            for i in 0..nu {
                let theta = std::f32::consts::PI * j as f32 / nv as f32;
                let phi = std::f32::consts::TAU * i as f32 / nu as f32;
                let r = 1.0 + 0.15 * (3.0 * phi).sin() * (5.0 * theta).cos();
                p.push(
                    r * Vec3A::new(
                        theta.sin() * phi.cos(),
                        theta.cos(),
                        theta.sin() * phi.sin(),
                    ),
                );
            }
        }
        let mut idx = Vec::new();
        for j in 0..nv {
            for i in 0..nu {
                let a = j * nu + i;
                let b = j * nu + (i + 1) % nu;
                idx.push([a, a + nu, b]);
                idx.push([b, a + nu, b + nu]);
            }
        }
        for _ in 0..300 {
            let c = 1.5 * rng.signed();
            let long = 1.5 * rng.signed();
            let thin = 0.01 * rng.signed();
            let k = p.len() as u32;
            p.extend([c - long, c + long, c + thin]);
            idx.push([k, k + 1, k + 2]);
        }
        crate::TriangleMesh::new(p, None, None, idx).expect("valid mesh")
    }

    /// The nearest hit of every triangle tested one by one with the same watertight test,
    /// `(t, primitives hit at exactly that t)`.
    fn exhaustive(mesh: &crate::TriangleMesh, ray: &Ray) -> Option<(f32, Vec<u32>)> {
        use crate::geometry::triangle::{PacketTest, TrianglePacket, WatertightRay};
        let wt = WatertightRay::new(ray);
        let mut best: Option<(f32, Vec<u32>)> = None;
        for i in 0..mesh.triangle_count() {
            let tri = mesh.triangle(i).expect("in range");
            let Some(h) = wt.intersect8(&TrianglePacket::new(&[tri]), 1, ray.t_max) else {
                continue;
            };
            match &mut best {
                Some((t, prims)) if h.t == *t => prims.push(i as u32),
                Some((t, _)) if h.t > *t => {}
                _ => best = Some((h.t, vec![i as u32])),
            }
        }
        best
    }

    #[test]
    fn scene_matches_exhaustive_search_on_random_rays() {
        // Every ray's nearest hit through the BVH is bit for bit the nearest of all
        // triangles tested one by one (same t, one of the triangles at that t); any-hit
        // agrees, also for the ray cut off at and just past that hit, so box culling
        // against a shrinking t_max never loses a hit. Origins inside and outside, aimed at
        // points around the sphere; a fifth of the directions axis-parallel or in an axis
        // plane (zero components take the slab test's infinities), a fifth with a finite
        // t_max.
        let mut rng = Rng(11);
        let mesh = test_mesh(&mut rng);
        let scene = crate::SceneGeometry::new(vec![crate::Shape::Mesh(mesh.clone())])
            .expect("scene builds");
        // The same scene traced with the baseline (two SSE2 halves per node) box test: it
        // must give the same hits bit for bit as the detected one (one AVX2 test per node
        // where the CPU has AVX2; the project's machines do, so the comparison is not
        // vacuous there).
        let mut baseline = scene.clone();
        baseline.set_isa(Isa::Baseline);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            assert!(matches!(scene.triangle_bvh.isa(), Isa::Avx2(_)));
        }
        let mut hits = 0;
        let n = 3000;
        for i in 0..n {
            let origin = 2.5 * rng.signed();
            let mut dir = 1.2 * rng.signed() - origin;
            if i % 5 == 1 {
                dir[i % 3] = 0.0;
                if i % 2 == 0 {
                    dir[(i + 1) % 3] = 0.0;
                }
            }
            if dir == Vec3A::ZERO {
                dir = Vec3A::Y;
            }
            let t_max = if i % 5 == 2 {
                2.0 * rng.f32()
            } else {
                f32::INFINITY
            };
            let ray = Ray::new(origin, dir, t_max);
            let reference = exhaustive(&mesh, &ray);
            let hit = scene.intersect(&ray);
            assert_eq!(baseline.intersect(&ray), hit, "ray {i}: baseline box test");
            assert_eq!(scene.occluded(&ray), reference.is_some(), "ray {i}");
            assert_eq!(baseline.occluded(&ray), reference.is_some(), "ray {i}");
            match (hit, reference) {
                (None, None) => {}
                (Some(h), Some((t, prims))) => {
                    hits += 1;
                    assert_eq!(h.t, t, "ray {i}");
                    assert!(
                        prims.contains(&h.primitive),
                        "ray {i}: {} not in {prims:?}",
                        h.primitive
                    );
                    // Cut off at, just past and a little past the hit: the BVH's any-hit
                    // answer is the exhaustive one's (the triangle test's own rounding
                    // decides at t itself).
                    for cut in [t, t.next_up(), t * (1.0 + 1e-6)] {
                        let short = Ray::new(origin, dir, cut);
                        let expect = exhaustive(&mesh, &short).is_some();
                        assert_eq!(scene.occluded(&short), expect, "ray {i} cut at {cut}");
                        assert_eq!(baseline.occluded(&short), expect, "ray {i} cut at {cut}");
                    }
                }
                (h, r) => panic!("ray {i}: BVH {h:?}, exhaustive {r:?}"),
            }
        }
        // Most rays start near the sphere and the slivers: a test that hits little tests little.
        assert!(hits > n / 3, "{hits} of {n}");
    }

    #[test]
    fn a_triangle_in_two_leaves_reports_its_first_slot() {
        // Spatial splits put some of the test mesh's slivers in more than one leaf; each
        // copy's packet id is the first slot holding the triangle, the one its hits report
        // whichever copy a ray meets first (so packets and single rays agree).
        use crate::geometry::triangle::LANES;
        let mut rng = Rng(5);
        let scene = crate::SceneGeometry::new(vec![crate::Shape::Mesh(test_mesh(&mut rng))])
            .expect("scene builds");
        let mut first = std::collections::HashMap::new();
        let mut copies = 0;
        for (k, &i) in scene.triangle_bvh.primitive_order().iter().enumerate() {
            if i == Bvh::PADDING {
                continue;
            }
            let f = *first.entry(i).or_insert(k);
            copies += usize::from(f != k);
            assert_eq!(
                scene.packets[k / LANES].id(k % LANES) as usize,
                f,
                "slot {k}"
            );
        }
        assert!(copies > 0, "no triangle in two leaves");
    }

    #[test]
    fn packets_match_single_rays() {
        // Eight rays at once give each ray's single-ray answer bit for bit: coherent packets
        // (a pinhole camera's 8 × 1 pixel rows and shadow rays from one point, traced as
        // packets where the CPU has AVX2), packets cut short at and past their hits, and
        // incoherent packets (which fall back to single rays); a sphere in the scene makes
        // the packet path hand over to the sphere hierarchy.
        let mut rng = Rng(23);
        let mesh = test_mesh(&mut rng);
        let sphere = crate::Sphere::new(Vec3A::new(0.3, 1.2, 0.4), 0.35).expect("valid sphere");
        for shapes in [
            vec![crate::Shape::Mesh(mesh.clone())],
            vec![crate::Shape::Mesh(mesh), crate::Shape::Sphere(sphere)],
        ] {
            let scene = crate::SceneGeometry::new(shapes).expect("scene builds");
            // Incoherent packets trace interleaved on large scenes only: force it here.
            assert!(!scene.interleave);
            let mut interleaved = scene.clone();
            interleaved.interleave = true;
            let mut packets = Vec::new();
            let eye = Vec3A::new(0.2, 0.4, 4.0);
            for y in 0..48 {
                for x0 in (0..48).step_by(8) {
                    packets.push(std::array::from_fn(|i| {
                        let u = (x0 + i) as f32 / 24.0 - 1.0;
                        let v = 1.0 - y as f32 / 24.0;
                        Ray::infinite(eye, Vec3A::new(0.8 * u, 0.8 * v, -1.0))
                    }));
                }
            }
            for _ in 0..200 {
                let o = 2.5 * rng.signed();
                let target = 0.5 * rng.signed();
                let spread = 0.05 * rng.f32();
                packets.push(std::array::from_fn(|_| {
                    Ray::new(o, target - o + spread * rng.signed(), 0.5 + 3.0 * rng.f32())
                }));
                packets.push(std::array::from_fn(|_| {
                    Ray::infinite(2.5 * rng.signed(), rng.signed())
                }));
            }
            // Invalid rays (zero direction, NaN origin, t_max 0) hit nothing, in coherent
            // and incoherent packets alike.
            for k in [0, packets.len() - 1] {
                let mut rays = packets[k];
                rays[2].dir = Vec3A::ZERO;
                rays[5].origin.x = f32::NAN;
                rays[6].t_max = 0.0;
                packets.push(rays);
            }
            let mut coherent = 0;
            let mut hits = 0;
            for rays in &packets {
                let single = rays.each_ref().map(|r| scene.intersect(r));
                assert_eq!(scene.intersect_packet(rays), single, "{rays:?}");
                assert_eq!(interleaved.intersect_packet(rays), single, "{rays:?}");
                // Preliminary hits: the same as one by one, and each completes to its hit.
                let preliminary = rays.each_ref().map(|r| scene.intersect_preliminary(r));
                assert_eq!(scene.intersect_packet_preliminary(rays), preliminary);
                assert_eq!(interleaved.intersect_packet_preliminary(rays), preliminary);
                for i in 0..crate::PACKET_SIZE {
                    let completed = preliminary[i].and_then(|p| scene.surface(&rays[i], &p));
                    assert_eq!(completed, single[i], "{:?}", rays[i]);
                }
                let blocked = rays.each_ref().map(|r| scene.occluded(r));
                assert_eq!(scene.occluded_packet(rays), blocked, "{rays:?}");
                assert_eq!(interleaved.occluded_packet(rays), blocked, "{rays:?}");
                hits += single.iter().flatten().count();
                // The same rays cut off at and just past each one's hit.
                let cut = std::array::from_fn(|i| {
                    let mut r = rays[i];
                    if let Some(h) = single[i] {
                        r.t_max = if i % 2 == 0 { h.t } else { h.t.next_up() };
                    }
                    r
                });
                let blocked = cut.each_ref().map(|r| scene.occluded(r));
                assert_eq!(scene.occluded_packet(&cut), blocked, "{cut:?}");
                assert_eq!(interleaved.occluded_packet(&cut), blocked, "{cut:?}");
                let dirs = rays.map(|r| r.dir);
                let same_signs = dirs
                    .iter()
                    .all(|d| (0..3).all(|a| (d[a] < 0.0) == (dirs[0][a] < 0.0)));
                coherent += usize::from(same_signs);
            }
            // Most packets are coherent, and they hit: the packet path is exercised.
            assert!(
                coherent > packets.len() / 2,
                "{coherent} of {}",
                packets.len()
            );
            assert!(hits > packets.len() * 2, "{hits}");
        }
    }
}
