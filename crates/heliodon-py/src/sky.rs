//! `heliodon.sky`'s compiled half: a sky model built from Python's parameters, evaluated
//! along arrays of world-frame directions (RGB, XYZ, spectra), baked into a projection, and
//! the sun seen through it.

use glam::DVec3;
use heliodon_envmap::projection::ProjectionKind;
use heliodon_sky::atmosphere::AtmosphereOverrides;
use heliodon_sky::{SkyModel, SkyModelKind, SkyParams};
use numpy::ndarray::Array2;
use numpy::PyUntypedArrayMethods;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::{image_array, value_error};

/// A sky model's parameters as the Python package passes them: (model name, sun direction,
/// turbidity, ground albedo, aerosol optical depth at 550 nm, Ångström exponent, ozone
/// column DU, observer altitude m); the last four `None` for the model's defaults.
type SkyArgs = (
    String,
    [f64; 3],
    f64,
    f64,
    Option<f64>,
    Option<f64>,
    Option<f64>,
    Option<f64>,
);

/// A unit vector from three components, or an error naming `what`.
fn unit_vector(what: &str, v: [f64; 3]) -> Result<DVec3, String> {
    let d = DVec3::from_array(v);
    if !d.is_finite() || (d.length() - 1.0).abs() > 1e-3 {
        return Err(format!(
            "{what} ({}, {}, {}) is not a unit vector (|d| must be 1 ± 0.001)",
            v[0], v[1], v[2]
        ));
    }
    Ok(d.normalize())
}

/// Builds the sky model of `args` (the same names, ranges and messages as the CLI's).
fn build_sky(args: &SkyArgs) -> Result<Box<dyn SkyModel>, String> {
    let (model, sun, turbidity, albedo, aod, angstrom, ozone_du, altitude_m) = args;
    let kind: SkyModelKind = model
        .parse()
        .map_err(|e: heliodon_sky::SkyError| e.to_string())?;
    let params = SkyParams {
        sun_direction: unit_vector("sun direction", *sun)?,
        turbidity: *turbidity,
        ground_albedo: *albedo,
    };
    let overrides = AtmosphereOverrides {
        aerosol_optical_depth_550: *aod,
        angstrom_exponent: *angstrom,
        ozone_column_du: *ozone_du,
        observer_altitude_m: *altitude_m,
        ..AtmosphereOverrides::default()
    };
    kind.build_with(&params, &overrides)
        .map_err(|e| e.to_string())
}

/// The (N, 3) directions of a numpy array as unit vectors, each checked.
fn directions(array: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<DVec3>> {
    if array.shape()[1] != 3 {
        return Err(value_error(format!(
            "directions must have shape (N, 3), not {:?}",
            array.shape()
        )));
    }
    array
        .as_slice()?
        .par_chunks_exact(3)
        .enumerate()
        .map(|(i, d)| unit_vector(&format!("directions[{i}]"), [d[0], d[1], d[2]]))
        .collect::<Result<_, _>>()
        .map_err(value_error)
}

/// Evaluates `f` of the sky along every direction (in parallel, the GIL released): an
/// (N, K) array of its K values.
fn evaluate<'py, T, const K: usize>(
    py: Python<'py>,
    args: &SkyArgs,
    array: &PyReadonlyArray2<'py, f64>,
    f: impl Fn(&dyn SkyModel, DVec3) -> [T; K] + Sync,
) -> PyResult<Bound<'py, PyArray2<T>>>
where
    T: numpy::Element + Send + Copy,
{
    let dirs = directions(array)?;
    let values = py
        .detach(|| -> Result<Vec<T>, String> {
            let sky = build_sky(args)?;
            let rows: Vec<[T; K]> = dirs.par_iter().map(|&d| f(sky.as_ref(), d)).collect();
            Ok(rows.into_iter().flatten().collect())
        })
        .map_err(value_error)?;
    let array = Array2::from_shape_vec((dirs.len(), K), values).map_err(value_error)?;
    Ok(array.into_pyarray(py))
}

/// Linear Rec.709 sky radiance (W·m⁻²·sr⁻¹, float32, (N, 3)) along N world-frame unit
/// vectors, without the solar disk.
#[pyfunction]
fn sky_radiance<'py>(
    py: Python<'py>,
    args: SkyArgs,
    directions: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    evaluate(py, &args, &directions, |sky, d| {
        sky.rgb_radiance(d).map(|c| c as f32)
    })
}

/// Absolute CIE 1931 XYZ of the sky (float64, (N, 3)): Y is the luminance, cd/m².
#[pyfunction]
fn sky_xyz<'py>(
    py: Python<'py>,
    args: SkyArgs,
    directions: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    evaluate(py, &args, &directions, |sky, d| sky.xyz(d).to_array())
}

