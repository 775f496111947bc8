//! From a scene description to what the integrator renders: shapes, materials, camera (built
//! once) and lights (built per frame, since the sun and sky move).

use std::path::{Path, PathBuf};

use chrono::{DateTime, FixedOffset};
use glam::{DVec3, Vec3, Vec3A};
use heliodon_envmap::environment::EnvironmentMap;
use heliodon_envmap::projection::{LatLong, ProjectionKind};
use heliodon_envmap::sampling::EnvironmentSampler;
use heliodon_envmap::sun_detect::{find_sun, split_sun, SunDetectOptions};
use heliodon_image::RgbImage;
use heliodon_sky::atmosphere::{AtmosphereOverrides, AtmosphereSky};
use heliodon_sky::haze::{
    aerosol_type, ground_spectrum, HazeNames, HazeWords, ModelHaze, DEFAULT_TURBIDITY,
};
use heliodon_sky::model::direction_from_angles;
use heliodon_sky::solar_disk::mean_angular_radius_rad;
use heliodon_sky::sun::{default_delta_t_s, position, Algorithm, Observer};
use heliodon_sky::{SkyModelKind, SkyParams};

use super::description::{
    EmissionDescription, FilmDescription, LightDescription, MaterialDescription, ScaleDescription,
    SceneDescription, ShapeDescription, ShapeKind, SkyDescription,
};
use crate::bsdf::conductor::RoughConductor;
use crate::bsdf::dielectric::SmoothDielectric;
use crate::bsdf::diffuse::Diffuse;
use crate::bsdf::Material;
use crate::camera::Camera;
use crate::filter::Filter;
use crate::geometry::{Plane, Sphere, Transform};
use crate::lights::area::AreaLight;
use crate::lights::local::{LightSampler, LocalLight, LocalLights};
use crate::lights::point::{rgb_from_candela, PointLight};
use crate::lights::spot::SpotLight;
use crate::lights::sun::solar_limb_darkening;
use crate::lights::{EnvironmentLight, SunDisk};
use crate::mesh_io::{load_mesh, MeshLimits};
use crate::{SceneGeometry, Shape};

/// Resolution of the latitude-longitude map an analytic sky is baked into for rendering:
/// the sky is smooth (the sun is a separate disk light), so 512 × 256 (0.7° pixels) loses
/// nothing visible and keeps baking per frame cheap.
const SKY_MAP_WIDTH: u32 = 512;

/// Width of the map an analytic sky is baked into for [`LightDetail::Preview`]: 64 × 32
/// (5.6° pixels) is 64 times cheaper to bake and to tabulate, and enough for a noisy
/// quarter-size first look.
const PREVIEW_SKY_MAP_WIDTH: u32 = 64;

/// How finely a frame's sky is tabulated for rendering.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LightDetail {
    /// The sky map of [`build_lights`], and the atmosphere's full sky-view table.
    #[default]
    Full,
    /// A coarse sky map and sky-view table, built in a few milliseconds: an interactive
    /// viewer's quick first look while the full lights are built (`heliodon view`). The
    /// sun disk is the same; the sky's light is only as fine as its coarser tables.
    Preview,
}

/// Every value `[sky] model` accepts.
pub const KNOWN_SKY_MODELS: &str = "preetham, hosek, atmosphere, uniform, none";

/// A scene could not be built; every message names the key and the problem.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// A value outside its range.
    #[error("{key}: {problem}")]
    Invalid {
        /// The TOML key, e.g. `shape[2].material.reflectance`.
        key: String,
        /// What is wrong.
        problem: String,
    },
    /// A mesh file could not be read.
    #[error("{key}: {}", with_path(path, source))]
    Mesh {
        /// The TOML key.
        key: String,
        /// The file.
        path: PathBuf,
        /// Why.
        source: crate::mesh_io::MeshIoError,
    },
    /// The job needs more memory than the process's budget.
    #[error(transparent)]
    Memory(#[from] heliodon_fs::MemoryError),
    /// An environment map could not be read.
    #[error("environment.file: {path}: {source}")]
    Environment {
        /// The file.
        path: PathBuf,
        /// Why.
        source: heliodon_envmap::error::EnvmapError,
    },
}

/// Largest size and distance from the origin of scene geometry, m: 10⁹ m (a million km).
/// Geometry is f32: a sphere of radius 10³⁰ m squares its radius beyond f32's range and
/// silently vanishes, so larger values are refused.
pub const MAX_EXTENT_M: f32 = 1e9;

/// Largest sun irradiance per channel, W/m²: 10⁶, about 700 times the solar constant
/// (1361 W/m², Kopp & Lean 2011). The disk's radiance E/Ω (Ω ≈ 6.8·10⁻⁵ sr) then stays
/// below [`heliodon_envmap::environment::MAX_RADIANCE`].
pub const MAX_IRRADIANCE_W_M2: f32 = 1e6;

