#!/usr/bin/env bash
# Regenerates the renderer's pictures under docs/images/ from the example scenes.
# Run: bash docs/make-render-images.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p heliodon-cli
h=target/release/heliodon
$h render examples/bunny-day.toml --mkdir --force
cp out/bunny-day/day_sheet.png docs/images/render-bunny-day-sheet.png
cp out/bunny-day/day_0001.png docs/images/render-bunny-day-morning.png
$h render examples/bunny-day-preetham.toml --mkdir --force
cp out/bunny-day-preetham/day_sheet.png docs/images/render-bunny-day-preetham-sheet.png
$h render examples/bunny-twilight.toml --mkdir --force
cp out/bunny-twilight/twilight_sheet.png docs/images/render-bunny-twilight-sheet.png
$h render examples/bunny-in-photo.toml --mkdir --force
cp out/bunny-in-photo/photo.png docs/images/render-bunny-in-photo.png
$h render examples/bunny-in-photo.toml --mkdir --force --holdout lecture
cp out/bunny-in-photo/photo.png docs/images/render-bunny-in-photo-lecture-holdout.png
$h render examples/bunny-in-photo.toml --mkdir --force --spread
cp out/bunny-in-photo/photo_spp.png docs/images/render-bunny-in-photo-spread-spp.png
$h render examples/terminator.toml --mkdir --force
cp out/terminator/bunny.png docs/images/render-terminator-fix.png
$h render examples/terminator.toml --mkdir --force --no-terminator-fix
cp out/terminator/bunny.png docs/images/render-terminator-nofix.png
$h render examples/dusk-street.toml --overwrite
cp out/dusk-street/dusk.png docs/images/render-dusk-street.png
echo "images written to docs/images"
