//! A denoiser for rendered frames, guided by the film's albedo, normal and depth layers:
//! the edge-avoiding à-trous wavelet filter of Dammertz, Sewtz, Hanika and Lensch 2010
//! ("Edge-Avoiding À-Trous Wavelet Transform for fast Global Illumination Filtering",
//! HPG 2010): `iterations` passes of the 5 × 5 B3-spline kernel `[1, 4, 6, 4, 1] / 16`
//! with holes (taps `2ⁱ` pixels apart in pass i), each tap weighted by how much its
//! colour, normal, depth and albedo agree with the centre's (Eq. 2–5 there, the colour
//! weight's σ halved every pass; depth compared with what its screen-space gradient
//! predicts, as SVGF does). As in Schied et al. 2017 (SVGF, HPG 2017, §4.1) the
//! filter smooths the image divided by the albedo (the incident light, free of texture)
//! and multiplies the albedo back, so material edges stay sharp. Pixels that see no
//! synthetic surface (the sky, holdouts showing the photograph) are left as they are and
//! take no part.
//!
//! Where the film measured each pixel's noise (its `luminance_error` layer, from two samples
//! on), the colour weight is SVGF's (Schied et al. 2017, Eq. 4 and §4.3): the luminance
//! difference in units of its noise, `exp(−|l_p − l_q| / (σ_l √(Var l_p + Var l_q) + ε))`
//! (SVGF scales by the centre's √Var l_p alone; the variance of the difference makes the
//! weight symmetric, which kept the mean of a flat 4-spp frame within 0.16 % where the
//! centre's alone moved it 0.56 %), with the variance smoothed by a 3 × 3 Gaussian first
//! and carried through every pass as the filtered estimate's own
//! (`Var′ = Σ k² Var / (Σ k)²`). So the filter stops at edges of the
//! light (a shadow's edge, the terminator on a curved surface) that stand above the noise,
//! where a weight on the relative difference alone blurs them. Frames without the layer
//! (one sample a pixel) fall back to that relative weight, its σ halved every pass.
//!
//! The filter is biased (it blurs what it cannot tell from noise); it serves previews and
//! animations that need clean frames fast. Nothing here depends on threads.

use glam::Vec3A;
use heliodon_image::RgbImage;

use crate::film::RenderOutput;

/// Settings of [`denoise`]. The defaults suit 4–64 spp frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenoiseOptions {
    /// Passes (the filter's footprint is `4 · (2^passes − 1) + 1` pixels wide).
    pub iterations: u32,
    /// Colour weight σ_l on the luminance difference of the demodulated image in units of
    /// the difference's standard error, for frames with a `luminance_error` layer. 2 (on
    /// the README's day at sunrise, 2048-spp reference: σ_l = 1.4 left 0.75 % noise and
    /// 0.93 % error, 2 0.65 % and 0.91 %, 5.7 0.54 % and 1.21 %).
    pub sigma_luminance: f32,
    /// Colour weight σ on the relative luminance difference of the demodulated image,
    /// halved every pass, for frames without a measured error (one sample a pixel).
    pub sigma_colour: f32,
    /// Normal weight σ on `‖n_p − n_q‖`.
    pub sigma_normal: f32,
    /// Depth tolerance, relative: a tap whose depth differs from the centre's by what the
    /// local depth gradient predicts plus `sigma_depth · d_p` has weight `e⁻¹`.
    pub sigma_depth: f32,
    /// Albedo weight σ on `‖a_p − a_q‖`.
    pub sigma_albedo: f32,
}

impl Default for DenoiseOptions {
    fn default() -> Self {
        Self {
            iterations: 5,
            sigma_luminance: 2.0,
            sigma_colour: 1.0,
            sigma_normal: 0.3,
            sigma_depth: 0.03,
            sigma_albedo: 0.1,
        }
    }
}

/// B3-spline taps.
const KERNEL: [f32; 5] = [1.0 / 16.0, 1.0 / 4.0, 3.0 / 8.0, 1.0 / 4.0, 1.0 / 16.0];

/// Below this an albedo channel is treated as black: the pixel's light is not demodulated.
const MIN_ALBEDO: f32 = 1e-3;

fn luminance(c: Vec3A) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// A frame whose layers do not all have the composite's size (a hand-built
/// [`RenderOutput`]; the renderer's own always match).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("denoise: the {layer} layer has {found} pixels, the {width}×{height} image {expected}")]
pub struct LayerSizeError {
    /// The layer that does not match: `"alpha"`, `"albedo"`, `"normal"`, `"depth"` or
    /// `"luminance error"`.
    pub layer: &'static str,
    /// Its pixel count.
    pub found: usize,
    /// The composite's pixel count.
    pub expected: usize,
    /// The composite's width, px.
    pub width: u32,
    /// The composite's height, px.
    pub height: u32,
}

