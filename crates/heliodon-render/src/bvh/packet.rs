//! Traversal of eight coherent rays at once, one per 256-bit AVX lane (x86-64 with AVX2).
//!
//! Packet traversal (Wald, Slusallek, Benthin & Wagner 2001, "Interactive Rendering with
//! Coherent Ray Tracing", Computer Graphics Forum 20(3), §3.2) over the same 8-wide nodes
//! as single rays: the packet visits a node when any of its rays enters it, and each of the
//! node's children is tested against all eight rays in one set of 256-bit operations.
//! Rays that start near each other and point the same way (a camera's neighbouring
//! pixels, shadow rays towards one light) visit nearly the same nodes, so a node is
//! fetched and tested once for eight rays; incoherent rays would drag the packet through
//! the union of their paths, so callers only form packets of rays whose directions share
//! their signs (tested by [`PacketSlab::new`]). Mitsuba 3's `llvm` variants hand Embree
//! packets of eight the same way (`rtcIntersect8`).
//!
//! The box test is the single-ray one ([`super::Avx2SlabRay`]) with lanes for rays instead
//! of children, but for the far distances: scaled by Ize's factor at the end, as in his
//! eq. 7, where single rays fold the factor into the reciprocal direction
//! ([`super::far_inv_dir`]). Both are conservative, so both find every hit, and the hits
//! are the same; measuring with one reciprocal per axis keeps three registers free in the
//! packet's inner loop (folding made coherent any-hit packets 7 % slower).

use pulp::x86::V3;

use super::isa::{Avx8, F8};
use super::{
    safe_inv_dir8, Bvh, Node, StackEntry, INLINE_STACK, SLAB_FAR_SCALE, SMALL_STACK, WIDTH,
};
use crate::geometry::ray_packet::PacketRays;

/// Per-packet data of the slab test: origins and reciprocal directions per lane, and the
/// near plane of each axis, which the rays share.
#[derive(Clone, Copy)]
pub(crate) struct PacketSlab {
    origin: [F8; 3],
    inv_dir: [F8; 3],
    /// Per axis: index of the near plane (0 = minimum when the directions are ≥ 0).
    near: [usize; 3],
    /// Per axis: the smallest and largest origin and reciprocal direction of the rays, for
    /// [`PacketSlab::culled`].
    origin_range: [[f32; 2]; 3],
    inv_dir_range: [[f32; 2]; 3],
}

impl PacketSlab {
    /// The packet's slab data, or `None` when the rays' directions differ in sign on some
    /// axis (their near planes differ). The reciprocal directions are
    /// [`safe_inv_dir`](super::safe_inv_dir)'s, computed with the same operations.
    #[inline(always)]
    pub fn new(x8: Avx8, rays: &PacketRays) -> Option<Self> {
        let mut near = [0; 3];
        let mut inv_dir = [x8.zero(); 3];
        for a in 0..3 {
            inv_dir[a] = safe_inv_dir8(x8, rays.dir[a]);
            near[a] = match x8.bits(x8.lt(inv_dir[a], x8.zero())) {
                0 => 0,
                0xff => 1,
                _ => return None,
            };
        }
        let mut origin_range = [[0.0; 2]; 3];
        let mut inv_dir_range = [[0.0; 2]; 3];
        for a in 0..3 {
            (origin_range[a], inv_dir_range[a]) = x8.lane_ranges2(rays.origin[a], inv_dir[a]);
        }
        Some(Self {
            origin: rays.origin,
            inv_dir,
            near,
            origin_range,
            inv_dir_range,
        })
    }
}

