//! HDR imaging from bracketed exposures: camera response recovery, merging, alignment and
//! exposure fusion.
//!
//! | step | module | method |
//! | --- | --- | --- |
//! | exposure metadata | [`exif`] | EXIF `ExposureTime`, `FNumber`, `PhotographicSensitivity` |
//! | alignment | [`align_mtb`] | Ward 2003, median threshold bitmaps |
//! | response recovery | [`debevec_malik1997`], [`robertson2003`] | least squares; iterative ML |
//! | merging | [`merge`] | the lecture's weighted average `L = Σ w f⁻¹(Z)/Δt / Σ w` |
//! | exposure fusion | [`mertens2007`] | Mertens, Kautz & Van Reeth 2007 |
//!
//! Inputs are 8-bit code values `Z` in a [`ZImage`]: the camera's output is quantised and
//! the methods index tables by `Z`, so a `u8` buffer says what the data are; an
//! [`crate::RgbImage`] read with [`crate::PngTransfer::Encoded`] converts with
//! [`ZImage::from_encoded`]. A [`Bracket`] pairs the images with their exposures.
//!
//! A [`ResponseCurve`] stores `g(Z) = ln f⁻¹(Z)` (Debevec & Malik 1997), the natural log
//! of the relative exposure `E Δt` that produces code `Z`; radiances from [`merge::merge`] are
//! therefore relative (one global scale unknown), in the unit of `f⁻¹` per second of
//! exposure.
//!
//! ```
//! use heliodon_image::hdr::{debevec_malik1997, merge, Bracket, ZImage};
//! let images = (0..3u8)
//!     .map(|k| ZImage::from_vec(2, 1, vec![40 << k, 30 << k, 20 << k, 25 << k, 15 << k, 10 << k]))
//!     .collect::<Result<Vec<_>, _>>()?;
//! let bracket = Bracket::new(images, vec![0.25, 0.5, 1.0])?;
//! let response = heliodon_image::hdr::ResponseCurve::linear();
//! let (radiance, report) = merge::merge(&bracket, &response, &merge::MergeOptions::default())?;
//! assert_eq!(report.saturated_pixels, 0);
//! assert!((radiance.get(0, 0)[0] / radiance.get(0, 0)[1] - 4.0 / 3.0).abs() < 0.01);
//! # let _ = debevec_malik1997::DebevecOptions::default();
//! # Ok::<(), heliodon_image::hdr::HdrError>(())
//! ```
//!
//! # References
//! - P. E. Debevec, J. Malik, "Recovering high dynamic range radiance maps from
//!   photographs", SIGGRAPH 1997, doi:10.1145/258734.258884.
//! - M. A. Robertson, S. Borman, R. L. Stevenson, "Estimation-theoretic approach to
//!   dynamic range enhancement using multiple exposures", J. Electronic Imaging 12(2),
//!   2003, doi:10.1117/1.1557695.
//! - G. Ward, "Fast, robust image registration for compositing high dynamic range
//!   photographs from hand-held exposures", J. Graphics Tools 8(2), 2003.
//! - T. Mertens, J. Kautz, F. Van Reeth, "Exposure fusion", Pacific Graphics 2007,
//!   doi:10.1109/PG.2007.17.

pub mod align_mtb;
pub mod debevec_malik1997;
pub mod exif;
pub mod merge;
pub mod mertens2007;
pub mod response;
pub mod robertson2003;
mod weights;

#[cfg(test)]
mod synthetic;

pub use response::ResponseCurve;
pub use weights::{inverse_variance_table, Weighting, INVERSE_VARIANCE_TAPER_CODES};

use crate::buffer::RgbImage;
use crate::error::ImageError;

