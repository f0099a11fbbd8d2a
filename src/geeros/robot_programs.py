"""The robot's lab programs: what each one sends and accepts on ``/ws``, and its dashboard.

The facts of ``shared/reference/lab-programs.md`` (the maker's CommandeEnTension2.py,
AsservissementVitesse2.py, GeerosAvecBoules.py, AsservissementAngle.py, and Geeros.py in
``geeros-robot.md``), written once: the program's name on the twin, its physical set-up, its
send period, every key it sends (with its decimals), every key it accepts (with its
parsing), and the controls of the maker's MyViz dashboard (ranges, steps, initial values),
which the cockpit offers. :mod:`geeros.server.programs` runs the programs from these
tables; ``python -m geeros.robot`` writes them into ``web/src/programs.generated.ts`` for
the cockpit, so Python and TypeScript read one definition.

>>> PROGRAMS["tension"].maker
'CommandeEnTension2.py'
>>> [k.key for k in PROGRAMS["tension"].sent]
['Temps', 'Consigne', 'omegaDroit', 'omegaGauche', 'TensionAlim']
>>> sorted(foreign_keys("geeros", {"typeSignal": 1, "vref": 3, "zz": 0}))
['typeSignal']
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Final, Literal

from geeros.robot import MULTIPLIER_KEYS

Parse = Literal["int", "float"]
Setup = Literal["stand", "casters", "balancing"]


@dataclass(frozen=True)
class SentKey:
    """One key of the program's message: name, decimals of its ``"%.Nf"`` string, unit."""

    key: str
    decimals: int
    unit: str


@dataclass(frozen=True)
class AcceptedKey:
    """One key the program reads: Python's ``int()`` or ``float()``, and its unit."""

    key: str
    parse: Parse
    unit: str


@dataclass(frozen=True)
class Control:
    """One control of the maker's dashboard (a slider, or a select when ``options``).

    ``options``: ``(value, English label, French label)`` triples.
    """

    key: str
    label_en: str
    label_fr: str
    low: float
    high: float
    step: float
    initial: float
    options: tuple[tuple[int, str, str], ...] = ()


@dataclass(frozen=True)
class Plot:
    """One plot of the dashboard: title and the sent keys drawn."""

    title_en: str
    title_fr: str
    keys: tuple[str, ...]


@dataclass(frozen=True)
class LabProgram:
    """One program of the robot as the twin runs it.

    Attributes
    ----------
    name : str
        Name on the twin (``geeros serve --program NAME``).
    maker : str
        The maker's file.
    setup : str
        ``stand`` (wheels free, body held), ``casters`` (ball casters, pitch held, on the
        floor), ``balancing``.
    summary_en, summary_fr : str
        One line for ``geeros serve --help`` and the cockpit.
    send_period_s : float
        Period of the program's ``/ws`` messages, s.
    startup_wait_s : float
        The control thread's wait after launch (commands inactive), s.
    sent, accepted : tuple
        The keys sent (in the program's order) and read (in its reading order).
    controls : tuple of Control
        The dashboard's controls (the cockpit's own for ``geeros``: joystick, gains).
    dashboard_period_s : float
        How often the dashboard sends its controls, s.
    plots : tuple of Plot
        The dashboard's plots.
    """

    name: str
    maker: str
    setup: Setup
    summary_en: str
    summary_fr: str
    send_period_s: float
    startup_wait_s: float
    sent: tuple[SentKey, ...]
    accepted: tuple[AcceptedKey, ...]
    controls: tuple[Control, ...]
    dashboard_period_s: float
    plots: tuple[Plot, ...]

    @property
    def accepted_keys(self) -> tuple[str, ...]:
        """The names of the keys read."""
        return tuple(a.key for a in self.accepted)

    @property
    def summary(self) -> str:
        """The one-line summary in the current language (data, like the parameter table's
        meanings: the catalogue holds the messages, this table its own two columns)."""
        from geeros.i18n import language

        return self.summary_fr if language() == "fr" else self.summary_en


def _sent(*items: tuple[str, int, str]) -> tuple[SentKey, ...]:
    return tuple(SentKey(*i) for i in items)


