//! An environment map: an image, its projection, a rotation about +y and a scale, with
//! filtered radiance lookups by world direction.
//!
//! | field | unit | range | default |
//! | --- | --- | --- | --- |
//! | `image` | RGB radiance, W·m⁻²·sr⁻¹ | ≥ 0 (negative and non-finite samples are set to 0 on construction) | — |
//! | `kind` | [`ProjectionKind`] | image size must fit ([`ProjectionKind::accepts_size`]) | — |
//! | `rotation_rad` | rad | finite | 0 |
//! | `scale` | dimensionless | finite, ≥ 0 | 1 |
//!
//! **Rotation**: the map is turned about +y so that a direction with compass azimuth φ in
//! the map's own frame is seen at world azimuth `φ + rotation_rad` (azimuth clockwise
//! from North, docs/conventions.md "World frame"). A positive rotation therefore turns
//! the map's North towards East: with `rotation_rad = π/2` the centre column of a
//! latitude-longitude map is seen in the East. Turning a direction's azimuth by δ is
//! `(x cos δ − z sin δ, y, x sin δ + z cos δ)` (from `d = (sin θ sin φ, cos θ,
//! −sin θ cos φ)` and the angle-sum identities).
//!
//! **Filtering**: [`EnvironmentMap::radiance`] interpolates bilinearly between the four
//! pixel centres around the looked-up point (the `LINEAR` texture filter of the OpenGL
//! 4.6 core specification, §8.14.2, weights `(1 − α)(1 − β)` … `αβ`), wrapping
//! horizontally for the latitude-longitude map and the cube cross (whose middle row
//! wraps around the cube) and clamping at the other edges. Pixels whose centre is outside the projection's domain
//! (the corners of the disk projections, the unused cells of the cross) take no part:
//! their weights are dropped and the others renormalised, which clamps the filter to the
//! disk. [`EnvironmentMap::radiance_nearest`] returns the pixel the point falls in.

use crate::error::EnvmapError;
use crate::projection::{LatLong, Projection, ProjectionKind};
use glam::{DVec3, Vec3A};
use heliodon_image::buffer::RGB_CHANNELS;
use heliodon_image::{Limits, RgbImage};
use std::path::Path;

/// What was repaired when an image became an [`EnvironmentMap`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadReport {
    /// Samples (single channels) below 0, set to 0. Lossy EXR compression (DWAB) leaves
    /// some slightly negative samples (/work/shared/data/LICENSES.txt).
    pub negative_samples: usize,
    /// The most negative sample found (0 when none), W·m⁻²·sr⁻¹.
    pub most_negative: f32,
    /// NaN or infinite samples, set to 0.
    pub non_finite_samples: usize,
}

/// An image in a projection, turned about +y and scaled (module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentMap {
    image: RgbImage,
    kind: ProjectionKind,
    rotation_rad: f64,
    /// `(sin, cos)` of `rotation_rad`.
    rotation_sin_cos: (f64, f64),
    scale: f32,
    /// Whether each pixel's centre is inside the projection's domain, row-major.
    inside: Vec<bool>,
    /// Whether every pixel is inside (latlong): the filter then skips the mask.
    all_inside: bool,
    /// Whether the filter treats the horizon as an edge ([`EnvironmentMap::with_horizon_edge`]).
    horizon_edge: bool,
}

/// Rec.709 luminance weights of RGB radiance (docs/conventions.md "Colour":
/// `Y = 0.2126 R + 0.7152 G + 0.0722 B`, ITU-R BT.709-6 Table 3 item 3.3), W·m⁻²·sr⁻¹.
pub fn rgb_luminance(rgb: [f32; 3]) -> f64 {
    0.2126 * f64::from(rgb[0]) + 0.7152 * f64::from(rgb[1]) + 0.0722 * f64::from(rgb[2])
}

/// `⌊x⌋` by truncation towards zero and a step down for negative non-integers: the same
/// as `f32::floor` for every finite `x` (the round trip through `i64` is exact, `|x| <
/// 2⁶³`), but inline arithmetic where `floor` is a library call on the baseline x86-64
/// target (no SSE4.1 `roundss`); NaN gives 0.
#[inline]
fn floor_f32(x: f32) -> f32 {
    let t = x as i64 as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// Largest radiance a map may hold (after its scale), W·m⁻²·sr⁻¹: 10¹¹, about 10⁴ times the
/// radiance of the sun's disk (≈ 1.5·10⁷ per Rec.709 channel at noon). Sums of a map's
/// samples in f32 (the sampler's tables, a pixel's estimate) stay finite far beyond it; a
/// 3·10³⁸ PFM or an RGBE exponent of 255 does not.
pub const MAX_RADIANCE: f64 = 1e11;

/// The largest finite sample of `image` (0 for an empty or all-negative image), as f64.
fn peak_sample(image: &RgbImage) -> f64 {
    image
        .data()
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, &v| m.max(f64::from(v)))
}

