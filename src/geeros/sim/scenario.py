"""Scenario files (TOML): schema, validation with key paths and line numbers, loading.

The schema is documented in ``docs/scenarios.md``. :func:`load_scenario` reads a file (or
a shipped scenario by name: ``default``, ``balance``, ``push``, ``figure8``, ``payload``,
``fall``) and validates every key; a mistake raises :class:`geeros.errors.ScenarioError`
naming the key path and its line, e.g. ``scenarios/x.toml:12: sensors.noize: unknown key``.

>>> sc = load_scenario("balance")
>>> sc.name, sc.to_config().controller
('balance', 'stock')
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from geeros import validation as check
from geeros.control.controllers import CONTROLLERS, MULTIPLIERS, STOCK_GAINS
from geeros.control.estimators import ESTIMATORS
from geeros.control.program import START_MODES, ProgramConstants
from geeros.errors import GeerosInputError, ScenarioError, ValidationError
from geeros.fileio import parse_toml_input, read_input_text
from geeros.i18n import _t
from geeros.model.numeric import IX
from geeros.params import from_table, parse_overrides
from geeros.sim import limits
from geeros.sim.actuators import ActuatorConfig
from geeros.sim.disturbances import Payload, Push
from geeros.sim.references import SPEED_SCALE, YAW_SCALE, Profile
from geeros.sim.sensors import SensorConfig

#: Where the shipped scenarios live (package data).
SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
#: A scenario's name: one plain path component (it names out/<name> by default).
SCENARIO_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]{0,63}")

_NUM = (int, float)
_INITIAL_KEYS = {
    "x_m": ("x_m", 1.0), "y_m": ("y_m", 1.0), "psi_deg": ("psi", math.pi / 180),
    "theta_m_deg": ("theta_m", math.pi / 180), "theta_deg": ("theta", math.pi / 180),
    "v_m": ("v_m", 1.0), "omega_degps": ("omega", math.pi / 180),
    "xi_degps": ("xi", math.pi / 180), "i_RD": ("i_RD", 1.0), "i_RG": ("i_RG", 1.0),
}  # fmt: skip
#: The program's own constants a scenario may change (``[program]``, apart from ``[params]``).
_PROGRAM_CONSTANTS = ("R", "W", "pi", "counts_per_rev")
_STATE_INDEX = {"x_m": 0, "y_m": 1, "psi": 2, "theta_m": 3, "theta": 4, "v_m": 5, "omega": 6,
                "xi": 7, "i_RD": 8, "i_RG": 9}  # fmt: skip


#: Numeric keys of the sensor and actuator tables that may be negative (known offsets).
_SIGNED_KEYS = frozenset({"gyro_bias_dps", "accel_offset_g"})


@dataclass
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    name, description_en, description_fr : str
        Identification.
    config : SimConfig
        The run it describes.
    path : Path or None
        Source file.
    data : dict
        The parsed TOML.
    """

    name: str
    description_en: str
    description_fr: str
    config: Any
    path: Path | None = None
    data: dict[str, Any] = field(default_factory=dict)

    def to_config(self, controller: str | None = None, seed: int | None = None,
                  duration: float | None = None, set: Iterable[str] = (),
                  n: int | None = None) -> Any:  # fmt: skip
        """The :class:`geeros.sim.engine.SimConfig`, with the CLI's overrides.

        Parameters
        ----------
        controller : str, optional
            ``stock``, ``lqr`` or ``place`` (its options in the file are dropped if the
            name changes).
        seed : int, optional
            Noise seed.
        duration : float, optional
            Simulated time, s (> 0).
        set : iterable of str
            ``NAME=VALUE`` parameter overrides (``--set``).
        n : int, optional
            Batch size.

        Raises
        ------
        GeerosInputError
            For a bad override (message names the option).
        """
        c = self.config
        changes: dict[str, Any] = {}
        if controller is not None:
            if controller not in CONTROLLERS:
                raise GeerosInputError(
                    _t(
                        "--controller {controller!r}: use one of {CONTROLLERS}",
                        controller=controller,
                        CONTROLLERS=", ".join(CONTROLLERS),
                    )
                )
            changes["controller"] = controller
            if controller != c.controller:
                changes["controller_options"] = {}
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                raise GeerosInputError(
                    _t("--seed {seed!r} must be a non-negative integer", seed=seed)
                )
            changes["seed"] = seed
        if duration is not None:
            if not (
                isinstance(duration, _NUM)
                and math.isfinite(duration)
                and 0 < duration <= limits.MAX_DURATION_S
            ):
                raise GeerosInputError(
                    _t(
                        "--duration {duration!r} must be a number of seconds in (0, "
                        "{MAX_DURATION_S:g}]",
                        duration=duration,
                        MAX_DURATION_S=limits.MAX_DURATION_S
                    )
                )  # fmt: skip
            changes["duration"] = float(duration)
        overrides = parse_overrides(list(set))
        if overrides:
            changes["params"] = c.params.with_overrides(overrides)
        if n is not None:
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise GeerosInputError(_t("--n {n!r} must be a positive integer", n=n))
            changes["n"] = n
        return c.with_overrides(**changes) if changes else c


