"""``geeros identify LOG...``: fit the robot's parameters to its own logs; ``--plan`` says
which logs to record. Every log is read and checked before anything is written (exit 2)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from geeros.cli.common import add_param_options, add_report_lang_option, params_from_args
from geeros.errors import GeerosInputError
from geeros.i18n import _t

#: What each experiment fits by default (the parameters its logs determine).
DEFAULT_FIT = {
    "stand": ("K", "d"),
    "balance": ("J_theta", "a", "gyro_bias", "accel_offset"),
    "yaw": ("J_psi",),
}


def register(subparsers: Any) -> None:
    """Add the ``identify`` command."""
    p = subparsers.add_parser(
        "identify",
        help=_t("fit the robot's parameters to its logs"),
        description=_t(
            "Fit parameters so that the twin reproduces the robot's logs (MyViz savefile.csv of "
            "CommandeEnTension2, AsservissementVitesse2 or Geeros.py, the twin's recordings, any "
            "CSV with --columns), with 95 % intervals, and write params.toml and a report. See "
            "docs/identify.md."
        ),
    )
    p.add_argument("logs", nargs="*", metavar="LOG", help=_t("log files"))
    p.add_argument(
        "--experiment",
        choices=("stand", "balance", "yaw"),
        help=_t("experiment of every log (default: from each log's program)"),
    )
    p.add_argument(
        "--fit",
        metavar="NAMES",
        help=_t(
            "comma-separated parameters to fit (default: what the experiments determine: stand "
            "K,d; balance J_theta,a,gyro_bias,accel_offset; yaw J_psi)"
        ),
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        default="out/identify",
        help=_t("output directory (default: %(default)s)"),
    )
    p.add_argument(
        "--check",
        nargs="+",
        default=[],
        metavar="LOG",
        help=_t(
            "held-back logs, not fitted: the report compares the base and the fitted parameters "
            "on them"
        ),
    )
    p.add_argument(
        "--program",
        choices=("tension", "vitesse", "geeros", "boules", "angle"),
        help=_t("program that wrote the logs (default: from the keys)"),
    )
    p.add_argument(
        "--columns",
        nargs="+",
        default=[],
        metavar="NAME=HEADER",
        help=_t(
            "generic CSV: map signal names to its headers, e.g. t=time omega_RD=wR (model units)"
        ),
    )
    p.add_argument(
        "--multipliers",
        nargs="+",
        default=[],
        metavar="NAME=VALUE",
        help=_t("Geeros.py's gain multipliers in force (Kp2, Ki2, Kpxi2, Kixi2)"),
    )
    p.add_argument(
        "--battery",
        type=float,
        default=7.4,
        metavar="V",
        help=_t("battery voltage of balancing logs (default 7.4 V)"),
    )
    p.add_argument(
        "--bootstrap",
        type=int,
        default=50,
        metavar="N",
        help=_t("bootstrap draws (default %(default)s; 0: none)"),
    )
    p.add_argument(
        "--simulate",
        type=int,
        default=40,
        metavar="N",
        help=_t(
            "balancing logs: the 95 %% intervals from N logs simulated on the estimate with "
            "every sensor effect and refitted (default %(default)s; 0: the Jacobian's, too "
            "narrow)"
        ),
    )
    p.add_argument("--seed", type=int, default=0, help=_t("bootstrap seed"))
    add_report_lang_option(p)
    p.add_argument(
        "--plan",
        metavar="NAMES",
        help=_t("print which lab program to run to identify these parameters"),
    )
    add_param_options(p)
    p.set_defaults(func=run)


def _names(text: str) -> list[str]:
    return [n.strip() for n in text.split(",") if n.strip()]


def _multipliers(items: list[str]) -> dict[str, float]:
    out = {}
    for item in items:
        k, sep, v = item.partition("=")
        if not sep or k not in ("Kp2", "Ki2", "Kpxi2", "Kixi2"):
            raise GeerosInputError(
                _t("--multipliers expects Kp2=, Ki2=, Kpxi2= or Kixi2=, got {item!r}", item=item)
            )
        try:
            out[k] = float(v)
        except ValueError:
            raise GeerosInputError(_t("--multipliers {item!r}: not a number", item=item)) from None
        if not (math.isfinite(out[k]) and out[k] >= 0):
            raise GeerosInputError(_t("--multipliers {item!r}: must be >= 0", item=item))
    return out


def _experiments(paths: list[str], args: argparse.Namespace, mult: dict[str, float]) -> list[Any]:
    from geeros.identify.experiments import make_experiment
    from geeros.identify.logs import parse_column_map, read_log

    cols = parse_column_map(args.columns) if args.columns else None
    out = []
    for path in paths:
        log = read_log(path, program=args.program, columns=cols)
        out.append(make_experiment(log, args.experiment, multipliers=mult, v_batt=args.battery))
    return out


def run(args: argparse.Namespace) -> int:
    """The command's handler."""
    from geeros.identify.plan import plan_text

    if args.plan:
        sys.stdout.write(plan_text(_names(args.plan)))
        return 0
    if not args.logs:
        raise GeerosInputError(_t("give at least one LOG (or --plan NAMES)"))
    if args.bootstrap < 0:
        raise GeerosInputError(_t("--bootstrap must be >= 0"))
    if args.simulate < 0 or args.simulate == 1:
        raise GeerosInputError(_t("--simulate must be 0 or >= 2"))
    from geeros.identify.fit import fit, replay_rms
    from geeros.identify.report import unit_of, write_identify_report
    from geeros.report.report import check_out_dir

    base = params_from_args(args)
    mult = _multipliers(args.multipliers)
    exps = _experiments(args.logs, args, mult)
    checks = _experiments(args.check, args, mult)
    from geeros.identify.report import OUTPUT_KIND

    out_dir = check_out_dir(Path(args.out), OUTPUT_KIND)
    if args.fit:
        names = _names(args.fit)
    else:
        names = []
        for e in exps:
            kinds = [e.kind]
            if e.kind == "balance" and any(abs(v) > 0 for v in e.log.signal("xiref")):
                kinds.append("yaw")
            for k in kinds:
                names += [n for n in DEFAULT_FIT[k] if n not in names]
    sys.stderr.write(
        _t("fitting {names} to {n_exps} log(s)...\n", names=", ".join(names), n_exps=len(exps))
    )
    result = fit(
        exps, names, base, bootstrap=args.bootstrap, seed=args.seed, simulate=args.simulate
    )
    holdout = None
    if checks:
        holdout = {
            "base": replay_rms(checks, base),
            "fitted": replay_rms(checks, result.params, result.sensors or None),
        }
    files = write_identify_report(
        result,
        out_dir,
        [Path(p) for p in args.logs],
        base.name,
        lang=args.report_lang,
        holdout=holdout,
    )
    lines = []
    for n in result.names:
        lo, hi = result.ci95[n]
        flag = "" if result.identifiable[n] else _t("  NOT IDENTIFIABLE")
        lines.append(
            f"  {n:<12} = {result.values[n]:<11.5g} {unit_of(n):<10} 95 %: "
            f"[{lo:.5g}, {hi:.5g}]{flag}"
        )
    for n, why in result.why.items():
        lines.append(f"  - {n}: {why}")
    if holdout:
        for e, sig in holdout["fitted"].items():
            for s, v in sig.items():
                lines.append(
                    _t(
                        "  held-back {e} {s}: RMS {holdout:.4g} with {name}, {v:.4g} fitted",
                        e=e,
                        s=s,
                        holdout=holdout["base"][e][s],
                        name=base.name,
                        v=v,
                    )
                )
    lines.append(_t("Parameters: {params} (use --params {params})", params=files.params))
    lines.append(_t("Report: {html}", html=files.html[next(iter(files.html))]))
    print("\n".join(lines))
    return 0
