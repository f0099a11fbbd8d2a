"""The per-tick cost of one robot's ``Simulation.step()``: what the twin pays every 10 ms.

Prints, for the full program with realistic sensors and for ideal sensors, the time per
tick of :class:`geeros.sim.engine.Simulation` on the Python step code
(``compiled=False``, the reference) and through the compiled step driver (the default),
and of :class:`geeros.sim.fast.Stepper` alone (one tick per call, and many ticks in one
call), best of ``--repeat`` runs of ``--ticks`` ticks, measured back to back in one run;
the ratios to the Python step code are the result (the machine may be shared).

Usage::

    .venv/bin/python benchmarks/bench_step.py [--ticks 1000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable

from geeros.sim import fast
from geeros.sim.engine import SimConfig, Simulation
from geeros.sim.sensors import SensorConfig


def best(fn: Callable[[], object], repeat: int) -> float:
    """The shortest of ``repeat`` timed calls of ``fn``, s."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=1000, help="ticks per timed run")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs (the best is kept)")
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # the document preset's rigid-body warning
    K = args.ticks
    duration = (args.repeat * (K + 1) + 100) * 0.01 * 2  # room for every tick measured
    configs = {
        "full program, realistic sensors": SimConfig(duration=duration, seed=1),
        "ideal sensors": SimConfig(duration=duration, sensors=SensorConfig(ideal=True)),
    }
    print(f"one robot, best of {args.repeat} x {K} ticks, us per tick (ratio to Python)")
    for label, cfg in configs.items():
        python = Simulation(cfg, compiled=False)
        compiled = Simulation(cfg)
        stepper = fast.Stepper(Simulation(cfg, compiled=False))
        for sim in (python, compiled):
            sim.step()
        t_py = best(lambda s=python: [s.step() for _ in range(K)], args.repeat) / K
        t_c = best(lambda s=compiled: [s.step() for _ in range(K)], args.repeat) / K
        t_st = best(lambda s=stepper: [s.step() for _ in range(K)], args.repeat) / K
        t_many = best(lambda s=stepper: s.step(K), args.repeat) / K
        print(f"{label}:")
        for name, t in (("Simulation.step(), Python step code", t_py),
                        ("Simulation.step(), compiled step driver", t_c),
                        ("Stepper.step(), one tick per call", t_st),
                        (f"Stepper.step({K}), {K} ticks in one call", t_many)):  # fmt: skip
            print(f"  {name:<44} {t * 1e6:8.1f} us  ({t_py / t:5.1f}x)")


if __name__ == "__main__":
    main()
