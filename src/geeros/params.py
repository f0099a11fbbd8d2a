"""Physical parameters of the Geeros robot (eq. 56 of the seed), their units, ranges and presets.

The seed's parameter list (eq. 56) is kept, with one change: the motor constant ``K`` is
split into the torque constant ``K_t`` (N m/A, used in eqs. 26-28) and the back-EMF
constant ``K_b`` (V s/rad, used in eqs. 29-30), because datasheets give two figures.
Setting ``K`` sets both.

Presets (the provenance of each is in its description, :data:`PRESETS`):

============ =================================================================
``document`` The equations document, eq. 56 (the default).
``program``  As ``document`` but ``W = 0.14`` m, the track used in ``Geeros.py``.
``manual``   As ``document`` but the manual's motor data ``R_m = 2.5`` ohm,
             ``d = 0.005`` N m s/rad, and ``W = 0.14`` m.
``rigid``    A physically consistent body from a stated geometry.
============ =================================================================

Examples
--------
>>> p = preset("document")
>>> p.W, p.K_t, p.K_b
(0.17, 0.01, 0.01)
>>> p.with_overrides({"K": 0.02}).K_b
0.02
"""

from __future__ import annotations

import functools
import math
import os
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from geeros import validation as check
from geeros.errors import ParameterError, RigidBodyWarning
from geeros.fileio import load_toml_input, write_text_atomic
from geeros.i18n import _t, language


@dataclass(frozen=True)
class ParameterSpec:
    """Description of one physical parameter: symbol, unit, meaning and allowed range.

    Attributes
    ----------
    name : str
        The parameter's symbol, as in eq. 56 (``K`` split into ``K_t``, ``K_b``).
    unit : str
        Its SI unit, e.g. ``"kg m^2"``.
    meaning_en, meaning_fr : str
        What it is, in English and in French (quoted in error messages).
    low, high : float
        The allowed range; ``high`` is always included.
    low_inclusive : bool
        Whether ``low`` itself is allowed (``True`` where the lossless model needs zero).
    """

    name: str
    unit: str
    meaning_en: str
    meaning_fr: str
    low: float
    high: float
    low_inclusive: bool

    def check(self, value: Any) -> float:
        """Return ``value`` as a float, or raise :class:`ParameterError` naming the range.

        Parameters
        ----------
        value : float
            The candidate value, in :attr:`unit`.

        Returns
        -------
        float
            ``value`` converted to a float.

        Raises
        ------
        ParameterError
            If ``value`` is not a number, is NaN or infinite, or is outside the range.
        """
        # The type through the validation layer; the range here, with the meaning and unit.
        # A plain float skips it (what it would return): a study builds a set per robot.
        if type(value) is float:
            v = value
        else:
            v = check.number(
                value, _t("parameter {name}", name=self.name), finite=False,
                error=ParameterError,
            )  # fmt: skip
        ok = (
            math.isfinite(v)
            and v <= self.high
            and (v >= self.low if self.low_inclusive else v > self.low)
        )
        if not ok:
            raise ParameterError(
                _t(
                    "parameter {name} = {value!r} is outside its allowed range {range} "
                    "({meaning}, {unit})",
                    name=self.name,
                    value=value,
                    range=self.range_text(),
                    meaning=self.meaning_fr if language() == "fr" else self.meaning_en,
                    unit=self.unit,
                )
            )
        return v

    def range_text(self) -> str:
        """The allowed range in interval notation, e.g. ``(0, 10]``."""
        left = "[" if self.low_inclusive else "("
        return f"{left}{self.low:g}, {self.high:g}]"


