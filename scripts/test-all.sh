#!/usr/bin/env bash
# The README's test command: every Rust test, the Python package's tests, then the browser
# test of `heliodon view` (headless Chromium).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
bash scripts/test-python.sh
bash scripts/test-browser.sh
