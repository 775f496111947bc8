//! Photographic tone reproduction: Reinhard, E., Stark, M., Shirley, P., and Ferwerda, J.
//! "Photographic tone reproduction for digital images", ACM Transactions on Graphics
//! 21(3) (Proc. SIGGRAPH 2002), pp. 267–276, doi:10.1145/566654.566575.
//!
//! **Global operator** ([`Reinhard2002`], the paper's "initial luminance mapping"), on the
//! luminance `L_w` of each pixel:
//!
//! ```text
//! L̄_w = exp( (1/N) Σ ln(δ + L_w(x, y)) )                 (eq. 1, log-average "key")
//! L(x, y) = (a / L̄_w) · L_w(x, y)                         (eq. 2)
//! L_d(x, y) = L (1 + L / L_white²) / (1 + L)               (eq. 4; eq. 3 is L / (1 + L))
//! ```
//!
//! The sum of eq. 1 runs over the N pixels with `L_w > 0`: black pixels (a sky dome's empty
//! ground) would each add `ln δ` and darken the key by orders of magnitude.
//!
//! `L_white` is the smallest scaled luminance that maps to white; by default the largest
//! `L` of the image, so the brightest pixel is exactly 1.
//!
//! **Local operator** ([`Reinhard2002Local`], the paper's "automatic dodging-and-burning"),
//! on the scaled luminance `L` of eq. 2:
//!
//! ```text
//! R_i(x, y, s) = exp(−(x² + y²) / (α_i s)²) / (π (α_i s)²)   (eq. 5), α₁ = 1/(2√2), α₂ = 1.6 α₁
//! V_i(x, y, s) = L ⊗ R_i                                   (eq. 6)
//! V(x, y, s) = (V₁ − V₂) / (2^φ a / s² + V₁)                (eq. 7)
//! s_m: the largest s with |V(x, y, s_m)| < ε               (eq. 8)
//! L_d(x, y) = L(x, y) / (1 + V₁(x, y, s_m(x, y)))          (eq. 9)
//! ```
//!
//! with scales `s = 1.6^i` pixels, `i = 0 … n − 1` (n = 8: centres from 1 to 1.6⁷ ≈ 27
//! pixels, the largest surround 1.6⁸ ≈ 43 pixels). `R_i`
//! is a Gaussian of standard deviation `σ = α_i s / √2`, i.e. `σ₁ = s / 4`, and the
//! surround `V₂` at scale `s` is the centre `V₁` at scale `1.6 s`: `n + 1` blurs are
//! enough. Scales are tried from the smallest up; the first that fails eq. 8 stops the
//! search and the previous one is kept (the smallest if it fails already). The blurs
//! are separable sampled Gaussians for σ < 2 px and cascades of three box filters for
//! σ ≥ 2 px (module `gaussian`, after Wells 1986 and Kovesi 2010), parallel over rows
//! (rayon): O(1) work per pixel and scale for the large scales, which an FFT would give
//! only with much more memory.
//!
//! Both keep chromaticity (module [`super`]) and sRGB-encode the result.
//!
//! | parameter | unit | range | default | operator |
//! | --- | --- | --- | --- | --- |
//! | `key` a | – | > 0 | 0.18 (the paper's "normal key") | both |
//! | `white` L_white | scaled luminance (eq. 2) | > 0 | max L of the image | global |
//! | `delta` δ | image units | > 0 | 1e-6 | both |
//! | `phi` φ | – | > 0 | 8 (the paper's value) | local |
//! | `epsilon` ε | – | > 0 | 0.05 (the paper's value) | local |
//! | `scales` n | – | 1 … 16 | 8 (the paper's value) | local |
//! | `saturation` s | – | ≥ 0 | 1 | both |

use super::gaussian::gaussian_blur;
use super::{
    encode_srgb, luminance_stats, luminances, map_luminance, parse_param, parse_saturation,
    unknown_param, ToneMapper,
};
use crate::buffer::RgbImage;
use crate::error::ImageError;
use rayon::prelude::*;

/// Ratio between successive scales and between surround and centre, α₂ / α₁ (the paper's
/// dodging-and-burning).
const SCALE_RATIO: f32 = 1.6;

/// The global photographic operator, eq. 1–4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reinhard2002 {
    /// Key value `a`.
    pub key: f32,
    /// `L_white` in scaled luminance (eq. 2); `None`: the largest in the image.
    pub white: Option<f32>,
    /// Offset `δ` of the log-average (eq. 1), image units.
    pub delta: f32,
    /// Saturation exponent `s`.
    pub saturation: f32,
}

impl Default for Reinhard2002 {
    /// `a = 0.18`, `L_white` = max, `δ = 10⁻⁶`, `s = 1`.
    fn default() -> Self {
        Self {
            key: 0.18,
            white: None,
            delta: 1e-6,
            saturation: 1.0,
        }
    }
}

fn parse_key(op: &str, value: &str) -> Result<f32, ImageError> {
    parse_param(op, "key", value, |v| v > 0.0, "must be > 0")
}

