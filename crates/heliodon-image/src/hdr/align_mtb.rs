//! Translation alignment of a bracket by median threshold bitmaps: Ward 2003, "Fast, robust
//! image registration for compositing high dynamic range photographs from hand-held
//! exposures", J. Graphics Tools 8(2), 17–30.
//!
//! Each image becomes a grey image `(54 R + 183 G + 19 B) / 256` (Ward 2003), a pyramid
//! of `levels` images halved by 2 × 2 box averaging, and at each level two bitmaps from that
//! level's median `m`: the *threshold* bitmap `grey > m` and the *exclusion* bitmap
//! `|grey − m| > exclusion` (Ward 2003 §3: bits within ±4 codes of the median flip with
//! noise, so they are left out of every comparison, at every level). Where the median of
//! either image of a pair lies among black (`< 2 exclusion`) or clipped (`> 255 − 2
//! exclusion`) codes, both images are thresholded at another, shared percentile instead
//! (Ward's suggestion for very dark or bright exposures): the middle of the percentiles
//! usable in both. From the coarsest level,
//! the shift found so far is doubled and the nine neighbouring shifts (±1 px) tried, the
//! search moving on from a better neighbour until the centre is best (at most
//! [`MAX_STEPS_PER_LEVEL`] moves; Ward takes one step). A shift
//! is scored by its *mismatch rate*: `popcount((T_ref XOR T_img) AND E_ref AND E_img)` over
//! the number of pixels compared, `popcount(E_ref AND E_img)` (bitmaps packed in `u64`
//! words; bits shifted in from outside the image are excluded, so a rate rather than a count:
//! a count would favour large shifts that push pixels out of the comparison).
//!
//! Two guards keep an aligned bracket aligned (a dark or bright exposure has few pixels away
//! from its median, and a smooth sky gives coarse levels with no mismatch at several shifts):
//! - *ties go to the centre*: a neighbour replaces the doubled shift only with a strictly
//!   lower rate, and a level whose bitmaps compare fewer than [`MIN_LEVEL_PIXELS`] pixels
//!   keeps the doubled shift;
//! - *confidence test* at full resolution: the shift found is kept only when the bitmaps
//!   compare at least [`min_signal_pixels`] pixels at zero shift and its rate is clearly
//!   below the zero shift's: at most [`MAX_RATE_RATIO`] of it, and lower by more than three
//!   standard deviations of the mismatch counts (Poisson, `√(e₀ + e)` with `e₀` the
//!   zero-shift rate times the pixels compared at the shift). Otherwise the image keeps
//!   (0, 0).
//!
//! The largest shift found is about `2^levels − 1` px (63 for 6 levels). Only translations.
//!
//! | option | meaning | default |
//! | --- | --- | --- |
//! | `levels` | pyramid levels (reduced so the coarsest image keeps ≥ 8 px a side) | 6 |
//! | `exclusion` | half-width of the exclusion band around the median (codes) | 4 |
//!
//! A shift `(dx, dy)` (px) moves an image right and down: [`shift_image`] gives
//! `out(x, y) = in(x − dx, y − dy)`, with edge pixels repeated where the source is outside.

use rayon::prelude::*;

use super::{HdrError, ZImage};

/// Choices of [`align`] (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MtbOptions {
    /// Pyramid levels (≥ 1).
    pub levels: u32,
    /// Exclusion half-width in codes.
    pub exclusion: u8,
}

impl Default for MtbOptions {
    fn default() -> Self {
        Self {
            levels: 6,
            exclusion: 4,
        }
    }
}

/// Ward's grey value `(54 R + 183 G + 19 B) / 256` per pixel.
pub fn grey(image: &ZImage) -> Vec<u8> {
    image
        .data()
        .chunks_exact(3)
        .map(|p| ((54 * u32::from(p[0]) + 183 * u32::from(p[1]) + 19 * u32::from(p[2])) >> 8) as u8)
        .collect()
}

/// A grey image of one pyramid level.
struct Grey {
    width: usize,
    height: usize,
    data: Vec<u8>,
}

