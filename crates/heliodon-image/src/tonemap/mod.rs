//! Tone mapping: scene-referred linear Rec.709 RGB in, display-referred, transfer-encoded
//! values in [0, 1] out, ready for [`crate::write_png`].
//!
//! One file per operator, each a [`ToneMapper`], named after its authors and year where
//! there is a paper; [`Operator`] gathers them behind one name for the command line
//! (via [`std::str::FromStr`] or [`Operator::from_name_and_params`]), the colour-science
//! method-table pattern. A new operator is a file, an [`Operator`] arm and its name.
//!
//! | name | operator | acts on | source |
//! | --- | --- | --- | --- |
//! | `linear` | [`Linear::FULL_RANGE`] | luminance | lecture, "Tone reproduction", left |
//! | `linear-lower-0.1` | [`Linear::LOWER_0_1_PERCENT`] | luminance | lecture, "Tone reproduction", middle |
//! | `scale-gamma` | [`ScaleGamma`] | each channel | lecture, "Tone mapping" |
//! | `exponential` | [`Exponential`] | each channel | lecture, Ferschin's exponential mapping |
//! | `ward1997` | [`Ward1997`] | luminance | Ward Larson, Rushmeier & Piatko 1997 |
//! | `reinhard2002` | [`Reinhard2002`] | luminance | Reinhard, Stark, Shirley & Ferwerda 2002, eq. 1–4 |
//! | `reinhard2002-local` | [`Reinhard2002Local`] | luminance | Reinhard et al. 2002, eq. 5–9 |
//! | `reinhard-devlin2005` | [`ReinhardDevlin2005`] | each channel | Reinhard & Devlin 2005 |
//! | `drago2003` | [`Drago2003`] | luminance | Drago, Myszkowski, Annen & Chiba 2003 |
//! | `aces` | [`Aces`] | each channel | Hill's fit of the ACES RRT + sRGB ODT; Narkowicz 2016 |
//! | `pbr-neutral` | [`PbrNeutral`] | each channel | Khronos PBR Neutral, 2024 |
//! | `agx` | [`Agx`] | each channel | Sobotka's AgX, Wrensch's minimal approximation |
//!
//! Common rules:
//!
//! - Non-finite (NaN, ±∞) and negative input samples count as 0; every output sample lies
//!   in [0, 1].
//! - The operators that act on luminance `L = 0.2126 R + 0.7152 G + 0.0722 B` (Rec. 709
//!   `Y`, [`heliodon_color::rgb::luminance_f32`]) keep chromaticity: each channel becomes
//!   `C_out = (C_in / L_in)^s · L_out` with the saturation exponent `s` (`saturation`,
//!   default 1, which keeps the chromaticity exactly; the usual practice since Schlick
//!   1994), is clipped to [0, 1] and then sRGB-encoded
//!   (IEC 61966-2-1, [`heliodon_color::transfer::srgb_encode_f32`]) once.
//! - The per-channel curves say in their documentation which display encoding they
//!   include: [`ScaleGamma`] and [`Exponential`] carry the lecture's own `1/γ` and no sRGB
//!   curve; [`Agx`]'s base-contrast curve produces encoded values itself; the others
//!   produce linear display values that are sRGB-encoded once.
//! - Exposure: [`ToneMapper::with_exposure`] multiplies the input by `2^EV` first, for
//!   any operator (the CLI's `--exposure EV`).

mod aces;
mod agx;
mod drago2003;
mod exponential;
mod gaussian;
mod linear;
mod pbr_neutral;
mod reinhard2002;
mod reinhard_devlin2005;
mod scale_gamma;
mod ward1997;

pub use aces::{Aces, AcesVariant};
pub use agx::Agx;
pub use drago2003::Drago2003;
pub use exponential::Exponential;
pub use linear::Linear;
pub use pbr_neutral::PbrNeutral;
pub use reinhard2002::{Reinhard2002, Reinhard2002Local};
pub use reinhard_devlin2005::ReinhardDevlin2005;
pub use scale_gamma::ScaleGamma;
pub use ward1997::{Ward1997, WardCeiling};

use heliodon_color::rgb::luminance_f32;
use heliodon_color::transfer::srgb_encode_f32;
use rayon::prelude::*;

use crate::buffer::{RgbImage, RGB_CHANNELS};
use crate::error::ImageError;

/// A tone-mapping operator.
pub trait ToneMapper {
    /// Maps a scene-referred linear image (any positive unit, e.g. W·m⁻²·sr⁻¹) to
    /// display-referred values in [0, 1], already transfer-encoded for display: write
    /// them with [`crate::write_png`], without a further transfer function.
    fn map(&self, image: &RgbImage) -> RgbImage;

    /// This operator applied after multiplying the input by `2^ev` (exposure in stops).
    fn with_exposure(self, ev: f32) -> Exposure<Self>
    where
        Self: Sized,
    {
        Exposure { ev, inner: self }
    }
}

