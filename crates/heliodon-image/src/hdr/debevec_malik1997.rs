//! Response recovery of Debevec & Malik 1997, "Recovering high dynamic range radiance maps
//! from photographs" (SIGGRAPH 1997), and the paper's `gsolve` Matlab listing (the paper's
//! section, appendix and equation numbers could not be checked against its text, so the
//! formulas are written out below instead).
//!
//! For N sample pixels `i` seen in P exposures `j`, the unknowns `g(0..=255)` and
//! `ln E_i` minimise the paper's weighted least-squares objective (with its hat weight `w`),
//!
//! ```text
//! O = Σ_i Σ_j {w(Z_ij) [g(Z_ij) − ln E_i − ln Δt_j]}² + λ Σ_{z=1}^{254} [w(z) g''(z)]²
//! ```
//!
//! with `g''(z) = g(z−1) − 2 g(z) + g(z+1)` and the extra equation `g(128) = 0` fixing the
//! scale. As in `gsolve` (and OpenCV), the smoothness rows are `λ w(z) g''(z)`, so λ enters
//! the objective squared. The paper leaves λ to the user; heliodon's defaults, λ = 20 and
//! 4096 samples, were chosen by measurement on the synthetic brackets of `bench/` (7
//! exposures one stop apart, gamma-2.2 camera with 0.5-code noise; log-RMS error of the
//! merged radiance against the truth, log-domain merge, 1000 × 750 bracket):
//!
//! | λ | 1024 samples | 4096 samples | 16384 samples |
//! | --- | --- | --- | --- |
//! | 2 | – | 0.0226 | 0.0226 |
//! | 5 | – | 0.0225 | 0.0225 |
//! | 10 | 0.0224 | 0.0223 | 0.0224 |
//! | 20 | 0.0228 | 0.0222 | – |
//! | 50 | 0.0289 | 0.0231 | – |
//!
//! On the 4000 × 3000 bracket: λ = 20 with 4096 samples 0.0222, with 1024 samples 0.0223,
//! λ = 10 with 4096 samples 0.0223; the former default λ = 50, 1024 samples with a linear
//! merge 0.0330. A strong λ (it enters squared) bends the curve's ends, where few samples
//! pin it; below λ ≈ 10 the noise of the samples shows in `g`.
//!
//! | option | meaning | default |
//! | --- | --- | --- |
//! | `lambda` | smoothness λ (≥ 0) | 20 |
//! | `samples` | target number of sample pixels N per channel | 4096 |
//! | `max_gradient` | largest code step to a 4-neighbour in the middle exposure for a sample | 16 |
//! | `weighting` | `w(Z)` | [`Weighting::Hat`] (the paper's hat, zero at 0 and 255) |
//! | `enforce_monotonic` | isotonic regression of the result (not in the paper) | false |
//!
//! # Sampling
//! The paper asks for N (P − 1) > Z_max − Z_min pixels "with sufficiently uniformly
//! distributed intensities" and "low intensity variance" (quotes not checked against the
//! paper's text). heliodon requires
//! N ≥ 512 / (P − 1) and chooses the pixels per channel by stratifying on `Σ_j Z_ij`, which
//! grows with radiance for any increasing `f`, into 256 strata of equal width, taking at most
//! `⌈samples / 256⌉` pixels from each, in a scrambled scan order so that they spread over the
//! image. At most [`MAX_CANDIDATES`] (2¹⁸) candidate pixels, runs of 4 consecutive pixels
//! at scrambled places (so that a run shares cache lines), are examined per channel, and the scan stops once `256 · ⌈samples / 256⌉` pixels are
//! chosen, so the sampling cost does not grow with the image size. Pixels with fewer than two exposures of non-zero weight carry no information on `g`
//! and are skipped; pixels whose middle exposure steps by more than `max_gradient` codes to a
//! neighbour are skipped in a first pass (a second pass fills strata still short).
//!
//! # Solver
//! The pixel unknowns `ln E_i` occur only in their own P data rows, so the normal matrix
//! `AᵀA = [[G, B], [Bᵀ, D]]` has a *diagonal* block `D`. Eliminating them (Schur complement
//! `S = G − B D⁻¹ Bᵀ`, a 256 × 256 symmetric positive definite matrix once `g(128) = 0` is
//! added) gives exactly the least-squares `g` of the objective with a 256 × 256 Cholesky
//! factorisation (nalgebra), whatever N is; a dense SVD of the (NP + 255) × (256 + N) system,
//! as `gsolve` does, would cost O((256 + N)³) and limit N to a few hundred. Squaring the
//! condition number is harmless here: the entries stay below ~10⁹ and f64 keeps ~7 digits.
//!
//! # Monotonicity
//! The paper does not constrain `g` to increase; with `enforce_monotonic` the solution is
//! projected on non-decreasing curves by the pool-adjacent-violators algorithm (Barlow et
//! al., *Statistical inference under order restrictions*, 1972) and re-shifted to
//! `g(128) = 0`.

