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
from geeros.i18n import _t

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
        help=_t("design the balance and yaw controllers (LQR, pole placement)"),
        description=_t(
            "Gains designed on the true linearisation, with integral action on speed and yaw "
            "rate, and their rewriting in the robot program's PI form."
        ),
    )
    kinds = p.add_subparsers(dest="design_kind", metavar="KIND", parser_class=type(p))
    lqr_p = kinds.add_parser("lqr", help=_t("linear-quadratic regulator"))
    _common(lqr_p)
    lqr_p.add_argument(
        "--q",
        metavar="NAME=W,...",
        help=_t(
            "state weights by name (theta, v_m, omega, eta_v, xi, eta_xi); others keep Bryson's "
            "defaults"
        ),
    )
    lqr_p.add_argument(
        "--Q",
        metavar="W1,...,W6",
        dest="Q_diag",
        help=_t("the 6 diagonal state weights, in the order above"),
    )
    lqr_p.add_argument(
        "--r",
        metavar="V_x=W,V_psi=W or W1,W2",
        help=_t("input weights (1/V^2)"),
    )
    lqr_p.add_argument(
        "--method",
        choices=("discrete", "continuous"),
        default="discrete",
        help=_t("discrete: on the ZOH model at dt; continuous: then run at dt"),
    )
    lqr_p.set_defaults(func=_run_lqr)

    place_p = kinds.add_parser("place", help=_t("pole placement"))
    _common(place_p)
    place_p.add_argument(
        "--poles-b",
        metavar="P1,P2,P3,P4",
        help=_t('4 balance poles, e.g. "-10+10j,-10-10j,-2,-3"'),
    )
    place_p.add_argument(
        "--poles-y",
        metavar="P1,P2",
        help=_t('2 yaw poles, e.g. "-5,-6"'),
    )
    place_p.add_argument(
        "--domain",
        choices=("continuous", "discrete"),
        default="continuous",
        help=_t("poles given in s (continuous) or z (discrete)"),
    )
    place_p.set_defaults(func=_run_place)

    stock_p = kinds.add_parser(
        "stock",
        help=_t("the robot program's own gains"),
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
    p.add_argument("--dt", type=float, default=0.01, help=_t("control period (s)"))
    p.add_argument(
        "--format",
        choices=("text", "json"),
        default="text",
        help=_t("output format"),
    )
    p.add_argument(
        "--ideal-sensors",
        action="store_true",
        help=_t(
            "analyse the simulated loop with ideal sensors (default: the realistic ones the "
            "simulator runs: motor-shaft encoders, 100 ms speed window, IMU filter)"
        ),
    )


def _run_lqr(args: argparse.Namespace) -> int:
    from geeros.control import design

    params = params_from_args(args)
    if args.q is not None and args.Q_diag is not None:
        raise GeerosInputError(_t("give --q or --Q, not both"))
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
            _t(
                "{option} expects numbers separated by commas, got {text!r}",
                option=option,
                text=text,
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
                _t(
                    "{option} expects NAME=VALUE pairs separated by commas, got {item!r}",
                    option=option,
                    item=item,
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
            _t(
                "{option} expects numbers such as -10+10j separated by commas, got {text!r}",
                option=option,
                text=text,
            )
        ) from None


def _c(p: complex, digits: int = 4) -> str:
    if abs(p.imag) < 1e-12:
        return f"{p.real:.{digits}g}"
    return f"{p.real:.{digits}g} {'+' if p.imag > 0 else '-'} {abs(p.imag):.{digits}g}j"


def _vec(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.5g}" for x in v) + "]"


def _num(x: float, fmt: str = ".3g") -> str:
    return format(x, fmt) if math.isfinite(x) else _t("none")


def _method(method: str) -> str:
    return _t("continuous") if method == "continuous" else _t("discrete")


def _range(lo: float, hi: float) -> str:
    if not math.isfinite(lo):
        return _t("unstable as it is")
    if lo == 0.0 and hi == math.inf:
        return _t("no effect (its gain is 0)")
    top = f"{hi:.3f}" if math.isfinite(hi) else _t("> 100")
    return f"({lo:.3f}, {top})"


def _loop_lines(loop: DigitalLoop) -> list[str]:
    """The simulated digital loop: poles with damping, margins, multipliers' ranges."""
    sc = loop.sensors
    what = (
        _t("ideal sensors")
        if sc.ideal
        else _t(
            "motor-shaft encoders (wheel relative to the body) counted on the A-Star's clock, "
            "the 100 ms speed window, the IMU's 5 Hz filter at 1 kHz with 200 Hz registers and "
            "the accelerometer's view of the body's acceleration"
        )
    )
    lines = [
        _t(
            "The loop as the simulator runs it (linearised, dt = {dt:g} s): {what}, the "
            "complementary filter and the program's PI law",
            dt=loop.dt,
            what=what,
        )
    ]
    header = _t("loop")
    lines.append(f"  {header:9s} {'s (rad/s)':>22s}   {_t('damping'):>13s}   z")
    z, lab = loop.eigen()
    hidden = 0
    for zi, li in zip(z, lab, strict=True):
        if abs(zi) < 0.05 or np.log(abs(zi)) / loop.dt < -30.0 or zi.imag < -1e-12:
            hidden += int(not zi.imag < -1e-12)
            continue
        s = complex(np.log(complex(zi))) / loop.dt
        damping = -s.real / abs(s) if abs(s) > 0 else 0.0  # a pole at s = 0: no damping
        name = _t("balance") if li == "balance" else _t("yaw")
        conj = " (+-)" if abs(zi.imag) > 1e-12 else ""
        lines.append(f"  {name:9s} {_c(s) + conj:>22s}   {damping:13.3f}   {_c(complex(zi), 5)}")
    lines.append(
        _t(
            "  and {hidden} faster poles or pairs (Re s < -30 rad/s: the speed window's delay "
            "chain)",
            hidden=hidden,
        )
    )
    if not loop.stable:
        lines.append(_t("  WARNING: the simulated loop is unstable with these gains"))
    lines.append(_t("  Margins, loop broken at the plant input:"))  # fmt: skip
    for key in ("V_x", "V_psi"):
        m = loop.margins(key)
        hi = f"{m.gain_high:.3g}" if math.isfinite(m.gain_high) else "inf"
        lines.append(
            "    "
            + _t(
                "{key:6s} stable for a gain factor in ({gain_low:.3g}, {hi}), phase margin "
                "{phase_margin_deg} deg at {crossover} rad/s, stability margin {stability_margin}",
                key=key,
                gain_low=m.gain_low,
                hi=hi,
                phase_margin_deg=_num(m.phase_margin_deg, ".1f"),
                crossover=_num(m.crossover),
                stability_margin=_num(m.stability_margin),
            )
        )
    lines.append(_t("  Stable range of each remote multiplier, the others at their value:"))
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
        "lqr": _t("LQR design"),
        "place": _t("Pole placement"),
        "stock": _t("Stock controller (Geeros.py)"),
    }[d.kind]
    lines = [
        f"{title} ({_method(d.method)}, dt = {d.dt:g} s, {_t('parameters:')} {d.params.name})",
        "",
    ]
    if d.weights is not None:
        lines.append(_t("Weights"))
        lines.append(
            f"  Q = diag{_vec(np.diag(d.weights['Q']))}  [{', '.join(design.DESIGN_STATES)}]"
        )
        lines.append(
            f"  R = diag{_vec(np.diag(d.weights['R']))}  [{', '.join(design.DESIGN_INPUTS)}]"
        )
        lines.append("")
    lines.append(_t("Gains (V_x = -K_b z_b, V_psi = -K_y z_y)"))
    lines.append(f"  K_b [{', '.join(design.BALANCE_STATES)}] = {_vec(d.K_b)}")
    lines.append(f"  K_y [{', '.join(design.YAW_STATES)}] = {_vec(d.K_y)}")
    lines.append("")
    lines.append(_t("Closed-loop poles (the design's model: state feedback, ideal sensors)"))
    header = f"  {'':10s} {_t('continuous s (rad/s)'):>24s}   "
    header += _t("discrete z (dt = {dt:g} s)", dt=d.dt)
    lines.append(header)
    for k in range(6):
        label = (_t("balance") if k < 4 else _t("yaw")) if k in (0, 4) else ""
        lines.append(
            f"  {label:10s} {_c(d.poles_continuous[k]):>24s}   {_c(d.poles_discrete[k], 6)}"
        )
    lines.append(
        _t("  positions x_m, y_m, psi, theta_m: free modes at s = 0 (z = 1), not fed back")
    )
    if d.requested_poles is not None:
        lines.append(f"  {_t('requested')}{_t(':')} " + ", ".join(_c(p) for p in d.requested_poles))
    if not d.stable:
        lines.append(_t("  WARNING: the sampled closed loop is unstable at this dt"))
    lines.append("")
    domain = _t("continuous") if d.method == "continuous" else _t("discrete")
    lines.append(
        _t("Margins (the design's model, loop broken at the plant input, {domain})", domain=domain)
    )
    for m in d.margins.values():
        gm = _num(m.gain_margin)
        if math.isfinite(m.gain_margin):
            gm += f" ({m.gain_margin_db:+.1f} dB"
            if m.gain_margin < 1:
                gm += _t(", lower margin")
            gm += ")"
        lines.append(
            f"  {m.loop:6s} "
            + _t(
                "gain margin {gm}, phase margin {phase_margin_deg} deg at {gain_crossover} "
                "rad/s, stability margin {stability_margin}",
                gm=gm,
                phase_margin_deg=_num(m.phase_margin_deg, ".1f"),
                gain_crossover=_num(m.gain_crossover),
                stability_margin=_num(m.stability_margin),
            )
        )
    lines.append("")
    lines.extend(_loop_lines(loop))
    lines.append("")
    lines.append(_t("In the program's PI form, to paste into Geeros.py:"))
    lines.extend("  " + line for line in d.program_snippet().splitlines())
    return "\n".join(lines) + "\n"
