"""heliodon.image: round trips through .exr .pfm .hdr .png (not yet .tif .jpg), tone mapping equal to the CLI's, errors."""

import subprocess

import numpy as np
import pytest

import heliodon


def sample_image(h=5, w=7):
    rng = np.random.default_rng(3)
    return (rng.random((h, w, 3)) * 4.0).astype(np.float32)


def test_exr_and_pfm_round_trip_exactly(tmp_path):
    image = sample_image()
    for ext in ("exr", "pfm"):
        path = tmp_path / f"a.{ext}"
        heliodon.image.write(path, image)
        back, meta = heliodon.image.read(path)
        assert back.dtype == np.float32 and back.shape == image.shape
        assert np.array_equal(back, image), ext
        assert (meta["width"], meta["height"]) == (7, 5)


def test_hdr_round_trip_within_rgbe_precision(tmp_path):
    image = sample_image()
    heliodon.image.write(tmp_path / "a.hdr", image)
    back, meta = heliodon.image.read(tmp_path / "a.hdr")
    # RGBE keeps 8 mantissa bits of the largest channel: relative error ≤ 2⁻⁸ of it.
    largest = image.max(axis=2, keepdims=True)
    assert np.all(np.abs(back - image) <= largest * 2.0**-7)


def test_png_round_trip_within_8_bit_srgb(tmp_path):
    image = np.clip(sample_image() / 4.0, 0, 1)
    heliodon.image.write(tmp_path / "a.png", image)
    back, _ = heliodon.image.read(tmp_path / "a.png")
    # sRGB-encoded 8 bits: a step is at most ~1/255 × the EOTF's largest slope (≈ 2.4).
    assert np.max(np.abs(back - image)) < 2.4 / 255 * 1.01 + 1e-6
    # And the encoded code values round-trip exactly: re-writing gives the same file.
    heliodon.image.write(tmp_path / "b.png", back)
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_grayscale_is_written_as_three_equal_channels(tmp_path):
    gray = np.linspace(0, 1, 12, dtype=np.float32).reshape(3, 4)
    heliodon.image.write(tmp_path / "g.pfm", gray)
    back, _ = heliodon.image.read(tmp_path / "g.pfm")
    assert np.array_equal(back, np.repeat(gray[:, :, None], 3, axis=2))


@pytest.mark.parametrize("operator, params", [("reinhard2002", {"key": 0.36}), ("aces", {}),
                                              ("drago2003", {})])
def test_tonemap_equals_the_cli(cli, tmp_path, operator, params):
    image = sample_image()
    heliodon.image.write(tmp_path / "in.exr", image)
    # To a .pfm the CLI writes the display values as float32, unquantised.
    flags = [f"--param={k}={v}" for k, v in params.items()]
    subprocess.run(
        [cli, "tonemap", str(tmp_path / "in.exr"), "-o", str(tmp_path / "out.pfm"),
         "--operator", operator, *flags],
        check=True, capture_output=True, text=True,
    )
    expected, _ = heliodon.image.read(tmp_path / "out.pfm")
    ours = heliodon.image.tonemap(image, operator, **params)
    assert ours.dtype == np.float32 and 0 <= ours.min() and ours.max() <= 1
    assert np.array_equal(ours, expected)


def test_errors(tmp_path):
    with pytest.raises(OSError):
        heliodon.image.read(tmp_path / "missing.exr")
    with pytest.raises(ValueError, match="extension"):
        heliodon.image.write(tmp_path / "a.bmp", sample_image())
    bad = sample_image()
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError):
        heliodon.image.write(tmp_path / "nan.exr", bad)
    assert not (tmp_path / "nan.exr").exists()
    with pytest.raises(ValueError, match="operator"):
        heliodon.image.tonemap(sample_image(), "nope")
    with pytest.raises(ValueError, match="shape"):
        heliodon.image.write(tmp_path / "a.exr", np.zeros((2, 2, 4)))


def _bracket(tmp_path):
    # A synthetic scene (a horizontal ramp of radiance over 3 decades) photographed at three
    # exposures by an sRGB camera: 8-bit codes of clip(L t).
    x = np.linspace(-3, 0, 96)
    radiance = np.repeat((10.0 ** x)[None, :, None], 48, axis=0) * np.array([1.0, 0.8, 0.6])
    paths, times = [], [1.0, 8.0, 64.0]
    for i, t in enumerate(times):
        v = np.clip(radiance * t, 0, 1)
        code = np.round(255 * np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055))
        paths.append(tmp_path / f"b{i}.png")
        heliodon.image.write(paths[-1], heliodon.image._srgb_eotf(code.astype(np.uint8)))
    return paths, times, radiance


def test_merge_equals_heliodon_merge(cli, tmp_path):
    paths, times, radiance = _bracket(tmp_path)
    out = tmp_path / "cli.exr"
    subprocess.run([cli, "merge", *map(str, paths), "--times", ",".join(map(str, times)), "-o", str(out),
                    "--save-response", str(tmp_path / "g.csv")], check=True, capture_output=True)
    expected, _ = heliodon.image.read(out)
    merged = heliodon.image.merge(paths, times)
    np.testing.assert_array_equal(merged["radiance"], expected)
    assert merged["response"].shape == (3, 256) and merged["method"] == "debevec1997"
    # The recovered radiance is proportional to the scene's over the ramp (log-RMS < 0.1).
    ratio = np.log(merged["radiance"][24, 8:-8] / radiance[24, 8:-8])
    assert np.std(ratio) < 0.1
    # Arrays of camera codes give the same merge as their files; a saved response reads back.
    arrays = [(np.clip(np.round(_codes(p)), 0, 255)).astype(np.uint8) for p in paths]
    np.testing.assert_array_equal(heliodon.image.merge(arrays, times)["radiance"], expected)
    again = heliodon.image.merge(paths, times, response=tmp_path / "g.csv")
    assert again["method"] == "file"
    with pytest.raises(ValueError, match="domain"):
        heliodon.image.merge(paths, times, domain="cubic")


def _codes(path):
    """The 8-bit codes of an sRGB PNG, from its linear read-back."""
    v = heliodon.image.read(path)[0].astype(np.float64)
    return 255 * np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)


def test_align_and_fuse(tmp_path):
    paths, times, _ = _bracket(tmp_path)
    assert heliodon.image.align(paths, times) == [(0, 0)] * 3
    fused = heliodon.image.fuse(paths)
    assert fused.shape == (48, 96, 3) and 0 <= fused.min() and fused.max() <= 1