use nalgebra::{DMatrix, DVector};

use super::{Bracket, HdrError, ResponseCurve, Weighting};

/// Choices of [`calibrate`] (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DebevecOptions {
    /// Smoothness weight λ (≥ 0, finite).
    pub lambda: f64,
    /// Target number of sample pixels per channel (at most ⌈samples / 256⌉ per stratum).
    pub samples: usize,
    /// Largest code difference to a 4-neighbour in the middle exposure (first pass).
    pub max_gradient: u8,
    /// Weighting `w(Z)` of the data and smoothness terms.
    pub weighting: Weighting,
    /// Project the result on non-decreasing curves (not in the paper).
    pub enforce_monotonic: bool,
}

impl Default for DebevecOptions {
    fn default() -> Self {
        Self {
            lambda: 20.0,
            samples: 4096,
            max_gradient: 16,
            weighting: Weighting::Hat,
            enforce_monotonic: false,
        }
    }
}

/// The smallest N accepted for P exposures: ⌈512 / (P − 1)⌉ (module docs).
pub fn min_samples(exposures: usize) -> usize {
    512usize.div_ceil(exposures.saturating_sub(1).max(1))
}

/// Recovers `g` for each channel of `bracket` (at least two exposures).
pub fn calibrate(bracket: &Bracket, options: &DebevecOptions) -> Result<ResponseCurve, HdrError> {
    if !(options.lambda >= 0.0 && options.lambda.is_finite()) {
        return Err(HdrError::InvalidParameter {
            name: "lambda",
            value: options.lambda,
            reason: "must be finite and ≥ 0",
        });
    }
    let p = bracket.len();
    if p < 2 {
        return Err(HdrError::TooFewExposures {
            found: p,
            needed: 2,
        });
    }
    let ln_dt: Vec<f64> = bracket.exposure_times_s().iter().map(|t| t.ln()).collect();
    let weights = options.weighting.table();
    let needed = min_samples(p);
    let candidates = if bracket.width() == 0 || bracket.height() == 0 {
        None
    } else {
        Some(Candidates::gather(bracket, options.weighting))
    };
    let results: Vec<Result<[f64; 256], HdrError>> = {
        use rayon::prelude::*;
        (0..3usize)
            .into_par_iter()
            .map(|channel| {
                let chosen = candidates
                    .as_ref()
                    .map_or_else(Vec::new, |cand| cand.select(channel, options));
                if chosen.len() < needed {
                    return Err(HdrError::TooFewSamples {
                        channel,
                        found: chosen.len(),
                        needed,
                    });
                }
                let codes = candidates.as_ref().map_or(&[][..], |cand| &cand.codes);
                let z: Vec<u8> = chosen
                    .iter()
                    .flat_map(|&k| (0..p).map(move |j| codes[(k * p + j) * 3 + channel]))
                    .collect();
                let mut g = solve_channel(&z, &ln_dt, options.lambda, &weights)
                    .ok_or(HdrError::Singular { channel })?;
                if options.enforce_monotonic {
                    make_non_decreasing(&mut g);
                }
                Ok(g)
            })
            .collect()
    };
    let mut g = [[0.0; 256]; 3];
    for (c, r) in results.into_iter().enumerate() {
        g[c] = r?;
    }
    ResponseCurve::new(g)
}

/// A step coprime with `n` near `0.618 n`, for a scrambled visit `t · step mod n`.
fn scramble_step(n: usize) -> usize {
    fn gcd(a: usize, b: usize) -> usize {
        if b == 0 {
            a
        } else {
            gcd(b, a % b)
        }
    }
    let mut step = ((n as f64 * 0.618_033_988_75) as usize).max(1);
    while gcd(step, n) != 1 {
        step += 1;
    }
    step
}

