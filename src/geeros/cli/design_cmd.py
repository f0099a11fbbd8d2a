"""``geeros design lqr|place|stock``: gains, closed-loop poles, margins and the PI form."""

from __future__ import annotations

import argparse
import math
import re
from typing import TYPE_CHECKING, Any

import numpy as np

from geeros.cli.common import add_param_options, params_from_args
from geeros.errors import GeerosInputError
from geeros.fileio import json_text
from geeros.i18n import tr

if TYPE_CHECKING:  # the design libraries (python-control, SciPy) load in the handlers
    from geeros.control import design
    from geeros.sim.loop import DigitalLoop

# Lets argparse take "-10+10j,-2" as a value rather than an unknown option (its default
# pattern only knows plain negative numbers). No option of this command starts with "-<digit>".
_NEGATIVE_VALUE = re.compile(r"^-[\d.]")


def register(subparsers: Any) -> None:
    """Add ``design`` and its three sub-commands."""
    p = subparsers.add_parser(
        "design",
        help=tr(
            "design the balance and yaw controllers (LQR, pole placement)",
            "calculer les correcteurs d'équilibre et de lacet (LQR, placement de pôles)",
        ),
        description=tr(
            "Gains designed on the true linearisation, with integral action on speed and "
            "yaw rate, and their rewriting in the robot program's PI form.",
            "Gains calculés sur la linéarisation exacte, avec action intégrale sur la vitesse "
            "et la vitesse de lacet, et leur réécriture sous la forme PI du programme du robot.",
        ),
    )
    kinds = p.add_subparsers(dest="design_kind", metavar="KIND", parser_class=type(p))
    lqr_p = kinds.add_parser(
        "lqr", help=tr("linear-quadratic regulator", "régulateur linéaire quadratique")
    )
    _common(lqr_p)
    lqr_p.add_argument(
        "--q",
        metavar="NAME=W,...",
        help=tr(
            "state weights by name (theta, v_m, omega, eta_v, xi, eta_xi); "
            "others keep Bryson's defaults",
            "poids des états par nom (theta, v_m, omega, eta_v, xi, eta_xi) ; "
            "les autres gardent les valeurs de Bryson",
        ),
    )
    lqr_p.add_argument(
        "--Q",
        metavar="W1,...,W6",
        dest="Q_diag",
        help=tr(
            "the 6 diagonal state weights, in the order above",
            "les 6 poids diagonaux des états, dans l'ordre ci-dessus",
        ),
    )
    lqr_p.add_argument(
        "--r",
        metavar="V_x=W,V_psi=W or W1,W2",
        help=tr("input weights (1/V^2)", "poids des entrées (1/V^2)"),
    )
    lqr_p.add_argument(
        "--method",
        choices=("discrete", "continuous"),
        default="discrete",
        help=tr(
            "discrete: on the ZOH model at dt; continuous: then run at dt",
            "discrete : sur le modèle bloqueur d'ordre 0 à dt ; continuous : puis appliqué à dt",
        ),
    )
    lqr_p.set_defaults(func=_run_lqr)

    place_p = kinds.add_parser("place", help=tr("pole placement", "placement de pôles"))
    _common(place_p)
    place_p.add_argument(
        "--poles-b",
        metavar="P1,P2,P3,P4",
        help=tr(
            '4 balance poles, e.g. "-10+10j,-10-10j,-2,-3"',
            '4 pôles d\'équilibre, par ex. "-10+10j,-10-10j,-2,-3"',
        ),
    )
    place_p.add_argument(
        "--poles-y",
        metavar="P1,P2",
        help=tr('2 yaw poles, e.g. "-5,-6"', '2 pôles de lacet, par ex. "-5,-6"'),
    )
    place_p.add_argument(
        "--domain",
        choices=("continuous", "discrete"),
        default="continuous",
        help=tr(
            "poles given in s (continuous) or z (discrete)",
            "pôles donnés en s (continuous) ou en z (discrete)",
        ),
    )
    place_p.set_defaults(func=_run_place)

    stock_p = kinds.add_parser(
        "stock",
        help=tr("the robot program's own gains", "les gains d'origine du programme du robot"),
    )
    _common(stock_p)
    stock_p.set_defaults(func=_run_stock)

    def _no_kind(args: argparse.Namespace) -> int:
        p.print_help()
        return 2

    p.set_defaults(func=_no_kind)


