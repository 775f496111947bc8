//! The scene file: TOML, parsed into these types with unknown keys refused, so that a typo is
//! an error naming the key rather than a silently ignored setting.
//!
//! The keys of this module are a contract with users (see `docs/scene-format.md`): add keys,
//! keep these working. Units: metres, degrees, W·m⁻²·sr⁻¹ for radiance, W·m⁻² for
//! irradiance; world frame +y up, −z North, +x East. Paths are relative to the scene file.

use serde::Deserialize;

/// A whole scene file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneDescription {
    /// Scene-wide settings.
    #[serde(default)]
    pub scene: SceneSettings,
    /// The camera.
    pub camera: CameraDescription,
    /// Image size, sampling and output.
    pub film: FilmDescription,
    /// Tone mapping of PNG output.
    #[serde(default)]
    pub tonemap: ToneMapDescription,
    /// The shapes.
    #[serde(default, rename = "shape")]
    pub shapes: Vec<ShapeDescription>,
    /// The analytic sky.
    #[serde(default)]
    pub sky: SkyDescription,
    /// The sun.
    #[serde(default)]
    pub sun: Option<SunDescription>,
    /// A photographed environment (HDR panorama).
    #[serde(default)]
    pub environment: Option<EnvironmentDescription>,
    /// An image sequence through time.
    #[serde(default)]
    pub animation: Option<AnimationDescription>,
    /// Lamps: point and spot lights.
    #[serde(default, rename = "light")]
    pub lights: Vec<LightDescription>,
}

/// `[[light]]`: a lamp, `{ type = "point", position = [x, y, z], lumens = 800 }` or a spot.
/// Its brightness is photometric: `lumens` (luminous flux, lm) or `candela` (luminous
/// intensity, cd; a spot's on its axis), exactly one of the two; `color` is its linear
/// Rec.709 colour, any scale (only the chromaticity counts).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum LightDescription {
    /// An isotropic point light.
    Point {
        /// Position, m.
        position: [f32; 3],
        /// Colour (linear Rec.709).
        #[serde(default = "default_light_color")]
        color: [f32; 3],
        /// Luminous flux, lm.
        #[serde(default)]
        lumens: Option<f32>,
        /// Luminous intensity, cd.
        #[serde(default)]
        candela: Option<f32>,
    },
    /// A spot light (pbrt-v4's: full intensity inside `cone_angle_deg − cone_delta_deg`,
    /// a smooth falloff to none at `cone_angle_deg`).
    Spot {
        /// Position, m.
        position: [f32; 3],
        /// The point the spot aims at, m.
        look_at: [f32; 3],
        /// Colour (linear Rec.709).
        #[serde(default = "default_light_color")]
        color: [f32; 3],
        /// Luminous flux, lm.
        #[serde(default)]
        lumens: Option<f32>,
        /// Luminous intensity on the axis, cd.
        #[serde(default)]
        candela: Option<f32>,
        /// Half-angle of the cone, degrees, in (0, 90].
        #[serde(default = "default_cone_angle")]
        cone_angle_deg: f32,
        /// Width of the falloff inside the cone, degrees, in [0, cone_angle_deg]; unset,
        /// 5° or the whole cone if it is narrower.
        #[serde(default)]
        cone_delta_deg: Option<f32>,
    },
}

fn default_light_color() -> [f32; 3] {
    [1.0; 3]
}

fn default_cone_angle() -> f32 {
    30.0
}

/// `emission = { ... }` on a `[[shape]]` (a mesh or a plane): the surface glows like a
/// Lambertian emitter from its front face (or both), an area light. Give `radiance`
/// (W·m⁻²·sr⁻¹, linear Rec.709) or `luminance` (cd/m²) with an optional `color`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EmissionDescription {
    /// Emitted radiance, W·m⁻²·sr⁻¹.
    #[serde(default)]
    pub radiance: Option<[f32; 3]>,
    /// Emitted luminance, cd/m².
    #[serde(default)]
    pub luminance: Option<f32>,
    /// Colour with `luminance` (linear Rec.709).
    #[serde(default = "default_light_color")]
    pub color: [f32; 3],
    /// Whether both faces emit (default: the front, counter-clockwise, face only).
    #[serde(default)]
    pub two_sided: bool,
}

