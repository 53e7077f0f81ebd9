"""BinarySystem: the template methods check what a subclass produces, and
the worked example of docs/new_system.md runs and verifies itself."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest

import binlin

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "01_spring_on_supports.py"


class TwoDiodes(binlin.BinarySystem):
    """Two ideal diodes in series with resistors: the smallest system."""

    branch_names = ("conducting", "blocking")
    variable_names = ("current", "reverse voltage")

    def __init__(self, source: float, zones: int = 2, wrong_type: bool = False) -> None:
        self.source = source
        self._zones = zones
        self.wrong_type = wrong_type

    @property
    def n_zones(self) -> int:
        return self._zones

    def _build_lcp(self):
        if self.wrong_type:
            return np.eye(2)
        return binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-self.source, -self.source], name="two diodes")

    def _interpret(self, solution):
        return {"currents": solution.z.copy(), "verified": solution.success}


def test_solve_builds_solves_and_interprets():
    out = TwoDiodes(3.0).solve()
    assert out["verified"]
    np.testing.assert_allclose(out["currents"], [1.0, 1.0])
    # binlin.solve accepts the system itself
    assert binlin.solve(TwoDiodes(3.0)).success


def test_to_lcp_checks_the_number_of_zones():
    with pytest.raises(
        binlin.ProblemError, match="2 complementarity rows but the system declares 3"
    ):
        TwoDiodes(1.0, zones=3).to_lcp()


def test_to_lcp_checks_the_type():
    # bad problem data of the subclass's making: a ProblemError naming the method
    with pytest.raises(
        binlin.ProblemError, match="^TwoDiodes._build_lcp: must return a binlin.LCP, got ndarray"
    ):
        TwoDiodes(1.0, wrong_type=True).to_lcp()


def test_interpret_checks_its_argument():
    with pytest.raises(binlin.ProblemError, match="expected a binlin.Solution"):
        TwoDiodes(1.0).interpret({"z": [1, 2]})
    other = binlin.solve_lcp(np.eye(3), -np.ones(3))
    with pytest.raises(binlin.ProblemError, match="does not belong"):
        TwoDiodes(1.0).interpret(dataclass_replace_problem(other))


def dataclass_replace_problem(sol):
    import dataclasses

    return dataclasses.replace(sol, problem=binlin.LCP(np.eye(2), [1.0, 1.0]))


def test_describe_branches():
    text = TwoDiodes(1.0).describe_branches()
    assert text.startswith("2 zones; branch 'conducting': reverse voltage = 0, current >= 0")


@pytest.mark.parametrize("source", [3.0, -1.0])
def test_the_default_branches_are_the_states_of_a_solution(source):
    system = TwoDiodes(source)
    branches = system.branches()
    assert [(b.name, b.state) for b in branches] == [("conducting", 0), ("blocking", -1)]
    assert system.describe_branches() == "2 zones; " + "; ".join(
        f"branch '{b.name}': {b.law}" for b in branches
    )
    sol = binlin.solve(system)
    by_state = {b.state: b.name for b in branches}
    for k in range(2):
        name = by_state[int(sol.state[k])]
        # conducting: no reverse voltage; blocking: no current
        assert (sol.w[k] if name == "conducting" else sol.z[k]) == pytest.approx(0.0, abs=1e-12)


class PlateOnSprings(binlin.BinarySystem):
    """A rigid plate on parallel elastic-perfectly-plastic springs under a
    load ``P``: a zone per spring of force ``z`` within ``[lower, upper]``
    (its yield forces), ``w`` minus its plastic stretch, and the plate's
    displacement as the equality row."""

    branch_names = ("elastic", "yielding")
    variable_names = ("spring force", "minus plastic stretch")

    def __init__(self, stiffness, lower, upper, P: float) -> None:
        self.k = np.asarray(stiffness, float)
        self.lower, self.upper, self.P = np.asarray(lower, float), np.asarray(upper, float), P

    @property
    def n_zones(self) -> int:
        return self.k.size

    def _build_lcp(self):
        n = self.k.size
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = np.diag(1.0 / self.k)
        M[:n, n] = M[n, :n] = -1.0
        return binlin.LCP(
            M,
            np.r_[np.zeros(n), self.P],
            free=[n],
            lower=np.r_[self.lower, -np.inf],
            upper=np.r_[self.upper, np.inf],
        )

    def _interpret(self, solution):
        return solution


@pytest.mark.parametrize("seed", range(4))
def test_the_default_branches_of_box_zones_are_their_three_laws(seed):
    """The default described every zone as ``w = 0, z >= 0`` or ``z = 0,
    w >= 0``, false for springs whose forces lie in ``[-r, r]``: it reads
    the bounds of the system's LCP now, and each zone of a solution obeys
    the law of the branch its state names."""
    rng = np.random.default_rng(seed)
    n = 6
    k, r = rng.uniform(1.0, 10.0, n), rng.uniform(0.5, 3.0, n)
    system = PlateOnSprings(k, -r, r, rng.uniform(0.3, 0.9) * r.sum() * rng.choice([-1, 1]))
    branches = system.branches()
    assert [(b.name, b.state) for b in branches] == [
        ("elastic", 0),
        ("yielding at the lower bound", -1),
        ("yielding at the upper bound", 1),
    ]
    assert [b.law for b in branches] == [
        "minus plastic stretch = 0, its lower bound <= spring force <= its upper bound",
        "spring force = its lower bound, minus plastic stretch >= 0",
        "spring force = its upper bound, minus plastic stretch <= 0",
    ]
    sol = system.solve()
    assert sol.success
    z, w, state = sol.z[:n], sol.w[:n], sol.state[:n]
    assert set(state.tolist()) - {0} and 0 in state  # zones on both kinds of branch
    tol = 1e-12 * r.max()
    for i in range(n):
        if state[i] == 0:
            assert abs(w[i]) <= tol and -r[i] - tol <= z[i] <= r[i] + tol
        elif state[i] == -1:
            assert z[i] == -r[i] and w[i] >= -tol
        else:
            assert z[i] == r[i] and w[i] <= tol
    assert system.describe_branches() == f"{n} zones; " + "; ".join(
        f"branch '{b.name}': {b.law}" for b in branches
    )


@pytest.mark.parametrize(
    ("lower", "upper", "expect"),
    [
        # one bound for every zone: written as its value
        (
            [-1.0, -1.0],
            [2.5, 2.5],
            [
                ("elastic", 0, "minus plastic stretch = 0, -1 <= spring force <= 2.5"),
                (
                    "yielding at the lower bound",
                    -1,
                    "spring force = -1, minus plastic stretch >= 0",
                ),
                (
                    "yielding at the upper bound",
                    1,
                    "spring force = 2.5, minus plastic stretch <= 0",
                ),
            ],
        ),
        # bounded above only: two branches, the second at the upper bound
        (
            [-np.inf, -np.inf],
            [3.0, 1.0],
            [
                ("elastic", 0, "minus plastic stretch = 0, spring force <= its upper bound"),
                ("yielding", 1, "spring force = its upper bound, minus plastic stretch <= 0"),
            ],
        ),
        # a plain zone beside a box zone: the upper branch is of the bounded ones
        (
            [0.0, 0.0],
            [np.inf, 2.0],
            [
                ("elastic", 0, "minus plastic stretch = 0, 0 <= spring force <= its upper bound"),
                ("yielding at the lower bound", -1, "spring force = 0, minus plastic stretch >= 0"),
                (
                    "yielding at the upper bound",
                    1,
                    "spring force = its upper bound (zones bounded above), "
                    "minus plastic stretch <= 0",
                ),
            ],
        ),
        # the plain LCP: the two branches of a binary zone
        (
            [0.0, 0.0],
            [np.inf, np.inf],
            [
                ("elastic", 0, "minus plastic stretch = 0, spring force >= 0"),
                ("yielding", -1, "spring force = 0, minus plastic stretch >= 0"),
            ],
        ),
    ],
)
def test_the_default_branches_say_the_bounds_of_the_zones(lower, upper, expect):
    system = PlateOnSprings([1.0, 2.0], lower, upper, 0.5)
    assert [tuple(b) for b in system.branches()] == expect


def test_abstract_methods_are_required():
    with pytest.raises(TypeError):
        binlin.BinarySystem()


def test_worked_example_runs_and_verifies(capsys):
    ns = runpy.run_path(str(EXAMPLE), run_name="__main__")
    out = capsys.readouterr().out
    assert "verified" in out
    result = ns["result"]
    assert result.solution.success
    # the independent reference of the example (enumeration of contact sets)
    np.testing.assert_allclose(result.reactions, ns["reference_reactions"], atol=1e-9)


def test_interpret_refuses_a_solution_of_another_problem():
    system = TwoDiodes(1.0)
    # the same size but another q: once read as this system's answer
    with pytest.raises(binlin.ProblemError, match=r"solution: is of another problem .*\bq\b"):
        system.interpret(binlin.solve(TwoDiodes(2.0)))
    with pytest.raises(
        binlin.ProblemError, match="solution: has 3 rows, this system's problem has 2"
    ):
        system.interpret(binlin.solve_lcp(np.eye(3), -np.ones(3)))
    # its own problem, and the same data rebuilt, are accepted
    assert system.interpret(binlin.solve(system.to_lcp()))["verified"]
    assert system.interpret(binlin.solve(TwoDiodes(1.0)))["verified"]


@pytest.mark.parametrize("zones", ["2", 2.0, True])
def test_a_zone_count_that_is_not_an_integer_is_refused(zones):
    with pytest.raises(binlin.ProblemError, match="n_zones: must be an integer"):
        TwoDiodes(1.0, zones=zones).to_lcp()


@pytest.mark.parametrize("attr", ["branch_names", "variable_names"])
@pytest.mark.parametrize("pair", [("on",), ["a", "b"], (1, 2), ("a", ""), ("a", None)])
def test_names_that_are_not_a_pair_of_strings_are_refused(attr, pair):
    system = TwoDiodes(1.0)
    setattr(system, attr, pair)
    with pytest.raises(binlin.ProblemError, match=f"TwoDiodes.{attr}: must be a pair of names"):
        system.describe_branches()


@pytest.mark.parametrize("zones", ["x", 2.0, True, None, -1])
def test_describe_branches_checks_the_zone_count(zones):
    """n_zones="x" gave "x zones; ..."; it is checked as to_lcp checks it."""
    system = TwoDiodes(1.0, zones=zones)
    with pytest.raises(binlin.ProblemError, match=r"^TwoDiodes.n_zones: must be"):
        system.describe_branches()
    with pytest.raises(binlin.ProblemError, match=r"^TwoDiodes.n_zones: must be"):
        system.to_lcp()


def test_a_sweep_refuses_options_it_does_not_have():
    with pytest.raises(binlin.ParameterError, match="method: not an option of Sweep"):
        binlin.Sweep(binlin.LCP(np.eye(2), [-1.0, 1.0]), method="lemke")


def test_a_sweep_takes_a_system_as_solve_does():
    """Sweep(system) sweeps the system's LCP (it was refused, though
    binlin.solve(system) accepts one): each step is the Solution of that LCP
    with the step's q, the same as binlin.solve of the system at that
    source."""
    system = TwoDiodes(3.0)
    sweep = binlin.Sweep(system)
    assert sweep.problem.n == 2
    for source in (3.0, 1.0, -1.0, 2.0):
        sol = sweep.solve(q=[-source, -source])
        assert sol.success
        np.testing.assert_allclose(sol.z, binlin.solve(TwoDiodes(source)).z, atol=1e-12)
    # the step at the system's own q is read back by the system
    assert system.interpret(sweep.solve(q=system.to_lcp().q))["verified"]
    with pytest.raises(
        binlin.ProblemError, match="^problem: expected a binlin.LCP or BinarySystem, got str"
    ):
        binlin.Sweep("two diodes")


class CachedDiodes(TwoDiodes):
    """TwoDiodes building its LCP once, as the circuits and trusses do."""

    def _build_lcp(self):
        if not hasattr(self, "_lcp"):
            self._lcp = super()._build_lcp()
        return self._lcp


def test_a_sweep_step_takes_a_system_sharing_the_operator():
    system = CachedDiodes(3.0)
    sweep = binlin.Sweep(system)
    sol = sweep.solve(problem=system)
    assert system.interpret(sol)["verified"]
    np.testing.assert_allclose(sol.z, [1.0, 1.0])


def test_a_sweep_step_raises_on_failure_with_throw():
    """w = -z + q has no solution z >= 0, w >= 0 for q < 0."""
    sweep = binlin.Sweep(binlin.LCP([[-1.0]], [1.0]))
    assert sweep.solve(q=[1.0], throw=True).success
    with pytest.raises(binlin.SolveError, match="^Sweep.solve failed: infeasible") as err:
        sweep.solve(q=[-1.0], throw=True)
    failed = err.value.solution
    assert failed.status is binlin.Status.INFEASIBLE and failed.problem.q[0] == -1.0
    assert sweep.previous is None  # as without throw: the failed step is no warm start
    quiet = sweep.solve(q=[-1.0])
    assert not quiet.success and quiet.status is failed.status
    assert sweep.solve(q=[2.0], throw=True).success


def test_a_sweep_step_refuses_options_it_does_not_have():
    sweep = binlin.Sweep(binlin.LCP(np.eye(2), [-1.0, 1.0]))
    # once a bare TypeError
    with pytest.raises(
        binlin.ParameterError, match="^max_iter, method: not an option of Sweep.solve"
    ):
        sweep.solve(q=[-1.0, 1.0], method="lemke", max_iter=3)
