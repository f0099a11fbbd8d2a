"""The robot as a MuJoCo model (MJCF): a free body, two wheels on hinges, two motors.

:func:`export_mjcf` turns a :class:`~geeros.params.ParameterSet` into MJCF text (it writes
XML and never imports MuJoCo) together with the maps between the project's state
(:data:`geeros.model.numeric.STATES`) and MuJoCo's ``qpos``/``qvel``.
:meth:`MjcfModel.simulate` runs the model open loop in MuJoCo, imported only there
(``mujoco`` from PyPI is a test dependency, not a runtime one).

What is built, in the model's conventions (x forward, y to the left, z up; ``theta > 0``
leaning forward, ``psi > 0`` turning left, the right wheel ``RD`` at ``-W/2``):

====================== =========================================================
``body``               free joint ``root``, frame origin at the axle centre (so
                       ``qpos[0:3]`` is ``(x_m, y_m, R)``); mass ``M`` with its
                       centre ``a/2`` up the body's axis; central inertia
                       ``J_roll`` about x (forward), ``J_theta`` about y
                       (lateral), ``J_psi`` about z (the body's long axis).
``wheel_RD/RG``        bodies at ``(0, -W/2, 0)`` / ``(0, +W/2, 0)`` in the body
                       frame; mass ``m``; inertia ``J_W`` about the axle,
                       ``J_Wd`` about a diameter.
joints ``wheel_RD/RG`` hinges about the body's y axis, relative to the body
                       (``theta_RD = theta + q_RD``); damping
                       ``beta = n^2 K_t K_b / R_m + d`` (back-EMF and the motor's
                       viscous friction, eqs. 26-31); armature ``n^2 J_m`` (the
                       rotor, which turns at ``n q'``, eq. 18).
motors ``V_RD/V_RG``   ``ctrl`` = the motor voltage (V), gear ``n K_t / R_m``:
                       torque ``n K_t V / R_m`` on the wheel, the opposite on the
                       body (eqs. 26-28). No voltage limit, as in the model.
``f_w_RD/f_w_RG``      only when ``f_w > 0``: actuators with a site transmission
                       at each axle and force ``-f_w`` times their velocity, i.e.
                       a torque ``-f_w theta_RD'`` about the axle from the
                       ground, the ``f_w`` term of eqs. (26)-(27); their ``ctrl``
                       has no effect.
``tyre_RD/RG``         collision spheres of radius ``R`` at the wheel centres:
                       one contact point under each axle end (the seed's point
                       contact); condim 3 (no torsional or rolling friction),
                       friction 10, elliptic cones.
``floor``              a plane at z = 0.
====================== =========================================================

Rigid bodies only. MuJoCo refuses an inertia in which one principal moment exceeds the
sum of the other two. The part of a wheel's angular velocity perpendicular to its axle is
the body's own, so the wheels' diameter inertia acts exactly as body inertia about x and
z: when ``J_Wd < J_W/2`` (the least a rigid wheel has, a thin disc) the wheels get
``J_W/2`` and the body's ``J_roll`` and ``J_psi`` give up ``2 (J_W/2 - J_Wd)``, with the
same equations of motion. A body that still is not rigid, as the seed's (eq. 56:
``J_roll = J_psi`` with ``J_theta = 5 J_psi``), is refused with the bound to meet.

Contacts. MuJoCo's contacts are soft: a contact's acceleration is driven to
``-b v - k r`` with the time constant ``tau = 2 h`` (the stiffest its ``refsafe`` allows),
and the solver leaves out the velocity-product part of the contact point's acceleration,
so a tyre settles ``tau^2`` times that part away from its rest depth. Two choices follow:

* the free joint's origin is the axle centre, not the centre of mass: the axle's own
  centripetal acceleration about the centre of mass is then no velocity-product term,
  and the wheels neither creep forward nor sink as the body pitches (with the origin at
  the centre of mass, the times of a fall were 3.4e-5 late; here 6e-8);
* impedance 0.99, not MuJoCo's largest 0.9999: the tyres rest deeper (6.6e-9 m instead
  of 6.6e-11 m at h = 1e-4 s) than the lift a turn while pitching causes
  (``tau^2 W/2 |psi' theta'|``, about 1e-8 m), so a tyre never leaves the floor for a
  step; ``impratio = 100`` keeps the friction as stiff. The depth, at most 5e-8 m in the
  tests, shortens the rolling radius by half of it (the contact point lies midway).

The residual, about 1e-6 relative at h = 1e-4 s (``docs/mujoco.md``), is of the order of
``tau``: halving the time step about halves it.

Examples
--------
>>> from geeros.params import preset
>>> mj = export_mjcf(preset("rigid"))
>>> mj.xml.splitlines()[0]
'<mujoco model="geeros">'
>>> qpos, qvel = mj.to_mujoco([0.2, 0, 0, 0, 0.1, 0, 0, 0])  # x_m = 0.2 m, theta = 0.1 rad
>>> qpos[:3].tolist()  # the free joint's origin: the axle centre, at height R
[0.2, 0.0, 0.045]
>>> [round(float(v), 12) + 0.0 for v in mj.from_mujoco(qpos, qvel)]
[0.2, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from xml.sax.saxutils import escape

import numpy as np

from geeros.errors import GeerosInputError, ParameterError
from geeros.i18n import _t
from geeros.model.numeric import IX
from geeros.params import ParameterSet

#: The contacts' impedance (MuJoCo allows up to 0.9999; see the module docstring).
IMPEDANCE = 0.99
#: The friction's regulariser is the normal's divided by this: friction as stiff as 0.9999.
IMPRATIO = 100.0
#: Friction coefficient of the tyres on the floor: high, so that the wheels never slide.
FRICTION = 10.0
#: Allowed MuJoCo time steps (s).
TIMESTEP_RANGE = (1e-6, 1e-2)
#: The wheels, in qpos/qvel order.
SIDES = ("RD", "RG")
#: qpos layout: free joint (axle centre x, y, z; quaternion w, x, y, z), hinges RD, RG.
QPOS_NAMES = ("x_m", "y_m", "z_m", "q_w", "q_x", "q_y", "q_z", "q_RD", "q_RG")
#: qvel layout: the axle centre's velocity (world frame), the body's angular velocity (in
#: the body frame, as MuJoCo holds a free joint's), hinge rates.
QVEL_NAMES = ("vx_m", "vy_m", "vz_m", "w_x", "w_y", "w_z", "dq_RD", "dq_RG")


@dataclass(frozen=True)
class MujocoTrajectory:
    """An open-loop MuJoCo run, sampled at every time step.

    Attributes
    ----------
    t : ndarray (n+1,)
        Time (s).
    x : ndarray (n+1, 8)
        The project's state (:data:`geeros.model.numeric.STATES`), ``psi`` unwrapped.
    qpos, qvel : ndarray (n+1, 9), (n+1, 8)
        MuJoCo's coordinates (:data:`QPOS_NAMES`, :data:`QVEL_NAMES`).
    depth : ndarray (n+1, 2)
        How far each tyre (RD, RG) is inside the floor (m); 0 without contact.
    """

    t: np.ndarray
    x: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    depth: np.ndarray


@dataclass(frozen=True)
class MjcfModel:
    """An exported MJCF model and the maps between its coordinates and the project's.

    Attributes
    ----------
    xml : str
        The MJCF document.
    params : ParameterSet
        The parameters it was built from.
    timestep : float
        MuJoCo's integration time step (s).
    body_inertia : tuple of float
        The body's principal inertias written to MJCF, about x, y, z (kg m^2).
    wheel_diameter_inertia : float
        Each wheel's inertia about a diameter written to MJCF (kg m^2).
    """

    xml: str
    params: ParameterSet
    timestep: float
    body_inertia: tuple[float, float, float]
    wheel_diameter_inertia: float

    def to_mujoco(self, x: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's ``(qpos, qvel)`` for the project's state ``x`` (``(8,)`` or ``(N, 8)``).

        The axle is put at height ``R`` (the tyres just touching the floor). The hinge
        angles follow eq. (3), ``theta_RD = theta_m + W psi / (2 R)``,
        ``theta_RG = theta_m - W psi / (2 R)``, less the body's tilt.
        """
        x = np.asarray(x, dtype=float)
        if x.ndim == 0 or x.shape[-1] != 8:
            raise GeerosInputError(_t("a state has 8 values, got shape {shape}", shape=x.shape))
        p = self.params
        x_m, y_m, psi, theta_m, theta, v_m, omega, xi = (x[..., k] for k in range(8))
        c, s = np.cos(theta), np.sin(theta)
        cp, sp = np.cos(psi), np.sin(psi)
        ch, sh = np.cos(theta / 2), np.sin(theta / 2)
        cph, sph = np.cos(psi / 2), np.sin(psi / 2)
        spin = p.W / (2 * p.R)
        qpos = np.stack(
            [
                x_m,
                y_m,
                p.R + 0 * x_m,
                cph * ch,  # the quaternion of Rz(psi) Ry(theta)
                -sph * sh,
                cph * sh,
                sph * ch,
                theta_m + spin * psi - theta,
                theta_m - spin * psi - theta,
            ],
            axis=-1,
        )
        qvel = np.stack(
            [
                v_m * cp,  # the axle centre's velocity, eqs. (4)-(5)
                v_m * sp,
                0 * v_m,
                -xi * s,  # Ry(theta)^T (omega e_y + xi e_z): the body frame
                omega,
                xi * c,
                v_m / p.R + spin * xi - omega,
                v_m / p.R - spin * xi - omega,
            ],
            axis=-1,
        )
        return qpos, qvel

    def from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """The project's state from MuJoCo's ``qpos`` ``(..., 9)`` and ``qvel`` ``(..., 8)``.

        The attitude is read as yaw, pitch, roll, ``Rz(psi) Ry(theta) Rx(phi)``; the
        contacts hold the roll ``phi`` near zero (below 1e-6 rad in the tests) and it is
        dropped. ``psi`` is in ``(-pi, pi]``: unwrap time series (:func:`numpy.unwrap`).
        """
        qpos = np.asarray(qpos, dtype=float)
        qvel = np.asarray(qvel, dtype=float)
        p = self.params
        w, qx, qy, qz = (qpos[..., k] for k in range(3, 7))
        norm2 = w * w + qx * qx + qy * qy + qz * qz
        r00 = 1 - 2 * (qy * qy + qz * qz) / norm2
        r10 = 2 * (qx * qy + w * qz) / norm2
        r20 = 2 * (qx * qz - w * qy) / norm2
        r21 = 2 * (qy * qz + w * qx) / norm2
        r22 = 1 - 2 * (qx * qx + qy * qy) / norm2
        psi = np.arctan2(r10, r00)
        theta = np.arctan2(-r20, np.hypot(r00, r10))
        phi = np.arctan2(r21, r22)
        wy, wz = qvel[..., 4], qvel[..., 5]
        omega = wy * np.cos(phi) - wz * np.sin(phi)
        xi = (wy * np.sin(phi) + wz * np.cos(phi)) / np.cos(theta)
        x_m, y_m = qpos[..., 0], qpos[..., 1]
        theta_m = theta + (qpos[..., 7] + qpos[..., 8]) / 2
        v_m = p.R * (omega + (qvel[..., 6] + qvel[..., 7]) / 2)
        return np.stack([x_m, y_m, psi, theta_m, theta, v_m, omega, xi], axis=-1)

    def simulate(
        self, x0: Sequence[float] | np.ndarray, u: Sequence[float], duration: float
    ) -> MujocoTrajectory:
        """Run the model open loop in MuJoCo from ``x0`` with voltages ``u = [V_RD, V_RG]``.

        Imports ``mujoco`` (``pip install mujoco``); records every time step.

        Raises
        ------
        GeerosInputError
            If MuJoCo is not installed, the duration is not positive and finite, or ``u``
            is not two finite voltages.
        """
        try:
            import mujoco
        except ModuleNotFoundError:
            raise GeerosInputError(
                _t("running the MJCF model needs MuJoCo: pip install mujoco")
            ) from None
        if not (math.isfinite(duration) and duration > 0):
            raise GeerosInputError(
                _t("duration must be a positive number of seconds: {duration!r}", duration=duration)
            )
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (8,) or not np.all(np.isfinite(x0)):
            raise GeerosInputError(_t("x0 must be one state of 8 finite values, got {x0!r}", x0=x0))
        volts = np.asarray(u, dtype=float)
        if volts.shape != (2,) or not np.all(np.isfinite(volts)):
            raise GeerosInputError(_t("u must be two finite voltages [V_RD, V_RG], got {u!r}", u=u))
        model = mujoco.MjModel.from_xml_string(self.xml)
        data = mujoco.MjData(model)
        data.qpos[:], data.qvel[:] = self.to_mujoco(x0)
        data.ctrl[:2] = volts
        n = round(duration / self.timestep)
        tyres = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"tyre_{s}") for s in SIDES]
        qpos = np.empty((n + 1, model.nq))
        qvel = np.empty((n + 1, model.nv))
        depth = np.zeros((n + 1, 2))
        mujoco.mj_forward(model, data)
        for k in range(n + 1):
            if k:
                mujoco.mj_step(model, data)
            qpos[k] = data.qpos
            qvel[k] = data.qvel
            if data.ncon:
                geoms = data.contact.geom[: data.ncon]
                dist = data.contact.dist[: data.ncon]
                for j, tyre in enumerate(tyres):
                    mine = (geoms == tyre).any(axis=1)
                    if mine.any():
                        depth[k, j] = -dist[mine].min()
        x = self.from_mujoco(qpos, qvel)
        x[:, IX.psi] = np.unwrap(x[:, IX.psi])
        return MujocoTrajectory(np.arange(n + 1) * self.timestep, x, qpos, qvel, depth)


