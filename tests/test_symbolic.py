"""The derivation step by step against our transcription of the seed, the errata, printing.

Every equation the seed prints legibly is transcribed in ``geeros.model.seed``; each one
must equal the derivation symbolically (after K_t = K_b = K and Q = 0, the seed's model).
The comparison itself is tested on perturbed expressions, so that a wrong sign in a
transcription or in the derivation cannot pass.
"""

from __future__ import annotations

import re

import pytest
import sympy as sp

from geeros.linear import linearize
from geeros.model import printing, seed
from geeros.model import symbolic as s
from geeros.params import preset


@pytest.fixture(scope="module")
def dv() -> s.Derivation:
    return s.derive()  # about 6 s, cached per process


COMPARABLE = [k for k, e in seed.transcriptions().items()
              if (e.relations or e.terms) and k not in (60, 61, 62)]  # fmt: skip


def test_every_number_is_derived_and_transcribed(dv: s.Derivation) -> None:
    assert sorted(dv.equations) == list(range(1, 63))
    assert sorted(seed.transcriptions()) == list(range(1, 63))


@pytest.mark.parametrize("number", COMPARABLE)
def test_step_equals_the_seed(dv: s.Derivation, number: int) -> None:
    cmp = seed.compare(number, dv)
    assert cmp.matches, dict(zip(cmp.checked, map(str, cmp.residuals), strict=True))


def test_the_legible_steps_cover_the_brief() -> None:
    # (1)-(15), (17), (19), (21), (22), (23)-(25), (26)-(37), (41)-(43), (47)-(49) must be
    # compared in full; (39) at least by its legible coefficients.
    full = [*range(1, 16), 17, 19, 21, 22, *range(23, 38), 41, 42, 43, 47, 48, 49]
    tr = seed.transcriptions()
    assert all(tr[k].relations for k in full)
    assert tr[39].terms and tr[40].legibility == "missing"


def test_seed_linear_coefficients_to_1e4(dv: s.Derivation) -> None:
    # Eqs. (60)-(62): the seed prints 10 digits but rounds at ~6e-5 relative.
    diffs = seed.linear_differences(dv)
    assert len(diffs) == 8
    worst = max(abs(rel) for *_, rel in diffs)
    assert worst < 1e-4
    assert worst > 1e-5  # the seed's rounding is real, not ours: it is documented as ~6e-5


# --- The comparison function must fail on a wrong step ------------------------------------


def test_residual_detects_a_flipped_sign(dv: s.Derivation) -> None:
    ((_, rhs),) = seed.transcriptions()[53].relations
    # Flip the sign of the gravity term of the printed (53): M a R J_m g n^2 R_m sin(theta).
    g_term = 8 * s.M * s.a * s.R * s.J_m * s.g * s.n**2 * s.R_m * sp.sin(s.theta)
    g_term = g_term / (32 * seed._den53() * s.R_m)
    wrong = rhs - 2 * g_term
    res = seed.residual(dv.rhs(53), wrong)
    assert res != 0
    assert sp.simplify(res - 2 * g_term) == 0  # and the residual is exactly that term


def test_compare_relations_detects_errors_in_each_form(dv: s.Derivation) -> None:
    # A flipped sign in an "= 0" equation (38), in a definition (17) and in a left side.
    ((e38, _),) = seed.transcriptions()[38].relations
    wrong38 = e38 + 2 * s.d * s.D(s.theta)  # the sign defect of (38)
    assert not seed.compare_relations(dv.equations[38].relations, ((wrong38, 0),)).matches
    ((l17, r17),) = seed.transcriptions()[17].relations
    flipped = r17.subs(s.m, -s.m)
    assert not seed.compare_relations(dv.equations[17].relations, ((l17, flipped),)).matches
    assert not seed.compare_relations(dv.equations[17].relations, ((s.T2_s, r17),)).matches
    # A relation missing from a two-relation equation (3).
    assert not seed.compare_relations(dv.equations[3].relations,
                                      seed.transcriptions()[3].relations[:1]).matches  # fmt: skip


