//! The film: per-pixel accumulation of camera samples into the image's layers: the
//! composite and its holdout shadow matte, alpha, and the auxiliary layers a denoiser
//! reads (albedo, normal, depth of the first surface hit). Each sample counts for the
//! pixel it was taken in with the weight its reconstruction filter gave it
//! ([`crate::filter`], filter importance sampling): the radiance layers are weighted
//! means, `Σ wᵢ Lᵢ / Σ wᵢ` (pbrt-v4's `RGBFilm`); the guide layers plain means.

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
    /// Standard error of each pixel's mean luminance, W·m⁻²·sr⁻¹, from its samples'
    /// spread (`f32::NAN` below two samples): how far the pixel may be from its expected
    /// value, which tells a denoiser noise from detail.
    pub luminance_error: Vec<f32>,
    /// Samples discarded because they were not finite.
    pub discarded_samples: u64,
}

/// Per-pixel filter-weighted sums of the samples' radiance: all a pixel's composite, alpha
/// and shadow matte are resolved from, so that a progressive film
/// ([`crate::cpu::ProgressiveFilm`]) keeping only these gets the same pixels as a batch
/// render.
#[derive(Clone, Copy, Default)]
pub(crate) struct RadianceSums {
    direct: Vec3A,
    alpha: f32,
    holdout_background: Vec3A,
    delta: Vec3A,
    without: Vec3A,
    /// Light the scene's lamps add to holdouts, unscaled ([`CameraSample::Holdout`]).
    lamps: Vec3A,
    /// Sum of the filter weights of the samples added.
    weight: f32,
}

/// Per-pixel sums of the samples.
#[derive(Default)]
pub(crate) struct PixelSums {
    radiance: RadianceSums,
    /// Samples added.
    count: u32,
    moments: Moments,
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
    luminance_error: f32,
}

impl RadianceSums {
    /// Adds one camera sample of filter weight `weight`; its luminances `(y, b, d, w)` (as
    /// [`Moments`] takes them), or `None` (and nothing added) if it is not finite.
    pub(crate) fn add(&mut self, sample: CameraSample, weight: f32) -> Option<[f64; 4]> {
        if !weight.is_finite() {
            return None;
        }
        let (w, wd) = (weight, f64::from(weight));
        let luminances = match sample {
            CameraSample::Object(l) if l.is_finite() => {
                self.direct += w * l;
                self.alpha += w;
                [wd * luminance(l), 0.0, 0.0, 0.0]
            }
            CameraSample::Background(l) if l.is_finite() => {
                self.direct += w * l;
                [wd * luminance(l), 0.0, 0.0, 0.0]
            }
            CameraSample::Holdout {
                background,
                delta,
                without,
                lamps,
            } if background.is_finite()
                && delta.is_finite()
                && without.is_finite()
                && lamps.is_finite() =>
            {
                self.holdout_background += w * background;
                self.delta += w * delta;
                self.without += w * without;
                self.lamps += w * lamps;
                [
                    wd * luminance(lamps),
                    wd * luminance(background),
                    wd * luminance(delta),
                    wd * luminance(without),
                ]
            }
            _ => return None,
        };
        self.weight += weight;
        Some(luminances)
    }

    /// (composite, alpha, shadow matte): filter-weighted means (zero where no sample was
    /// added, or where the weights cancel).
    pub(crate) fn resolve(&self) -> (Vec3A, f32, Vec3A) {
        let k = if self.weight > 0.0 {
            1.0 / self.weight
        } else {
            0.0
        };
        let ratio = Vec3A::select(
            self.without.cmpgt(Vec3A::ZERO),
            (Vec3A::ONE + self.delta / self.without).max(Vec3A::ZERO),
            Vec3A::ONE,
        );
        let composite = (self.direct + self.holdout_background * ratio + self.lamps) * k;
        (
            (composite).max(Vec3A::ZERO),
            (self.alpha * k).clamp(0.0, 1.0),
            ratio,
        )
    }
}