def _num(v: float) -> str:
    """A number as MJCF text, exactly (the shortest text that reads back the same double)."""
    return repr(float(v))


def rigid_inertias(params: ParameterSet) -> tuple[tuple[float, float, float], float]:
    """The body's principal inertias (x, y, z) and the wheels' diameter inertia for MJCF.

    The wheels get ``max(J_Wd, J_W/2)`` about a diameter; what that adds is taken from the
    body's ``J_roll`` and ``J_psi`` (the same dynamics, see the module docstring).

    Raises
    ------
    ParameterError
        If the body is then not a rigid body (a principal inertia not positive, or larger
        than the sum of the other two); the message names the bound to meet.
    """
    J_roll, J_Wd = params.J_roll, params.J_Wd
    J_d = max(J_Wd, params.J_W / 2)
    moved = 2 * (J_d - J_Wd)  # two wheels' worth, about the body's x and z axes
    body = (J_roll - moved, params.J_theta, params.J_psi - moved)
    names = ("J_roll", "J_theta", "J_psi")
    # MuJoCo's own test, on the same doubles: I_i + I_j < I_k is refused.
    others = ((1, 2), (0, 2), (0, 1))
    bad = [k for k, (i, j) in enumerate(others) if body[k] <= 0 or body[i] + body[j] < body[k]]
    if not bad:
        return body, J_d
    k = bad[0]
    i, j = (n for n in range(3) if n != k)
    given = f"J_roll = {J_roll:g}, J_theta = {params.J_theta:g}, J_psi = {params.J_psi:g} kg m^2"
    if moved:
        given = _t(
            "{given}, less {moved:g} from J_roll and J_psi since J_Wd = {J_Wd:g} is below"
            " J_W/2 = {half:g}, a thin disc's",
            given=given,
            moved=moved,
            J_Wd=J_Wd,
            half=params.J_W / 2,
        )
    need_roll = params.J_theta - params.J_psi + 2 * moved
    hint = ""
    if names[k] == "J_theta":
        hint = _t("; J_roll >= {need_roll:g} is needed (or --preset rigid)", need_roll=need_roll)
        if J_roll == params.J_psi:
            hint += _t(". The seed's J_roll = J_psi (eq. 56) is not a rigid body's")
    raise ParameterError(
        _t(
            "MuJoCo simulates rigid bodies only, and the body's inertia ({given}) is not one: "
            "{names} = {body:g} must be positive and at most {names2} + {names3} = "
            "{value:g}{hint}",
            given=given,
            names=names[k],
            body=body[k],
            names2=names[i],
            names3=names[j],
            value=body[i] + body[j],
            hint=hint,
        )
    )


