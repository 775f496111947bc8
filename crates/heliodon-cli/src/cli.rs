//! Command-line definitions: every flag, its unit, its default. Angles are in degrees here
//! and converted to radians before they reach a library.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// heliodon: a physically based sun, sky and image-based-lighting toolkit.
///
/// Units: radiance W·m⁻²·sr⁻¹ (linear Rec.709), luminance cd/m², illuminance lux, angles in
/// degrees, longitudes east-positive, times RFC 3339 with a UTC offset. See docs/conventions.md.
#[derive(Debug, Parser)]
#[command(name = "heliodon", version, about, long_about = None)]
pub struct Cli {
    /// Memory budget for one job, MiB (film, meshes, BVH, merge samples, sky renders, tone
    /// mapping); a job estimated to need more is refused before it allocates. Default 4096,
    /// or $HELIODON_MAX_MEMORY_MIB.
    #[arg(long, global = true)]
    pub max_memory_mib: Option<u64>,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The top-level commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Colour science: XYZ, chromaticity and linear sRGB of spectra.
    #[command(subcommand)]
    Color(ColorCommand),
    /// Where the sun is, and how much light reaches the ground from it.
    Sun(SunArgs),
    /// Sky models: evaluate one direction, or render the sky dome as an image.
    #[command(subcommand)]
    Sky(SkyCommand),
    /// Convert an image between formats (.hdr .exr .pfm .png .tif .jpg).
    Convert(ConvertArgs),
    /// Describe an image: size, format, header, luminance range, NaN/Inf counts.
    Info(InfoArgs),
    /// Tone map an HDR image to PNG (or a contact sheet of every operator).
    Tonemap(TonemapArgs),
    /// Render a scene file (TOML): one image, or a sequence through a day.
    Render(RenderArgs),
    /// Merge bracketed exposures into an HDR image, recovering the camera response.
    Merge(MergeArgs),
    /// Environment maps: convert between projections, find the sun.
    #[command(subcommand)]
    Envmap(EnvmapCommand),
    /// The interactive heliodon: render a scene progressively in a local web page.
    View(crate::cmd::view::ViewArgs),
}

/// `heliodon envmap …`
#[derive(Debug, Subcommand)]
pub enum EnvmapCommand {
    /// Convert between latlong, angular (light probe), mirrorball, cross (cube) and fisheye.
    Convert(EnvmapConvertArgs),
    /// Find the sun in a panorama: direction, solid angle, irradiance.
    Sun(EnvmapSunArgs),
}

/// `heliodon envmap convert`
#[derive(Debug, Args)]
pub struct EnvmapConvertArgs {
    /// Input environment map.
    pub input: PathBuf,
    /// Output image.
    pub output: PathBuf,
    /// Projection of the input: latlong, angular, mirrorball, cross, fisheye.
    #[arg(long, default_value = "latlong")]
    pub from: String,
    /// Projection of the output.
    #[arg(long)]
    pub to: String,
    /// Output width in pixels (height follows from the projection).
    #[arg(long, default_value_t = 1024)]
    pub width: u32,
    /// Turn the map about the up axis, degrees (positive turns North towards East).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub rotate: f64,
    /// Decoder limits.
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// `heliodon envmap sun`
#[derive(Debug, Args)]
pub struct EnvmapSunArgs {
    /// Input environment map.
    pub input: PathBuf,
    /// Projection of the input.
    #[arg(long, default_value = "latlong")]
    pub projection: String,
    /// Also write the map with the sun removed (its power moved into the reported disk light).
    #[arg(long)]
    pub split: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Decoder limits.
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// Camera response recovery.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ResponseMethod {
    /// Debevec & Malik 1997 (least squares with smoothness λ).
    Debevec,
    /// Robertson, Borman & Stevenson 2003 (iterative maximum likelihood), started from the
    /// Debevec curve.
    Robertson,
    /// A linear response (raw or linear input): no recovery.
    Linear,
}

/// Merge average.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MergeDomainArg {
    /// Weighted mean of f⁻¹(Z)/Δt (the lecture).
    Linear,
    /// Weighted mean of g(Z) − ln Δt (Debevec & Malik eq. 6).
    Log,
}

