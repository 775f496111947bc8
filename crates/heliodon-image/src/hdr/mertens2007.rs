//! Exposure fusion of Mertens, Kautz & Van Reeth 2007, "Exposure fusion" (Pacific Graphics
//! 2007, doi:10.1109/PG.2007.17): a display-referred image blended directly from the
//! exposures, without a response curve or tone mapping.
//!
//! Per pixel of exposure k (the paper's quality measures; its section and equation numbers
//! could not be checked against its text), on the encoded values in [0, 1]:
//!
//! - contrast `C = |Laplacian|` of the grey image (3 × 3 kernel `[0 1 0; 1 −4 1; 0 1 0]`,
//!   grey = Rec.709 luma `0.2126 R + 0.7152 G + 0.0722 B` of the encoded values),
//! - saturation `S` = standard deviation of R, G, B,
//! - well-exposedness `E = Π_c exp(−(v_c − 0.5)² / (2 σ²))`, σ = 0.2,
//!
//! `W = C^ω_C · S^ω_S · E^ω_E`, normalised over k to sum to 1 (`Ŵ`; heliodon adds
//! 10⁻¹² to every `W` first, so that pixels with zero weight everywhere get equal weights).
//! The blend (the paper's multiresolution fusion) is `L{R}_l = Σ_k G{Ŵ_k}_l · L{I_k}_l`
//! over Laplacian pyramids `L` of the images and Gaussian pyramids `G` of the weights (Burt & Adelson 1983, 5-tap
//! `[1 4 6 4 1]/16` kernel, mirrored borders), then collapsed. Pyramids have
//! `⌊log₂ min(width, height)⌋` levels (at least 1). The result is clamped to [0, 1]: the
//! blend can overshoot slightly near strong edges, and the output is display-referred,
//! encoded as the inputs are.
//!
//! | option | meaning | default |
//! | --- | --- | --- |
//! | `contrast_exponent` | ω_C (≥ 0) | 1 |
//! | `saturation_exponent` | ω_S (≥ 0) | 1 |
//! | `exposedness_exponent` | ω_E (≥ 0) | 1 |
//! | `sigma` | σ of the well-exposedness curve (> 0) | 0.2 |

use rayon::prelude::*;

use super::{Bracket, HdrError};
use crate::RgbImage;

/// Choices of [`fuse`] (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MertensOptions {
    /// ω_C.
    pub contrast_exponent: f64,
    /// ω_S.
    pub saturation_exponent: f64,
    /// ω_E.
    pub exposedness_exponent: f64,
    /// σ of the well-exposedness Gaussian, in encoded units.
    pub sigma: f64,
}

impl Default for MertensOptions {
    fn default() -> Self {
        Self {
            contrast_exponent: 1.0,
            saturation_exponent: 1.0,
            exposedness_exponent: 1.0,
            sigma: 0.2,
        }
    }
}

/// An image plane of `channels` interleaved f32 samples.
#[derive(Clone)]
struct Plane {
    width: usize,
    height: usize,
    channels: usize,
    data: Vec<f32>,
}

const KERNEL: [f32; 5] = [1.0 / 16.0, 4.0 / 16.0, 6.0 / 16.0, 4.0 / 16.0, 1.0 / 16.0];

/// Mirrored index (…, 2, 1, 0, 1, 2, …, n − 2, n − 1, n − 2, …).
fn mirror(i: i64, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let n = n as i64;
    let period = 2 * (n - 1);
    let m = i.rem_euclid(period);
    (if m < n { m } else { period - m }) as usize
}

/// Horizontal 5-tap blur of one row, keeping even samples (`dst.len() = ⌈w/2⌉ · CH`).
/// Interior outputs read `src` directly; only the outputs whose taps cross a border use
/// [`mirror`].
fn reduce_row<const CH: usize>(src: &[f32], w: usize, dst: &mut [f32]) {
    let ow = w.div_ceil(2);
    let general = |x: usize, dst: &mut [f32]| {
        let mut acc = [0.0f32; CH];
        for (i, k) in KERNEL.iter().enumerate() {
            let sx = mirror(2 * x as i64 + i as i64 - 2, w);
            for c in 0..CH {
                acc[c] += k * src[sx * CH + c];
            }
        }
        dst[x * CH..x * CH + CH].copy_from_slice(&acc);
    };
    // Interior: 2x − 2 ≥ 0 and 2x + 2 ≤ w − 1.
    let lo = 1.min(ow);
    let hi = if w >= 3 { (w - 3) / 2 + 1 } else { 0 }.max(lo);
    for x in 0..lo {
        general(x, dst);
    }
    for (x, out) in dst.chunks_exact_mut(CH).enumerate().take(hi).skip(lo) {
        let s = &src[(2 * x - 2) * CH..(2 * x + 3) * CH];
        for c in 0..CH {
            out[c] = KERNEL[0] * s[c]
                + KERNEL[1] * s[CH + c]
                + KERNEL[2] * s[2 * CH + c]
                + KERNEL[3] * s[3 * CH + c]
                + KERNEL[4] * s[4 * CH + c];
        }
    }
    for x in hi..ow {
        general(x, dst);
    }
}

