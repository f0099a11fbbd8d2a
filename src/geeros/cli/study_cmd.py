"""``geeros study STUDY.toml``: run (or resume) a study, write its results and report.

Exit codes: 0 when the study completes, 2 for bad input (the study file, an option, an
output directory that holds something else, a scheduler that cannot be reached; nothing
written), 130 when stopped by Ctrl-C after its running chunks (the same command resumes),
1 for an internal failure.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from geeros.i18n import _t


def register(subparsers: Any) -> None:
    """Add the ``study`` command."""
    p = subparsers.add_parser(
        "study",
        help=_t("Monte Carlo, sweeps, regions of attraction over many robots"),
        description=_t(
            "Run a study (docs/studies.md): a base scenario and what varies, chunk by chunk; "
            "stopped or killed, the same command resumes from the last completed chunk."
        ),
    )  # fmt: skip
    p.add_argument("study", metavar="STUDY.toml", help=_t("study file"))
    p.add_argument("--out", metavar="DIR",
                   help=_t("study directory (default: out/<study name>)"))  # fmt: skip
    p.add_argument("--scheduler", default="local", metavar="local|ADDRESS",
                   help=_t(
                       "'local' (processes on every core) or a Dask scheduler address"
                   ))  # fmt: skip
    p.add_argument("--chunk", type=int, metavar="N",
                   help=_t("robots per chunk (default: the study's)"))  # fmt: skip
    p.add_argument("--workers", type=int, metavar="N",
                   help=_t("local processes (default: every core)"))  # fmt: skip
    p.add_argument(
        "--no-progress",
        action="store_true",
        help=_t("no progress bar"),
    )
    p.add_argument("--no-report", action="store_true", help=_t("no HTML report"))
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """The command's handler."""
    from pathlib import Path

    from geeros.study.runner import StudyInterrupted, run_study
    from geeros.study.spec import load_study

    spec = load_study(args.study)
    out = Path(args.out) if args.out else Path("out") / spec.name
    try:
        outcome = run_study(spec, out, scheduler=args.scheduler, chunk=args.chunk,
                            workers=args.workers, progress=not args.no_progress,
                            report=not args.no_report)  # fmt: skip
    except StudyInterrupted as stop:
        sys.stderr.write(_t(
            "stopped: {done} of {total} robots done and kept in {out}; run the same command "
            "again to resume\n",
            done=stop.done,
            total=stop.total,
            out=out
        ))  # fmt: skip
        return 130
    c = outcome.counts
    n = sum(c.values())
    print(_t(
        "Study {name}: {n} robots ({resumed_from} from a previous run): {c} stayed up, {c2} "
        "fell, {c3} diverged, {c4} invalid",
        name=spec.name,
        n=n,
        resumed_from=outcome.resumed_from,
        c=c['ok'],
        c2=c['fell'],
        c3=c['diverged'],
        c4=c['invalid']
    ))  # fmt: skip
    print(_t("Results: {robots}", robots=outcome.robots))
    if outcome.report is not None:
        print(_t("Report: {report}", report=outcome.report))
    return 0