/// `heliodon merge`
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The bracket: 8-bit PNG, JPEG or TIFF files of one scene at different exposures.
    #[arg(required = true, num_args = 2..)]
    pub images: Vec<PathBuf>,
    /// Output HDR image (.exr, .hdr, .pfm): relative radiance.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Exposure times in seconds, one per image, comma-separated (fractions allowed:
    /// 1/1000,1/250,...). Default: read from EXIF (time × ISO/100 / N²).
    #[arg(long, value_delimiter = ',')]
    pub times: Option<Vec<String>>,
    /// Response recovery.
    #[arg(long, value_enum, default_value_t = ResponseMethod::Debevec)]
    pub method: ResponseMethod,
    /// Reuse a response curve (CSV z,r,g,b as written by --save-response) instead of
    /// recovering one.
    #[arg(long)]
    pub response: Option<PathBuf>,
    /// Write the recovered response curve as CSV.
    #[arg(long)]
    pub save_response: Option<PathBuf>,
    /// Write a plot of the response curve (PNG).
    #[arg(long)]
    pub plot_response: Option<PathBuf>,
    /// Debevec smoothness λ (20: the measured optimum on 7-exposure brackets; see
    /// bench/README.md).
    #[arg(long, default_value_t = 20.0)]
    pub lambda: f64,
    /// Pixels sampled for Debevec's system.
    #[arg(long, default_value_t = 4096)]
    pub samples: usize,
    /// Merge average (log: Debevec & Malik eq. 6, measurably more accurate than linear).
    #[arg(long, value_enum, default_value_t = MergeDomainArg::Log)]
    pub domain: MergeDomainArg,
    /// Align hand-held brackets first (Ward 2003 median threshold bitmaps, translation).
    #[arg(long)]
    pub align: bool,
    /// Leave out, per pixel, exposures inconsistent with the reference (moving objects).
    #[arg(long)]
    pub ghosts: bool,
    /// Also write Mertens et al. 2007 exposure fusion (an LDR result, no HDR) to this PNG.
    #[arg(long)]
    pub fusion: Option<PathBuf>,
    /// Write the per-pixel mask (red: saturated everywhere, blue: black everywhere, green:
    /// ghost) as PNG.
    #[arg(long)]
    pub mask: Option<PathBuf>,
    /// Print a JSON report.
    #[arg(long)]
    pub json: bool,
    /// Decoder limits.
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// Holdout shading on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HoldoutArg {
    /// Differential rendering (Debevec 1998): background + (with objects − without).
    Differential,
    /// The lecture's L_N: background × fraction of unblocked light samples.
    Lecture,
}

/// How a sequence is exposed on the command line (`[tonemap] exposure_mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExposureModeArg {
    /// One camera exposure for every frame (metered once on the frame with the highest sun,
    /// or --ev100): morning and evening come out darker than noon.
    Sequence,
    /// Each frame metered on itself.
    PerFrame,
}

