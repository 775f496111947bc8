"""Mitsuba 3 side of the heliodon-vs-Mitsuba benchmark (run by compare.sh).

Subcommands:
  prepare  WORK                  clamped env.exr and bunny.obj with vertex normals in WORK
  scene    WORK W H SPP [--source FILE]
                                 WORK/scene.toml: FILE (../scene.toml) with the [film] replaced
  report   WORK --heliodon-times FILE [--spp N] [--ref-spp N] [--repeats N] [--scalar]
           [--samplers a,b,..] [--label NAME] [--heliodon BIN]
                                 Mitsuba renders with each sampler, the cached reference,
                                 errors, efficiencies, the table (and WORK/summary_NAME.json)
  rays                           Mitsuba ray-cast rates on the bunny (as heliodon's benches/rays.rs)

The heliodon scene file is the one description of the scene; `mitsuba_scene` translates it.
Conventions checked against Mitsuba 3.9 (see README.md, "Matching the scenes"):
  * envmap: Mitsuba looks up u = atan2(x, -z) / 2pi (wrapped), v = acos(y) / pi; heliodon
    u = 1/2 + atan2(x, -z) / 2pi. A rotation of 180 deg about +y maps one onto the other;
    heliodon's rotation_deg r (North turned towards East) is Mitsuba's rotate(+y, 180 - r).
  * path max_depth: Mitsuba counts segments (2 = direct only), heliodon bounces (1 = direct).
  * heliodon's opaque materials are two-sided: Mitsuba's diffuse is wrapped in twosided.
  * heliodon's film is a box filter: Mitsuba's hdrfilm gets rfilter = box.
  * a [sky] model with a [sun] of given irradiance (scene-sunsky.toml): Mitsuba's envmap is
    WORK/sky.exr (the sky as heliodon bakes it, `heliodon sky render --no-sun`), the sun a
    `directional` emitter of that irradiance towards heliodon's sun direction
    (x, y, z) = (sin z sin a, cos z, -sin z cos a), zenith z, azimuth a clockwise from North.
"""

import argparse
import hashlib
import json
import math
import os
import re
import subprocess
import sys
import time
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
SRC_ENV = os.path.join(REPO, "examples", "data", "blender_city_1024x512.exr")
SRC_BUNNY = os.path.join(REPO, "examples", "data", "bunny.obj")
THREADS = 2


def mi_variant(name):
    import mitsuba as mi

    mi.set_variant(name)
    import drjit as dr

    if hasattr(dr, "set_thread_count"):
        dr.set_thread_count(THREADS)
    return mi


# --------------------------------------------------------------------------------------------
# prepare


def prepare(work):
    os.makedirs(work, exist_ok=True)
    mi = mi_variant("scalar_rgb")
    src = np.array(mi.Bitmap(SRC_ENV), dtype=np.float32)[..., :3]
    bad = ~np.isfinite(src) | (src < 0)
    env = np.where(bad, 0.0, src).astype(np.float32)
    mi.Bitmap(env, pixel_format=mi.Bitmap.PixelFormat.RGB).write(os.path.join(work, "env.exr"))
    print(
        f"env.exr: {env.shape[1]}x{env.shape[0]}, {int(bad.sum())} negative/non-finite samples "
        f"set to 0 (most negative {float(np.nanmin(src)):.4g}), mean {env.mean():.4g} W/m2/sr"
    )

    verts, faces = [], []
    with open(SRC_BUNNY) as f:
        for line in f:
            p = line.split()
            if not p:
                continue
            if p[0] == "v":
                verts.append([float(x) for x in p[1:4]])
            elif p[0] == "f":
                if len(p) != 4:
                    sys.exit(f"{SRC_BUNNY}: only triangles are handled, found {line.strip()}")
                faces.append([int(x.split("/")[0]) - 1 for x in p[1:4]])
    v = np.array(verts, dtype=np.float64)
    t = np.array(faces, dtype=np.int64)
    # Area-weighted vertex normals: the sum of the unnormalised face normals (|a x b| is twice
    # the triangle's area), what heliodon computes when a file has none.
    fn = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, t[:, k], fn)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    with open(os.path.join(work, "bunny.obj"), "w") as f:
        f.write("# examples/data/bunny.obj with area-weighted vertex normals (bench/mitsuba)\n")
        for p in v:
            f.write(f"v {p[0]:.7g} {p[1]:.7g} {p[2]:.7g}\n")
        for p in n:
            f.write(f"vn {p[0]:.7g} {p[1]:.7g} {p[2]:.7g}\n")
        for a, b, c in t + 1:
            f.write(f"f {a}//{a} {b}//{b} {c}//{c}\n")
    print(f"bunny.obj: {len(v)} vertices, {len(t)} triangles, y in [{v[:,1].min():.4g}, {v[:,1].max():.4g}]")