def test_residual_knows_trigonometric_identities() -> None:
    th = s.theta
    assert seed.residual(sp.sin(2 * th) * s.M, 2 * sp.sin(th) * sp.cos(th) * s.M) == 0
    assert seed.residual(sp.sin(th) ** 3, sp.sin(th) * (1 - sp.cos(th) ** 2)) == 0
    assert seed.residual(1 / (1 - sp.cos(th) ** 2), 1 / sp.sin(th) ** 2) == 0
    assert seed.residual(sp.sin(th) ** 2, sp.cos(th) ** 2) != 0


def test_residual_substitutes_the_seed_motor_constant() -> None:
    # The derivation's K_t, K_b are the seed's K; Q is zero in the seed.
    assert seed.residual(s.K_t * s.K_b + s.Q_theta, s.K**2) == 0


# --- The defects ---------------------------------------------------------------------------


def test_defect_records_are_well_formed(dv: s.Derivation) -> None:
    defects = seed.defects()
    assert len({(d.numbers, d.kind, d.printed) for d in defects}) == len(defects)
    for d in defects:
        assert d.kind in seed.KINDS
        assert all(k in dv.equations for k in d.numbers)
        assert d.printed and d.correction and d.explanation
    kinds = {d.kind for d in defects}
    assert kinds == set(seed.KINDS)  # every kind of defect occurs in this seed


@pytest.mark.parametrize(
    "defect",
    [d for d in seed.defects() if d.literal is not None],
    ids=lambda d: f"{d.location}-{d.kind}",
)
def test_literal_form_differs_correction_equals(dv: s.Derivation, defect: seed.Defect) -> None:
    assert not seed.compare_literal(defect, dv).matches
    assert seed.compare(defect.numbers[0], dv).matches


def test_the_brief_s_defects_are_listed() -> None:
    found = {(d.numbers, d.kind) for d in seed.defects()}
    expected = [
        ((38,), "wrong symbol"),
        ((44,), "wrong symbol"),
        ((46,), "wrong symbol"),  # J_w / f_w
        ((16,), "garbled"),
        ((19,), "garbled"),
        ((50,), "garbled"),
        ((39,), "cut off"),
        ((40,), "cut off"),
        ((38,), "sign"),
        ((44,), "sign"),
        ((57, 58, 59), "missing"),
        ((60, 61, 62), "linearisation"),
        ((60, 61, 62), "inconsistent"),
    ]
    assert all(e in found for e in expected), [e for e in expected if e not in found]
    variable_list = [d for d in seed.defects() if d.location == "variable list"]
    assert {"$J_{\\rm W}$", "$J_{\\rm A}$"} <= {d.printed.split(":")[0] for d in variable_list}


def test_every_incomplete_equation_has_a_defect() -> None:
    documented = {k for d in seed.defects() for k in d.numbers}
    for k, e in seed.transcriptions().items():
        if e.legibility != "legible":
            assert k in documented, k


def test_f_w_misprint_is_invisible_in_eq56() -> None:
    # Why the J_w-for-f_w misprint does not change the seed's numbers: f_w = 0 in (56).
    values = dict(seed.transcriptions()[56].relations)
    assert values[s.f_w].is_zero


# --- The errata ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def errata(dv: s.Derivation) -> str:
    return printing.errata_markdown(dv)


def test_errata_is_not_stale(errata: str) -> None:
    # Regenerate with: python -m geeros.model.printing
    assert printing.ERRATA_PATH.read_text(encoding="utf-8") == errata


def test_errata_lists_every_defect(errata: str) -> None:
    headings = re.findall(r"^### (\d+)\. (.+): (.+)$", errata, flags=re.M)
    defects = seed.defects()
    assert len(headings) == len(defects)
    for (_, _, kind), d in zip(headings, defects, strict=True):
        assert kind == d.kind
    assert "DIFFER" not in errata  # every check in the errata came out as stated


