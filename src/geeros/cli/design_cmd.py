"""``geeros design lqr|place|stock``: gains, closed-loop poles, margins and the PI form."""

from __future__ import annotations

import argparse
import json
import math
import re
from typing import Any

import numpy as np

from geeros.cli.common import add_param_options, params_from_args
from geeros.control import design
from geeros.errors import GeerosInputError
from geeros.i18n import tr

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


def _run_lqr(args: argparse.Namespace) -> int:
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
    return _emit(d, args.format)


def _run_place(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    pb = _parse_complex(args.poles_b, "--poles-b") if args.poles_b is not None else None
    py = _parse_complex(args.poles_y, "--poles-y") if args.poles_y is not None else None
    d = design.place(params, pb, py, dt=args.dt, domain=args.domain)
    return _emit(d, args.format)


def _run_stock(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    return _emit(design.stock_design(params, dt=args.dt), args.format)


def _emit(d: design.Design, fmt: str) -> int:
    if fmt == "json":
        print(json.dumps(d.to_dict(), indent=2))
    else:
        print(format_design(d), end="")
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


def format_design(d: design.Design) -> str:
    """The design as text in the current language: gains, poles, margins, PI form, snippet."""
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
    lines.append(tr("Closed-loop poles", "Pôles en boucle fermée"))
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
            f"Margins (loop broken at the plant input, {domain})",
            f"Marges (boucle ouverte à l'entrée du système, {domain})",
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
    lines.append(
        tr(
            f"Balance poles as the program runs it: complementary filter (tau = 1 s) fed by "
            f"the accelerometer, which also feels the body's acceleration (IMU at "
            f"h = {d.params.a:g} m)",
            f"Pôles d'équilibre tels que le programme les obtient : filtre complémentaire "
            f"(tau = 1 s) alimenté par l'accéléromètre, qui ressent aussi l'accélération du "
            f"corps (IMU à h = {d.params.a:g} m)",
        )
    )
    for z in d.estimator_poles():
        # s = ln(z) / dt; a pole at z = 0 (a pure one-period delay) has no s image.
        s_text = _c(complex(np.log(complex(z))) / d.dt) + " rad/s" if abs(z) > 1e-12 else "-"
        lines.append(f"  z = {_c(complex(z), 6):>24s}   s = {s_text}")
    lines.append("")
    lines.append(
        tr(
            "In the program's PI form, to paste into Geeros.py:",
            "Sous la forme PI du programme, à coller dans Geeros.py :",
        )
    )
    lines.extend("  " + line for line in d.program_snippet().splitlines())
    return "\n".join(lines) + "\n"
