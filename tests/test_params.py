"""Parameter sets: presets (eq. 56 and its variants), the K alias, TOML, and validation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from geeros.errors import GeerosInputError, ParameterError, RigidBodyWarning
from geeros.params import (
    PARAMETER_NAMES,
    PARAMETER_SPECS,
    PRESETS,
    ParameterSet,
    from_table,
    load_toml,
    parse_overrides,
    preset,
    resolve,
    save_toml,
)

# Eq. (56) of the seed, as printed (K stands for both K_t and K_b).
EQ56 = {
    "J_W": 0.000024, "J_m": 0.000003, "K": 0.01, "L": 0.003, "M": 0.9, "R": 0.045,
    "R_m": 3.0, "W": 0.17, "a": 0.1, "d": 0.0025, "f_w": 0.0, "g": 9.81, "m": 0.024,
    "n": 34.0, "J_psi": 0.0004, "J_theta": 0.002,
}  # fmt: skip


def test_document_preset_is_eq56() -> None:
    p = preset("document")
    for name, value in EQ56.items():
        if name == "K":
            assert p.K_t == p.K_b == p.K == value
        else:
            assert getattr(p, name) == value, name
    assert p.name == "document"
    # Not in eq. 56: the seed's implicit values (its eq. 18 has J_psi psi'^2 / 2 and no
    # wheel inertia about a diameter), so the document preset is the seed's system.
    assert p.J_roll == p.J_psi and p.J_Wd == 0.0


def test_other_presets_differ_only_where_documented() -> None:
    # Provenance: the program Geeros.py uses W = 0.14 m; the manual gives R_m = 2.5 ohm,
    # d = 0.005 N m s/rad (shared/reference/geeros-robot.md).
    doc = preset("document").to_dict()
    changes = {
        "program": {"W": 0.14},
        "manual": {"R_m": 2.5, "d": 0.005, "W": 0.14},
        "rigid": {k: getattr(preset("rigid"), k) for k in ("J_psi", "J_theta", "J_roll", "J_Wd")},
    }
    assert set(PRESETS) == {"document", *changes}
    for name, expected in changes.items():
        values = preset(name).to_dict()
        diff = {k: v for k, v in values.items() if v != doc[k]}
        assert diff == expected, name


def test_unknown_preset() -> None:
    with pytest.raises(ParameterError, match=r"unknown preset 'robot'.*document"):
        preset("robot")


def test_as_array_order_matches_parameter_names() -> None:
    p = preset("manual")
    arr = p.as_array()
    assert arr.dtype == np.float64 and arr.shape == (len(PARAMETER_NAMES),)
    assert list(arr) == [getattr(p, name) for name in PARAMETER_NAMES]
    assert tuple(p.to_dict()) == PARAMETER_NAMES


def test_K_alias_sets_both_constants() -> None:
    p = preset().with_overrides({"K": 0.02})
    assert p.K_t == p.K_b == p.K == 0.02
    # An explicit K_t next to K wins over the alias.
    q = preset().with_overrides({"K": 0.02, "K_t": 0.015})
    assert (q.K_t, q.K_b) == (0.015, 0.02)
    with pytest.raises(ParameterError, match="K is ambiguous"):
        q.K


def test_with_overrides_keeps_the_original() -> None:
    base = preset()
    new = base.with_overrides({"W": 0.14})
    assert base.W == 0.17 and new.W == 0.14
    assert base.with_overrides({}) is base


def test_toml_round_trip(tmp_path: Path) -> None:
    p = preset("manual").with_overrides({"K_t": 0.011, "K_b": 0.009})
    path = tmp_path / "robot.toml"
    save_toml(p, path)
    q = load_toml(path)
    assert q.to_dict() == p.to_dict()
    # Nothing else left in the directory (the write goes through a temporary file).
    assert [f.name for f in tmp_path.iterdir()] == ["robot.toml"]


def test_toml_preset_with_overrides(tmp_path: Path) -> None:
    path = tmp_path / "p.toml"
    path.write_text('[params]\npreset = "program"\nM = 1.2\n', encoding="utf-8")
    p = load_toml(path)
    assert p.M == 1.2 and p.W == 0.14 and p.R_m == 3.0


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("M = [", "invalid TOML"),
        ("preset = 3\n", "preset must be a string"),
        ('preset = "document"\nMass = 1.0\n', "unknown parameter 'Mass'"),
        ('preset = "document"\nM = "heavy"\n', "parameter M = 'heavy' must be a number"),
        ("M = 1.0\n", "missing parameter"),
    ],
)
def test_bad_toml(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ParameterError, match=message):
        load_toml(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="does not exist"):
        load_toml(tmp_path / "nope.toml")


def test_missing_parameter_named() -> None:
    values = {k: v for k, v in EQ56.items() if k != "R"}
    with pytest.raises(ParameterError, match=r"missing parameter\(s\): R$"):
        ParameterSet.from_mapping(values)


def test_unknown_parameter_named() -> None:
    with pytest.raises(ParameterError, match="unknown parameter 'Jw'"):
        preset().with_overrides({"Jw": 1e-5})


@pytest.mark.parametrize(
    ("name", "value", "fragment"),
    [
        ("M", math.nan, "M = nan"),
        ("R", math.inf, "R = inf"),
        ("W", -0.1, "W = -0.1"),
        ("M", 0.0, "M = 0.0"),  # the range of M is open at 0
        ("n", 0.5, "n = 0.5"),  # a gear ratio below 1 is refused
        ("R", 45.0, "R = 45.0"),  # a radius in mm, not m
    ],
)
def test_out_of_range_values(name: str, value: float, fragment: str) -> None:
    spec = PARAMETER_SPECS[name]
    with pytest.raises(ParameterError) as info:
        preset().with_overrides({name: value})
    msg = str(info.value)
    # The message names the parameter, its value and the allowed range.
    assert fragment in msg and spec.range_text() in msg and spec.unit in msg


@pytest.mark.parametrize("value", [True, "0.1", None, [0.1]])
def test_non_numbers_refused(value: object) -> None:
    with pytest.raises(ParameterError, match=r"parameter a = .* must be a number"):
        preset().with_overrides({"a": value})


def test_zero_allowed_where_the_lossless_model_needs_it() -> None:
    p = preset().with_overrides({"K": 0.0, "d": 0.0, "f_w": 0.0, "g": 0.0})
    assert (p.K_t, p.K_b, p.d, p.f_w, p.g) == (0.0, 0.0, 0.0, 0.0, 0.0)


def test_wheel_inertia_bounded_by_a_thin_ring() -> None:
    # J_W <= m R^2: a wheel's inertia cannot exceed a ring of the same mass and radius.
    p = preset()
    ring = p.m * p.R**2
    assert p.with_overrides({"J_W": ring}).J_W == ring
    with pytest.raises(ParameterError, match=r"J_W = 0\.0001 exceeds m R\^2"):
        p.with_overrides({"J_W": 1e-4})


def test_parse_overrides() -> None:
    assert parse_overrides(["W=0.14", " K = 0.02"]) == {"W": 0.14, "K": 0.02}
    with pytest.raises(ParameterError, match="expects NAME=VALUE"):
        parse_overrides(["W"])
    with pytest.raises(ParameterError, match="parameter W: 'abc' is not a number"):
        parse_overrides(["W=abc"])
    with pytest.raises(ParameterError, match="unknown parameter 'Width'"):
        parse_overrides(["Width=0.1"])


def test_resolve_from_preset_and_file(tmp_path: Path) -> None:
    assert resolve("program", ["M=1.0"]).M == 1.0
    path = tmp_path / "p.toml"
    save_toml(preset("manual"), path)
    assert resolve(file=path, overrides=["W=0.15"]).to_dict() == {
        **preset("manual").to_dict(), "W": 0.15}  # fmt: skip


def test_from_table_needs_complete_values_without_preset() -> None:
    with pytest.raises(ParameterError, match="missing"):
        from_table({"M": 1.0})


def test_parameter_errors_are_input_errors() -> None:
    # The CLI turns GeerosInputError into exit code 2.
    assert issubclass(ParameterError, GeerosInputError)


def _box(mass: float, a: float, b: float) -> float:
    return mass * (a**2 + b**2) / 12


def test_rigid_preset_is_the_stated_geometry() -> None:
    # geeros.params._rigid_body: a 0.6 kg box 0.07 x 0.13 x 0.20 m centred 0.06 m above the
    # axle plus a 0.3 kg box 0.04 x 0.10 x 0.03 m centred 0.03 m above it; solid discs of
    # 0.045 m, 0.02 m thick, 0.024 kg. Recomputed here by the parallel-axis theorem.
    p = preset("rigid")
    zg = (0.6 * 0.06 + 0.3 * 0.03) / 0.9
    shift = 0.6 * (0.06 - zg) ** 2 + 0.3 * (0.03 - zg) ** 2
    assert p.M == pytest.approx(0.9) and p.a / 2 == pytest.approx(zg)
    assert p.J_theta == pytest.approx(_box(0.6, 0.07, 0.20) + _box(0.3, 0.04, 0.03) + shift)
    assert p.J_roll == pytest.approx(_box(0.6, 0.13, 0.20) + _box(0.3, 0.10, 0.03) + shift)
    assert p.J_psi == pytest.approx(_box(0.6, 0.07, 0.13) + _box(0.3, 0.04, 0.10))
    assert p.J_Wd == pytest.approx(0.024 * (3 * 0.045**2 + 0.02**2) / 12)
    assert p.rigid_body_violations() == []


def test_the_seeds_inertias_warn_but_are_kept() -> None:
    # J_roll + J_psi = 0.0008 < J_theta = 0.002, and 2 J_Wd = 0 < J_W: no rigid body has
    # them. A warning, not an error: the seed's set is what the seed says.
    with pytest.warns(RigidBodyWarning, match=r"J_psi \+ J_roll >= J_theta") as record:
        p = preset("document")
    assert "2 J_Wd >= J_W" in str(record[0].message)
    assert p.J_theta == 0.002
    assert len(p.rigid_body_violations()) == 2
    # A consistent body does not warn.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", RigidBodyWarning)
        preset("rigid")


@pytest.mark.parametrize(
    ("name", "value"), [("J_roll", -1e-4), ("J_roll", math.nan), ("J_roll", 0.0),
                        ("J_Wd", -1e-6), ("J_Wd", math.inf), ("J_Wd", 0.5)],
)  # fmt: skip
def test_new_inertias_validated(name: str, value: float) -> None:
    spec = PARAMETER_SPECS[name]
    with pytest.raises(ParameterError) as info:
        preset().with_overrides({name: value})
    assert f"{name} = {value!r}" in str(info.value) and spec.range_text() in str(info.value)


def test_files_without_the_new_inertias_keep_the_seeds_values() -> None:
    # Parameter files written before J_roll and J_Wd existed stay valid: roll inertia
    # J_psi, no diameter inertia (the seed's implicit values).
    values = {k: v for k, v in preset("document").to_dict().items() if k not in ("J_roll", "J_Wd")}
    p = ParameterSet.from_mapping({**values, "J_psi": 0.0011})
    assert p.J_roll == 0.0011 and p.J_Wd == 0.0