fn parse_delta(op: &str, value: &str) -> Result<f32, ImageError> {
    parse_param(op, "delta", value, |v| v > 0.0, "must be > 0")
}

impl Reinhard2002 {
    /// The parameter names of [`Reinhard2002::set_param`].
    pub const PARAMS: &'static [&'static str] = &["key", "white", "delta", "saturation"];

    /// Sets one parameter from its text (table in the module documentation).
    pub fn set_param(&mut self, key: &str, value: &str) -> Result<(), ImageError> {
        const OP: &str = "reinhard2002";
        match key {
            "key" => self.key = parse_key(OP, value)?,
            "white" => {
                self.white = Some(parse_param(OP, "white", value, |v| v > 0.0, "must be > 0")?)
            }
            "delta" => self.delta = parse_delta(OP, value)?,
            "saturation" => self.saturation = parse_saturation(OP, value)?,
            _ => return Err(unknown_param(OP, key, Self::PARAMS)),
        }
        Ok(())
    }

    /// Eq. 4 for a scaled luminance `l` (eq. 2) and `L_white` `white`; an infinite
    /// `white` gives eq. 3.
    pub fn curve(l: f32, white: f32) -> f32 {
        l * (1.0 + l / (white * white)) / (1.0 + l)
    }
}

impl ToneMapper for Reinhard2002 {
    fn map(&self, image: &RgbImage) -> RgbImage {
        let lum = luminances(image);
        let stats = luminance_stats(&lum, self.delta);
        let scale = self.key / stats.log_average;
        let white = match self.white {
            Some(w) => w,
            None if stats.max > 0.0 => stats.max * scale,
            None => f32::INFINITY,
        };
        map_luminance(
            image,
            &lum,
            self.saturation,
            |_, l| Self::curve(l * scale, white),
            encode_srgb,
        )
    }
}

/// The local photographic operator ("dodging and burning"), eq. 5–9.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reinhard2002Local {
    /// Key value `a`.
    pub key: f32,
    /// Sharpening parameter `φ`.
    pub phi: f32,
    /// Threshold `ε` of eq. 8.
    pub epsilon: f32,
    /// Number of scales `n` (`s = 1.6^i`, `i < n`).
    pub scales: u32,
    /// Offset `δ` of the log-average (eq. 1), image units.
    pub delta: f32,
    /// Saturation exponent `s`.
    pub saturation: f32,
}

impl Default for Reinhard2002Local {
    /// `a = 0.18`, `φ = 8`, `ε = 0.05`, 8 scales, `δ = 10⁻⁶`, `s = 1`.
    fn default() -> Self {
        Self {
            key: 0.18,
            phi: 8.0,
            epsilon: 0.05,
            scales: 8,
            delta: 1e-6,
            saturation: 1.0,
        }
    }
}

impl Reinhard2002Local {
    /// The parameter names of [`Reinhard2002Local::set_param`].
    pub const PARAMS: &'static [&'static str] =
        &["key", "phi", "epsilon", "scales", "delta", "saturation"];

    /// Sets one parameter from its text (table in the module documentation).
    pub fn set_param(&mut self, key: &str, value: &str) -> Result<(), ImageError> {
        const OP: &str = "reinhard2002-local";
        match key {
            "key" => self.key = parse_key(OP, value)?,
            "phi" => self.phi = parse_param(OP, "phi", value, |v| v > 0.0, "must be > 0")?,
            "epsilon" => {
                self.epsilon = parse_param(OP, "epsilon", value, |v| v > 0.0, "must be > 0")?
            }
            "scales" => {
                self.scales = parse_param(
                    OP,
                    "scales",
                    value,
                    |v| v.fract() == 0.0 && (1.0..=16.0).contains(&v),
                    "must be an integer in 1 ..= 16",
                )? as u32
            }
            "delta" => self.delta = parse_delta(OP, value)?,
            "saturation" => self.saturation = parse_saturation(OP, value)?,
            _ => return Err(unknown_param(OP, key, Self::PARAMS)),
        }
        Ok(())
    }

    /// The display luminance `L_d` of eq. 9 for every pixel of the scaled luminance
    /// `scaled` (eq. 2), `width × height`.
    fn display_luminance(&self, scaled: &[f32], width: usize, height: usize) -> Vec<f32> {
        // σ of R₁ at scale s: α₁ s / √2 = s / 4.
        let sigma = |i: u32| SCALE_RATIO.powi(i as i32) / 4.0;
        let mut centre = gaussian_blur(scaled, width, height, sigma(0));
        let mut chosen = centre.clone();
        let mut done = vec![false; scaled.len()];
        let numerator = self.phi.exp2() * self.key;
        for i in 0..self.scales {
            let s = SCALE_RATIO.powi(i as i32);
            let surround = gaussian_blur(scaled, width, height, sigma(i + 1));
            let bias = numerator / (s * s);
            chosen
                .par_iter_mut()
                .zip(done.par_iter_mut())
                .zip(centre.par_iter().zip(surround.par_iter()))
                .for_each(|((c, d), (&v1, &v2))| {
                    if !*d {
                        let v = (v1 - v2) / (bias + v1);
                        if v.abs() < self.epsilon {
                            *c = v1;
                        } else {
                            *d = true;
                        }
                    }
                });
            centre = surround;
        }
        scaled
            .par_iter()
            .zip(chosen.par_iter())
            .map(|(&l, &v1)| l / (1.0 + v1))
            .collect()
    }
}