/// `heliodon render`
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file (TOML); paths inside are relative to it.
    pub scene: PathBuf,
    /// Frames of an [animation] to render, A..B (inclusive, 0-based) or a single N.
    #[arg(long, value_name = "A..B")]
    pub frame_range: Option<String>,
    /// Deprecated spelling of --frame-range (--frames is a count elsewhere).
    #[arg(long, hide = true)]
    pub frames: Option<String>,
    /// Render only shard I of N of the frames (0-based), for a farm; default from
    /// JOB_COMPLETION_INDEX/JOB_COMPLETION_COUNT (Kubernetes Indexed Job) or
    /// SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT (SLURM array). A shard writes frames only;
    /// --assemble makes the sheet, animation and MP4.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Make the contact sheet, animation and MP4 from the frames on disk (rendering nothing).
    #[arg(long)]
    pub assemble: bool,
    /// Samples per pixel (overrides [film].spp); with --adaptive, the most a pixel takes.
    #[arg(long)]
    pub spp: Option<u32>,
    /// Denoise each frame with its albedo, normal and depth layers (also [film].denoise).
    #[arg(long)]
    pub denoise: bool,
    /// Adaptive sampling: a pixel stops once the standard error of its mean luminance is at
    /// most REL_ERROR of the mean, e.g. 0.01 (overrides [film].adaptive_error).
    #[arg(long, value_name = "REL_ERROR")]
    pub adaptive: Option<f64>,
    /// Spread the samples by noise: --spp is the mean a pixel takes (at least a quarter of it,
    /// at most four times), the noisier pixels taking more in proportion to their noise,
    /// which gives the least image error for the samples (also [film].spread; not with
    /// --adaptive).
    #[arg(long)]
    pub spread: bool,
    /// Paths each camera sample continues from the surface it hits, e.g. 4: the camera ray
    /// and its light samples are shared, each path draws its own bounce (overrides
    /// [film].splits, default 1). Lowers the error for the time where the light bounced
    /// off other surfaces is most of the noise (open scenes under a sun).
    #[arg(long, value_name = "N")]
    pub splits: Option<u32>,
    /// Light samples at the surface a camera ray hits, e.g. 2: each light (sun, sky or map,
    /// one lamp) is sampled N times there (overrides [film].light_samples, default 1). Lowers
    /// the error for the time where direct light through partial shadow is most of the noise.
    #[arg(long, value_name = "N")]
    pub light_samples: Option<u32>,
    /// How a shading point chooses among the lamps and emissive shapes: power or nearby
    /// (power over squared distance; overrides [film].light_sampler, default nearby).
    #[arg(long, value_name = "NAME")]
    pub light_sampler: Option<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Random seed (overrides [film].seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Quick look: a quarter of the pixels and 4 samples per pixel (one path and one light
    /// sample each), written beside the real frames (`<stem>_preview…`), never over them.
    #[arg(long)]
    pub preview: bool,
    /// Re-render frames even when they are up to date (by default a frame is re-rendered
    /// exactly when its scene, inputs, options or heliodon version changed).
    #[arg(long, alias = "overwrite")]
    pub force: bool,
    /// Output instead of [film].output (may lie anywhere).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Create every missing folder of the output (without it, only the last level).
    #[arg(long)]
    pub mkdir: bool,
    /// Exposure of a sequence (overrides [tonemap].exposure_mode).
    #[arg(long, value_enum)]
    pub exposure_mode: Option<ExposureModeArg>,
    /// Camera exposure of a sequence in EV at ISO 100 instead of metering (overrides
    /// [tonemap].ev100).
    #[arg(long, allow_hyphen_values = true)]
    pub ev100: Option<f64>,
    /// Turn multiple importance sampling off (light sampling only), to compare.
    #[arg(long)]
    pub no_mis: bool,
    /// Holdout shading.
    #[arg(long, value_enum, default_value_t = HoldoutArg::Differential)]
    pub holdout: HoldoutArg,
    /// Light diffuse surfaces by the lecture's environment estimator with N directions
    /// instead of importance sampling, to show the difference.
    #[arg(long, value_name = "N")]
    pub lecture_estimator: Option<u32>,
    /// Start shadow rays at the hit point instead of Hanika's displaced shading point, to show
    /// the shadow-terminator artefact the fix removes.
    #[arg(long)]
    pub no_terminator_fix: bool,
    /// Print a JSON report of what was rendered.
    #[arg(long)]
    pub json: bool,
}

/// Bounds on what a decoder may allocate.
#[derive(Debug, Args)]
pub struct LimitArgs {
    /// Largest image buffer a decoder may allocate, in MiB.
    #[arg(long, default_value_t = 2048)]
    pub max_alloc_mib: u64,
}

/// `heliodon convert`
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// Input image.
    pub input: PathBuf,
    /// Output image; the format follows the extension.
    pub output: PathBuf,
    /// Decode Radiance RGBE with the plain m/256·2^(E−128) rule (OpenCV, stb_image) instead of
    /// Radiance's (m + 0.5)/256·2^(E−128).
    #[arg(long)]
    pub plain_rgbe: bool,
    /// Decoder limits.
    #[command(flatten)]
    pub limits: LimitArgs,
    /// Writer options.
    #[command(flatten)]
    pub write: WriteArgs,
}