impl EnvironmentMap {
    /// An environment map of `image` in projection `kind`, with rotation 0 and scale 1.
    /// Negative and non-finite samples are set to 0 and counted in the [`LoadReport`]; a
    /// sample above [`MAX_RADIANCE`] is an error.
    pub fn new(
        mut image: RgbImage,
        kind: ProjectionKind,
    ) -> Result<(Self, LoadReport), EnvmapError> {
        let (width, height) = (image.width(), image.height());
        if !kind.accepts_size(width, height) {
            return Err(EnvmapError::ImageSize {
                projection: kind,
                width,
                height,
            });
        }
        let mut report = LoadReport::default();
        for sample in image.data_mut() {
            if !sample.is_finite() {
                report.non_finite_samples += 1;
                *sample = 0.0;
            } else if *sample < 0.0 {
                report.negative_samples += 1;
                report.most_negative = report.most_negative.min(*sample);
                *sample = 0.0;
            }
        }
        let peak = peak_sample(&image);
        if peak > MAX_RADIANCE {
            return Err(EnvmapError::Radiance {
                value: peak,
                limit: MAX_RADIANCE,
                what: "a pixel of the map",
            });
        }
        let projection = kind.projection();
        let (w, h) = (f64::from(width), f64::from(height));
        let inside = (0..height)
            .flat_map(|y| {
                (0..width).map(move |x| {
                    let (u, v) = ((f64::from(x) + 0.5) / w, (f64::from(y) + 0.5) / h);
                    projection.uv_to_direction(u, v).is_some()
                })
            })
            .collect::<Vec<bool>>();
        let all_inside = inside.iter().all(|&i| i);
        let map = Self {
            image,
            kind,
            rotation_rad: 0.0,
            rotation_sin_cos: (0.0, 1.0),
            scale: 1.0,
            inside,
            all_inside,
            horizon_edge: false,
        };
        Ok((map, report))
    }

    /// Reads `path` (`.hdr`, `.exr` or `.png`, by [`heliodon_image::read`] with default
    /// [`Limits`]) as a map in projection `kind`; see [`EnvironmentMap::new`].
    pub fn open(
        path: impl AsRef<Path>,
        kind: ProjectionKind,
    ) -> Result<(Self, LoadReport), EnvmapError> {
        let image = heliodon_image::read(path, &Limits::default())?;
        Self::new(image, kind)
    }

    /// The same map turned by `rotation_rad` (rad, finite; module documentation).
    pub fn with_rotation(mut self, rotation_rad: f64) -> Result<Self, EnvmapError> {
        if !rotation_rad.is_finite() {
            return Err(EnvmapError::Parameter {
                name: "rotation_rad",
                value: rotation_rad,
                range: "finite",
            });
        }
        self.rotation_rad = rotation_rad;
        self.rotation_sin_cos = rotation_rad.sin_cos();
        Ok(self)
    }

    /// The same map with every radiance multiplied by `scale` (finite, ≥ 0).
    pub fn with_scale(mut self, scale: f32) -> Result<Self, EnvmapError> {
        if !(scale.is_finite() && scale >= 0.0) {
            return Err(EnvmapError::Parameter {
                name: "scale",
                value: f64::from(scale),
                range: "finite and >= 0",
            });
        }
        let scaled = f64::from(scale) * peak_sample(&self.image);
        if scaled > MAX_RADIANCE {
            return Err(EnvmapError::Radiance {
                value: scaled,
                limit: MAX_RADIANCE,
                what: "scale × the brightest pixel",
            });
        }
        self.scale = scale;
        Ok(self)
    }