impl Grey {
    /// Halved by 2 × 2 box averaging (an odd last row or column is dropped).
    fn half(&self) -> Grey {
        let (w, h) = (self.width / 2, self.height / 2);
        let mut data = vec![0u8; w * h];
        data.par_chunks_mut(w.max(1))
            .enumerate()
            .for_each(|(y, row)| {
                let (r0, r1) = (2 * y * self.width, (2 * y + 1) * self.width);
                for (x, out) in row.iter_mut().enumerate() {
                    let s = u32::from(self.data[r0 + 2 * x])
                        + u32::from(self.data[r0 + 2 * x + 1])
                        + u32::from(self.data[r1 + 2 * x])
                        + u32::from(self.data[r1 + 2 * x + 1]);
                    *out = ((s + 2) / 4) as u8;
                }
            });
        Grey {
            width: w,
            height: h,
            data,
        }
    }

    fn histogram(&self) -> [usize; 256] {
        let mut histogram = [0usize; 256];
        for &v in &self.data {
            histogram[v as usize] += 1;
        }
        histogram
    }

    /// The smallest code with at least `ceil(q n)` (≥ 1) of the `n` pixels at or below it;
    /// `q = 0.5` is the median.
    fn percentile(&self, q: f64) -> u8 {
        let rank = ((q * self.data.len() as f64).ceil() as usize).max(1);
        let mut total = 0;
        for (v, &count) in self.histogram().iter().enumerate() {
            total += count;
            if total >= rank {
                return v as u8;
            }
        }
        255
    }

    #[cfg(test)]
    fn median(&self) -> u8 {
        self.percentile(0.5)
    }

    /// Threshold and exclusion bitmaps about the `q` percentile (module docs).
    fn bitmaps(&self, q: f64, exclusion: u8) -> (Bitmap, Bitmap) {
        let threshold_code = i32::from(self.percentile(q));
        let threshold = Bitmap::from_predicate(self, |v| i32::from(v) > threshold_code);
        let include = Bitmap::from_predicate(self, |v| {
            (i32::from(v) - threshold_code).abs() > i32::from(exclusion)
        });
        (threshold, include)
    }

    /// Fractions of pixels darker than `2 exclusion` and brighter than `255 − 2 exclusion`:
    /// a threshold there would sit in the black or clipped codes.
    fn unusable_fractions(&self, exclusion: u8) -> (f64, f64) {
        let histogram = self.histogram();
        let e = 2 * usize::from(exclusion);
        let n = self.data.len().max(1) as f64;
        let dark: usize = histogram[..e.min(256)].iter().sum();
        let bright: usize = histogram[(255usize.saturating_sub(e) + 1).min(256)..]
            .iter()
            .sum();
        (dark as f64 / n, bright as f64 / n)
    }
}

/// The percentile both images of a pair are thresholded at (module docs): the median,
/// unless in either image it falls among black or clipped codes; then the middle of the
/// percentiles that are usable in both (Ward 2003 §3 suggests another percentile for very
/// dark or bright exposures). The same percentile in both images marks the same scene
/// radiance, the response being monotonic.
fn shared_percentile(a: &Grey, b: &Grey, exclusion: u8) -> f64 {
    let (dark_a, bright_a) = a.unusable_fractions(exclusion);
    let (dark_b, bright_b) = b.unusable_fractions(exclusion);
    let (low, high) = (dark_a.max(dark_b), 1.0 - bright_a.max(bright_b));
    if (low < 0.5 && 0.5 < high) || low >= high {
        0.5
    } else {
        0.5 * (low + high)
    }
}

/// A bitmap packed in `u64` words, bit `x % 64` of word `x / 64` of each row; bits past the
/// width are zero.
struct Bitmap {
    width: usize,
    height: usize,
    words: usize,
    bits: Vec<u64>,
}

impl Bitmap {
    fn from_predicate(grey: &Grey, predicate: impl Fn(u8) -> bool + Sync) -> Bitmap {
        let words = grey.width.div_ceil(64).max(1);
        let mut bits = vec![0u64; words * grey.height];
        bits.par_chunks_mut(words).enumerate().for_each(|(y, row)| {
            for (x, &v) in grey.data[y * grey.width..(y + 1) * grey.width]
                .iter()
                .enumerate()
            {
                if predicate(v) {
                    row[x / 64] |= 1 << (x % 64);
                }
            }
        });
        Bitmap {
            width: grey.width,
            height: grey.height,
            words,
            bits,
        }
    }

