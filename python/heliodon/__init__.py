"""heliodon: a physically based sun, sky and image-based-lighting toolkit, numpy in and out.

Modules:

* :mod:`heliodon.sun` — sun positions (NREL SPA, vectorised over times and places; pvlib's
  column names) and the named moments of a day (sunrise, sunset, solar noon, twilights).
* :mod:`heliodon.sky` — Preetham 1999, Hosek–Wilkie 2012 and the physically based atmosphere:
  linear Rec.709 radiance in W·m⁻²·sr⁻¹ along world-frame directions.
* :mod:`heliodon.image` — read/write .hdr .exr .pfm .png .tif .jpg as float32 (H, W, 3)
  arrays, and the tone-mapping operators.
* :func:`heliodon.render` — one frame of a scene file (a path or TOML text) → :class:`Frame`.

World frame (docs/conventions.md): +y up, −z North, +x East; a direction with zenith angle θ
and azimuth φ (clockwise from North) is ``(sin θ sin φ, cos θ, −sin θ cos φ)``.

Errors: bad input raises :class:`ValueError` carrying the command line's one-line message;
file-system trouble raises :class:`OSError`.
"""

from . import color, envmap, farm, image, sky, sun
from ._heliodon import __version__
from ._render import Frame, Scene, render

__all__ = ["Frame", "Scene", "__version__", "color", "envmap", "farm", "image", "render", "sky", "sun"]
