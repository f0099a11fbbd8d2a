"""The cockpit channel ``/twin``, version 1: validation of every message, both directions.

``docs/protocol.md`` is the specification; ``web/src/protocol.ts`` mirrors this module in
the browser. Client messages are parsed into a :class:`ClientCommand` (or refused with a
:class:`SchemaError` whose text goes back to the client in an ``error`` message); server
messages are built by :func:`hello`, :func:`state`, :func:`ack`, :func:`error`,
:func:`event` and can be checked with :func:`validate_server_message` (the tests check
every message the server sends).

Conventions of the channel: SI units and the model's signs (angles in rad, ``psi`` and
``xi`` > 0 turning left), except the ``drive`` command, whose ``vref`` is in cm/s and
``xiref`` in deg/s (still > 0 turning left), as a joystick gives them.

>>> parse_client_message('{"v": 1, "type": "push", "direction": "back", "force": 3}')
ClientCommand(type='push', args={'direction': 'back', 'force': 3.0, 'duration': 0.1})
>>> parse_client_message('{"v": 1, "type": "fly"}')
Traceback (most recent call last):
...
geeros.server.schema.SchemaError: unknown message type 'fly'
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from geeros import robot
from geeros import validation as check
from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.robot_programs import ALL_ACCEPTED_KEYS, DEFAULT_PROGRAM, PROGRAMS

VERSION = 1

EVENT_NAMES = ("start", "fall", "reset", "pause", "resume", "replay_end")
GAIN_NAMES = robot.MULTIPLIERS

#: Limits of the client commands (docs/protocol.md; the robot's in geeros.robot).
DRIVE_VREF_CMPS = robot.VREF_LIMIT_CMPS
DRIVE_XIREF_DEGPS = robot.XIREF_LIMIT_DEGPS
PUSH_FORCE_N = robot.PUSH_FORCE_RANGE_N
PUSH_DURATION_S = robot.PUSH_DURATION_RANGE_S
PUSH_DURATION_DEFAULT_S = 0.1
PUSH_HEIGHT_M = (0.0, 1.0)
GAIN_RANGE = robot.TWIN_GAIN_RANGE

STATE_NUMBER_FIELDS = (
    "t", "x_m", "y_m", "psi", "theta_m", "theta", "v_m", "omega", "xi", "theta_est",
    "vref", "xiref", "V_RD", "V_RG",
)  # fmt: skip
STATE_BOOL_FIELDS = ("running", "fallen", "paused", "replaying", "recording")
STATE_COUNTER_FIELDS = ("missed", "ticks")


class SchemaError(GeerosInputError):
    """A ``/twin`` message that does not follow the version 1 schema.

    Attributes
    ----------
    request : str or None
        The message's ``type`` when it had a readable one.
    """

    def __init__(self, message: str, request: str | None = None) -> None:
        super().__init__(message)
        self.request = request


@dataclass(frozen=True)
class ClientCommand:
    """One valid client message: its ``type`` and its fields (defaults filled in)."""

    type: str
    args: dict[str, Any]


# ------------------------------------------------------------------ field checkers


def _finite(obj: Mapping[str, Any], key: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    return check.number(obj.get(key), f"field {key!r}", low=lo if math.isfinite(lo) else None,
                        high=hi if math.isfinite(hi) else None, error=SchemaError)  # fmt: skip


def _bool(obj: Mapping[str, Any], key: str) -> bool:
    return check.boolean(obj.get(key), f"field {key!r}", SchemaError)


def _str(obj: Mapping[str, Any], key: str, choices: tuple[str, ...] | None = None) -> str:
    value = obj.get(key)
    if not isinstance(value, str) or not value:
        raise SchemaError(
            _t(
                "field {key!r} must be a non-empty string, got {value}",
                key=key,
                value=_describe(value),
            )
        )
    if choices is not None and value not in choices:
        raise SchemaError(
            _t(
                "field {key!r} must be one of {choices}, got {value!r}",
                key=key,
                choices=", ".join(choices),
                value=value,
            )
        )
    return value


def _counter(obj: Mapping[str, Any], key: str) -> int:
    return check.integer(obj.get(key), f"field {key!r}", low=0, error=SchemaError)


def _str_list(obj: Mapping[str, Any], key: str) -> list[str]:
    value = obj.get(key)
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise SchemaError(
            _t(
                "field {key!r} must be a list of strings, got {value}",
                key=key,
                value=_describe(value),
            )
        )
    return value


def _describe(value: object) -> str:
    if value is None:
        return "nothing"
    text = (
        json.dumps(value) if isinstance(value, str | int | float | bool) else type(value).__name__
    )
    return text if len(text) <= 40 else text[:40] + "..."


def _only(obj: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
    extra = sorted(set(obj) - {"v", "type", *allowed})
    if extra:
        raise SchemaError(_t("unknown field(s) {repr}", repr=", ".join(map(repr, extra))))


# ------------------------------------------------------------------ client -> server


def _no_fields(obj: Mapping[str, Any]) -> dict[str, Any]:
    _only(obj, ())
    return {}


def _pause(obj: Mapping[str, Any]) -> dict[str, Any]:
    _only(obj, ("paused",))
    return {"paused": _bool(obj, "paused")}


def _drive(obj: Mapping[str, Any]) -> dict[str, Any]:
    _only(obj, ("vref", "xiref"))
    return {
        "vref": _finite(obj, "vref", -DRIVE_VREF_CMPS, DRIVE_VREF_CMPS),
        "xiref": _finite(obj, "xiref", -DRIVE_XIREF_DEGPS, DRIVE_XIREF_DEGPS),
    }


def _push(obj: Mapping[str, Any]) -> dict[str, Any]:
    _only(obj, ("direction", "force", "duration", "height"))
    args: dict[str, Any] = {
        "direction": _str(obj, "direction", ("forward", "back")),
        "force": _finite(obj, "force", *PUSH_FORCE_N),
        "duration": PUSH_DURATION_DEFAULT_S,
    }
    if "duration" in obj:
        args["duration"] = _finite(obj, "duration", *PUSH_DURATION_S)
    if "height" in obj:
        args["height"] = _finite(obj, "height", *PUSH_HEIGHT_M)
    return args


def _gains(obj: Mapping[str, Any]) -> dict[str, Any]:
    _only(obj, GAIN_NAMES)
    args = {name: _finite(obj, name, *GAIN_RANGE) for name in GAIN_NAMES if name in obj}
    if not args:
        raise SchemaError(
            _t(
                "a gains message needs at least one of {GAIN_NAMES}",
                GAIN_NAMES=", ".join(GAIN_NAMES),
            )
        )
    return args


def _named(obj: Mapping[str, Any]) -> dict[str, Any]:
    _only(obj, ("name",))
    return {"name": _str(obj, "name")}


def _ws_values(obj: Mapping[str, Any]) -> dict[str, Any]:
    # The cockpit's program controls: the program's own /ws keys with numbers.
    _only(obj, ("values",))
    values = obj.get("values")
    if not isinstance(values, dict) or not values:
        raise SchemaError(
            _t("field 'values' must be a non-empty object, got {values}", values=_describe(values))
        )
    unknown = sorted(k for k in values if k not in ALL_ACCEPTED_KEYS)
    if unknown:
        raise SchemaError(_t("unknown program key(s) {repr}", repr=", ".join(map(repr, unknown))))
    return {"values": {k: _finite(values, k) for k in values}}


def _record(obj: Mapping[str, Any]) -> dict[str, Any]:
    _only(obj, ("action",))
    return {"action": _str(obj, "action", ("start", "stop"))}


#: Longest recording name accepted by ``replay`` (characters; file systems allow 255).
MAX_PATH_CHARS = 255


def _replay(obj: Mapping[str, Any]) -> dict[str, Any]:
    _only(obj, ("path",))
    path = _str(obj, "path")
    if len(path) > MAX_PATH_CHARS or not path.isprintable() or not _encodable(path):
        # NUL, control characters and lone surrogates name no file.
        raise SchemaError(_t(
            "field 'path' must be a file name of at most {MAX_PATH_CHARS} printable characters, "
            "got {path}",
            MAX_PATH_CHARS=MAX_PATH_CHARS,
            path=_describe(path)
        ))  # fmt: skip
    return {"path": path}


def _encodable(text: str) -> bool:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


CLIENT_TYPES: dict[str, Callable[[Mapping[str, Any]], dict[str, Any]]] = {
    "start": _no_fields,
    "reset": _no_fields,
    "pause": _pause,
    "drive": _drive,
    "push": _push,
    "gains": _gains,
    "controller": _named,
    "preset": _named,
    "scenario": _named,
    "program": _named,
    "ws": _ws_values,
    "record": _record,
    "replay": _replay,
}


def _reject_constant(name: str) -> float:
    raise SchemaError(_t("non-finite number {name} in the message", name=name))


#: Longest integer literal accepted (digits): every integer of the schema is far smaller,
#: and a longer one (a 400-digit integer) overflows a float.
MAX_INTEGER_DIGITS = 20


def _parse_int(text: str) -> int:
    digits = len(text.lstrip("-"))
    if digits > MAX_INTEGER_DIGITS:
        raise SchemaError(_t(
            "integer of {digits} digits in the message (at most {MAX_INTEGER_DIGITS})",
            digits=digits,
            MAX_INTEGER_DIGITS=MAX_INTEGER_DIGITS
        ))  # fmt: skip
    return int(text)


def _envelope(text: str | bytes) -> tuple[dict[str, Any], str]:
    try:
        obj = json.loads(text, parse_constant=_reject_constant, parse_int=_parse_int)
    except SchemaError:
        raise
    except (ValueError, UnicodeDecodeError, RecursionError):
        raise SchemaError(_t("message is not valid JSON")) from None
    return _check_envelope(obj)


def _check_envelope(obj: object) -> tuple[dict[str, Any], str]:
    if not isinstance(obj, dict):
        raise SchemaError(_t("message must be a JSON object, got {obj}", obj=_describe(obj)))
    kind = obj.get("type")
    if not isinstance(kind, str):
        raise SchemaError(_t("field 'type' must be a string, got {kind}", kind=_describe(kind)))
    if obj.get("v") != VERSION or isinstance(obj.get("v"), bool):
        # The error names the request only if it is one (the client echoes it back).
        request = kind if kind in CLIENT_TYPES else None
        raise SchemaError(
            _t("unsupported protocol version {obj}", obj=_describe(obj.get("v"))), request
        )
    return obj, kind


def parse_client_message(text: str | bytes) -> ClientCommand:
    """Parse and validate one client -> server text frame.

    Raises
    ------
    SchemaError
        Not JSON, not an object, wrong ``v``, unknown ``type``, unknown, missing,
        wrongly typed, non-finite or out-of-range fields.
    """
    obj, kind = _envelope(text)
    checker = CLIENT_TYPES.get(kind)
    if checker is None:
        raise SchemaError(_t("unknown message type {kind!r}", kind=kind[:40]), None)
    try:
        return ClientCommand(kind, checker(obj))
    except SchemaError as exc:
        raise SchemaError(_t("{kind}: {exc}", kind=kind, exc=exc), kind) from None


# ------------------------------------------------------------------ server -> client


def hello(
    version: str,
    controllers: list[str],
    presets: list[str],
    scenarios: list[str],
    controller: str,
    preset: str,
    program: str = DEFAULT_PROGRAM,
    geometry: tuple[float, float] = (0.17, 0.045),
) -> dict[str, Any]:
    """The ``hello`` message sent on connect and after a switch.

    ``geometry``: the running robot's ``(W, R)``, m. ``yaw_sign``: the sign of the yaw
    rates shown on ``/ws`` and by MyViz relative to the model's (> 0 turning left), which
    the cockpit's plots follow.
    """
    return {
        "v": VERSION, "type": "hello", "server": "geeros", "version": version,
        "controllers": list(controllers), "presets": list(presets),
        "scenarios": list(scenarios), "controller": controller, "preset": preset,
        "programs": list(PROGRAMS), "program": program,
        "geometry": {"W": float(geometry[0]), "R": float(geometry[1])},
        "yaw_sign": robot.PROGRAM_YAW_SIGN,
    }  # fmt: skip


def state(fields: Mapping[str, Any]) -> dict[str, Any]:
    """The ``state`` message from its fields (see ``docs/protocol.md``)."""
    return {"v": VERSION, "type": "state", **fields}


def ack(request: str, detail: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``ack`` of an accepted command of type ``request``."""
    msg: dict[str, Any] = {"v": VERSION, "type": "ack", "request": request}
    if detail is not None:
        msg["detail"] = dict(detail)
    return msg


