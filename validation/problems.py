r"""The validation suite's problem collection.

Each :class:`Case` is an LCP with what is known about it: a reference
solution where one exists independently of binlin (a planted solution, a
closed form), and whether the paper's stability theorem (section 5) covers
it. Problems from modules that may not be installed (``binlin.contact``,
``binlin.circuits``, ``binlin.plasticity``, ``binlin.io``) are loaded through
their public entry points inside guards: a missing module gives an
:class:`Unavailable` entry, which the report lists as "not available",
instead of stopping the suite.

The theorem of section 5 (energy ``U = F x D``, eq. 26, falls at every
iteration) assumes the contact form of eq. 9/14 (one equilibrium row, the
border a column of ones) with a symmetric positive definite influence
matrix ``W`` whose columns decay monotonically away from the diagonal
("the influence of a point force decays with distance", before eq. 33).
:func:`theorem_coverage` checks exactly that, using the zones' coordinates
where the problem has them (two-dimensional grids) and the index order
otherwise. The hypothesis as stated does not imply the fall: the proof's
step before eq. 33 ("it is certain that") fails for some kernels that decay
from the diagonal, such as a Gaussian (:func:`gaussian_contact`, on which
the paper's own iteration raises ``U``). So a rise in a covered case is
replayed before it is blamed on binlin
(:func:`validation.suite.energy_analysis`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

import binlin
from binlin import testing
from binlin.operators import BorderedOperator, DenseOperator

__all__ = [
    "Case",
    "Unavailable",
    "collection",
    "theorem_coverage",
    "influence_decays",
    "beam_contact",
    "gaussian_contact",
    "hertz_line_problem",
    "DATA_DIR",
]

#: the external test data (Siconos collections), see its README.md
DATA_DIR = Path(__file__).resolve().parents[2] / "shared" / "data"


@dataclass(frozen=True, eq=False)
class Case:
    """One problem of the collection.

    Attributes
    ----------
    name : str
        Unique label in the report.
    family : str
        Group in the report ("contact", "random SPD", "Siconos LCP", ...).
    problem : binlin.LCP
    known_z : ndarray or None
        A solution known independently of any solver (planted, closed form).
    covered : bool
        Whether the section 5 theorem covers the problem (energy must fall).
    coverage : str
        Why (or why not), in words.
    note : str
        Anything a reader should know (what the problem models).
    """

    name: str
    family: str
    problem: binlin.LCP
    known_z: np.ndarray | None = None
    covered: bool = False
    coverage: str = ""
    note: str = ""


@dataclass(frozen=True)
class Unavailable:
    """A problem source that could not be loaded, and why."""

    name: str
    family: str
    reason: str


# -- the theorem's hypothesis ---------------------------------------------------


def influence_decays(W: np.ndarray, coords: np.ndarray | None = None, rtol: float = 1e-12) -> bool:
    """True if every column of ``W`` decays monotonically (non-increasing)
    with the distance from its own zone, and the diagonal is the largest
    entry of its column.

    ``coords`` (``n`` or ``n x d``) are the zones' positions; by default the
    index (a one-dimensional grid in order).
    """
    n = W.shape[0]
    pos = (
        np.arange(n, dtype=float)[:, None]
        if coords is None
        else np.asarray(coords, float).reshape(n, -1)
    )
    scale = float(np.abs(W).max())
    for j in range(n):
        dist = np.linalg.norm(pos - pos[j], axis=1)
        order = np.lexsort((-W[:, j], dist))  # by distance, ties largest first
        col = W[order, j]
        d = dist[order]
        rises = np.diff(col) > rtol * scale
        # equal distances may come in any order: only a rise across distances counts
        if np.any(rises & (np.diff(d) > 0)):
            return False
    return True


def _contact_form(problem: binlin.LCP) -> tuple[np.ndarray, np.ndarray] | None:
    """``(C, W)`` if the problem has the contact form of eq. 9/14."""
    free = np.flatnonzero(problem.free)
    if free.size != 1:
        return None
    C = np.flatnonzero(~problem.free)
    op = problem.operator
    border = op.block(C, free).ravel()
    if op.block(free, free)[0, 0] != 0.0 or not np.all(border == border[0]) or border[0] <= 0:
        return None
    return C, op.block(C, C)


def theorem_coverage(problem: binlin.LCP, coords: np.ndarray | None = None) -> tuple[bool, str]:
    """Does the section 5 theorem cover ``problem``? Returns ``(covered, why)``."""
    if not problem.free.any():
        return False, "no equilibrium (free) row, so the paper's U = F x D is undefined"
    if not problem.symmetric:
        return False, "M is not symmetric (not a conservative system)"
    form = _contact_form(problem)
    if form is None:
        return False, "not the contact form of eq. 9/14 (one equilibrium row bordered by ones)"
    _, W = form
    if W.shape[0] > 4000:
        return False, "too large to check the decay of W here"
    try:
        np.linalg.cholesky(W)
    except np.linalg.LinAlgError:
        return False, "W is not positive definite"
    if not influence_decays(W, coords):
        return (
            False,
            "influence functions do not decay monotonically from the diagonal (e.g. beam bending)",
        )
    return True, "contact form, W symmetric positive definite, influence decaying from the diagonal"


# -- problems built here ---------------------------------------------------------


def beam_contact(n: int, bending: float = 3.0, length: float = 0.05) -> binlin.LCP:
    r"""Contact of a simply supported beam on a flat: the case the paper's
    section 8 names as outside its theorem.

    ``W = W_local + bending * W_beam`` on ``n`` zones of ``(0, 1)``, with
    ``W_local`` the decaying surface kernel of
    :func:`binlin.testing.contact_kernel` and ``W_beam`` the deflection of a
    simply supported beam of unit length and stiffness at ``x`` under a unit
    force at ``a`` (``x <= a``): ``x (1 - a) (2a - a^2 - x^2) / 6``. The
    beam's greatest deflection is central wherever the force acts, so the
    columns of ``W`` do not decay from the diagonal once ``bending`` is
    large. The body is a slightly curved profile ``v = 0.02 (x - 0.5)^2``
    pressed with ``F = 1``.
    """
    x = (np.arange(n) + 0.5) / n
    a, xx = np.meshgrid(x, x)  # column j is the force position a_j
    lo, hi = np.minimum(xx, a), np.maximum(xx, a)
    Wb = lo * (1.0 - hi) * (2.0 * hi - hi**2 - lo**2) / 6.0
    W = testing.contact_kernel(n, length) / n + bending * Wb
    v = 0.02 * (x - 0.5) ** 2
    M = BorderedOperator(DenseOperator(W, symmetric=True), np.ones((n, 1)))
    return binlin.LCP(
        M, np.concatenate([v, [-1.0]]), free=[n], name=f"beam_contact(n={n}, bending={bending:g})"
    )


def gaussian_contact() -> binlin.LCP:
    r"""Four zones with a Gaussian influence kernel: a counterexample to the
    section 5 claim as the paper states it.

    ``W_ij = exp(-((i - j) / 2.110686)^2) + 0.01 delta_ij`` is symmetric
    positive definite and its columns decay from the diagonal, so the
    paper's hypothesis holds (:func:`theorem_coverage`); the gaps
    ``v = (0.65, 0.62, 0.38, 1.0)`` under the load ``F = 4.91`` (found by a
    search over random gaps and loads) make the paper's iteration from full
    contact raise ``U = F x D``: 17.92, then 19.61 (zones 1 and 3 released),
    then 18.02 (zone 3 back), the answer. ``W^{-1}`` has positive
    off-diagonal entries here; for the exponential kernel (a tridiagonal
    ``W^{-1}`` with negative off-diagonal entries) and the paper's strip
    kernel no rise has been found.
    """
    i = np.arange(4.0)
    W = np.exp(-(((i[:, None] - i[None, :]) / 2.110685919672802) ** 2)) + 0.01 * np.eye(4)
    M = BorderedOperator(DenseOperator(W, symmetric=True), np.ones((4, 1)))
    return binlin.LCP(M, [0.65, 0.62, 0.38, 1.0, -4.91], free=[4], name="gaussian_contact")


def two_branch_box(n: int, rng: np.random.Generator) -> tuple[binlin.LCP, np.ndarray]:
    """An SPD box LCP (three-branch zones: ``0 <= z <= u``) with a planted
    solution: a third of the zones at each bound and a third interior."""
    M = testing.spd_matrix(n, rng, 1e2)
    upper = rng.uniform(0.5, 1.5, n)
    state = rng.integers(-1, 2, n)  # -1 lower, 0 interior, +1 upper
    z = np.where(state == -1, 0.0, np.where(state == 1, upper, upper * rng.uniform(0.2, 0.8, n)))
    w = np.where(
        state == -1, rng.uniform(0.5, 2, n), np.where(state == 1, -rng.uniform(0.5, 2, n), 0.0)
    )
    q = w - M @ z
    return binlin.LCP(M, q, upper=upper, name=f"box_spd(n={n})"), z


# -- guarded loaders for the domain modules ------------------------------------------


def tridiagonal(n: int, seed: int = 0) -> tuple[sp.csc_matrix, np.ndarray]:
    """A tridiagonal SPD LCP: ``M = 2.5 I - (sub- and superdiagonal of
    ones)``, ``q ~ N(0, 1)``."""
    off = -np.ones(n - 1)
    M = sp.diags([off, 2.5 * np.ones(n), off], [-1, 0, 1], format="csc")
    return M, np.random.default_rng(seed).standard_normal(n)


def obstacle(n: int, seed: int = 0) -> tuple[sp.csc_matrix, np.ndarray]:
    r"""The classical obstacle problem on the largest square grid of at most
    ``n`` points (``seed`` unused: it is deterministic): a membrane fixed at
    zero on the boundary of the unit square and lifted by the obstacle
    ``psi = 0.3 - 2 |x - c|^2`` (centre ``c``). With ``u = z + psi`` on the
    interior nodes and the 5-point Laplacian ``M = h^{-2} (4 I -
    neighbours)`` (``u = 0`` on the boundary), ``w = M u = M z + M psi``:
    ``q = M psi``, of about 8 inside and about ``psi / h^2 < 0`` next to
    the boundary. Active zones: the membrane above the obstacle; the rest
    rests on it. ``M`` is stored sparse."""
    m = max(2, int(np.sqrt(n)))
    h = 1.0 / (m + 1)
    T = sp.diags([-np.ones(m - 1), 2.0 * np.ones(m), -np.ones(m - 1)], [-1, 0, 1])
    M = sp.csc_matrix((sp.kron(sp.eye(m), T) + sp.kron(T, sp.eye(m))) / h**2)
    x = np.arange(1, m + 1) * h
    X, Y = np.meshgrid(x, x, indexing="ij")
    psi = (0.3 - 2.0 * ((X - 0.5) ** 2 + (Y - 0.5) ** 2)).ravel()
    return M, M @ psi


def _optional(module: str) -> Any:
    return importlib.import_module(module)


def _paper_cases(quick: bool) -> list[Case]:
    paper = _optional("binlin.contact.paper")
    contact = _optional("binlin.contact")
    x, v, E_star = paper.paper_scene(100 if quick else 300)
    out = []
    for F in paper.PAPER_LOADS:
        r = contact.line_contact(x, v, E_star, F, operator="dense", reduce=False)
        cov, why = theorem_coverage(r.problem)
        out.append(
            Case(
                f"paper F={F / 1e3:g} kN/m",
                "paper example",
                r.problem,
                covered=cov,
                coverage=why,
                note="the paper's section 7 scene (Johnson's strip, eq. 49), scaled units",
            )
        )
    return out


def hertz_line_problem(n: int, operator: str = "dense") -> binlin.LCP:
    """The full (unreduced) LCP of a cylinder (R = 10 mm, E* = 100 GPa,
    100 kN/m) on a flat, ``n`` zones over twice the Hertz half-width each
    side, from :func:`binlin.contact.line_contact`."""
    contact = _optional("binlin.contact")
    hertz = _optional("binlin.contact.hertz")
    R, E_star, load = 0.01, 1e11, 1e5
    a = hertz.hertz_line(load, R, E_star).a
    x = np.linspace(-2 * a, 2 * a, n)
    return contact.line_contact(
        x, x**2 / (2 * R), E_star, load, operator=operator, reduce=False
    ).problem


def _hertz_line_cases(quick: bool) -> list[Case]:
    n = 100 if quick else 400
    p = hertz_line_problem(n)
    cov, why = theorem_coverage(p)
    return [
        Case(
            "Hertz line",
            "Hertz",
            p,
            covered=cov,
            coverage=why,
            note=f"cylinder R=10 mm on a flat, E*=100 GPa, 100 kN/m, {n} zones",
        )
    ]


def _hertz_point_cases(quick: bool) -> list[Case]:
    surface = _optional("binlin.contact.surface")
    R, E_star, a = 0.01, 1e11, 1e-4
    m = 16 if quick else 24
    dx = 8 * a / m
    x = (np.arange(m) - m // 2) * dx
    gap = (x[:, None] ** 2 + x[None, :] ** 2) / (2 * R)
    load = 4 * E_star * a**3 / (3 * R)
    r = surface.surface_contact(x, x, gap, E_star, load)
    p = r.solution.problem
    X, Y = np.meshgrid(x, x, indexing="ij")
    rows = np.flatnonzero(r.modelled.ravel())  # the LCP's zones, in grid order
    coords = np.column_stack([X.ravel()[rows], Y.ravel()[rows]])
    cov, why = theorem_coverage(p, coords)
    return [
        Case(
            "Hertz point",
            "Hertz",
            p,
            covered=cov,
            coverage=why,
            note=f"sphere R={R} m on a flat, {m}x{m} grid, {rows.size} zones modelled",
        )
    ]


def _siconos_cases(quick: bool) -> list[Case]:
    io = _optional("binlin.io")
    out: list[Case | Unavailable] = []
    for folder, family, read in (
        ("siconos-lcp", "Siconos LCP", io.read_siconos_lcp),
        ("siconos-mlcp", "Siconos MLCP", io.read_siconos_mlcp),
    ):
        if not (DATA_DIR / folder).is_dir():  # said in the report, not silently skipped
            out.append(Unavailable(folder, family, f"no data folder {DATA_DIR / folder}"))
            continue
        for path in sorted((DATA_DIR / folder).glob("*.dat")):
            note = ""
            try:
                p = read(path)
            except binlin.BinlinError as exc:  # the reader's refusal is reported per file
                try:
                    # an MLCP file may hold a block form beside a whole-matrix
                    # form that cannot be read (Rectangular_mlcp's M is 3 x 2)
                    p = io.read_siconos_mlcp(path, form="blocks")
                    note = f"block form: the whole-matrix form is refused ({exc})"
                except binlin.BinlinError:
                    out.append(Unavailable(path.stem, family, f"{read.__name__}: {exc}"))
                    continue
            cov, why = theorem_coverage(p)
            out.append(Case(path.stem, family, p, covered=cov, coverage=why, note=note))
    return out


_DIODE_NETLISTS = {
    "half-wave rectifier": """* diode and resistors from a 5 V source
