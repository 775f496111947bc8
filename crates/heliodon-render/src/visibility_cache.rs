//! The environment's visibility at level surfaces, cached over space, for the control
//! variate past the camera's hit (`RenderScene::control_variate`).
//!
//! The control variate at a level diffuse surface is unbiased for any coefficient `α`
//! chosen independently of the vertex's light and BSDF samples, and its variance is least
//! for `α` near the fraction of the sky the point sees. The camera's hit takes the pixel's
//! own probe; a vertex further along a path (the ground seen in a branch off the bunny)
//! has none, and probing every such vertex would cost more shadow rays than the control
//! variate saves. This cache gives every point of a cell of space one `α`: the fraction of
//! [`PROBES`] shadow rays, along upper-table samples of the environment from the top
//! centre of the cell, that reach the sky.
//!
//! The value is a function of the cell and the seed only (its probes draw from a stream
//! keyed by the cell), so whichever thread computes it first, and whether or not the table
//! has room for it, every lookup of a cell gives the same number: images stay a function
//! of the seed. Cells are cubes whose edge grows with the distance from the camera, about
//! [`CELL_PIXELS`] pixels across where they are (a power of two times a millimetre), so the
//! cache resolves shadows as finely as the image does near the camera and stays small far
//! away. Up to [`CAPACITY`] cells are kept in an open-addressing table of atomics, written
//! once each; past that, lookups measure the cell again. A point whose cell index does not
//! fit a key's 19 bits (beyond about 10¹⁴ m, or not finite) has no cell and no control
//! variate.

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

use glam::Vec3A;

/// Shadow rays a cell's visibility is measured with.
pub(crate) const PROBES: u32 = 4;
/// A cell's edge, in pixels of the image where the cell lies: on the `hdri` benchmark scene
/// (256², 32 spp, 4 branches) 4-pixel cells took the noise to within 0.3 % of per-vertex
/// probes but measured 105 k cells (+14 % time); 16-pixel ones measure 22 k for nearly the
/// same noise (1.246 % against 1.243 %, +1 % time); 64-pixel ones lose a third of the gain.
const CELL_PIXELS: f32 = 16.0;
/// The smallest cell edge, m; every edge is this times a power of two.
const UNIT: f32 = 1e-3;
/// Cells kept (a power of two): 3 MiB of table.
const CAPACITY: usize = 1 << 18;
/// Slots a lookup tries before it gives up on storing.
const MAX_PROBE_SLOTS: usize = 16;
/// A value slot whose cell is being measured.
const PENDING: u32 = u32::MAX;
/// Bits of each cell coordinate in a key (two's complement).
const COORD_BITS: u32 = 19;

/// A cell of space: its key (never 0) and the top centre of the cube, where its probes
/// start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Cell {
    pub key: u64,
    pub origin: Vec3A,
}

/// The cache of one render (one seed).
pub(crate) struct VisibilityCache {
    camera: Vec3A,
    /// Cell edge per metre of distance from the camera.
    edge_per_metre: f32,
    keys: Box<[AtomicU64]>,
    values: Box<[AtomicU32]>,
}

impl VisibilityCache {
    /// An empty cache for a camera at `camera` whose neighbouring pixels are `pixel_angle`
    /// radians apart.
    pub(crate) fn new(camera: Vec3A, pixel_angle: f32) -> Self {
        Self {
            camera,
            edge_per_metre: (CELL_PIXELS * pixel_angle).max(1e-6),
            keys: (0..CAPACITY).map(|_| AtomicU64::new(0)).collect(),
            values: (0..CAPACITY).map(|_| AtomicU32::new(PENDING)).collect(),
        }
    }

    /// The cell of point `p` (m), `None` where its index does not fit a key.
    pub(crate) fn cell(&self, p: Vec3A) -> Option<Cell> {
        let wanted = (p - self.camera).length() * self.edge_per_metre;
        let level = (wanted / UNIT).max(1.0).log2().floor().min(40.0) as i32;
        let edge = UNIT * 2f32.powi(level);
        let index = (p / edge).floor();
        let limit = (1u32 << (COORD_BITS - 1)) as f32;
        if !index.is_finite() || index.abs().max_element() >= limit {
            return None;
        }
        let coord = |c: f32| u64::from(c as i32 as u32 & ((1 << COORD_BITS) - 1));
        let key = 1 << 63
            | (level as u64) << (3 * COORD_BITS)
            | coord(index.x) << (2 * COORD_BITS)
            | coord(index.y) << COORD_BITS
            | coord(index.z);
        let origin = Vec3A::new(
            (index.x + 0.5) * edge,
            // The top of the cube, a thousandth of an edge higher: above every point of the
            // cell, off a level surface along its lower face.
            (index.y + 1.001) * edge,
            (index.z + 0.5) * edge,
        );
        Some(Cell { key, origin })
    }

