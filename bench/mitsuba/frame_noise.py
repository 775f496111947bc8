"""Per-frame noise of a rendered sequence from two seeds (the issue's measure): the RMS of
the difference of the two renders over sqrt(2) (the noise of one render), relative to the
image's mean, for every frame; Rec.709 luminance of the linear radiance.

    python frame_noise.py DIR_SEED_A DIR_SEED_B [--json]

Both directories hold the same frames' linear .exr files (names matched). Reads EXR
through Mitsuba's Bitmap (the bench venv has it).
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


def main():
    a_dir, b_dir = sys.argv[1], sys.argv[2]
    rows = []
    for a in sorted(glob.glob(os.path.join(a_dir, "*.exr"))):
        name = os.path.basename(a)
        b = os.path.join(b_dir, name)
        if not os.path.exists(b) or "alpha" in name or "shadow" in name:
            continue
        ya, yb = read(a), read(b)
        noise = float(np.sqrt(np.mean((ya - yb) ** 2)) / np.sqrt(2.0))
        mean = float(0.5 * (ya.mean() + yb.mean()))
        rows.append({"frame": name, "mean": mean, "rms_noise": noise, "relative": noise / mean})
    if "--json" in sys.argv:
        json.dump(rows, sys.stdout, indent=1)
        print()
    else:
        for r in rows:
            print(f"{r['frame']:<24} mean {r['mean']:10.4g}  noise {100 * r['relative']:6.3f} %")
        if rows:
            worst = max(r["relative"] for r in rows)
            print(f"worst frame {100 * worst:.3f} %, median "
                  f"{100 * float(np.median([r['relative'] for r in rows])):.3f} %")


if __name__ == "__main__":
    main()