/// Something in HDR assembly failed; each variant carries the numbers that explain it.
#[derive(Debug, thiserror::Error)]
pub enum HdrError {
    /// A bracket needs at least `needed` images.
    #[error("{found} exposure(s) given, at least {needed} needed")]
    TooFewExposures {
        /// Images given.
        found: usize,
        /// Images needed by the method.
        needed: usize,
    },
    /// The image and exposure-time counts differ.
    #[error("{images} images but {times} exposure times")]
    CountMismatch {
        /// Number of images.
        images: usize,
        /// Number of exposure times.
        times: usize,
    },
    /// Image `index` has a different size from image 0.
    #[error("image {index} is {width}×{height}, image 0 is {expected_width}×{expected_height}")]
    SizeMismatch {
        /// Index of the offending image.
        index: usize,
        /// Its width (px).
        width: u32,
        /// Its height (px).
        height: u32,
        /// Width of image 0 (px).
        expected_width: u32,
        /// Height of image 0 (px).
        expected_height: u32,
    },
    /// An exposure time (or relative exposure) outside [`MIN_EXPOSURE_S`, `MAX_EXPOSURE_S`].
    #[error("exposure {index} is {value:e} s: must be in [1e-12, 1e12] s")]
    BadExposure {
        /// Index in the bracket.
        index: usize,
        /// The value given (s).
        value: f64,
    },
    /// An input sample is not a finite number in [0, 1].
    #[error("sample {index} is {value}: encoded values must be finite, in [0, 1]")]
    BadSample {
        /// Index in the interleaved buffer.
        index: usize,
        /// The value found.
        value: f32,
    },
    /// A parameter is out of its domain.
    #[error("parameter {name} = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The domain it must lie in.
        reason: &'static str,
    },
    /// Too few usable pixels for response recovery.
    #[error("channel {channel}: {found} usable sample pixels, at least {needed} needed")]
    TooFewSamples {
        /// Channel 0 = R, 1 = G, 2 = B.
        channel: usize,
        /// Pixels found.
        found: usize,
        /// Pixels needed (Debevec & Malik 1997's condition N (P − 1) > Z_max − Z_min).
        needed: usize,
    },
    /// The least-squares system could not be solved.
    #[error("channel {channel}: the response system is singular (Cholesky failed)")]
    Singular {
        /// Channel 0 = R, 1 = G, 2 = B.
        channel: usize,
    },
    /// A response-curve CSV line is malformed.
    #[error("response CSV line {line}: {reason}")]
    Csv {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// EXIF metadata is missing or malformed.
    #[error("EXIF: {0}")]
    Exif(String),
    /// An image error (allocation, I/O, decoding).
    #[error(transparent)]
    Image(#[from] ImageError),
    /// An I/O error.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// An 8-bit low-dynamic-range RGB image of code values `Z` (0..=255), interleaved
/// `[r, g, b, …]`, top row first (docs/conventions.md, "Images").
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ZImage {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl ZImage {
    /// Wraps interleaved RGB codes; the length must be `width × height × 3`.
    pub fn from_vec(width: u32, height: u32, data: Vec<u8>) -> Result<Self, HdrError> {
        let expected = (width as usize)
            .checked_mul(height as usize)
            .and_then(|n| n.checked_mul(3));
        if expected != Some(data.len()) {
            return Err(ImageError::BufferSize {
                width,
                height,
                channels: 3,
                len: data.len(),
            }
            .into());
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// Quantises an image holding *encoded* values in [0, 1] (a PNG or JPEG read with
    /// [`crate::PngTransfer::Encoded`]): `Z = round(255 v)`. NaN or values outside [0, 1]
    /// are refused with [`HdrError::BadSample`], since they cannot be camera codes.
    pub fn from_encoded(image: &RgbImage) -> Result<Self, HdrError> {
        let data = image
            .data()
            .iter()
            .enumerate()
            .map(|(index, &value)| {
                if (0.0..=1.0).contains(&value) {
                    Ok((value * 255.0).round() as u8)
                } else {
                    Err(HdrError::BadSample { index, value })
                }
            })
            .collect::<Result<Vec<u8>, HdrError>>()?;
        Self::from_vec(image.width(), image.height(), data)
    }

    /// The encoded values `Z / 255` in [0, 1] as an [`RgbImage`] (display-referred).
    pub fn to_encoded(&self) -> RgbImage {
        let data = self.data.iter().map(|&z| f32::from(z) / 255.0).collect();
        RgbImage::from_vec(self.width, self.height, data)
            .expect("ZImage invariant: data holds width × height × 3 samples")
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Number of pixels, `width × height`.
    pub fn pixel_count(&self) -> usize {
        self.data.len() / 3
    }

    /// Interleaved RGB codes, top row first.
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// Mutable interleaved RGB codes.
    pub fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// The pixel at column `x`, row `y`.
    ///
    /// # Panics
    /// If (x, y) lies outside the image.
    pub fn get(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside image"
        );
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
}

/// Images of one scene taken with different exposures, all the same size.
///
/// `exposure_times_s[k]` is the exposure of `images[k]`: the exposure time in seconds, or,
/// when aperture or ISO also vary, the relative exposure of
/// [`exif::ExposureInfo::relative_exposure`] (same role, consistent across the bracket).
#[derive(Clone, Debug, PartialEq)]
pub struct Bracket {
    images: Vec<ZImage>,
    exposure_times_s: Vec<f64>,
}

/// Shortest exposure time (or relative exposure) a bracket accepts, s: 10⁻¹², far below any
/// shutter (1/64000 s at f/22 and ISO 50 is a relative exposure of about 10⁻⁷), far above
/// where radiance = f⁻¹(Z) / Δt leaves f32's range (10⁻³⁰⁰ s gave an all-Inf image).
pub const MIN_EXPOSURE_S: f64 = 1e-12;
/// Longest exposure time a bracket accepts, s: 10¹² (10³⁰⁰ s gave an all-zero image).
pub const MAX_EXPOSURE_S: f64 = 1e12;

impl Bracket {
    /// Checks and bundles a bracket: at least one image, as many exposure times as images,
    /// every time positive and finite, every image the size of the first.
    pub fn new(images: Vec<ZImage>, exposure_times_s: Vec<f64>) -> Result<Self, HdrError> {
        if images.is_empty() {
            return Err(HdrError::TooFewExposures {
                found: 0,
                needed: 1,
            });
        }
        if images.len() != exposure_times_s.len() {
            return Err(HdrError::CountMismatch {
                images: images.len(),
                times: exposure_times_s.len(),
            });
        }
        for (index, &value) in exposure_times_s.iter().enumerate() {
            if !(MIN_EXPOSURE_S..=MAX_EXPOSURE_S).contains(&value) {
                return Err(HdrError::BadExposure { index, value });
            }
        }
        let (w, h) = (images[0].width, images[0].height);
        for (index, image) in images.iter().enumerate() {
            if (image.width, image.height) != (w, h) {
                return Err(HdrError::SizeMismatch {
                    index,
                    width: image.width,
                    height: image.height,
                    expected_width: w,
                    expected_height: h,
                });
            }
        }
        Ok(Self {
            images,
            exposure_times_s,
        })
    }

    /// The images.
    pub fn images(&self) -> &[ZImage] {
        &self.images
    }

    /// Exposure of each image (s, or relative exposure).
    pub fn exposure_times_s(&self) -> &[f64] {
        &self.exposure_times_s
    }

    /// Number of exposures P.
    pub fn len(&self) -> usize {
        self.images.len()
    }

    /// Always false: a bracket holds at least one image.
    pub fn is_empty(&self) -> bool {
        self.images.is_empty()
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.images[0].width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.images[0].height
    }

    /// Image indices sorted by increasing exposure.
    pub fn order_by_exposure(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by(|&a, &b| self.exposure_times_s[a].total_cmp(&self.exposure_times_s[b]));
        order
    }

    /// The image of median exposure (the reference of sampling, ghost tests and alignment).
    pub fn middle_index(&self) -> usize {
        self.order_by_exposure()[self.len() / 2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bracket_validation() {
        let img = ZImage::from_vec(1, 1, vec![1, 2, 3]).unwrap();
        let other = ZImage::from_vec(1, 2, vec![0; 6]).unwrap();
        assert!(matches!(
            Bracket::new(vec![], vec![]),
            Err(HdrError::TooFewExposures { .. })
        ));
        assert!(matches!(
            Bracket::new(vec![img.clone()], vec![1.0, 2.0]),
            Err(HdrError::CountMismatch { .. })
        ));
        assert!(matches!(
            Bracket::new(vec![img.clone()], vec![f64::NAN]),
            Err(HdrError::BadExposure { index: 0, .. })
        ));
        assert!(matches!(
            Bracket::new(vec![img.clone(), other], vec![1.0, 2.0]),
            Err(HdrError::SizeMismatch { index: 1, .. })
        ));
        let b = Bracket::new(vec![img.clone(), img.clone(), img], vec![4.0, 1.0, 2.0]).unwrap();
        assert_eq!(b.order_by_exposure(), vec![1, 2, 0]);
        assert_eq!(b.middle_index(), 2);
        assert!(ZImage::from_vec(2, 2, vec![0; 5]).is_err());
    }

    #[test]
    fn encoded_conversion() {
        let rgb = RgbImage::from_vec(1, 1, vec![0.0, 0.5, 1.0]).unwrap();
        let z = ZImage::from_encoded(&rgb).unwrap();
        // round(255 · 0.5) = round(127.5) = 128 (round half away from zero).
        assert_eq!(z.data(), &[0, 128, 255]);
        assert_eq!(z.to_encoded().data()[2], 1.0);
        let bad = RgbImage::from_vec(1, 1, vec![0.0, f32::NAN, 1.0]).unwrap();
        assert!(matches!(
            ZImage::from_encoded(&bad),
            Err(HdrError::BadSample { index: 1, .. })
        ));
        let over = RgbImage::from_vec(1, 1, vec![0.0, 0.0, 1.5]).unwrap();
        assert!(ZImage::from_encoded(&over).is_err());
    }
}
