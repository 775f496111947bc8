//! From radiance to the PNG a person looks at: a tone-mapping operator, and the camera
//! exposure it is applied at — per frame, or one for a whole sequence.

use heliodon_color::rgb::luminance_f32;
use heliodon_image::tonemap::{Exposure, Operator, ToneMapper};
use heliodon_image::RgbImage;

use crate::error::{input, Result};
use crate::spec::EV100;

/// Luminous efficacy that turns the luminance of RGB radiance (W·m⁻²·sr⁻¹) into cd/m²
/// (docs/conventions.md), lm/W.
const LUMENS_PER_WATT: f64 = 683.0;

/// Offset δ of the log-average, image units (Reinhard et al. 2002, eq. 1; the operator's
/// own default).
const LOG_AVERAGE_DELTA: f64 = 1e-6;

/// Middle grey: the key `a` of Reinhard et al. 2002 (their "normal key"), the exposed value
/// an average luminance maps to.
const MIDDLE_GREY: f64 = 0.18;

/// What a light meter reads from an image: its luminance statistics, image units
/// (Rec. 709 `Y` of the RGB radiance).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Meter {
    /// `exp(mean(ln(δ + Y)))` (Reinhard et al. 2002, eq. 1).
    pub log_average: f64,
    /// The largest `Y`; infinite for a meter that sets no white point (EV100).
    pub max: f64,
}

impl Meter {
    /// The meter reading of `image` (non-finite and negative samples count as 0).
    pub fn of(image: &RgbImage) -> Meter {
        let clean = |v: f32| if v > 0.0 && v.is_finite() { v } else { 0.0 };
        let (mut sum, mut max, mut n) = (0.0f64, 0.0f64, 0usize);
        for p in image.data().chunks_exact(3) {
            let y = f64::from(luminance_f32([clean(p[0]), clean(p[1]), clean(p[2])]));
            sum += (LOG_AVERAGE_DELTA + y).ln();
            max = max.max(y);
            n += 1;
        }
        let log_average = if n == 0 {
            LOG_AVERAGE_DELTA
        } else {
            (sum / n as f64).exp()
        };
        Meter { log_average, max }
    }

    /// The reading a reflected-light meter set to `ev100` stands for: mid grey at the
    /// average luminance `K · 2^EV100 / 100` cd/m², K = 12.5 cd·s/m² (ISO 2720), in
    /// image units.
    pub fn from_ev100(ev100: f64) -> Result<Meter> {
        let ev100 = EV100.check(ev100)?;
        let cd_per_m2 = 12.5 * ev100.exp2() / 100.0;
        Ok(Meter {
            log_average: cd_per_m2 / LUMENS_PER_WATT,
            max: f64::INFINITY,
        })
    }

    /// The average luminance in cd/m².
    pub fn luminance_cd_m2(&self) -> f64 {
        self.log_average * LUMENS_PER_WATT
    }

    /// The camera exposure this reading sets, EV100 (the inverse of [`Meter::from_ev100`]).
    pub fn ev100(&self) -> f64 {
        (self.luminance_cd_m2() * 100.0 / 12.5).log2()
    }
}

/// A tone-mapping operator with its parameters and an exposure adjustment, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct ToneMap {
    operator: Operator,
    exposure_ev: f32,
}

impl ToneMap {
    /// The operator `name` (one of `heliodon tonemap`'s) with `params` set in order and an
    /// exposure adjustment in EV; every word is checked here.
    pub fn new(name: &str, params: &[(&str, &str)], exposure_ev: f32) -> Result<ToneMap> {
        crate::spec::EXPOSURE.check(f64::from(exposure_ev))?;
        let operator = Operator::from_name_and_params(name, params)
            .map_err(|e| input(format!("tonemap: {e}")))?;
        Ok(ToneMap {
            operator,
            exposure_ev,
        })
    }

    /// `KEY=VALUE` words split for [`ToneMap::new`].
    pub fn split_params(words: &[String]) -> Result<Vec<(&str, &str)>> {
        words
            .iter()
            .map(|w| {
                w.split_once('=')
                    .map(|(k, v)| (k.trim(), v.trim()))
                    .ok_or_else(|| input(format!("--param '{w}' is not KEY=VALUE")))
            })
            .collect()
    }

