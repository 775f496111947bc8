//! Binned SAH construction.
//!
//! Top-down, splitting each node at the best of `BINS − 1` candidate planes on each of the
//! three axes, scored with the surface area heuristic (MacDonald & Booth 1990, "Heuristics
//! for ray tracing using space subdivision", The Visual Computer 6(3)); centroids are
//! binned as in Wald 2007, "On fast Construction of SAH-based Bounding Volume
//! Hierarchies" (IEEE Symposium on Interactive Ray Tracing, §3). Subtrees of more than
//! [`PARALLEL_MIN`] primitives are built in parallel with `rayon::join`.
//!
//! Over triangles, a node may instead split by a plane (Stich, Friedrich & Dietrich 2009,
//! "Spatial Splits in Bounding Volume Hierarchies", High Performance Graphics: the SBVH,
//! as Embree's high-quality build, which Mitsuba 3 uses): where the two sides of the best
//! object split overlap by more than α of the root's area (§4.3), [`SPATIAL_BINS`] planes
//! per axis are tried too, each triangle clipped into the bins it spans; the cheaper
//! split wins, a triangle across its plane going to both sides as the boxes of its two
//! parts. The references added are capped at [`SPLIT_BUDGET`] of the triangles, shared
//! down the tree in proportion to the children's references, so the build stays
//! deterministic. Measured on the 100 k bunny: 5 % more references and 3.3× the build time
//! (about 50 → 176 ms for the whole scene, 2 threads), for no change in its ray rates; a
//! house with a pitched roof of big tilted triangles over the bunny traces 5 % faster, and
//! long beams across a scene 1.2–1.6× (see docs/render.md).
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
const NODE_COST: f64 = 1.0;
/// Spatial bins per axis.
const SPATIAL_BINS: usize = 16;
/// Overlap (relative to the root's area) an object split's two sides must have before a
/// spatial split is tried (Stich et al. 2009, §4.3: α = 10⁻⁵).
const SPATIAL_ALPHA: f64 = 1e-5;
/// References spatial splits may add, as a fraction of the primitives.
const SPLIT_BUDGET: f32 = 0.25;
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

    fn bounds(&self) -> Aabb {
        Aabb {
            min: self.min,
            max: self.max,
        }
    }
}

enum BuildNode {
    Leaf {
        bounds: Aabb,
        /// The primitives' indices.
        prims: Vec<u32>,
    },
    Inner {
        bounds: Aabb,
        collapse: Collapse,
        children: Box<[BuildNode; 2]>,
    },
}

/// The collapse table of a binary inner node (Ylitie et al. 2017, §4.1): `cost[i]` is the
/// least SAH cost (in units of one packet test times surface area, m²) of its subtree as at
/// most `i` children of a wide node (`i` in 1..=8).
#[derive(Clone, Copy)]
struct Collapse {
    cost: [f64; WIDTH + 1],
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
        let area = area(bounds);
        let mut table = Self {
            cost: [f64::INFINITY; WIDTH + 1],
            spread: [0; WIDTH + 1],
            left_share: [0; WIDTH + 1],
            as_leaf: false,
        };
        // The least cost of the two children spread over `j` slots (`j − 1` splits).
        let mut spread_cost = [f64::INFINITY; WIDTH + 1];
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
            f64::INFINITY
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

/// What the build needs besides the references: the lanes of a leaf packet, and for
/// triangles their vertices, which spatial splits clip.
struct Context<'a> {
    lanes: usize,
    triangles: Option<&'a [[Vec3A; 3]]>,
    /// Overlap of an object split's two boxes (m²) below which no spatial split is tried:
    /// α times the root's area, α = 10⁻⁵ (Stich et al. 2009, §4.3).
    min_overlap: f64,
}

/// Most leaf entries a build over `n` triangles makes: `n` and the spatial splits' budget.
pub(crate) fn max_references(n: usize) -> usize {
    n + (n as f32 * SPLIT_BUDGET) as usize
}

/// The boxes of triangles `[p0, p1, p2]`, m.
pub(super) fn triangle_bounds(triangles: &[[Vec3A; 3]]) -> Vec<Aabb> {
    triangles
        .iter()
        .map(|[a, b, c]| Aabb {
            min: a.min(*b).min(*c),
            max: a.max(*b).max(*c),
        })
        .collect()
}