/// Sky spectral radiance, W·m⁻²·sr⁻¹·nm⁻¹ (float64, (N, W)) along N directions at W
/// wavelengths (nm).
#[pyfunction]
fn sky_spectral_radiance<'py>(
    py: Python<'py>,
    args: SkyArgs,
    directions: PyReadonlyArray2<'py, f64>,
    wavelengths_nm: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let wavelengths = wavelengths_nm.as_slice()?.to_vec();
    if let Some(w) = wavelengths.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
        return Err(value_error(format!(
            "wavelength {w} nm is not a positive number"
        )));
    }
    let dirs = self::directions(&directions)?;
    let values = py
        .detach(|| -> Result<Vec<f64>, String> {
            let sky = build_sky(&args)?;
            Ok(dirs
                .par_iter()
                .flat_map_iter(|&d| wavelengths.iter().map(move |&l| (d, l)))
                .map(|(d, l)| sky.spectral_radiance(d, l))
                .collect())
        })
        .map_err(value_error)?;
    let array =
        Array2::from_shape_vec((dirs.len(), wavelengths.len()), values).map_err(value_error)?;
    Ok(array.into_pyarray(py))
}

/// The sky dome baked into a projection (`latlong`, `angular`, `fisheye`, `mirror-ball`,
/// `cross`), `width` px wide: (H, W, 3) float32 linear Rec.709 W·m⁻²·sr⁻¹, with the solar
/// disk painted in when `with_sun` (as `heliodon sky render`).
#[pyfunction]
fn sky_render<'py>(
    py: Python<'py>,
    args: SkyArgs,
    projection: &str,
    width: u32,
    with_sun: bool,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let kind: ProjectionKind = projection.parse().map_err(value_error)?;
    if !(1..=16_384).contains(&width) {
        return Err(value_error(format!(
            "width {width} px is outside [1, 16384] px"
        )));
    }
    let image = py
        .detach(|| -> Result<_, String> {
            let sky = build_sky(&args)?;
            let mut image = heliodon::sky::bake_sky(sky.as_ref(), kind, width, &|_| {});
            if with_sun {
                let sun = sky.sun_direction();
                heliodon::sky::add_sun(&mut image, kind, sky.as_ref(), sun);
            }
            Ok(image)
        })
        .map_err(value_error)?;
    image_array(py, image)
}

/// The sun seen through the sky's atmosphere: a dict with `spectral_radiance`
/// (W·m⁻²·sr⁻¹·nm⁻¹) and `spectral_irradiance` (direct normal, W·m⁻²·nm⁻¹) at the given
/// wavelengths, `radiance_rgb` (W·m⁻²·sr⁻¹) and `irradiance_rgb` (W·m⁻², linear Rec.709),
/// `irradiance_w_m2` (direct normal, 280–4000 nm), `illuminance_lux` (direct normal),
/// `solid_angle_sr`, and `diffuse_horizontal_illuminance_lux` (the sky without the sun).
#[pyfunction]
fn sky_sun<'py>(
    py: Python<'py>,
    args: SkyArgs,
    wavelengths_nm: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let wavelengths = wavelengths_nm.as_slice()?.to_vec();
    type Sun = (Vec<f64>, Vec<f64>, [f64; 3], [f64; 3], f64, f64, f64, f64);
    let (radiance, irradiance, rgb, rgb_e, e, lux, omega, dhi) = py
        .detach(|| -> Result<Sun, String> {
            let sky = build_sky(&args)?;
            let xyz = heliodon_sky::model::absolute_xyz_of(|l| sky.sun_spectral_radiance(l));
            Ok((
                wavelengths
                    .iter()
                    .map(|&l| sky.sun_spectral_radiance(l))
                    .collect(),
                wavelengths
                    .iter()
                    .map(|&l| sky.sun_spectral_irradiance(l))
                    .collect(),
                heliodon_sky::model::xyz_to_rgb_radiance(xyz),
                sky.sun_rgb_irradiance(),
                sky.sun_irradiance_w_m2(280.0, 4000.0),
                sky.sun_illuminance_lux(),
                sky.sun_solid_angle_sr(),
                sky.diffuse_horizontal_illuminance_lux(),
            ))
        })
        .map_err(value_error)?;
    let report = PyDict::new(py);
    let array = |v: Vec<f64>| -> Bound<'py, PyArray1<f64>> { v.into_pyarray(py) };
    report.set_item("spectral_radiance", array(radiance))?;
    report.set_item("spectral_irradiance", array(irradiance))?;
    report.set_item("radiance_rgb", array(rgb.to_vec()))?;
    report.set_item("irradiance_rgb", array(rgb_e.to_vec()))?;
    report.set_item("irradiance_w_m2", e)?;
    report.set_item("illuminance_lux", lux)?;
    report.set_item("solid_angle_sr", omega)?;
    report.set_item("diffuse_horizontal_illuminance_lux", dhi)?;
    Ok(report)
}

/// Adds this module's functions to `heliodon._heliodon`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sky_radiance, m)?)?;
    m.add_function(wrap_pyfunction!(sky_xyz, m)?)?;
    m.add_function(wrap_pyfunction!(sky_spectral_radiance, m)?)?;
    m.add_function(wrap_pyfunction!(sky_render, m)?)?;
    m.add_function(wrap_pyfunction!(sky_sun, m)?)?;
    Ok(())
}
