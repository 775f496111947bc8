//! The CPU back end: renders a scene's pixels on all cores (rayon, a row per task) with the
//! per-ray core of [`crate::integrator`] and the [`crate::film`], in one go or as
//! progressive passes ([`ProgressiveFilm`]) that add up to the same image.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::{Mutex, PoisonError};

use rayon::prelude::*;

use heliodon_image::RgbImage;

use crate::film::{assemble, PixelSums, RadianceSums, RenderOutput};
use crate::filter::FilterSampler;
use crate::geometry::{Hit, Ray};
use crate::integrator::{PathSampler, RenderScene, RenderSettings};
use crate::rng::{Dimension, Rng};
use crate::visibility_cache::VisibilityCache;
use crate::PACKET_SIZE;

/// Adaptive sampling: every pixel takes `batch` samples at a time, up to the settings'
/// `spp`, and stops once its mean is known well enough: the standard error of its mean
/// luminance (from the samples' variance) at most `relative_error` of the mean, or of
/// `floor` for pixels darker than it (Pharr, Jakob & Humphreys, *Physically Based
/// Rendering*, 4th ed., §2.1.5 on estimating the variance of a Monte Carlo estimate).
/// Stopping on the estimated error biases a pixel slightly towards the values that ended
/// it; a pixel never stops before two batches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveSampling {
    /// Samples per pixel between checks, ≥ 1.
    pub batch: u32,
    /// Target standard error of a pixel's mean luminance, relative to it.
    pub relative_error: f32,
    /// Luminance below which the target is `relative_error · floor`, W·m⁻²·sr⁻¹.
    pub floor: f32,
}

impl Default for AdaptiveSampling {
    fn default() -> Self {
        Self {
            batch: 8,
            relative_error: 0.01,
            floor: 1e-3,
        }
    }
}

/// Spread sampling: the settings' `spp` is the mean number of samples a pixel takes, spread
/// over the image by the pixels' noise, at least [`spread_minimum`] and at most
/// [`SPREAD_CAP`] times the mean. For a fixed number of samples, the error of the image
/// (its mean squared error, summed over the pixels) is least when pixel `i` takes `nᵢ ∝ σᵢ`
/// samples, `σᵢ` the standard deviation of its samples' luminance (minimise `Σ σᵢ² / nᵢ`
/// under `Σ nᵢ = N`, a Lagrange multiplier; Neyman allocation in stratified sampling,
/// Cochran 1977, *Sampling Techniques*, §5.5): a pixel twice as noisy takes twice the
/// samples, where stopping at a target error ([`AdaptiveSampling`]) gives it four times.
/// The factor `nᵢ = k σᵢ` comes from a pilot (`spread_factor`): the minimum number of
/// samples at every fourth pixel of every fourth row, from streams of their own (1/16 of
/// the image's pixels, a quarter of the mean spp each), with `k` such that the pilot pixels'
/// targets, clamped to the minimum and the cap, average to the mean. Each pixel then takes
/// its minimum and, from those samples' `σᵢ`, sets its target once (`spread_target`):
/// deciding again after every batch would stop a pixel at the first batch whose estimate
/// happened to come out low, and the image would take half its budget (measured). As with
/// adaptive sampling, a count chosen from a pixel's own samples biases it slightly towards
/// the values that chose it.
pub fn render_spread(
    scene: &RenderScene,
    settings: &RenderSettings,
    progress: &(dyn Fn(u32) + Sync),
) -> (RenderOutput, Vec<u32>) {
    let filter = FilterSampler::new(settings.filter);
    let mean = settings.spp.max(1);
    let minimum = spread_minimum(mean);
    let cap = mean.saturating_mul(SPREAD_CAP);
    let stop = Stop::Spread {
        factor: spread_factor(scene, settings, &filter, minimum, cap),
        minimum,
    };
    let settings = RenderSettings {
        spp: cap,
        ..*settings
    };
    render_pixels(scene, &settings, stop, progress)
}

/// The most samples a pixel takes under [`render_spread`], in multiples of the mean.
pub const SPREAD_CAP: u32 = 4;

