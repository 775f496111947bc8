//! The HDR merge recipe: a bracket of 8-bit exposures → camera response → radiance map
//! (Debevec & Malik 1997; Robertson et al. 2003), with optional alignment (Ward 2003),
//! ghost removal and Mertens et al. 2007 exposure fusion.

use std::path::{Path, PathBuf};

use heliodon_image::codec::{read_with, Format, ReadOptions};
use heliodon_image::hdr::align_mtb::{align, apply_shifts, MtbOptions};
use heliodon_image::hdr::debevec_malik1997::{self, DebevecOptions};
use heliodon_image::hdr::exif::read_exposure;
use heliodon_image::hdr::merge::{
    merge as merge_bracket, GhostOptions, MergeDomain, MergeOptions, MergeReport, MASK_GHOST,
    MASK_SATURATED, MASK_UNDEREXPOSED,
};
use heliodon_image::hdr::mertens2007::{fuse_bracket, MertensOptions};
use heliodon_image::hdr::response::ResponseCurve;
use heliodon_image::hdr::robertson2003::{self, RobertsonOptions};
use heliodon_image::hdr::{Bracket, ZImage};
use heliodon_image::{Limits, PngTransfer, RgbImage};

use crate::error::{input, Result};

/// Where the camera response comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum ResponseSource {
    /// A CSV written by [`ResponseCurve::write_csv`].
    File(PathBuf),
    /// Linear (raw or linear input): no recovery.
    Linear,
    /// Debevec & Malik 1997 least squares.
    Debevec,
    /// Robertson, Borman & Stevenson 2003, started from the Debevec curve.
    Robertson,
}

/// Everything a merge needs.
#[derive(Clone, Debug)]
pub struct MergeRecipe {
    /// The bracket: 8-bit PNG, JPEG or TIFF files.
    pub images: Vec<PathBuf>,
    /// Relative exposure of each image (time × ISO/100 / N²); `None`: read from EXIF.
    pub exposures: Option<Vec<f64>>,
    /// The response.
    pub response: ResponseSource,
    /// Debevec smoothness λ.
    pub lambda: f64,
    /// Pixels sampled for Debevec's system.
    pub samples: usize,
    /// Merge average.
    pub domain: MergeDomain,
    /// Align first (median threshold bitmaps).
    pub align: bool,
    /// Leave out inconsistent exposures per pixel.
    pub ghosts: bool,
    /// Decoder limits.
    pub limits: Limits,
}

/// A merge's results.
pub struct Merged {
    /// Relative radiance.
    pub hdr: RgbImage,
    /// The response used.
    pub response: ResponseCurve,
    /// Which: `file`, `linear`, `debevec1997` or `robertson2003`.
    pub method: &'static str,
    /// The relative exposures used.
    pub exposures: Vec<f64>,
    /// Alignment shift of each image, px.
    pub shifts: Vec<(i32, i32)>,
    /// Saturated, black and ghost pixels.
    pub report: MergeReport,
    bracket: Bracket,
}

impl Merged {
    /// Mertens et al. 2007 exposure fusion of the (aligned) bracket: display-referred.
    pub fn fusion(&self) -> Result<RgbImage> {
        fuse_bracket(&self.bracket, &MertensOptions::default()).map_err(input)
    }

    /// The per-pixel mask: red saturated everywhere, green ghost, blue black everywhere.
    pub fn mask_image(&self) -> RgbImage {
        let mut image = RgbImage::new(self.hdr.width(), self.hdr.height());
        for (px, m) in image.data_mut().chunks_exact_mut(3).zip(&self.report.mask) {
            px[0] = f32::from(u8::from(m & MASK_SATURATED != 0));
            px[1] = f32::from(u8::from(m & MASK_GHOST != 0));
            px[2] = f32::from(u8::from(m & MASK_UNDEREXPOSED != 0));
        }
        image
    }
}

/// `1/250`, `0.004`, `2` → seconds.
pub fn parse_exposure_time(text: &str) -> Result<f64> {
    let bad = || {
        input(format!(
            "--times: '{text}' is not a time in seconds (e.g. 1/250 or 0.004)"
        ))
    };
    let t = match text.trim().split_once('/') {
        Some((a, b)) => {
            a.trim().parse::<f64>().map_err(|_| bad())?
                / b.trim().parse::<f64>().map_err(|_| bad())?
        }
        None => text.trim().parse::<f64>().map_err(|_| bad())?,
    };
    if t.is_finite() && t > 0.0 {
        Ok(t)
    } else {
        Err(bad())
    }
}

