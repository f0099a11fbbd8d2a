"""Linear models: the seed's eqs. (60)-(62), the true Jacobian, ranks, transfer functions."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from geeros.errors import GeerosInputError
from geeros.linear import MEASURED, linearize, seed_linearization
from geeros.model.seed import SEED_LINEAR
from geeros.params import preset


@pytest.fixture(scope="module")
def lin():  # type: ignore[no-untyped-def]
    return linearize(preset("document"))


def test_seed_coefficients_within_1e4() -> None:
    # Eqs. (60)-(62) as printed. The seed's own rounding is about 6e-5 relative (see
    # docs/errata.md), so 1e-4 is the tightest honest tolerance.
    coeffs = seed_linearization(preset("document")).coefficients()
    assert set(coeffs) == set(SEED_LINEAR)
    for eq, row in SEED_LINEAR.items():
        assert set(coeffs[eq]) == set(row), eq  # no other nonzero term
        for name, printed in row.items():
            assert coeffs[eq][name] == pytest.approx(printed, rel=1e-4), (eq, name)


def test_seed_form_is_the_jacobian_without_theta(lin) -> None:  # type: ignore[no-untyped-def]
    # At theta = 0 the remaining terms are linear, so (60)-(62) are the Jacobian's
    # (v_m, omega, xi) block exactly; what the seed drops is the theta column.
    sl = seed_linearization(preset("document"))
    idx = [lin.index(s) for s in ("v_m", "omega", "xi")]
    np.testing.assert_array_equal(sl.A, lin.A[np.ix_(idx, idx)])
    np.testing.assert_allclose(sl.B, (lin.B @ [[1, 1], [1, -1]])[idx], rtol=0, atol=0)
    theta_col = lin.A[idx, lin.index("theta")]
    assert theta_col[0] > 0 and theta_col[1] > 0 and theta_col[2] == 0


def test_unstable_eigenvalue(lin) -> None:  # type: ignore[no-untyped-def]
    # The upright robot is unstable: one real eigenvalue near +6.81 rad/s (default preset).
    ev = lin.eigenvalues
    assert ev[0].imag == 0 and ev[0].real == pytest.approx(6.814, abs=5e-3)
    assert np.sum(ev.real > 1e-9) == 1
    # The seed's model has no unstable eigenvalue: it lost the gravity terms.
    assert np.max(np.linalg.eigvals(seed_linearization(preset()).A).real) < 1e-9


def test_gravity_causes_the_instability() -> None:
    # With g = 0 the Jacobian loses the theta column and the instability with it.
    ev = linearize(preset().with_overrides({"g": 0.0})).eigenvalues
    assert np.max(ev.real) < 1e-9


def test_state_space_objects_are_labelled(lin) -> None:  # type: ignore[no-untyped-def]
    assert lin.ss.state_labels == list(lin.states)
    assert lin.ss.input_labels == ["V_RD", "V_RG"]
    assert lin.ss_vx_vpsi.input_labels == ["V_x", "V_psi"]
    np.testing.assert_array_equal(lin.ss.A, lin.A)
    # Eq. (43): V_RD = V_x + V_psi, V_RG = V_x - V_psi.
    np.testing.assert_allclose(lin.ss_vx_vpsi.B, lin.B @ [[1, 1], [1, -1]], rtol=1e-15)


def test_controllability_rank(lin) -> None:  # type: ignore[no-untyped-def]
    # 8 states, rank 6: x_m - R theta_m (both integrate v_m, eqs. 4, 47) and y_m (its
    # rate v_m sin(psi) has no first-order term) cannot be steered.
    assert lin.controllability_rank() == 6
    p = preset()
    uncontrollable = np.zeros((2, 8))
    uncontrollable[0, [lin.index("x_m"), lin.index("theta_m")]] = [1.0, -p.R]
    uncontrollable[1, lin.index("y_m")] = 1.0
    for w in uncontrollable:  # left null vectors of [A, B]
        assert np.max(np.abs(w @ np.hstack([lin.A, lin.B]))) < 1e-12
    # The balance block (theta, v_m, omega) from V_x and the yaw block (xi) from V_psi are
    # controllable on their own.
    assert lin.controllability_rank(("theta", "v_m", "omega")) == 3
    assert np.linalg.matrix_rank(ct.ctrb(*_block(lin, ("xi",), "V_psi")[:2])) == 1


def test_observability_rank(lin) -> None:  # type: ignore[no-untyped-def]
    # Measuring the encoders (theta_m, psi) and the IMU (theta, omega): the absolute
    # position x_m, y_m is unobservable (A e = 0 and C e = 0), the rest is observable.
    assert MEASURED == ("theta_m", "psi", "theta", "omega")
    assert lin.observability_rank() == 6
    assert lin.observability_rank(("theta_m", "psi", "theta", "omega", "x_m", "y_m")) == 8


def _block(lin, states, inp):  # type: ignore[no-untyped-def]
    sub = lin.subsystem(states, (inp,))
    return sub.A, sub.B


@pytest.mark.parametrize(
    ("inp", "out", "block"),
    [("V_x", "theta", ("theta", "v_m", "omega")), ("V_x", "v_m", ("theta", "v_m", "omega")),
     ("V_psi", "xi", ("xi",))],
)  # fmt: skip
def test_transfer_functions_match_the_state_space(lin, inp, out, block) -> None:  # type: ignore[no-untyped-def]
    tf = lin.transfer_function(inp, out)
    # Poles: the eigenvalues of the decoupled block (minimal realisation).
    A_b, _ = _block(lin, block, inp)
    np.testing.assert_allclose(np.sort_complex(ct.poles(tf)),
                               np.sort_complex(np.linalg.eigvals(A_b)), rtol=1e-9)  # fmt: skip
    # Frequency response: C (sI - A)^-1 B of the full 8-state model at a few s.
    k_in = list(lin.ss_vx_vpsi.input_labels).index(inp)
    B = lin.ss_vx_vpsi.B[:, k_in]
    C = np.eye(8)[lin.index(out)]
    for s in (1j, 2.0 + 3.0j, 0.5, 20j):
        direct = C @ np.linalg.solve(s * np.eye(8) - lin.A, B)
        assert complex(tf(s)) == pytest.approx(direct, rel=1e-9)


def test_dc_gains(lin) -> None:  # type: ignore[no-untyped-def]
    # Yaw: first order, DC gain B/(-A) of eq. (62); theta: a zero at s = 0 (a steady
    # voltage cannot hold a tilt); v_m: -C A^-1 B of the balance block.
    tf_xi = lin.transfer_function("V_psi", "xi")
    a, b = lin.A[7, 7], (lin.B @ [[1, 1], [1, -1]])[7, 1]
    assert tf_xi.dcgain() == pytest.approx(-b / a, rel=1e-12)
    assert lin.transfer_function("V_x", "theta").dcgain() == pytest.approx(0.0, abs=1e-12)
    A_b, B_b = _block(lin, ("theta", "v_m", "omega"), "V_x")
    expected = -(np.linalg.solve(A_b, B_b))[1, 0]
    assert lin.transfer_function("V_x", "v_m").dcgain() == pytest.approx(expected, rel=1e-9)


def test_other_presets_and_variants() -> None:
    # The instability is robust across the shipped parameter sets; the inductance variant
    # adds two fast electrical poles (about -R_m/L = -1000 rad/s) and keeps the rest.
    for name in ("program", "manual"):
        ev = linearize(preset(name)).eigenvalues
        assert 6.0 < ev[0].real < 7.5 and np.sum(ev.real > 1e-9) == 1
    ind = linearize(preset(), variant="inductance")
    assert ind.A.shape == (10, 10)
    assert ind.eigenvalues[0].real == pytest.approx(6.814, abs=5e-3)
    assert np.min(ind.eigenvalues.real) < -500


def test_non_equilibrium_refused() -> None:
    x0 = np.zeros(8)
    x0[4] = 0.1  # tilted at rest: not an equilibrium
    with pytest.raises(GeerosInputError, match="not an equilibrium"):
        linearize(preset(), x0=x0)