/// An operator applied to the input multiplied by `2^ev` ([`ToneMapper::with_exposure`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exposure<M> {
    /// Exposure in stops (EV); the input is multiplied by `2^ev`. A non-finite `ev`
    /// counts as 0.
    pub ev: f32,
    /// The operator that maps the exposed image.
    pub inner: M,
}

impl<M: ToneMapper> ToneMapper for Exposure<M> {
    fn map(&self, image: &RgbImage) -> RgbImage {
        let gain = if self.ev.is_finite() {
            self.ev.exp2()
        } else {
            1.0
        };
        let mut exposed = image.clone();
        exposed
            .data_mut()
            .par_chunks_mut(ROW_CHUNK)
            .for_each(|chunk| chunk.iter_mut().for_each(|v| *v = sanitize(*v) * gain));
        self.inner.map(&exposed)
    }
}

/// Samples per parallel work item in the flat (row-independent) passes.
const ROW_CHUNK: usize = 3 * 4096;

/// The input rule of every operator: non-finite and negative samples count as 0.
pub(crate) fn sanitize(v: f32) -> f32 {
    if v > 0.0 && v.is_finite() {
        v
    } else {
        0.0
    }
}

/// Clamps a display value to [0, 1]; NaN gives 0.
pub(crate) fn clamp_unit(v: f32) -> f32 {
    if v > 0.0 {
        v.min(1.0)
    } else {
        0.0
    }
}

/// Intervals of the sRGB encoding table of [`encode_srgb`] on the linear value in [0, 1].
const SRGB_TABLE_STEPS: usize = 4096;

/// `srgb_encode_f32(i / 4096)` for `i = 0..=4096`, the last entry exactly 1.
fn srgb_table() -> &'static [f32; SRGB_TABLE_STEPS + 1] {
    static TABLE: std::sync::OnceLock<[f32; SRGB_TABLE_STEPS + 1]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = [0.0f32; SRGB_TABLE_STEPS + 1];
        for (i, v) in t.iter_mut().enumerate() {
            *v = srgb_encode_f32(i as f32 / SRGB_TABLE_STEPS as f32);
        }
        t[SRGB_TABLE_STEPS] = 1.0;
        t
    })
}

/// [`clamp_unit`] then the sRGB encoding (IEC 61966-2-1, `1.055 V^(1/2.4) − 0.055`
/// above the knee `V = 0.0031308`, `12.92 V` below): the last step of the operators whose
/// curve gives linear display values.
///
/// Evaluated by linear interpolation in a 4097-entry table of the exact curve on a uniform
/// grid of step `h = 1/4096`: exact on the linear segment, and elsewhere the interpolation
/// error `h² |f''| / 8` is largest just above the knee, `≈ 2 · 10⁻⁵` (tested below against
/// the `powf` curve), far below half an 8-bit step (`1/510`). 0 maps to 0 and 1 exactly to 1.
pub(crate) fn encode_srgb(v: f32) -> f32 {
    let v = clamp_unit(v);
    let table = srgb_table();
    let x = v * SRGB_TABLE_STEPS as f32;
    // `v` is in [0, 1], so `x` in [0, 4096]; the index stays below the last entry.
    let i = (x as usize).min(SRGB_TABLE_STEPS - 1);
    let f = x - i as f32;
    table[i] + f * (table[i + 1] - table[i])
}

/// A smooth curve `f` tabulated on positive `x` with 128 cells per octave, the cell found
/// from the bits of the f32 `x` (exponent and top 7 mantissa bits) and `f` interpolated
/// linearly inside the cell, where `x` itself is linear in the low 16 mantissa bits. For a
/// cell of width `Δx = x/128` the interpolation error is `Δx² |f''(x)| / 8
/// = x² |f''(x)| / 131072`, i.e. a relative error near 10⁻⁵ for curves like logarithms and
/// powers (`x² f''` of the order of `f`). Outside the tabulated range `[lo, hi)` (and for 0,
/// subnormal or non-finite `x`) `f` itself is evaluated, so `f(hi)` is exact.
pub(crate) struct LogTable<F> {
    f: F,
    first: u32,
    hi: f32,
    values: Vec<f32>,
}

/// Octaves a [`LogTable`] covers at most (below them `f` is evaluated directly).
const LOG_TABLE_OCTAVES: u32 = 48;

impl<F: Fn(f32) -> f32> LogTable<F> {
    /// Tabulates `f` on `[lo, hi]` (at most the [`LOG_TABLE_OCTAVES`] octaves below `hi`).
    pub(crate) fn new(f: F, lo: f32, hi: f32) -> Self {
        if !(hi.is_normal() && hi > 0.0) {
            return Self {
                f,
                first: 0,
                hi: 0.0,
                values: Vec::new(),
            };
        }
        let lo = lo
            .max(hi * (-(LOG_TABLE_OCTAVES as f32)).exp2())
            .max(f32::MIN_POSITIVE);
        let (first, last) = (lo.to_bits() >> 16, (hi.to_bits() >> 16) + 1);
        let values = (first..=last).map(|k| f(f32::from_bits(k << 16))).collect();
        Self {
            f,
            first,
            hi,
            values,
        }
    }

