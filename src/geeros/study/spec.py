"""Study files (TOML): schema, validation with key paths and line numbers, the robots' inputs.

The schema is documented in ``docs/studies.md``. A study is a base scenario plus exactly one
of ``[monte_carlo]`` (random draws), ``[sweep]`` (a full grid) or ``[region]`` (a grid over
two initial states, refined where its corners disagree). Every varied quantity is a
*variable* named ``GROUP.NAME``:

============ ===================================================================
``params``   a parameter of eq. 56 (``params.M``), in its unit
``initial``  an initial-state key of the scenario (``initial.theta_deg``), its unit
``program``  a remote gain multiplier (``program.Kp2``)
``gains``    a gain of the stock law (``gains.Kpvx``; the base must use ``stock``)
``push``     a field of the base scenario's first push (``push.force_N``, ``push.t``)
``payload``  a field of its first payload (``payload.mass_kg``, ``payload.height_m``)
============ ===================================================================

An optional ``[record]`` table (:class:`RecordSpec`) asks for the time series of some robots:
which signals, which robots (a list of numbers, the first ones, a random sample, every
k-th), every how many ticks.

Validation goes through the scenario validator's machinery
(:class:`geeros.sim.scenario._Validator`: key paths, line numbers); every call to it is in
:class:`_StudyValidator`, so that porting to a shared validation layer touches this class
only.

>>> spec = parse_study('''
... [study]
... name = "demo"
... [base]
... scenario = "balance"
... duration = 1.0
... [monte_carlo]
... robots = 4
... [monte_carlo.params]
... M = { dist = "normal", std = 0.05 }
... ''')
>>> spec.kind, spec.robots, [v.name for v in spec.variables]
('monte_carlo', 4, ['params.M'])
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from geeros.control.controllers import MULTIPLIERS, STOCK_GAINS
from geeros.errors import GeerosInputError, ParameterError, ScenarioError
from geeros.fileio import parse_toml_input, read_input_text
from geeros.i18n import _t
from geeros.params import PARAMETER_NAMES
from geeros.sim.scenario import (
    _INITIAL_KEYS,
    _STATE_INDEX,
    SCENARIO_NAME,
    Scenario,
    _find_line,
    _Validator,
    parse_scenario,
    resolve_path,
)


class StudyError(ScenarioError):
    """A study file, or an option of ``geeros study``, is malformed or invalid."""


#: Variable groups and the names each accepts.
GROUPS: dict[str, tuple[str, ...]] = {
    "params": (*PARAMETER_NAMES, "K"),
    "initial": tuple(k for k in _INITIAL_KEYS if not k.startswith("i_")),
    "program": MULTIPLIERS,
    "gains": tuple(STOCK_GAINS),
    "push": ("t", "force_N", "duration_s", "height_m", "lateral_offset_m"),
    "payload": ("t", "mass_kg", "height_m", "offset_m"),
}
DISTRIBUTIONS = ("normal", "uniform", "lognormal")
_DIST_KEYS = {
    "normal": ("dist", "mean", "std", "rel_std"),
    "uniform": ("dist", "low", "high", "rel"),
    "lognormal": ("dist", "median", "sigma"),
}


@dataclass(frozen=True)
class Variable:
    """One varied quantity: its name ``GROUP.NAME``, its base value and how it varies.

    ``dist`` holds the distribution (Monte Carlo: ``{"dist": "normal", "mean": .., "std":
    ..}`` resolved to absolute values) or ``values`` the grid points (sweep, region).
    """

    name: str
    base: float
    dist: dict[str, Any] = field(default_factory=dict)
    values: tuple[float, ...] = ()

    @property
    def group(self) -> str:
        return self.name.split(".", 1)[0]

    @property
    def key(self) -> str:
        return self.name.split(".", 1)[1]

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` draws of the distribution."""
        d = self.dist
        if d["dist"] == "normal":
            return rng.normal(d["mean"], d["std"], n)
        if d["dist"] == "uniform":
            return rng.uniform(d["low"], d["high"], n)
        return d["median"] * np.exp(rng.normal(0.0, d["sigma"], n))


#: Keys of ``[record]``.
RECORD_KEYS = ("signals", "robots", "first", "sample", "stride", "every")