def error(message: str, request: str | None = None) -> dict[str, Any]:
    """The ``error`` answer to a refused command."""
    msg: dict[str, Any] = {"v": VERSION, "type": "error", "message": message}
    if request is not None:
        msg["request"] = request
    return msg


def event(name: str, t: float) -> dict[str, Any]:
    """An ``event`` message (``name`` in :data:`EVENT_NAMES`, ``t`` simulated time, s)."""
    return {"v": VERSION, "type": "event", "name": name, "t": float(t)}


def _validate_hello(obj: Mapping[str, Any]) -> None:
    _only(obj, ("server", "version", "controllers", "presets", "scenarios", "controller",
                "preset", "programs", "program", "geometry", "yaw_sign"))  # fmt: skip
    if obj.get("server") != "geeros":
        raise SchemaError(_t("field 'server' must be \"geeros\""))
    for key in ("version", "controller", "preset"):
        _str(obj, key)
    for key in ("controllers", "presets", "scenarios", "programs"):
        _str_list(obj, key)
    _str(obj, "program", tuple(PROGRAMS))
    geometry = obj.get("geometry")
    if not isinstance(geometry, dict) or set(geometry) != {"W", "R"}:
        raise SchemaError(_t("field 'geometry' must be an object with W and R"))
    _finite(geometry, "W", 0.0)
    _finite(geometry, "R", 0.0)
    if obj.get("yaw_sign") not in (1, -1, 1.0, -1.0):
        raise SchemaError(_t("field 'yaw_sign' must be 1 or -1"))


