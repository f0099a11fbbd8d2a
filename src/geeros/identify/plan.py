"""Which lab program to run on the robot, with which signal and for how long, per parameter.

>>> print(plan_text(["K"], lang="en").splitlines()[0])
Identification plan for: K
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from geeros.errors import GeerosInputError
from geeros.i18n import LazyText, _lt, _t


@dataclass(frozen=True)
class Step:
    """One recording to make: program, dashboard, what to send, duration, what it reveals."""

    key: str
    program: str
    dashboard: str
    signal: LazyText
    duration_s: float
    reveals: tuple[str, ...]


STEPS: tuple[Step, ...] = (
    Step(
        "stand",
        "CommandeEnTension2.py",
        "Geeros_4_CommandeMoteursEnTension_Reseau",
        _lt(
            "robot held, wheels free; motors 'both' (2), square, offset 0 V, amplitude 4 V, "
            "frequency 0.5 Hz; then again with amplitude -3 V, 0.7 Hz (steps below 1 V show the "
            "friction the twin does not model)"
        ),
        20.0,
        ("K", "d", "J_m"),
    ),
    Step(
        "balance",
        "Geeros.py",
        "Geeros_4_Reseau",
        _lt(
            "robot balancing still for 5 s after the start (the twin settles on it), then speed "
            "set-point steps +20, 0, -20, 0 cm/s, 3 s each (joypad, or the Python API), gain "
            "multipliers at 1 (or give them with --multipliers)"
        ),
        20.0,
        ("J_theta", "a", "gyro_bias", "accel_offset", "J_m"),
    ),
    Step(
        "yaw",
        "Geeros.py",
        "Geeros_4_Reseau",
        _lt(
            "robot balancing still for 5 s, then yaw-rate set-point steps +45, 0, -45, 0 deg/s, "
            "3 s each (weak: the motors' reflected inertia hides J_psi; see the report)"
        ),
        20.0,
        ("J_psi",),
    ),
)

#: Parameters no lab log reveals, and how to get them instead (catalogue messages).
ELSEWHERE: dict[str, LazyText] = {
    "R_m": _lt("ohmmeter across a motor's terminals, rotor blocked; --set R_m=..."),
    "K_t": _lt("needs the motor current (ammeter in series on the stand); else fit K"),
    "K_b": (_lt("needs the motor current; else fit K")),
    "M": _lt("kitchen scale, robot without its wheels; --set M=..."),
    "W": _lt("ruler, centre to centre of the tyres; --set W=..."),
    "R": (_lt("calliper on the tyre; --set R=...")),
    "m": (_lt("scale, one wheel")),
    "J_W": (_lt("m R^2 / 2 from the wheel's mass and radius")),
}


def plan(names: Sequence[str], lang: str | None = None) -> tuple[list[Step], dict[str, str]]:
    """The recordings that reveal ``names``, and what the others need instead.

    Raises
    ------
    GeerosInputError
        For a name no recording and no measurement reveals.
    """
    from geeros.identify.fit import fittable

    steps: list[Step] = []
    other: dict[str, str] = {}
    for n in names:
        if n not in fittable():
            raise GeerosInputError(
                _t(
                    "--plan: unknown parameter {n!r}; known: {value}",
                    n=n,
                    value=", ".join(fittable()),
                )
            )
        found = [s for s in STEPS if n in s.reveals]
        for s in found:
            if s not in steps:
                steps.append(s)
        if not found:
            default = _lt("not revealed by the lab programs; set it with --set")
            other[n] = ELSEWHERE.get(n, default).text(lang)
    return steps, other


def plan_text(names: Sequence[str], lang: str | None = None) -> str:
    """The plan as text for the terminal, in the current language (or ``lang``)."""
    steps, other = plan(names, lang)
    lines = [_t("Identification plan for: ", lang) + ", ".join(names)]
    for k, s in enumerate(steps, start=1):
        lines += [
            f"{k}. {s.program} ({_t('dashboard', lang)} {s.dashboard}), "
            f"{_t('about', lang)} {s.duration_s:g} s:",
            f"   {s.signal.text(lang)}",
            "   " + _t("reveals: ", lang) + ", ".join(r for r in s.reveals if r in names),
            "   "
            + _t(
                "save the Results widget (savefile.csv), then: geeros identify savefile.csv "
                "--experiment {key}",
                lang,
                key=s.key,
            ),
        ]
    for n, how in other.items():
        lines.append(f"- {n}: {how}")
    return "\n".join(lines) + "\n"
