"""heliodon.envmap: environment maps as (H, W, 3) float32 arrays — projection conversions,
finding the sun in a photographed sky, and importance sampling by radiance.

Projections (docs/envmap.md): ``latlong`` (W × W/2), ``angular`` (probe), ``fisheye``
(upper hemisphere), ``mirror-ball``, ``cross`` (a cube map's horizontal cross). Directions
are world-frame unit vectors (+y up, −z North, +x East).
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

import numpy as np

from . import _heliodon
from .image import _rgb


def convert(image: Any, source: str, target: str, width: int) -> np.ndarray:
    """Resample an environment map from projection ``source`` to ``target``, ``width`` px
    wide (the height follows from the projection), supersampled as ``heliodon envmap
    convert``. Returns (H, W, 3) float32 in the input's unit."""
    return _heliodon.envmap_convert(_rgb(image), source, target, int(width))


def find_sun(
    image: Any, projection: str = "latlong", *, threshold_fraction: float = 0.02, min_peak_contrast: float = 20.0
) -> Optional[Dict[str, Any]]:
    """Find the sun in an HDR environment map (heliodon_envmap::sun_detect: the brightest
    pixel's connected region above ``threshold_fraction`` of its luminance, accepted when the
    peak is ``min_peak_contrast`` × brighter than the map's median).

    Returns:
        None (an overcast or black map), or ``direction`` (unit vector), ``elevation_deg``,
        ``solid_angle_sr``, ``irradiance_rgb`` (W·m⁻², at normal incidence, if the map is in
        W·m⁻²·sr⁻¹), ``mean_radiance_rgb``, ``peak_radiance_rgb`` and ``pixels``.
    """
    return _heliodon.envmap_find_sun(_rgb(image), projection, float(threshold_fraction), float(min_peak_contrast))


def sample(
    image: Any, n: int, projection: str = "latlong", *, seed: int = 0
) -> Tuple[np.ndarray, np.ndarray]:
    """``n`` directions drawn in proportion to the map's luminance × solid angle (the
    renderer's alias tables): ((n, 3) unit vectors, (n,) densities in sr⁻¹)."""
    u = np.random.default_rng(seed).random((int(n), 2))
    directions, pdf, _ = _heliodon.envmap_sample(_rgb(image), projection, u, np.zeros((0, 3)))
    return directions, pdf


def density(image: Any, directions: Any, projection: str = "latlong") -> np.ndarray:
    """The sampling density of :func:`sample` at each direction, sr⁻¹ ((N,) float64); it
    integrates to 1 over the sphere."""
    d = np.ascontiguousarray(np.asarray(directions, dtype=np.float64).reshape(-1, 3))
    _, _, pdf = _heliodon.envmap_sample(_rgb(image), projection, np.zeros((0, 2)), d)
    return pdf
