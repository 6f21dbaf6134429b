"""Shared fixtures: the repository's assets and the `levelsets` CLI the values are held to."""

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
ASSETS = REPO / "assets"


def _find_cli() -> Path:
    if os.environ.get("LEVELSETS_BIN"):
        return Path(os.environ["LEVELSETS_BIN"])
    for profile in ("debug", "release"):
        p = REPO / "target" / profile / "levelsets"
        if p.exists():
            return p
    # Not built yet: build it (the README's test command has, in CI).
    subprocess.run(["cargo", "build", "--quiet", "-p", "levelsets", "--bin", "levelsets"], cwd=REPO, check=True)
    return REPO / "target" / "debug" / "levelsets"


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI with the given arguments (CPU backend where it has one) and returns the
    parsed --json output."""
    exe = _find_cli()

    def run(*args, expect_ok=True):
        r = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
        if expect_ok:
            assert r.returncode == 0, r.stderr
            out = r.stdout.strip()
            return json.loads(out) if out else None
        return r

    return run


@pytest.fixture(scope="session")
def assets():
    return ASSETS
