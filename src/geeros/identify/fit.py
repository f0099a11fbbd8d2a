"""The grey-box fit: parameters that make the twin reproduce the logs, with uncertainty.

Method (weighted non-linear least squares over every log at once):

* unknowns ``x``: positive physical parameters as ``log(p / p0)`` (relative, and positive
  by construction), ``K`` as ``K_t = K_b``; the sensor offsets ``gyro_bias`` (rad/s) and
  ``accel_offset`` (g) linearly, in units of 0.01;
* residuals: ``(predicted - measured) / sigma`` for every signal of every row of every
  log; ``sigma`` starts at the signal's measurement resolution (an encoder count, the
  decimals written), then, once fitted, becomes each signal's own residual RMS where
  that is larger (one re-weighting), so that no signal dominates by a wrong weight;
* ``scipy.optimize.least_squares`` (trust region, bounds: a factor 10 either way and the
  parameter table's ranges), with a forward-difference Jacobian of steps 1 % (0.001 rad/s
  for the gyro bias, 0.002 g for the accelerometer offset, above its 0.001 g rounding; the
  candidates of a Jacobian are simulated as one batch);
* covariance from the Jacobian ``J`` at the estimate, robust to residuals correlated in
  time (a closed loop driven by sensor noise): the sandwich ``(J^T J)^+ B (J^T J)^+`` with
  ``B`` summed over 1 s segments of the logs (for white residuals it is ``s^2 (J^T J)^-1``),
  through the singular value decomposition of ``J``; 95 % intervals
  ``x +- 1.96 sigma_x`` (for a log-parameter ``p0 e^(x +- 1.96 sigma_x)``); the
  correlation matrix;
* on balancing logs the Jacobian's interval is too narrow (measured on 20 simulated
  robots: it held the true J_theta in 55 % of cases, a in 75 %): the replay leaves out
  what makes the cost a step function of the parameters (the encoder counts, the IMU
  registers, the PWM's truncation), the loop's noise and the robot's clock phases (the
  A-Star's window, the IMU's latch), and their effect on the estimate is a bias and a
  spread that the residuals of one log do not show. The reported interval (``simulate``
  draws) is then a parametric bootstrap: each draw makes every log again with the twin
  on the estimate with the full sensor chain (noise of a new seed, counts, registers,
  PWM, clock phases, send phase), refits it with the same replay (two Gauss-Newton
  steps from the estimate) and the intervals are ``x - bias +- t sqrt(1 + 1/B) s``
  with the refits' mean offset ``bias`` and spread ``s`` (never narrower than the
  Jacobian's);
* a second interval by bootstrap over log segments (1 s blocks of rows, resampled with
  replacement, seeded), each draw refitted from the estimate;
* identifiability: singular values of the Jacobian with unit-norm columns; a parameter is
  *not identifiable* when no log depends on it, when it lies in a direction the logs do
  not determine (a singular value below 1e-2 of the largest), when its 95 % interval is
  wider than a factor 2 either way (``1.96 sigma_x > ln 2``), or when it is correlated
  beyond 0.999 with another (its marginal interval already counts the correlation), or
  when the logs barely depend on it (a factor 2 on it changes the residuals by less than
  half their size: the estimate would then follow whatever the model misses, not the
  parameter); the report says which experiment would reveal it (:data:`REVEAL`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from geeros.errors import GeerosInputError
from geeros.i18n import LazyText, _lt, _t, language
from geeros.identify.experiments import SENSOR_PARAMETERS, choose_lag
from geeros.params import PARAMETER_SPECS, ParameterSet

#: Relative finite-difference step of the log-parameters; absolute for the offsets.
FD_STEP = {"log": 0.01, "gyro_bias": 0.1, "accel_offset": 0.2, "timing": 0.1}
#: Scale of the linear (offset) unknowns.
OFFSET_SCALE = 0.01
#: Beyond this a log-scaled unknown overflows a double (exp(709.78) is the largest).
_EXP_MAX = 709.0
#: Limits of the search: a factor 10 either way of the starting value.
LOG_BOUND = math.log(10.0)
#: A direction with a singular value below this fraction of the largest is undetermined
#: (forward differences of 1 % leave errors of order 1e-3 in the normalised Jacobian).
RANK_TOL = 1e-2
#: Not identifiable beyond this log-standard deviation (95 % interval wider than x/ 2).
WIDE = math.log(2.0) / 1.96
#: Not identifiable beyond this correlation with another parameter.
CORR_MAX = 0.999
#: Bootstrap blocks, s.
SEGMENT_S = 1.0
Z95 = 1.959963984540054
#: The change probed by the sensitivity check: a factor 2, or 0.01 for an offset.
EFFECT_STEP = {True: math.log(2.0), False: 1.0}
#: Least relative change of the residuals from a factor 2 on a parameter.
MIN_EFFECT = 0.5

#: The experiment that reveals each parameter when the logs do not (catalogue messages).
REVEAL: dict[str, LazyText] = {
    "K_t": _lt(
        "K_t apart from K_b needs the motor current, which no lab program logs: an ammeter "
        "in series during a stand step; otherwise fit K (K_t = K_b)"
    ),
    "K_b": _lt(
        "K_b apart from K_t and d needs the motor current (V - R_m i = n K_b omega): an "
        "ammeter in series during a stand step; otherwise fit K (K_t = K_b)"
    ),
    "R_m": _lt(
        "voltage and speed give only the static gain n K/(n^2 K^2 + d R_m) and the time "
        "constant J R_m/(n^2 K^2 + d R_m): measure R_m with an ohmmeter across the motor, "
        "rotor blocked, and pass it with --set R_m=..."
    ),
    "K": _lt("a stand log (CommandeEnTension2, square steps) with R_m and the inertia known"),
    "d": _lt(
        "a stand log (CommandeEnTension2) with R_m and the inertia known: the stand "
        "determines two of K, R_m, d and J_W + n^2 J_m"
    ),
    "J_m": _lt(
        "a stand log gives J_W + n^2 J_m only with two of K, R_m, d known; balancing logs "
        "with speed steps add information"
    ),
    "J_W": _lt(
        "J_W is hidden behind n^2 J_m (100 times larger): compute it from the wheel (m R^2 / "
        "2) and fit J_m"
    ),
    "J_theta": _lt("a Geeros.py log balancing with speed set-point steps (+-20 cm/s, 3 s each)"),
    "a": _lt(
        "a Geeros.py log with speed steps; the accelerometer offset and a are best told "
        "apart with steps in both directions"
    ),
    "M": _lt(
        "weigh the robot without its wheels (kitchen scale) and pass --set M=...: in closed "
        "loop M trades off against a and J_theta"
    ),
    "J_psi": _lt(
        "in yaw the motors' reflected inertia (J_W + n^2 J_m) W^2 / (2 R^2) (0.025 kg m^2 "
        "with eq. 56) hides J_psi (0.0004): yaw-rate steps of Geeros.py barely reveal it; "
        "compute it from the body (a box: M (depth^2 + width^2) / 12) or swing the body as a "
        "bifilar pendulum"
    ),
    "W": _lt(
        "the encoders see only J_psi / W^2: measure the track with a ruler (centre to centre "
        "of the tyres), or log the gyro's yaw rate (AsservissementAngle.py's 'Vitesse de "
        "rotation gyro'), which the twin does not replay yet"
    ),
    "gyro_bias": _lt("a Geeros.py log of the robot balancing still for 5 s"),
    "accel_offset": _lt("a Geeros.py log of the robot balancing still for 5 s, then speed steps"),
}


def reveal(name: str, lang: str | None = None) -> str:
    """What would reveal ``name`` (in the current language)."""
    default = _lt("a log whose simulated set-up depends on it")
    return REVEAL.get(name, default).text(lang)


def fittable() -> tuple[str, ...]:
    """Every name ``--fit`` accepts."""
    return (*PARAMETER_SPECS, "K", *SENSOR_PARAMETERS)


@dataclass(frozen=True)
class Unknown:
    """One fitted quantity: its name, how ``x`` maps to it, and its start value.

    ``exp >= 0`` marks a nuisance of that experiment: the time of its set-point change
    ``change``, as the fraction ``x`` of the send period before the row that shows it.
    """

    name: str
    start: float
    log: bool
    exp: int = -1
    change: int = -1

    @property
    def timing(self) -> bool:
        return self.exp >= 0

    def value(self, x: float) -> float:
        if self.timing:
            return x
        if self.log:  # an interval the data leave unbounded reaches infinity, not an overflow
            return self.start * math.exp(x) if x < _EXP_MAX else math.inf
        return OFFSET_SCALE * x

    def x_of(self, value: float) -> float:
        if self.timing:
            return value
        return math.log(value / self.start) if self.log else value / OFFSET_SCALE

    def bounds(self, base: ParameterSet) -> tuple[float, float]:
        if self.timing:
            return (0.0, 1.0)
        if not self.log:
            return (-20.0, 20.0)  # +-0.2 rad/s (11 deg/s) or +-0.2 g
        spec = PARAMETER_SPECS["K_t" if self.name == "K" else self.name]
        lo, hi = -LOG_BOUND, LOG_BOUND
        if spec.low > 0:
            lo = max(lo, math.log(spec.low / self.start) + 1e-9)
        hi = min(hi, math.log(spec.high / self.start) - 1e-9)
        if self.name == "J_W":  # a wheel is at most a thin ring
            hi = min(hi, math.log(base.m * base.R**2 / self.start) - 1e-9)
        return (lo, hi)

    @property
    def step(self) -> float:
        if self.timing:
            return FD_STEP["timing"]
        return FD_STEP["log"] if self.log else FD_STEP[self.name]


@dataclass
class FitResult:
    """What the fit found, with its uncertainty and the evidence for it.

    Attributes
    ----------
    names : tuple of str
        Fitted quantities, in order.
    values : dict
        Estimates (SI units; ``gyro_bias`` rad/s, ``accel_offset`` g).
    start : dict
        Starting values.
    ci95 : dict
        The reported 95 % intervals, ``(low, high)`` (infinite when undetermined): the
        simulated refits' (bias-corrected) when ``sim_draws > 0``, else the Jacobian's.
    ci95_jacobian : dict
        95 % intervals from the Jacobian's sandwich covariance.
    sim_bias : dict
        Per quantity, the bias of the estimate that the simulated refits show (estimate
        minus the interval's centre; empty without them).
    sim_draws : int
        Simulated logs refitted (0: none; only for balancing experiments).
    boot95 : dict
        95 % bootstrap intervals (``None`` without bootstrap).
    rel_std : dict
        Standard deviation of ``x`` (relative for the log-parameters, in 0.01 for the offsets).
    corr : array (p, p)
        Correlation matrix of the estimates (NaN where undetermined).
    singular_values : array
        Of the Jacobian with unit-norm columns, largest first.
    identifiable : dict
        Per quantity, whether these logs determine it.
    why : dict
        Per non-identifiable quantity, the reason (current language).
    why_i18n : dict
        The same in each language: ``{"en": {...}, "fr": {...}}``.
    nuisance : dict
        Fitted nuisances: each balancing log's set-point change times, as the fraction of
        the send period before the row that first shows the change (0.5 = half-way).
    params : ParameterSet
        The fitted parameter set (the others as given).
    sensors : dict
        Fitted offsets (empty when none were fitted).
    rms : dict
        Per experiment and signal, ``(fitted, start)`` RMS residual in the signal's units.
    sigma : dict
        Per experiment and signal, the weight used (resolution or residual RMS).
    predictions : dict
        Per experiment, fitted and start predictions (``{"fit": {...}, "start": {...}}``).
    cost, dof, nfev, success, message
        Final SSR / 2, degrees of freedom ``m - p``, evaluations, convergence.
    bootstrap_draws : int
    """

    names: tuple[str, ...]
    values: dict[str, float]
    start: dict[str, float]
    ci95: dict[str, tuple[float, float]]
    boot95: dict[str, tuple[float, float] | None]
    rel_std: dict[str, float]
    corr: np.ndarray
    singular_values: np.ndarray
    identifiable: dict[str, bool]
    why: dict[str, str]
    params: ParameterSet
    sensors: dict[str, float]
    rms: dict[str, dict[str, tuple[float, float]]]
    sigma: dict[str, dict[str, float]]
    predictions: dict[str, dict[str, dict[str, np.ndarray]]]
    cost: float
    dof: int
    nfev: int
    success: bool
    message: str
    bootstrap_draws: int = 0
    ci95_jacobian: dict[str, tuple[float, float]] = field(default_factory=dict)
    sim_bias: dict[str, float] = field(default_factory=dict)
    sim_draws: int = 0
    why_i18n: dict[str, dict[str, str]] = field(default_factory=dict)
    nuisance: dict[str, float] = field(default_factory=dict)
    experiments: list[Any] = field(default_factory=list, repr=False)


class _Problem:
    """Residuals and their Jacobian over every experiment, for unknowns ``x``."""

    def __init__(
        self,
        experiments: Sequence[Any],
        unknowns: Sequence[Unknown],
        base: ParameterSet,
        sensors0: Mapping[str, float],
    ) -> None:
        self.exps = list(experiments)
        self.unknowns = list(unknowns)
        self.base = base
        self.sensors0 = dict(sensors0)
        self.measured = [e.measured() for e in self.exps]
        self.sigma = [{s: e.resolution(s) for s in e.signals} for e in self.exps]
        self.weights: np.ndarray | None = None
        self.nfev = 0

    def candidate(
        self, x: np.ndarray
    ) -> tuple[ParameterSet, dict[str, float], dict[int, np.ndarray]]:
        """Parameters, sensor offsets and set-point timings (per experiment) of ``x``."""
        over: dict[str, float] = {}
        sens = dict(self.sensors0)
        timing = {j: np.array(e.timing, float) for j, e in enumerate(self.exps)
                  if hasattr(e, "timing")}  # fmt: skip
        for u, xi in zip(self.unknowns, x, strict=True):
            if u.timing:
                timing[u.exp][u.change] = float(xi)
            elif u.name in SENSOR_PARAMETERS:
                sens[u.name] = u.value(float(xi))
            else:
                over[u.name] = u.value(float(xi))
        return self.base.with_overrides(over, name="identified"), sens, timing

    def predictions(self, xs: Sequence[np.ndarray]) -> list[list[dict[str, np.ndarray]]]:
        """Per candidate, per experiment, the predicted signals."""
        cands = [self.candidate(x) for x in xs]
        per_exp = []
        for j, e in enumerate(self.exps):
            kw = {"timings": [c[2][j] for c in cands]} if j in cands[0][2] else {}
            preds = e.predict([c[0] for c in cands], [c[1] for c in cands], **kw)
            per_exp.append([p.signals for p in preds])
        self.nfev += len(xs)
        return [[per_exp[j][i] for j in range(len(self.exps))] for i in range(len(xs))]

    def residual_of(self, pred: list[dict[str, np.ndarray]]) -> np.ndarray:
        parts = []
        for e, meas, sig, pe in zip(self.exps, self.measured, self.sigma, pred, strict=True):
            for s in e.signals:
                r = (pe[s] - meas[s]) / sig[s]
                parts.append(np.where(np.isfinite(r), r, 1e6))
        r = np.concatenate(parts)
        return r if self.weights is None else r * self.weights

    def fun(self, x: np.ndarray) -> np.ndarray:
        return self.residual_of(self.predictions([x])[0])

    def jac(self, x: np.ndarray) -> np.ndarray:
        xs = [x]
        for k, u in enumerate(self.unknowns):
            xk = x.copy()
            xk[k] += u.step
            xs.append(xk)
        preds = self.predictions(xs)
        r0 = self.residual_of(preds[0])
        cols = [(self.residual_of(preds[k + 1]) - r0) / u.step for k, u in enumerate(self.unknowns)]
        return np.column_stack(cols)

    def segments(self) -> np.ndarray:
        """Bootstrap block of every residual (1 s of rows of one experiment)."""
        out = []
        block = 0
        for e in self.exps:
            t = e.t
            seg = np.floor((t - t[0]) / SEGMENT_S).astype(int)
            for _ in e.signals:
                out.append(block + seg)
            block += int(seg.max()) + 1
        return np.concatenate(out)


def _unknowns(
    names: Sequence[str], base: ParameterSet, sensors0: Mapping[str, float]
) -> list[Unknown]:
    out = []
    known = fittable()
    for n in names:
        if n not in known:
            raise GeerosInputError(
                _t("--fit: unknown parameter {n!r}; fittable: {known}", n=n, known=", ".join(known))
            )
        if n in SENSOR_PARAMETERS:
            out.append(Unknown(n, float(sensors0.get(n, 0.0)), log=False))
            continue
        start = base.K_t if n == "K" else float(getattr(base, n))
        if not start > 0:
            raise GeerosInputError(
                _t(
                    "--fit {n}: its starting value is {start:g}; give a positive one with --set "
                    "{n}=...",
                    n=n,
                    start=start,
                )
            )
        out.append(Unknown(n, start, log=True))
    if len(set(names)) != len(names):
        raise GeerosInputError(_t("--fit: a parameter is named twice"))
    if "K" in names and ({"K_t", "K_b"} & set(names)):
        raise GeerosInputError(_t("--fit: K sets K_t and K_b; name K or them, not both"))
    return out


def _depends(exp: Any, name: str) -> bool:
    if name == "K":
        return "K_t" in exp.depends
    return name in exp.depends


def sensor_guess(experiments: Sequence[Any]) -> dict[str, float]:
    """Starting offsets from balancing logs: the mean gyro rate (the body does not rotate
    on average) and the mean accelerometer reading (the body is about upright)."""
    logs = [e.log for e in experiments if e.kind in ("balance", "yaw")]
    if not logs:
        return {}
    gyro = float(np.mean(np.concatenate([lg.signal("gyro") for lg in logs])))
    acc = float(np.mean(np.concatenate([lg.signal("thetames") for lg in logs])))
    return {"gyro_bias": gyro, "accel_offset": acc}


def fit(
    experiments: Sequence[Any],
    names: Sequence[str],
    base: ParameterSet,
    bootstrap: int = 0,
    seed: int = 0,
    max_nfev: int = 40,
    simulate: int = 0,
) -> FitResult:
    """Fit ``names`` so that the twin reproduces every experiment's log.

    Parameters
    ----------
    experiments : sequence
        :class:`~geeros.identify.experiments.StandExperiment` /
        :class:`~geeros.identify.experiments.BalanceExperiment` objects.
    names : sequence of str
        Quantities to fit (:func:`fittable`); the others stay as in ``base``.
    base : ParameterSet
        Starting and fixed values.
    bootstrap : int
        Bootstrap draws over 1 s log segments (0: none).
    seed : int
        Seed of the bootstrap.
    max_nfev : int
        Most iterations of the optimiser per fit.
    simulate : int
        Draws of the parametric bootstrap of balancing logs (0: none): the reported
        ``ci95`` then come from logs made again by the twin on the estimate and refitted
        (see the module's docstring). Ignored when a stand log is fitted: the stand's
        Jacobian interval holds (its replay leaves out only the counts, noise of one
        count with no loop to carry it).

    Returns
    -------
    FitResult

    Raises
    ------
    GeerosInputError
        Unknown names, no experiment, or more unknowns than residuals.
    """
    from scipy.optimize import least_squares

    if not experiments:
        raise GeerosInputError(_t("no log to fit"))
    sensors0 = sensor_guess(experiments)
    experiments = [choose_lag(e, base, sensors0) for e in experiments]
    unknowns = _unknowns(names, base, sensors0)
    n_named = len(unknowns)
    for j, e in enumerate(experiments):
        for c in range(len(getattr(e, "timing", ()))):
            unknowns.append(Unknown(f"{e.name}:change{c}", 0.5, log=False, exp=j, change=c))
    prob = _Problem(experiments, unknowns, base, sensors0)
    p = len(unknowns)
    x0 = np.zeros(p)
    for k, u in enumerate(unknowns):
        x0[k] = 0.0 if u.log else u.x_of(u.start)
    lo, hi = zip(*(u.bounds(base) for u in unknowns), strict=True) if p else ((), ())
    bounds = (np.array(lo, float), np.array(hi, float))
    start_pred = prob.predictions([x0])[0]
    m = prob.fun(x0).size
    if m <= p:
        raise GeerosInputError(
            _t("{m} residuals for {p} unknowns: the logs are too short", m=m, p=p)
        )

    def solve(x_start: np.ndarray, nfev: int) -> Any:
        return least_squares(
            prob.fun,
            x_start,
            jac=prob.jac,
            bounds=bounds,
            method="trf",
            x_scale=1.0,
            max_nfev=nfev,
            xtol=1e-6,
            ftol=1e-8,
        )

    sol = solve(x0, max_nfev) if p else None
    x_hat = sol.x if sol is not None else x0
    if sol is not None:
        # The rows' lag was chosen on the starting parameters, which may miss the log by
        # more than a period's worth, and a fit then bends the parameters to the wrong lag
        # (a stand log 11 % off in K kept lag 0 and came out with K 13 % low and d 150 %
        # high): each log's other lag is fitted too, the lower cost kept.
        import dataclasses

        best = float(sol.cost)
        for j, e in enumerate(experiments):
            if not hasattr(e, "lag"):
                continue
            trial = list(experiments)
            trial[j] = dataclasses.replace(e, lag=1 - e.lag)
            prob_t = _Problem(trial, unknowns, base, sensors0)
            sol_t = least_squares(prob_t.fun, x0, jac=prob_t.jac, bounds=bounds, method="trf",
                                  x_scale=1.0, max_nfev=max_nfev, xtol=1e-6, ftol=1e-8)  # fmt: skip
            if sol_t.cost < best:
                best, sol, experiments, prob = float(sol_t.cost), sol_t, trial, prob_t
        x_hat = sol.x
        start_pred = prob.predictions([x0])[0]
    # One re-weighting: each signal's sigma becomes its residual RMS where larger.
    pred = prob.predictions([x_hat])[0]
    for j, e in enumerate(prob.exps):
        for s in e.signals:
            prob.sigma[j][s] = max(prob.sigma[j][s], _rms(pred[j][s] - prob.measured[j][s]))
    if p:
        sol = solve(x_hat, max_nfev)
        x_hat = sol.x
    r = prob.fun(x_hat)
    J = prob.jac(x_hat) if p else np.zeros((m, 0))
    dof = m - p
    stats = _uncertainty(J, r, prob.segments(), unknowns, experiments)
    sim_dx = np.zeros((0, p))
    if simulate and p and all(e.kind in ("balance", "yaw") for e in prob.exps):
        sim_dx = _simulation_draws(prob, J, x_hat, simulate, seed)
    boot: dict[str, tuple[float, float] | None] = {u.name: None for u in unknowns}
    if bootstrap and p:
        boot = _bootstrap(prob, solve, x_hat, bootstrap, seed)
        # Refits started at the estimate stay near it along undetermined directions: no
        # bootstrap interval where the Jacobian finds none.
        boot = {k: (None if not math.isfinite(stats["sd"][i]) else v)
                for i, (k, v) in enumerate(boot.items())}  # fmt: skip
    fitted, sens, timing = prob.candidate(x_hat)
    final = prob.predictions([x_hat])[0]
    rms_tab: dict[str, dict[str, tuple[float, float]]] = {}
    preds: dict[str, dict[str, dict[str, np.ndarray]]] = {}
    for j, e in enumerate(prob.exps):
        rms_tab[e.name] = {}
        for s in e.signals:
            meas = prob.measured[j][s]
            rms_tab[e.name][s] = (_rms(final[j][s] - meas), _rms(start_pred[j][s] - meas))
        preds[e.name] = {"fit": final[j], "start": start_pred[j]}
    nuisance = {u.name: float(x) for u, x in zip(unknowns, x_hat, strict=True) if u.timing}
    for j, t_frac in timing.items():  # the replays of the report use the fitted timings
        prob.exps[j].timing = tuple(float(v) for v in t_frac)
    named = unknowns[:n_named]
    values = {u.name: u.value(float(x)) for u, x in zip(named, x_hat, strict=False)}
    boot = {u.name: boot[u.name] for u in named}
    ci_jac, ci = {}, {}
    sim_bias: dict[str, float] = {}
    n_sim = sim_dx.shape[0]
    if n_sim >= 2:
        from scipy.stats import t as student

        z_sim = float(student.ppf(0.975, n_sim - 1)) * math.sqrt(1.0 + 1.0 / n_sim)
    for k, u in enumerate(named):
        sd = stats["sd"][k]
        ci_jac[u.name] = (
            (u.value(x_hat[k] - stats["z"] * sd), u.value(x_hat[k] + stats["z"] * sd))
            if math.isfinite(sd)
            else (-math.inf if not u.log else 0.0, math.inf)
        )
        ci[u.name] = ci_jac[u.name]
        if n_sim >= 2 and math.isfinite(sd):
            # Bias-corrected: the refits' mean offset is the estimate's bias; the spread
            # is the larger of the refits' (a prediction for one more draw) and the
            # Jacobian's, so that neither understates it.
            bias = float(np.mean(sim_dx[:, k]))
            half = max(z_sim * float(np.std(sim_dx[:, k], ddof=1)), stats["z"] * sd)
            centre = x_hat[k] - bias
            ci[u.name] = (u.value(centre - half), u.value(centre + half))
            sim_bias[u.name] = u.value(x_hat[k]) - u.value(centre)
            if stats["ok"][u.name] and half > (Z95 * WIDE if u.log else Z95 * 5.0):
                # The verdict "wider than a factor 2" on the interval reported.
                stats["ok"][u.name] = False
                for lang in ("en", "fr"):
                    stats["why_i18n"][lang][u.name] = (
                        _t("its 95 % interval from simulated refits is wider than a factor 2", lang)
                        if u.log
                        else _t("its 95 % interval from simulated refits is wider than +-0.1", lang)
                    ) + ". " + _t("What would reveal it: ", lang) + reveal(
                        u.name, lang
                    )  # fmt: skip
                stats["why"] = stats["why_i18n"][language()]
    keep = {u.name for u in named}
    return FitResult(
        names=tuple(u.name for u in named),
        values=values,
        start={u.name: u.start for u in named},
        ci95=ci,
        ci95_jacobian=ci_jac,
        sim_bias=sim_bias,
        sim_draws=n_sim,
        boot95=boot,
        rel_std={u.name: float(stats["sd"][k]) for k, u in enumerate(named)},
        corr=stats["corr"][:n_named, :n_named],
        singular_values=stats["sv"],
        identifiable={k: v for k, v in stats["ok"].items() if k in keep},
        why={k: v for k, v in stats["why"].items() if k in keep},
        why_i18n={
            lg: {k: v for k, v in w.items() if k in keep} for lg, w in stats["why_i18n"].items()
        },
        params=fitted,
        sensors={k: v for k, v in sens.items() if k in values},
        rms=rms_tab,
        sigma={e.name: dict(prob.sigma[j]) for j, e in enumerate(prob.exps)},
        predictions=preds,
        cost=0.5 * float(r @ r),
        dof=dof,
        nfev=prob.nfev,
        success=bool(sol.success) if sol is not None else True,
        message=str(sol.message) if sol is not None else "nothing to fit",
        bootstrap_draws=int(bootstrap) if p else 0,
        experiments=list(prob.exps),
        nuisance=nuisance,
    )


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(a**2)))


def _uncertainty(
    J: np.ndarray,
    r: np.ndarray,
    segments: np.ndarray,
    unknowns: Sequence[Unknown],
    experiments: Sequence[Any],
) -> dict[str, Any]:
    """Covariance, correlation, singular values and the identifiability verdicts.

    The covariance is the sandwich ``A+ B A+`` with ``A = J^T J`` (pseudo-inverse on the
    determined directions) and ``B = sum_g (J_g^T r_g)(J_g^T r_g)^T`` over the 1 s segments
    ``g``: residuals of a closed loop driven by sensor noise are correlated in time, and
    ``s^2 (J^T J)^-1`` (white residuals) would understate the spread; with white
    residuals both agree.
    """
    p = J.shape[1]
    norms = np.linalg.norm(J, axis=0)
    zero = norms <= 1e-12 * max(float(norms.max(initial=0.0)), 1e-300)
    Jn = J[:, ~zero] / norms[~zero] if (~zero).any() else np.zeros((J.shape[0], 0))
    sv_n = np.linalg.svd(Jn, compute_uv=False) if Jn.size else np.zeros(0)
    sd = np.full(p, math.inf)
    cov = np.full((p, p), np.nan)
    weak = np.zeros(p, bool)
    z = Z95
    if Jn.size:
        _, S, Vt = np.linalg.svd(Jn, full_matrices=False)
        keep = S > RANK_TOL * S[0]
        inv = np.where(keep, 1.0 / np.where(S > 0, S, 1.0) ** 2, 0.0)
        A_pinv = (Vt.T * inv) @ Vt
        g = Jn * r[:, None]
        scores = np.zeros((int(segments.max()) + 1, Jn.shape[1]))
        np.add.at(scores, segments, g)
        n_seg = int((np.abs(scores).sum(axis=1) > 0).sum())
        small = n_seg / max(n_seg - 1, 1)  # finite-cluster correction
        # With G segments the variance is estimated on G - 1 degrees of freedom: the
        # quantile of Student's t, not of the normal law.
        from scipy.stats import t as student

        z = float(student.ppf(0.975, max(n_seg - 1, 1)))
        B = scores.T @ scores * small
        cov_n = A_pinv @ B @ A_pinv
        idx = np.flatnonzero(~zero)
        scale = 1.0 / norms[idx]
        cov[np.ix_(idx, idx)] = cov_n * np.outer(scale, scale)
        # Parameters with a share of an undetermined direction
        for v in Vt[~keep]:
            weak[idx[np.abs(v) > 0.1]] = True
        sd[idx] = np.sqrt(np.maximum(np.diag(cov)[idx], 0.0))
        sd[weak] = math.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.sqrt(np.outer(np.diag(cov), np.diag(cov)))
    ok: dict[str, bool] = {}
    why: dict[str, str] = {}
    names = [u.name for u in unknowns]
    # Sensitivity: how much a factor 2 (an offset: 0.01) changes the residuals, relative to
    # their size. Below MIN_EFFECT the estimate rests on details of the residual that no
    # model gets right (measured: K 1000, J_theta 1.8, a 7.7, J_psi 0.13 on the test logs).
    effect = np.array([EFFECT_STEP[u.log] for u in unknowns]) * norms
    effect = effect / max(float(np.linalg.norm(r)), 1e-300)

    def verdict(k: int, u: Unknown, lang: str) -> list[str]:
        """Why ``u`` is not identifiable (empty if it is), in ``lang``."""
        if zero[k] or not any(_depends(e, u.name) for e in experiments):
            return [_t("no log depends on it", lang)]
        if weak[k]:
            partners = ", ".join(
                names[j] for j in range(p) if j != k and weak[j] and not unknowns[j].timing
            )
            return [
                _t(
                    "these logs determine only a combination of it with {partners}",
                    lang,
                    partners=partners or _t("others", lang),
                )
            ]
        if u.log and effect[k] < MIN_EFFECT:
            pct = 100 * effect[k]
            return [
                _t(
                    "the logs barely depend on it: a factor 2 changes the residuals by {pct:.0f} "
                    "% of their size, so the estimate would follow what the model does not "
                    "capture",
                    lang,
                    pct=pct,
                )
            ]
        out = []
        if sd[k] > (WIDE if u.log else 5.0):
            out.append(
                _t("its 95 % interval is wider than a factor 2", lang)
                if u.log
                else _t("its 95 % interval is wider than +-0.1", lang)
            )  # fmt: skip
        strong = ", ".join(
            names[j]
            for j in range(p)
            if j != k
            and not unknowns[j].timing
            and np.isfinite(corr[k, j])
            and abs(corr[k, j]) > CORR_MAX
        )
        if strong:
            out.append(
                _t(
                    "correlated beyond {CORR_MAX} with {strong}",
                    lang,
                    CORR_MAX=CORR_MAX,
                    strong=strong
                )
            )  # fmt: skip
        return out

    why_i18n: dict[str, dict[str, str]] = {"en": {}, "fr": {}}
    for k, u in enumerate(unknowns):
        for lang in ("en", "fr"):
            reasons = verdict(k, u, lang)
            if reasons:
                why_i18n[lang][u.name] = (
                    "; ".join(reasons)
                    + ". "
                    + _t("What would reveal it: ", lang)
                    + reveal(u.name, lang)
                )
        ok[u.name] = u.name not in why_i18n["en"]
    why = why_i18n[language()]
    return {"sd": sd, "corr": corr, "sv": sv_n, "ok": ok, "why": why, "why_i18n": why_i18n,
            "z": z,
            "effect": effect}  # fmt: skip


def _bootstrap(
    prob: _Problem, solve: Any, x_hat: np.ndarray, draws: int, seed: int
) -> dict[str, tuple[float, float] | None]:
    """Percentile 95 % intervals from refits on log segments resampled with replacement."""
    seg = prob.segments()
    n_seg = int(seg.max()) + 1
    rng = np.random.default_rng(seed)
    xs = []
    for _ in range(draws):
        counts = np.bincount(rng.integers(0, n_seg, n_seg), minlength=n_seg)
        prob.weights = np.sqrt(counts[seg].astype(float))
        try:
            xs.append(solve(x_hat, 8).x)
        finally:
            prob.weights = None
    arr = np.array(xs)
    out: dict[str, tuple[float, float] | None] = {}
    for k, u in enumerate(prob.unknowns):
        lo, hi = np.percentile(arr[:, k], [2.5, 97.5])
        out[u.name] = (u.value(float(lo)), u.value(float(hi)))
    return out


def replay_rms(
    experiments: Sequence[Any], params: ParameterSet, sensors: Mapping[str, float] | None = None
) -> dict[str, dict[str, float]]:
    """RMS difference between each log and the twin run on ``params``, per signal.

    ``sensors`` gives the offsets (default: guessed from the balancing logs as the fit
    starts). This is the check on held-back logs.
    """
    sens = dict(sensor_guess(experiments)) if sensors is None else dict(sensors)
    out: dict[str, dict[str, float]] = {}
    for e in experiments:
        e = choose_lag(e, params, sens)
        pred = e.predict([params], [sens])[0].signals
        meas = e.measured()
        out[e.name] = {s: _rms(pred[s] - meas[s]) for s in e.signals}
    return out


def _synthetic(
    exp: Any,
    params: ParameterSet,
    sensors: Mapping[str, float],
    timing: Sequence[float] | np.ndarray,
    rng: np.random.Generator,
    folder: Any,
) -> Any:
    """A new log of ``exp``'s set-up made by the twin on ``params``: same set-points (the
    changes at the fitted times), rows, multipliers and battery; every sensor effect on
    (noise of a new seed, counts, IMU registers, PWM, the A-Star's and the IMU's clocks),
    a send phase drawn within the 10 ms that the rounded ``Temps`` leaves unknown."""
    from pathlib import Path

    from geeros.identify.experiments import make_experiment
    from geeros.identify.logs import read_log
    from geeros.identify.synth import balance_log

    log = exp.log
    t0 = float(log.t[0])
    phase = max(t0 % 0.1 + float(rng.uniform(-0.005, 0.005)), 0.0)
    first = round(phase, 2)
    steps: dict[str, list[tuple[float, float]]] = {"vxref": [], "xiref": []}
    scale = {"vxref": 0.01, "xiref": -math.pi / 180.0}
    settle = 5.0  # balancing still before the first row, s (longer than the replay's pre-roll)
    for sig in steps:
        if exp._initial[sig]:  # held from the start of the settling
            steps[sig].append((-settle, exp._initial[sig] / scale[sig]))
    for k, (sig, lo, hi, _old, new) in enumerate(exp.changes):
        frac = timing[k] if k < len(timing) else 0.5
        tau = lo + frac * (hi - lo)
        steps[sig].append((tau - exp.pre_roll + first, new / scale[sig]))
    text = balance_log(
        params,
        speed_steps=steps["vxref"],
        yaw_steps=steps["xiref"],
        duration=phase + log.duration + 0.05,
        seed=int(rng.integers(1, 2**31 - 1)),
        gyro_bias_dps=math.degrees(float(sensors.get("gyro_bias", 0.0))),
        accel_offset_g=float(sensors.get("accel_offset", 0.0)),
        multipliers=dict(exp.multipliers),
        settle=settle,
        phase=phase,
        v_batt=exp.v_batt,
    )
    path = Path(folder) / log.path.name
    path.write_text(text, encoding="utf-8")
    return make_experiment(read_log(path), exp.kind, multipliers=dict(exp.multipliers),
                           v_batt=exp.v_batt, pre_roll=exp.pre_roll)  # fmt: skip


def _simulation_draws(
    prob: _Problem, J: np.ndarray, x_hat: np.ndarray, draws: int, seed: int
) -> np.ndarray:
    """Refits of logs regenerated by the twin on the estimate, minus the estimate.

    Each draw makes every (balancing) log again on the fitted parameters and offsets with
    the full sensor chain (:func:`_synthetic`), then refits it with the same replay, by
    two Gauss-Newton steps from the estimate (the Jacobian of the measured logs where the
    new log has the same rows, else its own). The spread of the refits is the estimate's
    spread, and their mean offset its bias, including what the replay leaves out (noise,
    counts, IMU registers, PWM, the clocks' phases), which the Jacobian does not see.
    """
    import tempfile

    params, sens, timing = prob.candidate(x_hat)
    rng = np.random.default_rng(seed)
    out = []
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(draws):
            exps = [_synthetic(e, params, sens, timing[j], rng, folder)
                    for j, e in enumerate(prob.exps)]  # fmt: skip
            if any(len(a.timing) != len(b.timing) for a, b in zip(exps, prob.exps, strict=True)):
                continue  # a change fell elsewhere: not the same experiment
            sub = _Problem(exps, prob.unknowns, prob.base, prob.sensors0)
            sub.sigma = [dict(s) for s in prob.sigma]
            same = all(a.t.shape == b.t.shape and np.allclose(a.t, b.t)
                       for a, b in zip(exps, prob.exps, strict=True))  # fmt: skip
            Jb = J if same else sub.jac(x_hat)
            x = x_hat.copy()
            for _step in range(2):
                r = sub.fun(x)
                if not np.all(np.abs(r) < 1e6):  # the simulated robot fell: no refit
                    break
                x = x + _solve_gn(Jb, r)
            else:
                out.append(x - x_hat)
    return np.array(out).reshape(-1, x_hat.size)


def _solve_gn(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The Gauss-Newton step ``-J+ r`` on the directions the Jacobian determines."""
    norms = np.linalg.norm(J, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    U, S, Vt = np.linalg.svd(J / norms, full_matrices=False)
    keep = S > RANK_TOL * S[0]
    step = Vt.T[:, keep] @ ((U[:, keep].T @ r) / S[keep])
    return -step / norms
