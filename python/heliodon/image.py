"""heliodon.image: HDR and LDR image files as float32 numpy arrays, and tone mapping.

Formats by extension: Radiance ``.hdr``/``.pic``, OpenEXR ``.exr``, ``.pfm``, ``.png``,
``.tif``/``.tiff``, ``.jpg``/``.jpeg``. Arrays are (H, W, 3) float32, row 0 at the top,
scene-linear (8/16-bit files are linearised with the sRGB EOTF on reading and encoded with it
on writing, clamped to [0, 1]).
"""

from __future__ import annotations

import os
from typing import Any, Dict, Tuple, Union

import numpy as np

from . import _heliodon

PathLike = Union[str, "os.PathLike[str]"]


def _rgb(array: Any) -> np.ndarray:
    """A contiguous (H, W, 3) float32 array from (H, W), (H, W, 1) or (H, W, 3) input."""
    a = np.asarray(array, dtype=np.float32)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[2] not in (1, 3):
        raise ValueError(f"image arrays must have shape (H, W), (H, W, 1) or (H, W, 3), not {a.shape}")
    if a.shape[2] == 1:
        a = np.repeat(a, 3, axis=2)
    return np.ascontiguousarray(a)


def read(path: PathLike) -> Tuple[np.ndarray, Dict[str, Any]]:
    """Read an image file.

    Returns:
        ``(pixels, metadata)``: (H, W, 3) float32 linear values (radiance files keep their
        unit, e.g. W·m⁻²·sr⁻¹) and a dict with ``format``, ``width``, ``height`` and
        ``header`` (the file's header fields as strings).

    Raises:
        OSError: the file is missing, not a regular file or unreadable.
        ValueError: an unknown extension, corrupt data or an image beyond the size limits.
    """
    return _heliodon.image_read(os.fspath(path))


def write(path: PathLike, array: Any) -> None:
    """Write a scene-linear image atomically (a temporary file renamed into place).

    Raises:
        ValueError: an unknown extension, a bad shape, or NaN/Inf samples (nothing written).
        OSError: the file cannot be written.
    """
    _heliodon.image_write(os.fspath(path), _rgb(array))


def tonemap(array: Any, operator: str = "reinhard2002", **params: Any) -> np.ndarray:
    """Tone map a scene-linear image to display values.

    Args:
        array: (H, W, 3) linear image, any positive unit.
        operator: one of ``linear``, ``linear-lower-0.1``, ``scale-gamma``, ``exponential``,
            ``ward1997``, ``reinhard2002``, ``reinhard2002-local``, ``reinhard-devlin2005``,
            ``drago2003``, ``aces``, ``pbr-neutral``, ``agx`` (docs/hdr.md).
        **params: the operator's parameters, as ``heliodon tonemap --param key=value``
            (e.g. ``key=0.36`` for reinhard2002).

    Returns:
        (H, W, 3) float32 in [0, 1], already transfer-encoded for display.

    Raises:
        ValueError: an unknown operator or parameter, or a value out of its domain.
    """
    pairs = [(str(k), str(v)) for k, v in params.items()]
    return _heliodon.tonemap(_rgb(array), operator, pairs)