/// `[scene]`
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneSettings {
    /// The scene's orientation (the lecture's "angle with South", `--orientation` of
    /// `heliodon sun` and `heliodon sky render`): the angle of the scene's −z axis with
    /// North, equivalently of its +z axis with South, degrees, positive towards East; a
    /// compass azimuth φ appears in the scene at φ − orientation. Default 0.
    #[serde(default)]
    pub orientation_deg: Option<f64>,
    /// Deprecated spelling of `orientation_deg` (the same angle); still read, with a warning.
    #[serde(default)]
    pub north_deg: Option<f64>,
}

impl SceneSettings {
    /// The orientation in degrees, from `orientation_deg` or its deprecated spelling.
    pub fn orientation_deg(&self) -> f64 {
        self.orientation_deg.or(self.north_deg).unwrap_or(0.0)
    }
}

impl SceneDescription {
    /// Warnings about deprecated spellings in this file, one line each.
    pub fn deprecations(&self) -> Vec<String> {
        let mut out = Vec::new();
        match (self.scene.orientation_deg, self.scene.north_deg) {
            (Some(_), Some(_)) => out.push(
                "scene.north_deg is the deprecated spelling of scene.orientation_deg; give only orientation_deg".into(),
            ),
            (None, Some(_)) => out.push(
                "scene.north_deg is deprecated: call it scene.orientation_deg (the same angle)".into(),
            ),
            _ => {}
        }
        out
    }
}

/// `[camera]`
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraDescription {
    /// Eye position, m.
    pub position: [f32; 3],
    /// Point looked at, m.
    pub look_at: [f32; 3],
    /// Up direction.
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    /// Horizontal field of view, degrees (Mitsuba's default axis).
    #[serde(default = "default_fov")]
    pub fov_deg: f32,
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

fn default_fov() -> f32 {
    40.0
}

/// `[film]`
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FilmDescription {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel.
    #[serde(default = "default_spp")]
    pub spp: u32,
    /// Longest path, in bounces (1 = direct light only).
    #[serde(default = "default_depth")]
    pub max_depth: u32,
    /// Random seed; the image is a function of it, whatever the thread count.
    #[serde(default)]
    pub seed: u64,
    /// Output file: `.exr`, `.hdr`, `.pfm` (linear) or `.png` (tone mapped).
    pub output: String,
    /// Denoise the radiance with the albedo, normal and depth layers
    /// ([`crate::denoise::denoise`]).
    #[serde(default)]
    pub denoise: bool,
    /// Adaptive sampling: a pixel stops once the standard error of its mean luminance is
    /// at most this fraction of the mean, `spp` being the most it takes
    /// ([`crate::integrator::AdaptiveSampling`]); checked by the application layer.
    #[serde(default)]
    pub adaptive_error: Option<f64>,
    /// Spread sampling: `spp` is the mean a pixel takes, spread over the image by the
    /// pixels' noise ([`crate::integrator::render_spread`]); not with `adaptive_error`.
    #[serde(default)]
    pub spread: bool,
    /// Paths each camera sample continues from the surface it hits, sharing the camera ray
    /// and its light samples ([`crate::integrator::RenderSettings::splits`]; 1 when absent);
    /// range-checked by the application layer.
    #[serde(default = "one")]
    pub splits: u32,
    /// Light samples at the surface a camera ray hits
    /// ([`crate::integrator::RenderSettings::light_samples`]; 1 when absent); range-checked by
    /// the application layer.
    #[serde(default = "one")]
    pub light_samples: u32,
    /// Pixel reconstruction filter, one of [`crate::filter::Filter::NAMES`] (`box` when
    /// absent).
    #[serde(default)]
    pub filter: Option<String>,
    /// How a shading point chooses among the local lights, one of
    /// [`crate::lights::local::LightSampler::NAMES`] (`nearby` when absent).
    #[serde(default)]
    pub light_sampler: Option<String>,
}

/// The default of `splits` and `light_samples`: one.
fn one() -> u32 {
    1
}

fn default_spp() -> u32 {
    64
}

fn default_depth() -> u32 {
    5
}

/// `[tonemap]`
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ToneMapDescription {
    /// Operator name (see `heliodon tonemap --help`).
    #[serde(default = "default_operator")]
    pub operator: String,
    /// Exposure in EV (stops).
    #[serde(default)]
    pub exposure: f32,
    /// Operator parameters, `key = value`.
    #[serde(default)]
    pub params: toml::Table,
    /// How a sequence is exposed: `"sequence"` (default) one camera exposure for every
    /// frame, metered once on the frame with the highest sun (or set by `ev100`), so that
    /// morning and evening come out darker than noon; `"per-frame"` each frame metered on
    /// itself, as a camera on automatic would.
    #[serde(default)]
    pub exposure_mode: ExposureMode,
    /// The sequence's camera exposure, EV at ISO 100, instead of metering: the average
    /// luminance `12.5 · 2^ev100 / 100` cd/m² becomes mid grey (a reflected-light meter,
    /// ISO 2720, K = 12.5).
    #[serde(default)]
    pub ev100: Option<f64>,
}

/// How the frames of a sequence are exposed (`[tonemap] exposure_mode`, `--exposure-mode`).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum ExposureMode {
    /// One camera exposure for the whole sequence.
    #[default]
    Sequence,
    /// Each frame metered on itself.
    PerFrame,
}