@dataclass(frozen=True)
class RecordSpec:
    """Which robots' signals a study keeps (``[record]``), resolved from the study file.

    A robot ``K`` (its study number) is recorded when it is listed in ``ids`` (the
    ``robots`` list, the ``first`` ones, the random ``sample``) or, with ``stride > 0``,
    when ``K % stride == 0``.

    Attributes
    ----------
    signals : tuple of str
        Signal names (states and :data:`geeros.sim.result.SIGNAL_UNITS`), in the engine's
        order.
    ids : tuple of int
        Robots recorded by number, sorted.
    stride : int
        Every ``stride``-th robot (0: none).
    every : int
        Control ticks between two samples (from tick 0).
    """

    signals: tuple[str, ...]
    ids: tuple[int, ...] = ()
    stride: int = 0
    every: int = 1

    def mask(self, robots: np.ndarray) -> np.ndarray:
        """Which of ``robots`` (study numbers) are recorded.

        >>> RecordSpec(("theta",), ids=(1,), stride=4).mask(np.arange(9)).nonzero()[0].tolist()
        [0, 1, 4, 8]
        """
        k = np.asarray(robots, np.int64)
        hit = np.isin(k, np.asarray(self.ids, np.int64))
        if self.stride:
            hit |= k % self.stride == 0
        return hit

    def count(self, total: int) -> int:
        """How many of the robots ``0 .. total - 1`` are recorded."""
        ids = np.asarray(self.ids, np.int64)
        n = int(np.count_nonzero(ids < total))
        if self.stride:
            n += -(-total // self.stride) - int(
                np.count_nonzero((ids < total) & (ids % self.stride == 0))
            )
        return n


@dataclass(frozen=True)
class StudySpec:
    """A validated study.

    Attributes
    ----------
    name, description_en, description_fr : str
        Identification.
    kind : {"monte_carlo", "sweep", "region"}
    base : Scenario
        The base scenario (every robot is it, with its variables changed).
    base_text : str
        The base scenario's TOML (kept with the results, so that a robot can be re-run).
    variables : tuple of Variable
        What varies (region: the ``x`` then the ``y`` variable).
    robots : int
        Monte Carlo draws; sweep: grid points times ``repeats``; region: the first grid.
    seed : int
        Seed of the Monte Carlo draws (the noise seed is the base scenario's).
    chunk : int
        Robots per chunk (``--chunk`` overrides).
    repeats : int
        Sweep: robots per grid point (each with its own noise stream).
    refine : int
        Region: levels of subdivision of the cells whose corners disagree.
    record : RecordSpec, optional
        The robots whose signals are kept (``[record]``); ``None``: no signal.
    text : str
        The study file's text.
    """

    name: str
    description_en: str
    description_fr: str
    kind: str
    base: Scenario
    base_text: str
    variables: tuple[Variable, ...]
    robots: int
    seed: int = 0
    chunk: int = 64
    repeats: int = 1
    refine: int = 0
    record: RecordSpec | None = None
    text: str = ""

    @property
    def digest(self) -> str:
        """SHA-256 of the study's and the base scenario's text: which study a directory holds."""
        h = hashlib.sha256(self.text.encode())
        h.update(b"\0" + self.base_text.encode())
        return h.hexdigest()

    @property
    def input_columns(self) -> list[str]:
        return [v.name for v in self.variables]

    @property
    def max_robots(self) -> int:
        """The most robots the study can run: its robots, or for a region every point of
        its finest lattice (the refinement rounds run some of them)."""
        if self.kind != "region":
            return self.robots
        scale = 2**self.refine
        nx, ny = (int(v.values[2]) for v in self.variables)
        return ((nx - 1) * scale + 1) * ((ny - 1) * scale + 1)


def load_study(path: str | Path) -> StudySpec:
    """Load and validate a study file.

    Raises
    ------
    StudyError
        Missing file, TOML syntax error, unknown key, bad distribution, empty sweep...
        with the key path and its line.
    """
    p = Path(path)
    text = read_input_text(p, _t("study file"), StudyError)
    return parse_study(text, source=str(p), where=p.parent)


def parse_study(text: str, source: str = "<string>", where: Path | None = None) -> StudySpec:
    """Validate study TOML text (``where``: the folder a base scenario path is relative to)."""
    data = parse_toml_input(text, source, StudyError)
    return _StudyValidator(text, source, where or Path.cwd()).study(data)