    /// The operator's name.
    pub fn name(&self) -> &'static str {
        self.operator.name()
    }

    /// Whether the operator can hold one exposure across images ([`ToneMap::at_meter`]).
    pub fn holds_exposure(&self) -> bool {
        matches!(
            self.operator,
            Operator::Reinhard2002(_)
                | Operator::Aces(_)
                | Operator::Agx(_)
                | Operator::PbrNeutral(_)
                | Operator::ScaleGamma(_)
                | Operator::Exponential(_)
        )
    }

    /// Maps an image metered on itself (the operator as `heliodon tonemap` applies it).
    pub fn map(&self, image: &RgbImage) -> RgbImage {
        self.operator.with_exposure(self.exposure_ev).map(image)
    }

    /// Maps `image` at the camera exposure set by `meter` (read from another image, or
    /// from an EV100), so that images of one sequence keep their relative brightness:
    ///
    /// * `reinhard2002`: eq. 2 scales by `a / L̄` of the meter instead of the image's own
    ///   `L̄` (the key passed to the operator becomes `a · L̄_image / L̄_meter`), and
    ///   `L_white` defaults to the meter's brightest pixel instead of the image's;
    /// * `aces`, `agx`, `pbr-neutral`: the input is scaled so the meter's log-average
    ///   lands on mid grey 0.18;
    /// * `scale-gamma`, `exponential`: their `scale` is a fixed exposure already.
    ///
    /// The other operators adapt to each image and are refused.
    pub fn map_at(&self, meter: &Meter, image: &RgbImage) -> Result<RgbImage> {
        Ok(self.at_meter(meter, image)?.map(image))
    }

    /// The exposed operator [`ToneMap::map_at`] applies.
    pub fn at_meter(&self, meter: &Meter, image: &RgbImage) -> Result<Exposure<Operator>> {
        let reference = meter.log_average.max(LOG_AVERAGE_DELTA);
        let operator = match self.operator {
            Operator::Reinhard2002(mut r) => {
                let own = Meter::of(&self.operator_input(image)).log_average;
                let gain = f64::from(self.exposure_ev).exp2();
                // The operator sees the image after the exposure adjustment; the meter's
                // reading is adjusted the same way.
                let key = f64::from(r.key) * own / (reference * gain);
                r.key = key as f32;
                if r.white.is_none() && meter.max.is_finite() {
                    r.white = Some((f64::from(key_of(&self.operator)) * meter.max / reference)
                        .max(f64::MIN_POSITIVE) as f32);
                }
                if r.white.is_none() {
                    r.white = Some(f32::MAX);
                }
                Operator::Reinhard2002(r)
            }
            Operator::Aces(_) | Operator::Agx(_) | Operator::PbrNeutral(_) => {
                let ev = f64::from(self.exposure_ev) + (MIDDLE_GREY / reference).log2();
                return Ok(self.operator.with_exposure(ev as f32));
            }
            Operator::ScaleGamma(_) | Operator::Exponential(_) => self.operator,
            _ => {
                return Err(input(format!(
                    "tonemap.operator '{}' adapts to each image, so it cannot hold one exposure over a sequence: use reinhard2002, aces, agx, pbr-neutral, scale-gamma or exponential, or exposure_mode = \"per-frame\" (--exposure-mode per-frame)",
                    self.operator.name()
                )))
            }
        };
        Ok(operator.with_exposure(self.exposure_ev))
    }

    /// The image the operator sees: after the exposure adjustment.
    fn operator_input(&self, image: &RgbImage) -> RgbImage {
        let gain = self.exposure_ev.exp2();
        let mut out = image.clone();
        out.data_mut().iter_mut().for_each(|v| {
            *v = if *v > 0.0 && v.is_finite() {
                *v * gain
            } else {
                0.0
            }
        });
        out
    }
}

/// The key `a` of a Reinhard operator as configured.
fn key_of(operator: &Operator) -> f32 {
    match operator {
        Operator::Reinhard2002(r) => r.key,
        _ => MIDDLE_GREY as f32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(value: f32) -> RgbImage {
        let mut image = RgbImage::new(8, 8);
        image.data_mut().fill(value);
        // One brighter pixel, so the white point is not the mean.
        image.data_mut()[..3].fill(value * 8.0);
        image
    }

    fn mean(image: &RgbImage) -> f64 {
        image.data().iter().map(|&v| f64::from(v)).sum::<f64>() / image.data().len() as f64
    }

    #[test]
    fn one_exposure_keeps_a_darker_image_darker() {
        let tone = ToneMap::new("reinhard2002", &[], 0.0).unwrap();
        let (noon, dusk) = (flat(10.0), flat(1.0));
        // Metered on itself, each image comes out the same.
        assert!((mean(&tone.map(&noon)) - mean(&tone.map(&dusk))).abs() < 1e-3);
        // At the noon image's meter the noon image is unchanged and dusk is darker.
        let meter = Meter::of(&noon);
        let noon_fixed = tone.map_at(&meter, &noon).unwrap();
        assert!((mean(&noon_fixed) - mean(&tone.map(&noon))).abs() < 1e-4);
        assert!(mean(&tone.map_at(&meter, &dusk).unwrap()) < 0.5 * mean(&noon_fixed));
        for name in ["aces", "agx", "pbr-neutral"] {
            let tone = ToneMap::new(name, &[], 0.0).unwrap();
            let bright = mean(&tone.map_at(&meter, &noon).unwrap());
            let dark = mean(&tone.map_at(&meter, &dusk).unwrap());
            assert!(dark < 0.6 * bright, "{name}: {dark} against {bright}");
        }
        let adaptive = ToneMap::new("drago2003", &[], 0.0).unwrap();
        let err = adaptive.map_at(&meter, &noon).unwrap_err().to_string();
        assert!(err.contains("per-frame"), "{err}");
    }

    #[test]
    fn ev100_puts_mid_grey_at_the_meter_luminance() {
        // EV100 = 12 (a sunlit overcast day): 12.5 · 4096 / 100 = 512 cd/m².
        let meter = Meter::from_ev100(12.0).unwrap();
        assert!((meter.luminance_cd_m2() - 512.0).abs() < 1e-9);
        assert!((meter.ev100() - 12.0).abs() < 1e-12);
        assert!(Meter::from_ev100(f64::NAN).is_err());
        // An image at exactly that average luminance maps to Reinhard's eq. 3 of a = 0.18.
        let mut image = RgbImage::new(4, 4);
        image.data_mut().fill((512.0 / 683.0) as f32);
        let tone = ToneMap::new("reinhard2002", &[], 0.0).unwrap();
        let out = tone.map_at(&meter, &image).unwrap();
        let expected = heliodon_color::transfer::srgb_encode_f32(0.18 / 1.18);
        assert!(
            (out.data()[0] - expected).abs() < 2e-3,
            "{} {expected}",
            out.data()[0]
        );
    }
}