/// Horizontal upsampling of one row to `w` samples: zeros between the `sw = ⌈w/2⌉`
/// samples of `src`, blurred with twice the kernel. Polyphase: an even output `2i` takes
/// `(src[i−1] + 6 src[i] + src[i+1]) / 8`, an odd one `2i + 1` takes `(src[i] + src[i+1]) / 2`;
/// the outputs whose taps cross a border use [`mirror`] and the parity test.
fn expand_row<const CH: usize>(src: &[f32], w: usize, dst: &mut [f32]) {
    let sw = src.len() / CH;
    let general = |x: usize, dst: &mut [f32]| {
        let mut acc = [0.0f32; CH];
        for (i, k) in KERNEL.iter().enumerate() {
            let f = mirror(x as i64 + i as i64 - 2, w);
            if f.is_multiple_of(2) && f / 2 < sw {
                for c in 0..CH {
                    acc[c] += 2.0 * k * src[(f / 2) * CH + c];
                }
            }
        }
        dst[x * CH..x * CH + CH].copy_from_slice(&acc);
    };
    // Interior: x − 2 ≥ 0 and x + 2 ≤ w − 1.
    let lo = 2.min(w);
    let hi = w.saturating_sub(2).max(lo);
    for x in 0..lo {
        general(x, dst);
    }
    for x in lo..hi {
        let i = x / 2;
        let out = &mut dst[x * CH..x * CH + CH];
        if x % 2 == 0 {
            for c in 0..CH {
                out[c] = 0.125 * (src[(i - 1) * CH + c] + src[(i + 1) * CH + c])
                    + 0.75 * src[i * CH + c];
            }
        } else {
            for c in 0..CH {
                out[c] = 0.5 * (src[i * CH + c] + src[(i + 1) * CH + c]);
            }
        }
    }
    for x in hi..w {
        general(x, dst);
    }
}

impl Plane {
    fn zeros(width: usize, height: usize, channels: usize) -> Plane {
        Plane {
            width,
            height,
            channels,
            data: vec![0.0; width * height * channels],
        }
    }

    /// Upsamples `self` to `w × h` (zeros between samples, blur with twice the kernel per
    /// axis) and hands each upsampled row `up` to `combine(y, out_row, up)`, where `out` is
    /// `w × h × channels` and its rows are visited in parallel; the upsampled image itself
    /// is never stored.
    /// `scratch` holds the horizontally upsampled rows (reused between calls).
    fn expand_into(
        &self,
        w: usize,
        h: usize,
        out: &mut [f32],
        scratch: &mut Vec<f32>,
        combine: impl Fn(usize, &mut [f32], &[f32]) + Sync,
    ) {
        let ch = self.channels;
        let sw = self.width;
        let tmp = sized(scratch, w * self.height * ch);
        tmp.par_chunks_mut(w * ch).enumerate().for_each(|(y, row)| {
            let src = &self.data[y * sw * ch..(y + 1) * sw * ch];
            match ch {
                1 => expand_row::<1>(src, w, row),
                _ => expand_row::<3>(src, w, row),
            }
        });
        out.par_chunks_mut(w * ch).enumerate().for_each_init(
            || vec![0.0f32; w * ch],
            |up, (y, row)| {
                // Vertical taps: an even row 2i takes rows i−1, i, i+1 with 1/8, 6/8,
                // 1/8, an odd one 2i + 1 rows i, i+1 with 1/2 each (mirrored borders).
                up.fill(0.0);
                for (i, k) in KERNEL.iter().enumerate() {
                    let f = mirror(y as i64 + i as i64 - 2, h);
                    if f.is_multiple_of(2) && f / 2 < self.height {
                        let src = &tmp[(f / 2) * w * ch..(f / 2 + 1) * w * ch];
                        let k2 = 2.0 * k;
                        for (o, s) in up.iter_mut().zip(src) {
                            *o += k2 * s;
                        }
                    }
                }
                combine(y, row, up);
            },
        );
    }
}

