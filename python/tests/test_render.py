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


DAY = SCENE.replace(
    "[sun]\nzenith_deg = 40\nazimuth_deg = 200\n",
    '[sun]\nlatitude_deg = 55.7858\nlongitude_deg = 12.5233\ntime = "2026-06-21T12:00:00+02:00"\n'
    '[animation]\nstart = "2026-06-21T09:00:00+02:00"\nend = "2026-06-21T15:00:00+02:00"\nframes = 3\n',
).replace('output = "frame.exr"', 'output = "day.exr"')


def test_scene_from_a_path_a_dict_and_text_render_alike(scene_file):
    from_path = heliodon.Scene(scene_file)
    assert from_path.film["width"] == 24 and from_path.shapes[1]["type"] == "sphere"
    from_dict = heliodon.Scene(from_path.data)
    from_text = heliodon.Scene(SCENE)
    frames = [s.render(spp=2, seed=3, progress=None).radiance for s in (from_path, from_dict, from_text)]
    assert np.array_equal(frames[0], frames[1]) and np.array_equal(frames[0], frames[2])
    assert np.array_equal(frames[0], heliodon.render(from_path.data, spp=2, seed=3).radiance)


def test_editing_a_scene_changes_what_renders(cli, tmp_path):
    scene = heliodon.Scene(SCENE)
    before = scene.render(spp=2, seed=1)
    scene.shapes[1]["translate"] = [0.6, 0.3, 0]
    scene.shapes[1]["material"] = {"type": "diffuse", "reflectance": [0.9, 0.1, 0.1]}
    scene.sky["turbidity"] = 6.0
    scene.camera["look_at"] = [0.3, 0.3, 0]
    scene.sun.update(zenith_deg=70.0)
    after = scene.render(spp=2, seed=1)
    assert not np.array_equal(before.radiance, after.radiance)
    # The edited scene is the same scene as its TOML text run through the CLI, bit for bit.
    path = tmp_path / "edited.toml"
    path.write_text(scene.to_toml())
    subprocess.run([cli, "render", str(path), "--spp", "2", "--seed", "1"], check=True, capture_output=True)
    expected, _ = heliodon.image.read(tmp_path / "frame.exr")
    assert np.array_equal(after.radiance, expected)
    # Bad edits raise the scene file's message.
    scene.film["width"] = 0
    with pytest.raises(ValueError, match="width"):
        scene.render()


def test_render_sequence_equals_the_cli_frames(cli, tmp_path):
    scene = heliodon.Scene(DAY, base=str(tmp_path))
    times = scene.frames()
    assert len(times) == 3 and times[0].startswith("2026-06-21T")
    frames = scene.render_sequence(spp=2, seed=4)
    assert [f.metadata["frame"] for f in frames] == [0, 1, 2]
    assert [f.metadata["time"] for f in frames] == times
    path = tmp_path / "day.toml"
    path.write_text(DAY)
    subprocess.run([cli, "render", str(path), "--spp", "2", "--seed", "4"], check=True, capture_output=True)
    expected, _ = heliodon.image.read(tmp_path / "day_0002.exr")
    assert np.array_equal(frames[2].radiance, expected)
    assert not np.array_equal(frames[0].radiance, frames[2].radiance)


def test_progress_callback_sees_every_row():
    calls = []
    heliodon.render(SCENE, spp=2, seed=1, progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1] == (16, 16)
    assert all(a[0] <= b[0] for a, b in zip(calls, calls[1:]))
    # An exception in the callback stops the render and propagates.
    def fail(done, total):
        raise RuntimeError("stop")
    with pytest.raises(RuntimeError, match="stop"):
        heliodon.render(SCENE.replace("spp = 2", "spp = 4000"), progress=fail)