def _common(p: argparse.ArgumentParser) -> None:
    p._negative_number_matcher = _NEGATIVE_VALUE
    add_param_options(p)
    p.add_argument(
        "--dt", type=float, default=0.01, help=tr("control period (s)", "période de commande (s)")
    )
    p.add_argument(
        "--format",
        choices=("text", "json"),
        default="text",
        help=tr("output format", "format de sortie"),
    )
    p.add_argument(
        "--ideal-sensors",
        action="store_true",
        help=tr(
            "analyse the simulated loop with ideal sensors (default: the realistic ones the "
            "simulator runs: motor-shaft encoders, 100 ms speed window, IMU filter)",
            "analyser la boucle simulée avec des capteurs idéaux (par défaut : les capteurs "
            "réalistes du simulateur : codeurs sur l'arbre moteur, fenêtre de vitesse de "
            "100 ms, filtre de l'IMU)",
        ),
    )


def _run_lqr(args: argparse.Namespace) -> int:
    from geeros.control import design

    params = params_from_args(args)
    if args.q is not None and args.Q_diag is not None:
        raise GeerosInputError(tr("give --q or --Q, not both", "donnez --q ou --Q, pas les deux"))
    Q: Any = None
    if args.q is not None:
        Q = _parse_named(args.q, "--q")
    elif args.Q_diag is not None:
        Q = _parse_floats(args.Q_diag, "--Q")
    R: Any = None
    if args.r is not None:
        R = _parse_named(args.r, "--r") if "=" in args.r else _parse_floats(args.r, "--r")
    d = design.lqr(params, Q=Q, R=R, dt=args.dt, method=args.method)
    return _emit(d, args)


def _run_place(args: argparse.Namespace) -> int:
    from geeros.control import design

    params = params_from_args(args)
    pb = _parse_complex(args.poles_b, "--poles-b") if args.poles_b is not None else None
    py = _parse_complex(args.poles_y, "--poles-y") if args.poles_y is not None else None
    d = design.place(params, pb, py, dt=args.dt, domain=args.domain)
    return _emit(d, args)


def _run_stock(args: argparse.Namespace) -> int:
    from geeros.control import design

    params = params_from_args(args)
    return _emit(design.stock_design(params, dt=args.dt), args)


def simulated_loop(d: design.Design, ideal_sensors: bool = False) -> DigitalLoop:
    """The design's gains in the loop the simulator runs (its default configuration)."""
    from geeros.sim.engine import SimConfig
    from geeros.sim.loop import digital_loop
    from geeros.sim.sensors import SensorConfig

    sensors = SensorConfig(ideal=True) if ideal_sensors else SensorConfig()
    config = SimConfig(params=d.params, control_dt=d.dt, sensors=sensors)
    return digital_loop(config, gains=d.pi_form())


def _emit(d: design.Design, args: argparse.Namespace) -> int:
    loop = simulated_loop(d, args.ideal_sensors)
    if args.format == "json":
        out = d.to_dict()
        out["simulated_loop"] = {"ideal_sensors": bool(args.ideal_sensors), **loop.to_dict()}
        print(json_text(out))
    else:
        print(format_design(d, loop), end="")
    return 0


def _parse_floats(text: str, option: str) -> list[float]:
    try:
        return [float(item) for item in text.replace(";", ",").split(",") if item.strip()]
    except ValueError:
        raise GeerosInputError(
            tr(
                f"{option} expects numbers separated by commas, got {text!r}",
                f"{option} attend des nombres séparés par des virgules, reçu {text!r}",
            )
        ) from None


def _parse_named(text: str, option: str) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            out[name.strip()] = float(value)
        except ValueError:
            raise GeerosInputError(
                tr(
                    f"{option} expects NAME=VALUE pairs separated by commas, got {item!r}",
                    f"{option} attend des paires NOM=VALEUR séparées par des virgules, "
                    f"reçu {item!r}",
                )
            ) from None
    return out


def _parse_complex(text: str, option: str) -> list[complex]:
    try:
        return [
            complex(item.strip().replace(" ", "").replace("i", "j"))
            for item in text.split(",")
            if item.strip()
        ]
    except ValueError:
        raise GeerosInputError(
            tr(
                f"{option} expects numbers such as -10+10j separated by commas, got {text!r}",
                f"{option} attend des nombres tels que -10+10j séparés par des virgules, "
                f"reçu {text!r}",
            )
        ) from None


def _c(p: complex, digits: int = 4) -> str:
    if abs(p.imag) < 1e-12:
        return f"{p.real:.{digits}g}"
    return f"{p.real:.{digits}g} {'+' if p.imag > 0 else '-'} {abs(p.imag):.{digits}g}j"


def _vec(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.5g}" for x in v) + "]"


def _num(x: float, fmt: str = ".3g") -> str:
    return format(x, fmt) if math.isfinite(x) else tr("none", "aucune")


