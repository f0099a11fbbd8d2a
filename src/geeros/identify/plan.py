"""Which lab program to run on the robot, with which signal and for how long, per parameter.

>>> print(plan_text(["K"], lang="en").splitlines()[0])
Identification plan for: K
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from geeros.errors import GeerosInputError
from geeros.i18n import _t, tr


@dataclass(frozen=True)
class Step:
    """One recording to make: program, dashboard, what to send, duration, what it reveals."""

    key: str
    program: str
    dashboard: str
    signal_en: str
    signal_fr: str
    duration_s: float
    reveals: tuple[str, ...]


STEPS: tuple[Step, ...] = (
    Step(
        "stand",
        "CommandeEnTension2.py",
        "Geeros_4_CommandeMoteursEnTension_Reseau",
        "robot held, wheels free; motors 'both' (2), square, offset 0 V, amplitude 4 V, "
        "frequency 0.5 Hz; then again with amplitude -3 V, 0.7 Hz (steps below 1 V show "
        "the friction the twin does not model)",
        "robot tenu, roues libres ; moteurs « les deux » (2), créneau, offset 0 V, amplitude "
        "4 V, fréquence 0,5 Hz ; puis amplitude -3 V, 0,7 Hz (sous 1 V le frottement sec, "
        "que le jumeau ne modélise pas, domine)",
        20.0,
        ("K", "d", "J_m"),
    ),
    Step(
        "balance",
        "Geeros.py",
        "Geeros_4_Reseau",
        "robot balancing still for 5 s after the start (the twin settles on it), then "
        "speed set-point steps +20, 0, -20, 0 cm/s, 3 s each (joypad, or the Python API), "
        "gain multipliers at 1 (or give them with --multipliers)",
        "robot en équilibre immobile 5 s après le départ (le jumeau s'y cale), puis échelons "
        "de consigne de vitesse +20, 0, -20, 0 cm/s, 3 s chacun (joystick ou API Python), "
        "multiplicateurs de gains à 1 (ou donnez-les avec --multipliers)",
        20.0,
        ("J_theta", "a", "gyro_bias", "accel_offset", "J_m"),
    ),
    Step(
        "yaw",
        "Geeros.py",
        "Geeros_4_Reseau",
        "robot balancing still for 5 s, then yaw-rate set-point steps +45, 0, -45, 0 deg/s, "
        "3 s each (weak: the motors' reflected inertia hides J_psi; see the report)",
        "robot en équilibre immobile 5 s, puis échelons de consigne de lacet +45, 0, -45, "
        "0 deg/s, 3 s chacun (faible : l'inertie ramenée des moteurs masque J_psi ; voir le "
        "rapport)",
        20.0,
        ("J_psi",),
    ),
)

#: Parameters no lab log reveals, and how to get them instead (English, French).
ELSEWHERE: dict[str, tuple[str, str]] = {
    "R_m": (
        "ohmmeter across a motor's terminals, rotor blocked; --set R_m=...",
        "ohmmètre aux bornes d'un moteur, rotor bloqué ; --set R_m=...",
    ),
    "K_t": (
        "needs the motor current (ammeter in series on the stand); else fit K",
        "demande le courant moteur (ampèremètre en série sur cale) ; sinon identifiez K",
    ),
    "K_b": ("needs the motor current; else fit K", "demande le courant moteur ; sinon K"),
    "M": (
        "kitchen scale, robot without its wheels; --set M=...",
        "balance de cuisine, robot sans ses roues ; --set M=...",
    ),
    "W": (
        "ruler, centre to centre of the tyres; --set W=...",
        "règle, du milieu d'un pneu à l'autre ; --set W=...",
    ),
    "R": ("calliper on the tyre; --set R=...", "pied à coulisse sur le pneu ; --set R=..."),
    "m": ("scale, one wheel", "balance, une roue"),
    "J_W": ("m R^2 / 2 from the wheel's mass and radius", "m R^2 / 2 depuis la masse et le rayon"),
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
            en, fr = ELSEWHERE.get(
                n,
                (
                    "not revealed by the lab programs; set it with --set",
                    "pas révélé par les programmes ; fixez-le avec --set",
                ),
            )
            other[n] = tr(en, fr, lang)
    return steps, other


def plan_text(names: Sequence[str], lang: str | None = None) -> str:
    """The plan as text for the terminal, in the current language (or ``lang``)."""
    steps, other = plan(names, lang)
    lines = [_t("Identification plan for: ", lang) + ", ".join(names)]
    for k, s in enumerate(steps, start=1):
        lines += [
            f"{k}. {s.program} ({_t('dashboard', lang)} {s.dashboard}), "
            f"{_t('about', lang)} {s.duration_s:g} s:",
            f"   {tr(s.signal_en, s.signal_fr, lang)}",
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