/// The samples every pixel takes under [`render_spread`] with a mean of `mean` a pixel,
/// from which it estimates its noise: from a mean of 16 on a quarter of it in whole packets
/// of eight (at least eight, at most half the mean), below that half the mean, but two (the
/// fewest a spread is estimated from) where the mean allows.
pub fn spread_minimum(mean: u32) -> u32 {
    let packet = PACKET_SIZE as u32;
    if mean >= 2 * packet {
        ((mean / 4).div_ceil(packet) * packet).max(packet)
    } else {
        (mean / 2).max(2).min(mean)
    }
}

/// Pixels between two of the pilot's, each way ([`spread_factor`]).
const PILOT_STRIDE: u32 = 4;
/// Mixed into the seed for the pilot's streams, so that they are none of a pixel's own.
const PILOT_SEED: u64 = 0x7069_6c6f_7421_7370;

/// `k` of [`render_spread`]: the pilot pixels' standard deviations `σᵢ` (of their samples'
/// luminance, from `minimum` samples each) and the smallest `k` for which the mean of their
/// targets ([`spread_target`] of `k σᵢ`, between `minimum` and `cap`) reaches the settings'
/// spp, by bisection (the mean grows with `k`).
/// Infinite when even the cap for every noisy pixel stays under the mean; 0 when no pilot
/// pixel is noisy.
fn spread_factor(
    scene: &RenderScene,
    settings: &RenderSettings,
    filter: &FilterSampler,
    minimum: u32,
    cap: u32,
) -> f64 {
    let (w, h) = (settings.width.max(1), settings.height.max(1));
    let mean = settings.spp.max(1);
    let pilot = RenderSettings {
        seed: settings.seed ^ PILOT_SEED,
        ..*settings
    };
    let cache = scene.visibility_cache(&pilot);
    let rows: Vec<Vec<f64>> = (0..h.div_ceil(PILOT_STRIDE))
        .into_par_iter()
        .map(|row| {
            let y = row * PILOT_STRIDE;
            (0..w)
                .step_by(PILOT_STRIDE as usize)
                .map(|x| {
                    let pixel = pixel_index(settings, x, y);
                    // The pixel's own visibility probe: its control variate, as in the render.
                    let visibility = probe_pixel(scene, settings, [x, y], pixel);
                    let mut sums = PixelSums::default();
                    for k in 0..minimum {
                        let (ray, mut sampler, weight) = pixel_ray(
                            scene,
                            &pilot,
                            filter,
                            [x, y],
                            (pixel, visibility),
                            k,
                            cache.as_ref(),
                        );
                        let hit = scene.geometry.intersect(&ray);
                        let (seen, first) = scene.camera_sample(ray, hit, &mut sampler, &pilot);
                        sums.add(seen, first, weight);
                    }
                    sample_deviation(&sums)
                })
                .collect()
        })
        .collect();
    let sigma: Vec<f64> = rows.concat();
    let mean_spp = |k: f64| {
        sigma
            .iter()
            .map(|&s| f64::from(spread_target(k * s, minimum, cap)))
            .sum::<f64>()
            / sigma.len().max(1) as f64
    };
    let target = f64::from(mean);
    let largest = sigma.iter().copied().fold(0.0, f64::max);
    if largest <= 0.0 {
        return 0.0;
    }
    if mean_spp(f64::from(cap) / largest * 1e6) < target {
        return f64::INFINITY;
    }
    // mean_spp(lo) ≤ target ≤ mean_spp(hi).
    let (mut lo, mut hi) = (0.0, f64::from(cap) / largest * 1e6);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if mean_spp(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// The batch of samples a pixel takes at a time under [`render_spread`] with `minimum`: a
/// packet of [`PACKET_SIZE`] (the minimum is whole packets), or the minimum if smaller.
fn spread_step(minimum: u32) -> u32 {
    minimum.min(PACKET_SIZE as u32)
}

/// A pixel's samples under [`render_spread`]: `wanted` (`k σ`) rounded to whole batches
/// ([`spread_step`]), between `minimum` and `cap`.
fn spread_target(wanted: f64, minimum: u32, cap: u32) -> u32 {
    let step = f64::from(spread_step(minimum));
    let batches = (wanted / step).round().clamp(0.0, f64::from(cap) / step);
    ((batches * step) as u32).clamp(minimum, cap)
}

/// The standard deviation of a pixel's samples' luminance, W·m⁻²·sr⁻¹, from the standard
/// error of their mean (0 below two samples).
fn sample_deviation(sums: &PixelSums) -> f64 {
    sums.luminance_error().map_or(0.0, |(_, standard_error)| {
        standard_error * f64::from(sums.count()).sqrt()
    })
}

/// When a pixel stops taking samples.
#[derive(Clone, Copy)]
enum Stop<'a> {
    /// At the settings' spp.
    Fixed,
    /// At its target error ([`AdaptiveSampling`]).
    Error(&'a AdaptiveSampling),
    /// At `factor · σ` samples, `σ` from its first `minimum` ([`render_spread`]).
    Spread { factor: f64, minimum: u32 },
}

/// Renders `scene`; `progress(rows_done)` is called as rows finish.
///
/// A caller cancels a render by unwinding out of `progress` (e.g. `resume_unwind` with its
/// own payload): the rows not yet started are skipped, the rows in flight finish, and the
/// payload is resumed from this call. Without the skip, rayon would finish every remaining
/// row before propagating the unwind, so a cancelled render would run to its end.
pub fn render(
    scene: &RenderScene,
    settings: &RenderSettings,
    progress: &(dyn Fn(u32) + Sync),
) -> RenderOutput {
    render_pixels(scene, settings, Stop::Fixed, progress).0
}

/// Renders `scene` with adaptive sampling (`settings.spp` is the most a pixel takes); also
/// returns the samples each pixel took, row-major.
pub fn render_adaptive(
    scene: &RenderScene,
    settings: &RenderSettings,
    adaptive: &AdaptiveSampling,
    progress: &(dyn Fn(u32) + Sync),
) -> (RenderOutput, Vec<u32>) {
    render_pixels(scene, settings, Stop::Error(adaptive), progress)
}

fn render_pixels(
    scene: &RenderScene,
    settings: &RenderSettings,
    stop: Stop,
    progress: &(dyn Fn(u32) + Sync),
) -> (RenderOutput, Vec<u32>) {
    let (w, h) = (settings.width.max(1), settings.height.max(1));
    let spp = settings.spp.max(1);
    let batch = match stop {
        Stop::Fixed => spp,
        Stop::Error(a) => a.batch.max(1),
        Stop::Spread { minimum, .. } => spread_step(minimum),
    };
    let done = AtomicU32::new(0);
    let filter = FilterSampler::new(settings.filter);
    let cancelled = AtomicBool::new(false);
    let unwind_payload = Mutex::new(None);
    let cache = scene.visibility_cache(settings);
    let rows: Vec<_> = (0..h)
        .into_par_iter()
        .map(|y| {
            if cancelled.load(Ordering::Relaxed) {
                return ((Vec::new(), 0), Vec::new());
            }
            let mut row = Vec::with_capacity(w as usize);
            let mut counts = Vec::with_capacity(w as usize);
            let mut discarded = 0u64;
            for x in 0..w {
                let pixel = pixel_index(settings, x, y);
                let visibility = probe_pixel(scene, settings, [x, y], pixel);
                let mut sums = PixelSums::default();
                let mut n = 0u32;
                // Spread sampling's target for the pixel, set once it has its minimum.
                let mut target = spp;
                while n < target {
                    let end = (n + batch).min(target);
                    let mut add = |(ray, mut sampler, weight): (Ray, PathSampler, f32),
                                   hit: Option<Hit>| {
                        let (seen, first) = scene.camera_sample(ray, hit, &mut sampler, settings);
                        if !sums.add(seen, first, weight) {
                            discarded += 1;
                        }
                    };
                    let start = |k| {
                        pixel_ray(
                            scene,
                            settings,
                            &filter,
                            [x, y],
                            (pixel, visibility),
                            k,
                            cache.as_ref(),
                        )
                    };
                    let mut sample = n;
                    // A pixel's camera rays share their origin and nearly their direction:
                    // eight at a time, they trace as one packet (the same hits).
                    while sample + PACKET_SIZE as u32 <= end {
                        let starts: [_; PACKET_SIZE] =
                            std::array::from_fn(|i| start(sample + i as u32));
                        let rays = starts.each_ref().map(|s| s.0);
                        let hits = scene.geometry.intersect_packet(&rays);
                        for (s, hit) in starts.into_iter().zip(hits) {
                            add(s, hit);
                        }
                        sample += PACKET_SIZE as u32;
                    }
                    for k in sample..end {
                        let s = start(k);
                        let hit = scene.geometry.intersect(&s.0);
                        add(s, hit);
                    }
                    n = end;
                    let done = match stop {
                        Stop::Fixed => false,
                        Stop::Error(a) => n >= 2 * batch && converged(&sums, a),
                        Stop::Spread { factor, minimum } => {
                            if n == minimum {
                                target = spread_target(factor * sample_deviation(&sums), n, spp);
                            }
                            false
                        }
                    };
                    if done {
                        break;
                    }
                }
                row.push(sums.resolve());
                counts.push(n);
            }
            let rows_done = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Err(payload) = catch_unwind(AssertUnwindSafe(|| progress(rows_done))) {
                cancelled.store(true, Ordering::Relaxed);
                let mut slot = unwind_payload
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner);
                slot.get_or_insert(payload);
            }
            ((row, discarded), counts)
        })
        .collect();
    if let Some(payload) = unwind_payload
        .into_inner()
        .unwrap_or_else(PoisonError::into_inner)
    {
        resume_unwind(payload);
    }
    let (rows, counts): (Vec<_>, Vec<_>) = rows.into_iter().unzip();
    (assemble(w, h, rows), counts.concat())
}

/// Pixel `(x, y)`'s index, the key of its random streams (row-major).
fn pixel_index(settings: &RenderSettings, x: u32, y: u32) -> u64 {
    u64::from(y) * u64::from(settings.width.max(1)) + u64::from(x)
}

/// The visibility probe of pixel `[x, y]` (index `pixel`) through its centre
/// ([`RenderScene::probe_visibility`]), the same in a batch render and in every progressive
/// pass.
fn probe_pixel(
    scene: &RenderScene,
    settings: &RenderSettings,
    [x, y]: [u32; 2],
    pixel: u64,
) -> f32 {
    let (w, h) = (settings.width.max(1), settings.height.max(1));
    let dir = scene
        .camera
        .direction((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
    scene.probe_visibility(&Ray::infinite(scene.camera.origin(), dir), settings, pixel)
}

/// Sample `sample` of pixel `[x, y]` (index `pixel`, probed `visibility`): its camera ray,
/// its path sampler and its reconstruction filter's weight. Its random stream depends on the
/// seed, the pixel and the sample's index only, not on how many samples the pixel takes
/// ([`Rng::for_pixel_sample`]), so sample `k` is the same in a batch render and in the
/// `k`-th progressive pass.
#[inline]
fn pixel_ray<'a>(
    scene: &RenderScene,
    settings: &RenderSettings,
    filter: &FilterSampler,
    [x, y]: [u32; 2],
    (pixel, visibility): (u64, f32),
    sample: u32,
    cache: Option<&'a VisibilityCache>,
) -> (Ray, PathSampler<'a>, f32) {
    let (w, h) = (settings.width.max(1), settings.height.max(1));
    let mut rng = Rng::for_pixel_sample(settings.seed, pixel, u64::from(sample));
    let ([dx, dy], weight) = filter.sample(rng.get_2d(Dimension::FILTER));
    let dir = scene.camera.direction(
        (x as f32 + 0.5 + dx) / w as f32,
        (y as f32 + 0.5 + dy) / h as f32,
    );
    let mut sampler = PathSampler::new(rng, cache);
    sampler.visibility = visibility;
    (Ray::infinite(scene.camera.origin(), dir), sampler, weight)
}

/// A render taken one sample per pixel at a time (an interactive viewer's passes): pass
/// `k` adds sample index `k` of every pixel's stream to the same per-pixel sums, in the
/// same order, as [`render`] does for its samples `0..k + 1`. So after `n` passes
/// [`ProgressiveFilm::image`] equals [`render`]'s composite with `spp = n` and the same
/// settings bit for bit (same operations on the same `f32`s). Keeps only the radiance
/// sums and each pixel's visibility probe (100 bytes a pixel) and the visibility cache of
/// its passes (3 MiB): no guide layers, no adaptive sampling.
pub struct ProgressiveFilm {
    settings: RenderSettings,
    sums: Vec<RadianceSums>,
    /// Each pixel's visibility probe, taken in the first pass.
    visibility: Vec<f32>,
    /// The visibility cache of the passes since the first ([`RenderScene::visibility_cache`]).
    cache: Option<VisibilityCache>,
    samples: u32,
    discarded_samples: u64,
}

impl ProgressiveFilm {
    /// An empty film for `settings` (their `spp` is ignored: the caller takes as many
    /// passes as it likes).
    pub fn new(settings: &RenderSettings) -> Self {
        let mut settings = *settings;
        settings.width = settings.width.max(1);
        settings.height = settings.height.max(1);
        let pixels = settings.width as usize * settings.height as usize;
        Self {
            settings,
            sums: vec![RadianceSums::default(); pixels],
            visibility: vec![0.0; pixels],
            cache: None,
            samples: 0,
            discarded_samples: 0,
        }
    }

    /// The settings the passes render with.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Samples per pixel taken so far (passes completed).
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Samples discarded because they were not finite, over all passes.
    pub fn discarded_samples(&self) -> u64 {
        self.discarded_samples
    }

    /// Forgets every sample (the film of a new view, without reallocating).
    pub fn clear(&mut self) {
        self.sums.fill(RadianceSums::default());
        self.samples = 0;
        self.discarded_samples = 0;
    }

    /// Takes the next sample of every pixel of `scene` on all cores. `stop` is asked before
    /// each row (from worker threads); once it says true the rows not started are skipped,
    /// the film is cleared (its pixels would mix sample counts) and `false` returned, so a
    /// viewer abandons a pass as soon as its view changes.
    pub fn add_pass(&mut self, scene: &RenderScene, stop: &(dyn Fn() -> bool + Sync)) -> bool {
        let settings = self.settings;
        let width = settings.width as usize;
        let filter = FilterSampler::new(settings.filter);
        let sample = self.samples;
        if sample == 0 {
            self.cache = scene.visibility_cache(&settings);
        }
        let cache = self.cache.as_ref();
        let stopped = AtomicBool::new(false);
        let discarded = AtomicU64::new(0);
        self.sums
            .par_chunks_mut(width)
            .zip(self.visibility.par_chunks_mut(width))
            .enumerate()
            .for_each(|(y, (row, visibility))| {
                if stopped.load(Ordering::Relaxed) || stop() {
                    stopped.store(true, Ordering::Relaxed);
                    return;
                }
                let y = y as u32;
                let mut lost = 0;
                for ((x, sums), visibility) in (0..).zip(row.iter_mut()).zip(visibility) {
                    let pixel = pixel_index(&settings, x, y);
                    if sample == 0 {
                        *visibility = probe_pixel(scene, &settings, [x, y], pixel);
                    }
                    let (ray, mut sampler, weight) = pixel_ray(
                        scene,
                        &settings,
                        &filter,
                        [x, y],
                        (pixel, *visibility),
                        sample,
                        cache,
                    );
                    let hit = scene.geometry.intersect(&ray);
                    let (seen, _) = scene.camera_sample(ray, hit, &mut sampler, &settings);
                    if sums.add(seen, weight).is_none() {
                        lost += 1;
                    }
                }
                discarded.fetch_add(lost, Ordering::Relaxed);
            });
        if stopped.into_inner() {
            self.clear();
            return false;
        }
        self.samples += 1;
        self.discarded_samples += discarded.into_inner();
        true
    }

    /// The composite so far: RGB radiance, W·m⁻²·sr⁻¹ (black before the first pass).
    pub fn image(&self) -> RgbImage {
        let mut image = RgbImage::new(self.settings.width, self.settings.height);
        image
            .data_mut()
            .par_chunks_mut(3 * self.settings.width as usize)
            .zip(self.sums.par_chunks(self.settings.width as usize))
            .for_each(|(out, sums)| {
                for (px, s) in out.chunks_exact_mut(3).zip(sums) {
                    px.copy_from_slice(&s.resolve().0.to_array());
                }
            });
        image
    }
}

/// Whether a pixel's samples know its mean luminance to the target ([`AdaptiveSampling`];
/// the error of holdout pixels is that of their composite, [`PixelSums::luminance_error`]).
fn converged(sums: &PixelSums, a: &AdaptiveSampling) -> bool {
    sums.luminance_error()
        .is_some_and(|(mean, standard_error)| {
            standard_error <= f64::from(a.relative_error) * mean.abs().max(f64::from(a.floor))
        })
}
