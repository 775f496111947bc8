"""Mitsuba 3 / Embree side of heliodon's ray benchmark (crates/heliodon-render/benches/rays.rs).

The Rust benchmark starts this script and talks to it over stdin/stdout, one command a line,
so the two ray cores are timed alternately in one run on the same rays and under the same
machine load:

  load MESH RAYS      load the mesh file MESH (.obj or .ply; cached) and the rays in RAYS
                      (little-endian float32, 6 a ray: origin xyz, direction xyz); replies
                      "ok N HITS": the ray count and how many ray_test finds blocked
  time KIND           one timed pass over the last loaded rays; KIND is nearest
                      (scene.ray_intersect_preliminary: t and primitive, Embree's
                      rtcIntersect), surface (scene.ray_intersect with the position,
                      normals and uv evaluated) or any (scene.ray_test, rtcOccluded); replies the
                      seconds (the first call of a kind also traces and compiles its kernel,
                      so the benchmark does one untimed call first)
  quit

Variant llvm_ad_rgb (Dr.Jit's vectorised CPU back end, which calls Embree), threads from
--threads. DRJIT_LIBLLVM_PATH must point at a libLLVM (bench/mitsuba/env.sh sets it); when it
is unset, the first libLLVM-19 found in the usual Debian places is used.
"""

import argparse
import glob
import os
import sys
import time

import numpy as np


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args()
    if not os.environ.get("DRJIT_LIBLLVM_PATH"):
        found = sorted(glob.glob("/usr/lib/x86_64-linux-gnu/libLLVM-19.so*")
                       + glob.glob("/usr/lib/llvm-19/lib/libLLVM*.so*"))
        if found:
            os.environ["DRJIT_LIBLLVM_PATH"] = found[0]
    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")
    import drjit as dr

    dr.set_thread_count(args.threads)
    print(f"ready mitsuba {mi.__version__} drjit {dr.__version__} llvm_ad_rgb threads {args.threads}",
          flush=True)
    scenes = {}
    ray = None
    for line in sys.stdin:
        cmd = line.split()
        if not cmd:
            continue
        if cmd[0] == "quit":
            break
        if cmd[0] == "load":
            mesh, path = cmd[1], cmd[2]
            if mesh not in scenes:
                kind = "ply" if mesh.endswith(".ply") else "obj"
                scenes[mesh] = mi.load_dict({"type": "scene", "m": {"type": kind, "filename": mesh}})
            scene = scenes[mesh]
            r = np.fromfile(path, dtype="<f4").reshape(-1, 6)
            ray = mi.Ray3f(mi.Point3f(*[mi.Float(np.ascontiguousarray(r[:, k])) for k in range(3)]),
                           mi.Vector3f(*[mi.Float(np.ascontiguousarray(r[:, k])) for k in range(3, 6)]))
            dr.eval(ray)
            hits = int(np.count_nonzero(np.array(scene.ray_test(ray))))
            print(f"ok {len(r)} {hits}", flush=True)
        elif cmd[0] == "time":
            if cmd[1] == "nearest":
                def run():
                    pi = scene.ray_intersect_preliminary(ray)
                    dr.eval(pi.t, pi.prim_index)
            elif cmd[1] == "surface":
                # What heliodon's Hit holds: distance, point, geometric and shading normal,
                # uv and the primitive (Dr.Jit computes only what is evaluated).
                flags = mi.RayFlags.Minimal | mi.RayFlags.UV | mi.RayFlags.ShadingFrame
                def run():
                    si = scene.ray_intersect(ray, ray_flags=flags, coherent=False)
                    dr.eval(si.t, si.p, si.n, si.sh_frame.n, si.uv, si.prim_index)
            else:
                def run():
                    dr.eval(scene.ray_test(ray))
            t0 = time.perf_counter()
            run()
            dr.sync_thread()
            print(f"{time.perf_counter() - t0:.9f}", flush=True)
        else:
            print(f"error: unknown command {cmd[0]}", flush=True)


if __name__ == "__main__":
    main()
