//! Importance sampling of an environment map proportionally to luminance × solid angle.
//!
//! **Latlong maps** (the renderer's environments) are sampled with the density that is the
//! bilinear interpolant of node weights `Y sin θ` at the pixel centres, on the same lattice
//! as the radiance filter (`sampling/bilinear.rs`: Mitsuba 3's piecewise-bilinear `Marginal2D`
//! warp), so that a light sample's `L / p` is constant up to colour and `sin θ` inside a
//! cell. On the Mitsuba benchmark's HDRI scene (the sun in the map, 16 spp, same seed) the
//! relative RMSE fell from 0.0833 with the piecewise-constant pixel weights below to 0.0644
//! (`bench/mitsuba/README.md`).
//!
//! **Other projections** have a density piecewise constant over texture space `[0, 1]²`,
//! one value per pixel (as pbrt-v4's `PiecewiseConstant2D`, Pharr, Jakob and Humphreys,
//! *Physically Based Rendering*, 4th ed., §A.5 "Sampling Multidimensional Functions"),
//! with pixel weights
//!
//! ```text
//! wᵢ = ΔΩᵢ · (Yᵢ + max_{3×3} Y) / 2
//! ```
//!
//! with `ΔΩᵢ` the solid angle of the part of the pixel inside the projection's domain
//! (the Jacobian averaged over a 4 × 4 grid in the pixel) and `Y` the Rec.709 luminance:
//! proportional to `Y ΔΩ` on smooth parts of the map, and positive wherever the bilinear filter of
//! [`EnvironmentMap::radiance`] can be (its support is the 3×3 neighbourhood), so that the
//! estimator stays unbiased with that filter.
//!
//! There a pixel is drawn by inverting cumulative distributions, first a row from the row sums
//! (the marginal), then a column from that row's own table (the conditional; PBRT 4th ed.,
//! §A.5.3): each table holds, in 32-bit fixed point, the first of the `2³²` values of a
//! uniform `u32` that draw each entry, a binary search finds the entry of `u = b / 2³²`,
//! and where `b` falls inside the entry's values is the offset inside the pixel: `u₁`
//! gives the row and the vertical offset, `u₂` the column and the horizontal one. The warp
//! is monotonic in each number, as pbrt-v4's `PiecewiseConstant2D`: neighbouring sample
//! points map to neighbouring directions, so the stratification of Owen-scrambled Sobol'
//! points survives it. (An alias table (Walker 1977, Vose 1991), which this module used
//! before, draws in O(1) but sends neighbouring numbers to unrelated pixels: on the
//! Mitsuba benchmark's HDRI scene its light samples lost the stratification, and Mitsuba's
//! stratified samplers, with a monotonic warp, were 3–6× more efficient.) Entry `j` is
//! drawn with probability `Pⱼ = widthⱼ / 2³²`, computed from the stored table itself, so
//! that the density reported is exactly the one sampled.
//! The density over texture space is `p_uv = W H P_row P_column` (ideally `wⱼ W H / Σw`),
//! and over solid angle, by the change of variables (PBRT 4th ed., §2.4.1 and §12.5.2
//! (image infinite lights)),
//!
//! ```text
//! p_ω = p_uv / J(u, v),   J = |dω / (du dv)|   (latlong: J = 2π² sin θ, sin θ = √(1 − d_y²))
//! ```
//!
//! A map with no luminance at all is sampled uniformly over the sphere (`p_ω = 1/(4π)`).
//! [`EnvironmentSampler::pdf`] gives the same density as [`EnvironmentSampler::sample`]
//! reports, for multiple importance sampling. Sampling allocates nothing.
//!
//! # The `f32` path (latlong maps), laid out for the cache
//! Rendering reads the sampler at every path vertex, at random places of a map much larger
//! than a core's L2 cache, so its tables are packed to touch few cache lines:
//! * the bilinear warp's tables (`sampling/bilinear.rs`): `f32` node weights and each row's `f32`
//!   cumulative integral, `W + 1` entries; a draw searches the blend of two rows' tables
//!   from a guide table that puts it within a few cells of its answer;
//! * the radiance for lighting and a binary16 copy of the node weights for MIS weights are
//!   four binary16 numbers per pixel (8 bytes, half the size of `f32` texels), each channel
//!   scaled by a power of two to fit binary16's range; lights divide by the `f64` density
//!   of the warp and weigh with the binary16 one, interpolated from the same four texels as
//!   the radiance, on both sides of MIS, so the weights sum to 1 (up to the `f32` round
//!   trip of the texture point through the direction, where the density is steep);
//!   what is seen directly (camera rays) reads the map's own `f32` pixels;
//! * [`EnvironmentSampler::start_draw`] / [`EnvironmentSampler::finish_draw`] split a
//!   draw into its table reads and the rest, so that a caller can put independent work in
//!   between; and a second distribution, its node rows weighted by `max(cos θ, 0)`
//!   (`start_draw(bits, true)`), lets an up-facing surface spend next to no sample below
//!   its horizon.

use crate::environment::{rgb_luminance, EnvironmentMap};
use crate::projection::{LatLong, Projection, ProjectionKind};
use glam::{DVec3, Vec3A, Vec4};
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

mod bilinear;
use bilinear::BilinearWarp;

/// The largest `f64` below 1, so that a sample `u = 1` stays inside the last bin.
const ONE_MINUS_EPSILON: f64 = 1.0 - f64::EPSILON / 2.0;

/// The latlong Jacobian over `sin θ`: `2π²` sr per unit texture area.
const LATLONG_JACOBIAN_OVER_SIN: f64 = TAU * PI;

/// A direction drawn by [`EnvironmentSampler::sample`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvironmentSample {
    /// Unit world direction towards the environment.
    pub direction: DVec3,
    /// Probability density of `direction` with respect to solid angle, sr⁻¹.
    pub pdf_solid_angle: f64,
    /// RGB radiance seen there, W·m⁻²·sr⁻¹ ([`EnvironmentMap::radiance`], looked up at
    /// the sampled texture point).
    pub rgb_radiance: [f32; 3],
}

/// `2³²`: the number of values a uniform `u32` takes, the scale of the fixed-point
/// cumulative tables ([`cdf_table`]).
const FULL_RANGE: u64 = 1 << 32;

/// One slot of a row's column table, with the density of its pixel: 8 bytes, so that the
/// tables of the rows in use take little cache.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ColumnSlot {
    /// First of the `2³²` values of a uniform `u32` that draw this column ([`cdf_table`]).
    start: u32,
    /// Density over texture space `p_uv` of the pixel.
    pdf_uv: f32,
}

/// The entry that uniform `bits` draws from a table of `n` entries whose `j`th starts at
/// `start(j)` ([`cdf_table`]; `start(0) = 0`): the last entry starting at or below `bits`
/// (so never one of width 0), found by binary search, and the offset inside it,
/// `(bits − start + ½) / width` in `[0, 1)`. The draw is monotonic: a larger `bits` gives
/// the same entry with a larger offset or a later entry.
#[inline]
fn draw_cdf(n: usize, start: impl Fn(usize) -> u32, bits: u32) -> (usize, f32) {
    let (mut lo, mut len) = (0usize, n);
    // Branch-free lower bound over `start(j) ≤ bits` (the invariant: start(lo) ≤ bits).
    while len > 1 {
        let half = len / 2;
        if start(lo + half) <= bits {
            lo += half;
        }
        len -= half;
    }
    let begin = start(lo);
    let end = if lo + 1 < n {
        u64::from(start(lo + 1))
    } else {
        FULL_RANGE
    };
    let width = (end - u64::from(begin)) as f32;
    let offset = ((bits - begin) as f32 + 0.5) / width;
    (lo, offset.min(ONE_MINUS_EPSILON_F32))
}

/// [`draw_cdf`] for a uniform `u` in `[0, 1)` with up to 53 random bits: the entry from
/// `⌊2³² u⌋`, the offset from all of `u`'s bits.
fn draw_cdf_f64(n: usize, start: impl Fn(usize) -> u32, u: f64) -> (usize, f64) {
    let t = unit(u) * FULL_RANGE as f64;
    let (j, _) = draw_cdf(n, &start, (t as u64).min(FULL_RANGE - 1) as u32);
    let end = if j + 1 < n {
        u64::from(start(j + 1))
    } else {
        FULL_RANGE
    };
    let begin = f64::from(start(j));
    (j, unit((t - begin) / (end as f64 - begin)))
}

/// The largest `f32` below 1.
const ONE_MINUS_EPSILON_F32: f32 = 1.0 - f32::EPSILON / 2.0;
/// A direction drawn by [`EnvironmentSampler::sample_bits`], in `f32`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvironmentSampleF32 {
    /// Unit world direction towards the environment.
    pub direction: Vec3A,
    /// Probability density of `direction` with respect to solid angle, sr⁻¹.
    pub pdf_solid_angle: f32,
    /// The density for multiple-importance-sampling weights, sr⁻¹: `pdf_solid_angle` with
    /// its texture-space factor rounded to binary16 (relative difference below 2⁻¹¹),
    /// as [`EnvironmentSampler::radiance_mis_pdf_f32`] gives it for the direction, so that
    /// the weights of light and BSDF samples sum to one; divide by `pdf_solid_angle`.
    pub mis_pdf_solid_angle: f32,
    /// RGB radiance seen there, W·m⁻²·sr⁻¹ (bilinear, at the sampled texture point).
    pub rgb_radiance: [f32; 3],
}

