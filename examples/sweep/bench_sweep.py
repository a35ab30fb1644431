#!/usr/bin/env python3
"""Sweep throughput: cases per second of the OC3 watch circle (72 headings x 41 offsets, the
default of watch_circle.py) by three routes, with the memory per worker, and what limits the
scaling to more workers. Writes docs/sweeps.md (its own file: ``msqs bench --write docs``
rewrites docs/benchmarks.md whole).

    .venv/bin/python examples/sweep/bench_sweep.py [--write docs/sweeps.md] [--quick]
        [--fmu FILE.fmu]

1. fmpy's simulate_fmu per case (what fmpy's parameter_variation example does per case: it
   extracts, loads, instantiates and initializes the FMU every time), on a sample of the cases;
2. the kept instance, serially (msqs_sweep.run with workers=0, what --workers 0 does);
3. a 2-worker LocalCluster (processes, one thread each; what --workers 2 does): the first sweep
   (each worker extracts the FMU and instantiates) and warm sweeps; then chunk sizes from 1
   case per task (the scheduler's overhead per task) to 1000.

Without --write the markdown goes to stdout. --quick: the --quick watch circle (132 cases),
fewer repeats (a smoke test: its numbers are not for the docs).
"""

import argparse
import contextlib
import io
import os
import platform
import statistics
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import msqs_sweep as ms  # noqa: E402
import watch_circle  # noqa: E402


def cpu_model():
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown CPU"


def mb(n):
    return n / 2**20