fn default_operator() -> String {
    "reinhard2002".into()
}

impl ToneMapDescription {
    /// The parameters as `(key, value)` text, numbers and booleans written as TOML writes them.
    pub fn param_strings(&self) -> Vec<(String, String)> {
        self.params
            .iter()
            .map(|(k, v)| {
                let v = match v {
                    toml::Value::String(s) => s.clone(),
                    other => other.to_string(),
                };
                (k.clone(), v)
            })
            .collect()
    }
}

impl Default for ToneMapDescription {
    fn default() -> Self {
        Self {
            operator: default_operator(),
            exposure: 0.0,
            params: toml::Table::new(),
            exposure_mode: ExposureMode::default(),
            ev100: None,
        }
    }
}

/// A material, `{ type = "diffuse", reflectance = [r, g, b] }` and so on.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum MaterialDescription {
    /// Lambertian.
    Diffuse {
        /// Reflectance ρ in [0, 1]³.
        reflectance: [f32; 3],
    },
    /// Rough metal (GGX).
    Conductor {
        /// Reflectance at normal incidence in [0, 1]³.
        reflectance: [f32; 3],
        /// Perceptual roughness in [0, 1].
        #[serde(default = "default_roughness")]
        roughness: f32,
    },
    /// Smooth glass-like interface.
    Dielectric {
        /// Index of refraction.
        #[serde(default = "default_ior")]
        ior: f32,
    },
}

fn default_roughness() -> f32 {
    0.3
}

fn default_ior() -> f32 {
    1.5
}

impl Default for MaterialDescription {
    fn default() -> Self {
        MaterialDescription::Diffuse {
            reflectance: [0.5; 3],
        }
    }
}

/// How a shape is scaled: one factor or one per axis.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum ScaleDescription {
    /// The same factor on every axis.
    Uniform(f32),
    /// Per-axis factors.
    PerAxis([f32; 3]),
}

impl Default for ScaleDescription {
    fn default() -> Self {
        ScaleDescription::Uniform(1.0)
    }
}

/// `[[shape]]`
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShapeDescription {
    /// `"mesh"`, `"plane"` or `"sphere"`.
    #[serde(rename = "type")]
    pub kind: ShapeKind,
    /// Mesh file (OBJ or PLY), relative to the scene file.
    #[serde(default)]
    pub file: Option<String>,
    /// Plane size [width along x, depth along z], m; the plane is centred with normal +y.
    #[serde(default)]
    pub size: Option<[f32; 2]>,
    /// Sphere radius, m.
    #[serde(default)]
    pub radius: Option<f32>,
    /// Translation, m (applied last).
    #[serde(default)]
    pub translate: [f32; 3],
    /// Scale (applied first).
    #[serde(default)]
    pub scale: ScaleDescription,
    /// Rotation in degrees about x, then y, then z (applied after scaling).
    #[serde(default)]
    pub rotate_deg: [f32; 3],
    /// Surface material.
    #[serde(default)]
    pub material: MaterialDescription,
    /// A stand-in for something in the photographed environment: it shows the environment
    /// behind it, darkened by the synthetic objects' shadows.
    #[serde(default)]
    pub holdout: bool,
    /// Light the surface emits (an area light), if any.
    #[serde(default)]
    pub emission: Option<EmissionDescription>,
}

