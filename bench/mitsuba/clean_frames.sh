#!/usr/bin/env bash
# Clean frames (issue 13): the README's main job, examples/bunny-day.toml (12 frames,
# 480×360, atmosphere sky), rendered with seeds 1 and 2 and OPTIONS (default
# "--adaptive 0.02 --spp 32 --denoise"), the wall time of each and the load average; then
# every frame's two-seed RMS noise (frame_noise.py). REFERENCE_FRAMES (e.g. "0..1") also
# renders those frames with seeds 7 and 8 at REFERENCE_SPP (default 1024) once into
# out/clean-frames/ref-{7,8}/ (kept for later runs) and reports each frame's error against
# them, which sees a denoiser's blur as well as its noise. Times are only meaningful on an
# otherwise idle machine: the load is printed beside them.
#     bash bench/mitsuba/clean_frames.sh
#     REFERENCE_FRAMES=0..1 OPTIONS="--spp 32" bash bench/mitsuba/clean_frames.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
options="${OPTIONS:---adaptive 0.02 --spp 32 --denoise}"
out=out/clean-frames
source bench/mitsuba/env.sh >/dev/null
cargo build -q --release -p heliodon-cli
heliodon=target/release/heliodon
rm -rf "$out/seed-1" "$out/seed-2"
for seed in 1 2; do
    echo "== seed $seed: $options (load $(cut -d' ' -f1-3 /proc/loadavg))"
    start=$(date +%s%N)
    # shellcheck disable=SC2086
    "$heliodon" render examples/bunny-day.toml $options --seed "$seed" \
        --output "$out/seed-$seed/day.exr" --mkdir >/dev/null
    ms=$((($(date +%s%N) - start) / 1000000))
    echo "   $((ms / 1000)).$(printf %03d $((ms % 1000))) s wall (load after $(cut -d' ' -f1-3 /proc/loadavg))"
done
reference=()
if [ -n "${REFERENCE_FRAMES:-}" ]; then
    for seed in 7 8; do
        "$heliodon" render examples/bunny-day.toml --frame-range "$REFERENCE_FRAMES" \
            --spp "${REFERENCE_SPP:-1024}" --seed "$seed" --output "$out/ref-$seed/day.exr" \
            --mkdir >/dev/null
    done
    reference=(--reference "$out/ref-7" "$out/ref-8")
fi
"$py" bench/mitsuba/frame_noise.py "$out/seed-1" "$out/seed-2" "${reference[@]}"
