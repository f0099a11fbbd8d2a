"""The result of a design: :class:`Design` (gains, poles, margins, the program's PI form)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from geeros.control.blocks import Margins, program_estimator_poles
from geeros.control.design_inputs import BALANCE_STATES, YAW_STATES
from geeros.params import ParameterSet


@dataclass(frozen=True)
class Design:
    """A designed controller: gains, closed-loop poles, margins and the program's PI form.

    Attributes
    ----------
    kind : str
        ``"lqr"``, ``"place"`` or ``"stock"``.
    method : str
        ``"discrete"`` (designed on the ZOH model at ``dt``) or ``"continuous"`` (designed
        in continuous time, then run at ``dt``).
    dt : float
        Control period (s).
    params : ParameterSet
        The parameters of the linearisation.
    K_b : ndarray, shape (4,)
        Balance gains on ``z_b = [theta, v_m, omega, eta_v]`` (V/rad, V s/m, V s/rad, V/m);
        ``V_x = -K_b z_b``.
    K_y : ndarray, shape (2,)
        Yaw gains on ``z_y = [xi, eta_xi]`` (V s/rad, V/rad); ``V_psi = -K_y z_y``.
    poles_continuous : ndarray, shape (6,)
        Eigenvalues of the continuous closed loops with these gains (rad/s): balance (4)
        then yaw (2). This is how the stock law's published poles are computed.
    poles_discrete : ndarray, shape (6,)
        Eigenvalues of the sampled closed loops: ZOH plant at ``dt``, forward-Euler
        integrators (dimensionless, stable inside the unit circle).
    margins : dict of str to Margins
        ``"V_x"`` and ``"V_psi"``, in the design's domain (see :class:`Margins`).
    weights : dict, optional
        ``{"Q": (6, 6), "R": (2, 2)}`` for LQR.
    requested_poles : ndarray, optional
        The poles asked of :func:`place`, in its domain.
    """

    kind: str
    method: str
    dt: float
    params: ParameterSet = field(repr=False)
    K_b: np.ndarray
    K_y: np.ndarray
    poles_continuous: np.ndarray
    poles_discrete: np.ndarray
    margins: dict[str, Margins] = field(repr=False)
    weights: dict[str, np.ndarray] | None = field(default=None, repr=False)
    requested_poles: np.ndarray | None = field(default=None, repr=False)

    def pi_form(self) -> dict[str, float]:
        """The six gains under the names of the robot's program ``Geeros.py``."""
        return {
            "Kpvx": float(self.K_b[1]),
            "Kivx": float(self.K_b[3]),
            "Kpomega": float(self.K_b[2]),
            "Kiomega": float(self.K_b[0]),
            "Kpxi": float(self.K_y[0]),
            "Kixi": float(self.K_y[1]),
        }

    def program_snippet(self) -> str:
        """Python lines to paste into ``Geeros.py`` in place of its gain definitions.

        The feedback is the designed one. One difference remains in the response to a
        yaw-rate set-point: the program applies ``Kpxi`` to the error ``xiref - xi``, the
        design to ``xi`` only (the stock law has ``Kpxi = 0``, so there it is the same).
        """
        header = f"# geeros design {self.kind} ({self.method}, dt = {self.dt:g} s, "
        header += f"parameters: {self.params.name})"
        lines = [header] + [f"{name} = {value:.6g}" for name, value in self.pi_form().items()]
        return "\n".join(lines) + "\n"

    def estimator_poles(self, tau: float = 1.0, imu_height: float | None = None) -> np.ndarray:
        """Sampled balance poles with the program's complementary filter and a real
        accelerometer (see :func:`program_estimator_poles`).

        A partial model (no encoder window, IMU filter or sensor timing): the loop as
        the simulator runs it is :func:`geeros.sim.loop.digital_loop`.

        Parameters
        ----------
        tau : float
            The filter's time constant, s (the program's is 1 s).
        imu_height : float, optional
            IMU height above the axle, m; default the body height ``a``.

        Returns
        -------
        ndarray, shape (6,)
            Closed-loop poles in z, slowest first.

        Raises
        ------
        GeerosInputError
            If ``tau`` is not positive or ``imu_height`` is outside ``[0, 2]`` m.
        """
        return program_estimator_poles(self.params, self.K_b, self.dt, tau, imu_height)

    @property
    def stable(self) -> bool:
        """True when the sampled closed loops are stable (all ``|z| < 1``)."""
        return bool(np.all(np.abs(self.poles_discrete) < 1.0))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: poles as ``[[re, im], ...]``, the PI form and the parameters."""
        out: dict[str, Any] = {
            "kind": self.kind,
            "method": self.method,
            "dt": self.dt,
            "K_b": [float(k) for k in self.K_b],
            "K_y": [float(k) for k in self.K_y],
            "states_b": list(BALANCE_STATES),
            "states_y": list(YAW_STATES),
            "poles_continuous": _pairs(self.poles_continuous),
            "poles_discrete": _pairs(self.poles_discrete),
            "free_modes": "x_m, y_m, psi, theta_m: s = 0 (z = 1), not fed back",
            "stable": self.stable,
            "margins": {k: m.to_dict() for k, m in self.margins.items()},
            "pi_form": self.pi_form(),
            "params": {"name": self.params.name, **self.params.to_dict()},
        }
        if self.weights is not None:
            out["Q"] = self.weights["Q"].tolist()
            out["R"] = self.weights["R"].tolist()
        if self.requested_poles is not None:
            out["requested_poles"] = _pairs(self.requested_poles)
        return out


def _pairs(poles: np.ndarray) -> list[list[float]]:
    return [[float(p.real), float(p.imag)] for p in np.asarray(poles, complex)]