/// Shape kinds.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    /// A triangle mesh from a file.
    Mesh,
    /// A finite plane.
    Plane,
    /// A sphere.
    Sphere,
}

/// `[sky]`
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SkyDescription {
    /// `"preetham"`, `"hosek"`, `"atmosphere"` (the models of `heliodon sky`), `"uniform"`
    /// (a constant `radiance`) or `"none"` (no sky light).
    #[serde(default = "default_sky_model")]
    pub model: String,
    /// Preetham turbidity (analytic models; default 3).
    #[serde(default)]
    pub turbidity: Option<f64>,
    /// Horizontal visibility, km, instead of the turbidity and τ₅₅₀ (heliodon-sky's `haze`).
    #[serde(default)]
    pub visibility_km: Option<f64>,
    /// Linke turbidity at air mass 2, instead of the turbidity and τ₅₅₀.
    #[serde(default)]
    pub linke_turbidity: Option<f64>,
    /// The atmosphere model's OPAC aerosol type: continental, urban, maritime or desert.
    #[serde(default)]
    pub aerosol: Option<String>,
    /// Lambertian ground albedo the sky model assumes, in [0, 1] (Hosek–Wilkie and the
    /// atmosphere; Preetham has none). It lights the sky, not the scene's own ground.
    #[serde(default = "default_ground_albedo")]
    pub ground_albedo: f64,
    /// The atmosphere model's aerosol optical depth at 550 nm (default: from the turbidity).
    #[serde(default)]
    pub aerosol_optical_depth: Option<f64>,
    /// The atmosphere model's Ångström exponent (default: from the turbidity, 1.3).
    #[serde(default)]
    pub angstrom_exponent: Option<f64>,
    /// The atmosphere model's total ozone column, Dobson units (default 300).
    #[serde(default)]
    pub ozone_du: Option<f64>,
    /// The atmosphere model's observer altitude above the ground, m (default 0).
    #[serde(default)]
    pub observer_altitude_m: Option<f64>,
    /// The atmosphere model's precipitable water, cm, [0, 10] (default 1.42).
    #[serde(default)]
    pub precipitable_water_cm: Option<f64>,
    /// The atmosphere model's spectral ground: `grass` or `grey` (the grey `ground_albedo`,
    /// the default).
    #[serde(default)]
    pub ground_spectrum: Option<String>,
    /// Radiance of the uniform sky, W·m⁻²·sr⁻¹.
    #[serde(default)]
    pub radiance: Option<[f32; 3]>,
}

fn default_sky_model() -> String {
    "preetham".into()
}

fn default_ground_albedo() -> f64 {
    0.2
}

impl Default for SkyDescription {
    fn default() -> Self {
        Self {
            model: default_sky_model(),
            turbidity: None,
            visibility_km: None,
            linke_turbidity: None,
            aerosol: None,
            ground_albedo: default_ground_albedo(),
            aerosol_optical_depth: None,
            angstrom_exponent: None,
            ozone_du: None,
            observer_altitude_m: None,
            precipitable_water_cm: None,
            ground_spectrum: None,
            radiance: None,
        }
    }
}

/// `[sun]`: explicit angles, or a place and time (with `[animation]`, the time runs).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SunDescription {
    /// Sun zenith angle, degrees.
    #[serde(default)]
    pub zenith_deg: Option<f64>,
    /// Sun azimuth, degrees clockwise from North.
    #[serde(default)]
    pub azimuth_deg: Option<f64>,
    /// Observer latitude, degrees north-positive.
    #[serde(default)]
    pub latitude_deg: Option<f64>,
    /// Observer longitude, degrees east-positive.
    #[serde(default)]
    pub longitude_deg: Option<f64>,
    /// Civil time, RFC 3339 with UTC offset.
    #[serde(default)]
    pub time: Option<String>,
    /// Irradiance at normal incidence (RGB, W/m²), overriding the sky model's sun.
    #[serde(default)]
    pub irradiance: Option<[f32; 3]>,
    /// Whether the sun shines.
    #[serde(default = "default_true")]
    pub enabled: bool,
}

fn default_true() -> bool {
    true
}

