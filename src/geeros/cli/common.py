"""Options shared by several commands: the parameter set (``--preset``, ``--params``, ``--set``)."""

from __future__ import annotations

import argparse

from geeros.i18n import _t
from geeros.params import DEFAULT_PRESET, PRESETS, ParameterSet, resolve


def add_param_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--preset``, ``--params`` and ``--set`` to a command's parser."""
    parser.add_argument(
        "--preset", default=DEFAULT_PRESET, choices=tuple(PRESETS),
        help=_t("parameter preset (default: %(default)s, the seed's eq. 56)"),
    )  # fmt: skip
    parser.add_argument(
        "--params", metavar="FILE",
        help=_t("TOML parameter file (replaces --preset)"),
    )  # fmt: skip
    parser.add_argument(
        "--set", dest="overrides", metavar="NAME=VALUE", nargs="+", action="extend",
        default=[],
        help=_t("override parameters, e.g. --set W=0.14 K=0.02 (SI units)"),
    )  # fmt: skip


def params_from_args(args: argparse.Namespace) -> ParameterSet:
    """The parameter set the options name (raises ``ParameterError`` on bad values)."""
    return resolve(args.preset, args.overrides, file=args.params)


def add_equations_option(parser: argparse.ArgumentParser, default: str | None = "exact") -> None:
    """Add ``--equations exact|seed`` (``default=None``: the scenario's choice, else exact)."""
    scenario = default is None
    parser.add_argument(
        "--equations", choices=("exact", "seed"), default=default,
        help=_t("equations of motion: exact (default{unless}: the rolling constraints as "
                "non-holonomic, a full rigid body) or seed (the seed's eqs. 53-55 as it derives "
                "them, for teaching)",
                unless=_t(" unless the scenario says otherwise") if scenario else ""),
    )  # fmt: skip


def add_report_lang_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--report-lang en|fr|both`` (default both) to a command that writes a report."""
    parser.add_argument(
        "--report-lang",
        choices=("en", "fr", "both"),
        default="both",
        help=_t("report language(s)"),
    )
