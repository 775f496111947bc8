"""heliodon.farm: the frames of a big study spread over a Dask cluster.

Each task renders one frame from the scene's TOML text (so a worker needs only heliodon
installed and the scene's files at the same paths), the same pixels as a single-process
:meth:`heliodon.Scene.render_sequence` at the same seed and spp.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Iterable, List, Optional, Union

from ._render import Frame, Scene, _render


def _render_frame(text: str, base: str, index: int, spp: Optional[int], seed: Optional[int],
                  threads: Optional[int]) -> Frame:
    """One frame on a worker (module-level, so Dask can pickle it by reference)."""
    return _render(text, False, base, [index], spp, seed, threads, None)[0]


def render(
    scene: Union[str, "os.PathLike[str]", Dict[str, Any], Scene],
    frames: Optional[Iterable[int]],
    client: Any,
    *,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
) -> List[Frame]:
    """Render ``frames`` (default: all) of ``scene`` over a ``dask.distributed.Client``.

    Args:
        scene: anything :class:`heliodon.Scene` accepts.
        frames: frame indices, or None for every frame of the scene's ``[animation]``.
        client: a ``dask.distributed.Client`` (``client.map`` / ``client.gather``).
        spp, seed: as :func:`heliodon.render`; the seed is the scene's when None.
        threads: render threads per task (default: all the worker's cores).

    Returns:
        The :class:`heliodon.Frame` of each requested frame, in order.

    Raises:
        ValueError: an invalid scene or frame index (checked here, before any task runs).
    """
    scene = Scene(scene)
    count = len(scene.frames())  # validates the scene on the client
    indices = list(range(count)) if frames is None else [int(i) for i in frames]
    bad = [i for i in indices if not 0 <= i < count]
    if bad:
        raise ValueError(f"frame {bad[0]} is outside the scene's {count} frame(s) [0, {count - 1}]")
    text = scene.to_toml()
    futures = client.map(
        _render_frame, [text] * len(indices), [scene.base] * len(indices), indices,
        [spp] * len(indices), [seed] * len(indices), [threads] * len(indices), pure=False,
    )
    return client.gather(futures)
