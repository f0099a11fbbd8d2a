"""The numeric Geeros model, generated from the symbolic derivation (no hand-typed physics).

State vector (rigid variant, inductance neglected as in eqs. 29-30 of the seed):

===== ========= ======================================= ======= ==========================
index symbol    meaning                                 unit    convention
===== ========= ======================================= ======= ==========================
0     x_m       axle centre, x (eqs. 4, 7)              m       world frame
1     y_m       axle centre, y (eq. 5)                  m       world frame, left of x
2     psi       yaw angle (eq. 2)                       rad     > 0 turning left
3     theta_m   mean wheel angle (eq. 1)                rad     > 0 rolling forward
4     theta     body tilt from vertical                 rad     > 0 leaning forward
5     v_m       axle speed, R dtheta_m/dt (eq. 47)      m/s     > 0 forward
6     omega     tilt rate, dtheta/dt (eq. 48)           rad/s
7     xi        yaw rate, dpsi/dt (eq. 49)              rad/s   > 0 turning left
8     i_RD      right motor current (inductance only)   A
9     i_RG      left motor current (inductance only)    A
===== ========= ======================================= ======= ==========================

Inputs ``V_RD``, ``V_RG`` (V) are the right and left motor voltages. The seed's
``V_x = (V_RD + V_RG)/2`` and ``V_psi = (V_RD - V_RG)/2`` (eqs. 41-43) are available through
:func:`V_from_Vx_Vpsi` and :func:`Vx_Vpsi_from_V`. The disturbance ``w`` holds external
generalised forces ``Q_theta_m``, ``Q_theta``, ``Q_psi`` (N m) added to eqs. (23)-(25).

Every function is vectorised over leading batch axes: ``x`` may be ``(8,)`` or ``(N, 8)``,
parameters ``(17,)`` (shared) or ``(N, 17)`` (one set per robot).

Examples
--------
>>> import numpy as np
>>> from geeros.params import preset
>>> model = GeerosModel(preset("document"))
>>> dx = model.f(0.0, np.zeros(8), np.array([1.0, 1.0]))
>>> round(float(dx[5]), 6)  # dv_m/dt for V_x = 1 V from rest: the V_x coefficient of (60)
0.847986
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from geeros.errors import GeerosInputError
from geeros.model import _kernels, ckernels
from geeros.params import PARAMETER_NAMES, ParameterSet

Variant = Literal["rigid", "inductance"]


@dataclass(frozen=True)
class Signal:
    """A named quantity: state, input or disturbance component."""

    name: str
    unit: str
    meaning: str


STATES: tuple[Signal, ...] = (
    Signal("x_m", "m", "axle centre position, x"),
    Signal("y_m", "m", "axle centre position, y"),
    Signal("psi", "rad", "yaw angle"),
    Signal("theta_m", "rad", "mean wheel angle"),
    Signal("theta", "rad", "tilt angle"),
    Signal("v_m", "m/s", "longitudinal speed R dtheta_m/dt"),
    Signal("omega", "rad/s", "tilt rate"),
    Signal("xi", "rad/s", "yaw rate"),
)
CURRENTS: tuple[Signal, ...] = (
    Signal("i_RD", "A", "right motor current"),
    Signal("i_RG", "A", "left motor current"),
)
INPUTS: tuple[Signal, ...] = (
    Signal("V_RD", "V", "right motor voltage"),
    Signal("V_RG", "V", "left motor voltage"),
)
DISTURBANCES: tuple[Signal, ...] = (
    Signal("Q_theta_m", "N m", "external generalised force on theta_m"),
    Signal("Q_theta", "N m", "external generalised force on theta"),
    Signal("Q_psi", "N m", "external generalised force on psi"),
)
STATE_NAMES = tuple(s.name for s in STATES)
INPUT_NAMES = tuple(s.name for s in INPUTS)
IX = {s.name: k for k, s in enumerate(STATES + CURRENTS)}


def states_of(variant: Variant) -> tuple[Signal, ...]:
    """State signals of a model variant."""
    return STATES + CURRENTS if variant == "inductance" else STATES


def V_from_Vx_Vpsi(V_x: np.ndarray | float, V_psi: np.ndarray | float) -> np.ndarray:
    """Motor voltages ``[V_RD, V_RG]`` from the seed's ``V_x``, ``V_psi`` (eq. 43)."""
    return np.stack(np.broadcast_arrays(np.add(V_x, V_psi), np.subtract(V_x, V_psi)), axis=-1)


