"""Bad calls to the top-level Python API (issue 10, part 1): each raises a GeerosInputError
subclass whose message names the argument, never a bare TypeError/ValueError/IndexError,
and never returns NaN results silently.

The list enumerates wrong types, NaN and infinities, negative and absurd values and wrong
shapes for every public entry point a user reaches first (``geeros.__all__``'s
``simulate``, ``SimConfig``, ``preset``, ``linearize``, ``design.*``, ``Simulation``'s
step-wise API, ``GeerosModel.f``, ``ParameterSet``...).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import geeros
from geeros.errors import GeerosInputError, RigidBodyWarning
from geeros.params import PARAMETER_NAMES, preset

NAN, INF = math.nan, math.inf
HUGE = 10**400  # a 400-digit integer: must be refused, not overflow in float()
P = preset()


def _sim(**kw: Any) -> Any:
    return geeros.Simulation(geeros.SimConfig(duration=1.0, **kw))


def _model() -> Any:
    return geeros.GeerosModel(P, backend="numpy")


def _param_values(**changes: Any) -> dict[str, Any]:
    values: dict[str, Any] = dict(P.to_dict())
    values.update(changes)
    return values


# (label, call, word the message must contain)
CASES: list[tuple[str, Callable[[], Any], str]] = []


def case(label: str, word: str) -> Callable[[Callable[[], Any]], Callable[[], Any]]:
    def add(fn: Callable[[], Any]) -> Callable[[], Any]:
        CASES.append((label, fn, word))
        return fn

    return add


# --- ParameterSet, preset, with_overrides -----------------------------------------------------
for name in PARAMETER_NAMES:
    for bad in (NAN, -1.0, "x", HUGE):
        CASES.append(
            (
                f"ParameterSet({name}={bad!r:.20})",
                lambda name=name, bad=bad: geeros.ParameterSet(**_param_values(**{name: bad})),
                name,
            )
        )
for bad_preset in ("nope", 5, None, ["document"]):
    CASES.append((f"preset({bad_preset!r})", lambda b=bad_preset: geeros.preset(b), "preset"))
CASES += [
    ("with_overrides(bogus)", lambda: P.with_overrides({"bogus": 1.0}), "bogus"),
    ("with_overrides(W=inf)", lambda: P.with_overrides({"W": INF}), "W"),
    ("with_overrides(R_m=1e-300)", lambda: P.with_overrides({"R_m": 1e-300}), "R_m"),
    ("with_overrides(g=True)", lambda: P.with_overrides({"g": True}), "g"),
    ("with_overrides(K=[1])", lambda: P.with_overrides({"K": [1.0]}), "K_t"),
]

# --- SimConfig --------------------------------------------------------------------------------
for key, bad in [
    ("duration", NAN), ("duration", -1.0), ("duration", INF), ("duration", "10"),
    ("duration", HUGE), ("physics_dt", 1e-9), ("physics_dt", 0.0), ("physics_dt", NAN),
    ("control_dt", INF), ("control_dt", -0.01), ("n", 0), ("n", 2.5), ("n", HUGE),
    ("n", "3"), ("seed", -1), ("seed", HUGE), ("seed", 1.5), ("variant", "stiff"),
    ("equations", 5), ("solver", "euler"), ("estimator", "magic"), ("start", "now"),
    ("backend", "gpu"), ("delay", -1.0), ("jitter", NAN), ("rtol", 0.0), ("atol", INF),
    ("fall_angle", 0.0), ("command_timeout", -2.0), ("max_memory", -1.0),
    ("max_memory", NAN), ("params", 5), ("params", [5]), ("params", []), ("params", "document"),
    ("x0", "a"), ("x0", [NAN] * 8), ("x0", [0.0] * 7), ("x0", np.zeros((2, 3))),
    ("controller", 5), ("controller", "pid"), ("pushes", [5]), ("pushes", 5),
    ("payloads", ["x"]), ("sensors", {"window": 3}), ("actuators", None),
    ("multipliers", 5), ("controller_options", [1]), ("speed", 1.0), ("fast", "yes"),
]:  # fmt: skip
    CASES.append(
        (f"SimConfig({key}={bad!r:.20})", lambda k=key, b=bad: geeros.SimConfig(**{k: b}), key)
    )
# An unknown keyword argument stays a TypeError (/work/shared/STYLE.md, as python-control):
# SimConfig(bogus=1) is a programming error, tested apart below.
CASES += [
    ("with_overrides(nope=1)", lambda: geeros.SimConfig().with_overrides(nope=1), "nope"),
    ("SimConfig(delay+jitter)", lambda: geeros.SimConfig(delay=0.006, jitter=0.005), "delay"),
    ("SimConfig(control_dt not multiple)", lambda: geeros.SimConfig(control_dt=0.0105),
     "control_dt"),
    ("SimConfig(1001 pushes)", lambda: geeros.SimConfig(
        pushes=[geeros.sim.disturbances.Push(0.1, 1.0, 0.1)] * 1001), "pushes"),
]  # fmt: skip

# --- simulate ---------------------------------------------------------------------------------
CASES += [
    ("simulate(5)", lambda: geeros.simulate(5), "simulate"),
    ("simulate(None)", lambda: geeros.simulate(None), "simulate"),
    ("simulate(n=0)", lambda: geeros.simulate(geeros.SimConfig(duration=0.1), n=0), "n"),
    ("simulate(n=-3)", lambda: geeros.simulate(geeros.SimConfig(duration=0.1), n=-3), "n"),
    ("simulate(fast=yes)", lambda: geeros.simulate(geeros.SimConfig(duration=0.1), fast="yes"),
     "fast"),
    ("simulate(36000 s)", lambda: geeros.simulate(geeros.SimConfig(duration=36000.0)),
     "duration"),
    ("simulate(1e5 robots)", lambda: geeros.simulate(geeros.SimConfig(duration=10.0), n=10**5),
     "max_memory"),
    ("simulate(3600 s x 1000)", lambda: geeros.simulate(geeros.SimConfig(duration=3600.0,
                                                                          n=1000)), "max-memory"),
]  # fmt: skip

# --- linearize --------------------------------------------------------------------------------
CASES += [
    ("linearize(5)", lambda: geeros.linearize(5), "params"),
    ("linearize(variant)", lambda: geeros.linearize(P, variant="stiff"), "variant"),
    ("linearize(equations)", lambda: geeros.linearize(P, equations="x"), "equations"),
    ("linearize(x0 shape)", lambda: geeros.linearize(P, x0=[0.0] * 3), "x0"),
    ("linearize(x0 nan)", lambda: geeros.linearize(P, x0=[NAN] * 8), "x0"),
    ("linearize(x0 str)", lambda: geeros.linearize(P, x0="zero"), "x0"),
    ("linearize(u0 shape)", lambda: geeros.linearize(P, u0=[1.0, 2.0, 3.0]), "u0"),
    ("linearize(u0 inf)", lambda: geeros.linearize(P, u0=[INF, 0.0]), "u0"),
]

# --- design -----------------------------------------------------------------------------------
CASES += [
    ("design.lqr(params=5)", lambda: geeros.design.lqr(5), "params"),
    ("design.lqr(dt=nan)", lambda: geeros.design.lqr(P, dt=NAN), "dt"),
    ("design.lqr(dt=5e-324)", lambda: geeros.design.lqr(P, dt=5e-324), "dt"),
    ("design.lqr(dt=-1)", lambda: geeros.design.lqr(P, dt=-1.0), "dt"),
    ("design.lqr(method)", lambda: geeros.design.lqr(P, method="fast"), "method"),
    ("design.lqr(Q str)", lambda: geeros.design.lqr(P, Q="big"), "Q"),
    ("design.lqr(Q shape)", lambda: geeros.design.lqr(P, Q=[1.0, 2.0]), "Q"),
    ("design.lqr(Q nan)", lambda: geeros.design.lqr(P, Q=[NAN] * 6), "Q"),
    ("design.lqr(Q negative)", lambda: geeros.design.lqr(P, Q=[-1.0] * 6), "Q"),
    ("design.lqr(Q name)", lambda: geeros.design.lqr(P, Q={"tilt": 1.0}), "tilt"),
    ("design.lqr(R zero)", lambda: geeros.design.lqr(P, R=[0.0, 1.0]), "R"),
    ("design.lqr(R inf)", lambda: geeros.design.lqr(P, R=[INF, 1.0]), "R"),
    ("design.lqr(R=None-ish)", lambda: geeros.design.lqr(P, R={"V_x": "a"}), "R"),
    ("design.lqr(K_t=0)", lambda: geeros.design.lqr(P.with_overrides({"K_t": 0.0})),
     "controllable"),
    ("design.lqr(g=0)", lambda: geeros.design.lqr(P.with_overrides({"g": 0.0})), "g = 0"),
    ("design.place(params='x')", lambda: geeros.design.place("x"), "params"),
    ("design.place(3 poles)", lambda: geeros.design.place(P, [-1, -2, -3]), "4 poles"),
    ("design.place(unstable)", lambda: geeros.design.place(P, [1, -2, -3, -4]), "negative"),
    ("design.place(nan)", lambda: geeros.design.place(P, [NAN, -2, -3, -4]), "finite"),
    ("design.place(1e300)", lambda: geeros.design.place(P, [-1e300, -2, -3, -4]), "|s|"),
    ("design.place(strings)", lambda: geeros.design.place(P, ["a", -2, -3, -4]), "poles"),
    ("design.place(unpaired)", lambda: geeros.design.place(P, [-1 + 1j, -2, -3, -4]),
     "conjugate"),
    ("design.place(-1e4 x4)", lambda: geeros.design.place(P, [-1e4, -1.1e4, -1.2e4, -1.3e4]),
     "|s|"),
    ("design.place(-3e3 x4)", lambda: geeros.design.place(P, [-3e3, -3.1e3, -3.2e3, -3.3e3]),
     "numerically unreliable"),
    ("design.place(domain)", lambda: geeros.design.place(P, domain="z"), "domain"),
    ("design.place(z outside)", lambda: geeros.design.place(P, [1.5, 0.5, 0.5, 0.5],
                                                            domain="discrete"), "unit circle"),
    ("design.place(yaw 3)", lambda: geeros.design.place(P, None, [-1, -2, -3]), "2 poles"),
    ("design.stock(dt=0)", lambda: geeros.design.stock(P, dt=0.0), "dt"),
    ("design.stock(dt=1)", lambda: geeros.design.stock(P, dt=1.0), "dt"),
    ("design.stock(K=0)", lambda: geeros.design.stock(P.with_overrides({"K": 0.0})),
     "controllable"),
    ("design.stock(params=None)", lambda: geeros.design.stock(None), "params"),
]  # fmt: skip

# --- GeerosModel ------------------------------------------------------------------------------
CASES += [
    ("GeerosModel(5)", lambda: geeros.GeerosModel(5), "params"),
    ("GeerosModel(variant)", lambda: geeros.GeerosModel(P, variant="x"), "variant"),
    ("GeerosModel(backend)", lambda: geeros.GeerosModel(P, backend="gpu"), "backend"),
    ("f(x shape)", lambda: _model().f(0.0, np.zeros(3), np.zeros(2)), "x"),
    ("f(u shape)", lambda: _model().f(0.0, np.zeros(8), np.zeros(5)), "u"),
    ("f(x nan)", lambda: _model().f(0.0, np.full(8, NAN), np.zeros(2)), "x"),
    ("f(u inf)", lambda: _model().f(0.0, np.zeros(8), [INF, 0.0]), "u"),
    ("f(x str)", lambda: _model().f(0.0, "x", np.zeros(2)), "x"),
    ("f(w shape)", lambda: _model().f(0.0, np.zeros(8), np.zeros(2), np.zeros(7)), "w"),
    ("f(batch mismatch)", lambda: _model().f(0.0, np.zeros((3, 8)), np.zeros((2, 2))), "u"),
]

# --- Simulation (step-wise) -------------------------------------------------------------------
CASES += [
    ("step(u shape)", lambda: _sim().step(np.zeros(3)), "u"),
    ("step(u nan)", lambda: _sim().step(np.array([NAN, 0.0])), "u"),
    ("step(u str)", lambda: _sim().step("full"), "u"),
    ("step(u batch)", lambda: _sim(n=2).step(np.zeros((3, 2))), "u"),
    ("place(mask shape)", lambda: _sim(n=2).place([True], np.zeros(8)), "mask"),
    ("place(x shape)", lambda: _sim().place([True], np.zeros(4)), "x"),
    ("place(x nan)", lambda: _sim().place([True], np.full(8, NAN)), "x"),
    ("set_references(nan)", lambda: _sim().set_references(NAN, 0.0), "set-points"),
    ("set_references(str)", lambda: _sim().set_references("fast", 0.0), "set-points"),
    ("push(force nan)", lambda: _sim().push(NAN, 0.1), "force_N"),
    ("push(duration 0)", lambda: _sim().push(1.0, 0.0), "duration_s"),
    ("push(direction)", lambda: _sim().push(1.0, 0.1, direction="up"), "direction"),
    ("add_payload(mass<0)", lambda: _sim().add_payload(-1.0, 0.1), "mass_kg"),
    ("set_gain_multipliers(bogus)", lambda: _sim().set_gain_multipliers(Kz=1.0), "Kz"),
    ("set_gain_multipliers(nan)", lambda: _sim().set_gain_multipliers(Kp2=NAN), "Kp2"),
]


def test_unknown_keyword_is_a_type_error() -> None:
    with pytest.raises(TypeError, match="bogus"):
        geeros.SimConfig(bogus=1)  # type: ignore[call-arg]


def test_the_list_is_long_enough() -> None:
    # The issue measured 123 bad calls; this list covers at least as many.
    assert len(CASES) >= 123


@pytest.mark.parametrize(("label", "call", "word"), CASES, ids=[c[0] for c in CASES])
def test_bad_call_raises_a_named_input_error(
    label: str, call: Callable[[], Any], word: str
) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RigidBodyWarning)
        with pytest.raises(GeerosInputError) as info:
            call()
    assert word in str(info.value), f"{label}: {info.value}"
