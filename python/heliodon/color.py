"""heliodon.color: the CIE 1931 observer, spectra → XYZ → xy / Rec.709, Planck's law and
CIE illuminants, as numpy arrays (every table and formula from the ``heliodon-color`` crate).

Units: wavelengths in nm; a spectral radiance in W·m⁻²·sr⁻¹·nm⁻¹ integrates to a weighted
XYZ in W·m⁻²·sr⁻¹ (``absolute=True`` multiplies by 683 lm/W, giving Y in cd/m²).
"""

from __future__ import annotations

from typing import Any, Tuple

import numpy as np

from . import _heliodon

#: Maximum luminous efficacy K_m, lm/W (CIE 015:2018).
K_M = 683.0


def cmf() -> Tuple[np.ndarray, np.ndarray]:
    """The CIE 1931 2° standard observer: (wavelengths nm, 360–830 at 1 nm (471,),
    x̄ ȳ z̄ (471, 3))."""
    return _heliodon.cmf_cie1931()


def spectrum_to_xyz(wavelengths: Any, values: Any, *, absolute: bool = False) -> np.ndarray:
    """XYZ of spectra sampled at common wavelengths.

    ``X = ∫ S(λ) x̄(λ) dλ`` (and Y, Z) by the trapezoidal rule on the observer's 1 nm grid,
    each spectrum interpolated linearly between its samples and zero outside them.

    Args:
        wavelengths: (W,) increasing, nm.
        values: (..., W) spectra (any leading shape).
        absolute: multiply by K_m = 683 lm/W (photometric: Y in cd/m² for a radiance, lux
            for an irradiance).

    Returns:
        (..., 3) float64 XYZ.
    """
    w = np.ascontiguousarray(np.asarray(wavelengths, dtype=np.float64))
    v = np.asarray(values, dtype=np.float64)
    if w.ndim != 1 or v.shape[-1:] != w.shape:
        raise ValueError(f"values must have shape (..., {w.shape[0] if w.ndim == 1 else '?'}), not {v.shape}")
    lead = v.shape[:-1]
    xyz = _heliodon.spectra_to_xyz(w, np.ascontiguousarray(v.reshape(-1, w.shape[0])))
    return xyz.reshape(lead + (3,)) * (K_M if absolute else 1.0)


def xyz_to_xy(xyz: Any) -> np.ndarray:
    """Chromaticity ``(x, y) = (X, Y) / (X + Y + Z)`` of (..., 3) XYZ; NaN where X+Y+Z = 0."""
    xyz = np.asarray(xyz, dtype=np.float64)
    total = xyz.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total != 0, xyz[..., :2] / total, np.nan)


def xyz_to_rec709(xyz: Any) -> np.ndarray:
    """Linear Rec.709/sRGB of (..., 3) XYZ with the exact matrix from the primaries and the
    D65 white (no clipping: out-of-gamut colours keep negative components)."""
    to_rgb, _ = _heliodon.rec709_matrices()
    return np.asarray(xyz, dtype=np.float64) @ to_rgb.T


def rec709_to_xyz(rgb: Any) -> np.ndarray:
    """XYZ of (..., 3) linear Rec.709/sRGB (the inverse of :func:`xyz_to_rec709`)."""
    _, to_xyz = _heliodon.rec709_matrices()
    return np.asarray(rgb, dtype=np.float64) @ to_xyz.T


def planck(wavelengths: Any, temperature_k: Any) -> np.ndarray:
    """Blackbody spectral radiance, W·m⁻²·sr⁻¹·nm⁻¹, by Planck's law (SI 2019 constants);
    ``wavelengths`` (nm) and ``temperature_k`` (K, > 0) broadcast."""
    w, t = np.broadcast_arrays(np.asarray(wavelengths, dtype=np.float64), np.asarray(temperature_k, dtype=np.float64))
    out = _heliodon.planck(np.ascontiguousarray(w.reshape(-1)), np.ascontiguousarray(t.reshape(-1)))
    return out.reshape(w.shape)


def illuminant(name: str = "D65") -> Tuple[np.ndarray, np.ndarray]:
    """A CIE illuminant's relative spectral power (100 at 560 nm): ``"D65"`` (CIE 015:2018
    table, 300–780 nm at 5 nm), ``"E"`` (equal energy, 360–830 nm) or ``"D<cct>"`` for CIE
    daylight of that correlated colour temperature in K (e.g. ``"D5003"``, 4000–25000 K,
    300–830 nm). Returns (wavelengths nm, values)."""
    key = name.strip().upper()
    if key == "D65":
        return _heliodon.illuminant_d65()
    if key == "E":
        w = np.arange(360.0, 831.0)
        return w, np.full_like(w, 100.0)
    if key.startswith("D") and key[1:].replace(".", "", 1).isdigit():
        w, v = _heliodon.illuminant_daylight(float(key[1:]))
        return w, v * (100.0 / np.interp(560.0, w, v))
    raise ValueError(f'unknown illuminant "{name}" (expected "D65", "E" or "D<cct in K>")')
