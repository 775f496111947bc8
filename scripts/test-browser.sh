#!/usr/bin/env bash
# The browser test of `heliodon view` (tests/browser/test_view.py): headless Chromium
# (Debian's `chromium`; Playwright's own browser download is not used) driven by Playwright's
# Python package in a venv under target/. Needs the `heliodon` binary `cargo test` has built
# (target/debug/heliodon; HELIODON_BIN to use another). Installs chromium with apt where it
# is missing and we are root (CI); elsewhere says what to install.
set -euo pipefail
cd "$(dirname "$0")/.."

target="${CARGO_TARGET_DIR:-$PWD/target}"
venv="${HELIODON_BROWSER_VENV:-$target/browser-venv}"
python="${PYTHON:-python3}"
chromium="${CHROMIUM:-$(command -v chromium || true)}"

if [ -z "$chromium" ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
        chromium="$(command -v chromium)"
    else
        echo "the browser test needs Chromium: apt-get install chromium (or set CHROMIUM)" >&2
        exit 1
    fi
fi
if ! "$python" -c 'import venv, ensurepip' >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        apt-get update -qq && apt-get install -y -qq python3-venv >/dev/null
    else
        echo "$python cannot make a venv: install python3-venv" >&2
        exit 1
    fi
fi
[ -x "$venv/bin/python" ] || "$python" -m venv "$venv"
"$venv/bin/python" -m pip install -q --upgrade playwright pytest
[ -n "${HELIODON_BIN:-}" ] || cargo build -q -p heliodon-cli
CHROMIUM="$chromium" "$venv/bin/python" -m pytest -q tests/browser
