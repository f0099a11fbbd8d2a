"""Property-based fuzzing (Hypothesis) of scenario, parameter and study files and of CLI
arguments (issue 10, part 4): whatever the content, the result is either a valid object
or a GeerosInputError naming the input; through the CLI, exit code 0 or 2, never a
traceback, and JSON output that is strict JSON.

CI profile ``geeros-fuzz``: a bounded number of examples (``GEEROS_FUZZ_EXAMPLES``,
default 40), no deadline (the machine is shared), derandomised so that a CI run is
reproducible. The specific faults of the issue are regression tests in
``tests/test_fuzz_inputs.py``.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from geeros.cli import main
from geeros.errors import GeerosInputError, RigidBodyWarning
from geeros.params import ALIASES, PARAMETER_NAMES, load_toml
from geeros.sim.scenario import parse_scenario
from geeros.study.spec import parse_study

settings.register_profile(
    "geeros-fuzz",
    max_examples=int(os.environ.get("GEEROS_FUZZ_EXAMPLES", "40")),
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
FUZZ = settings.get_profile("geeros-fuzz")
pytestmark = pytest.mark.filterwarnings("ignore::geeros.errors.RigidBodyWarning",
                                        "ignore::RuntimeWarning")  # fmt: skip

# --- values a user may type ---------------------------------------------------------------
numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.sampled_from([0, 1, -1, 1e-300, 5e-324, 1e300, 2**63, 10**20, 0.5, 1e9]),
)
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=8), st.datetimes())
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner,
                                                                 max_size=3),
    max_leaves=8,
)  # fmt: skip


def _table(keys: list[str]) -> st.SearchStrategy[dict[str, Any]]:
    return st.dictionaries(st.sampled_from(keys) | st.text(max_size=6), values, max_size=5)


SECTIONS = {
    "scenario": ["name", "duration", "seed", "description_en"],
    "params": ["preset", *PARAMETER_NAMES, *ALIASES],
    "model": ["variant", "equations", "physics_dt", "control_dt", "solver", "delay", "jitter"],
    "initial": ["x_m", "theta_deg", "v_m", "omega_degps", "i_RD"],
    "program": ["start", "command_timeout", "Kp2", "R", "counts_per_rev"],
    "controller": ["name", "gains", "Q", "R", "poles_b", "poles_y"],
    "estimator": ["name", "tau", "sigma_theta"],
    "sensors": ["ideal", "noise", "window", "counts_per_rev", "h_imu", "lowpass_hz"],
    "actuators": ["limit", "v_batt", "pwm", "discharge", "battery_read_s"],
    "setpoint": ["speed", "yaw_rate"],
    "disturbance": ["push", "payload"],
    "limits": ["max_memory_mb"],
}


@st.composite
def scenario_docs(draw: st.DrawFn) -> dict[str, Any]:
    doc: dict[str, Any] = {"scenario": {"name": "fz", "duration": 0.5}}
    for section in draw(st.lists(st.sampled_from(sorted(SECTIONS)), max_size=4, unique=True)):
        doc[section] = draw(_table(SECTIONS[section]))
    if draw(st.booleans()):
        doc.setdefault("disturbance", {})["push"] = draw(
            st.lists(_table(["t", "force_N", "duration_s", "height_m", "direction"]), max_size=3)
        )
    return doc


def _toml(doc: dict[str, Any]) -> str | None:
    try:
        return tomli_w.dumps(doc)
    except (TypeError, ValueError):  # a value TOML cannot hold (e.g. nested None)
        return None


def _only_input_errors(fn: Any, *args: Any, **kwargs: Any) -> Any:
    """``fn(...)``'s result, or None when it raised a GeerosInputError (which must name
    something: non-empty); any other exception fails the test."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RigidBodyWarning)
            return fn(*args, **kwargs)
    except GeerosInputError as exc:
        assert str(exc).strip()
        return None


@FUZZ
@given(scenario_docs())
def test_scenario_documents(doc: dict[str, Any]) -> None:
    text = _toml(doc)
    if text is not None:
        sc = _only_input_errors(parse_scenario, text, source="fz.toml")
        assert sc is None or sc.name == "fz"


@FUZZ
@given(st.binary(max_size=300) | st.text(max_size=300))
def test_scenario_raw_text(tmp_path_factory: pytest.TempPathFactory, raw: bytes | str) -> None:
    from geeros.sim.scenario import load_scenario

    p = tmp_path_factory.mktemp("raw") / "s.toml"
    p.write_bytes(raw if isinstance(raw, bytes) else raw.encode("utf-8", "surrogatepass"))
    try:
        load_scenario(p)
    except GeerosInputError as exc:
        assert str(p) in str(exc), exc


