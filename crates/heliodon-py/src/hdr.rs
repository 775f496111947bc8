//! `heliodon.image.merge` / `align` / `fuse` and `heliodon.envmap`'s compiled half: the
//! facade's merge recipe (the CLI's `heliodon merge`) and the environment-map crate's
//! projection conversion, sun detection and sampling densities.

use std::path::PathBuf;

use glam::DVec3;
use heliodon::merge::{merge, MergeRecipe, ResponseSource};
use heliodon_envmap::projection::ProjectionKind;
use heliodon_envmap::sampling::EnvironmentSampler;
use heliodon_envmap::sun_detect::{find_sun, SunDetectOptions};
use heliodon_envmap::EnvironmentMap;
use heliodon_image::hdr::merge::MergeDomain;
use heliodon_image::Limits;
use numpy::ndarray::Array2;
use numpy::PyUntypedArrayMethods;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::{array_image, facade_error, image_array, value_error};

/// The result of a merge: (radiance (H, W, 3), response g = ln f⁻¹ (3, 256), report dict,
/// fusion (H, W, 3) or None).
type PyMerged<'py> = (
    Bound<'py, PyArray3<f32>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyDict>,
    Option<Bound<'py, PyArray3<f32>>>,
);

/// Merges a bracket of 8-bit files as `heliodon merge` does (the same defaults: Debevec,
/// λ = 20, 4096 samples, log domain). `response` is `debevec`, `robertson`, `linear` or a
/// response CSV's path; `exposures` the relative exposures (None: from EXIF).
#[pyfunction]
#[pyo3(signature = (images, exposures, response, lambda_, samples, domain, align, ghosts, fuse))]
#[allow(clippy::too_many_arguments)]
fn merge_bracket<'py>(
    py: Python<'py>,
    images: Vec<PathBuf>,
    exposures: Option<Vec<f64>>,
    response: &str,
    lambda_: f64,
    samples: usize,
    domain: &str,
    align: bool,
    ghosts: bool,
    fuse: bool,
) -> PyResult<PyMerged<'py>> {
    let response = match response {
        "debevec" => ResponseSource::Debevec,
        "robertson" => ResponseSource::Robertson,
        "linear" => ResponseSource::Linear,
        path => ResponseSource::File(PathBuf::from(path)),
    };
    let domain = match domain {
        "log" => MergeDomain::Log,
        "linear" => MergeDomain::Linear,
        other => {
            return Err(value_error(format!(
                "unknown merge domain \"{other}\" (expected \"log\" or \"linear\")"
            )))
        }
    };
    let recipe = MergeRecipe {
        images,
        exposures,
        response,
        lambda: lambda_,
        samples,
        domain,
        align,
        ghosts,
        limits: Limits::default(),
    };
    let (merged, fusion) = py
        .detach(|| -> heliodon::Result<_> {
            let merged = merge(&recipe)?;
            let fusion = if fuse { Some(merged.fusion()?) } else { None };
            Ok((merged, fusion))
        })
        .map_err(facade_error)?;
    let g: Vec<f64> = merged.response.curves().concat();
    let g = Array2::from_shape_vec((3, 256), g).map_err(value_error)?;
    let report = PyDict::new(py);
    report.set_item("method", merged.method)?;
    report.set_item("relative_exposures", merged.exposures.clone())?;
    report.set_item("shifts", merged.shifts.clone())?;
    report.set_item("saturated_pixels", merged.report.saturated_pixels)?;
    report.set_item("underexposed_pixels", merged.report.underexposed_pixels)?;
    report.set_item("ghost_pixels", merged.report.ghost_pixels)?;
    let fusion = fusion.map(|f| image_array(py, f)).transpose()?;
    Ok((
        image_array(py, merged.hdr)?,
        g.into_pyarray(py),
        report,
        fusion,
    ))
}

/// An environment map from an (H, W, 3) array in a named projection.
fn environment(array: &PyReadonlyArray3<'_, f32>, projection: &str) -> PyResult<EnvironmentMap> {
    let kind: ProjectionKind = projection.parse().map_err(value_error)?;
    let (map, _) = EnvironmentMap::new(array_image(array)?, kind).map_err(value_error)?;
    Ok(map)
}