def _validate_state(obj: Mapping[str, Any]) -> None:
    _only(obj, (*STATE_NUMBER_FIELDS, *STATE_BOOL_FIELDS, *STATE_COUNTER_FIELDS, "gains",
                "controller", "preset", "program", "values"))  # fmt: skip
    _str(obj, "program", tuple(PROGRAMS))
    values = obj.get("values")
    sent = {k.key for k in PROGRAMS[obj["program"]].sent}
    if not isinstance(values, dict) or not set(values) <= sent:
        raise SchemaError(_t("field 'values' must hold the program's /ws keys"))
    for key in values:
        _finite(values, key)
    for key in STATE_NUMBER_FIELDS:
        _finite(obj, key)
    for key in STATE_BOOL_FIELDS:
        _bool(obj, key)
    for key in STATE_COUNTER_FIELDS:
        _counter(obj, key)
    gains = obj.get("gains")
    if not isinstance(gains, dict) or set(gains) != set(GAIN_NAMES):
        raise SchemaError(
            _t(
                "field 'gains' must be an object with {GAIN_NAMES}",
                GAIN_NAMES=", ".join(GAIN_NAMES),
            )
        )
    for name in GAIN_NAMES:
        _finite(gains, name)
    _str(obj, "controller")
    _str(obj, "preset")


