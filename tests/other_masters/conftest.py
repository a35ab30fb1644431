"""Fixtures for the other-masters tests: the OC3 Hywind FMU, built once per session with the
same command a user would run (`cargo run --release --bin msqs -- fmu ...` from the repository root)."""

import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DECK = "tests/data/decks/OC3Hywind_MAP.dat"


def build_fmu(output: Path, inputs: str) -> Path:
    command = [
        "cargo", "run", "-q", "--release", "--bin", "msqs", "--", "fmu",
        DECK, "--depth", "320", "--g", "9.80665", "--inputs", inputs, "-o", str(output),
    ]
    result = subprocess.run(command, cwd=REPO, capture_output=True, text=True)
    assert result.returncode == 0, (
        f"{' '.join(command)} failed ({result.returncode}):\n{result.stdout}\n{result.stderr}"
    )
    assert output.is_file(), f"{output} was not written"
    return output


@pytest.fixture(scope="session")
def oc3_pose_fmu(tmp_path_factory) -> Path:
    """OC3 Hywind (depth 320 m, g 9.80665) with pose inputs platform.x .. platform.yaw."""
    return build_fmu(tmp_path_factory.mktemp("fmu") / "oc3_pose.fmu", "pose")


@pytest.fixture(scope="session")
def oc3_nodes_fmu(tmp_path_factory) -> Path:
    """The same deck with nodes inputs vessel[k].x/y/z."""
    return build_fmu(tmp_path_factory.mktemp("fmu") / "oc3_nodes.fmu", "nodes")