def _method(method: str) -> str:
    return tr("continuous", "continu") if method == "continuous" else tr("discrete", "discret")


def _range(lo: float, hi: float) -> str:
    if not math.isfinite(lo):
        return tr("unstable as it is", "instable tel quel")
    if lo == 0.0 and hi == math.inf:
        return tr("no effect (its gain is 0)", "sans effet (son gain est nul)")
    top = f"{hi:.3f}" if math.isfinite(hi) else tr("> 100", "> 100")
    return f"({lo:.3f}, {top})"


def _loop_lines(loop: DigitalLoop) -> list[str]:
    """The simulated digital loop: poles with damping, margins, multipliers' ranges."""
    sc = loop.sensors
    what = (
        tr("ideal sensors", "capteurs idéaux")
        if sc.ideal
        else tr(
            "motor-shaft encoders (wheel relative to the body) counted on the A-Star's clock, "
            "the 100 ms speed window, the IMU's 5 Hz filter at 1 kHz with 200 Hz registers "
            "and the accelerometer's view of the body's acceleration",
            "codeurs sur l'arbre moteur (roue relative au corps) comptés à l'horloge de "
            "l'A-Star, fenêtre de vitesse de 100 ms, filtre à 5 Hz de l'IMU à 1 kHz avec "
            "registres à 200 Hz et accélération du corps vue par l'accéléromètre",
        )
    )
    lines = [
        tr(
            f"The loop as the simulator runs it (linearised, dt = {loop.dt:g} s): {what}, "
            "the complementary filter and the program's PI law",
            f"La boucle telle que le simulateur l'exécute (linéarisée, dt = {loop.dt:g} s) : "
            f"{what}, le filtre complémentaire et la loi PI du programme",
        )
    ]
    header = tr("loop", "boucle")
    lines.append(f"  {header:9s} {'s (rad/s)':>22s}   {tr('damping', 'amortissement'):>13s}   z")
    z, lab = loop.eigen()
    hidden = 0
    for zi, li in zip(z, lab, strict=True):
        if abs(zi) < 0.05 or np.log(abs(zi)) / loop.dt < -30.0 or zi.imag < -1e-12:
            hidden += int(not zi.imag < -1e-12)
            continue
        s = complex(np.log(complex(zi))) / loop.dt
        damping = -s.real / abs(s) if abs(s) > 0 else 0.0  # a pole at s = 0: no damping
        name = tr("balance", "équilibre") if li == "balance" else tr("yaw", "lacet")
        conj = " (+-)" if abs(zi.imag) > 1e-12 else ""
        lines.append(f"  {name:9s} {_c(s) + conj:>22s}   {damping:13.3f}   {_c(complex(zi), 5)}")
    lines.append(
        tr(
            f"  and {hidden} faster poles or pairs (Re s < -30 rad/s: the speed window's "
            "delay chain)",
            f"  et {hidden} pôles ou paires plus rapides (Re s < -30 rad/s : chaîne de retard "
            "de la fenêtre de vitesse)",
        )
    )
    if not loop.stable:
        lines.append(
            tr(
                "  WARNING: the simulated loop is unstable with these gains",
                "  ATTENTION : la boucle simulée est instable avec ces gains",
            )
        )
    lines.append(tr("  Margins, loop broken at the plant input:",
                    "  Marges, boucle ouverte à l'entrée du système :"))  # fmt: skip
    for key in ("V_x", "V_psi"):
        m = loop.margins(key)
        hi = f"{m.gain_high:.3g}" if math.isfinite(m.gain_high) else "inf"
        lines.append(
            "    "
            + tr(
                f"{key:6s} stable for a gain factor in ({m.gain_low:.3g}, {hi}), phase margin "
                f"{_num(m.phase_margin_deg, '.1f')} deg at {_num(m.crossover)} rad/s, "
                f"stability margin {_num(m.stability_margin)}",
                f"{key:6s} stable pour un facteur de gain dans ({m.gain_low:.3g}, {hi}), marge "
                f"de phase {_num(m.phase_margin_deg, '.1f')} deg à {_num(m.crossover)} rad/s, "
                f"marge de stabilité {_num(m.stability_margin)}",
            )
        )
    lines.append(
        tr(
            "  Stable range of each remote multiplier, the others at their value:",
            "  Plage stable de chaque multiplicateur distant, les autres à leur valeur :",
        )
    )
    from geeros.sim.loop import MULTIPLIER_NAMES

    for name in MULTIPLIER_NAMES:
        lines.append(f"    {name:6s} {_range(*loop.stable_range(name))}")
    return lines