def _acc(*items: tuple[str, Parse, str]) -> tuple[AcceptedKey, ...]:
    return tuple(AcceptedKey(*i) for i in items)


#: Keys MyViz adds to every message (its checksum field), accepted without a log line.
SILENT_KEYS: Final = ("_crc",)

_SIGNAL_KEYS = _acc(("typeSignal", "int", "0 square, else sine"), ("offset", "float", "V"),
                    ("amplitude", "float", "V"), ("frequence", "float", "Hz"),
                    ("moteurint", "int", "0 right, 1 left, 2 both, else none"))  # fmt: skip
_MOTOR = Control("moteurint", "Motor", "Moteur", 0, 3, 1, 0,
                 ((0, "right", "droit"), (1, "left", "gauche"), (2, "both", "les deux"),
                  (3, "none", "aucun")))  # fmt: skip
_SIGNAL = Control("typeSignal", "Signal", "Signal", 0, 1, 1, 0,
                  ((0, "square", "carré"), (1, "sine", "sinus")))  # fmt: skip
_SERVO = Control("servoref", "Webcam servo (deg)", "Servo webcam (deg)", 20, 70, 1, 45)
_STAND_KEYS = ("Temps", "Consigne", "omegaDroit", "omegaGauche")

_GEEROS_SENT = _sent(
    ("Temps", 2, "s"), ("commandeDroit", 2, "V"), ("commandeGauche", 2, "V"),
    ("omega", 3, "rad/s"), ("omegaDroit", 2, "rad/s"), ("omegaGauche", 2, "rad/s"),
    ("thetames", 3, "g"), ("Consigne vitesse longitudinale", 2, "m/s"),
    ("Consigne vitesse de rotation", 2, "deg/s"), ("Vitesse longitudinale", 2, "m/s"),
    ("Vitesse de rotation", 2, "deg/s"),
)  # fmt: skip

