"""Benchmark: one closed-loop run with ``geeros.sim.simulate`` against python-control.

Both runs are the same closed loop: the stock controller (Geeros.py's PI law and its
complementary filter), the realistic sensors (encoders, sliding-window speed, IMU with
noise, bias and offset, low-pass filter, accelerometer contamination), the actuators
(PWM saturated at +-V_batt, battery) and the nonlinear plant ``GeerosModel.f``, from a
5 deg tilt, with a speed set-point step at 2 s and a yaw-rate step at 5 s.

* **geeros**: :func:`geeros.sim.simulate` as it runs by default: the whole loop compiled
  (:mod:`geeros.sim.fast`, ``sim/_fastloop.c``, the plant by the generated RK4 in C, 1 ms).
* **geeros, Python step code**: ``simulate(..., fast=False)``, the reference engine (the
  same plant RK4 in C, sensors, program and actuators in Python/NumPy); its result is
  checked equal to the compiled one, bit for bit.
* **python-control**: the plant as ``control.nlsys(updfcn=lambda t, x, u, params:
  model.f(t, x, u[:2], u[2:]))`` integrated by ``control.input_output_response`` (SciPy's
  ``solve_ivp``, RK45) over each 10 ms control period with the voltages held.
  python-control cannot interconnect a continuous plant with a discrete controller whose
  sensors quantise, filter and add noise, so the loop is closed period by period: the
  engine's own :class:`~geeros.sim.engine.Simulation` runs everything between periods (the
  same sensor, program and actuator code, the same noise draws), and only its plant
  integration step is replaced. That keeps the comparison about the plant and loop
  machinery, not about two different controllers.

Agreement, two checks:

* with every sensor and actuator effect on (the timed run), the runs agree to within a few
  encoder counts (``TOLERANCE_QUANTISED``): the encoders (816 counts per revolution), the
  IMU's 16-bit registers and the integer PWM are discontinuous, so an integration
  difference of 1e-9 can move a reading across a count boundary at some tick; from then on
  the runs differ by the stable loop's response to one count;
* with those three quantisers off (noise, filters, contamination, saturations still on),
  the closed loop is smooth and the runs agree to integrator precision
  (``TOLERANCE_SMOOTH``): RK4 at 1 ms (local error ~1e-12) against RK45 at ``rtol`` =
  1e-6, ``atol`` = 1e-9.

Run: ``python benchmarks/bench_closed_loop.py [--duration 10] [--repeat 3]``; prints the
three wall-clock times, both ratios to python-control and the state difference. The goal is
a ratio of at least 100 for the default ``simulate``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass

import control as ct
import numpy as np

from geeros.model.numeric import GeerosModel
from geeros.sim.actuators import ActuatorConfig
from geeros.sim.engine import SimConfig, Simulation, simulate
from geeros.sim.references import Profile
from geeros.sim.result import SimResult
from geeros.sim.sensors import SensorConfig

STATE_NAMES = ("x_m", "y_m", "psi", "theta_m", "theta", "v_m", "omega", "xi")

#: Agreement with the quantisers on, per state (largest difference over the run): five
#: encoder counts (5 x 2 pi / 816 = 0.038 rad of wheel, 1.7 mm of travel, 0.02 rad of yaw
#: with W = 0.17 m), 0.2 deg of tilt, 5 mm/s of speed, 0.05 rad/s in the rates (the
#: response to a count in the 10-period speed window). Observed: about a third of these.
TOLERANCE_QUANTISED = np.array([2e-3, 2e-3, 2e-2, 3.8e-2, 3.5e-3, 5e-3, 5e-2, 5e-2])

#: Agreement with the quantisers off: integrator precision (observed ~3e-8 over 10 s).
TOLERANCE_SMOOTH = 1e-6

#: python-control's solve_ivp tolerances (SciPy's defaults, rtol = 1e-3, would be less
#: accurate than our RK4 by orders of magnitude; these are the cheapest that match it to
#: the TOLERANCE_SMOOTH level).
SOLVE_IVP = {"rtol": 1e-6, "atol": 1e-9}


def scenario(duration: float = 10.0, quantisers: bool = True) -> SimConfig:
    """The benchmark's closed loop: stock controller, sensors on, one robot.

    ``quantisers=False`` turns off the encoder counts, the IMU registers and the integer
    PWM (for the smooth agreement check); every other effect stays on.
    """
    return SimConfig(
        sensors=SensorConfig(encoder_quantisation=quantisers, quantisation=quantisers),
        actuators=ActuatorConfig(pwm=quantisers),
        duration=duration,
        x0=[0.0, 0.0, 0.0, 0.0, math.radians(5.0), 0.0, 0.0, 0.0],
        controller="stock",
        speed=Profile((0.0, 2.0, 2.0), (0.0, 0.0, 0.2)),  # 20 cm/s from 2 s
        yaw_rate=Profile((0.0, 5.0, 5.0), (0.0, 0.0, math.radians(45.0))),  # 45 deg/s from 5 s
        seed=7,
        name="benchmark",
    )


class PythonControlSimulation(Simulation):
    """The engine with its plant step replaced by python-control's ``input_output_response``.

    Overrides the engine's per-period plant hook (``Simulation._integrate``); everything
    else (sensors, program, actuators, events, fall detection) is the engine's code.
    """

    def __init__(self, config: SimConfig) -> None:
        if config.delay or config.jitter or config.solver != "rk4":
            raise ValueError("the baseline supports delay = jitter = 0 and the rk4 config only")
        super().__init__(config, compiled=False)  # the hook is in the Python step code
        model = GeerosModel(self.p0[0], variant=config.variant, backend="numpy")  # type: ignore[arg-type]
        self.plant = ct.nlsys(
            updfcn=lambda t, x, u, params: model.f(t, x, u[:2], u[2:]),
            inputs=["V_RD", "V_RG", "Q_theta_m", "Q_theta", "Q_psi"],
            states=list(self.state_names),
            outputs=list(self.state_names),
            name="geeros_plant",
        )
        # The states at every physics step of the period: the sensors see them (the IMU's
        # 1 kHz filter, the A-Star's sampling instant), as in the engine.
        self.T = np.linspace(0.0, config.control_dt, self.nsub + 1)

    def _integrate(self, u_new: np.ndarray, w: np.ndarray | None, e: np.ndarray | None) -> None:
        x_old = self.x
        steps = np.empty((self.nsub + 1, self.n, self.n_x))
        for i in range(self.n):
            wi = np.zeros(3) if w is None else w[i]
            held = np.repeat(np.concatenate([u_new[i], wi])[:, None], len(self.T), axis=1)
            resp = ct.input_output_response(
                self.plant, self.T, held, X0=x_old[i], solve_ivp_kwargs=SOLVE_IVP
            )
            steps[:, i] = resp.states.T
        sens = self.sensors
        if sens.needs_substeps:
            need = sens.imu_timed and sens.config.accel_contamination
            w_arr = np.zeros((self.n, 3)) if w is None else w
            for j in range(1, self.nsub + 1):
                xj = steps[j]
                imu = self._kernels.derivative_and_imu(xj, u_new, w_arr, self.p, sens.h_imu, need)
                sens.substep(j, self.k * self.nsub + j, xj, imu)
        self.u = u_new
        self._check(x_old, steps[-1].copy())


def run_python_control(config: SimConfig) -> np.ndarray:
    """The baseline run; returns the states at the control ticks, ``(n_ticks + 1, n_x)``."""
    sim = PythonControlSimulation(config)
    states = [sim.x[0].copy()]
    for _ in range(sim.n_ticks):
        sim.step()
        states.append(sim.x[0].copy())
    return np.array(states)


def states_of_result(result: SimResult) -> np.ndarray:
    """The true states at the control ticks ``t_k = k T``, ``(n_ticks + 1, n_x)``."""
    return np.column_stack([result.signals[n][:, 0] for n in STATE_NAMES])


def max_difference(config: SimConfig) -> np.ndarray:
    """Largest difference per state between the two runs of ``config`` over the run.

    ``simulate`` records the state at each tick ``t_k`` (``n_ticks + 1`` samples); the
    baseline's list holds ``x0`` then the state after each period, i.e. the same instants.
    """
    ours = states_of_result(simulate(config))
    base = run_python_control(config)
    return np.max(np.abs(ours - base[: len(ours)]), axis=0)


@dataclass
class BenchResult:
    """Timings (s, best of the repeats), their ratio and the agreement of the runs."""

    duration: float
    t_geeros: float
    t_python_control: float
    diff_quantised: np.ndarray
    diff_smooth: np.ndarray
    batch: int = 0
    t_batch: float = math.nan
    t_python_step: float = math.nan
    fast_equals_python: bool = True

    @property
    def ratio(self) -> float:
        """How many times faster ``simulate`` (compiled loop) is than the python-control loop."""
        return self.t_python_control / self.t_geeros

    @property
    def ratio_python_step(self) -> float:
        """How many times faster the Python step code is than the python-control loop."""
        return self.t_python_control / self.t_python_step

    @property
    def agree(self) -> bool:
        """Both agreement checks pass (see the module docstring)."""
        return bool(
            np.all(self.diff_quantised <= TOLERANCE_QUANTISED)
            and np.all(self.diff_smooth <= TOLERANCE_SMOOTH)
            and self.fast_equals_python
        )


def run(duration: float = 10.0, repeat: int = 3, batch: int = 0) -> BenchResult:
    """Time the three runs (sensors on) and check their agreement, quantised and smooth.

    The compiled and the Python step paths must give the same states bit for bit.

    ``batch > 0`` also times ``simulate`` of that many robots at once (per-robot noise
    streams), for the per-robot cost of a batch; it is not part of the goal's ratio.
    """
    config = scenario(duration)
    simulate(config.with_overrides(duration=0.1))  # warm-up: C kernels compiled and loaded
    t_geeros = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = simulate(config)
        t_geeros = min(t_geeros, time.perf_counter() - t0)
    t_step = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        res_step = simulate(config, fast=False)
        t_step = min(t_step, time.perf_counter() - t0)
    same = bool(np.array_equal(states_of_result(res_step), states_of_result(res)))
    t0 = time.perf_counter()
    base = run_python_control(config)
    t_base = time.perf_counter() - t0  # one run: it is long and varies little
    ours = states_of_result(res)
    diff_q = np.max(np.abs(ours - base[: len(ours)]), axis=0)
    diff_s = max_difference(scenario(duration, quantisers=False))
    t_batch = math.nan
    if batch > 0:
        t0 = time.perf_counter()
        simulate(config, n=batch)
        t_batch = time.perf_counter() - t0
    return BenchResult(duration, t_geeros, t_base, diff_q, diff_s, batch, t_batch, t_step, same)


def profile_simulate(duration: float = 10.0, top: int = 12) -> str:
    """Where ``simulate`` spends its time: cProfile's top functions by own time."""
    import cProfile
    import io
    import pstats

    config = scenario(duration)
    simulate(config.with_overrides(duration=0.1))
    prof = cProfile.Profile()
    prof.runcall(simulate, config)
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(top)
    return out.getvalue()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time (s)")
    parser.add_argument("--repeat", type=int, default=3, help="timed repeats of simulate (best)")
    parser.add_argument(
        "--batch", type=int, default=100, help="also time a batch of this many robots (0: skip)"
    )
    parser.add_argument("--profile", action="store_true", help="also profile simulate")
    args = parser.parse_args(argv)
    r = run(args.duration, args.repeat, args.batch)
    print(f"closed loop, {r.duration:g} s simulated, stock controller, sensors on")
    print(f"  geeros.sim.simulate, compiled loop (default): {r.t_geeros * 1e3:9.1f} ms")
    print(f"  geeros.sim.simulate, Python step (fast=False): {r.t_python_step * 1e3:9.1f} ms")
    print(f"  python-control input_output_response (RK45) : {r.t_python_control * 1e3:9.1f} ms")
    print(f"  ratio: {r.ratio:.1f}x (goal: >= 100x); Python step path: {r.ratio_python_step:.1f}x")
    print(
        f"  compiled loop = Python step code, bit for bit: "
        f"{'yes' if r.fast_equals_python else 'NO'}"
    )
    if r.batch:
        per_robot = r.t_batch / r.batch
        print(
            f"  batch of {r.batch} robots in one simulate: {r.t_batch * 1e3:.1f} ms, "
            f"{per_robot * 1e3:.2f} ms per robot, {r.t_python_control / per_robot:.0f}x "
            "a python-control run per robot"
        )
    for label, diff in (("quantisers on ", r.diff_quantised), ("quantisers off", r.diff_smooth)):
        print(
            f"  largest difference, {label}: "
            + ", ".join(f"{n} {d:.1e}" for n, d in zip(STATE_NAMES, diff, strict=True))
        )
    print(f"  trajectories agree within tolerance: {'yes' if r.agree else 'NO'}")
    if args.profile:
        print(profile_simulate(args.duration))
    return 0 if r.agree else 1


if __name__ == "__main__":
    sys.exit(main())