/// Checks a colour triple given in the scene: finite, ≥ 0, ≤ `max` (`unit` names the unit).
fn check_rgb(key: &str, value: [f32; 3], max: f64, unit: &str) -> Result<(), BuildError> {
    if value
        .iter()
        .all(|c| c.is_finite() && *c >= 0.0 && f64::from(*c) <= max)
    {
        return Ok(());
    }
    Err(invalid(
        key,
        format!("{value:?} {unit}: each must be finite, in [0, {max:e}]"),
    ))
}

/// `source`'s message, preceded by `path` unless it names the file already.
fn with_path(path: &Path, source: &crate::mesh_io::MeshIoError) -> String {
    let message = source.to_string();
    let shown = path.display().to_string();
    if message.contains(&shown) {
        message
    } else {
        format!("{shown}: {message}")
    }
}

/// `[sky]`'s haze words as each model's parameters (heliodon-sky's `haze`).
fn sky_haze(sky: &SkyDescription) -> Result<ModelHaze, BuildError> {
    HazeWords {
        turbidity: sky.turbidity,
        aerosol_optical_depth: sky.aerosol_optical_depth,
        angstrom_exponent: sky.angstrom_exponent,
        visibility_km: sky.visibility_km,
        linke_turbidity: sky.linke_turbidity,
    }
    .resolve(&HazeNames {
        turbidity: "sky.turbidity",
        aerosol_optical_depth: "sky.aerosol_optical_depth",
        visibility_km: "sky.visibility_km",
        linke_turbidity: "sky.linke_turbidity",
    })
    .map_err(|e| invalid("sky", e.to_string()))
}

fn invalid(key: impl Into<String>, problem: impl Into<String>) -> BuildError {
    BuildError::Invalid {
        key: key.into(),
        problem: problem.into(),
    }
}

/// The parts of a scene that do not change from frame to frame.
pub struct StaticScene {
    /// Shapes with their BVH.
    pub geometry: SceneGeometry,
    /// Material per shape.
    pub materials: Vec<Material>,
    /// Holdout flag per shape.
    pub holdout: Vec<bool>,
    /// The camera.
    pub camera: Camera,
    /// The scene's own lights: lamps and emissive shapes (they do not move with the sun).
    pub lights: LocalLights,
}

/// The lights of one frame.
pub struct FrameLights {
    /// Environment lighting.
    pub environment: Option<EnvironmentLight>,
    /// What the camera sees behind everything (the photograph with its sun), if different.
    pub background: Option<EnvironmentLight>,
    /// The sun disk.
    pub sun: Option<SunDisk>,
    /// Sun direction in the scene frame, for reports.
    pub sun_direction: Option<Vec3A>,
}

fn material(key: &str, m: &MaterialDescription) -> Result<Material, BuildError> {
    let check01 = |what: &str, v: [f32; 3]| -> Result<Vec3A, BuildError> {
        if v.iter().all(|c| c.is_finite() && (0.0..=1.0).contains(c)) {
            Ok(Vec3A::from(v))
        } else {
            Err(invalid(
                format!("{key}.{what}"),
                format!("{v:?} is outside [0, 1]"),
            ))
        }
    };
    Ok(match m {
        MaterialDescription::Diffuse { reflectance } => Material::Diffuse(Diffuse {
            reflectance: check01("reflectance", *reflectance)?,
        }),
        MaterialDescription::Conductor {
            reflectance,
            roughness,
        } => {
            if !(0.0..=1.0).contains(roughness) {
                return Err(invalid(
                    format!("{key}.roughness"),
                    format!("{roughness} is outside [0, 1]"),
                ));
            }
            Material::Conductor(RoughConductor::new(
                check01("reflectance", *reflectance)?,
                *roughness,
            ))
        }
        MaterialDescription::Dielectric { ior } => {
            if !(ior.is_finite() && *ior >= 1.0 && *ior <= 4.0) {
                return Err(invalid(
                    format!("{key}.ior"),
                    format!("{ior} is outside [1, 4]"),
                ));
            }
            Material::Dielectric(SmoothDielectric { ior: *ior })
        }
    })
}

fn transform(key: &str, s: &ShapeDescription) -> Result<Transform, BuildError> {
    let scale = match s.scale {
        ScaleDescription::Uniform(k) => Vec3::splat(k),
        ScaleDescription::PerAxis(v) => Vec3::from(v),
    };
    if !scale.is_finite() || scale.abs().min_element() == 0.0 {
        return Err(invalid(
            format!("{key}.scale"),
            "must be finite and non-zero",
        ));
    }
    let t = Transform {
        scale,
        rotation_deg: Vec3::from(s.rotate_deg),
        translation: Vec3::from(s.translate),
    };
    if !t.rotation_deg.is_finite() || !t.translation.is_finite() {
        return Err(invalid(key, "rotate_deg and translate must be finite"));
    }
    if t.translation.abs().max_element() > MAX_EXTENT_M || scale.abs().max_element() > MAX_EXTENT_M
    {
        return Err(invalid(
            key,
            format!("translate and scale must stay within ±{MAX_EXTENT_M:e} m"),
        ));
    }
    Ok(t)
}