def write_scene(work, width, height, spp, source=None):
    with open(source or os.path.join(HERE, "scene.toml")) as f:
        text = f.read()
    for key, value in (("width", width), ("height", height), ("spp", spp)):
        text, n = re.subn(rf"(?m)^{key} = \d+$", f"{key} = {value}", text)
        if n != 1:
            sys.exit(f"scene.toml: expected one '{key} = N' line, found {n}")
    with open(os.path.join(work, "scene.toml"), "w") as f:
        f.write(text)


# --------------------------------------------------------------------------------------------
# heliodon scene -> Mitsuba scene


def transform(mi, shape):
    T = mi.ScalarTransform4f
    s = shape.get("scale", 1.0)
    s = [s, s, s] if isinstance(s, (int, float)) else s
    rx, ry, rz = shape.get("rotate_deg", [0, 0, 0])
    # heliodon: p -> translation + Rz Ry Rx (scale * p), right-handed rotations in degrees.
    return (
        T().translate(shape.get("translate", [0, 0, 0]))
        @ T().rotate([0, 0, 1], rz)
        @ T().rotate([0, 1, 0], ry)
        @ T().rotate([1, 0, 0], rx)
        @ T().scale(s)
    )


def mitsuba_scene(mi, desc, base, spp, sampler="independent"):
    T = mi.ScalarTransform4f
    cam, film = desc["camera"], desc["film"]
    sky = desc.get("sky", {}).get("model", "none")
    sun = desc.get("sun", {})
    if sky != "none":
        # The analytic sky as heliodon bakes it, and the sun as a directional light.
        if "irradiance" not in sun or "zenith_deg" not in sun:
            sys.exit("scene.toml: a [sky] model needs [sun] zenith_deg, azimuth_deg, irradiance")
        env = {"file": "sky.exr", "rotation_deg": 0.0, "scale": 1.0}
    else:
        if sun.get("enabled", True):
            sys.exit("scene.toml: [sun] must have enabled = false (the sun stays in the map)")
        env = desc.get("environment")
        if env is None or env.get("projection", "latlong") != "latlong":
            sys.exit("scene.toml: needs a latlong [environment]")
    scene = {
        "type": "scene",
        "integrator": {
            "type": "path",
            "max_depth": int(film.get("max_depth", 5)) + 1,
            "hide_emitters": False,
        },
        "sensor": {
            "type": "perspective",
            "fov": float(cam.get("fov_deg", 40.0)),
            "fov_axis": "x",
            "to_world": T().look_at(
                origin=cam["position"], target=cam["look_at"], up=cam.get("up", [0, 1, 0])
            ),
            "film": {
                "type": "hdrfilm",
                "width": int(film["width"]),
                "height": int(film["height"]),
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
                "component_format": "float32",
            },
            "sampler": {"type": sampler, "sample_count": int(spp)},
        },
        "environment": {
            "type": "envmap",
            "filename": os.path.join(base, env["file"]),
            "scale": float(env.get("scale", 1.0)),
            "to_world": T().rotate([0, 1, 0], 180.0 - float(env.get("rotation_deg", 0.0))),
        },
    }
    if sky != "none":
        z, a = math.radians(float(sun["zenith_deg"])), math.radians(float(sun["azimuth_deg"]))
        towards = [math.sin(z) * math.sin(a), math.cos(z), -math.sin(z) * math.cos(a)]
        scene["sun"] = {
            "type": "directional",
            "direction": [-c for c in towards],
            "irradiance": {"type": "rgb", "value": [float(c) for c in sun["irradiance"]]},
        }
    for i, s in enumerate(desc.get("shape", [])):
        mat = s.get("material", {"type": "diffuse", "reflectance": [0.5] * 3})
        if mat["type"] != "diffuse" or s.get("holdout", False):
            sys.exit(f"shape[{i}]: only diffuse, non-holdout shapes are translated")
        bsdf = {
            "type": "twosided",
            "bsdf": {
                "type": "diffuse",
                "reflectance": {"type": "rgb", "value": [float(c) for c in mat["reflectance"]]},
            },
        }
        tw = transform(mi, s)
        if s["type"] == "plane":
            w, d = s["size"]
            # Mitsuba's rectangle is [-1, 1]^2 in z = 0 with normal +z; rotate(x, -90) takes
            # local +y to -z and +z to +y: heliodon's plane (width along x, depth along z).
            shape = {
                "type": "rectangle",
                "to_world": tw @ T().rotate([1, 0, 0], -90) @ T().scale([w / 2, d / 2, 1]),
            }
        elif s["type"] == "mesh":
            ext = os.path.splitext(s["file"])[1].lower().lstrip(".")
            shape = {
                "type": ext,
                "filename": os.path.join(base, s["file"]),
                "to_world": tw,
                "face_normals": False,
            }
        else:
            sys.exit(f"shape[{i}]: type {s['type']} is not translated")
        shape["bsdf"] = bsdf
        scene[f"shape_{i}"] = shape
    return mi.load_dict(scene)