/// Checks that every guide layer has the composite's pixel count.
fn check_layers(frame: &RenderOutput) -> Result<(), LayerSizeError> {
    let (width, height) = (frame.image.width(), frame.image.height());
    let expected = width as usize * height as usize;
    let pixels = |img: &RgbImage| img.width() as usize * img.height() as usize;
    for (layer, found) in [
        ("alpha", frame.alpha.len()),
        ("albedo", pixels(&frame.albedo)),
        ("normal", pixels(&frame.normal)),
        ("depth", frame.depth.len()),
        ("luminance error", frame.luminance_error.len()),
    ] {
        if found != expected
            || (layer == "albedo" && frame.albedo.width() != width)
            || (layer == "normal" && frame.normal.width() != width)
        {
            return Err(LayerSizeError {
                layer,
                found,
                expected,
                width,
                height,
            });
        }
    }
    Ok(())
}

/// The denoised composite of `frame` (same size; the other layers are the guides). An
/// error, not a panic, when a guide layer's size differs from the composite's.
pub fn denoise(frame: &RenderOutput, options: &DenoiseOptions) -> Result<RgbImage, LayerSizeError> {
    check_layers(frame)?;
    let (w, h) = (frame.image.width(), frame.image.height());
    let n = (w * h) as usize;
    let at = |img: &RgbImage, i: usize| Vec3A::from(img.get(i as u32 % w, i as u32 / w));
    let albedo: Vec<Vec3A> = (0..n).map(|i| at(&frame.albedo, i)).collect();
    let normal: Vec<Vec3A> = (0..n).map(|i| at(&frame.normal, i)).collect();
    // A synthetic surface: some camera ray hit one (finite depth) that is not a holdout
    // (alpha counts synthetic hits only). A holdout shows the photograph behind it, whose
    // texture is not noise and owes nothing to the holdout material's albedo. A pixel
    // that is not finite, in its colour or a guide, is left as it is and is no tap: one
    // NaN would otherwise void the weights of every pixel whose kernel reaches it.
    let surface: Vec<bool> = (0..n)
        .map(|i| {
            frame.depth.get(i).is_some_and(|d| d.is_finite())
                && frame.alpha.get(i).is_some_and(|&a| a > 0.0)
                && at(&frame.image, i).is_finite()
                && albedo[i].is_finite()
                && normal[i].is_finite()
        })
        .collect();
    let demodulate =
        |c: Vec3A, a: Vec3A| Vec3A::select(a.cmpgt(Vec3A::splat(MIN_ALBEDO)), c / a, c);
    // Screen-space depth gradient, so that a tilted plane's depth change across the kernel
    // is not taken for an edge (Schied et al. 2017, Eq. 3: `|z_p − z_q| / (σ_z |∇z · (p −
    // q)| + ε)`): per axis the smaller one-sided difference to a surface neighbour, which
    // stays on the pixel's own surface at a depth edge (a central difference there would
    // take the jump for the slope and let the filter across it).
    let depth_at = |x: i64, y: i64| -> Option<f32> {
        if x < 0 || y < 0 || x >= i64::from(w) || y >= i64::from(h) {
            return None;
        }
        let i = (y * i64::from(w) + x) as usize;
        surface[i].then(|| frame.depth[i])
    };
    let gradient: Vec<[f32; 2]> = (0..n)
        .map(|i| {
            let (x, y) = ((i as u32 % w) as i64, (i as u32 / w) as i64);
            let Some(centre) = depth_at(x, y) else {
                return [0.0; 2];
            };
            let slope = |before: Option<f32>, after: Option<f32>| {
                let (b, a) = (
                    before.map(|d| (centre - d).abs()),
                    after.map(|d| (d - centre).abs()),
                );
                match (b, a) {
                    (Some(b), Some(a)) => b.min(a),
                    (Some(g), None) | (None, Some(g)) => g,
                    (None, None) => 0.0,
                }
            };
            [
                slope(depth_at(x - 1, y), depth_at(x + 1, y)),
                slope(depth_at(x, y - 1), depth_at(x, y + 1)),
            ]
        })
        .collect();
    let mut light: Vec<Vec3A> = (0..n)
        .map(|i| demodulate(at(&frame.image, i), albedo[i]))
        .collect();
    let mut variance = demodulated_variance(frame, &light, &surface);
    let mut next = light.clone();
    let mut next_variance = variance.clone();
    for pass in 0..options.iterations.min(12) {
        let step = 1i64 << pass;
        let sigma_c = options.sigma_colour.max(1e-6) / (1u32 << pass) as f32;
        for y in 0..i64::from(h) {
            for x in 0..i64::from(w) {
                let p = (y * i64::from(w) + x) as usize;
                if !surface[p] {
                    continue;
                }
                let (cp, np, ap, dp) = (light[p], normal[p], albedo[p], frame.depth[p]);
                let lp = luminance(cp);
                // SVGF's luminance scale, or `None` for the relative weight.
                let sigma_l = options.sigma_luminance.max(1e-6);
                let mut sum = Vec3A::ZERO;
                let mut weight = 0.0;
                let mut sum_variance = 0.0;
                for (ky, hy) in KERNEL.iter().enumerate() {
                    let qy = y + (ky as i64 - 2) * step;
                    if !(0..i64::from(h)).contains(&qy) {
                        continue;
                    }
                    for (kx, hx) in KERNEL.iter().enumerate() {
                        let qx = x + (kx as i64 - 2) * step;
                        if !(0..i64::from(w)).contains(&qx) {
                            continue;
                        }
                        let q = (qy * i64::from(w) + qx) as usize;
                        if !surface[q] {
                            continue;
                        }
                        let lq = luminance(light[q]);
                        let colour = match &variance {
                            Some(v) => (lp - lq).abs() / (sigma_l * (v[p] + v[q]).sqrt() + 1e-6),
                            None => {
                                ((lp - lq).abs() / (0.5 * (lp + lq)).max(1e-6) / sigma_c).powi(2)
                            }
                        };
                        let dn = (np - normal[q]).length();
                        let (ox, oy) = ((qx - x) as f32, (qy - y) as f32);
                        let expected = (gradient[p][0] * ox).abs() + (gradient[p][1] * oy).abs();
                        let dd = (dp - frame.depth[q]).abs()
                            / (expected + options.sigma_depth * dp).max(1e-6);
                        let da = (ap - albedo[q]).length();
                        let e = colour
                            + (dn / options.sigma_normal.max(1e-6)).powi(2)
                            + dd
                            + (da / options.sigma_albedo.max(1e-6)).powi(2);
                        let k = hx * hy * (-e).exp();
                        sum += k * light[q];
                        weight += k;
                        if let Some(v) = &variance {
                            sum_variance += k * k * v[q];
                        }
                    }
                }
                next[p] = if weight > 0.0 { sum / weight } else { cp };
                if let (Some(v), Some(nv)) = (&variance, &mut next_variance) {
                    nv[p] = if weight > 0.0 {
                        sum_variance / (weight * weight)
                    } else {
                        v[p]
                    };
                }
            }
        }
        std::mem::swap(&mut light, &mut next);
        std::mem::swap(&mut variance, &mut next_variance);
    }
    let mut out = RgbImage::new(w, h);
    for i in 0..n {
        let a = albedo[i];
        let c = if surface[i] {
            Vec3A::select(a.cmpgt(Vec3A::splat(MIN_ALBEDO)), light[i] * a, light[i])
        } else {
            at(&frame.image, i)
        };
        out.set(i as u32 % w, i as u32 / w, c.to_array());
    }
    Ok(out)
}

