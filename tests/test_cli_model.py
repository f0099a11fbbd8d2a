"""``geeros model`` and ``geeros linearize`` through the command line."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from geeros.cli import main
from geeros.errors import RigidBodyWarning
from geeros.i18n import set_language
from geeros.model.seed import SEED_LINEAR


@pytest.fixture(autouse=True)
def english() -> Iterator[None]:
    set_language("en")
    yield
    set_language(None)  # --lang fr in a test must not leak into the next one


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


# --- geeros linearize ----------------------------------------------------------------------


def test_linearize_seed_style_prints_eqs_60_62(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "linearize", "--seed-style")
    assert code == 0
    for number, (eq, row) in zip((60, 61, 62), SEED_LINEAR.items(), strict=True):
        line = next(ln for ln in out.splitlines() if ln.rstrip().endswith(f"({number})"))
        assert f"d/dt {eq[1:-3]}" in line
        for name, printed in row.items():
            found = re.search(rf"(?:([-+]) ?)?(\d+\.\d+) {name}\b", line)
            assert found, (number, name)
            value = float(found.group(2)) * (-1 if found.group(1) == "-" else 1)
            assert value == pytest.approx(printed, rel=1e-4), (number, name)  # seed rounding


def test_linearize_prints_A_B_and_the_unstable_eigenvalue(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run(capsys, "linearize")
    assert code == 0
    assert "A =" in out and "B =" in out and "V_RD" in out and "dtheta/dt" in out
    eig_line = next(ln for ln in out.splitlines() if ln.startswith("eigenvalues"))
    values = [float(v) for v in re.findall(r"[-+]?\d+\.\d+", eig_line)]
    assert max(values) == pytest.approx(6.81, abs=0.01)
    assert "controllability rank (inputs V_RD, V_RG): 6 of 8" in out
    assert "observability rank" in out
    for tf in ("V_x -> theta", "V_x -> v_m", "V_psi -> xi"):
        assert tf in out


def test_linearize_json_shape(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "linearize", "--format", "json", "--set", "W=0.14")
    assert code == 0
    doc = json.loads(out)
    assert set(doc) == {"states", "inputs", "A", "B", "eigenvalues", "params"}
    assert doc["states"] == ["x_m", "y_m", "psi", "theta_m", "theta", "v_m", "omega", "xi"]
    assert doc["inputs"] == ["V_RD", "V_RG"]
    assert np.array(doc["A"]).shape == (8, 8) and np.array(doc["B"]).shape == (8, 2)
    assert all(len(e) == 2 for e in doc["eigenvalues"])
    assert doc["eigenvalues"][0][0] > 6 and doc["params"]["W"] == 0.14
    eig = np.linalg.eigvals(np.array(doc["A"]))
    assert max(eig.real) == pytest.approx(doc["eigenvalues"][0][0], rel=1e-12)


def test_linearize_seed_style_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "linearize", "--seed-style", "--format", "json")
    doc = json.loads(out)
    assert code == 0 and doc["states"] == ["v_m", "omega", "xi"]
    assert doc["inputs"] == ["V_x", "V_psi"]
    assert doc["A"][0][0] == pytest.approx(SEED_LINEAR["dv_m/dt"]["v_m"], rel=1e-4)
    assert doc["B"][2][1] == pytest.approx(SEED_LINEAR["dxi/dt"]["V_psi"], rel=1e-4)


def test_linearize_via_subprocess() -> None:
    # The installed entry point path: python -m geeros.
    env = {**os.environ, "GEEROS_LANG": "en"}
    out = subprocess.run([sys.executable, "-m", "geeros", "linearize", "--format", "json"],
                         capture_output=True, text=True, timeout=120, env=env)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["eigenvalues"][0][0] == pytest.approx(6.814, abs=1e-3)
    bad = subprocess.run([sys.executable, "-m", "geeros", "linearize", "--set", "M=-1"],
                         capture_output=True, text=True, timeout=120, env=env)  # fmt: skip
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "M = -1.0" in bad.stderr


# --- geeros model eval ---------------------------------------------------------------------


def test_eval_json_shape_and_values(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "model", "eval", "--state", "theta=0.1", "omega=0.5",
                       "--input", "V_x=1", "--format", "json")  # fmt: skip
    assert code == 0
    doc = json.loads(out)
    assert {"states", "derivative"} <= set(doc)
    assert doc["states"]["theta"] == 0.1 and doc["states"]["x_m"] == 0.0
    assert list(doc["derivative"]) == [f"d{s}/dt" for s in doc["states"]]
    assert doc["inputs"] == {"V_RD": 1.0, "V_RG": 1.0}  # eq. 43 with V_psi = 0
    from geeros.model.numeric import GeerosModel
    from geeros.params import preset

    x = np.array(list(doc["states"].values()))
    expected = GeerosModel(preset()).f(0.0, x, np.array([1.0, 1.0]))
    assert list(doc["derivative"].values()) == pytest.approx(expected, rel=1e-15)
    assert doc["derivative"]["dtheta/dt"] == 0.5  # eq. 48


def test_eval_text(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "model", "eval", "--state", "v_m=0.2", "--input", "V_RD=2",
                       "V_RG=1", "--preset", "manual")  # fmt: skip
    assert code == 0 and "'manual'" in out and "dv_m/dt" in out and "V_RD = 2 V" in out


def test_eval_inductance_variant(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "model", "eval", "--variant", "inductance", "--state",
                       "i_RD=0.5", "--format", "json")  # fmt: skip
    assert code == 0 and "di_RD/dt" in json.loads(out)["derivative"]


def test_eval_exact_by_default_and_seed_on_request(capsys: pytest.CaptureFixture[str]) -> None:
    # Issue 7's point (lossless drive): the seed's yaw acceleration is 0 where the exact
    # model's is -0.674 rad/s^2 (tests/test_exact.py derives both).
    argv = ["model", "eval", "--state", "theta=0.4", "v_m=0.5", "xi=2", "--set", "K=0",
            "d=0", "--format", "json"]  # fmt: skip
    code, out, _ = run(capsys, *argv)
    assert code == 0
    assert json.loads(out)["derivative"]["dxi/dt"] == pytest.approx(-0.674, abs=5e-4)
    code, out, _ = run(capsys, *argv, "--equations", "seed")
    assert code == 0 and json.loads(out)["derivative"]["dxi/dt"] == 0.0
    code, out, _ = run(capsys, "model", "eval", "--equations", "seed")
    assert code == 0 and "seed equations" in out


def test_linearize_names_the_equations(capsys: pytest.CaptureFixture[str]) -> None:
    # About the upright rest both sets have the same Jacobian (the dropped terms are
    # products of rates): same unstable mode, +6.81 rad/s.
    for eq in ("exact", "seed"):
        code, out, _ = run(capsys, "linearize", "--equations", eq)
        assert code == 0 and f"{eq} equations" in out and "+6.81" in out


def test_rigid_body_warning_on_stderr(capsys: pytest.CaptureFixture[str]) -> None:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.filterwarnings("always", category=RigidBodyWarning)
        code, _, err = run(capsys, "linearize", "--preset", "document")
        assert code == 0 and "geeros: warning: the body's inertias break" in err
        code, _, err = run(capsys, "linearize", "--preset", "rigid")
        assert code == 0 and "warning" not in err


# --- geeros model equations / errata -------------------------------------------------------


def test_equations_one_number_each_format(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "model", "equations", "--eq", "47")
    assert code == 0 and out.startswith("(47) ") and "theta_m' = v_m/R" in out
    code, out, _ = run(capsys, "model", "equations", "--eq", "47", "--format", "latex")
    assert code == 0 and "\\tag{47}" in out
    code, out, _ = run(capsys, "model", "equations", "--eq", "21", "--eq", "47",
                       "--format", "markdown")  # fmt: skip
    assert code == 0 and out.index("**(21)**") < out.index("**(47)**")


def test_equations_all(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "model", "equations", "--seed-notation")
    numbers = [int(k) for k in re.findall(r"^\((\d+)\) ", out, flags=re.M)]
    assert code == 0 and numbers == list(range(1, 63))
    formulas = [ln for ln in out.splitlines() if ln.startswith("     ")]
    assert not any("K_t" in ln or "K_b" in ln or "Q_theta" in ln for ln in formulas)


def test_errata_lists_the_defects(capsys: pytest.CaptureFixture[str]) -> None:
    from geeros.model.seed import defects

    code, out, _ = run(capsys, "model", "errata")
    assert code == 0 and out.startswith("# Errata")
    assert len(re.findall(r"^### \d+\. ", out, flags=re.M)) == len(defects())
    for kind in ("wrong symbol", "sign", "cut off", "linearisation"):
        assert f": {kind}\n" in out


def test_errata_write_and_check(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    target = tmp_path / "errata.md"
    code, out, _ = run(capsys, "model", "errata", "--write", str(target))
    assert code == 0 and "wrote" in out
    assert [p.name for p in tmp_path.iterdir()] == ["errata.md"]  # no temporary file left
    code, _, _ = run(capsys, "model", "errata", "--check", str(target))
    assert code == 0
    target.write_text(target.read_text(encoding="utf-8") + "edited\n", encoding="utf-8")
    code, _, err = run(capsys, "model", "errata", "--check", str(target))
    assert code == 1 and "stale" in err


def test_errata_write_to_a_missing_directory(capsys: pytest.CaptureFixture[str],
                                             tmp_path: Path) -> None:  # fmt: skip
    code, _, err = run(capsys, "model", "errata", "--write", str(tmp_path / "no" / "e.md"))
    assert code == 2 and "cannot write" in err and "Traceback" not in err
    assert not (tmp_path / "no").exists()


# --- Bad input: exit code 2, a clear message, no traceback ---------------------------------


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["model", "eval", "--state", "tilt=0.1"], "unknown state 'tilt'; known: x_m"),
        (["model", "eval", "--state", "theta"], "--state expects NAME=VALUE"),
        (["model", "eval", "--state", "theta=abc"], "'abc' is not a finite number"),
        (["model", "eval", "--state", "theta=nan"], "'nan' is not a finite number"),
        (["model", "eval", "--state", "theta=1", "theta=2"], "given twice"),
        (["model", "eval", "--input", "V_x=1", "V_RD=1"], "not both"),
        (["model", "eval", "--input", "V=1"], "unknown input 'V'"),
        (["model", "eval", "--set", "Mass=1"], "unknown parameter 'Mass'"),
        (["model", "eval", "--set", "M=-1"], "M = -1.0 is outside its allowed range [0.001, 50]"),
        (["linearize", "--set", "W=nan"], "W = nan is outside its allowed range [0.001, 2]"),
        (["linearize", "--set", "J_W=6e-5"], "J_W = 6e-05 exceeds m R^2"),
        (["linearize", "--params", "/nonexistent/p.toml"], "does not exist"),
        (["model", "equations", "--eq", "99"], "no equation 99"),
        (["model", "equations", "--eq", "x"], "invalid int value: 'x'"),
        (["model", "equations", "--format", "pdf"], "invalid choice: 'pdf'"),
        (["linearize", "--format", "yaml"], "invalid choice: 'yaml'"),
        (["model", "eval", "--format", "xml"], "invalid choice: 'xml'"),
        (["linearize", "--preset", "robot"], "invalid choice: 'robot'"),
        (
            ["linearize", "--equations", "lagrange"],
            "invalid choice: 'lagrange' (choose from 'exact', 'seed')",
        ),
        (["model", "eval", "--equations", "kane"], "(choose from 'exact', 'seed')"),
        (
            ["model", "eval", "--set", "J_roll=-1"],
            "J_roll = -1.0 is outside its allowed range [1e-08, 1]",
        ),
        (["linearize", "--set", "J_Wd=nan"], "J_Wd = nan is outside its allowed range [0, 0.01]"),
        (["model"], "usage: geeros model"),
    ],
)
def test_bad_input_exits_2(capsys: pytest.CaptureFixture[str], argv: list[str],
                           message: str) -> None:  # fmt: skip
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse usage errors
        code = int(exc.code or 0)
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert "Traceback" not in err


# --- Help and French -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv",
    [["model", "--help"], ["model", "equations", "--help"], ["model", "errata", "--help"],
     ["model", "eval", "--help"], ["linearize", "--help"]],
)  # fmt: skip
def test_help_everywhere(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: geeros") and "show this help and exit" in out


def test_french_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--lang", "fr", "linearize", "--help"])
    out = capsys.readouterr().out
    assert "Linéarise le modèle autour de l'équilibre vertical" in out
    assert "afficher cette aide et quitter" in out and "jeu de paramètres" in out
    with pytest.raises(SystemExit):
        main(["--lang", "fr", "model", "eval", "--help"])
    assert "valeurs d'état" in capsys.readouterr().out


def test_french_messages(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "--lang", "fr", "model", "eval", "--state", "tilt=1")
    assert code == 2 and "erreur" in err and "nom d'état inconnu 'tilt'" in err
    code, out, _ = run(capsys, "--lang", "fr", "linearize", "--seed-style")
    assert code == 0 and "theta = 0 n'est pas une linéarisation" in out
    code, out, _ = run(capsys, "--lang", "fr", "linearize")
    assert code == 0 and "valeurs propres (rad/s)" in out and "rang de commandabilité" in out
