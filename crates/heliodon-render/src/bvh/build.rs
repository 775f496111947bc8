//! Binned SAH construction.
//!
//! Top-down, splitting each node at the best of `BINS − 1` candidate planes on each of the
//! three axes, scored with the surface area heuristic (MacDonald & Booth 1990, "Heuristics
//! for ray tracing using space subdivision", The Visual Computer 6(3)); centroids are
//! binned as in Wald 2007, "On fast Construction of SAH-based Bounding Volume
//! Hierarchies" (IEEE Symposium on Interactive Ray Tracing, §3). Subtrees of more than
//! [`PARALLEL_MIN`] primitives are built in parallel with `rayon::join`.
//!
//! The binary tree is then collapsed into the 8-wide one by the SAH-optimal dynamic
//! programme of Ylitie, Karras & Laine 2017, "Efficient Incoherent Ray Traversal on GPUs
//! Through Compressed Wide BVHs" (High Performance Graphics, §4.1): each binary node knows
//! the least cost of its subtree as one to eight roots of a wide node's children, and
//! which of its descendants become children and which leaves. A greedy collapse (opening
//! the widest child until eight) leaves many nodes of two leaves at the bottom of the
//! tree, each a node test that holds little.

use glam::Vec3A;

use super::{Node, MAX_DEPTH, WIDTH};
use crate::geometry::Aabb;

/// Number of bins per axis.
const BINS: usize = 16;
/// Largest leaf.
pub(super) const MAX_LEAF: usize = 8;
const _: () = assert!(MAX_LEAF >= 2);
/// SAH cost of one 8-wide node's test relative to one packet test (eight triangles): about
/// as many instructions (the box test and the descent) and memory (four cache lines to a
/// packet's five). Measured on the bench's random rays: 0.6 and 1.6 were no faster.
const NODE_COST: f32 = 1.0;
/// Below this, subtrees are built on the current thread.
const PARALLEL_MIN: usize = 4096;
/// Beyond this depth nodes are split at the object median, so the tree depth stays below
/// `MEDIAN_DEPTH + 32` for up to 2³² primitives, within the traversal stack.
const MEDIAN_DEPTH: usize = MAX_DEPTH - 40;

#[derive(Clone, Copy)]
pub(super) struct PrimRef {
    min: Vec3A,
    max: Vec3A,
    index: u32,
}

impl PrimRef {
    fn centroid(&self) -> Vec3A {
        0.5 * (self.min + self.max)
    }
}

enum BuildNode {
    Leaf {
        bounds: Aabb,
        start: u32,
        count: u32,
    },
    Inner {
        bounds: Aabb,
        start: u32,
        count: u32,
        collapse: Collapse,
        children: Box<[BuildNode; 2]>,
    },
}

/// The collapse table of a binary inner node (Ylitie et al. 2017, §4.1): `cost[i]` is the
/// least SAH cost (in units of one packet test times surface area, m²) of its subtree as at
/// most `i` children of a wide node (`i` in 1..=8).
#[derive(Clone, Copy)]
struct Collapse {
    cost: [f32; WIDTH + 1],
    /// How the cost of `i` children is reached: 0 for one child (the node itself, as a
    /// leaf or a wide node), else the `j ≤ i` children its two children are spread over.
    spread: [u8; WIDTH + 1],
    /// Per `j` in 2..=8: the children of the spread given to the left child (the rest to
    /// the right).
    left_share: [u8; WIDTH + 1],
    /// Whether as one child the node is a leaf (its primitives tested together) rather
    /// than a wide node.
    as_leaf: bool,
}

impl Collapse {
    /// The table of an inner node of `count` primitives and box `bounds` over its two
    /// children (paper's eqs. 1–3): as one child, a leaf (at most [`MAX_LEAF`] primitives)
    /// or a wide node whose eight slots its children share; as `i` children, the best split
    /// of `i` between them, or fewer.
    fn new(bounds: &Aabb, count: usize, children: &[BuildNode; 2], lanes: usize) -> Self {
        let area = bounds.surface_area();
        let mut table = Self {
            cost: [f32::INFINITY; WIDTH + 1],
            spread: [0; WIDTH + 1],
            left_share: [0; WIDTH + 1],
            as_leaf: false,
        };
        // The least cost of the two children spread over `j` slots (`j − 1` splits).
        let mut spread_cost = [f32::INFINITY; WIDTH + 1];
        for (j, (best, share)) in spread_cost
            .iter_mut()
            .zip(&mut table.left_share)
            .enumerate()
            .skip(2)
        {
            for k in 1..j {
                let c = children[0].cost(k, lanes) + children[1].cost(j - k, lanes);
                if c < *best {
                    *best = c;
                    *share = k as u8;
                }
            }
        }
        let leaf = if count <= MAX_LEAF {
            area * packets(count, lanes)
        } else {
            f32::INFINITY
        };
        let node = area * NODE_COST + spread_cost[WIDTH];
        table.as_leaf = leaf <= node;
        table.cost[1] = leaf.min(node);
        for (i, &spread) in spread_cost.iter().enumerate().skip(2) {
            (table.cost[i], table.spread[i]) = if spread < table.cost[i - 1] {
                (spread, i as u8)
            } else {
                (table.cost[i - 1], table.spread[i - 1])
            };
        }
        table
    }
}

