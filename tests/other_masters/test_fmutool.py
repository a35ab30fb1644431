"""fmutool -check (FMU Manipulation Toolbox): the FMI 2.0 XSD conformity check of
modelDescription.xml and its semantic checks, on the OC3 FMU with both input modes."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest


def fmutool():
    # The console script sits next to the interpreter in a venv; else take it from PATH.
    candidate = Path(sys.executable).with_name("fmutool")
    if candidate.is_file():
        return str(candidate)
    found = shutil.which("fmutool")
    assert found, "fmutool not found: pip install -r tests/other_masters/requirements.txt"
    return found


def check(fmu):
    result = subprocess.run(
        [fmutool(), "-input", str(fmu), "-check"], capture_output=True, text=True, timeout=300
    )
    return result.returncode, result.stdout + result.stderr


@pytest.mark.parametrize("mode", ["pose", "nodes"])
def test_fmutool_check_passes(mode, request):
    fmu = request.getfixturevalue(f"oc3_{mode}_fmu")
    code, output = check(fmu)
    assert code == 0, f"fmutool -check exited {code}:\n{output}"
    assert "This FMU seems to be compliant with FMI-2.0." in output, output
    assert "No semantic error against the FMI-2 standard." in output, output
    for level in ("WARNING", "ERROR", "CRITICAL"):
        assert not any(line.startswith(level) for line in output.splitlines()), output


def test_fmutool_check_catches_a_broken_description(oc3_pose_fmu, tmp_path):
    """The check is not vacuous: an element FMI 2.0 does not allow makes it fail."""
    import zipfile

    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(oc3_pose_fmu) as source, zipfile.ZipFile(broken, "w") as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b"<ModelStructure>", b"<ModelStructure><Bogus/>", 1)
            target.writestr(item, data)
    code, output = check(broken)
    assert code != 0, output
    assert "does not validate with FMI standard" in output, output