/// How images are encoded (`heliodon_image::WriteOptions::set`; the keywords of Python's
/// `heliodon.image.write`); each applies only to its format.
#[derive(Debug, Args)]
pub struct WriteArgs {
    /// .exr compression: none, rle, zip or piz (all lossless) [default: zip].
    #[arg(long)]
    pub exr_compression: Option<String>,
    /// .exr pixel type: float (32-bit) or half (16-bit) [default: float].
    #[arg(long)]
    pub exr_pixel_type: Option<String>,
    /// .png bits per channel: 8 or 16 [default: 8].
    #[arg(long)]
    pub png_bit_depth: Option<String>,
    /// .jpg quality, 1–100 [default: 90].
    #[arg(long)]
    pub jpeg_quality: Option<String>,
}

impl WriteArgs {
    /// The flags given, as `(name, value)` for `WriteOptions::set`.
    pub fn chosen(&self) -> Vec<(&'static str, &str)> {
        [
            ("exr_compression", &self.exr_compression),
            ("exr_pixel_type", &self.exr_pixel_type),
            ("png_bit_depth", &self.png_bit_depth),
            ("jpeg_quality", &self.jpeg_quality),
        ]
        .into_iter()
        .filter_map(|(name, value)| value.as_deref().map(|v| (name, v)))
        .collect()
    }
}

/// `heliodon info`
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Image file.
    pub file: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Decoder limits.
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// How a tone mapper is chosen on the command line.
#[derive(Debug, Args)]
pub struct ToneMapChoice {
    /// Operator: linear, linear-lower-0.1, scale-gamma, exponential, ward1997, reinhard2002,
    /// reinhard2002-local, reinhard-devlin2005, drago2003, aces, pbr-neutral, agx.
    #[arg(long = "operator", default_value = "reinhard2002")]
    pub operator: String,
    /// An operator parameter, KEY=VALUE (repeatable), e.g. --param key=0.36.
    #[arg(long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// Exposure adjustment in EV (stops) before tone mapping.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
}

/// `heliodon tonemap`
#[derive(Debug, Args)]
pub struct TonemapArgs {
    /// Input HDR image.
    pub input: PathBuf,
    /// Output PNG (8-bit sRGB; .tif for 16-bit, .jpg).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Operator, parameters and exposure.
    #[command(flatten)]
    pub tonemap: ToneMapChoice,
    /// Write a labelled contact sheet of every operator instead of one image.
    #[arg(long)]
    pub all: bool,
    /// Tile width of the --all contact sheet, px (the input is downsampled to it).
    #[arg(long, default_value_t = 384)]
    pub tile_width: u32,
    /// Decoder limits.
    #[command(flatten)]
    pub limits: LimitArgs,
    /// Writer options.
    #[command(flatten)]
    pub write: WriteArgs,
}