fn shape(key: &str, s: &ShapeDescription, base: &Path) -> Result<Shape, BuildError> {
    let t = transform(key, s)?;
    let geometry_error = |e: crate::geometry::GeometryError| invalid(key, e.to_string());
    Ok(match s.kind {
        ShapeKind::Mesh => {
            let file = s
                .file
                .as_ref()
                .ok_or_else(|| invalid(format!("{key}.file"), "a mesh needs a file"))?;
            let path = base.join(file);
            let mesh = load_mesh(&path, &mesh_limits()).map_err(|source| BuildError::Mesh {
                key: format!("{key}.file"),
                path: path.clone(),
                source,
            })?;
            Shape::Mesh(mesh.transformed(&t).map_err(geometry_error)?)
        }
        ShapeKind::Plane => {
            let size = s
                .size
                .ok_or_else(|| invalid(format!("{key}.size"), "a plane needs size = [w, d]"))?;
            if !size.iter().all(|v| v.abs() <= MAX_EXTENT_M) {
                return Err(invalid(
                    format!("{key}.size"),
                    format!("{size:?} m: each must be within {MAX_EXTENT_M:e} m"),
                ));
            }
            Shape::Mesh(
                Plane { size, transform: t }
                    .to_mesh()
                    .map_err(geometry_error)?,
            )
        }
        ShapeKind::Sphere => {
            let radius = s.radius.unwrap_or(1.0);
            if !(radius.is_finite() && radius > 0.0 && radius <= MAX_EXTENT_M) {
                return Err(invalid(
                    format!("{key}.radius"),
                    format!("{radius} m is outside (0, {MAX_EXTENT_M:e}] m"),
                ));
            }
            let sphere = Sphere::new(Vec3A::ZERO, radius).map_err(geometry_error)?;
            Shape::Sphere(sphere.transformed(&t).map_err(geometry_error)?)
        }
    })
}

/// Bytes per film pixel over a frame's life: the integrator's RGB and alpha (16 B), the
/// linear, display, alpha and shadow images written (4 × 12 B).
const FILM_BYTES_PER_PIXEL: u64 = 64;
/// Bytes per mesh triangle once built: positions, normals and indices (≈ 60 B) and its
/// share of the BVH (≈ 100 B).
const BYTES_PER_TRIANGLE: u64 = 160;

/// Mesh limits within the memory budget: the file (read whole) and the triangles built
/// from it must each fit.
fn mesh_limits() -> MeshLimits {
    let budget = heliodon_fs::memory::budget_bytes();
    let default = MeshLimits::default();
    let fit = |count: u64| usize::try_from(count).unwrap_or(usize::MAX);
    MeshLimits {
        max_file_bytes: default.max_file_bytes.min(budget),
        max_vertices: default.max_vertices.min(fit(budget / 24)),
        max_triangles: default.max_triangles.min(fit(budget / BYTES_PER_TRIANGLE)),
    }
}

/// The reconstruction filter `[film] filter` names (the box when absent).
pub fn film_filter(film: &FilmDescription) -> Result<Filter, BuildError> {
    match &film.filter {
        None => Ok(Filter::default()),
        Some(name) => Filter::from_name(name).ok_or_else(|| {
            invalid(
                "film.filter",
                format!(
                    "unknown filter {name:?} (known: {})",
                    Filter::NAMES.join(", ")
                ),
            )
        }),
    }
}

/// The light sampler of `[film] light_sampler` ([`LightSampler::NAMES`]; `nearby` when
/// absent, which serves a street of lamps better and one lamp as well as `power`).
pub fn film_light_sampler(film: &FilmDescription) -> Result<LightSampler, BuildError> {
    match &film.light_sampler {
        None => Ok(LightSampler::Nearby),
        Some(name) => LightSampler::from_name(name).ok_or_else(|| {
            invalid(
                "film.light_sampler",
                format!(
                    "unknown light sampler {name:?} (known: {})",
                    LightSampler::NAMES.join(", ")
                ),
            )
        }),
    }
}

