"""The msqs wheel as a user gets it: built by scripts/build-wheel.sh, installed into a new venv
with fmpy only, and run in a clean environment (``env -i``, PATH = a folder that hides the
compilers, the venv's bin, /usr/bin:/bin) from a new empty folder, so that nothing of the
repository, cargo, rustc, cc or zig can help.

Checks: the tag (manylinux2014 x86_64, and auditwheel agrees), the size (<= 5 MB),
``msqs --version`` = ``msqs.__version__`` = ``python -m msqs --version``, ``msqs fmu`` on OC3
(pose inputs) and Fig. 8 (node inputs) and ``msqs.build_fmu``, fmpy's ``simulate_fmu`` of each
FMU against ``msqs solve`` of the same deck and pose (1e-9), the deck's warnings in ``msqs
fmu``'s output and in the FMU's log, and that two FMUs of one deck made with libraries of
different bytes have different GUIDs and refuse each other's states. test_binary.py checks the
library the wheel writes into FMUs (glibc <= 2.17, exports, size).

The wheel, the venv and the FMUs are conftest.py's session fixtures (``wheel``, ``user``,
``user_fmus``), which test_binary.py shares.
"""
import json
import math
import os
import re
import shutil
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import pytest

from conftest import DECKS_DIR, HIDDEN, REPO, VERSION, build_fmu

MAX_WHEEL_BYTES = 5_000_000
GLIBC_FLOOR = (2, 17)
TOLERANCE = 1e-9


def test_the_tools_are_not_there(user):
    for name in HIDDEN:
        result = user(["sh", "-c", f"{name} --version"], check=False)
        assert result.returncode != 0, f"{name} ran in the clean environment"
    where = user(["sh", "-c", "command -v msqs"]).stdout.strip()
    assert "/venv/bin/msqs" in where, where
    assert REPO not in user.work.parents, "the working folder is outside the repository"


