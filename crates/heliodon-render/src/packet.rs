//! The scene's packet queries ([`SceneGeometry::intersect_packet`],
//! [`SceneGeometry::occluded_packet`]) compiled for AVX2: `pulp`'s `vectorize` runs each
//! struct's `call` in a `#[target_feature]` function after its CPU check, with the
//! traversal and the triangle test inlined into it.

use std::cell::Cell;

use pulp::x86::V3;

use crate::bvh::isa::{Avx8, F8};
use crate::bvh::packet::PacketSlab;
use crate::bvh::{InterleavedStacks, SlabLanes};
use crate::geometry::ray_packet::{PacketHits, PacketRays, WatertightPacket};
use crate::geometry::triangle::{
    Avx2WatertightRay, PacketHit, WatertightLanes, WatertightRay, LANES,
};
use crate::{PacketOutput, Ray, SceneGeometry, PACKET_SIZE};

/// The packet's box and triangle test data and `t_max` lanes, or `None` when the rays
/// cannot be traced as one packet (one is invalid, or they differ in direction signs or
/// dominant axis).
#[inline(always)]
fn packet_setup(v3: V3, rays: &[Ray; PACKET_SIZE]) -> Option<(PacketSlab, WatertightPacket, F8)> {
    let lanes = PacketRays::new(Avx8(v3), rays)?;
    let slab = PacketSlab::new(Avx8(v3), &lanes)?;
    let watertight = WatertightPacket::new(v3, &lanes)?;
    Some((slab, watertight, lanes.t_max))
}

/// Traces a coherent packet through the triangle BVH ([`Bvh::traverse_packet`](crate::Bvh)),
/// testing each leaf's triangles one at a time against the eight rays, in slot order:
/// `on_hit(slot, hits, t_max)` takes a triangle's hits and lowers the `t_max` lanes of the
/// rays it hit. Returns the final `t_max` lanes.
#[inline(always)]
fn trace_coherent<const ANY_HIT: bool>(
    v3: V3,
    scene: &SceneGeometry,
    (slab, watertight, t_max): (PacketSlab, WatertightPacket, F8),
    mut on_hit: impl FnMut(usize, &PacketHits, &mut F8),
) -> F8 {
    let x8 = Avx8(v3);
    scene.triangle_bvh.traverse_packet::<ANY_HIT, _>(
        v3,
        &slab,
        t_max,
        #[inline(always)]
        |start, count, t_max: &mut F8| {
            for first in (start..start + count).step_by(LANES) {
                let packet = &scene.packets[first / LANES];
                for lane in 0..(start + count - first).min(LANES) {
                    if let Some(h) = watertight.intersect(packet, lane, *t_max) {
                        on_hit(first + lane, &h, t_max);
                        // An any-hit packet whose rays have all hit is done: the leaf's
                        // other triangles would be tested against no ray.
                        if ANY_HIT && x8.bits(x8.gt(*t_max, x8.zero())) == 0 {
                            return;
                        }
                    }
                }
            }
        },
    )
}

/// Traces eight rays that are not coherent through the triangle BVH, each on its own with
/// its own watertight test set up at its first leaf: interleaved
/// ([`Bvh::traverse_interleaved`](crate::Bvh)) on scenes larger than the cache
/// ([`SceneGeometry::interleave`]), otherwise one after another
/// ([`Bvh::traverse_each`](crate::Bvh)). `on_hit(ray, slot, hit)` is called for each hit
/// a ray accepts, and `finish(ray, t)` with each valid ray's last hit distance once it is
/// traced. Rays that are not valid are skipped.
#[inline(always)]
fn trace_incoherent<const ANY_HIT: bool>(
    v3: V3,
    scene: &SceneGeometry,
    rays: &[Ray; PACKET_SIZE],
    stacks: &mut InterleavedStacks,
    mut on_hit: impl FnMut(usize, usize, PacketHit),
    mut finish: impl FnMut(usize, Option<f32>),
) {
    let (packet, valid) = PacketRays::with_validity(Avx8(v3), rays);
    let frames = WatertightLanes::new(Avx8(v3), &packet);
    let mut wt: [Option<Avx2WatertightRay>; PACKET_SIZE] = [None; PACKET_SIZE];
    // The leaf test, written out in each call: only a closure in argument position can be
    // marked `#[inline(always)]`.
    macro_rules! leaf {
        () => {
            #[inline(always)]
            |i: usize, start: usize, count: usize, t_max: f32| {
                let w = wt[i].get_or_insert_with(|| Avx2WatertightRay {
                    ray: frames.ray(i),
                    x8: Avx8(v3),
                });
                scene.leaf_hit::<ANY_HIT>(w, start, count, t_max, &mut |k, h| on_hit(i, k, h))
            }
        };
    }
    let bvh = &scene.triangle_bvh;
    let lanes = SlabLanes::new(v3, &packet, valid);
    let skip = lanes.invalid;
    if scene.interleave {
        let found = bvh.traverse_interleaved::<ANY_HIT, _, _>(
            v3,
            rays,
            &lanes,
            stacks,
            leaf!(),
            #[inline(always)]
            |start| scene.leaf_lines(start),
        );
        for (i, t) in found.into_iter().enumerate() {
            if skip & (1 << i) == 0 {
                finish(i, t);
            }
        }
    } else {
        bvh.traverse_each::<ANY_HIT, _, _>(v3, rays, &lanes, leaf!(), finish);
    }
}

