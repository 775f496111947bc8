//! `heliodon merge`: bracketed exposures → response curve → HDR radiance map.

use std::path::Path;

use anyhow::Context;
use heliodon_image::codec::{read_with, write, write_png, Format, ReadOptions, WriteOptions};
use heliodon_image::hdr::align_mtb::{align, apply_shifts, MtbOptions};
use heliodon_image::hdr::debevec_malik1997::{self, DebevecOptions};
use heliodon_image::hdr::exif::read_exposure;
use heliodon_image::hdr::merge::{
    merge, GhostOptions, MergeDomain, MergeOptions, MASK_GHOST, MASK_SATURATED, MASK_UNDEREXPOSED,
};
use heliodon_image::hdr::mertens2007::{fuse_bracket, MertensOptions};
use heliodon_image::hdr::response::ResponseCurve;
use heliodon_image::hdr::robertson2003::{self, RobertsonOptions};
use heliodon_image::hdr::{Bracket, ZImage};
use heliodon_image::write_atomic::check_writable;
use heliodon_image::{PngTransfer, RgbImage};
use heliodon_plot::ResponseChart;
use serde_json::json;

use super::images::limits;
use crate::cli::{MergeArgs, MergeDomainArg, ResponseMethod};
use crate::report::{input_error, print_json};

