"""Sequences of problems with one matrix: load sweeps and continuation.

A load sweep changes ``q`` (the load ``F``, the gap ``v``, a source) and keeps
``M``. Two things carry over from one step to the next:

* the branch choice: each step starts from the previous solution (the
  ``init=previous_solution`` warm start of :func:`binlin.solve`), so it needs
  one or two iterations instead of the cold start's several;
* the factorisation: the steps share one :class:`~binlin.engine.factor.FactorKernel`,
  whose factor of the active block (:mod:`binlin.engine.updating`) follows
  the few zones that change by block updates, so a step costs a few
  triangular solves and products ``M z`` rather than a new factorisation.

Every step is still verified from its own original data (the driver's final
re-solve with refinement and certificate), and a step that fails falls back
to a cold :func:`binlin.solve` (with its own fall-back to Lemke). A problem
whose equality rows are dependent (one given twice) is solved by the cold
solve at every step, since only it removes such rows
(:mod:`binlin.engine.redundant`): the answers are right, the warm start is
lost (a repeated ``q`` takes the cold solve's iterations, not 0).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..errors import ParameterError, SolveError
from ..flags import check_flag
from ..problem import as_lcp
from ..solution import Solution
from .driver import _default_max_iter, _pivot_solve, checked_options, solve
from .factor import FactorKernel
from .initial import default_state, state_from_init
from .policies import make_policy
from .threads import serial

__all__ = ["Sweep"]


class Sweep:
    """Solve a sequence of problems that share the matrix of ``problem``.

    Parameters
    ----------
    problem : LCP or BinarySystem
        The first problem of the sequence (its ``M``, equality rows and bounds
        are shared by every step); a system is taken as its ``to_lcp()``, as
        :func:`binlin.solve` takes it, and each step gives a Solution of that
        LCP with the step's ``q``.
    tol, max_iter, policy, max_stall
        As for :func:`binlin.solve`, applied to every step.

    Examples
    --------
    >>> import numpy as np, binlin
    >>> from binlin.engine.sequence import Sweep
    >>> p = binlin.LCP([[2.0, 1.0], [1.0, 2.0]], [-1.0, 1.0])
    >>> sweep = Sweep(p)
    >>> [bool(sweep.solve(q=[-1.0, s]).success) for s in (1.0, 0.0, -1.0)]
    [True, True, True]
    """

    def __init__(
        self,
        problem: Any,
        *,
        tol: float | None = None,
        max_iter: int | None = None,
        policy: str | None = None,
        max_stall: int = 3,
        **unknown: Any,
    ) -> None:
        # an LCP, or a BinarySystem as its to_lcp(): the conversion of binlin.solve
        problem = as_lcp(problem)
        if unknown:  # method= among them: a sweep is the factor kernel kept between steps
            raise ParameterError(
                f"{', '.join(sorted(unknown))}: not an option of Sweep; its options are tol, "
                "max_iter, policy and max_stall (a sweep always keeps the default kernel's "
                "factorisation between steps: for another method, call binlin.solve per step)"
            )
        # the options are checked now, as solve() checks them, rather than at a later step
        self.tol, _ = checked_options("auto", tol, max_iter, policy, max_stall)
        self.problem = problem
        self.max_iter = max_iter
        self.policy, self.max_stall = policy, int(max_stall)
        self.kernel = FactorKernel(problem)
        #: the last successful solution (the next step's warm start)
        self.previous: Solution | None = None

    def solve(
        self,
        q: Any = None,
        *,
        problem: Any = None,
        init: Any = None,
        throw: bool = False,
        **unknown: Any,
    ) -> Solution:
        """Solve the next step.

        Parameters
        ----------
        q : array_like, optional
            The step's ``q`` (the problem is ``problem.with_q(q)``).
        problem : LCP or BinarySystem, optional
            Instead of ``q``: a problem with the same operator object (a
            system: its ``to_lcp()``).
        init : optional
            Overrides the warm start (default: the previous successful
            solution, or the default first estimate for the first step).
        throw : bool
            Raise :class:`~binlin.SolveError` instead of returning an
            unsuccessful Solution, as :func:`binlin.solve` does.

        Returns
        -------
        Solution
            Verified from the step's own data, as from :func:`binlin.solve`.

        Raises
        ------
        ParameterError
            For not exactly one of ``q`` and ``problem``, or an option this
            method does not have (naming it).
        SolveError
            With ``throw=True``, if the step failed (after the fall-back to
            a cold :func:`binlin.solve`); the step's Solution is attached.
        """
        if unknown:  # the solver's options belong to the Sweep, fixed for every step
            raise ParameterError(
                f"{', '.join(sorted(unknown))}: not an option of Sweep.solve; its options are "
                "q, problem, init and throw (tol, max_iter, policy and max_stall are given "
                "to Sweep itself, for every step)"
            )
        throw = bool(check_flag(throw, "throw"))
        if (q is None) == (problem is None):
            raise ParameterError("give exactly one of q (a new right-hand side) or problem")
        p = self.problem.with_q(q) if problem is None else as_lcp(problem)
        self.kernel.rebind(p)
        start = init if init is not None else self.previous
        pol = make_policy(self.policy, self.max_stall)
        n_iter = _default_max_iter(p.n) if self.max_iter is None else int(self.max_iter)
        t0 = time.perf_counter()
        with serial():  # as binlin.solve: the first estimate's products too
            state = default_state(p) if start is None else state_from_init(p, start)
            status, z, w, state, trace, its = _pivot_solve(
                p, FactorKernel, state, self.tol, n_iter, pol, kernel=self.kernel
            )
            sol = Solution.certified(
                p,
                status,
                z,
                np.array(state, dtype=np.int8),
                trace,
                its,
                FactorKernel.name,
                self.tol,
                t0,
                w=w,
            )
        if not sol.success:
            sol = solve(
                p,
                tol=self.tol,
                max_iter=self.max_iter,
                policy=self.policy,
                max_stall=self.max_stall,
            )
        self.previous = sol if sol.success else None
        if throw and not sol.success:
            raise SolveError(f"Sweep.solve failed: {sol.status.value}: {sol.message}", solution=sol)
        return sol