PROGRAMS: Final[dict[str, LabProgram]] = {
    "tension": LabProgram(
        "tension", "CommandeEnTension2.py", "stand",
        "open-loop voltage on the motors, wheels free (identification, Bode)",
        "tension en boucle ouverte sur les moteurs, roues libres (identification, Bode)",
        0.02, 5.0,
        _sent(("Temps", 2, "s"), ("Consigne", 2, "V"), ("omegaDroit", 2, "rad/s"),
              ("omegaGauche", 2, "rad/s"), ("TensionAlim", 2, "V")),
        _SIGNAL_KEYS,
        (_MOTOR, _SIGNAL,
         Control("offset", "Offset (V)", "Offset (V)", -6, 6, 0.1, 0),
         Control("amplitude", "Amplitude (V)", "Amplitude (V)", 0, 6, 0.1, 0),
         Control("frequence", "Frequency (Hz)", "Fréquence (Hz)", 0, 5, 0.01, 0)),
        0.1,
        (Plot("Voltage and wheel speeds", "Tension et vitesses des roues", _STAND_KEYS),),
    ),
    "vitesse": LabProgram(
        "vitesse", "AsservissementVitesse2.py", "stand",
        "wheel-speed PID tuned live, wheels free",
        "asservissement PID de la vitesse des roues, réglé en direct, roues libres",
        0.02, 5.0,
        _sent(("Temps", 2, "s"), ("Consigne", 2, "rad/s"), ("omegaDroit", 2, "rad/s"),
              ("omegaGauche", 2, "rad/s"), ("commandeDroit", 2, "V"),
              ("commandeGauche", 2, "V"), ("tensionAlim", 2, "V")),
        _SIGNAL_KEYS + _acc(("Kp", "float", "V/(rad/s)"), ("Ki", "float", "V/rad"),
                            ("Kd", "float", "V s/rad")),
        (_MOTOR, _SIGNAL,
         Control("offset", "Offset (rad/s)", "Offset (rad/s)", -10, 10, 0.1, 0),
         Control("amplitude", "Amplitude (rad/s)", "Amplitude (rad/s)", 0, 10, 0.1, 0),
         Control("frequence", "Frequency (Hz)", "Fréquence (Hz)", 0, 5, 0.01, 0),
         Control("Kp", "Kp", "Kp", 0, 2, 0.01, 0.25),
         Control("Ki", "Ki", "Ki", 0, 10, 0.01, 5),
         Control("Kd", "Kd", "Kd", 0, 0.03, 0.001, 0)),
        0.1,
        (Plot("Set-point and wheel speeds", "Consigne et vitesses des roues", _STAND_KEYS),
         Plot("Motor voltages", "Tensions des moteurs", ("commandeDroit", "commandeGauche"))),
    ),
    "geeros": LabProgram(
        "geeros", "Geeros.py", "balancing",
        "balancing, driven by speed and yaw-rate set-points (default)",
        "équilibre, piloté en vitesse et vitesse de rotation (par défaut)",
        0.1, 0.0,
        _GEEROS_SENT,
        _acc(("vref", "float", "cm/s"), ("xiref", "float", "deg/s"),
             ("servoref", "int", "deg"), *((k, "float", "1") for k in MULTIPLIER_KEYS.values())),
        (),
        0.1,
        (),
    ),
    "boules": LabProgram(
        "boules", "GeerosAvecBoules.py", "casters",
        "driving on ball casters without balancing (speed and yaw-rate PI)",
        "conduite sur billes sans équilibre (PI de vitesse et de vitesse de rotation)",
        0.1, 5.0,
        _sent(("Temps", 2, "s"), ("Consigne vitesse longitudinale", 2, "m/s"),
              ("Consigne vitesse de rotation", 2, "deg/s"), ("Vitesse longitudinale", 2, "m/s"),
              ("Vitesse de rotation", 2, "deg/s"), ("omegaDroit", 2, "rad/s"),
              ("omegaGauche", 2, "rad/s"), ("commandeDroit", 2, "V"),
              ("commandeGauche", 2, "V")),
        _acc(("vref", "float", "cm/s"), ("xiref", "float", "deg/s"), ("servoref", "int", "deg"),
             ("Kp2ref", "float", "1"), ("Ki2ref", "float", "1"), ("Kd2ref", "float", "1"),
             ("Kpxi2ref", "float", "1"), ("Kixi2ref", "float", "1"),
             ("Kdxi2ref", "float", "1")),
        (Control("vref", "Speed (cm/s)", "Vitesse (cm/s)", -50, 50, 1, 0),
         Control("xiref", "Yaw rate (deg/s, > 0 right)", "Vitesse de rotation (deg/s, > 0 droite)",
                 -180, 180, 1, 0),
         _SERVO,
         *(Control(k, k, k, 0, 2, 0.01, 1) for k in ("Kp2ref", "Ki2ref", "Kd2ref", "Kpxi2ref",
                                                     "Kixi2ref", "Kdxi2ref"))),
        0.1,
        (Plot("Speed (m/s)", "Vitesse (m/s)",
              ("Consigne vitesse longitudinale", "Vitesse longitudinale")),
         Plot("Yaw rate (deg/s)", "Vitesse de rotation (deg/s)",
              ("Consigne vitesse de rotation", "Vitesse de rotation")),
         Plot("Motor voltages", "Tensions des moteurs", ("commandeDroit", "commandeGauche"))),
    ),
    "angle": LabProgram(
        "angle", "AsservissementAngle.py", "balancing",
        "heading control while balancing (angle loop over a yaw-rate loop)",
        "asservissement du cap en équilibre (boucle d'angle sur boucle de vitesse de rotation)",
        0.1, 5.0,
        _sent(("Temps", 2, "s"), ("commandeDroit", 2, "V"), ("commandeGauche", 2, "V"),
              ("omega", 3, "rad/s"), ("omegaDroit", 2, "rad/s"), ("omegaGauche", 2, "rad/s"),
              ("thetames", 3, "g"), ("Consigne vitesse longitudinale", 2, "m/s"),
              ("Consigne vitesse de rotation", 2, "deg/s"), ("consigne_psi", 2, "deg"),
              ("Vitesse longitudinale", 2, "m/s"), ("Vitesse de rotation", 2, "deg/s"),
              ("Vitesse de rotation gyro", 2, "deg/s"), ("Angle", 2, "deg")),
        _acc(("vref", "float", "cm/s"), ("psiref", "float", "deg"), ("servoref", "int", "deg"),
             ("Kp", "float", "1/s"), ("Ki", "float", "1/s^2"), ("Kd", "float", "1"),
             ("Kpv", "float", "V s/rad"), ("Kiv", "float", "V/rad"),
             ("Kdv", "float", "V s^2/rad"), ("ximax", "float", "deg/s")),
        (Control("vref", "Forward speed (cm/s)", "Vitesse de suivi (cm/s)", 0, 50, 1, 0),
         Control("psiref", "Heading (deg)", "Cap (deg)", -180, 180, 1, 0),
         Control("Kp", "Kp (angle)", "Kp (angle)", 0, 10, 0.1, 2),
         Control("Ki", "Ki (angle)", "Ki (angle)", 0, 2, 0.1, 0),
         Control("Kd", "Kd (angle)", "Kd (angle)", 0, 0.002, 0.001, 0),
         Control("ximax", "Rate limit (deg/s)", "Limite de vitesse (deg/s)", 0, 200, 1, 100),
         Control("Kpv", "Kp (rate)", "Kp (vitesse)", 0, 2, 0.1, 0),
         Control("Kiv", "Ki (rate)", "Ki (vitesse)", 0, 5, 0.1, 2),
         Control("Kdv", "Kd (rate)", "Kd (vitesse)", 0, 0.002, 0.001, 0)),
        0.5,
        (Plot("Heading (deg)", "Cap (deg)", ("consigne_psi", "Angle")),
         Plot("Speed (m/s)", "Vitesse (m/s)",
              ("Consigne vitesse longitudinale", "Vitesse longitudinale")),
         Plot("Yaw rates (deg/s)", "Vitesses de rotation (deg/s)",
              ("Consigne vitesse de rotation", "Vitesse de rotation",
               "Vitesse de rotation gyro"))),
    ),
}  # fmt: skip

