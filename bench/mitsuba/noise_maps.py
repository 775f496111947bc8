"""The picture of docs/render.md's "Level surfaces under the sky": the hdri benchmark scene
rendered by two heliodon binaries (before and after a change), two seeds each, and per pixel
the RMS difference of the two seeds (the noise, measured as issue 13 asks), on one scale.

    python3 bench/mitsuba/noise_maps.py BEFORE_BIN AFTER_BIN OUT.png [--spp 16] [--size 256]
        [--before-spp N] [--after-spp N] [--before-args "FLAGS"] [--after-args "FLAGS"]

(the same binary twice with other flags compares options, e.g. `--after-args "--splits 4"`).

Needs numpy only (heliodon writes PFM, read here; the PNG is written with zlib). The scene is
bench/mitsuba/scene.toml with the prepared bunny.obj and env.exr of bench/mitsuba/work/ (run
compare.sh once first)."""

import argparse
import json
import os
import shlex
import struct
import subprocess
import sys
import tempfile
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        width, height = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    channels = 3 if kind == b"PF" else 1
    # PFM rows run bottom to top.
    return data.reshape(height, width, channels)[::-1].astype(np.float64)


def write_png(path, rgb8):
    height, width, _ = rgb8.shape
    raw = b"".join(b"\x00" + rgb8[y].tobytes() for y in range(height))

    def chunk(tag, body):
        return (struct.pack(">I", len(body)) + tag + body
                + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
                + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def render(binary, scene, out, seed, spp, flags):
    run = subprocess.run([binary, "render", scene, "--seed", str(seed), "--spp", str(spp),
                          "--threads", "2", "--overwrite", "--output", out, "--json", *flags],
                         check=True, capture_output=True, text=True)
    return read_pfm(out), json.loads(run.stdout)["frames_rendered"][0]["seconds"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("out")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--before-spp", type=int)
    ap.add_argument("--after-spp", type=int)
    ap.add_argument("--before-args", default="")
    ap.add_argument("--after-args", default="")
    args = ap.parse_args()
    work = os.path.join(HERE, "work")
    for name in ("bunny.obj", "env.exr"):
        if not os.path.exists(os.path.join(work, name)):
            sys.exit(f"{work}/{name} is missing: run bench/mitsuba/compare.sh once first")
    with open(os.path.join(HERE, "scene.toml")) as f:
        text = f.read()
    text = text.replace("width = 512", f"width = {args.size}")
    text = text.replace("height = 512", f"height = {args.size}")
    with tempfile.TemporaryDirectory(dir=work) as tmp:
        scene = os.path.join(tmp, "scene.toml")
        with open(scene, "w") as f:
            f.write(text.replace('"bunny.obj"', '"../bunny.obj"').replace('"env.exr"', '"../env.exr"'))
        renders, seconds = {}, {}
        for label, binary, spp, flags in (
                ("before", args.before, args.before_spp or args.spp, args.before_args),
                ("after", args.after, args.after_spp or args.spp, args.after_args)):
            runs = [render(binary, scene, os.path.join(tmp, f"{label}{seed}.pfm"), seed, spp,
                           shlex.split(flags)) for seed in (1, 2)]
            renders[label] = [image for image, _ in runs]
            seconds[label] = sum(t for _, t in runs) / len(runs)
    mean = renders["after"][0].mean()
    noise = {k: np.sqrt(((a - b) ** 2).mean(axis=2) / 2) for k, (a, b) in renders.items()}
    for k, n in noise.items():
        print(f"{k}: noise {np.sqrt((n ** 2).mean()) / mean * 100:.2f} % of the mean, "
              f"{seconds[k]:.2f} s")
    top = np.percentile(noise["before"], 99.5)
    tone = lambda x: np.clip((x / (x + 2 * mean)) ** (1 / 2.2), 0, 1)
    row1 = np.concatenate([tone(renders["before"][0]), tone(renders["after"][0])], axis=1)
    maps = [np.repeat(np.clip(noise[k] / top, 0, 1)[..., None], 3, axis=2)
            for k in ("before", "after")]
    row2 = np.concatenate(maps, axis=1)
    write_png(args.out, (np.concatenate([row1, row2], axis=0) * 255 + 0.5).astype(np.uint8))


if __name__ == "__main__":
    main()