    /// `out(x, y) = self(x − dx, y − dy)`, zero where that is outside.
    fn shifted(&self, dx: i64, dy: i64) -> Bitmap {
        let words = self.words;
        let mut bits = vec![0u64; self.bits.len()];
        let tail_mask = if self.width.is_multiple_of(64) {
            u64::MAX
        } else {
            (1u64 << (self.width % 64)) - 1
        };
        let (q, r) = (
            dx.unsigned_abs() as usize / 64,
            (dx.unsigned_abs() % 64) as u32,
        );
        bits.par_chunks_mut(words).enumerate().for_each(|(y, out)| {
            let sy = y as i64 - dy;
            if sy < 0 || sy >= self.height as i64 {
                return;
            }
            let src = &self.bits[sy as usize * words..(sy as usize + 1) * words];
            let word = |i: i64| -> u64 {
                if i < 0 || i >= words as i64 {
                    0
                } else {
                    src[i as usize]
                }
            };
            for (i, o) in out.iter_mut().enumerate() {
                let i = i as i64;
                *o = if dx >= 0 {
                    let hi = word(i - q as i64) << r;
                    let lo = if r == 0 {
                        0
                    } else {
                        word(i - q as i64 - 1) >> (64 - r)
                    };
                    hi | lo
                } else {
                    let lo = word(i + q as i64) >> r;
                    let hi = if r == 0 {
                        0
                    } else {
                        word(i + q as i64 + 1) << (64 - r)
                    };
                    hi | lo
                };
            }
            out[words - 1] &= tail_mask;
        });
        Bitmap {
            width: self.width,
            height: self.height,
            words,
            bits,
        }
    }
}

/// A level keeps the doubled shift from the level above when its bitmaps compare fewer
/// pixels than this (too few to tell the nine candidates apart).
pub const MIN_LEVEL_PIXELS: u64 = 16;

/// The confidence test keeps a shift only when its mismatch rate is at most this fraction
/// of the zero shift's.
pub const MAX_RATE_RATIO: f64 = 0.75;

/// Pixels the full-resolution bitmaps must compare at zero shift for any shift to be
/// trusted: 0.1 % of the image, at least 64.
pub fn min_signal_pixels(width: u32, height: u32) -> u64 {
    (u64::from(width) * u64::from(height) / 1000).max(64)
}

/// The comparison of two images' bitmaps at one shift.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Score {
    /// `popcount((T_a XOR T_b) AND E_a AND E_b)`.
    mismatches: u64,
    /// `popcount(E_a AND E_b)`.
    compared: u64,
}

impl Score {
    /// Mismatches per compared pixel (1 when nothing is compared).
    fn rate(self) -> f64 {
        if self.compared == 0 {
            1.0
        } else {
            self.mismatches as f64 / self.compared as f64
        }
    }

    /// A strictly lower mismatch rate (exact, cross-multiplied); nothing compared is never
    /// lower.
    fn lower_than(self, other: Score) -> bool {
        self.compared > 0
            && (other.compared == 0
                || u128::from(self.mismatches) * u128::from(other.compared)
                    < u128::from(other.mismatches) * u128::from(self.compared))
    }

    /// The confidence test (module docs): `self` (a candidate shift) clearly beats `zero`.
    fn clearly_lower_than(self, zero: Score, min_signal: u64) -> bool {
        if zero.compared < min_signal || !self.lower_than(zero) {
            return false;
        }
        let expected_at_zero_rate = zero.rate() * self.compared as f64;
        let found = self.mismatches as f64;
        self.rate() <= MAX_RATE_RATIO * zero.rate()
            && expected_at_zero_rate - found > 3.0 * (expected_at_zero_rate + found).sqrt()
    }
}