def Vx_Vpsi_from_V(u: np.ndarray) -> np.ndarray:
    """``[V_x, V_psi]`` from motor voltages ``[V_RD, V_RG]`` (eqs. 41-42)."""
    u = np.asarray(u, dtype=float)
    return np.stack([(u[..., 0] + u[..., 1]) / 2, (u[..., 0] - u[..., 1]) / 2], axis=-1)


def params_array(params: ParameterSet | Sequence[ParameterSet] | np.ndarray) -> np.ndarray:
    """Parameters as a float array ``(17,)`` or ``(N, 17)`` in ``PARAMETER_NAMES`` order."""
    if isinstance(params, ParameterSet):
        return params.as_array()
    if isinstance(params, np.ndarray):
        arr = np.asarray(params, dtype=np.float64)
    else:
        arr = np.stack([p.as_array() for p in params])
    if arr.shape[-1] != len(PARAMETER_NAMES):
        raise GeerosInputError(f"parameter array must end in {len(PARAMETER_NAMES)} values")
    return arr


_RHS = {"rigid": _kernels.rigid_rhs, "inductance": _kernels.inductance_rhs}
_JAC = {"rigid": _kernels.rigid_jacobian, "inductance": _kernels.inductance_jacobian}
_ZERO_W = np.zeros(3)


def rk4_steps(
    variant: Variant,
    x: np.ndarray,
    u: np.ndarray,
    w: np.ndarray,
    p: np.ndarray,
    h: float,
    nsteps: int,
) -> np.ndarray:
    """NumPy RK4 with ``u`` and ``w`` held (zero-order hold); the C kernels' twin."""
    rhs = _RHS[variant]
    x = np.array(x, dtype=np.float64)
    for _ in range(nsteps):
        k1 = rhs(x, u, w, p)
        k2 = rhs(x + 0.5 * h * k1, u, w, p)
        k3 = rhs(x + 0.5 * h * k2, u, w, p)
        k4 = rhs(x + h * k3, u, w, p)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