    /// `f(x)`, from the table where it covers `x`.
    pub(crate) fn eval(&self, x: f32) -> f32 {
        let bits = x.to_bits();
        let k = (bits >> 16).wrapping_sub(self.first) as usize;
        if x > 0.0 && x < self.hi && k + 1 < self.values.len() {
            let frac = (bits & 0xffff) as f32 * (1.0 / 65536.0);
            let (a, b) = (self.values[k], self.values[k + 1]);
            a + frac * (b - a)
        } else {
            (self.f)(x)
        }
    }
}

/// Rec. 709 luminance `Y` of every pixel (image units), after [`sanitize`].
pub(crate) fn luminances(image: &RgbImage) -> Vec<f32> {
    image
        .data()
        .par_chunks(RGB_CHANNELS)
        .map(|p| luminance_f32([sanitize(p[0]), sanitize(p[1]), sanitize(p[2])]))
        .collect()
}

/// Statistics of a luminance buffer: minimum and maximum over all pixels, log-average over
/// the lit ones.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LuminanceStats {
    /// Smallest luminance.
    pub min: f32,
    /// Largest luminance.
    pub max: f32,
    /// `exp(mean(ln(δ + L)))` over the pixels with `L > 0` (Reinhard et al. 2002, eq. 1,
    /// metered on the non-black pixels): black pixels, e.g. the ground under a rendered
    /// sky dome, would otherwise each add `ln δ` (−13.8 for δ = 10⁻⁶) and drag the key down
    /// by orders of magnitude, so that the lit half blows out. `δ` when no pixel is lit.
    pub log_average: f32,
}

/// Minimum, maximum and log-average (with offset `delta`, over the pixels with `L > 0`) of
/// `lum`; 0, 0, `delta` when empty.
pub(crate) fn luminance_stats(lum: &[f32], delta: f32) -> LuminanceStats {
    // `ln` in f32 per sample (relative error ~1e-7), summed in f32 over blocks of 64 and
    // the block sums in f64, so that the rounding of the sum stays far below f32's.
    let (min, max, log_sum, lit) = lum
        .par_chunks(ROW_CHUNK)
        .map(|chunk| {
            let (mut lo, mut hi, mut sum, mut lit) = (f32::INFINITY, 0.0f32, 0.0f64, 0usize);
            for block in chunk.chunks(64) {
                let mut part = 0.0f32;
                for &l in block {
                    lo = lo.min(l);
                    hi = hi.max(l);
                    if l > 0.0 {
                        part += (delta + l).ln();
                        lit += 1;
                    }
                }
                sum += f64::from(part);
            }
            (lo, hi, sum, lit)
        })
        .reduce(
            || (f32::INFINITY, 0.0, 0.0, 0),
            |a, b| (a.0.min(b.0), a.1.max(b.1), a.2 + b.2, a.3 + b.3),
        );
    if lum.is_empty() {
        return LuminanceStats {
            min: 0.0,
            max: 0.0,
            log_average: delta,
        };
    }
    LuminanceStats {
        min,
        max,
        log_average: if lit == 0 {
            delta
        } else {
            (log_sum / lit as f64).exp() as f32
        },
    }
}

/// Applies a luminance curve keeping chromaticity: pixel `i` with input luminance
/// `lum[i]` gets `C_out = (C_in / L_in)^s · L_out` per channel with
/// `L_out = curve(i, L_in)` (linear display luminance, 1 = white), then each channel is
/// clipped to [0, 1] and passed through `encode`. Black pixels stay black. Rows in parallel.
pub(crate) fn map_luminance(
    image: &RgbImage,
    lum: &[f32],
    saturation: f32,
    curve: impl Fn(usize, f32) -> f32 + Sync,
    encode: impl Fn(f32) -> f32 + Sync,
) -> RgbImage {
    let width = image.width() as usize;
    let stride = (width * RGB_CHANNELS).max(1);
    // A fresh output written once (no copy of the input first).
    let mut out = RgbImage::new(image.width(), image.height());
    out.data_mut()
        .par_chunks_mut(stride)
        .zip(image.data().par_chunks(stride))
        .enumerate()
        .for_each(|(y, (row, src))| {
            for (x, (pixel, input)) in row
                .chunks_exact_mut(RGB_CHANNELS)
                .zip(src.chunks_exact(RGB_CHANNELS))
                .enumerate()
            {
                let i = y * width + x;
                let l_in = lum[i];
                let l_out = curve(i, l_in);
                // One division per pixel; a subnormal `l_in` (1/l_in = ∞) divides per channel.
                let inv = if l_in > 0.0 { 1.0 / l_in } else { 0.0 };
                for (c, &v) in pixel.iter_mut().zip(input) {
                    let ratio = if inv.is_finite() {
                        sanitize(v) * inv
                    } else {
                        sanitize(v) / l_in
                    };
                    let linear = if saturation == 1.0 {
                        ratio * l_out
                    } else {
                        ratio.powf(saturation) * l_out
                    };
                    *c = encode(clamp_unit(linear));
                }
            }
        });
    out
}