def resolve_path(path_or_name: str | Path) -> Path:
    """A file path, or the shipped scenario of that name (``"default"`` -> package file)."""
    p = Path(path_or_name)
    if p.exists():
        return p
    if p.suffix == "" and len(p.parts) == 1:
        packaged = SCENARIO_DIR / f"{p.name}.toml"
        if packaged.exists():
            return packaged
    shipped = ", ".join(sorted(q.stem for q in SCENARIO_DIR.glob("*.toml")))
    raise ScenarioError(
        _t(
            "scenario {path_or_name!r} not found (a file, or one of: {shipped})",
            path_or_name=str(path_or_name),
            shipped=shipped,
        )
    )


def load_scenario(path_or_name: str | Path) -> Scenario:
    """Load and validate a scenario file (or a shipped scenario by name).

    Raises
    ------
    ScenarioError
        File missing, TOML syntax error (with tomllib's line and column), unknown key,
        wrong type or out-of-range value (with the key path and its line).
    """
    p = resolve_path(path_or_name)
    text = read_input_text(p, _t("scenario file"), ScenarioError)
    return parse_scenario(text, source=str(p), path=p)


def parse_scenario(text: str, source: str = "<string>", path: Path | None = None) -> Scenario:
    """Validate scenario TOML text (see :func:`load_scenario`)."""
    data = parse_toml_input(text, source, ScenarioError)
    v = _Validator(text, source)
    return v.scenario(data, path)


def _key(path: Sequence[str | int]) -> str:
    """``("disturbance", "push", 0, "force_N")`` -> ``"disturbance.push[0].force_N"``."""
    return ".".join(f"[{k}]" if isinstance(k, int) else k for k in path).replace(".[", "[")


def _find_line(text: str, path: Sequence[str | int]) -> int | None:
    """Line (1-based) of a key path in TOML text, found by scanning for the key in its table.

    ``path`` is e.g. ``("sensors", "noise")`` or ``("disturbance", "push", 1, "force_N")``
    (the index counts ``[[disturbance.push]]`` headers). Returns the table header's line
    when the key is not found, ``None`` if neither is.
    """
    keys = [k for k in path if isinstance(k, str)]
    index = next((k for k in path if isinstance(k, int)), None)
    header_re = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\s\"-]+?)\s*\]\]?")
    current, header_line = "", None
    count: dict[str, int] = {}
    candidates = [(".".join(keys[:j]), keys[j:]) for j in range(len(keys), -1, -1)]
    best: int | None = None
    for lineno, line in enumerate(text.splitlines(), start=1):
        m = header_re.match(line)
        if m:
            current = m.group(2).replace(" ", "")
            count[current] = count.get(current, -1) + 1
            continue
        for table, rest in candidates:
            if not rest or table != current:
                continue
            if index is not None and count.get(table, 0) != index:
                continue
            dotted = r"\s*\.\s*".join(re.escape(k) for k in rest)
            if re.match(rf"^\s*\"?{dotted}\"?\s*=", line) or (
                len(rest) > 1
                and re.match(rf"^\s*{re.escape(rest[0])}\s*=.*\b{re.escape(rest[1])}\b", line)
            ):
                return lineno
    # Fall back to the deepest table header.
    count = {}
    for lineno, line in enumerate(text.splitlines(), start=1):
        m = header_re.match(line)
        if not m:
            continue
        name = m.group(2).replace(" ", "")
        count[name] = count.get(name, -1) + 1
        for j in range(len(keys), 0, -1):
            if name == ".".join(keys[:j]) and (index is None or count[name] == index or j < 2):
                if best is None or j > best:
                    best, header_line = j, lineno
                break
    return header_line