/// The flattened hierarchy.
pub(super) struct Built {
    /// 8-wide nodes, root at 0.
    pub nodes: Vec<Node>,
    /// Primitive order, each leaf padded with [`Bvh::PADDING`](super::Bvh::PADDING) to a
    /// multiple of the lane count.
    pub order: Vec<u32>,
    /// Bounds of all primitives, m.
    pub bounds: Aabb,
}

/// Builds the binary SAH tree, collapses it to 8-wide nodes (children of a node stored in
/// one node, root at 0) and lays the leaves out in depth-first order, each starting at a
/// multiple of `lanes`. Boxes that are empty or not finite are left out.
pub(super) fn build(bounds: &[Aabb], lanes: usize) -> Built {
    let mut refs: Vec<PrimRef> = bounds
        .iter()
        .enumerate()
        .filter(|(_, b)| !b.is_empty() && b.min.is_finite() && b.max.is_finite())
        .map(|(i, b)| PrimRef {
            min: b.min,
            max: b.max,
            index: i as u32,
        })
        .collect();
    if refs.is_empty() {
        return Built {
            nodes: Vec::new(),
            order: Vec::new(),
            bounds: Aabb::EMPTY,
        };
    }
    let root = build_node(&mut refs, 0, 0, lanes);
    let mut out = Built {
        nodes: vec![Node::EMPTY],
        order: Vec::with_capacity(refs.len() + refs.len() / 2),
        bounds: root.bounds(),
    };
    // A root leaf becomes the only child of a root node.
    match &root {
        BuildNode::Leaf { .. } => emit_children(&[&root], 0, &refs, lanes, &mut out),
        BuildNode::Inner {
            collapse, children, ..
        } => flatten(collapse, children, 0, &refs, lanes, &mut out),
    }
    out
}

impl BuildNode {
    fn bounds(&self) -> Aabb {
        match self {
            Self::Leaf { bounds, .. } | Self::Inner { bounds, .. } => *bounds,
        }
    }

    /// Least SAH cost of the subtree as at most `i ≥ 1` children of a wide node (a binary
    /// leaf is always one leaf).
    fn cost(&self, i: usize, lanes: usize) -> f32 {
        match self {
            Self::Leaf { bounds, count, .. } => {
                bounds.surface_area() * packets(*count as usize, lanes)
            }
            Self::Inner { collapse, .. } => collapse.cost[i],
        }
    }
}

/// Writes the 8-wide node at `slot` for a binary inner node with `collapse` and
/// `children`: the children of its least-cost collapse over eight slots.
fn flatten(
    collapse: &Collapse,
    children: &[BuildNode; 2],
    slot: usize,
    refs: &[PrimRef],
    lanes: usize,
    out: &mut Built,
) {
    let mut kids = Vec::with_capacity(WIDTH);
    let left = usize::from(collapse.left_share[WIDTH]);
    gather(&children[0], left, &mut kids);
    gather(&children[1], WIDTH - left, &mut kids);
    emit_children(&kids, slot, refs, lanes, out);
}

/// Appends the at most `i` wide-node children that stand for `node`'s subtree in its
/// least-cost collapse: the node itself, or those of its children.
fn gather<'a>(node: &'a BuildNode, i: usize, kids: &mut Vec<&'a BuildNode>) {
    match node {
        BuildNode::Inner {
            collapse, children, ..
        } if collapse.spread[i] != 0 => {
            let j = usize::from(collapse.spread[i]);
            let left = usize::from(collapse.left_share[j]);
            gather(&children[0], left, kids);
            gather(&children[1], j - left, kids);
        }
        _ => kids.push(node),
    }
}