/// Builds shapes, materials and camera. `base` is the scene file's directory.
pub fn build_static(desc: &SceneDescription, base: &Path) -> Result<StaticScene, BuildError> {
    let f = &desc.film;
    film_filter(f)?;
    let light_sampler = film_light_sampler(f)?;
    if f.width == 0 || f.height == 0 || f.width > 16384 || f.height > 16384 {
        return Err(invalid(
            "film.width/height",
            format!("{}×{} is outside [1, 16384]²", f.width, f.height),
        ));
    }
    heliodon_fs::memory::check(
        || format!("a {} × {} film", f.width, f.height),
        heliodon_fs::memory::array_bytes(
            u64::from(f.width) * u64::from(f.height),
            FILM_BYTES_PER_PIXEL,
        ),
    )?;
    let mut shapes = Vec::with_capacity(desc.shapes.len());
    let mut materials = Vec::with_capacity(desc.shapes.len());
    let mut holdout = Vec::with_capacity(desc.shapes.len());
    for (i, s) in desc.shapes.iter().enumerate() {
        let key = format!("shape[{i}]");
        shapes.push(shape(&key, s, base)?);
        materials.push(material(&format!("{key}.material"), &s.material)?);
        holdout.push(s.holdout);
    }
    let mut local = Vec::new();
    for (i, s) in desc.shapes.iter().enumerate() {
        if let Some(e) = &s.emission {
            local.push(area_light(
                &format!("shape[{i}].emission"),
                e,
                &shapes[i],
                i,
            )?);
        }
    }
    for (i, l) in desc.lights.iter().enumerate() {
        local.push(lamp(&format!("light[{i}]"), l)?);
    }
    let geometry = SceneGeometry::new(shapes).map_err(|e| invalid("shape", e.to_string()))?;
    let c = &desc.camera;
    let camera = Camera::look_at(
        Vec3A::from(c.position),
        Vec3A::from(c.look_at),
        Vec3A::from(c.up),
        c.fov_deg,
        f.width as f32 / f.height as f32,
    )
    .map_err(|e| invalid("camera", e.to_string()))?;
    Ok(StaticScene {
        geometry,
        materials,
        holdout,
        camera,
        lights: LocalLights::new(local).with_sampler(light_sampler),
    })
}

/// A colour for photometric lights: finite, ≥ 0, not black.
fn light_colour(key: &str, c: [f32; 3]) -> Result<Vec3A, BuildError> {
    let v = Vec3A::from(c);
    if !v.is_finite() || v.min_element() < 0.0 || v.max_element() <= 0.0 {
        return Err(invalid(
            format!("{key}.color"),
            format!("{c:?} must be finite, ≥ 0 and not black"),
        ));
    }
    Ok(v)
}

/// A non-negative finite photometric quantity.
fn photometric(key: &str, v: f32, unit: &str) -> Result<f32, BuildError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(key, format!("{v} {unit} must be finite and ≥ 0")))
    }
}

/// The area light of an emissive shape (shape id `id`).
fn area_light(
    key: &str,
    e: &EmissionDescription,
    shape: &Shape,
    id: usize,
) -> Result<LocalLight, BuildError> {
    let radiance = match (e.radiance, e.luminance) {
        (Some(l), None) => {
            let v = Vec3A::from(l);
            if !v.is_finite() || v.min_element() < 0.0 {
                return Err(invalid(
                    format!("{key}.radiance"),
                    format!("{l:?} must be finite and ≥ 0"),
                ));
            }
            v
        }
        (None, Some(lv)) => rgb_from_candela(
            light_colour(key, e.color)?,
            photometric(&format!("{key}.luminance"), lv, "cd/m²")?,
        ),
        _ => {
            return Err(invalid(
                key,
                "give radiance = [r, g, b] (W·m⁻²·sr⁻¹) or luminance (cd/m²), one of the two",
            ))
        }
    };
    let Shape::Mesh(mesh) = shape else {
        return Err(invalid(key, "only a mesh or a plane can emit"));
    };
    let triangles = (0..mesh.triangle_count())
        .filter_map(|t| mesh.triangle(t))
        .collect();
    let light = AreaLight::new(triangles, radiance, e.two_sided)
        .ok_or_else(|| invalid(key, "the shape has no area to emit from"))?;
    Ok(LocalLight::Area {
        light,
        shape: id as u32,
    })
}

/// A `[[light]]` lamp.
fn lamp(key: &str, l: &LightDescription) -> Result<LocalLight, BuildError> {
    let position = |p: [f32; 3]| {
        let v = Vec3A::from(p);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(invalid(format!("{key}.position"), "must be finite"))
        }
    };
    // Luminous intensity (cd) from lumens or candela, over the light's effective solid angle.
    let candela = |lumens: Option<f32>, candela: Option<f32>, omega: f32| match (lumens, candela) {
        (Some(lm), None) => Ok(photometric(&format!("{key}.lumens"), lm, "lm")? / omega),
        (None, Some(cd)) => photometric(&format!("{key}.candela"), cd, "cd"),
        _ => Err(invalid(
            key,
            "give lumens (lm) or candela (cd), one of the two",
        )),
    };
    Ok(match *l {
        LightDescription::Point {
            position: p,
            color,
            lumens,
            candela: cd,
        } => LocalLight::Point(PointLight {
            position: position(p)?,
            intensity: rgb_from_candela(
                light_colour(key, color)?,
                candela(lumens, cd, 4.0 * std::f32::consts::PI)?,
            ),
        }),
        LightDescription::Spot {
            position: p,
            look_at,
            color,
            lumens,
            candela: cd,
            cone_angle_deg,
            cone_delta_deg,
        } => {
            if !(cone_angle_deg > 0.0 && cone_angle_deg <= 90.0) {
                return Err(invalid(
                    format!("{key}.cone_angle_deg"),
                    format!("{cone_angle_deg}° is outside (0°, 90°]"),
                ));
            }
            // pbrt-v4's default falloff width, 5°, no wider than the cone.
            let cone_delta_deg = cone_delta_deg.unwrap_or(cone_angle_deg.min(5.0));
            if !(0.0..=cone_angle_deg).contains(&cone_delta_deg) {
                return Err(invalid(
                    format!("{key}.cone_delta_deg"),
                    format!("{cone_delta_deg}° is outside [0°, cone_angle_deg]"),
                ));
            }
            let from = position(p)?;
            let direction = Vec3A::from(look_at) - from;
            if !direction.is_finite() || direction.length_squared() == 0.0 {
                return Err(invalid(
                    format!("{key}.look_at"),
                    "must be finite and away from the position",
                ));
            }
            let (cone, delta) = (cone_angle_deg.to_radians(), cone_delta_deg.to_radians());
            let omega = SpotLight::effective_solid_angle(cone, delta);
            LocalLight::Spot(SpotLight::new(
                from,
                direction,
                rgb_from_candela(light_colour(key, color)?, candela(lumens, cd, omega)?),
                cone,
                delta,
            ))
        }
    })
}