/// One ray traced through the triangle BVH ([`SceneGeometry`]'s `trace_triangles`) with
/// the AVX2 box and triangle tests: `on_hit(slot, hit)` is called for each hit accepted;
/// returns the last hit distance.
pub(crate) struct TraceTriangles<'a, const ANY_HIT: bool, F> {
    pub scene: &'a SceneGeometry,
    pub ray: &'a Ray,
    pub on_hit: F,
    pub v3: V3,
}

impl<const ANY_HIT: bool, F: FnMut(usize, PacketHit)> pulp::NullaryFnOnce
    for TraceTriangles<'_, ANY_HIT, F>
{
    type Output = Option<f32>;

    #[inline(always)]
    fn call(mut self) -> Option<f32> {
        let (scene, ray) = (self.scene, self.ray);
        // The shear of the watertight test is set up at the first leaf reached: most camera
        // rays of a framed object reach none.
        let mut wt: Option<Avx2WatertightRay> = None;
        scene.triangle_bvh.traverse_avx2::<ANY_HIT, _>(
            self.v3,
            ray,
            #[inline(always)]
            |start, count, t_max| {
                let wt = wt.get_or_insert_with(|| Avx2WatertightRay {
                    ray: WatertightRay::new(ray),
                    x8: Avx8(self.v3),
                });
                scene.leaf_hit::<ANY_HIT>(wt, start, count, t_max, &mut self.on_hit)
            },
        )
    }
}

/// The nearest (preliminary) hits of eight coherent rays, written to `hits` (in place: the array is large
/// to return through `vectorize`); `false` when the rays are not coherent (nothing
/// written).
pub(crate) struct Nearest<'a, H> {
    pub scene: &'a SceneGeometry,
    pub rays: &'a [Ray; PACKET_SIZE],
    pub hits: &'a mut [Option<H>; PACKET_SIZE],
    pub v3: V3,
}

impl<H: PacketOutput> pulp::NullaryFnOnce for Nearest<'_, H> {
    type Output = bool;

    #[inline(always)]
    fn call(self) -> bool {
        let Self {
            scene,
            rays,
            hits,
            v3,
        } = self;
        let x8 = Avx8(v3);
        let Some(setup) = packet_setup(v3, rays) else {
            return false;
        };
        // Per ray: the triangle slot hit, and its barycentrics.
        let mut slot = [usize::MAX; PACKET_SIZE];
        let mut b1 = x8.zero();
        let mut b2 = x8.zero();
        let t = trace_coherent::<false>(
            v3,
            scene,
            setup,
            #[inline(always)]
            |k, h, t_max| {
                *t_max = x8.select(*t_max, h.t, h.hit);
                b1 = x8.select(b1, h.b1, h.hit);
                b2 = x8.select(b2, h.b2, h.hit);
                let mut m = x8.bits(h.hit);
                while m != 0 {
                    let i = m.trailing_zeros() as usize;
                    m &= m - 1;
                    slot[i] = k;
                }
            },
        );
        let (t, b1, b2): ([f32; PACKET_SIZE], [f32; PACKET_SIZE], [f32; PACKET_SIZE]) =
            (pulp::cast(t), pulp::cast(b1), pulp::cast(b2));
        for (i, hit) in hits.iter_mut().enumerate() {
            let triangle = (slot[i] != usize::MAX).then_some((slot[i], t[i], b1[i], b2[i]));
            *hit = scene
                .nearest(&rays[i], triangle)
                .and_then(|h| H::from_preliminary(scene, &rays[i], h));
        }
        true
    }
}

/// Whether each of eight coherent rays is blocked.
pub(crate) struct Occluded<'a> {
    pub scene: &'a SceneGeometry,
    pub rays: &'a [Ray; PACKET_SIZE],
    pub v3: V3,
}