    /// The same map with the horizon as an edge of the filter: a lookup above the horizon
    /// interpolates only between rows above it, one below only between rows below, each
    /// clamped to its half as at the poles. For a sky baked from a model that is black
    /// below the horizon (`heliodon_sky::SkyModel::spectral_radiance`), where the bilinear
    /// filter would otherwise blend the brightest row with the black one beneath and darken
    /// the last half pixel above the horizon to half its radiance (a dark band along every
    /// horizon). Needs a latlong map with an even number of rows, whose middle pixel
    /// border is the horizon; not for photographs, whose ground continues the sky.
    pub fn with_horizon_edge(mut self) -> Result<Self, EnvmapError> {
        let h = self.image.height();
        if self.kind != ProjectionKind::LatLong || !h.is_multiple_of(2) {
            return Err(EnvmapError::Parameter {
                name: "horizon_edge (rows of a latlong map)",
                value: f64::from(h),
                range: "an even number of rows of a latlong map",
            });
        }
        self.horizon_edge = true;
        Ok(self)
    }

    /// Whether the filter treats the horizon as an edge ([`Self::with_horizon_edge`]).
    pub fn has_horizon_edge(&self) -> bool {
        self.horizon_edge
    }

    /// The same rotation and scale with another image of the same size (used to keep a
    /// map's settings when its pixels are edited, e.g. by [`crate::sun_detect::split_sun`]).
    pub(crate) fn with_image(&self, image: RgbImage) -> Self {
        debug_assert_eq!(
            (image.width(), image.height()),
            (self.image.width(), self.image.height())
        );
        Self {
            image,
            ..self.clone()
        }
    }

    /// The image, unscaled, in the map's own frame.
    pub fn image(&self) -> &RgbImage {
        &self.image
    }

    /// The projection's name.
    pub fn kind(&self) -> ProjectionKind {
        self.kind
    }