/// Compass (world) direction → scene direction: the scene's −z axis points at compass
/// azimuth `orientation_deg` (clockwise from North), so a compass azimuth φ appears at φ − orientation_deg.
fn to_scene(d: DVec3, orientation_deg: f64) -> DVec3 {
    let (zenith, azimuth) = heliodon_sky::model::angles_from_direction(d);
    direction_from_angles(zenith, azimuth - orientation_deg.to_radians())
}

fn vec3a(d: DVec3) -> Vec3A {
    Vec3A::new(d.x as f32, d.y as f32, d.z as f32)
}

/// The sun's compass direction for this frame, from angles or from place and time.
fn sun_direction(
    desc: &SceneDescription,
    time: Option<DateTime<FixedOffset>>,
) -> Result<Option<DVec3>, BuildError> {
    let Some(sun) = &desc.sun else {
        return Ok(None);
    };
    if !sun.enabled {
        return Ok(None);
    }
    if let (Some(z), Some(a)) = (sun.zenith_deg, sun.azimuth_deg) {
        if !(0.0..=180.0).contains(&z) {
            return Err(invalid(
                "sun.zenith_deg",
                format!("{z}° is outside [0°, 180°]"),
            ));
        }
        if !a.is_finite() {
            return Err(invalid("sun.azimuth_deg", format!("{a}° is not finite")));
        }
        return Ok(Some(direction_from_angles(z.to_radians(), a.to_radians())));
    }
    let (Some(lat), Some(lon)) = (sun.latitude_deg, sun.longitude_deg) else {
        return Err(invalid(
            "sun",
            "give zenith_deg and azimuth_deg, or latitude_deg, longitude_deg and time",
        ));
    };
    let observer = Observer::new(lat.to_radians(), lon.to_radians())
        .map_err(|e| invalid("sun.latitude_deg/longitude_deg", e.to_string()))?;
    let time = match time {
        Some(t) => t,
        None => {
            let text = sun
                .time
                .as_ref()
                .ok_or_else(|| invalid("sun.time", "needed with latitude_deg and longitude_deg"))?;
            parse_time("sun.time", text)?
        }
    };
    let p = position(Algorithm::Spa, &observer, time, default_delta_t_s(time))
        .map_err(|e| invalid("sun", e.to_string()))?;
    Ok(Some(p.direction()))
}

/// An RFC 3339 time, or an error naming the key.
pub fn parse_time(key: &str, text: &str) -> Result<DateTime<FixedOffset>, BuildError> {
    DateTime::parse_from_rfc3339(text).map_err(|e| {
        invalid(
            key,
            format!("'{text}' is not an RFC 3339 time with offset: {e}"),
        )
    })
}

/// Builds the lights for a frame at `time` (the animation's time, or `None` for `[sun].time`).
pub fn build_lights(
    desc: &SceneDescription,
    base: &Path,
    time: Option<DateTime<FixedOffset>>,
) -> Result<FrameLights, BuildError> {
    build_lights_with(desc, base, time, LightDetail::Full)
}