def test_tag_size_and_auditwheel(wheel):
    assert re.fullmatch(
        rf"msqs-{re.escape(VERSION)}-py3-none-manylinux2014_x86_64\.manylinux_2_17_x86_64\.whl",
        wheel.name,
    ), wheel.name
    assert wheel.stat().st_size <= MAX_WHEEL_BYTES, f"{wheel.stat().st_size} bytes"
    auditwheel = Path(sys.executable).with_name("auditwheel")
    result = subprocess.run([str(auditwheel), "show", str(wheel)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    text = " ".join(result.stdout.split())
    match = re.search(r'consistent with the following platform tag: "manylinux_(\d+)_(\d+)_x86_64"',
                      text)
    assert match, result.stdout
    assert (int(match.group(1)), int(match.group(2))) <= GLIBC_FLOOR, result.stdout
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
    assert f"msqs-{VERSION}.data/scripts/msqs" in names, names
    assert "msqs/__init__.py" in names and "msqs/__main__.py" in names, names


def test_versions_agree(user):
    assert user(["msqs", "--version"]).stdout.strip() == f"msqs {VERSION}"
    assert user([user.python, "-c", "import msqs; print(msqs.__version__)"]).stdout.strip() \
        == VERSION
    assert user([user.python, "-m", "msqs", "--version"]).stdout.strip() == f"msqs {VERSION}"


def test_msqs_fmu_says_what_it_wrote(user_fmus):
    for name, (path, output, _) in user_fmus.items():
        assert f"wrote {path}" in output, output
        assert re.search(r"\d+ inputs, \d+ outputs, \d+ parameters", output), output
        assert re.search(r"needs glibc >= 2\.\d+", output), output
        assert f"msqs {VERSION} (" in output, output


SIMULATE = """
import json, sys
import numpy as np
from fmpy import read_model_description, simulate_fmu
fmu, inputs = sys.argv[1], json.loads(sys.argv[2])
md = read_model_description(fmu)
outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
rows = simulate_fmu(fmu, stop_time=1.0, output_interval=1.0, start_values=inputs, output=outputs)
print(json.dumps({name: float(rows[-1][name]) for name in outputs}))
"""


def simulate(user, fmu, inputs):
    result = user([user.python, "-c", SIMULATE, str(fmu), json.dumps(inputs)])
    # fmpy's logger prints what the FMU logs (the deck's warnings) before the JSON line.
    return json.loads(result.stdout.strip().splitlines()[-1])


def assert_close(fmu_value, cli_value, scale, what):
    assert abs(fmu_value - cli_value) <= TOLERANCE * max(scale, 1.0), (what, fmu_value, cli_value)


def test_oc3_pose_fmus_equal_msqs_solve(user, user_fmus):
    pose = {"platform.x": 6.0, "platform.y": -2.0, "platform.z": 0.5, "platform.roll": 0.01,
            "platform.pitch": -0.02, "platform.yaw": 0.05}
    degrees = [pose["platform.x"], pose["platform.y"], pose["platform.z"],
               *(math.degrees(pose[f"platform.{a}"]) for a in ("roll", "pitch", "yaw"))]
    solved = json.loads(user(["msqs", "solve", "OC3Hywind_MAP.dat", "--depth", "320", "--g",
                              "9.80665", "--pose", ",".join(map(repr, degrees)),
                              "--json"]).stdout)
    scale = max(e["T_fair"] for e in solved["elements"])
    for name in ("oc3", "python"):
        out = simulate(user, user_fmus[name][0], pose)
        for e in solved["elements"]:
            for key, quantity in (("T_fair", "T_fair"), ("H", "H"), ("V", "V")):
                assert_close(out[f"line[{e['id']}].{quantity}"], e[key], scale, (name, e["id"], key))
        load = solved["bodies"][0]["load"]
        for value, axis in zip(load, ("Fx", "Fy", "Fz", "Mx", "My", "Mz")):
            moment = 100.0 if axis.startswith("M") else 1.0
            assert_close(out[f"platform.{axis}"], value, scale * moment, (name, axis))


def test_fig8_nodes_fmu_equals_msqs_solve(user, user_fmus):
    solved = json.loads(user(["msqs", "solve", "fig8.map", "--json"]).stdout)
    out = simulate(user, user_fmus["fig8"][0], {})
    scale = max(e["T_fair"] for e in solved["elements"])
    for e in solved["elements"]:
        assert_close(out[f"line[{e['id']}].T_fair"], e["T_fair"], scale, e["id"])
        assert_close(out[f"line[{e['id']}].H"], e["H"], scale, e["id"])
    connect = [n for n in solved["nodes"] if n["kind"] == "connect"]
    assert connect, "Fig. 8 has Connect nodes"
    for n in connect:
        for axis in "xyz":
            assert_close(out[f"node[{n['id']}].{axis}"], n[axis], 1e3, (n["id"], axis))


LOGGED = """
import json, sys
from fmpy import simulate_fmu
messages = []
def logger(environment, instance, status, category, message):
    messages.append((status, category.decode(), message.decode()))
simulate_fmu(sys.argv[1], stop_time=0.1, output_interval=0.1, logger=logger,
             debug_logging=sys.argv[2] == "on")
print(json.dumps(messages))
"""


def test_deck_warnings_in_the_output_and_the_fmu_log(user):
    text = (DECKS_DIR / "OC3Hywind_MAP.dat").read_text() + "wave_kinematics\n"
    (user.work / "warned.dat").write_text(text)
    result = user(["msqs", "fmu", "warned.dat", "--depth", "320", "-o", "warned.fmu"])
    assert "warned.dat: deck line 18, column 1: warning: option 'wave_kinematics'" \
        in result.stderr, result.stderr
    assert "1 deck warning" in result.stdout, result.stdout
    quiet = json.loads(user([user.python, "-c", LOGGED, "warned.fmu", "off"]).stdout.splitlines()[-1])
    assert not [m for m in quiet if "wave_kinematics" in m[2]], "only with debug logging on"
    messages = json.loads(user([user.python, "-c", LOGGED, "warned.fmu", "on"]).stdout.splitlines()[-1])
    deck_warnings = [m for m in messages if "wave_kinematics" in m[2]]
    assert len(deck_warnings) == 1, messages
    status, category, message = deck_warnings[0]
    assert (status, category) == (0, "logWarning"), deck_warnings
    assert message.startswith("warned.dat: deck line 18, column 1: warning:"), message


def test_libraries_of_other_bytes_give_other_guids_and_refuse_each_others_states(
        user_fmus, msqs_bin, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    from test_fmu import Log

    wheel_fmu = user_fmus["oc3"][0]
    dev_fmu = build_fmu(msqs_bin, DECKS_DIR / "OC3Hywind_MAP.dat", tmp_path / "dev.fmu",
                        "--inputs", "pose", "--depth", "320", "--g", "9.80665")
    libraries = []
    for fmu in (wheel_fmu, dev_fmu):
        with zipfile.ZipFile(fmu) as z:
            libraries.append(z.read("binaries/linux64/msqs.so"))
    assert libraries[0] != libraries[1], "the wheel's and the development build's libraries"
    descriptions = [read_model_description(str(f)) for f in (wheel_fmu, dev_fmu)]
    assert descriptions[0].guid != descriptions[1].guid

    logs = [Log(), Log()]
    slaves = []
    for fmu, md, log in zip((wheel_fmu, dev_fmu), descriptions, logs):
        slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                          modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=fmu.stem)
        slave.instantiate(callbacks=log.callbacks, loggingOn=False)
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slaves.append(slave)
    state = slaves[0].getFMUstate()
    saved = slaves[0].serializeFMUstate(state)
    slaves[0].freeFMUstate(state)
    with pytest.raises(FMICallException):
        slaves[1].deSerializeFMUstate(saved)
    refusal = logs[1].messages()[-1]
    assert "the state belongs to another FMU: it was saved by GUID " + descriptions[0].guid \
        in refusal, refusal
    # Its own FMU takes it back.
    slaves[0].setFMUstate(slaves[0].deSerializeFMUstate(saved))
    for slave in slaves:
        slave.terminate()
        slave.freeInstance()


def readme_install_lines():
    """The first indented block of README.md's "## Install" section."""
    text = (REPO / "README.md").read_text()
    section = text[text.index("\n## Install"):]
    block = re.search(r"\n\n((?:    .*\n)+)", section).group(1)
    return [line[4:] for line in block.splitlines()]


def test_the_readme_install_lines_work_as_pasted(wheel):
    """README's five lines, in bash from the repository's root, with the wheel where
    scripts/build-wheel.sh puts it; they print a fairlead tension and msqs fmu no warning."""
    lines = readme_install_lines()
    assert len(lines) == 5, lines
    wheels = sorted((REPO / "target" / "wheels").glob("msqs-*.whl"))
    if wheels != [wheel]:
        pytest.skip(f"the README's lines take target/wheels/msqs-*.whl; the wheel here is {wheel}")
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    venv_bin = str(REPO / ".venv" / "bin")
    env["PATH"] = os.pathsep.join(p for p in env["PATH"].split(os.pathsep) if p != venv_bin)
    result = subprocess.run(["bash", "-euo", "pipefail", "-c", "\n".join(lines)], cwd=REPO,
                            env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    out = result.stdout.strip().splitlines()
    assert re.fullmatch(r"T_fair,1 at 10 m surge: \d+\.\d kN", out[-1]), result.stdout
    assert any("0 deck warnings" in line for line in out), result.stdout
    assert "warning" not in result.stderr.lower(), result.stderr
    print(f"\n{out[-1]}", file=sys.stderr)
