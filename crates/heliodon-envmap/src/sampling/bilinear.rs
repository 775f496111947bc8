//! Exact sampling of the bilinear interpolant of a latlong map's node weights.
//!
//! The radiance that rendering evaluates is the bilinear filter of the map's pixels
//! ([`crate::environment::EnvironmentMap`]: nodes at the pixel centres, wrapping around in
//! `u`, clamped at the poles and, with a horizon edge, on both sides of the horizon). This
//! warp draws texture points with a density that is the same bilinear interpolant of node
//! weights `f = Y sin θ_row` (luminance times the sine of the node row's polar angle), so
//! that the light sample's `L / p` is constant up to the colour and the variation of
//! `sin θ` inside a cell, where piecewise-constant pixel weights leave the bilinear
//! filter's variation over each pixel (around a lone bright pixel, a sun, most of the
//! variance). It is the piecewise-bilinear warp of Mitsuba 3's `Marginal2D` / `Hierarchical2D`
//! (`include/mitsuba/core/distr_2d.h`; also Pharr, Jakob and Humphreys, *Physically Based
//! Rendering*, 4th ed., §A.5.3 for the marginal-conditional split and §A.4.3 `SampleLinear`
//! for the inversion of a linear density), written for this map's lattice:
//!
//! * **marginal in `v`**: the rows' lattice cuts `v` into segments, each a linear blend of
//!   two node rows (`a` at its start, `b` at its end) or one constant row (the half rows at
//!   the poles and on each side of a horizon edge). The integral over `u` of a row's
//!   periodic piecewise-linear interpolant is the mean of its nodes `R_y`, so the marginal
//!   density is linear in each segment, `(1 − t) k_a R_a + t k_b R_b`: a cumulative table
//!   over the segments, then a linear inversion inside the one drawn;
//! * **conditional in `u`** at that `v`: the blend `g = (1 − t) k_a f_a + t k_b f_b` of the
//!   two rows is piecewise linear between the node columns, and its cumulative integral is
//!   the same blend of the two rows' own cumulative tables: a search over the blended
//!   table, then a linear inversion inside the cell.
//!
//! Both searches start from guide tables (Chen and Wang's "cutpoint" index, Devroye,
//! *Non-Uniform Random Variate Generation*, 1986, §III.2.4): entry `k` of a table of `M + 1`
//! holds the last cell whose cumulative sum is at most `k / M` of the total, so the cell of
//! a uniform number `r` lies between entries `⌊r M⌋` and `⌊r M⌋ + 1`. For the blend of two
//! rows, whose normalised cumulative table is a convex combination of the rows' own, the
//! cell lies between the smaller of the two rows' lower entries and the larger of their
//! upper ones (where both rows' sums are below `r`, so is the blend; where both are above,
//! so is the blend). Each segment keeps these bounds of its two rows side by side, so the
//! draw reads one line of guide and one or two of each row's table where a binary search
//! over a 1024-cell row reads ten of each; the cell found is the same.
//!
//! Both steps are monotonic in their uniform number (`u` up to the wrap from the last
//! cell, which straddles `u = 0`, to the first): neighbouring sample points stay
//! neighbouring texture points, as with pbrt-v4's `PiecewiseConstant2D`. The row factors
//! `k_y` select the distribution: 1 for the whole sphere, `max(cos θ_y, 0)` (normalised)
//! for an up-facing surface, whose light samples then follow `L cos θ` row by row and
//! spend nothing below the node rows under the horizon. Densities over texture space are
//! exact for the tables (up to their `f32` rounding); over solid angle divide by
//! `J = 2π² sin θ` of the direction.

use std::f64::consts::PI;

/// The largest `f64` below 1.
const ONE_MINUS_EPSILON: f64 = 1.0 - f64::EPSILON / 2.0;

/// A piece of the `v` axis between two node rows (or along one).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    /// Where it starts in `v` and its length.
    v0: f64,
    len: f64,
    /// The node rows at its start and at its end (equal for a constant half row).
    a: usize,
    b: usize,
}

/// One sampling distribution over the map: the row factors and the marginal table.
#[derive(Debug, Clone, PartialEq)]
struct RowTable {
    /// `k_y` of each node row (the weights are `k_y f`, normalised).
    factor: Vec<f64>,
    /// Cumulative masses over the segments, `segments + 1` entries from 0 to 1.
    cdf: Vec<f64>,
    /// Guide entries over `cdf`, `segments + 1` of them (module documentation).
    guide: Vec<u32>,
}