/// A draw begun by [`EnvironmentSampler::start_draw`]: the random bits, and for the `f32`
/// path the pixel drawn, the offsets inside it and its density `p_uv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvironmentDraw {
    bits: [u32; 2],
    /// `(x, y)` of the pixel.
    pixel: [u32; 2],
    /// Offsets `(du, dv)` inside the pixel, in `[0, 1)`.
    offset: [f32; 2],
    /// Density over texture space `p_uv` of the point, under the distribution drawn from.
    pdf_uv: f32,
    /// Texture point `(u, v)` drawn.
    uv: [f32; 2],
    /// Whether it was drawn from the upper distribution ([`EnvironmentSampler::start_draw`]).
    upper: bool,
}

/// Binary16 (IEEE 754-2008 §3.6, 5 exponent and 10 fraction bits, bias 15) bit pattern of
/// `x`, rounded to nearest even; `|x|` at most 65504 (the largest binary16), else it
/// saturates there. The magnitude is built in binary32 arithmetic: for `|x| ≥ 2⁻¹⁴` (normal)
/// `|x| · 2⁻¹¹²` is exact and its bit pattern, rounded at bit 13, is the binary16 pattern
/// (the exponent biases differ by 127 − 15 = 112 and the fractions by 23 − 10 = 13 bits);
/// below, the subnormal fraction is `round(|x| · 2²⁴)`.
fn f16_bits(x: f32) -> u16 {
    let sign = if x.is_sign_negative() { 0x8000 } else { 0 };
    let a = x.abs().min(65504.0);
    let magnitude = if a >= 1.0 / 16384.0 {
        let b = (a * f32::from_bits((127 - HALF_EXPONENT_SHIFT) << 23)).to_bits();
        (b + 0x0fff + ((b >> 13) & 1)) >> 13
    } else {
        (a * 16_777_216.0).round_ties_even() as u32
    };
    sign | magnitude as u16
}

/// Exponent-bias difference between binary32 and binary16, 127 − 15.
const HALF_EXPONENT_SHIFT: u32 = 112;

/// Value of binary16 pattern `h` times 2⁻¹¹²: its sign and magnitude bits moved into
/// binary32 position (normal and subnormal binary16 alike become binary32 values exactly
/// 2¹¹² smaller, [`f16_bits`]); no infinities or NaNs are ever stored.
#[inline]
fn f16_scaled(h: u16) -> f32 {
    let h = u32::from(h);
    f32::from_bits(((h & 0x8000) << 16) | ((h & 0x7fff) << 13))
}

/// `(sin, cos)` of `α + δ` from `(sin α, cos α)` and `0 ≤ δ ≤ 0.1` rad: the angle-sum
/// formulas with the Taylor series `sin δ = δ − δ³/3! + δ⁵/5!`, `cos δ = 1 − δ²/2! + δ⁴/4!
/// − δ⁶/6!` (Abramowitz and Stegun, *Handbook of Mathematical Functions*, 4.3.16, 4.3.17,
/// 4.3.65, 4.3.66), whose first omitted terms are below 2·10⁻¹¹ at δ = 0.1.
#[inline]
fn rotate_small((sin_a, cos_a): (f32, f32), d: f32) -> (f32, f32) {
    let d2 = d * d;
    let sin_d = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0)));
    let cos_d = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));
    (sin_a * cos_d + cos_a * sin_d, cos_a * cos_d - sin_a * sin_d)
}

/// `2ⁿ` in `f32`, for `n` in `[−126, 127]`.
fn pow2(n: i32) -> f32 {
    f32::from_bits(((127 + n) as u32) << 23)
}

/// Binary16 texels of a latlong map (module documentation of [`EnvironmentSampler`]): each
/// pixel's RGB radiance divided by `2^e_rgb` and `p_uv` divided by `2^e_pdf`, with the
/// power-of-two exponents chosen so that the largest value is at most 65504; `None` if a
/// value is not finite or the range needs `e > 15` (the decoding factor `2^(112 + e)` must
/// be a finite `f32`). Values below `2^(e − 24)` become 0 (binary16's smallest subnormal).
/// Returns the texels and the decoding factors of [`f16_scaled`] for each channel.
fn half_texels(rgb: &[[f32; 3]], pdf_uv: &[f32]) -> Option<(Vec<[u16; 4]>, Vec4)> {
    let exponent = |max: f32| -> Option<i32> {
        if !max.is_finite() {
            return None;
        }
        let e = if max > 0.0 {
            (f64::from(max) / 65504.0).log2().ceil().max(-100.0) as i32
        } else {
            0
        };
        // log2 rounding: make sure the largest value fits.
        let e = if max / pow2(e) > 65504.0 { e + 1 } else { e };
        (e <= 15).then_some(e)
    };
    let max_rgb = rgb.iter().flatten().fold(0.0f32, |m, &c| m.max(c.abs()));
    let max_pdf = pdf_uv.iter().fold(0.0f32, |m, &p| m.max(p.abs()));
    let (e_rgb, e_pdf) = (exponent(max_rgb)?, exponent(max_pdf)?);
    let (k_rgb, k_pdf) = (pow2(-e_rgb), pow2(-e_pdf));
    let texels = rgb
        .iter()
        .zip(pdf_uv)
        .map(|(p, &pdf)| {
            [
                f16_bits(p[0] * k_rgb),
                f16_bits(p[1] * k_rgb),
                f16_bits(p[2] * k_rgb),
                f16_bits(pdf * k_pdf),
            ]
        })
        .collect();
    let s_rgb = pow2(HALF_EXPONENT_SHIFT as i32 + e_rgb);
    let scale = Vec4::new(
        s_rgb,
        s_rgb,
        s_rgb,
        pow2(HALF_EXPONENT_SHIFT as i32 + e_pdf),
    );
    Some((texels, scale))
}

/// An environment map with its sampling distribution (module documentation).
#[derive(Debug, Clone)]
pub struct EnvironmentSampler {
    map: EnvironmentMap,
    /// Cumulative table over rows: each row's first value ([`cdf_table`]).
    rows: Vec<u32>,
    /// One cumulative table over columns per row, `W` slots each, with each pixel's
    /// density over texture space `p_uv`, row-major.
    columns: Vec<ColumnSlot>,
    /// Latlong maps: the piecewise-bilinear distribution ([`bilinear`]), which replaces
    /// `rows` and `columns` (empty then); `None` for other projections and black maps.
    bilinear: Option<BilinearWarp>,
    /// Latlong maps: each pixel's scaled RGB radiance and `p_uv` in one 8-byte texel of
    /// four binary16 numbers ([`half_texels`]), row-major, for the `f32` path, so that a
    /// lookup reads the density for MIS weights with the bilinear taps (the pixel that a
    /// texture point falls in is one of its four taps) and the map takes half the cache
    /// of `f32` texels; empty otherwise (and when the map's range does not fit).
    texels: Vec<[u16; 4]>,
    /// Decoding factors of the texels' channels ([`f16_scaled`] times this).
    texel_scale: Vec4,
    /// `(sin, cos)` of the pixel corners' angles for the `f32` path of latlong maps at
    /// least 64 × 32 pixels (so that a pixel spans at most 0.1 rad, [`rotate_small`]):
    /// `φₓ = 2π (x / W − ½)` for the `W` columns, then `θ_y = π y / H` for the `H` rows;
    /// empty otherwise.
    corner_angles: Vec<(f32, f32)>,
    /// `Σ wᵢ`; 0 selects the uniform fallback.
    total_weight: f64,
}

/// Sub-points per pixel side for [`pixel_domain_solid_angle`].
const DOMAIN_SUBSAMPLES: u32 = 4;

/// Solid angle (sr) of the part of pixel `(x, y)` inside the projection's domain: the
/// Jacobian averaged over a stratified `4 × 4` grid times the pixel's texture area. Unlike
/// [`crate::Projection::pixel_solid_angle`] (zero when the centre is outside) it is
/// positive for every rim pixel of a disk projection that the domain touches, so that
/// the bilinear radiance there can be sampled.
fn pixel_domain_solid_angle(
    projection: &dyn crate::Projection,
    x: usize,
    y: usize,
    width: u32,
    height: u32,
) -> f64 {
    let (w, h) = (f64::from(width), f64::from(height));
    let n = f64::from(DOMAIN_SUBSAMPLES);
    let mut sum = 0.0;
    for sy in 0..DOMAIN_SUBSAMPLES {
        let v = (y as f64 + (f64::from(sy) + 0.5) / n) / h;
        for sx in 0..DOMAIN_SUBSAMPLES {
            let u = (x as f64 + (f64::from(sx) + 0.5) / n) / w;
            sum += projection.jacobian(u, v);
        }
    }
    sum / (n * n * w * h)
}