impl PacketSlab {
    /// A bit mask of the children of `node` that some ray of the packet may enter within
    /// `[0, reach]` (the largest `t_max` of the rays), in one 8-wide test with the children
    /// in the lanes: the slab test on intervals, the packet's range of origins and of
    /// reciprocal directions per axis (the frustum test of Boulos et al. 2007, "Packet-based
    /// Whitted and Distribution Ray Tracing", Graphics Interface, §3, on interval
    /// arithmetic). Subtraction and multiplication round monotonically, so the corner
    /// products of the intervals bound every ray's own rounded distances: a child outside
    /// the mask is missed by every ray's own test, and is not tested ray by ray.
    #[inline(always)]
    fn culled(&self, x8: Avx8, node: &Node, reach: F8) -> (u32, [f32; WIDTH]) {
        let [nx, ny, nz] = self.near;
        let near = x8.max(
            x8.max(
                self.bounds(x8, node, 0, nx).0,
                self.bounds(x8, node, 1, ny).0,
            ),
            x8.max(self.bounds(x8, node, 2, nz).0, x8.zero()),
        );
        let far_planes = x8.min(
            x8.min(
                self.bounds(x8, node, 0, 1 - nx).1,
                self.bounds(x8, node, 1, 1 - ny).1,
            ),
            self.bounds(x8, node, 2, 1 - nz).1,
        );
        let far = x8.min(x8.mul(far_planes, x8.splat(SLAB_FAR_SCALE)), reach);
        (x8.bits(x8.le(near, far)), pulp::cast(near))
    }

    /// Lower and upper bounds on `(plane − origin) · (1 / direction)` over the packet's
    /// rays, per child of `node`, for its planes on `axis` and `side` (0 = minima).
    #[inline(always)]
    fn bounds(&self, x8: Avx8, node: &Node, axis: usize, side: usize) -> (F8, F8) {
        let plane: F8 = pulp::cast(node.planes[axis][side]);
        let [o_lo, o_hi] = self.origin_range[axis];
        let [i_lo, i_hi] = self.inv_dir_range[axis];
        let (o_lo, o_hi, i_lo, i_hi) = (
            x8.splat(o_lo),
            x8.splat(o_hi),
            x8.splat(i_lo),
            x8.splat(i_hi),
        );
        let (d_lo, d_hi) = (x8.sub(plane, o_hi), x8.sub(plane, o_lo));
        let (a, b) = (x8.mul(d_lo, i_lo), x8.mul(d_lo, i_hi));
        let (c, d) = (x8.mul(d_hi, i_lo), x8.mul(d_hi, i_hi));
        (
            x8.min(x8.min(a, b), x8.min(c, d)),
            x8.max(x8.max(a, b), x8.max(c, d)),
        )
    }

    /// The blend mask of the rays that enter child `i` of `node` within `[0, t_max]`: the
    /// single-ray test of [`super::Avx2SlabRay`] with the lanes for rays (the far
    /// distances scaled at the end, see the module's documentation).
    #[inline(always)]
    fn entered(&self, x8: Avx8, node: &Node, i: usize, t_max: F8) -> F8 {
        let [nx, ny, nz] = self.near;
        let x0 = self.distance(x8, node.planes[0][nx][i], 0);
        let y0 = self.distance(x8, node.planes[1][ny][i], 1);
        let z0 = self.distance(x8, node.planes[2][nz][i], 2);
        let x1 = self.distance(x8, node.planes[0][1 - nx][i], 0);
        let y1 = self.distance(x8, node.planes[1][1 - ny][i], 1);
        let z1 = self.distance(x8, node.planes[2][1 - nz][i], 2);
        let near = x8.max(x8.max(x0, y0), x8.max(z0, x8.zero()));
        let far = x8.min(
            x8.mul(x8.min(x8.min(x1, y1), z1), x8.splat(SLAB_FAR_SCALE)),
            t_max,
        );
        x8.le(near, far)
    }

    /// Each ray's distance to the plane at `plane` on `axis`, m.
    #[inline(always)]
    fn distance(&self, x8: Avx8, plane: f32, axis: usize) -> F8 {
        x8.mul(
            x8.sub(x8.splat(plane), self.origin[axis]),
            self.inv_dir[axis],
        )
    }
}

