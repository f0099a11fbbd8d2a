"""What every lab program on the twin shares: its clock, start-up wait, timeout, key parsing.

A program object is a :class:`~geeros.server.twin.TwinCore` (the twin steps it once per
control period) that also reads the robot's ``/ws`` messages itself (:meth:`receive`) and
writes them (:meth:`ws_message`), with the keys, parsing and formats of
:data:`geeros.robot_programs.PROGRAMS` (``shared/reference/lab-programs.md``, section 2):

* ``Temps`` is the program's clock: time since launch during the 5 s start-up wait (no
  control; commands received meanwhile are stored), then time since the end of the wait,
  the first control step reading 0.02 s (the programs' loop index starts at 1).
* Any valid JSON object restarts the 2 s timeout; keys are read in the program's order,
  ``null`` is skipped (absent), numbers and numeric strings both work (Python's ``int()`` /
  ``float()``: an int key given ``"1.0"`` raises). A value that raises stops the reading:
  the keys read before it stay applied, the rest of the message is lost, as on the robot.
  The twin also refuses non-finite values and magnitudes over :data:`VALUE_LIMIT`, where
  the robot would run on into infinities.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.robot import COMMAND_TIMEOUT_S, CONTROL_PERIOD_S
from geeros.robot_programs import PROGRAMS, AcceptedKey, LabProgram
from geeros.server.protocol import RobotCommand, RobotMessageError

#: Largest magnitude the twin accepts in a lab program's key (the robot has no limit).
VALUE_LIMIT = 1e6
#: ``Temps`` at the first control step after the wait (the loop index starts at 1).
FIRST_STEP_TEMPS_S = 0.02


def read_value(spec: AcceptedKey, value: object) -> float:
    """One received value as the program reads it: ``int()`` or ``float()`` of it.

    Raises
    ------
    RobotMessageError
        The value Python 2 would refuse (``int("1.0")``, ``float("abc")``, a list), or a
        non-finite or absurd one.

    Examples
    --------
    >>> read_value(AcceptedKey("typeSignal", "int", ""), "1"), read_value(
    ...     AcceptedKey("offset", "float", ""), "-1.5")
    (1.0, -1.5)
    >>> read_value(AcceptedKey("moteurint", "int", ""), 1.9)
    1.0
    """
    key = spec.key
    try:
        if isinstance(value, str | int | float):  # bool is an int, as in Python
            if spec.parse == "int":
                number = float(int(value.strip() if isinstance(value, str) else value))
            else:
                number = float(value)
        else:
            raise TypeError(type(value).__name__)
    except (TypeError, ValueError, OverflowError) as exc:
        shown = repr(value)[:40]
        raise RobotMessageError(
            _t(
                "{key!r} = {shown}: {parse}() refuses it ({exc})",
                key=key,
                shown=shown,
                parse=spec.parse,
                exc=exc,
            )
        ) from None
    if not math.isfinite(number) or abs(number) > VALUE_LIMIT:
        raise RobotMessageError(
            _t(
                "{key!r} = {number:g} is not finite or beyond +-{VALUE_LIMIT:g} (refused by the "
                "twin)",
                key=key,
                number=number,
                VALUE_LIMIT=VALUE_LIMIT,
            )
        )
    return number


def fmt(value: float, decimals: int) -> str:
    """The program's ``"%.Nf" % value`` (``-0.00`` included, as Python prints it)."""
    return f"{float(value):.{decimals}f}"