/// Writes the children `kids` into the node at `slot`: leaves (binary leaves, and inner
/// nodes the collapse tests as one leaf) to the primitive order, inner nodes as new wide
/// nodes.
fn emit_children(
    kids: &[&BuildNode],
    slot: usize,
    refs: &[PrimRef],
    lanes: usize,
    out: &mut Built,
) {
    for (i, kid) in kids.iter().enumerate() {
        let (bounds, start, count) = match kid {
            BuildNode::Leaf {
                bounds,
                start,
                count,
            } => (bounds, *start, *count),
            BuildNode::Inner {
                bounds,
                start,
                count,
                collapse,
                ..
            } if collapse.as_leaf => (bounds, *start, *count),
            BuildNode::Inner {
                bounds,
                collapse,
                children,
                ..
            } => {
                let child = out.nodes.len();
                out.nodes.push(Node::EMPTY);
                out.nodes[slot].set_child(i, bounds, child as u32, 0);
                flatten(collapse, children, child, refs, lanes, out);
                continue;
            }
        };
        let first = out.order.len();
        let s = start as usize;
        out.order
            .extend(refs[s..s + count as usize].iter().map(|r| r.index));
        out.order
            .resize(out.order.len().div_ceil(lanes) * lanes, super::Bvh::PADDING);
        out.nodes[slot].set_child(i, bounds, first as u32, count);
    }
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: u32,
}

fn build_node(refs: &mut [PrimRef], offset: usize, depth: usize, lanes: usize) -> BuildNode {
    let n = refs.len();
    let mut bounds = Aabb::EMPTY;
    let mut cbounds = Aabb::EMPTY;
    for r in refs.iter() {
        bounds = bounds.union(Aabb {
            min: r.min,
            max: r.max,
        });
        cbounds = cbounds.grow(r.centroid());
    }
    let leaf = BuildNode::Leaf {
        bounds,
        start: offset as u32,
        count: n as u32,
    };
    // Binary leaves of up to one packet (or two primitives): splitting down to two gave the
    // collapse little (0.7 % fewer instructions a random ray on the bunnies) and took the
    // binary tree from 60 to 142 bytes a primitive (the 100 k bunny, measured).
    if n <= lanes.max(2) {
        return leaf;
    }
    let extent = cbounds.extent();
    let mid = if depth >= MEDIAN_DEPTH || extent.max_element() <= 0.0 {
        if n <= MAX_LEAF {
            return leaf;
        }
        median_split(refs, extent)
    } else {
        // Split down to a packet: the collapse chooses the leaves.
        match best_split(refs, &cbounds, lanes) {
            Some((axis, split)) => partition(refs, &cbounds, axis, split),
            None => median_split(refs, extent),
        }
    };
    let (left, right) = refs.split_at_mut(mid);
    let (l, r) = if n > PARALLEL_MIN {
        rayon::join(
            || build_node(left, offset, depth + 1, lanes),
            || build_node(right, offset + mid, depth + 1, lanes),
        )
    } else {
        (
            build_node(left, offset, depth + 1, lanes),
            build_node(right, offset + mid, depth + 1, lanes),
        )
    };
    let children = Box::new([l, r]);
    BuildNode::Inner {
        bounds,
        start: offset as u32,
        count: n as u32,
        collapse: Collapse::new(&bounds, n, &children, lanes),
        children,
    }
}

fn bin_of(c: f32, lo: f32, scale: f32) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

/// Cost of testing `n` primitives in packets of `lanes`: `⌈n / lanes⌉` packet tests (the
/// SAH leaf cost when primitives are intersected a packet at a time, as for the 4-triangle
/// leaves of Wald, Benthin & Boulos 2008, §3, here eight).
fn packets(n: usize, lanes: usize) -> f32 {
    n.div_ceil(lanes) as f32
}

/// The split `(axis, first bin of the right side)` of least SAH cost
/// `A_L ⌈N_L / lanes⌉ + A_R ⌈N_R / lanes⌉` (in packet tests times m²), if any.
fn best_split(refs: &[PrimRef], cbounds: &Aabb, lanes: usize) -> Option<(usize, usize)> {
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in 0..3 {
        let lo = cbounds.min[axis];
        let ext = cbounds.max[axis] - lo;
        if ext.is_nan() || ext <= 0.0 {
            continue;
        }
        let scale = BINS as f32 / ext;
        let mut bins = [Bin {
            bounds: Aabb::EMPTY,
            count: 0,
        }; BINS];
        for r in refs {
            let b = &mut bins[bin_of(r.centroid()[axis], lo, scale)];
            b.bounds = b.bounds.union(Aabb {
                min: r.min,
                max: r.max,
            });
            b.count += 1;
        }
        // Sweep from the right, then from the left.
        let mut right_area = [0.0f32; BINS];
        let mut acc = Aabb::EMPTY;
        for i in (1..BINS).rev() {
            acc = acc.union(bins[i].bounds);
            right_area[i] = acc.surface_area();
        }
        let mut left = Aabb::EMPTY;
        let mut left_count = 0u32;
        for split in 1..BINS {
            left = left.union(bins[split - 1].bounds);
            left_count += bins[split - 1].count;
            let right_count = refs.len() as u32 - left_count;
            if left_count == 0 || right_count == 0 {
                continue;
            }
            let cost = left.surface_area() * packets(left_count as usize, lanes)
                + right_area[split] * packets(right_count as usize, lanes);
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, split));
            }
        }
    }
    best.map(|(_, axis, split)| (axis, split))
}