/// Scores `(ta, ea)` against `(tb, eb)` shifted by `(dx, dy)`.
fn score(ta: &Bitmap, ea: &Bitmap, tb: &Bitmap, eb: &Bitmap, (dx, dy): (i64, i64)) -> Score {
    let (tb, eb) = (tb.shifted(dx, dy), eb.shifted(dx, dy));
    let (mismatches, compared) = ta
        .bits
        .par_iter()
        .zip(&ea.bits)
        .zip(&tb.bits)
        .zip(&eb.bits)
        .map(|(((a, e1), b), e2)| {
            let both = e1 & e2;
            (
                u64::from(((a ^ b) & both).count_ones()),
                u64::from(both.count_ones()),
            )
        })
        .reduce(|| (0, 0), |x, y| (x.0 + y.0, x.1 + y.1));
    Score {
        mismatches,
        compared,
    }
}

/// Moves of the ±1 px search at one level: it goes on from the best neighbour until the
/// centre is best. Coarse levels tie (a sub-pixel shift leaves their bitmaps unchanged) and
/// ties stay at the centre, so a level may start up to one pixel per coarser level off;
/// Ward's single step would leave that error in place.
pub const MAX_STEPS_PER_LEVEL: usize = 8;

/// The nine candidate offsets, the centre first and the diagonals last, so that among equal
/// rates the smallest move wins.
const CANDIDATES: [(i64, i64); 9] = [
    (0, 0),
    (-1, 0),
    (1, 0),
    (0, -1),
    (0, 1),
    (-1, -1),
    (1, -1),
    (-1, 1),
    (1, 1),
];

fn pyramid(image: &ZImage, levels: usize) -> Vec<Grey> {
    let mut out = vec![Grey {
        width: image.width() as usize,
        height: image.height() as usize,
        data: grey(image),
    }];
    while out.len() < levels {
        let next = out[out.len() - 1].half();
        out.push(next);
    }
    out
}

/// Shift `(dx, dy)` (px) of each image that aligns it with `images[reference]` (module
/// docs); the reference's shift is (0, 0).
pub fn align(
    images: &[ZImage],
    reference: usize,
    options: &MtbOptions,
) -> Result<Vec<(i32, i32)>, HdrError> {
    let Some(reference_image) = images.get(reference) else {
        return Err(HdrError::InvalidParameter {
            name: "reference",
            value: reference as f64,
            reason: "must be an index into the images",
        });
    };
    if options.levels == 0 {
        return Err(HdrError::InvalidParameter {
            name: "levels",
            value: 0.0,
            reason: "at least one pyramid level",
        });
    }
    let (w, h) = (reference_image.width(), reference_image.height());
    for (index, im) in images.iter().enumerate() {
        if (im.width(), im.height()) != (w, h) {
            return Err(HdrError::SizeMismatch {
                index,
                width: im.width(),
                height: im.height(),
                expected_width: w,
                expected_height: h,
            });
        }
    }
    // Coarsest level at least 8 px a side.
    let mut levels = options.levels.min(24) as usize;
    while levels > 1 && (w.min(h) as usize >> (levels - 1)) < 8 {
        levels -= 1;
    }
    let reference_pyramid = pyramid(reference_image, levels);
    let mut shifts = Vec::with_capacity(images.len());
    for (k, image) in images.iter().enumerate() {
        if k == reference {
            shifts.push((0, 0));
            continue;
        }
        let image_pyramid = pyramid(image, levels);
        let q = shared_percentile(&reference_pyramid[0], &image_pyramid[0], options.exclusion);
        let bitmaps_of = |p: &[Grey]| -> Vec<(Bitmap, Bitmap)> {
            p.iter().map(|g| g.bitmaps(q, options.exclusion)).collect()
        };
        let (reference_bitmaps, bitmaps) =
            (bitmaps_of(&reference_pyramid), bitmaps_of(&image_pyramid));
        let mut shift = (0i64, 0i64);
        for level in (0..levels).rev() {
            let (tr, er) = &reference_bitmaps[level];
            let (ti, ei) = &bitmaps[level];
            let mut centre = (2 * shift.0, 2 * shift.1);
            let mut best = (score(tr, er, ti, ei, centre), centre);
            if best.0.compared >= MIN_LEVEL_PIXELS {
                for _ in 0..MAX_STEPS_PER_LEVEL {
                    for (dx, dy) in &CANDIDATES[1..] {
                        let candidate = (centre.0 + dx, centre.1 + dy);
                        let s = score(tr, er, ti, ei, candidate);
                        if s.lower_than(best.0) {
                            best = (s, candidate);
                        }
                    }
                    if best.1 == centre {
                        break;
                    }
                    centre = best.1;
                }
            }
            shift = best.1;
        }
        if shift != (0, 0) {
            let (tr, er) = &reference_bitmaps[0];
            let (ti, ei) = &bitmaps[0];
            let found = score(tr, er, ti, ei, shift);
            let zero = score(tr, er, ti, ei, (0, 0));
            if !found.clearly_lower_than(zero, min_signal_pixels(w, h)) {
                shift = (0, 0);
            }
        }
        let (sx, sy) = shift;
        shifts.push((sx as i32, sy as i32));
    }
    Ok(shifts)
}