/// The guide table of the cumulative sums `c(0) = 0 ≤ c(1) ≤ … ≤ c(n)` of `n` cells, with
/// `len + 1` entries: entry `k` is the last cell `x < n` with `c(x) ≤ (k / len) c(n)`.
fn guide_table(c: impl Fn(usize) -> f64, n: usize, len: usize, out: &mut Vec<u32>) {
    let total = c(n);
    let mut x = 0;
    for k in 0..=len {
        let level = k as f64 / len as f64 * total;
        while x + 1 < n && c(x + 1) <= level {
            x += 1;
        }
        out.push(x as u32);
    }
}

/// The last cell `x < n` with `c(x) ≤ target` (`c` non-decreasing, `c(0) ≤ target`),
/// binary-searched in `lo ..= hi`, the range a guide table gives, then stepped to the exact
/// answer should rounding have put it outside: the same cell as a search of all `n`.
#[inline]
fn search_from(c: impl Fn(usize) -> f64, n: usize, target: f64, lo: usize, hi: usize) -> usize {
    let (mut x, mut len) = (lo.min(n - 1), hi.min(n - 1).saturating_sub(lo) + 1);
    while len > 1 {
        let half = len / 2;
        if c(x + half) <= target {
            x += half;
        }
        len -= half;
    }
    while x > 0 && c(x) > target {
        x -= 1;
    }
    while x + 1 < n && c(x + 1) <= target {
        x += 1;
    }
    x
}

/// The guide entries `k` and `k + 1` around the uniform number `r` for a table of `len + 1`.
#[inline]
fn guide_index(r: f64, len: usize) -> usize {
    ((r * len as f64) as usize).min(len - 1)
}

/// The piecewise-bilinear distribution of a latlong map (module documentation).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct BilinearWarp {
    width: usize,
    height: usize,
    horizon_edge: bool,
    /// The node weights, normalised so that their bilinear interpolant integrates to 1 over
    /// `[0, 1]²`: the whole sphere's density over texture space `p_uv` at each pixel
    /// centre, row-major.
    nodes: Vec<f32>,
    /// For each row, `W + 1` entries `[S_y(x), n_{y, x mod W}]`: the cumulative integral
    /// `S_y(x) = Σ_{j<x} (n_{y,j} + n_{y,j+1}) / 2` of its interpolant over the cells `j`
    /// between node columns `j` and `j + 1` (wrapping), in units of `1 / W`, beside the
    /// node weight, so that the draw's last search steps have read the nodes of its cell.
    cumulative: Vec<[f32; 2]>,
    /// For each segment, [`column_guide_len`]` + 1` entries `k`: the smaller and the
    /// larger over its rows `y` (those with weight) of the last cell `x < W` with `S_y(x) ≤
    /// (k / len) S_y(W)` (module documentation).
    column_guide: Vec<[u32; 2]>,
    /// `S_y(W)` of each row (the last entry of its cumulative table), a small table that
    /// stays in cache where the rows' ends are two more lines to fetch per draw.
    row_total: Vec<f32>,
    /// Mean node weight of each row, `S_y(W) / W`: the row interpolant's integral over `u`.
    row_mean: Vec<f64>,
    segments: Vec<Segment>,
    full: RowTable,
    /// Rows weighted by `max(cos θ_y, 0)`, for an up-facing surface; `None` without light
    /// above the horizon.
    upper: Option<RowTable>,
}

/// A point drawn by [`BilinearWarp::sample`]: texture point and its density `p_uv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct WarpSample {
    pub u: f64,
    pub v: f64,
    pub pdf_uv: f64,
}

/// Entries of a row's column guide, less one: a quarter of the cells, so that a draw's range
/// holds about four cells (32 bytes of the cumulative table) where the row is even.
fn column_guide_len(width: usize) -> usize {
    (width / 4).max(1)
}

