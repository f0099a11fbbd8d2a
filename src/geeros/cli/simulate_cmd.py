"""``geeros simulate SCENARIO``: run a scenario, write its report, print the summary.

Exit codes: 0 when the run completes (a fall is a result, reported as such), 2 for bad
input (missing or malformed scenario, bad option, an output directory that is not ours),
1 for an internal failure. Nothing is written before the inputs are checked, and the
report appears all at once (:func:`geeros.report.report.write_report`).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

from geeros.cli.common import add_equations_option, add_report_lang_option
from geeros.errors import GeerosInputError
from geeros.fileio import json_text
from geeros.i18n import _t

#: Show progress only for runs that last longer than this (wall-clock s).
PROGRESS_AFTER_S = 2.0


def register(subparsers: Any) -> None:
    """Add the ``simulate`` command."""
    p = subparsers.add_parser(
        "simulate",
        help=_t("run a scenario and write its report"),
        description=_t(
            "Closed-loop simulation of a scenario (file, or a shipped name: default, balance, "
            "push, figure8, payload, fall), then a report with plots and an animation."
        ),
    )
    p.add_argument(
        "scenario",
        metavar="SCENARIO",
        nargs="?",
        help=_t("scenario file or shipped name"),
    )
    p.add_argument(
        "--from-study",
        metavar="DIR",
        help=_t("re-run one robot of a study (with --robot K): the same metrics, every signal"),
    )
    p.add_argument("--robot", type=int, metavar="K", help=_t("robot of --from-study"))
    p.add_argument(
        "--controller",
        choices=("stock", "lqr", "place"),
        help=_t("controller (default: the scenario's)"),
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help=_t("report directory (default: out/<scenario name>)"),
    )
    p.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help=_t("simulated time (s), at most 3600"),
    )
    p.add_argument(
        "--max-memory",
        type=float,
        metavar="MB",
        help=_t(
            "lift the memory limit of a run (default 2048 MiB: robots x samples x signals, "
            "estimated before it starts; docs/scenarios.md, Limits)"
        ),
    )
    p.add_argument("--seed", type=int, metavar="N", help=_t("noise seed"))
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help=_t("override one parameter (repeatable)"),
    )
    p.add_argument(
        "--params",
        metavar="FILE",
        help=_t(
            "TOML parameter file, e.g. from geeros identify (replaces the scenario's parameters; "
            "--set applies on top)"
        ),
    )  # fmt: skip
    add_equations_option(p, default=None)
    p.add_argument(
        "--ideal-sensors",
        action="store_true",
        help=_t("exact measurements (no noise, filter, quantisation)"),
    )
    p.add_argument(
        "--no-animation",
        action="store_true",
        help=_t("skip the animation (faster)"),
    )
    add_report_lang_option(p)
    p.add_argument(
        "--format",
        choices=("text", "json"),
        default="text",
        help=_t("summary format on stdout"),
    )
    p.set_defaults(func=run)


class Progress:
    """An updating ``[#####     ] 45 %`` line on a stream, shown once a run is slow."""

    def __init__(self, stream: TextIO, after_s: float = PROGRESS_AFTER_S, width: int = 30) -> None:
        self.stream = stream
        self.after_s = after_s
        self.width = width
        self.t0 = time.monotonic()
        self.shown = False

    def __call__(self, fraction: float) -> None:
        elapsed = time.monotonic() - self.t0
        if elapsed < self.after_s and not self.shown:
            return
        self.shown = True
        filled = round(self.width * min(max(fraction, 0.0), 1.0))
        bar = "#" * filled + " " * (self.width - filled)
        label = _t("simulating")
        self.stream.write(f"\r{label} [{bar}] {100 * fraction:5.1f} %  {elapsed:5.1f} s")
        self.stream.flush()

    def close(self) -> None:
        """End the progress line (if one was shown)."""
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


def run(args: argparse.Namespace) -> int:
    """The command's handler: 0 done, 2 bad input (raised), 1 internal failure."""
    try:
        return _run(args)
    except GeerosInputError:
        raise  # the CLI turns it into a message and exit code 2
    except Exception as exc:  # an internal failure: say so, keep the trace for a bug report
        traceback.print_exc(file=sys.stderr)
        sys.stderr.write(_t("geeros: internal error: {exc}\n", exc=exc))
        return 1


def _run(args: argparse.Namespace) -> int:
    from geeros.report.report import check_out_dir, write_report
    from geeros.sim.engine import simulate
    from geeros.sim.scenario import load_scenario
    from geeros.sim.sensors import SensorConfig

    # 1. Inputs: scenario, options, output directory; nothing written yet.
    if args.from_study is not None:
        scenario, config = _from_study(args)
    elif args.scenario is None:
        raise GeerosInputError(
            _t("give a SCENARIO, or --from-study DIR --robot K")
        )  # fmt: skip
    else:
        scenario = load_scenario(args.scenario)
        config = scenario.to_config(
            controller=args.controller, seed=args.seed, duration=args.duration, set=args.set
        )
        if args.params is not None:
            from geeros.params import load_toml, parse_overrides

            params = load_toml(args.params).with_overrides(parse_overrides(args.set))
            config = config.with_overrides(params=params)
    if args.ideal_sensors:
        config = config.with_overrides(sensors=SensorConfig(ideal=True))
    if args.equations is not None:
        config = config.with_overrides(equations=args.equations)
    if args.max_memory is not None:
        from geeros.validation import number

        mb = number(args.max_memory, "--max-memory", low=0.0, low_open=True, high=1e9,
                    unit="MiB", error=GeerosInputError)  # fmt: skip
        config = config.with_overrides(max_memory=mb * 2**20)
    from geeros.sim.limits import check_run

    check_run(config)  # duration and memory, before anything is written
    out_dir = check_out_dir(Path(args.out) if args.out else Path("out") / scenario.name)

    # 2. The run, with progress on stderr when it is slow.
    progress = Progress(sys.stderr)
    t0 = time.monotonic()
    try:
        result = simulate(config, progress=progress)
    finally:
        progress.close()
    run_s = time.monotonic() - t0

    # 3. The report, all at once.
    sys.stderr.write(_t("writing the report...\n"))
    try:
        files = write_report(
            result, out_dir, lang=args.report_lang, scenario=scenario,
            animation=not args.no_animation,
        )  # fmt: skip
    except OSError as exc:  # the directory cannot be written (nothing is left half-written)
        why = exc.strerror or str(exc)
        raise GeerosInputError(
            _t("cannot write the report in {out_dir!r}: {why}", out_dir=str(out_dir), why=why)
        ) from None
    metrics = result.metrics()
    if args.format == "json":
        print(json_text(_json_summary(scenario.name, result, metrics, files, run_s)))
    else:
        print(format_summary(scenario.name, result, metrics, files.main, run_s), end="")
    return 0


def _from_study(args: argparse.Namespace) -> tuple[Any, Any]:
    """Robot ``--robot`` of study ``--from-study``: its scenario and configuration, as run."""
    from dataclasses import replace

    from geeros.study.runner import rerun_config

    if args.robot is None:
        raise GeerosInputError(_t("--from-study needs --robot K"))
    changed = [o for o, v in (("SCENARIO", args.scenario), ("--controller", args.controller),
                              ("--duration", args.duration), ("--seed", args.seed),
                              ("--set", args.set), ("--equations", args.equations),
                              ("--ideal-sensors", args.ideal_sensors)) if v]  # fmt: skip
    if changed:
        raise GeerosInputError(
            _t(
                "--from-study re-runs the robot as the study ran it: {changed} not allowed",
                changed=changed[0]
            )
        )  # fmt: skip
    config, base = rerun_config(args.from_study, args.robot)
    return replace(base, name=config.name, config=config), config


def _json_summary(
    name: str, result: Any, metrics: list[dict[str, Any]], files: Any, run_s: float
) -> dict[str, Any]:
    from geeros.report.report import _json_safe

    return _json_safe(
        {
            "scenario": name,
            "status": [str(s) for s in result.status],
            "metrics": metrics,
            "report": str(files.main),
            "out_dir": str(files.out_dir),
            "wall_time_s": run_s,
        }
    )


def _value(x: Any, fmt: str, scale: float = 1.0) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(float(x) * scale, fmt)


def format_summary(
    name: str, result: Any, metrics: list[dict[str, Any]], report: Path, run_s: float
) -> str:
    """The summary printed after a run, in the current language."""
    c = result.meta.get("controller", "?")
    sim_s = float(result.t[-1])
    lines = [
        _t(
            "Scenario {name}: {sim_s:.2f} s simulated in {run_s:.2f} s, controller {c}",
            name=name,
            sim_s=sim_s,
            run_s=run_s,
            c=c,
        ),
    ]
    rows: list[tuple[str, Callable[[dict[str, Any]], str]]] = [
        (_t("max tilt (deg)"), lambda m: _value(m["max_tilt_deg"], ".2f")),
        (
            _t("settling time (s)"),
            lambda m: _value(m["settling_time_s"], ".2f"),
        ),
        (
            _t("speed error RMS (cm/s)"),
            lambda m: _value(m["speed_rms_error"], ".2f", 100.0),
        ),
        (
            _t("yaw-rate error RMS (deg/s)"),
            lambda m: _value(m["yaw_rate_rms_error"], ".2f", 180.0 / math.pi),
        ),
        (_t("peak voltage (V)"), lambda m: _value(m["peak_voltage"], ".2f")),
        (
            _t("time saturated (s)"),
            lambda m: _value(m["saturation_time_s"], ".2f"),
        ),
    ]
    for i, m in enumerate(metrics):
        prefix = f"  {_t('robot')} {i}: " if len(metrics) > 1 else "  "
        status = str(result.status[i])
        if m["fell"]:
            when = _value(m["fall_time_s"], ".2f")
            outcome = _t("FELL at t = {when} s", when=when)
        elif status == "diverged":
            outcome = _t("DIVERGED (numerical failure)")
        else:
            outcome = _t("stayed up")
        lines.append(prefix + outcome)
        width = max(len(label) for label, _ in rows)
        lines += [f"    {label:<{width}}  {fn(m)}" for label, fn in rows]
    lines.append(_t("Report: {report}", report=report))
    return "\n".join(lines) + "\n"