/// The scrambled visit `step, 2 step, … mod n` of `count ≤ n` distinct indices (step
/// coprime with `n`, so no index repeats), by conditional subtraction instead of `%`.
fn scrambled(n: usize, count: usize) -> impl Iterator<Item = usize> {
    let step = scramble_step(n) % n.max(1);
    let mut i = 0usize;
    (0..count).map(move |_| {
        i += step;
        if i >= n {
            i -= n;
        }
        i
    })
}

/// Most candidate pixels [`sample_pixels`] examines per channel (module docs, "Sampling").
pub const MAX_CANDIDATES: usize = 1 << 18;

/// Consecutive pixels per run of candidates (module docs, "Sampling").
const CANDIDATE_RUN: usize = 4;

/// The candidate pixels of the sampling and their data, gathered once for all channels.
struct Candidates {
    /// Pixel indices (row-major), increasing.
    pixels: Vec<usize>,
    /// Per candidate, per channel: its stratum, `u16::MAX` when fewer than two exposures
    /// have non-zero weight.
    stratum: Vec<[u16; 3]>,
    /// Per candidate, per channel: the largest code step to a 4-neighbour in the middle
    /// exposure.
    gradient: Vec<[u8; 3]>,
    /// Per candidate: its codes, exposure-major then channel (`P × 3` bytes).
    codes: Vec<u8>,
}

impl Candidates {
    /// All pixels, or `MAX_CANDIDATES / 4` runs of 4 pixels at the places of the scrambled
    /// visit, read in increasing index order (sequential memory access), in parallel.
    fn gather(bracket: &Bracket, weighting: Weighting) -> Candidates {
        use rayon::prelude::*;
        let (w, h) = (bracket.width() as usize, bracket.height() as usize);
        let n = w * h;
        let p = bracket.len();
        let weights = weighting.table();
        let mid = bracket.images()[bracket.middle_index()].data();
        let span = 255 * p + 1;
        // Runs of CANDIDATE_RUN consecutive pixels at scrambled places (all pixels when the
        // image has at most MAX_CANDIDATES): a run shares its cache lines in every image.
        let mut pixels: Vec<usize> = if n <= MAX_CANDIDATES {
            (0..n).collect()
        } else {
            let runs = n / CANDIDATE_RUN;
            let mut starts: Vec<usize> = scrambled(runs, MAX_CANDIDATES / CANDIDATE_RUN).collect();
            starts.sort_unstable();
            starts
                .into_iter()
                .flat_map(|r| r * CANDIDATE_RUN..(r + 1) * CANDIDATE_RUN)
                .collect()
        };
        pixels.sort_unstable();
        let m = pixels.len();
        let mut stratum = vec![[u16::MAX; 3]; m];
        let mut gradient = vec![[0u8; 3]; m];
        let mut codes = vec![0u8; m * p * 3];
        const CHUNK: usize = 4096;
        stratum
            .par_chunks_mut(CHUNK)
            .zip(gradient.par_chunks_mut(CHUNK))
            .zip(codes.par_chunks_mut(CHUNK * p * 3))
            .zip(pixels.par_chunks(CHUNK))
            .for_each(|(((st, gr), co), px)| {
                for (k, &i) in px.iter().enumerate() {
                    let zs = &mut co[k * p * 3..(k + 1) * p * 3];
                    for (j, im) in bracket.images().iter().enumerate() {
                        zs[3 * j..3 * j + 3].copy_from_slice(&im.data()[3 * i..3 * i + 3]);
                    }
                    let (x, y) = (i % w, i / w);
                    for c in 0..3 {
                        let (mut sum, mut informative) = (0usize, 0usize);
                        for j in 0..p {
                            let z = zs[3 * j + c] as usize;
                            sum += z;
                            informative += usize::from(weights[z] > 0.0);
                        }
                        if informative >= 2 {
                            st[k][c] = (sum * 256 / span) as u16;
                        }
                        let z0 = i32::from(mid[3 * i + c]);
                        let step_to = |j: usize| (i32::from(mid[3 * j + c]) - z0).unsigned_abs();
                        let mut grad = 0;
                        if x > 0 {
                            grad = grad.max(step_to(i - 1));
                        }
                        if x + 1 < w {
                            grad = grad.max(step_to(i + 1));
                        }
                        if y > 0 {
                            grad = grad.max(step_to(i - w));
                        }
                        if y + 1 < h {
                            grad = grad.max(step_to(i + w));
                        }
                        gr[k][c] = grad.min(255) as u8;
                    }
                }
            });
        Candidates {
            pixels,
            stratum,
            gradient,
            codes,
        }
    }

