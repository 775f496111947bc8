//! The CPU back end: renders a scene's pixels on all cores (rayon, a row per task) with the
//! per-ray core of [`crate::integrator`] and the [`crate::film`].

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Mutex, PoisonError};

use rayon::prelude::*;

use crate::film::{assemble, PixelSums, RenderOutput};
use crate::filter::FilterSampler;
use crate::geometry::Ray;
use crate::integrator::{PathSampler, RenderScene, RenderSettings};
use crate::rng::{Dimension, Rng};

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
    render_pixels(scene, settings, None, progress).0
}

/// Renders `scene` with adaptive sampling (`settings.spp` is the most a pixel takes); also
/// returns the samples each pixel took, row-major.
pub fn render_adaptive(
    scene: &RenderScene,
    settings: &RenderSettings,
    adaptive: &AdaptiveSampling,
    progress: &(dyn Fn(u32) + Sync),
) -> (RenderOutput, Vec<u32>) {
    render_pixels(scene, settings, Some(adaptive), progress)
}

fn render_pixels(
    scene: &RenderScene,
    settings: &RenderSettings,
    adaptive: Option<&AdaptiveSampling>,
    progress: &(dyn Fn(u32) + Sync),
) -> (RenderOutput, Vec<u32>) {
    let (w, h) = (settings.width.max(1), settings.height.max(1));
    let spp = settings.spp.max(1);
    let batch = adaptive.map_or(spp, |a| a.batch.max(1));
    let done = AtomicU32::new(0);
    let filter = FilterSampler::new(settings.filter);
    let cancelled = AtomicBool::new(false);
    let unwind_payload = Mutex::new(None);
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
                let pixel = u64::from(y) * u64::from(w) + u64::from(x);
                let mut sums = PixelSums::default();
                let mut n = 0u32;
                while n < spp {
                    let end = (n + batch).min(spp);
                    for sample in n..end {
                        let mut rng =
                            Rng::for_pixel_sample(settings.seed, pixel, u64::from(sample));
                        let ([dx, dy], weight) = filter.sample(rng.get_2d(Dimension::FILTER));
                        let dir = scene.camera.direction(
                            (x as f32 + 0.5 + dx) / w as f32,
                            (y as f32 + 0.5 + dy) / h as f32,
                        );
                        let ray = Ray::infinite(scene.camera.origin(), dir);
                        let mut sampler = PathSampler::new(rng);
                        let (seen, first) = scene.camera_sample(ray, &mut sampler, settings);
                        if !sums.add(seen, first, weight) {
                            discarded += 1;
                        }
                    }
                    n = end;
                    if let Some(a) = adaptive {
                        if n >= 2 * batch && converged(&sums, a) {
                            break;
                        }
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

/// Whether a pixel's samples know its mean luminance to the target ([`AdaptiveSampling`];
/// the error of holdout pixels is that of their composite, [`PixelSums::luminance_error`]).
fn converged(sums: &PixelSums, a: &AdaptiveSampling) -> bool {
    sums.luminance_error()
        .is_some_and(|(mean, standard_error)| {
            standard_error <= f64::from(a.relative_error) * mean.abs().max(f64::from(a.floor))
        })
}
