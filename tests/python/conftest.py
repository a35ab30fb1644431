"""Fixtures for the FMU tests: the FMUs (built once per session) and the msqs CLI.

The FMUs are written from the bundled decks by the release binary's ``msqs fmu DECK --inputs
MODE [options] -o NAME.fmu`` (the eight FMUs: four decks x two input modes); the binary carries
the library of its own build (the wheel's, built for glibc 2.17, is tested in test_wheel.py).
"""
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
import time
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
VERSION = re.search(r'^version = "([^"]+)"', (REPO / "Cargo.toml").read_text(), re.M).group(1)
# What a user of the wheel does not need, hidden in its clean environment (`user`).
HIDDEN = ("cargo", "rustc", "rustup", "cc", "gcc", "c++", "g++", "clang", "ld", "zig")
CASES = [(deck, mode) for deck in DECKS for mode in MODES]


def _run(args, **kwargs):
    result = subprocess.run(args, cwd=REPO, capture_output=True, text=True, **kwargs)
    if result.returncode != 0:
        raise RuntimeError(
            f"{' '.join(map(str, args))} exited {result.returncode}:\n{result.stderr}"
        )
    return result


@pytest.fixture(scope="session")
def msqs_bin():
    """The release msqs CLI (built here so that it matches the sources)."""
    cargo = shutil.which("cargo") or "cargo"
    _run([cargo, "build", "-q", "--release", "--bin", "msqs"])
    binary = REPO / "target" / "release" / "msqs"
    assert binary.exists()
    return binary


def build_fmu(msqs_bin, deck_path, output, *options):
    """``msqs fmu DECK OPTIONS -o OUTPUT`` with the release binary; returns OUTPUT."""
    _run([str(msqs_bin), "fmu", str(deck_path), *options, "-o", str(output)])
    return output


@pytest.fixture(scope="session")
def fmus(tmp_path_factory, msqs_bin):
    """{(deck, mode): path to the .fmu}, all eight built once."""
    out = tmp_path_factory.mktemp("fmus")
    paths = {}
    for deck, mode in CASES:
        file, options = DECKS[deck]
        paths[(deck, mode)] = build_fmu(
            msqs_bin, DECKS_DIR / file, out / f"{deck}_{mode}.fmu", "--inputs", mode, *options
        )
    return paths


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


# The wheel as a user gets it (test_wheel.py, test_binary.py). It is built once per session
# by scripts/build-wheel.sh (minutes: the whole crate with fat LTO, linked by zig);
# MSQS_WHEEL=path/to.whl uses one already built instead.


@pytest.fixture(scope="session")
def wheel():
    """The wheel: MSQS_WHEEL, or the one scripts/build-wheel.sh builds (its last line)."""
    given = os.environ.get("MSQS_WHEEL")
    if given:
        return Path(given).resolve()
    started = time.perf_counter()
    result = subprocess.run(["bash", "scripts/build-wheel.sh"], cwd=REPO, capture_output=True,
                            text=True)
    assert result.returncode == 0, f"scripts/build-wheel.sh failed:\n{result.stderr[-6000:]}"
    path = REPO / result.stdout.strip().splitlines()[-1]
    print(f"\nscripts/build-wheel.sh: {path.name} in {time.perf_counter() - started:.0f} s",
          file=sys.stderr)
    assert path.is_file(), result.stdout
    return path


@pytest.fixture(scope="session")
def user(wheel, tmp_path_factory):
    """A new venv with the wheel and fmpy, and a runner of commands in a clean environment
    from a new empty folder: user(args) -> CompletedProcess (text)."""
    root = tmp_path_factory.mktemp("user")
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "-q", "--disable-pip-version-check"]
    fmpy = next(line for line in (REPO / "tests/python/requirements.txt").read_text().splitlines()
                if line.startswith("fmpy=="))
    subprocess.run([*pip, str(wheel), fmpy], check=True)
    hide = root / "hidden"
    hide.mkdir()
    for name in HIDDEN:
        stub = hide / name
        stub.write_text(f"#!/bin/sh\necho 'test_wheel: {name} is hidden' >&2\nexit 127\n")
        stub.chmod(0o755)
    work = root / "work"
    work.mkdir()
    env = {"PATH": f"{hide}:{venv / 'bin'}:/usr/bin:/bin", "HOME": str(root), "LANG": "C.UTF-8"}

    def run(args, check=True):
        result = subprocess.run(["env", "-i", *[f"{k}={v}" for k, v in env.items()], *args],
                                cwd=work, capture_output=True, text=True)
        if check:
            assert result.returncode == 0, (
                f"{' '.join(map(str, args))} exited {result.returncode}:\n{result.stderr}"
            )
        return result

    run.work = work
    run.python = "python"
    return run


@pytest.fixture(scope="session")
def user_fmus(user):
    """The three FMUs made in the clean environment: {name: (path, msqs fmu's output, seconds)}."""
    for name in ("OC3Hywind_MAP.dat", "fig8.map"):
        shutil.copy(DECKS_DIR / name, user.work / name)
    made = {}
    for name, args in (
        ("oc3", ["OC3Hywind_MAP.dat", "--inputs", "pose", "--depth", "320", "--g", "9.80665"]),
        ("fig8", ["fig8.map", "--inputs", "nodes"]),
    ):
        started = time.perf_counter()
        result = user(["msqs", "fmu", *args, "-o", f"{name}.fmu"])
        made[name] = (user.work / f"{name}.fmu", result.stdout + result.stderr,
                      time.perf_counter() - started)
    started = time.perf_counter()
    result = user([user.python, "-c", textwrap.dedent("""
        import msqs
        path = msqs.build_fmu("OC3Hywind_MAP.dat", inputs="pose", depth=320, g=9.80665,
                              output="python.fmu")
        print(path)
    """)])
    made["python"] = (Path(result.stdout.strip().splitlines()[-1]), result.stderr,
                      time.perf_counter() - started)
    for name, (path, output, seconds) in made.items():
        assert path.is_file(), (name, output)
        print(f"\n{name}: {seconds:.2f} s\n{output}", file=sys.stderr)
    return made
