"""Sun positions for N timestamps: heliodon.sun.position vs pvlib.solarposition.spa_python
(numpy mode), the same times, place and ΔT in the same run; median of several runs each,
the largest zenith/azimuth difference and the machine's load.

    python bench/python/sun_position.py [--n 1000000] [--repeat 3] [--json]
"""

import argparse
import json
import os
import statistics
import time

import numpy as np
import pandas as pd
import pvlib

import heliodon


def timed(fn, repeat):
    seconds, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    times = pd.date_range("2026-01-01", periods=args.n, freq="31s", tz="UTC")
    lat, lon, delta_t = 55.7858, 12.5233, 69.0
    load_before = os.getloadavg()[0]
    ours_s, ours = timed(lambda: heliodon.sun.position(times, lat, lon, delta_t=delta_t), args.repeat)
    pvlib_s, ref = timed(
        lambda: pvlib.solarposition.spa_python(
            times, lat, lon, temperature=12, delta_t=delta_t, how="numpy"
        ),
        args.repeat,
    )
    numba_s = None
    try:
        import numba  # noqa: F401  (pvlib's how="numba" needs it)

        pvlib.solarposition.spa_python(times[:10], lat, lon, delta_t=delta_t, how="numba")  # JIT
        numba_s, _ = timed(
            lambda: pvlib.solarposition.spa_python(
                times, lat, lon, temperature=12, delta_t=delta_t, how="numba", numthreads=os.cpu_count()
            ),
            args.repeat,
        )
    except ImportError:
        pass
    dz = float(np.max(np.abs(ours["zenith"].to_numpy() - ref["zenith"].to_numpy())))
    de = float(np.max(np.abs(ours["equation_of_time"].to_numpy() - ref["equation_of_time"].to_numpy())))
    da = float(np.max(np.abs((ours["azimuth"].to_numpy() - ref["azimuth"].to_numpy() + 180) % 360 - 180)))
    report = {
        "timestamps": args.n,
        "repeat": args.repeat,
        "heliodon_s": ours_s,
        "pvlib_spa_numpy_s": pvlib_s,
        "speedup": pvlib_s / ours_s,
        "pvlib_spa_numba_s": numba_s,
        "speedup_vs_numba": numba_s / ours_s if numba_s else None,
        "max_zenith_difference_deg": dz,
        "max_azimuth_difference_deg": da,
        "max_equation_of_time_difference_min": de,
        "cores": os.cpu_count(),
        "load_1min_before": load_before,
        "load_1min_after": os.getloadavg()[0],
    }
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for k, v in report.items():
            print(f"{k:28} {v}")


if __name__ == "__main__":
    main()
