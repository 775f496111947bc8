"""heliodon.render: one frame of a scene file, as numpy arrays."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Union

import numpy as np

from . import _heliodon


@dataclass(frozen=True)
class Frame:
    """One rendered frame.

    Attributes:
        radiance: (H, W, 3) float32, linear Rec.709 radiance, W·m⁻²·sr⁻¹ — the values
            ``heliodon render`` writes to the frame's EXR.
        alpha: (H, W) float32 coverage in [0, 1] (1 where a surface was hit).
        metadata: ``frame`` (index), ``time`` (ISO 8601 or None), ``sun_direction``
            (world-frame unit vector or None), ``spp``, ``seed``, ``discarded_samples``.
    """

    radiance: np.ndarray
    alpha: np.ndarray
    metadata: Dict[str, Any] = field(default_factory=dict)


def _is_toml_text(scene: str) -> bool:
    """TOML text holds a newline or a table header; a path holds neither."""
    return "\n" in scene or scene.lstrip().startswith("[")


def render(
    scene: Union[str, "os.PathLike[str]"],
    *,
    frame: Optional[int] = None,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
) -> Frame:
    """Render one frame of a scene.

    Args:
        scene: a scene file's path (``str`` or ``os.PathLike``), or the TOML text of one
            (relative paths in it resolve against the current directory). The keys are
            those of docs/scene-format.md.
        frame: which frame of a sequence (0-based; default 0).
        spp: samples per pixel, overriding ``film.spp``.
        seed: the random seed, overriding the scene's; the same seed and spp give the same
            pixels as ``heliodon render --seed … --spp …``, bit for bit.
        threads: worker threads for this call (default: all cores).

    Returns:
        A :class:`Frame`. The GIL is released while rendering.

    Raises:
        ValueError: an invalid scene, frame index or option (the CLI's one-line message).
        OSError: a scene file that cannot be read.
    """
    if isinstance(scene, os.PathLike) or (isinstance(scene, str) and not _is_toml_text(scene)):
        path = os.fspath(scene)
        if not os.path.exists(path):
            raise FileNotFoundError(2, "no such scene file", path)
        radiance, alpha, metadata = _heliodon.render(
            path, True, ".", frame, spp, seed, threads
        )
    elif isinstance(scene, str):
        radiance, alpha, metadata = _heliodon.render(
            scene, False, os.getcwd(), frame, spp, seed, threads
        )
    else:
        raise TypeError(f"scene must be a path or TOML text, not {type(scene).__name__}")
    return Frame(radiance=radiance, alpha=alpha, metadata=metadata)
