//! The film: per-pixel accumulation of camera samples into the image's layers, with a box
//! reconstruction filter (each sample counts for the pixel it was taken in, equally):
//! the composite and its holdout shadow matte, alpha, and the auxiliary layers a denoiser
//! reads (albedo, normal, depth of the first surface hit).

use glam::Vec3A;
use heliodon_image::RgbImage;

use crate::integrator::{CameraSample, FirstHit};

/// The rendered layers.
pub struct RenderOutput {
    /// Composite: RGB radiance, W·m⁻²·sr⁻¹.
    pub image: RgbImage,
    /// Coverage of synthetic (non-holdout) objects, per pixel in [0, 1].
    pub alpha: Vec<f32>,
    /// Shadow matte: the factor `L_with / L_without` by which the synthetic objects change
    /// the holdout surfaces (below 1 in shadows, 1 elsewhere), for compositing over the
    /// original photograph by multiplication.
    pub shadow: RgbImage,
    /// Mean albedo of the first surface each pixel's camera rays hit (0 where they see the
    /// background), for denoisers.
    pub albedo: RgbImage,
    /// Mean unit shading normal of the first surface hit, world frame, facing the camera
    /// (0 where the camera sees the background).
    pub normal: RgbImage,
    /// Mean distance to the first surface hit, m, over the samples that hit one
    /// (`f32::INFINITY` where none did).
    pub depth: Vec<f32>,
    /// Samples discarded because they were not finite.
    pub discarded_samples: u64,
}

/// Per-pixel sums of the samples.
#[derive(Default)]
pub(crate) struct PixelSums {
    direct: Vec3A,
    alpha: f32,
    holdout_background: Vec3A,
    delta: Vec3A,
    without: Vec3A,
    albedo: Vec3A,
    normal: Vec3A,
    depth: f32,
    surface_samples: u32,
}

/// One pixel's resolved layers.
pub(crate) struct Pixel {
    composite: Vec3A,
    alpha: f32,
    shadow: Vec3A,
    albedo: Vec3A,
    normal: Vec3A,
    depth: f32,
}

impl PixelSums {
    /// Adds one camera sample; false (and nothing added) if it is not finite.
    pub(crate) fn add(&mut self, sample: CameraSample, first: Option<FirstHit>) -> bool {
        if !self.add_radiance(sample) {
            return false;
        }
        if let Some(f) = first {
            self.albedo += f.albedo;
            self.normal += f.normal;
            self.depth += f.depth;
            self.surface_samples += 1;
        }
        true
    }

    fn add_radiance(&mut self, sample: CameraSample) -> bool {
        match sample {
            CameraSample::Object(l) if l.is_finite() => {
                self.direct += l;
                self.alpha += 1.0;
            }
            CameraSample::Background(l) if l.is_finite() => self.direct += l,
            CameraSample::Holdout {
                background,
                delta,
                without,
            } if background.is_finite() && delta.is_finite() && without.is_finite() => {
                self.holdout_background += background;
                self.delta += delta;
                self.without += without;
            }
            _ => return false,
        }
        true
    }

    /// The layers averaged over `spp` samples.
    pub(crate) fn resolve(&self, spp: u32) -> Pixel {
        let (composite, alpha, shadow) = self.resolve_radiance(spp);
        let k = 1.0 / spp as f32;
        let depth = if self.surface_samples > 0 {
            self.depth / self.surface_samples as f32
        } else {
            f32::INFINITY
        };
        Pixel {
            composite,
            alpha,
            shadow,
            albedo: self.albedo * k,
            normal: self.normal.normalize_or_zero(),
            depth,
        }
    }

    /// (composite, alpha, shadow matte) averaged over `spp` samples.
    fn resolve_radiance(&self, spp: u32) -> (Vec3A, f32, Vec3A) {
        let k = 1.0 / spp as f32;
        let ratio = Vec3A::select(
            self.without.cmpgt(Vec3A::ZERO),
            (Vec3A::ONE + self.delta / self.without).max(Vec3A::ZERO),
            Vec3A::ONE,
        );
        let composite = (self.direct + self.holdout_background * ratio) * k;
        (composite, self.alpha * k, ratio)
    }
}

/// Assembles the layers from rows of resolved pixels.
pub(crate) fn assemble(width: u32, height: u32, rows: Vec<(Vec<Pixel>, u64)>) -> RenderOutput {
    let mut image = RgbImage::new(width, height);
    let mut shadow = RgbImage::new(width, height);
    let mut albedo = RgbImage::new(width, height);
    let mut normal = RgbImage::new(width, height);
    let n = (width * height) as usize;
    let mut alpha = Vec::with_capacity(n);
    let mut depth = Vec::with_capacity(n);
    let mut discarded_samples = 0;
    for (y, (row, discarded)) in rows.into_iter().enumerate() {
        discarded_samples += discarded;
        for (x, p) in row.into_iter().enumerate() {
            let (x, y) = (x as u32, y as u32);
            image.set(x, y, p.composite.to_array());
            shadow.set(x, y, p.shadow.to_array());
            albedo.set(x, y, p.albedo.to_array());
            normal.set(x, y, p.normal.to_array());
            alpha.push(p.alpha);
            depth.push(p.depth);
        }
    }
    RenderOutput {
        image,
        alpha,
        shadow,
        albedo,
        normal,
        depth,
        discarded_samples,
    }
}
