"""The robot's protocol conversions and the /twin v1 schema, as pure functions.

The expected keys and decimals are read from the specification, ``docs/protocol.md``
(which transcribes the robot's reference), so that the code, the doc and these tests
cannot drift apart silently.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from geeros.server import protocol, schema

DOC = Path(__file__).resolve().parents[1] / "docs" / "protocol.md"


def doc_robot_formats() -> dict[str, int]:
    """Key -> decimals, from the ``/ws`` table of docs/protocol.md."""
    text = DOC.read_text(encoding="utf-8")
    section = text.split("## `/ws`", 1)[1].split("## `/twin`", 1)[0]
    formats: dict[str, int] = {}
    for line in section.splitlines():
        m = re.match(r"\|\s*(`.+?`)\s*\|\s*[^|]*\|\s*(\d) dp\s*\|", line)
        if m:
            for key in re.findall(r"`([^`]+)`", m.group(1)):
                formats[key] = int(m.group(2))
    return formats


def test_doc_table_lists_the_robots_eleven_keys() -> None:
    # The reference (geeros-robot.md) names 11 keys; the doc must give each a format.
    assert doc_robot_formats() == {key: dec for key, _, _, dec in protocol.ROBOT_FIELDS}
    assert len(protocol.ROBOT_KEYS) == 11


def test_robot_message_formats_every_key_with_its_decimals() -> None:
    tick = {
        "t": 12.345678, "V_RD_cmd": -1.23456, "V_RG_cmd": 5.999, "gyro": 0.123456,
        "omega_RD": 4.4444, "omega_RG": -4.4444, "thetames": -0.01234, "vxref": 0.2,
        "xiref": math.radians(30.0), "vx_meas": 0.19951, "xi_meas": -math.radians(45.0),
    }  # fmt: skip
    msg = protocol.robot_message(tick)
    formats = doc_robot_formats()
    assert list(msg) == list(protocol.ROBOT_KEYS)
    for key, text in msg.items():
        assert isinstance(text, str)
        assert re.fullmatch(rf"-?\d+\.\d{{{formats[key]}}}", text), (key, text)
    assert msg["Temps"] == "12.35"
    assert msg["commandeDroit"] == "-1.23"
    assert msg["omega"] == "0.123"
    assert msg["thetames"] == "-0.012"
    assert msg["Vitesse longitudinale"] == "0.20"
    # Program yaw sign: a model yaw rate of +30 deg/s (left) reads -30 deg/s.
    assert msg["Consigne vitesse de rotation"] == "-30.00"
    assert msg["Vitesse de rotation"] == "45.00"


def test_exact_zero_reads_positive_zero() -> None:
    # -degrees(0.0) is -0.0; the robot prints its own zero set-point as "0.00".
    msg = protocol.robot_message({"xiref": 0.0, "xi_meas": -0.0})
    assert msg["Consigne vitesse de rotation"] == "0.00"
    assert msg["Vitesse de rotation"] == "0.00"


def test_parse_units_signs_and_clipping() -> None:
    cmd = protocol.parse_robot_command('{"vref": 20, "xiref": 90}')
    assert cmd.vxref_mps == pytest.approx(0.20, abs=1e-15)
    assert cmd.xiref_radps == pytest.approx(-math.pi / 2, abs=1e-15)  # program sign -> model
    # Clipped to the maker's API limits, +-50 cm/s and +-360 deg/s.
    cmd = protocol.parse_robot_command('{"vref": -80, "xiref": 1000}')
    assert cmd.vxref_mps == -0.5
    assert cmd.xiref_radps == pytest.approx(-2 * math.pi, abs=1e-15)
    assert protocol.parse_robot_command('{"servoref": 90}').servo_deg == 70.0
    assert protocol.parse_robot_command('{"servoref": 5}').servo_deg == 20.0
    cmd = protocol.parse_robot_command('{"Kp2ref": 2, "Kixi2ref": 0.5, "extra": 1}')
    assert cmd.gains == {"Kp2": 2.0, "Kixi2": 0.5}
    assert cmd.ignored_keys == ("extra",)
    assert cmd.vxref_mps is None and cmd.xiref_radps is None


def test_numeric_strings_are_read_like_the_programs_float() -> None:
    assert protocol.parse_robot_command('{"vref": "15"}').vxref_mps == pytest.approx(0.15)
    assert protocol.parse_robot_command('{"vref": " -1.5e1 "}').vxref_mps == pytest.approx(-0.15)


@pytest.mark.parametrize(
    "text",
    [
        '{"vref": 2',  # truncated JSON
        "vref=20",  # not JSON
        "",
        '{"vref": "fast"}',  # a string that is not a number
        '{"vref": "nan"}',
        '{"vref": "1_000"}',
        '{"vref": NaN}',
        '{"vref": Infinity}',
        '{"xiref": -Infinity}',
        '{"vref": 1e400}',  # overflows to inf
        '{"vref": true}',
        '{"vref": [20]}',
        '{"vref": {"value": 20}}',
        "[1, 2]",
        '"vref"',
        "20",
        '{"vref": 5000}',  # beyond the sanity range
        '{"Kp2ref": -1}',
        '{"Kp2ref": 1000}',
        '{"vref": 20, "xiref": "left"}',  # one bad value spoils the whole message
        "[" * 100_000,  # deep nesting
    ],
)
def test_malformed_robot_messages_are_refused(text: str) -> None:
    with pytest.raises(protocol.RobotMessageError):
        protocol.parse_robot_command(text)


@pytest.mark.parametrize("text", ['{"vref": null}', '{"foo": 1}', "{}", '{"_crc": 0}'])
def test_null_unknown_and_empty_messages_are_valid_and_set_nothing(text: str) -> None:
    # lab-programs.md 2.4: null keys are skipped, unknown keys ignored; such a message
    # still restarts the timeout (the twin's "ws" command, tests/test_programs.py).
    cmd = protocol.parse_robot_command(text)
    assert cmd.vxref_mps is None and cmd.xiref_radps is None and not cmd.gains


def test_null_key_is_skipped_and_the_others_apply() -> None:
    # MyViz sends null for a variable no widget has set yet; its first message counts.
    cmd = protocol.parse_robot_command('{"vref": 20, "xiref": null, "_crc": 0}')
    assert cmd.vxref_mps == pytest.approx(0.2) and cmd.xiref_radps is None


def test_oversized_robot_message_is_refused() -> None:
    with pytest.raises(protocol.RobotMessageError, match="exceeds"):
        protocol.parse_robot_command('{"vref": 1, "pad": "' + "x" * 70_000 + '"}')


# ------------------------------------------------------------------ /twin schema

VALID_CLIENT = [
    ({"type": "start"}, {}),
    ({"type": "reset"}, {}),
    ({"type": "pause", "paused": True}, {"paused": True}),
    ({"type": "drive", "vref": 20, "xiref": -90.5}, {"vref": 20.0, "xiref": -90.5}),
    ({"type": "push", "direction": "forward", "force": 5},
     {"direction": "forward", "force": 5.0, "duration": 0.1}),
    ({"type": "push", "direction": "back", "force": 0, "duration": 1, "height": 0.05},
     {"direction": "back", "force": 0.0, "duration": 1.0, "height": 0.05}),
    ({"type": "gains", "Kp2": 0.5}, {"Kp2": 0.5}),
    ({"type": "controller", "name": "lqr"}, {"name": "lqr"}),
    ({"type": "preset", "name": "manual"}, {"name": "manual"}),
    ({"type": "scenario", "name": "push"}, {"name": "push"}),
    ({"type": "record", "action": "stop"}, {"action": "stop"}),
    ({"type": "replay", "path": "a.csv"}, {"path": "a.csv"}),
]  # fmt: skip


@pytest.mark.parametrize(("body", "args"), VALID_CLIENT)
def test_valid_client_messages_parse(body: dict[str, object], args: dict[str, object]) -> None:
    cmd = schema.parse_client_message(json.dumps({"v": 1, **body}))
    assert cmd.type == body["type"]
    assert cmd.args == args


INVALID_CLIENT = [
    '{"v": 1, "type": "start"',
    '{"type": "start"}',  # no version
    '{"v": 2, "type": "start"}',
    '{"v": true, "type": "start"}',
    '{"v": 1}',
    '{"v": 1, "type": "jump"}',
    '{"v": 1, "type": "start", "now": true}',  # unknown field
    '{"v": 1, "type": "pause", "paused": 1}',
    '{"v": 1, "type": "drive", "vref": 20}',  # missing xiref
    '{"v": 1, "type": "drive", "vref": "20", "xiref": 0}',
    '{"v": 1, "type": "drive", "vref": 51, "xiref": 0}',
    '{"v": 1, "type": "drive", "vref": NaN, "xiref": 0}',
    '{"v": 1, "type": "push", "direction": "left", "force": 1}',
    '{"v": 1, "type": "push", "direction": "back", "force": 21}',
    '{"v": 1, "type": "push", "direction": "back", "force": 1, "duration": 2}',
    '{"v": 1, "type": "gains"}',
    '{"v": 1, "type": "gains", "Kp2": 6}',
    '{"v": 1, "type": "gains", "kp2": 1}',
    '{"v": 1, "type": "controller", "name": ""}',
    '{"v": 1, "type": "record", "action": "pause"}',
    '{"v": 1, "type": "replay", "path": 3}',
    "[]",
]


@pytest.mark.parametrize("text", INVALID_CLIENT)
def test_invalid_client_messages_are_refused(text: str) -> None:
    with pytest.raises(schema.SchemaError):
        schema.parse_client_message(text)


def test_schema_error_names_the_request_type() -> None:
    with pytest.raises(schema.SchemaError) as info:
        schema.parse_client_message('{"v": 1, "type": "push", "direction": "up", "force": 1}')
    assert info.value.request == "push"
    assert "direction" in str(info.value)


def test_server_builders_pass_the_validator_and_it_refuses_deviations() -> None:
    state_fields = {name: 0.0 for name in schema.STATE_NUMBER_FIELDS}
    state_fields.update({name: False for name in schema.STATE_BOOL_FIELDS})
    state_fields.update(missed=0, ticks=10, controller="stock", preset="document",
                        gains=dict.fromkeys(schema.GAIN_NAMES, 1.0), program="geeros",
                        values={"Temps": 1.0})  # fmt: skip
    good = [
        schema.hello("0.1.0", ["stock"], ["document"], [], "stock", "document"),
        schema.state(state_fields),
        schema.ack("start"),
        schema.ack("record", {"path": "x.csv"}),
        schema.error("bad", "push"),
        schema.event("fall", 1.5),
    ]
    for msg in good:
        assert schema.validate_server_message(json.loads(schema.encode(msg))) == msg
    bad = [
        {**good[1], "theta": math.nan},
        {**good[1], "extra": 1},
        {**good[1], "ticks": -1},
        {**good[1], "gains": {"Kp2": 1.0}},
        {**good[5], "name": "explode"},
        {**good[0], "server": "other"},
        {**good[0], "geometry": {"W": 0.14}},
        {**good[0], "yaw_sign": 2},
        {**good[1], "program": "dance"},
        {**good[1], "values": {"Consigne": 1.0}},  # not a key of Geeros.py
        {**good[2], "v": 2},
    ]
    for msg in bad:
        with pytest.raises(schema.SchemaError):
            schema.validate_server_message(msg)
    with pytest.raises(ValueError):  # NaN never leaves the server
        schema.encode({**good[1], "theta": math.nan})
