"""Bad input: each function raises ValueError (or OSError for files) carrying the message the
command line prints after `heliodon: ` for the same input."""

import subprocess

import numpy as np
import pytest

import heliodon
from conftest import ROOT

CITY = str(ROOT / "examples" / "data" / "blender_city_1024x512.exr")


def cli_message(cli, *args):
    out = subprocess.run([cli, *args], capture_output=True, text=True)
    assert out.returncode == 2, out.stderr
    line = out.stderr.strip().splitlines()[-1]
    assert line.startswith("heliodon: ")
    return line[len("heliodon: "):]


def test_sky_parameter_out_of_range(cli):
    expected = cli_message(cli, "sky", "eval", "--model", "hosek", "--turbidity", "50", "--sun-zenith", "40",
                           "--sun-azimuth", "0", "--view-zenith", "10", "--view-azimuth", "0")
    with pytest.raises(ValueError) as err:
        heliodon.sky.HosekWilkie(50.0).radiance(heliodon.sky.direction(40, 0), heliodon.sky.direction(10, 0))
    assert str(err.value) == expected


def test_unknown_tone_mapper(cli, tmp_path):
    expected = cli_message(cli, "tonemap", CITY, "-o", str(tmp_path / "x.png"), "--operator", "reinhart")
    with pytest.raises(ValueError) as err:
        heliodon.image.tonemap(np.ones((2, 2, 3), np.float32), "reinhart")
    assert str(err.value) == expected


def test_unknown_projection(cli, tmp_path):
    expected = cli_message(cli, "envmap", "convert", CITY, str(tmp_path / "x.exr"), "--from", "latlong",
                           "--to", "mercator")
    pixels, _ = heliodon.image.read(CITY)
    with pytest.raises(ValueError) as err:
        heliodon.envmap.convert(pixels, "latlong", "mercator", 64)
    assert expected.endswith(str(err.value)) or str(err.value) in expected


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(OSError):
        heliodon.image.read(tmp_path / "missing.exr")
    (tmp_path / "folder.exr").mkdir()
    with pytest.raises(OSError, match="directory"):
        heliodon.image.read(tmp_path / "folder.exr")
    with pytest.raises(ValueError, match="NaN|Inf|finite"):
        heliodon.image.write(tmp_path / "nan.exr", np.full((2, 2, 3), np.nan, np.float32))
    assert not (tmp_path / "nan.exr").exists()
    with pytest.raises(FileNotFoundError):
        heliodon.Scene(tmp_path / "missing.toml")


def test_scene_values_of_the_wrong_type():
    with pytest.raises(TypeError, match="camera.position"):
        heliodon.Scene({"camera": {"position": object()}}).to_toml()
    with pytest.raises(ValueError):
        heliodon.Scene("[camera\nposition = 1")