    /// The projection.
    pub fn projection(&self) -> &'static dyn Projection {
        self.kind.projection()
    }

    /// Rotation about +y, rad (module documentation).
    pub fn rotation_rad(&self) -> f64 {
        self.rotation_rad
    }

    /// Radiance scale factor.
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// Whether the centre of pixel `(x, y)` lies in the projection's domain (false
    /// outside the image).
    pub fn pixel_inside(&self, x: u32, y: u32) -> bool {
        x < self.image.width()
            && y < self.image.height()
            && self.inside[y as usize * self.image.width() as usize + x as usize]
    }

    /// Whether pixel columns wrap around (latitude-longitude and cube cross).
    pub(crate) fn wraps_horizontally(&self) -> bool {
        matches!(
            self.kind,
            ProjectionKind::LatLong | ProjectionKind::CubeCross
        )
    }

    /// A world direction in the map's own frame: its azimuth turned by `−rotation_rad`.
    pub fn world_to_map(&self, d: DVec3) -> DVec3 {
        let (sin, cos) = self.rotation_sin_cos;
        DVec3::new(d.x * cos + d.z * sin, d.y, -d.x * sin + d.z * cos)
    }

    /// A direction of the map's own frame in the world: its azimuth turned by
    /// `+rotation_rad`.
    pub fn map_to_world(&self, d: DVec3) -> DVec3 {
        let (sin, cos) = self.rotation_sin_cos;
        DVec3::new(d.x * cos - d.z * sin, d.y, d.x * sin + d.z * cos)
    }

    /// [`Self::world_to_map`] in `f32`.
    pub fn world_to_map_f32(&self, d: Vec3A) -> Vec3A {
        let (sin, cos) = (
            self.rotation_sin_cos.0 as f32,
            self.rotation_sin_cos.1 as f32,
        );
        Vec3A::new(d.x * cos + d.z * sin, d.y, -d.x * sin + d.z * cos)
    }

    /// [`Self::map_to_world`] in `f32`.
    pub fn map_to_world_f32(&self, d: Vec3A) -> Vec3A {
        let (sin, cos) = (
            self.rotation_sin_cos.0 as f32,
            self.rotation_sin_cos.1 as f32,
        );
        Vec3A::new(d.x * cos - d.z * sin, d.y, d.x * sin + d.z * cos)
    }

    /// [`Self::radiance`] in `f32`: for a latlong map the texture point comes from
    /// [`LatLong::direction_to_uv_f32`] (polynomial `atan2`, errors below
    /// 10⁻⁶ rad), other projections take the `f64` path.
    pub fn radiance_f32(&self, d: Vec3A) -> [f32; 3] {
        if self.kind != ProjectionKind::LatLong {
            return self.radiance(d.as_dvec3());
        }
        match LatLong::direction_to_uv_f32(self.world_to_map_f32(d)) {
            Some((u, v, _)) => self.bilinear_uv_f32(u, v),
            None => [0.0; 3],
        }
    }

    /// Pixel `(x, y)` times the scale.
    fn scaled(&self, x: u32, y: u32) -> [f32; 3] {
        self.image.get(x, y).map(|c| c * self.scale)
    }

    /// The pixel that texture point `(u, v)` falls in, clamped to the image.
    pub(crate) fn pixel_at(&self, u: f64, v: f64) -> (u32, u32) {
        let (w, h) = (self.image.width(), self.image.height());
        let x = ((u * f64::from(w)).max(0.0) as u32).min(w - 1);
        let y = ((v * f64::from(h)).max(0.0) as u32).min(h - 1);
        (x, y)
    }

    /// RGB radiance (W·m⁻²·sr⁻¹, scaled) seen in world direction `d`, bilinear (module
    /// documentation); black outside the domain or for a zero or non-finite direction.
    pub fn radiance(&self, d: DVec3) -> [f32; 3] {
        match self.projection().direction_to_uv(self.world_to_map(d)) {
            Some((u, v)) => self.bilinear_uv(u, v),
            None => [0.0; 3],
        }
    }

    /// RGB radiance (W·m⁻²·sr⁻¹, scaled) of the pixel that world direction `d` falls in;
    /// black outside the domain or for a zero or non-finite direction.
    pub fn radiance_nearest(&self, d: DVec3) -> [f32; 3] {
        match self.projection().direction_to_uv(self.world_to_map(d)) {
            Some((u, v)) => {
                let (x, y) = self.pixel_at(u, v);
                self.scaled(x, y)
            }
            None => [0.0; 3],
        }
    }

    /// Columns `x0, x0 + 1` (wrapped or clamped) and the first texel index of rows
    /// `y0, y0 + 1` (clamped) of the lattice cell at `(x0f, y0f)`.
    #[inline]
    fn lattice(&self, x0f: f32, y0f: f32) -> (usize, usize, usize, usize) {
        let (w, h) = (self.image.width(), self.image.height());
        let wi = i64::from(w);
        let column = |x: i64| -> usize {
            if (0..wi).contains(&x) {
                x as usize
            } else if self.wraps_horizontally() {
                x.rem_euclid(wi) as usize
            } else {
                x.clamp(0, wi - 1) as usize
            }
        };
        let x0i = x0f as i64;
        let (x0, x1) = (column(x0i), column(x0i + 1));
        let y0 = y0f as usize;
        let y1 = (y0 + 1).min(h as usize - 1);
        (x0, x1, y0 * w as usize, y1 * w as usize)
    }

    /// The pixel indices (row-major) of the four taps `(x0, y0), (x1, y0), (x0, y1),
    /// (x1, y1)` of the bilinear filter at texture point `(u, v)` and the weights `tx`,
    /// `ty` of `x1` and `y1` (module documentation), in `f32`.
    #[inline]
    pub(crate) fn bilinear_taps(&self, u: f32, v: f32) -> ([usize; 4], f32, f32) {
        let (w, h) = (self.image.width(), self.image.height());
        let fx = u * w as f32 - 0.5;
        // The rows the filter may use: all, or the half of `v` with a horizon edge.
        let (first, last) = match (self.horizon_edge, v < 0.5) {
            (false, _) => (0, h - 1),
            (true, true) => (0, h / 2 - 1),
            (true, false) => (h / 2, h - 1),
        };
        let fy = (v * h as f32 - 0.5).clamp(first as f32, last as f32);
        let (x0f, y0f) = (floor_f32(fx), floor_f32(fy));
        let (x0, x1, row0, row1) = self.lattice(x0f, y0f);
        (
            [row0 + x0, row0 + x1, row1 + x0, row1 + x1],
            fx - x0f,
            fy - y0f,
        )
    }

    /// [`Self::bilinear_uv`] with an `f32` texture point; for a map whose pixels are all
    /// inside the domain (latlong) all in `f32`, otherwise the `f64` path.
    pub(crate) fn bilinear_uv_f32(&self, u: f32, v: f32) -> [f32; 3] {
        if !self.all_inside {
            return self.bilinear_uv(f64::from(u), f64::from(v));
        }
        let (taps, tx, ty) = self.bilinear_taps(u, v);
        let data = self.image.data();
        let [p00, p10, p01, p11] = taps.map(|i| {
            let t = &data[i * RGB_CHANNELS..(i + 1) * RGB_CHANNELS];
            [t[0], t[1], t[2]]
        });
        let lerp = |c: usize| {
            let top = p00[c] + tx * (p10[c] - p00[c]);
            let bottom = p01[c] + tx * (p11[c] - p01[c]);
            (top + ty * (bottom - top)) * self.scale
        };
        [lerp(0), lerp(1), lerp(2)]
    }

    /// Bilinear lookup at texture point `(u, v)` of the map's own frame, scaled. When every
    /// pixel is inside the domain (latlong) the lattice arithmetic is `f32` (a position
    /// error below 10⁻⁴ pixel for maps up to 2¹⁰ pixels wide) with no mask, as two
    /// nested linear interpolations `a + t (b − a)` (exact on a constant map); otherwise
    /// the taps outside the domain are dropped and the rest renormalised, in `f64`.
    pub(crate) fn bilinear_uv(&self, u: f64, v: f64) -> [f32; 3] {
        if self.all_inside {
            return self.bilinear_uv_f32(u as f32, v as f32);
        }
        let (w, h) = (self.image.width(), self.image.height());
        let fx = u as f32 * w as f32 - 0.5;
        let fy = (v as f32 * h as f32 - 0.5).clamp(0.0, (h - 1) as f32);
        let (x0f, y0f) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0f, fy - y0f);
        let (x0, x1, row0, row1) = self.lattice(x0f, y0f);
        let data = self.image.data();
        let texel = |i: usize| -> &[f32] { &data[i * RGB_CHANNELS..(i + 1) * RGB_CHANNELS] };
        let (tx, ty) = (f64::from(tx), f64::from(ty));
        let mut sum = [0.0f64; 3];
        let mut weight = 0.0;
        for (i, k) in [
            (row0 + x0, (1.0 - tx) * (1.0 - ty)),
            (row0 + x1, tx * (1.0 - ty)),
            (row1 + x0, (1.0 - tx) * ty),
            (row1 + x1, tx * ty),
        ] {
            if k > 0.0 && self.inside[i] {
                for (s, &p) in sum.iter_mut().zip(texel(i)) {
                    *s += k * f64::from(p);
                }
                weight += k;
            }
        }
        if weight > 0.0 {
            sum.map(|s| (s / weight) as f32 * self.scale)
        } else {
            let (x, y) = self.pixel_at(u, v);
            self.scaled(x, y)
        }
    }
}