def export_mjcf(params: ParameterSet, *, timestep: float = 1e-4) -> MjcfModel:
    """The robot as an MJCF model, with the maps between its state and the project's.

    Parameters
    ----------
    params : ParameterSet
        The robot's parameters; the body must be a rigid body (see the module docstring).
    timestep : float
        MuJoCo's time step (s), in ``[1e-6, 1e-2]``; the contacts' time constant is twice
        this. The default, 1e-4 s, gives the agreement measured in ``docs/mujoco.md``.

    Returns
    -------
    MjcfModel

    Raises
    ------
    ParameterError
        If the body's inertia is not a rigid body's.
    GeerosInputError
        If the time step is out of range.
    """
    lo, hi = TIMESTEP_RANGE
    ok = isinstance(timestep, int | float) and not isinstance(timestep, bool)
    if not (ok and math.isfinite(timestep) and lo <= timestep <= hi):
        raise GeerosInputError(
            _t(
                "MuJoCo time step {timestep!r} s is outside [{lo:g}, {hi:g}] s",
                timestep=timestep,
                lo=lo,
                hi=hi,
            )
        )
    p = params
    (J_x, J_y, J_z), J_d = rigid_inertias(p)
    beta = p.n**2 * p.K_t * p.K_b / p.R_m + p.d
    gear = p.n * p.K_t / p.R_m
    h = p.a / 2
    contact = (
        f'condim="3" friction="{_num(FRICTION)} 0 0" solref="{_num(2 * timestep)} 1"'
        f' solimp="{_num(IMPEDANCE)} {_num(IMPEDANCE)} 0.001 0.5 2"'
    )
    note = [
        f"Written by geeros export mjcf (geeros.export.mjcf) from the parameter set {p.name!r}.",
        "SI units; x forward, y left, z up; theta > 0 leaning forward; psi > 0 turning left.",
        "ctrl[0], ctrl[1] = V_RD, V_RG (V); hinge damping n^2 K_t K_b / R_m + d (back-EMF",
        "and motor friction), armature n^2 J_m (rotor), motor gear n K_t / R_m.",
    ]
    if J_d != p.J_Wd:
        note += [
            f"J_Wd = {p.J_Wd!r} < J_W/2: the wheels get J_W/2 and the body's J_roll and J_psi",
            f"give up 2 (J_W/2 - J_Wd) = {2 * (J_d - p.J_Wd)!r}: the same dynamics.",
        ]
    if p.f_w > 0:
        note.append("f_w_RD, f_w_RG: torque -f_w theta_RD' from the ground (no ctrl).")
    lines = [
        '<mujoco model="geeros">',
        "  <!--",
        *(f"    {escape(line).replace('--', '- -')}" for line in note),
        "  -->",
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{_num(timestep)}" integrator="RK4" gravity="0 0 {_num(-p.g)}"',
        f'          cone="elliptic" impratio="{_num(IMPRATIO)}" solver="Newton" iterations="100"',
        '          tolerance="1e-12"/>',
        "  <worldbody>",
        f'    <geom name="floor" type="plane" size="0 0 1" contype="0" conaffinity="1" {contact}/>',
        f'    <body name="body" pos="0 0 {_num(p.R)}">',
        '      <freejoint name="root"/>',
        f'      <inertial pos="0 0 {_num(h)}" mass="{_num(p.M)}"'
        f' diaginertia="{_num(J_x)} {_num(J_y)} {_num(J_z)}"/>',
        f'      <geom name="chassis" type="box" pos="0 0 {_num(h)}" size="{_num(0.2 * p.a)}'
        f' {_num(0.4 * p.W)} {_num(h)}" contype="0" conaffinity="0" rgba="0.2 0.4 0.8 1"/>',
    ]
    for side, y in zip(SIDES, (-p.W / 2, p.W / 2), strict=True):
        lines += [
            f'      <body name="wheel_{side}" pos="0 {_num(y)} 0">',
            f'        <joint name="wheel_{side}" type="hinge" axis="0 1 0"'
            f' damping="{_num(beta)}" armature="{_num(p.n**2 * p.J_m)}"/>',
            f'        <inertial pos="0 0 0" mass="{_num(p.m)}"'
            f' diaginertia="{_num(J_d)} {_num(p.J_W)} {_num(J_d)}"/>',
            f'        <geom name="tyre_{side}" type="sphere" size="{_num(p.R)}" group="3"'
            f' contype="1" conaffinity="0" {contact}/>',
            f'        <geom name="rim_{side}" type="cylinder" size="{_num(p.R)} 0.005"'
            ' zaxis="0 1 0" contype="0" conaffinity="0" rgba="0.1 0.1 0.1 1"/>',
            f'        <site name="axle_{side}"/>',
            "      </body>",
        ]
    lines += ["    </body>", "  </worldbody>", "  <actuator>"]
    for side in SIDES:
        lines.append(f'    <motor name="V_{side}" joint="wheel_{side}" gear="{_num(gear)}"/>')
    if p.f_w > 0:
        for side in SIDES:
            lines.append(
                f'    <general name="f_w_{side}" site="axle_{side}" gear="0 0 0 0 1 0"'
                f' gainprm="0" biastype="affine" biasprm="0 0 {_num(-p.f_w)}"/>'
            )
    lines += ["  </actuator>", "</mujoco>", ""]
    return MjcfModel("\n".join(lines), p, float(timestep), (J_x, J_y, J_z), J_d)
