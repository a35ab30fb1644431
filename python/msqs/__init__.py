"""msqs: the multisegmented quasi-static (MSQS) mooring model of NREL's MAP, as FMI 2.0 FMUs.

The wheel installs the ``msqs`` command (a compiled program: ``msqs solve``, ``msqs check``,
``msqs fmu``, ...), which carries the FMU's prebuilt library, and this package, a thin layer
that runs it. Nothing here needs a compiler.

>>> import msqs
>>> fmu = msqs.build_fmu("OC3Hywind_MAP.dat", inputs="pose", depth=320.0, g=9.80665)
"""
import os
import pathlib
import subprocess
import sys
import sysconfig
from importlib import metadata

__all__ = ["build_fmu", "executable", "MsqsError", "__version__"]

#: The installed distribution's version, the one ``msqs --version`` prints.
__version__ = metadata.version("msqs")


class MsqsError(RuntimeError):
    """The ``msqs`` command failed; the message is what it printed on stderr."""


def executable() -> pathlib.Path:
    """The path of the ``msqs`` program this package was installed with.

    Looked up in the install scheme's scripts folder first (a venv's ``bin``, ``~/.local/bin``
    for a ``--user`` install, ...), then next to the running Python, then on ``PATH``.
    """
    name = "msqs.exe" if sys.platform == "win32" else "msqs"
    folders = [sysconfig.get_path("scripts")]
    user_scheme = {"posix": "posix_user", "nt": "nt_user"}.get(os.name)
    if user_scheme and user_scheme in sysconfig.get_scheme_names():
        folders.append(sysconfig.get_path("scripts", scheme=user_scheme))
    folders.append(os.path.dirname(sys.executable))
    for folder in folders:
        candidate = pathlib.Path(folder) / name
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return candidate
    for folder in os.environ.get("PATH", "").split(os.pathsep):
        candidate = pathlib.Path(folder) / name
        if folder and candidate.is_file() and os.access(candidate, os.X_OK):
            return candidate
    raise MsqsError(
        f"cannot find the msqs program (looked in {', '.join(map(str, folders))} and on PATH): "
        "reinstall the msqs wheel"
    )


def build_fmu(
    deck,
    *,
    inputs: str = "nodes",
    depth: float = None,
    rho: float = None,
    g: float = None,
    output=None,
) -> pathlib.Path:
    """Writes an FMI 2.0 co-simulation FMU of a mooring deck and returns its path.

    Runs ``msqs fmu DECK --inputs INPUTS [--depth D] [--rho R] [--g G] [-o OUTPUT]``; the
    deck's warnings and the summary the command prints go to this process's stderr.

    Parameters
    ----------
    deck : str or os.PathLike
        The deck: the paper's format or MAP++'s (OpenFAST) input file.
    inputs : {"nodes", "pose"}
        ``"nodes"``: the x, y, z of every Vessel node are the FMU's inputs; ``"pose"``: one
        rigid-body pose (x, y, z [m], roll, pitch, yaw [rad]) per body.
    depth : float, optional
        Water depth [m]; the seabed is z = -depth. Default: the depth of the deepest Fix node
        (required for MAP++ decks, whose anchors say ``depth``).
    rho : float, optional
        Water density [kg/m^3]; default 1025.
    g : float, optional
        Gravity [m/s^2]; default 9.81 (OpenFAST uses 9.80665).
    output : str or os.PathLike, optional
        The FMU to write; default: the deck's name with ``.fmu``, in the current directory.

    Returns
    -------
    pathlib.Path
        The FMU written (absolute).

    Raises
    ------
    MsqsError
        The deck could not be read or solved into an FMU (the message says why, with the
        deck's line and column where there is one).
    ValueError
        ``inputs`` is not ``"nodes"`` or ``"pose"``.
    """
    if inputs not in ("nodes", "pose"):
        raise ValueError(f"inputs must be 'nodes' or 'pose', got {inputs!r}")
    deck = pathlib.Path(deck)
    if output is None:
        output = pathlib.Path.cwd() / (deck.stem + ".fmu")
    output = pathlib.Path(output).absolute()
    args = [str(executable()), "fmu", str(deck), "--inputs", inputs, "-o", str(output)]
    for flag, value in (("--depth", depth), ("--rho", rho), ("--g", g)):
        if value is not None:
            args += [flag, repr(float(value))]
    result = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if result.stdout:
        sys.stderr.write(result.stdout)
    if result.stderr:
        sys.stderr.write(result.stderr)
    if result.returncode != 0:
        message = result.stderr.strip() or f"msqs fmu exited {result.returncode}"
        raise MsqsError(message)
    return output