/// `1/250`, `0.004`, `2` → seconds.
fn parse_time(text: &str) -> anyhow::Result<f64> {
    let bad = || {
        input_error(format!(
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

fn load_z(path: &Path, limits: &heliodon_image::Limits) -> anyhow::Result<ZImage> {
    let format = Format::from_path(path).map_err(input_error)?;
    if !matches!(format, Format::Png | Format::Jpeg | Format::Tiff) {
        return Err(input_error(format!(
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
    let decoded = read_with(path, limits, &options)
        .map_err(|e| input_error(format!("{}: {e}", path.display())))?;
    ZImage::from_encoded(&decoded.image)
        .map_err(|e| input_error(format!("{}: {e}", path.display())))
}

/// Checks every output before the work: the extension names a format written to it, and the
/// file can be made. A merge then writes all its outputs or (unless the disk fails midway)
/// none, instead of writing `-o` and failing on `--fusion`.
fn check_outputs(args: &MergeArgs) -> anyhow::Result<()> {
    let not_written = |path: &Path, e: &dyn std::fmt::Display| {
        input_error(format!("{}: cannot be written: {e}", path.display()))
    };
    Format::from_path(&args.output).map_err(input_error)?;
    for path in [&args.fusion, &args.mask, &args.plot_response]
        .into_iter()
        .flatten()
    {
        if Format::from_path(path).ok() != Some(Format::Png) {
            return Err(input_error(format!(
                "{}: PNG is written there; give a .png path",
                path.display()
            )));
        }
    }
    let outputs = std::iter::once(&args.output).chain(
        [
            &args.save_response,
            &args.plot_response,
            &args.fusion,
            &args.mask,
        ]
        .into_iter()
        .flatten(),
    );
    for path in outputs {
        check_writable(path).map_err(|e| not_written(path, &e))?;
    }
    Ok(())
}

pub fn run(args: &MergeArgs) -> anyhow::Result<()> {
    check_outputs(args)?;
    let limits = limits(&args.limits)?;
    if !(args.lambda.is_finite() && args.lambda >= 0.0) {
        return Err(input_error(format!("--lambda {} must be ≥ 0", args.lambda)));
    }
    let times: Vec<f64> = match &args.times {
        Some(t) => {
            if t.len() != args.images.len() {
                return Err(input_error(format!(
                    "--times gives {} times for {} images",
                    t.len(),
                    args.images.len()
                )));
            }
            t.iter()
                .map(|s| parse_time(s))
                .collect::<anyhow::Result<_>>()?
        }
        None => args
            .images
            .iter()
            .map(|p| {
                read_exposure(p)
                    .map(|e| e.relative_exposure())
                    .map_err(|e| input_error(format!("{}: {e} (give --times)", p.display())))
            })
            .collect::<anyhow::Result<_>>()?,
    };
    let first = load_z(&args.images[0], &limits)?;
    // The exposures (3 B per pixel, twice with --align), the merged radiance, the fused image
    // and the mask (12 B each): checked against the budget before the other exposures load.
    let (w, h) = (u64::from(first.width()), u64::from(first.height()));
    let exposures = args.images.len() as u64 * if args.align { 2 } else { 1 };
    heliodon_fs::memory::check(
        || format!("merging {} exposures of {w} × {h}", args.images.len()),
        heliodon_fs::memory::array_bytes(w * h, 3 * exposures + 36),
    )?;
    let mut images = vec![first];
    for path in &args.images[1..] {
        images.push(load_z(path, &limits)?);
    }
    let mut shifts = vec![(0, 0); images.len()];
    let bracket_for =
        |images: Vec<ZImage>| Bracket::new(images, times.clone()).map_err(input_error);
    if args.align {
        let reference = bracket_for(images.clone())?.middle_index();
        shifts = align(&images, reference, &MtbOptions::default()).map_err(input_error)?;
        images = apply_shifts(&images, &shifts).map_err(input_error)?;
    }
    let bracket = bracket_for(images)?;

    let debevec = DebevecOptions {
        lambda: args.lambda,
        samples: args.samples,
        ..DebevecOptions::default()
    };
    let (response, method) = match (&args.response, args.method) {
        (Some(path), _) => (
            ResponseCurve::read_csv(path)
                .map_err(|e| input_error(format!("{}: {e}", path.display())))?,
            "file",
        ),
        (None, ResponseMethod::Linear) => (ResponseCurve::linear(), "linear"),
        (None, ResponseMethod::Debevec) => (
            debevec_malik1997::calibrate(&bracket, &debevec).map_err(input_error)?,
            "debevec1997",
        ),
        (None, ResponseMethod::Robertson) => {
            // With equal exposure ratios Robertson's iteration cannot tell the curve from the
            // curve plus a wave of period ln(ratio) (Grossberg & Nayar 2003); starting it from
            // Debevec's smooth curve picks the smooth solution.
            let start = debevec_malik1997::calibrate(&bracket, &debevec).map_err(input_error)?;
            let options = RobertsonOptions {
                initial: Some(start),
                threshold: 1e-3,
                ..RobertsonOptions::default()
            };
            (
                robertson2003::calibrate(&bracket, &options)
                    .map_err(input_error)?
                    .0,
                "robertson2003",
            )
        }
    };
    let options = MergeOptions {
        domain: match args.domain {
            MergeDomainArg::Linear => MergeDomain::Linear,
            MergeDomainArg::Log => MergeDomain::Log,
        },
        ghost: args.ghosts.then(GhostOptions::default),
        ..MergeOptions::default()
    };
    let (hdr, report) = merge(&bracket, &response, &options).map_err(input_error)?;
    Format::from_path(&args.output).map_err(input_error)?;
    write(&args.output, &hdr, &WriteOptions::default())
        .with_context(|| format!("writing {}", args.output.display()))?;
    if let Some(path) = &args.save_response {
        response
            .write_csv(path)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot_response {
        let chart = ResponseChart::from_response(format!("camera response ({method})"), &response);
        write_png(path, &chart.render(800, 500)?, Default::default())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.fusion {
        let fused = fuse_bracket(&bracket, &MertensOptions::default()).map_err(input_error)?;
        write_png(path, &fused, Default::default())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.mask {
        let mut image = RgbImage::new(hdr.width(), hdr.height());
        for (px, m) in image.data_mut().chunks_exact_mut(3).zip(&report.mask) {
            px[0] = f32::from(u8::from(m & MASK_SATURATED != 0));
            px[1] = f32::from(u8::from(m & MASK_GHOST != 0));
            px[2] = f32::from(u8::from(m & MASK_UNDEREXPOSED != 0));
        }
        write_png(path, &image, Default::default())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let summary = json!({
        "output": args.output.display().to_string(),
        "width": hdr.width(),
        "height": hdr.height(),
        "exposures": args.images.len(),
        "exposure_times_s": times,
        "response": method,
        "alignment_shifts": shifts,
        "saturated_pixels": report.saturated_pixels,
        "underexposed_pixels": report.underexposed_pixels,
        "ghost_pixels": report.ghost_pixels,
    });
    if args.json {
        print_json(&summary)
    } else {
        eprintln!(
            "wrote {} ({}×{}, {} exposures, response {method}; {} saturated, {} black, {} ghost pixels)",
            args.output.display(),
            hdr.width(),
            hdr.height(),
            args.images.len(),
            report.saturated_pixels,
            report.underexposed_pixels,
            report.ghost_pixels
        );
        Ok(())
    }
}