/// Applies a per-pixel RGB curve to the sanitized input, rows in parallel; the curve
/// returns encoded display values, which are clamped to [0, 1].
pub(crate) fn map_pixels(
    image: &RgbImage,
    curve: impl Fn([f32; 3]) -> [f32; 3] + Sync,
) -> RgbImage {
    let mut out = image.clone();
    out.data_mut().par_chunks_mut(ROW_CHUNK).for_each(|chunk| {
        for p in chunk.chunks_exact_mut(RGB_CHANNELS) {
            let mapped = curve([sanitize(p[0]), sanitize(p[1]), sanitize(p[2])]);
            for (c, m) in p.iter_mut().zip(mapped) {
                *c = clamp_unit(m);
            }
        }
    });
    out
}

/// Applies `f` to every sample, rows in parallel.
pub(crate) fn map_samples(image: &RgbImage, f: impl Fn(f32) -> f32 + Sync) -> RgbImage {
    let mut out = image.clone();
    out.data_mut()
        .par_chunks_mut(ROW_CHUNK)
        .for_each(|chunk| chunk.iter_mut().for_each(|v| *v = f(*v)));
    out
}

/// Checks that an operator parameter is finite and positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<(), ImageError> {
    check(name, value, value > 0.0, "must be finite and > 0")
}

/// Checks a parameter: finite and `ok`, else [`ImageError::InvalidParameter`] with `reason`.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), ImageError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ImageError::InvalidParameter {
            name,
            value,
            reason,
        })
    }
}

/// Parses a parameter value given on the command line as a finite number, then checks
/// it with `ok` (the parameter's domain, described by `reason`).
pub(crate) fn parse_param(
    operator: &str,
    name: &'static str,
    value: &str,
    ok: impl Fn(f32) -> bool,
    reason: &'static str,
) -> Result<f32, ImageError> {
    let parsed: f32 = value.trim().parse().map_err(|_| ImageError::Unsupported {
        format: "tone mapping",
        reason: format!("operator {operator}: parameter {name} = {value:?} is not a number"),
    })?;
    check(name, f64::from(parsed), ok(parsed), reason)?;
    Ok(parsed)
}

/// The error for a parameter name an operator does not have.
/// Parameter names shared by the lecture's two operators, [`ScaleGamma`] and [`Exponential`].
pub(crate) const SCALE_GAMMA_PARAMS: &[&str] = &["scale", "gamma"];

/// Sets `scale` or `gamma` (both finite and > 0) of one of the lecture's two operators.
pub(crate) fn set_scale_or_gamma(
    operator: &'static str,
    scale: &mut f32,
    gamma: &mut f32,
    key: &str,
    value: &str,
) -> Result<(), ImageError> {
    let positive = |v: f32| v > 0.0;
    match key {
        "scale" => *scale = parse_param(operator, "scale", value, positive, "must be > 0")?,
        "gamma" => *gamma = parse_param(operator, "gamma", value, positive, "must be > 0")?,
        _ => return Err(unknown_param(operator, key, SCALE_GAMMA_PARAMS)),
    }
    Ok(())
}

/// A display value of the lecture's operators clipped to [0, 1]; NaN (from NaN input or
/// parameters) becomes 0.
pub(crate) fn clip_display(v: f32) -> f32 {
    if v > 0.0 {
        v.min(1.0)
    } else {
        0.0
    }
}

pub(crate) fn unknown_param(operator: &str, key: &str, known: &[&str]) -> ImageError {
    ImageError::Unsupported {
        format: "tone mapping",
        reason: format!(
            "operator {operator} has no parameter {key:?}; its parameters: {}",
            if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            }
        ),
    }
}

/// Parses the luminance-operator `saturation` exponent `s` (≥ 0).
pub(crate) fn parse_saturation(operator: &str, value: &str) -> Result<f32, ImageError> {
    parse_param(operator, "saturation", value, |v| v >= 0.0, "must be ≥ 0")
}

/// The tone-mapping operators by name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operator {
    /// Linear mapping of the whole or the lower part of the luminance range ([`Linear`]).
    Linear(Linear),
    /// Scale and gamma correct ([`ScaleGamma`]).
    ScaleGamma(ScaleGamma),
    /// Ferschin's exponential mapping ([`Exponential`]).
    Exponential(Exponential),
    /// Histogram adjustment with a visibility ceiling ([`Ward1997`]).
    Ward1997(Ward1997),
    /// Photographic tone reproduction, global ([`Reinhard2002`]).
    Reinhard2002(Reinhard2002),
    /// Photographic tone reproduction, local dodging and burning ([`Reinhard2002Local`]).
    Reinhard2002Local(Reinhard2002Local),
    /// Photoreceptor model ([`ReinhardDevlin2005`]).
    ReinhardDevlin2005(ReinhardDevlin2005),
    /// Adaptive logarithmic mapping ([`Drago2003`]).
    Drago2003(Drago2003),
    /// ACES filmic curve ([`Aces`]).
    Aces(Aces),
    /// Khronos PBR Neutral ([`PbrNeutral`]).
    PbrNeutral(PbrNeutral),
    /// AgX ([`Agx`]).
    Agx(Agx),
}