fn load_z(path: &Path, limits: &Limits) -> Result<ZImage> {
    let format = Format::from_path(path).map_err(input)?;
    if !matches!(format, Format::Png | Format::Jpeg | Format::Tiff) {
        return Err(input(format!(
            "{}: merge takes 8-bit PNG, JPEG or TIFF exposures, not {}",
            path.display(),
            format.name()
        )));
    }
    let options = ReadOptions {
        png: PngTransfer::Encoded,
        jpeg: PngTransfer::Encoded,
        tiff: PngTransfer::Encoded,
        ..ReadOptions::default()
    };
    let decoded =
        read_with(path, limits, &options).map_err(|e| input(format!("{}: {e}", path.display())))?;
    ZImage::from_encoded(&decoded.image).map_err(|e| input(format!("{}: {e}", path.display())))
}

/// Runs the recipe.
pub fn merge(recipe: &MergeRecipe) -> Result<Merged> {
    if !(recipe.lambda.is_finite() && recipe.lambda >= 0.0) {
        return Err(input(format!("--lambda {} must be ≥ 0", recipe.lambda)));
    }
    let exposures: Vec<f64> = match &recipe.exposures {
        Some(t) => {
            if t.len() != recipe.images.len() {
                return Err(input(format!(
                    "--times gives {} times for {} images",
                    t.len(),
                    recipe.images.len()
                )));
            }
            t.clone()
        }
        None => recipe
            .images
            .iter()
            .map(|p| {
                read_exposure(p)
                    .map(|e| e.relative_exposure())
                    .map_err(|e| input(format!("{}: {e} (give --times)", p.display())))
            })
            .collect::<Result<_>>()?,
    };
    let first = load_z(&recipe.images[0], &recipe.limits)?;
    // The exposures (3 B per pixel, twice with alignment), the merged radiance, the fused image
    // and the mask (12 B each): checked against the budget before the other exposures load.
    let (w, h) = (u64::from(first.width()), u64::from(first.height()));
    let copies = recipe.images.len() as u64 * if recipe.align { 2 } else { 1 };
    heliodon_fs::memory::check(
        || format!("merging {} exposures of {w} × {h}", recipe.images.len()),
        heliodon_fs::memory::array_bytes(w * h, 3 * copies + 36),
    )
    .map_err(input)?;
    let mut images = vec![first];
    for path in &recipe.images[1..] {
        images.push(load_z(path, &recipe.limits)?);
    }
    let mut shifts = vec![(0, 0); images.len()];
    let bracket_for = |images: Vec<ZImage>| Bracket::new(images, exposures.clone()).map_err(input);
    if recipe.align {
        let reference = bracket_for(images.clone())?.middle_index();
        shifts = align(&images, reference, &MtbOptions::default()).map_err(input)?;
        images = apply_shifts(&images, &shifts).map_err(input)?;
    }
    let bracket = bracket_for(images)?;
    let debevec = DebevecOptions {
        lambda: recipe.lambda,
        samples: recipe.samples,
        ..DebevecOptions::default()
    };
    let (response, method) = match &recipe.response {
        ResponseSource::File(path) => (
            ResponseCurve::read_csv(path).map_err(|e| input(format!("{}: {e}", path.display())))?,
            "file",
        ),
        ResponseSource::Linear => (ResponseCurve::linear(), "linear"),
        ResponseSource::Debevec => (
            debevec_malik1997::calibrate(&bracket, &debevec).map_err(input)?,
            "debevec1997",
        ),
        ResponseSource::Robertson => {
            // With equal exposure ratios Robertson's iteration cannot tell the curve from the
            // curve plus a wave of period ln(ratio) (Grossberg & Nayar 2003); starting it from
            // Debevec's smooth curve picks the smooth solution.
            let start = debevec_malik1997::calibrate(&bracket, &debevec).map_err(input)?;
            let options = RobertsonOptions {
                initial: Some(start),
                threshold: 1e-3,
                ..RobertsonOptions::default()
            };
            (
                robertson2003::calibrate(&bracket, &options)
                    .map_err(input)?
                    .0,
                "robertson2003",
            )
        }
    };
    let options = MergeOptions {
        domain: recipe.domain,
        ghost: recipe.ghosts.then(GhostOptions::default),
        ..MergeOptions::default()
    };
    let (hdr, report) = merge_bracket(&bracket, &response, &options).map_err(input)?;
    Ok(Merged {
        hdr,
        response,
        method,
        exposures,
        shifts,
        report,
        bracket,
    })
}