# Allowed ranges: wide enough for any robot of this kind built on a table, narrow enough to
# catch unit mistakes (a radius in mm, a mass in g). Zero is allowed where the lossless
# model needs it (K_t, K_b, d, f_w) and for g (a model on its side, for energy checks).
# The lower bounds of the strictly positive quantities (a milliohm, a millimetre, a gram,
# 1e-8 kg m^2...) are far below any real robot's and keep every derived coefficient (1/R_m,
# 1/J, ...) a finite float: every value inside the ranges works through linearisation,
# design and simulation (tests/test_fuzz_inputs.py), what would make one of them singular
# (no torque, no gravity) is refused there with a message.
_SPECS: tuple[ParameterSpec, ...] = (
    ParameterSpec(
        "J_W",
        "kg m^2",
        "inertia of one wheel about its axle",
        "inertie d'une roue autour de son axe",
        1e-9,
        1e-2,
        True,
    ),
    ParameterSpec(
        "J_m",
        "kg m^2",
        "inertia of one motor rotor about its axis",
        "inertie du rotor d'un moteur",
        1e-10,
        1e-3,
        True,
    ),
    ParameterSpec(
        "K_t", "N m/A", "motor torque constant", "constante de couple d'un moteur", 0.0, 1.0, True
    ),
    ParameterSpec(
        "K_b",
        "V s/rad",
        "motor back-EMF constant",
        "constante de force contre-électromotrice",
        0.0,
        1.0,
        True,
    ),
    ParameterSpec("L", "H", "motor inductance", "inductance du moteur", 1e-6, 1.0, True),
    ParameterSpec(
        "M", "kg", "mass of the body (without wheels)", "masse du corps", 1e-3, 50.0, True
    ),
    ParameterSpec("R", "m", "wheel radius", "rayon d'une roue", 1e-3, 0.5, True),
    ParameterSpec(
        "R_m",
        "ohm",
        "motor winding resistance",
        "résistance interne d'un moteur",
        1e-3,
        100.0,
        True,
    ),
    ParameterSpec(
        "W", "m", "distance between the wheels", "distance entre les roues", 1e-3, 2.0, True
    ),
    ParameterSpec(
        "a",
        "m",
        "body height (centre of gravity at a/2 above the axle)",
        "hauteur (centre de gravité à a/2 de l'axe)",
        1e-3,
        2.0,
        True,
    ),
    ParameterSpec(
        "d",
        "N m s/rad",
        "motor viscous friction (wheel side)",
        "coefficient de frottement d'un moteur",
        0.0,
        1.0,
        True,
    ),
    ParameterSpec(
        "f_w",
        "N m s/rad",
        "wheel-ground viscous friction",
        "coefficient de frottement d'une roue sur le sol",
        0.0,
        1.0,
        True,
    ),
    ParameterSpec(
        "g", "m/s^2", "gravitational acceleration", "accélération de la pesanteur", 0.0, 30.0, True
    ),
    ParameterSpec("m", "kg", "mass of one wheel", "masse d'une roue", 1e-4, 10.0, True),
    ParameterSpec("n", "1", "gear ratio", "rapport de réduction", 1.0, 1000.0, True),
    ParameterSpec(
        "J_psi",
        "kg m^2",
        "body inertia about its long axis (vertical when upright) through the centre of gravity",
        "inertie du corps autour de son axe longitudinal (vertical au repos), au centre de gravité",
        1e-8,
        1.0,
        True,
    ),
    ParameterSpec(
        "J_theta",
        "kg m^2",
        "body inertia about the motor axis, at the centre of gravity",
        "inertie autour de l'axe des moteurs",
        1e-8,
        1.0,
        True,
    ),
    # Not in the seed, which takes the body's roll inertia equal to J_psi and neglects the
    # wheels' inertia about a diameter (the defaults below keep its system).
    ParameterSpec(
        "J_roll",
        "kg m^2",
        "body inertia about its forward axis through the centre of gravity",
        "inertie du corps autour de son axe avant-arrière, au centre de gravité",
        1e-8,
        1.0,
        True,
    ),
    ParameterSpec(
        "J_Wd",
        "kg m^2",
        "inertia of one wheel about a diameter",
        "inertie d'une roue autour d'un diamètre",
        0.0,
        1e-2,
        True,
    ),
)

PARAMETER_SPECS: dict[str, ParameterSpec] = {s.name: s for s in _SPECS}
#: Parameter names in the order of :meth:`ParameterSet.as_array` and of the kernels.
PARAMETER_NAMES: tuple[str, ...] = tuple(s.name for s in _SPECS)
#: Alias accepted on input: the seed's single motor constant sets both K_t and K_b.
ALIASES: dict[str, tuple[str, ...]] = {"K": ("K_t", "K_b")}