/// The first `len` samples of `scratch`, grown if needed. Their values are stale: every
/// caller overwrites all of them (the row functions write every output sample), so large
/// buffers are not allocated and page-faulted again for each image and level.
fn sized(scratch: &mut Vec<f32>, len: usize) -> &mut [f32] {
    if scratch.len() < len {
        scratch.resize(len, 0.0);
    }
    &mut scratch[..len]
}

/// Blur a `w × h × ch` slice with the 5-tap kernel and keep even samples: `⌈w/2⌉ × ⌈h/2⌉`.
/// `scratch` holds the horizontal pass (reused between calls).
fn reduce(data: &[f32], w: usize, h: usize, ch: usize, scratch: &mut Vec<f32>) -> Plane {
    let (ow, oh) = (w.div_ceil(2), h.div_ceil(2));
    let tmp = sized(scratch, ow * h * ch);
    tmp.par_chunks_mut(ow * ch)
        .enumerate()
        .for_each(|(y, row)| {
            let src = &data[y * w * ch..(y + 1) * w * ch];
            match ch {
                1 => reduce_row::<1>(src, w, row),
                _ => reduce_row::<3>(src, w, row),
            }
        });
    let mut out = Plane::zeros(ow, oh, ch);
    out.data
        .par_chunks_mut(ow * ch)
        .enumerate()
        .for_each(|(y, row)| {
            for (i, k) in KERNEL.iter().enumerate() {
                let sy = mirror(2 * y as i64 + i as i64 - 2, h);
                let src = &tmp[sy * ow * ch..(sy + 1) * ow * ch];
                for (o, s) in row.iter_mut().zip(src) {
                    *o += k * s;
                }
            }
        });
    out
}

fn check_inputs(images: &[RgbImage], options: &MertensOptions) -> Result<(), HdrError> {
    let Some(first) = images.first() else {
        return Err(HdrError::TooFewExposures {
            found: 0,
            needed: 1,
        });
    };
    for (index, im) in images.iter().enumerate() {
        if (im.width(), im.height()) != (first.width(), first.height()) {
            return Err(HdrError::SizeMismatch {
                index,
                width: im.width(),
                height: im.height(),
                expected_width: first.width(),
                expected_height: first.height(),
            });
        }
        if let Some((i, &v)) = im
            .data()
            .iter()
            .enumerate()
            .find(|(_, v)| !(0.0..=1.0).contains(*v))
        {
            return Err(HdrError::BadSample { index: i, value: v });
        }
    }
    for (name, value) in [
        ("contrast_exponent", options.contrast_exponent),
        ("saturation_exponent", options.saturation_exponent),
        ("exposedness_exponent", options.exposedness_exponent),
    ] {
        if !(value >= 0.0 && value.is_finite()) {
            return Err(HdrError::InvalidParameter {
                name,
                value,
                reason: "exponents must be finite and ≥ 0",
            });
        }
    }
    if !(options.sigma > 0.0 && options.sigma.is_finite()) {
        return Err(HdrError::InvalidParameter {
            name: "sigma",
            value: options.sigma,
            reason: "must be positive and finite",
        });
    }
    Ok(())
}

fn power(v: f32, exponent: f32) -> f32 {
    if exponent == 1.0 {
        v
    } else if exponent == 0.0 {
        1.0
    } else {
        v.powf(exponent)
    }
}