#: The program ``geeros serve`` runs without ``--program``.
DEFAULT_PROGRAM: Final = "geeros"

#: Every key some program reads.
ALL_ACCEPTED_KEYS: Final = frozenset(k for p in PROGRAMS.values() for k in p.accepted_keys)


def foreign_keys(program: str, keys: Iterable[str]) -> list[str]:
    """Keys of ``keys`` that another program reads but ``program`` does not."""
    own = set(PROGRAMS[program].accepted_keys)
    return [k for k in keys if k in ALL_ACCEPTED_KEYS and k not in own]


def unknown_keys(keys: Iterable[str]) -> list[str]:
    """Keys that no program reads (MyViz's ``_crc`` excepted)."""
    return [k for k in keys if k not in ALL_ACCEPTED_KEYS and k not in SILENT_KEYS]


def render_typescript() -> str:
    """The text of ``web/src/programs.generated.ts`` (the cockpit's copy of :data:`PROGRAMS`)."""
    import json

    data = {
        name: {
            "maker": p.maker, "setup": p.setup, "summary_en": p.summary_en,
            "summary_fr": p.summary_fr, "send_period_s": p.send_period_s,
            "dashboard_period_s": p.dashboard_period_s,
            "sent": [[k.key, k.decimals, k.unit] for k in p.sent],
            "accepted": list(p.accepted_keys),
            "controls": [
                {"key": c.key, "label_en": c.label_en, "label_fr": c.label_fr, "low": c.low,
                 "high": c.high, "step": c.step, "initial": c.initial,
                 "options": [list(o) for o in c.options]}
                for c in p.controls
            ],
            "plots": [{"title_en": q.title_en, "title_fr": q.title_fr, "keys": list(q.keys)}
                      for q in p.plots],
        }
        for name, p in PROGRAMS.items()
    }  # fmt: skip
    body = json.dumps(data, indent=2, ensure_ascii=False)
    return "\n".join([
        "// Generated by `python -m geeros.robot` from src/geeros/robot_programs.py: do not edit.",
        "",
        "/** The robot's programs: keys sent and read on /ws, the dashboards' controls. */",
        f"export const PROGRAMS = {body} as const;",
        "",
        f"export const DEFAULT_PROGRAM = '{DEFAULT_PROGRAM}';",
        "export type ProgramName = keyof typeof PROGRAMS;",
        "",
    ])  # fmt: skip
