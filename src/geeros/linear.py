"""Linear models of the Geeros robot.

Two linearisations:

* :func:`seed_linearization`: the seed's way, eqs. (60)-(62): set ``theta = 0`` in the
  explicit ODE (53)-(55). At ``theta = 0`` every remaining term is linear in ``v_m``,
  ``omega``, ``xi``, ``V_x``, ``V_psi``, so the coefficients are exact partial derivatives
  there; but every term in ``theta`` (gravity, the cause of the instability) is lost, and so
  is the state ``theta`` itself. Kept to reproduce the seed and to show what it misses.
* :func:`linearize`: the true Jacobian about an equilibrium (upright at rest by default),
  for any parameter set, with the gravity terms. It has the unstable eigenvalue (about
  +6.81 rad/s for the ``document`` preset) that the seed's form cannot show.

The Jacobians come from the generated kernels (:mod:`geeros.model._kernels`), i.e. from
exact symbolic differentiation of the model, not from finite differences.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.signal import BadCoefficients

from geeros import validation as check
from geeros.errors import GeerosInputError
from geeros.i18n import _t
from geeros.model.numeric import INPUT_NAMES, IX, Equations, GeerosModel, Variant, states_of
from geeros.params import ParameterSet

# Input change of eqs. (41)-(43): [V_RD, V_RG] = T @ [V_x, V_psi].
T_VX_VPSI = np.array([[1.0, 1.0], [1.0, -1.0]])

#: What the robot measures, as linear outputs: encoders give theta_m and psi (eqs. 1-2),
#: the gyro gives omega, the accelerometer about theta (at rest).
MEASURED = ("theta_m", "psi", "theta", "omega")


@dataclass(frozen=True)
class SeedLinearization:
    """The seed's eqs. (60)-(62): ``d[v_m, omega, xi]/dt = A [v_m, omega, xi] + B [V_x, V_psi]``.

    Attributes
    ----------
    A : ndarray, shape (3, 3)
        State matrix on ``states`` (1/s).
    B : ndarray, shape (3, 2)
        Input matrix on ``inputs`` (m/(s^2 V), rad/(s^2 V)).
    params : ParameterSet
        The parameters linearised.
    states, inputs : tuple of str
        Names of the rows and of the input columns.
    """

    A: np.ndarray
    B: np.ndarray
    params: ParameterSet
    states: tuple[str, ...] = ("v_m", "omega", "xi")
    inputs: tuple[str, ...] = ("V_x", "V_psi")

    def coefficients(self) -> dict[str, dict[str, float]]:
        """Nonzero coefficients by equation: ``{"dv_m/dt": {"v_m": -6.82..., ...}, ...}``."""
        out: dict[str, dict[str, float]] = {}
        for i, s in enumerate(self.states):
            row = {name: float(self.A[i, j]) for j, name in enumerate(self.states)}
            row.update({name: float(self.B[i, j]) for j, name in enumerate(self.inputs)})
            out[f"d{s}/dt"] = {k: v for k, v in row.items() if v != 0.0}
        return out


@dataclass(frozen=True)
class Linearization:
    """The Jacobian linearisation ``dx/dt = A dx + B du`` about ``(x0, u0)``.

    ``ss`` is a python-control ``StateSpace`` with labelled states and inputs (outputs: the
    full state). Inputs are ``V_RD``, ``V_RG``; ``ss_vx_vpsi`` uses ``V_x``, ``V_psi``.

    Attributes
    ----------
    A, B : ndarray
        The Jacobians ``df/dx`` ``(n_x, n_x)`` and ``df/du`` ``(n_x, 2)`` at the point.
    x0, u0 : ndarray
        The equilibrium state and inputs (V).
    states, inputs : tuple of str
        Names of the states and inputs, in order.
    params : ParameterSet
        The parameters linearised.
    variant : {"rigid", "inductance"}
        Model variant.
    ss, ss_vx_vpsi : control.StateSpace
        The model with inputs ``V_RD, V_RG`` and ``V_x, V_psi``.
    equations : {"exact", "seed"}
        The equations linearised.
    """

    A: np.ndarray
    B: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    params: ParameterSet
    variant: Variant
    ss: ct.StateSpace = field(repr=False)
    ss_vx_vpsi: ct.StateSpace = field(repr=False)
    equations: Equations = "exact"

    @property
    def eigenvalues(self) -> np.ndarray:
        """Open-loop eigenvalues, sorted by decreasing real part."""
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((ev.imag, -ev.real))]

    def index(self, name: str) -> int:
        """Index of a state by name.

        Parameters
        ----------
        name : str
            A state's name.
        """
        return self.states.index(name)

    def subsystem(
        self, states: tuple[str, ...], inputs: tuple[str, ...] = ("V_x", "V_psi")
    ) -> ct.StateSpace:
        """The linear model restricted to some states (a decoupled block) and inputs.

        Parameters
        ----------
        states : sequence of str
            The states to keep, by name.
        inputs : sequence of {"V_x", "V_psi"}
            The inputs to keep (the seed's change of input, eqs. 41-43).
        """
        idx = [self.index(s) for s in states]
        B = self.B @ T_VX_VPSI
        cols = [("V_x", "V_psi").index(i) for i in inputs]
        A_s = self.A[np.ix_(idx, idx)]
        B_s = B[np.ix_(idx, cols)]
        return ct.ss(
            A_s,
            B_s,
            np.eye(len(idx)),
            np.zeros((len(idx), len(cols))),
            states=list(states),
            inputs=list(inputs),
            outputs=list(states),
        )

    def controllability_rank(self, states: tuple[str, ...] | None = None) -> int:
        """Rank of the controllability matrix (of a block if ``states`` is given).

        Parameters
        ----------
        states : sequence of str, optional
            Only these states (default all).
        """
        if states is None:
            return int(np.linalg.matrix_rank(ct.ctrb(self.A, self.B)))
        sub = self.subsystem(states)
        return int(np.linalg.matrix_rank(ct.ctrb(sub.A, sub.B)))

    def observability_rank(self, outputs: tuple[str, ...] = MEASURED) -> int:
        """Rank of the observability matrix when the named states are measured.

        Parameters
        ----------
        outputs : sequence of str, optional
            The measured states (default :data:`MEASURED`).
        """
        C = np.zeros((len(outputs), len(self.states)))
        for k, name in enumerate(outputs):
            C[k, self.index(name)] = 1.0
        return int(np.linalg.matrix_rank(ct.obsv(self.A, C)))

    def transfer_function(self, inp: str, out: str) -> ct.TransferFunction:
        """SISO transfer function, e.g. ``("V_x", "theta")``, ``("V_psi", "xi")``.

        Parameters
        ----------
        inp : str
            Input name (``V_RD``, ``V_RG``, ``V_x`` or ``V_psi``).
        out : str
            Output state name.
        """
        if inp not in ("V_x", "V_psi", *self.inputs):
            raise GeerosInputError(_t("unknown input {inp!r}", inp=inp))
        if out not in self.states:
            raise GeerosInputError(_t("unknown output {out!r}", out=out))
        sys = self.ss_vx_vpsi if inp in ("V_x", "V_psi") else self.ss
        # ss2tf leaves numerator coefficients at rounding level (~1e-16 of the others),
        # which SciPy flags as "badly conditioned"; minreal (tol 1e-9) removes them, so
        # the warning would only tell the user something false.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", BadCoefficients)
            tf = ct.minreal(
                ct.ss2tf(sys[self.index(out), list(sys.input_labels).index(inp)]),
                tol=1e-9,
                verbose=False,
            )
        return ct.tf(tf.num, tf.den, inputs=[inp], outputs=[out], name=f"{inp}->{out}")


def seed_linearization(params: ParameterSet) -> SeedLinearization:
    """The seed's theta = 0 model, eqs. (60)-(62), for any parameter set.

    Parameters
    ----------
    params : ParameterSet
        The robot.
    """
    model = GeerosModel(params, backend="numpy")
    A_full, B_full = model.jacobian(np.zeros(8), np.zeros(2))
    rows = cols = [IX.v_m, IX.omega, IX.xi]  # theta's column is what the seed drops
    A = A_full[np.ix_(rows, cols)]
    B = (B_full @ T_VX_VPSI)[rows, :]
    return SeedLinearization(A=A, B=B, params=params)


def linearize(
    params: ParameterSet,
    variant: Variant = "rigid",
    x0: np.ndarray | None = None,
    u0: np.ndarray | None = None,
    equations: Equations = "exact",
) -> Linearization:
    """Jacobian linearisation about ``(x0, u0)`` (default: upright at rest, zero input).

    ``equations`` picks the exact model (default) or the seed's; about the upright rest
    they give the same ``A`` and ``B`` (the terms the seed drops are products of rates).

    Parameters
    ----------
    params : ParameterSet
        The robot.
    variant : {"rigid", "inductance"}
        Model variant.
    x0 : array_like, optional
        Equilibrium state (default upright at rest).
    u0 : array_like, optional
        Equilibrium inputs, V (default zero).
    equations : {"exact", "seed"}
        The equations linearised.

    Raises
    ------
    GeerosInputError
        If ``(x0, u0)`` is not an equilibrium of the positions-free dynamics.

    Examples
    --------
    >>> from geeros.params import preset
    >>> lin = linearize(preset("document"))
    >>> round(float(lin.eigenvalues[0].real), 2)
    6.81
    """
    model = GeerosModel(params, variant=variant, backend="numpy", equations=equations)
    x0 = np.zeros(model.n_x) if x0 is None else check.array(x0, "x0", shape=(model.n_x,))
    u0 = np.zeros(2) if u0 is None else check.array(u0, "u0", shape=(2,))
    dx = model.f(0.0, x0, u0)
    # Positions may drift at constant speed; the other derivatives must vanish.
    if np.max(np.abs(dx[4:])) > 1e-9:
        raise GeerosInputError(_t("(x0, u0) is not an equilibrium: dx/dt = {dx}", dx=dx.tolist()))
    A, B = model.jacobian(x0, u0)
    names = tuple(s.name for s in states_of(variant))
    ss = ct.ss(
        A,
        B,
        np.eye(len(names)),
        np.zeros((len(names), 2)),
        states=list(names),
        inputs=list(INPUT_NAMES),
        outputs=list(names),
        name=f"geeros_{variant}",
    )
    ss2 = ct.ss(
        A,
        B @ T_VX_VPSI,
        np.eye(len(names)),
        np.zeros((len(names), 2)),
        states=list(names),
        inputs=["V_x", "V_psi"],
        outputs=list(names),
        name=f"geeros_{variant}_vx_vpsi",
    )
    return Linearization(
        A=A,
        B=B,
        x0=x0,
        u0=u0,
        states=names,
        inputs=INPUT_NAMES,
        params=params,
        variant=variant,
        ss=ss,
        ss_vx_vpsi=ss2,
        equations=equations,
    )