/// The unnormalised weight `W = C^ω_C · S^ω_S · E^ω_E` per pixel of one image, plus 10⁻¹², in f32. The
/// well-exposedness is evaluated as one `exp` of the sum `Σ_c (v_c − 0.5)²`, which equals the
/// product of the three Gaussians.
fn raw_weight(image: &RgbImage, options: &MertensOptions) -> Vec<f32> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let d = image.data();
    let mut luma = vec![0.0f32; w * h];
    luma.par_chunks_mut(w.max(1))
        .zip(d.par_chunks(3 * w.max(1)))
        .for_each(|(l, p)| {
            for (o, p) in l.iter_mut().zip(p.chunks_exact(3)) {
                *o = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
            }
        });
    let inv_two_sigma2 = (1.0 / (2.0 * options.sigma * options.sigma)) as f32;
    let (wc, ws, we) = (
        options.contrast_exponent as f32,
        options.saturation_exponent as f32,
        options.exposedness_exponent as f32,
    );
    let mut out = vec![0.0f32; w * h];
    out.par_chunks_mut(w.max(1))
        .enumerate()
        .for_each(|(y, row)| {
            let up = &luma[mirror(y as i64 - 1, h) * w..][..w];
            let mid = &luma[y * w..][..w];
            let down = &luma[mirror(y as i64 + 1, h) * w..][..w];
            let pixels = &d[y * w * 3..(y + 1) * w * 3];
            for (x, (o, p)) in row.iter_mut().zip(pixels.chunks_exact(3)).enumerate() {
                let (left, right) = if x > 0 && x + 1 < w {
                    (mid[x - 1], mid[x + 1])
                } else {
                    (mid[mirror(x as i64 - 1, w)], mid[mirror(x as i64 + 1, w)])
                };
                let laplacian = left + right + up[x] + down[x] - 4.0 * mid[x];
                let mean = (p[0] + p[1] + p[2]) / 3.0;
                let (d0, d1, d2) = (p[0] - mean, p[1] - mean, p[2] - mean);
                let saturation = ((d0 * d0 + d1 * d1 + d2 * d2) / 3.0).sqrt();
                let (e0, e1, e2) = (p[0] - 0.5, p[1] - 0.5, p[2] - 0.5);
                let exposedness = (-(e0 * e0 + e1 * e1 + e2 * e2) * inv_two_sigma2).exp();
                let weight =
                    power(laplacian.abs(), wc) * power(saturation, ws) * power(exposedness, we);
                *o = weight + 1e-12;
            }
        });
    out
}

/// Divides each weight plane by the per-pixel sum over the planes (`Ŵ`), rows in parallel.
fn normalise(all: &mut [Vec<f32>], width: usize) {
    let n = all.first().map_or(0, Vec::len);
    let chunk = width.max(1) * 16;
    let mut sum = vec![0.0f32; n];
    sum.par_chunks_mut(chunk).enumerate().for_each(|(b, s)| {
        for wk in all.iter() {
            for (s, v) in s.iter_mut().zip(&wk[b * chunk..]) {
                *s += v;
            }
        }
    });
    for wk in all.iter_mut() {
        wk.par_chunks_mut(chunk)
            .zip(sum.par_chunks(chunk))
            .for_each(|(v, s)| {
                for (v, s) in v.iter_mut().zip(s) {
                    *v /= s;
                }
            });
    }
}

/// The normalised weights Ŵ_k, one plane (row-major) per image; they sum to 1 at
/// every pixel.
pub fn weights(images: &[RgbImage], options: &MertensOptions) -> Result<Vec<Vec<f32>>, HdrError> {
    check_inputs(images, options)?;
    let mut all: Vec<Vec<f32>> = images.iter().map(|im| raw_weight(im, options)).collect();
    normalise(&mut all, images[0].width() as usize);
    Ok(all)
}