def spec_from_texts(text: str, base_text: str, source: str = "<study>") -> StudySpec:
    """Rebuild a study from its own text and its base scenario's (as kept in its directory)."""
    data = parse_toml_input(text, source, StudyError)
    return _StudyValidator(text, source, Path.cwd(), base_text=base_text).study(data)


def read_study_dir(d: Path, where: str) -> tuple[StudySpec, dict[str, Any]]:
    """A study directory's study (from its own ``study.toml`` and ``base.toml``) and its
    ``manifest.json``; ``where`` names it in the error (e.g. the option that gave it).

    Raises
    ------
    StudyError
        If one of the three files is missing or unreadable.
    """
    import json

    try:
        text = (d / "study.toml").read_text(encoding="utf-8")
        base_text = (d / "base.toml").read_text(encoding="utf-8")
        manifest = json.loads((d / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise StudyError(
            _t("{where}: not a study directory ({exc})", where=where, exc=exc)
        ) from None  # fmt: skip
    return spec_from_texts(text, base_text, source=str(d / "study.toml")), manifest


class _StudyValidator(_Validator):
    """The scenario validator's checks (key paths, lines), applied to a study file."""

    def __init__(self, text: str, source: str, where: Path, base_text: str | None = None):
        super().__init__(text, source)
        self.where = where
        self.fixed_base = base_text

    def error(self, path: Sequence[str | int], message: str) -> StudyError:
        err = super().error(path, message)
        return StudyError(str(err))

    def located(self, path: Sequence[str | int], message: str) -> ScenarioError:
        # An item of a list of values in [record] (signals[1]) is on its key's line; the
        # scenario's lookup reads a trailing index as an array of tables'.
        if len(path) == 3 and path[0] == "record" and isinstance(path[2], int):
            line = _find_line(self.text, path[:2])
            where = f"{self.source}:{line}" if line is not None else self.source
            return ScenarioError(f"{where}: {message}")
        return super().located(path, message)

    # -- top level ------------------------------------------------------------------------
    def study(self, data: dict[str, Any]) -> StudySpec:
        top = self.table(data, (), ("study", "base", "monte_carlo", "sweep", "region", "record"))
        if "study" not in top:
            raise self.error(("study",), "missing table [study] (name)")
        st = self.table(top["study"], ("study",),
                        ("name", "description_en", "description_fr", "seed", "chunk"))  # fmt: skip
        if "name" not in st:
            raise self.error(("study",), "missing key 'name'")
        name = self.string(st["name"], ("study", "name"))
        if not SCENARIO_NAME.fullmatch(name):  # it names out/<name> by default
            raise self.error(
                ("study", "name"),
                f"= {name!r}: use 1-64 letters, digits, '_', "
                "'-' or '.', not starting with '.' (it names the study's directory)",
            )
        desc = {k: self.string(st.get(k, ""), ("study", k))
                for k in ("description_en", "description_fr")}  # fmt: skip
        seed = self.integer(st.get("seed", 0), ("study", "seed"))
        chunk = self.integer(st.get("chunk", 64), ("study", "chunk"), 1)
        if "base" not in top:
            raise self.error(("base",), "missing table [base] (a scenario file or table)")
        base, base_text = self.base(top["base"])
        kinds = [k for k in ("monte_carlo", "sweep", "region") if k in top]
        if len(kinds) != 1:
            raise self.error((), "a study needs exactly one of [monte_carlo], [sweep], [region]"
                                 f"; found {', '.join(kinds) or 'none'}")  # fmt: skip
        kind = kinds[0]
        extra: dict[str, Any] = {}
        if kind == "monte_carlo":
            variables, robots = self.monte_carlo(top[kind], base)
        elif kind == "sweep":
            variables, robots, extra["repeats"] = self.sweep(top[kind], base)
        else:
            variables, robots, extra["refine"] = self.region(top[kind], base)
        spec = StudySpec(name, desc["description_en"], desc["description_fr"], kind, base,
                         base_text, tuple(variables), robots, seed, chunk, text=self.text,
                         **extra)  # fmt: skip
        if "record" in top:
            spec = replace(spec, record=self.record(top["record"], spec))
        return spec

    # -- [record] -------------------------------------------------------------------------
    def record(self, table: Any, spec: StudySpec) -> RecordSpec:
        from geeros.robot import FAST_SIGNALS
        from geeros.sim.result import SIGNAL_UNITS

        t = self.table(table, ("record",), RECORD_KEYS)
        c = spec.base.config
        states = list(SIGNAL_UNITS)[: 10 if c.variant == "inductance" else 8]
        known = [*states, *FAST_SIGNALS]
        if "signals" not in t:
            raise self.error(("record",), _t("missing key 'signals' (e.g. signals = [\"theta\"])"))
        names = t["signals"]
        if not isinstance(names, list) or not names:
            raise self.error(("record", "signals"), _t("must be a non-empty list of signal names"))
        for j, name in enumerate(names):
            name = self.string(name, ("record", "signals", j))
            if name in SIGNAL_UNITS and name not in known:
                raise self.error(("record", "signals", j), _t(
                    "{name!r} is a state of the inductance variant only (the base uses "
                    "{variant!r})", name=name, variant=c.variant
                ))  # fmt: skip
            if name not in known:
                raise self.error(("record", "signals", j), _t(
                    "unknown signal {name!r}; known: {known}", name=name, known=", ".join(known)
                ))  # fmt: skip
        signals = tuple(n for n in known if n in names)
        total = spec.max_robots
        # A region's refined robots get their numbers during the run: only its first grid
        # (robots 0 .. robots - 1) can be named before it.
        named = spec.robots
        ids: set[int] = set()
        if "robots" in t:
            lst = t["robots"]
            if not isinstance(lst, list) or not lst:
                raise self.error(("record", "robots"),
                                 _t("must be a non-empty list of robot numbers"))  # fmt: skip
            for j, k in enumerate(lst):
                k = self.integer(k, ("record", "robots", j))
                if k >= named:
                    raise self.error(("record", "robots", j), _t(
                        "robot {k} out of range: the study's robots are 0 .. {last}",
                        k=k, last=named - 1
                    ))  # fmt: skip
                ids.add(k)
        for key in ("first", "sample"):
            if key in t and self.integer(t[key], ("record", key), 1) > named:
                raise self.error(("record", key), _t(
                    "= {value}: the study has {named} robots", value=t[key], named=named
                ))  # fmt: skip
        if "first" in t:
            ids.update(range(t["first"]))
        if "sample" in t:
            # Its own stream of the study's seed, apart from the draws of the robots' inputs.
            rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence((spec.seed, 1))))
            ids.update(int(k) for k in rng.choice(named, t["sample"], replace=False))
        stride = self.integer(t["stride"], ("record", "stride"), 1) if "stride" in t else 0
        if not ids and not stride:
            raise self.error(("record",), _t(
                "which robots? give robots = [...], first = N, sample = N or stride = K"
            ))  # fmt: skip
        every = self.integer(t.get("every", 1), ("record", "every"), 1)
        rec = RecordSpec(signals, tuple(sorted(ids)), stride, every)
        self.record_memory(rec, spec, total)
        return rec

    def record_memory(self, rec: RecordSpec, spec: StudySpec, total: int) -> None:
        """Refuse a record whose signals, all loaded at once (:func:`load_signals`), would
        exceed the base scenario's memory limit (:func:`geeros.sim.limits.check_memory`)."""
        from geeros.sim import limits
        from geeros.sim.result import Record

        n = rec.count(total)
        config = spec.base.config.with_overrides(
            record=Record(signals=rec.signals, every=rec.every)
        )
        try:
            limits.check_memory(config, n=n, compiled=True)
        except GeerosInputError as exc:
            raise self.error(("record",), _t(
                "{n} recorded robots: {exc}", n=n, exc=exc
            )) from None  # fmt: skip

    def base(self, table: Any) -> tuple[Scenario, str]:
        t = self.table(
            table,
            ("base",),
            (
                "scenario",
                "duration",
                "seed",
                "params",
                "model",
                "initial",
                "program",
                "controller",
                "estimator",
                "sensors",
                "actuators",
                "setpoint",
                "disturbance",
            ),
        )
        if isinstance(t.get("scenario"), str):
            bad = [k for k in t if k not in ("scenario", "duration", "seed")]
            if bad:
                raise self.error(("base", bad[0]), "with a scenario file, [base] allows only "
                                                   "scenario, duration, seed")  # fmt: skip
            if self.fixed_base is not None:
                text, src = self.fixed_base, "base.toml"
            else:
                try:
                    p = resolve_path(self.where / t["scenario"])
                except ScenarioError:
                    try:
                        p = resolve_path(t["scenario"])
                    except ScenarioError as exc:
                        raise self.error(("base", "scenario"), str(exc)) from None
                what = _t("base scenario file")
                text, src = read_input_text(p, what, StudyError), str(p)
            try:
                sc = parse_scenario(text, source=src)
            except ScenarioError as exc:
                raise StudyError(
                    _t("{source}: base scenario: {exc}", source=self.source, exc=exc)
                ) from None
        else:
            # An inline scenario: its tables under [base], checked by the scenario validator.
            inline = {k: v for k, v in t.items() if k not in ("duration", "seed")}
            if self.fixed_base is not None:
                text = self.fixed_base
                sc = parse_scenario(text, source="base.toml")
            else:
                import tomli_w

                text = tomli_w.dumps(inline)
                sc = _PrefixedScenarioValidator(self.text, self.source).scenario(inline, None)
        changes: dict[str, Any] = {}
        if "duration" in t:
            changes["duration"] = self.number(t["duration"], ("base", "duration"), 0.0,
                                              3600.0, True)  # fmt: skip
        if "seed" in t:
            changes["seed"] = self.integer(t["seed"], ("base", "seed"))
        if changes:
            sc = replace(sc, config=sc.config.with_overrides(**changes))
        return sc, text

    # -- variables ------------------------------------------------------------------------
    def _variable_names(self, table: Any, path: tuple[str, ...], base: Scenario
                        ) -> list[tuple[str, Any, tuple[str, ...]]]:  # fmt: skip
        out = []
        for group, sub in table.items():
            if group not in GROUPS:
                continue
            names = self.table(sub, (*path, group), GROUPS[group])
            for key, value in names.items():
                out.append((f"{group}.{key}", value, (*path, group, key)))
        for name, _, vpath in out:
            base_value(base, name, lambda msg, p=vpath: self.error(p, msg))
        return out

    def monte_carlo(self, table: Any, base: Scenario) -> tuple[list[Variable], int]:
        t = self.table(table, ("monte_carlo",), ("robots", *GROUPS))
        if "robots" not in t:
            raise self.error(("monte_carlo",), "missing key 'robots'")
        robots = self.integer(t["robots"], ("monte_carlo", "robots"), 1)
        variables = []
        for name, d, path in self._variable_names(t, ("monte_carlo",), base):
            b = base_value(base, name, lambda msg, p=path: self.error(p, msg))
            variables.append(Variable(name, b, dist=self.distribution(d, path, b)))
        return variables, robots

    def distribution(self, d: Any, path: tuple[str, ...], b: float) -> dict[str, Any]:
        if not isinstance(d, Mapping) or "dist" not in d:
            raise self.error(path, "must be a table { dist = ..., ... } with dist one of "
                                   f"{', '.join(DISTRIBUTIONS)}")  # fmt: skip
        kind = self.string(d["dist"], (*path, "dist"), DISTRIBUTIONS)
        t = self.table(d, path, _DIST_KEYS[kind])
        num = {k: self.number(v, (*path, k)) for k, v in t.items() if k != "dist"}

        def one_of(a: str, b_: str) -> str:
            if (a in num) == (b_ in num):
                raise self.error(path, f"{kind}: give exactly one of {a}, {b_}")
            return a if a in num else b_

        if kind == "normal":
            which = one_of("std", "rel_std")
            std = num[which] * (abs(b) if which == "rel_std" else 1.0)
            if num[which] <= 0:
                raise self.error((*path, which), f"= {num[which]!r} must be > 0")
            return {"dist": kind, "mean": num.get("mean", b), "std": std}
        if kind == "uniform":
            if "rel" in num:
                if "low" in num or "high" in num:
                    raise self.error(path, "uniform: give low and high, or rel")
                if num["rel"] <= 0:
                    raise self.error((*path, "rel"), f"= {num['rel']!r} must be > 0")
                half = num["rel"] * abs(b)
                return {"dist": kind, "low": b - half, "high": b + half}
            if "low" not in num or "high" not in num:
                raise self.error(path, "uniform: give low and high, or rel")
            if not num["low"] < num["high"]:
                raise self.error(
                    (*path, "low"), f"low = {num['low']!r} must be < high = {num['high']!r}"
                )
            return {"dist": kind, "low": num["low"], "high": num["high"]}
        if "sigma" not in num:
            raise self.error(path, "lognormal: missing key 'sigma' (std of the log)")
        if num["sigma"] <= 0:
            raise self.error((*path, "sigma"), f"= {num['sigma']!r} must be > 0")
        median = num.get("median", b)
        if median <= 0:
            raise self.error((*path, "median"), f"= {median!r} must be > 0 (lognormal)")
        return {"dist": kind, "median": median, "sigma": num["sigma"]}

    def points(self, v: Any, path: tuple[str, ...]) -> tuple[float, ...]:
        if isinstance(v, list):
            vals = tuple(self.number(x, path) for x in v)
        elif isinstance(v, Mapping):
            t = self.table(v, path, ("start", "stop", "num", "values"))
            if "values" in t:
                if len(t) > 1:
                    raise self.error(path, "give values, or start, stop and num")
                return self.points(t["values"], path)
            for k in ("start", "stop", "num"):
                if k not in t:
                    raise self.error(path, f"missing key {k!r} (or give values = [...])")
            num = t["num"]
            if isinstance(num, bool) or not isinstance(num, int) or num < 1:
                raise self.error((*path, "num"), f"must be an integer >= 1, got {num!r}")
            start = self.number(t["start"], (*path, "start"))
            stop = self.number(t["stop"], (*path, "stop"))
            vals = tuple(float(x) for x in np.linspace(start, stop, num))
        else:
            raise self.error(path, "must be a list of values or { start, stop, num }")
        if not vals:
            raise self.error(path, "a sweep of zero points")
        return vals

    def sweep(self, table: Any, base: Scenario) -> tuple[list[Variable], int, int]:
        t = self.table(table, ("sweep",), ("repeats", *GROUPS))
        repeats = self.integer(t.get("repeats", 1), ("sweep", "repeats"), 1)
        variables = []
        for name, v, path in self._variable_names(t, ("sweep",), base):
            b = base_value(base, name, lambda msg, p=path: self.error(p, msg))
            variables.append(Variable(name, b, values=self.points(v, path)))
        if not variables:
            raise self.error(("sweep",), "nothing to sweep: add e.g. [sweep.program] Kp2 = "
                                         "[0.8, 1.0]")  # fmt: skip
        count = math.prod(len(v.values) for v in variables) * repeats
        return variables, count, repeats

    def region(self, table: Any, base: Scenario) -> tuple[list[Variable], int, int]:
        t = self.table(table, ("region",), ("x", "y", "x_range", "y_range", "points", "refine"))
        for k in ("x", "y", "x_range", "y_range"):
            if k not in t:
                raise self.error(("region",), f"missing key {k!r}")
        names = []
        for k in ("x", "y"):
            name = self.string(t[k], ("region", k))
            if not name.startswith("initial.") or name.split(".", 1)[1] not in GROUPS["initial"]:
                raise self.error(
                    ("region", k),
                    f"= {name!r}: an initial state, one of "
                    + ", ".join(f"initial.{n}" for n in GROUPS["initial"]),
                )
            names.append(name)
        if names[0] == names[1]:
            raise self.error(("region", "y"), "x and y must be two different initial states")
        pts = t.get("points", [9, 9])
        if (not isinstance(pts, list) or len(pts) != 2
                or not all(isinstance(p, int) and not isinstance(p, bool) and p >= 2
                           for p in pts)):  # fmt: skip
            raise self.error(("region", "points"), f"must be two integers >= 2, got {pts!r}")
        refine = self.integer(t.get("refine", 0), ("region", "refine"), 0)
        if refine > 8:
            raise self.error(("region", "refine"), f"= {refine} must be <= 8")
        variables = []
        for k, name, n_pts in (("x_range", names[0], pts[0]), ("y_range", names[1], pts[1])):
            r = t[k]
            if not isinstance(r, list) or len(r) != 2:
                raise self.error(("region", k), "must be [low, high]")
            lo, hi = (self.number(x, ("region", k)) for x in r)
            if not lo < hi:
                raise self.error(("region", k), f"low = {lo!r} must be < high = {hi!r}")
            b = base_value(base, name, lambda msg, k=k: self.error(("region", k), msg))
            variables.append(Variable(name, b, values=(lo, hi, float(n_pts))))
        if names[0] == "initial.theta_deg" or names[1] == "initial.theta_deg":
            for v in variables:
                if v.name == "initial.theta_deg" and max(abs(v.values[0]), abs(v.values[1])) >= 90:
                    raise self.error(("region", "x_range" if v is variables[0] else "y_range"),
                                     "theta_deg must stay within (-90, 90)")  # fmt: skip
        return variables, pts[0] * pts[1], refine


