"""Batch throughput against the hardware's limit, and a projection for a million-robot study.

Prints, measured in one run on this machine (no asserts: the numbers are the result):

* the limit kernel ``../shared/bench/batch_limit.c`` (the seed's plant, RK4 at 1 ms, ZOH
  state feedback every 10 ms, SoA, AVX-512, OpenMP on every core), built here with
  ``gcc -O3 -march=native -ffast-math -fopenmp -mprefer-vector-width=512``; skipped with a
  message if the folder is absent or the build fails (it is never copied into the project);
* the project's batch path, :func:`geeros.sim.engine.simulate` (the compiled engine's
  batch driver on every core, no signal recorded: ``Record(signals=())``): ideal sensors
  with LQR state feedback (the limit kernel's loop; the exact model, and the seed's
  equations, the limit kernel's plant), and the full program with realistic sensors (stock
  law, encoders, IMU timing, noise); the same on one thread (the per-robot path of the
  previous version ran robots one after another on one core, with the noise drawn in
  Python and every signal kept: 2.2-2.8 M robot-steps/s, 2.4-3.5 % of the limit, issue 11);
  the batch driver runs blocks of 8 robots in lockstep, the period through the block kernels;
* the Python step code (``simulate(fast=False)``, the oracle: 50 robots x 1 s), the path the
  twin and ``Simulation`` stepped before the compiled step driver;
* the study runner (``geeros study``, local processes on every core) at full fidelity;
* numba's ``prange`` loop ``../shared/bench/numba_batch.py``, only if numba is importable;
* the projected time and peak memory of 1,000,000 robots x 10 s through the study runner,
  from the measured rate and the peak RSS of one chunk's worker; with ``--million`` the
  real study, ``geeros study`` on 1,000,000 robots, timed, its process tree's memory sampled.

Robot-steps are 1 ms physics steps of one robot. Usage::

    .venv/bin/python benchmarks/bench_batch.py [--robots 2000] [--study-robots 20000]
        [--chunk 1000] [--bench-dir DIR] [--million [N]]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

BENCH_DIR = Path(__file__).resolve().parents[2] / "shared" / "bench"
FLAGS = ["-O3", "-march=native", "-ffast-math", "-fopenmp", "-mprefer-vector-width=512"]


def limit_kernel(bench_dir: Path, robots: int, threads: int) -> float | None:
    """M robot-steps/s of ``batch_limit.c`` built here, or None (with a message)."""
    src = bench_dir / "batch_limit.c"
    if not src.exists():
        print(f"limit kernel: skipped, {src} is absent")
        return None
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "limit"
        build = subprocess.run(["gcc", *FLAGS, str(src), "-o", str(exe), "-lm", "-lmvec"],
                               capture_output=True, text=True)  # fmt: skip
        if build.returncode != 0:
            print(f"limit kernel: skipped, the build failed:\n{build.stderr.strip()}")
            return None
        env = {**os.environ, "OMP_NUM_THREADS": str(threads)}
        out = subprocess.run([str(exe), str(robots)], capture_output=True, text=True, env=env)
    m = re.search(r"([\d.]+) M instance-steps/s", out.stdout)
    if m is None:
        print(f"limit kernel: no rate in its output {out.stdout!r}")
        return None
    return float(m.group(1))


def numba_baseline(bench_dir: Path, robots: int, threads: int) -> float | None:
    """M robot-steps/s of ``numba_batch.py`` if numba is importable here, else None."""
    import importlib.util

    if importlib.util.find_spec("numba") is None:
        print("numba baseline: skipped, numba is not installed (not a geeros dependency)")
        return None
    src = bench_dir / "numba_batch.py"
    if not src.exists():
        print(f"numba baseline: skipped, {src} is absent")
        return None
    out = subprocess.run([sys.executable, str(src), str(robots), str(threads)],
                         capture_output=True, text=True)  # fmt: skip
    m = re.search(r"([\d.]+) M robot-steps/s", out.stdout)
    return float(m.group(1)) if m else None


def engine_rate(robots: int, duration: float, ideal: bool, threads: int,
                equations: str = "exact", fast: bool = True) -> float:  # fmt: skip
    """M robot-steps/s of one ``simulate`` batch (one process, the compiled engine)."""
    from geeros.sim.engine import SimConfig, simulate
    from geeros.sim.result import Record
    from geeros.sim.sensors import SensorConfig

    x0 = np.zeros(8)
    x0[4] = 0.05
    if ideal:
        # The LQR designed once, outside the timing (as a study's base does, and as the limit
        # kernel's gains are computed offline): ~0.1 s of python-control per simulate call.
        from geeros.control.controllers import make_controller
        from geeros.params import preset

        lqr = make_controller("lqr", preset("document"), control_dt=0.01)
        c = SimConfig(controller=lqr, sensors=SensorConfig(ideal=True), x0=x0,
                      duration=duration, n=robots, equations=equations)  # fmt: skip
    else:
        c = SimConfig(x0=x0, duration=duration, n=robots, seed=1, equations=equations)
    c = c.with_overrides(record=Record(signals=()))  # metrics only, as a study
    os.environ["GEEROS_THREADS"] = str(threads)
    try:
        simulate(c.with_overrides(n=2, duration=0.1), fast=fast)  # compile and warm up
        t0 = time.perf_counter()
        simulate(c, fast=fast)
        wall = time.perf_counter() - t0
    finally:
        del os.environ["GEEROS_THREADS"]
    return robots * duration / c.physics_dt / wall / 1e6


STUDY = """
[study]
name = "bench"
seed = 1
[base]
scenario = "balance"
duration = {duration}
[monte_carlo]
robots = {robots}
[monte_carlo.params]
M = {{ dist = "normal", rel_std = 0.05 }}
[monte_carlo.initial]
theta_deg = {{ dist = "uniform", low = -10, high = 10 }}
"""


def study_rate(robots: int, duration: float, chunk: int, workers: int) -> tuple[float, float]:
    """(robots/s, wall s) of ``geeros study`` at full fidelity on ``workers`` processes."""
    from geeros.study.runner import run_study
    from geeros.study.spec import parse_study

    spec = parse_study(textwrap.dedent(STUDY.format(duration=duration, robots=robots)))
    out = Path(tempfile.mkdtemp(prefix="geeros-bench-study-"))
    try:
        t0 = time.perf_counter()
        run_study(spec, out / "s", chunk=chunk, workers=workers, progress=False, report=False)
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)
    return robots / wall, wall


CHUNK_RSS = """
import sys, numpy as np, textwrap
sys.path.insert(0, {bench!r})
from bench_batch import STUDY
from geeros.study.spec import parse_study
from geeros.study.chunk import run_chunk
from geeros.study.plan import round_inputs
spec = parse_study(textwrap.dedent(STUDY.format(duration={duration}, robots={chunk})))
inputs = round_inputs(spec, 0, {{}})
def hwm():  # VmHWM: this process's peak RSS, kB (ru_maxrss would start at the parent's)
    line = next(s for s in open("/proc/self/status") if s.startswith("VmHWM"))
    return float(line.split()[1])