/// Inverts the cumulative distribution of the density `∝ (1 − x) a + x b` on `[0, 1)` at
/// `r` (pbrt-v4 `SampleLinear`, PBRT 4th ed., §A.4.3): `x = r (a + b) / (a + √((1 − r) a² +
/// r b²))`, monotonic in `r`; `a, b ≥ 0`, not both 0.
fn sample_linear(r: f64, a: f64, b: f64) -> f64 {
    if r == 0.0 && a == 0.0 {
        return 0.0;
    }
    let x = r * (a + b) / (a + ((1.0 - r) * a * a + r * b * b).sqrt());
    x.min(ONE_MINUS_EPSILON)
}

impl BilinearWarp {
    /// The distribution of node weights `weights` (`Y` of each pixel, row-major, `width ×
    /// height`, non-negative; multiplied here by `sin θ` of the row), for a map whose
    /// filter has a horizon edge or not; `None` if their interpolant's integral is not
    /// positive and finite (a black map).
    pub(super) fn new(
        weights: &[f64],
        width: usize,
        height: usize,
        horizon_edge: bool,
    ) -> Option<Self> {
        let (w, h) = (width, height);
        let sin_row = |y: usize| (PI * (y as f64 + 0.5) / h as f64).sin();
        let f: Vec<f64> = weights
            .iter()
            .enumerate()
            .map(|(i, &y)| y.max(0.0) * sin_row(i / w))
            .collect();
        let row_mean: Vec<f64> = f
            .chunks(w)
            .map(|row| row.iter().sum::<f64>() / w as f64)
            .collect();
        let mut segments = Vec::with_capacity(h + 2);
        let groups: &[(usize, usize)] = if horizon_edge {
            &[(0, h / 2 - 1), (h / 2, h - 1)]
        } else {
            &[(0, h - 1)]
        };
        let hf = h as f64;
        for &(first, last) in groups {
            segments.push(Segment {
                v0: first as f64 / hf,
                len: 0.5 / hf,
                a: first,
                b: first,
            });
            for k in first..last {
                segments.push(Segment {
                    v0: (k as f64 + 0.5) / hf,
                    len: 1.0 / hf,
                    a: k,
                    b: k + 1,
                });
            }
            segments.push(Segment {
                v0: (last as f64 + 0.5) / hf,
                len: 0.5 / hf,
                a: last,
                b: last,
            });
        }
        let integral = |factor: &[f64]| -> f64 {
            segments
                .iter()
                .map(|s| s.len * 0.5 * (factor[s.a] * row_mean[s.a] + factor[s.b] * row_mean[s.b]))
                .sum()
        };
        let ones = vec![1.0; h];
        let total = integral(&ones);
        if !(total > 0.0 && total.is_finite()) {
            return None;
        }
        let nodes: Vec<f32> = f.iter().map(|&x| (x / total) as f32).collect();
        let row_mean: Vec<f64> = row_mean.iter().map(|&m| m / total).collect();
        let mut cumulative = Vec::with_capacity((w + 1) * h);
        let guide_len = column_guide_len(w);
        let mut row_guide = Vec::with_capacity((guide_len + 1) * h);
        for row in nodes.chunks(w) {
            let start = cumulative.len();
            let mut sum = 0.0f64;
            cumulative.push([0.0, row[0]]);
            for x in 0..w {
                let next = row[(x + 1) % w];
                sum += 0.5 * (f64::from(row[x]) + f64::from(next));
                cumulative.push([sum as f32, next]);
            }
            let table = &cumulative[start..];
            guide_table(|x| f64::from(table[x][0]), w, guide_len, &mut row_guide);
        }
        let mut column_guide = Vec::with_capacity((guide_len + 1) * segments.len());
        for s in &segments {
            let lit = |y: usize| cumulative[y * (w + 1) + w][0] > 0.0;
            let rows: Vec<&[u32]> = [s.a, s.b]
                .into_iter()
                .filter(|&y| lit(y))
                .map(|y| &row_guide[y * (guide_len + 1)..(y + 1) * (guide_len + 1)])
                .collect();
            for k in 0..=guide_len {
                let (lo, hi) = rows
                    .iter()
                    .fold((u32::MAX, 0), |(lo, hi), g| (lo.min(g[k]), hi.max(g[k])));
                // A segment of two dark rows is never drawn; search all of it regardless.
                column_guide.push(if rows.is_empty() {
                    [0, w as u32 - 1]
                } else {
                    [lo, hi]
                });
            }
        }
        let row_total = (0..h).map(|y| cumulative[y * (w + 1) + w][0]).collect();
        let mut warp = Self {
            width: w,
            height: h,
            horizon_edge,
            nodes,
            cumulative,
            column_guide,
            row_total,
            row_mean,
            segments,
            full: RowTable {
                factor: Vec::new(),
                cdf: Vec::new(),
                guide: Vec::new(),
            },
            upper: None,
        };
        warp.full = warp.row_table(ones).expect("the whole map has weight");
        let cosines = (0..h)
            .map(|y| (PI * (y as f64 + 0.5) / hf).cos().max(0.0))
            .collect();
        warp.upper = warp.row_table(cosines);
        Some(warp)
    }

