"""heliodon.sky against `heliodon sky eval` (the same models, the CLI's f64 numbers)."""

import json
import subprocess

import numpy as np
import pytest

import heliodon
from heliodon.sky import direction


def cli_rgb(cli, model, sun_zenith, sun_azimuth, view_zenith, view_azimuth, turbidity=3.0, albedo=0.2):
    out = subprocess.run(
        [cli, "sky", "eval", "--model", model, "--turbidity", str(turbidity), "--albedo", str(albedo),
         "--sun-zenith", str(sun_zenith), "--sun-azimuth", str(sun_azimuth),
         "--view-zenith", str(view_zenith), "--view-azimuth", str(view_azimuth), "--json"],
        check=True, capture_output=True, text=True,
    )
    return np.array(json.loads(out.stdout)["rgb"])


@pytest.mark.parametrize("sky, name", [(heliodon.sky.Preetham(3.0), "preetham"),
                                       (heliodon.sky.HosekWilkie(3.0, 0.2), "hosek")])
def test_radiance_equals_the_cli(cli, sky, name):
    sun = direction(40.0, 200.0)
    views = [(10.0, 0.0), (60.0, 200.0), (85.0, 90.0), (30.0, 300.0)]
    dirs = np.array([direction(z, a) for z, a in views])
    rgb = sky.radiance(sun, dirs)
    assert rgb.shape == (4, 3) and rgb.dtype == np.float32
    for i, (z, a) in enumerate(views):
        expected = cli_rgb(cli, name, 40.0, 200.0, z, a)
        np.testing.assert_allclose(rgb[i], expected.astype(np.float32), rtol=1e-6, atol=0)


def test_below_the_horizon_is_black_and_the_sky_is_bright_above():
    sky = heliodon.sky.Preetham(3.0)
    dirs = np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
    rgb = sky.radiance(direction(30.0, 180.0), dirs)
    assert np.all(rgb[0] == 0)
    # A clear zenith sky is some W·m⁻²·sr⁻¹ per channel (thousands of cd/m²), bluer than red.
    assert 1.0 < rgb[1, 2] < 100.0 and rgb[1, 2] > rgb[1, 0]


def test_atmosphere_parameters_reach_the_model():
    dirs = direction(np.array([20.0, 70.0]), 180.0)
    clear = heliodon.sky.Atmosphere(aod=0.05).radiance(direction(30.0, 180.0), dirs)
    hazy = heliodon.sky.Atmosphere(aod=0.5).radiance(direction(30.0, 180.0), dirs)
    assert np.all(np.isfinite(clear)) and not np.array_equal(clear, hazy)


def test_non_unit_direction_raises_value_error():
    sky = heliodon.sky.Preetham()
    with pytest.raises(ValueError, match=r"directions\[1\] \(0, 2, 0\) is not a unit vector"):
        sky.radiance(direction(30.0, 180.0), [[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]])
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        sky.radiance(direction(30.0, 180.0), np.zeros((2, 2)))