/// [`build_lights`] with the sky tabulated as finely as `detail` says.
pub fn build_lights_with(
    desc: &SceneDescription,
    base: &Path,
    time: Option<DateTime<FixedOffset>>,
    detail: LightDetail,
) -> Result<FrameLights, BuildError> {
    let map_width = match detail {
        LightDetail::Full => SKY_MAP_WIDTH,
        LightDetail::Preview => PREVIEW_SKY_MAP_WIDTH,
    };
    let north = desc.scene.orientation_deg();
    if !(north.is_finite() && north.abs() <= 720.0) {
        return Err(invalid(
            "scene.orientation_deg",
            format!("{north}° is outside [-720°, 720°]"),
        ));
    }
    let sun_dir = sun_direction(desc, time)?.map(|d| to_scene(d, north));
    let irradiance_override = desc.sun.as_ref().and_then(|s| s.irradiance);
    if let Some(e) = irradiance_override {
        check_rgb("sun.irradiance", e, f64::from(MAX_IRRADIANCE_W_M2), "W/m²")?;
    }

    if let Some(env) = &desc.environment {
        let kind: ProjectionKind =
            env.projection
                .parse()
                .map_err(|e: heliodon_envmap::error::EnvmapError| {
                    invalid("environment.projection", e.to_string())
                })?;
        let path = base.join(&env.file);
        let env_err = |source| BuildError::Environment {
            path: path.clone(),
            source,
        };
        let (map, _report) = EnvironmentMap::open(&path, kind).map_err(env_err)?;
        let map = map
            .with_rotation(f64::from(env.rotation_deg).to_radians())
            .map_err(env_err)?
            .with_scale(env.scale)
            .map_err(env_err)?;
        let sun_wanted = desc.sun.as_ref().is_none_or(|s| s.enabled);
        let detected = if sun_wanted {
            find_sun(&map, &SunDetectOptions::default()).map_err(env_err)?
        } else {
            None
        };
        return Ok(match detected {
            Some(region) => {
                // Camera rays see the whole map; light sampling takes the sun out of it.
                let background = EnvironmentLight::new(EnvironmentSampler::new(map.clone()));
                let (rest, disk) = split_sun(&map, &region);
                let direction = vec3a(disk.direction);
                let radiance = Vec3A::new(
                    disk.rgb_radiance[0] as f32,
                    disk.rgb_radiance[1] as f32,
                    disk.rgb_radiance[2] as f32,
                );
                let sun = match irradiance_override {
                    Some(e) => SunDisk::from_irradiance(
                        direction,
                        disk.angular_radius_rad as f32,
                        Vec3A::from(e),
                    ),
                    None => SunDisk::new(direction, disk.angular_radius_rad as f32, radiance),
                };
                FrameLights {
                    environment: Some(EnvironmentLight::new(EnvironmentSampler::new(rest))),
                    background: Some(background),
                    sun: Some(sun),
                    sun_direction: Some(direction),
                }
            }
            None => FrameLights {
                environment: Some(EnvironmentLight::new(EnvironmentSampler::new(map))),
                background: None,
                sun: None,
                sun_direction: None,
            },
        });
    }

    let sky = &desc.sky;
    let radius = mean_angular_radius_rad();
    let (environment, model_sun) = match sky.model.to_ascii_lowercase().as_str() {
        "none" => (None, None),
        "uniform" => {
            let l = sky.radiance.ok_or_else(|| {
                invalid("sky.radiance", "a uniform sky needs radiance = [r, g, b]")
            })?;
            check_rgb(
                "sky.radiance",
                l,
                heliodon_envmap::environment::MAX_RADIANCE,
                "W·m⁻²·sr⁻¹",
            )?;
            let mut image = RgbImage::new(16, 8);
            for px in image.data_mut().chunks_exact_mut(3) {
                px.copy_from_slice(&l);
            }
            let map = EnvironmentMap::new(image, ProjectionKind::LatLong)
                .map_err(|e| invalid("sky", e.to_string()))?
                .0;
            (
                Some(EnvironmentLight::new(EnvironmentSampler::new(map))),
                None,
            )
        }
        name => {
            let kind: SkyModelKind = name.parse().map_err(|_| {
                invalid(
                    "sky.model",
                    format!("unknown sky model '{name}' (known: {KNOWN_SKY_MODELS})"),
                )
            })?;
            // An analytic sky needs a sun position even when the sun light is disabled.
            let direction = match sun_dir {
                Some(d) => d,
                None => return Err(invalid("sun", "an analytic sky needs the sun's position ([sun] with angles or place and time)")),
            };
            if !(0.0..=1.0).contains(&sky.ground_albedo) {
                return Err(invalid(
                    "sky.ground_albedo",
                    format!("{} is outside [0, 1]", sky.ground_albedo),
                ));
            }
            let haze = sky_haze(sky)?;
            let params = SkyParams {
                sun_direction: direction,
                turbidity: haze.turbidity,
                ground_albedo: sky.ground_albedo,
            };
            let aerosol_type = match &sky.aerosol {
                Some(name) => Some(
                    aerosol_type("sky.aerosol", name).map_err(|e| invalid("sky", e.to_string()))?,
                ),
                None => None,
            };
            let overrides = AtmosphereOverrides {
                aerosol_type,
                // What visibility or Linke turbidity imply reaches the atmosphere only; the
                // analytic models got it as their turbidity (an explicit τ₅₅₀ is refused).
                aerosol_optical_depth_550: if kind == SkyModelKind::Atmosphere {
                    haze.aerosol_optical_depth
                } else {
                    sky.aerosol_optical_depth
                },
                angstrom_exponent: if kind == SkyModelKind::Atmosphere {
                    haze.angstrom_exponent
                } else {
                    sky.angstrom_exponent
                },
                ozone_column_du: sky.ozone_du,
                observer_altitude_m: sky.observer_altitude_m,
                precipitable_water_cm: sky.precipitable_water_cm,
                ground_spectrum: match &sky.ground_spectrum {
                    Some(name) => Some(
                        ground_spectrum("sky.ground_spectrum", name)
                            .map_err(|e| invalid("sky", e.to_string()))?,
                    ),
                    None => None,
                },
            };
            let model = match (kind, detail) {
                (SkyModelKind::Atmosphere, LightDetail::Preview) => {
                    AtmosphereSky::preview_with_overrides(&params, &overrides)
                        .map(|m| Box::new(m) as Box<dyn heliodon_sky::SkyModel>)
                }
                _ => kind.build_with(&params, &overrides),
            }
            .map_err(|e| invalid("sky", e.to_string()))?;
            let image = heliodon_envmap::bake::bake(&LatLong, map_width, map_width / 2, |d| {
                model.rgb_radiance(d).map(|c| c as f32)
            });
            // The model is black below the horizon: the filter must not blend the two
            // halves (`EnvironmentMap::with_horizon_edge`, no dark band above the horizon).
            let map = EnvironmentMap::new(image, ProjectionKind::LatLong)
                .and_then(|(map, _)| map.with_horizon_edge())
                .map_err(|e| invalid("sky", e.to_string()))?;
            let omega = model.sun_solid_angle_sr();
            let e = model.sun_rgb_irradiance();
            let sun_radiance = Vec3A::new(
                (e[0] / omega) as f32,
                (e[1] / omega) as f32,
                (e[2] / omega) as f32,
            );
            // Two rows above the horizon come from the model itself (the map's rows cannot
            // follow the sky's turn there; `EnvironmentLight::with_horizon_band`).
            let band_rad = 2.0 * std::f32::consts::PI / (map_width / 2) as f32;
            let model: std::sync::Arc<dyn heliodon_sky::SkyModel> = model.into();
            let band_model = model.clone();
            let light = EnvironmentLight::new(EnvironmentSampler::new(map)).with_horizon_band(
                band_rad,
                move |d| {
                    let rgb = band_model.rgb_radiance(d.as_dvec3());
                    Vec3A::new(rgb[0] as f32, rgb[1] as f32, rgb[2] as f32)
                },
            );
            (Some(light), Some(sun_radiance))
        }
    };
    let sun = match (sun_dir, irradiance_override, model_sun) {
        (Some(d), Some(e), _) => Some(SunDisk::from_irradiance(
            vec3a(d),
            radius as f32,
            Vec3A::from(e),
        )),
        (Some(d), None, Some(l)) if l.max_element() > 0.0 => {
            Some(SunDisk::new(vec3a(d), radius as f32, l))
        }
        (Some(_), None, None) if desc.sun.is_some() => {
            return Err(invalid(
                "sun.irradiance",
                "without an analytic sky the sun needs irradiance = [r, g, b] (W/m²)",
            ))
        }
        _ => None,
    };
    // The Sun's own limb darkening shapes every disk that is not a photograph's.
    let sun = sun.map(|disk| {
        let elevation = f64::from(disk.direction().y.clamp(-1.0, 1.0)).asin();
        let turbidity = sky_haze(sky).map_or(DEFAULT_TURBIDITY, |h| h.turbidity);
        match solar_limb_darkening(elevation, turbidity) {
            Some(profile) => disk.with_limb_darkening(profile),
            None => disk,
        }
    });
    Ok(FrameLights {
        environment,
        background: None,
        sun,
        sun_direction: sun_dir.map(vec3a),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(sky: &str) -> SceneDescription {
        toml::from_str(&format!(
            r#"
            [camera]
            position = [0, 1, 0]
            look_at = [0, 1, -1]
            [film]
            width = 8
            height = 8
            output = "x.exr"
            [sun]
            zenith_deg = 60
            azimuth_deg = 180
            {sky}
            "#
        ))
        .unwrap()
    }

    /// `[film] filter` takes the filters' names and refuses others naming the key and the
    /// known names.
    #[test]
    fn the_film_filter_key_names_a_filter() {
        let mut desc = scene("");
        assert_eq!(film_filter(&desc.film).unwrap(), Filter::default());
        desc.film.filter = Some("mitchell".into());
        assert!(matches!(
            film_filter(&desc.film).unwrap(),
            Filter::Mitchell { .. }
        ));
        desc.film.filter = Some("sinc".into());
        let e = film_filter(&desc.film).unwrap_err().to_string();
        assert!(
            e.contains("film.filter") && e.contains("blackman-harris"),
            "{e}"
        );
        assert!(build_static(&desc, Path::new(".")).is_err());
    }

    /// Camera and BSDF rays see the sky model's radiance down to the horizon, where the
    /// clear sky is brightest: within 2 % of the model at elevations of 0.02°–3°, every
    /// azimuth, for Preetham and for Hosek–Wilkie, which turns steeply in the last
    /// fraction of a degree (7 % between 0.35° and 0.02°). Before the fix the filter
    /// blended the last row of the baked map with the black one below, and 0.02° up the
    /// sky was at about half (the dark band the issue reports).
    #[test]
    fn the_sky_keeps_its_radiance_down_to_the_horizon() {
        for model in ["preetham", "hosek"] {
            let desc = scene(&format!("[sky]\nmodel = \"{model}\"\nturbidity = 3"));
            let lights = build_lights(&desc, Path::new("."), None).unwrap();
            let env = lights.environment.unwrap();
            let params = SkyParams {
                sun_direction: direction_from_angles(60f64.to_radians(), 180f64.to_radians()),
                turbidity: 3.0,
                ground_albedo: desc.sky.ground_albedo,
            };
            let sky: SkyModelKind = model.parse().unwrap();
            let sky = sky.build(&params).unwrap();
            for elevation_deg in [0.02f64, 0.1, 0.3, 1.0, 3.0] {
                for azimuth_deg in [0.0f64, 45.0, 90.0, 180.0, 270.0] {
                    let d = direction_from_angles(
                        (90.0 - elevation_deg).to_radians(),
                        azimuth_deg.to_radians(),
                    );
                    let want = sky.rgb_radiance(d)[1];
                    let got = f64::from(env.eval(vec3a(d)).y);
                    assert!(
                        (got / want - 1.0).abs() < 0.02,
                        "{model}, {elevation_deg}° up, azimuth {azimuth_deg}°: {got} vs {want}"
                    );
                }
            }
            // Below the horizon the sky is black.
            let below = direction_from_angles(90.05f64.to_radians(), 0.0);
            assert_eq!(env.eval(vec3a(below)), Vec3A::ZERO);
        }
    }

    /// `[[light]]` lamps and a shape's `emission` become local lights with the photometric
    /// brightness asked for; contradictory or missing brightness is an error naming the key.
    #[test]
    fn lamps_and_emissive_shapes_are_built_from_the_scene_file() {
        let desc = scene(
            r#"
            [[shape]]
            type = "plane"
            size = [1, 1]
            emission = { luminance = 500, color = [1, 0.8, 0.6] }
            [[light]]
            type = "point"
            position = [0, 3, 0]
            lumens = 800
            [[light]]
            type = "spot"
            position = [1, 3, 0]
            look_at = [1, 0, 0]
            candela = 2000
            cone_angle_deg = 35
            "#,
        );
        let built = build_static(&desc, Path::new(".")).unwrap();
        let lights = built.lights.lights();
        assert_eq!(lights.len(), 3);
        let luminance = |v: Vec3A| 683.0 * (0.2126 * v.x + 0.7152 * v.y + 0.0722 * v.z);
        // A spot narrower than the default 5° falloff builds, its falloff the whole cone;
        // a falloff set wider than the cone is an error.
        let narrow = "[[light]]\ntype = \"spot\"\nposition = [0, 3, 0]\nlook_at = [0, 0, 0]\n\
                      candela = 100\ncone_angle_deg = 3";
        let built_narrow = build_static(&scene(narrow), Path::new(".")).unwrap();
        let omega = SpotLight::effective_solid_angle(3f32.to_radians(), 3f32.to_radians());
        let narrow_power = built_narrow.lights.lights()[0].power();
        assert!((luminance(narrow_power) / (100.0 * omega) - 1.0).abs() < 1e-4);
        let too_wide = format!("{narrow}\ncone_delta_deg = 4");
        let err = build_static(&scene(&too_wide), Path::new("."))
            .err()
            .unwrap();
        assert!(err.to_string().contains("cone_delta_deg"), "{err}");
        // 800 lm from a point: Φ_v = 683 Y(Φ) = 800.
        assert!((luminance(lights[1].power()) / 800.0 - 1.0).abs() < 1e-4);
        // The emissive 1 m² plane: Φ_v = π L_v A = 500π lm.
        let area_lm = luminance(lights[0].power());
        assert!((area_lm / (500.0 * std::f32::consts::PI) - 1.0).abs() < 1e-4);
        assert!(built.lights.emitter(0).is_some() && built.lights.emitter(1).is_none());
        for bad in [
            "[[light]]\ntype = \"point\"\nposition = [0, 1, 0]",
            "[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\nlumens = 1\ncandela = 1",
            "[[light]]\ntype = \"spot\"\nposition = [0, 1, 0]\nlook_at = [0, 1, 0]\nlumens = 1",
            "[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\nlumens = -1",
            "[[shape]]\ntype = \"sphere\"\nemission = { radiance = [1, 1, 1] }",
        ] {
            let err = build_static(&scene(bad), Path::new(".")).err().unwrap();
            let text = err.to_string();
            assert!(
                text.contains("light[0]") || text.contains("shape[0]"),
                "{text}"
            );
        }
    }
}
