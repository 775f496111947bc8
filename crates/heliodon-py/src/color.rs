//! `heliodon.color`'s compiled half: the CIE tables as arrays, spectra to XYZ for arrays of
//! spectra, Planck's law, CIE daylight; every number from `heliodon-color`.

use heliodon_color::cmf::cie1931_2deg;
use heliodon_color::illuminant::{d65, daylight_chromaticity_from_cct, daylight_spectrum};
use heliodon_color::planck::planck_spectral_radiance;
use heliodon_color::rgb::{srgb_to_xyz_exact, xyz_to_srgb_exact};
use heliodon_color::spectrum::SampledSpectrum;
use heliodon_color::xyz::spectrum_to_xyz_weighted;
use numpy::ndarray::Array2;
use numpy::PyUntypedArrayMethods;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::value_error;

/// Two 1-D arrays (wavelengths nm, values) of a sampled spectrum.
type Spectrum<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A table: (wavelengths nm (N,), values (N, K)).
type Table<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// Two 3 × 3 matrices.
type Matrices<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

fn spectrum_arrays<'py>(py: Python<'py>, s: &SampledSpectrum) -> Spectrum<'py> {
    (
        s.wavelengths_nm().to_vec().into_pyarray(py),
        s.values().to_vec().into_pyarray(py),
    )
}

/// The CIE 1931 2° colour-matching functions: (wavelengths nm (471,), x̄ȳz̄ (471, 3)).
#[pyfunction]
fn cmf_cie1931(py: Python<'_>) -> PyResult<Table<'_>> {
    let cmf = cie1931_2deg();
    let n = cmf.wavelengths_nm().len();
    let rows: Vec<f64> = (0..n)
        .flat_map(|i| [cmf.x_bar()[i], cmf.y_bar()[i], cmf.z_bar()[i]])
        .collect();
    let table = Array2::from_shape_vec((n, 3), rows).map_err(value_error)?;
    Ok((
        cmf.wavelengths_nm().to_vec().into_pyarray(py),
        table.into_pyarray(py),
    ))
}

/// Weighted XYZ (`∫ S x̄ dλ`, trapezoidal rule on the CMF grid, the spectra interpolated
/// linearly and zero outside their range) of M spectra sampled at the same W wavelengths:
/// (M, 3), in the spectra's unit × nm.
#[pyfunction]
fn spectra_to_xyz<'py>(
    py: Python<'py>,
    wavelengths_nm: PyReadonlyArray1<'py, f64>,
    values: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let w = wavelengths_nm.as_slice()?.to_vec();
    if values.shape()[1] != w.len() {
        return Err(value_error(format!(
            "spectra have {} samples but there are {} wavelengths",
            values.shape()[1],
            w.len()
        )));
    }
    let v = values.as_slice()?;
    let m = values.shape()[0];
    let rows = py
        .detach(|| -> Result<Vec<f64>, String> {
            let xyz: Vec<[f64; 3]> = (0..m)
                .into_par_iter()
                .map(|i| {
                    let s =
                        SampledSpectrum::new(w.clone(), v[i * w.len()..(i + 1) * w.len()].to_vec())
                            .map_err(|e| e.to_string())?;
                    Ok(spectrum_to_xyz_weighted(&s).to_array())
                })
                .collect::<Result<_, String>>()?;
            Ok(xyz.into_iter().flatten().collect())
        })
        .map_err(value_error)?;
    let array = Array2::from_shape_vec((m, 3), rows).map_err(value_error)?;
    Ok(array.into_pyarray(py))
}

/// Blackbody spectral radiance, W·m⁻²·sr⁻¹·nm⁻¹, for N (wavelength nm, temperature K)
/// pairs (Planck's law with the SI 2019 constants).
#[pyfunction]
fn planck<'py>(
    py: Python<'py>,
    wavelengths_nm: PyReadonlyArray1<'py, f64>,
    temperature_k: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (w, t) = (wavelengths_nm.as_slice()?, temperature_k.as_slice()?);
    if w.len() != t.len() {
        return Err(value_error(
            "planck: wavelengths and temperatures differ in length",
        ));
    }
    if let Some(bad) = t.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        return Err(value_error(format!(
            "temperature {bad} K is not a positive number"
        )));
    }
    let out: Vec<f64> = w
        .iter()
        .zip(t)
        .map(|(&l, &k)| planck_spectral_radiance(l, k))
        .collect();
    Ok(out.into_pyarray(py))
}

/// CIE standard illuminant D65 (relative, 100 at 560 nm), 300–780 nm at 5 nm.
#[pyfunction]
fn illuminant_d65(py: Python<'_>) -> Spectrum<'_> {
    spectrum_arrays(py, d65())
}

/// CIE daylight of correlated colour temperature `cct_k` (4000–25000 K), relative (the
/// S0 + M1 S1 + M2 S2 construction of CIE 015:2018).
#[pyfunction]
fn illuminant_daylight(py: Python<'_>, cct_k: f64) -> PyResult<Spectrum<'_>> {
    let c = daylight_chromaticity_from_cct(cct_k).map_err(value_error)?;
    let s = daylight_spectrum(c).map_err(value_error)?;
    Ok(spectrum_arrays(py, &s))
}

/// The exact Rec.709/sRGB matrices (primaries and D65 white): (XYZ → RGB, RGB → XYZ), row-major
/// 3 × 3.
#[pyfunction]
fn rec709_matrices(py: Python<'_>) -> PyResult<Matrices<'_>> {
    let m = |m: heliodon_color::rgb::Matrix3| {
        Array2::from_shape_vec((3, 3), m.0.concat()).map(|a| a.into_pyarray(py))
    };
    Ok((
        m(xyz_to_srgb_exact()).map_err(value_error)?,
        m(srgb_to_xyz_exact()).map_err(value_error)?,
    ))
}

/// Adds this module's functions to `heliodon._heliodon`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(cmf_cie1931, m)?)?;
    m.add_function(wrap_pyfunction!(spectra_to_xyz, m)?)?;
    m.add_function(wrap_pyfunction!(planck, m)?)?;
    m.add_function(wrap_pyfunction!(illuminant_d65, m)?)?;
    m.add_function(wrap_pyfunction!(illuminant_daylight, m)?)?;
    m.add_function(wrap_pyfunction!(rec709_matrices, m)?)?;
    Ok(())
}