class GeerosModel:
    """The nonlinear Geeros plant ``dx/dt = f(t, x, u, w)`` for one or many robots.

    Parameters
    ----------
    params : ParameterSet, sequence of ParameterSet, or array (17,) / (N, 17)
        Physical parameters, shared or one set per robot.
    variant : {"rigid", "inductance"}
        ``"rigid"`` neglects the motor inductance (eqs. 29-30, 8 states); ``"inductance"``
        keeps it, with the currents ``i_RD``, ``i_RG`` as states 8 and 9.
    backend : {"auto", "c", "numpy"}
        Integrator backend for :meth:`step`; ``"auto"`` uses C when a compiler is found.
    """

    def __init__(
        self,
        params: ParameterSet | Sequence[ParameterSet] | np.ndarray,
        variant: Variant = "rigid",
        backend: str = "auto",
    ) -> None:
        if variant not in _RHS:
            raise GeerosInputError(
                f"unknown model variant {variant!r}; use 'rigid' or 'inductance'"
            )
        if backend not in ("auto", "c", "numpy"):
            raise GeerosInputError(f"unknown backend {backend!r}; use 'auto', 'c' or 'numpy'")
        self.variant: Variant = variant
        self.params = params
        self.p = params_array(params)
        self.states = states_of(variant)
        self.inputs = INPUTS
        self.n_x = len(self.states)
        lib = ckernels.load() if backend in ("auto", "c") else None
        if backend == "c" and lib is None:
            raise GeerosInputError("backend 'c' requested but the C kernels could not be built")
        self._lib = lib
        self.backend = "c" if lib is not None else "numpy"

    def f(self, t: float, x: np.ndarray, u: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        """State derivative (eqs. 47-55), for any leading batch shape."""
        del t  # time-invariant
        return _RHS[self.variant](
            np.asarray(x, float),
            np.asarray(u, float),
            _ZERO_W if w is None else np.asarray(w, float),
            self.p,
        )

    def jacobian(
        self, x: np.ndarray, u: np.ndarray, w: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Exact partial derivatives ``(A = df/dx, B = df/du)`` at ``(x, u)``."""
        x = np.asarray(x, float)
        flat = _JAC[self.variant](
            x, np.asarray(u, float), _ZERO_W if w is None else np.asarray(w, float), self.p
        )
        nx = self.n_x
        A = flat[..., : nx * nx].reshape((*flat.shape[:-1], nx, nx))
        B = flat[..., nx * nx :].reshape((*flat.shape[:-1], nx, 2))
        return A, B

    def energy(self, x: np.ndarray) -> np.ndarray:
        """Mechanical energy ``[T1 + T2, U]`` (eqs. 17, 19, 21), J; last axis of size 2."""
        return _kernels.energy(np.asarray(x, float)[..., :8], self.p)

    def imu(self, x: np.ndarray, dx: np.ndarray, h: float | np.ndarray) -> np.ndarray:
        """Ideal IMU at height ``h`` (m) on the body axis.

        Returns ``[f_fwd, f_up, f_lat, gyro_lat, gyro_up]`` (m/s^2, rad/s); see
        :func:`geeros.model.symbolic.imu_expressions`.
        """
        h_arr = np.asarray(h, float)[..., None]
        return _kernels.imu(
            np.asarray(x, float)[..., :8], np.asarray(dx, float)[..., :8], self.p, h_arr
        )

    def equilibrium(self) -> np.ndarray:
        """The upright state at rest (all zeros): an equilibrium for zero input."""
        return np.zeros(self.n_x)

    def step(
        self, x: np.ndarray, u: np.ndarray, h: float, nsteps: int = 1, w: np.ndarray | None = None
    ) -> np.ndarray:
        """Advance ``x`` by ``nsteps`` RK4 steps of ``h`` s with ``u`` and ``w`` held.

        ``x`` is ``(n_x,)`` or ``(N, n_x)``; ``u``, ``w`` and the parameters broadcast
        against it. Returns a new array; the C and NumPy backends agree to rounding.
        """
        x = np.asarray(x, dtype=np.float64)
        u = np.asarray(u, dtype=np.float64)
        w = _ZERO_W if w is None else np.asarray(w, dtype=np.float64)
        if self._lib is None:
            return rk4_steps(self.variant, x, u, w, self.p, h, nsteps)
        single = x.ndim == 1
        xb = np.array(x.reshape(-1, self.n_x), dtype=np.float64, order="C")
        N = xb.shape[0]
        args = []
        for arr, width in ((u, 2), (w, 3), (self.p, len(PARAMETER_NAMES))):
            a2 = np.ascontiguousarray(arr, dtype=np.float64).reshape(-1, width)
            if a2.shape[0] not in (1, N):
                raise GeerosInputError(f"batch of {a2.shape[0]} does not match {N} robots")
            args += [a2, 0 if a2.shape[0] == 1 else width]
        fn = (
            self._lib.geeros_rigid_rk4
            if self.variant == "rigid"
            else self._lib.geeros_inductance_rk4
        )
        fn(N, int(nsteps), float(h), xb, *args)
        return xb[0] if single else xb.reshape(x.shape)
