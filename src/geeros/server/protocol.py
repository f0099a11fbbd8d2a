"""The robot's own WebSocket protocol (``/ws``), as the program ``Geeros.py`` speaks it.

Pure functions, no I/O: :func:`robot_message` turns one control tick of the twin (model
conventions, SI units) into the robot's JSON object of strings, and
:func:`parse_robot_command` turns a client's text frame into a :class:`RobotCommand` or
raises :class:`RobotMessageError`. ``docs/protocol.md`` is the specification.

Sign convention. The program measures yaw with the opposite sign of the model
(``xi_prog = -xi``, positive turning right, see ``docs/architecture.md``), so ``xiref``
received in deg/s maps to ``xiref_model = -radians(xiref)`` and ``Vitesse de rotation``
is sent as ``-degrees(xi_meas)``.

Decisions where the reference leaves room (documented in ``docs/protocol.md``):

* Speeds are sent with 2 decimals (m/s and deg/s).
* A value may be a JSON number or a string holding a plain decimal number (``"20"``,
  ``"-1.5e1"``), because the program converts with Python's ``float()``. ``null`` is
  absent (the program skips null keys; MyViz sends null for a variable no widget has set
  yet). Booleans, arrays, objects, other strings and non-finite values make the whole
  message invalid: nothing of it is applied (the program would have applied it partly,
  then raised).
* ``vref`` (cm/s) and ``xiref`` (deg/s) outside a sanity range (+-1000 cm/s,
  +-3600 deg/s) are refused; inside, they are clipped to the maker's API limits,
  +-50 cm/s and +-360 deg/s. ``servoref`` is clipped to 20-70 deg. Gain multipliers must
  lie in [0, 100].
* Unknown keys are ignored (the program ignores them), MyViz's ``_crc`` silently; the
  server logs any other unknown key, and a key of another lab program, once per
  connection. Any valid JSON object restarts the 2 s timeout, even one with no known key
  (the program restarts it before reading the keys).
* An integer too large for a float (a 400-digit one) in a known key makes the
  message invalid, as the program's ``float()`` would raise.

>>> cmd = parse_robot_command('{"vref": 20, "xiref": "-30"}')
>>> round(cmd.vxref_mps, 3), round(cmd.xiref_radps, 4)
(0.2, 0.5236)
>>> robot_message({"t": 1.234, "vx_meas": 0.1999})["Vitesse longitudinale"]
'0.20'
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from geeros import robot
from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.robot import (
    VREF_LIMIT_CMPS,
    VREF_SANITY_CMPS,
    XIREF_LIMIT_DEGPS,
    XIREF_SANITY_DEGPS,
)
from geeros.robot_programs import PROGRAMS

#: The tick signal each key of Geeros.py's message shows and the factor applied to it;
#: the keys' order and decimals are geeros.robot_programs.PROGRAMS["geeros"]'s.
_SIGNALS: dict[str, tuple[str, float]] = {
    "Temps": ("t", 1.0),
    "commandeDroit": ("V_RD_cmd", 1.0),
    "commandeGauche": ("V_RG_cmd", 1.0),
    "omega": ("gyro", 1.0),
    "omegaDroit": ("omega_RD", 1.0),
    "omegaGauche": ("omega_RG", 1.0),
    "thetames": ("thetames", 1.0),
    "Consigne vitesse longitudinale": ("vxref", 1.0),
    "Consigne vitesse de rotation": ("xiref", robot.DASHBOARD_YAW_PER_RADPS),
    "Vitesse longitudinale": ("vx_meas", 1.0),
    "Vitesse de rotation": ("xi_meas", robot.DASHBOARD_YAW_PER_RADPS),
}
#: Keys of the robot's message, in the program's order, with the tick signal each one
#: shows, the factor applied to it and the number of decimals.
#: (key, signal name, factor, decimals)
ROBOT_FIELDS: tuple[tuple[str, str, float, int], ...] = tuple(
    (k.key, *_SIGNALS[k.key], k.decimals) for k in PROGRAMS["geeros"].sent
)

#: The keys, in order.
ROBOT_KEYS: tuple[str, ...] = tuple(f[0] for f in ROBOT_FIELDS)

#: Largest text frame accepted on ``/ws`` and ``/twin`` (bytes); over it the connection
#: is closed.
MAX_MESSAGE_BYTES = 64 * 1024

#: Sanity ranges (refused beyond) and clip limits (applied within), in the protocol's
#: units: vref cm/s, xiref deg/s, servoref deg, gain multipliers (1); the command timeout,
#: s. The robot's (geeros.robot).
SERVO_RANGE_DEG = (20.0, 70.0)
GAIN_RANGE = robot.WS_GAIN_RANGE

#: Protocol gain keys and the gain multiplier each one sets.
GAIN_KEYS: dict[str, str] = {key: name for name, key in robot.MULTIPLIER_KEYS.items()}

COMMAND_KEYS: tuple[str, ...] = ("vref", "xiref", "servoref", *GAIN_KEYS)

# A plain decimal number as Python's float() reads it, without "nan", "inf" or "_".
# Spaces: the ASCII ones (re's \s also matches characters float() refuses, e.g. U+001F).
_NUMBER_TEXT = re.compile(
    r"[ \t\n\r\f\v]*[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?[ \t\n\r\f\v]*", re.ASCII
)


class RobotMessageError(GeerosInputError):
    """A ``/ws`` client message that the twin ignores (the text says why)."""


@dataclass(frozen=True)
class RobotCommand:
    """What one valid ``/ws`` message sets, in model units; ``None`` where absent.

    Attributes
    ----------
    vxref_mps : float or None
        Speed set-point (m/s), clipped to +-0.5 m/s.
    xiref_radps : float or None
        Yaw-rate set-point in the model's convention (rad/s, > 0 turning left).
    servo_deg : float or None
        Webcam servo angle (deg, 20-70); the twin has no webcam and only stores it.
    gains : dict
        Gain multipliers set, by the controller's names ``Kp2``, ``Ki2``, ``Kpxi2``,
        ``Kixi2``.
    ignored_keys : tuple of str
        Unknown keys that were present and ignored.
    """

    vxref_mps: float | None = None
    xiref_radps: float | None = None
    servo_deg: float | None = None
    gains: dict[str, float] = field(default_factory=dict)
    ignored_keys: tuple[str, ...] = ()


def _format(value: float, decimals: int) -> str:
    # "+ 0.0" turns -0.0 into 0.0 so that an exact zero reads "0.00", as on the robot.
    return f"{float(value) + 0.0:.{decimals}f}"


def robot_message(tick: Mapping[str, float]) -> dict[str, str]:
    """The robot's JSON object for one tick: every key, every value a formatted string.

    Parameters
    ----------
    tick : mapping
        Signals of one control tick in the model's conventions (names of
        ``SimResult``): ``t`` (s), ``V_RD_cmd``, ``V_RG_cmd`` (V), ``gyro`` (rad/s),
        ``omega_RD``, ``omega_RG`` (rad/s), ``thetames`` (g), ``vxref``, ``vx_meas``
        (m/s), ``xiref``, ``xi_meas`` (rad/s, > 0 left). Missing signals read 0.

    Returns
    -------
    dict
        Key -> string with the key's fixed decimals; yaw rates in deg/s with the
        program's sign (> 0 turning right).
    """
    return {
        key: _format(float(tick.get(name, 0.0)) * factor, decimals)
        for key, name, factor, decimals in ROBOT_FIELDS
    }


def _number(key: str, value: object) -> float:
    if isinstance(value, bool) or value is None:
        raise RobotMessageError(
            _t("{key!r} must be a number, got {value}", key=key, value=json.dumps(value))
        )
    if isinstance(value, int | float):
        try:
            number = float(value)
        except OverflowError:  # a 400-digit integer: the program's float() raises too
            digits = len(str(abs(value)))  # JSON integers have at most 4,300 digits
            raise RobotMessageError(
                _t("{key!r} is an integer of {digits} digits, out of range", key=key, digits=digits)
            ) from None
    elif isinstance(value, str):
        if len(value) > 64 or not _NUMBER_TEXT.fullmatch(value):
            raise RobotMessageError(
                _t("{key!r} must be a number, got the string {value!r}", key=key, value=value[:40])
            )
        try:
            number = float(value)
        except ValueError:
            raise RobotMessageError(
                _t("{key!r} must be a number, got the string {value!r}", key=key, value=value[:40])
            ) from None
    else:
        raise RobotMessageError(
            _t(
                "{key!r} must be a number, got a {value_type}",
                key=key,
                value_type=type(value).__name__,
            )
        )
    if not math.isfinite(number):
        raise RobotMessageError(_t("{key!r} must be finite, got {number}", key=key, number=number))
    return number


def _within(key: str, value: float, lo: float, hi: float) -> float:
    if not lo <= value <= hi:
        raise RobotMessageError(
            _t(
                "{key!r} = {value:g} is outside the accepted range [{lo:g}, {hi:g}]",
                key=key,
                value=value,
                lo=lo,
                hi=hi,
            )
        )
    return value


def _clip(value: float, lo: float, hi: float) -> float:
    return min(max(value, lo), hi)


def _reject_constant(name: str) -> float:
    # json.loads would otherwise turn NaN, Infinity and -Infinity into floats.
    raise RobotMessageError(_t("non-finite number {name} in the message", name=name))


def parse_robot_command(text: str | bytes) -> RobotCommand:
    """Parse one client text frame of the robot's protocol.

    Parameters
    ----------
    text : str or bytes
        The frame (UTF-8 when bytes).

    Returns
    -------
    RobotCommand
        The set-points and gains the message sets (model units).

    Raises
    ------
    RobotMessageError
        Oversized, not JSON, not an object, a wrongly typed, non-finite or
        out-of-range value. Nothing of the message is then applied.

    Examples
    --------
    >>> parse_robot_command('{"Kp2ref": 1.5}').gains
    {'Kp2': 1.5}
    >>> parse_robot_command('{"vref": NaN}')
    Traceback (most recent call last):
    ...
    geeros.server.protocol.RobotMessageError: non-finite number NaN in the message
    """
    return robot_command(decode_message(text))


def decode_message(text: str | bytes) -> dict[str, Any]:
    """One ``/ws`` text frame as a JSON object (any program's), without reading its keys.

    Raises
    ------
    RobotMessageError
        Oversized, not JSON (non-finite constants included), or not an object: the
        program's ``json.loads`` raises before its timeout restart.
    """
    if len(text) > MAX_MESSAGE_BYTES:
        raise RobotMessageError(
            _t(
                "message of {n_text} bytes exceeds {MAX_MESSAGE_BYTES}",
                n_text=len(text),
                MAX_MESSAGE_BYTES=MAX_MESSAGE_BYTES,
            )
        )
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except RobotMessageError:
        raise
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:
        raise RobotMessageError(_t("message is not valid JSON: {exc}", exc=exc)) from None
    if not isinstance(data, dict):
        raise RobotMessageError(
            _t("message must be a JSON object, got a {data_type}", data_type=type(data).__name__)
        )
    return data


def robot_command(data: Mapping[str, Any]) -> RobotCommand:
    """The balancing program's reading of one decoded message (``null`` is absent).

    Raises
    ------
    RobotMessageError
        A wrongly typed, non-finite or out-of-range value: nothing is applied.

    Examples
    --------
    >>> robot_command({"vref": None, "xiref": "10", "_crc": 0}).vxref_mps is None
    True
    """
    present = {k: v for k, v in data.items() if v is not None}
    ignored = tuple(sorted(str(k)[:40] for k in present if k not in COMMAND_KEYS))
    vxref = xiref = servo = None
    gains: dict[str, float] = {}
    if "vref" in present:
        v = _within("vref", _number("vref", present["vref"]), -VREF_SANITY_CMPS,
                    VREF_SANITY_CMPS)  # fmt: skip
        vxref = robot.speed_from_dashboard(_clip(v, -VREF_LIMIT_CMPS, VREF_LIMIT_CMPS))
    if "xiref" in present:
        x = _number("xiref", present["xiref"])
        x = _within("xiref", x, -XIREF_SANITY_DEGPS, XIREF_SANITY_DEGPS)
        # The program's yaw sign is the opposite of the model's.
        xiref = robot.yaw_rate_from_dashboard(_clip(x, -XIREF_LIMIT_DEGPS, XIREF_LIMIT_DEGPS))
    if "servoref" in present:
        servo = _clip(_number("servoref", present["servoref"]), *SERVO_RANGE_DEG)
    for key, name in GAIN_KEYS.items():
        if key in present:
            gains[name] = _within(key, _number(key, present[key]), *GAIN_RANGE)
    return RobotCommand(vxref, xiref, servo, gains, ignored)