def test_two_threads_render_at_the_same_time():
    # Each render reports progress from its own calling thread only while its worker runs.
    # With the GIL released both renders are in flight at once, so the spans from first to
    # last report of the two overlap. (With the GIL held through a call, the second render
    # could not report before the first had returned: the spans would be disjoint.)
    import threading
    import time

    big = SCENE.replace("width = 24", "width = 48").replace("height = 16", "height = 64")
    log = {0: [], 1: []}

    def work(k):
        heliodon.render(big, spp=96, seed=k, threads=1,
                        progress=lambda done, total: log[k].append(time.perf_counter()))

    threads = [threading.Thread(target=work, args=(k,)) for k in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(log[0]) > 2 and len(log[1]) > 2
    # The last report of each is the final (total, total) after the worker ended.
    spans = [(log[k][0], log[k][-2]) for k in (0, 1)]
    assert spans[0][0] < spans[1][1] and spans[1][0] < spans[0][1], spans


def test_ctrl_c_interrupts_a_render():
    # A render of tens of seconds (8000 rows of 24 px × 300 spp on one thread), SIGINT from a
    # timer thread after 0.3 s: KeyboardInterrupt comes back at the next 20 ms poll, long
    # before the render could have finished (the 5 s bound is generous on purpose).
    import signal
    import threading
    import time

    huge = SCENE.replace("spp = 2", "spp = 300").replace("height = 16", "height = 8000")
    timer = threading.Timer(0.3, signal.raise_signal, args=(signal.SIGINT,))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        heliodon.render(huge, threads=1, progress=None)
    assert time.perf_counter() - start < 5.0
    # The module still renders afterwards.
    assert heliodon.render(SCENE, spp=1).radiance.shape == (16, 24, 3)


def test_spread_spends_the_spp_as_a_mean_and_matches_the_cli(cli, tmp_path):
    """``spread=True`` is ``heliodon render --spread``: the same pixels at the same seed and
    spp, a mean spp near the spp that is not every pixel's, and with ``adaptive_error`` in the
    scene a ValueError naming both."""
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    frame = heliodon.render(str(path), spp=16, seed=5, spread=True, progress=None)
    mean = frame.metadata["mean_spp"]
    assert 8 <= mean <= 64 and mean != 16, mean
    fixed = heliodon.render(str(path), spp=16, seed=5, progress=None)
    assert not np.array_equal(frame.radiance, fixed.radiance)
    subprocess.run([cli, "render", str(path), "--spp", "16", "--seed", "5", "--spread", "--overwrite"],
                   check=True, capture_output=True, cwd=tmp_path)
    exr, _ = heliodon.image.read(tmp_path / "frame.exr")
    assert np.array_equal(frame.radiance, exr)
    scene = heliodon.Scene(SCENE)
    scene.film["adaptive_error"] = 0.05
    with pytest.raises(ValueError, match="--spread"):
        scene.render(spp=16, spread=True, progress=None)


def test_splits_continue_several_paths_and_match_the_cli(cli, tmp_path):
    """``splits=4`` is ``heliodon render --splits 4``: the same pixels at the same seed, another
    image than one path, ``metadata["splits"]`` says so, and 0 is a ValueError naming the flag."""
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    frame = heliodon.render(str(path), spp=4, seed=5, splits=4, progress=None)
    assert frame.metadata["splits"] == 4
    one = heliodon.render(str(path), spp=4, seed=5, progress=None)
    assert one.metadata["splits"] == 1
    assert not np.array_equal(frame.radiance, one.radiance)
    subprocess.run([cli, "render", str(path), "--spp", "4", "--seed", "5", "--splits", "4", "--overwrite"],
                   check=True, capture_output=True, cwd=tmp_path)
    exr, _ = heliodon.image.read(tmp_path / "frame.exr")
    assert np.array_equal(frame.radiance, exr)
    with pytest.raises(ValueError, match="--splits"):
        heliodon.render(str(path), spp=4, splits=0, progress=None)
    lights = heliodon.render(str(path), spp=4, seed=5, splits=4, light_samples=2, progress=None)
    assert lights.metadata["light_samples"] == 2
    assert not np.array_equal(lights.radiance, frame.radiance)
