//! `heliodon color blackbody|spectrum`

use std::path::Path;

use heliodon_color::planck;
use heliodon_color::rgb::xyz_to_linear_srgb;
use heliodon_color::spectrum::SampledSpectrum;
use heliodon_color::xyz::{spectrum_to_xyz_absolute, spectrum_to_xyz_normalised, Xyz};
use serde_json::json;

use crate::report::{input_error, print_json};

pub fn blackbody(kelvin: f64, json: bool) -> anyhow::Result<()> {
    let spectrum = planck::blackbody(kelvin).map_err(input_error)?;
    report(&spectrum, &format!("black body at {kelvin} K"), json)
}

pub fn spectrum(file: &Path, json: bool) -> anyhow::Result<()> {
    // A bounded read of a regular file: /dev/zero or a FIFO is refused, not read forever.
    let text =
        heliodon_fs::read_to_string(file, heliodon_fs::MAX_TEXT_BYTES).map_err(input_error)?;
    let spectrum = SampledSpectrum::from_csv(&text)
        .map_err(|e| input_error(format!("{}: {e}", file.display())))?;
    report(&spectrum, &file.display().to_string(), json)
}

/// Prints normalised XYZ (Y = 1), xy, linear sRGB of the normalised XYZ, and the absolute
/// XYZ (683 lm/W × ∫ S x̄ dλ: cd/m² if S is a spectral radiance in W·m⁻²·sr⁻¹·nm⁻¹).
fn report(spectrum: &SampledSpectrum, what: &str, json: bool) -> anyhow::Result<()> {
    let normalised = spectrum_to_xyz_normalised(spectrum).map_err(input_error)?;
    let absolute = spectrum_to_xyz_absolute(spectrum);
    let chroma = normalised.chromaticity().ok_or_else(|| {
        input_error(format!(
            "{what}: the spectrum has no chromaticity (X+Y+Z = 0)"
        ))
    })?;
    let rgb = xyz_to_linear_srgb(normalised);
    if json {
        print_json(&json!({
            "X": normalised.x, "Y": normalised.y, "Z": normalised.z,
            "x": chroma.x, "y": chroma.y,
            "rgb": rgb,
            "absolute": xyz_json(absolute),
            "normalisation": "X, Y, Z and rgb are scaled so that Y = 1; absolute is 683 lm/W × ∫ S(λ) x̄(λ) dλ (CIE 1931 2°)",
        }))
    } else {
        println!("{what}");
        println!(
            "  XYZ (Y = 1)  {:.6} {:.6} {:.6}",
            normalised.x, normalised.y, normalised.z
        );
        println!("  xy           {:.6} {:.6}", chroma.x, chroma.y);
        println!("  linear sRGB  {:.6} {:.6} {:.6}", rgb[0], rgb[1], rgb[2]);
        println!(
            "  absolute XYZ {:.6e} {:.6e} {:.6e}",
            absolute.x, absolute.y, absolute.z
        );
        Ok(())
    }
}

fn xyz_json(xyz: Xyz) -> serde_json::Value {
    json!({ "X": xyz.x, "Y": xyz.y, "Z": xyz.z })
}