base = hwm()
run_chunk(spec, np.arange({chunk}), inputs)
print(base, hwm())
"""


def chunk_peak_rss_mb(chunk: int, duration: float) -> tuple[float, float]:
    """(peak RSS MB of a worker running one chunk, of which before the run) in a fresh process."""
    code = CHUNK_RSS.format(bench=str(Path(__file__).parent), duration=duration, chunk=chunk)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)  # fmt: skip
    before, peak = (float(v) / 1024 for v in out.stdout.split()[-2:])
    return peak, before


def tree_rss_mb(pid: int) -> float:
    """Resident memory (MB) of process ``pid`` and all its descendants, from /proc."""
    total, todo = 0.0, [pid]
    while todo:
        q = todo.pop()
        try:
            for line in Path(f"/proc/{q}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += float(line.split()[1]) / 1024
            for task in Path(f"/proc/{q}/task").iterdir():
                todo += [int(c) for c in (task / "children").read_text().split()]
        except OSError:  # the process ended meanwhile
            continue
    return total


def million_study(robots: int, duration: float, chunk: int) -> None:
    """Runs ``geeros study`` on ``robots`` robots (the study above) as a user would, and
    prints its wall time and the peak resident memory of its process tree (sampled at 5 Hz)."""
    text = textwrap.dedent(STUDY.format(duration=duration, robots=robots))
    text = text.replace("seed = 1", f"seed = 1\nchunk = {chunk}")
    with tempfile.TemporaryDirectory(prefix="geeros-bench-million-") as tmp:
        study = Path(tmp) / "million.toml"
        study.write_text(text, encoding="utf-8")
        exe = Path(sys.executable).with_name("geeros")
        t0 = time.perf_counter()
        proc = subprocess.Popen([str(exe), "study", str(study), "--out", str(Path(tmp) / "out"),
                                 "--no-progress"], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)  # fmt: skip
        peak = 0.0
        while proc.poll() is None:
            peak = max(peak, tree_rss_mb(proc.pid))
            time.sleep(0.2)
        wall = time.perf_counter() - t0
    print(f"geeros study, {robots:,} robots x {duration:g} s (chunks of {chunk}), measured: "
          f"{wall / 60:.1f} min, peak memory {peak:.0f} MB (exit {proc.returncode})")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=2000, help="robots per measured batch")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated s per robot")
    ap.add_argument("--chunk", type=int, default=1000, help="study chunk size")
    ap.add_argument("--study-robots", type=int, default=20000, help="robots of the study run")
    ap.add_argument("--bench-dir", type=Path, default=BENCH_DIR)
    ap.add_argument("--million", type=int, nargs="?", const=1_000_000, default=0,
                    metavar="N", help="also run a real study of N robots (default 1,000,000: "
                    "about 6 min here) and print its wall time and peak memory")  # fmt: skip
    args = ap.parse_args()
    cores = os.cpu_count() or 1
    steps = args.duration / 0.001
    print(f"{cores} cores; {args.robots} robots x {args.duration:g} s ({steps:.0f} steps of 1 ms)")
    print("the machine is shared: the limit kernel and each path run back to back, and the")
    print("ratios, not the rates, are the result (rerun if the load changed a lot)")
    limit = limit_kernel(args.bench_dir, 20000, cores)
    ideal = engine_rate(args.robots, args.duration, ideal=True, threads=cores)
    ideal_seed = engine_rate(args.robots, args.duration, ideal=True, threads=cores,
                             equations="seed")  # fmt: skip
    full = engine_rate(args.robots, args.duration, ideal=False, threads=cores)
    ideal_1 = engine_rate(args.robots // 2, args.duration, ideal=True, threads=1)
    full_1 = engine_rate(args.robots // 2, args.duration, ideal=False, threads=1)
    # The Python step code (the engine's oracle; before issue 11 the twin's only path).
    oracle = engine_rate(50, 1.0, ideal=False, threads=1, fast=False)
    limit_after = limit_kernel(args.bench_dir, 20000, cores)
    if limit and limit_after:
        print(f"limit kernel before / after our runs: {limit:.1f} / {limit_after:.1f} M/s")
        limit = (limit + limit_after) / 2
    per_s, wall = study_rate(args.study_robots, args.duration, args.chunk, cores)
    study = per_s * steps / 1e6
    numba = numba_baseline(args.bench_dir, 20000, cores)
    rows = [(f"limit kernel (batch_limit.c, {cores} threads)", limit),
            (f"simulate(), ideal sensors + LQR, {cores} threads", ideal),
            ("  the same, the seed's equations (the limit's plant)", ideal_seed),
            (f"simulate(), full program + realistic sensors, {cores} threads", full),
            ("simulate(), ideal sensors + LQR, 1 thread", ideal_1),
            ("simulate(), full program + realistic sensors, 1 thread", full_1),
            ("simulate(fast=False), full program, the Python step code", oracle),
            (f"geeros study, full fidelity, {cores} processes", study),
            ("numba prange (numba_batch.py)", numba)]  # fmt: skip
    print(f"{'path':<58} {'M robot-steps/s':>16} {'/ limit':>9}")
    for name, rate in rows:
        if rate is None:
            print(f"{name:<58} {'-':>16} {'-':>9}")
            continue
        ratio = f"{100 * rate / limit:8.2f}%" if limit else "-"
        print(f"{name:<58} {rate:16.2f} {ratio:>9}")
    if numba:
        print(f"geeros study / numba: {study / numba:.2f}x")
    peak, before = chunk_peak_rss_mb(args.chunk, args.duration)
    n = 1_000_000
    t_proj = n / per_s
    # Main process: its imports (as a worker's before its chunk) and, at the end, every row
    # (about 16 columns of 8 bytes), twice (Arrow tables and NumPy columns).
    main_mb = before + 2 * n * 16 * 8 / 2**20
    print(f"study of {args.study_robots} robots: {wall:.1f} s ({per_s:.0f} robots/s)")
    print(f"one chunk of {args.chunk} robots: worker peak RSS {peak:.0f} MB "
          f"({before:.0f} MB before the run)")  # fmt: skip
    print(f"projected 1,000,000 robots x {args.duration:g} s: {t_proj / 60:.1f} min on "
          f"{cores} cores; peak memory ~{cores * peak + main_mb:.0f} MB "
          f"({cores} workers x {peak:.0f} MB + main {main_mb:.0f} MB)")  # fmt: skip
    if args.million:
        million_study(args.million, args.duration, 5000)
    print(
        "targets (issue 11): ideal >= 50 % of the limit, full >= 20 %, 1e6 x 10 s in "
        "< 15 min and < 2 GB"
    )


if __name__ == "__main__":
    main()
