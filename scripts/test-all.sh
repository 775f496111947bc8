#!/usr/bin/env bash
# The README's test command: every Rust test, the Python package's tests, then the browser
# test of `heliodon view` (headless Chromium).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
bash scripts/test-python.sh
# The binary `cargo test --workspace` built (`cargo build -p heliodon-cli` after the Python
# build recompiled dependencies for minutes in CI).
HELIODON_BIN="${CARGO_TARGET_DIR:-$PWD/target}/debug/heliodon" bash scripts/test-browser.sh
