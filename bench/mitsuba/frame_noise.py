"""Per-frame noise of a rendered sequence from two seeds (the issue's measure): the RMS of
the difference of the two renders over sqrt(2) (the noise of one render), relative to the
image's mean, for every frame; Rec.709 luminance of the linear radiance.

    python frame_noise.py DIR_SEED_A DIR_SEED_B [--reference REF_A REF_B] [--json]

Both directories hold the same frames' linear .exr files (names matched). A denoiser's
blur is the same for both seeds, so the two-seed measure cannot see it: with
``--reference``, two independent high-spp renders of (some of) the frames, each frame
found there is also compared with their mean, and the reference's own noise (from its two
seeds) is taken out of that error, so ``error`` is the frame's RMS distance from the
converged image, noise and bias together. Reads EXR through Mitsuba's Bitmap (the bench
venv has it).
"""

import glob
import json
import os
import sys

import numpy as np


def read(path):
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    img = np.array(mi.Bitmap(path), dtype=np.float64)[..., :3]
    return img @ np.array([0.2126, 0.7152, 0.0722])


def rms(x):
    return float(np.sqrt(np.mean(x**2)))


def main():
    args = [a for a in sys.argv[1:] if a != "--json"]
    reference = None
    if "--reference" in args:
        i = args.index("--reference")
        reference = args[i + 1 : i + 3]
        del args[i : i + 3]
    a_dir, b_dir = args[0], args[1]
    rows = []
    for a in sorted(glob.glob(os.path.join(a_dir, "*.exr"))):
        name = os.path.basename(a)
        b = os.path.join(b_dir, name)
        if not os.path.exists(b) or "alpha" in name or "shadow" in name:
            continue
        ya, yb = read(a), read(b)
        noise = rms(ya - yb) / np.sqrt(2.0)
        mean = float(0.5 * (ya.mean() + yb.mean()))
        row = {"frame": name, "mean": mean, "rms_noise": noise, "relative": noise / mean}
        refs = [os.path.join(d, name) for d in reference or []]
        if refs and all(os.path.exists(r) for r in refs):
            ra, rb = read(refs[0]), read(refs[1])
            # The mean of the two references has half the variance of one.
            ref_noise2 = (rms(ra - rb) ** 2 / 2.0) / 2.0
            err2 = 0.5 * (rms(ya - 0.5 * (ra + rb)) ** 2 + rms(yb - 0.5 * (ra + rb)) ** 2)
            row["error_vs_reference"] = float(np.sqrt(max(err2 - ref_noise2, 0.0))) / mean
            row["reference_noise"] = float(np.sqrt(2.0 * ref_noise2)) / mean
        rows.append(row)
    if "--json" in sys.argv:
        json.dump(rows, sys.stdout, indent=1)
        print()
    else:
        for r in rows:
            line = f"{r['frame']:<24} mean {r['mean']:10.4g}  noise {100 * r['relative']:6.3f} %"
            if "error_vs_reference" in r:
                line += (f"  error vs reference {100 * r['error_vs_reference']:6.3f} %"
                         f" (reference noise {100 * r['reference_noise']:.3f} %)")
            print(line)
        if rows:
            worst = max(r["relative"] for r in rows)
            print(f"worst frame {100 * worst:.3f} %, median "
                  f"{100 * float(np.median([r['relative'] for r in rows])):.3f} %")


if __name__ == "__main__":
    main()