/// Gauss–Legendre nodes on `[-1, 1]` and weights, 4 points (exact for polynomials up to
/// degree 7; Abramowitz & Stegun 1964, Table 25.4).
const GAUSS_LEGENDRE_4: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
    (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
];

/// `∫ₐᵇ f(x) dx` by 4-point Gauss–Legendre quadrature.
pub fn gauss_legendre_4(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    GAUSS_LEGENDRE_4
        .iter()
        .map(|&(x, w)| w * f(mid + half * x))
        .sum::<f64>()
        * half
}

impl EnvironmentMap {
    /// The irradiance that the map's radiance ([`Self::radiance_f32`], the bilinear filter)
    /// from polar angles `theta0 ≤ θ < theta1` (rad, from the zenith) puts on an upward
    /// plane, `∫ L(ω) max(cos θ, 0) dω`, RGB, W·m⁻²; `None` for projections other than
    /// latlong. It is exact up to rounding: over a latlong row the filter's periodic
    /// piecewise-linear interpolant integrates to the mean of the row's pixels, so the
    /// integral is `2π² ∫ M(v) cos θ sin θ dv` with `M` the filter's blend of row means in
    /// `v = θ / π`, linear between node rows (clamped at the poles and at a horizon edge),
    /// taken per lattice segment by Gauss–Legendre quadrature (smooth there: error below
    /// 10⁻¹² relative). Used as a control variate's known integral: the light a surface
    /// facing up would receive unoccluded.
    pub fn upward_irradiance(&self, theta0: f64, theta1: f64) -> Option<[f64; 3]> {
        if self.kind != ProjectionKind::LatLong || !self.all_inside {
            return None;
        }
        let (w, h) = (self.image.width() as usize, self.image.height() as usize);
        let data = self.image.data();
        let row_means: Vec<[f64; 3]> = (0..h)
            .map(|y| {
                let row = &data[y * w * RGB_CHANNELS..(y + 1) * w * RGB_CHANNELS];
                let mut m = [0.0f64; 3];
                for px in row.chunks_exact(RGB_CHANNELS) {
                    for (m, &c) in m.iter_mut().zip(px) {
                        *m += f64::from(c);
                    }
                }
                m.map(|m| m / w as f64 * f64::from(self.scale))
            })
            .collect();
        let hf = h as f64;
        let (v0, v1) = (
            (theta0 / std::f64::consts::PI).clamp(0.0, 0.5),
            (theta1 / std::f64::consts::PI).clamp(0.0, 0.5),
        );
        // The filter's row coordinate at `v` (bilinear_taps): clamped to the rows of `v`'s
        // side of a horizon edge, or to all rows.
        let last = if self.horizon_edge { h / 2 - 1 } else { h - 1 };
        let blend = |v: f64, c: usize| -> f64 {
            let fy = (v * hf - 0.5).clamp(0.0, last as f64);
            let y0 = (fy as usize).min(last);
            let y1 = (y0 + 1).min(h - 1);
            let t = fy - y0 as f64;
            (1.0 - t) * row_means[y0][c] + t * row_means[y1][c]
        };
        // Cut [v0, v1] at the node rows, where the blend has kinks.
        let mut cuts = vec![v0];
        for k in 0..h {
            let node = (k as f64 + 0.5) / hf;
            if node > v0 && node < v1 {
                cuts.push(node);
            }
        }
        cuts.push(v1);
        let two_pi_sq = 2.0 * std::f64::consts::PI * std::f64::consts::PI;
        let mut e = [0.0f64; 3];
        for pair in cuts.windows(2) {
            for (c, e) in e.iter_mut().enumerate() {
                *e += gauss_legendre_4(pair[0], pair[1], |v| {
                    let theta = std::f64::consts::PI * v;
                    blend(v, c) * theta.cos() * theta.sin()
                });
            }
        }
        Some(e.map(|e| e * two_pi_sq))
    }
}

