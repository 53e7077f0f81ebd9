"""The roll stack (beam bending plus flattening): against an independent QP
solver, the jack-force trend, and the flattening formula."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from binlin import ProblemError
from binlin.contact.beam import RollStack, flattening_compliance


def test_W_is_symmetric_positive_definite_but_not_diagonally_peaked():
    stack = RollStack(zones=30)
    W = stack.influence()
    np.testing.assert_allclose(W, W.T, rtol=1e-14)  # reciprocal theorem
    assert np.linalg.eigvalsh(W).min() > 0
    bending = stack.parts()["wr"] + stack.parts()["bur"]
    assert np.argmax(bending[:, 0]) != 0  # the beam part peaks mid-barrel


@pytest.mark.parametrize("zones, jack", [(40, 0.0), (40, 2e6), (12, 3.5e6)])
def test_matches_an_independent_qp_solver(zones, jack):
    qpsolvers = pytest.importorskip("qpsolvers")
    stack = RollStack(zones=zones)
    r = stack.solve(jack)
    assert r.success
    W, v = stack.influence(), stack.separation()
    F = stack.rolling_force - 2 * jack
    # the MLCP is the optimality condition of min 1/2 f'Wf + v'f, f >= 0, sum f = F;
    # scale forces to O(1) for the interior-point solver
    s = F / zones
    f = qpsolvers.solve_qp(
        sp.csc_matrix(W * s * s),
        v * s,
        A=sp.csc_matrix(np.ones((1, zones))),
        b=np.array([F / s]),
        lb=np.zeros(zones),
        solver="clarabel",
        tol_gap_abs=1e-12,
        tol_gap_rel=1e-12,
        tol_feas=1e-12,
    )
    np.testing.assert_allclose(r.force, f * s, atol=1e-5 * F / zones)


def test_contact_is_lost_at_the_ends_as_the_jack_force_grows():
    stack = RollStack(zones=40)
    counts = [int(stack.solve(J).in_contact.sum()) for J in np.linspace(0, 4.5e6, 6)]
    assert counts[0] == 40 and counts[-1] < 20
    assert all(b <= a for a, b in zip(counts[:-1], counts[1:], strict=True))
    r = stack.solve(4.5e6)
    assert not r.in_contact[0] and not r.in_contact[-1] and r.in_contact[20]


def test_flattening_compliance_is_the_derivative_of_the_two_cylinder_approach():
    # Johnson (1985) sec. 5.6: each cylinder's approach to the contact,
    # q (1 - nu^2) / (pi E) (2 ln(4 R_i / b) - 1), b the Hertz half-width
    R1, R2, E, nu, q0 = 0.2, 0.6, 2.1e11, 0.3, 5e6
    E_star = E / (2 * (1 - nu**2))

    def delta(q):
        b = np.sqrt(4 * q * (R1 * R2 / (R1 + R2)) / (np.pi * E_star))
        return sum(q * (1 - nu**2) / (np.pi * E) * (2 * np.log(4 * R / b) - 1) for R in (R1, R2))

    h = 1e-4 * q0
    numeric = (delta(q0 + h) - delta(q0 - h)) / (2 * h)
    assert flattening_compliance(R1, R2, E_star, q0) == pytest.approx(numeric, rel=1e-7)


def test_bad_stack_and_jack_force():
    with pytest.raises(ProblemError):
        RollStack(strip_width=2.0)
    with pytest.raises(ProblemError):
        RollStack(wr_span=1.0)
    with pytest.raises(ProblemError):
        RollStack(zones=1)
    with pytest.raises(ProblemError, match="jack_force"):
        RollStack().solve(6e6)
    for kwargs, match in (
        ({"barrel_length": "long"}, "barrel_length: must be a positive number"),
        ({"bur_span": np.nan}, "bur_span: must be finite"),
        ({"crown": np.inf}, "crown: must be finite"),
        ({"nu": 0.7}, "nu: Poisson's ratio must lie in"),
    ):
        with pytest.raises(ProblemError, match=match):
            RollStack(**kwargs)
    with pytest.raises(ProblemError, match="jack_force: must be a number"):
        RollStack().solve("strong")
    # the flattening formula's line load is the stack's rolling_force per length
    with pytest.raises(ProblemError, match="rolling_force: 1e[+]15 N over 1.6 m is the line load"):
        RollStack(rolling_force=1e15).solve(0.0)


def test_roll_stack_keeps_the_numbers_it_checked():
    # "1e7" passes positive() as a number, as everywhere in binlin; it is then
    # held as one (it used to stay a string and break solve())
    stack = RollStack(rolling_force="1e7", zones=np.int64(40), crown="0", nu="0.3")
    assert stack.rolling_force == 1e7 and isinstance(stack.rolling_force, float)
    assert stack.zones == 40 and type(stack.zones) is int
    assert stack.crown == 0.0 and stack.nu == 0.3
    ref = RollStack(zones=40).solve(0.5e6)
    res = stack.solve("5e5")
    assert res.success
    np.testing.assert_array_equal(res.in_contact, ref.in_contact)


@pytest.mark.parametrize("zones", [1, 10.0, True, "80"])
def test_roll_stack_needs_an_integer_number_of_zones(zones):
    with pytest.raises(ProblemError, match="zones: the number of zones must be an integer"):
        RollStack(zones=zones)
