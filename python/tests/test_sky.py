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


def test_render_equals_heliodon_sky_render(cli, tmp_path):
    # The same bake as `heliodon sky render` (its linear EXR), with and without the sun.
    sky = heliodon.sky.HosekWilkie(3.0, 0.2)
    sun = direction(50.0, 135.0)
    for projection, extra, with_sun in (("latlong", [], True), ("angular", ["--no-sun"], False)):
        out = tmp_path / f"{projection}.exr"
        subprocess.run(
            [cli, "sky", "render", "--model", "hosek", "--turbidity", "3", "--albedo", "0.2",
             "--sun-zenith", "50", "--sun-azimuth", "135", "--projection", projection,
             "--width", "48", "-o", str(out), *extra],
            check=True, capture_output=True,
        )
        expected, _ = heliodon.image.read(out)
        ours = sky.render(sun, projection, 48, sun=with_sun)
        assert ours.shape == expected.shape and ours.dtype == np.float32
        np.testing.assert_array_equal(ours, expected)
    assert sky.render(sun, "latlong", 48).shape == (24, 48, 3)
    with pytest.raises(ValueError, match="projection"):
        sky.render(sun, "mercator", 48)


def test_luminance_and_spectra_agree_with_xyz():
    sky = heliodon.sky.Preetham(3.0)
    sun = direction(35.0, 170.0)
    dirs = direction(np.array([0.0, 30.0, 60.0, 85.0]), np.array([0.0, 90.0, 170.0, 300.0]))
    xyz = sky.xyz(sun, dirs)
    np.testing.assert_array_equal(sky.luminance(sun, dirs), xyz[:, 1])
    # A zenith sky of a few thousand cd/m² (clear day, sun 55° high).
    assert 1000.0 < xyz[0, 1] < 20000.0
    # The spectra integrated against the CIE observer give the model's own XYZ.
    w = np.arange(360.0, 831.0)
    spectra = sky.spectral_radiance(sun, dirs, w)
    assert spectra.shape == (4, len(w)) and np.all(spectra >= 0)
    np.testing.assert_allclose(heliodon.color.spectrum_to_xyz(w, spectra, absolute=True), xyz, rtol=2e-3)
    # Linear Rec.709 of that XYZ is the radiance (clipped at 0).
    rgb = np.maximum(heliodon.color.xyz_to_rec709(xyz / heliodon.color.K_M), 0)
    np.testing.assert_allclose(sky.radiance(sun, dirs), rgb, rtol=1e-5)


def test_the_sun_through_the_atmosphere():
    sky = heliodon.sky.HosekWilkie(3.0, 0.2)
    high, low = sky.sun(direction(20.0, 180.0)), sky.sun(direction(80.0, 180.0))
    # Direct normal illuminance of a clear noon sun: about 80–110 klx; lower, redder at 10°.
    assert 70_000 < high["illuminance_lux"] < 120_000
    assert low["illuminance_lux"] < 0.6 * high["illuminance_lux"]
    r, g, b = low["irradiance_rgb"]
    assert r > b
    # Irradiance = radiance × the disk's solid angle (6.8e-5 sr).
    np.testing.assert_allclose(high["spectral_irradiance"], high["spectral_radiance"] * high["solid_angle_sr"])
    assert 6.7e-5 < high["solid_angle_sr"] < 6.9e-5
    assert 5_000 < high["diffuse_horizontal_illuminance_lux"] < 40_000