#[cfg(test)]
mod tests {
    /// `floor_f32` is `f32::floor` on integers, halves, both signs, tiny and large values
    /// (the library floor is the reference).
    #[test]
    fn floor_f32_matches_floor() {
        for x in [
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.5,
            -1.5,
            1023.49,
            -0.25,
            1e-30,
            -1e-30,
            16_777_216.0,
            -16_777_217.0,
            3e9,
            -3e9,
        ] {
            assert_eq!(floor_f32(x), x.floor(), "{x}");
        }
    }

    use super::*;
    use crate::bake::bake;
    use crate::projection::tests::assert_dir_eq;

    /// A sky of radiance 1 above the horizon and 0 below (a model baked to 32 × 16): with
    /// the horizon edge, directions just above the horizon see 1 and just below 0, in the
    /// `f32` and `f64` lookups and the sampler's binary16 texels alike; without it the
    /// filter halves the radiance at the horizon (the dark band).
    #[test]
    fn horizon_edge_keeps_the_sky_bright_down_to_the_horizon() {
        let image = bake(&LatLong, 32, 16, |d| {
            if d.y > 0.0 {
                [1.0; 3]
            } else {
                [0.0; 3]
            }
        });
        let (plain, _) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
        let edged = plain.clone().with_horizon_edge().unwrap();
        for elevation_deg in [0.01f64, 0.3, 2.0, 5.0] {
            for azimuth in [0.1f64, 2.0, 4.0] {
                let e = elevation_deg.to_radians();
                let up = DVec3::new(e.cos() * azimuth.sin(), e.sin(), -e.cos() * azimuth.cos());
                let down = DVec3::new(up.x, -up.y, up.z);
                assert_eq!(edged.radiance(up), [1.0; 3]);
                assert_eq!(edged.radiance_f32(up.as_vec3a()), [1.0; 3]);
                assert_eq!(edged.radiance(down), [0.0; 3]);
                let sampler = crate::sampling::EnvironmentSampler::new(edged.clone());
                let (rgb, _) = sampler.radiance_mis_pdf_f32(up.as_vec3a(), false);
                assert!((rgb[1] - 1.0).abs() < 1e-3, "{rgb:?}");
            }
        }
        // Without the edge, 0.01° above the horizon is the mean of the rows either side.
        let e = 0.01f64.to_radians();
        let l = plain.radiance(DVec3::new(0.0, e.sin(), -e.cos()))[1];
        assert!((l - 0.5).abs() < 0.01, "{l}");
        // Only latlong maps with an even number of rows have the horizon on a pixel border.
        let odd = EnvironmentMap::new(RgbImage::new(30, 15), ProjectionKind::LatLong).unwrap();
        assert!(odd.0.with_horizon_edge().is_err());
    }
    /// The upward irradiance of a map is its radiance integrated against `max(cos θ, 0)`:
    /// `π L` for a constant map (Lambert), and for an uneven map with and without a horizon
    /// edge, scaled and rotated, the same as a brute-force midpoint sum of
    /// `radiance_f32 · cos θ` over a grid 64 times finer than the map (which converges as
    /// the square of the cell size, to about 3 × 10⁻⁶ here); a band of polar angles is the
    /// difference of two upper caps.
    #[test]
    fn upward_irradiance_integrates_the_filtered_radiance() {
        let mut flat = RgbImage::new(32, 16);
        for y in 0..16 {
            for x in 0..32 {
                flat.set(x, y, [2.0, 1.0, 0.5]);
            }
        }
        let (map, _) = EnvironmentMap::new(flat, ProjectionKind::LatLong).unwrap();
        let e = map.upward_irradiance(0.0, FRAC_PI_2).unwrap();
        for (e, l) in e.iter().zip([2.0, 1.0, 0.5]) {
            assert!((e / (std::f64::consts::PI * l) - 1.0).abs() < 1e-12, "{e}");
        }
        let uneven = bake(&LatLong, 24, 12, |d| {
            let sun = (d.dot(DVec3::new(0.3, 0.5, -0.8).normalize()) * 20.0 - 19.0).exp();
            [
                (1.0 + d.x) as f32 + sun as f32,
                (1.5 + d.y * d.z) as f32,
                (0.2 + d.z * d.z) as f32,
            ]
        });
        let (plain, _) = EnvironmentMap::new(uneven, ProjectionKind::LatLong).unwrap();
        let plain = plain.with_scale(1.7).unwrap().with_rotation(0.4).unwrap();
        for map in [plain.clone(), plain.with_horizon_edge().unwrap()] {
            let (n_theta, n_phi) = (64 * 6, 64 * 24);
            let mut brute = [0.0f64; 3];
            for i in 0..n_theta {
                let theta = FRAC_PI_2 * (i as f64 + 0.5) / n_theta as f64;
                for j in 0..n_phi {
                    let phi = std::f64::consts::TAU * (j as f64 + 0.5) / n_phi as f64;
                    let d = DVec3::new(
                        theta.sin() * phi.cos(),
                        theta.cos(),
                        theta.sin() * phi.sin(),
                    );
                    let l = map.radiance_f32(d.as_vec3a());
                    let d_omega = theta.sin()
                        * (FRAC_PI_2 / n_theta as f64)
                        * (std::f64::consts::TAU / n_phi as f64);
                    for (b, l) in brute.iter_mut().zip(l) {
                        *b += f64::from(l) * theta.cos() * d_omega;
                    }
                }
            }
            let exact = map.upward_irradiance(0.0, FRAC_PI_2).unwrap();
            for (e, b) in exact.iter().zip(brute) {
                assert!((e / b - 1.0).abs() < 2e-5, "{exact:?} vs {brute:?}");
            }
            let cap = map.upward_irradiance(0.0, 1.2).unwrap();
            let band = map.upward_irradiance(1.2, FRAC_PI_2).unwrap();
            for c in 0..3 {
                assert!((cap[c] + band[c] - exact[c]).abs() < 1e-9 * exact[c], "{c}");
            }
        }
        let (probe, _) = EnvironmentMap::new(RgbImage::new(8, 8), ProjectionKind::Angular).unwrap();
        assert!(probe.upward_irradiance(0.0, FRAC_PI_2).is_none());
    }

