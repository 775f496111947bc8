"""Which renderer reads the HDRI scene's panorama as docs/conventions.md defines it: the sky
part of the converged images (heliodon's and Mitsuba's 2048-spp references, full mode) against
an independent numpy look-up of work/env.exr through the bench camera, box-filtered over each
pixel with 4 x 4 points. The look-up is heliodon's documented latlong map, u = 1/2 +
atan2(x, -z) / 2pi, v = acos(y) / pi, bilinear between texel centres at ((i + 1/2) / W,
(j + 1/2) / H), wrapping in u and clamped in v. Run after `compare.sh` (full mode) has cached
both references:

    bench/mitsuba/.venv/bin/python bench/mitsuba/panorama_check.py
"""

import os
import sys

import numpy as np

import bench

WORK = os.path.join(os.path.dirname(os.path.abspath(__file__)), "work")


def lookup(env, d):
    """Bilinear radiance of the latlong map along unit vectors d (..., 3)."""
    h, w, _ = env.shape
    u = 0.5 + np.arctan2(d[..., 0], -d[..., 2]) / (2 * np.pi)
    v = np.arccos(np.clip(d[..., 1], -1.0, 1.0)) / np.pi
    x, y = u * w - 0.5, v * h - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]

    def texel(ix, iy):
        return env[np.clip(iy, 0, h - 1), np.mod(ix, w)]

    top = texel(x0, y0) * (1 - fx) + texel(x0 + 1, y0) * fx
    bottom = texel(x0, y0 + 1) * (1 - fx) + texel(x0 + 1, y0 + 1) * fx
    return top * (1 - fy) + bottom * fy


def camera_image(env, desc, n, sub=4):
    """The map as the bench camera sees it, each pixel the mean of sub x sub points."""
    c = desc["camera"]
    pos, target = np.array(c["position"], float), np.array(c["look_at"], float)
    forward = (target - pos) / np.linalg.norm(target - pos)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    t = np.tan(np.radians(c["fov_deg"]) / 2)
    acc = np.zeros((n, n, 3))
    for sy in range(sub):
        for sx in range(sub):
            fx = (np.arange(n)[None, :] + (sx + 0.5) / sub) / n
            fy = (np.arange(n)[:, None] + (sy + 0.5) / sub) / n
            d = forward + (2 * fx - 1)[..., None] * right * t + (1 - 2 * fy)[..., None] * up * t
            acc += lookup(env, d / np.linalg.norm(d, axis=-1, keepdims=True))
    return acc / sub**2


def main():
    desc = bench.load_desc(WORK)
    if desc.get("environment", {}).get("file") != "env.exr" or desc["film"]["width"] != 512:
        sys.exit("work/scene.toml is not the full-mode hdri scene: run compare.sh --scene hdri")
    halves = bench.heliodon_reference_paths(WORK, 2048)
    mitsuba = bench.reference_path(WORK, 2048)
    if not all(os.path.exists(p) for p in halves + [mitsuba]):
        sys.exit("the 2048-spp references are not cached in work/: run compare.sh (full mode)")
    env = bench.read_exr(os.path.join(WORK, "env.exr"))
    expect = camera_image(env, desc, 512)
    # Rows above the bunny's ears and columns left of it: only the panorama is seen there.
    sky = np.s_[5:100, 0:200]
    lum = expect[sky].mean(axis=2)
    heliodon = 0.5 * (bench.read_exr(halves[0]) + bench.read_exr(halves[1]))
    for name, img in (("heliodon", heliodon), ("mitsuba", bench.read_exr(mitsuba))):
        e = (img[sky] - expect[sky]).mean(axis=2)
        rel = np.sqrt(np.mean(e**2)) / lum.mean()
        p99 = np.percentile(np.abs(e) / np.maximum(lum, 1e-6), 99)
        print(f"{name:<9}: RMS {100 * rel:.3f} % from the numpy look-up of the panorama, "
              f"99th percentile {100 * p99:.2f} %")

if __name__ == "__main__":
    main()