/// `[environment]`
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDescription {
    /// HDR image file, relative to the scene file.
    pub file: String,
    /// `"latlong"`, `"angular"` or `"mirrorball"`.
    #[serde(default = "default_projection")]
    pub projection: String,
    /// Rotation about +y, degrees.
    #[serde(default)]
    pub rotation_deg: f32,
    /// Radiance scale factor.
    #[serde(default = "default_scale")]
    pub scale: f32,
}

fn default_projection() -> String {
    "latlong".into()
}

fn default_scale() -> f32 {
    1.0
}

/// `[animation]`: frames spread from `start` to `end`; the sun follows.
///
/// `start` and `end` are RFC 3339 times, or named moments of `[sun].time`'s date at the
/// `[sun]` place: `sunrise`, `sunset` (the upper limb on the refracted horizon), `solar_noon`
/// (or `noon`), `civil_dawn` (or `dawn`), `civil_dusk` (or `dusk`), `nautical_dawn`,
/// `nautical_dusk`, `astronomical_dawn`, `astronomical_dusk`. On a day without the event
/// (midnight sun, polar night) a rising event is 00:00 and a setting one 24:00, with a
/// warning. The frames sit at the centres of `frames` equal intervals of the span.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AnimationDescription {
    /// First moment.
    pub start: String,
    /// Last moment.
    pub end: String,
    /// Number of frames.
    pub frames: u32,
}

/// Parses scene TOML; errors carry toml's line, column and key, on one line.
pub fn parse(text: &str) -> Result<SceneDescription, SceneParseError> {
    toml::from_str(text).map_err(|e| SceneParseError::new(text, &e))
}

/// Largest scene file [`read`] accepts: 16 MiB (real scenes are a few kB).
pub const MAX_SCENE_BYTES: u64 = 16 << 20;

/// Reads and parses a scene file: a regular file of at most [`MAX_SCENE_BYTES`], UTF-8.
pub fn read(path: &std::path::Path) -> Result<SceneDescription, SceneFileError> {
    let text = heliodon_fs::read_to_string(path, MAX_SCENE_BYTES)?;
    Ok(parse(&text)?)
}

