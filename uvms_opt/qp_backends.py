"""The weighted whole-body QP through ``qpsolvers``: another backend in place of direct proxsuite.

:class:`QpsolversSolver` is a :class:`~uvms_opt.qp.HierarchicalQpSolver` whose QPs are handed to
``qpsolvers.solve_problem`` with a chosen backend instead of a reused proxsuite object. All
the rest is the direct path's: the variable and row scaling (unit ∞-norm rows, objective
divided by its largest Hessian diagonal entry, so the tolerances below mean the same for any
weights), fixed rows (a dead thruster) as equalities, the phase-1 least-squares relaxation of
the soft rows, and the independent check of the result on the unscaled problem. Each QP
min ½ yᵀH y + gᵀy s.t. E y = e, l ≤ C y ≤ u is passed as ``qpsolvers.Problem(P=H, q=g,
G=[C; −C], h=[u; −l], A=E, b=e)``: every bound is finite (the project never encodes a missing
bound as ±∞), and no box ``lb``/``ub`` is passed (the vehicle accelerations have none).

A backend's answer is taken only when it reports success (qpsolvers' ``found``), x is finite,
and its KKT residuals, recomputed by qpsolvers from x and the duals it returned (primal
max(‖E y − e‖∞, [G y − h]⁺) and dual ‖H y + g + Eᵀλ + Gᵀμ‖∞), are both ≤ :data:`KKT_TOLERANCE`
in the scaled QP; otherwise the QP counts as failed, exactly as a proxsuite status other than
solved (a warm-started one is retried once cold). The duals serve that check only: the
project's :class:`~uvms_opt.qp.Solution` carries no multipliers.

Settings per backend (:data:`BACKEND_SETTINGS`, stated, never loosened at run time): the
active-set and splitting backends get the direct path's absolute accuracy 1e-9 (``proxqp``,
``osqp`` with eps_rel 0 and solution polishing, ``daqp``'s primal tolerance, ``highs``'s primal
and dual feasibility tolerances, with its QP regularisation, a perturbation of the problem,
set to 0 since H is positive definite); the interior-point ones (``clarabel``, ``piqp``) get
1e-12 on their gap and feasibility, since at 1e-9 they stop while still ~1e-3 N inside an
active thrust bound (3e-4 N with 1e-10); iteration limits are high enough for the tolerance to
be reached on the whole-body problem. ``quadprog`` (Goldfarb–Idnani dual active set) has no
tolerance to set: it solves to machine precision or fails.
Warm starts (the previous step's solution of the same QP) are passed to the backends that use
them (:data:`WARM_STARTED`). ``qpsolvers`` is imported on first use (it imports every
installed backend, about 0.6 s).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from uvms_opt.errors import ControllerError
from uvms_opt.qp import CHECK_TOLERANCE, HierarchicalQpSolver

DIRECT = "proxsuite"
"""The default path: :class:`~uvms_opt.qp.HierarchicalQpSolver`, proxsuite called directly."""

BACKEND_SETTINGS: dict[str, dict[str, Any]] = {
    "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0, "max_iter": 1000},
    "osqp": {
        "eps_abs": 1e-9,
        "eps_rel": 0.0,
        "max_iter": 100_000,
        "polishing": True,
        "polish_refine_iter": 10,
    },
    "daqp": {"primal_tol": 1e-9, "dual_tol": 1e-12, "iter_limit": 10_000},
    "quadprog": {},
    "clarabel": {
        "tol_gap_abs": 1e-12,
        "tol_gap_rel": 1e-12,
        "tol_feas": 1e-12,
        "tol_ktratio": 1e-10,
        "max_iter": 200,
    },
    "highs": {
        "primal_feasibility_tolerance": 1e-9,
        "dual_feasibility_tolerance": 1e-9,
        "qp_regularization_value": 0.0,
    },
    "piqp": {
        "eps_abs": 1e-12,
        "eps_rel": 0.0,
        "eps_duality_gap_abs": 1e-12,
        "eps_duality_gap_rel": 0.0,
        "max_iter": 250,
    },
}
"""qpsolvers backends this project supports, with the keyword settings passed to each."""

WARM_STARTED = ("proxqp", "osqp")
"""Backends given the previous solution as ``initvals`` (the others ignore it)."""

KKT_TOLERANCE = 1e-6
"""Largest primal and dual residual of an accepted answer, in the scaled QP."""

PACKAGES = {"proxqp": "proxsuite", "highs": "highspy"}
"""Distribution of a backend whose name differs from it (for version messages)."""

PROBE_SOLUTION = np.array([0.8, 0.2])
"""Minimiser of ½‖y − (2, 1)‖² s.t. y₀ + y₁ = 1, −5 ≤ y ≤ (0.8, 5): the construction probe."""

SOLVERS = (DIRECT, *BACKEND_SETTINGS)
"""Accepted values of ``hqp.solver``."""


def installed_solvers() -> tuple[str, ...]:
    """:data:`SOLVERS` that can run here: the direct path and the installed qpsolvers backends."""
    import qpsolvers

    return (DIRECT, *(s for s in BACKEND_SETTINGS if s in qpsolvers.available_solvers))


def check_solver(where: str, name: Any) -> str:
    """``name`` if it is a supported and installed solver.

    Raises:
        ControllerError: Not one of :data:`SOLVERS` (the installed ones are listed), or not
            installed here (the installed ones and the pip command that adds it).
    """
    if name == DIRECT:
        return name
    installed = installed_solvers()
    if name not in BACKEND_SETTINGS:
        raise ControllerError(
            f"{where}: unknown QP solver {name!r}; installed: {', '.join(installed)} "
            f"(supported when installed: {', '.join(SOLVERS)})"
        )
    if name not in installed:
        raise ControllerError(
            f"{where}: QP solver {name!r} is not installed; installed: {', '.join(installed)}; "
            f'add it with `pip install "qpsolvers[{name}]"` (or `pip install "uvms-opt[solvers]"`)'
        )
    return name


class QpsolversSolver(HierarchicalQpSolver):
    """:class:`~uvms_opt.qp.HierarchicalQpSolver` with each QP solved by a qpsolvers backend.

    Args:
        backend: A name of :data:`BACKEND_SETTINGS` that is installed.
        check_tolerance: Relative tolerance of the independent constraint check.

    Raises:
        ControllerError: An unknown or uninstalled backend (see :func:`check_solver`).
    """

    def __init__(self, backend: str, check_tolerance: float = CHECK_TOLERANCE) -> None:
        super().__init__(check_tolerance)
        if backend == DIRECT:
            raise ControllerError(
                f"QpsolversSolver: {DIRECT!r} is the direct path (HierarchicalQpSolver); "
                f"valid backends: {', '.join(BACKEND_SETTINGS)}"
            )
        self.backend = check_solver("QpsolversSolver backend", backend)
        self.settings = dict(BACKEND_SETTINGS[backend])
        self._previous: dict[tuple, np.ndarray] = {}
        self._probe()

    def _probe(self) -> None:
        """Solve a 2-variable QP with a known answer (:data:`PROBE_SOLUTION`).

        A qpsolvers/backend version pair that cannot (an argument one of them no longer takes,
        a changed result) is refused here, not in the control loop.
        """
        import qpsolvers

        reason = "wrong answer"
        try:
            y, _ = self._solve_qp(
                ("probe",),
                np.eye(2),
                np.array([-2.0, -1.0]),
                np.ones((1, 2)),
                np.ones(1),
                np.eye(2),
                np.full(2, -5.0),
                np.array([0.8, 5.0]),
            )
        except Exception as exc:  # any error here means the pair does not work together
            y, reason = None, f"{type(exc).__name__}: {exc}"
        self._previous.clear()
        if y is None or not np.allclose(y, PROBE_SOLUTION, rtol=0.0, atol=1e-6):
            package = PACKAGES.get(self.backend, self.backend)
            raise ControllerError(
                f"QP solver {self.backend!r} failed the 2-variable probe QP ({reason}, got "
                f"{y}, expected {PROBE_SOLUTION}) with qpsolvers {qpsolvers.__version__} and "
                f"{package} {_version(package)}: install the versions of "
                f'`pip install "uvms-opt[solvers]"`'
            )

    def reset(self) -> None:
        """Forget the warm starts."""
        super().reset()
        self._previous.clear()

    def _solve_qp(
        self,
        key: tuple,
        h: np.ndarray,
        g: np.ndarray,
        e_mat: np.ndarray,
        e_vec: np.ndarray,
        c_mat: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        feasible_at_zero: bool = False,
        normalised: bool = False,
    ) -> tuple[np.ndarray | None, int]:
        """One scaled QP through qpsolvers: (y, iterations), y None when not accepted."""
        import qpsolvers

        n, n_in = h.shape[0], c_mat.shape[0]
        peak = 1.0 if normalised or not n else float(abs(h.diagonal()).max())
        if peak != 1.0 and peak > 0.0 and math.isfinite(peak):
            h, g = h / peak, g / peak
        problem = qpsolvers.Problem(
            h,
            g,
            np.vstack([c_mat, -c_mat]) if n_in else None,
            np.concatenate([upper, -lower]) if n_in else None,
            e_mat if e_vec.size else None,
            e_vec if e_vec.size else None,
        )
        qp_key = (key, n, e_vec.size, n_in)
        start = self._previous.get(qp_key) if self.backend in WARM_STARTED else None
        iterations = 0
        for initvals in (start, None) if start is not None else (None,):
            with warnings.catch_warnings():  # a failure is a status here, not a warning
                warnings.simplefilter("ignore")
                try:
                    solution = qpsolvers.solve_problem(
                        problem, self.backend, initvals=initvals, **self.settings
                    )
                except (qpsolvers.QPError, ValueError, ArithmeticError):
                    continue  # the QP failed: the caller degrades as for any failed QP
            iterations += _iterations(solution)
            x = solution.x
            if (
                solution.found
                and x is not None
                and np.isfinite(x).all()
                and solution.primal_residual() <= KKT_TOLERANCE
                and solution.dual_residual() <= KKT_TOLERANCE
            ):
                self._previous[qp_key] = x
                return np.array(x, dtype=float), iterations
        self._previous.pop(qp_key, None)
        return None, iterations


def _version(distribution: str) -> str:
    from importlib import metadata

    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return "(version unknown)"


def _iterations(solution: Any) -> int:
    """Iterations the backend reports in ``solution.extras`` (0 when it reports none)."""
    extras = solution.extras or {}
    info = extras.get("info")
    for value in (extras.get("iterations"), getattr(info, "iter", None)):
        if isinstance(value, int | np.integer):
            return int(value)
    return 0


__all__ = [
    "BACKEND_SETTINGS",
    "DIRECT",
    "KKT_TOLERANCE",
    "PROBE_SOLUTION",
    "SOLVERS",
    "WARM_STARTED",
    "QpsolversSolver",
    "check_solver",
    "installed_solvers",
]
