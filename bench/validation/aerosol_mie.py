#!/usr/bin/env python3
"""Phase functions of the OPAC standard aerosol types by Mie theory, and the double
Henyey–Greenstein fits that heliodon-atmosphere uses (constituents/aerosol_types.rs).

Size distributions and refractive indices at 550 nm: OPAC, M. Hess, P. Koepke, I. Schult (1998),
"Optical Properties of Aerosols and Clouds: The Software Package OPAC", BAMS 79(5), 831, Tables
1a and 4 (dry components: lognormal mode radius r_mod, width σ; number densities per type).
Mie: miepython (S. Prahl). Fit: p = w HG(g₁) + (1 − w) HG(g₂), least squares in log p on
0.5–180°.

    bench/validation/.venv/bin/pip install miepython scipy
    bench/validation/.venv/bin/python bench/validation/aerosol_mie.py
"""

import numpy as np
import miepython
from scipy.optimize import least_squares

# component: (r_mod µm, σ, refractive index at 550 nm) — OPAC, dry (0 % RH). r_mod and σ checked
# against BAMS98 Table 1c as https://geisa.aeris-data.fr/opac reproduces it; the continental
# number densities against OPAC's defaults in the ALG manual (Zenodo 3555575); the refractive
# indices not checked (no readable source found).
COMPONENTS = {
    "inso": (0.471, 2.51, 1.53 - 0.008j),
    "waso": (0.0212, 2.24, 1.53 - 0.006j),
    "soot": (0.0118, 2.00, 1.75 - 0.44j),
    "ssam": (0.209, 2.03, 1.50 - 1e-8j),
    "sscm": (1.75, 2.03, 1.50 - 1e-8j),
    "minm": (0.07, 1.95, 1.53 - 0.0055j),
    "miam": (0.39, 2.00, 1.53 - 0.0055j),
    "micm": (1.90, 2.15, 1.53 - 0.0055j),
}
# type: number densities, cm⁻³ — OPAC Table 4.
TYPES = {
    "continental": {"waso": 7000, "inso": 0.4, "soot": 8300},  # continental average
    "urban": {"waso": 28000, "inso": 1.5, "soot": 130000},
    "maritime": {"waso": 1500, "ssam": 20, "sscm": 3.2e-3},  # maritime clean
    "desert": {"waso": 2000, "minm": 269.5, "miam": 30.5, "micm": 0.142},
}

THETA = np.radians(np.concatenate([np.linspace(0, 10, 41)[:-1], np.linspace(10, 180, 171)]))
MU = np.cos(THETA)


def mixture(kind, wavelength_um=0.55):
    r = np.exp(np.linspace(np.log(1e-3), np.log(30.0), 360))
    dlnr = np.log(r[1] / r[0])
    csca_p = np.zeros_like(MU)
    csca = cext = 0.0
    for comp, n in TYPES[kind].items():
        rmod, sigma, m = COMPONENTS[comp]
        dn = n / (np.sqrt(2 * np.pi) * np.log(sigma)) * np.exp(
            -(np.log(r / rmod)) ** 2 / (2 * np.log(sigma) ** 2)) * dlnr
        x = 2 * np.pi * r / wavelength_um
        qext, qsca, _, _ = miepython.efficiencies_mx(m, x)
        area = np.pi * r ** 2
        cext += np.sum(dn * qext * area)
        csca += np.sum(dn * qsca * area)
        for k in range(len(r)):
            if dn[k] * qsca[k] * area[k] < 1e-12 * max(csca, 1e-300):
                continue
            p = miepython.i_unpolarized(m, x[k], MU, norm="one")  # ∫ p dω = 1
            csca_p += dn[k] * qsca[k] * area[k] * p
    return csca_p / csca, csca / cext, cext


def hg(mu, g):
    return (1 - g * g) / (4 * np.pi * (1 + g * g - 2 * g * mu) ** 1.5)


def fit(p):
    sel = THETA >= np.radians(0.5)
    def res(v):
        w, g1, g2 = v
        return np.log(w * hg(MU[sel], g1) + (1 - w) * hg(MU[sel], g2)) - np.log(p[sel])
    return least_squares(res, [0.9, 0.8, -0.2], bounds=([0, -0.99, -0.99], [1, 0.99, 0.99])).x


def main():
    print("type, ssa_550, angstrom_450_650, w, g1, g2, mean_cos_mie, mean_cos_fit, max_log_err")
    for kind in TYPES:
        p, ssa, _ = mixture(kind)
        _, _, e450 = mixture(kind, 0.45)
        _, _, e650 = mixture(kind, 0.65)
        alpha = -np.log(e450 / e650) / np.log(450 / 650)
        w, g1, g2 = fit(p)
        q = w * hg(MU, g1) + (1 - w) * hg(MU, g2)
        # mean cosine by the trapezoidal rule in θ: 2π ∫ p cos θ sin θ dθ
        mc = lambda f: 2 * np.pi * np.trapezoid(f * MU * np.sin(THETA), THETA)
        err = np.max(np.abs(np.log(q[THETA >= np.radians(0.5)] / p[THETA >= np.radians(0.5)])))
        print(f"{kind}, {ssa:.4f}, {alpha:.3f}, {w:.4f}, {g1:.4f}, {g2:.4f}, {mc(p):.4f}, "
              f"{w*g1+(1-w)*g2:.4f}, {err:.3f}")
        np.savetxt(f"out/phase_{kind}.csv", np.c_[np.degrees(THETA), p, q], delimiter=",",
                   header="theta_deg,mie_sr-1,fit_sr-1", fmt="%.6g")


if __name__ == "__main__":
    main()