/// Fuses display-encoded exposures (values in [0, 1], all the same size) into one
/// display-referred image in [0, 1] (module docs).
///
/// The weight planes are computed once (one f32 plane per image is kept), and each level's
/// Laplacian `G_l − expand(G_{l+1})` is formed and accumulated with its weight in the same
/// parallel row loop as the expansion.
pub fn fuse(images: &[RgbImage], options: &MertensOptions) -> Result<RgbImage, HdrError> {
    check_inputs(images, options)?;
    let (w, h) = (images[0].width() as usize, images[0].height() as usize);
    if w == 0 || h == 0 {
        return Ok(RgbImage::new(images[0].width(), images[0].height()));
    }
    let levels = (usize::BITS - 1 - w.min(h).leading_zeros()).max(1) as usize;
    let mut all: Vec<Vec<f32>> = images.iter().map(|im| raw_weight(im, options)).collect();
    normalise(&mut all, w);
    let mut blended: Vec<Plane> = Vec::with_capacity(levels);
    let mut scratch = Vec::new();
    for (k, (im, weight0)) in images.iter().zip(all).enumerate() {
        let mut weight = Plane {
            width: w,
            height: h,
            channels: 1,
            data: weight0,
        };
        // Level 0 of the Gaussian pyramid is the image itself (not copied).
        let mut owned: Option<Plane> = None;
        let (mut gw, mut gh) = (w, h);
        for level in 0..levels {
            let gauss: &[f32] = owned.as_ref().map_or(im.data(), |p| &p.data);
            if k == 0 {
                blended.push(Plane::zeros(gw, gh, 3));
            }
            let target = &mut blended[level].data;
            if level + 1 < levels {
                let next = reduce(gauss, gw, gh, 3, &mut scratch);
                // blended += Ŵ · (G_l − expand(G_{l+1})), one upsampled row at a time.
                let wt = &weight.data;
                next.expand_into(gw, gh, target, &mut scratch, |y, t, up| {
                    let g = &gauss[y * 3 * gw..(y + 1) * 3 * gw];
                    let wr = &wt[y * gw..(y + 1) * gw];
                    for (((t, g), u), &wv) in t
                        .chunks_exact_mut(3)
                        .zip(g.chunks_exact(3))
                        .zip(up.chunks_exact(3))
                        .zip(wr)
                    {
                        for c in 0..3 {
                            t[c] += wv * (g[c] - u[c]);
                        }
                    }
                });
                weight = reduce(&weight.data, gw, gh, 1, &mut scratch);
                (gw, gh) = (next.width, next.height);
                owned = Some(next);
            } else {
                target
                    .par_chunks_mut(3 * gw)
                    .zip(gauss.par_chunks(3 * gw))
                    .zip(weight.data.par_chunks(gw))
                    .for_each(|((t, g), wr)| {
                        for ((t, g), &wv) in t.chunks_exact_mut(3).zip(g.chunks_exact(3)).zip(wr) {
                            for c in 0..3 {
                                t[c] += wv * g[c];
                            }
                        }
                    });
            }
        }
    }
    // Collapse: each finer level gets the upsampled coarser result added in place; the
    // finest one is clamped to [0, 1] in the same pass.
    let mut result = blended.pop().expect("at least one level");
    while let Some(mut finer) = blended.pop() {
        let last = blended.is_empty();
        result.expand_into(
            finer.width,
            finer.height,
            &mut finer.data,
            &mut scratch,
            |_, f, up| {
                for (f, u) in f.iter_mut().zip(up) {
                    *f += u;
                    if last {
                        *f = f.clamp(0.0, 1.0);
                    }
                }
            },
        );
        result = finer;
    }
    if levels == 1 {
        result
            .data
            .par_chunks_mut(3 * w)
            .for_each(|r| r.iter_mut().for_each(|v| *v = v.clamp(0.0, 1.0)));
    }
    Ok(RgbImage::from_vec(w as u32, h as u32, result.data)?)
}

/// [`fuse`] of a bracket's images as encoded values `Z / 255`.
pub fn fuse_bracket(bracket: &Bracket, options: &MertensOptions) -> Result<RgbImage, HdrError> {
    let images: Vec<RgbImage> = bracket.images().iter().map(|im| im.to_encoded()).collect();
    fuse(&images, options)
}

#[cfg(test)]
mod tests {
    use super::super::synthetic::{Camera, SyntheticScene};
    use super::*;

    /// The textbook reduce / expand of one row (Burt & Adelson 1983 with mirrored borders),
    /// every tap through `mirror`: the reference for the interior fast paths.
    fn naive_row(src: &[f32], w: usize, reduce: bool) -> Vec<f32> {
        let sw = src.len();
        let n = if reduce { w.div_ceil(2) } else { w };
        (0..n)
            .map(|x| {
                KERNEL
                    .iter()
                    .enumerate()
                    .map(|(i, k)| {
                        if reduce {
                            k * src[mirror(2 * x as i64 + i as i64 - 2, w)]
                        } else {
                            let f = mirror(x as i64 + i as i64 - 2, w);
                            if f.is_multiple_of(2) && f / 2 < sw {
                                2.0 * k * src[f / 2]
                            } else {
                                0.0
                            }
                        }
                    })
                    .sum()
            })
            .collect()
    }

