#!/usr/bin/env bash
# heliodon vs Mitsuba 3 on the bunny under an environment map and under sun and sky (see
# README.md), against Mitsuba's independent, multijitter, orthogonal and ldsampler samplers.
#
#   bench/mitsuba/compare.sh [--quick] [--no-rays] [--heliodon-spp N] [--heliodon-adaptive REL]
#                            [--heliodon-spread] [--heliodon-splits N] [--heliodon-light-samples M]
#                            [--scene hdri|sunsky|all]
#
# --quick: 256×256, 16 spp, reference 256 spp, one timed run each (a minute or so);
# default: 512×512, 64 spp, reference 2048 spp, best of two timed runs after a warm-up.
# --no-rays: skip the ray-cast benchmarks (cargo bench and Mitsuba's ray_intersect).
# --heliodon-adaptive REL: also time heliodon with adaptive sampling (--adaptive REL, at most
#   4 × its spp a pixel), reported as a row of its own beside the fixed-spp one.
# --heliodon-spread: also time heliodon with spread sampling (--spread: its spp as the mean a
#   pixel takes, spread by the pixels' noise), another row of its own.
# --heliodon-splits N: also time heliodon with N paths a camera sample from its first hit
#   (--splits N), a row of its own, and with --heliodon-spread one with both.
# --heliodon-light-samples M: the --heliodon-splits rows with M light samples at the first hit
#   (--light-samples M).
# --heliodon-spp N: heliodon renders N samples per pixel (Mitsuba keeps the film's), for a
#   comparison at equal error rather than equal samples.
# --scene: which scene (default all: scene.toml as "hdri", then scene-sunsky.toml).
# --repeats N: timed runs after the warm-up (default 1 quick, 3 full); seconds are medians.
# HELIODON_BIN=path: time that heliodon binary instead of building target/release/heliodon.
# Work files (prepared inputs, images, the cached reference) go to bench/mitsuba/work/.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
work="$here/work"
quick=0
rays=1
hspp=""
adaptive=""
spread=0
splits=""
light_samples=""
scenes="hdri sunsky"
repeats=""
while [ $# -gt 0 ]; do
    case "$1" in
        --quick) quick=1 ;;
        --no-rays) rays=0 ;;
        --heliodon-spp) shift; hspp="${1:?--heliodon-spp needs a number}" ;;
        --heliodon-adaptive) shift; adaptive="${1:?--heliodon-adaptive needs a relative error}" ;;
        --heliodon-spread) spread=1 ;;
        --heliodon-splits) shift; splits="${1:?--heliodon-splits needs a number}" ;;
        --heliodon-light-samples) shift; light_samples="${1:?--heliodon-light-samples needs a number}" ;;
        --scene) shift; case "${1:-}" in hdri|sunsky) scenes="$1" ;; all) ;; *) echo "--scene: hdri, sunsky or all" >&2; exit 2 ;; esac ;;
        --repeats) shift; repeats="${1:?--repeats needs a number}" ;;
        *) echo "usage: $0 [--quick] [--no-rays] [--heliodon-spp N] [--heliodon-adaptive REL] [--heliodon-spread] [--heliodon-splits N] [--heliodon-light-samples M] [--scene hdri|sunsky|all] [--repeats N]" >&2; exit 2 ;;
    esac
    shift
done
if [ "$quick" = 1 ]; then
    width=256 height=256 spp=16 ref_spp=256 repeats="${repeats:-1}"
else
    width=512 height=512 spp=64 ref_spp=2048 repeats="${repeats:-3}"
fi
hspp="${hspp:-$spp}"
threads=2

# 1–2. libLLVM for Dr.Jit and the venv with Mitsuba 3 + numpy (env.sh).
source "$here/env.sh"
"$py" -c "import mitsuba, drjit; print('mitsuba', mitsuba.__version__, 'drjit', drjit.__version__, 'libLLVM', '$llvm')"

# 3. heliodon, release build (or HELIODON_BIN=path/to/heliodon to time a given binary).
if [ -n "${HELIODON_BIN:-}" ]; then
    heliodon="$HELIODON_BIN"
    echo "== heliodon: $heliodon (HELIODON_BIN, not rebuilt)"
else
    echo "== cargo build --release -p heliodon-cli"
    (cd "$repo" && cargo build --release -p heliodon-cli -q)
    heliodon="$repo/target/release/heliodon"
fi

