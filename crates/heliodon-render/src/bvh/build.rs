//! Binned SAH construction.
//!
//! Top-down, splitting each node at the best of `BINS − 1` candidate planes on each of the
//! three axes, scored with the surface area heuristic (MacDonald & Booth 1990, "Heuristics
//! for ray tracing using space subdivision", The Visual Computer 6(3)); centroids are
//! binned as in Wald 2007, "On fast Construction of SAH-based Bounding Volume
//! Hierarchies" (IEEE Symposium on Interactive Ray Tracing, §3). Subtrees of more than
//! [`PARALLEL_MIN`] primitives are built in parallel with `rayon::join`.

use glam::Vec3A;

use super::{Node, MAX_DEPTH, WIDTH};
use crate::geometry::Aabb;

/// Number of bins per axis.
const BINS: usize = 16;
/// Largest leaf.
pub(super) const MAX_LEAF: usize = 8;
const _: () = assert!(MAX_LEAF >= 2);
/// SAH cost of one binary node relative to one packet test. A 4-wide node, which costs
/// about as much as a packet test, stands for three binary nodes after the collapse, so a
/// binary node costs about a third of one. Measured on the bunnies of benches/rays.rs
/// (callgrind, instructions and simulated cache misses per ray): 0.2–0.4 all give leaves of
/// one packet and 4–5 % less work than 1.0, which kept leaves of two half-filled packets.
/// Tuned for the 4-wide tree and kept for the 8-wide one: 0.15 there gave 0.3 % fewer
/// instructions (callgrind, the same bench) for 12 % more nodes.
const TRAVERSAL_COST: f32 = 0.3;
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
        children: Box<[BuildNode; 2]>,
    },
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
        BuildNode::Inner { children, .. } => flatten(children, 0, &refs, lanes, &mut out),
    }
    out
}

impl BuildNode {
    fn bounds(&self) -> Aabb {
        match self {
            Self::Leaf { bounds, .. } | Self::Inner { bounds, .. } => *bounds,
        }
    }
}

/// Writes the 8-wide node at `slot` for a binary inner node with `children`: the two,
/// then repeatedly the inner child of largest surface area replaced by its own two
/// children (Wald, Benthin & Boulos 2008, §3), until there are eight or only leaves.
fn flatten(
    children: &[BuildNode; 2],
    slot: usize,
    refs: &[PrimRef],
    lanes: usize,
    out: &mut Built,
) {
    let mut kids: Vec<&BuildNode> = vec![&children[0], &children[1]];
    while kids.len() < WIDTH {
        let widest = kids
            .iter()
            .enumerate()
            .filter_map(|(i, c)| match c {
                BuildNode::Inner { bounds, children } => Some((i, bounds.surface_area(), children)),
                BuildNode::Leaf { .. } => None,
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((i, _, grand)) = widest else { break };
        kids[i] = &grand[0];
        kids.push(&grand[1]);
    }
    emit_children(&kids, slot, refs, lanes, out);
}

fn emit_children(
    kids: &[&BuildNode],
    slot: usize,
    refs: &[PrimRef],
    lanes: usize,
    out: &mut Built,
) {
    for (i, kid) in kids.iter().enumerate() {
        match kid {
            BuildNode::Leaf {
                bounds,
                start,
                count,
            } => {
                let first = out.order.len();
                let s = *start as usize;
                out.order
                    .extend(refs[s..s + *count as usize].iter().map(|r| r.index));
                out.order
                    .resize(out.order.len().div_ceil(lanes) * lanes, super::Bvh::PADDING);
                out.nodes[slot].set_child(i, bounds, first as u32, *count);
            }
            BuildNode::Inner { bounds, children } => {
                let child = out.nodes.len();
                out.nodes.push(Node::EMPTY);
                out.nodes[slot].set_child(i, bounds, child as u32, 0);
                flatten(children, child, refs, lanes, out);
            }
        }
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
    if n <= 2 {
        return leaf;
    }
    let extent = cbounds.extent();
    let mid = if depth >= MEDIAN_DEPTH || extent.max_element() <= 0.0 {
        if n <= MAX_LEAF {
            return leaf;
        }
        median_split(refs, extent)
    } else {
        match best_split(refs, &bounds, &cbounds, lanes) {
            Some((cost, axis, split)) if cost < packets(n, lanes) || n > MAX_LEAF => {
                partition(refs, &cbounds, axis, split)
            }
            _ if n <= MAX_LEAF => return leaf,
            _ => median_split(refs, extent),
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
    BuildNode::Inner {
        bounds,
        children: Box::new([l, r]),
    }
}

fn bin_of(c: f32, lo: f32, scale: f32) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

/// Cost of testing `n` primitives in packets of `lanes`: `⌈n / lanes⌉` packet tests (the
/// SAH leaf cost when primitives are intersected a packet at a time, as for the 4-triangle
/// leaves of Wald, Benthin & Boulos 2008, §3).
fn packets(n: usize, lanes: usize) -> f32 {
    n.div_ceil(lanes) as f32
}

/// The cheapest `(SAH cost, axis, first bin of the right side)`, the cost in units of one
/// packet test: `C_trav + (A_L ⌈N_L / lanes⌉ + A_R ⌈N_R / lanes⌉) / A`.
fn best_split(
    refs: &[PrimRef],
    bounds: &Aabb,
    cbounds: &Aabb,
    lanes: usize,
) -> Option<(f32, usize, usize)> {
    let area = bounds.surface_area();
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
            let cost = TRAVERSAL_COST
                + (left.surface_area() * packets(left_count as usize, lanes)
                    + right_area[split] * packets(right_count as usize, lanes))
                    / area.max(f32::MIN_POSITIVE);
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, split));
            }
        }
    }
    best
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