/// A scene file that could not be read or parsed.
#[derive(Debug, thiserror::Error)]
pub enum SceneFileError {
    /// Missing, not a regular file, too large or not UTF-8.
    #[error(transparent)]
    File(#[from] heliodon_fs::FsError),
    /// Not a valid scene.
    #[error(transparent)]
    Parse(#[from] SceneParseError),
}

/// A scene that is not valid TOML or does not match the scene keys: one line, "line L,
/// column C: what is wrong (at `excerpt`)", with toml's message and at most
/// [`SceneParseError::EXCERPT_CHARS`] characters of the offending line (toml's own report
/// is five lines and echoes the whole line, hundreds of kB for a hostile one).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.line_text())]
pub struct SceneParseError {
    /// 1-based line of the error, if toml knows it.
    pub line: Option<usize>,
    /// 1-based column (in characters), if toml knows it.
    pub column: Option<usize>,
    /// What is wrong, on one line and cut to [`SceneParseError::MESSAGE_CHARS`].
    pub message: String,
    /// Up to [`SceneParseError::EXCERPT_CHARS`] characters of the line around the column.
    pub excerpt: String,
}

impl SceneParseError {
    /// Longest excerpt of the offending line.
    pub const EXCERPT_CHARS: usize = 40;
    /// Longest message.
    pub const MESSAGE_CHARS: usize = 200;

    fn new(text: &str, err: &toml::de::Error) -> Self {
        let message = cut(
            &err.message()
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
            Self::MESSAGE_CHARS,
        );
        let Some(span) = err.span() else {
            return Self {
                line: None,
                column: None,
                message,
                excerpt: String::new(),
            };
        };
        let start = span.start.min(text.len());
        let start = (0..=start)
            .rev()
            .find(|&i| text.is_char_boundary(i))
            .unwrap_or(0);
        let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
        let line = text[..start].matches('\n').count() + 1;
        let before: Vec<char> = text[line_start..start].chars().collect();
        let column = before.len() + 1;
        // The excerpt starts a few characters before the column, so the error's place shows.
        let skip = before.len().saturating_sub(Self::EXCERPT_CHARS / 4);
        let excerpt: String = text[line_start..line_end].chars().skip(skip).collect();
        let mut excerpt = cut(excerpt.trim_end(), Self::EXCERPT_CHARS);
        if skip > 0 {
            excerpt.insert(0, '…');
        }
        Self {
            line: Some(line),
            column: Some(column),
            message,
            excerpt,
        }
    }

    fn line_text(&self) -> String {
        let place = match (self.line, self.column) {
            (Some(l), Some(c)) => format!("line {l}, column {c}: "),
            _ => String::new(),
        };
        if self.excerpt.trim().is_empty() {
            format!("{place}{}", self.message)
        } else {
            format!("{place}{} (at `{}`)", self.message, self.excerpt.trim())
        }
    }
}

/// `text` cut to `max` characters, with an ellipsis if anything was cut.
fn cut(text: &str, max: usize) -> String {
    let mut chars = text.chars();
    let head: String = chars.by_ref().take(max).collect();
    if chars.next().is_some() {
        head + "…"
    } else {
        head
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
        [camera]
        position = [0, 1, 5]
        look_at = [0, 0.5, 0]
        [film]
        width = 64
        height = 48
        output = "out.exr"
        [[shape]]
        type = "plane"
        size = [10, 10]
        material = { type = "diffuse", reflectance = [0.2, 0.6, 0.2] }
        [[shape]]
        type = "mesh"
        file = "bunny.obj"
        scale = 0.5
        rotate_deg = [0, 180, 0]
        material = { type = "conductor", reflectance = [0.9, 0.6, 0.3] }
        [sun]
        zenith_deg = 30
        azimuth_deg = 180
    "#;

    #[test]
    fn the_contract_keys_parse_with_defaults() {
        let s = parse(MINIMAL).unwrap();
        assert_eq!(s.film.spp, 64);
        assert_eq!(s.film.max_depth, 5);
        assert_eq!(s.camera.up, [0.0, 1.0, 0.0]);
        assert_eq!(s.shapes.len(), 2);
        assert_eq!(s.shapes[1].scale, ScaleDescription::Uniform(0.5));
        assert_eq!(
            s.shapes[1].material,
            MaterialDescription::Conductor {
                reflectance: [0.9, 0.6, 0.3],
                roughness: 0.3
            }
        );
        assert_eq!(s.sky.model, "preetham");
        assert_eq!(s.tonemap.exposure_mode, ExposureMode::Sequence);
        assert!(s.deprecations().is_empty());
        assert!(s.sun.unwrap().enabled);
    }

    #[test]
    fn the_old_spelling_of_the_orientation_still_reads_with_a_warning() {
        let old = parse(&format!("[scene]\nnorth_deg = 30\n{MINIMAL}")).unwrap();
        assert_eq!(old.scene.orientation_deg(), 30.0);
        assert!(old.deprecations()[0].contains("orientation_deg"));
        let new = parse(&format!("[scene]\norientation_deg = 30\n{MINIMAL}")).unwrap();
        assert_eq!(new.scene.orientation_deg(), 30.0);
        assert!(new.deprecations().is_empty());
        let mode = parse(&format!(
            "{MINIMAL}\n[tonemap]\nexposure_mode = \"per-frame\""
        ))
        .unwrap();
        assert_eq!(mode.tonemap.exposure_mode, ExposureMode::PerFrame);
    }

    #[test]
    fn typos_are_errors_that_name_the_key() {
        let bad = MINIMAL.replace("look_at", "lookat");
        let err = parse(&bad).unwrap_err().to_string();
        assert!(err.contains("lookat"), "{err}");
        let bad = MINIMAL.replace("type = \"plane\"", "type = \"plain\"");
        let err = parse(&bad).unwrap_err().to_string();
        assert!(err.contains("plain"), "{err}");
    }

    #[test]
    fn parse_errors_are_one_short_line() {
        let bad = MINIMAL.replace("width = 64", "width = \"wide\"");
        let err = parse(&bad).unwrap_err();
        let text = err.to_string();
        assert!(!text.contains('\n'), "{text}");
        assert_eq!(err.line, Some(6), "{text}");
        assert!(text.starts_with("line 6, column "), "{text}");
        // A hostile line 300 kB deep is echoed as at most 40 characters.
        let deep = format!("a = {}{}", "[".repeat(300_000), "]".repeat(300_000));
        let text = parse(&deep).unwrap_err().to_string();
        assert!(
            !text.contains('\n') && text.chars().count() < 400,
            "{}",
            text.len()
        );
    }
}
