#!/usr/bin/env bash
# Builds the abi3 wheel once (`maturin build --release`, → target/wheels) and tests it under
# every CPython 3.9–3.13 found (pyenv's /root/.pyenv/versions/3.X.*, or python3.X on the PATH):
# a fresh venv per interpreter, the wheel, numpy, pandas, pvlib and pytest, then `import
# heliodon` and the pytest suite. Prints one line per interpreter and exits non-zero if any
# fails. Not run by CI (CI tests one interpreter, scripts/test-python.sh); needs PyPI.
set -uo pipefail
cd "$(dirname "$0")/.."

target="${CARGO_TARGET_DIR:-$PWD/target}"
tools="$target/python-venv"
[ -x "$tools/bin/maturin" ] || { python3 -m venv "$tools" && "$tools/bin/pip" install -q maturin; }
rm -f "$target"/wheels/heliodon-*.whl
"$tools/bin/maturin" build --release -q --out "$target/wheels" || exit 1
wheel=$(ls "$target"/wheels/heliodon-*-cp39-abi3-*.whl | head -1)
echo "wheel: $wheel"

status=0
for minor in 9 10 11 12 13; do
    python=$(ls -d /root/.pyenv/versions/3.$minor.*/bin/python3 2>/dev/null | tail -1)
    [ -n "$python" ] || python=$(command -v "python3.$minor" || true)
    if [ -z "$python" ]; then
        echo "3.$minor: not installed"
        continue
    fi
    venv="$target/python-3.$minor"
    rm -rf "$venv"
    "$python" -m venv "$venv" &&
        "$venv/bin/pip" install -q "$wheel" pytest pvlib >/dev/null 2>&1 ||
        { echo "3.$minor: install failed"; status=1; continue; }
    version=$("$venv/bin/python" -c 'import sys, heliodon; print(sys.version.split()[0], heliodon.__version__)')
    result=$(cd python/tests && "$venv/bin/python" -m pytest -q -p no:cacheprovider . 2>&1 | tail -1)
    case "$result" in
        *failed*|*error*) status=1 ;;
    esac
    echo "3.$minor ($version): $result"
done
exit $status