fn partition(refs: &mut [PrimRef], cbounds: &Aabb, axis: usize, split: usize) -> usize {
    let lo = cbounds.min[axis];
    let scale = BINS as f32 / (cbounds.max[axis] - lo);
    let mut i = 0;
    let mut j = refs.len();
    while i < j {
        if bin_of(refs[i].centroid()[axis], lo, scale) < split {
            i += 1;
        } else {
            j -= 1;
            refs.swap(i, j);
        }
    }
    i
}

/// Splits at the median centroid along the widest axis (or by position when all centroids
/// coincide).
fn median_split(refs: &mut [PrimRef], extent: Vec3A) -> usize {
    let mid = refs.len() / 2;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    refs.select_nth_unstable_by(mid, |a, b| {
        a.centroid()[axis].total_cmp(&b.centroid()[axis])
    });
    mid
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64 (Steele, Lea & Flood 2014), uniform in [0, 1).
    fn uniform(state: &mut u64) -> f32 {
        *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }

    /// The SAH cost of the wide tree below node `i`: [`NODE_COST`] times each node's box
    /// area, plus each leaf's packets times its box area.
    fn wide_cost(nodes: &[Node], i: usize, lanes: usize) -> f32 {
        let node = &nodes[i];
        let mut bounds = Aabb::EMPTY;
        let mut cost = 0.0;
        for k in 0..WIDTH {
            let b = node.child_bounds(k);
            if b.is_empty() {
                continue;
            }
            bounds = bounds.union(b);
            cost += if node.count[k] > 0 {
                b.surface_area() * packets(node.count[k] as usize, lanes)
            } else {
                wide_cost(nodes, node.child[k] as usize, lanes)
            };
        }
        cost + NODE_COST * bounds.surface_area()
    }

    #[test]
    fn collapse_reaches_its_optimum_and_fills_nodes() {
        // Small boxes scattered in a unit cube, and a few long ones across it.
        let mut state = 3;
        let mut boxes: Vec<Aabb> = (0..3000)
            .map(|i| {
                let c = Vec3A::new(
                    uniform(&mut state),
                    uniform(&mut state),
                    uniform(&mut state),
                );
                let half = if i % 100 == 0 {
                    0.3
                } else {
                    0.004 + 0.01 * uniform(&mut state)
                };
                Aabb {
                    min: c - half,
                    max: c + half,
                }
            })
            .collect();
        boxes.push(Aabb {
            min: Vec3A::splat(0.5),
            max: Vec3A::splat(0.5),
        });
        for lanes in [1, 4] {
            let mut refs: Vec<PrimRef> = boxes
                .iter()
                .enumerate()
                .map(|(i, b)| PrimRef {
                    min: b.min,
                    max: b.max,
                    index: i as u32,
                })
                .collect();
            let root = build_node(&mut refs, 0, 0, lanes);
            let BuildNode::Inner { collapse, .. } = &root else {
                panic!("3001 boxes make an inner root");
            };
            let optimum = collapse.cost[1];
            let built = build(&boxes, lanes);
            // The tree written is the one the table costs (the root as a wide node: it has
            // more primitives than a leaf holds).
            let cost = wide_cost(&built.nodes, 0, lanes);
            assert!(
                (cost - optimum).abs() <= 1e-4 * optimum,
                "lanes {lanes}: {cost} vs {optimum}"
            );
            // Every leaf within MAX_LEAF, and nodes mostly full (the greedy collapse this
            // replaced gave the 3.7k bunny 379 nodes of 3.4 children on average, this one
            // 170 of 6.5); with single-primitive lanes small leaves cost less, and the
            // collapse keeps more of them apart.
            let used: Vec<usize> = built
                .nodes
                .iter()
                .map(|n| {
                    (0..WIDTH)
                        .filter(|&k| !n.child_bounds(k).is_empty())
                        .count()
                })
                .collect();
            let mean = used.iter().sum::<usize>() as f32 / used.len() as f32;
            let least = if lanes == 4 { 5.5 } else { 5.0 };
            assert!(mean > least, "lanes {lanes}: {mean} children per node");
            assert!(built
                .nodes
                .iter()
                .all(|n| n.count.iter().all(|&c| c as usize <= MAX_LEAF)));
        }
    }
}
