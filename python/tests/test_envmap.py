"""heliodon.envmap against `heliodon envmap convert` / `envmap sun`, and the sampling
density's normalisation."""

import json
import subprocess

import numpy as np
import pytest

import heliodon
from conftest import ROOT

CITY = ROOT / "examples" / "data" / "blender_city_1024x512.exr"


@pytest.fixture(scope="module")
def city():
    pixels, _ = heliodon.image.read(CITY)
    return pixels


def test_convert_equals_the_cli(cli, city, tmp_path):
    out = tmp_path / "probe.exr"
    subprocess.run([cli, "envmap", "convert", str(CITY), str(out), "--from", "latlong", "--to", "angular",
                    "--width", "64"], check=True, capture_output=True)
    expected, _ = heliodon.image.read(out)
    ours = heliodon.envmap.convert(city, "latlong", "angular", 64)
    assert ours.shape == (64, 64, 3)
    np.testing.assert_array_equal(ours, expected)
    with pytest.raises(ValueError, match="projection"):
        heliodon.envmap.convert(city, "latlong", "mercator", 64)


def test_find_sun_equals_the_cli(cli, city):
    out = subprocess.run([cli, "envmap", "sun", str(CITY), "--json"], check=True, capture_output=True, text=True)
    expected = json.loads(out.stdout)["sun"]
    sun = heliodon.envmap.find_sun(city)
    np.testing.assert_allclose(sun["direction"], expected["direction"], rtol=1e-12)
    np.testing.assert_allclose(sun["irradiance_rgb"], expected["irradiance_rgb_w_m2"], rtol=1e-12)
    assert sun["pixels"] == expected["pixels"]
    assert abs(sun["elevation_deg"] - expected["elevation_deg"]) < 1e-9
    # A uniform map has no sun.
    assert heliodon.envmap.find_sun(np.ones((32, 64, 3), np.float32)) is None


def test_sampling_density_is_normalised_and_follows_the_map(city):
    directions, pdf = heliodon.envmap.sample(city, 4000, seed=1)
    assert directions.shape == (4000, 3)
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose(heliodon.envmap.density(city, directions), pdf, rtol=1e-6)
    # ∫ p dω = 1, by the midpoint rule over the map's own pixels (the density is constant
    # over each pixel in texture space, dω = sin θ dθ dφ).
    h, w = city.shape[:2]
    theta = (np.arange(h) + 0.5) / h * np.pi
    phi = (np.arange(w) + 0.5) / w * 2 * np.pi
    t, p = np.meshgrid(theta, phi, indexing="ij")
    grid = heliodon.sky.direction(np.degrees(t), np.degrees(p)).reshape(-1, 3)
    integral = np.sum(heliodon.envmap.density(city, grid) * np.sin(t).ravel()) * (np.pi / h) * (2 * np.pi / w)
    assert abs(integral - 1.0) < 1e-3, integral
    # Samples gather where the map is bright: mostly above the horizon.
    assert np.mean(directions[:, 1] > 0) > 0.8