    /// The candidates (indices into `pixels`) chosen for `channel`: strata filled by visiting
    /// the candidates in a second scrambled order, first only those whose gradient is at most
    /// `max_gradient`, then any; each pass stops once `256 · ⌈samples / 256⌉` are chosen.
    fn select(&self, channel: usize, options: &DebevecOptions) -> Vec<usize> {
        let m = self.pixels.len();
        let per_stratum = options.samples.div_ceil(256).max(1);
        let target = per_stratum * 256;
        let mut counts = [0usize; 256];
        let mut taken = vec![false; m];
        // No more can be chosen than there are candidates, whatever `samples` asks for.
        let mut chosen = Vec::with_capacity(target.min(m));
        for pass in 0..2 {
            for k in scrambled(m, m) {
                if chosen.len() >= target {
                    return chosen;
                }
                let s = self.stratum[k][channel];
                if taken[k]
                    || s == u16::MAX
                    || (pass == 0 && self.gradient[k][channel] > options.max_gradient)
                {
                    continue;
                }
                let s = s as usize;
                if counts[s] >= per_stratum {
                    continue;
                }
                counts[s] += 1;
                taken[k] = true;
                chosen.push(k);
            }
        }
        chosen
    }
}

/// Pixel indices (row-major) sampled for `channel` (module docs, "Sampling").
///
/// The candidates (at most [`MAX_CANDIDATES`], in runs of 4 pixels at scrambled places) are
/// read in increasing index order into compact stratum and gradient tables; the strata are
/// then filled by visiting those tables in a second scrambled order, and each pass stops as
/// soon as `256 · ⌈samples / 256⌉` pixels are chosen. The cost is therefore independent of
/// the image size.
pub fn sample_pixels(bracket: &Bracket, channel: usize, options: &DebevecOptions) -> Vec<usize> {
    if bracket.width() == 0 || bracket.height() == 0 || channel >= 3 {
        return Vec::new();
    }
    let candidates = Candidates::gather(bracket, options.weighting);
    candidates
        .select(channel, options)
        .into_iter()
        .map(|k| candidates.pixels[k])
        .collect()
}