    /// The visibility of `cell`: from the table, or `measure(cell)` (which must be a
    /// function of the cell alone), stored when there is room.
    pub(crate) fn visibility(&self, cell: Cell, measure: impl FnOnce(Cell) -> f32) -> f32 {
        let mask = CAPACITY - 1;
        let mut slot = (splitmix(cell.key) as usize) & mask;
        for _ in 0..MAX_PROBE_SLOTS {
            match self.keys[slot].compare_exchange(0, cell.key, Ordering::AcqRel, Ordering::Acquire)
            {
                Ok(_) => {
                    let v = measure(cell);
                    self.values[slot].store(v.to_bits(), Ordering::Release);
                    return v;
                }
                Err(k) if k == cell.key => {
                    let bits = self.values[slot].load(Ordering::Acquire);
                    // Another thread is measuring it: measure too (the same number).
                    return if bits == PENDING {
                        measure(cell)
                    } else {
                        f32::from_bits(bits)
                    };
                }
                Err(_) => slot = (slot + 1) & mask,
            }
        }
        measure(cell)
    }
}

/// SplitMix64's finaliser (Steele, Lea & Flood 2014): the key's slot.
fn splitmix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cells grow with the distance from the camera, by powers of two, about
    /// [`CELL_PIXELS`] pixels across (at most, and more than half of it); a cell's points
    /// share its key and its probe origin lies above them, within the cube's top; far-off
    /// points have no cell.
    #[test]
    fn cells_follow_the_pixel_footprint() {
        let cache = VisibilityCache::new(Vec3A::ZERO, 1e-3);
        let near = cache.cell(Vec3A::new(0.3, 0.0, -1.0)).unwrap();
        let far = cache.cell(Vec3A::new(30.0, 0.0, -100.0)).unwrap();
        assert_ne!(near.key >> (3 * COORD_BITS), far.key >> (3 * COORD_BITS));
        for p in [Vec3A::new(0.3, 0.0, -1.0), Vec3A::new(30.0, 0.0, -100.0)] {
            let want = p.length() * CELL_PIXELS * 1e-3;
            let c = cache.cell(p).unwrap();
            let edge = (c.origin.y - 0.0) / 1.001;
            assert!(
                edge > 0.5 * want && edge <= want,
                "{p}: edge {edge}, want ≤ {want}"
            );
            assert!(c.origin.y > p.y && (c.origin.x - p.x).abs() <= 0.5 * edge);
            let corner = c.origin - Vec3A::new(0.5, 1.001, 0.5) * edge;
            let inside = corner + Vec3A::new(0.2, 0.3, 0.1) * edge;
            let same = cache.cell(inside).unwrap();
            assert_eq!(same.key, c.key);
            assert_eq!(same.origin, c.origin);
        }
        assert!(cache.cell(Vec3A::new(1e15, 0.0, 0.0)).is_none());
        assert!(cache.cell(Vec3A::splat(f32::NAN)).is_none());
    }

    /// A cell is measured once while the table has room, and every lookup gives that value.
    #[test]
    fn cells_are_measured_once() {
        let cache = VisibilityCache::new(Vec3A::ZERO, 1e-3);
        let cell = cache.cell(Vec3A::new(1.0, 0.0, 0.0)).unwrap();
        let mut calls = 0;
        let a = cache.visibility(cell, |_| {
            calls += 1;
            0.25
        });
        let b = cache.visibility(cell, |_| unreachable!("measured again"));
        assert_eq!((a, b, calls), (0.25, 0.25, 1));
        let other = cache.cell(Vec3A::new(-1.0, 0.0, 0.0)).unwrap();
        assert_eq!(cache.visibility(other, |_| 0.75), 0.75);
    }
}