impl pulp::NullaryFnOnce for Occluded<'_> {
    type Output = Option<[bool; PACKET_SIZE]>;

    #[inline(always)]
    fn call(self) -> Self::Output {
        let Self { scene, rays, v3 } = self;
        let x8 = Avx8(v3);
        let setup = packet_setup(v3, rays)?;
        let done = x8.splat(f32::NEG_INFINITY);
        let t = trace_coherent::<true>(
            v3,
            scene,
            setup,
            #[inline(always)]
            |_, h, t_max| *t_max = x8.select(*t_max, done, h.hit),
        );
        // Rays still active (t_max > 0) found no triangle.
        let open = x8.bits(x8.gt(t, x8.zero()));
        let mut blocked = bools_of_bits(!open);
        if open != 0 && scene.has_spheres() {
            for (i, b) in blocked.iter_mut().enumerate() {
                if open & (1 << i) != 0 {
                    *b = scene.sphere_occludes(&rays[i]);
                }
            }
        }
        Some(blocked)
    }
}

/// Bit `i` of `mask` as element `i`, for the low eight bits: spread to byte `i` by a
/// multiply by 2⁰ + 2⁷ + 2¹⁴ + … + 2⁴² (which places bit `i` at bit 8i for bits 0–6, the
/// other products masked off) and a shift for bit 7, where a bool per bit took about 30
/// instructions a packet.
#[inline(always)]
fn bools_of_bits(mask: u32) -> [bool; PACKET_SIZE] {
    const _: () = assert!(PACKET_SIZE == 8);
    let low = (u64::from(mask & 0x7f) * 0x0000_0408_1020_4081) & 0x0001_0101_0101_0101;
    let spread = low | (u64::from(mask >> 7 & 1) << 56);
    spread.to_le_bytes().map(|byte| byte != 0)
}

/// The nearest (preliminary) hits of eight rays that are not coherent, written to `hits`
/// (traced as [`trace_incoherent`] traces them).
pub(crate) struct NearestIncoherent<'a, H> {
    pub scene: &'a SceneGeometry,
    pub rays: &'a [Ray; PACKET_SIZE],
    pub hits: &'a mut [Option<H>; PACKET_SIZE],
    /// For the interleaved traversal ([`crate::bvh::with_interleaved_stacks`]).
    pub stacks: &'a mut InterleavedStacks,
    pub v3: V3,
}

impl<H: PacketOutput> pulp::NullaryFnOnce for NearestIncoherent<'_, H> {
    type Output = ();

    #[inline(always)]
    fn call(self) {
        let Self {
            scene,
            rays,
            hits,
            stacks,
            v3,
        } = self;
        // Per ray: the triangle slot hit and its barycentrics (cells, as both the hit and
        // the finish closures reach them).
        let best: [Cell<Option<(usize, f32, f32)>>; PACKET_SIZE] = Default::default();
        *hits = [None; PACKET_SIZE];
        trace_incoherent::<false>(
            v3,
            scene,
            rays,
            stacks,
            #[inline(always)]
            |i, k, h| {
                scene.prefetch_triangle_id(v3, k);
                best[i].set(Some((k, h.b1, h.b2)));
            },
            #[inline(always)]
            |i, t| {
                let triangle = t.zip(best[i].get()).map(|(t, (k, b1, b2))| (k, t, b1, b2));
                hits[i] = scene
                    .nearest(&rays[i], triangle)
                    .and_then(|h| H::from_preliminary(scene, &rays[i], h));
            },
        );
    }
}

/// Whether each of eight rays that are not coherent is blocked (traced as
/// [`trace_incoherent`] traces them).
pub(crate) struct OccludedIncoherent<'a> {
    pub scene: &'a SceneGeometry,
    pub rays: &'a [Ray; PACKET_SIZE],
    /// As [`NearestIncoherent::stacks`].
    pub stacks: &'a mut InterleavedStacks,
    pub v3: V3,
}

impl pulp::NullaryFnOnce for OccludedIncoherent<'_> {
    type Output = [bool; PACKET_SIZE];

    #[inline(always)]
    fn call(self) -> Self::Output {
        let Self {
            scene,
            rays,
            stacks,
            v3,
        } = self;
        let mut blocked = [false; PACKET_SIZE];
        trace_incoherent::<true>(
            v3,
            scene,
            rays,
            stacks,
            |_, _, _| {},
            #[inline(always)]
            |i, t| blocked[i] = t.is_some() || scene.sphere_occludes(&rays[i]),
        );
        blocked
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bools_of_bits_spreads_every_mask() {
        for mask in 0..256u32 {
            let expected: [bool; PACKET_SIZE] = core::array::from_fn(|i| mask & (1 << i) != 0);
            assert_eq!(bools_of_bits(mask), expected, "{mask:#010b}");
            // Bits above the eighth are ignored.
            assert_eq!(bools_of_bits(mask | 0xffff_ff00), expected, "{mask:#010b}");
        }
    }
}