/// The fixed-point cumulative table of `weights` (non-negative, with a positive finite
/// sum), the discrete half of pbrt-v4's `PiecewiseConstant1D` (PBRT 4th ed., §A.4.2, in
/// integers): entry `j` is drawn by the `widthⱼ` consecutive values of a uniform `u32`
/// from `startⱼ` on ([`draw_cdf`]), `widthⱼ = ⌊2³² wⱼ / Σw⌋`, at least 1 for a positive
/// weight (so that every entry with weight keeps a positive probability), the rounding
/// rest given to the widest entry; when the table ends in entries without weight, the last
/// of them holds the final value `2³² − 1` (drawn with probability 2⁻³², density 0: no
/// sample). Inverting a cumulative distribution keeps neighbouring random numbers on
/// neighbouring entries, so that the stratification of low-discrepancy points survives the
/// warp (an alias table, O(1) but not monotonic, scatters it). Returns the starts and
/// `n Pⱼ = n widthⱼ / 2³²` of each entry (0 without weight), exact for the table drawn
/// from, so that the density reported is the one sampled (1 for every entry of a uniform
/// table).
fn cdf_table(weights: &[f64]) -> (Vec<u32>, Vec<f64>) {
    let n = weights.len();
    let total: f64 = weights.iter().sum();
    let mut widths: Vec<u64> = weights
        .iter()
        .map(|&w| {
            if w > 0.0 {
                ((w / total * FULL_RANGE as f64) as u64).clamp(1, FULL_RANGE)
            } else {
                0
            }
        })
        .collect();
    let trailing_zero = weights.last().is_some_and(|&w| w <= 0.0);
    let target = FULL_RANGE - u64::from(trailing_zero);
    let widest = (0..n).max_by_key(|&j| widths[j]).unwrap_or(0);
    let sum: u64 = widths.iter().sum();
    // The rest is at most n (the floors) below or n (the raised 1s) above the target,
    // and the widest entry holds at least 2³² / n.
    widths[widest] = (widths[widest] + target).saturating_sub(sum);
    if trailing_zero {
        widths[n - 1] = 1;
    }
    let mut starts = Vec::with_capacity(n);
    let mut next = 0u64;
    for &w in &widths {
        starts.push(next.min(FULL_RANGE - 1) as u32);
        next += w;
    }
    let mass = widths
        .iter()
        .zip(weights)
        .map(|(&w, &weight)| {
            if weight > 0.0 {
                w as f64 * n as f64 / FULL_RANGE as f64
            } else {
                0.0
            }
        })
        .collect();
    (starts, mass)
}
/// `u` clamped to `[0, 1)`, 0 for NaN.
fn unit(u: f64) -> f64 {
    if u.is_nan() {
        0.0
    } else {
        u.clamp(0.0, ONE_MINUS_EPSILON)
    }
}

