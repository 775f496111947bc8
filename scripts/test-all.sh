#!/usr/bin/env bash
# The README's test command: every Rust test, then the Python package's tests.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
bash scripts/test-python.sh