class _PrefixedScenarioValidator(_Validator):
    """The scenario validator on the tables of ``[base]`` (key paths start with ``base``)."""

    def error(self, path: Sequence[str | int], message: str) -> StudyError:
        return StudyError(str(super().error(("base", *path), message)))


def base_value(base: Scenario, name: str, fail: Any) -> float:
    """The value of variable ``name`` in the base scenario (``fail(message)`` if it has none)."""
    group, key = name.split(".", 1)
    c = base.config
    if group == "params":
        return float(c.params.K_t if key == "K" else getattr(c.params, key))
    if group == "initial":
        state, scale = _INITIAL_KEYS[key]
        x0 = np.zeros(8) if c.x0 is None else np.asarray(c.x0, float)
        return float(x0[_STATE_INDEX[state]] / scale)
    if group == "program":
        return float(c.multipliers.get(key, 1.0))
    if group == "gains":
        if c.controller != "stock":
            raise fail(f"gains apply to the stock law; the base uses {c.controller!r}")
        return float(c.controller_options.get("gains", {}).get(key, STOCK_GAINS[key]))
    items = c.pushes if group == "push" else c.payloads
    if not items:
        raise fail(f"the base scenario has no [[disturbance.{group}]] to vary")
    value = getattr(items[0], key)
    if value is None:  # a push's height defaults to the body's
        return float(c.params.a)
    return float(value)