class LabCore:
    """The common part of the lab programs (subclasses: ``_control``, ``_apply``).

    Parameters
    ----------
    name : str
        The program (a key of :data:`~geeros.robot_programs.PROGRAMS`).
    dt : float
        Control period, s.
    """

    def __init__(self, name: str, dt: float = CONTROL_PERIOD_S) -> None:
        self.info: LabProgram = PROGRAMS[name]
        self.control_dt = float(dt)
        self.wait_ticks = round(self.info.startup_wait_s / self.control_dt)
        self.reset()

    # ---- the TwinCore interface

    def reset(self) -> None:
        """The program restarted (its start script): launch state, start-up wait again."""
        self.k = 0
        self.last_message_t = 0.0
        self.temps = 0.0
        self.servo_deg = 45.0
        self._reset_program()

    def start(self) -> None:
        raise GeerosInputError(
            _t(
                "the {name} program ({maker}) has no start: its control runs from the end of the "
                "start-up wait",
                name=self.info.name,
                maker=self.info.maker
            )
        )  # fmt: skip

    def set_references(self, vxref_mps: float, xiref_radps: float) -> None:
        """The cockpit's drive set-points: not read by this program (its keys are)."""

    def push(self, force_N: float, duration_s: float, height_m: float | None = None,
             direction: str = "forward") -> None:  # fmt: skip
        raise GeerosInputError(_t(
            "no push in the {name} program's set-up",
            name=self.info.name
        ))  # fmt: skip

    def set_gain_multipliers(self, **gains: float) -> None:
        """Geeros.py's multipliers: not read by this program."""

    @property
    def t(self) -> float:
        """Time since launch, s (the plant's)."""
        return self.k * self.control_dt

    @property
    def waiting(self) -> bool:
        """In the start-up wait (no control yet)."""
        return self.k < self.wait_ticks

    @property
    def timed_out(self) -> bool:
        """More than 2 s since the last valid message (or the launch)."""
        return self.t - self.last_message_t > COMMAND_TIMEOUT_S

    def receive(self, message: Mapping[str, Any]) -> RobotCommand:
        """Read one ``/ws`` message (already a JSON object); see the module's docstring.

        Returns
        -------
        RobotCommand
            What the twin applies itself (the servo angle); set-points and gains are the
            program's own.

        Raises
        ------
        RobotMessageError
            A value the program refuses; the keys before it are applied.
        """
        self.last_message_t = self.t
        servo = None
        for spec in self.info.accepted:
            value = message.get(spec.key)
            if value is None:
                continue
            number = read_value(spec, value)
            if spec.key == "servoref":
                servo = self.servo_deg = number
            else:
                self._apply(spec.key, number)
        return RobotCommand(servo_deg=servo)

    def step(self) -> dict[str, Any]:
        """One control period; the tick's signals (names of ``SimResult``)."""
        if self.waiting:
            self.temps = self.t
            tick = self._idle()
        else:
            self.temps = FIRST_STEP_TEMPS_S + (self.k - self.wait_ticks) * self.control_dt
            tick = self._control()
        tick["t"] = self.t
        tick["Temps"] = self.temps
        self.k += 1
        return tick

    def ws_message(self, tick: Mapping[str, Any] | None = None) -> dict[str, str]:
        """The program's ``/ws`` message now: every key, ``"%.Nf"`` strings."""
        values = self._values()
        return {s.key: fmt(values.get(s.key, 0.0), s.decimals) for s in self.info.sent}

    def initial_tick(self) -> dict[str, Any]:
        """The state before the first step."""
        tick = self._idle()
        tick.update(t=0.0, Temps=0.0)
        return tick

    # ---- for subclasses

    def _reset_program(self) -> None:
        raise NotImplementedError

    def _apply(self, key: str, value: float) -> None:
        raise NotImplementedError

    def _idle(self) -> dict[str, Any]:
        raise NotImplementedError

    def _control(self) -> dict[str, Any]:
        raise NotImplementedError

    def _values(self) -> dict[str, float]:
        raise NotImplementedError


def base_tick(**signals: float) -> dict[str, Any]:
    """A tick with every field the cockpit's ``state`` reads (0 unless given)."""
    names = ("x_m", "y_m", "psi", "theta_m", "theta", "v_m", "omega", "xi", "theta_est",
             "V_RD", "V_RG", "V_RD_cmd", "V_RG_cmd", "vxref", "xiref", "omega_RD",
             "omega_RG")  # fmt: skip
    tick: dict[str, Any] = dict.fromkeys(names, 0.0)
    tick.update(signals)
    tick.setdefault("running", 1.0)
    tick.setdefault("fallen", False)
    return tick