class _Validator:
    def __init__(self, text: str, source: str) -> None:
        self.text = text
        self.source = source

    def located(self, path: Sequence[str | int], message: str) -> ScenarioError:
        """``message`` prefixed with the file and the line of ``path``."""
        line = _find_line(self.text, path)
        where = f"{self.source}:{line}" if line is not None else self.source
        return ScenarioError(f"{where}: {message}")

    def error(self, path: Sequence[str | int], message: str) -> ScenarioError:
        return self.located(path, f"{_key(path)}: {message}")

    def _checked(self, path: Sequence[str | int], fn: Callable[..., Any], value: Any,
                 **options: Any) -> Any:  # fmt: skip
        # The validation layer names the key path; the scenario adds the file and line.
        try:
            return fn(value, _key(path), **options)
        except ValidationError as exc:
            raise self.located(path, str(exc)) from None

    def table(
        self, data: Mapping[str, Any], path: tuple[str | int, ...], allowed: Iterable[str]
    ) -> dict[str, Any]:
        if not isinstance(data, Mapping):
            raise self.error(path, f"must be a table, got {type(data).__name__}")
        allowed = list(allowed)
        for key in data:
            if key not in allowed:
                raise self.error((*path, key), f"unknown key; allowed: {', '.join(allowed)}")
        return dict(data)

    def number(self, value: Any, path: tuple[str | int, ...], low: float | None = None,
               high: float | None = None, strict_low: bool = False) -> float:  # fmt: skip
        return float(self._checked(path, check.number, value, low=low, high=high,
                                   low_open=strict_low))  # fmt: skip

    def boolean(self, value: Any, path: tuple[str | int, ...]) -> bool:
        return bool(self._checked(path, check.boolean, value))

    def string(
        self, value: Any, path: tuple[str | int, ...], choices: Sequence[str] | None = None
    ) -> str:
        if choices is None:
            return str(self._checked(path, check.string, value))
        return str(self._checked(path, check.choice, value, choices=choices))

    def integer(self, value: Any, path: tuple[str | int, ...], low: int = 0) -> int:
        return int(self._checked(path, check.integer, value, low=low))

    # -- sections -------------------------------------------------------------------------
    def scenario(self, data: dict[str, Any], path: Path | None) -> Scenario:
        from geeros.sim.engine import SimConfig

        top = self.table(data, (), ("scenario", "params", "model", "initial", "program",
                                    "controller", "estimator", "sensors", "actuators",
                                    "setpoint", "disturbance", "limits"))  # fmt: skip
        if "scenario" not in top:
            raise self.error(("scenario",), "missing table [scenario] (name, duration)")
        sc = self.table(
            top["scenario"],
            ("scenario",),
            ("name", "description_en", "description_fr", "duration", "seed"),
        )
        for key in ("name", "duration"):
            if key not in sc:
                raise self.error(("scenario",), f"missing key {key!r}")
        name = self.string(sc["name"], ("scenario", "name"))
        # The name is the default output directory (out/<name>): one plain path component.
        if not SCENARIO_NAME.fullmatch(name):
            raise self.error(
                ("scenario", "name"),
                f"= {name!r}: use 1-64 letters, digits, '_', '-' or '.', not starting with"
                " '.' (it names the report's directory)",
            )
        cfg: dict[str, Any] = {"name": name}
        cfg["duration"] = self.number(sc["duration"], ("scenario", "duration"), 0.0,
                                      limits.MAX_DURATION_S, True)  # fmt: skip
        cfg["seed"] = self.integer(sc.get("seed", 0), ("scenario", "seed"))
        desc = {
            k: self.string(sc.get(k, ""), ("scenario", k))
            for k in ("description_en", "description_fr")
        }
        cfg["params"] = self.params(top.get("params", {"preset": "document"}))
        cfg.update(self.model(top.get("model", {})))
        cfg["x0"] = self.initial(top.get("initial", {}), cfg.get("variant", "rigid"))
        cfg.update(self.program(top.get("program", {})))
        cfg.update(self.controller(top.get("controller", {"name": "stock"})))
        cfg.update(self.estimator(top.get("estimator", {"name": "complementary"})))
        cfg["sensors"] = self.sensors(top.get("sensors", {}))
        cfg["actuators"] = self.actuators(top.get("actuators", {}))
        cfg.update(self.setpoints(top.get("setpoint", {})))
        cfg.update(self.disturbances(top.get("disturbance", {})))
        cfg.update(self.limits(top.get("limits", {})))
        try:
            config = SimConfig(**cfg)  # validates its fields and timing
        except ScenarioError:
            raise
        except GeerosInputError as exc:
            raise ScenarioError(_t("{source}: {exc}", source=self.source, exc=exc)) from None
        return Scenario(name, desc["description_en"], desc["description_fr"], config, path, data)

    def limits(self, table: Any) -> dict[str, Any]:
        t = self.table(table, ("limits",), ("max_memory_mb",))
        if "max_memory_mb" in t:
            mb = self.number(t["max_memory_mb"], ("limits", "max_memory_mb"), 0.0, 1e9, True)
            return {"max_memory": mb * 2**20}
        return {}

    def params(self, table: Any) -> Any:
        if not isinstance(table, Mapping):
            raise self.error(("params",), "must be a table")
        try:
            return from_table(table, source=self.source)
        except GeerosInputError as exc:
            msg = str(exc)
            bad = next((k for k in table if re.search(rf"\b{re.escape(k)}\b", msg)), None)
            raise self.error(("params", bad) if bad else ("params",), msg) from None

    def model(self, table: Any) -> dict[str, Any]:
        t = self.table(
            table,
            ("model",),
            (
                "variant",
                "equations",
                "physics_dt",
                "control_dt",
                "solver",
                "method",
                "rtol",
                "atol",
                "delay",
                "jitter",
            ),
        )
        out: dict[str, Any] = {}
        if "variant" in t:
            out["variant"] = self.string(
                t["variant"], ("model", "variant"), ("rigid", "inductance")
            )
        if "equations" in t:
            out["equations"] = self.string(
                t["equations"], ("model", "equations"), ("exact", "seed")
            )
        if "solver" in t:
            out["solver"] = self.string(t["solver"], ("model", "solver"), ("rk4", "adaptive"))
        if "method" in t:
            out["method"] = self.string(
                t["method"], ("model", "method"), ("RK45", "DOP853", "Radau", "LSODA")
            )
        for key, low, high in (
            ("physics_dt", limits.MIN_PHYSICS_DT_S, 0.1),
            ("control_dt", 0.0, 1.0),
            ("rtol", 0.0, 1.0),
            ("atol", 0.0, 1.0),
        ):
            if key in t:
                strict = key != "physics_dt"
                out[key] = self.number(t[key], ("model", key), low, high, strict_low=strict)
        for key in ("delay", "jitter"):
            if key in t:
                out[key] = self.number(t[key], ("model", key), 0.0, 1.0)
        return out

    def initial(self, table: Any, variant: str) -> np.ndarray:
        t = self.table(table, ("initial",), _INITIAL_KEYS)
        x0 = np.zeros(10 if variant == "inductance" else 8)
        for key, value in t.items():
            state, scale = _INITIAL_KEYS[key]
            if state.startswith("i_") and variant != "inductance":
                raise self.error(
                    ("initial", key), "currents are states only of the 'inductance' variant"
                )
            x0[_STATE_INDEX[state]] = self.number(value, ("initial", key)) * scale
        if abs(x0[IX.theta]) >= math.pi / 2:
            raise self.error(
                ("initial", "theta_deg"), "must be within (-90, 90) deg (upright side)"
            )
        return x0

    def program(self, table: Any) -> dict[str, Any]:
        t = self.table(table, ("program",), ("start", "command_timeout", *MULTIPLIERS,
                                             *_PROGRAM_CONSTANTS))  # fmt: skip
        out: dict[str, Any] = {}
        consts = {
            key: self.number(t[key], ("program", key), 0.0, None, True)
            for key in _PROGRAM_CONSTANTS
            if key in t
        }
        if consts:
            try:
                out["program_constants"] = ProgramConstants(**consts)
            except GeerosInputError as exc:
                bad = next(k for k in consts if f"program.{k} " in str(exc))
                raise self.error(("program", bad), str(exc)) from None
        if "start" in t:
            out["start"] = self.string(t["start"], ("program", "start"), START_MODES)
        if "command_timeout" in t:
            out["command_timeout"] = self.number(
                t["command_timeout"], ("program", "command_timeout"), 0.0, None, True
            )
        mult = {k: self.number(t[k], ("program", k)) for k in MULTIPLIERS if k in t}
        if mult:
            out["multipliers"] = mult
        return out

    def controller(self, table: Any) -> dict[str, Any]:
        if not isinstance(table, Mapping):
            raise self.error(("controller",), "must be a table")
        name = self.string(table.get("name", "stock"), ("controller", "name"), CONTROLLERS)
        allowed = {"stock": ("name", "gains"), "lqr": ("name", "Q", "R"),
                   "place": ("name", "poles_b", "poles_y")}[name]  # fmt: skip
        t = self.table(table, ("controller",), allowed)
        opts: dict[str, Any] = {}
        if name == "stock" and "gains" in t:
            g = self.table(t["gains"], ("controller", "gains"), STOCK_GAINS)
            opts["gains"] = {k: self.number(v, ("controller", "gains", k)) for k, v in g.items()}
        for key in ("Q", "R"):
            if key in t:
                opts[key] = self._weights(t[key], ("controller", key))
        for key in ("poles_b", "poles_y"):
            if key in t:
                opts[key] = self._poles(t[key], ("controller", key), 4 if key == "poles_b" else 2)
        return {"controller": name, "controller_options": opts}

    def _weights(self, value: Any, path: tuple[str | int, ...]) -> Any:
        if isinstance(value, Mapping):
            return {k: self.number(v, (*path, k), 0.0) for k, v in value.items()}
        if isinstance(value, list):
            return [self.number(v, path, 0.0) for v in value]
        raise self.error(path, "must be a table of weights by state name or a list of weights")

    def _poles(self, value: Any, path: tuple[str | int, ...], count: int) -> list[complex]:
        # Poles as [re, im] pairs or plain numbers: [[-5, 2], [-5, -2], -8, -9]
        if not isinstance(value, list) or len(value) != count:
            raise self.error(path, f"must be a list of {count} poles (numbers or [re, im] pairs)")
        out = []
        for p in value:
            if isinstance(p, list) and len(p) == 2:
                out.append(complex(self.number(p[0], path), self.number(p[1], path)))
            else:
                out.append(complex(self.number(p, path)))
        return out

    def estimator(self, table: Any) -> dict[str, Any]:
        if not isinstance(table, Mapping):
            raise self.error(("estimator",), "must be a table")
        name = self.string(table.get("name", "complementary"), ("estimator", "name"), ESTIMATORS)
        allowed = {"complementary": ("name", "tau"),
                   "kalman": ("name", "sigma_theta", "sigma_gyro", "sigma_vx", "sigma_V",
                              "sigma_state")}[name]  # fmt: skip
        t = self.table(table, ("estimator",), allowed)
        opts = {
            k: self.number(v, ("estimator", k), 0.0, None, True)
            for k, v in t.items()
            if k != "name"
        }
        return {"estimator": name, "estimator_options": opts}

    def _dataclass(
        self, cls: Any, table: Any, section: str, extra: Mapping[str, Any] | None = None
    ) -> Any:
        names = {f.name: f for f in fields(cls)}
        allowed = [*names, *(extra or {})]
        t = self.table(table, (section,), allowed)
        kwargs: dict[str, Any] = {}
        defaults = cls()
        for key, value in t.items():
            path = (section, key)
            default = (extra or {}).get(key, getattr(defaults, key, None))
            if isinstance(default, bool):
                kwargs[key] = self.boolean(value, path)
            elif isinstance(default, int) and not isinstance(default, bool):
                kwargs[key] = self.integer(value, path, 1)
            else:
                signed = key in _SIGNED_KEYS  # offsets may be negative
                kwargs[key] = self.number(value, path, None if signed else 0.0)
        switches = {k: kwargs.pop(k) for k in list(kwargs) if extra and k in extra}
        try:
            obj = cls(**kwargs)
            return obj.with_switches(**switches) if switches else obj
        except GeerosInputError as exc:
            bad = next((k for k in t if k in str(exc)), None)
            raise self.error((section, bad) if bad else (section,), str(exc)) from None

    def sensors(self, table: Any) -> SensorConfig:
        return self._dataclass(SensorConfig, table, "sensors", {"noise": True})

    def actuators(self, table: Any) -> ActuatorConfig:
        return self._dataclass(ActuatorConfig, table, "actuators")

    def setpoints(self, table: Any) -> dict[str, Any]:
        t = self.table(table, ("setpoint",), ("speed", "yaw_rate"))
        out: dict[str, Any] = {}
        for key, scale, cfg_key in (
            ("speed", SPEED_SCALE, "speed"),
            ("yaw_rate", YAW_SCALE, "yaw_rate"),
        ):
            if key not in t:
                continue
            segs = t[key]
            if not isinstance(segs, list) or not all(isinstance(s, Mapping) for s in segs):
                raise self.error(
                    ("setpoint", key), f"must be an array of tables [[setpoint.{key}]]"
                )
            for k, seg in enumerate(segs):
                self.table(seg, ("setpoint", key, k), ("t", "value", "ramp_to", "duration"))
                for sub, val in seg.items():
                    items = val if isinstance(val, list) else [val]
                    for item in items:
                        self.number(item, ("setpoint", key, k, sub))
            try:
                out[cfg_key] = Profile.from_segments(segs, scale=scale, where=f"setpoint.{key}")
            except GeerosInputError as exc:
                m = re.search(r"\[(\d+)\](?:\.(\w+))?", str(exc))
                k = int(m.group(1)) if m else 0
                sub = m.group(2) if m and m.group(2) else "t"
                raise self.error(("setpoint", key, k, sub), str(exc).split(": ", 1)[-1]) from None
        return out

    def disturbances(self, table: Any) -> dict[str, Any]:
        t = self.table(table, ("disturbance",), ("push", "payload"))
        out: dict[str, Any] = {}
        specs = {
            "push": (
                Push,
                {
                    "t": (0.0, False),
                    "force_N": (0.0, False),
                    "duration_s": (0.0, True),
                    "height_m": (0.0, False),
                    "lateral_offset_m": (None, False),
                },
                ("t", "force_N", "duration_s"),
            ),
            "payload": (
                Payload,
                {
                    "t": (0.0, False),
                    "mass_kg": (0.0, True),
                    "height_m": (0.0, False),
                    "offset_m": (None, False),
                },
                ("t", "mass_kg", "height_m"),
            ),
        }
        for key, (cls, numeric, required) in specs.items():
            if key not in t:
                continue
            items = t[key]
            if not isinstance(items, list):
                raise self.error(
                    ("disturbance", key), f"must be an array of tables [[disturbance.{key}]]"
                )
            objs = []
            for k, item in enumerate(items):
                allowed = [*numeric, "direction"] if key == "push" else list(numeric)
                d = self.table(item, ("disturbance", key, k), allowed)
                for req in required:
                    if req not in d:
                        raise self.error(("disturbance", key, k), f"missing key {req!r}")
                kwargs: dict[str, Any] = {}
                for sub, val in d.items():
                    path = ("disturbance", key, k, sub)
                    if sub == "direction":
                        kwargs[sub] = self.string(val, path, ("forward", "back"))
                    else:
                        low, strict = numeric[sub]
                        kwargs[sub] = self.number(val, path, low, None, strict)
                objs.append(cls(**kwargs))
            out["pushes" if key == "push" else "payloads"] = tuple(objs)
        return out
