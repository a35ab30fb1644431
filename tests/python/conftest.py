"""Fixtures for the FMU tests: the FMUs (built once per session) and the msqs CLI.

The FMUs are built from the bundled decks with the packager, exactly as the README says:
``cargo run -q --release -p fmu-build -- DECK --inputs MODE [options] -o NAME.fmu``; the eight
FMUs (four decks x two input modes) share one cdylib, which cargo builds once.
"""
import json
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DECKS_DIR = REPO / "tests" / "data" / "decks"

# name -> (deck file, packager/CLI environment options)
DECKS = {
    "fig4": ("fig4.map", []),
    "fig8": ("fig8.map", []),
    "oc3": ("OC3Hywind_MAP.dat", ["--depth", "320", "--g", "9.80665"]),
    "oc4": ("OC4Semi_MAP.dat", ["--depth", "200", "--g", "9.80665"]),
}
MODES = ("nodes", "pose")
CASES = [(deck, mode) for deck in DECKS for mode in MODES]


def _run(args, **kwargs):
    result = subprocess.run(args, cwd=REPO, capture_output=True, text=True, **kwargs)
    if result.returncode != 0:
        raise RuntimeError(
            f"{' '.join(map(str, args))} exited {result.returncode}:\n{result.stderr}"
        )
    return result


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """{(deck, mode): path to the .fmu}, all eight built once."""
    cargo = shutil.which("cargo") or "cargo"
    out = tmp_path_factory.mktemp("fmus")
    paths = {}
    for deck, mode in CASES:
        file, options = DECKS[deck]
        path = out / f"{deck}_{mode}.fmu"
        _run(
            [cargo, "run", "-q", "--release", "-p", "fmu-build", "--",
             str(DECKS_DIR / file), "--inputs", mode, *options, "-o", str(path)]
        )
        paths[(deck, mode)] = path
    return paths


@pytest.fixture(scope="session")
def msqs_bin():
    """The release msqs CLI (built here so that it matches the FMUs' sources)."""
    cargo = shutil.which("cargo") or "cargo"
    _run([cargo, "build", "-q", "--release", "--bin", "msqs"])
    binary = REPO / "target" / "release" / "msqs"
    assert binary.exists()
    return binary


@pytest.fixture(scope="session")
def solve(msqs_bin):
    """solve(deck, pose_with_angles_in_degrees) -> the JSON of
    ``msqs solve DECK --pose ... --json --stiffness nodes`` (which holds K_body and K_nodes)."""
    cache = {}

    def run(deck, pose):
        key = (deck, tuple(pose))
        if key not in cache:
            file, options = DECKS[deck]
            result = _run(
                [str(msqs_bin), "solve", str(DECKS_DIR / file), *options,
                 "--pose", ",".join(repr(float(p)) for p in pose),
                 "--json", "--stiffness", "nodes"]
            )
            cache[key] = json.loads(result.stdout)
        return cache[key]

    return run