/// `heliodon color …`
#[derive(Debug, Subcommand)]
pub enum ColorCommand {
    /// XYZ, xy and linear sRGB of a black body (Planck's law).
    Blackbody {
        /// Temperature in kelvin.
        #[arg(allow_hyphen_values = true)]
        kelvin: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// XYZ, xy and linear sRGB of a spectrum read from a CSV file (wavelength_nm,value).
    Spectrum {
        /// CSV file: two columns, wavelength in nm and value; an optional header line.
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Which sun-position algorithm to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AlgorithmArg {
    /// NREL Solar Position Algorithm (Reda & Andreas 2004), ±0.0003°.
    Spa,
    /// The lecture's formulas (Preetham et al. 1999 App. A.6).
    Lecture,
}

/// `heliodon sun …`: a position (with place and time) or a subcommand.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SunArgs {
    /// A sun path diagram instead of a single position.
    #[command(subcommand)]
    pub command: Option<SunCommand>,
    /// The position's inputs.
    #[command(flatten)]
    pub position: SunPositionArgs,
}

/// Inputs of a single sun position.
#[derive(Debug, Args)]
pub struct SunPositionArgs {
    /// Latitude in degrees, north-positive, [−90, 90].
    #[arg(long, allow_hyphen_values = true)]
    pub lat: Option<f64>,
    /// Longitude in degrees, east-positive, [−180, 180].
    #[arg(long, allow_hyphen_values = true)]
    pub lon: Option<f64>,
    /// Civil time with UTC offset, RFC 3339 (e.g. 2026-06-21T12:00:00+02:00).
    #[arg(long)]
    pub time: Option<String>,
    /// Ordinal day of the year J in [1, 366] (lecture algorithm, with --solar-time).
    #[arg(long)]
    pub day: Option<u32>,
    /// Solar time in hours [0, 24) (lecture algorithm, with --day).
    #[arg(long)]
    pub solar_time: Option<f64>,
    /// Observer elevation above sea level in metres.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub elevation: f64,
    /// Air pressure in hPa (for refraction).
    #[arg(long, default_value_t = 1013.25)]
    pub pressure: f64,
    /// Air temperature in °C (for refraction).
    #[arg(long, default_value_t = 15.0, allow_hyphen_values = true)]
    pub temperature: f64,
    /// ΔT = TT − UT1 in seconds; default: estimated for the date (Espenak & Meeus polynomials).
    #[arg(long, allow_hyphen_values = true)]
    pub delta_t: Option<f64>,
    /// Position algorithm.
    #[arg(long, value_enum, default_value_t = AlgorithmArg::Spa)]
    pub algorithm: AlgorithmArg,
    /// Turbidity for the direct sun's illuminance and RGB irradiance, seen through the
    /// atmosphere of --sun-model.
    #[arg(long)]
    pub turbidity: Option<f64>,
    /// The model whose atmosphere attenuates the sun (with --turbidity): preetham, hosek or
    /// atmosphere.
    #[arg(long, default_value = "preetham")]
    pub sun_model: String,
    /// The scene's angle with South in degrees (lecture's "orientation"), for scene_direction.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub orientation: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `heliodon sun <subcommand>`
#[derive(Debug, Subcommand)]
pub enum SunCommand {
    /// A sun path diagram (elevation against azimuth through the solstices, equinoxes and each hour).
    Path(SunPathArgs),
    /// The lecture's exercise: the Sun as a diffuse emitter → radiance, solid angle, irradiance.
    Emitter(EmitterArgs),
    /// Sunrise, sunset, solar noon and the civil, nautical and astronomical twilights of a
    /// date (NREL SPA positions; sunrise and sunset by the upper limb on the refracted
    /// horizon, the centre at −0.8333°).
    Times(SunTimesArgs),
}

/// `heliodon sun times`
#[derive(Debug, Args)]
pub struct SunTimesArgs {
    /// Latitude in degrees, north-positive.
    #[arg(long, allow_hyphen_values = true)]
    pub lat: f64,
    /// Longitude in degrees, east-positive.
    #[arg(long, allow_hyphen_values = true)]
    pub lon: f64,
    /// The date, YYYY-MM-DD, on the local clock.
    #[arg(long)]
    pub date: String,
    /// UTC offset of the local clock, e.g. +02:00; default: round(lon / 15°) hours.
    #[arg(long, allow_hyphen_values = true)]
    pub utc_offset: Option<String>,
    /// Observer elevation above sea level in metres.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub elevation: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `heliodon sun path`
#[derive(Debug, Args)]
pub struct SunPathArgs {
    /// Latitude in degrees, north-positive.
    #[arg(long, allow_hyphen_values = true)]
    pub lat: f64,
    /// Longitude in degrees, east-positive.
    #[arg(long, allow_hyphen_values = true)]
    pub lon: f64,
    /// Year.
    #[arg(long)]
    pub year: i32,
    /// UTC offset of the clock times on the hour lines, e.g. +01:00; default: the longitude's
    /// nominal zone, round(lon / 15°) hours.
    #[arg(long, allow_hyphen_values = true)]
    pub utc_offset: Option<String>,
    /// Position algorithm.
    #[arg(long, value_enum, default_value_t = AlgorithmArg::Spa)]
    pub algorithm: AlgorithmArg,
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1200)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 700)]
    pub height: u32,
}

/// `heliodon sun emitter`
#[derive(Debug, Args)]
pub struct EmitterArgs {
    /// Total radiated power of the Sun in W.
    #[arg(long, default_value_t = 3.91e26)]
    pub power: f64,
    /// Surface area of the Sun in m².
    #[arg(long, default_value_t = 6.07e18)]
    pub area: f64,
    /// Sun–Earth distance in m.
    #[arg(long, default_value_t = 1.5e11)]
    pub distance: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `heliodon sky …`
#[derive(Debug, Subcommand)]
pub enum SkyCommand {
    /// Sky radiance, luminance and chromaticity in one direction.
    Eval(SkyEvalArgs),
    /// Render the sky dome to an image (or a sequence through a day with a contact sheet).
    Render(SkyRenderArgs),
    /// Compare sky models side by side: a contact sheet with one row per model and one
    /// column per sun position, and a table of luminances, chromaticities and illuminances.
    Compare(SkyCompareArgs),
}

/// Sky model and atmosphere.
#[derive(Debug, Args)]
pub struct SkyModelArgs {
    /// Sky model.
    #[arg(long, default_value = "preetham")]
    pub model: String,
    /// Turbidity (Preetham: [1.7, 10]; Hosek–Wilkie: [1, 10]; 2 very clear, 3 clear, 6 hazy;
    /// default 3).
    #[arg(long)]
    pub turbidity: Option<f64>,
    /// Lambertian ground albedo in [0, 1] (Hosek–Wilkie and the atmosphere; Preetham has none);
    /// the scene's `[sky] ground_albedo`.
    #[arg(
        long = "ground-albedo",
        visible_alias = "albedo",
        default_value_t = 0.2
    )]
    pub albedo: f64,
    /// The physical atmosphere's own parameters.
    #[command(flatten)]
    pub atmosphere: AtmosphereArgs,
}