/// Resamples an environment map into another projection, `width` px wide.
#[pyfunction]
fn envmap_convert<'py>(
    py: Python<'py>,
    array: PyReadonlyArray3<'py, f32>,
    from: &str,
    to: &str,
    width: u32,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let map = environment(&array, from)?;
    let to: ProjectionKind = to.parse().map_err(value_error)?;
    let image = py
        .detach(|| heliodon_envmap::convert(&map, to, width))
        .map_err(value_error)?;
    image_array(py, image)
}

/// The sun found in an environment map (module docs of heliodon_envmap::sun_detect): None,
/// or a dict with `direction`, `solid_angle_sr`, `irradiance_rgb` (W/m²),
/// `mean_radiance_rgb`, `peak_radiance_rgb` (W·m⁻²·sr⁻¹), `elevation_deg` and `pixels`.
#[pyfunction]
fn envmap_find_sun<'py>(
    py: Python<'py>,
    array: PyReadonlyArray3<'py, f32>,
    projection: &str,
    threshold_fraction: f64,
    min_peak_contrast: f64,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    let map = environment(&array, projection)?;
    let options = SunDetectOptions {
        threshold_fraction,
        min_peak_contrast,
    };
    let Some(sun) = py
        .detach(|| find_sun(&map, &options))
        .map_err(value_error)?
    else {
        return Ok(None);
    };
    let report = PyDict::new(py);
    report.set_item("direction", sun.direction.to_array())?;
    report.set_item("elevation_deg", sun.elevation_rad().to_degrees())?;
    report.set_item("solid_angle_sr", sun.solid_angle_sr)?;
    report.set_item("irradiance_rgb", sun.irradiance_rgb_w_m2)?;
    report.set_item("mean_radiance_rgb", sun.mean_rgb_radiance)?;
    report.set_item("peak_radiance_rgb", sun.peak_rgb_radiance)?;
    report.set_item("pixels", sun.pixels.len())?;
    Ok(Some(report))
}

/// Importance sampling of an environment map by radiance: `n` directions ((n, 3)) with
/// their densities (sr⁻¹) for uniform numbers `u` ((n, 2) in [0, 1)), and the density of
/// given `directions` ((m, 3)).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn envmap_sample<'py>(
    py: Python<'py>,
    array: PyReadonlyArray3<'py, f32>,
    projection: &str,
    u: PyReadonlyArray2<'py, f64>,
    directions: PyReadonlyArray2<'py, f64>,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
)> {
    if u.shape()[1] != 2 || directions.shape()[1] != 3 {
        return Err(value_error("u must be (N, 2) and directions (M, 3)"));
    }
    let map = environment(&array, projection)?;
    let (u, d) = (u.as_slice()?, directions.as_slice()?);
    let (samples, densities) = py.detach(|| {
        let sampler = EnvironmentSampler::new(map);
        let samples: Vec<([f64; 3], f64)> = u
            .par_chunks_exact(2)
            .map(|p| {
                sampler.sample(p[0], p[1]).map_or(([0.0; 3], 0.0), |s| {
                    (s.direction.to_array(), s.pdf_solid_angle)
                })
            })
            .collect();
        let densities: Vec<f64> = d
            .par_chunks_exact(3)
            .map(|v| sampler.pdf(DVec3::new(v[0], v[1], v[2])))
            .collect();
        (samples, densities)
    });
    let n = samples.len();
    let dirs: Vec<f64> = samples.iter().flat_map(|s| s.0).collect();
    let pdf: Vec<f64> = samples.iter().map(|s| s.1).collect();
    Ok((
        Array2::from_shape_vec((n, 3), dirs)
            .map_err(value_error)?
            .into_pyarray(py),
        pdf.into_pyarray(py),
        densities.into_pyarray(py),
    ))
}

/// Adds this module's functions to `heliodon._heliodon`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(merge_bracket, m)?)?;
    m.add_function(wrap_pyfunction!(envmap_convert, m)?)?;
    m.add_function(wrap_pyfunction!(envmap_find_sun, m)?)?;
    m.add_function(wrap_pyfunction!(envmap_sample, m)?)?;
    Ok(())
}