impl Operator {
    /// The names [`std::str::FromStr`] and [`Operator::from_name_and_params`] accept.
    pub const NAMES: [&'static str; 12] = [
        "linear",
        "linear-lower-0.1",
        "scale-gamma",
        "exponential",
        "ward1997",
        "reinhard2002",
        "reinhard2002-local",
        "reinhard-devlin2005",
        "drago2003",
        "aces",
        "pbr-neutral",
        "agx",
    ];

    /// The operator called `name` (case-insensitive, one of [`Operator::NAMES`]) with its
    /// default parameters.
    pub fn from_name(name: &str) -> Result<Self, ImageError> {
        Ok(match name.to_ascii_lowercase().as_str() {
            "linear" => Operator::Linear(Linear::FULL_RANGE),
            "linear-lower-0.1" => Operator::Linear(Linear::LOWER_0_1_PERCENT),
            "scale-gamma" => Operator::ScaleGamma(ScaleGamma::LECTURE),
            "exponential" => Operator::Exponential(Exponential::LECTURE),
            "ward1997" => Operator::Ward1997(Ward1997::default()),
            "reinhard2002" => Operator::Reinhard2002(Reinhard2002::default()),
            "reinhard2002-local" => Operator::Reinhard2002Local(Reinhard2002Local::default()),
            "reinhard-devlin2005" => Operator::ReinhardDevlin2005(ReinhardDevlin2005::default()),
            "drago2003" => Operator::Drago2003(Drago2003::default()),
            "aces" => Operator::Aces(Aces::default()),
            "pbr-neutral" => Operator::PbrNeutral(PbrNeutral::default()),
            "agx" => Operator::Agx(Agx),
            _ => {
                return Err(ImageError::Unsupported {
                    format: "tone mapping",
                    reason: format!("operator {name:?}; known: {}", Operator::NAMES.join(", ")),
                })
            }
        })
    }

    /// The operator called `name` with its defaults, then each `(key, value)` of
    /// `params` set in order (the CLI's `--param key=value`), e.g.
    /// `Operator::from_name_and_params("reinhard2002", &[("key", "0.36")])`. An unknown
    /// name or key, a value that is not a number or one outside the parameter's domain
    /// is an error that names it.
    pub fn from_name_and_params(name: &str, params: &[(&str, &str)]) -> Result<Self, ImageError> {
        let mut op = Operator::from_name(name)?;
        for (key, value) in params {
            op.set_param(key, value)?;
        }
        Ok(op)
    }

    /// The name of this operator's family in [`Operator::NAMES`] (both linear mappings
    /// are `"linear"` with different `fraction`s).
    pub fn name(&self) -> &'static str {
        match self {
            Operator::Linear(_) => "linear",
            Operator::ScaleGamma(_) => "scale-gamma",
            Operator::Exponential(_) => "exponential",
            Operator::Ward1997(_) => "ward1997",
            Operator::Reinhard2002(_) => "reinhard2002",
            Operator::Reinhard2002Local(_) => "reinhard2002-local",
            Operator::ReinhardDevlin2005(_) => "reinhard-devlin2005",
            Operator::Drago2003(_) => "drago2003",
            Operator::Aces(_) => "aces",
            Operator::PbrNeutral(_) => "pbr-neutral",
            Operator::Agx(_) => "agx",
        }
    }

    /// The parameter names [`Operator::set_param`] accepts for this operator.
    pub fn param_names(&self) -> &'static [&'static str] {
        match self {
            Operator::Linear(_) => Linear::PARAMS,
            Operator::ScaleGamma(_) => ScaleGamma::PARAMS,
            Operator::Exponential(_) => Exponential::PARAMS,
            Operator::Ward1997(_) => Ward1997::PARAMS,
            Operator::Reinhard2002(_) => Reinhard2002::PARAMS,
            Operator::Reinhard2002Local(_) => Reinhard2002Local::PARAMS,
            Operator::ReinhardDevlin2005(_) => ReinhardDevlin2005::PARAMS,
            Operator::Drago2003(_) => Drago2003::PARAMS,
            Operator::Aces(_) => Aces::PARAMS,
            Operator::PbrNeutral(_) => PbrNeutral::PARAMS,
            Operator::Agx(_) => &[],
        }
    }

    /// Sets one parameter from its command-line text (`key` case-sensitive, as listed
    /// by [`Operator::param_names`]).
    pub fn set_param(&mut self, key: &str, value: &str) -> Result<(), ImageError> {
        let name = self.name();
        match self {
            Operator::Linear(op) => op.set_param(key, value),
            Operator::ScaleGamma(op) => op.set_param(key, value),
            Operator::Exponential(op) => op.set_param(key, value),
            Operator::Ward1997(op) => op.set_param(key, value),
            Operator::Reinhard2002(op) => op.set_param(key, value),
            Operator::Reinhard2002Local(op) => op.set_param(key, value),
            Operator::ReinhardDevlin2005(op) => op.set_param(key, value),
            Operator::Drago2003(op) => op.set_param(key, value),
            Operator::Aces(op) => op.set_param(key, value),
            Operator::PbrNeutral(op) => op.set_param(key, value),
            Operator::Agx(_) => Err(unknown_param(name, key, &[])),
        }
    }
}

