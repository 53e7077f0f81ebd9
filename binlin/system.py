"""The abstract base for domain models with binary nonlinearities.

A domain (contact, circuits, plasticity, or one of your own) describes its
zones and the two linear laws of each, produces an :class:`~binlin.LCP`, and
reads a :class:`~binlin.Solution` back into its own quantities. The engine
never imports a domain; a domain only imports the engine's public API.

Template method: the public :meth:`BinarySystem.to_lcp` and
:meth:`BinarySystem.interpret` validate and then call the private
``_build_lcp`` and ``_interpret`` that a subclass implements, so every system
gets the same checks. See ``docs/new_system.md`` for a worked example.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar, NamedTuple

import numpy as np

from .engine.kernel import ACTIVE, LOWER, UPPER
from .errors import ProblemError
from .problem import LCP

__all__ = ["BinarySystem", "Branch"]


class Branch(NamedTuple):
    """One branch of a zone's law, as :meth:`BinarySystem.branches` lists it.

    Attributes
    ----------
    name : str
        The branch's name ("in contact", "yielding in tension").
    state : int
        The :attr:`Solution.state <binlin.Solution.state>` of a zone on this
        branch: ``0`` (``z`` basic, ``w = 0``), ``-1`` (``z`` at its lower
        bound) or ``+1`` (``z`` at its upper bound).
    law : str
        The branch's law in words, on the paired variables.
    """

    name: str
    state: int
    law: str


class BinarySystem(ABC):
    """A discrete model in which every zone obeys one of two linear laws.

    Class attributes
    ----------------
    branch_names : tuple of str
        Names of the two branches: first the one where ``z`` is basic and
        ``w = 0`` (in contact, conducting, yielding), then the other.
    variable_names : tuple of str
        Names of the paired variables ``(z, w)``: (force, gap),
        (current, reverse voltage), (plastic multiplier, yield margin).

    Subclasses implement :attr:`n_zones`, :meth:`_build_lcp` and
    :meth:`_interpret`. The default :meth:`branches` reads the zones'
    bounds from :meth:`to_lcp`, so box zones get their three branches; a
    system overrides it to say the laws in its own words.
    """

    branch_names: ClassVar[tuple[str, str]] = ("active", "inactive")
    variable_names: ClassVar[tuple[str, str]] = ("z", "w")

    @property
    @abstractmethod
    def n_zones(self) -> int:
        """Number of zones (complementarity rows of the LCP)."""

    @abstractmethod
    def _build_lcp(self) -> LCP:
        """Return the LCP of this system (called by :meth:`to_lcp`)."""

    @abstractmethod
    def _interpret(self, solution: Any) -> Any:
        """Turn a verified-or-not Solution into domain quantities."""

    def to_lcp(self) -> LCP:
        """The system's LCP, checked to have one complementarity row per zone.

        Raises
        ------
        ProblemError
            Naming ``_build_lcp`` if it returned something other than a
            :class:`~binlin.LCP`, or ``n_zones`` if that is not a
            non-negative integer; also if the LCP's number of
            complementarity rows is not ``n_zones``.
        """
        problem = self._build_lcp()
        if not isinstance(problem, LCP):
            raise ProblemError(
                f"{type(self).__name__}._build_lcp: must return a binlin.LCP, "
                f"got {type(problem).__name__}"
            )
        zones = self._zone_count()
        n_comp = int(problem.complementarity.sum())
        if n_comp != zones:
            raise ProblemError(
                f"{type(self).__name__}: its LCP has {n_comp} complementarity rows "
                f"but the system declares {zones} zones"
            )
        return problem

    def _zone_count(self) -> int:
        """:attr:`n_zones`, checked to be a non-negative integer."""
        zones = self.n_zones
        if not isinstance(zones, (int, np.integer)) or isinstance(zones, bool):
            raise ProblemError(
                f"{type(self).__name__}.n_zones: must be an integer, got {type(zones).__name__}"
            )
        if zones < 0:
            raise ProblemError(
                f"{type(self).__name__}.n_zones: must be a number of zones (>= 0), got {zones}"
            )
        return int(zones)

    def interpret(self, solution: Any) -> Any:
        """Domain quantities from a :class:`~binlin.Solution` of this system's LCP.

        Parameters
        ----------
        solution : Solution
            A solution of the LCP that :meth:`to_lcp` gives.

        Returns
        -------
        object
            What the subclass's ``_interpret`` makes of it (a domain result).

        Raises
        ------
        ProblemError
            If ``solution`` is not a Solution, or is one of another problem:
            a different number of rows, or other equality rows, bounds or
            ``q`` than :meth:`to_lcp` gives.
        """
        from .solution import Solution

        if not isinstance(solution, Solution):
            raise ProblemError(
                f"solution: expected a binlin.Solution, got {type(solution).__name__}"
            )
        self._check_belongs(solution)
        return self._interpret(solution)

    def _check_belongs(self, solution: Any) -> None:
        """Raise unless ``solution`` solves this system's own LCP.

        The rows are counted against :meth:`to_lcp` (a subclass that caches
        its LCP, as the circuits and trusses do, pays nothing to build it);
        a solution of another problem object must then agree in its
        equality rows, bounds and ``q``, O(n) comparisons. ``M`` is not
        compared (that would cost as much as a solve's certificate), so a
        problem rebuilt from the same data, as after a save and load, is
        accepted.
        """
        own = self.to_lcp()
        theirs = solution.problem
        rows = solution.z.size if theirs is None else theirs.n
        for k in (solution.z.size, rows):
            if k != own.n:
                raise ProblemError(
                    f"solution: has {k} rows, this system's problem has {own.n}; "
                    "it does not belong to this system (solve this system's to_lcp())"
                )
        if theirs is None or theirs is own:
            return
        differ = [
            what
            for what, a, b in (
                ("equality rows", theirs.free, own.free),
                ("lower bounds", theirs.lower, own.lower),
                ("upper bounds", theirs.upper, own.upper),
                ("q", theirs.q, own.q),
            )
            if not np.array_equal(a, b)
        ]
        if differ:
            raise ProblemError(
                f"solution: is of another problem of {own.n} rows (different "
                f"{', '.join(differ)} from this system's); it does not belong to this "
                "system (solve this system's to_lcp())"
            )

    def solve(self, **options: Any) -> Any:
        """Solve the system's LCP with :func:`binlin.solve` and interpret it."""
        from .engine.driver import solve

        return self.interpret(solve(self.to_lcp(), **options))

    def branches(self) -> tuple[Branch, ...]:
        """The branches of a zone, each with the ``Solution.state`` of a
        zone on it and its law.

        The default reads :attr:`branch_names`, :attr:`variable_names` and
        the bounds of the zones of :meth:`to_lcp`: first the branch named
        by the first name, state ``0`` (``w = 0``, ``z`` within its
        bounds), then, for each side on which a zone is bounded, state
        ``-1`` (``z`` at its lower bound, ``w >= 0``) and ``+1`` (``z`` at
        its upper bound, ``w <= 0``), named by the second name (with the
        side added when zones are bounded on both). A bound shared by every
        zone is written as its value, others as "its lower bound" or "its
        upper bound". For the plain LCP (``0 <= z``) these are the two
        branches ``w = 0, z >= 0`` and ``z = 0, w >= 0``. A system whose
        laws are better said in its own words overrides it.

        Returns
        -------
        tuple of Branch

        Raises
        ------
        ProblemError
            If ``branch_names`` or ``variable_names`` is not a tuple of two
            non-empty strings, or :meth:`to_lcp` raises.
        """
        for attr in ("branch_names", "variable_names"):
            pair = getattr(self, attr)
            if not (
                isinstance(pair, tuple)
                and len(pair) == 2
                and all(isinstance(s, str) and s for s in pair)
            ):
                raise ProblemError(
                    f"{type(self).__name__}.{attr}: must be a pair of names (a tuple of two "
                    f"non-empty strings), got {pair!r}"
                )
        (a, b), (z, w) = self.branch_names, self.variable_names
        problem = self.to_lcp()
        zones = problem.complementarity
        if not zones.any():  # no zone to read bounds from: the plain LCP's
            lower, upper = np.zeros(1), np.full(1, np.inf)
        else:
            lower, upper = problem.lower[zones], problem.upper[zones]
        bounded = []
        for state, side, bounds in ((LOWER, "lower", lower), (UPPER, "upper", upper)):
            text = _bound_text(bounds, side)
            if text is not None:
                bounded.append((state, side, *text))
        if len(bounded) == 2:
            interval = f"{bounded[0][2]} <= {z} <= {bounded[1][2]}"
        else:
            ((state, _, value, _),) = bounded
            interval = f"{z} {'>=' if state == LOWER else '<='} {value}"
        out = [Branch(a, ACTIVE, f"{w} = 0, {interval}")]
        for state, side, value, qualifier in bounded:
            name = f"{b} at the {side} bound" if len(bounded) == 2 else b
            sign = ">=" if state == LOWER else "<="
            out.append(Branch(name, state, f"{z} = {value}{qualifier}, {w} {sign} 0"))
        return tuple(out)

    def describe_branches(self) -> str:
        """One line naming the branches of :meth:`branches` and their laws,
        for instance ``"7 zones; branch 'in contact': gap = 0, reaction >=
        0; branch 'lifted off': reaction = 0, gap >= 0"``.

        Raises
        ------
        ProblemError
            If :meth:`branches` raises, or ``n_zones`` is not a
            non-negative integer.
        """
        laws = "; ".join(f"branch '{b.name}': {b.law}" for b in self.branches())
        return f"{self._zone_count()} zones; {laws}"


def _bound_text(bounds: np.ndarray, side: str) -> tuple[str, str] | None:
    """How the zones' ``side`` ("lower", "upper") bounds ``bounds`` are
    written in a law: their value when every zone has the same finite one,
    else "its lower bound"; with the qualifier for a branch at that bound
    when some zones have none. None when no zone is bounded on that side."""
    finite = np.isfinite(bounds)
    if not finite.any():
        return None
    if finite.all() and np.all(bounds == bounds[0]):
        return f"{float(bounds[0]):.15g}", ""
    where = "below" if side == "lower" else "above"
    qualifier = "" if finite.all() else f" (zones bounded {where})"
    return f"its {side} bound", qualifier