    /// The table of row factors `factor` (scaled so that the density integrates to 1);
    /// `None` if they leave no weight.
    fn row_table(&self, mut factor: Vec<f64>) -> Option<RowTable> {
        let mass = |s: &Segment, factor: &[f64]| {
            s.len * 0.5 * (factor[s.a] * self.row_mean[s.a] + factor[s.b] * self.row_mean[s.b])
        };
        let total: f64 = self.segments.iter().map(|s| mass(s, &factor)).sum();
        if !(total > 0.0 && total.is_finite()) {
            return None;
        }
        factor.iter_mut().for_each(|k| *k /= total);
        let mut cdf = Vec::with_capacity(self.segments.len() + 1);
        let mut sum = 0.0;
        cdf.push(0.0);
        for s in &self.segments {
            sum += mass(s, &factor);
            cdf.push(sum);
        }
        let n = self.segments.len();
        let mut guide = Vec::with_capacity(n + 1);
        guide_table(|k| cdf[k], n, n, &mut guide);
        Some(RowTable { factor, cdf, guide })
    }

    /// The whole sphere's `p_uv` at each pixel centre (row-major), for the binary16 texels.
    pub(super) fn nodes(&self) -> &[f32] {
        &self.nodes
    }

    /// Whether there is the up-facing surface's distribution.
    pub(super) fn has_upper(&self) -> bool {
        self.upper.is_some()
    }

    /// `k_y` of node row `y` under the whole-sphere (1) or the upper distribution: its
    /// `p_uv` is the bilinear blend of `k_y` times [`Self::nodes`].
    #[inline]
    pub(super) fn row_factor(&self, y: usize, upper: bool) -> f64 {
        match (&self.upper, upper) {
            (Some(table), true) => table.factor[y],
            _ => 1.0,
        }
    }

    fn table(&self, upper: bool) -> &RowTable {
        match (&self.upper, upper) {
            (Some(table), true) => table,
            _ => &self.full,
        }
    }

    /// Draws a texture point from two uniform numbers in `[0, 1)`: `u1` the row segment
    /// and `v`, `u2` the column cell and `u`. `None` (a zero contribution) in the
    /// probability-zero case of a blend of rows without weight.
    pub(super) fn sample(&self, u1: f64, u2: f64, upper: bool) -> Option<WarpSample> {
        self.sample_seeing_cells(u1, u2, upper, |_, _, _, _| {})
    }