impl EnvironmentSampler {
    /// Builds the distribution of `map` (rows in parallel).
    pub fn new(map: EnvironmentMap) -> Self {
        let (width, height) = (map.image().width(), map.image().height());
        let (w, h) = (width as usize, height as usize);
        let projection = map.projection();
        let latlong = map.kind() == ProjectionKind::LatLong;
        let luminance: Vec<f64> = map
            .image()
            .pixels()
            .enumerate()
            .map(|(i, p)| {
                if map.pixel_inside((i % w) as u32, (i / w) as u32) {
                    rgb_luminance(p)
                } else {
                    0.0
                }
            })
            .collect();
        if latlong {
            return Self::new_latlong(map, &luminance);
        }
        let wraps = map.wraps_horizontally();
        let mut weights = vec![0.0; w * h];
        weights.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, weight) in row.iter_mut().enumerate() {
                let omega = pixel_domain_solid_angle(projection, x, y, width, height);
                if omega <= 0.0 {
                    continue;
                }
                let mut max = 0.0f64;
                for ny in y.saturating_sub(1)..(y + 2).min(h) {
                    for dx in [-1isize, 0, 1] {
                        let nx = x as isize + dx;
                        let nx = if wraps {
                            nx.rem_euclid(w as isize) as usize
                        } else if nx < 0 || nx >= w as isize {
                            continue;
                        } else {
                            nx as usize
                        };
                        max = max.max(luminance[ny * w + nx]);
                    }
                }
                *weight = omega * 0.5 * (luminance[y * w + x] + max);
            }
        });
        let row_sums: Vec<f64> = weights.par_chunks(w).map(|row| row.iter().sum()).collect();
        let total_weight: f64 = row_sums.iter().sum();
        if !(total_weight > 0.0 && total_weight.is_finite()) {
            return Self::dark(map);
        }
        let (rows, row_mass) = cdf_table(&row_sums);
        let mut columns = vec![
            ColumnSlot {
                start: 0,
                pdf_uv: 0.0
            };
            w * h
        ];
        columns
            .par_chunks_mut(w)
            .zip(weights.par_chunks(w))
            .zip(row_sums.par_iter().zip(row_mass.par_iter()))
            .for_each(|((table, weights), (&sum, &mass))| {
                let (starts, column_mass) = if sum > 0.0 {
                    cdf_table(weights)
                } else {
                    // Drawn with probability 2⁻³² at most, density 0: equal widths.
                    let starts = (0..w as u64).map(|x| (x * FULL_RANGE / w as u64) as u32);
                    (starts.collect(), vec![0.0; w])
                };
                for ((c, start), m) in table.iter_mut().zip(starts).zip(column_mass) {
                    *c = ColumnSlot {
                        start,
                        pdf_uv: (mass * m) as f32,
                    };
                }
            });
        Self {
            map,
            rows,
            columns,
            bilinear: None,
            corner_angles: Vec::new(),
            texels: Vec::new(),
            texel_scale: Vec4::ZERO,
            total_weight,
        }
    }

    /// The sampler of a map with no light to sample (zero total weight): it draws nothing.
    fn dark(map: EnvironmentMap) -> Self {
        Self {
            map,
            rows: Vec::new(),
            columns: Vec::new(),
            bilinear: None,
            texels: Vec::new(),
            texel_scale: Vec4::ZERO,
            corner_angles: Vec::new(),
            total_weight: 0.0,
        }
    }

    /// [`Self::new`] for a latlong map: the piecewise-bilinear distribution of `Y sin θ`
    /// ([`bilinear`]) with the `f32` path's texels and pixel-corner angles.
    fn new_latlong(map: EnvironmentMap, luminance: &[f64]) -> Self {
        let (width, height) = (map.image().width(), map.image().height());
        let (w, h) = (width as usize, height as usize);
        let Some(warp) = BilinearWarp::new(luminance, w, h, map.has_horizon_edge()) else {
            return Self::dark(map);
        };
        let scale = map.scale();
        let rgb: Vec<[f32; 3]> = map.image().pixels().map(|p| p.map(|c| c * scale)).collect();
        let (texels, texel_scale) =
            half_texels(&rgb, warp.nodes()).unwrap_or((Vec::new(), Vec4::ZERO));
        Self {
            map,
            rows: Vec::new(),
            columns: Vec::new(),
            bilinear: Some(warp),
            corner_angles: if !texels.is_empty() && w >= 64 && h >= 32 {
                (0..w)
                    .map(|x| (TAU * (x as f64 / w as f64 - 0.5)).sin_cos())
                    .chain((0..h).map(|y| (PI * y as f64 / h as f64).sin_cos()))
                    .map(|(s, c)| (s as f32, c as f32))
                    .collect()
            } else {
                Vec::new()
            },
            texels,
            texel_scale,
            total_weight: 1.0,
        }
    }

    /// The map being sampled.
    pub fn map(&self) -> &EnvironmentMap {
        &self.map
    }

    /// Whether the map has no luminance and is sampled uniformly over the sphere.
    pub fn is_uniform(&self) -> bool {
        self.total_weight <= 0.0
    }

    /// Draws a direction from two uniform numbers in `[0, 1)` (values outside are
    /// clamped). `None` in the rare case that the point falls in the part of a rim pixel
    /// outside a disk projection's domain, or exactly on a latlong pole: count it as a zero
    /// contribution. The row and the vertical offset come from `u1`, the column and the
    /// horizontal offset from `u2`, each from the bits below the first `log₂ H` (`log₂ W`),
    /// so pass uniforms with many more random bits than that (up to 53).
    pub fn sample(&self, u1: f64, u2: f64) -> Option<EnvironmentSample> {
        self.sample_accepting(u1, u2, |_| true)
    }

    /// [`Self::sample`], but `None` without looking the radiance up when `accept` refuses
    /// the world direction drawn (e.g. one below a surface, whose contribution is zero
    /// anyway): the same directions and densities from the same numbers.
    pub fn sample_accepting(
        &self,
        u1: f64,
        u2: f64,
        accept: impl FnOnce(DVec3) -> bool,
    ) -> Option<EnvironmentSample> {
        let (u1, u2) = (unit(u1), unit(u2));
        if self.is_uniform() {
            // Uniform sphere: z = 1 − 2ξ₁, φ = 2πξ₂ (PBRT 4th ed., §A.5.2).
            let z = 1.0 - 2.0 * u1;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let (sin, cos) = (TAU * u2).sin_cos();
            let direction = DVec3::new(r * cos, r * sin, z);
            if !accept(direction) {
                return None;
            }
            return Some(EnvironmentSample {
                direction,
                pdf_solid_angle: 1.0 / (4.0 * PI),
                rgb_radiance: self.map.radiance(direction),
            });
        }
        let (width, height) = (self.map.image().width(), self.map.image().height());
        let (u, v, pdf_uv) = if let Some(warp) = &self.bilinear {
            let s = warp.sample(u1, u2, false)?;
            (s.u, s.v, s.pdf_uv)
        } else {
            let w = width as usize;
            let (y, dv) = draw_cdf_f64(self.rows.len(), |s| self.rows[s], u1);
            let row = &self.columns[y * w..(y + 1) * w];
            let (x, du) = draw_cdf_f64(w, |s| row[s].start, u2);
            let u = (x as f64 + du) / f64::from(width);
            let v = (y as f64 + dv) / f64::from(height);
            (u, v, f64::from(row[x].pdf_uv))
        };
        let (local, jacobian) = if self.map.kind() == ProjectionKind::LatLong {
            // The inverse map of `LatLong::uv_to_direction`, keeping sin θ for J = 2π² sin θ.
            let (sin_t, cos_t) = (PI * v).sin_cos();
            let (sin_p, cos_p) = (TAU * (u - 0.5)).sin_cos();
            (
                DVec3::new(sin_t * sin_p, cos_t, -sin_t * cos_p),
                LATLONG_JACOBIAN_OVER_SIN * sin_t,
            )
        } else {
            let projection = self.map.projection();
            (projection.uv_to_direction(u, v)?, projection.jacobian(u, v))
        };
        if jacobian <= 0.0 {
            return None;
        }
        let direction = self.map.map_to_world(local);
        if !accept(direction) {
            return None;
        }
        Some(EnvironmentSample {
            direction,
            pdf_solid_angle: pdf_uv / jacobian,
            rgb_radiance: self.map.bilinear_uv(u, v),
        })
    }

    /// Texture point `(u, v)` of world direction `d` and the Jacobian there; `None` outside
    /// the map's domain or for a zero or non-finite direction. Latlong: `J = 2π² sin θ`
    /// with `sin θ = √(1 − d_y²)` of the normalised direction, no further trigonometry.
    fn locate(&self, d: DVec3) -> Option<(f64, f64, f64)> {
        let local = self.map.world_to_map(d);
        if self.map.kind() == ProjectionKind::LatLong {
            let n = local.try_normalize().filter(|n| n.is_finite())?;
            let (u, v) = LatLong.direction_to_uv(n)?;
            let sin_t = (1.0 - n.y * n.y).max(0.0).sqrt();
            Some((u, v, LATLONG_JACOBIAN_OVER_SIN * sin_t))
        } else {
            let projection = self.map.projection();
            let (u, v) = projection.direction_to_uv(local)?;
            Some((u, v, projection.jacobian(u, v)))
        }
    }

    /// Solid-angle density at texture point `(u, v)` with Jacobian `jacobian`.
    fn pdf_at(&self, u: f64, v: f64, jacobian: f64) -> f64 {
        if jacobian <= 0.0 {
            return 0.0;
        }
        if let Some(warp) = &self.bilinear {
            return warp.pdf_uv(u, v, false) / jacobian;
        }
        let (x, y) = self.map.pixel_at(u, v);
        let pdf_uv =
            self.columns[y as usize * self.map.image().width() as usize + x as usize].pdf_uv;
        f64::from(pdf_uv) / jacobian
    }

    /// Density (sr⁻¹) with which [`Self::sample`] draws world direction `d`; 0 outside the
    /// map's domain or for a zero or non-finite direction.
    pub fn pdf(&self, d: DVec3) -> f64 {
        if !d.is_finite() || d == DVec3::ZERO {
            return 0.0;
        }
        if self.is_uniform() {
            return 1.0 / (4.0 * PI);
        }
        self.locate(d)
            .map_or(0.0, |(u, v, jacobian)| self.pdf_at(u, v, jacobian))
    }

    /// [`EnvironmentMap::radiance`] and [`Self::pdf`] of world direction `d` together,
    /// mapping `d` to texture space once: (RGB radiance W·m⁻²·sr⁻¹, density sr⁻¹).
    pub fn radiance_pdf(&self, d: DVec3) -> ([f32; 3], f64) {
        if !d.is_finite() || d == DVec3::ZERO {
            return ([0.0; 3], 0.0);
        }
        if self.is_uniform() {
            return (self.map.radiance(d), 1.0 / (4.0 * PI));
        }
        match self.locate(d) {
            Some((u, v, jacobian)) => (self.map.bilinear_uv(u, v), self.pdf_at(u, v, jacobian)),
            None => ([0.0; 3], 0.0),
        }
    }

    /// [`Self::sample_accepting`] in `f32`, from two 32-bit uniform random numbers
    /// `bits = [b₁, b₂]` (`uᵢ = (bᵢ + ½) / 2³²`): `b₁` picks `v`, `b₂` `u`. For a latlong
    /// map the draw is the bilinear warp's (`sampling/bilinear.rs`), the direction `f32` from the
    /// tabulated pixel corners and the radiance from the four binary16 texels around the
    /// point; other projections and the uniform fallback take the `f64` path. The density
    /// reported is the one [`Self::pdf_f32`] gives for the direction, the MIS density the
    /// one [`Self::radiance_mis_pdf_f32`] gives (both up to the `f32` round trip of the
    /// texture point through the direction, times the density's slope there).
    pub fn sample_bits(
        &self,
        bits: [u32; 2],
        accept: impl FnOnce(Vec3A) -> bool,
    ) -> Option<EnvironmentSampleF32> {
        self.finish_draw(self.start_draw(bits, false), accept)
    }

    /// The first half of [`Self::sample_bits`]: the texture point and its density, read
    /// from the tables. A caller with independent work (shading the
    /// surface, sampling its BSDF) does it before [`Self::finish_draw`], so that these
    /// memory reads complete meanwhile.
    ///
    /// With `upper` (and [`Self::has_upper_rows`]) the point comes from the distribution
    /// whose node rows are weighted by `max(cos θ, 0)`, for a surface facing up (`+y` in
    /// the map's frame, which the rotation about `y` keeps): rows count as much as they
    /// light the surface, and only the half row under the horizon next to the last
    /// weighted node row gets samples below it. This is another light-sampling
    /// distribution; weight escaped rays against the same one
    /// ([`Self::radiance_mis_pdf_f32`] with the same `upper`).
    #[inline]
    pub fn start_draw(&self, bits: [u32; 2], upper: bool) -> EnvironmentDraw {
        self.start_draw_prefetching(bits, upper, &mut |_| {})
    }

    /// [`Self::start_draw`], asking the cache (`prefetch(address)`, the caller's prefetch
    /// instruction) for the cells its column search reads and the texels that
    /// [`Self::finish_draw`] reads, as soon as the draw knows where they are: the search
    /// then waits for its rows once, and the radiance lookup not at all. The draw is
    /// unchanged.
    pub fn start_draw_prefetching(
        &self,
        bits: [u32; 2],
        upper: bool,
        prefetch: &mut impl FnMut(*const u8),
    ) -> EnvironmentDraw {
        let empty = EnvironmentDraw {
            bits,
            pixel: [0; 2],
            offset: [0.0; 2],
            pdf_uv: 0.0,
            uv: [0.0; 2],
            upper: false,
        };
        let Some(warp) = self.bilinear.as_ref().filter(|_| !self.texels.is_empty()) else {
            return empty;
        };
        let upper = upper && warp.has_upper();
        let [u1, u2] = bits.map(|b| (f64::from(b) + 0.5) / FULL_RANGE as f64);
        let cells = |a: usize, b: usize, lo: usize, hi: usize| {
            warp.prefetch_cells(a, b, lo, hi, prefetch);
            self.prefetch_texels(a, b, lo, hi + 1, prefetch);
        };
        let Some(s) = warp.sample_seeing_cells(u1, u2, upper, cells) else {
            return empty;
        };
        let (w, h) = (self.map.image().width(), self.map.image().height());
        let (fx, fy) = (s.u * f64::from(w), s.v * f64::from(h));
        let (x, y) = ((fx as u32).min(w - 1), (fy as u32).min(h - 1));
        EnvironmentDraw {
            bits,
            pixel: [x, y],
            offset: [
                (fx - f64::from(x)).clamp(0.0, ONE_MINUS_EPSILON) as f32,
                (fy - f64::from(y)).clamp(0.0, ONE_MINUS_EPSILON) as f32,
            ],
            pdf_uv: s.pdf_uv as f32,
            uv: [s.u as f32, s.v as f32],
            upper,
        }
    }

    /// Calls `prefetch` with the addresses of the texels of rows `a` and `b` at columns
    /// `first` and `last` (modulo the width): the ends of what a draw between them looks up.
    fn prefetch_texels(
        &self,
        a: usize,
        b: usize,
        first: usize,
        last: usize,
        prefetch: &mut impl FnMut(*const u8),
    ) {
        let w = self.map.image().width() as usize;
        for y in [a, b] {
            for x in [first, last] {
                prefetch((&self.texels[y * w + x % w] as *const [u16; 4]).cast());
            }
        }
    }

    /// Whether [`Self::start_draw`] has the upper distribution (latlong maps with light
    /// above the horizon, on the `f32` path).
    pub fn has_upper_rows(&self) -> bool {
        !self.texels.is_empty() && self.bilinear.as_ref().is_some_and(BilinearWarp::has_upper)
    }

    /// The second half of [`Self::sample_bits`]: the direction, `accept`, the radiance.
    pub fn finish_draw(
        &self,
        draw: EnvironmentDraw,
        accept: impl FnOnce(Vec3A) -> bool,
    ) -> Option<EnvironmentSampleF32> {
        if self.texels.is_empty() {
            let u = draw.bits.map(|b| (f64::from(b) + 0.5) / 4_294_967_296.0);
            let s = self.sample_accepting(u[0], u[1], |d| accept(d.as_vec3a()))?;
            return Some(EnvironmentSampleF32 {
                direction: s.direction.as_vec3a(),
                pdf_solid_angle: s.pdf_solid_angle as f32,
                mis_pdf_solid_angle: s.pdf_solid_angle as f32,
                rgb_radiance: s.rgb_radiance,
            });
        }
        if draw.pdf_uv <= 0.0 {
            return None;
        }
        let (width, height) = (self.map.image().width(), self.map.image().height());
        let w = width as usize;
        let [x, y] = draw.pixel.map(|c| c as usize);
        let [du, dv] = draw.offset;
        let [u, v] = draw.uv;
        // The inverse map of `LatLong::uv_to_direction`, keeping sin θ for J = 2π² sin θ:
        // θ = π v, φ = 2π (u − ½), from the tabulated pixel corners.
        let ((sin_t, cos_t), (sin_p, cos_p)) = if self.corner_angles.is_empty() {
            (
                (std::f32::consts::PI * v).sin_cos(),
                (std::f32::consts::TAU * (u - 0.5)).sin_cos(),
            )
        } else {
            let theta = self.corner_angles[w + y];
            let phi = self.corner_angles[x];
            (
                rotate_small(theta, std::f32::consts::PI * dv / height as f32),
                rotate_small(phi, std::f32::consts::TAU * du / width as f32),
            )
        };
        let jacobian = LATLONG_JACOBIAN_OVER_SIN as f32 * sin_t;
        if jacobian <= 0.0 {
            return None;
        }
        let local = Vec3A::new(sin_t * sin_p, cos_t, -sin_t * cos_p);
        let direction = self.map.map_to_world_f32(local);
        if !accept(direction) {
            return None;
        }
        let texel = self.texel_bilinear(u, v, draw.upper);
        Some(EnvironmentSampleF32 {
            direction,
            pdf_solid_angle: draw.pdf_uv / jacobian,
            mis_pdf_solid_angle: texel.w / jacobian,
            rgb_radiance: [texel.x, texel.y, texel.z],
        })
    }

    /// Bilinear RGB radiance (W·m⁻²·sr⁻¹) of world direction `d` and the density for
    /// multiple-importance-sampling weights (sr⁻¹; `EnvironmentSampleF32::
    /// mis_pdf_solid_angle`, within 2⁻¹¹ of [`Self::pdf_f32`]), in `f32`, mapping `d` to
    /// texture space once (latlong maps; others convert to the `f64` path, where the MIS
    /// density is the exact one): the texture point by [`LatLong::direction_to_uv_f32`],
    /// radiance and `p_uv` from the same four binary16 texels, the density
    /// `p_uv / (2π² sin θ)` with `sin θ = √(1 − d_y²)`. With `upper`, the density of
    /// [`Self::start_draw`]'s upper distribution.
    pub fn radiance_mis_pdf_f32(&self, d: Vec3A, upper: bool) -> ([f32; 3], f32) {
        if self.texels.is_empty() {
            let (r, p) = self.radiance_pdf(d.as_dvec3());
            return (r, p as f32);
        }
        let Some((u, v, sin_t)) = LatLong::direction_to_uv_f32(self.map.world_to_map_f32(d)) else {
            return ([0.0; 3], 0.0);
        };
        let texel = self.texel_bilinear(u, v, upper && self.has_upper_rows());
        let jacobian = LATLONG_JACOBIAN_OVER_SIN as f32 * sin_t;
        let pdf = if jacobian > 0.0 {
            texel.w / jacobian
        } else {
            0.0
        };
        ([texel.x, texel.y, texel.z], pdf)
    }

    /// [`EnvironmentMap::radiance_f32`]: the map's own `f32` pixels, not the binary16
    /// texels, for what is seen directly (camera rays, specular paths), so that it shows
    /// the map exactly; lighting reads the texels ([`Self::sample_bits`],
    /// [`Self::radiance_mis_pdf_f32`]), within 2⁻¹¹ of it.
    pub fn radiance_f32(&self, d: Vec3A) -> [f32; 3] {
        self.map.radiance_f32(d)
    }

    /// Texel `i` decoded: scaled RGB radiance, W·m⁻²·sr⁻¹, and `p_uv` (rounded to binary16).
    #[cfg(test)]
    fn texel(&self, i: usize) -> Vec4 {
        Vec4::from_array(self.texels[i].map(f16_scaled)) * self.texel_scale
    }

    /// The bilinear filter of [`EnvironmentMap::radiance`] over the texels: RGB radiance
    /// and, fourth, `p_uv` of the whole-sphere or (`upper`) the upper distribution, the
    /// blend of the two node rows' interpolants weighted by their row factors (rounded to
    /// binary16: the density for MIS weights).
    #[inline]
    fn texel_bilinear(&self, u: f32, v: f32, upper: bool) -> Vec4 {
        let ([i00, i10, i01, i11], tx, ty) = self.map.bilinear_taps(u, v);
        let t = &self.texels;
        let raw = |i: usize| Vec4::from_array(t[i].map(f16_scaled));
        let (p00, p10, p01, p11) = (raw(i00), raw(i10), raw(i01), raw(i11));
        let top = p00 + tx * (p10 - p00);
        let bottom = p01 + tx * (p11 - p01);
        let mut texel = (top + ty * (bottom - top)) * self.texel_scale;
        if upper {
            if let Some(warp) = &self.bilinear {
                let w = self.map.image().width() as usize;
                let (ka, kb) = (
                    warp.row_factor(i00 / w, true) as f32,
                    warp.row_factor(i01 / w, true) as f32,
                );
                texel.w = ((1.0 - ty) * ka * top.w + ty * kb * bottom.w) * self.texel_scale.w;
            }
        }
        texel
    }

    /// [`Self::pdf`] in `f32` (see [`Self::radiance_mis_pdf_f32`]), from the `f32` `p_uv`.
    pub fn pdf_f32(&self, d: Vec3A) -> f32 {
        if self.texels.is_empty() {
            return self.pdf(d.as_dvec3()) as f32;
        }
        let Some(warp) = &self.bilinear else {
            return 0.0;
        };
        LatLong::direction_to_uv_f32(self.map.world_to_map_f32(d)).map_or(0.0, |(u, v, sin_t)| {
            let jacobian = LATLONG_JACOBIAN_OVER_SIN as f32 * sin_t;
            if jacobian > 0.0 {
                warp.pdf_uv(f64::from(u), f64::from(v), false) as f32 / jacobian
            } else {
                0.0
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bake::bake;
    use crate::disk::add_disk;
    use crate::projection::{LatLong, Projection, ProjectionKind};
    use heliodon_image::RgbImage;

    /// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number
    /// generators", OOPSLA 2014), for reproducible test samples.
    struct SplitMix(u64);

    impl SplitMix {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// A small sky: a gradient, brighter towards the zenith, and a sun, rotated.
    fn sky_map(kind: ProjectionKind, width: u32) -> EnvironmentMap {
        let p = kind.projection();
        let (w, h) = kind.default_size(width);
        let mut image = bake(p, w, h, |d| {
            let g = (1.0 + d.y.max(0.0) * 2.0) as f32;
            [g, g * 1.1, g * 1.3]
        });
        let sun = DVec3::new(0.4, 0.6, -0.5).normalize();
        add_disk(&mut image, p, sun, 3f64.to_radians(), [3e3, 2.8e3, 2.5e3]);
        EnvironmentMap::new(image, kind)
            .unwrap()
            .0
            .with_rotation(0.7)
            .unwrap()
    }

    /// ∫ f dω over the sphere by the midpoint rule on a fine latlong grid.
    fn integrate(f: impl Fn(DVec3) -> f64) -> f64 {
        let (w, h) = (1024, 512);
        let mut sum = 0.0;
        for y in 0..h {
            for x in 0..w {
                let (u, v) = ((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
                let d = LatLong.uv_to_direction(u, v).unwrap();
                sum += f(d) * LatLong.pixel_solid_angle(u, v, w, h);
            }
        }
        sum
    }

    /// The density integrates to 1 over the sphere (latlong exactly up to the
    /// quadrature; the angular map loses the part of its rim pixels outside the disk).
    #[test]
    fn pdf_integrates_to_one() {
        for (kind, tol) in [
            (ProjectionKind::LatLong, 0.01),
            (ProjectionKind::Angular, 0.03),
        ] {
            let sampler = EnvironmentSampler::new(sky_map(kind, 64));
            let total = integrate(|d| sampler.pdf(d));
            assert!((total - 1.0).abs() < tol, "{kind}: ∫ p dω = {total}");
        }
    }

    /// `sample` reports the density `pdf` gives for the same direction.
    #[test]
    fn sample_and_pdf_agree() {
        let mut rng = SplitMix(7);
        for kind in [
            ProjectionKind::LatLong,
            ProjectionKind::Angular,
            ProjectionKind::CubeCross,
        ] {
            let sampler = EnvironmentSampler::new(sky_map(kind, 64));
            let mut drawn = 0;
            for _ in 0..2000 {
                let Some(s) = sampler.sample(rng.next(), rng.next()) else {
                    continue;
                };
                drawn += 1;
                assert!((s.direction.length() - 1.0).abs() < 1e-9);
                let p = sampler.pdf(s.direction);
                assert!(
                    (p / s.pdf_solid_angle - 1.0).abs() < 1e-6,
                    "{kind}: {p} vs {}",
                    s.pdf_solid_angle
                );
                // Looked up at the sampled texture point, not after the round trip through
                // the direction: equal up to the rounding of (u, v).
                let r = sampler.map().radiance(s.direction);
                for c in 0..3 {
                    assert!(
                        (s.rgb_radiance[c] - r[c]).abs() <= 1e-4 * r[c].max(1.0),
                        "{kind}: {:?} vs {r:?}",
                        s.rgb_radiance
                    );
                }
                let (rp, pp) = sampler.radiance_pdf(s.direction);
                assert_eq!((rp, pp), (r, p));
            }
            assert!(drawn > 1950, "{kind}: {drawn}");
        }
    }

    /// The `f32` path agrees with the `f64` one: `sample_bits` reports the density that
    /// `pdf_f32` and the `f64` `pdf` give for its direction (to `f32` rounding; a round
    /// trip may land in the neighbouring pixel on a border, rare enough that at most 2 in
    /// 4000 differ), the MIS density that `radiance_mis_pdf_f32` gives, within binary16
    /// rounding (2⁻¹¹) of the density, radiance within 2·10⁻³ of `radiance` (the `f32`
    /// texture point moves by up to 10⁻⁴ pixel, which the sun's edge turns into such
    /// differences: 1.1·10⁻³ measured on the angular map; binary16 texels add at most 2⁻¹¹
    /// relative); an
    /// angular map takes the `f64` path; and the estimate of ∫ Y cos⁺ dω from `sample_bits`
    /// matches the one from the `f64` sampler within 4 standard errors.
    #[test]
    fn f32_path_matches_f64() {
        let mut rng = SplitMix(11);
        let bits = |rng: &mut SplitMix| (rng.next() * 4_294_967_296.0) as u32;
        for kind in [ProjectionKind::LatLong, ProjectionKind::Angular] {
            let sampler = EnvironmentSampler::new(sky_map(kind, 64));
            let (mut off, mut drawn) = (0, 0);
            let (mut sum, mut sum_sq) = (0.0f64, 0.0f64);
            let n = 4000;
            for _ in 0..n {
                let Some(s) = sampler.sample_bits([bits(&mut rng), bits(&mut rng)], |_| true)
                else {
                    continue;
                };
                drawn += 1;
                let p32 = sampler.pdf_f32(s.direction);
                let p64 = sampler.pdf(s.direction.as_dvec3()) as f32;
                let (r, p_mis) = sampler.radiance_mis_pdf_f32(s.direction, false);
                assert!(
                    (p_mis / p32 - 1.0).abs() < 4.9e-4,
                    "{kind}: {p_mis} vs {p32}"
                );
                if (p32 / s.pdf_solid_angle - 1.0).abs() > 1e-4 {
                    off += 1;
                } else {
                    let rel = p_mis / s.mis_pdf_solid_angle - 1.0;
                    assert!(
                        rel.abs() < 1e-4,
                        "{kind}: {p_mis} vs {}",
                        s.mis_pdf_solid_angle
                    );
                }
                assert!(
                    (p64 / p32 - 1.0).abs() < 1e-4 || off > 0,
                    "{kind}: {p64} vs {p32}"
                );
                let r64 = sampler.map().radiance(s.direction.as_dvec3());
                let r32 = sampler.radiance_f32(s.direction);
                for c in 0..3 {
                    assert!(
                        (r[c] - r64[c]).abs() <= 2e-3 * r64[c].max(1.0),
                        "{kind}: {} vs {}",
                        r[c],
                        r64[c]
                    );
                    assert!((r[c] - r32[c]).abs() <= 2e-3 * r32[c].max(1.0));
                    let sr = s.rgb_radiance[c];
                    assert!(
                        (sr - r64[c]).abs() <= 2e-3 * r64[c].max(1.0),
                        "{kind}: {sr} vs {}",
                        r64[c]
                    );
                }
                let value = rgb_luminance(s.rgb_radiance)
                    * f64::from(s.direction.y.max(0.0) / s.pdf_solid_angle);
                sum += value;
                sum_sq += value * value;
            }
            assert!(off <= 2 && drawn > 3900, "{kind}: {off} off, {drawn} drawn");
            let mean = sum / f64::from(n);
            let sigma = ((sum_sq / f64::from(n) - mean * mean) / f64::from(n)).sqrt();
            let (mut ref_sum, mut rng64) = (0.0, SplitMix(5));
            let m = 20_000;
            for _ in 0..m {
                ref_sum += sampler.sample(rng64.next(), rng64.next()).map_or(0.0, |s| {
                    rgb_luminance(s.rgb_radiance) * s.direction.y.max(0.0) / s.pdf_solid_angle
                });
            }
            let reference = ref_sum / f64::from(m);
            assert!(
                (mean - reference).abs() < 4.0 * sigma,
                "{kind}: {mean} ± {sigma} vs {reference}"
            );
        }
    }

    /// Importance-sampled Monte Carlo of the horizontal irradiance ∫ Y cos⁺ dω matches
    /// quadrature of the same (bilinear) radiance within 4 standard errors, and the
    /// direct pixel sum Σ Y ΔΩ cos within 2 % (the bilinear filter spreads the sun).
    #[test]
    fn monte_carlo_irradiance_matches_pixel_sum() {
        let map = sky_map(ProjectionKind::LatLong, 64);
        let direct: f64 = {
            let (w, h) = (64, 32);
            let mut sum = 0.0;
            for y in 0..h {
                for x in 0..w {
                    let (u, v) = ((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
                    let d = map.map_to_world(LatLong.uv_to_direction(u, v).unwrap());
                    sum += rgb_luminance(map.image().get(x, y))
                        * LatLong.pixel_solid_angle(u, v, w, h)
                        * d.y.max(0.0);
                }
            }
            sum
        };
        let quadrature = integrate(|d| rgb_luminance(map.radiance(d)) * d.y.max(0.0));
        let sampler = EnvironmentSampler::new(map);
        let mut rng = SplitMix(42);
        let n = 20_000;
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        for _ in 0..n {
            let value = sampler.sample(rng.next(), rng.next()).map_or(0.0, |s| {
                rgb_luminance(s.rgb_radiance) * s.direction.y.max(0.0) / s.pdf_solid_angle
            });
            sum += value;
            sum_sq += value * value;
        }
        let mean = sum / n as f64;
        let sigma = ((sum_sq / n as f64 - mean * mean) / n as f64).sqrt();
        assert!(
            (mean - quadrature).abs() < 4.0 * sigma,
            "MC {mean} ± {sigma} vs quadrature {quadrature}"
        );
        assert!(
            (quadrature / direct - 1.0).abs() < 0.02,
            "{quadrature} vs {direct}"
        );
        // Importance sampling pays: the relative standard error is small.
        assert!(sigma / mean < 0.01, "relative error {}", sigma / mean);
    }

    /// Wherever the bilinear radiance is positive the density is too (else the estimator
    /// would be biased): one bright pixel in a black map, on a latlong and on an angular
    /// map's rim; a density ∝ Y ΔΩ alone would be zero around the pixel.
    #[test]
    fn pdf_covers_the_bilinear_support() {
        for (kind, pixel) in [
            (ProjectionKind::LatLong, (10, 5)),
            (ProjectionKind::Angular, (1, 16)),
        ] {
            let (w, h) = kind.default_size(32);
            let mut image = RgbImage::new(w, h);
            image.set(pixel.0, pixel.1, [1.0; 3]);
            let (map, _) = EnvironmentMap::new(image, kind).unwrap();
            let sampler = EnvironmentSampler::new(map);
            let mut lit = 0;
            for i in 0..256 {
                for j in 0..256 {
                    let u = (f64::from(i) + 0.5) / 256.0;
                    let v = (f64::from(j) + 0.5) / 256.0;
                    let Some(d) = kind.projection().uv_to_direction(u, v) else {
                        continue;
                    };
                    if rgb_luminance(sampler.map().radiance(d)) > 0.0 {
                        lit += 1;
                        assert!(sampler.pdf(d) > 0.0, "{kind}: p = 0 at lit ({u}, {v})");
                    }
                }
            }
            // The filter spreads the pixel over the square between its neighbours' centres,
            // 2 × 2 pixels: 4 × 64 of the 256² points for the angular map (fewer where the
            // grid misses), 4 × 128 for the latlong map.
            assert!(lit >= 200, "{kind}: {lit}");
        }
    }

    /// A constant latlong map has weights ∝ ΔΩ ∝ sin θ, so `p_uv / (2π² sin θ)` at pixel
    /// centres must be the uniform density 1/(4π) (off it inside a pixel, where the
    /// density follows 1/sin θ: piecewise constant in texture space, not in solid angle).
    #[test]
    fn constant_latlong_gives_uniform_density() {
        let map = EnvironmentMap::new(
            bake(&LatLong, 64, 32, |_| [1.0; 3]),
            ProjectionKind::LatLong,
        )
        .unwrap()
        .0;
        let sampler = EnvironmentSampler::new(map);
        for (row, phi) in [(2.0f64, 0.3f64), (9.0, 2.0), (16.0, -2.5), (27.0, 1.0)] {
            let theta = PI * (row + 0.5) / 32.0;
            let d = DVec3::new(
                theta.sin() * phi.sin(),
                theta.cos(),
                -theta.sin() * phi.cos(),
            );
            let p = sampler.pdf(d) * 4.0 * PI;
            assert!((p - 1.0).abs() < 0.01, "θ = {theta}: 4π p = {p}");
        }
    }

    /// The cumulative table draws each entry with the probability it reports: counting the
    /// entry drawn on a fine grid of ξ gives `Pⱼ = wⱼ / Σw` (weights 0, 1, 0, 3, 4, 0, 0:
    /// 0, 1/8, 0, 3/8, 4/8, 0, 0 — zero-weight entries first, inside and last), `n Pⱼ` is
    /// returned, and the offset is uniform in each entry (its mean 1/2), in `f32` from 32
    /// bits and in `f64` alike.
    #[test]
    fn cdf_table_reproduces_the_weights() {
        let weights = [0.0, 1.0, 0.0, 3.0, 4.0, 0.0, 0.0];
        let (starts, mass) = cdf_table(&weights);
        assert_eq!(starts[0], 0);
        for (m, w) in mass.iter().zip(weights) {
            assert!((m - w * 7.0 / 8.0).abs() < 1e-6, "{mass:?}");
        }
        let n = 100_000u32;
        let (mut counts, mut counts_f64) = ([0u32; 7], [0u32; 7]);
        let mut offsets = [0.0f64; 7];
        for i in 0..n {
            let xi = (f64::from(i) + 0.5) / f64::from(n);
            let (j, f) = draw_cdf(7, |s| starts[s], (xi * FULL_RANGE as f64) as u32);
            let (j64, f64_) = draw_cdf_f64(7, |s| starts[s], xi);
            assert_eq!(j, j64);
            assert!((f64::from(f) - f64_).abs() < 1e-6);
            counts[j] += 1;
            counts_f64[j64] += 1;
            offsets[j] += f64::from(f);
        }
        for j in 0..7 {
            let frequency = f64::from(counts[j]) / f64::from(n);
            assert!((frequency - weights[j] / 8.0).abs() < 1e-4, "{counts:?}");
            if counts[j] > 0 {
                let mean = offsets[j] / f64::from(counts[j]);
                assert!((mean - 0.5).abs() < 1e-3, "entry {j}: mean offset {mean}");
            }
        }
        // The last value draws the final zero-weight entry, density 0 (no sample).
        assert_eq!(draw_cdf(7, |s| starts[s], u32::MAX).0, 6);
    }

    /// The warp is monotonic (what keeps the stratification of Sobol' points, which an
    /// alias table scatters): with the column number fixed, a larger row number never
    /// gives a smaller `v`, and with the row number fixed, a larger column number never
    /// gives a smaller `u` — on a sky map with the sun in it.
    #[test]
    fn draws_are_monotonic() {
        let sampler = EnvironmentSampler::new(sky_map(ProjectionKind::LatLong, 64));
        let (w, h) = (64.0f32, 32.0f32);
        // `u` in the frame of the node columns, `(u W − ½) mod W`, in which the cells between
        // node columns (the last one straddles `u = 0`) follow each other without a wrap.
        let uv = |bits: [u32; 2]| {
            let d = sampler.start_draw(bits, false);
            (
                (d.pixel[0] as f32 + d.offset[0] - 0.5).rem_euclid(w),
                (d.pixel[1] as f32 + d.offset[1]) / h,
            )
        };
        let steps = 4096u32;
        for fixed in [0u32, 0x4000_0000, 0x9e37_79b9, u32::MAX] {
            let (mut last_u, mut last_v) = (-1.0f32, -1.0f32);
            for k in 0..steps {
                let b = (u64::from(k) * FULL_RANGE / u64::from(steps)) as u32;
                let v = uv([b, fixed]).1;
                assert!(v >= last_v, "v {v} after {last_v}");
                last_v = v;
                let u = uv([fixed, b]).0;
                assert!(u >= last_u, "u {u} after {last_u}");
                last_u = u;
            }
        }
    }

    /// `sample_accepting` draws what `sample` draws from the same numbers, and refuses
    /// exactly the directions its predicate refuses (here those below the horizon).
    #[test]
    fn sample_accepting_filters_without_changing_samples() {
        let sampler = EnvironmentSampler::new(sky_map(ProjectionKind::LatLong, 64));
        let mut rng = SplitMix(3);
        let (mut kept, mut refused) = (0, 0);
        for _ in 0..1000 {
            let (u1, u2) = (rng.next(), rng.next());
            let full = sampler.sample(u1, u2).unwrap();
            match sampler.sample_accepting(u1, u2, |d| d.y > 0.0) {
                Some(s) => {
                    assert_eq!(s, full);
                    kept += 1;
                }
                None => {
                    assert!(full.direction.y <= 0.0);
                    refused += 1;
                }
            }
        }
        // The sky map is brighter above the horizon but not black below it.
        assert!(
            kept > refused && refused > 0,
            "{kept} kept, {refused} refused"
        );
    }

    /// Binary16 encoding against known patterns (IEEE 754-2008 binary16: 1 = 0x3C00,
    /// 65504 = 0x7BFF the largest, 2⁻¹⁴ = 0x0400 the smallest normal, 2⁻²⁴ = 0x0001 the
    /// smallest subnormal, 0.1 → 0x2E66 and 1/3 → 0x3555 rounded to nearest, −2 = 0xC000),
    /// ties to even (1 + 2⁻¹¹ lies halfway between 0x3C00 and 0x3C01 and rounds to the
    /// even 0x3C00, 1 + 3·2⁻¹¹ to 0x3C02), and every finite pattern decodes to a value
    /// that encodes back to it, scaled by 2⁻¹¹² as `f16_scaled` promises.
    #[test]
    fn binary16_round_trip() {
        let cases = [
            (1.0f32, 0x3C00u16),
            (65504.0, 0x7BFF),
            (1e9, 0x7BFF),
            (1.0 / 16384.0, 0x0400),
            (1.0 / 16_777_216.0, 0x0001),
            (0.1, 0x2E66),
            (1.0 / 3.0, 0x3555),
            (-2.0, 0xC000),
            (0.0, 0x0000),
            (1.0 + 1.0 / 2048.0, 0x3C00),
            (1.0 + 3.0 / 2048.0, 0x3C02),
        ];
        for (x, h) in cases {
            assert_eq!(f16_bits(x), h, "{x}: {:#06x}", f16_bits(x));
        }
        assert_eq!(f16_scaled(0x3C00) * pow2(112), 1.0);
        assert_eq!(f16_scaled(0x0001) * pow2(112), 1.0 / 16_777_216.0);
        for h in (0u16..0x7C00).chain(0x8000..0xFC00) {
            let x = f16_scaled(h) * pow2(112);
            assert_eq!(f16_bits(x), h, "{h:#06x}: {x}");
        }
    }

    /// A map brighter than binary16's range keeps its radiance through the power-of-two
    /// texel scale: a 10⁶ pixel (beyond 65504) is looked up as 10⁶ to binary16 precision.
    #[test]
    fn bright_map_fits_binary16_texels() {
        let mut image = RgbImage::new(16, 8);
        for y in 0..8 {
            for x in 0..16 {
                image.set(x, y, [1.0; 3]);
            }
        }
        image.set(5, 3, [1e6, 2e6, 5e5]);
        let (map, _) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
        let sampler = EnvironmentSampler::new(map);
        assert!(!sampler.texels.is_empty());
        let t = sampler.texel(3 * 16 + 5);
        for (got, want) in [(t.x, 1e6f32), (t.y, 2e6), (t.z, 5e5)] {
            assert!((got / want - 1.0).abs() < 4.9e-4, "{got} vs {want}");
        }
        let dim = sampler.texel(0);
        assert!((dim.x - 1.0).abs() < 1e-3, "{}", dim.x);
        let node = sampler.bilinear.as_ref().unwrap().nodes()[3 * 16 + 5];
        assert!((t.w / node - 1.0).abs() < 4.9e-4);
    }

    /// The upper distribution draws directions above the horizon (and a few in the half
    /// row under it, where its bilinear weights fall to 0), with the density (and, to
    /// binary16 rounding, the MIS density) that `radiance_mis_pdf_f32(d, true)` gives;
    /// that density integrates to 1 (midpoint quadrature) and vanishes at the nadir; and its estimate of ∫ Y cos⁺ dω about +y (an up-facing surface's
    /// irradiance) agrees with the full table's within 4 standard errors, with less than
    /// 0.85 times its variance (the table follows Y cos θ; 0.78 measured).
    #[test]
    fn upper_rows_sample_the_upper_hemisphere() {
        let sampler = EnvironmentSampler::new(sky_map(ProjectionKind::LatLong, 64));
        assert!(sampler.has_upper_rows());
        let total = integrate(|d| f64::from(sampler.radiance_mis_pdf_f32(d.as_vec3a(), true).1));
        assert!((total - 1.0).abs() < 0.01, "∫ p dω = {total}");
        assert_eq!(sampler.radiance_mis_pdf_f32(-Vec3A::Y, true).1, 0.0);
        let mut rng = SplitMix(21);
        let bits = |rng: &mut SplitMix| (rng.next() * 4_294_967_296.0) as u32;
        let n = 20_000;
        let mut stats = [[0.0f64; 2]; 2];
        let (mut moved, mut below) = (0, 0);
        for (upper, stat) in [false, true].into_iter().zip(&mut stats) {
            for _ in 0..n {
                let draw = sampler.start_draw([bits(&mut rng), bits(&mut rng)], upper);
                let Some(s) = sampler.finish_draw(draw, |_| true) else {
                    continue;
                };
                let value = if upper {
                    if s.direction.y <= 0.0 {
                        // The cell between the last node row above the horizon and the
                        // first below (weight 0) reaches half a row under the horizon.
                        below += 1;
                        assert!(
                            s.direction.y > -(PI / 32.0).sin() as f32,
                            "{:?}",
                            s.direction
                        );
                    }
                    let (_, p) = sampler.radiance_mis_pdf_f32(s.direction, true);
                    // The density is continuous, but steep at the sun's edge, where the
                    // `f32` round trip through the direction (`direction_to_uv_f32`'s
                    // polynomial arctangent) moves the texture point a little.
                    let rel = (p / s.mis_pdf_solid_angle - 1.0).abs();
                    assert!(rel < 1e-3, "{p} vs {} at {draw:?}", s.mis_pdf_solid_angle);
                    if rel > 1e-4 {
                        moved += 1;
                    }
                    assert!((p / s.pdf_solid_angle - 1.0).abs() < 1.5e-3);
                    rgb_luminance(s.rgb_radiance)
                        * f64::from(s.direction.y.max(0.0) / s.pdf_solid_angle)
                } else {
                    rgb_luminance(s.rgb_radiance)
                        * f64::from(s.direction.y.max(0.0) / s.pdf_solid_angle)
                };
                stat[0] += value;
                stat[1] += value * value;
            }
        }
        let [(m_full, v_full), (m_up, v_up)] = stats.map(|[sum, sq]| {
            let mean = sum / f64::from(n);
            (mean, (sq / f64::from(n) - mean * mean) / f64::from(n))
        });
        let sigma = (v_full + v_up).sqrt();
        assert!(
            (m_full - m_up).abs() < 4.0 * sigma,
            "{m_full} vs {m_up} ± {sigma}"
        );
        // Following L cos θ rather than L, the upper table's estimate is less noisy.
        assert!(v_up < 0.85 * v_full, "variance {v_up} vs {v_full}");
        // Two offsets each above 0.9999 with probability 10⁻⁴: about 4 in 20 000.
        // 1 of 20 000 measured beyond 10⁻⁴.
        assert!(moved <= 16, "{moved} of {n} moved");
        // The linear tail below the horizon holds a small fraction of the density (4 of
        // 20 000 measured).
        assert!(below < n / 100, "{below} of {n} below the horizon");
    }

    /// `start_draw_prefetching` draws what `start_draw` draws, whole-sphere and upper, and
    /// asks for eight addresses: the two rows' cells at both ends of the column search, then
    /// the texels of those rows at both ends of the cells, among which lie the rows of the
    /// radiance lookup's four taps at the point drawn.
    #[test]
    fn prefetching_draws_are_the_draws() {
        let sampler = EnvironmentSampler::new(sky_map(ProjectionKind::LatLong, 64));
        let texel = |i: usize| &sampler.texels[i] as *const [u16; 4] as usize;
        let w = sampler.map.image().width() as usize;
        let mut rng = SplitMix(5);
        let bits = |rng: &mut SplitMix| (rng.next() * 4_294_967_296.0) as u32;
        for upper in [false, true] {
            for _ in 0..2000 {
                let b = [bits(&mut rng), bits(&mut rng)];
                let mut asked = Vec::new();
                let draw =
                    sampler.start_draw_prefetching(b, upper, &mut |p| asked.push(p as usize));
                assert_eq!(draw, sampler.start_draw(b, upper));
                assert_eq!(asked.len(), 8, "{b:?}");
                assert!(asked[4..]
                    .iter()
                    .all(|&p| p >= texel(0) && p <= texel(sampler.texels.len() - 1)));
                let rows: Vec<usize> = asked[4..]
                    .iter()
                    .map(|&p| (p - texel(0)) / std::mem::size_of::<[u16; 4]>() / w)
                    .collect();
                let ([i00, i10, i01, i11], _, ty) =
                    sampler.map.bilinear_taps(draw.uv[0], draw.uv[1]);
                // The second row's taps weigh nothing where the filter clamps (ty = 0).
                let weighed = if ty > 0.0 {
                    &[i00, i10, i01, i11][..]
                } else {
                    &[i00, i10]
                };
                for &tap in weighed {
                    assert!(
                        rows.contains(&(tap / w)),
                        "tap row {} not in {rows:?}",
                        tap / w
                    );
                }
            }
        }
    }

    /// `rotate_small` against the library's `sin_cos` of the sum, over the whole circle
    /// and the step range `[0, 0.1]`.
    #[test]
    fn rotate_small_matches_sin_cos() {
        for i in 0..64 {
            let a = f64::from(i) * TAU / 64.0 - PI;
            for j in 0..=10 {
                let d = f64::from(j) * 0.01;
                let (sa, ca) = a.sin_cos();
                let (s, c) = rotate_small((sa as f32, ca as f32), d as f32);
                let (rs, rc) = (a + d).sin_cos();
                assert!(
                    (f64::from(s) - rs).abs() < 3e-7,
                    "{a} + {d}: sin {s} vs {rs}"
                );
                assert!(
                    (f64::from(c) - rc).abs() < 3e-7,
                    "{a} + {d}: cos {c} vs {rc}"
                );
            }
        }
    }

    /// A black map falls back to uniform sampling with p = 1/(4π).
    #[test]
    fn black_map_samples_uniformly() {
        let map = EnvironmentMap::new(RgbImage::new(16, 8), ProjectionKind::LatLong)
            .unwrap()
            .0;
        let sampler = EnvironmentSampler::new(map);
        assert!(sampler.is_uniform());
        let s = sampler.sample(0.3, 0.9).unwrap();
        assert!((s.direction.length() - 1.0).abs() < 1e-12);
        assert_eq!(s.pdf_solid_angle, 1.0 / (4.0 * PI));
        assert_eq!(sampler.pdf(DVec3::Y), 1.0 / (4.0 * PI));
        assert_eq!(sampler.pdf(DVec3::ZERO), 0.0);
        // Out-of-range and NaN numbers are clamped, never a panic.
        assert!(sampler.sample(f64::NAN, 1.0).is_some());
    }
}