# --------------------------------------------------------------------------------------------
# rendering and errors


def load_desc(work):
    with open(os.path.join(work, "scene.toml"), "rb") as f:
        return tomllib.load(f)


def render_mitsuba(variant, work, spp, seed=0, chunk=None, sampler="independent"):
    """Returns (image HxWx3 float64, seconds of each pass); chunk splits spp into passes."""
    mi = mi_variant(variant)
    desc = load_desc(work)
    chunk = chunk or spp
    scene = mitsuba_scene(mi, desc, work, chunk, sampler)
    acc, times, done, k = None, [], 0, 0
    while done < spp:
        n = min(chunk, spp - done)
        t0 = time.perf_counter()
        img = np.array(mi.render(scene, spp=n, seed=seed + k), dtype=np.float64)
        times.append(time.perf_counter() - t0)
        acc = img * n if acc is None else acc + img * n
        done += n
        k += 1
    return acc / spp, times


def read_exr(path):
    mi = mi_variant("scalar_rgb")
    return np.array(mi.Bitmap(path), dtype=np.float64)[..., :3]


def write_exr(path, img):
    mi = mi_variant("scalar_rgb")
    mi.Bitmap(img.astype(np.float32), pixel_format=mi.Bitmap.PixelFormat.RGB).write(path)


def cache_key(work, tag):
    """12 hex digits naming a cached reference of WORK/scene.toml (and the environment map it
    reads) made as `tag` says."""
    desc = load_desc(work)
    key = json.dumps(desc, sort_keys=True) + tag
    env_file = "sky.exr" if desc.get("sky", {}).get("model", "none") != "none" else "env.exr"
    with open(os.path.join(work, env_file), "rb") as f:
        env_hash = hashlib.sha256(f.read()).hexdigest()
    return hashlib.sha256((key + env_hash).encode()).hexdigest()[:12]


def reference_path(work, ref_spp):
    """Where Mitsuba's reference of ref_spp samples for WORK/scene.toml is cached."""
    return os.path.join(work, f"reference_{ref_spp}spp_{cache_key(work, f'|{ref_spp}')}.exr")


def heliodon_reference_paths(work, ref_spp):
    """Where the two halves of heliodon's own reference are cached."""
    h = cache_key(work, f"|heliodon|{ref_spp}")
    return [os.path.join(work, f"heliodon_reference_{ref_spp}spp_{h}_{k}.exr") for k in "ab"]


def reference(work, ref_spp):
    path = reference_path(work, ref_spp)
    if os.path.exists(path):
        print(f"reference: cached {os.path.basename(path)}")
        return read_exr(path)
    print(f"reference: rendering {ref_spp} spp with llvm_ad_rgb (cached afterwards) ...", flush=True)
    img, times = render_mitsuba("llvm_ad_rgb", work, ref_spp, seed=1_000_000, chunk=128)
    print(f"reference: {sum(times):.1f} s")
    write_exr(path, img)
    return img