def apply_inputs(base_config: Any, inputs: Mapping[str, float], robot: int) -> Any:
    """The one-robot :class:`SimConfig` of robot ``robot``: the base with its inputs set.

    Its noise stream is child ``robot`` of the base's seed (``robot_ids = [robot]``).

    Raises
    ------
    GeerosInputError
        A value the engine refuses (e.g. a drawn mass below 0).
    """
    c = base_config
    overrides: dict[str, float] = {}
    x0 = (np.zeros(8) if c.x0 is None else np.array(c.x0, float)).reshape(-1)
    mult = dict(c.multipliers)
    gains: dict[str, float] = dict(c.controller_options.get("gains", {}))
    push: dict[str, float] = {}
    load: dict[str, float] = {}
    for name, value in inputs.items():
        group, key = name.split(".", 1)
        v = float(value)
        if not math.isfinite(v):
            raise GeerosInputError(_t("{name} = {v!r} is not a finite number", name=name, v=v))
        if group == "params":
            overrides[key] = v
        elif group == "initial":
            state, scale = _INITIAL_KEYS[key]
            x0[_STATE_INDEX[state]] = v * scale
        elif group == "program":
            mult[key] = v
        elif group == "gains":
            gains[key] = v
        elif group == "push":
            push[key] = v
        else:
            load[key] = v
    if abs(x0[4]) >= math.pi / 2:
        raise GeerosInputError(
            _t("initial theta {x0!r} deg is not upright", x0=math.degrees(x0[4]))
        )
    changes: dict[str, Any] = {"x0": x0, "n": 1, "robot_ids": np.array([robot])}
    if overrides:
        try:
            changes["params"] = c.params.with_overrides(overrides)
        except ParameterError as exc:
            raise GeerosInputError(str(exc)) from None
    if mult:
        changes["multipliers"] = mult
    if gains:
        changes["controller_options"] = {**c.controller_options, "gains": gains}
    if push:
        changes["pushes"] = (replace(c.pushes[0], **push), *c.pushes[1:])
    if load:
        changes["payloads"] = (replace(c.payloads[0], **load), *c.payloads[1:])
    return c.with_overrides(**changes)
