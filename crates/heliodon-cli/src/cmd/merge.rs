//! `heliodon merge`: bracketed exposures → response curve → HDR radiance map.

use anyhow::Context;
use heliodon::merge::{merge, parse_exposure_time, MergeRecipe, ResponseSource};
use heliodon_image::codec::{write, write_png, Format, WriteOptions};
use heliodon_image::hdr::merge::MergeDomain;
use heliodon_image::write_atomic::check_writable;
use heliodon_plot::ResponseChart;
use serde_json::json;

use super::images::limits;
use crate::cli::{MergeArgs, MergeDomainArg, ResponseMethod};
use crate::report::{facade, input_error, print_json};

/// Checks every output before the work: the extension names a format written to it, and the
/// file can be made. A merge then writes all its outputs or (unless the disk fails midway)
/// none, instead of writing `-o` and failing on `--fusion`.
fn check_outputs(args: &MergeArgs) -> anyhow::Result<()> {
    let not_written = |path: &std::path::Path, e: &dyn std::fmt::Display| {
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
    let exposures = match &args.times {
        Some(t) => Some(
            t.iter()
                .map(|s| parse_exposure_time(s).map_err(facade))
                .collect::<anyhow::Result<Vec<f64>>>()?,
        ),
        None => None,
    };
    let recipe = MergeRecipe {
        images: args.images.clone(),
        exposures,
        response: match (&args.response, args.method) {
            (Some(path), _) => ResponseSource::File(path.clone()),
            (None, ResponseMethod::Linear) => ResponseSource::Linear,
            (None, ResponseMethod::Debevec) => ResponseSource::Debevec,
            (None, ResponseMethod::Robertson) => ResponseSource::Robertson,
        },
        lambda: args.lambda,
        samples: args.samples,
        domain: match args.domain {
            MergeDomainArg::Linear => MergeDomain::Linear,
            MergeDomainArg::Log => MergeDomain::Log,
        },
        align: args.align,
        ghosts: args.ghosts,
        limits,
    };
    let merged = merge(&recipe).map_err(facade)?;
    let (hdr, report, response, method, times, shifts) = (
        &merged.hdr,
        &merged.report,
        &merged.response,
        merged.method,
        &merged.exposures,
        &merged.shifts,
    );
    write(&args.output, hdr, &WriteOptions::default())
        .with_context(|| format!("writing {}", args.output.display()))?;
    if let Some(path) = &args.save_response {
        response
            .write_csv(path)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot_response {
        let chart = ResponseChart::from_response(format!("camera response ({method})"), response);
        write_png(path, &chart.render(800, 500)?, Default::default())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.fusion {
        let fused = merged.fusion().map_err(facade)?;
        write_png(path, &fused, Default::default())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.mask {
        let image = merged.mask_image();
        write_png(path, &image, Default::default())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let summary = json!({
        "output": args.output.display().to_string(),
        "width": hdr.width(),
        "height": hdr.height(),
        "exposures": args.images.len(),
        // --times in seconds, or from EXIF time·ISO/100/N² (seconds at ISO 100 and f/1):
        // only their ratios matter to the merge, so the key says what they are.
        "relative_exposures": times,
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