    /// [`Self::sample`], calling `cells(a, b, lo, hi)` as soon as the rows `a`, `b` and the
    /// cells `lo ..= hi` of the column search are known (before the search, and before the
    /// radiance lookup at the point drawn, which reads texels of rows `a` and `b` between
    /// `lo` and `hi + 1`): for prefetching them. The column guide is read first, so that
    /// the wait for it overlaps the row's arithmetic.
    pub(super) fn sample_seeing_cells(
        &self,
        u1: f64,
        u2: f64,
        upper: bool,
        cells: impl FnOnce(usize, usize, usize, usize),
    ) -> Option<WarpSample> {
        let table = self.table(upper);
        let cdf = &table.cdf;
        let n = self.segments.len();
        let target = u1 * cdf[n];
        let k = self.segment_index(table, u1);
        // The last cell x < W with C(x) ≤ target lies between the segment's guide bounds.
        let (lo, hi) = self.column_range(k, u2);
        let seg = self.segments[k];
        cells(seg.a, seg.b, lo, hi);
        let (ka, kb) = (table.factor[seg.a], table.factor[seg.b]);
        let mass = cdf[k + 1] - cdf[k];
        let r = if mass > 0.0 {
            ((target - cdf[k]) / mass).clamp(0.0, ONE_MINUS_EPSILON)
        } else {
            0.5
        };
        let (ra, rb) = (ka * self.row_mean[seg.a], kb * self.row_mean[seg.b]);
        if ra + rb <= 0.0 {
            return None;
        }
        let t = sample_linear(r, ra, rb);
        let v = seg.v0 + t * seg.len;
        let (wa, wb) = ((1.0 - t) * ka, t * kb);
        let w = self.width;
        let sa = &self.cumulative[seg.a * (w + 1)..(seg.a + 1) * (w + 1)];
        let sb = &self.cumulative[seg.b * (w + 1)..(seg.b + 1) * (w + 1)];
        let c = |x: usize| wa * f64::from(sa[x][0]) + wb * f64::from(sb[x][0]);
        let total = wa * f64::from(self.row_total[seg.a]) + wb * f64::from(self.row_total[seg.b]);
        if total.is_nan() || total <= 0.0 {
            return None;
        }
        let target = u2 * total;
        let x = search_from(c, w, target, lo, hi);
        let g0 = wa * f64::from(sa[x][1]) + wb * f64::from(sb[x][1]);
        let g1 = wa * f64::from(sa[x + 1][1]) + wb * f64::from(sb[x + 1][1]);
        let (c0, c1) = (c(x), c(x + 1));
        let r = if c1 > c0 {
            ((target - c0) / (c1 - c0)).clamp(0.0, ONE_MINUS_EPSILON)
        } else {
            0.5
        };
        let s = if g0 + g1 > 0.0 {
            sample_linear(r, g0, g1)
        } else {
            r
        };
        let mut u = (x as f64 + 0.5 + s) / w as f64;
        if u >= 1.0 {
            u -= 1.0;
        }
        // The density of the point is the blend's value there (times W / total · total / W).
        Some(WarpSample {
            u,
            v,
            pdf_uv: g0 + s * (g1 - g0),
        })
    }

    /// The segment that `u1` draws from `table` (the marginal search of [`Self::sample`]).
    #[inline]
    fn segment_index(&self, table: &RowTable, u1: f64) -> usize {
        let cdf = &table.cdf;
        let n = self.segments.len();
        let g = guide_index(u1, n);
        let (lo, hi) = (table.guide[g] as usize, table.guide[g + 1] as usize);
        search_from(|k| cdf[k], n, u1 * cdf[n], lo, hi)
    }

    /// Index of the first of the two column-guide entries that bound the cell `u2` draws in
    /// segment `k`.
    #[inline]
    fn column_guide_index(&self, k: usize, u2: f64) -> usize {
        let m = column_guide_len(self.width);
        k * (m + 1) + guide_index(u2, m)
    }

    /// The cells `lo ..= hi` between which the column search of segment `k` at `u2` ends.
    #[inline]
    fn column_range(&self, k: usize, u2: f64) -> (usize, usize) {
        let g = self.column_guide_index(k, u2);
        (
            self.column_guide[g][0] as usize,
            self.column_guide[g + 1][1] as usize,
        )
    }

    /// Calls `prefetch` with the addresses of the first and last cell of `lo ..= hi` in the
    /// cumulative tables of rows `a` and `b`: what a column search there reads.
    pub(super) fn prefetch_cells(
        &self,
        a: usize,
        b: usize,
        lo: usize,
        hi: usize,
        prefetch: &mut impl FnMut(*const u8),
    ) {
        let w = self.width;
        for y in [a, b] {
            let row = &self.cumulative[y * (w + 1)..(y + 1) * (w + 1)];
            prefetch(row[lo..].as_ptr().cast());
            prefetch(row[hi + 1..].as_ptr().cast());
        }
    }

    /// The rows and the weight `t` of the second of the lattice at `v`: the same clamping
    /// as the map's bilinear filter (`EnvironmentMap::bilinear_taps`).
    #[inline]
    fn row_lattice(&self, v: f64) -> (usize, usize, f64) {
        let h = self.height;
        let (first, last) = match (self.horizon_edge, v < 0.5) {
            (false, _) => (0, h - 1),
            (true, true) => (0, h / 2 - 1),
            (true, false) => (h / 2, h - 1),
        };
        let fy = (v * h as f64 - 0.5).clamp(first as f64, last as f64);
        let y0 = fy.floor();
        let a = y0 as usize;
        (a, (a + 1).min(h - 1), fy - y0)
    }

