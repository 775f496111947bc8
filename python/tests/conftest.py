"""Shared fixtures: the repository root and the `heliodon` command-line binary."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli() -> str:
    """The `heliodon` binary: $HELIODON_CLI, else target/debug/heliodon (which `cargo test
    --workspace` has just rebuilt in scripts/test-all.sh), else target/release/heliodon, else
    one on the PATH. A stale binary fails the bit-for-bit comparisons."""
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    candidates = [os.environ.get("HELIODON_CLI")]
    candidates += [str(target / p / "heliodon") for p in ("debug", "release")]
    candidates.append(shutil.which("heliodon"))
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    pytest.fail("no heliodon binary: run `cargo build -p heliodon-cli` or set HELIODON_CLI")
