"""heliodon.render and heliodon.Scene: scenes as files, TOML text, dicts or editable objects;
frames as numpy arrays."""

from __future__ import annotations

import copy
import os
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterable, List, Optional, Union

import numpy as np

from . import _heliodon

#: The scene file's size limit (heliodon-fs), bytes.
_SCENE_LIMIT = 16 << 20

Progress = Union[None, bool, str, Callable[[int, int], Any]]


@dataclass(frozen=True)
class Frame:
    """One rendered frame.

    Attributes:
        radiance: (H, W, 3) float32, linear Rec.709 radiance, W·m⁻²·sr⁻¹ — the values
            ``heliodon render`` writes to the frame's EXR.
        alpha: (H, W) float32 coverage in [0, 1] (1 where a surface was hit).
        shadow: (H, W, 3) float32 shadow ratio on holdout surfaces (the ``_shadow`` EXR
            layer), or None when the scene has no holdout.
        metadata: ``frame`` (index), ``time`` (ISO 8601 or None), ``sun_direction``
            (world-frame unit vector or None), ``spp``, ``mean_spp``, ``seed``,
            ``discarded_samples``.
    """

    radiance: np.ndarray
    alpha: np.ndarray
    shadow: Optional[np.ndarray] = None
    metadata: Dict[str, Any] = field(default_factory=dict)


def _is_toml_text(scene: str) -> bool:
    """TOML text holds a newline or a table header; a path holds neither."""
    return "\n" in scene or scene.lstrip().startswith("[")


def _progress_callback(progress: Progress, label: str) -> Any:
    """A ``(rows_done, rows_total)`` callback and a closer: ``True``/``"tqdm"`` a tqdm bar
    (when tqdm is installed), ``"auto"`` a bar when tqdm is installed and stderr is a
    terminal, a callable itself, ``None``/``False`` nothing."""
    if callable(progress):
        return progress, lambda: None
    want = progress is True or progress == "tqdm" or (progress == "auto" and sys.stderr.isatty())
    if not want:
        return None, lambda: None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None, lambda: None
    bar = tqdm(total=0, desc=label, unit="row")

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar.close


class Scene:
    """A scene: the keys of a scene file (docs/scene-format.md) as nested dicts and lists,
    loaded from a path, TOML text or a dict and edited in Python.

    Tables are attributes (``scene.camera``, ``scene.film``, ``scene.sun``, ``scene.sky``,
    ``scene.tonemap``, ``scene.animation``; dicts you edit in place) and ``scene.shapes`` is
    the ``[[shape]]`` list. Every value is checked when the scene renders, with the scene
    file's messages (ValueError). Relative paths (meshes, maps) resolve against ``base``: the
    file's folder, or the current directory.

    Example::

        scene = heliodon.Scene("examples/bunny-day.toml")
        scene.sun["time"] = "2026-06-21T09:00:00+02:00"
        scene.shapes[0]["material"] = {"type": "diffuse", "reflectance": [0.8, 0.2, 0.2]}
        scene.film.update(width=160, height=120)
        frame = scene.render(spp=16, seed=1)
    """

    def __init__(self, source: Union[str, "os.PathLike[str]", Dict[str, Any], "Scene"], *, base: Optional[str] = None) -> None:
        self.base: str
        self.data: Dict[str, Any]
        if isinstance(source, Scene):
            self.data = copy.deepcopy(source.data)
            self.base = source.base if base is None else base
            return
        if isinstance(source, dict):
            self.data = copy.deepcopy(source)
            self.base = os.getcwd() if base is None else os.fspath(base)
            return
        if isinstance(source, os.PathLike) or (isinstance(source, str) and not _is_toml_text(source)):
            path = os.fspath(source)
            if not os.path.isfile(path):
                raise FileNotFoundError(2, "no such scene file", path)
            if os.path.getsize(path) > _SCENE_LIMIT:
                raise ValueError(f"{path}: larger than the scene file limit of 16 MiB")
            with open(path, encoding="utf-8") as f:
                text = f.read()
            self.data = _heliodon.scene_toml_to_dict(text)
            self.base = os.path.dirname(os.path.abspath(path)) if base is None else os.fspath(base)
            return
        if isinstance(source, str):
            self.data = _heliodon.scene_toml_to_dict(source)
            self.base = os.getcwd() if base is None else os.fspath(base)
            return
        raise TypeError(f"a scene is a path, TOML text, a dict or a Scene, not {type(source).__name__}")

    load = classmethod(lambda cls, path: cls(path))

    def _table(self, name: str) -> Dict[str, Any]:
        return self.data.setdefault(name, {})

    camera = property(lambda self: self._table("camera"), doc="``[camera]``: position, look_at, up (m), fov_deg.")
    film = property(lambda self: self._table("film"), doc="``[film]``: width, height (px), spp, seed, output.")
    sun = property(lambda self: self._table("sun"), doc="``[sun]``: zenith_deg/azimuth_deg or latitude_deg/longitude_deg/time.")
    sky = property(lambda self: self._table("sky"), doc="``[sky]``: model, turbidity, ground_albedo, …")
    tonemap = property(lambda self: self._table("tonemap"), doc="``[tonemap]``.")
    animation = property(lambda self: self._table("animation"), doc="``[animation]``: start, end, frames.")
    shapes = property(lambda self: self.data.setdefault("shape", []), doc="``[[shape]]``: each a dict (type, translate, scale, rotate_deg, material, …).")

    def __getitem__(self, key: str) -> Any:
        return self.data[key]

    def __setitem__(self, key: str, value: Any) -> None:
        self.data[key] = value

    def to_toml(self) -> str:
        """The scene as scene-file TOML text."""
        return _heliodon.scene_dict_to_toml(self.data)

    def frames(self) -> List[Optional[str]]:
        """Each frame's local time (ISO 8601; None where the sun is placed by angles)."""
        return _heliodon.scene_frames(self.to_toml(), False, self.base)

    def render(self, *, frame: Optional[int] = None, spp: Optional[int] = None, seed: Optional[int] = None,
               threads: Optional[int] = None, progress: Progress = "auto", spread: bool = False,
               splits: Optional[int] = None, light_samples: Optional[int] = None) -> Frame:
        """One frame (see :func:`heliodon.render`)."""
        return self.render_sequence([0 if frame is None else frame], spp=spp, seed=seed,
                                    threads=threads, progress=progress, spread=spread, splits=splits,
                                    light_samples=light_samples)[0]

    def render_sequence(self, frames: Optional[Iterable[int]] = None, *, spp: Optional[int] = None,
                        seed: Optional[int] = None, threads: Optional[int] = None,
                        progress: Progress = "auto", spread: bool = False,
                        splits: Optional[int] = None, light_samples: Optional[int] = None) -> List[Frame]:
        """Frames of the scene's ``[animation]`` (default: all of them), in memory.

        The same pixels as ``heliodon render``'s EXRs at the same seed and spp; the GIL is
        released while rendering, Ctrl-C raises KeyboardInterrupt within a row's time,
        ``progress`` is ``(rows_done, rows_total) -> None``, ``True`` (a tqdm bar), ``"auto"``
        (a bar when tqdm is installed and stderr is a terminal) or None.
        """
        text = self.to_toml()
        if frames is None:
            frames = range(len(_heliodon.scene_frames(text, False, self.base)))
        return _render(text, False, self.base, list(frames), spp, seed, threads, progress, spread, splits,
                       light_samples)

    def __repr__(self) -> str:
        return f"Scene({sorted(self.data)}, base={self.base!r})"


