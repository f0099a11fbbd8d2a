"""Geeros.py (``geeros``): the balancing program, the engine's stock robot.

:class:`BalanceProgram` is :class:`~geeros.server.twin.SimulationCore` (the twin's core
since the first version) with the robot's ``/ws`` messages of Geeros.py:
:func:`geeros.server.protocol.robot_command` reads them (the twin applies the set-points
with its 2 s timeout, the multipliers and the servo), :func:`~geeros.server.protocol.
robot_message` writes them.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from geeros.robot_programs import PROGRAMS
from geeros.server import protocol
from geeros.server.protocol import RobotCommand


class BalanceProgram:
    """Mixin for the engine's core: Geeros.py's ``/ws`` keys (see the module's docstring)."""

    info = PROGRAMS["geeros"]

    def receive(self, message: Mapping[str, Any]) -> RobotCommand:
        """Read one decoded ``/ws`` message; the twin applies what it sets."""
        return protocol.robot_command(message)

    def ws_message(self, tick: Mapping[str, Any]) -> dict[str, str]:
        """Geeros.py's message for the twin's tick."""
        return protocol.robot_message(tick)