/// `out(x, y) = image(x − dx, y − dy)`, the source clamped to the image (edges repeated).
pub fn shift_image(image: &ZImage, (dx, dy): (i32, i32)) -> ZImage {
    let (w, h) = (image.width() as i64, image.height() as i64);
    let mut data = vec![0u8; image.data().len()];
    if w > 0 {
        let src = image.data();
        data.par_chunks_mut(w as usize * 3)
            .enumerate()
            .for_each(|(y, row)| {
                let sy = (y as i64 - i64::from(dy)).clamp(0, h - 1) as usize;
                for (x, out) in row.chunks_exact_mut(3).enumerate() {
                    let sx = (x as i64 - i64::from(dx)).clamp(0, w - 1) as usize;
                    let i = (sy * w as usize + sx) * 3;
                    out.copy_from_slice(&src[i..i + 3]);
                }
            });
    }
    ZImage::from_vec(image.width(), image.height(), data).expect("same size as a valid ZImage")
}

/// Applies one shift per image with [`shift_image`].
pub fn apply_shifts(images: &[ZImage], shifts: &[(i32, i32)]) -> Result<Vec<ZImage>, HdrError> {
    if images.len() != shifts.len() {
        return Err(HdrError::CountMismatch {
            images: images.len(),
            times: shifts.len(),
        });
    }
    Ok(images
        .iter()
        .zip(shifts)
        .map(|(im, &s)| shift_image(im, s))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::super::synthetic::{Camera, Rng, SyntheticScene};
    use super::*;
    use crate::RgbImage;

    /// Multi-octave value noise, codes about 0..=2: cells of 32 and 16 px interpolated
    /// bilinearly, cells of 8, 4 and 2 px constant (sharp edges, as natural images have).
    fn canvas(width: usize, height: usize, seed: u64) -> Vec<f64> {
        let mut rng = Rng::new(seed);
        let mut out = vec![0.0; width * height];
        for (octave, cell) in [32usize, 16, 8, 4, 2].into_iter().enumerate() {
            let (gw, gh) = (width / cell + 2, height / cell + 2);
            let grid: Vec<f64> = (0..gw * gh).map(|_| rng.uniform()).collect();
            let amp = [0.6, 0.4, 0.4, 0.3, 0.3][octave];
            let smooth = cell >= 16;
            for y in 0..height {
                for x in 0..width {
                    let (fx, fy) = (x as f64 / cell as f64, y as f64 / cell as f64);
                    let (ix, iy) = (fx as usize, fy as usize);
                    let (tx, ty) = if smooth {
                        (fx - ix as f64, fy - iy as f64)
                    } else {
                        (0.0, 0.0)
                    };
                    let at = |i: usize, j: usize| grid[j * gw + i];
                    let v = at(ix, iy) * (1.0 - tx) * (1.0 - ty)
                        + at(ix + 1, iy) * tx * (1.0 - ty)
                        + at(ix, iy + 1) * (1.0 - tx) * ty
                        + at(ix + 1, iy + 1) * tx * ty;
                    out[y * width + x] += amp * v;
                }
            }
        }
        out
    }

    /// A `w × h` crop at (16 + ox, 16 + oy) of the canvas, codes `gain · v`, clipped.
    fn crop(
        canvas: &[f64],
        cw: usize,
        w: usize,
        h: usize,
        (ox, oy): (i64, i64),
        gain: f64,
    ) -> ZImage {
        let mut data = Vec::with_capacity(w * h * 3);
        for y in 0..h {
            for x in 0..w {
                let cx = (16 + ox + x as i64) as usize;
                let cy = (16 + oy + y as i64) as usize;
                let v = (gain * canvas[cy * cw + cx]).round().clamp(0.0, 255.0) as u8;
                data.extend_from_slice(&[v, v, v]);
            }
        }
        ZImage::from_vec(w as u32, h as u32, data).unwrap()
    }

    /// A bracket of `offsets.len()` exposures one stop apart from `t0` (s) of the radiance
    /// `radiance` (`cw` px wide), through [`Camera::Gamma22`] with Gaussian noise of `noise`
    /// codes (synthetic.rs); exposure `k` is the `w × h` crop at (16, 16) + `offsets[k]`, so
    /// the shift aligning it with an uncropped one is `offsets[k]`.
    fn bracket_of(
        radiance: &[f64],
        cw: usize,
        (w, h): (usize, usize),
        offsets: &[(i64, i64)],
        t0: f64,
        noise: f64,
    ) -> Vec<ZImage> {
        let ch = radiance.len() / cw;
        let data = radiance.iter().flat_map(|&e| [e as f32; 3]).collect();
        let truth = RgbImage::from_vec(cw as u32, ch as u32, data).unwrap();
        let scene = SyntheticScene::from_image(truth, offsets.len(), t0);
        let full = scene.bracket(Camera::Gamma22, noise, 7);
        full.images()
            .iter()
            .zip(offsets)
            .map(|(im, &(ox, oy))| {
                let mut data = Vec::with_capacity(w * h * 3);
                for y in 0..h {
                    let row = (16 + oy) as usize + y;
                    let start = (row * cw + (16 + ox) as usize) * 3;
                    data.extend_from_slice(&im.data()[start..start + w * 3]);
                }
                ZImage::from_vec(w as u32, h as u32, data).unwrap()
            })
            .collect()
    }

    /// Textured radiance `10^(2 (v − 1))`, v the value noise of [`canvas`] (about 0.01 to
    /// 100, the range of an outdoor scene).
    fn textured(width: usize, height: usize) -> Vec<f64> {
        canvas(width, height, 5)
            .iter()
            .map(|v| 10f64.powf(2.0 * (v - 1.0)))
            .collect()
    }

    /// A sunrise-like panorama: a smooth sky brightening towards a sun near the horizon
    /// (radiance 1 to about 60), above a dark, faintly textured ground (about 0.02).
    fn sky(width: usize, height: usize) -> Vec<f64> {
        let texture = canvas(width, height, 11);
        let horizon = height as f64 * 0.55;
        let (sun_x, sun_y) = (width as f64 * 0.3, horizon - 6.0);
        (0..width * height)
            .map(|i| {
                let (x, y) = ((i % width) as f64, (i / width) as f64);
                if y < horizon {
                    let d2 = (x - sun_x).powi(2) + (y - sun_y).powi(2);
                    1.0 + 3.0 * y / horizon + 60.0 * (-d2 / 400.0).exp()
                } else {
                    0.02 * (1.0 + 0.3 * texture[i])
                }
            })
            .collect()
    }

    /// Median grey code of an image (for the tests' own checks of how dark a frame is).
    fn median_code(image: &ZImage) -> u8 {
        Grey {
            width: image.width() as usize,
            height: image.height() as usize,
            data: grey(image),
        }
        .median()
    }

    #[test]
    fn aligned_dark_bright_and_sky_brackets_come_back_unchanged() {
        let (cw, ch) = (192, 160);
        let size = (160, 128);
        let still = [(0, 0); 5];
        // Dark: 1/1000 s to 1/60 s, the darkest frame's median grey code 11; bright: 1/4 s to
        // 4 s, the brightest nearly all clipped.
        let dark = bracket_of(&textured(cw, ch), cw, size, &still, 1e-3, 1.0);
        let bright = bracket_of(&textured(cw, ch), cw, size, &still, 0.25, 1.0);
        // The sky as in docs/make-hdr-images.sh: seven stops from 0.01 s, no noise (a
        // rendered bracket), the darkest frame's median code 22.
        let sky_bracket = bracket_of(&sky(cw, ch), cw, size, &[(0, 0); 7], 0.01, 0.0);
        assert!(median_code(&dark[0]) <= 12, "{}", median_code(&dark[0]));
        assert!(
            median_code(&bright[4]) >= 250,
            "{}",
            median_code(&bright[4])
        );
        for (name, images) in [("dark", dark), ("bright", bright), ("sky", sky_bracket)] {
            let reference = images.len() / 2;
            let shifts = align(&images, reference, &MtbOptions::default()).unwrap();
            assert_eq!(shifts, vec![(0, 0); images.len()], "{name} bracket");
        }
    }

    #[test]
    fn shifts_of_a_few_pixels_are_undone_on_dark_and_bright_brackets() {
        let (cw, ch) = (192, 160);
        let size = (160, 128);
        let offsets = [(2, -3), (-4, 1), (0, 0), (3, 3), (-1, -2)];
        for (name, t0) in [("dark", 1e-3), ("bright", 0.25)] {
            let images = bracket_of(&textured(cw, ch), cw, size, &offsets, t0, 1.0);
            let shifts = align(&images, 2, &MtbOptions::default()).unwrap();
            let expected: Vec<(i32, i32)> =
                offsets.iter().map(|&(x, y)| (x as i32, y as i32)).collect();
            assert_eq!(shifts, expected, "{name} bracket");
            // Once shifted, the bracket is aligned and stays so.
            let aligned = apply_shifts(&images, &shifts).unwrap();
            let again = align(&aligned, 2, &MtbOptions::default()).unwrap();
            assert_eq!(again, vec![(0, 0); 5], "{name} bracket, aligned");
        }
    }

    #[test]
    fn featureless_or_black_frames_keep_zero_shift() {
        // Noise only: every bitmap bit is a coin toss, so no shift is trusted.
        let flat = bracket_of(
            &vec![1.0; 192 * 160],
            192,
            (160, 128),
            &[(0, 0); 3],
            0.1,
            2.0,
        );
        assert_eq!(
            align(&flat, 1, &MtbOptions::default()).unwrap(),
            vec![(0, 0); 3]
        );
        // A black frame (all codes 0 or 1) against a textured one: nothing to align on.
        let mut images = bracket_of(
            &textured(192, 160),
            192,
            (160, 128),
            &[(2, 1); 2],
            0.05,
            0.0,
        );
        images[0] = ZImage::from_vec(160, 128, vec![0; 160 * 128 * 3]).unwrap();
        assert_eq!(
            align(&images, 1, &MtbOptions::default()).unwrap(),
            vec![(0, 0); 2]
        );
    }

    /// The docs bracket (below) with its exposures cropped at different offsets: its smooth
    /// sky makes the coarse levels tie, so the search must go on at the fine ones.
    #[test]
    fn shifts_of_the_docs_bracket_are_undone() {
        let offsets = [(3i64, -2i64), (-4, 1), (0, 0), (2, 3)];
        let images: Vec<ZImage> = docs_bracket()
            .iter()
            .zip(offsets)
            .map(|(im, (ox, oy))| {
                let (w, h) = (im.width() as usize - 16, im.height() as usize - 16);
                let mut data = Vec::with_capacity(w * h * 3);
                for y in 0..h {
                    let row = (8 + oy) as usize + y;
                    let start = (row * im.width() as usize + (8 + ox) as usize) * 3;
                    data.extend_from_slice(&im.data()[start..start + w * 3]);
                }
                ZImage::from_vec(w as u32, h as u32, data).unwrap()
            })
            .collect();
        let shifts = align(&images, 2, &MtbOptions::default()).unwrap();
        assert_eq!(shifts, vec![(3, -2), (-4, 1), (0, 0), (2, 3)]);
    }

    /// docs/make-hdr-images.sh's bracket (exposures 0, 2, 4, 6 are kept in docs/images).
    fn docs_bracket() -> Vec<ZImage> {
        let options = crate::codec::ReadOptions {
            png: crate::PngTransfer::Encoded,
            ..Default::default()
        };
        [0, 2, 4, 6]
            .iter()
            .map(|k| {
                let path = format!(
                    "{}/../../docs/images/hdr-bracket-{k}.png",
                    env!("CARGO_MANIFEST_DIR")
                );
                let decoded =
                    crate::codec::read_with(path, &crate::Limits::default(), &options).unwrap();
                ZImage::from_encoded(&decoded.image).unwrap()
            })
            .collect()
    }

    #[test]
    fn the_docs_bracket_stays_aligned() {
        // Tone mapped from one panorama, so aligned; the darkest frame's median code is 11.
        let images = docs_bracket();
        assert_eq!(median_code(&images[0]), 11);
        let shifts = align(&images, 2, &MtbOptions::default()).unwrap();
        assert_eq!(shifts, vec![(0, 0); 4]);
    }

    #[test]
    fn recovers_known_integer_shifts_across_exposures() {
        let (cw, ch) = (224, 192);
        let c = canvas(cw, ch, 99);
        let (w, h) = (160, 128);
        // A crop at offset (a, b) satisfies moved(x, y) = ref(x + a, y + b), so the shift
        // aligning it is (a, b) (module docs' convention).
        let reference = crop(&c, cw, w, h, (0, 0), 120.0);
        let darker = crop(&c, cw, w, h, (3, -5), 60.0);
        let brighter = crop(&c, cw, w, h, (-7, 11), 240.0);
        let images = vec![darker, reference, brighter];
        let shifts = align(&images, 1, &MtbOptions::default()).unwrap();
        assert_eq!(shifts, vec![(3, -5), (0, 0), (-7, 11)]);
        // After applying the shifts the interior matches the reference's bitmap.
        let aligned = apply_shifts(&images, &shifts).unwrap();
        let again = align(&aligned, 1, &MtbOptions::default()).unwrap();
        assert_eq!(again, vec![(0, 0); 3]);
    }

    #[test]
    fn packed_shift_matches_a_naive_shift() {
        let g = Grey {
            width: 150,
            height: 3,
            data: (0..450u32)
                .map(|i| ((i * 37 + i / 7) % 256) as u8)
                .collect(),
        };
        let b = Bitmap::from_predicate(&g, |v| v > 127);
        let get = |bm: &Bitmap, x: i64, y: i64| -> bool {
            if x < 0 || y < 0 || x >= bm.width as i64 || y >= bm.height as i64 {
                return false;
            }
            bm.bits[y as usize * bm.words + x as usize / 64] >> (x % 64) & 1 == 1
        };
        for (dx, dy) in [
            (0, 0),
            (1, 0),
            (-1, 1),
            (63, 0),
            (64, -1),
            (-65, 0),
            (130, 2),
            (-149, 0),
        ] {
            let s = b.shifted(dx, dy);
            for y in 0..3 {
                for x in 0..150 {
                    assert_eq!(
                        get(&s, x, y),
                        get(&b, x - dx, y - dy),
                        "shift ({dx}, {dy}) at ({x}, {y})"
                    );
                }
            }
            // Bits past the width stay zero.
            assert_eq!(s.bits[s.words - 1] >> (150 % 64), 0);
        }
    }

    #[test]
    fn shift_image_and_errors() {
        let im = ZImage::from_vec(3, 1, vec![1, 1, 1, 2, 2, 2, 3, 3, 3]).unwrap();
        assert_eq!(
            shift_image(&im, (1, 0)).data(),
            &[1, 1, 1, 1, 1, 1, 2, 2, 2]
        );
        assert_eq!(
            shift_image(&im, (-1, 5)).data(),
            &[2, 2, 2, 3, 3, 3, 3, 3, 3]
        );
        assert!(align(std::slice::from_ref(&im), 1, &MtbOptions::default()).is_err());
        assert!(apply_shifts(&[im], &[]).is_err());
        // Ward's grey: (54·100 + 183·50 + 19·200) >> 8 = 18350 >> 8 = 71.
        let px = ZImage::from_vec(1, 1, vec![100, 50, 200]).unwrap();
        assert_eq!(grey(&px), vec![71]);
    }
}
