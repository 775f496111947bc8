"""heliodon.sky: sky models evaluated along arrays of directions.

Directions are unit vectors in heliodon's world frame (docs/conventions.md): +y up,
−z North, +x East; :func:`direction` makes them from zenith and azimuth angles. Radiance is
linear Rec.709 RGB in W·m⁻²·sr⁻¹ (the CIE 1931 XYZ of the spectral radiance at 683 lm/W,
then the exact Rec.709 matrix; out-of-gamut colours clipped to ≥ 0), without the solar disk.
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

import numpy as np

from . import _heliodon


def direction(zenith_deg: Any, azimuth_deg: Any) -> np.ndarray:
    """World-frame unit vectors ``(sin θ sin φ, cos θ, −sin θ cos φ)`` for zenith angles θ and
    azimuths φ (clockwise from North), degrees; shape ``broadcast(θ, φ).shape + (3,)``."""
    t = np.radians(np.asarray(zenith_deg, dtype=np.float64))
    p = np.radians(np.asarray(azimuth_deg, dtype=np.float64))
    t, p = np.broadcast_arrays(t, p)
    return np.stack([np.sin(t) * np.sin(p), np.cos(t), -np.sin(t) * np.cos(p)], axis=-1)


class _Sky:
    """A sky model by name and its parameters."""

    _model = ""

    def __init__(self, turbidity: float, albedo: float, **atmosphere: Optional[float]) -> None:
        self.turbidity = float(turbidity)
        self.albedo = float(albedo)
        self._atmosphere = atmosphere

    def _args(self, sun_direction: Any) -> tuple:
        """The compiled module's sky arguments for a sun direction."""
        sun = np.asarray(sun_direction, dtype=np.float64).reshape(-1)
        if sun.shape != (3,):
            raise ValueError(f"sun_direction must have 3 components, not {sun.shape[0]}")
        a = self._atmosphere
        return (
            self._model, tuple(sun.tolist()), self.turbidity, self.albedo,
            a.get("aod"), a.get("angstrom"), a.get("ozone_du"), a.get("altitude_m"),
        )

    @staticmethod
    def _directions(directions: Any) -> Tuple[np.ndarray, bool]:
        d = np.asarray(directions, dtype=np.float64)
        one = d.ndim == 1
        d = np.ascontiguousarray(d.reshape(1, -1) if one else d)
        if d.ndim != 2 or d.shape[1] != 3:
            raise ValueError(f"directions must have shape (N, 3), not {np.shape(directions)}")
        return d, one

    def radiance(self, sun_direction: Any, directions: Any) -> np.ndarray:
        """Sky radiance along each direction, the sun toward ``sun_direction``.

        Args:
            sun_direction: world-frame unit vector toward the sun, shape (3,).
            directions: world-frame unit vectors, shape (N, 3) (or (3,) for one).

        Returns:
            (N, 3) float32 linear Rec.709 radiance, W·m⁻²·sr⁻¹; zero below the horizon.
            The GIL is released while computing.

        Raises:
            ValueError: a vector that is not unit length or a parameter out of range.
        """
        d, one = self._directions(directions)
        rgb = _heliodon.sky_radiance(self._args(sun_direction), d)
        return rgb[0] if one else rgb

    def xyz(self, sun_direction: Any, directions: Any) -> np.ndarray:
        """Absolute CIE 1931 XYZ of the sky along each direction, (N, 3) float64: ``Y`` is
        the luminance in cd/m² (683 lm/W × ∫ L(λ) ȳ(λ) dλ)."""
        d, one = self._directions(directions)
        xyz = _heliodon.sky_xyz(self._args(sun_direction), d)
        return xyz[0] if one else xyz

    def luminance(self, sun_direction: Any, directions: Any) -> np.ndarray:
        """Sky luminance along each direction, cd/m², (N,) float64 (the ``Y`` of :meth:`xyz`)."""
        return self.xyz(sun_direction, directions)[..., 1]

    def spectral_radiance(self, sun_direction: Any, directions: Any, wavelengths: Any) -> np.ndarray:
        """Sky spectral radiance, W·m⁻²·sr⁻¹·nm⁻¹, (N, W) float64, along N directions at W
        wavelengths (nm). Preetham is tabulated over 380–780 nm, Hosek–Wilkie over
        320–720 nm; outside, the models give what their tables extend to (docs/sky.md)."""
        d, one = self._directions(directions)
        w = np.ascontiguousarray(np.atleast_1d(np.asarray(wavelengths, dtype=np.float64)))
        if w.ndim != 1:
            raise ValueError(f"wavelengths must be one-dimensional, not {np.shape(wavelengths)}")
        spectra = _heliodon.sky_spectral_radiance(self._args(sun_direction), d, w)
        return spectra[0] if one else spectra

    def render(
        self, sun_direction: Any, projection: str = "latlong", width: int = 512, *, sun: bool = False
    ) -> np.ndarray:
        """The sky dome baked into an environment-map projection, as ``heliodon sky render``.

        Args:
            sun_direction: world-frame unit vector toward the sun.
            projection: ``latlong`` (W × W/2), ``angular``, ``fisheye``, ``mirror-ball``
                (W × W) or ``cross`` (a cube map's horizontal cross), docs/envmap.md.
            width: image width, pixels.
            sun: paint the solar disk in (its radiance through this atmosphere).

        Returns:
            (H, W, 3) float32 linear Rec.709 radiance, W·m⁻²·sr⁻¹.
        """
        return _heliodon.sky_render(self._args(sun_direction), projection, int(width), bool(sun))

    def sun(self, sun_direction: Any, wavelengths: Any = None) -> Dict[str, Any]:
        """The sun seen through this sky's atmosphere.

        Returns:
            ``spectral_radiance`` (W·m⁻²·sr⁻¹·nm⁻¹) and ``spectral_irradiance`` (direct
            normal, W·m⁻²·nm⁻¹) at ``wavelengths`` (default 300–1000 nm at 5 nm, also
            returned as ``wavelengths``), ``radiance_rgb`` (disk, W·m⁻²·sr⁻¹) and
            ``irradiance_rgb`` (W·m⁻², linear Rec.709 — the power of a directional light
            standing in for the sun), ``irradiance_w_m2`` (direct normal, 280–4000 nm),
            ``illuminance_lux`` (direct normal), ``solid_angle_sr`` and
            ``diffuse_horizontal_illuminance_lux`` (the sky alone, lux).
        """
        w = np.arange(300.0, 1000.1, 5.0) if wavelengths is None else wavelengths
        w = np.ascontiguousarray(np.atleast_1d(np.asarray(w, dtype=np.float64)))
        report = _heliodon.sky_sun(self._args(sun_direction), w)
        report["wavelengths"] = w
        return report

    def __repr__(self) -> str:
        extra = "".join(f", {k}={v}" for k, v in self._atmosphere.items() if v is not None)
        return f"{type(self).__name__}(turbidity={self.turbidity}, albedo={self.albedo}{extra})"