@FUZZ
@given(_table(["preset", "name", "params", *PARAMETER_NAMES, *ALIASES]))
def test_parameter_files(tmp_path_factory: pytest.TempPathFactory, table: dict[str, Any]) -> None:
    text = _toml(table)
    if text is None:
        return
    p = tmp_path_factory.mktemp("par") / "p.toml"
    p.write_text(text, encoding="utf-8")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RigidBodyWarning)
            load_toml(p)
    except GeerosInputError as exc:
        assert str(p) in str(exc), exc


@st.composite
def study_docs(draw: st.DrawFn) -> dict[str, Any]:
    doc: dict[str, Any] = {"study": draw(_table(["name", "seed", "chunk"]))}
    doc["base"] = draw(st.just({"scenario": "balance", "duration": 0.5}) | _table(
        ["scenario", "duration", "seed"]))  # fmt: skip
    kind = draw(st.sampled_from(["monte_carlo", "sweep", "region"]))
    doc[kind] = draw(_table(["robots", "params", "initial", "points", "x", "y", "repeats"]))
    return doc


@FUZZ
@given(study_docs())
def test_study_documents(doc: dict[str, Any]) -> None:
    text = _toml(doc)
    if text is not None:
        _only_input_errors(parse_study, text, source="st.toml")


# --- CLI arguments --------------------------------------------------------------------------
typed = st.one_of(
    st.sampled_from(["1e-300", "0", "-1", "nan", "inf", "1e300", "5e-324", "1" + "0" * 400, "",
                     "x", "0x10", "1_000", "--", "-0"]),
    st.floats(allow_nan=True).map(repr),
    st.text(max_size=6),
)  # fmt: skip
names = st.sampled_from([*PARAMETER_NAMES, "K", "bogus", ""])
states = st.sampled_from(["theta", "v_m", "omega", "xi", "x_m", "psi", "i_RD", "nope"])


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = int(exc.code) if isinstance(exc.code, int) else 2
    out, err = capsys.readouterr()
    return rc, out, err


@FUZZ
@given(st.lists(st.tuples(names, typed), min_size=1, max_size=3),
       st.lists(st.tuples(states, typed), max_size=3))  # fmt: skip
def test_cli_model_eval(capsys: pytest.CaptureFixture[str], sets: list[tuple[str, str]],
                        sts: list[tuple[str, str]]) -> None:  # fmt: skip
    argv = ["model", "eval", "--format", "json", "--set", *[f"{n}={v}" for n, v in sets]]
    if sts:
        argv += ["--state", *[f"{n}={v}" for n, v in sts]]
    rc, out, err = _cli(argv, capsys)
    assert "Traceback" not in err
    assert rc in (0, 2), err
    if rc == 0:
        json.loads(out, parse_constant=lambda c: pytest.fail(f"{c} is not JSON"))
    else:
        assert "error" in err


@settings(FUZZ, max_examples=max(FUZZ.max_examples // 4, 5))
@given(st.lists(typed | st.complex_numbers(max_magnitude=1e7).map(str), min_size=1, max_size=5),
       st.sampled_from(["continuous", "discrete"]))  # fmt: skip
def test_cli_design_place(capsys: pytest.CaptureFixture[str], poles: list[str],
                          domain: str) -> None:  # fmt: skip
    argv = ["design", "place", "--domain", domain, "--format", "json",
            "--poles-b", ",".join(p.strip("()") for p in poles)]  # fmt: skip
    rc, out, err = _cli(argv, capsys)
    assert "Traceback" not in err
    assert rc in (0, 2), err
    if rc == 0:
        json.loads(out, parse_constant=lambda c: pytest.fail(f"{c} is not JSON"))
    else:
        assert "--poles-b" in err or "balance" in err or "error" in err


@FUZZ
@given(st.sampled_from(["--duration", "--seed", "--max-memory"]), typed)
def test_cli_simulate_options_fail_before_running(
    capsys: pytest.CaptureFixture[str], tmp_path_factory: pytest.TempPathFactory, option: str,
    value: str
) -> None:  # fmt: skip
    # Values that pass are not run (too slow for a fuzz loop): only refusals are checked,
    # through a scenario whose output path is a file, refused after the options.
    out = tmp_path_factory.mktemp("o") / "file"
    out.write_text("")
    rc, _, err = _cli(["simulate", "balance", option, value, "--out", str(out)], capsys)
    assert rc == 2 and "Traceback" not in err
    assert option in err or "error" in err
    assert Path(out).read_text() == ""
