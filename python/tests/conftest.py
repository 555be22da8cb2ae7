"""Shared fixtures: the repository, the `splashlab` binary the results are compared with, and
synthetic recordings made by `splashlab synth`."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "data" / "scenes"

# The side-view bounce of tests/cli_analyze.rs, shortened: 54 frames of 160 × 240 px.
SYNTH_SET = ["drop.frames_after_impact=20", "camera.height=240", "camera.plate_y_px=190.5"]


def _binary() -> Path:
    given = os.environ.get("SPLASHLAB_BIN")
    if given:
        return Path(given)
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("cargo is not on PATH: the command-line results to compare with cannot be built")
    # A no-op when `cargo test` or `cargo build` has built it already (CI runs cargo test first).
    subprocess.run([cargo, "build", "--quiet", "--bin", "splashlab"], cwd=REPO, check=True)
    return REPO / "target" / "debug" / "splashlab"


@pytest.fixture(scope="session")
def cli():
    """Run the `splashlab` binary: cli("info", path, "--json") -> CompletedProcess."""
    binary = _binary()

    def run(*args, check=True):
        p = subprocess.run([str(binary), "--quiet", *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"splashlab {' '.join(map(str, args))} exited {p.returncode}: {p.stderr}")
        return p

    return run


@pytest.fixture(scope="session")
def synth(cli, tmp_path_factory):
    """synth(format) -> path of a synthetic side-view bounce written by `splashlab synth`."""
    made = {}

    def make(fmt: str) -> Path:
        if fmt not in made:
            out = tmp_path_factory.mktemp(f"synth-{fmt}") / "s"
            sets = [a for s in SYNTH_SET for a in ("--set", s)]
            cli("synth", SCENES / "synth-bounce-side.toml", "--format", fmt, "--out", out, *sets)
            name = {"cine": "video.cine", "cine-packed10": "video.cine", "tiff": "video.tif", "png": "frames"}[fmt]
            made[fmt] = out / name
        return made[fmt]

    return make


def cli_json(cli, *args):
    return json.loads(cli(*args).stdout)