impl Bvh {
    /// Visits the leaves that any ray of the packet may reach before its `t_max` lane,
    /// nearest box first (by a lower bound on the rays' entry distances).
    ///
    /// `leaf(start, count, t_max)` tests the primitives at `start..start + count` of the
    /// primitive order against all eight rays and lowers the `t_max` lane of each ray it
    /// hits: to the hit distance for the nearest hit, or to −∞ with `ANY_HIT` (a ray is done
    /// at its first hit). Lanes whose `t_max` is not > 0 are inactive: give such a lane to
    /// a ray that should not be traced. Returns the final `t_max` lanes.
    #[inline(always)]
    pub(crate) fn traverse_packet<const ANY_HIT: bool, F>(
        &self,
        v3: V3,
        slab: &PacketSlab,
        t_max: F8,
        leaf: F,
    ) -> F8
    where
        F: FnMut(usize, usize, &mut F8),
    {
        if self.nodes.is_empty() {
            return t_max;
        }
        if self.stack_size <= SMALL_STACK {
            let mut stack = [StackEntry::ZERO; SMALL_STACK];
            self.traverse_packet_with::<ANY_HIT, F>(v3, slab, t_max, leaf, &mut stack)
        } else if self.stack_size <= INLINE_STACK {
            let mut stack = [StackEntry::ZERO; INLINE_STACK];
            self.traverse_packet_with::<ANY_HIT, F>(v3, slab, t_max, leaf, &mut stack)
        } else {
            let mut stack = vec![StackEntry::ZERO; self.stack_size];
            self.traverse_packet_with::<ANY_HIT, F>(v3, slab, t_max, leaf, &mut stack)
        }
    }

    /// [`Bvh::traverse_packet`] with a stack of at least `stack_size` entries. An entry
    /// keeps a lower bound on the entry distances of the rays into its box, and is skipped
    /// when no ray's `t_max` reaches past it (the farthest `t_max` of the packet).
    #[inline(always)]
    fn traverse_packet_with<const ANY_HIT: bool, F>(
        &self,
        v3: V3,
        slab: &PacketSlab,
        mut t_max: F8,
        mut leaf: F,
        stack: &mut [StackEntry],
    ) -> F8
    where
        F: FnMut(usize, usize, &mut F8),
    {
        let x8 = Avx8(v3);
        let mut reach = x8.max_lane(t_max);
        let mut sp = 0usize;
        let mut item = (0u32, 0u32);
        loop {
            if item.1 > 0 {
                leaf(item.0 as usize, item.1 as usize, &mut t_max);
                reach = x8.max_lane(t_max);
                if ANY_HIT && reach <= 0.0 {
                    return t_max;
                }
            } else {
                let node = &self.nodes[item.0 as usize];
                // Children entered by some ray, as (nearest entry distance, slot).
                let mut hits = [(0.0f32, 0usize); WIDTH];
                let mut n = 0;
                // The cull's lower bound on the rays' entry distances orders the children
                // and keys the stack (no ray enters before it).
                let (mut candidates, first_entry) = slab.culled(x8, node, x8.splat(reach));
                while candidates != 0 {
                    let i = candidates.trailing_zeros() as usize;
                    candidates &= candidates - 1;
                    if x8.bits(slab.entered(x8, node, i, t_max)) != 0 {
                        hits[n] = (first_entry[i], i);
                        n += 1;
                    }
                }
                if n > 0 {
                    // Nearest first: sort by entry distance (insertion sort). An any-hit
                    // packet too: its rays' blockers lie mostly in the nearest boxes (the
                    // bench's camera rays: 2–3 % fewer instructions and 3 % faster than
                    // in slot order).
                    for j in 1..n {
                        let h = hits[j];
                        let mut k = j;
                        while k > 0 && hits[k - 1].0 > h.0 {
                            hits[k] = hits[k - 1];
                            k -= 1;
                        }
                        hits[k] = h;
                    }
                    // Push all but the first, farthest first.
                    for &(t, slot) in hits[1..n].iter().rev() {
                        stack[sp] = StackEntry::new(node.child[slot], node.count[slot], t);
                        sp += 1;
                    }
                    let slot = hits[0].1;
                    item = (node.child[slot], node.count[slot]);
                    continue;
                }
            }
            // Pop the next entry that some ray still reaches in front of its closest hit.
            loop {
                if sp == 0 {
                    return t_max;
                }
                sp -= 1;
                let entry = stack[sp];
                if entry.t() < reach {
                    item = entry.item();
                    break;
                }
            }
        }
    }
}