@dataclass(frozen=True)
class ParameterSet:
    """A validated set of the robot's physical parameters (SI units, eq. 56).

    Build one with :func:`preset`, :meth:`from_mapping` or :func:`load_toml`; the
    constructor validates every value against :data:`PARAMETER_SPECS` and warns
    (:class:`~geeros.errors.RigidBodyWarning`) when the inertias break the rigid-body
    triangle inequalities (:meth:`rigid_body_violations`). ``name`` records the provenance.

    Attributes
    ----------
    J_W : float
        Inertia of one wheel about its axle, kg m^2.
    J_m : float
        Inertia of one motor rotor about its axis, kg m^2.
    K_t : float
        Motor torque constant, N m/A.
    K_b : float
        Motor back-EMF constant, V s/rad.
    L : float
        Motor inductance, H.
    M : float
        Mass of the body without the wheels, kg.
    R : float
        Wheel radius, m.
    R_m : float
        Motor winding resistance, ohm.
    W : float
        Distance between the wheels, m.
    a : float
        Body height, m (the centre of gravity is at ``a/2`` above the axle).
    d : float
        Motor viscous friction (wheel side), N m s/rad.
    f_w : float
        Wheel-ground viscous friction, N m s/rad.
    g : float
        Gravitational acceleration, m/s^2.
    m : float
        Mass of one wheel, kg.
    n : float
        Gear ratio (dimensionless, >= 1).
    J_psi : float
        Body inertia about its long axis (vertical when upright) through the centre of
        gravity, kg m^2.
    J_theta : float
        Body inertia about the motor axis at the centre of gravity, kg m^2.
    J_roll : float
        Body inertia about its forward axis through the centre of gravity, kg m^2 (not in
        the seed, which takes it equal to ``J_psi``).
    J_Wd : float
        Inertia of one wheel about a diameter, kg m^2 (not in the seed, which neglects it).
    name : str
        Provenance of the set (a preset's name, a file, ``"custom"``).

    Raises
    ------
    ParameterError
        If a value is not a number or is outside its range (:class:`ParameterSpec`), or
        ``J_W`` exceeds ``m R^2`` (more than a thin ring of the wheel's mass and radius).
    """

    J_W: float
    J_m: float
    K_t: float
    K_b: float
    L: float
    M: float
    R: float
    R_m: float
    W: float
    a: float
    d: float
    f_w: float
    g: float
    m: float
    n: float
    J_psi: float
    J_theta: float
    J_roll: float
    J_Wd: float
    name: str = "custom"

    def __post_init__(self) -> None:
        for spec in _SPECS:
            object.__setattr__(self, spec.name, spec.check(getattr(self, spec.name)))
        # A wheel's inertia cannot exceed that of a thin ring of the same mass and radius.
        if self.J_W > self.m * self.R**2 * (1 + 1e-9):
            ring = self.m * self.R**2
            raise ParameterError(
                _t(
                    "parameter J_W = {J_W!r} exceeds m R^2 = {ring:.3g} kg m^2, the inertia of a "
                    "thin ring of the wheel's mass and radius: physically impossible",
                    J_W=self.J_W,
                    ring=ring,
                )
            )
        broken = self.rigid_body_violations()
        if broken:
            warnings.warn("; ".join(broken), RigidBodyWarning, stacklevel=3)

    def rigid_body_violations(self) -> list[str]:
        """The triangle inequalities of rigid-body inertia that these values break.

        The principal central inertias of any rigid body satisfy ``I_a + I_b >= I_c`` for
        every permutation; for the body that is ``J_theta``, ``J_psi``, ``J_roll``, for a
        wheel (symmetric about its axle) ``2 J_Wd >= J_W``. The seed's set (eq. 56, roll
        inertia taken equal to ``J_psi``, no diameter inertia) breaks both: it is kept as
        the seed states it, with a warning; the ``rigid`` preset is a consistent body.

        Returns
        -------
        list of str
            One message (English or French, :func:`geeros.i18n.tr`) per broken
            inequality; empty for a consistent body.
        """
        return list(
            _violations(self.J_theta, self.J_psi, self.J_roll, self.J_W, self.J_Wd, language())
        )

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], name: str = "custom") -> ParameterSet:
        """Build from a complete mapping of names to values (``K`` may stand for both).

        ``J_roll`` defaults to ``J_psi`` and ``J_Wd`` to 0 (the seed's implicit values),
        so files written before these two parameters existed stay valid.

        Parameters
        ----------
        values : mapping of str to float
            Every parameter of :data:`PARAMETER_NAMES` by name, SI units; ``K`` sets both
            ``K_t`` and ``K_b`` (an explicit ``K_t`` or ``K_b`` wins over it).
        name : str
            Provenance recorded in :attr:`name`.

        Returns
        -------
        ParameterSet

        Raises
        ------
        ParameterError
            If a parameter is missing or unknown, or a value is invalid.
        """
        flat = _expand_aliases(values)
        # The seed's implicit values for the two inertias it does not name (files written
        # before they existed stay valid): roll inertia = J_psi, no diameter inertia.
        if "J_roll" not in flat and "J_psi" in flat:
            flat["J_roll"] = flat["J_psi"]
        flat.setdefault("J_Wd", 0.0)
        missing = [p for p in PARAMETER_NAMES if p not in flat]
        if missing:
            raise ParameterError(_t("missing parameter(s): ") + ", ".join(missing))
        return cls(**flat, name=name)

    def with_overrides(self, overrides: Mapping[str, Any], name: str | None = None) -> ParameterSet:
        """A copy with some values replaced (``K`` sets both ``K_t`` and ``K_b``).

        Parameters
        ----------
        overrides : mapping of str to float
            The values to replace, by parameter name (SI units). Empty: ``self`` is
            returned unchanged.
        name : str, optional
            Provenance of the copy; default ``"<name>+overrides"``.

        Returns
        -------
        ParameterSet

        Raises
        ------
        ParameterError
            If a name is unknown or a value is invalid.
        """
        if not overrides:
            return self
        values = self.to_dict()
        values.update(_expand_aliases(overrides))
        return ParameterSet.from_mapping(values, name or f"{self.name}+overrides")

    def to_dict(self) -> dict[str, float]:
        """Values by name, in :data:`PARAMETER_NAMES` order (no ``name`` key)."""
        return {p: getattr(self, p) for p in PARAMETER_NAMES}

    def as_array(self) -> np.ndarray:
        """Values as a float64 vector in :data:`PARAMETER_NAMES` order (kernel input)."""
        return np.array([getattr(self, p) for p in PARAMETER_NAMES], dtype=np.float64)

    @property
    def K(self) -> float:
        """The seed's single motor constant; defined only when ``K_t == K_b``."""
        if self.K_t != self.K_b:
            raise ParameterError(
                _t(
                    "K is ambiguous: K_t = {K_t} differs from K_b = {K_b}",
                    K_t=self.K_t,
                    K_b=self.K_b,
                )
            )
        return self.K_t