impl std::str::FromStr for Operator {
    type Err = ImageError;

    /// [`Operator::from_name`]: one of [`Operator::NAMES`] (case-insensitive) with its
    /// defaults.
    fn from_str(name: &str) -> Result<Self, ImageError> {
        Operator::from_name(name)
    }
}

impl ToneMapper for Operator {
    fn map(&self, image: &RgbImage) -> RgbImage {
        match self {
            Operator::Linear(op) => op.map(image),
            Operator::ScaleGamma(op) => op.map(image),
            Operator::Exponential(op) => op.map(image),
            Operator::Ward1997(op) => op.map(image),
            Operator::Reinhard2002(op) => op.map(image),
            Operator::Reinhard2002Local(op) => op.map(image),
            Operator::ReinhardDevlin2005(op) => op.map(image),
            Operator::Drago2003(op) => op.map(image),
            Operator::Aces(op) => op.map(image),
            Operator::PbrNeutral(op) => op.map(image),
            Operator::Agx(op) => op.map(image),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn log_table_matches_its_curve() {
        // ln(1 + x) and x^0.2345 (the shapes of Drago's mapping) against the libm values.
        let ln1p = LogTable::new(|x: f32| x.ln_1p(), 1e-6, 1e4);
        let pow = LogTable::new(|x: f32| x.powf(0.2345), 1e-6, 1.0);
        let mut x = 1.3e-6f32;
        while x < 1e4 {
            let exact = f64::from(x).ln_1p();
            let rel = (f64::from(ln1p.eval(x)) - exact).abs() / exact;
            assert!(rel < 2e-5, "ln_1p({x}): {rel}");
            if x <= 1.0 {
                let exact = f64::from(x).powf(0.2345);
                let rel = (f64::from(pow.eval(x)) - exact).abs() / exact;
                assert!(rel < 2e-5, "pow({x}): {rel}");
            }
            x *= 1.0137;
        }
        // Outside the table and at 0 the curve itself is evaluated.
        assert_eq!(ln1p.eval(0.0), 0.0);
        assert_eq!(ln1p.eval(1e-9), 1e-9f32.ln_1p());
        assert_eq!(ln1p.eval(1e6), 1e6f32.ln_1p());
    }

    #[test]
    fn srgb_table_matches_the_exact_curve() {
        // Reference: the closed form of IEC 61966-2-1 in f64 (heliodon_color::transfer).
        let mut worst = 0.0f64;
        for k in 0..=200_000u32 {
            let v = k as f32 / 200_000.0;
            let exact = heliodon_color::transfer::srgb_encode(f64::from(v));
            worst = worst.max((f64::from(encode_srgb(v)) - exact).abs());
        }
        assert!(worst < 3e-5, "largest error {worst}");
        assert_eq!(encode_srgb(1.0), 1.0);
        assert_eq!(encode_srgb(0.0), 0.0);
        assert_eq!(encode_srgb(f32::NAN), 0.0);
        assert_eq!(encode_srgb(7.0), 1.0);
        // The linear segment is exact: 12.92 · 0.001.
        assert!((encode_srgb(0.001) - 0.01292).abs() < 1e-7);
    }

    /// A small image with a wide luminance range, coloured pixels, a black pixel and bad
    /// samples (NaN, −1, +∞), for the properties every operator must have.
    pub(crate) fn test_image() -> RgbImage {
        let mut data = Vec::new();
        for i in 0..30 {
            let l = 10f32.powf(-3.0 + 0.25 * i as f32);
            let (r, g, b) = match i % 3 {
                0 => (l, l, l),
                1 => (1.5 * l, 0.8 * l, 0.3 * l),
                _ => (0.2 * l, 0.6 * l, 1.9 * l),
            };
            data.extend_from_slice(&[r, g, b]);
        }
        data.extend_from_slice(&[0.0, 0.0, 0.0, f32::NAN, -1.0, f32::INFINITY]);
        RgbImage::from_vec(8, 4, data).unwrap()
    }

    /// A grey ramp: pixel `i` has RGB `(v_i, v_i, v_i)` with `v_i` rising geometrically.
    pub(crate) fn grey_ramp(n: u32) -> RgbImage {
        let data = (0..n)
            .flat_map(|i| {
                let v = 10f32.powf(-2.0 + 5.0 * i as f32 / (n - 1) as f32);
                [v, v, v]
            })
            .collect();
        RgbImage::from_vec(n, 1, data).unwrap()
    }

    /// Every operator: output in [0, 1], finite; bad input samples map like 0;
    /// non-decreasing along a grey ramp.
    #[test]
    fn all_operators_bounded_sanitized_and_monotone() {
        let image = test_image();
        let ramp = grey_ramp(64);
        for name in Operator::NAMES {
            let op: Operator = name.parse().unwrap();
            let out = op.map(&image);
            assert_eq!((out.width(), out.height()), (8, 4));
            for v in out.data() {
                assert!((0.0..=1.0).contains(v), "{name}: {v}");
            }
            // The black pixel and the one made of NaN, −1 and +∞ map to the same output.
            assert_eq!(out.get(6, 3), out.get(7, 3), "{name}");
            let mapped = op.map(&ramp).into_vec();
            // The local operator (dodging and burning) is, by design, not a monotone
            // function of luminance across the image; the others are.
            if name == "reinhard2002-local" {
                assert!(mapped[mapped.len() - 2] > mapped[1], "{name} is flat");
                continue;
            }
            for w in mapped.chunks_exact(3).collect::<Vec<_>>().windows(2) {
                assert!(
                    w[1][1] >= w[0][1] - 1e-6,
                    "{name}: {:?} then {:?}",
                    w[0],
                    w[1]
                );
            }
            assert!(mapped[mapped.len() - 2] > mapped[1], "{name} is flat");
        }
    }

    /// The log-average meters the lit pixels: black ones change nothing (Reinhard 2002
    /// eq. 1 over the non-black pixels; with δ = 0 the geometric mean of 1, 4 is 2).
    #[test]
    fn log_average_ignores_black_pixels() {
        let stats = luminance_stats(&[0.0, 1.0, 0.0, 4.0, 0.0], 0.0);
        assert!(
            (stats.log_average - 2.0).abs() < 1e-6,
            "{}",
            stats.log_average
        );
        assert_eq!((stats.min, stats.max), (0.0, 4.0));
        assert_eq!(luminance_stats(&[0.0; 4], 1e-6).log_average, 1e-6);
    }

    /// A sky whose lower half is black (a rendered dome, nothing below the horizon) maps,
    /// with the default operator, its upper half exactly as the sky alone: before the
    /// metering on lit pixels, the black half took the key from ≈ 1 to ≈ 10⁻³ and every
    /// sky pixel came out white.
    #[test]
    fn black_ground_does_not_blow_out_the_sky() {
        let (w, h) = (16, 8);
        let sky_value = |x: u32, y: u32| 0.5 + 0.1 * x as f32 + 0.2 * y as f32;
        let mut half = RgbImage::new(w, h);
        let mut sky = RgbImage::new(w, h / 2);
        for y in 0..h / 2 {
            for x in 0..w {
                let v = sky_value(x, y);
                half.set(x, y, [v, v, 1.2 * v]);
                sky.set(x, y, [v, v, 1.2 * v]);
            }
        }
        let op: Operator = "reinhard2002".parse().unwrap();
        let (mapped_half, mapped_sky) = (op.map(&half), op.map(&sky));
        for y in 0..h / 2 {
            for x in 0..w {
                assert_eq!(mapped_half.get(x, y), mapped_sky.get(x, y), "({x}, {y})");
            }
        }
        assert_eq!(mapped_half.get(3, h - 1), [0.0; 3]);
        // Not blown out: the sky's darkest pixel is mid-grey, far from white.
        let darkest = mapped_half.get(0, 0)[1];
        assert!((0.2..0.8).contains(&darkest), "{darkest}");
    }

    #[test]
    fn operators_by_name() {
        assert_eq!(
            "scale-gamma".parse::<Operator>().unwrap(),
            Operator::ScaleGamma(ScaleGamma::LECTURE)
        );
        assert_eq!(
            "Exponential".parse::<Operator>().unwrap(),
            Operator::Exponential(Exponential::LECTURE)
        );
        assert_eq!(
            "linear-lower-0.1".parse::<Operator>().unwrap(),
            Operator::Linear(Linear::LOWER_0_1_PERCENT)
        );
        for name in Operator::NAMES {
            let op: Operator = name.parse().unwrap();
            // Both linear variants share the family name "linear".
            assert!(name.starts_with(op.name()), "{name} vs {}", op.name());
        }
        let err = "reinhard".parse::<Operator>().unwrap_err();
        assert!(err.to_string().contains("scale-gamma"), "{err}");
        assert!(err.to_string().contains("reinhard2002-local"), "{err}");
    }

    #[test]
    fn parameters_from_strings() {
        let op = Operator::from_name_and_params("reinhard2002", &[("key", "0.36")]).unwrap();
        assert_eq!(
            op,
            Operator::Reinhard2002(Reinhard2002 {
                key: 0.36,
                ..Reinhard2002::default()
            })
        );
        let op = Operator::from_name_and_params("aces", &[("variant", "narkowicz")]).unwrap();
        assert_eq!(
            op,
            Operator::Aces(Aces {
                variant: AcesVariant::Narkowicz2016
            })
        );
        // Every listed parameter of every operator is accepted with a sensible value.
        for name in Operator::NAMES {
            let op: Operator = name.parse().unwrap();
            for key in op.param_names() {
                let value = match *key {
                    "variant" => "hill",
                    "ceiling" => "linear",
                    "scales" | "bins" => "4",
                    "ld_max" => "200",
                    "gamma" => "2.2",
                    _ => "0.5",
                };
                Operator::from_name_and_params(name, &[(key, value)])
                    .unwrap_or_else(|e| panic!("{name} {key}: {e}"));
            }
        }
    }

    #[test]
    fn parameter_errors_name_the_key_and_value() {
        let err = Operator::from_name_and_params("reinhard2002", &[("kee", "0.36")]).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("kee") && text.contains("key"), "{text}");
        let err = Operator::from_name_and_params("drago2003", &[("bias", "abc")]).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("bias") && text.contains("abc"), "{text}");
        let err = Operator::from_name_and_params("drago2003", &[("bias", "1.5")]).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("bias") && text.contains("1.5"), "{text}");
        let err = Operator::from_name_and_params("ward1997", &[("ld_max", "NaN")]).unwrap_err();
        assert!(err.to_string().contains("ld_max"), "{err}");
        let err = Operator::from_name_and_params("agx", &[("gamma", "2")]).unwrap_err();
        assert!(err.to_string().contains("gamma"), "{err}");
        let err = Operator::from_name_and_params("aces", &[("variant", "x")]).unwrap_err();
        assert!(err.to_string().contains("hill"), "{err}");
        assert!(Operator::from_name_and_params("nope", &[]).is_err());
    }

    #[test]
    fn exposure_scales_the_input_by_powers_of_two() {
        let image = RgbImage::from_vec(2, 1, vec![0.5, 0.25, 0.125, -1.0, f32::NAN, 1.0]).unwrap();
        let doubled = RgbImage::from_vec(2, 1, vec![1.0, 0.5, 0.25, 0.0, 0.0, 2.0]).unwrap();
        let op = ScaleGamma::new(0.4, 1.0).unwrap();
        assert_eq!(op.with_exposure(1.0).map(&image), op.map(&doubled));
        let op: Operator = "aces".parse().unwrap();
        assert_eq!(op.with_exposure(1.0).map(&image), op.map(&doubled));
        assert_eq!(op.with_exposure(0.0).map(&image), op.map(&image));
    }

    #[test]
    fn operator_dispatches() {
        let image = RgbImage::from_vec(1, 1, vec![10.0, 1.0, 0.0]).unwrap();
        let op = Operator::ScaleGamma(ScaleGamma::LECTURE);
        assert_eq!(op.map(&image), ScaleGamma::LECTURE.map(&image));
        let op = Operator::Exponential(Exponential::LECTURE);
        assert_eq!(op.map(&image), Exponential::LECTURE.map(&image));
        let op = Operator::Agx(Agx);
        assert_eq!(op.map(&image), Agx.map(&image));
    }

    /// The luminance operators keep each pixel's chromaticity (with `s = 1`): the
    /// decoded output channels keep the input's ratios wherever nothing is clipped.
    #[test]
    fn luminance_operators_keep_chromaticity() {
        use heliodon_color::transfer::srgb_decode_f32;
        let image = RgbImage::from_vec(3, 1, vec![0.3, 0.2, 0.1, 2.0, 3.0, 4.0, 0.01, 0.02, 0.005])
            .unwrap();
        for name in [
            "linear",
            "reinhard2002",
            "reinhard2002-local",
            "drago2003",
            "ward1997",
        ] {
            let op: Operator = name.parse().unwrap();
            let out = op.map(&image);
            for x in 0..3 {
                let input = image.get(x, 0);
                let o = out.get(x, 0).map(srgb_decode_f32);
                if o.iter().any(|&v| v >= 1.0 - 1e-6 || v <= 0.0) {
                    continue;
                }
                for c in 0..3 {
                    let expect = input[c] / input[0] * o[0];
                    assert!(
                        (o[c] - expect).abs() < 2e-3 * o[c].max(1e-3),
                        "{name} {x} {c}"
                    );
                }
            }
        }
    }

    #[test]
    fn saturation_exponent() {
        // s = 0: every channel equals L_out, a grey pixel.
        let image = RgbImage::from_vec(1, 1, vec![0.3, 0.2, 0.1]).unwrap();
        let lum = luminances(&image);
        let out = map_luminance(&image, &lum, 0.0, |_, _| 0.5, |v| v);
        assert_eq!(out.into_vec(), vec![0.5, 0.5, 0.5]);
        // s = 2: C = (C/L)² L_out; L = 0.2126·0.3 + 0.7152·0.2 + 0.0722·0.1 = 0.21404.
        let out = map_luminance(&image, &lum, 2.0, |_, _| 0.1, |v| v).into_vec();
        let expect = (0.3f32 / 0.21404).powi(2) * 0.1;
        assert!((out[0] - expect).abs() < 1e-5, "{} vs {expect}", out[0]);
    }
}