def test_errata_theta_column_equals_the_kernels_jacobian(dv: s.Derivation, errata: str) -> None:
    # The symbolic column dropped by (60)-(62) vs the generated kernels' exact Jacobian.
    terms, eig = printing.dropped_theta_terms(dv)
    lin = linearize(preset("document"))
    th = lin.index("theta")
    for (name, _, value), row in zip(terms, ("v_m", "omega", "xi"), strict=True):
        assert value == pytest.approx(lin.A[lin.index(row), th], rel=1e-12, abs=1e-12), name
        if value != 0:
            assert f"{value:.10g}" in errata
    assert terms[0][2] > 0 and terms[1][2] > 0  # tilting forward accelerates forward
    assert eig["jacobian"][0].real == pytest.approx(6.8144, abs=1e-4)
    assert max(eig["seed"].real) < 1e-9  # the seed's model shows no instability
    assert "+6.8144" in errata


# --- Printing ------------------------------------------------------------------------------


def test_text_latex_markdown_forms(dv: s.Derivation) -> None:
    eq = dv.equations[47]
    text = printing.render_equation(eq, "text")
    assert text.splitlines() == ["(47) Mean wheel angle rate", "     theta_m' = v_m/R"]
    latex = printing.render_equation(eq, "latex")
    assert "\\begin{equation}" in latex and "\\tag{47}" in latex
    assert "\\dot{\\theta}_{m} = \\frac{v_{m}}{R}" in latex
    md = printing.render_equation(eq, "markdown")
    assert md.startswith("**(47)**") and md.endswith("\\tag{47}$$")
    with pytest.raises(ValueError, match="unknown format"):
        printing.render_equation(eq, "html")  # type: ignore[arg-type]


def test_second_derivatives_and_multiple_relations(dv: s.Derivation) -> None:
    assert "theta'' " in printing.render_equation(dv.equations[23], "text") + " "
    assert "\\ddot{\\theta}" in printing.render_equation(dv.equations[23], "latex")
    latex3 = printing.render_equation(dv.equations[3], "markdown")
    assert "\\begin{gathered}" in latex3 and latex3.count(" = ") == 2


def test_whole_derivation_prints_in_order(dv: s.Derivation) -> None:
    text = printing.render_derivation(dv, "text")
    numbers = [int(k) for k in re.findall(r"^\((\d+)\) ", text, flags=re.M)]
    assert numbers == list(range(1, 63))


def test_latex_braces_balance(dv: s.Derivation) -> None:
    for k in (17, 22, 25, 46, 53, 56):
        latex = printing.render_equation(dv.equations[k], "latex")
        assert latex.count("{") == latex.count("}"), k
        assert latex.count("\\left") == latex.count("\\right"), k


def test_seed_notation_replaces_the_split_motor_constant(dv: s.Derivation) -> None:
    ours = printing.render_equation(dv.equations[31], "text")
    theirs = printing.render_equation(dv.equations[31], "text", seed_notation=True)
    assert "K_t" in ours and "K_b" in ours
    assert "K_t" not in theirs and "K**2" in theirs


def test_printed_floats_keep_ten_digits(dv: s.Derivation) -> None:
    text = printing.render_equation(dv.equations[60], "text", seed_notation=True)
    printed = re.findall(r"\d+\.\d+", text)  # magnitudes; signs are separate tokens
    expected = sorted(abs(e[3]) for e in seed.linear_differences(dv)[:3])
    # Rounded to 10 significant digits: agreement to 1e-9 relative, and no more digits.
    assert sorted(map(float, printed)) == pytest.approx(expected, rel=1e-9)
    assert all(len(c.replace(".", "").lstrip("0")) <= 10 for c in printed)