def _validate_ack(obj: Mapping[str, Any]) -> None:
    _only(obj, ("request", "detail"))
    _str(obj, "request")
    if "detail" in obj and not isinstance(obj["detail"], dict):
        raise SchemaError(_t("field 'detail' must be an object"))


def _validate_error(obj: Mapping[str, Any]) -> None:
    _only(obj, ("message", "request"))
    _str(obj, "message")
    if "request" in obj:
        _str(obj, "request")


def _validate_event(obj: Mapping[str, Any]) -> None:
    _only(obj, ("name", "t"))
    _str(obj, "name", EVENT_NAMES)
    _finite(obj, "t")


SERVER_TYPES: dict[str, Callable[[Mapping[str, Any]], None]] = {
    "hello": _validate_hello,
    "state": _validate_state,
    "ack": _validate_ack,
    "error": _validate_error,
    "event": _validate_event,
}


def validate_server_message(obj: object) -> dict[str, Any]:
    """Check a server -> client message (decoded JSON) against the schema.

    Returns
    -------
    dict
        The message itself.

    Raises
    ------
    SchemaError
        On any deviation from ``docs/protocol.md``, extra fields included.
    """
    msg, kind = _check_envelope(obj)
    checker = SERVER_TYPES.get(kind)
    if checker is None:
        raise SchemaError(_t("unknown server message type {kind!r}", kind=kind[:40]))
    try:
        checker(msg)
    except SchemaError as exc:
        raise SchemaError(_t("{kind}: {exc}", kind=kind, exc=exc), kind) from None
    return msg


def encode(msg: Mapping[str, Any]) -> str:
    """The text frame of a server message (compact JSON, no NaN allowed)."""
    return json.dumps(msg, separators=(",", ":"), allow_nan=False)
