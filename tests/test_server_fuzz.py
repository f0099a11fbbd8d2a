"""Property-based fuzzing of both WebSocket channels' message handling (Hypothesis).

The property, for any frame a client may send: the parser either returns a command
whose every value is finite and inside the documented range (docs/protocol.md), or
raises the channel's own error (``RobotMessageError`` on ``/ws``, ``SchemaError`` on
``/twin``), never anything else; and what the server would answer or log about it is
encodable (no NaN in JSON, no lone surrogate in a log line). The generated messages mix
valid commands with the inputs that crashed the handler (issue 10): integers of hundreds
of digits, ``NaN``/``Infinity`` literals, deep nesting, strings with NUL or lone
surrogates, arbitrary bytes. The live counterpart (a fuzzing client against the running
twin) is in ``tests/test_server_live.py``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from geeros import robot
from geeros.server import app, protocol, schema
from geeros.server.twin import TwinError

# Every character, lone surrogates and NUL included (Hypothesis leaves out surrogates
# unless asked).
ANY_CHAR = st.characters(codec=None, categories=None)
ANY_TEXT = st.text(ANY_CHAR, max_size=40)
NASTY_NUMBERS = st.one_of(
    st.integers(),
    st.integers(min_value=10**300, max_value=10**420),  # a 400-digit integer, and more
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -0.0, 1e308, -1e308, 5e-324, 2**63, -(2**64)]),
)
NUMERIC_STRINGS = st.one_of(
    st.from_regex(r"\s*[+-]?\d{1,6}(\.\d{0,4})?([eE][+-]?\d{1,3})?\s*", fullmatch=True),
    st.sampled_from(["nan", "inf", "-Infinity", "1_000", "0x10", "", " ", "1e999"]),
)
SCALARS = st.one_of(st.none(), st.booleans(), NASTY_NUMBERS, ANY_TEXT, NUMERIC_STRINGS)
JSON_VALUES = st.recursive(
    SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(ANY_TEXT, inner, max_size=4)
    ),
    max_leaves=12,
)


def _dump(obj: object) -> str:
    # allow_nan: the literals NaN and Infinity, as a client may send them.
    return json.dumps(obj, allow_nan=True, ensure_ascii=False)


def _deep(depth: int, inner: str) -> str:
    return "[" * depth + inner + "]" * depth


ROBOT_MESSAGES = st.one_of(
    st.dictionaries(st.sampled_from(protocol.COMMAND_KEYS) | ANY_TEXT, JSON_VALUES, max_size=6).map(
        _dump
    ),
    JSON_VALUES.map(_dump),
    ANY_TEXT,
    st.binary(max_size=200),
    st.integers(min_value=1, max_value=5000).map(lambda d: _deep(d, '{"vref": 1}')),
)


def _printable_log_text(text: str) -> None:
    # What a log line may hold: encodable (a lone surrogate would make the handler print
    # "--- Logging error ---" with a traceback), no control characters.
    text.encode("utf-8")
    assert text.isprintable(), text


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ROBOT_MESSAGES)
def test_robot_parser_accepts_only_finite_in_range_commands_or_refuses_cleanly(
    frame: str | bytes,
) -> None:
    try:
        cmd = protocol.parse_robot_command(frame)
    except protocol.RobotMessageError as exc:
        _printable_log_text(app._printable(str(exc)))
        return
    if cmd.vxref_mps is not None:
        assert math.isfinite(cmd.vxref_mps)
        assert abs(cmd.vxref_mps) <= robot.VREF_LIMIT_CMPS / 100 + 1e-12
    if cmd.xiref_radps is not None:
        assert math.isfinite(cmd.xiref_radps)
        assert abs(cmd.xiref_radps) <= math.radians(robot.XIREF_LIMIT_DEGPS) + 1e-12
    if cmd.servo_deg is not None:
        assert protocol.SERVO_RANGE_DEG[0] <= cmd.servo_deg <= protocol.SERVO_RANGE_DEG[1]
    for value in cmd.gains.values():
        assert protocol.GAIN_RANGE[0] <= value <= protocol.GAIN_RANGE[1]
    for key in cmd.ignored_keys:
        _printable_log_text(app._printable(f"unknown key(s) {key} ignored"))


def _field_values() -> st.SearchStrategy[Any]:
    return st.one_of(JSON_VALUES, NUMERIC_STRINGS, st.sampled_from(
        ["forward", "back", "start", "stop", "stock", "../../etc/passwd", "a\x00b.csv",
         "\ud800.csv", "x" * 300 + ".csv", True, False]))  # fmt: skip


FIELD_NAMES = sorted({"paused", "vref", "xiref", "direction", "force", "duration", "height",
                      "Kp2", "Ki2", "Kpxi2", "Kixi2", "name", "action", "path"})  # fmt: skip

TWIN_MESSAGES = st.one_of(
    st.fixed_dictionaries(
        {
            "v": st.one_of(st.just(1), NASTY_NUMBERS, st.booleans()),
            "type": st.one_of(st.sampled_from(sorted(schema.CLIENT_TYPES)), ANY_TEXT),
        },
        optional={name: _field_values() for name in FIELD_NAMES},
    ).map(_dump),
    JSON_VALUES.map(_dump),
    ANY_TEXT,
    st.binary(max_size=200),
    st.integers(min_value=1, max_value=5000).map(lambda d: _deep(d, '{"v": 1}')),
)

#: The documented ranges of the numeric fields of client commands (docs/protocol.md).
RANGES: dict[str, tuple[float, float]] = {
    "vref": (-schema.DRIVE_VREF_CMPS, schema.DRIVE_VREF_CMPS),
    "xiref": (-schema.DRIVE_XIREF_DEGPS, schema.DRIVE_XIREF_DEGPS),
    "force": schema.PUSH_FORCE_N,
    "duration": schema.PUSH_DURATION_S,
    "height": schema.PUSH_HEIGHT_M,
    **dict.fromkeys(schema.GAIN_NAMES, schema.GAIN_RANGE),
}


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(TWIN_MESSAGES)
def test_twin_parser_accepts_only_valid_commands_or_answers_an_error(frame: str | bytes) -> None:
    try:
        cmd = schema.parse_client_message(frame)
    except schema.SchemaError as exc:
        reply = schema.error(app._printable(str(exc)), exc.request)
        # The error goes back to the client: it must be a valid, encodable message.
        text = schema.encode(schema.validate_server_message(reply))
        text.encode("utf-8")
        _printable_log_text(reply["message"])
        return
    assert cmd.type in schema.CLIENT_TYPES
    for key, value in cmd.args.items():
        if key in RANGES:
            lo, hi = RANGES[key]
            assert isinstance(value, float) and lo <= value <= hi, (key, value)
        elif key == "paused":
            assert isinstance(value, bool)
        else:
            assert isinstance(value, str) and value, (key, value)
            value.encode("utf-8")
            if cmd.type == "replay":
                assert value.isprintable() and len(value) <= schema.MAX_PATH_CHARS


@settings(max_examples=300, deadline=None)
@given(st.one_of(ANY_TEXT, st.text(ANY_CHAR, max_size=300), st.sampled_from(
    ["../x.csv", "/etc/passwd", "a/../../b.csv", "ok.csv", ".hidden.csv", "x.CSV", "\x00.csv",
     "\udc80.csv", "dir/ok.csv", "~/.csv"])))  # fmt: skip
def test_replay_names_stay_in_the_recordings_directory(name: str) -> None:
    base = Path("/tmp/geeros-fuzz-recordings").resolve()
    try:
        path = app._recording_path(base, name)
    except TwinError as exc:
        _printable_log_text(app._printable(str(exc)))
        return
    assert base in path.parents and path.suffix == ".csv"


def test_the_issues_crashing_inputs_are_refused_with_their_reason() -> None:
    # The cases of issue 10, one by one (Hypothesis finds them too; here they are named).
    big = "9" * 400
    with_reason = [
        (f'{{"vref": {big}}}', "400 digits"),
        ('{"vref": NaN}', "non-finite"),
        ('{"xiref": -Infinity}', "non-finite"),
        (_deep(20_000, "1"), "not valid JSON"),
    ]
    for text, reason in with_reason:
        try:
            protocol.parse_robot_command(text)
        except protocol.RobotMessageError as exc:
            assert reason in str(exc), (text[:40], exc)
        else:
            raise AssertionError(f"{text[:40]!r} was accepted")
    twin_cases = [
        (f'{{"v": 1, "type": "drive", "vref": {big}, "xiref": 0}}', "400 digits"),
        ('{"v": 1, "type": "push", "direction": "back", "force": NaN}', "non-finite"),
        (_deep(20_000, "1"), "not valid JSON"),
        ('{"v": 1, "type": "replay", "path": "a\\u0000b.csv"}', "printable"),
        ('{"v": 1, "type": "replay", "path": "\\ud800.csv"}', "printable"),
    ]
    for text, reason in twin_cases:
        try:
            schema.parse_client_message(text)
        except schema.SchemaError as exc:
            assert reason in str(exc), (text[:40], exc)
        else:
            raise AssertionError(f"{text[:40]!r} was accepted")