/// Parameters only the physical atmosphere (`--model atmosphere`) has; each overrides what
/// the turbidity implies.
#[derive(Debug, Args, Default, Clone)]
pub struct AtmosphereArgs {
    /// Aerosol optical depth at 550 nm (instead of the turbidity's); the scene's
    /// `[sky] aerosol_optical_depth`.
    #[arg(long = "aerosol-optical-depth", visible_alias = "aod")]
    pub aod: Option<f64>,
    /// Horizontal visibility in km, [1, 300], for every model instead of --turbidity and
    /// --aod (Koschmieder; docs/sky.md, "One haze vocabulary").
    #[arg(
        long = "visibility-km",
        visible_alias = "visibility",
        value_name = "KM"
    )]
    pub visibility: Option<f64>,
    /// Linke turbidity at air mass 2, [2, 10], for every model instead of --turbidity and
    /// --aod (Ineichen 2008, with 1.4 cm of water).
    #[arg(long = "linke-turbidity", visible_alias = "linke", value_name = "T_L")]
    pub linke: Option<f64>,
    /// OPAC aerosol type of the atmosphere: continental, urban, maritime or desert (its
    /// single-scattering albedo, phase function and Ångström exponent).
    #[arg(long)]
    pub aerosol: Option<String>,
    /// Ångström exponent α of the aerosol optical depth, τ(λ) = τ₅₅₀ (λ/550 nm)^−α; the
    /// scene's `[sky] angstrom_exponent`.
    #[arg(long = "angstrom-exponent", visible_alias = "angstrom")]
    pub angstrom: Option<f64>,
    /// Total ozone column in Dobson units (default 300); the scene's `[sky] ozone_du`.
    #[arg(long = "ozone-du", visible_alias = "ozone")]
    pub ozone: Option<f64>,
    /// Observer altitude above the ground in metres (default 0); the scene's
    /// `[sky] observer_altitude_m`.
    #[arg(long = "observer-altitude", visible_alias = "altitude")]
    pub altitude: Option<f64>,
    /// Precipitable water (the water vapour column) in cm, [0, 10] (default 1.42, ASTM
    /// G173): the 690–830 nm water bands; the scene's `[sky] precipitable_water_cm`.
    #[arg(
        long = "precipitable-water-cm",
        visible_alias = "water",
        value_name = "CM",
        allow_hyphen_values = true
    )]
    pub precipitable_water: Option<f64>,
    /// Spectral albedo of the ground: grass (Feister & Grewe 1995) or grey (the grey
    /// --ground-albedo, the default); the scene's `[sky] ground_spectrum`.
    #[arg(long = "ground-spectrum", value_name = "NAME")]
    pub ground_spectrum: Option<String>,
}

