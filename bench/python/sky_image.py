"""Sky radiance for N directions (heliodon's three models) and read/write/tone-map of a
12-megapixel HDR image against OpenCV's Python API (cv2) on the same pixels, in the same
run; median of several runs each, and the machine's load.

    python bench/python/sky_image.py [--directions 1000000] [--atmosphere-directions 100000]
                                     [--width 4000 --height 3000]
                                     [--repeat 3] [--json]
"""

import argparse
import json
import os
import statistics
import tempfile
import time

os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")  # cv2 reads/writes EXR only when asked

import numpy as np

import heliodon

try:
    import cv2
except ImportError:  # the heliodon half still runs
    cv2 = None


def timed(fn, repeat):
    seconds, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), result


def sky(args, report):
    rng = np.random.default_rng(1)
    d = rng.normal(size=(args.directions, 3))
    d[:, 1] = np.abs(d[:, 1])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    sun = heliodon.sky.direction(40.0, 200.0)
    for name, model in (("preetham", heliodon.sky.Preetham(3.0)), ("hosek", heliodon.sky.HosekWilkie(3.0, 0.2)),
                        ("atmosphere", heliodon.sky.Atmosphere(3.0))):
        model.radiance(sun, d[:10])  # builds the atmosphere's tables once
        # The spectral atmosphere is ~100× slower per direction: timed on the first
        # --atmosphere-directions and reported per direction.
        n = min(args.directions, args.atmosphere_directions) if name == "atmosphere" else args.directions
        s, _ = timed(lambda: model.radiance(sun, d[:n]), args.repeat)
        report[f"sky_{name}_directions"] = n
        report[f"sky_{name}_s"] = s
        report[f"sky_{name}_ns_per_direction"] = s / n * 1e9


def image(args, report):
    h, w = args.height, args.width
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    rng = np.random.default_rng(2)
    hdr = (np.exp(8 * (x / w) - 4) * (1 + 0.5 * np.sin(y / 37.0)))[..., None] * np.array([1.0, 0.9, 0.7], np.float32)
    hdr = (hdr * rng.uniform(0.9, 1.1, (h, w, 1))).astype(np.float32)
    bgr = np.ascontiguousarray(hdr[..., ::-1])
    report["image_megapixels"] = h * w / 1e6
    with tempfile.TemporaryDirectory() as folder:
        for ext in ("hdr", "pfm", "tif", "exr"):
            ours = os.path.join(folder, f"ours.{ext}")
            theirs = os.path.join(folder, f"cv2.{ext}")
            report[f"write_{ext}_heliodon_s"], _ = timed(lambda: heliodon.image.write(ours, hdr), args.repeat)
            report[f"read_{ext}_heliodon_s"], _ = timed(lambda: heliodon.image.read(ours), args.repeat)
            if cv2 is not None:
                try:
                    report[f"write_{ext}_cv2_s"], ok = timed(lambda: cv2.imwrite(theirs, bgr), args.repeat)
                except cv2.error:  # e.g. EXR: the PyPI wheels are built without OpenEXR
                    report[f"write_{ext}_cv2_s"], ok = None, False
                if ok:
                    report[f"read_{ext}_cv2_s"], _ = timed(
                        lambda: cv2.imread(theirs, cv2.IMREAD_ANYDEPTH | cv2.IMREAD_COLOR), args.repeat)
                report[f"{ext}_bytes_heliodon"] = os.path.getsize(ours)
                report[f"{ext}_bytes_cv2"] = os.path.getsize(theirs) if ok else None
    # Tone mapping: the same operators in both (Reinhard & Devlin 2005 is cv2's "Reinhard";
    # Drago et al. 2003), default parameters, display values out.
    report["tonemap_reinhard_devlin2005_heliodon_s"], _ = timed(
        lambda: heliodon.image.tonemap(hdr, "reinhard-devlin2005"), args.repeat)
    report["tonemap_drago2003_heliodon_s"], _ = timed(lambda: heliodon.image.tonemap(hdr, "drago2003"), args.repeat)
    if cv2 is not None:
        reinhard = cv2.createTonemapReinhard()
        drago = cv2.createTonemapDrago()
        report["tonemap_reinhard_devlin2005_cv2_s"], _ = timed(lambda: reinhard.process(bgr), args.repeat)
        report["tonemap_drago2003_cv2_s"], _ = timed(lambda: drago.process(bgr), args.repeat)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--directions", type=int, default=1_000_000)
    parser.add_argument("--atmosphere-directions", type=int, default=100_000)
    parser.add_argument("--width", type=int, default=4000)
    parser.add_argument("--height", type=int, default=3000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    report = {"cores": os.cpu_count(), "load_1min_before": os.getloadavg()[0],
              "cv2": None if cv2 is None else cv2.__version__, "heliodon": heliodon.__version__}
    sky(args, report)
    image(args, report)
    report["load_1min_after"] = os.getloadavg()[0]
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for k, v in report.items():
            print(f"{k:42} {v}")


if __name__ == "__main__":
    main()