    use std::f64::consts::FRAC_PI_2;

    /// Negative and non-finite samples are zeroed and counted; bad sizes are refused.
    #[test]
    fn construction_repairs_and_checks() {
        let mut image = RgbImage::new(8, 4);
        image.set(0, 0, [-0.25, 1.0, f32::NAN]);
        image.set(1, 0, [-0.5, f32::INFINITY, 2.0]);
        let (map, report) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
        assert_eq!(report.negative_samples, 2);
        assert_eq!(report.most_negative, -0.5);
        assert_eq!(report.non_finite_samples, 2);
        assert_eq!(map.image().get(0, 0), [0.0, 1.0, 0.0]);
        assert_eq!(map.image().get(1, 0), [0.0, 0.0, 2.0]);
        let err = EnvironmentMap::new(RgbImage::new(8, 8), ProjectionKind::LatLong).unwrap_err();
        assert!(err.to_string().contains("8×8"), "{err}");
        assert!(EnvironmentMap::new(RgbImage::new(8, 4), ProjectionKind::Angular).is_err());
        assert!(map.clone().with_scale(-1.0).is_err());
        assert!(map.clone().with_rotation(f64::NAN).is_err());
    }

    /// A positive rotation turns the map's North to the East (module documentation).
    #[test]
    fn rotation_turns_north_towards_east() {
        // A map whose pixels store their own map-frame direction's x.
        let image = bake(&crate::LatLong, 64, 32, |d| [(d.x + 2.0) as f32, 0.0, 0.0]);
        let (map, _) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
        let map = map.with_rotation(FRAC_PI_2).unwrap();
        assert_dir_eq(map.map_to_world(DVec3::NEG_Z), DVec3::X, 1e-12);
        assert_dir_eq(map.world_to_map(DVec3::X), DVec3::NEG_Z, 1e-12);
        let d = DVec3::new(0.3, 0.5, -0.8).normalize();
        assert_dir_eq(map.world_to_map(map.map_to_world(d)), d, 1e-12);
        // Looking East we see the map's North, whose x is 0 (stored value 2).
        assert!((map.radiance(DVec3::X)[0] - 2.0).abs() < 0.02);
        // Looking South we see the map's East (x = 1, stored 3) after a quarter turn.
        assert!((map.radiance(DVec3::Z)[0] - 3.0).abs() < 0.02);
    }

