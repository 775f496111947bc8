"""Noise, time and efficiency of heliodon's splitting at the first hit (docs/render.md,
"Splitting at the first hit") on the Mitsuba benchmark's scenes.

    python3 bench/mitsuba/splits.py [--bin target/release/heliodon] [--size 256] [--spp 32]
                                    [--splits 1 2 4 8] [--light-samples 1] [--scene hdri|sunsky]

For each split count it renders the scene with two seeds and reports the noise (RMS difference
of the two images over the image mean, divided by √2: one image's), the mean of the two
renders' seconds (`integrator::render` only, from --json) and the efficiency 1 / (noise² s).
Needs numpy only; the scenes are bench/mitsuba/scene.toml (hdri) and scene-sunsky.toml with
the prepared bunny.obj and env.exr of bench/mitsuba/work/ (run compare.sh once first)."""

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from noise_maps import read_pfm  # noqa: E402


def render(binary, scene, out, seed, spp, splits, light_samples):
    run = subprocess.run([binary, "render", scene, "--seed", str(seed), "--spp", str(spp),
                          "--splits", str(splits), "--light-samples", str(light_samples),
                          "--threads", "2", "--overwrite",
                          "--output", out, "--json"], check=True, capture_output=True, text=True)
    return read_pfm(out), json.loads(run.stdout)["frames_rendered"][0]["seconds"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default=os.path.join(HERE, "..", "..", "target", "release", "heliodon"))
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--splits", type=int, nargs="+", default=[1, 2, 4, 8])
    ap.add_argument("--light-samples", type=int, default=1)
    ap.add_argument("--scene", choices=["hdri", "sunsky"], default="hdri")
    args = ap.parse_args()
    source = os.path.join(HERE, "scene.toml" if args.scene == "hdri" else "scene-sunsky.toml")
    work = os.path.join(HERE, "work")
    with open(source) as f:
        text = f.read()
    text = text.replace("width = 512", f"width = {args.size}").replace("height = 512", f"height = {args.size}")
    with tempfile.TemporaryDirectory() as tmp:
        scene = os.path.join(work, f"splits_{args.scene}.toml")
        with open(scene, "w") as f:
            f.write(text)
        print(f"{args.scene}, {args.size}², {args.spp} spp, {args.light_samples} light sample(s), "
              f"load {os.getloadavg()[0]:.1f}")
        print("splits | noise % | seconds | efficiency")
        for n in args.splits:
            (a, ta), (b, tb) = [render(args.bin, scene, os.path.join(tmp, f"{seed}.pfm"), seed, args.spp, n,
                                       args.light_samples)
                                for seed in (1, 2)]
            noise = np.sqrt(((a - b) ** 2).mean() / 2) / ((a + b).mean() / 2)
            seconds = (ta + tb) / 2
            print(f"{n:6d} | {100 * noise:7.3f} | {seconds:7.3f} | {1 / (noise ** 2 * seconds):10.0f}")


if __name__ == "__main__":
    main()