/// Minimises the objective (module docs) for one channel. `z` holds, for each sample pixel in turn, its P codes
/// (exposure order of `ln_dt`, natural logs of the exposures). Returns `None` when the
/// reduced system is not positive definite (too little data).
pub fn solve_channel(
    z: &[u8],
    ln_dt: &[f64],
    lambda: f64,
    weights: &[f64; 256],
) -> Option<[f64; 256]> {
    let p = ln_dt.len();
    if p == 0 || !z.len().is_multiple_of(p) {
        return None;
    }
    let mut s = DMatrix::<f64>::zeros(256, 256);
    let mut rhs = DVector::<f64>::zeros(256);
    // Data rows w (g(Z) − ln E_i) = w ln Δt_j, the pixel unknown eliminated (module docs).
    let mut entries: Vec<(usize, f64)> = Vec::with_capacity(p);
    for pixel in z.chunks_exact(p) {
        entries.clear();
        let (mut d, mut rhs_e) = (0.0, 0.0);
        for (j, &zj) in pixel.iter().enumerate() {
            let a2 = weights[zj as usize].powi(2);
            if a2 == 0.0 {
                continue;
            }
            let zi = zj as usize;
            s[(zi, zi)] += a2;
            rhs[zi] += a2 * ln_dt[j];
            d += a2;
            rhs_e -= a2 * ln_dt[j];
            match entries.iter_mut().find(|(u, _)| *u == zi) {
                Some(e) => e.1 -= a2,
                None => entries.push((zi, -a2)),
            }
        }
        if d == 0.0 {
            continue;
        }
        for &(u, bu) in &entries {
            rhs[u] -= bu * rhs_e / d;
            for &(v, bv) in &entries {
                s[(u, v)] -= bu * bv / d;
            }
        }
    }
    // g(128) = 0.
    s[(128, 128)] += 1.0;
    // Smoothness rows λ w(z) [g(z−1) − 2 g(z) + g(z+1)] = 0.
    for zc in 1..255usize {
        let l = lambda * weights[zc];
        let c = [l, -2.0 * l, l];
        for (a, ca) in c.iter().enumerate() {
            for (b, cb) in c.iter().enumerate() {
                s[(zc - 1 + a, zc - 1 + b)] += ca * cb;
            }
        }
    }
    let chol = s.cholesky()?;
    let g = chol.solve(&rhs);
    let mut out = [0.0; 256];
    for (o, v) in out.iter_mut().zip(g.iter()) {
        *o = *v;
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// Pool-adjacent-violators projection of `g` on non-decreasing sequences (equal weights),
/// then shifted so that `g(128) = 0` (module docs, "Monotonicity").
pub fn make_non_decreasing(g: &mut [f64; 256]) {
    // Blocks of (sum, count), merged while the previous mean exceeds the next.
    let mut blocks: Vec<(f64, usize)> = Vec::with_capacity(256);
    for &v in g.iter() {
        blocks.push((v, 1));
        while blocks.len() > 1 {
            let (s1, n1) = blocks[blocks.len() - 1];
            let (s0, n0) = blocks[blocks.len() - 2];
            if s0 / n0 as f64 > s1 / n1 as f64 {
                blocks.pop();
                let last = blocks.len() - 1;
                blocks[last] = (s0 + s1, n0 + n1);
            } else {
                break;
            }
        }
    }
    let mut z = 0;
    for (sum, count) in blocks {
        let mean = sum / count as f64;
        for v in &mut g[z..z + count] {
            *v = mean;
        }
        z += count;
    }
    let offset = g[128];
    for v in g.iter_mut() {
        *v -= offset;
    }
}

#[cfg(test)]
mod tests {
    use super::super::merge::{merge, MergeDomain, MergeOptions};
    use super::super::synthetic::{Camera, SyntheticScene};
    use super::*;

    #[test]
    fn recovers_a_known_camera_curve_and_radiance() {
        let scene = SyntheticScene::gradient(96, 64, 7);
        for camera in [Camera::Gamma22, Camera::Shoulder] {
            let bracket = scene.bracket(camera, 0.3, 1234);
            let response = calibrate(&bracket, &DebevecOptions::default()).unwrap();
            // Curve: the true ln f⁻¹ up to the scale. The smoothness term bends g where
            // the true curve is most curved (low Z) and few samples pin it (Z near 255).
            let err = camera.curve_error(&response, 16..=240);
            assert!(
                err < 0.025,
                "{camera:?}: curve max |Δg| over 16..=240 = {err}"
            );
            let err = camera.curve_error(&response, 8..=250);
            assert!(
                err < 0.15,
                "{camera:?}: curve max |Δg| over 8..=250 = {err}"
            );
            for domain in [MergeDomain::Linear, MergeDomain::Log] {
                let options = MergeOptions {
                    domain,
                    ..MergeOptions::default()
                };
                let (radiance, report) = merge(&bracket, &response, &options).unwrap();
                let stats = scene.compare(&radiance, &bracket);
                assert!(
                    stats.log_rms < 0.01 && stats.p99_rel < 0.02,
                    "{camera:?} {domain:?}: {stats:?}"
                );
                assert!(stats.count > 5000, "{stats:?}");
                assert!(report.saturated_pixels > 0);
            }
        }
    }

    #[test]
    fn sky_hdri_bracket_round_trip() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/data/hdri/pmndrs_sky_512x256.hdr"
        );
        if !std::path::Path::new(path).exists() {
            return;
        }
        let full = crate::read(path, &crate::Limits::default()).unwrap();
        // 4 × 4 box-averaged to 128 × 64, to keep the debug-build test fast.
        let (w, h) = (full.width() / 4, full.height() / 4);
        let mut truth = crate::RgbImage::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0.0f32; 3];
                for (dy, dx) in (0..4).flat_map(|dy| (0..4).map(move |dx| (dy, dx))) {
                    let p = full.get(4 * x + dx, 4 * y + dy);
                    for c in 0..3 {
                        sum[c] += p[c] / 16.0;
                    }
                }
                truth.set(x, y, sum.map(|v| v.max(1e-6)));
            }
        }
        // Exposures centred on the median radiance: the middle one maps it to X = 0.18.
        let mut sorted: Vec<f32> = truth.data().to_vec();
        sorted.sort_by(f32::total_cmp);
        let median = f64::from(sorted[sorted.len() / 2]);
        let t0 = 0.18 / median / 8.0;
        let scene = SyntheticScene::from_image(truth, 7, t0);
        let bracket = scene.bracket(Camera::Gamma22, 0.3, 2024);
        let response = calibrate(&bracket, &DebevecOptions::default()).unwrap();
        let (radiance, _) = merge(&bracket, &response, &MergeOptions::default()).unwrap();
        let stats = scene.compare(&radiance, &bracket);
        assert!(stats.count > 1000 && stats.log_rms < 0.02, "{stats:?}");
    }

    #[test]
    fn monotonic_option_gives_a_non_decreasing_curve() {
        // Noisy codes and weak smoothing; the projected curve must still increase.
        let scene = SyntheticScene::gradient(48, 32, 5);
        let bracket = scene.bracket(Camera::Gamma22, 1.0, 8);
        let options = DebevecOptions {
            lambda: 0.5,
            enforce_monotonic: true,
            ..DebevecOptions::default()
        };
        let response = calibrate(&bracket, &options).unwrap();
        for c in 0..3 {
            assert!(response.channel(c).windows(2).all(|w| w[0] <= w[1]));
            assert_eq!(response.g(c, 128), 0.0);
        }
        assert!(Camera::Gamma22.curve_error(&response, 32..=224) < 0.1);
    }

    #[test]
    fn needs_two_exposures_and_enough_pixels() {
        let scene = SyntheticScene::gradient(16, 8, 1);
        let bracket = scene.bracket(Camera::Gamma22, 0.5, 1);
        assert!(matches!(
            calibrate(&bracket, &DebevecOptions::default()),
            Err(HdrError::TooFewExposures { found: 1, .. })
        ));
        // 4 × 4 pixels cannot give ⌈512 / 6⌉ = 86 samples.
        let scene = SyntheticScene::gradient(4, 4, 7);
        let bracket = scene.bracket(Camera::Gamma22, 0.5, 1);
        assert!(matches!(
            calibrate(&bracket, &DebevecOptions::default()),
            Err(HdrError::TooFewSamples { needed: 86, .. })
        ));
        let bad = DebevecOptions {
            lambda: f64::NAN,
            ..DebevecOptions::default()
        };
        assert!(calibrate(&bracket, &bad).is_err());
    }

    #[test]
    fn samples_cover_the_radiance_range() {
        let scene = SyntheticScene::gradient(96, 64, 7);
        let bracket = scene.bracket(Camera::Gamma22, 0.5, 9);
        let pixels = sample_pixels(&bracket, 1, &DebevecOptions::default());
        assert!(pixels.len() >= min_samples(7));
        let mid = &bracket.images()[bracket.middle_index()];
        let mut seen = [false; 256];
        for &i in &pixels {
            seen[mid.data()[3 * i + 1] as usize] = true;
        }
        // The middle exposure's codes of the samples span most of 1..=254.
        let levels = seen[1..255].iter().filter(|&&s| s).count();
        assert!(levels > 150, "{levels} distinct levels");
    }

    #[test]
    fn solver_is_exact_on_noise_free_linear_data() {
        // Two exposures, Δt = 1 and 2, a linear camera Z = 128 E Δt on E = k/128:
        // with a tiny λ the least-squares g reproduces ln(Z/128) where observed.
        let ln_dt = [0.0, 2f64.ln()];
        let mut z = Vec::new();
        for k in 1..=127u8 {
            z.extend_from_slice(&[k, 2 * k]);
        }
        let weights = Weighting::Hat.table();
        let g = solve_channel(&z, &ln_dt, 1e-3, &weights).unwrap();
        for zz in [2usize, 10, 64, 128, 200, 250] {
            let truth = (zz as f64 / 128.0).ln();
            assert!(
                (g[zz] - truth).abs() < 1e-3,
                "g({zz}) = {} vs {truth}",
                g[zz]
            );
        }
    }

    #[test]
    fn isotonic_projection() {
        let mut g = [0.0; 256];
        for (z, v) in g.iter_mut().enumerate() {
            *v = z as f64;
        }
        g[10] = 30.0; // a violation: 9, 30, 11, …
        make_non_decreasing(&mut g);
        assert!(g.windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(g[128], 0.0);
        // PAV pools 30 with 11, 12, … while the pooled mean exceeds the next value:
        // (30 + 11 + 12 + 13 + 14)/5 = 16 > 15, (80 + 15)/6 = 15.83 < 16 → z = 10..=15
        // at 95/6, shifted by −128.
        assert!((g[10] - (95.0 / 6.0 - 128.0)).abs() < 1e-12 && (g[15] - g[10]).abs() < 1e-12);
        assert_eq!(g[16], 16.0 - 128.0);
        assert_eq!(g[9], 9.0 - 128.0);
    }
}