def format_design(d: design.Design, loop: DigitalLoop | None = None) -> str:
    """The design as text in the current language: gains, poles, margins, PI form, snippet,
    and the loop as the simulator runs it (``loop``, default :func:`simulated_loop`)."""
    from geeros.control import design

    if loop is None:
        loop = simulated_loop(d)
    title = {
        "lqr": tr("LQR design", "Synthèse LQR"),
        "place": tr("Pole placement", "Placement de pôles"),
        "stock": tr("Stock controller (Geeros.py)", "Correcteur d'origine (Geeros.py)"),
    }[d.kind]
    lines = [
        f"{title} ({_method(d.method)}, dt = {d.dt:g} s, "
        f"{tr('parameters:', 'paramètres :')} {d.params.name})",
        "",
    ]
    if d.weights is not None:
        lines.append(tr("Weights", "Pondérations"))
        lines.append(
            f"  Q = diag{_vec(np.diag(d.weights['Q']))}  [{', '.join(design.DESIGN_STATES)}]"
        )
        lines.append(
            f"  R = diag{_vec(np.diag(d.weights['R']))}  [{', '.join(design.DESIGN_INPUTS)}]"
        )
        lines.append("")
    lines.append(
        tr("Gains (V_x = -K_b z_b, V_psi = -K_y z_y)", "Gains (V_x = -K_b z_b, V_psi = -K_y z_y)")
    )
    lines.append(f"  K_b [{', '.join(design.BALANCE_STATES)}] = {_vec(d.K_b)}")
    lines.append(f"  K_y [{', '.join(design.YAW_STATES)}] = {_vec(d.K_y)}")
    lines.append("")
    lines.append(
        tr(
            "Closed-loop poles (the design's model: state feedback, ideal sensors)",
            "Pôles en boucle fermée (modèle de synthèse : retour d'état, capteurs idéaux)",
        )
    )
    header = f"  {'':10s} {tr('continuous s (rad/s)', 'continu s (rad/s)'):>24s}   "
    header += tr(f"discrete z (dt = {d.dt:g} s)", f"discret z (dt = {d.dt:g} s)")
    lines.append(header)
    for k in range(6):
        label = (tr("balance", "équilibre") if k < 4 else tr("yaw", "lacet")) if k in (0, 4) else ""
        lines.append(
            f"  {label:10s} {_c(d.poles_continuous[k]):>24s}   {_c(d.poles_discrete[k], 6)}"
        )
    lines.append(
        tr(
            "  positions x_m, y_m, psi, theta_m: free modes at s = 0 (z = 1), not fed back",
            "  positions x_m, y_m, psi, theta_m : modes libres en s = 0 (z = 1), non bouclés",
        )
    )
    if d.requested_poles is not None:
        lines.append(
            f"  {tr('requested', 'demandés')}{tr(':', ' :')} "
            + ", ".join(_c(p) for p in d.requested_poles)
        )
    if not d.stable:
        lines.append(
            tr(
                "  WARNING: the sampled closed loop is unstable at this dt",
                "  ATTENTION : la boucle fermée échantillonnée est instable à ce dt",
            )
        )
    lines.append("")
    domain = tr("continuous", "continu") if d.method == "continuous" else tr("discrete", "discret")
    lines.append(
        tr(
            f"Margins (the design's model, loop broken at the plant input, {domain})",
            f"Marges (modèle de synthèse, boucle ouverte à l'entrée du système, {domain})",
        )
    )
    for m in d.margins.values():
        gm = _num(m.gain_margin)
        if math.isfinite(m.gain_margin):
            gm += f" ({m.gain_margin_db:+.1f} dB"
            if m.gain_margin < 1:
                gm += tr(", lower margin", ", marge basse")
            gm += ")"
        lines.append(
            f"  {m.loop:6s} "
            + tr(
                f"gain margin {gm}, phase margin {_num(m.phase_margin_deg, '.1f')} deg at "
                f"{_num(m.gain_crossover)} rad/s, stability margin {_num(m.stability_margin)}",
                f"marge de gain {gm}, marge de phase {_num(m.phase_margin_deg, '.1f')} deg à "
                f"{_num(m.gain_crossover)} rad/s, marge de stabilité {_num(m.stability_margin)}",
            )
        )
    lines.append("")
    lines.extend(_loop_lines(loop))
    lines.append("")
    lines.append(
        tr(
            "In the program's PI form, to paste into Geeros.py:",
            "Sous la forme PI du programme, à coller dans Geeros.py :",
        )
    )
    lines.extend("  " + line for line in d.program_snippet().splitlines())
    return "\n".join(lines) + "\n"