impl ToneMapper for Reinhard2002Local {
    fn map(&self, image: &RgbImage) -> RgbImage {
        let lum = luminances(image);
        let stats = luminance_stats(&lum, self.delta);
        let scale = self.key / stats.log_average;
        let scaled: Vec<f32> = lum.par_iter().map(|l| l * scale).collect();
        let display =
            self.display_luminance(&scaled, image.width() as usize, image.height() as usize);
        map_luminance(image, &lum, self.saturation, |i, _| display[i], encode_srgb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use heliodon_color::transfer::srgb_decode_f32;

    fn grey(values: &[f32]) -> RgbImage {
        let data = values.iter().flat_map(|&v| [v, v, v]).collect();
        RgbImage::from_vec(values.len() as u32, 1, data).unwrap()
    }

    #[test]
    fn global_operator_matches_eq_1_to_4() {
        // Greys 0.1, 1, 10: log-average exp(mean(ln L)) = 1 (δ = 10⁻⁶ changes it by
        // < 10⁻⁵), so L = 0.18 L_w = 0.018, 0.18, 1.8, and L_white = 1.8.
        // Eq. 4 (Python): 0.018·(1 + 0.018/3.24)/1.018 = 0.0177779;
        // 0.18·(1 + 0.18/3.24)/1.18 = 0.161017; 1.8 → 1.
        let out = Reinhard2002::default()
            .map(&grey(&[0.1, 1.0, 10.0]))
            .into_vec();
        let l: Vec<f32> = out.iter().step_by(3).map(|&v| srgb_decode_f32(v)).collect();
        for (got, want) in l.iter().zip([0.017_777_9f32, 0.161_017, 1.0]) {
            assert!(
                (got - want).abs() < 2e-5 * want.max(1.0) + 1e-6,
                "{got} vs {want}"
            );
        }
        // Eq. 3 when L_white is infinite: 0.18 / 1.18 = 0.152542.
        assert!((Reinhard2002::curve(0.18, f32::INFINITY) - 0.152_542).abs() < 1e-6);
        // An explicit key: a = 0.36 doubles L: 0.36·(1 + 0.36/12.96)/1.36 = 0.272059
        // with L_white = 3.6 (the max 10 · 0.36).
        let mut op = Reinhard2002::default();
        op.set_param("key", "0.36").unwrap();
        let out = op.map(&grey(&[0.1, 1.0, 10.0]));
        assert!((srgb_decode_f32(out.get(1, 0)[0]) - 0.272_059).abs() < 2e-5);
    }

    #[test]
    fn local_operator_on_a_uniform_image_is_eq_9_with_v1_equal_l() {
        // On a uniform image every blur equals L, V = 0 at every scale, s_m is the
        // largest scale and V₁ = L: L_d = L / (1 + L). With a = 0.18 and L̄_w = L_w,
        // L = 0.18: L_d = 0.18 / 1.18 = 0.152542.
        let image = RgbImage::from_vec(16, 16, vec![5.0; 16 * 16 * 3]).unwrap();
        let out = Reinhard2002Local::default().map(&image);
        for v in out.data() {
            assert!((srgb_decode_f32(*v) - 0.152_542).abs() < 1e-5, "{v}");
        }
    }

    #[test]
    fn local_operator_dodges_a_bright_spot() {
        // A bright square on a dark background: the local operator keeps more contrast
        // inside the square than the global eq. 3 (its V₁ stops at the small scales
        // inside and outside, so neither region is compressed by the other).
        let n = 64;
        let mut data = vec![0.05f32; n * n * 3];
        for y in 24..40 {
            for x in 24..40 {
                let i = (y * n + x) * 3;
                let v = if (x + y) % 2 == 0 { 60.0 } else { 40.0 };
                data[i..i + 3].fill(v);
            }
        }
        let image = RgbImage::from_vec(n as u32, n as u32, data).unwrap();
        let local = Reinhard2002Local::default().map(&image);
        let a = srgb_decode_f32(local.get(32, 32)[0]);
        let b = srgb_decode_f32(local.get(33, 32)[0]);
        assert!(a > b, "{a} {b}");
        // The dark background is still visible, not crushed to 0.
        assert!(srgb_decode_f32(local.get(2, 2)[0]) > 0.05);
    }

    #[test]
    fn parameter_domains() {
        let mut op = Reinhard2002Local::default();
        assert!(op.set_param("scales", "2.5").is_err());
        assert!(op.set_param("scales", "0").is_err());
        op.set_param("scales", "3").unwrap();
        assert_eq!(op.scales, 3);
        assert!(op.set_param("phi", "-1").is_err());
        let mut op = Reinhard2002::default();
        assert!(op.set_param("white", "0").is_err());
        op.set_param("white", "2").unwrap();
        assert_eq!(op.white, Some(2.0));
    }
}