def heliodon_reference(work, ref_spp, heliodon):
    """heliodon's own converged image: two renders of ref_spp / 2 samples with seeds of their
    own (independent randomisations of its Owen-scrambled Sobol' points), cached like the
    Mitsuba reference (keyed by the scene and its environment map; the binary that made it is
    recorded beside it). Returns (their mean, the variance of that mean per value,
    mean((a - b)^2) / 4, which the self-convergence errors take out)."""
    halves = heliodon_reference_paths(work, ref_spp)
    if all(os.path.exists(p) for p in halves):
        print(f"heliodon reference: cached {os.path.basename(halves[0])} and _b")
    else:
        print(f"heliodon reference: rendering 2 x {ref_spp // 2} spp (cached afterwards) ...",
              flush=True)
        t0 = time.perf_counter()
        for seed, path in zip((1_000_001, 1_000_002), halves):
            subprocess.run([heliodon, "render", os.path.join(work, "scene.toml"),
                            "--spp", str(ref_spp // 2), "--seed", str(seed), "--threads",
                            str(THREADS), "--overwrite", "--output", path],
                           check=True, stdout=subprocess.DEVNULL)
        with open(halves[0] + ".binary", "w") as f:
            f.write(heliodon + "\n")
        print(f"heliodon reference: {time.perf_counter() - t0:.1f} s")
    a, b = (read_exr(p) for p in halves)
    return 0.5 * (a + b), float(np.mean((a - b) ** 2)) / 4.0


def own_errors(img, ref, ref_variance):
    """Relative RMSE of img against the converged image of the same renderer, the reference's
    own noise (variance per value, ref_variance) taken out: E[(x - r)^2] = MSE(x) + Var(r)."""
    mse = float(np.mean((img - ref) ** 2)) - ref_variance
    return math.sqrt(max(mse, 0.0)) / float(ref.mean())


def errors(img, ref):
    d = img - ref
    rmse = float(np.sqrt(np.mean(d * d)))
    return rmse, rmse / float(ref.mean()), float(img.mean() / ref.mean() - 1.0)


def report(args):
    work = args.work
    desc = load_desc(work)
    w, h = desc["film"]["width"], desc["film"]["height"]
    spp = desc["film"]["spp"]
    ref = reference(work, args.ref_spp)
    with open(args.heliodon_times) as f:
        hel = json.load(f)
    hel_img = read_exr(os.path.join(work, desc["film"]["output"]))
    rows = []
    # Seconds: the median of the timed runs (after a warm-up), as the project's benchmarks
    # report on a shared machine.
    hel_time = float(np.median(hel["seconds"]))
    hel_spp = args.heliodon_spp or spp
    variant = "release, 2 threads" if hel_spp == spp else f"release, {hel_spp} spp"
    rows.append(("heliodon", variant, hel_spp, hel_time, hel.get("first", hel["seconds"][0]), hel_img))
    for path in args.heliodon_variant_times:
        # heliodon with adaptive or spread sampling (compare.sh --heliodon-adaptive,
        # --heliodon-spread): its mean samples per pixel in the spp column, rounded.
        with open(path) as f:
            v = json.load(f)
        rows.append(("heliodon", v["label"], round(float(np.median(v["mean_spp"]))),
                     float(np.median(v["seconds"])), v["first"],
                     read_exr(os.path.join(work, v["output"]))))
    n_hel = len(rows)
    load_start = os.getloadavg()[0]

    # llvm_ad_rgb: the first render traces and JIT-compiles the kernels (or loads them from
    # Dr.Jit's kernel cache); the following ones reuse them. Each sampler in turn.
    mi = mi_variant("llvm_ad_rgb")
    for sampler in args.samplers.split(","):
        # The sample count each sampler really takes (multijitter rounds to a square,
        # orthogonal to a prime squared, ldsampler to a power of two).
        taken = mi.load_dict({"type": sampler, "sample_count": int(spp)}).sample_count()
        mi_times, mi_img = [], None
        for r in range(args.repeats + 1):
            img, t = render_mitsuba("llvm_ad_rgb", work, spp, seed=r, sampler=sampler)
            mi_times.append(t[0])
            if r == 1 or args.repeats == 0:
                mi_img = img
        timed = mi_times[1:] if args.repeats else mi_times
        rows.append(("mitsuba 3", f"llvm {sampler}", taken, float(np.median(timed)), mi_times[0], mi_img))
        if sampler == "independent":
            write_exr(os.path.join(work, "mitsuba_llvm.exr"), mi_img)
    if args.scalar:
        img, t = render_mitsuba("scalar_rgb", work, spp, seed=7)
        rows.append(("mitsuba 3", "scalar independent", spp, t[0], t[0], img))
        write_exr(os.path.join(work, "mitsuba_scalar.exr"), img)
    load_end = os.getloadavg()[0]

    print()
    print(
        f"{args.label}: {w}x{h}, {spp} spp, {desc['film']['max_depth']} bounces (Mitsuba max_depth "
        f"{desc['film']['max_depth'] + 1}), {THREADS} threads; reference: Mitsuba llvm_ad_rgb "
        f"{args.ref_spp} spp; seconds: median of {max(args.repeats, 1)} after a warm-up "
        f"(first run in brackets); load average {load_start:.1f} -> {load_end:.1f}"
    )
    print(f"{'renderer':<10} | {'variant':<22} | {'spp':>4} | {'seconds':>16} | {'RMSE':>8} | "
          f"{'rel RMSE':>8} | {'mean - ref':>10} | {'1/(relRMSE^2 s)':>15} | {'heliodon / this':>15}")
    print("-" * 132)
    summary = {"label": args.label, "width": w, "height": h, "spp": spp, "ref_spp": args.ref_spp,
               "load": [load_start, load_end], "rows": []}
    _, rel_h, _ = errors(rows[0][5], ref)
    eff_h = 1.0 / (rel_h ** 2 * hel_time)
    for name, variant, taken, secs, first, img in rows:
        rmse, rel, mean = errors(img, ref)
        eff = 1.0 / (rel ** 2 * secs)
        print(f"{name:<10} | {variant:<22} | {taken:4d} | {secs:7.3f} ({first:6.3f}) | {rmse:8.4f} | "
              f"{rel:8.4f} | {100 * mean:+9.2f}% | {eff:15.1f} | {eff_h / eff:15.2f}")
        summary["rows"].append({"renderer": name, "variant": variant, "spp": int(taken),
                                "seconds": secs, "first": first, "rmse": rmse, "rel_rmse": rel,
                                "mean_vs_ref": mean, "efficiency": eff,
                                "heliodon_over_this": eff_h / eff})
    if args.heliodon:
        summary["own_reference"] = own_table(args, rows, n_hel, ref)
    with open(os.path.join(work, f"summary_{args.label}.json"), "w") as f:
        json.dump(summary, f, indent=1)
    img_h, img_m = rows[0][5], rows[n_hel][5]
    mean_diff = img_h.mean() / img_m.mean() - 1.0
    best = max(rows[n_hel:], key=lambda r: 1.0 / (errors(r[5], ref)[1] ** 2 * r[3]))
    print()
    for name, variant, _, secs, _, img in rows[:n_hel]:
        eff = 1.0 / (errors(img, ref)[1] ** 2 * secs)
        print(f"efficiency heliodon ({variant}) / mitsuba's best sampler ({best[1]}): "
              f"{eff * errors(best[5], ref)[1] ** 2 * best[3]:.2f}")
    print(f"mean difference heliodon vs independent {100 * mean_diff:+.2f}%")
    # Where the images differ: the bunny (centre crop) and the ground (bottom rows).
    for label, sl in (("centre 1/3 (bunny)", np.s_[h // 3: 2 * h // 3, w // 3: 2 * w // 3]),
                      ("bottom 1/4 (ground)", np.s_[3 * h // 4:, :]),
                      ("top 1/4 (sky)", np.s_[: h // 4, :])):
        r = ref[sl].mean()
        print(f"  mean vs reference, {label:<20}: heliodon {100 * (img_h[sl].mean() / r - 1):+6.2f}%, "
              f"mitsuba {100 * (img_m[sl].mean() / r - 1):+6.2f}%")
    if abs(mean_diff) > 0.02:
        print("WARNING: means differ by more than 2 %: the scenes are not the same")
        return 1
    return 0


def own_table(args, rows, n_hel, ref_m):
    """Efficiency from each renderer's error against its OWN converged image, with that image's
    noise taken out, beside the table against Mitsuba's reference. Against Mitsuba's reference
    every row's MSE also holds (a) the reference's own noise, the same constant for every row,
    which pulls all ratios towards 1, and (b) for heliodon, wherever its converged image differs
    from Mitsuba's, that difference as a floor no sample count lowers. Seen (3x3-smoothed
    difference of the 2048-spp references): silhouette pixels of the bunny up to 84 % brighter,
    where heliodon's shading-normal handling keeps them from going dark (issue 13); the horizon
    rows of the sun-and-sky scene; on the HDRI scene horizontal streaks and blocks in the
    panorama seen directly, where Mitsuba's image is the one that departs from an independent
    look-up of the map (panorama_check.py).
    This table measures noise per second alone; how far the two converged images are apart is
    printed below it."""
    ref_h, var_h = heliodon_reference(args.work, args.ref_spp, args.heliodon)
    # Mitsuba's reference is ref_spp independent samples; its independent row, s samples of
    # the same estimator, has E[MSE] = sigma^2 / s + sigma^2 / ref_spp, so the reference's
    # variance is MSE * s / (s + ref_spp).
    ind = next((r for r in rows[n_hel:] if r[1] == "llvm independent"), None)
    if ind is None:
        print("(no own-reference table: it needs Mitsuba's independent sampler in --samplers)")
        return None
    mse_ind = float(np.mean((ind[5] - ref_m) ** 2))
    var_m = mse_ind * ind[2] / (ind[2] + args.ref_spp)
    print()
    print(f"each renderer against its own converged image ({args.ref_spp} spp, its noise taken "
          f"out: heliodon's from its two halves, Mitsuba's from the independent row)")
    print(f"{'renderer':<10} | {'variant':<22} | {'spp':>4} | {'seconds':>8} | {'own rel RMSE':>12} | "
          f"{'1/(relRMSE^2 s)':>15} | {'heliodon / this':>15}")
    print("-" * 104)
    out = {"var_ref_heliodon": var_h, "var_ref_mitsuba": var_m, "rows": []}
    effs = []
    for i, (name, variant, taken, secs, _first, img) in enumerate(rows):
        rel = own_errors(img, ref_h, var_h) if i < n_hel else own_errors(img, ref_m, var_m)
        effs.append((1.0 / (rel ** 2 * secs) if rel > 0 else float("inf"), rel))
    eff_h = effs[0][0]
    best = None
    for i, (name, variant, taken, secs, _first, img) in enumerate(rows):
        eff, rel = effs[i]
        ratio = eff_h / eff
        print(f"{name:<10} | {variant:<22} | {taken:4d} | {secs:8.3f} | {rel:12.4f} | {eff:15.1f} | "
              f"{ratio:15.2f}")
        out["rows"].append({"renderer": name, "variant": variant, "own_rel_rmse": rel,
                            "efficiency": eff, "heliodon_over_this": ratio})
        if i >= n_hel and variant.startswith("llvm") and (best is None or eff > best[1]):
            best = (variant, eff)
    # The two converged images: their RMS difference with both noises taken out.
    diff2 = float(np.mean((ref_h - ref_m) ** 2)) - var_h - var_m
    model = math.sqrt(max(diff2, 0.0)) / float(ref_m.mean())
    print()
    for i in range(n_hel):
        print(f"efficiency heliodon ({rows[i][1]}) / mitsuba's best sampler ({best[0]}), each "
              f"against its own converged image: {effs[i][0] / best[1]:.2f}")
    print(f"converged images: heliodon's mean {100 * (ref_h.mean() / ref_m.mean() - 1):+.2f}% "
          f"from Mitsuba's, RMS difference {model:.4f} of the mean (the noise of both taken out)")
    out["best"] = {"variant": best[0], "heliodon_over_this": eff_h / best[1]}
    out["best"]["heliodon_rows_over_this"] = {rows[i][1]: effs[i][0] / best[1] for i in range(n_hel)}
    out["converged_rel_rms_difference"] = model
    out["converged_mean_difference"] = float(ref_h.mean() / ref_m.mean() - 1)
    return out


# --------------------------------------------------------------------------------------------
# ray casts


def rays(args):
    """Mitsuba's ray-cast rates on the bunny, with the rays of heliodon's benches/rays.rs:
    primary rays of a 1024² 45° pinhole camera on +z at 2.5 bounding radii, and 2^20 random
    rays from random points on the bounding sphere towards random points inside it."""
    mi = mi_variant("llvm_ad_rgb")
    import drjit as dr

    res, n_random = 1024, 1 << 20
    meshes = [("bunny.obj", "obj"), ("bunny_100k.ply", "ply")]
    root = os.path.join(os.path.dirname(REPO), "shared", "data", "meshes")
    for name, kind in meshes:
        path = os.path.join(root, name)
        if not os.path.exists(path):
            print(f"skipping {name}: {path} not found")
            continue
        scene = mi.load_dict({"type": "scene", "m": {"type": kind, "filename": path}})
        bb = scene.bbox()
        c = np.array((bb.min + bb.max) * 0.5)
        r = 0.5 * float(dr.norm(bb.max - bb.min))
        tan = math.tan(math.radians(22.5))
        x, y = np.meshgrid(np.arange(res), np.arange(res))
        u = (((x + 0.5) / res) * 2 - 1).ravel() * tan
        v = (1 - ((y + 0.5) / res) * 2).ravel() * tan
        d = np.stack([u, v, -np.ones_like(u)], 1)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        o = np.broadcast_to(c + np.array([0, 0, 2.5 * r]), d.shape)
        rng = np.random.default_rng(42)

        def in_ball(n):
            p = rng.normal(size=(n, 3))
            p /= np.linalg.norm(p, axis=1, keepdims=True)
            return p * rng.random((n, 1)) ** (1 / 3)

        so = rng.normal(size=(n_random, 3))
        so = c + r * so / np.linalg.norm(so, axis=1, keepdims=True)
        sd = c + r * in_ball(n_random) - so
        sd /= np.linalg.norm(sd, axis=1, keepdims=True)
        print(f"{name}: mitsuba llvm_ad_rgb, {THREADS} threads")
        for label, (oo, dd) in (("primary 1024²", (o, d)), ("random 2^20", (so, sd))):
            ray = mi.Ray3f(mi.Point3f(*[mi.Float(oo[:, k].astype(np.float32)) for k in range(3)]),
                           mi.Vector3f(*[mi.Float(dd[:, k].astype(np.float32)) for k in range(3)]))
            dr.eval(ray)
            n = dr.width(ray.o)
            out = []
            for what, f in (("preliminary (t, prim)", lambda: scene.ray_intersect_preliminary(ray).t),
                            ("full SurfaceInteraction", lambda: scene.ray_intersect(ray).t),
                            ("any-hit ray_test", lambda: scene.ray_test(ray))):
                best = math.inf
                for _ in range(4):  # the first compiles the kernel
                    t0 = time.perf_counter()
                    res_ = f()
                    dr.eval(res_)
                    dr.sync_thread()
                    best = min(best, time.perf_counter() - t0)
                out.append(f"{what} {n / best / 1e6:.1f}")
            hits = int(np.count_nonzero(np.array(scene.ray_test(ray))))
            print(f"  {label}: " + ", ".join(out) + f" M rays/s; {100 * hits / n:.0f}% hit")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("prepare")
    a.add_argument("work")
    a = sub.add_parser("scene")
    a.add_argument("work")
    a.add_argument("width", type=int)
    a.add_argument("height", type=int)
    a.add_argument("spp", type=int)
    a.add_argument("--source", default=None, help="heliodon scene file (../scene.toml)")
    a = sub.add_parser("report")
    a.add_argument("work")
    a.add_argument("--heliodon-times", required=True)
    a.add_argument("--ref-spp", type=int, default=2048)
    a.add_argument("--repeats", type=int, default=2)
    a.add_argument("--heliodon-spp", type=int, default=None,
                   help="samples per pixel of heliodon's image, if not the film's")
    a.add_argument("--heliodon-variant-times", action="append", default=[],
                   help="times of heliodon's runs with other sampling (compare.sh "
                        "--heliodon-adaptive, --heliodon-spread): an extra heliodon row each")
    a.add_argument("--scalar", action="store_true")
    a.add_argument("--samplers", default="independent,multijitter,orthogonal,ldsampler",
                   help="Mitsuba samplers to time, comma-separated")
    a.add_argument("--label", default="hdri", help="the scene's name in the table and summary")
    a.add_argument("--heliodon", default=None,
                   help="heliodon binary: also render heliodon's own converged image and "
                        "report each renderer's efficiency against its own")
    sub.add_parser("rays")
    args = p.parse_args()
    if args.cmd == "prepare":
        prepare(args.work)
    elif args.cmd == "scene":
        write_scene(args.work, args.width, args.height, args.spp, args.source)
    elif args.cmd == "report":
        sys.exit(report(args))
    elif args.cmd == "rays":
        rays(args)


if __name__ == "__main__":
    main()