    /// Bilinear lookups reproduce a linear function between pixel centres, wrap at the
    /// latlong seam, and on a disk never blend in the black corners.
    #[test]
    fn bilinear_filtering() {
        let mut image = RgbImage::new(8, 4);
        for y in 0..4 {
            for x in 0..8 {
                image.set(x, y, [x as f32, y as f32, 1.0]);
            }
        }
        let (map, _) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
        let map = map.with_scale(2.0).unwrap();
        // Halfway between the centres of columns 2 and 3, rows 1 and 2: (2.5, 1.5) × 2.
        let p = map.bilinear_uv(3.0 / 8.0, 0.5);
        assert!(
            (p[0] - 5.0).abs() < 1e-5 && (p[1] - 3.0).abs() < 1e-5,
            "{p:?}"
        );
        // At u = 0 the seam: halfway between column 7 and column 0 → (7 + 0)/2 × 2.
        let p = map.bilinear_uv(0.0, 0.5);
        assert!((p[0] - 7.0).abs() < 1e-5, "{p:?}");
        // Vertical clamp at the top row.
        assert!((map.bilinear_uv(3.0 / 8.0, 0.0)[1]).abs() < 1e-6);
        assert_eq!(map.radiance_nearest(DVec3::NEG_Z), [8.0, 4.0, 2.0]);
        assert_eq!(map.radiance(DVec3::ZERO), [0.0; 3]);
        // A constant disk: lookups near the rim stay at the constant.
        let disk = bake(&crate::AngularMap, 16, 16, |_| [1.0; 3]);
        let (map, _) = EnvironmentMap::new(disk, ProjectionKind::Angular).unwrap();
        for d in [DVec3::new(0.01, 0.0, 1.0), DVec3::new(0.7, 0.7, 0.1)] {
            let p = map.radiance(d);
            assert!((p[0] - 1.0).abs() < 1e-6, "{d}: {p:?}");
        }
    }

    /// The CC0 EXR panoramas have slightly negative DWAB samples; they are counted.
    #[test]
    fn open_counts_negative_exr_samples() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/data/hdri/blender_city_1024x512.exr"
        );
        if !Path::new(path).exists() {
            return;
        }
        let (map, report) = EnvironmentMap::open(path, ProjectionKind::LatLong).unwrap();
        assert_eq!((map.image().width(), map.image().height()), (1024, 512));
        // The data notes (LICENSES.txt) say these files have negative samples.
        assert!(report.negative_samples > 0, "{report:?}");
        assert!(report.most_negative < 0.0);
        assert!(map.image().data().iter().all(|&s| s >= 0.0));
        assert!(matches!(
            EnvironmentMap::open("/nonexistent/x.exr", ProjectionKind::LatLong),
            Err(EnvmapError::Image(_))
        ));
    }
}
