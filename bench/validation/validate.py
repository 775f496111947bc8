#!/usr/bin/env python3
"""heliodon's atmosphere against references nobody on the project wrote (issue 12).

References, all with the same inputs as heliodon:
  * measured sky luminance and chromaticity, Kider et al. 2014 (Cornell, 2013-05-27);
  * measured twilight illuminance, Spitschan et al. 2016 (rural site), and the AMS Glossary;
  * the Hosek-Wilkie authors' reference code outputs (992 directions), against heliodon's port;
  * DISORT (disortpp, 32 streams, plane-parallel) with heliodon's own optical depths, single-
    scattering albedo and phase functions; and pseudo-spherical DISORT (16 streams, fluxes) for
    the global horizontal illuminance with the sun low, +30° to +0.5°;
  * SPECTRL2 (pvlib.spectrum.spectrl2) for the direct normal illuminance.

heliodon's side is the example `validation_eval` of heliodon-sky (built in release). The script
prints the issue's target table and writes docs/validation.md with its plots.

    python3 -m venv bench/validation/.venv
    bench/validation/.venv/bin/pip install numpy scipy pvlib disortpp matplotlib
    cargo build --release -p heliodon-sky --example validation_eval
    bench/validation/.venv/bin/python bench/validation/validate.py
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
DATA = HERE / "data"
WL = np.arange(360.0, 831.0, 10.0)

# Ground: the grass spectral albedo of Feister & Grewe 1995 (Photochem. Photobiol. 62, 736),
# 360–800 nm every 10 nm, the ground Bruneton 2017 gives the same measurements (his
# clear-sky-models, atmosphere/atmosphere.cc); held at its 800 nm value up to 830 nm.
GRASS_ALBEDO_360_800 = [
    0.018, 0.019, 0.019, 0.020, 0.022, 0.024, 0.027, 0.029, 0.030, 0.031, 0.032, 0.032, 0.032,
    0.033, 0.035, 0.040, 0.055, 0.073, 0.084, 0.089, 0.089, 0.079, 0.069, 0.063, 0.061, 0.057,
    0.052, 0.051, 0.048, 0.042, 0.039, 0.035, 0.035, 0.043, 0.087, 0.156, 0.234, 0.334, 0.437,
    0.513, 0.553, 0.571, 0.579, 0.581, 0.587]
GRASS = ":".join(f"{a:g}" for a in GRASS_ALBEDO_360_800 + [GRASS_ALBEDO_360_800[-1]] * 3)
# Kider day: AERONET Egbert level 1.5 (as Bruneton 2017), LICENSES.txt / data/README.md; the
# grey `albedo` (0.067, the grass weighted by ȳ) is what the analytic models get.
KIDER_ATM = dict(tau550=0.095, alpha=1.05, ozone_du=330, albedo=0.067, albedo_spectrum=GRASS,
                 altitude_m=250)
# Spitschan rural site: Cherry Springs, about 700 m; aerosol not measured: a clear rural sky.
TWILIGHT_ATM = dict(tau550=0.08, alpha=1.3, ozone_du=330, albedo=0.15, altitude_m=700)


class Heliodon:
    """The validation_eval example, one long-lived process."""

    def __init__(self, binary):
        self.p = subprocess.Popen([str(binary)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  text=True, bufsize=1)

    def ask(self, line):
        self.p.stdin.write(line + "\n")
        self.p.stdin.flush()
        answer = self.p.stdout.readline()
        if not answer:
            raise RuntimeError(f"validation_eval died on {line!r}")
        return answer.split()[1:]

    def atm(self, extra=None, **kw):
        cfg = dict(kw)
        cfg.update(extra or {})
        return float(self.ask("atm " + " ".join(f"{k}={v}" for k, v in cfg.items()))[0])

    def model(self, name, turbidity, albedo):
        self.ask(f"model {name} {turbidity} {albedo}")

    def sun(self, elevation, azimuth):
        return float(self.ask(f"sun {elevation} {azimuth}")[0])

    def dir(self, elevation, azimuth):
        return [float(v) for v in self.ask(f"dir {elevation} {azimuth}")]

    def spec(self, elevation, azimuth):
        return np.array([float(v) for v in self.ask(f"spec {elevation} {azimuth}")])

    def irr(self):
        return [float(v) for v in self.ask("irr")]

    def vec(self, cmd):
        return np.array([float(v) for v in self.ask(cmd)])


def angle_between(e1, a1, e2, a2):
    e1, a1, e2, a2 = map(np.radians, (e1, a1, e2, a2))
    c = np.sin(e1) * np.sin(e2) + np.cos(e1) * np.cos(e2) * np.cos(a1 - a2)
    return np.degrees(np.arccos(np.clip(c, -1, 1)))


# ----------------------------------------------------------------------------- Kider
def load_kider():
    import csv
    rows = [r for r in csv.DictReader(l for l in open(DATA / "kider_2013_luminance.csv")
                                      if not l.startswith("#"))]
    scans = {}
    for r in rows:
        if r["day"] != "2013-05-27" or int(r["index"]) == 0:  # sample 0 unreliable
            continue
        scans.setdefault(r["time_local_edt"], []).append(r)
    return scans


def sun_position_kider(time_edt):
    import pandas as pd
    import pvlib
    t = pd.Timestamp(f"2013-05-27 {time_edt.replace('.', ':')}", tz="Etc/GMT+4")
    # Mid-scan: the 81 samples take about 5.7 minutes (pyranometer log).
    t = t + pd.Timedelta(minutes=2.85)
    sp = pvlib.solarposition.get_solarposition(t, 42.4434, -76.4820, altitude=250)
    return float(sp["apparent_elevation"].iloc[0]), float(sp["azimuth"].iloc[0])


def symmetry_azimuth(scan, guess):
    """Axis of mirror symmetry of the measured sky (log luminance per elevation ring, periodic
    linear interpolation), searched within ±35° of `guess` (the SPA azimuth)."""
    rings = {}
    for r in scan:
        rings.setdefault(float(r["elevation_deg"]), []).append(
            (float(r["azimuth_cw_deg"]), math.log(float(r["Y_cd_m2"]))))
    best = None
    for axis in np.arange(guess - 35, guess + 35, 0.1):
        cost = 0.0
        for e, pts in rings.items():
            if len(pts) < 8:
                continue
            pts.sort()
            a = np.array([p[0] for p in pts])
            y = np.array([p[1] for p in pts])
            d = np.linspace(5, 175, 35)
            f = lambda x: np.interp(np.mod(x, 360), a, y, period=360)
            cost += np.sum((f(axis + d) - f(axis - d)) ** 2)
        if best is None or cost < best[0]:
            best = (cost, axis)
    return float(best[1] % 360)


def kider(h, model=None):
    scans = load_kider()
    out = []
    for time_edt, scan in sorted(scans.items()):
        elev, az_spa = sun_position_kider(time_edt)
        az = symmetry_azimuth(scan, az_spa - 13)  # scanner origin drifts −7 to −19° (data notes)
        if model:
            h.model(*model)
        h.sun(elev, az)
        for r in scan:
            e, a = float(r["elevation_deg"]), float(r["azimuth_cw_deg"])
            y, x, yy, *_ = h.dir(e, a)
            out.append(dict(time=time_edt, sun_elev=elev, sun_az=az, az_spa=az_spa, elev=e, az=a,
                            gamma=float(angle_between(e, a, elev, az)),
                            meas=float(r["Y_cd_m2"]), mx=float(r["x"]), my=float(r["y"]),
                            model=y, x=x, y=yy))
    return out


def kider_stats(points):
    g = np.array([p["gamma"] for p in points])
    ratio = np.array([p["model"] / p["meas"] for p in points])
    dxy = np.array([math.hypot(p["x"] - p["mx"], p["y"] - p["my"]) for p in points])
    aureole = (g >= 10) & (g <= 25)
    body = g > 25
    return dict(
        aureole_median_ratio=float(np.median(ratio[aureole])),
        body_rms=float(np.sqrt(np.mean((ratio[body] - 1) ** 2))),
        body_bias=float(np.mean(ratio[body] - 1)),
        chroma_rms=float(np.sqrt(np.mean(dxy[body] ** 2))),
        zenith_median_ratio=float(np.median(ratio[np.array([p["elev"] > 89 for p in points])])),
        horizon_median_ratio=float(np.median(ratio[np.array([p["elev"] < 13 for p in points]) & body])),
        n_aureole=int(aureole.sum()), n_body=int(body.sum()))


# -------------------------------------------------------------------------- twilight
def load_spitschan():
    a = np.genfromtxt(DATA / "spitschan2016_rural_twilight.csv", delimiter=",", names=True,
                      skip_header=1,
                      )
    return a


def twilight(h, extra):
    h.atm(extra, **TWILIGHT_ATM)
    elevations = np.arange(10.0, -18.01, -1.0)
    ghi, zen = [], []
    for e in elevations:
        h.sun(e, 270.0)
        ghi.append(h.irr()[2])
        zen.append(h.dir(90, 0)[0])
    return elevations, np.array(ghi), np.array(zen)


def twilight_terms(h, extra):
    """Ratio to the Spitschan median at 0, −2, −4, −6° with one term changed at a time, and
    the share of the diffuse illuminance from below 6° elevation (a tree line)."""
    sp = load_spitschan()
    elevations = (0.0, -2.0, -4.0, -6.0)
    meas = [float(sp["E_median_lux"][sp["sun_elevation_deg"] == e][0]) for e in elevations]
    variants = [("as configured", {}), ("no aerosol", dict(tau550=0.0)),
                ("τ₅₅₀ = 0.3", dict(tau550=0.3)), ("isotropic multiple scattering", dict(ms="isotropic")),
                ("ground albedo 0", dict(albedo=0.0)), ("no ozone", dict(ozone_du=0.0))]
    out = {}
    for label, change in variants:
        h.atm(dict(extra, **change), **TWILIGHT_ATM)
        ratios = []
        for e, m in zip(elevations, meas):
            h.sun(e, 270.0)
            ratios.append(h.irr()[2] / m)
        out[label] = ratios
    h.atm(extra, **TWILIGHT_ATM)
    el = np.arange(0.25, 90, 0.5)
    az = np.arange(2.5, 360, 5.0)
    low = {}
    for e in (0.0, -4.0):
        h.sun(e, 0.0)
        lum = np.array([[h.dir(v, a)[0] for a in az] for v in el])
        de = lum * (np.sin(np.radians(el)) * np.cos(np.radians(el)))[:, None]
        low[str(e)] = float(de[el < 6].sum() / de.sum())
    return dict(ratios=out, below_6deg_share=low)


# ---------------------------------------------------------------------------- SPECTRL2
def cie_y():
    a = np.genfromtxt(DATA / "cie1931_2deg_cmf_1nm.csv", delimiter=",", skip_header=0)
    a = a[~np.isnan(a[:, 0])]
    return a[:, 0], a[:, 2]


def illuminance(wl, spectrum):
    """683 ∫ E ȳ dλ over 360–830 nm, 1 nm trapezoids of the linear interpolant."""
    lw, ybar = cie_y()
    e = np.interp(lw, wl, spectrum, left=0, right=0)
    return 683.0 * np.trapezoid(e * ybar, lw)


def spectrl2_dni_lux(elevation, tau550, alpha, ozone_du, pwat_cm, etr_grid):
    """SPECTRL2's direct-beam transmittance times heliodon's extraterrestrial spectrum on its
    grid (so both use the same sun), integrated against ȳ: 'same inputs'."""
    import pvlib
    z = 90.0 - elevation
    am = pvlib.atmosphere.get_relative_airmass(z, model="kasten1966")
    tau500 = tau550 * (500 / 550) ** (-alpha)
    s = pvlib.spectrum.spectrl2(apparent_zenith=z, aoi=0.0, surface_tilt=0.0, ground_albedo=0.2,
                                surface_pressure=101325.0, relative_airmass=am,
                                precipitable_water=pwat_cm, ozone=ozone_du / 1000.0,
                                aerosol_turbidity_500nm=tau500, dayofyear=172, alpha=alpha)
    wl = np.asarray(s["wavelength"]).ravel()
    t = np.asarray(s["dni"]).ravel() / np.asarray(s["dni_extra"]).ravel()
    t_grid = np.interp(WL, wl, t)
    return illuminance(WL, etr_grid * t_grid), t_grid


# ------------------------------------------------------------------------------- DISORT
_GAUSS = {}


def legendre_moments(phase, nmom, n=2000):
    """Legendre moments χ_l = ½ ∫ p̂(μ) P_l(μ) dμ of a phase function normalised to 4π."""
    if n not in _GAUSS:
        _GAUSS[n] = np.polynomial.legendre.leggauss(n)
    mu, w = _GAUSS[n]
    p = phase(mu)
    p = p / (0.5 * np.sum(w * p))
    out = np.zeros(nmom + 1)
    p_prev, p_cur = np.ones_like(mu), mu.copy()
    out[0] = 1.0
    out[1] = 0.5 * np.sum(w * p * p_cur)
    for l in range(2, nmom + 1):
        p_next = ((2 * l - 1) * mu * p_cur - (l - 1) * p_prev) / l
        out[l] = 0.5 * np.sum(w * p * p_next)
        p_prev, p_cur = p_cur, p_next
    return out


def cornette_shanks(g):
    return lambda mu: (1 - g * g) * (1 + mu * mu) / ((2 + g * g) * (1 + g * g - 2 * g * mu) ** 1.5)


def us76_relative_density(z_m):
    """US Standard Atmosphere 1976 density / sea level at geometric altitude (as rayleigh.rs)."""
    layers = [(0, 288.15, -6.5), (11, 216.65, 0), (20, 216.65, 1.0), (32, 228.65, 2.8),
              (47, 270.65, 0), (51, 270.65, -2.8), (71, 214.65, -2.0)]
    k = 9.80665 * 28.9644 / 8.31432
    h = 6356.766 * (z_m / 1000) / (6356.766 + z_m / 1000)
    out = np.zeros_like(h)
    ln_p = 0.0
    for i, (hb, tb, lapse) in enumerate(layers):
        top = layers[i + 1][0] if i + 1 < len(layers) else np.inf
        hh = np.minimum(h, top) - hb
        t = tb + lapse * hh
        d = -k * hh / tb if lapse == 0 else k / lapse * np.log(tb / t)
        sel = (h >= hb) & (h <= top)
        out[sel] = (np.exp(ln_p + d) * 288.15 / t)[sel]
        if np.isfinite(top):
            tt = tb + lapse * (top - hb)
            ln_p += -k * (top - hb) / tb if lapse == 0 else k / lapse * math.log(tb / tt)
    return out


def disort_sky(tau_r, tau_m, tau_o, ssa_m, aerosol_moments, albedo, sun_elev, view_elevs,
               view_rel_az, nstr=32, nmom=128):
    """Radiance per unit normal solar irradiance (sr⁻¹) at the ground, plane-parallel, on the
    layers of disort_layers (heliodon's profiles)."""
    import disortpp as d
    _, dr, dm, do = disort_layers(tau_r, tau_m, tau_o)
    nl = len(dr)
    cfg = d.DisortConfig(nl, nstr, nmom)
    cfg.flags.use_lambertian_surface = True
    cfg.flags.use_user_mu = True
    cfg.flags.use_user_tau = True
    cfg.flags.intensity_corr_nakajima = True
    cfg.num_user_tau = 1
    cfg.num_user_mu = len(view_elevs)
    cfg.num_phi = len(view_rel_az)
    cfg.allocate()
    ray = np.zeros(nmom + 1)
    ray[0], ray[2] = 1.0, 0.1
    dtau, ssa, mom = [], [], []
    for k in range(nl):
        scat_r, scat_m = dr[k], ssa_m * dm[k]
        ext = dr[k] + dm[k] + do[k]
        dtau.append(ext)
        ssa.append((scat_r + scat_m) / ext if ext > 0 else 0.0)
        mom.append(list((scat_r * ray + scat_m * aerosol_moments[: nmom + 1]) /
                        max(scat_r + scat_m, 1e-30)))
    cfg.delta_tau = dtau
    cfg.single_scat_albedo = ssa
    cfg.phase_function_moments = mom
    total = float(np.sum(dtau))
    cfg.tau_user = [total]
    # DISORT's user μ are cosines of the polar angle; downwelling radiance at the ground:
    # negative μ (looking up means light travelling down).
    order = np.argsort([-math.sin(math.radians(e)) for e in view_elevs])
    cfg.mu_user = [-math.sin(math.radians(view_elevs[k])) for k in order]
    # DISORT's φ is the azimuth of the scattered beam: a view at azimuth Δφ from the sun sees
    # light travelling at Δφ + 180° ... the convention: φ − φ0 = 0 is forward scattering.
    cfg.phi_user = [float(a) for a in view_rel_az]
    cfg.bc.direct_beam_flux = 1.0
    cfg.bc.direct_beam_mu = math.sin(math.radians(sun_elev))
    cfg.bc.direct_beam_phi = 0.0
    cfg.bc.surface_albedo = albedo
    cfg.bc.isotropic_flux_top = 0.0
    cfg.bc.temperature_bottom = 0.0
    cfg.bc.temperature_top = 0.0
    res = d.DisortSolver().solve(cfg)
    radiance = np.asarray(res.intensity)[0]
    out = np.zeros((len(view_elevs), len(view_rel_az)))
    for i in range(len(view_elevs)):
        for j in range(len(view_rel_az)):
            out[order[i], j] = radiance[i, j]
    return out


def disort_layers(tau_r, tau_m, tau_o, h_m=1200.0):
    """Heliodon's profiles on 25 layers to 100 km, listed from the top: level altitudes (m,
    top first) and the layer optical depths of air (US76), aerosol (exponential) and ozone
    (tent) for the vertical optical depths given."""
    z = np.concatenate([np.linspace(0, 3, 7), [4, 5, 6.5, 8], np.linspace(10, 40, 11), [50, 60, 75, 100]])
    z = z * 1000.0
    top, bot = z[1:][::-1], z[:-1][::-1]
    def tent(x):
        return np.clip(np.minimum((x - 10e3) / 15e3, (40e3 - x) / 15e3), 0, None)
    zz = np.linspace(0, 100e3, 200001)
    cum = np.concatenate([[0], np.cumsum(0.5 * (tent(zz[1:]) + tent(zz[:-1])) * np.diff(zz))])
    fo = (np.interp(top, zz, cum) - np.interp(bot, zz, cum)) / 15e3
    zr = np.linspace(0, 100e3, 100001)
    air = us76_relative_density(zr)
    cum_r = np.concatenate([[0], np.cumsum(0.5 * (air[1:] + air[:-1]) * np.diff(zr))])
    fr = (np.interp(top, zr, cum_r) - np.interp(bot, zr, cum_r)) / cum_r[-1]
    fm = h_m * (np.exp(-bot / h_m) - np.exp(-top / h_m)) / (h_m * (1 - math.exp(-100e3 / h_m)))
    return np.concatenate([[top[0]], bot]), tau_r * fr, tau_m * fm, tau_o * fo


def disort_flux_pseudo_spherical(tau_r, tau_m, tau_o, ssa_m, aerosol_moments, albedo, sun_elev,
                                 nstr=16, nmom=64, radius_km=6360.0):
    """(direct, diffuse) downward flux at the ground per unit normal solar irradiance,
    pseudo-spherical DISORT (the direct beam through the spherical shells, Dahlback &
    Stamnes 1991), same layers as disort_sky."""
    import disortpp as d
    levels, dr, dm, do = disort_layers(tau_r, tau_m, tau_o)
    nl = len(dr)
    cfg = d.DisortConfig(nl, nstr, nmom)
    cfg.flags.use_lambertian_surface = True
    cfg.flags.use_user_tau = True
    cfg.flags.comp_only_fluxes = True
    cfg.flags.use_spherical_beam = True
    cfg.num_user_tau = 1
    cfg.bottom_radius = radius_km
    cfg.level_altitudes = list(levels / 1000.0)
    cfg.allocate()
    cfg.bottom_radius = radius_km
    cfg.level_altitudes = list(levels / 1000.0)
    ray = np.zeros(nmom + 1)
    ray[0], ray[2] = 1.0, 0.1
    dtau, ssa, mom = [], [], []
    for k in range(nl):
        scat_r, scat_m = dr[k], ssa_m * dm[k]
        ext = dr[k] + dm[k] + do[k]
        dtau.append(ext)
        ssa.append((scat_r + scat_m) / ext)
        mom.append(list((scat_r * ray + scat_m * aerosol_moments[: nmom + 1]) /
                        max(scat_r + scat_m, 1e-30)))
    cfg.delta_tau = dtau
    cfg.single_scat_albedo = ssa
    cfg.phase_function_moments = mom
    cfg.tau_user = [float(np.sum(dtau))]
    cfg.bc.direct_beam_flux = 1.0
    cfg.bc.direct_beam_mu = math.sin(math.radians(sun_elev))
    cfg.bc.direct_beam_phi = 0.0
    cfg.bc.surface_albedo = albedo
    cfg.bc.isotropic_flux_top = 0.0
    cfg.bc.temperature_bottom = 0.0
    cfg.bc.temperature_top = 0.0
    res = d.DisortSolver().solve(cfg)
    return float(np.asarray(res.flux_direct_beam)[0]), float(np.asarray(res.flux_down)[0])


def aerosol_moments_of(h, nmom):
    phase = h.ask("phase")  # aerosol phase: "cs g" or "dhg w g1 g2"
    ssa = float(phase[0])
    if phase[1] == "cs":
        aer_phase = cornette_shanks(float(phase[2]))
    else:
        w, g1, g2 = (float(v) for v in phase[2:5])
        hg = lambda mu, g: (1 - g * g) / (1 + g * g - 2 * g * mu) ** 1.5
        aer_phase = lambda mu: w * hg(mu, g1) + (1 - w) * hg(mu, g2)
    return ssa, legendre_moments(aer_phase, nmom)


def low_sun_compare(h, extra, elevations=(30.0, 10.0, 6.0, 4.0, 2.0, 1.0, 0.5)):
    """heliodon's global horizontal illuminance against pseudo-spherical DISORT with the
    twilight site's atmosphere (at sea level: DISORT's ground is the bottom layer)."""
    cfg = dict(TWILIGHT_ATM, altitude_m=0)
    h.atm(extra, **cfg)
    tau = h.vec("tau").reshape(3, 48)
    etr = h.vec("etr")
    ssa, moments = aerosol_moments_of(h, 64)
    lw, ybar = cie_y()
    ybar_grid = np.interp(WL, lw, ybar)
    out = {}
    for e in elevations:
        h.sun(e, 180.0)
        model = h.irr()[2]
        flux = np.array([disort_flux_pseudo_spherical(tau[0][k], tau[1][k], tau[2][k], ssa,
                                                      moments, cfg["albedo"], e)
                         for k in range(48)])
        # 683 Σ E ȳ Δλ on the 10 nm grid, as heliodon's own illuminance.
        ref = 683.0 * 10.0 * float(np.sum(flux.sum(axis=1) * etr * ybar_grid))
        out[str(e)] = dict(model_lux=model, disort_lux=ref, ratio=model / ref)
    return out


def disort_compare(h, tau550, extra, sun_elevs=(30.0, 60.0)):
    """RMS of heliodon/DISORT − 1 over the luminance of 8 elevations × 9 azimuths (view
    elevation ≥ 10°, where the plane-parallel DISORT and heliodon's sphere agree), for heliodon's
    own optical depths, ω and phase functions."""
    cfg = dict(tau550=tau550, alpha=1.3, ozone_du=300, albedo=0.2, altitude_m=0)
    h.atm(extra, **cfg)
    tau = h.vec("tau").reshape(3, 48)
    etr = h.vec("etr")
    ssa, moments = aerosol_moments_of(h, 128)
    elevs = [10, 20, 30, 40, 50, 60, 70, 85]
    azs = [0, 15, 30, 45, 70, 90, 120, 150, 180]
    lw, ybar = cie_y()
    ybar_grid = np.interp(WL, lw, ybar)
    results = []
    for se in sun_elevs:
        h.sun(se, 180.0)
        model = np.array([[h.spec(e, (180 + a) % 360) for a in azs] for e in elevs])
        ref = np.zeros_like(model)
        for k in range(48):
            ref[:, :, k] = disort_sky(tau[0][k], tau[1][k], tau[2][k], ssa, moments, 0.2, se,
                                      elevs, azs) * etr[k]
        ym = np.tensordot(model, ybar_grid, axes=([2], [0]))
        yr = np.tensordot(ref, ybar_grid, axes=([2], [0]))
        ratio = ym / yr
        gamma = np.array([[angle_between(e, a, se, 0.0) for a in azs] for e in elevs])
        results.append(dict(sun=se, ratio=ratio, gamma=gamma))
    all_ratio = np.concatenate([r["ratio"].ravel() for r in results])
    all_gamma = np.concatenate([r["gamma"].ravel() for r in results])
    far = all_gamma > 3  # the sun's own pixel aside
    return dict(rms=float(np.sqrt(np.mean((all_ratio[far] - 1) ** 2))),
                near=float(np.median(all_ratio[(all_gamma > 15) & (all_gamma < 45)])),
                opposite=float(np.median(all_ratio[all_gamma > 120])),
                max=float(np.max(np.abs(all_ratio[far] - 1)))), results


# ----------------------------------------------------------------------- Hosek–Wilkie
def hosek_compare(h):
    """heliodon's Hosek–Wilkie port against the authors' reference code (XYZ dataset)."""
    a = np.genfromtxt(DATA / "hosek_reference.csv", delimiter=",", names=True, skip_header=4)
    ratios, dxy, ratios_spectral = [], [], []
    last = None
    for r in a:
        key = (r["turbidity"], r["albedo"], r["sun_elevation_deg"])
        if key != last:
            h.model("hosek", key[0], key[1])
            h.sun(key[2], 0.0)
            last = key
        y, x, yy, *_ = h.dir(90.0 - r["view_zenith_deg"], r["view_azimuth_from_sun_deg"])
        ratios.append(y / r["Y_cd_m2"])
        ratios_spectral.append(y / r["Y_spectral_cd_m2"])
        dxy.append(math.hypot(x - r["x"], yy - r["y"]))
    ratios = np.array(ratios)
    spectral = np.array(ratios_spectral)
    return dict(n=len(ratios), rms_vs_spectral=float(np.sqrt(np.mean((spectral - 1) ** 2))),
                max_vs_spectral=float(np.max(np.abs(spectral - 1))), rms=float(np.sqrt(np.mean((ratios - 1) ** 2))),
                max=float(np.max(np.abs(ratios - 1))), chroma_max=float(np.max(dxy)))


# --------------------------------------------------------------------------------- main
def fmt_target(name, value, target, met):
    print(f"{name}: {value} (target {target})", file=sys.stderr, flush=True)
    return f"| {name} | {value} | {target} | {'met' if met else '**not met**'} |"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", default=str(ROOT / "target/release/examples/validation_eval"))
    ap.add_argument("--extra", default="", help="extra atm keys for heliodon, e.g. aerosol=continental")
    ap.add_argument("--doc", default=str(ROOT / "docs/validation.md"))
    ap.add_argument("--no-doc", action="store_true")
    ap.add_argument("--quick", action="store_true", help="skip DISORT at τ 0.3 and the models")
    args = ap.parse_args()
    extra = dict(kv.split("=") for kv in args.extra.split()) if args.extra else {}
    h = Heliodon(args.binary)
    rows, notes = [], []
    res = {}

    # Speed.
    t_build = h.atm(extra, **KIDER_ATM)
    t_sun = np.median([h.sun(e, 180.0) for e in (60, 30, 5, -4, -10)])
    speed = float(h.ask("speed 2000000")[0])
    res["speed"] = dict(table_build_s=t_build, sky_view_s=float(t_sun), evaluations_per_s=speed)

    # Kider.
    kp = kider(h)
    ks = kider_stats(kp)
    res["kider"] = ks
    rows.append(fmt_target("Kider aureole 10–25° median ratio", f"{ks['aureole_median_ratio']:.3f}",
                           "0.8–1.25", 0.8 <= ks["aureole_median_ratio"] <= 1.25))
    rows.append(fmt_target("Kider sky body (>25°) RMS", f"{100*ks['body_rms']:.1f} %", "≤ 15 %",
                           ks["body_rms"] <= 0.15))
    rows.append(fmt_target("Kider sky body bias", f"{100*ks['body_bias']:+.1f} %", "|bias| ≤ 8 %",
                           abs(ks["body_bias"]) <= 0.08))
    rows.append(fmt_target("Kider chromaticity RMS (xy distance)", f"{ks['chroma_rms']:.4f}",
                           "≤ 0.012", ks["chroma_rms"] <= 0.012))
    models = {}
    if not args.quick:
        from_tau = float(h.ask(f"turbidity {KIDER_ATM['tau550']} {KIDER_ATM['alpha']}")[0])
        for name in ("preetham", "hosek"):
            mp = kider(h, (name, from_tau, KIDER_ATM["albedo"]))
            models[name] = (from_tau, kider_stats(mp), mp)
        h.atm(extra, **KIDER_ATM)
    res["kider_models"] = {k: dict(turbidity=v[0], **v[1]) for k, v in models.items()}

    hk = hosek_compare(h)
    res["hosek_reference"] = hk
    rows.append(fmt_target(f"heliodon's Hosek–Wilkie vs the authors' code ({hk['n']} directions)",
                           f"RMS {100*hk['rms_vs_spectral']:.3f} %, max {100*hk['max_vs_spectral']:.3f} % "
                           f"(its spectral dataset; {100*hk['rms']:.1f} % RMS vs its XYZ one), "
                           f"xy max {hk['chroma_max']:.4f}", "(port check)", hk["max_vs_spectral"] < 0.01))

    # DISORT.
    taus = (0.0, 0.1) if args.quick else (0.0, 0.1, 0.3)
    res["disort"] = {}
    disort_results = {}
    for tau550, limit in zip(taus, (0.05, 0.08, 0.15)):
        t0 = time.time()
        d, detail = disort_compare(h, tau550, extra)
        disort_results[tau550] = detail
        res["disort"][str(tau550)] = d
        label = "Rayleigh + ozone" if tau550 == 0 else f"τ₅₅₀ = {tau550}"
        rows.append(fmt_target(f"DISORT {label} RMS (luminance)", f"{100*d['rms']:.1f} % "
                               f"(15–45°: ×{d['near']:.2f}, >120°: ×{d['opposite']:.2f})",
                               f"≤ {100*limit:.0f} %", d["rms"] <= limit))

    # Twilight.
    elevs, ghi, zen = twilight(h, extra)
    sp = load_spitschan()
    res["twilight"] = {}
    ok = True
    worst = []
    for e in (0.0, -2.0, -4.0, -6.0):
        meas = float(sp["E_median_lux"][sp["sun_elevation_deg"] == e][0])
        model = float(ghi[elevs == e][0])
        res["twilight"][str(e)] = dict(model_lux=model, measured_median_lux=meas, ratio=model / meas)
        ok &= 1 / 1.5 <= model / meas <= 1.5
        worst.append(f"{e:.0f}°: ×{model/meas:.2f}")
    rows.append(fmt_target("Twilight illuminance / Spitschan median (0, −2, −4, −6°)",
                           ", ".join(worst), "within 1.5×", ok))
    if not args.quick:
        res["twilight_terms"] = twilight_terms(h, extra)
    low = low_sun_compare(h, extra)
    res["low_sun_disort"] = low
    worst_low = max(abs(v["ratio"] - 1) for v in low.values())
    rows.append(fmt_target("Low-sun global illuminance vs pseudo-spherical DISORT, +30° to +0.5° (worst)",
                           ", ".join(f"{float(e):g}°: ×{v['ratio']:.3f}" for e, v in low.items()),
                           "(RT check, no issue target)", worst_low <= 0.15))

    # SPECTRL2.
    h.atm(extra, tau550=0.1, alpha=1.3, ozone_du=300, albedo=0.2, altitude_m=0)
    etr = h.vec("etr")
    res["spectrl2"] = {}
    res["spectrl2_spectral"] = {}
    worst = 0.0
    red = WL >= 700
    for e in (15.0, 20.0, 30.0, 45.0, 60.0, 80.0):
        h.sun(e, 180.0)
        dni_lux = h.irr()[0]
        ref, t_ref = spectrl2_dni_lux(e, 0.1, 1.3, 300, 1.42, etr)
        t_model = h.vec("sunt")
        res["spectrl2"][str(e)] = dict(model_lux=dni_lux, spectrl2_lux=ref, ratio=dni_lux / ref)
        # Spectrally: the direct-beam transmittance per grid wavelength, and the 700–830 nm
        # direct normal irradiance (W·m⁻², 10 nm rectangles on the grid) of both.
        res["spectrl2_spectral"][str(e)] = dict(
            wavelength_nm=WL.tolist(), model_t=t_model.tolist(), spectrl2_t=t_ref.tolist(),
            red_model_w=float(10.0 * np.sum((etr * t_model)[red])),
            red_spectrl2_w=float(10.0 * np.sum((etr * t_ref)[red])))
        worst = max(worst, abs(dni_lux / ref - 1))
    rows.append(fmt_target("Direct normal illuminance vs SPECTRL2, sun ≥ 15° (worst)",
                           f"{100*worst:.1f} %", "≤ 3 %", worst <= 0.03))
    red_ratios = [v["red_model_w"] / v["red_spectrl2_w"] for v in res["spectrl2_spectral"].values()]
    band_worst = max(abs(m / r - 1) for v in res["spectrl2_spectral"].values()
                     for m, r in zip(v["model_t"], v["spectrl2_t"]))
    rows.append(fmt_target("Direct normal irradiance 700–830 nm vs SPECTRL2, sun ≥ 15°",
                           f"×{min(red_ratios):.3f}–{max(red_ratios):.3f}; worst 10 nm band "
                           f"{100*band_worst:.1f} %", "(issue: right beyond 700 nm)",
                           max(abs(r - 1) for r in red_ratios) <= 0.03))
    rows.append(f"| Table build / sky view / look-ups (this run, shared machine) | {t_build:.2f} s / "
                f"{t_sun:.2f} s / {speed/1e6:.1f} M/s | no slower than docs/sky.md | see docs/sky.md |")

    print("\n| target | measured | wanted | |\n| --- | --- | --- | --- |")
    print("\n".join(rows))
    for k, v in res["kider_models"].items():
        print(f"{k} (T = {v['turbidity']:.2f}) on Kider: aureole ×{v['aureole_median_ratio']:.2f}, "
              f"body RMS {100*v['body_rms']:.1f} %, bias {100*v['body_bias']:+.1f} %, "
              f"zenith ×{v['zenith_median_ratio']:.2f}, horizon ×{v['horizon_median_ratio']:.2f}, "
              f"chroma {v['chroma_rms']:.4f}")
    (HERE / "out").mkdir(exist_ok=True)
    name = "results.json" if not extra else "results_" + "_".join(f"{k}={v}" for k, v in extra.items()) + ".json"
    json.dump(res, open(HERE / "out" / name, "w"), indent=1)
    if not args.no_doc:
        import plots
        plots.write_doc(Path(args.doc), rows, res, kp, models, (elevs, ghi, zen, sp),
                        disort_results, extra)


if __name__ == "__main__":
    main()
