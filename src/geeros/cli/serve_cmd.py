"""``geeros serve``: the live digital twin behind the robot's WebSocket protocol."""

from __future__ import annotations

import argparse
import asyncio
import logging
import sys
from pathlib import Path

from geeros.cli.common import add_equations_option
from geeros.errors import GeerosInputError
from geeros.i18n import _t

LOG_LEVELS = ("debug", "info", "warning", "error")


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``serve`` command."""
    from geeros.server import DEFAULT_HOST, DEFAULT_PORT

    p = subparsers.add_parser(
        "serve",
        help=_t("run the live digital twin (robot protocol + cockpit)"),
        description=_t(
            "Run the simulated robot in real time behind the real robot's WebSocket "
            "protocol\n(ws://HOST:PORT/ws, for dashboards and scripts) and serve the browser "
            "cockpit\n(http://HOST:PORT/). Stop with Ctrl-C."
        ),
    )  # fmt: skip
    from geeros.robot_programs import DEFAULT_PROGRAM, PROGRAMS

    lines = "\n".join(f"  {name:8} {prog.maker}: {prog.summary}"
                       for name, prog in PROGRAMS.items())  # fmt: skip
    p.epilog = _t("programs (--program):") + "\n" + lines
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument(
        "--program",
        default=DEFAULT_PROGRAM,
        metavar="NAME",
        help=_t(
            "the robot's program to run, listed below (default: {DEFAULT_PROGRAM})",
            DEFAULT_PROGRAM=DEFAULT_PROGRAM
        ),
    )  # fmt: skip
    p.add_argument(
        "--scenario",
        metavar="FILE",
        help=_t("scenario file (TOML) to load"),
    )
    p.add_argument(
        "--controller",
        default="stock",
        metavar="NAME",
        help=_t("controller (default: stock)"),
    )
    p.add_argument(
        "--preset",
        default="document",
        metavar="NAME",
        help=_t("parameter preset (default: document)"),
    )
    p.add_argument(
        "--params",
        metavar="FILE",
        help=_t("TOML parameter file, e.g. from geeros identify (replaces --preset)"),
    )  # fmt: skip
    add_equations_option(p, default=None)
    p.add_argument(
        "--host",
        default=DEFAULT_HOST,
        help=_t(
            "address to listen on (default: {DEFAULT_HOST}, this machine only)",
            DEFAULT_HOST=DEFAULT_HOST,
        ),
    )
    p.add_argument(
        "--port",
        type=int,
        default=DEFAULT_PORT,
        help=_t("port (default: {DEFAULT_PORT}, as the robot)", DEFAULT_PORT=DEFAULT_PORT),
    )
    p.add_argument(
        "--record-dir",
        default="recordings",
        metavar="DIR",
        help=_t("where recordings are written and replayed from (default: recordings)"),
    )
    p.add_argument(
        "--shared-socket-flag",
        action="store_true",
        help=_t(
            "reproduce Geeros.py's single socket flag: one /ws client closing stops the stream "
            "for every client (and zeroes set-points) until a client connects"
        ),
    )
    p.add_argument(
        "--log-level",
        choices=LOG_LEVELS,
        default="info",
        help=_t("log detail (default: info)"),
    )
    p.set_defaults(func=run)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Serve until Ctrl-C or SIGTERM; 0 on a clean stop, 1 if the twin failed, 2 on bad input."""
    from geeros.server.app import TwinServer, serve_until_signal
    from geeros.server.process import TwinProcess
    from geeros.server.twin import TwinSettings, catalogue

    logging.basicConfig(
        level=args.log_level.upper(),
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    if not 0 <= args.port <= 65535:
        raise GeerosInputError(_t("--port {port} must be in 0-65535", port=args.port))  # fmt: skip
    cat = catalogue()
    if args.program not in cat.programs:
        from geeros.robot_programs import PROGRAMS

        listing = "\n".join(
            f"  {n:8} {PROGRAMS[n].maker}: {PROGRAMS[n].summary}" for n in cat.programs
        )
        raise GeerosInputError(
            _t(
                "unknown program {program!r}; programs:\n{listing}",
                program=args.program,
                listing=listing
            )
        )  # fmt: skip
    if args.controller is not None and args.controller not in cat.controllers:
        raise GeerosInputError(_t(
            "unknown controller {controller!r}; controllers: {controllers}",
            controller=args.controller,
            controllers=', '.join(cat.controllers)
        ))  # fmt: skip
    if args.preset is not None and args.preset not in cat.presets:
        raise GeerosInputError(_t(
            "unknown preset {preset!r}; presets: {presets}",
            preset=args.preset,
            presets=', '.join(cat.presets)
        ))  # fmt: skip
    scenario = None
    if args.scenario is not None and args.program != "geeros":
        raise GeerosInputError(
            _t(
                "--scenario runs the balancing program: it cannot go with --program {program}",
                program=args.program
            )
        )  # fmt: skip
    if args.scenario is not None:
        path = Path(args.scenario)
        if not path.is_file():
            raise GeerosInputError(_t("scenario file not found: {path}", path=path))  # fmt: skip
        scenario = str(path)
    params_file = None
    if args.params is not None:
        from geeros.params import load_toml

        load_toml(args.params)  # a bad file is refused before serving (exit 2)
        params_file = str(args.params)
    settings = TwinSettings(controller=args.controller,
                            preset=None if params_file else args.preset, scenario=scenario,
                            equations=args.equations, params_file=params_file,
                            program=args.program)  # fmt: skip
    # The twin's own process starts here; a bad scenario raises here.
    twin = TwinProcess(cat.factory, settings, record_dir=args.record_dir)
    server = TwinServer(twin, cat.controllers, cat.presets, cat.scenarios,
                        host=args.host, port=args.port,
                        shared_socket_flag=args.shared_socket_flag)  # fmt: skip

    def announce(srv: TwinServer) -> None:
        print(f"{_t('Cockpit')}: {srv.url}", flush=True)
        print(f"{_t('Robot protocol')}: {srv.robot_url}", flush=True)
        print(_t("Press Ctrl-C to stop."), flush=True)

    try:
        failure = asyncio.run(serve_until_signal(server, announce))
    finally:
        twin.stop_loop()  # idempotent: the child never outlives the command
    if failure is not None:
        print(_t("The twin failed: {failure}", failure=failure),
              file=sys.stderr, flush=True)  # fmt: skip
        return 1
    print(_t("Twin stopped."), flush=True)
    return 0