class Preetham(_Sky):
    """Preetham, Shirley & Smits 1999, "A Practical Analytic Model for Daylight".

    Args:
        turbidity: Linke-style turbidity T, dimensionless, the model's range [2, 10].
    """

    _model = "preetham"

    def __init__(self, turbidity: float = 3.0) -> None:
        super().__init__(turbidity, 0.2)


class HosekWilkie(_Sky):
    """Hosek & Wilkie 2012, "An Analytic Model for Full Spectral Sky-Dome Radiance".

    Args:
        turbidity: T, dimensionless, in [1, 10].
        albedo: ground albedo, in [0, 1].
    """

    _model = "hosek"

    def __init__(self, turbidity: float = 3.0, albedo: float = 0.2) -> None:
        super().__init__(turbidity, albedo)


class Atmosphere(_Sky):
    """heliodon's physically based spectral atmosphere (Rayleigh, Ångström aerosols, ozone,
    multiple scattering after Hillaire 2020); the first evaluation for a set of parameters
    builds its tables (seconds).

    Args:
        turbidity: sets the aerosols where ``aod``/``angstrom`` are not given.
        aod: aerosol optical depth at 550 nm, dimensionless.
        angstrom: Ångström exponent α (τ(λ) = τ₅₅₀ (λ/550 nm)^−α).
        ozone_du: total ozone column, Dobson units (default 300).
        albedo: ground albedo, in [0, 1].
        altitude_m: observer altitude above the ground, m.
    """

    _model = "atmosphere"

    def __init__(
        self,
        turbidity: float = 3.0,
        *,
        aod: Optional[float] = None,
        angstrom: Optional[float] = None,
        ozone_du: Optional[float] = None,
        albedo: float = 0.2,
        altitude_m: Optional[float] = None,
    ) -> None:
        super().__init__(
            turbidity, albedo, aod=aod, angstrom=angstrom, ozone_du=ozone_du, altitude_m=altitude_m
        )
