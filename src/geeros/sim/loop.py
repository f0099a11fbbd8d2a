"""The digital closed loop the engine runs, linearised: poles, damping, margins, gain ranges.

A design tool must model what the simulator models. :func:`digital_loop` builds the exact
linear map of one control period ``z[k+1] = Phi z[k]`` of the loop that
:class:`geeros.sim.engine.Simulation` runs, from the same configuration
(:class:`~geeros.sim.engine.SimConfig`), about upright at rest:

* the plant: :func:`geeros.linear.linearize` of the engine's variant, held input over each
  physics step ``h`` (exact zero-order hold; the engine's RK4 at 1 ms agrees with it to
  ~1e-10 per period);
* the IMU: the accelerometer reads ``-f_fwd / g`` with the body's acceleration at
  ``h_imu`` (the model's own IMU kernel :meth:`GeerosModel.imu`, linearised), the gyro
  ``omega``; the low-pass filter at every physics step with the registers latched at
  200 Hz with the robot's phase (``imu_timing``), or at the control rate at the tick;
  offsets and biases are constants and do not move poles;
* the encoders on the motor shaft (the wheel relative to the body, ``theta_m - theta``),
  counted on the A-Star's clock (the robot's lag within the period, ``astar_phase``), its
  window of 10 periods, the program's conversion with its own constants (``R``, ``W``,
  ``pi``, counts), so ``vx_meas = v_m - R omega`` delayed by the window;
* the program: the complementary filter (``tau``), the law in the program's PI form
  (``Kpvx``, ``Kivx``, ``Kpomega``, ``Kiomega``, ``Kpxi``, ``Kixi``) with the multipliers
  ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2``, integrators as written;
* the actuators: the PWM's gain ``V_batt / max(V_batt, floor)`` and the computation delay
  (the previous command for ``delay`` rounded to the physics step).

What it leaves out, being linear: quantisers (encoder counts, IMU registers, PWM integer,
0.001 g rounding), saturations (+-V_batt, full scales), noise, jitter, the fall logic. The
map is built by running the loop's linear step on the identity (the step is linear, so its
columns are the images of the basis states).

The phases (IMU latch, A-Star clock) are those of the configuration's first robot (its
``seed`` and ``robot_ids``), as the engine draws them. The four positions ``x_m``, ``y_m``,
``theta_m``, ``psi`` are not fed back (the window
reads differences): they are free modes at ``z = 1``, left out of the poles.

>>> from geeros.sim.engine import SimConfig
>>> loop = digital_loop(SimConfig())
>>> fast = loop.balance_poles()[0]
>>> round(float(fast.real), 1), round(float(abs(fast.imag)), 1)
(-1.4, 9.1)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from geeros.errors import GeerosInputError
from geeros.i18n import _t

#: The program's PI-form gains, in the order used here.
GAIN_NAMES = ("Kpvx", "Kivx", "Kpomega", "Kiomega", "Kpxi", "Kixi")
MULTIPLIER_NAMES = ("Kp2", "Ki2", "Kpxi2", "Kixi2")
#: How many free modes (positions not fed back) sit at z = 1.
FREE_MODES = 4


@dataclass(frozen=True)
class LoopMargins:
    """Margins of one loop of the digital closed loop, broken at the plant input.

    ``gain_low``, ``gain_high``: the loop stays stable for a gain factor in
    ``(gain_low, gain_high)`` on that input (the lower one exists because the balance
    plant is unstable); ``phase_margin_deg`` the smallest phase margin over the gain
    crossovers (at ``crossover`` rad/s); ``stability_margin`` ``min |1 + L|``.
    """

    loop: str
    gain_low: float
    gain_high: float
    phase_margin_deg: float
    crossover: float
    stability_margin: float

    def to_dict(self) -> dict[str, Any]:
        """Plain values, non-finite ones as ``None``."""
        out: dict[str, Any] = {"loop": self.loop}
        for key in ("gain_low", "gain_high", "phase_margin_deg", "crossover",
                    "stability_margin"):  # fmt: skip
            v = float(getattr(self, key))
            out[key] = v if math.isfinite(v) else None
        return out


@dataclass(frozen=True)
class DigitalLoop:
    """The linear map of one period of the simulated loop, and what it predicts.

    Attributes
    ----------
    Phi : ndarray (n, n)
        ``z[k+1] = Phi z[k]``.
    states : tuple of str
        Names of ``z``'s components.
    dt : float
        Control period, s.
    gains, multipliers : dict
        The program's PI-form gains and multipliers the map was built with.
    """

    Phi: np.ndarray
    states: tuple[str, ...]
    dt: float
    gains: dict[str, float]
    multipliers: dict[str, float]
    _builder: Any = field(repr=False, compare=False)

    @property
    def sensors(self) -> Any:
        """The :class:`~geeros.sim.sensors.SensorConfig` the loop was built with."""
        return self._builder.sensors

    def eigen(self) -> tuple[np.ndarray, np.ndarray]:
        """Eigenvalues in z without the free modes at ``z = 1``, and their labels
        (``"balance"`` or ``"yaw"``), sorted slowest first (decreasing ``|z|``)."""
        ev, vec = np.linalg.eig(self.Phi)
        free = np.argsort(np.abs(ev - 1.0))[:FREE_MODES]
        keep = np.setdiff1d(np.arange(ev.size), free)
        ev, vec = ev[keep], vec[:, keep]
        idx = {s: i for i, s in enumerate(self.states)}
        yaw = [idx[s] for s in ("xi", "eta_xi")]
        bal = [idx[s] for s in ("theta", "v_m", "omega", "eta_v", "thetaest")]
        labels = np.array(
            ["yaw" if np.linalg.norm(vec[yaw, j]) > np.linalg.norm(vec[bal, j]) else "balance"
             for j in range(ev.size)]
        )  # fmt: skip
        order = np.lexsort((-ev.imag, -np.abs(ev)))
        return ev[order], labels[order]

    @property
    def poles_z(self) -> np.ndarray:
        """Closed-loop poles in z (free modes left out), slowest first."""
        return self.eigen()[0]

    @property
    def stable(self) -> bool:
        """Every pole strictly inside the unit circle."""
        return bool(np.all(np.abs(self.poles_z) < 1.0 - 1e-12))

    def poles_s(self, label: str | None = None, min_abs_z: float = 0.05) -> np.ndarray:
        """Poles as ``s = ln(z) / dt`` (rad/s), those with ``|z| >= min_abs_z`` (faster
        ones, from the delay chain of the window, have no useful continuous image)."""
        z, lab = self.eigen()
        sel = np.abs(z) >= min_abs_z
        if label is not None:
            sel &= lab == label
        return np.log(z[sel].astype(complex)) / self.dt

    def balance_poles(self) -> np.ndarray:
        """The balance loop's oscillatory poles in s below a quarter of the sampling rate
        (``|s| < pi / (4 dt)``, 78 rad/s at 10 ms: the modes a response shows; the faster
        ones are the speed window's delay chain), least damped first, one per pair (+j)."""
        s = self.poles_s("balance")
        pairs = s[(s.imag > 1e-9) & (np.abs(s) < math.pi / (4.0 * self.dt))]
        return pairs[np.argsort(-pairs.real / np.abs(pairs))]

    def margins(self, loop: str = "V_x") -> LoopMargins:
        """Margins of the loop broken at the plant input ``V_x`` or ``V_psi``."""
        return self._builder.margins(self, loop)

    def with_multipliers(self, **m: float) -> DigitalLoop:
        """The same loop with some multipliers changed."""
        return self._builder.build({**self.multipliers, **m})

    def stable_range(self, name: str, top: float = 100.0) -> tuple[float, float]:
        """Stable interval of one multiplier around its value, the others held.

        Scanned by factors of 1.25 from the current value, then bisected to 1e-4
        (relative); ``top`` bounds the search (``inf`` returned beyond it); stable down to
        a thousandth of the value gives 0 (an integral gain of 0 leaves its integrator
        free at ``z = 1``: the bound is open).
        ``(nan, nan)`` if the loop is unstable as it is; a multiplier whose gain is 0
        has no effect: ``(0, inf)``.
        """
        if name not in MULTIPLIER_NAMES:
            raise GeerosInputError(
                _t(
                    "unknown multiplier {name!r}; use {MULTIPLIER_NAMES}",
                    name=name,
                    MULTIPLIER_NAMES=", ".join(MULTIPLIER_NAMES),
                )
            )
        if not self.stable:
            return (math.nan, math.nan)
        gain = {"Kp2": "Kpvx", "Ki2": "Kivx", "Kpxi2": "Kpxi", "Kixi2": "Kixi"}[name]
        if self.gains[gain] == 0.0:
            return (0.0, math.inf)
        m0 = self.multipliers[name]

        def ok(m: float) -> bool:
            return self.with_multipliers(**{name: m}).stable

        def edge(a: float, b: float) -> float:  # a stable, b unstable
            while abs(b - a) > 1e-4 * max(abs(a), abs(b), 1e-3):
                c = 0.5 * (a + b)
                a, b = (c, b) if ok(c) else (a, c)
            return 0.5 * (a + b)

        hi, m = math.inf, m0
        while m < top:
            nxt = m * 1.25
            if not ok(nxt):
                hi = edge(m, nxt)
                break
            m = nxt
        lo, m = 0.0, m0
        while m > 1e-3 * m0:
            nxt = m / 1.25
            if not ok(nxt):
                lo = edge(m, nxt)
                break
            m = nxt
        return (lo, hi)

    def to_dict(self) -> dict[str, Any]:
        """Poles (z and s), damping, margins and the multipliers' stable ranges, for JSON."""
        z, lab = self.eigen()
        poles = []
        for zi, li in zip(z, lab, strict=True):
            entry: dict[str, Any] = {"z": [float(zi.real), float(zi.imag)], "loop": str(li)}
            if abs(zi) >= 0.05:
                s = complex(np.log(complex(zi))) / self.dt
                entry["s"] = [s.real, s.imag]
                entry["damping"] = -s.real / abs(s) if abs(s) > 0 else 1.0
            poles.append(entry)
        ranges = {}
        for name in MULTIPLIER_NAMES:
            lo, hi = self.stable_range(name)
            ranges[name] = [lo if math.isfinite(lo) else None, hi if math.isfinite(hi) else None]
        return {
            "dt": self.dt,
            "stable": self.stable,
            "states": list(self.states),
            "poles": poles,
            "margins": {k: self.margins(k).to_dict() for k in ("V_x", "V_psi")},
            "stable_ranges": ranges,
            "gains": self.gains,
            "multipliers": self.multipliers,
        }


def digital_loop(config: Any, gains: Mapping[str, float] | None = None,
                 multipliers: Mapping[str, float] | None = None,
                 params: Any = None) -> DigitalLoop:  # fmt: skip
    """The simulated closed loop of ``config`` linearised about upright.

    Parameters
    ----------
    config : SimConfig
        The engine's configuration (sensors, actuators, delay, periods, program constants,
        estimator ``tau``, model variant). Its controller gives the gains unless
        ``gains`` is given: ``"stock"`` (with its ``gains`` option), ``"lqr"``/``"place"``
        (designed as the engine designs them).
    gains : mapping, optional
        The program's PI-form gains (:data:`GAIN_NAMES`), e.g. ``Design.pi_form()``.
    multipliers : mapping, optional
        ``Kp2``, ``Ki2``, ``Kpxi2``, ``Kixi2`` (default: the configuration's, else 1).
    params : ParameterSet, optional
        The plant (default: the configuration's, its first robot for a batch).

    Raises
    ------
    GeerosInputError
        A configuration the linear loop does not cover (the Kalman estimator, a custom
        controller), unknown gain or multiplier names.
    """
    b = _Builder(config, gains, params)
    m = {k: 1.0 for k in MULTIPLIER_NAMES}
    for source in (getattr(config, "multipliers", {}) or {}, multipliers or {}):
        for k, v in source.items():
            if k not in MULTIPLIER_NAMES:
                raise GeerosInputError(
                    _t(
                        "unknown multiplier {k!r}; use {MULTIPLIER_NAMES}",
                        k=k,
                        MULTIPLIER_NAMES=", ".join(MULTIPLIER_NAMES),
                    )
                )
            m[k] = float(np.asarray(v, float).reshape(-1)[0])
    return b.build(m)


class _Builder:
    """Holds what does not change with the multipliers; builds maps and margins."""

    def __init__(self, config: Any, gains: Mapping[str, float] | None, params: Any) -> None:
        from geeros.control.controllers import STOCK_GAINS
        from geeros.linear import linearize
        from geeros.model.numeric import GeerosModel
        from geeros.params import ParameterSet
        from geeros.sim.engine import _timing
        from geeros.sim.sensors import check_gravity

        c = config
        nsub, _ = _timing(c)
        if c.estimator != "complementary":
            raise GeerosInputError(_t(
                "the linear loop models the program's complementary filter only, not the "
                "{estimator!r} estimator",
                estimator=c.estimator
            ))  # fmt: skip
        if params is None:
            params = c.params if isinstance(c.params, ParameterSet) else next(iter(c.params))
        self.params = params
        if gains is None:
            ctrl = c.controller
            if ctrl == "stock":
                gains = {**STOCK_GAINS, **c.controller_options.get("gains", {})}
            elif ctrl in ("lqr", "place"):
                from geeros.control import design

                fn = design.lqr if ctrl == "lqr" else design.place
                gains = fn(params, dt=c.control_dt, **c.controller_options).pi_form()
            else:
                raise GeerosInputError(_t("give the gains of a custom controller (PI form)"))
        unknown = set(gains) - set(GAIN_NAMES)
        if unknown:
            raise GeerosInputError(
                _t(
                    "unknown gain(s) {unknown}; use {GAIN_NAMES}",
                    unknown=sorted(unknown),
                    GAIN_NAMES=", ".join(GAIN_NAMES),
                )
            )
        self.gains = {k: float(gains.get(k, STOCK_GAINS[k])) for k in GAIN_NAMES}
        self.config = c
        self.T, self.h, self.nsub = c.control_dt, c.physics_dt, nsub
        lin = linearize(params, c.variant, equations=c.equations)
        self.nx = lin.A.shape[0]
        self.plant_states = tuple(lin.states)
        M = np.zeros((self.nx + 2, self.nx + 2))
        M[: self.nx, : self.nx] = lin.A
        M[: self.nx, self.nx :] = lin.B
        E = scipy.linalg.expm(M * self.h)
        self.Ah, self.Bh = E[: self.nx, : self.nx], E[: self.nx, self.nx :]
        self.A, self.B = lin.A, lin.B
        # The model's IMU kernel, linearised about rest: imu = Jx x + Jdx dx.
        sc = c.sensors
        self.sensors = sc
        h_imu = params.a if sc.h_imu is None else sc.h_imu
        model = GeerosModel(params, variant="rigid", backend="numpy")
        eps = 1e-6
        self.Jx = np.zeros((5, self.nx))
        self.Jdx = np.zeros((5, self.nx))
        for j in range(min(self.nx, 8)):
            e = np.zeros(8)
            e[j] = eps
            z8 = np.zeros(8)
            self.Jx[:, j] = (model.imu(e, z8, h_imu) - model.imu(-e, z8, h_imu)) / (2 * eps)
            self.Jdx[:, j] = (model.imu(z8, e, h_imu) - model.imu(z8, -e, h_imu)) / (2 * eps)
        self.g = params.g
        check_gravity(self.sensors.accel_contamination, self.g)
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * sc.lowpass_hz * self.T)
        pc = c.program_constants
        cpr = sc.counts_per_rev / (2.0 * math.pi)
        self.spd_per_rad = cpr * 2.0 * pc.pi / (pc.counts_per_rev * sc.window * self.T)
        self.R_p, self.W_p = pc.R, pc.W
        tau = float(c.estimator_options.get("tau", 1.0))
        self.a_om, self.a_th, self.a_prev = tau * self.T / (self.T + tau), self.T / (
            self.T + tau), tau / (self.T + tau)  # fmt: skip
        a = c.actuators
        self.pwm_gain = a.v_batt / max(a.v_batt, a.v_batt_floor) if a.pwm else 1.0
        self.split = int(np.clip(np.rint(c.delay / self.h), 0, nsub)) if c.delay else 0
        self.window = sc.window if (sc.speed_window and not sc.ideal) else 0
        # The first robot's sensor timing, as the engine draws it.
        from geeros.sim.sensors import NoiseSource, Sensors

        ids = None if c.robot_ids is None else np.asarray(c.robot_ids, int)[:1]
        probe = Sensors(sc, params.as_array(), 1, self.T, NoiseSource(c.seed, 1, ids),
                        pc, self.h)  # fmt: skip
        self.imu_timed, self.astar_timed = probe.imu_timed, probe.astar_timed
        self.alpha_h = probe._alpha_h
        self.reg_period, self.reg_phase = probe.reg_period, int(probe.reg_phase[0])
        self.astar_substep = int(probe.astar_substep[0])
        names = [*self.plant_states, "u_RD", "u_RG", "filt_acc", "filt_gyro"]
        names += ["reg_acc", "reg_gyro", "astar_RD", "astar_RG"]
        names += [f"count_{w}_{j}" for j in range(1, self.window + 1) for w in ("RD", "RG")]
        names += ["thetaest", "eta_v", "eta_xi"]
        self.states = tuple(names)
        self.ix = {s: i for i, s in enumerate(names)}

    # -- one period, linear, on coefficient rows -----------------------------------------
    def _step(self, Z: np.ndarray, m: Mapping[str, float], w: np.ndarray | None = None,
              break_at: str | None = None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """``Z`` (n, cols): each row a state's coefficients. Returns the next period's rows
        and the controller's ``[V_x, V_psi]`` rows (before the break)."""
        ix, nx, sc = self.ix, self.nx, self.sensors
        x = Z[:nx]
        u_prev = Z[[ix["u_RD"], ix["u_RG"]]]
        st = self.plant_states
        th, v, om, xi = (x[st.index(s)] for s in ("theta", "v_m", "omega", "xi"))
        P = self.params
        # IMU at the tick (held input u_prev for the accelerations), or its registers.
        reg_a, reg_g = Z[ix["reg_acc"]], Z[ix["reg_gyro"]]
        fa, fg = Z[ix["filt_acc"]], Z[ix["filt_gyro"]]
        if sc.ideal:
            acc, gyro = th, om
        elif self.imu_timed:
            acc, gyro = reg_a, reg_g
        else:
            dx = self.A @ x + self.B @ u_prev
            imu = self.Jx @ x + self.Jdx @ dx
            acc = -imu[0] / self.g if sc.accel_contamination else th
            gyro = imu[3]
        if sc.lowpass and not sc.ideal and not self.imu_timed:
            fa = fa + self.alpha * (acc - fa)
            fg = fg + self.alpha * (gyro - fg)
            acc, gyro = fa, fg

        # Encoders: wheel angles relative to the body, the window, the program's constants.
        def angles(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            th_, tm_, psi_ = x[st.index("theta")], x[st.index("theta_m")], x[st.index("psi")]
            rel = th_ if (sc.encoder_relative and not sc.ideal) else 0.0 * th_
            half = P.W / (2.0 * P.R) * psi_
            return (tm_ + half - rel, tm_ - half - rel)

        a_RD, a_RG = Z[ix["astar_RD"]], Z[ix["astar_RG"]]
        ang = (a_RD, a_RG) if self.astar_timed else angles(x)
        hist = {}
        if sc.ideal:
            vx, xim = v, xi
        else:
            if self.window:
                old = [Z[ix[f"count_{w}_{self.window}"]] for w in ("RD", "RG")]
                spd = [(ang[i] - old[i]) * self.spd_per_rad for i in range(2)]
                for j in range(self.window, 1, -1):
                    for w_ in ("RD", "RG"):
                        hist[f"count_{w_}_{j}"] = Z[ix[f"count_{w_}_{j - 1}"]]
                hist["count_RD_1"], hist["count_RG_1"] = ang
            else:
                relw = om if sc.encoder_relative else 0.0 * om
                spd = [(v + P.W / 2 * xi) / P.R - relw, (v - P.W / 2 * xi) / P.R - relw]
            vx = (spd[0] + spd[1]) * (self.R_p / 2.0)
            xim = (spd[0] - spd[1]) * (self.R_p / self.W_p)
        # The program: complementary filter, the PI form (state feedback), integrators.
        te = self.a_om * gyro + self.a_th * acc + self.a_prev * Z[ix["thetaest"]]
        g = self.gains
        eta_v, eta_xi = Z[ix["eta_v"]], Z[ix["eta_xi"]]
        V_x = -(g["Kiomega"] * te + g["Kpvx"] * m["Kp2"] * vx + g["Kpomega"] * gyro
                + g["Kivx"] * m["Ki2"] * eta_v)  # fmt: skip
        V_psi = -(g["Kpxi"] * m["Kpxi2"] * xim + g["Kixi"] * m["Kixi2"] * eta_xi)
        ctrl = np.vstack([V_x, V_psi])
        Vx_in, Vpsi_in = V_x, V_psi
        if break_at == "V_x":
            Vx_in = w
        elif break_at == "V_psi":
            Vpsi_in = w
        u_new = self.pwm_gain * np.vstack([Vx_in + Vpsi_in, Vx_in - Vpsi_in])
        # The period: the previous command for the delay, then the new one.
        for j in range(1, self.nsub + 1):
            u = u_prev if j <= self.split else u_new
            x = self.Ah @ x + self.Bh @ u
            if self.imu_timed:  # the DLPF at the physics rate, latched at 200 Hz
                imu = self.Jx @ x + self.Jdx @ (self.A @ x + self.B @ u)
                sa = -imu[0] / self.g if sc.accel_contamination else x[st.index("theta")]
                sg = imu[3]
                if sc.lowpass:
                    fa = fa + self.alpha_h * (sa - fa)
                    fg = fg + self.alpha_h * (sg - fg)
                else:
                    fa, fg = sa, sg
                if j % self.reg_period == self.reg_phase:
                    reg_a, reg_g = fa, fg
            if self.astar_timed and j == self.astar_substep:
                a_RD, a_RG = angles(x)
        out = np.zeros_like(Z)
        out[:nx] = x
        out[[ix["u_RD"], ix["u_RG"]]] = u_new
        # States a configuration does not use stay 0 (z = 0), not free modes at z = 1.
        if not sc.ideal and (self.imu_timed or sc.lowpass):
            out[ix["filt_acc"]], out[ix["filt_gyro"]] = fa, fg
        if self.imu_timed:
            out[ix["reg_acc"]], out[ix["reg_gyro"]] = reg_a, reg_g
        if self.astar_timed:
            out[ix["astar_RD"]], out[ix["astar_RG"]] = a_RD, a_RG
        for k, row in hist.items():
            out[ix[k]] = row
        out[ix["thetaest"]] = te
        out[ix["eta_v"]] = eta_v + self.T * vx
        out[ix["eta_xi"]] = eta_xi + self.T * xim
        return out, ctrl

    def build(self, m: Mapping[str, float]) -> DigitalLoop:
        n = len(self.states)
        Phi, _ = self._step(np.eye(n), m)
        if not np.all(np.isfinite(Phi)):
            raise GeerosInputError(
                _t(
                    "the simulated loop's linear map is not finite with these parameters and "
                    "gains (numerically singular)"
                )
            )  # fmt: skip
        return DigitalLoop(Phi, self.states, self.T, dict(self.gains), dict(m), self)

    def margins(self, loop: DigitalLoop, which: str) -> LoopMargins:
        if which not in ("V_x", "V_psi"):
            raise GeerosInputError(_t("loop must be 'V_x' or 'V_psi', got {which!r}", which=which))
        n = len(self.states)
        Z = np.hstack([np.eye(n), np.zeros((n, 1))])
        w = np.zeros(n + 1)
        w[n] = 1.0
        nxt, ctrl = self._step(Z, loop.multipliers, w, which)
        Ao, Bo = nxt[:, :n], nxt[:, n:]
        row = ctrl[0 if which == "V_x" else 1]
        Co, Do = row[:n][None, :], row[n:][None, :]
        # Positive feedback w = y closes the loop: L(z) = -(C (zI - A)^-1 B + D).
        T = self.T
        freqs = np.concatenate([np.geomspace(1e-2, 0.999 * math.pi / T, 6000)])
        zs = np.exp(1j * freqs * T)
        L = np.array([-(Co @ np.linalg.solve(zi * np.eye(n) - Ao, Bo) + Do)[0, 0] for zi in zs])
        mag = np.abs(L)
        pm, wc = math.inf, math.nan
        cross = np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0)
        for i in cross:
            f = (1.0 - mag[i]) / (mag[i + 1] - mag[i])
            Li = L[i] + f * (L[i + 1] - L[i])
            margin = 180.0 + math.degrees(math.atan2(Li.imag, Li.real))
            margin = (margin + 180.0) % 360.0 - 180.0
            if abs(margin) < abs(pm):
                pm, wc = margin, float(freqs[i] + f * (freqs[i + 1] - freqs[i]))
        sm = float(np.min(np.abs(1.0 + L)))

        # Gain margins from the eigenvalues of the loop closed through a factor k.
        def stable_k(k: float) -> bool:
            ev = np.linalg.eigvals(Ao + k * Bo @ Co / (1.0 - k * Do[0, 0]))
            free = np.argsort(np.abs(ev - 1.0))[:FREE_MODES]
            rest = np.delete(ev, free)
            return bool(np.all(np.abs(rest) < 1.0 - 1e-12))

        def edge(a: float, b: float) -> float:
            while abs(b - a) > 1e-5 * max(abs(a), abs(b)):
                c_ = 0.5 * (a + b)
                a, b = (c_, b) if stable_k(c_) else (a, c_)
            return 0.5 * (a + b)

        hi, k = math.inf, 1.0
        while k < 1e3:
            if not stable_k(k * 1.1):
                hi = edge(k, k * 1.1)
                break
            k *= 1.1
        lo, k = 0.0, 1.0
        while k > 1e-3:
            if not stable_k(k / 1.1):
                lo = edge(k, k / 1.1)
                break
            k /= 1.1
        return LoopMargins(which, lo, hi, pm, wc, sm)