    #[test]
    fn fast_rows_match_the_mirrored_definition() {
        for w in 1..24usize {
            // Distinct values (a quadratic sequence) so that any wrong tap shows.
            let src: Vec<f32> = (0..w)
                .map(|i| (i * i % 17) as f32 + 0.25 * i as f32)
                .collect();
            let mut out = vec![0.0; w.div_ceil(2)];
            reduce_row::<1>(&src, w, &mut out);
            for (a, b) in out.iter().zip(naive_row(&src, w, true)) {
                assert!((a - b).abs() < 1e-5, "reduce w = {w}: {a} vs {b}");
            }
            let half = &src[..w.div_ceil(2)];
            let mut out = vec![0.0; w];
            expand_row::<1>(half, w, &mut out);
            for (a, b) in out.iter().zip(naive_row(half, w, false)) {
                assert!((a - b).abs() < 1e-5, "expand w = {w}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn weights_sum_to_one_and_fusion_stays_in_range() {
        let scene = SyntheticScene::gradient(64, 40, 5);
        let bracket = scene.bracket(Camera::Gamma22, 0.5, 3);
        let images: Vec<RgbImage> = bracket.images().iter().map(|im| im.to_encoded()).collect();
        let w = weights(&images, &MertensOptions::default()).unwrap();
        for i in 0..w[0].len() {
            let s: f32 = w.iter().map(|wk| wk[i]).sum();
            assert!((s - 1.0).abs() < 1e-5, "pixel {i}: Σ Ŵ = {s}");
        }
        let fused = fuse_bracket(&bracket, &MertensOptions::default()).unwrap();
        assert!(fused.data().iter().all(|v| (0.0..=1.0).contains(v)));
        // Fusion keeps detail at both ends: the dark left edge is brighter than in the
        // shortest exposure, the bright right edge darker than in the longest.
        let (shortest, longest) = (&images[0], &images[4]);
        assert!(fused.get(30, 20)[1] > shortest.get(30, 20)[1] + 0.05);
        assert!(fused.get(55, 20)[1] < longest.get(55, 20)[1] - 0.05);
        // Along the gradient, the fused image is (mostly) increasing, like the scene.
        let row: Vec<f32> = (0..64).map(|x| fused.get(x, 20)[1]).collect();
        assert!(row[60] > row[30] && row[30] > row[3]);
    }

    #[test]
    fn one_image_and_identical_images_fuse_to_themselves() {
        let scene = SyntheticScene::gradient(33, 17, 1);
        let bracket = scene.bracket(Camera::Gamma22, 0.0, 1);
        let image = bracket.images()[0].to_encoded();
        // Σ_k Ŵ_k L_k with identical inputs is L itself; collapsing inverts the pyramid.
        for n in [1, 3] {
            let fused = fuse(&vec![image.clone(); n], &MertensOptions::default()).unwrap();
            for (a, b) in fused.data().iter().zip(image.data()) {
                assert!((a - b).abs() < 1e-4, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn well_exposedness_prefers_mid_grey() {
        // Two flat grey images, 0.5 and 0.9, no contrast: saturation 0 and contrast 0 make
        // every W ~ 0 with the default exponents; with ω_C = ω_S = 0 the 0.5 image wins.
        let a = RgbImage::from_vec(4, 4, vec![0.5; 48]).unwrap();
        let b = RgbImage::from_vec(4, 4, vec![0.9; 48]).unwrap();
        let options = MertensOptions {
            contrast_exponent: 0.0,
            saturation_exponent: 0.0,
            ..MertensOptions::default()
        };
        let w = weights(&[a.clone(), b.clone()], &options).unwrap();
        // E(0.9)/E(0.5) = exp(−3 · 0.16 / 0.08) = e⁻⁶ per pixel.
        let expected = 1.0 / (1.0 + (-6.0f64).exp());
        assert!((f64::from(w[0][5]) - expected).abs() < 1e-6);
        let fused = fuse(&[a, b], &options).unwrap();
        assert!(
            (f64::from(fused.data()[0]) - (0.5 * expected + 0.9 * (1.0 - expected))).abs() < 1e-5
        );
    }

    #[test]
    fn refuses_bad_input() {
        let a = RgbImage::from_vec(2, 1, vec![0.5, 0.5, 0.5, 0.5, 2.0, 0.5]).unwrap();
        assert!(matches!(
            fuse(&[a], &MertensOptions::default()),
            Err(HdrError::BadSample { index: 4, .. })
        ));
        assert!(fuse(&[], &MertensOptions::default()).is_err());
        let b = RgbImage::new(2, 1);
        let bad = MertensOptions {
            sigma: 0.0,
            ..MertensOptions::default()
        };
        assert!(fuse(&[b], &bad).is_err());
    }
}