/// A place on Earth and a day there, for sequences through a day.
#[derive(Debug, Args)]
pub struct PlaceDayArgs {
    /// Latitude in degrees, north-positive.
    #[arg(long, allow_hyphen_values = true)]
    pub lat: Option<f64>,
    /// Longitude in degrees, east-positive.
    #[arg(long, allow_hyphen_values = true)]
    pub lon: Option<f64>,
    /// A date (YYYY-MM-DD) for a sequence of --frames moments through that day.
    #[arg(long)]
    pub date: Option<String>,
    /// UTC offset of --date's clock, e.g. +02:00; default: round(lon / 15°) hours.
    #[arg(long, allow_hyphen_values = true)]
    pub utc_offset: Option<String>,
    /// Position algorithm for place and time.
    #[arg(long, value_enum, default_value_t = AlgorithmArg::Spa)]
    pub algorithm: AlgorithmArg,
}

/// `heliodon sky compare`
#[derive(Debug, Args)]
pub struct SkyCompareArgs {
    /// Models to compare, comma-separated, one row each.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "preetham,hosek,atmosphere"
    )]
    pub models: Vec<String>,
    /// Turbidity shared by the models (each refuses values outside its own range).
    #[arg(long, default_value_t = 3.0)]
    pub turbidity: f64,
    /// Lambertian ground albedo in [0, 1] (Preetham has no ground term); the scene's
    /// `[sky] ground_albedo`.
    #[arg(
        long = "ground-albedo",
        visible_alias = "albedo",
        default_value_t = 0.2
    )]
    pub albedo: f64,
    /// The physical atmosphere's own parameters (used by its row only).
    #[command(flatten)]
    pub atmosphere: AtmosphereArgs,
    /// Sun elevations in degrees, comma-separated, one column each (instead of a place and
    /// day); negative values are below the horizon.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub sun_elevations: Vec<f64>,
    /// Sun azimuth in degrees, clockwise from North, for --sun-elevations.
    #[arg(long, default_value_t = 180.0, allow_hyphen_values = true)]
    pub sun_azimuth: f64,
    /// Place and day.
    #[command(flatten)]
    pub place: PlaceDayArgs,
    /// Number of columns through the day (with --date).
    #[arg(long, default_value_t = 8)]
    pub frames: u32,
    /// With --date, the day runs while the sun's centre is above this true elevation in
    /// degrees, [−18, 0]: 0 from sunrise to sunset (the upper limb on the refracted horizon),
    /// −6 from civil dawn to dusk; columns at the centres of equal intervals.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub lowest_elevation: f64,
    /// Projection of each tile.
    #[arg(long, value_enum, default_value_t = ProjectionArg::Fisheye)]
    pub projection: ProjectionArg,
    /// Tile width in pixels (the height follows from the projection).
    #[arg(long, default_value_t = 160)]
    pub width: u32,
    /// An extra row of images made elsewhere, NAME=PATTERN, where `{i}` in PATTERN is the
    /// column number from 0 (e.g. mitsuba=work/mitsuba_{i}.exr): linear RGB radiance in the
    /// tiles' projection and size, tone mapped with the models' rows. Give the sky without
    /// the sun: a painted sun would raise the column's exposure key, which for the models'
    /// rows is taken before their disk is added. Repeatable.
    #[arg(long = "extra", value_name = "NAME=PATTERN")]
    pub extra: Vec<String>,
    /// Exposure adjustment in EV on top of each column's automatic exposure.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f64,
    /// The contact sheet (PNG). Each column shares one exposure, so brightness differences
    /// between models show; the key is the brightest row's mean sky luminance.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write every tile as linear EXR beside the sheet (`<stem>_<model>_<column>.exr`).
    #[arg(long)]
    pub save_tiles: bool,
    /// Print the table as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `heliodon sky eval`