V1 in 0 5
R1 in a 1k
D1 a out DI
R2 out 0 2k
.model DI D(VF=0 RON=0)
""",
    "diode bridge": """* full-wave bridge with a resistive load, real diodes
V1 p n 10
R0 n 0 1meg
D1 p a DR
D2 b p DR
D3 n a DR
D4 b n DR
RL a b 1k
.model DR D(VF=0.7 RON=0.05)
""",
}


def _circuit_cases(quick: bool) -> list[Case]:
    circuits = _optional("binlin.circuits")
    out = []
    for name, text in _DIODE_NETLISTS.items():
        c = circuits.Circuit.from_netlist(text)
        p = c.to_lcp()
        cov, why = theorem_coverage(p)
        out.append(
            Case(name, "diode circuit", p, covered=cov, coverage=why, note="ideal diodes, MNA")
        )
    return out


def _truss_cases(quick: bool) -> list[Case]:
    plasticity = _optional("binlin.plasticity")
    theta, area, sy = np.pi / 4, 1e-4, 2.5e8
    truss = plasticity.three_bar_truss(theta, area=area, yield_stress=sy)
    Pc = plasticity.three_bar_collapse_load(theta, area, sy)
    out = []
    for frac in (0.8, 0.95):
        for formulation in ("box", "multiplier"):
            sys = truss.system({0: [0.0, -frac * Pc]}, formulation=formulation)
            p = sys.to_lcp()
            cov, why = theorem_coverage(p)
            out.append(
                Case(
                    f"three-bar truss {frac:.0%} Pc ({formulation})",
                    "plastic truss",
                    p,
                    covered=cov,
                    coverage=why,
                    note="elastic-perfectly plastic members, part-yielded",
                )
            )
    return out


_OPTIONAL_SOURCES: list[tuple[str, str, Callable[[bool], list[Any]]]] = [
    ("paper example", "paper example", _paper_cases),
    ("Hertz line", "Hertz", _hertz_line_cases),
    ("Hertz point", "Hertz", _hertz_point_cases),
    ("Siconos files", "Siconos", _siconos_cases),
    ("diode circuits", "diode circuit", _circuit_cases),
    ("trusses", "plastic truss", _truss_cases),
]


def _built_in(quick: bool, seed: int) -> list[Case]:
    rng = np.random.default_rng(seed)
    n = 60 if quick else 300
    cases = []
    for frac in (0.2, 0.6, 0.95):
        pl = testing.bordered_contact_planted(n, rng, fraction=frac)
        cov, why = theorem_coverage(pl.problem)
        cases.append(
            Case(
                f"contact {frac:.0%}",
                "contact (planted)",
                pl.problem,
                pl.z,
                cov,
                why,
                note=f"exponential influence kernel, contact over {frac:.0%} of the zones",
            )
        )
    for bending in (0.0, 30.0):
        p = beam_contact(n // 2, bending)
        cov, why = theorem_coverage(p)
        cases.append(
            Case(
                f"beam bending={bending:g}",
                "beam contact",
                p,
                None,
                cov,
                why,
                note="simply supported beam on a flat (section 8); "
                "bending=0 is local flattening only",
            )
        )
    p = gaussian_contact()
    cov, why = theorem_coverage(p)
    cases.append(
        Case(
            "gaussian kernel n=4",
            "contact (Gaussian kernel)",
            p,
            None,
            cov,
            why,
            note="covered by the paper's stated hypothesis, yet its iteration raises U: "
            "a counterexample to section 5 (validation.problems.gaussian_contact)",
        )
    )
    for cond in (1e2, 1e6):
        pl = testing.planted(testing.spd_matrix(n, rng, cond), rng, name=f"spd cond={cond:g}")
        cases.append(
            Case(
                f"random SPD cond={cond:g}",
                "random SPD",
                pl.problem,
                pl.z,
                coverage=theorem_coverage(pl.problem)[1],
            )
        )
    for fam, build in (
        ("pd_nonsym", testing.pd_nonsym_matrix),
        ("triangular", testing.triangular_p_matrix),
        ("hidden Minkowski", testing.hidden_minkowski_matrix),
    ):
        pl = testing.planted(build(n, rng), rng, name=f"P {fam}")
        cases.append(
            Case(
                f"P-matrix {fam}",
                "random P-matrix",
                pl.problem,
                pl.z,
                coverage=theorem_coverage(pl.problem)[1],
            )
        )
    p, z = two_branch_box(n, rng)
    cases.append(Case("box SPD", "box (three-branch)", p, z, coverage=theorem_coverage(p)[1]))
    M, q = obstacle(100 if quick else 900)
    p = binlin.LCP(M, q)
    cases.append(
        Case(
            f"obstacle n={p.n}",
            "obstacle (sparse)",
            p,
            coverage=theorem_coverage(p)[1],
            note="membrane on an obstacle, 5-point Laplacian stored sparse "
            "(validation.bench_sparse)",
        )
    )
    for orientation in ("lower", "upper"):
        for build, label in ((testing.murty, "Murty"), (testing.fathi, "Fathi")):
            p = build(8, orientation)
            cases.append(
                Case(
                    f"{label} n=8 {orientation}",
                    "exponential examples",
                    p,
                    testing.exponential_solution(8, orientation),
                    coverage=theorem_coverage(p)[1],
                )
            )
    return cases


def collection(quick: bool = False, seed: int = 20261213) -> tuple[list[Case], list[Unavailable]]:
    """The problem collection: the built-in families, then every optional
    source that loads. Returns ``(cases, unavailable)``."""
    cases = _built_in(quick, seed)
    missing = []
    for name, family, loader in _OPTIONAL_SOURCES:
        try:
            loaded = loader(quick)
        except (ImportError, AttributeError, TypeError, binlin.BinlinError) as exc:
            missing.append(Unavailable(name, family, f"{type(exc).__name__}: {exc}"))
            continue
        cases += [c for c in loaded if isinstance(c, Case)]
        missing += [c for c in loaded if isinstance(c, Unavailable)]
    return cases, missing
