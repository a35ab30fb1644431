"""The two FMUs of the example, built into target/coupled/ when missing or older than their
sources:
- the msqs mooring FMU, `cargo run -q --release --bin msqs -- fmu DECK --inputs pose --depth D
  --g 9.80665 -o target/coupled/NAME.fmu` (README "Using the FMU from fmpy");
- the platform FMU, `pythonfmu build -f OC3HywindPlatform.py platform_model.py` (PythonFMU).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
TARGET = REPO / "target" / "coupled"

# name -> (deck, depth [m]); the FMU is target/coupled/<fmu name>.fmu
DECKS = {
    "oc3": (REPO / "tests" / "data" / "decks" / "OC3Hywind_MAP.dat", 320.0, "OC3Hywind_pose"),
    "taut": (HERE / "OC3_taut_wire.dat", 320.0, "OC3_taut_wire_pose"),
}


def _stale(output, sources):
    if not output.is_file():
        return True
    built = output.stat().st_mtime
    return any(Path(s).stat().st_mtime > built for s in sources)


def mooring_fmu(deck="oc3", quiet=True):
    """Path of the msqs pose FMU of `deck` ("oc3" or "taut"), built if needed."""
    path, depth, name = DECKS[deck]
    output = TARGET / f"{name}.fmu"
    sources = [path] + list((REPO / "src").rglob("*.rs")) + list((REPO / "fmu-build" / "src").rglob("*.rs"))
    if _stale(output, sources):
        TARGET.mkdir(parents=True, exist_ok=True)
        command = ["cargo", "run", "-q", "--release", "--bin", "msqs", "--", "fmu", str(path),
                   "--inputs", "pose", "--depth", repr(depth), "--g", "9.80665", "-o", str(output)]
        # scripts/venv.sh first: it points bindgen (fmi-sys's build) at a libclang if needed.
        shell = "source scripts/venv.sh >/dev/null && " + " ".join(f"'{c}'" for c in command)
        result = subprocess.run(["bash", "-c", shell], cwd=REPO, capture_output=True, text=True)
        if result.returncode != 0:
            raise RuntimeError(f"{' '.join(command)} failed:\n{result.stderr}")
        if not quiet:
            print(result.stderr.strip(), file=sys.stderr)
    return output


def platform_fmu():
    """Path of the PythonFMU platform FMU, built if needed."""
    output = TARGET / "OC3HywindPlatform.fmu"
    sources = [HERE / "OC3HywindPlatform.py", HERE / "platform_model.py"]
    if _stale(output, sources):
        TARGET.mkdir(parents=True, exist_ok=True)
        pythonfmu = Path(sys.executable).with_name("pythonfmu")
        command = [str(pythonfmu) if pythonfmu.exists() else (shutil.which("pythonfmu") or "pythonfmu"),
                   "build", "-f", str(sources[0]), str(sources[1]), "-d", str(TARGET)]
        result = subprocess.run(command, cwd=HERE, capture_output=True, text=True,
                                env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
        if result.returncode != 0 or not output.is_file():
            raise RuntimeError(f"{' '.join(command)} failed:\n{result.stdout}\n{result.stderr}")
    return output
