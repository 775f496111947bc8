"""heliodon.render: a frame equals `heliodon render`'s EXR bit for bit at the same seed/spp."""

import os
import subprocess

import numpy as np
import pytest

import heliodon

SCENE = """
[camera]
position = [0, 1, 3]
look_at = [0, 0.3, 0]
[film]
width = 24
height = 16
spp = 2
output = "frame.exr"
[[shape]]
type = "plane"
size = [10, 10]
[[shape]]
type = "sphere"
radius = 0.3
translate = [0, 0.3, 0]
[sky]
model = "preetham"
[sun]
zenith_deg = 40
azimuth_deg = 200
"""


@pytest.fixture()
def scene_file(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(SCENE)
    return path


def test_frame_equals_the_cli_exr_bit_for_bit(cli, scene_file):
    subprocess.run(
        [cli, "render", str(scene_file), "--spp", "3", "--seed", "11", "--threads", "2"],
        check=True, capture_output=True, text=True,
    )
    expected, meta = heliodon.image.read(scene_file.parent / "frame.exr")
    frame = heliodon.render(scene_file, spp=3, seed=11, threads=2)
    assert frame.radiance.shape == (16, 24, 3) and frame.radiance.dtype == np.float32
    assert frame.alpha.shape == (16, 24)
    assert np.array_equal(frame.radiance, expected)
    assert frame.metadata["spp"] == 3 and frame.metadata["seed"] == 11
    # A different seed gives a different noisy frame: the comparison above can fail.
    other = heliodon.render(scene_file, spp=3, seed=12, threads=2)
    assert not np.array_equal(other.radiance, expected)


def test_toml_text_renders_the_same_as_the_file(scene_file):
    from_file = heliodon.render(str(scene_file), spp=1, seed=5)
    from_text = heliodon.render(SCENE, spp=1, seed=5)
    assert np.array_equal(from_file.radiance, from_text.radiance)
    # The sphere covers the middle of the frame; the sky the top corners.
    assert from_text.alpha[8, 12] == 1.0
    assert np.all(np.isfinite(from_text.radiance)) and from_text.radiance.min() >= 0


def test_bad_scene_raises_value_error_with_the_cli_message(cli, tmp_path):
    bad = SCENE.replace("width = 24", "width = 0")
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    out = subprocess.run([cli, "render", str(path)], capture_output=True, text=True)
    assert out.returncode == 2
    with pytest.raises(ValueError) as err:
        heliodon.render(path)
    assert out.stderr.strip().splitlines()[-1] == f"heliodon: {err.value}"
    with pytest.raises(ValueError, match="frame 3 is outside"):
        heliodon.render(SCENE, frame=3)
    with pytest.raises(FileNotFoundError):
        heliodon.render(os.path.join(str(tmp_path), "missing.toml"))
