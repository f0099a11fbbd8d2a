"""The robot's specification (geeros.robot) is the one source: generated files, ABI, units."""

from __future__ import annotations

import ctypes
import math
import shutil
import subprocess

import pytest

from geeros import robot
from geeros.control.controllers import STOCK_K_B, STOCK_K_Y, StockController
from geeros.control.program import ProgramConstants
from geeros.server import protocol, schema, twin
from geeros.sim import fast
from geeros.sim.actuators import ActuatorConfig
from geeros.sim.references import SPEED_SCALE, YAW_SCALE


def test_committed_generated_files_are_current() -> None:
    # sim/_fastloop_spec.h and web/src/spec.generated.ts, regenerated in memory and
    # compared byte for byte (python -m geeros.robot --check).
    assert robot.main(["--check"]) == 0


def test_check_fails_on_a_stale_file(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # The check must be able to fail: a copy of the header with one constant changed.
    stale = tmp_path / "_fastloop_spec.h"
    stale.write_text(robot.render_c_header().replace("400.0", "401.0"))
    ts = tmp_path / "spec.generated.ts"
    ts.write_text(robot.render_typescript())
    monkeypatch.setattr(robot, "C_HEADER", stale)
    monkeypatch.setattr(robot, "TS_MODULE", ts)
    assert robot.main(["--check"]) == 1


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_ctypes_mirror_has_the_c_layout(tmp_path) -> None:  # type: ignore[no-untyped-def]
    # The C compiler's offsetof of every field of the generated header against ctypes'
    # offsets of the structures geeros.sim.fast builds from the same description.
    lines = ["#include <stdio.h>", "#include <stddef.h>", f'#include "{robot.C_HEADER}"',
             "int main(void) {"]  # fmt: skip
    for struct, fields in (("geeros_fast_config", robot.FAST_CONFIG_FIELDS),
                           ("geeros_fast_arrays", robot.FAST_ARRAYS_FIELDS),
                           ("geeros_fast_state", robot.FAST_STATE_FIELDS)):  # fmt: skip
        lines.append(f'printf("{struct} %zu\\n", sizeof({struct}));')
        for name, _, _ in fields:
            lines.append(f'printf("{name} %zu\\n", offsetof({struct}, {name}));')
    lines.append("return 0; }")
    src = tmp_path / "layout.c"
    src.write_text("\n".join(lines))
    exe = tmp_path / "layout"
    subprocess.run(["cc", "-std=c99", "-o", str(exe), str(src)], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    c_layout = [tuple(line.split()) for line in out.splitlines()]
    py_layout = []
    for cls, struct in ((fast._Config, "geeros_fast_config"), (fast._Arrays, "geeros_fast_arrays"),
                        (fast._State, "geeros_fast_state")):  # fmt: skip
        py_layout.append((struct, str(ctypes.sizeof(cls))))
        py_layout += [(name, str(getattr(cls, name).offset)) for name, _ in cls._fields_]
    assert c_layout == py_layout


def test_the_facts_are_read_from_the_spec() -> None:
    # One definition: every former copy now reads geeros.robot.
    assert STOCK_K_B.tolist() == [-23.3, -15.3, -1.87, -6.8]  # Geeros.py v3.1's gains
    assert STOCK_K_Y.tolist() == [0.0, 2.14]
    assert StockController().gains_in == robot.STOCK_GAINS
    assert tuple(protocol.GAIN_KEYS.values()) == robot.MULTIPLIERS == schema.GAIN_NAMES
    assert twin.COMMAND_TIMEOUT_S == robot.COMMAND_TIMEOUT_S == 2.0  # the program's 2 s
    pc = ProgramConstants()
    assert (pc.R, pc.W, pc.pi, pc.counts_per_rev) == (0.045, 0.14, 3.141592, 816.0)
    a = ActuatorConfig()
    assert (a.v_batt, a.v_batt_floor, a.v_limit) == (7.4, 6.4, 6.0)
    assert (SPEED_SCALE, YAW_SCALE) == (robot.M_PER_CM, robot.DASHBOARD_YAW_SCALE)


def test_yaw_conventions_agree_between_dashboard_protocol_and_model() -> None:
    # The program's yaw is > 0 turning right (ximes = -(omegaDroit - omegaGauche) R / W),
    # the model's > 0 left: a dashboard command of +30 deg/s is -30 deg/s in the model.
    xi = robot.yaw_rate_from_dashboard(30.0)
    assert xi == pytest.approx(-math.radians(30.0), rel=1e-15)
    cmd = protocol.parse_robot_command('{"xiref": 30, "vref": 20}')
    assert cmd.xiref_radps == xi  # the protocol converts with the same function
    assert cmd.vxref_mps == robot.speed_from_dashboard(20.0) == pytest.approx(0.2)
    frame = protocol.robot_message({"xi_meas": xi})
    assert frame["Vitesse de rotation"] == "30.00"  # sent back in the program's sign
    assert robot.yaw_rate_to_program(robot.yaw_rate_from_program(0.7)) == 0.7
    assert robot.speed_to_dashboard(0.3) == pytest.approx(30.0, rel=1e-15)


def test_state_indices_follow_the_state_table() -> None:
    # numeric.IX names the columns of x in the order of the documented state table.
    from geeros.model.numeric import CURRENTS, IX, STATES

    assert [m.name for m in IX] == [s.name for s in STATES + CURRENTS]
    assert [int(m) for m in IX] == list(range(len(STATES) + len(CURRENTS)))
