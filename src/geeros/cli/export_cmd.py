"""``geeros export mjcf``: the robot as a MuJoCo model (:func:`geeros.export.mjcf.export_mjcf`).

* ``geeros export mjcf [--preset P] [--set NAME=VALUE ...] [--params FILE] [-o FILE]``
  prints the MJCF document, or writes it to ``FILE`` atomically
  (:func:`geeros.fileio.write_text_atomic`: nothing half-written on error);
* ``--timestep S`` sets MuJoCo's time step (default 1e-4 s, the contacts' time constant
  being twice the step).

Exit code 2, with nothing written, for bad parameters (a body that is not a rigid body's,
as the seed's own ``J_roll = J_psi`` with ``J_theta = 5 J_psi``), a bad time step or a
file that cannot be written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from geeros.cli.common import add_param_options, params_from_args
from geeros.cli.model_cmd import add_command, write_output
from geeros.errors import GeerosInputError
from geeros.export.mjcf import export_mjcf
from geeros.fileio import write_text_atomic
from geeros.i18n import _t


def cmd_mjcf(args: argparse.Namespace) -> int:
    """Print or write the MJCF model."""
    params = params_from_args(args)
    model = export_mjcf(params, timestep=args.timestep)
    if args.output is None:
        write_output(model.xml)
        return 0
    path = Path(args.output)
    if path.is_dir():
        raise GeerosInputError(
            _t("{path!r} is a directory; give a file name, e.g. geeros.xml", path=str(path))
        )  # fmt: skip
    try:
        write_text_atomic(path, model.xml)  # nothing half-written; an old file stays as it was
    except OSError as exc:
        raise GeerosInputError(
            _t("cannot write {path!r}: {value}", path=str(path), value=exc.strerror or exc)
        ) from None  # fmt: skip
    sys.stdout.write(
        _t(
            "wrote {path} (MuJoCo MJCF, parameters {name!r}, time step {timestep:g} s)\n",
            path=path,
            name=params.name,
            timestep=model.timestep
        )
    )  # fmt: skip
    return 0


def register(subparsers: Any) -> None:
    """Add ``geeros export`` and its subcommand ``mjcf``."""
    export = add_command(
        subparsers,
        "export",
        help=_t("the robot as a model for another tool (MuJoCo)"),
        description=_t("Export the robot, built from its parameters, to another tool."),
    )  # fmt: skip
    export.set_defaults(func=lambda _args: _usage(export))
    sub = export.add_subparsers(dest="export_command", metavar="SUBCOMMAND")
    mjcf = add_command(
        sub,
        "mjcf",
        help=_t("a MuJoCo model (MJCF XML) of the robot"),
        description=_t(
            "Write a MuJoCo model (MJCF) of the robot: the body as a free rigid body, two wheels "
            "on hinges with a point contact each, the motors as actuators (ctrl = voltage) with "
            "the back-EMF and friction as hinge damping and the rotors as armature. The body "
            "must be a rigid body's: the seed's J_roll = J_psi with J_theta = 5 J_psi is not "
            "(use --preset rigid or --set J_roll=...). See docs/mujoco.md."
        ),
    )  # fmt: skip
    add_param_options(mjcf)
    mjcf.add_argument("-o", "--output", metavar="FILE",
                      help=_t("write to FILE (atomically) instead of standard output"))  # fmt: skip
    mjcf.add_argument("--timestep", type=float, default=1e-4, metavar="S",
                      help=_t("MuJoCo's time step in s (default: %(default)g)"))  # fmt: skip
    mjcf.set_defaults(func=cmd_mjcf)


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return 2