def _render(scene: str, is_path: bool, base: str, frames: List[int], spp: Optional[int], seed: Optional[int],
            threads: Optional[int], progress: Progress, spread: bool = False,
            splits: Optional[int] = None, light_samples: Optional[int] = None) -> List[Frame]:
    callback, close = _progress_callback(progress, "render")
    try:
        out = _heliodon.render_frames(scene, is_path, base, frames, spp, seed, threads, callback, spread,
                                      splits, light_samples)
    finally:
        close()
    return [Frame(radiance=r, alpha=a, shadow=s, metadata=m) for r, a, s, m in out]


def render(
    scene: Union[str, "os.PathLike[str]", Dict[str, Any], Scene],
    *,
    frame: Optional[int] = None,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Progress = "auto",
    spread: bool = False,
    splits: Optional[int] = None,
    light_samples: Optional[int] = None,
) -> Frame:
    """Render one frame of a scene.

    Args:
        scene: a scene file's path (``str`` or ``os.PathLike``), the TOML text of one
            (relative paths resolve against the current directory), a dict with the scene
            file's keys, or a :class:`Scene`. The keys are those of docs/scene-format.md.
        frame: which frame of a sequence (0-based; default 0).
        spp: samples per pixel, overriding ``film.spp``.
        seed: the random seed, overriding the scene's; the same seed and spp give the same
            pixels as ``heliodon render --seed … --spp …``, bit for bit.
        threads: worker threads for this call (default: all cores).
        progress: ``(rows_done, rows_total) -> None``, ``True`` for a tqdm bar, ``"auto"``
            (a bar when tqdm is installed and stderr is a terminal) or None.
        spread: spread sampling (``heliodon render --spread``; also ``film.spread``): ``spp``
            is the mean a pixel takes, the noisier pixels taking more in proportion to their
            noise; ``metadata["mean_spp"]`` says how many they took on average.
        splits: paths each camera sample continues from the surface it hits
            (``heliodon render --splits``; also ``film.splits``, default 1), sharing the
            camera ray and its light samples; 2–8 lower the error for the time where light
            bounced off other surfaces is most of the noise.
        light_samples: light samples at the surface a camera ray hits (``heliodon render
            --light-samples``; also ``film.light_samples``, default 1), each light sampled
            that many times there.

    Returns:
        A :class:`Frame`. The GIL is released while rendering; Ctrl-C raises
        KeyboardInterrupt within about a row's time.

    Raises:
        ValueError: an invalid scene, frame index or option (the CLI's one-line message).
        OSError: a scene file that cannot be read.
    """
    frames = [0 if frame is None else frame]
    if isinstance(scene, (Scene, dict)):
        return Scene(scene).render_sequence(frames, spp=spp, seed=seed, threads=threads, progress=progress,
                                            spread=spread, splits=splits, light_samples=light_samples)[0]
    if isinstance(scene, os.PathLike) or (isinstance(scene, str) and not _is_toml_text(scene)):
        path = os.fspath(scene)
        if not os.path.exists(path):
            raise FileNotFoundError(2, "no such scene file", path)
        return _render(path, True, ".", frames, spp, seed, threads, progress, spread, splits, light_samples)[0]
    if isinstance(scene, str):
        return _render(scene, False, os.getcwd(), frames, spp, seed, threads, progress, spread, splits,
                       light_samples)[0]
    raise TypeError(f"scene must be a path, TOML text, a dict or a Scene, not {type(scene).__name__}")
