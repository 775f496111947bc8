//! The CPU back end: renders a scene's pixels on all cores (rayon, a row per task) with the
//! per-ray core of [`crate::integrator`] and the [`crate::film`].

use rayon::prelude::*;

use crate::film::{assemble, PixelSums, RenderOutput};
use crate::geometry::Ray;
use crate::integrator::{RenderScene, RenderSettings};
use crate::rng::Rng;

/// Renders `scene`; `progress(rows_done)` is called as rows finish.
pub fn render(
    scene: &RenderScene,
    settings: &RenderSettings,
    progress: &(dyn Fn(u32) + Sync),
) -> RenderOutput {
    let (w, h) = (settings.width.max(1), settings.height.max(1));
    let spp = settings.spp.max(1);
    let done = std::sync::atomic::AtomicU32::new(0);
    let rows: Vec<_> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut row = Vec::with_capacity(w as usize);
            let mut discarded = 0u64;
            for x in 0..w {
                let pixel = u64::from(y) * u64::from(w) + u64::from(x);
                let mut sums = PixelSums::default();
                for sample in 0..spp {
                    let mut rng = Rng::for_pixel_sample(settings.seed, pixel, u64::from(sample));
                    let [jx, jy] = rng.next_2d();
                    let dir = scene
                        .camera
                        .direction((x as f32 + jx) / w as f32, (y as f32 + jy) / h as f32);
                    let ray = Ray::infinite(scene.camera.origin(), dir);
                    let (seen, first) = scene.camera_sample(ray, &mut rng, settings);
                    if !sums.add(seen, first) {
                        discarded += 1;
                    }
                }
                row.push(sums.resolve(spp));
            }
            progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
            (row, discarded)
        })
        .collect();
    assemble(w, h, rows)
}