#[derive(Debug, Args)]
pub struct SkyEvalArgs {
    /// Model and atmosphere.
    #[command(flatten)]
    pub model: SkyModelArgs,
    /// Sun zenith angle in degrees.
    #[arg(long)]
    pub sun_zenith: f64,
    /// Sun azimuth in degrees, clockwise from North.
    #[arg(long, default_value_t = 180.0, allow_hyphen_values = true)]
    pub sun_azimuth: f64,
    /// View zenith angle in degrees.
    #[arg(long)]
    pub view_zenith: f64,
    /// View azimuth in degrees, clockwise from North.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub view_azimuth: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Projection of a rendered sky.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ProjectionArg {
    /// Latitude-longitude (equirectangular), 2:1.
    Latlong,
    /// Angular map / light probe (the lecture's formula), 1:1.
    Angular,
    /// Upper-hemisphere equidistant fisheye, North up, East left, 1:1.
    Fisheye,
}

/// `heliodon sky render`
#[derive(Debug, Args)]
pub struct SkyRenderArgs {
    /// Model and atmosphere.
    #[command(flatten)]
    pub model: SkyModelArgs,
    /// Sun zenith angle in degrees (instead of a place and time).
    #[arg(long)]
    pub sun_zenith: Option<f64>,
    /// Sun azimuth in degrees, clockwise from North.
    #[arg(long, default_value_t = 180.0, allow_hyphen_values = true)]
    pub sun_azimuth: f64,
    /// Place and day.
    #[command(flatten)]
    pub place: PlaceDayArgs,
    /// Civil time with UTC offset, RFC 3339: one frame at that time (with --lat, --lon).
    #[arg(long)]
    pub time: Option<String>,
    /// Number of frames through the day (with --date).
    #[arg(long, default_value_t = 1)]
    pub frames: u32,
    /// With --date, the day runs while the sun's centre is above this true elevation in
    /// degrees, [−18, 0]: 0 from sunrise to sunset (the upper limb on the refracted horizon),
    /// −6 from civil dawn to dusk (for a model with twilight, e.g. --model atmosphere);
    /// frames at the centres of equal intervals.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub lowest_elevation: f64,
    /// The scene's angle with South in degrees: turns the sky about the zenith.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub orientation: f64,
    /// Projection of the image.
    #[arg(long, value_enum, default_value_t = ProjectionArg::Latlong)]
    pub projection: ProjectionArg,
    /// Image width in pixels (the height follows from the projection).
    #[arg(long, default_value_t = 512)]
    pub width: u32,
    /// Leave the solar disk out of the image.
    #[arg(long)]
    pub no_sun: bool,
    /// Output: .exr or .hdr (linear RGB radiance, W·m⁻²·sr⁻¹) or .png (tone mapped). With
    /// --frames > 1 the frame number is appended to the file stem and a contact sheet
    /// `<stem>_sheet.png` is written beside the frames.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Tone mapping for PNG output and the contact sheet: scale-gamma or exponential (the
    /// lecture's, with --scale and --gamma) or any operator of `heliodon tonemap` (with --param).
    #[arg(long, default_value = "scale-gamma")]
    pub tonemap: String,
    /// Scale s of scale-gamma and exponential, per W·m⁻²·sr⁻¹ (the lecture: 0.03 for sun and sky).
    #[arg(long, default_value_t = 0.03)]
    pub scale: f64,
    /// Gamma γ of scale-gamma and exponential (the lecture: 1.8).
    #[arg(long, default_value_t = 1.8)]
    pub gamma: f64,
    /// An operator parameter, KEY=VALUE (repeatable).
    #[arg(long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// Exposure adjustment in EV (stops) before tone mapping.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
    /// Exposure of a day's frames: one camera exposure (metered on the frame with the
    /// highest sun) or each frame metered on itself. The lecture's scale-gamma and
    /// exponential mappings are a fixed exposure either way.
    #[arg(long, value_enum, default_value_t = ExposureModeArg::Sequence)]
    pub exposure_mode: ExposureModeArg,
}