def _expand_aliases(values: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key in ALIASES:
            for target in ALIASES[key]:
                out[target] = value
        elif key in PARAMETER_SPECS:
            out[key] = value
        else:
            known = ", ".join((*PARAMETER_NAMES, *ALIASES))
            raise ParameterError(
                _t("unknown parameter {key!r}; known parameters: {known}", key=key, known=known)
            )
    # An explicit K_t or K_b given together with K wins over the alias.
    for key, value in values.items():
        if key in PARAMETER_SPECS:
            out[key] = value
    return out


_DOCUMENT = {
    "J_W": 0.000024,
    "J_m": 0.000003,
    "K": 0.01,
    "L": 0.003,
    "M": 0.9,
    "R": 0.045,
    "R_m": 3.0,
    "W": 0.17,
    "a": 0.1,
    "d": 0.0025,
    "f_w": 0.0,
    "g": 9.81,
    "m": 0.024,
    "n": 34.0,
    "J_psi": 0.0004,
    "J_theta": 0.002,
    # Not in eq. 56: the seed's kinetic energy (eq. 18) takes the roll inertia equal to
    # J_psi and neglects the wheels' inertia about a diameter.
    "J_roll": 0.0004,
    "J_Wd": 0.0,
}


def _box(mass: float, fwd: float, lat: float, up: float) -> tuple[float, float, float]:
    """Central inertias (about the lateral, long and forward axes) of a solid box, kg m^2."""
    return (
        mass * (fwd**2 + up**2) / 12,
        mass * (fwd**2 + lat**2) / 12,
        mass * (lat**2 + up**2) / 12,
    )


def _rigid_body() -> dict[str, float]:
    """A physically consistent Geeros body, built from a stated geometry.

    Assumed geometry (our estimate of the robot, not a measurement; the seed gives none):
    the body is a solid box 0.07 m deep, 0.13 m wide, 0.20 m tall of 0.6 kg (chassis,
    motors, Raspberry Pi, boards), its centre 0.06 m above the axle, plus the battery and
    wiring as a solid box 0.04 x 0.10 x 0.03 m of 0.3 kg centred 0.03 m above the axle.
    Together: M = 0.9 kg (eq. 56) with the centre of gravity at 0.05 m = a/2 (eq. 56's
    a = 0.1 m). The wheels are solid discs of radius 0.045 m, 0.02 m thick, m = 0.024 kg:
    J_W = m R^2 / 2 = 2.43e-5 (eq. 56: 2.4e-5, kept) and J_Wd = m (3 R^2 + t^2) / 12.
    """
    parts = [(0.6, (0.07, 0.13, 0.20), 0.06), (0.3, (0.04, 0.10, 0.03), 0.03)]
    mass = sum(mp for mp, _, _ in parts)
    z_g = sum(mp * z for mp, _, z in parts) / mass
    J = [0.0, 0.0, 0.0]
    for mp, dims, z in parts:
        own = _box(mp, *dims)
        shift = mp * (z - z_g) ** 2  # parallel axes: the lateral and forward axes only
        J = [J[0] + own[0] + shift, J[1] + own[1], J[2] + own[2] + shift]
    R, t, m = 0.045, 0.02, 0.024
    return {
        **_DOCUMENT,
        "M": round(mass, 12),
        "a": round(2 * z_g, 12),
        "J_theta": round(J[0], 12),
        "J_psi": round(J[1], 12),
        "J_roll": round(J[2], 12),
        "J_Wd": round(m * (3 * R**2 + t**2) / 12, 12),
    }


#: Named presets: (values, provenance).
PRESETS: dict[str, tuple[dict[str, float], str]] = {
    "document": (_DOCUMENT, "Equations du robot Geeros, eq. 56"),
    "program": (
        {**_DOCUMENT, "W": 0.14},
        "eq. 56 with W = 0.14 m, as in the program Geeros.py v3.1",
    ),
    "manual": (
        {**_DOCUMENT, "R_m": 2.5, "d": 0.005, "W": 0.14},
        "eq. 56 with the manual v2.5 motor data R_m = 2.5 ohm, d = 0.005 N m s/rad, and W = 0.14 m",
    ),
    "rigid": (
        _rigid_body(),
        "eq. 56 with a physically consistent body and wheels from a stated geometry "
        "(two boxes, solid-disc wheels: geeros.params._rigid_body)",
    ),
}
DEFAULT_PRESET = "document"


def preset(name: str = DEFAULT_PRESET) -> ParameterSet:
    """The named parameter preset (``document``, ``program``, ``manual`` or ``rigid``).

    Parameters
    ----------
    name : str
        A key of :data:`PRESETS` (the module docstring's table gives each one's source).

    Returns
    -------
    ParameterSet
        The preset's values, with ``name`` as provenance.

    Raises
    ------
    ParameterError
        If the name is not a preset.
    """
    if not isinstance(name, str) or name not in PRESETS:
        raise ParameterError(
            _t("unknown preset {name!r}; presets: ", name=name) + ", ".join(PRESETS)
        )
    return ParameterSet.from_mapping(PRESETS[name][0], name=name)


def parse_overrides(items: Iterable[str]) -> dict[str, float]:
    """Parse ``NAME=VALUE`` strings (the CLI's ``--set``) into a mapping.

    Parameters
    ----------
    items : iterable of str
        ``NAME=VALUE`` strings; ``NAME`` a parameter or the alias ``K``, ``VALUE`` a
        number in SI units. The values are not range-checked here (the
        :class:`ParameterSet` they go into checks them).

    Returns
    -------
    dict of str to float
        The values by name, in the order given (a repeated name keeps its last value).

    Raises
    ------
    ParameterError
        If an item has no ``=`` or no name, the name is unknown, or the value is not a
        number.

    Examples
    --------
    >>> parse_overrides(["W=0.14", "K=0.02"])
    {'W': 0.14, 'K': 0.02}
    """
    out: dict[str, float] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ParameterError(_t("--set expects NAME=VALUE, got {item!r}", item=item))
        if name not in PARAMETER_SPECS and name not in ALIASES:
            _expand_aliases({name: 0.0})  # raises with the list of known names
        try:
            out[name] = float(text)
        except ValueError:
            raise ParameterError(
                _t("parameter {name}: {text!r} is not a number", name=name, text=text)
            ) from None
    return out


def resolve(
    preset_name: str = DEFAULT_PRESET,
    overrides: Iterable[str] = (),
    file: str | os.PathLike[str] | None = None,
) -> ParameterSet:
    """Parameters from a TOML file or a preset, then ``--set`` overrides (the CLI's path).

    Parameters
    ----------
    preset_name : str
        The preset to start from when no ``file`` is given (:func:`preset`).
    overrides : iterable of str
        ``NAME=VALUE`` strings (:func:`parse_overrides`), applied last.
    file : str or path-like, optional
        A TOML parameter file (:func:`load_toml`); when given, ``preset_name`` is unused.

    Returns
    -------
    ParameterSet

    Raises
    ------
    ParameterError
        An unknown preset, an unreadable or invalid file, or a bad override.
    """
    base = load_toml(file) if file is not None else preset(preset_name)
    return base.with_overrides(parse_overrides(overrides))


def load_toml(path: str | os.PathLike[str]) -> ParameterSet:
    """Load a parameter set from TOML.

    The file holds either all parameters at top level, or ``preset = "name"`` plus any
    subset to override, optionally inside a ``[params]`` table.

    Parameters
    ----------
    path : str or path-like
        The TOML file (UTF-8).

    Returns
    -------
    ParameterSet
        Its ``name`` records the file (``"<preset>+<path>"`` when it names a preset).

    Raises
    ------
    ParameterError
        If the file does not exist, is not valid TOML, or its values are invalid
        (missing or unknown parameters, out-of-range values).
    """
    p = Path(path)
    what = _t("parameter file")
    _, data = load_toml_input(p, what, ParameterError)
    table = data.get("params", data)
    if not isinstance(table, Mapping):
        raise ParameterError(
            _t(
                "{p}: params must be a table [params], got {table_type}",
                p=p,
                table_type=type(table).__name__
            )
        )  # fmt: skip
    try:
        return from_table(table, source=str(p))
    except ParameterError as exc:
        if str(p) in str(exc):
            raise
        raise ParameterError(_t("{p}: {exc}", p=p, exc=exc)) from None


def from_table(table: Mapping[str, Any], source: str = "table") -> ParameterSet:
    """Build from a mapping that may name a ``preset`` and override some values.

    Parameters
    ----------
    table : mapping of str to Any
        Parameter values by name (SI units), optionally ``preset = "name"`` (then the
        others override that preset's values; otherwise all parameters are needed). A
        ``name`` key is ignored.
    source : str
        Where the table comes from, used in error messages and the set's ``name``.

    Returns
    -------
    ParameterSet

    Raises
    ------
    ParameterError
        If ``preset`` is not a string or not a preset, or a value is missing, unknown
        or invalid.
    """
    table = dict(table)
    base_name = table.pop("preset", None)
    table.pop("name", None)
    if base_name is not None:
        if not isinstance(base_name, str):
            raise ParameterError(
                _t(
                    "{source}: preset must be a string, got {base_name!r}",
                    source=source,
                    base_name=base_name,
                )
            )
        return preset(base_name).with_overrides(table, name=f"{base_name}+{source}")
    return ParameterSet.from_mapping(table, name=source)


def save_toml(params: ParameterSet, path: str | os.PathLike[str]) -> None:
    """Write all parameters to TOML atomically (no half-written file on failure).

    The file holds a ``[params]`` table with every parameter (SI units) and a comment
    naming the set; :func:`load_toml` reads it back.

    Parameters
    ----------
    params : ParameterSet
        The set to write.
    path : str or path-like
        The file to write (replaced if it exists).
    """
    import tomli_w

    body = tomli_w.dumps({"params": params.to_dict()})
    header = f"# geeros parameter set {params.name!r} (SI units, eq. 56; K split into K_t, K_b)\n"
    write_text_atomic(path, header + body)


@functools.lru_cache(maxsize=256)
def _violations(J_theta: float, J_psi: float, J_roll: float, J_W: float, J_Wd: float,
                lang: str) -> tuple[str, ...]:  # fmt: skip
    """:meth:`ParameterSet.rigid_body_violations` for these inertias (cached: a study builds
    a set per robot and mostly varies other parameters)."""
    del lang  # part of the cache key: the messages are in the language of the call
    out = []
    body = {"J_theta": J_theta, "J_psi": J_psi, "J_roll": J_roll}
    for big in body:
        a, b = (k for k in body if k != big)
        if body[a] + body[b] < body[big] * (1 - 1e-12):
            out.append(
                _t(
                    "the body's inertias break {a} + {b} >= {big} ({body:g} + {body2:g} < "
                    "{body3:g} kg m^2): no rigid body has them (the seed's eq. 56 takes "
                    "J_roll = J_psi); preset 'rigid' is a consistent body",
                    a=a,
                    b=b,
                    big=big,
                    body=body[a],
                    body2=body[b],
                    body3=body[big],
                )
            )
    if 2 * J_Wd < J_W * (1 - 1e-12):
        out.append(
            _t(
                "the wheel's inertias break 2 J_Wd >= J_W (2 x {J_Wd:g} < {J_W:g} kg m^2): "
                "no rigid wheel has them (the seed neglects J_Wd)",
                J_Wd=J_Wd,
                J_W=J_W,
            )
        )
    return tuple(out)
