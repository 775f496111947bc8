"""heliodon.color against colour-science (an independent implementation of the CIE tables
and formulas)."""

import numpy as np
import pytest

import heliodon

colour = pytest.importorskip("colour")

CMFS = "CIE 1931 2 Degree Standard Observer"


def test_cmfs_are_the_cie_1931_tables():
    w, xyz = heliodon.color.cmf()
    assert w[0] == 360 and w[-1] == 830 and xyz.shape == (471, 3)
    # colour-science's table carries more digits; the CIE's own table 6, to 1e-6.
    np.testing.assert_allclose(xyz, colour.MSDS_CMFS[CMFS][w], atol=1e-6)


def test_d65_and_daylight_are_the_cie_tables():
    w, v = heliodon.color.illuminant("D65")
    np.testing.assert_allclose(v, colour.SDS_ILLUMINANTS["D65"][w], atol=1e-9)
    # CIE daylight at 5003 K (≈ D50): colour's own construction from the CCT.
    w, v = heliodon.color.illuminant("D5003")
    xy = colour.temperature.CCT_to_xy_CIE_D(5003)
    sd = colour.sd_CIE_illuminant_D_series(xy)
    np.testing.assert_allclose(v, sd[w], rtol=2e-3)
    with pytest.raises(ValueError, match="unknown illuminant"):
        heliodon.color.illuminant("F2")


def test_planck_equals_colour_with_the_same_constants():
    h, c, k = 6.62607015e-34, 299792458.0, 1.380649e-23
    w = np.array([300.0, 550.0, 1000.0, 2500.0])
    t = np.array([[1800.0], [5778.0], [10000.0]])
    ours = heliodon.color.planck(w, t)
    assert ours.shape == (3, 4)
    for row, temperature in zip(ours, t[:, 0]):
        ref = colour.colorimetry.planck_law(w * 1e-9, temperature, c1=2 * np.pi * h * c**2, c2=h * c / k)
        np.testing.assert_allclose(row, ref * 1e-9, rtol=1e-9)
    with pytest.raises(ValueError, match="temperature"):
        heliodon.color.planck(550.0, -1.0)


def test_spectra_to_xyz_xy_and_rec709_equal_colour():
    rng = np.random.default_rng(3)
    w = np.arange(360.0, 831.0)  # the observer's own grid: both sums see the same samples
    spectra = rng.uniform(0, 2, (5, len(w)))
    ours = heliodon.color.spectrum_to_xyz(w, spectra)
    cmfs = colour.MSDS_CMFS[CMFS]
    for s, xyz in zip(spectra, ours):
        sd = colour.SpectralDistribution(dict(zip(w, s)))
        # colour's "Integration" is Σ S x̄ Δλ; ours the trapezoid: they differ by the two
        # half-weighted end samples, where the CMFs are ~1e-4 of their peak.
        ref = colour.sd_to_XYZ(sd, cmfs, illuminant=colour.sd_ones(cmfs.shape), k=1, method="Integration")
        np.testing.assert_allclose(xyz, 100 * ref, rtol=1e-4)  # colour divides by 100 (reflectance %)
    np.testing.assert_allclose(heliodon.color.xyz_to_xy(ours), colour.XYZ_to_xy(ours), atol=1e-12)
    bt709 = colour.RGB_COLOURSPACES["ITU-R BT.709"]
    np.testing.assert_allclose(
        heliodon.color.xyz_to_rec709(ours),
        colour.XYZ_to_RGB(ours, bt709, apply_cctf_encoding=False), rtol=1e-6,
    )
    np.testing.assert_allclose(heliodon.color.rec709_to_xyz(heliodon.color.xyz_to_rec709(ours)), ours, rtol=1e-12)
    # Leading shapes are kept.
    assert heliodon.color.spectrum_to_xyz(w, spectra.reshape(5, 1, -1)).shape == (5, 1, 3)


def test_d65_white_point():
    w, v = heliodon.color.illuminant("D65")
    x, y = heliodon.color.xyz_to_xy(heliodon.color.spectrum_to_xyz(w, v))
    # CIE 015:2018 Table T.3: D65 (x, y) = (0.31272, 0.32903) for the 2° observer.
    assert abs(x - 0.31272) < 2e-5 and abs(y - 0.32903) < 2e-5
