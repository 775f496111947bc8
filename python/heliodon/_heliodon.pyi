"""Type stubs for the compiled module heliodon._heliodon (crates/heliodon-py)."""

from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

def sun_position(
    times_ns: npt.NDArray[np.int64],
    latitude: npt.NDArray[np.float64],
    longitude: npt.NDArray[np.float64],
    elevation: npt.NDArray[np.float64],
    pressure: npt.NDArray[np.float64],
    temperature: npt.NDArray[np.float64],
    delta_t: Optional[npt.NDArray[np.float64]],
    algorithm: str,
) -> Tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
]: ...
def sun_times(
    date: str, latitude: float, longitude: float, utc_offset: str, elevation: float
) -> Dict[str, Any]: ...
def sky_radiance(
    model: str,
    sun: Tuple[float, float, float],
    directions: npt.NDArray[np.float64],
    turbidity: float,
    albedo: float,
    aod: Optional[float] = None,
    angstrom: Optional[float] = None,
    ozone_du: Optional[float] = None,
    altitude_m: Optional[float] = None,
) -> npt.NDArray[np.float32]: ...
def image_read(path: str) -> Tuple[npt.NDArray[np.float32], Dict[str, Any]]: ...
def image_write(path: str, array: npt.NDArray[np.float32]) -> None: ...
def tonemap(
    array: npt.NDArray[np.float32], operator: str, params: List[Tuple[str, str]]
) -> npt.NDArray[np.float32]: ...
def render(
    scene: str,
    is_path: bool,
    base: str,
    frame: Optional[int] = None,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], Dict[str, Any]]: ...