/// Builds the binary SAH tree, collapses it to 8-wide nodes (children of a node stored in
/// one node, root at 0) and lays the leaves out in depth-first order, each starting at a
/// multiple of `lanes`. Boxes that are empty or not finite are left out. With `triangles`
/// (the primitives' vertices, one triangle per box), nodes may also split by a plane,
/// the triangles across it going to both sides (clipped), so a primitive may be in more
/// than one leaf.
pub(super) fn build(bounds: &[Aabb], lanes: usize, triangles: Option<&[[Vec3A; 3]]>) -> Built {
    let refs: Vec<PrimRef> = bounds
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
    let all = refs.iter().fold(Aabb::EMPTY, |b, r| b.union(r.bounds()));
    let ctx = Context {
        lanes,
        triangles,
        min_overlap: SPATIAL_ALPHA * area(&all),
    };
    let budget = if triangles.is_some() {
        max_references(refs.len()) - refs.len()
    } else {
        0
    };
    let n = refs.len();
    let root = build_node(refs, 0, budget, &ctx);
    let mut out = Built {
        nodes: vec![Node::EMPTY],
        order: Vec::with_capacity(n + n / 2),
        bounds: root.bounds(),
    };
    // A root leaf becomes the only child of a root node.
    match &root {
        BuildNode::Leaf { .. } => emit_children(&[&root], 0, lanes, &mut out),
        BuildNode::Inner {
            collapse, children, ..
        } => flatten(collapse, children, 0, lanes, &mut out),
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
    fn cost(&self, i: usize, lanes: usize) -> f64 {
        match self {
            Self::Leaf { bounds, prims } => area(bounds) * packets(prims.len(), lanes),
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
    lanes: usize,
    out: &mut Built,
) {
    let mut kids = Vec::with_capacity(WIDTH);
    let left = usize::from(collapse.left_share[WIDTH]);
    gather(&children[0], left, &mut kids);
    gather(&children[1], WIDTH - left, &mut kids);
    emit_children(&kids, slot, lanes, out);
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
fn emit_children(kids: &[&BuildNode], slot: usize, lanes: usize, out: &mut Built) {
    for (i, kid) in kids.iter().enumerate() {
        let first = out.order.len();
        let bounds = match kid {
            BuildNode::Leaf { bounds, prims } => {
                out.order.extend_from_slice(prims);
                bounds
            }
            BuildNode::Inner {
                bounds, collapse, ..
            } if collapse.as_leaf => {
                // Its primitives once each: one split across the subtree's planes is in
                // more than one of its leaves.
                let mut prims = Vec::with_capacity(MAX_LEAF);
                subtree_prims(kid, &mut prims);
                prims.sort_unstable();
                prims.dedup();
                out.order.extend_from_slice(&prims);
                bounds
            }
            BuildNode::Inner {
                bounds,
                collapse,
                children,
                ..
            } => {
                let child = out.nodes.len();
                out.nodes.push(Node::EMPTY);
                out.nodes[slot].set_child(i, bounds, child as u32, 0);
                flatten(collapse, children, child, lanes, out);
                continue;
            }
        };
        let count = (out.order.len() - first) as u32;
        out.order
            .resize(out.order.len().div_ceil(lanes) * lanes, super::Bvh::PADDING);
        out.nodes[slot].set_child(i, bounds, first as u32, count);
    }
}

/// Appends the primitives of every leaf below `node`.
fn subtree_prims(node: &BuildNode, out: &mut Vec<u32>) {
    match node {
        BuildNode::Leaf { prims, .. } => out.extend_from_slice(prims),
        BuildNode::Inner { children, .. } => {
            subtree_prims(&children[0], out);
            subtree_prims(&children[1], out);
        }
    }
}

/// The binary subtree over `refs`, at `depth`, allowed `budget` more references than it
/// has (made by spatial splits).
fn build_node(mut refs: Vec<PrimRef>, depth: usize, budget: usize, ctx: &Context) -> BuildNode {
    let lanes = ctx.lanes;
    let n = refs.len();
    let mut bounds = Aabb::EMPTY;
    let mut cbounds = Aabb::EMPTY;
    for r in &refs {
        bounds = bounds.union(r.bounds());
        cbounds = cbounds.grow(r.centroid());
    }
    let leaf = |refs: &[PrimRef]| BuildNode::Leaf {
        bounds,
        prims: refs.iter().map(|r| r.index).collect(),
    };
    // Binary leaves of up to one packet (or two primitives): splitting down to two gave the
    // collapse little (0.7 % fewer instructions a random ray on the bunnies) and took the
    // binary tree from 60 to 142 bytes a primitive (the 100 k bunny, measured).
    if n <= lanes.max(2) {
        return leaf(&refs);
    }
    let extent = cbounds.extent();
    let mut budget = budget;
    let right = if depth >= MEDIAN_DEPTH || extent.max_element() <= 0.0 {
        if n <= MAX_LEAF {
            return leaf(&refs);
        }
        median_split(&mut refs, extent)
    } else {
        // Split down to a packet: the collapse chooses the leaves.
        let object = best_split(&refs, &cbounds, lanes);
        let spatial = match ctx.triangles {
            Some(triangles)
                if budget > 0
                    && object
                        .as_ref()
                        .is_none_or(|o| o.overlap() > ctx.min_overlap) =>
            {
                best_spatial_split(&refs, &bounds, triangles, lanes)
                    .filter(|s| s.duplicates <= budget)
                    .filter(|s| object.as_ref().is_none_or(|o| s.cost < o.cost))
            }
            _ => None,
        };
        match (spatial, object) {
            (Some(split), object) => {
                let triangles = ctx.triangles.unwrap_or_default();
                let mut right = spatial_partition(&mut refs, &bounds, triangles, &split);
                if refs.is_empty() || right.is_empty() {
                    // Every piece on one side rounded empty: the references are the node's
                    // own, unclipped; split them by objects instead.
                    refs.append(&mut right);
                    match object {
                        Some(o) => {
                            let mid = partition(&mut refs, &cbounds, o.axis, o.bin);
                            refs.split_off(mid)
                        }
                        None => median_split(&mut refs, extent),
                    }
                } else {
                    budget = budget.saturating_sub(refs.len() + right.len() - n);
                    right
                }
            }
            (None, Some(split)) => {
                let mid = partition(&mut refs, &cbounds, split.axis, split.bin);
                refs.split_off(mid)
            }
            (None, None) => median_split(&mut refs, extent),
        }
    };
    let left = refs;
    // What is left of the budget, shared in proportion to the children's references.
    let left_budget = budget * left.len() / (left.len() + right.len());
    let right_budget = budget - left_budget;
    let (l, r) = if n > PARALLEL_MIN {
        rayon::join(
            || build_node(left, depth + 1, left_budget, ctx),
            || build_node(right, depth + 1, right_budget, ctx),
        )
    } else {
        (
            build_node(left, depth + 1, left_budget, ctx),
            build_node(right, depth + 1, right_budget, ctx),
        )
    };
    let children = Box::new([l, r]);
    BuildNode::Inner {
        bounds,
        // Its primitives, each once (each is in `refs` once, however its pieces spread
        // below), for the collapse's choice to test it as one leaf.
        collapse: Collapse::new(&bounds, n, &children, lanes),
        children,
    }
}

fn bin_of(c: f32, lo: f32, scale: f32) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

/// Surface area of `b`, m² (0 when empty), in f64: the SAH's areas and their sums stay
/// finite for any f32 box, where f32 overflows for extents beyond about 10¹⁹ m.
fn area(b: &Aabb) -> f64 {
    if b.is_empty() {
        return 0.0;
    }
    let [x, y, z] = [0, 1, 2].map(|a| f64::from(b.max[a]) - f64::from(b.min[a]));
    2.0 * (x * y + y * z + z * x)
}

/// Cost of testing `n` primitives in packets of `lanes`: `⌈n / lanes⌉` packet tests (the
/// SAH leaf cost when primitives are intersected a packet at a time, as for the 4-triangle
/// leaves of Wald, Benthin & Boulos 2008, §3, here eight).
fn packets(n: usize, lanes: usize) -> f64 {
    n.div_ceil(lanes) as f64
}

/// The best plane of one axis's bins: the one of least SAH cost
/// `A_L ⌈N_L / lanes⌉ + A_R ⌈N_R / lanes⌉` (packet tests times m²), where the references
/// left of the plane between bins `bin − 1` and `bin` are those that enter a bin below it
/// (`entries`) and those right of it those that leave a bin above it (`exits`), of `total`.
struct Sweep {
    cost: f64,
    bin: usize,
    left: Aabb,
    right: Aabb,
    left_count: usize,
    right_count: usize,
}

fn sweep<const N: usize>(
    boxes: &[Aabb; N],
    entries: &[u32; N],
    exits: &[u32; N],
    total: usize,
    lanes: usize,
) -> Option<Sweep> {
    // The boxes right of each plane, swept from the right; then the planes from the left.
    let mut right = [Aabb::EMPTY; N];
    let mut acc = Aabb::EMPTY;
    for i in (1..N).rev() {
        acc = acc.union(boxes[i]);
        right[i] = acc;
    }
    let mut best: Option<Sweep> = None;
    let (mut left, mut left_count, mut right_count) = (Aabb::EMPTY, 0, total);
    for bin in 1..N {
        left = left.union(boxes[bin - 1]);
        left_count += entries[bin - 1] as usize;
        right_count -= exits[bin - 1] as usize;
        if left_count == 0 || right_count == 0 {
            continue;
        }
        let cost = area(&left) * packets(left_count, lanes)
            + area(&right[bin]) * packets(right_count, lanes);
        if best.as_ref().is_none_or(|b| cost < b.cost) {
            best = Some(Sweep {
                cost,
                bin,
                left,
                right: right[bin],
                left_count,
                right_count,
            });
        }
    }
    best
}

/// An object split: the references whose centroids fall in bins below `bin` of `axis`
/// (of [`BINS`] over the centroids' box) go left.
struct ObjectSplit {
    /// SAH cost, packet tests times m².
    cost: f64,
    axis: usize,
    bin: usize,
    left: Aabb,
    right: Aabb,
}

impl ObjectSplit {
    /// Area where the two sides' boxes overlap, m²: what a spatial split could save.
    fn overlap(&self) -> f64 {
        area(&Aabb {
            min: self.left.min.max(self.right.min),
            max: self.left.max.min(self.right.max),
        })
    }
}

/// The object split of least SAH cost ([`sweep`]) over the three axes, if any.
fn best_split(refs: &[PrimRef], cbounds: &Aabb, lanes: usize) -> Option<ObjectSplit> {
    let mut best: Option<ObjectSplit> = None;
    for axis in 0..3 {
        let lo = cbounds.min[axis];
        let ext = cbounds.max[axis] - lo;
        if ext.is_nan() || ext <= 0.0 {
            continue;
        }
        let scale = BINS as f32 / ext;
        let mut boxes = [Aabb::EMPTY; BINS];
        let mut counts = [0u32; BINS];
        for r in refs {
            let bin = bin_of(r.centroid()[axis], lo, scale);
            boxes[bin] = boxes[bin].union(r.bounds());
            counts[bin] += 1;
        }
        // Each reference enters and leaves the bin of its centroid.
        if let Some(s) = sweep(&boxes, &counts, &counts, refs.len(), lanes) {
            if best.as_ref().is_none_or(|b| s.cost < b.cost) {
                best = Some(ObjectSplit {
                    cost: s.cost,
                    axis,
                    bin: s.bin,
                    left: s.left,
                    right: s.right,
                });
            }
        }
    }
    best
}

/// A spatial split (Stich, Friedrich & Dietrich 2009, "Spatial Splits in Bounding Volume
/// Hierarchies", High Performance Graphics, §4): the plane at `bin` of [`SPATIAL_BINS`]
/// over the node's box on `axis`; references wholly below it go left, wholly above go
/// right, and those across it are clipped into both.
struct SpatialSplit {
    /// SAH cost, packet tests times m².
    cost: f64,
    axis: usize,
    bin: usize,
    /// References it adds (those across the plane).
    duplicates: usize,
}

/// Lane masks of the three axes.
const AXES: [glam::BVec3A; 3] = [
    glam::BVec3A::new(true, false, false),
    glam::BVec3A::new(false, true, false),
    glam::BVec3A::new(false, false, true),
];

/// The spatial bin of coordinate `c` over `[lo, lo + BINS / scale]`.
fn spatial_bin(c: f32, lo: f32, scale: f32) -> usize {
    (((c - lo) * scale).max(0.0) as usize).min(SPATIAL_BINS - 1)
}

/// The plane between spatial bins `bin − 1` and `bin` of `[lo, hi]`, m.
fn spatial_plane(lo: f32, hi: f32, bin: usize) -> f32 {
    if bin >= SPATIAL_BINS {
        hi
    } else {
        lo + (hi - lo) * (bin as f32 / SPATIAL_BINS as f32)
    }
}

/// The spatial split of least SAH cost (§4.2: each reference clipped into every bin it
/// spans, counted where it enters and where it leaves), if any.
fn best_spatial_split(
    refs: &[PrimRef],
    bounds: &Aabb,
    triangles: &[[Vec3A; 3]],
    lanes: usize,
) -> Option<SpatialSplit> {
    let mut best: Option<SpatialSplit> = None;
    for axis in 0..3 {
        let (lo, hi) = (bounds.min[axis], bounds.max[axis]);
        if hi.is_nan() || hi <= lo {
            continue;
        }
        let scale = SPATIAL_BINS as f32 / (hi - lo);
        let mut boxes = [Aabb::EMPTY; SPATIAL_BINS];
        let mut entries = [0u32; SPATIAL_BINS];
        let mut exits = [0u32; SPATIAL_BINS];
        for r in refs {
            // Coordinates by array index: a `Vec3A`'s run-time index is a match.
            let first = spatial_bin(r.min.to_array()[axis], lo, scale);
            let last = spatial_bin(r.max.to_array()[axis], lo, scale);
            entries[first] += 1;
            exits[last] += 1;
            if first == last {
                boxes[first] = boxes[first].union(r.bounds());
                continue;
            }
            chop(
                &triangles[r.index as usize],
                r,
                axis,
                (lo, hi),
                (first, last),
                &mut boxes,
            );
        }
        if let Some(s) = sweep(&boxes, &entries, &exits, refs.len(), lanes) {
            if best.as_ref().is_none_or(|b| s.cost < b.cost) {
                best = Some(SpatialSplit {
                    cost: s.cost,
                    axis,
                    bin: s.bin,
                    duplicates: s.left_count + s.right_count - refs.len(),
                });
            }
        }
    }
    best
}

/// Splits `refs` by the plane of `split` (`bounds` the node's box): those below stay, those
/// above are returned, and those across it are clipped into both.
fn spatial_partition(
    refs: &mut Vec<PrimRef>,
    bounds: &Aabb,
    triangles: &[[Vec3A; 3]],
    split: &SpatialSplit,
) -> Vec<PrimRef> {
    let axis = split.axis;
    let (lo, hi) = (bounds.min[axis], bounds.max[axis]);
    let scale = SPATIAL_BINS as f32 / (hi - lo);
    let plane = spatial_plane(lo, hi, split.bin);
    let mut right = Vec::with_capacity(refs.len() / 2 + split.duplicates);
    let mut left = Vec::with_capacity(refs.len() / 2 + split.duplicates);
    for r in refs.drain(..) {
        if spatial_bin(r.max[axis], lo, scale) < split.bin {
            left.push(r);
        } else if spatial_bin(r.min[axis], lo, scale) >= split.bin {
            right.push(r);
        } else {
            let tri = &triangles[r.index as usize];
            let below = clip(tri, &r, axis, (f32::NEG_INFINITY, plane));
            let above = clip(tri, &r, axis, (plane, f32::INFINITY));
            // A piece rounding left empty (the triangle only touches the plane) is dropped;
            // its reference whole on the other side covers it.
            match (below.is_empty(), above.is_empty()) {
                (false, false) => {
                    left.push(PrimRef {
                        min: below.min,
                        max: below.max,
                        index: r.index,
                    });
                    right.push(PrimRef {
                        min: above.min,
                        max: above.max,
                        index: r.index,
                    });
                }
                (true, false) => right.push(r),
                _ => left.push(r),
            }
        }
    }
    *refs = left;
    right
}

/// Adds to `boxes[first..=last]` the boxes of the parts of triangle `tri` in each of those
/// spatial bins of `[lo, hi]` on `axis`, within the reference's box `r`: for each bin, the
/// triangle's cross-sections at the planes it lies between (worked out once for the two
/// bins each plane bounds) and its vertices inside it; widened and bounded as [`clip`].
fn chop(
    tri: &[Vec3A; 3],
    r: &PrimRef,
    axis: usize,
    (lo, hi): (f32, f32),
    (first, last): (usize, usize),
    boxes: &mut [Aabb; SPATIAL_BINS],
) {
    let t = axis_coordinates(tri, axis);
    let (mut below, mut lower) = (f32::NEG_INFINITY, Aabb::EMPTY);
    for (bin, into) in boxes.iter_mut().enumerate().take(last + 1).skip(first) {
        // The cross-section at the plane above, shared with the next bin.
        let (above, upper) = if bin == last {
            (f32::INFINITY, Aabb::EMPTY)
        } else {
            let q = spatial_plane(lo, hi, bin + 1);
            (q, section(tri, &t, axis, q))
        };
        let b = lower
            .union(upper)
            .union(vertices_between(tri, &t, (below, above)));
        *into = into.union(bounded(b, r, axis, (below, above)));
        (below, lower) = (above, upper);
    }
}

/// The box of the part of triangle `tri` between the planes `slab` on `axis`, within the
/// reference's box `r` (the box of the part already clipped to): the vertices inside the
/// slab and the points where the edges cross its planes, [`bounded`].
fn clip(tri: &[Vec3A; 3], r: &PrimRef, axis: usize, (lo, hi): (f32, f32)) -> Aabb {
    let t = axis_coordinates(tri, axis);
    let b = section(tri, &t, axis, lo)
        .union(section(tri, &t, axis, hi))
        .union(vertices_between(tri, &t, (lo, hi)));
    bounded(b, r, axis, (lo, hi))
}

/// The vertices' coordinates on `axis` (by array index: a `Vec3A`'s run-time index is a
/// match).
fn axis_coordinates(tri: &[Vec3A; 3], axis: usize) -> [f32; 3] {
    tri.map(|v| v.to_array()[axis])
}

/// The box of triangle `tri`'s cross-section with the plane at `q` on `axis` (`t` its
/// vertices' coordinates there): the vertices on it and the points where edges cross it
/// (exact on `axis`, rounded on the others). Empty for an infinite `q`.
fn section(tri: &[Vec3A; 3], t: &[f32; 3], axis: usize, q: f32) -> Aabb {
    let mut b = Aabb::EMPTY;
    for i in 0..3 {
        let (a, c) = (tri[i], tri[(i + 1) % 3]);
        let (ta, tc) = (t[i], t[(i + 1) % 3]);
        if ta == q {
            b = b.grow(a);
        } else if (ta < q && q < tc) || (tc < q && q < ta) {
            let p = a + (c - a) * ((q - ta) / (tc - ta));
            b = b.grow(Vec3A::select(AXES[axis], Vec3A::splat(q), p));
        }
    }
    b
}

/// The box of triangle `tri`'s vertices with coordinates `t` in `[lo, hi]`.
fn vertices_between(tri: &[Vec3A; 3], t: &[f32; 3], (lo, hi): (f32, f32)) -> Aabb {
    tri.iter()
        .zip(t)
        .filter(|(_, &tv)| lo <= tv && tv <= hi)
        .fold(Aabb::EMPTY, |b, (v, _)| b.grow(*v))
}

/// A clipped part's box `b` widened on the axes other than `axis` by 8ε of its
/// coordinates' magnitude (the edge crossings' rounding is below 6ε of it), then kept
/// within the reference's box and the slab `[lo, hi]`; exact on `axis`.
fn bounded(b: Aabb, r: &PrimRef, axis: usize, (lo, hi): (f32, f32)) -> Aabb {
    if b.is_empty() {
        return b;
    }
    // Crossings of edges longer than f32 holds (coordinates near ±3·10³⁸) are not finite:
    // then the reference's own box, cut to the slab.
    let b = if b.min.is_finite() && b.max.is_finite() {
        b
    } else {
        r.bounds()
    };
    let on_axis = AXES[axis];
    let pad = Vec3A::select(
        on_axis,
        Vec3A::ZERO,
        b.min.abs().max(b.max.abs()) * (8.0 * f32::EPSILON),
    );
    Aabb {
        min: (b.min - pad)
            .max(r.min)
            .max(Vec3A::select(on_axis, Vec3A::splat(lo), r.min)),
        max: (b.max + pad)
            .min(r.max)
            .min(Vec3A::select(on_axis, Vec3A::splat(hi), r.max)),
    }
}

/// Puts the references of an object split's left side first; returns how many there are.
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
/// coincide): keeps the lower half in `refs` and returns the upper.
fn median_split(refs: &mut Vec<PrimRef>, extent: Vec3A) -> Vec<PrimRef> {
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
    refs.split_off(mid)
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
    fn wide_cost(nodes: &[Node], i: usize, lanes: usize) -> f64 {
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
                area(&b) * packets(node.count[k] as usize, lanes)
            } else {
                wide_cost(nodes, node.child[k] as usize, lanes)
            };
        }
        cost + NODE_COST * area(&bounds)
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
            let refs: Vec<PrimRef> = boxes
                .iter()
                .enumerate()
                .map(|(i, b)| PrimRef {
                    min: b.min,
                    max: b.max,
                    index: i as u32,
                })
                .collect();
            let ctx = Context {
                lanes,
                triangles: None,
                min_overlap: 0.0,
            };
            let root = build_node(refs, 0, 0, &ctx);
            let BuildNode::Inner { collapse, .. } = &root else {
                panic!("3001 boxes make an inner root");
            };
            let optimum = collapse.cost[1];
            let built = build(&boxes, lanes, None);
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

    /// Long thin triangles criss-crossing a unit cube (beams, planks), and small ones in
    /// it: the case spatial splits are for.
    fn slivers(state: &mut u64) -> Vec<[Vec3A; 3]> {
        let mut point = || Vec3A::new(uniform(state), uniform(state), uniform(state));
        let mut tris = Vec::new();
        for i in 0..600 {
            let a = point();
            if i % 3 == 0 {
                let (b, w) = (point(), 0.01 * (point() - 0.5));
                tris.push([a, b, b + w]);
            } else {
                let (b, c) = (a + 0.02 * point(), a + 0.02 * point());
                tris.push([a, b, c]);
            }
        }
        tris
    }

    #[test]
    fn spatial_splits_cover_every_triangle_and_cut_the_cost() {
        let mut state = 5;
        let tris = slivers(&mut state);
        let bounds = triangle_bounds(&tris);
        let lanes = 8;
        let objects = build(&bounds, lanes, None);
        let spatial = build(&bounds, lanes, Some(&tris));
        // Every point of every triangle (vertices, edge points, interior points on a
        // barycentric grid, within their own rounding of 10⁻⁶ m: the grid's points are
        // rounded, the boxes' planes exact) is in the box of a leaf that holds the
        // triangle, each leaf
        // holds a triangle at most once, and the split pieces stay within the budget.
        let mut boxes_of = vec![Vec::new(); tris.len()];
        let mut refs = 0;
        for node in &spatial.nodes {
            for k in 0..WIDTH {
                if node.count[k] == 0 || node.child_bounds(k).is_empty() {
                    continue;
                }
                let start = node.child[k] as usize;
                let mut prims = spatial.order[start..start + node.count[k] as usize].to_vec();
                refs += prims.len();
                prims.sort_unstable();
                assert!(
                    prims.windows(2).all(|w| w[0] != w[1]),
                    "a triangle twice in a leaf"
                );
                for p in prims {
                    boxes_of[p as usize].push(node.child_bounds(k));
                }
            }
        }
        assert!(refs > tris.len(), "no triangle was split");
        assert!(refs <= max_references(tris.len()));
        let steps = 12;
        for (i, [a, b, c]) in tris.iter().enumerate() {
            for u in 0..=steps {
                for v in 0..=steps - u {
                    let (u, v) = (u as f32 / steps as f32, v as f32 / steps as f32);
                    let p = *a + u * (*b - *a) + v * (*c - *a);
                    assert!(
                        boxes_of[i]
                            .iter()
                            .any(|bx| (bx.min - 1e-6).cmple(p).all()
                                && (bx.max + 1e-6).cmpge(p).all()),
                        "triangle {i}: point {p} in no leaf box"
                    );
                }
            }
        }
        // The SAH cost the trees are built for (measured: 0.80 of the object splits').
        let (with, without) = (
            wide_cost(&spatial.nodes, 0, lanes),
            wide_cost(&objects.nodes, 0, lanes),
        );
        assert!(with < 0.85 * without, "{with} vs {without}");
    }

    #[test]
    fn the_tree_does_not_depend_on_the_threads() {
        // 12 000 slivers and small triangles, more than PARALLEL_MIN, so that subtrees
        // build in parallel (and the split budget is shared between them): one thread and
        // four build the same nodes and primitive order.
        let mut state = 13;
        let tris: Vec<[Vec3A; 3]> = (0..20).flat_map(|_| slivers(&mut state)).collect();
        assert!(tris.len() > 2 * PARALLEL_MIN);
        let bounds = triangle_bounds(&tris);
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("thread pool");
            pool.install(|| build(&bounds, 8, Some(&tris)))
        };
        let (one, four) = (on(1), on(4));
        assert_eq!(one.order, four.order);
        assert!(one.nodes == four.nodes);
    }

    #[test]
    fn pieces_of_triangles_near_the_float_range_stay_finite() {
        // Slivers from −3·10³⁸ to +3·10³⁸ (their edges' lengths and boxes' areas overflow
        // f32) among small triangles, with object splits only and with spatial ones: the
        // build does not fail, every box is finite and every triangle in some leaf.
        let mut state = 9;
        let mut tris = slivers(&mut state);
        for i in 0..40 {
            let f = i as f32 / 40.0;
            tris.push([
                Vec3A::new(-3e38, f, 0.5),
                Vec3A::new(3e38, f + 0.01, 0.5),
                Vec3A::new(3e38, f, 0.6),
            ]);
        }
        let bounds = triangle_bounds(&tris);
        for triangles in [None, Some(&tris[..])] {
            let built = build(&bounds, 8, triangles);
            let mut seen = vec![false; tris.len()];
            for node in &built.nodes {
                for k in 0..WIDTH {
                    let b = node.child_bounds(k);
                    if b.is_empty() {
                        continue;
                    }
                    assert!(b.min.is_finite() && b.max.is_finite(), "{b:?}");
                    if node.count[k] == 0 {
                        continue;
                    }
                    let start = node.child[k] as usize;
                    for &p in &built.order[start..start + node.count[k] as usize] {
                        seen[p as usize] = true;
                    }
                }
            }
            assert!(seen.iter().all(|&s| s), "a triangle in no leaf");
        }
    }

    #[test]
    fn clipped_pieces_are_the_parts_between_the_planes() {
        // A right triangle in the z = 0 plane, (0, 0), (4, 0), (0, 4), cut at x = 1 and
        // x = 3: between them its part spans y from 0 up to 4 − 1 = 3 (by hand).
        let tri = [
            Vec3A::ZERO,
            Vec3A::new(4.0, 0.0, 0.0),
            Vec3A::new(0.0, 4.0, 0.0),
        ];
        let whole = PrimRef {
            min: Vec3A::ZERO,
            max: Vec3A::new(4.0, 4.0, 0.0),
            index: 0,
        };
        let piece = clip(&tri, &whole, 0, (1.0, 3.0));
        assert_eq!(piece.min.x, 1.0);
        assert_eq!(piece.max.x, 3.0);
        assert!(piece.min.y <= 0.0 && piece.min.y > -1e-5, "{piece:?}");
        assert!(piece.max.y >= 3.0 && piece.max.y < 3.0 + 1e-5, "{piece:?}");
        assert_eq!((piece.min.z, piece.max.z), (0.0, 0.0));
        // The four spatial bins of [0, 4] on x: [0, 1], [1, 2], [2, 3], [3, 4], the part in
        // each up to y = 4 − x at its left plane.
        let mut boxes = [Aabb::EMPTY; SPATIAL_BINS];
        let scale = SPATIAL_BINS as f32 / 4.0;
        let (first, last) = (spatial_bin(0.0, 0.0, scale), spatial_bin(4.0, 0.0, scale));
        chop(&tri, &whole, 0, (0.0, 4.0), (first, last), &mut boxes);
        for (bin, b) in boxes.iter().enumerate() {
            let (lo, hi) = (
                spatial_plane(0.0, 4.0, bin),
                spatial_plane(0.0, 4.0, bin + 1),
            );
            assert_eq!((b.min.x, b.max.x), (lo, hi), "bin {bin}");
            assert!((b.max.y - (4.0 - lo)).abs() < 1e-5, "bin {bin}: {b:?}");
            assert!(b.min.y <= 0.0, "bin {bin}: {b:?}");
        }
    }
}