    /// Density over texture space of the point `(u, v)` (in `[0, 1]²`) under the whole-sphere
    /// or the upper distribution: what [`Self::sample`] reports for it.
    pub(super) fn pdf_uv(&self, u: f64, v: f64, upper: bool) -> f64 {
        let table = self.table(upper);
        let w = self.width;
        let (a, b, t) = self.row_lattice(v);
        let fx = u * w as f64 - 0.5;
        let x0f = fx.floor();
        let tx = fx - x0f;
        let x0 = (x0f as i64).rem_euclid(w as i64) as usize;
        let x1 = if x0 + 1 == w { 0 } else { x0 + 1 };
        let row = |y: usize| {
            let n = &self.nodes[y * w..(y + 1) * w];
            f64::from(n[x0]) + tx * (f64::from(n[x1]) - f64::from(n[x0]))
        };
        (1.0 - t) * table.factor[a] * row(a) + t * table.factor[b] * row(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small map of weights: a gradient, a bright pixel (a sun) and a dark patch.
    fn weights(w: usize, h: usize) -> Vec<f64> {
        let mut y: Vec<f64> = (0..w * h)
            .map(|i| 1.0 + (i / w) as f64 * 0.1 + ((i % w) as f64 * 0.7).sin().abs())
            .collect();
        y[(h / 4) * w + w / 3] = 500.0;
        for x in 2..6 {
            y[(h - 2) * w + x] = 0.0;
        }
        y
    }

    /// ∫∫ p_uv du dv by the midpoint rule on a grid 16 times finer than the pixels.
    fn integral(warp: &BilinearWarp, upper: bool) -> f64 {
        let (nu, nv) = (warp.width * 16, warp.height * 16);
        let mut sum = 0.0;
        for j in 0..nv {
            for i in 0..nu {
                let (u, v) = ((i as f64 + 0.5) / nu as f64, (j as f64 + 0.5) / nv as f64);
                sum += warp.pdf_uv(u, v, upper);
            }
        }
        sum / (nu * nv) as f64
    }

    /// The density integrates to 1 over texture space, whole-sphere and upper, with and
    /// without a horizon edge (midpoint quadrature: exact for the bilinear cells up to the
    /// sun's sharp pyramid, a few 10⁻⁵).
    #[test]
    fn density_integrates_to_one() {
        for edge in [false, true] {
            let warp = BilinearWarp::new(&weights(32, 16), 32, 16, edge).unwrap();
            for upper in [false, true] {
                let total = integral(&warp, upper);
                assert!(
                    (total - 1.0).abs() < 1e-4,
                    "edge {edge} upper {upper}: {total}"
                );
            }
        }
    }

    /// Samples report the density `pdf_uv` gives at their point, and land in each cell of
    /// a 64 × 32 grid as often as the density's integral over it says (every bin within 5
    /// standard errors, 400 000 stratified draws), whole-sphere and upper, with and without
    /// a horizon edge; the upper distribution draws nothing below the node rows under the
    /// horizon.
    #[test]
    fn samples_follow_the_density() {
        for edge in [false, true] {
            let (w, h) = (32, 16);
            let warp = BilinearWarp::new(&weights(w, h), w, h, edge).unwrap();
            for upper in [false, true] {
                let (bu, bv) = (64usize, 32usize);
                let mut counts = vec![0u32; bu * bv];
                let side = 632u32;
                let n = side * side;
                for i in 0..side {
                    for j in 0..side {
                        // A jittered grid from a fixed hash, stratified in both numbers.
                        let hash = |k: u32| {
                            (f64::from(k.wrapping_mul(2_654_435_761) >> 8) / 16_777_216.0) * 0.999
                        };
                        let u1 = (f64::from(i) + hash(i * 7919 + j)) / f64::from(side);
                        let u2 = (f64::from(j) + hash(j * 104_729 + i)) / f64::from(side);
                        let s = warp.sample(u1, u2, upper).unwrap();
                        let p = warp.pdf_uv(s.u, s.v, upper);
                        assert!(
                            (p - s.pdf_uv).abs() <= 1e-4 * p.max(1e-3),
                            "{p} vs {}",
                            s.pdf_uv
                        );
                        if upper {
                            assert!(s.v < (h as f64 / 2.0 + 0.5) / h as f64, "{}", s.v);
                        }
                        let (x, y) = ((s.u * bu as f64) as usize, (s.v * bv as f64) as usize);
                        counts[y.min(bv - 1) * bu + x.min(bu - 1)] += 1;
                    }
                }
                for y in 0..bv {
                    for x in 0..bu {
                        // The density's mass over the bin, by a 8 × 8 midpoint rule.
                        let mut mass = 0.0;
                        for sy in 0..8 {
                            for sx in 0..8 {
                                let u = (x as f64 + (sx as f64 + 0.5) / 8.0) / bu as f64;
                                let v = (y as f64 + (sy as f64 + 0.5) / 8.0) / bv as f64;
                                mass += warp.pdf_uv(u, v, upper);
                            }
                        }
                        let expected = mass / 64.0 / (bu * bv) as f64 * f64::from(n);
                        let got = f64::from(counts[y * bu + x]);
                        // Stratified draws are less noisy than Poisson: 5σ of Poisson.
                        assert!(
                            (got - expected).abs() <= 5.0 * expected.sqrt() + 2.0,
                            "edge {edge} upper {upper} bin ({x}, {y}): {got} vs {expected}"
                        );
                    }
                }
            }
        }
    }

    /// The density is the bilinear interpolant of the weights: between the centres of a
    /// lone bright node and its neighbours it falls linearly, so the ratio of the map's
    /// bilinear value to the density is the same everywhere in the bright node's support
    /// (up to sin θ, constant along a row): the exactness that makes a sun's light
    /// samples noiseless.
    #[test]
    fn density_is_proportional_to_the_bilinear_weights() {
        let (w, h) = (16, 8);
        let mut y = vec![0.0; w * h];
        y[3 * w + 5] = 1.0;
        let warp = BilinearWarp::new(&y, w, h, false).unwrap();
        let v = 3.5 / h as f64;
        let mut ratios = Vec::new();
        for k in 1..10 {
            let u = (4.5 + k as f64 * 0.2) / w as f64;
            let bilinear = 1.0 - (u * w as f64 - 5.5).abs();
            ratios.push(warp.pdf_uv(u, v, false) / bilinear);
        }
        for r in &ratios {
            assert!((r / ratios[0] - 1.0).abs() < 1e-6, "{ratios:?}");
        }
        assert_eq!(warp.pdf_uv(8.5 / w as f64, v, false), 0.0);
    }

    /// `sample_seeing_cells` draws what `sample` draws and names, once, the rows and cells
    /// it reads: the point lies between the two node rows named and in a cell of the range
    /// named, and `prefetch_cells` asks for those rows' cells at both ends of the range
    /// (stratified draws over a map wide enough for the column guide to narrow the search,
    /// both tables, with and without a horizon edge).
    #[test]
    fn seen_cells_hold_the_draws_cell() {
        let (w, h) = (256, 128);
        for edge in [false, true] {
            let warp = BilinearWarp::new(&weights(w, h), w, h, edge).unwrap();
            for upper in [false, true] {
                for i in 0..64 {
                    for j in 0..64 {
                        let (u1, u2) = ((i as f64 + 0.37) / 64.0, (j as f64 + 0.61) / 64.0);
                        let mut seen = Vec::new();
                        let s = warp
                            .sample_seeing_cells(u1, u2, upper, |a, b, lo, hi| {
                                seen.push((a, b, lo, hi));
                            })
                            .unwrap();
                        assert_eq!(Some(s), warp.sample(u1, u2, upper));
                        let [(a, b, lo, hi)] = seen[..] else {
                            panic!("{u1} {u2}: cells named {} times", seen.len());
                        };
                        let x = ((s.u * w as f64 - 0.5).floor() as i64).rem_euclid(w as i64);
                        assert!(
                            (lo as i64..=hi as i64).contains(&x),
                            "{u1} {u2}: cell {x} outside {lo}..={hi}"
                        );
                        let (va, vb) = ((a as f64 + 0.5) / h as f64, (b as f64 + 0.5) / h as f64);
                        let half = 0.5 / h as f64;
                        let inside = if a == b {
                            (s.v - va).abs() <= half + 1e-12
                        } else {
                            b == a + 1 && va - 1e-12 <= s.v && s.v <= vb + 1e-12
                        };
                        assert!(inside, "{u1} {u2}: v {} not between rows {a} and {b}", s.v);
                        let cell = |y: usize, x: usize| {
                            &warp.cumulative[y * (w + 1) + x] as *const [f32; 2] as usize
                        };
                        let mut asked = Vec::new();
                        warp.prefetch_cells(a, b, lo, hi, &mut |p| asked.push(p as usize));
                        assert_eq!(
                            asked,
                            [cell(a, lo), cell(a, hi + 1), cell(b, lo), cell(b, hi + 1)]
                        );
                    }
                }
            }
        }
    }

    /// The last cell with `c(x) ≤ target` by a search of all cells (`partition_point`).
    fn full_search(c: &[f64], target: f64) -> usize {
        let n = c.len() - 1;
        c[..n].partition_point(|&x| x <= target).clamp(1, n) - 1
    }

    /// Cumulative sums of a row with runs of empty cells and a spike, and of a second one.
    fn rows() -> [Vec<f64>; 2] {
        let cells = |f: &dyn Fn(usize) -> f64| {
            let mut c = vec![0.0];
            for x in 0..200 {
                c.push(c[x] + f(x));
            }
            c
        };
        [
            cells(&|x| if (40..90).contains(&x) { 0.0 } else { 1.0 + (x % 7) as f64 } + if x == 150 { 3e3 } else { 0.0 }),
            cells(&|x| if x < 120 { 0.0 } else { (x - 119) as f64 }),
        ]
    }

    /// `search_from` finds the cell a full search finds from any range, right or wrong,
    /// and the union of two rows' guide ranges holds the answer for each row and for blends
    /// of the two (module documentation), so that the steps after the search are rarely
    /// taken.
    #[test]
    fn guided_search_finds_the_full_searchs_cell() {
        let [a, b] = rows();
        let n = a.len() - 1;
        let (mut ga, mut gb) = (Vec::new(), Vec::new());
        let len = 50;
        guide_table(|x| a[x], n, len, &mut ga);
        guide_table(|x| b[x], n, len, &mut gb);
        for i in 0..4000 {
            let r = (f64::from(i) + 0.5) / 4000.0;
            let g = guide_index(r, len);
            for wa in [0.0, 0.25, 1.0] {
                let wb = 1.0 - wa;
                let blend: Vec<f64> = a.iter().zip(&b).map(|(x, y)| wa * x + wb * y).collect();
                let target = r * blend[n];
                let expected = full_search(&blend, target);
                let c = |x: usize| blend[x];
                let (lo, hi) = (ga[g].min(gb[g]), ga[g + 1].max(gb[g + 1]));
                let (lo, hi) = (lo as usize, hi as usize);
                assert!(
                    (lo..=hi).contains(&expected),
                    "r {r} wa {wa}: {expected} not in {lo}..={hi}"
                );
                assert_eq!(search_from(c, n, target, lo, hi), expected);
                for (lo, hi) in [
                    (0, n - 1),
                    (0, 0),
                    (n - 1, n - 1),
                    (expected + 3, expected + 9),
                    (0, expected / 2),
                ] {
                    assert_eq!(search_from(c, n, target, lo, hi), expected, "{lo}..={hi}");
                }
            }
        }
    }

    /// `sample_linear` inverts the linear density's cumulative distribution.
    #[test]
    fn sample_linear_inverts_the_cdf() {
        for (a, b) in [(1.0, 1.0), (0.0, 2.0), (3.0, 0.0), (0.5, 4.0)] {
            for k in 0..=10 {
                let x = f64::from(k) / 10.0 * ONE_MINUS_EPSILON;
                // F(x) = ∫₀ˣ ((1 − s) a + s b) ds / ((a + b) / 2).
                let cdf = (a * x + (b - a) * x * x / 2.0) / ((a + b) / 2.0);
                assert!((sample_linear(cdf, a, b) - x).abs() < 1e-9, "{a} {b} {x}");
            }
        }
    }
}
