"""The FMU's binary itself, as users get it: binaries/linux64/msqs.so of the OC3 FMU that the
wheel's ``msqs fmu`` wrote in a clean environment (conftest.py's ``user_fmus``; the library the
wheel's binary carries, built with zig for glibc 2.17). The library is read from the FMU with
`objdump -T` (binutils, there wherever gcc is): the glibc it needs, what it exports, its size.
Under CI (CI=true) a missing objdump fails; elsewhere it skips.
"""
import ctypes
import os
import re
import shutil
import subprocess
import zipfile

import pytest



CI = os.environ.get("CI") == "true"
GLIBC_FLOOR = (2, 17)
MAX_LIBRARY_BYTES = 2_000_000
MAX_FMU_BYTES = 1_000_000

# FMI 2.0 (fmi2Functions.h): the functions of every FMU and those of co-simulation, which this
# FMU implements; model exchange's ten (fmi2EnterEventMode .. fmi2GetNominalsOfContinuousStates)
# make the 44 and must not be there.
COMMON = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
}
CO_SIMULATION = {
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep",
    "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}


@pytest.fixture(scope="module")
def built(user_fmus, tmp_path_factory):
    """(path of the .fmu, path of its extracted msqs.so, what msqs fmu printed)."""
    fmu, output, _ = user_fmus["oc3"]
    library = tmp_path_factory.mktemp("binary") / "msqs.so"
    with zipfile.ZipFile(fmu) as z:
        library.write_bytes(z.read("binaries/linux64/msqs.so"))
    return fmu, library, output


def objdump_dynamic_symbols(library):
    """`objdump -T` rows as (flags, section, version, name)."""
    objdump = shutil.which("objdump")
    if objdump is None:
        message = "objdump (binutils) is not installed"
        if CI:
            pytest.fail(message)
        pytest.skip(message)
    text = subprocess.run(
        [objdump, "-T", str(library)], capture_output=True, text=True, check=True
    ).stdout
    rows = []
    # e.g. "0000000000048150 g    DF .text  0000000000000008  Base        fmi2GetTypesPlatform"
    #      "0000000000000000      DF *UND*  0000000000000000 (GLIBC_2.14) memcpy"
    pattern = re.compile(r"^[0-9a-f]{16} (.{7}) (\S+)\s+[0-9a-f]+\s+(\(?[\w.]+\)?)?\s+(\S+)$")
    for line in text.splitlines():
        m = pattern.match(line)
        if m:
            flags, section, version, name = m.groups()
            rows.append((flags, section, (version or "").strip("()"), name))
    assert rows, f"no dynamic symbols parsed from objdump -T:\n{text}"
    return rows


def test_glibc_symbol_versions_at_most_2_17(built):
    _, library, output = built
    versions = sorted(
        {tuple(int(n) for n in v[len("GLIBC_"):].split("."))
         for _, _, v, _ in objdump_dynamic_symbols(library)
         if re.fullmatch(r"GLIBC_[0-9.]+", v)}
    )
    assert versions, "the library requires no GLIBC_ symbol version at all"
    highest = versions[-1]
    assert highest[:2] <= GLIBC_FLOOR, (
        f"highest GLIBC_ version {'.'.join(map(str, highest))} > 2.17:\n{output}"
    )
    # msqs fmu's own reading of the ELF says the same.
    assert f"needs glibc >= {'.'.join(map(str, highest))}" in output


def test_exports_exactly_the_co_simulation_functions(built):
    _, library, _ = built
    exported = {
        name for flags, section, _, name in objdump_dynamic_symbols(library)
        if section != "*UND*" and "l" not in flags.split()
    }
    assert not {n for n in exported if not n.startswith("fmi2")}, (
        f"non-FMI symbols exported: {sorted(n for n in exported if not n.startswith('fmi2'))}"
    )
    assert exported == COMMON | CO_SIMULATION, (
        f"missing: {sorted(COMMON | CO_SIMULATION - exported)}, "
        f"unexpected: {sorted(exported - COMMON - CO_SIMULATION)}"
    )
    assert len(exported) == 34


def test_no_libgcc_s_from_zig(built):
    """zig links its own unwinder: the zig build needs only glibc's libraries."""
    _, library, _ = built
    text = subprocess.run(
        [shutil.which("objdump") or "objdump", "-p", str(library)],
        capture_output=True, text=True, check=True,
    ).stdout
    needed = re.findall(r"NEEDED\s+(\S+)", text)
    assert needed and not [n for n in needed if "gcc" in n], needed


def test_sizes(built):
    fmu, library, _ = built
    assert library.stat().st_size <= MAX_LIBRARY_BYTES, f"msqs.so: {library.stat().st_size} bytes"
    assert fmu.stat().st_size <= MAX_FMU_BYTES, f"{fmu.name}: {fmu.stat().st_size} bytes"


def test_the_stripped_library_loads_here(built):
    """dlopen the library out of the FMU and ask its FMI version (no instance needed)."""
    _, library, _ = built
    lib = ctypes.CDLL(str(library))
    lib.fmi2GetVersion.restype = ctypes.c_char_p
    assert lib.fmi2GetVersion() == b"2.0"
    lib.fmi2GetTypesPlatform.restype = ctypes.c_char_p
    assert lib.fmi2GetTypesPlatform() == b"default"
