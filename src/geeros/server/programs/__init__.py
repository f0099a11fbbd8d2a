"""The robot's programs on the twin, one object per program behind one interface.

Each program is a :class:`~geeros.server.twin.TwinCore` the twin steps once per control
period, which also reads and writes the robot's ``/ws`` messages itself:

* ``info``: its :class:`~geeros.robot_programs.LabProgram` (keys, formats, periods,
  dashboard);
* ``receive(message) -> RobotCommand``: one decoded ``/ws`` message (or the cockpit's
  ``ws`` command); what the twin applies itself comes back (set-points and multipliers
  of the balancing program, the servo angle); raises ``RobotMessageError``;
* ``ws_message(tick) -> dict``: the program's message now, strings with its decimals;
* ``control_dt``: its period.

Programs (:data:`geeros.robot_programs.PROGRAMS`): ``tension``
(:class:`~geeros.server.programs.stand.TensionProgram`), ``vitesse``
(:class:`~geeros.server.programs.stand.VitesseProgram`), ``geeros`` (the engine's core with
:class:`~geeros.server.programs.balance.BalanceProgram`), ``boules``
(:class:`~geeros.server.programs.casters.BoulesProgram`), ``angle``
(:class:`~geeros.server.programs.heading.AngleProgram`).
"""

from __future__ import annotations

from geeros.robot_programs import DEFAULT_PROGRAM, PROGRAMS

__all__ = ["DEFAULT_PROGRAM", "PROGRAMS", "make_lab_program"]


def make_lab_program(name: str, params: object, equations: str | None = None) -> object:
    """The program object of a lab program other than ``geeros``.

    Raises
    ------
    KeyError
        ``name`` is ``geeros`` or unknown (the twin's factory checks first).
    """
    from geeros.params import ParameterSet

    if not isinstance(params, ParameterSet):
        raise TypeError("params must be a ParameterSet")
    if name == "tension":
        from geeros.server.programs.stand import TensionProgram

        return TensionProgram(params)
    if name == "vitesse":
        from geeros.server.programs.stand import VitesseProgram

        return VitesseProgram(params)
    if name == "boules":
        from geeros.server.programs.casters import BoulesProgram

        return BoulesProgram(params)
    if name == "angle":
        from geeros.server.programs.heading import AngleProgram

        return AngleProgram(params, equations)
    raise KeyError(name)