/// The variance of each surface pixel's demodulated luminance, (W·m⁻²·sr⁻¹)² per unit
/// albedo, smoothed by a 3 × 3 Gaussian over surface pixels (SVGF §4.3: a few samples give
/// a noisy variance), or `None` when some surface pixel has no error estimate. The film's
/// error is the composite's; demodulation scales it as it scales the pixel's luminance
/// (exact when the noise has the pixel's colour).
fn demodulated_variance(
    frame: &RenderOutput,
    light: &[Vec3A],
    surface: &[bool],
) -> Option<Vec<f32>> {
    let (w, h) = (frame.image.width() as usize, frame.image.height() as usize);
    let raw: Vec<f32> = (0..w * h)
        .map(|i| {
            if !surface[i] {
                return 0.0;
            }
            let seen = luminance(Vec3A::from(frame.image.get((i % w) as u32, (i / w) as u32)));
            let scale = if seen > 0.0 {
                luminance(light[i]) / seen
            } else {
                1.0
            };
            (frame.luminance_error[i] * scale).powi(2)
        })
        .collect();
    if (0..w * h).any(|i| surface[i] && !raw[i].is_finite()) {
        return None;
    }
    const GAUSS: [f32; 3] = [0.25, 0.5, 0.25];
    Some(
        (0..w * h)
            .map(|p| {
                if !surface[p] {
                    return 0.0;
                }
                let (x, y) = ((p % w) as i64, (p / w) as i64);
                let (mut sum, mut weight) = (0.0, 0.0);
                for (dy, gy) in GAUSS.iter().enumerate() {
                    for (dx, gx) in GAUSS.iter().enumerate() {
                        let (qx, qy) = (x + dx as i64 - 1, y + dy as i64 - 1);
                        if qx < 0 || qy < 0 || qx >= w as i64 || qy >= h as i64 {
                            continue;
                        }
                        let q = qy as usize * w + qx as usize;
                        if surface[q] {
                            sum += gx * gy * raw[q];
                            weight += gx * gy;
                        }
                    }
                }
                sum / weight
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat 16 × 16 frame whose light alternates 0.4 / 0.6 in a checkerboard (pure noise
    /// around 0.5), with one NaN pixel: every other pixel comes out finite and smoothed,
    /// the NaN's neighbours too (before, a NaN tap voided their weights and left them
    /// unfiltered), and the NaN pixel stays as it was.
    #[test]
    fn a_nan_pixel_neither_spreads_nor_stops_the_filter() {
        let (w, h) = (16u32, 16u32);
        let mut frame = RenderOutput {
            image: RgbImage::new(w, h),
            alpha: vec![1.0; (w * h) as usize],
            shadow: RgbImage::new(w, h),
            albedo: RgbImage::new(w, h),
            normal: RgbImage::new(w, h),
            depth: vec![2.0; (w * h) as usize],
            luminance_error: vec![f32::NAN; (w * h) as usize],
            discarded_samples: 0,
        };
        for y in 0..h {
            for x in 0..w {
                let l = if (x + y) % 2 == 0 { 0.4 } else { 0.6 };
                frame.image.set(x, y, [l * 0.5; 3]);
                frame.albedo.set(x, y, [0.5; 3]);
                frame.normal.set(x, y, [0.0, 0.0, 1.0]);
            }
        }
        frame.image.set(8, 8, [f32::NAN; 3]);
        let out = denoise(&frame, &DenoiseOptions::default()).unwrap();
        assert!(out.get(8, 8)[0].is_nan());
        for y in 0..h {
            for x in 0..w {
                if (x, y) == (8, 8) {
                    continue;
                }
                let v = out.get(x, y)[1];
                assert!((v - 0.25).abs() < 0.01, "({x}, {y}): {v}");
            }
        }
    }

    /// A depth edge alone keeps the two sides apart: a 16 × 16 frame, its left half a
    /// surface 1 m away lit 0.50, its right half one 3 m away lit 0.52 (same normal and
    /// albedo, so only depth tells them apart), noise-free. Every pixel keeps its own
    /// side's light within 0.1 %. Before, the pixels along the edge took the jump for the
    /// depth gradient (a central difference across it) and blended the sides by 0.3 %.
    /// With a measured error (the SVGF weight) or without (the relative one).
    #[test]
    fn a_depth_edge_is_an_edge() {
        for error in [f32::NAN, 0.002] {
            depth_edge_keeps_its_sides(error);
        }
    }

    fn depth_edge_keeps_its_sides(error: f32) {
        let (w, h) = (16u32, 16u32);
        let mut frame = RenderOutput {
            image: RgbImage::new(w, h),
            alpha: vec![1.0; (w * h) as usize],
            shadow: RgbImage::new(w, h),
            albedo: RgbImage::new(w, h),
            normal: RgbImage::new(w, h),
            depth: vec![0.0; (w * h) as usize],
            luminance_error: vec![error; (w * h) as usize],
            discarded_samples: 0,
        };
        let side = |x: u32| if x < w / 2 { (1.0, 0.50) } else { (3.0, 0.52) };
        for y in 0..h {
            for x in 0..w {
                let (depth, l) = side(x);
                frame.image.set(x, y, [l * 0.5; 3]);
                frame.albedo.set(x, y, [0.5; 3]);
                frame.normal.set(x, y, [0.0, 0.0, 1.0]);
                frame.depth[(y * w + x) as usize] = depth;
            }
        }
        let out = denoise(&frame, &DenoiseOptions::default()).unwrap();
        for y in 0..h {
            for x in 0..w {
                let want = 0.5 * side(x).1;
                let v = out.get(x, y)[1];
                assert!(
                    (v / want - 1.0).abs() < 1e-3,
                    "({x}, {y}), error {error}: {v} vs {want}"
                );
            }
        }
    }

    /// An edge of the light alone (a shadow's edge: same normal, depth and albedo) with
    /// noise of a known spread: a 32 × 32 frame, light 0.3 left of x = 16 and 0.6 right of
    /// it, each pixel off by ±σ (σ = 0.03, a fixed pseudo-random sign), its luminance error
    /// σ/√2 as two samples would estimate it. With the error layer the filter keeps the
    /// columns beside the edge within 1.5 % of their side's light on average (0.8 % when
    /// written) and still removes most of the noise (RMS about each side's light under
    /// σ/2.5; σ/2.6 when written). The relative weight alone blends the sides: those
    /// columns move 5 % and more (19.5 % when written; checked too, so the test tells the
    /// two apart).
    #[test]
    fn an_edge_of_the_light_above_the_noise_stays_sharp() {
        let (w, h) = (32u32, 32u32);
        let n = (w * h) as usize;
        let sigma = 0.03f32;
        let truth = |x: u32| if x < w / 2 { 0.3f32 } else { 0.6 };
        let frame = |error: f32| {
            let mut frame = RenderOutput {
                image: RgbImage::new(w, h),
                alpha: vec![1.0; n],
                shadow: RgbImage::new(w, h),
                albedo: RgbImage::new(w, h),
                normal: RgbImage::new(w, h),
                depth: vec![2.0; n],
                luminance_error: vec![error; n],
                discarded_samples: 0,
            };
            let mut state = 0x2545_f491_4f6c_dd1du64;
            for y in 0..h {
                for x in 0..w {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    let sign = if state & 1 == 0 { -1.0 } else { 1.0 };
                    frame.image.set(x, y, [truth(x) + sign * sigma; 3]);
                    frame.albedo.set(x, y, [1.0; 3]);
                    frame.normal.set(x, y, [0.0, 0.0, 1.0]);
                }
            }
            denoise(&frame, &DenoiseOptions::default()).unwrap()
        };
        // The bias of the two columns beside the edge: their mean over the rows (where the
        // noise left averages out) against their side's light.
        let worst_at_edge = |out: &RgbImage| {
            [w / 2 - 1, w / 2]
                .map(|x| {
                    ((0..h).map(|y| out.get(x, y)[1]).sum::<f32>() / h as f32 / truth(x) - 1.0)
                        .abs()
                })
                .into_iter()
                .fold(0.0f32, f32::max)
        };
        let measured = frame(sigma / 2f32.sqrt());
        let edge = worst_at_edge(&measured);
        assert!(edge < 0.015, "the edge moved {edge}");
        let residual = ((0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| (measured.get(x, y)[1] - truth(x)).powi(2))
            .sum::<f32>()
            / n as f32)
            .sqrt();
        assert!(residual < sigma / 2.5, "noise left {residual} of {sigma}");
        let relative = worst_at_edge(&frame(f32::NAN));
        assert!(
            relative > 0.05,
            "the relative weight kept the edge to {relative}"
        );
    }

    /// A frame whose guide layers are smaller than its image (built by hand) is refused
    /// with an error naming the layer; before, the guides were indexed out of bounds and
    /// the denoiser panicked.
    #[test]
    fn mismatched_layers_are_an_error_not_a_panic() {
        let full = || RenderOutput {
            image: RgbImage::new(8, 8),
            alpha: vec![1.0; 64],
            shadow: RgbImage::new(8, 8),
            albedo: RgbImage::new(8, 8),
            normal: RgbImage::new(8, 8),
            depth: vec![1.0; 64],
            luminance_error: vec![0.01; 64],
            discarded_samples: 0,
        };
        assert!(denoise(&full(), &DenoiseOptions::default()).is_ok());
        type Spoil = fn(&mut RenderOutput);
        let cases: [(&str, Spoil); 5] = [
            ("albedo", |f| f.albedo = RgbImage::new(4, 4)),
            ("normal", |f| f.normal = RgbImage::new(16, 4)),
            ("depth", |f| f.depth.truncate(10)),
            ("alpha", |f| f.alpha.clear()),
            ("luminance error", |f| f.luminance_error.truncate(63)),
        ];
        for (layer, spoil) in cases {
            let mut frame = full();
            spoil(&mut frame);
            let err = denoise(&frame, &DenoiseOptions::default()).unwrap_err();
            assert_eq!(err.layer, layer);
            assert!(err.to_string().contains(layer), "{err}");
        }
    }
}