# 4. The same inputs for both: clamped env.exr, bunny.obj with normals.
mkdir -p "$work"
"$py" "$here/bench.py" prepare "$work"
status=0
for scene in $scenes; do
    case "$scene" in
        hdri) source_toml="$here/scene.toml" ;;
        sunsky) source_toml="$here/scene-sunsky.toml" ;;
    esac
    "$py" "$here/bench.py" scene "$work" "$width" "$height" "$spp" --source "$source_toml"
    if [ "$scene" = sunsky ]; then
        # Mitsuba's sky: the one heliodon bakes, without the sun (a directional light there).
        read -r zenith azimuth turbidity < <("$py" -c 'import tomllib,sys; d=tomllib.load(open(sys.argv[1],"rb")); print(d["sun"]["zenith_deg"], d["sun"]["azimuth_deg"], d["sky"]["turbidity"])' "$work/scene.toml")
        "$heliodon" sky render --model preetham --turbidity "$turbidity" --sun-zenith "$zenith" \
            --sun-azimuth "$azimuth" --no-sun --projection latlong --width 2048 -o "$work/sky.exr" >/dev/null
    fi

    # 5. heliodon: a warm-up run, then $repeats timed runs (render time from --json; the
    #    scene build — mesh, BVH, environment sampler — is excluded, as Mitsuba's scene load is).
    echo "== $scene: heliodon render, ${width}x${height}, ${hspp} spp, ${threads} threads"
    times="$work/heliodon_times.json"
    secs=()
    for i in $(seq 0 "$repeats"); do
        s="$("$heliodon" render "$work/scene.toml" --spp "$hspp" --threads "$threads" --overwrite --json |
            "$py" -c 'import json,sys; print(json.load(sys.stdin)["frames_rendered"][0]["seconds"])')"
        echo "   run $i: $s s"
        secs+=("$s")
    done
    first="${secs[0]}"
    rest=("${secs[@]:1}")
    [ "${#rest[@]}" = 0 ] && rest=("$first")
    "$py" -c "import json,sys; json.dump({'first': float(sys.argv[1]), 'seconds': [float(x) for x in sys.argv[2:]]}, open('$times','w'))" "$first" "${rest[@]}"

    # 5b. heliodon's other samplings, each the same warm-up and timed runs (mean spp from
    #     --json) and a row of its own: --heliodon-adaptive REL (adaptive sampling up to 4 × its
    #     spp a pixel), --heliodon-spread (its spp as a mean, spread by noise), --heliodon-splits N
    #     (N paths a camera sample from its first hit; with --heliodon-spread, also both).
    variant_args=()
    variants=()
    [ -n "$adaptive" ] && variants+=("adaptive|adaptive $adaptive, cap $((4 * hspp))|--adaptive $adaptive --spp $((4 * hspp))")
    [ "$spread" = 1 ] && variants+=("spread|spread, mean $hspp|--spread --spp $hspp")
    split_label="splits $splits" split_args="--splits $splits"
    if [ -n "$light_samples" ]; then
        split_label+=", light samples $light_samples" split_args+=" --light-samples $light_samples"
    fi
    [ -n "$splits" ] && variants+=("splits|$split_label|$split_args --spp $hspp")
    [ -n "$splits" ] && [ "$spread" = 1 ] &&
        variants+=("spread_splits|spread, mean $hspp, $split_label|--spread $split_args --spp $hspp")
    for v in "${variants[@]}"; do
        IFS='|' read -r slug label vargs <<< "$v"
        echo "== $scene: heliodon render $vargs"
        vtimes="$work/heliodon_${slug}_times.json"
        runs=()
        for i in $(seq 0 "$repeats"); do
            # shellcheck disable=SC2086 # vargs is a list of flags
            r="$("$heliodon" render "$work/scene.toml" $vargs --threads "$threads" --overwrite \
                --output "$work/heliodon_${slug}.exr" --json |
                "$py" -c 'import json,sys; f=json.load(sys.stdin)["frames_rendered"][0]; print(f["seconds"], f["mean_spp"])')"
            echo "   run $i: ${r% *} s, ${r#* } spp a pixel"
            runs+=("$r")
        done
        "$py" -c "
import json, sys
runs = [tuple(map(float, r.split())) for r in sys.argv[3:]]
timed = runs[1:] or runs
json.dump({'label': sys.argv[1], 'first': runs[0][0], 'seconds': [t for t, _ in timed],
           'mean_spp': [n for _, n in timed], 'output': sys.argv[2]}, open('$vtimes', 'w'))" \
            "$label" "heliodon_${slug}.exr" "${runs[@]}"
        variant_args+=(--heliodon-variant-times "$vtimes")
    done

    # 6. Mitsuba renders with each sampler, reference, errors, the table.
    echo "== $scene: mitsuba 3"
    "$py" "$here/bench.py" report "$work" --heliodon-times "$times" "${variant_args[@]}" --ref-spp "$ref_spp" \
        --heliodon-spp "$hspp" --label "$scene" --heliodon "$heliodon" \
        --repeats "$repeats" $([ "$quick" = 1 ] || echo --scalar) || status=$?
done

# 7. Ray casts on the bunny: heliodon's benches/rays.rs and Mitsuba's ray_intersect.
if [ "$rays" = 1 ]; then
    echo "== heliodon: cargo bench -p heliodon-render --bench rays (RAYON_NUM_THREADS=$threads)"
    (cd "$repo" && RAYON_NUM_THREADS="$threads" cargo bench -q -p heliodon-render --bench rays)
    echo "== mitsuba: ray casts, the same rays"
    "$py" "$here/bench.py" rays
fi
exit "$status"