def simulate_per_case(info, inputs, outputs, count):
    """fmpy.simulate_fmu for each of ``count`` cases spread over the sweep: (seconds per case,
    largest relative difference of the outputs to the kept instance's, rows)."""
    from fmpy import simulate_fmu

    picks = np.linspace(0, len(inputs) - 1, count).round().astype(int)
    rows = []
    t0 = time.perf_counter()
    for i in picks:
        start = dict(zip(ms.POSE_INPUTS, map(float, inputs[i])))
        with contextlib.redirect_stdout(io.StringIO()):  # fmpy's notes on unset inputs
            result = simulate_fmu(str(info.path), start_time=0.0, stop_time=1.0,
                                  output_interval=1.0, start_values=start, output=list(outputs))
        rows.append([result[name][-1] for name in outputs])
    seconds = (time.perf_counter() - t0) / count
    return seconds, picks, np.array(rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--write", type=Path, help="write the markdown here (e.g. docs/sweeps.md)")
    p.add_argument("--quick", action="store_true", help="a smoke test: small and short")
    p.add_argument("--fmu", type=Path, help="the OC3 FMU with pose inputs (default: built)")
    args = p.parse_args(argv)
    t_start = time.perf_counter()
    load = os.getloadavg()
    fmu = args.fmu or ms.build_fmu(ms.REPO / "target" / "sweep" / "OC3Hywind_pose.fmu")
    info = ms.FmuInfo.read(fmu)

    wc = watch_circle.parse(["--quick"] if args.quick else [])
    headings, offsets = watch_circle.grid(wc)
    inputs = watch_circle.poses(headings, offsets, 0.0)
    outputs = tuple(f"line[{k}].T_fair" for k in info.lines()) + tuple(
        f"platform.{c}" for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz"))
    n = len(inputs)
    repeats = 2 if args.quick else 7
    sim_count = 2 if args.quick else 40
    log = lambda *a: print("bench_sweep:", *a, file=sys.stderr)  # noqa: E731

    # 2. the kept instance, serially (first, so that its memory is that of this process alone)
    rss0 = ms._rss()
    sweep = ms.Sweep(inputs, outputs)
    serial_runs = [ms.run(sweep, info, workers=0, progress=False) for _ in range(repeats)]
    serial_rss = ms._rss() - rss0
    reference = serial_runs[0]
    serial_s = [r.seconds for r in serial_runs[1:]]  # the first extracts the FMU
    serial_cpu = [sum(w["cpu_seconds"] for w in r.workers.values()) for r in serial_runs[1:]]
    log(f"serial: {n / statistics.median(serial_s):,.0f} cases/s")

    # 1. simulate_fmu per case
    sim_s, picks, sim_rows = simulate_per_case(info, inputs, outputs, sim_count)
    scale = np.abs(reference.values).max(axis=0)
    sim_diff = float(np.max(np.abs(sim_rows - reference.values[picks]) / scale))
    log(f"simulate_fmu: {sim_s * 1e3:.1f} ms per case (largest difference {sim_diff:.1e})")

    # 3. a 2-worker LocalCluster
    t0 = time.perf_counter()
    with ms.client_for(2) as (client, _):
        client.wait_for_workers(2)
        cluster_start = time.perf_counter() - t0
        first = ms.run(sweep, info, client=client, progress=False)
        warm = [ms.run(sweep, info, client=client, progress=False) for _ in range(repeats)]
        assert all(np.array_equal(r.values, reference.values, equal_nan=True)
                   for r in [first, *warm]), "the cluster's results differ from the serial ones"
        workers = first.workers
        rss_after = {k: max(r.workers[k]["rss_after"] for r in warm if k in r.workers)
                     for k in workers}
        chunk_rows = []
        for size in ([8, 132] if args.quick else [1, 10, 100, 1000]):
            sized = ms.Sweep(inputs[:min(n, 100 * size)] if size == 1 and not args.quick
                             else inputs, outputs, chunk_size=size)
            runs = [ms.run(sized, info, client=client, progress=False)
                    for _ in range(1 if args.quick else 3)]
            best = min(runs, key=lambda r: r.seconds)
            cpu = sum(w["cpu_seconds"] for w in best.workers.values())
            chunk_rows.append((size, best.chunks, len(sized), best.seconds, cpu))
            log(f"chunk size {size}: {len(sized) / best.seconds:,.0f} cases/s")
    warm_s = [r.seconds for r in warm]
    warm_cpu = [sum(w["cpu_seconds"] for w in r.workers.values()) for r in warm]
    log(f"LocalCluster: {n / statistics.median(warm_s):,.0f} cases/s warm")

    # the model: a task of s cases costs its worker s * c + o_w and the scheduler o_s
    c = statistics.median(serial_cpu) / n  # CPU per case on a kept instance
    smallest = chunk_rows[0]  # the smallest chunks: the time per task is mostly overhead
    per_task_here = smallest[3] / smallest[1]  # wall seconds per task, whole cluster

    md = []
    w = md.append
    w("# Sweeps")
    w("")
    w("Generated by `.venv/bin/python examples/sweep/bench_sweep.py --write docs/sweeps.md` "
      f"(from the repository root; {time.perf_counter() - t_start:.0f} s). Do not edit by "
      "hand: run the command again." + (" **--quick: a smoke test, not for the docs.**"
                                         if args.quick else ""))
    w("")
    w(f"- date: {datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}")
    w(f"- machine: {cpu_model()}, {ms.default_workers()} cores available, "
      f"{platform.system().lower()} {platform.machine()}; load average at the start "
      f"{load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} (1 / 5 / 15 min: the machine is shared, "
      "so wall times move between runs; the CPU times below do not count other processes)")
    w(f"- commit: {ms._git_commit() or 'unknown'}; FMU {info.path.name}: {info.model_name}, "
      f"GUID {info.guid}, msqs {info.version}")
    w(f"- Python {platform.python_version()}; {ms.provenance(info, reference, [])['versions']}")
    w("")
    w(f"**The sweep**: the watch circle of watch_circle.py, {len(headings)} headings x "
      f"{len(offsets)} offsets = {n} poses of OC3-Hywind; per case the pose is set (6 inputs), "
      f"one step solved, and {len(outputs)} outputs read (3 fairlead tensions, the 6 platform "
      "loads) with solver.ok and solver.iterations. Times are the median over "
      f"{repeats - 1 if repeats > 1 else 1} sweeps (after a first one that extracts the FMU), "
      "from the first chunk submitted to the last result back: without starting the cluster "
      f"({cluster_start:.1f} s here) or building the FMU. `simulate_fmu` ran on {sim_count} of "
      f"the poses; its outputs equal the kept instance's to {sim_diff:.0e} (relative to each "
      "output's largest value).")
    w("")
    rate_sim = 1.0 / sim_s
    task_wall = statistics.median(warm_s) * 2 / warm[0].chunks  # 2 workers in parallel
    task_cpu = n * c / warm[0].chunks
    rate_serial = n / statistics.median(serial_s)
    rate_warm = n / statistics.median(warm_s)
    rate_first = n / first.seconds
    w("| route | cases | time per case [us] | cases/s | ratio to simulate_fmu | "
      "CPU per case [us] | memory |")
    w("|---|---:|---:|---:|---:|---:|---|")
    w(f"| simulate_fmu per case (fmpy, serial) | {sim_count} | {sim_s * 1e6:,.0f} | "
      f"{rate_sim:,.1f} | 1 | - | extracts to a new temporary folder per case |")
    w(f"| kept instance, serial (`--workers 0`) | {n} | {1e6 / rate_serial:.1f} | "
      f"{rate_serial:,.0f} | **{rate_serial / rate_sim:,.0f}** | "
      f"{statistics.median(serial_cpu) / n * 1e6:.1f} | +{mb(serial_rss):.1f} MB in this process "
      "(the extracted FMU, one instance) |")
    rss_line = ", ".join(f"{mb(workers[k]['rss_before']):.0f} -> {mb(rss_after[k]):.0f} MB"
                         for k in sorted(workers))
    w(f"| LocalCluster, 2 workers (`--workers 2`), warm | {n} | {1e6 / rate_warm:.1f} | "
      f"{rate_warm:,.0f} | {rate_warm / rate_sim:,.0f} | "
      f"{statistics.median(warm_cpu) / n * 1e6:.1f} | per worker process (RSS before the first "
      f"task -> after): {rss_line} |")
    w(f"| LocalCluster, 2 workers, first sweep (each worker extracts the FMU) | {n} | "
      f"{1e6 / rate_first:.1f} | {rate_first:,.0f} | {rate_first / rate_sim:,.0f} | "
      f"{sum(w_['cpu_seconds'] for w_ in first.workers.values()) / n * 1e6:.1f} | |")
    w("")
    w(f"The kept instance is **{rate_serial / rate_sim:,.0f} times** faster than simulate_fmu per "
      f"case. Two workers on this {ms.default_workers()}-core machine reach "
      f"{rate_warm / rate_serial:.2f} times the serial rate: the sweep is {warm[0].chunks} "
      f"tasks of up to {warm[0].chunk_size} cases, each of which took a worker "
      f"{task_wall * 1e3:.1f} ms on average for {task_cpu * 1e3:.1f} ms of cases' CPU. The rest "
      "is Dask's overhead per task (sending the task, the thread hand-off, returning the "
      "result), paid here with the scheduler, the client and both workers on 2 cores shared "
      "with other work; the CPU per case on a worker is about the serial one.")
    w("")
    w("**Chunk size** (cases per task) on the 2-worker LocalCluster (best of "
      f"{1 if args.quick else 3}):")
    w("")
    w("| chunk size | tasks | cases | cases/s | ms per task | worker CPU per case [us] |")
    w("|---:|---:|---:|---:|---:|---:|")
    for size, tasks, cases, seconds, cpu in chunk_rows:
        w(f"| {size} | {tasks} | {cases} | {cases / seconds:,.0f} | {seconds / tasks * 1e3:.2f} | "
          f"{cpu / cases * 1e6:.1f} |")
    w("")
    o = 1e-3  # s per task, worker side and scheduler side: Dask's documented order
    w("**Scaling to more workers, on paper.** A task of s cases costs its worker s c + o_w "
      "(c: the CPU per case; o_w: receiving the task, the thread hand-off, sending the result) "
      "and the scheduler o_s, so W workers deliver at most min(W s / (s c + o_w), s / o_s) "
      f"cases per second. Measured here: c = {c * 1e6:.1f} us; with chunks of "
      f"{smallest[0]} the cluster managed one task per {per_task_here * 1e3:.1f} ms, scheduler, "
      "client and workers all on these 2 shared cores. On a cluster whose scheduler and "
      "workers have cores of their own, Dask's documented overhead is about 1 ms per task on "
      "each side (o_w = o_s = 1 ms), which gives:")
    w("")
    w("| workers W | cases/s, chunk 10 | chunk 100 | chunk 1000 | scheduler's tasks/s at chunk "
      "1000 | limited by (chunk 100) | cases needed for 4 chunks per worker (chunk 1000) |")
    w("|---:|---:|---:|---:|---:|---|---:|")
    for W in (2, 8, 32, 128, 512):
        def rate(s):
            return min(W * s / (s * c + o), s / o)
        limit = "the scheduler" if W * 100 / (100 * c + o) > 100 / o else "the workers"
        w(f"| {W} | {rate(10):,.0f} | {rate(100):,.0f} | {rate(1000):,.0f} | "
          f"{rate(1000) / 1000:,.0f} | {limit} | {4 * W * 1000:,} |")
    w("")
    crossover = {size: (size * c + o) / o for size in (10, 100, 1000)}
    w("What limits it: the scheduler's overhead per task, and so the chunk size. The scheduler "
      "is the bottleneck beyond W = (s c + o_w) / o_s workers: "
      + ", ".join(f"{v:.0f} at chunk {k}" for k, v in crossover.items())
      + f"; at chunk 1000 the workers spend {1e3 * c / (1e3 * c + o) * 100:.0f} % of their "
      "time on cases. Bigger chunks move the limit out, but a sweep needs about 4 chunks "
      "per worker to balance the load (the default chunking, about 16 chunks of 16 "
      f"to {ms.MAX_CHUNK} cases, suits up to 4 workers; for more give `--chunk-size` = cases / "
      "(4 W), at most a few thousand). Each task carries its inputs and outputs "
      f"({8 * (6 + len(outputs))} bytes per case, {8 * (6 + len(outputs)):,} kB for 1000 "
      "cases: nothing on a LAN) and the FMU goes once to each "
      f"worker (scattered, {info.path.stat().st_size / 1024:.0f} kB). The fixed costs are the "
      f"cluster's start ({cluster_start:.1f} s here for 2 worker processes) and each worker's "
      "first chunk (extracting the FMU, instantiating: the first sweep's row above), so a sweep "
      "of a few thousand OC3 cases is fastest serially; a cluster pays off once a sweep's "
      "serial time is many seconds (a larger model, a Connect-node system at 10-100 us per "
      "solve, or millions of cases).")
    text = "\n".join(md) + "\n"
    if args.write:
        args.write.parent.mkdir(parents=True, exist_ok=True)
        args.write.write_text(text)
        log(f"wrote {args.write} in {time.perf_counter() - t_start:.0f} s")
        benchmarks = args.write.parent / "benchmarks.md"
        if benchmarks.exists():
            write_benchmarks_section(benchmarks, text)
            log(f"wrote its section of {benchmarks}")
    else:
        sys.stdout.write(text)
    return 0


# The first line of this script's section of docs/benchmarks.md, from which `msqs bench
# --write docs` keeps the file's end as it is (KEPT_SECTION in src/cli/bench/mod.rs).
KEPT_SECTION = "<!-- section written by examples/sweep/bench_sweep.py -->"


def write_benchmarks_section(path, text):
    """Replace (or add) the sweep section at the end of docs/benchmarks.md with `text`, its
    headings one level down (the file has one title)."""
    old = path.read_text()
    head = old.split(KEPT_SECTION)[0].rstrip("\n")
    body = "\n".join("#" + line if line.startswith("#") else line for line in text.splitlines())
    path.write_text(f"{head}\n\n{KEPT_SECTION}\n{body}\n")


if __name__ == "__main__":
    sys.exit(main())
