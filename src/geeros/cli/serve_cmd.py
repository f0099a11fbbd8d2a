"""``geeros serve``: the live digital twin behind the robot's WebSocket protocol."""

from __future__ import annotations

import argparse
import asyncio
import logging
import sys
from pathlib import Path

from geeros.cli.common import add_equations_option
from geeros.errors import GeerosInputError
from geeros.i18n import tr

LOG_LEVELS = ("debug", "info", "warning", "error")


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``serve`` command."""
    from geeros.server import DEFAULT_HOST, DEFAULT_PORT

    p = subparsers.add_parser(
        "serve",
        help=tr("run the live digital twin (robot protocol + cockpit)",
                "lancer le jumeau numérique en temps réel (protocole du robot + cockpit)"),
        description=tr(
            "Run the simulated robot in real time behind the real robot's WebSocket protocol\n"
            "(ws://HOST:PORT/ws, for dashboards and scripts) and serve the browser cockpit\n"
            "(http://HOST:PORT/). Stop with Ctrl-C.",
            "Fait tourner le robot simulé en temps réel derrière le protocole WebSocket du\n"
            "vrai robot (ws://HOTE:PORT/ws, pour les tableaux de bord et les scripts) et sert\n"
            "le cockpit web (http://HOTE:PORT/). Arrêt par Ctrl-C.",
        ),
    )  # fmt: skip
    from geeros.robot_programs import DEFAULT_PROGRAM, PROGRAMS

    lines = "\n".join(f"  {name:8} {prog.maker}: {tr(prog.summary_en, prog.summary_fr)}"
                       for name, prog in PROGRAMS.items())  # fmt: skip
    p.epilog = tr("programs (--program):", "programmes (--program) :") + "\n" + lines
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument(
        "--program",
        default=DEFAULT_PROGRAM,
        metavar="NAME",
        help=tr(f"the robot's program to run, listed below (default: {DEFAULT_PROGRAM})",
                f"programme du robot à lancer, liste ci-dessous (défaut : {DEFAULT_PROGRAM})"),
    )  # fmt: skip
    p.add_argument(
        "--scenario",
        metavar="FILE",
        help=tr("scenario file (TOML) to load", "fichier de scénario (TOML) à charger"),
    )
    p.add_argument(
        "--controller",
        default="stock",
        metavar="NAME",
        help=tr("controller (default: stock)", "contrôleur (défaut : stock)"),
    )
    p.add_argument(
        "--preset",
        default="document",
        metavar="NAME",
        help=tr("parameter preset (default: document)", "jeu de paramètres (défaut : document)"),
    )
    p.add_argument(
        "--params",
        metavar="FILE",
        help=tr("TOML parameter file, e.g. from geeros identify (replaces --preset)",
                "fichier de paramètres TOML, p. ex. de geeros identify (remplace --preset)"),
    )  # fmt: skip
    add_equations_option(p, default=None)
    p.add_argument(
        "--host",
        default=DEFAULT_HOST,
        help=tr(
            f"address to listen on (default: {DEFAULT_HOST}, this machine only)",
            f"adresse d'écoute (défaut : {DEFAULT_HOST}, cette machine seulement)",
        ),
    )
    p.add_argument(
        "--port",
        type=int,
        default=DEFAULT_PORT,
        help=tr(
            f"port (default: {DEFAULT_PORT}, as the robot)",
            f"port (défaut : {DEFAULT_PORT}, comme le robot)",
        ),
    )
    p.add_argument(
        "--record-dir",
        default="recordings",
        metavar="DIR",
        help=tr(
            "where recordings are written and replayed from (default: recordings)",
            "dossier des enregistrements (défaut : recordings)",
        ),
    )
    p.add_argument(
        "--shared-socket-flag",
        action="store_true",
        help=tr(
            "reproduce Geeros.py's single socket flag: one /ws client closing stops the "
            "stream for every client (and zeroes set-points) until a client connects",
            "reproduire l'indicateur unique de Geeros.py : un client /ws qui se ferme "
            "arrête l'envoi pour tous (et annule les consignes) jusqu'à une connexion",
        ),
    )
    p.add_argument(
        "--log-level",
        choices=LOG_LEVELS,
        default="info",
        help=tr("log detail (default: info)", "niveau de journal (défaut : info)"),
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
        raise GeerosInputError(tr(f"--port {args.port} must be in 0-65535",
                                  f"--port {args.port} doit être entre 0 et 65535"))  # fmt: skip
    cat = catalogue()
    if args.program not in cat.programs:
        from geeros.robot_programs import PROGRAMS

        listing = "\n".join(
            f"  {n:8} {PROGRAMS[n].maker}: {tr(PROGRAMS[n].summary_en, PROGRAMS[n].summary_fr)}"
            for n in cat.programs
        )
        raise GeerosInputError(
            tr(f"unknown program {args.program!r}; programs:\n{listing}",
               f"programme inconnu {args.program!r} ; programmes :\n{listing}")
        )  # fmt: skip
    if args.controller is not None and args.controller not in cat.controllers:
        raise GeerosInputError(tr(
            f"unknown controller {args.controller!r}; controllers: {', '.join(cat.controllers)}",
            f"contrôleur inconnu {args.controller!r} ; contrôleurs : {', '.join(cat.controllers)}",
        ))  # fmt: skip
    if args.preset is not None and args.preset not in cat.presets:
        raise GeerosInputError(tr(
            f"unknown preset {args.preset!r}; presets: {', '.join(cat.presets)}",
            f"jeu de paramètres inconnu {args.preset!r} ; jeux : {', '.join(cat.presets)}",
        ))  # fmt: skip
    scenario = None
    if args.scenario is not None and args.program != "geeros":
        raise GeerosInputError(
            tr(f"--scenario runs the balancing program: it cannot go with --program {args.program}",
               f"--scenario fait tourner le programme d'équilibre : incompatible avec --program "
               f"{args.program}")
        )  # fmt: skip
    if args.scenario is not None:
        path = Path(args.scenario)
        if not path.is_file():
            raise GeerosInputError(tr(f"scenario file not found: {path}",
                                      f"fichier de scénario introuvable : {path}"))  # fmt: skip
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
        print(f"{tr('Cockpit', 'Cockpit')}: {srv.url}", flush=True)
        print(f"{tr('Robot protocol', 'Protocole du robot')}: {srv.robot_url}", flush=True)
        print(tr("Press Ctrl-C to stop.", "Ctrl-C pour arrêter."), flush=True)

    try:
        failure = asyncio.run(serve_until_signal(server, announce))
    finally:
        twin.stop_loop()  # idempotent: the child never outlives the command
    if failure is not None:
        print(tr(f"The twin failed: {failure}", f"Le jumeau a échoué : {failure}"),
              file=sys.stderr, flush=True)  # fmt: skip
        return 1
    print(tr("Twin stopped.", "Jumeau arrêté."), flush=True)
    return 0
