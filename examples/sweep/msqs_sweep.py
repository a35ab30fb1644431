"""msqs_sweep: many poses (and parameter sets) of an msqs FMU, on kept FMU2Slave instances,
serially or on Dask workers.

The fast way to sweep a quasi-static FMU is to keep one instance alive and step it through the
poses: fmpy's ``simulate_fmu`` extracts, loads and instantiates the FMU for every case, which
costs milliseconds, while a kept ``FMU2Slave`` costs tens of microseconds per pose. This module
makes that the easy way:

- A sweep is a table of cases: the FMU's inputs per case (``Sweep.inputs``) and, optionally,
  parameters per case (``Sweep.parameters``, e.g. ``line[1].L``), and the Real outputs to read.
- The cases are cut into **chunks**: runs of consecutive cases with equal parameters, at most
  ``chunk_size`` long. A chunk is the unit of work sent to a worker.
- Each worker process extracts the FMU once (per FMU, by its SHA-256) and each of its threads
  keeps one ``FMU2Slave``. A chunk starts from the initialized state of its parameters: the first
  chunk with a parameter set initializes the instance (fmi2Reset, parameters, fmi2ExitInitialization-
  Mode) and saves that state (fmi2GetFMUstate); every chunk, that first one included, then
  restores it (fmi2SetFMUstate, bit for bit) and steps through its cases, each solve warm-started
  from the previous case of the chunk. So a case's result depends only on its chunk, never on
  the worker, the order in which chunks run, or how many workers there are: ``workers=0``
  (serial, in-process), a LocalCluster and a remote cluster give bit-identical results for the
  same chunking.
- **Failures are data.** The runner sets ``solver.on_failure`` (hold by default: the step ends
  with fmi2Warning, ``solver.ok`` false). A case whose solve fails is recorded with ``ok`` false,
  its outputs NaN and the FMU's logged reason; with ``on_failure="stop"`` a discarded step is
  recorded so and the instance is restored to the chunk's initial state for the next case. A
  parameter set the FMU refuses at initialization fails the cases of its chunks, with the reason;
  an exception or a lost worker fails its chunk's cases, with the reason. None stops the sweep.

Entry points: ``FmuInfo.read(path)``, ``Sweep``, ``run(sweep, fmu, workers=..., scheduler=...)``
-> ``Results``, ``provenance(...)`` (the attributes saved with a result), ``build_fmu(...)``.
Workers need numpy, fmpy and this module: a LocalCluster's workers import it from here, a remote
cluster's get it with ``Client.upload_file``; the FMU itself is shipped to the workers as bytes.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import hashlib
import math
import os
import platform
import shlex
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from collections import OrderedDict
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
OC3_DECK = REPO / "tests" / "data" / "decks" / "OC3Hywind_MAP.dat"
# OpenFAST's OC3-Hywind environment (README: the FMU the demo and the tests build)
OC3_OPTIONS = ("--depth", "320", "--g", "9.80665")
POSE_INPUTS = tuple(f"platform.{n}" for n in ("x", "y", "z", "roll", "pitch", "yaw"))

ON_FAILURE = {"stop": 1, "hold": 2}  # the FMU's solver.on_failure values
# per-case status: the fmi2Status of the step (0 OK, 1 Warning, 2 Discard, 3 Error); INIT_FAILED:
# the chunk's initialization failed; LOST: the chunk's task failed (an exception, a lost worker)
STATUS_INIT_FAILED = 10
STATUS_LOST = 11
STATUS_NAMES = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal",
                STATUS_INIT_FAILED: "initialization failed", STATUS_LOST: "task failed"}
MAX_CHUNK = 1000
MIN_CHUNK = 16
STATE_CACHE = 32  # initialized states kept per instance (one per parameter set), LRU


# ---------------------------------------------------------------------------------------------
# The FMU


@dataclass(frozen=True)
class FmuInfo:
    """What a sweep needs to know of an FMU, read from its modelDescription.xml."""

    path: Path
    sha256: str
    guid: str
    model_name: str
    description: str
    version: str  # the msqs version that made the FMU (fmiModelDescription version)
    generation_tool: str
    generation_date: str
    inputs: tuple
    outputs: tuple
    parameters: tuple

    @classmethod
    def read(cls, path):
        from fmpy import read_model_description

        path = Path(path).resolve()
        md = read_model_description(str(path))
        by = {"input": [], "output": [], "parameter": []}
        for v in md.modelVariables:
            if v.causality in by:
                by[v.causality].append(v.name)
        return cls(
            path=path,
            sha256=hashlib.sha256(path.read_bytes()).hexdigest(),
            guid=md.guid,
            model_name=md.modelName,
            description=md.description or "",
            version=md.version or "",
            generation_tool=md.generationTool or "",
            generation_date=md.generationDateAndTime or "",
            inputs=tuple(by["input"]),
            outputs=tuple(by["output"]),
            parameters=tuple(by["parameter"]),
        )

    def lines(self):
        """The element ids k of the ``line[k].T_fair`` outputs, in order."""
        ids = []
        for name in self.outputs:
            if name.startswith("line[") and name.endswith("].T_fair"):
                ids.append(int(name[len("line["):-len("].T_fair")]))
        return ids


def build_fmu(out, deck=OC3_DECK, options=OC3_OPTIONS, inputs="pose", quiet=False):
    """Builds ``out`` from ``deck`` with the packager, as README says:
    ``cargo run -q --release --bin msqs -- fmu DECK --inputs pose OPTIONS -o OUT``. cargo rebuilds
    the library only if its sources changed; the packaging itself takes a second."""
    cargo = shutil.which("cargo") or "cargo"
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    args = [cargo, "run", "-q", "--release", "--bin", "msqs", "--", "fmu", str(deck),
            "--inputs", inputs, *options, "-o", str(out)]
    if not quiet:
        print(f"building {out} ({shlex.join(args[1:])})", file=sys.stderr)
    done = subprocess.run(args, cwd=REPO, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{shlex.join(args)} exited {done.returncode}:\n{done.stderr}")
    return out


# ---------------------------------------------------------------------------------------------
# Cases and chunks


@dataclass
class Sweep:
    """A table of cases.

    inputs: (n, len(input_names)) values of the FMU's inputs per case, in the FMU's units
        (radians for the pose angles).
    outputs: the Real outputs to read after each step (``solver.ok`` and ``solver.iterations``
        are always read).
    parameters: optional (n, len(parameter_names)) Real parameter values per case; cases with
        equal parameters share initializations.
    chunk_size: the most cases per chunk; None: ``default_chunk_size(n)`` (a function of the
        number of cases only, so that every worker count gives the same chunks).
    on_failure: "hold" (a failed solve is a Warning, the run goes on from the last good solution)
        or "stop" (a Discard; the instance is restored to the chunk's initial state).
    """

    inputs: np.ndarray
    outputs: tuple
    input_names: tuple = POSE_INPUTS
    parameters: np.ndarray | None = None
    parameter_names: tuple = ()
    chunk_size: int | None = None
    on_failure: str = "hold"

    def __post_init__(self):
        self.inputs = np.ascontiguousarray(self.inputs, dtype=np.float64)
        if self.inputs.ndim != 2 or self.inputs.shape[1] != len(self.input_names):
            raise ValueError(f"inputs must be (cases, {len(self.input_names)}), "
                             f"not {self.inputs.shape}")
        self.outputs = tuple(self.outputs)
        self.input_names = tuple(self.input_names)
        self.parameter_names = tuple(self.parameter_names)
        if self.parameters is None:
            if self.parameter_names:
                raise ValueError("parameter_names without parameters")
            self.parameters = np.zeros((len(self.inputs), 0))
        self.parameters = np.ascontiguousarray(self.parameters, dtype=np.float64)
        if self.parameters.shape != (len(self.inputs), len(self.parameter_names)):
            raise ValueError(f"parameters must be (cases, {len(self.parameter_names)}), "
                             f"not {self.parameters.shape}")
        if self.on_failure not in ON_FAILURE:
            raise ValueError(f"on_failure must be one of {sorted(ON_FAILURE)}")
        if self.chunk_size is not None and self.chunk_size < 1:
            raise ValueError("chunk_size must be at least 1")
        if not np.all(np.isfinite(self.inputs)) or not np.all(np.isfinite(self.parameters)):
            raise ValueError("inputs and parameters must be finite")

    def __len__(self):
        return len(self.inputs)

    def check(self, fmu: FmuInfo):
        """Raises ValueError naming the variables the FMU does not have."""
        missing = [n for n in self.input_names if n not in fmu.inputs]
        missing += [n for n in self.outputs if n not in fmu.outputs]
        missing += [n for n in self.parameter_names if n not in fmu.parameters]
        if missing:
            raise ValueError(f"{fmu.path.name} has no variable {', '.join(missing)}")

    def chunks(self):
        """The chunks: runs of consecutive cases with equal parameters, at most chunk_size."""
        size = self.chunk_size or default_chunk_size(len(self))
        n = len(self)
        # the starts of the runs of equal parameters (vectorised: a million cases in ms)
        changes = np.flatnonzero(np.any(self.parameters[1:] != self.parameters[:-1], axis=1)) + 1
        runs = zip(np.concatenate([[0], changes]), np.concatenate([changes, [n]]))
        chunks = []
        for run_start, run_stop in runs:
            for start in range(int(run_start), int(run_stop), size):
                stop = min(start + size, int(run_stop))
                chunks.append(Chunk(number=len(chunks), start=start,
                                    parameters=tuple(float(p) for p in self.parameters[start]),
                                    inputs=self.inputs[start:stop].copy()))
        return chunks


def default_chunk_size(n):
    """About 16 chunks (enough to balance a few workers), each 16 to 1000 cases: a chunk of
    1000 OC3 cases is ~20 ms of work, against about 1 ms of scheduler round trip per task."""
    return max(MIN_CHUNK, min(MAX_CHUNK, math.ceil(n / 16)))


@dataclass
class Chunk:
    number: int
    start: int  # the first case's index in the sweep
    parameters: tuple
    inputs: np.ndarray

    def __len__(self):
        return len(self.inputs)


@dataclass
class Settings:
    """What every chunk of a sweep shares (sent with each task; small)."""

    input_names: tuple
    outputs: tuple
    parameter_names: tuple
    on_failure: str


@dataclass
class ChunkResult:
    number: int
    start: int
    values: np.ndarray  # (cases, outputs); NaN where the case failed
    ok: np.ndarray  # bool
    status: np.ndarray  # int8, see STATUS_NAMES
    iterations: np.ndarray  # int32 (solver.iterations; -1 where not read)
    reason: list  # str per case, "" where ok
    worker: dict  # host, pid, rss after the chunk, seconds, counters


# ---------------------------------------------------------------------------------------------
# The worker side: one extracted FMU per process, one kept FMU2Slave per thread


@dataclass
class FmuBlob:
    """The FMU's bytes, shipped to the workers (which may be on other machines)."""

    sha256: str
    name: str
    data: bytes


_lock = threading.Lock()
_extracted = {}  # sha256 -> (unzip directory, fmpy ModelDescription)
_hashed = {}  # (path, mtime, size) -> sha256
_folders = []  # the temporary folders of this process's extracted FMUs
_local = threading.local()  # .kept: {sha256: _Kept}
_logger = None


class _Logger:
    """One fmi2CallbackFunctions per process, whose logger files the FMU's messages by instance
    name. fmpy's native proxy (which formats the variadic message) keeps one master logger per
    process, so it is claimed again before every chunk (``claim``)."""

    def __init__(self):
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

        self.messages = {}  # instance name -> [(status, message)]
        self.callbacks = fmi2CallbackFunctions()
        self._thunk = fmi2CallbackLoggerTYPE(self._log)  # kept alive with the struct
        self.callbacks.logger = self._thunk
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.claim()

    def claim(self):
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(ctypes.byref(self.callbacks))

    def _log(self, env, name, status, category, message):
        key = name.decode("utf-8", "replace") if name else ""
        text = message.decode("utf-8", "replace") if message else ""
        self.messages.setdefault(key, []).append((int(status), text))


def _get_logger():
    global _logger
    with _lock:
        if _logger is None:
            _logger = _Logger()
        return _logger


def _extract(fmu):
    """(unzip directory, model description) of the FMU, extracted once per process."""
    from fmpy import extract, read_model_description

    if isinstance(fmu, FmuBlob):
        sha = fmu.sha256
    else:
        path = Path(fmu)
        stat = path.stat()
        key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
        sha = _hashed.get(key)
        if sha is None:
            sha = _hashed[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    with _lock:
        if sha not in _extracted:
            folder = Path(tempfile.mkdtemp(prefix="msqs-sweep-"))
            _folders.append(folder)
            if isinstance(fmu, FmuBlob):
                path = folder / fmu.name
                path.write_bytes(fmu.data)
            md = read_model_description(str(path))
            _extracted[sha] = (extract(str(path), unzipdir=folder / "extracted"), md)
        return sha, _extracted[sha]


@atexit.register
def _remove_folders():
    """The extracted FMUs go with the process (a worker that is killed leaves its folder in
    the temporary directory, named msqs-sweep-*)."""
    for folder in _folders:
        shutil.rmtree(folder, ignore_errors=True)


class InitializationError(Exception):
    pass


class _Kept:
    """One FMU2Slave kept by a worker thread, its value references as ctypes arrays, the raw
    fmi2 functions (fmpy's wrappers allocate per call and raise on Discard) and the
    initialized states of the parameter sets it has seen."""

    def __init__(self, unzipdir, md, settings: Settings):
        from fmpy.fmi2 import FMU2Slave

        self.md = md
        self.logger = _get_logger()
        self.name = f"msqs-sweep-{os.getpid()}-{threading.get_ident()}"
        vr = {v.name: v.valueReference for v in md.modelVariables}
        self.vr = vr
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=self.name)
        self.slave.instantiate(callbacks=self.logger.callbacks)
        self.component = self.slave.component
        f = self.slave._functions
        self.f_set_real = f["fmi2SetReal"]
        self.f_do_step = f["fmi2DoStep"]
        self.f_get_real = f["fmi2GetReal"]
        self.f_get_integer = f["fmi2GetInteger"]
        self.f_get_boolean = f["fmi2GetBoolean"]
        self.settings = None
        self.states = OrderedDict()  # parameters -> fmi2FMUstate
        self.initialized = False
        self.counters = {"instantiations": 1, "initializations": 0, "restores": 0}
        self.configure(settings)

    def configure(self, settings: Settings):
        """ctypes arrays for the inputs and outputs of these settings."""
        if settings == self.settings:
            return
        from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real, fmi2ValueReference

        def refs(names):
            return (fmi2ValueReference * len(names))(*[self.vr[n] for n in names])

        self.vin = refs(settings.input_names)
        self.xin = (fmi2Real * len(settings.input_names))()
        self.xin_view = np.ctypeslib.as_array(self.xin)
        self.vout = refs(settings.outputs)
        self.xout = (fmi2Real * max(1, len(settings.outputs)))()
        self.xout_view = np.ctypeslib.as_array(self.xout)[:len(settings.outputs)]
        self.vok = refs(["solver.ok"])
        self.xok = (fmi2Boolean * 1)()
        self.viter = refs(["solver.iterations"])
        self.xiter = (fmi2Integer * 1)()
        if self.settings is not None and settings.on_failure != self.settings.on_failure:
            self.forget_states()
        self.settings = settings

    def forget_states(self):
        for state in self.states.values():
            with contextlib.suppress(Exception):
                self.slave.freeFMUstate(state)
        self.states.clear()

    def take_messages(self):
        return self.logger.messages.pop(self.name, [])

    def start(self, parameters):
        """The instance at the initialized state of these parameters (time 0). Raises
        InitializationError with the FMU's reason if it refuses them."""
        state = self.states.get(parameters)
        if state is None:
            state = self._initialize(parameters)
        self.states.move_to_end(parameters)
        self.slave.setFMUstate(state)
        self.counters["restores"] += 1
        self.time = 0.0

    def _initialize(self, parameters):
        from fmpy.fmi1 import FMICallException

        s = self.settings
        self.take_messages()
        try:
            if self.initialized:
                self.slave.reset()
            self.initialized = True
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()
            self.slave.setInteger([self.vr["solver.on_failure"]], [ON_FAILURE[s.on_failure]])
            if s.parameter_names:
                self.slave.setReal([self.vr[n] for n in s.parameter_names], list(parameters))
            self.slave.exitInitializationMode()
        except FMICallException as e:
            raise InitializationError(_reason(self.take_messages(), f"{e}")) from None
        self.counters["initializations"] += 1
        state = self.slave.getFMUstate()
        self.states[parameters] = state
        while len(self.states) > STATE_CACHE:
            _, old = self.states.popitem(last=False)
            self.slave.freeFMUstate(old)
        return state

    def free(self):
        with contextlib.suppress(Exception):
            self.forget_states()
        with contextlib.suppress(Exception):
            self.slave.freeInstance()


def _reason(messages, fallback):
    """The FMU's own words for what went wrong (its Warning/Discard/Error messages)."""
    text = " | ".join(m for status, m in messages if status >= 1)
    return text or fallback


def _kept(sha, unzipdir, md, settings):
    kept = getattr(_local, "kept", None)
    if kept is None:
        kept = _local.kept = {}
    k = kept.get(sha)
    if k is None:
        k = kept[sha] = _Kept(unzipdir, md, settings)
    else:
        k.configure(settings)
    return k


def _drop_kept(sha):
    k = getattr(_local, "kept", {}).pop(sha, None)
    if k is not None:
        k.free()


def _rss():
    try:
        import psutil

        return psutil.Process().memory_info().rss
    except ImportError:  # psutil is optional on a worker: Linux's /proc
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def run_chunk(chunk: Chunk, fmu, settings: Settings) -> ChunkResult:
    """Runs one chunk on this thread's kept instance (the function the workers execute).
    ``fmu``: an FmuBlob or a path. Never raises for a failed case."""
    t0 = time.perf_counter()
    cpu0 = time.thread_time()
    n = len(chunk)
    m = len(settings.outputs)
    values = np.full((n, m), np.nan)
    ok = np.zeros(n, dtype=bool)
    status = np.zeros(n, dtype=np.int8)
    iterations = np.full(n, -1, dtype=np.int32)
    reason = [""] * n
    sha, (unzipdir, md) = _extract(fmu)
    _get_logger().claim()

    pos = [0]  # the next case; _steps moves it on case by case
    while pos[0] < n:
        j = pos[0]
        # (re)start: the chunk's initial state (after a discarded step, on a new instance
        # after an exception)
        try:
            k = _kept(sha, unzipdir, md, settings)
            k.start(chunk.parameters)
        except InitializationError as e:
            status[j:] = STATUS_INIT_FAILED
            reason[j:] = [f"initialization with {_describe(settings, chunk)} failed: {e}"] * (n - j)
            break
        except Exception as e:  # an instance that cannot be made or restored
            _drop_kept(sha)
            status[j:] = STATUS_LOST
            reason[j:] = [f"instance failed: {type(e).__name__}: {e}"] * (n - j)
            break
        k.take_messages()
        try:
            _steps(k, chunk.inputs, pos, values, ok, status, iterations, reason)
        except Exception as e:  # a call that failed beyond a discarded step: a new instance
            j = pos[0]
            status[j] = STATUS_LOST if status[j] == 0 else status[j]
            reason[j] = _reason(k.take_messages(), f"{type(e).__name__}: {e}")
            _drop_kept(sha)
            pos[0] = j + 1
    k = getattr(_local, "kept", {}).get(sha)
    worker = {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "rss": _rss(),
        "seconds": time.perf_counter() - t0,
        "cpu_seconds": time.thread_time() - cpu0,  # this thread's CPU: without other load
        "cases": n,
        **(k.counters if k is not None else {}),
    }
    return ChunkResult(chunk.number, chunk.start, values, ok, status, iterations, reason, worker)


def _describe(settings, chunk):
    if not settings.parameter_names:
        return "the default parameters"
    return ", ".join(f"{n} = {v!r}" for n, v in zip(settings.parameter_names, chunk.parameters))


def _steps(k: _Kept, inputs, pos, values, ok, status, iterations, reason):
    """Steps k through the cases from pos[0] on, moving pos[0] past each case done; returns at
    the end or after a discarded step (the next case needs the chunk's initial state again).
    Raises on any other failed call, with pos[0] at the case it failed in."""
    n = len(inputs)
    ni = inputs.shape[1]
    no = len(k.settings.outputs)
    c = k.component
    xin, xin_view, vin = k.xin, k.xin_view, k.vin
    xout, xout_view, vout = k.xout, k.xout_view, k.vout
    xok, vok, xiter, viter = k.xok, k.vok, k.xiter, k.viter
    set_real, do_step, get_real = k.f_set_real, k.f_do_step, k.f_get_real
    get_boolean, get_integer = k.f_get_boolean, k.f_get_integer
    messages = k.logger.messages
    j = pos[0]
    while j < n:
        xin_view[:] = inputs[j]
        s = set_real(c, vin, ni, xin)
        if s > 1:
            raise RuntimeError(f"fmi2SetReal returned {STATUS_NAMES.get(s, s)}")
        s = do_step(c, k.time, 1.0, 1)
        k.time += 1.0
        status[j] = s
        if s == 2:  # discarded (solver.on_failure = stop): recorded, next case from the start
            reason[j] = _reason(k.take_messages(), "fmi2DoStep returned fmi2Discard")
            pos[0] = j + 1
            return
        if s > 2:
            raise RuntimeError(f"fmi2DoStep returned {STATUS_NAMES.get(s, s)}")
        if get_boolean(c, vok, 1, xok) > 1 or get_integer(c, viter, 1, xiter) > 1:
            raise RuntimeError("reading solver.ok or solver.iterations failed")
        iterations[j] = xiter[0]
        if xok[0]:
            if no and get_real(c, vout, no, xout) > 1:
                raise RuntimeError("fmi2GetReal of the outputs failed")
            values[j] = xout_view
            ok[j] = True
        else:  # hold: the outputs are the last good solution's, not this case's
            reason[j] = _reason(k.take_messages(), "solver.ok is false (nothing logged)")
        if k.name in messages:  # a warning of a case that solved: keep it with the case
            extra = _reason(k.take_messages(), "")
            reason[j] = f"{reason[j]} | {extra}" if reason[j] and extra else reason[j] or extra
        j += 1
        pos[0] = j


# ---------------------------------------------------------------------------------------------
# The client side


@dataclass
class Results:
    """A sweep's results, case by case in the sweep's order."""

    outputs: tuple
    values: np.ndarray  # (cases, outputs), NaN where not ok
    ok: np.ndarray
    status: np.ndarray
    iterations: np.ndarray
    reason: np.ndarray  # object array of str
    seconds: float  # from the first chunk submitted to the last result back
    chunks: int
    chunk_size: int
    scheduler: str  # "serial", "LocalCluster(2 workers)" or the address
    workers: dict = field(default_factory=dict)  # per worker: rss before/after, chunks, cases

    def __getitem__(self, name):
        return self.values[:, self.outputs.index(name)]

    @property
    def failed(self):
        return int(np.count_nonzero(~self.ok))

    def failures(self):
        """[(case index, status name, reason)] of the failed cases."""
        return [(int(i), STATUS_NAMES.get(int(self.status[i]), str(self.status[i])),
                 self.reason[i]) for i in np.flatnonzero(~self.ok)]


def default_workers():
    """The cores this process may use (a LocalCluster of that many single-threaded workers)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


@contextlib.contextmanager
def client_for(workers, scheduler=None):
    """A dask.distributed Client: of the cluster at ``scheduler`` (e.g. tcp://HOST:8786), or of
    a new LocalCluster of ``workers`` single-threaded worker processes (no dashboard)."""
    import logging

    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler, timeout="30s") as client:
            # the module itself, for workers that cannot import it (another machine)
            client.upload_file(__file__)
            yield client, f"{scheduler} ({len(client.scheduler_info()['workers'])} workers)"
        return
    # No dashboard, so no use for the workers' statistical profiler: its thread samples the
    # stacks every 10 ms and competes for the GIL, which the kept instance's ctypes calls hand
    # over at every fmi2 call (measured: a chunk's wall time 20-30 % lower without it).
    with dask.config.set({"distributed.worker.profile.enabled": False}), \
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                         dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client, f"LocalCluster({workers} workers)"


def run(sweep: Sweep, fmu, workers=0, scheduler=None, client=None, progress=None):
    """Runs the sweep: serially in this process (workers=0, no scheduler), on a new LocalCluster
    of ``workers`` processes, on the cluster at ``scheduler``, or on a given dask Client.
    ``fmu``: a path or FmuInfo. ``progress``: a tqdm bar on stderr (None: if stderr is a
    terminal)."""
    info = fmu if isinstance(fmu, FmuInfo) else FmuInfo.read(fmu)
    sweep.check(info)
    chunks = sweep.chunks()
    settings = Settings(sweep.input_names, sweep.outputs, sweep.parameter_names,
                        sweep.on_failure)
    n, m = len(sweep), len(sweep.outputs)
    results = Results(
        outputs=sweep.outputs, values=np.full((n, m), np.nan), ok=np.zeros(n, dtype=bool),
        status=np.zeros(n, dtype=np.int8), iterations=np.full(n, -1, dtype=np.int32),
        reason=np.array([""] * n, dtype=object), seconds=0.0, chunks=len(chunks),
        chunk_size=sweep.chunk_size or default_chunk_size(n), scheduler="serial")
    if client is None and not scheduler and workers == 0:
        with _progress(n, progress) as bar:
            t0 = time.perf_counter()
            for chunk in chunks:
                try:
                    r = run_chunk(chunk, str(info.path), settings)
                except Exception as e:  # as a lost task on a cluster: its cases fail
                    _lost(results, chunk, e, bar)
                    continue
                _collect(results, r, bar)
            results.seconds = time.perf_counter() - t0
    elif client is not None:
        results.scheduler = f"{client.scheduler.address} (given client)"
        with _progress(n, progress) as bar:
            _run_distributed(client, info, chunks, settings, results, bar)
    else:
        with client_for(workers, scheduler) as (c, name):  # the bar starts once it is up
            results.scheduler = name
            with _progress(n, progress) as bar:
                _run_distributed(c, info, chunks, settings, results, bar)
    return results


def _progress(total, progress):
    """A tqdm bar on stderr (counting cases), or a stand-in that does nothing."""
    if progress is False:
        return contextlib.nullcontext()
    from tqdm import tqdm

    return tqdm(total=total, unit="case", file=sys.stderr, smoothing=0.1,
                disable=None if progress is None else not progress, leave=False)


def _no_work():
    return {"chunks": 0, "cases": 0, "seconds": 0.0, "cpu_seconds": 0.0}


def _collect(results: Results, r: ChunkResult, bar):
    s = slice(r.start, r.start + len(r.ok))
    results.values[s] = r.values
    results.ok[s] = r.ok
    results.status[s] = r.status
    results.iterations[s] = r.iterations
    results.reason[s] = r.reason
    key = f"{r.worker['host']}:{r.worker['pid']}"
    w = results.workers.setdefault(key, _no_work())
    w["chunks"] += 1
    w["cases"] += r.worker["cases"]
    w["seconds"] += r.worker["seconds"]
    w["cpu_seconds"] += r.worker["cpu_seconds"]
    w["rss_after"] = max(w.get("rss_after", 0), r.worker["rss"])
    for name in ("instantiations", "initializations", "restores"):
        if name in r.worker:
            w[name] = r.worker[name]
    if bar is not None:
        bar.update(len(r.ok))


def _lost(results, chunk, error, bar):
    s = slice(chunk.start, chunk.start + len(chunk))
    results.status[s] = STATUS_LOST
    results.reason[s] = f"chunk {chunk.number} failed: {type(error).__name__}: {error}"
    if bar is not None:
        bar.update(len(chunk))


def _run_distributed(client, info, chunks, settings, results, bar):
    from dask.distributed import as_completed

    before = client.run(lambda: (socket.gethostname(), os.getpid(), _rss()))
    t0 = time.perf_counter()
    blob = FmuBlob(info.sha256, info.path.name, info.path.read_bytes())
    [blob_future] = client.scatter([blob], broadcast=True, hash=False)
    token = uuid.uuid4().hex[:12]
    # one message for all the tasks (client.map), named so that a shared cluster's dashboard
    # tells sweeps apart
    submitted = client.map(run_chunk, chunks, fmu=blob_future, settings=settings, pure=False,
                           key=[f"msqs-chunk-{token}-{chunk.number}" for chunk in chunks])
    futures = {f.key: (f, chunk) for f, chunk in zip(submitted, chunks)}
    for f in as_completed(submitted):
        chunk = futures[f.key][1]
        try:
            r = f.result()
        except Exception as e:  # the task raised or its workers died: the cases fail, the sweep goes on
            _lost(results, chunk, e, bar)
            continue
        _collect(results, r, bar)
        f.release()
    results.seconds = time.perf_counter() - t0
    for host, pid, rss in before.values():
        w = results.workers.setdefault(f"{host}:{pid}", _no_work())
        w["rss_before"] = rss
        w.setdefault("rss_after", rss)


# ---------------------------------------------------------------------------------------------
# Provenance


def provenance(info: FmuInfo, results: Results, argv=None):
    """The attributes saved with every result file: the FMU (GUID, SHA-256, msqs version, deck),
    the command line, where and how it ran, the package versions."""
    import importlib.metadata as meta

    def version(package):
        try:
            return meta.version(package)
        except meta.PackageNotFoundError:
            return ""

    argv = sys.argv if argv is None else argv
    rss = [w.get("rss_after", 0) for w in results.workers.values()]
    return {
        "title": f"msqs sweep of {info.model_name}",
        "fmu_guid": info.guid,
        "fmu_sha256": info.sha256,
        "fmu_file": str(info.path),
        "fmu_model_name": info.model_name,
        "fmu_description": info.description,
        "msqs_version": info.version,
        "fmu_generation_tool": info.generation_tool,
        "fmu_generation_date": info.generation_date,
        "msqs_commit": _git_commit(),
        "command_line": shlex.join([Path(sys.executable).name, *argv]),
        "working_directory": os.getcwd(),
        "created_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "host": socket.gethostname(),
        "scheduler": results.scheduler,
        "workers": len(results.workers) if results.scheduler != "serial" else 0,
        "chunks": results.chunks,
        "chunk_size": results.chunk_size,
        "cases": len(results.ok),
        "failed": results.failed,
        "seconds": results.seconds,
        "max_worker_rss_bytes": max(rss) if rss else 0,
        "python": platform.python_version(),
        "versions": ", ".join(f"{p} {version(p)}" for p in
                              ("numpy", "fmpy", "dask", "distributed", "xarray", "netCDF4")),
    }


def _git_commit():
    """The repository's commit (with "-dirty" if the work tree has changes), or ""."""
    try:
        done = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=12"],
                              cwd=REPO, capture_output=True, text=True, timeout=10)
        return done.stdout.strip() if done.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        return ""


# ---------------------------------------------------------------------------------------------
# Shared command-line options of the scripts


def add_run_options(parser):
    g = parser.add_argument_group("running")
    g.add_argument("--workers", type=int, default=None,
                   help="Dask workers of a new LocalCluster (default: the cores, "
                        f"{default_workers()} here); 0 runs serially in this process")
    g.add_argument("--scheduler", metavar="ADDR",
                   help="an existing dask.distributed scheduler, e.g. tcp://HOST:8786 "
                        "(its workers need numpy and fmpy; this module and the FMU are sent)")
    g.add_argument("--chunk-size", type=int, default=None,
                   help=f"cases per task (default: about 16 chunks, {MIN_CHUNK} to {MAX_CHUNK}); "
                        "results are bit-identical for the same chunking at any worker count")
    g.add_argument("--on-failure", choices=sorted(ON_FAILURE), default="hold",
                   help="the FMU's solver.on_failure: hold (a failed pose is a Warning, the "
                        "next pose starts from the last good one) or stop (a Discard; the next "
                        "pose starts from the chunk's initial state); either way the case is "
                        "recorded as failed with its reason")
    g.add_argument("--fmu", type=Path,
                   help="the FMU (pose inputs); default: built from the deck into target/sweep/")
    g.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def workers_from(args, parser):
    if args.workers is not None and args.workers < 0:
        parser.error("--workers must be 0 or more")
    if args.scheduler and args.workers:
        parser.error("--scheduler uses the cluster's workers: give no --workers")
    if args.chunk_size is not None and args.chunk_size < 1:
        parser.error("--chunk-size must be at least 1")
    return default_workers() if args.workers is None else args.workers


def parse_range(text, name):
    """'START:STOP:COUNT' (COUNT values, both ends included) or 'A,B,C' -> array."""
    try:
        if ":" in text:
            start, stop, count = text.split(":")
            count = int(count)
            if count < 1:
                raise ValueError
            return np.linspace(float(start), float(stop), count)
        return np.array([float(x) for x in text.split(",")])
    except ValueError:
        raise SystemExit(f"{name}: expected START:STOP:COUNT or A,B,C, not {text!r}") from None