impl PixelSums {
    /// Adds one camera sample of filter weight `weight`; false (and nothing added) if it
    /// is not finite.
    pub(crate) fn add(
        &mut self,
        sample: CameraSample,
        first: Option<FirstHit>,
        weight: f32,
    ) -> bool {
        let Some(luminances) = self.radiance.add(sample, weight) else {
            return false;
        };
        self.moments.add(luminances);
        self.count += 1;
        if let Some(f) = first {
            self.albedo += f.albedo;
            self.normal += f.normal;
            self.depth += f.depth;
            self.surface_samples += 1;
        }
        true
    }

    /// Samples added.
    pub(crate) fn count(&self) -> u32 {
        self.count
    }

    /// The pixel's mean luminance and the standard error of that mean, W·m⁻²·sr⁻¹, over
    /// the samples added (`None` below two samples), for adaptive sampling.
    pub(crate) fn luminance_error(&self) -> Option<(f64, f64)> {
        self.moments.ratio_error()
    }

    /// The layers: radiance, alpha and shadow matte as filter-weighted means, the guides
    /// as plain means over the samples added (zero where none was, or where the weights
    /// cancel).
    pub(crate) fn resolve(&self) -> Pixel {
        let (composite, alpha, shadow) = self.radiance.resolve();
        let k = if self.count > 0 {
            1.0 / self.count as f32
        } else {
            0.0
        };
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
            luminance_error: self
                .luminance_error()
                .map_or(f32::NAN, |(_, error)| error as f32),
        }
    }
}

/// Rec.709 luminance of linear RGB.
fn luminance(c: Vec3A) -> f64 {
    f64::from(0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z)
}

/// First and second moments of the luminances `x = (y, b, d, w)` of a pixel's samples:
/// `y` what adds to the composite directly (objects, background, lamps on holdouts), and
/// a holdout's background `b`, difference `d` and rendering without objects `w`; zeros
/// where a sample has no such part. The composite's luminance is the ratio estimate
/// `ȳ + b̄ (1 + d̄ / w̄)` ([`PixelSums::resolve`]), whose variance is found by the delta
/// method: linearised around the means, the estimate is the mean of `z = a · x` with
/// `a = (1, 1 + r, s, −s r)`, `r = d̄ / w̄`, `s = b̄ / w̄` (Cochran, *Sampling Techniques*,
/// 3rd ed. 1977, §6.3, the variance of a ratio estimate), and `Var z̄ = aᵀ C a / n` with
/// `C` the samples' covariance. So a holdout's error is measured in the composite's own
/// units whatever the scale of `d` and `w` (the holdout material's reflectance, or the
/// visibility fraction of the lecture's estimator).
#[derive(Default)]
struct Moments {
    n: u32,
    sum: [f64; 4],
    /// `Σ xᵢ xⱼ`, row-major.
    products: [[f64; 4]; 4],
}

impl Moments {
    fn add(&mut self, x: [f64; 4]) {
        self.n += 1;
        for i in 0..4 {
            self.sum[i] += x[i];
            for j in 0..4 {
                self.products[i][j] += x[i] * x[j];
            }
        }
    }

    /// (mean, standard error of the mean) of the composite's luminance.
    fn ratio_error(&self) -> Option<(f64, f64)> {
        if self.n < 2 {
            return None;
        }
        let n = f64::from(self.n);
        let mean = self.sum.map(|s| s / n);
        let [_, b, d, w] = mean;
        let (r, s) = if w > 0.0 { (d / w, b / w) } else { (0.0, 0.0) };
        let a = [1.0, 1.0 + r, s, -s * r];
        let mut variance = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                let c = (self.products[i][j] - n * mean[i] * mean[j]) / (n - 1.0);
                variance += a[i] * a[j] * c;
            }
        }
        Some((mean[0] + b * (1.0 + r), (variance.max(0.0) / n).sqrt()))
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
    let mut luminance_error = Vec::with_capacity(n);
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
            luminance_error.push(p.luminance_error);
        }
    }
    RenderOutput {
        image,
        alpha,
        shadow,
        albedo,
        normal,
        depth,
        luminance_error,
        discarded_samples,
    }
}
