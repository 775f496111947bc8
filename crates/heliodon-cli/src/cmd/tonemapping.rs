//! Building a tone mapper from command-line words, shared by every command that writes PNG.

use heliodon_image::tonemap::{Exposure, Operator, ToneMapper};
use heliodon_image::RgbImage;

use crate::report::{facade, input_error};

/// A chosen operator with its exposure.
pub struct ChosenToneMapper(Exposure<Operator>);

impl ChosenToneMapper {
    /// Scene-linear in, display-referred out.
    pub fn map(&self, image: &RgbImage) -> RgbImage {
        self.0.map(image)
    }
}

/// Splits `KEY=VALUE` words.
pub fn split_params(words: &[String]) -> anyhow::Result<Vec<(&str, &str)>> {
    words
        .iter()
        .map(|w| {
            w.split_once('=')
                .map(|(k, v)| (k.trim(), v.trim()))
                .ok_or_else(|| input_error(format!("--param '{w}' is not KEY=VALUE")))
        })
        .collect()
}

/// The operator `name` with `params` and an exposure in EV.
pub fn choose(
    name: &str,
    params: &[(&str, &str)],
    exposure_ev: f32,
) -> anyhow::Result<ChosenToneMapper> {
    heliodon::spec::EXPOSURE
        .check(f64::from(exposure_ev))
        .map_err(facade)?;
    let operator = Operator::from_name_and_params(name, params).map_err(input_error)?;
    Ok(ChosenToneMapper(operator.with_exposure(exposure_ev)))
}
