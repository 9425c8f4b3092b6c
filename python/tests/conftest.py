"""Shared fixtures of the Python tests: where the sources, the scenarios and the wcs executable
are (ctest sets WCS_SOURCE_DIR and WCS_BINARY; run by hand, the defaults find a build in build/)."""

import os
import pathlib
import subprocess
import sys

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("WCS_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BINARY = pathlib.Path(os.environ.get("WCS_BINARY", SOURCE_DIR / "build" / "wcs"))
SCENARIOS = SOURCE_DIR / "scenarios"
sys.path.insert(0, str(SOURCE_DIR / "bench" / "python"))


def run_wcs(*args, check=True):
    """Runs the wcs executable; returns the CompletedProcess (text)."""
    return subprocess.run([str(BINARY), *map(str, args)], capture_output=True, text=True, check=check)


@pytest.fixture(scope="session")
def noisy():
    import wcs
    return wcs.load_scenario(SCENARIOS / "paper-noisy.yaml")
