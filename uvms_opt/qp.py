"""The whole-body problem's solution by a sequence of proxsuite QPs.

The problem's types (:class:`Objective`, :class:`Constraint`, :class:`Level`, :class:`Problem`,
:class:`Solution`) live in :mod:`uvms_opt.qp_problem` and are importable from here too.
:class:`HierarchicalQpSolver` solves a problem:

Every QP is solved in scaled variables (x = s ⊙ y with s = 1/√D), with unit ∞-norm constraint
rows and its objective divided by its largest Hessian diagonal entry, so that the absolute
tolerances below mean the same whatever the units and weights.

* **weighted** (one level): a single proxsuite dense QP
  min ½ xᵀ (AᵀA + ε D) x − (Aᵀb)ᵀ x  s.t.  E x = e,  l ≤ C x ≤ u.
* **strict** (several levels): the equalities (including fixed variables, ``l = u``, such as a dead
  thruster) are eliminated once by one SVD, x = x₀ + Z₀ z with x₀ the minimum-norm solution and
  Z₀ the null space (rank tolerance 1e-10 relative); level k then solves
  min ‖A_k (x_{k−1} + Z_{k−1} z) − b_k‖² + ε ‖x‖²_D subject to the inequalities and moves to
  the null space of A_k Z_{k−1}. Since ‖A_k x − b_k‖ is strictly convex in A_k x, fixing
  A_k x = A_k x*_k is exactly keeping level k's optimal residual; z = 0 stays feasible, so a
  level below the first never makes the problem infeasible.
* **degradation**: if the first QP is infeasible (or fails), a phase-1 QP finds the
  least-squares slack s of the soft rows, min ‖s‖² subject to the hard rows; their bounds are
  widened to C x* and the hierarchy is solved again (status ``"relaxed"``). If that fails too,
  ``found`` is False and the caller holds safely. A lower level that fails keeps the levels above
  (status ``"truncated"``).
* **check**: every result is checked against the problem's own constraints, recomputed here
  independently of the solver's report: finite, ‖E x − e‖∞ ≤ tol (1 + ‖e‖∞), and
  C x within [l − tol (1 + |l|), u + tol (1 + |u|)], tol = ``check_tolerance`` (1e-6).

Solver settings (stated, never loosened at run time): proxsuite dense, ``eps_abs`` 1e-9,
``eps_rel`` 0, at most :data:`MAX_ITER` outer iterations of at most :data:`MAX_ITER_IN` inner
ones each, primal-infeasibility certificate tolerance 1e-4
(proxsuite's default) at the first level and 1e-10 below it (where infeasibility is impossible),
warm start from the previous step's result (a failed warm start is retried once cold), one QP
object per (level, dimensions), reused across steps. Constraint rows nearly orthogonal to a
level's remaining freedom (∞-norm ≤ 1e-9) that z = 0 meets are dropped at that level.

**Budget**: :meth:`HierarchicalQpSolver.solve` takes a deadline (``time.perf_counter`` seconds);
no QP starts after it. A first level not started in time fails the solve (the caller holds), a
lower level not started is dropped (``"truncated"``, the levels above kept: a feasible
answer). With the iteration caps one QP stays bounded too: infeasible first levels that
proxsuite could not certify ran 1000 × 1500 iterations (385 000 iterations, 2.1 s of CPU for a
9-variable QP at a 1e5 N push) before the phase-one QP that answers them in 38.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from uvms_opt.errors import ControllerError, InfeasibleProblem
from uvms_opt.proxsuite_build import proxsuite
from uvms_opt.qp_problem import Constraint, Level, LevelResult, Objective, Problem, Solution

__all__ = [
    "CHECK_TOLERANCE",
    "Constraint",
    "ConstraintRows",
    "HierarchicalQpSolver",
    "Level",
    "LevelResult",
    "Objective",
    "Problem",
    "ScaledProblem",
    "Solution",
]

EPS_ABS = 1e-9
EPS_REL = 0.0
MAX_ITER = 100
"""proxsuite's outer (ALM) iterations at most; on the controllers' closed loops every QP needs
≤ 14 iterations in all."""
MAX_ITER_IN = 20
"""Inner (semi-smooth Newton) iterations per outer one at most (proxsuite's default 1500):
with MAX_ITER, ≤ 2000 iterations, about 11 ms for the strict levels of ``hqp`` on this machine."""
EPS_PRIMAL_INFEASIBLE_LOWER = 1e-10
CHECK_TOLERANCE = 1e-6
RANK_TOLERANCE = 1e-10
SLACK_WEIGHT = 1.0
DEGENERATE_ROW = 1e-9
"""Constraint rows with a smaller ∞-norm in the remaining null space are dropped (if met at z=0)."""
RELAX_MARGIN = 1e-5
"""Extra widening of relaxed rows (scaled units), so the relaxed set keeps an interior."""
_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED


class ConstraintRows(NamedTuple):
    """Inequality rows ``lower ≤ G x ≤ upper`` (unscaled).

    ``free``: which of the problem's rows these are (``None``: all of them).
    """

    G: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    free: np.ndarray | None


class ScaledProblem(NamedTuple):
    """A problem as the hierarchy solves it: variables y = x ⊘ s, unit ∞-norm constraint rows.

    Attributes:
        scale: s = 1/√D (n,).
        levels_y: (priority, √w A ⊙ s, √w b) per level, highest first.
        regularization: ε.
        e_mat, e_vec: The equalities E x = e (with the fixed rows), unscaled (for the check).
        e_y, e_vec_y: The same rows in y, each scaled to unit ∞-norm.
        all_rows: All inequality rows (unscaled) and which are free (not fixed).
        free_rows: The free inequality rows (unscaled).
        soft: Which free rows are soft (m,) bool.
        c_y: The free rows in y, each scaled to unit ∞-norm; ``row`` (m,) their row factors.
        weighted: One level's (aᵀa + εI, −aᵀb) / max diag(aᵀa + εI) when already computed,
            else ``None``.
    """

    scale: np.ndarray
    levels_y: list[tuple[int, np.ndarray, np.ndarray]]
    regularization: float
    e_mat: np.ndarray
    e_vec: np.ndarray
    e_y: np.ndarray
    e_vec_y: np.ndarray
    all_rows: ConstraintRows
    free_rows: ConstraintRows
    soft: np.ndarray
    c_y: np.ndarray
    row: np.ndarray
    weighted: tuple[np.ndarray, np.ndarray] | None = None


def _rank_of(s: np.ndarray) -> int:
    """Number of singular values above 1e-10 relative (to max(1, s₀))."""
    return int(np.sum(s > RANK_TOLERANCE * max(1.0, s[0]))) if s.size else 0


def _rank(a: np.ndarray) -> int:
    """Rank of a (m, n) (:func:`_rank_of` its singular values)."""
    return _rank_of(np.linalg.svd(a, compute_uv=False)) if a.size else 0


def _svd(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """(U, s, Vᵀ) of a (m, n) (full matrices) and its rank r (:func:`_rank_of`)."""
    u, s, vt = np.linalg.svd(a, full_matrices=True)
    return u, s, vt, _rank_of(s)


def _nullspace(a: np.ndarray) -> np.ndarray:
    """Orthonormal null-space basis (n, n − r) of a (m, n), r its rank."""
    if a.shape[0] == 0:
        return np.eye(a.shape[1])
    _, _, vt, rank = _svd(a)
    return vt[rank:].T


class HierarchicalQpSolver:
    """Solves :class:`Problem` instances with proxsuite dense QPs, warm-started across steps.

    Args:
        check_tolerance: Relative tolerance of the independent constraint check.
    """

    def __init__(self, check_tolerance: float = CHECK_TOLERANCE) -> None:
        if not np.isfinite(check_tolerance) or check_tolerance <= 0:
            raise ControllerError(f"check_tolerance must be positive, got {check_tolerance}")
        self.check_tolerance = check_tolerance
        self._qps: dict[tuple, proxsuite.proxqp.dense.QP] = {}
        self._last_c: dict[tuple, np.ndarray] = {}
        self._c_cache: tuple | None = None
        self._scale: tuple[np.ndarray, np.ndarray] | None = None
        self._deadline_s = math.inf
        self.budget_exhausted = False

    def reset(self) -> None:
        """Forget the warm starts."""
        self._qps.clear()
        self._last_c.clear()

    def _variable_scale(self, metric: np.ndarray) -> np.ndarray:
        """S = 1/√D (n,), kept while the metric is the same read-only array."""
        cached = self._scale
        if cached is not None and cached[0] is metric and not metric.flags.writeable:
            return cached[1]
        scale = 1.0 / np.sqrt(metric)
        self._scale = (metric, scale)
        return scale

    def _inequalities(self, problem: Problem, scale: np.ndarray) -> tuple[np.ndarray, ...]:
        """(C, l, u, soft, fixed, C[~fixed] ⊙ s row-scaled, its row factors) of the inequalities.

        Fixed rows (l = u, hard: a dead thruster) are to become equalities. Constant rows
        (read-only selection matrices, the same arrays every step) are recognised by identity,
        so C, the scaled matrix — and proxsuite's copy of it — are kept across steps.
        """
        cons = problem.inequalities
        if not cons:
            z = np.zeros(0)
            c_mat, empty = np.zeros((0, problem.n)), np.zeros(0, bool)
            return c_mat, z, z, empty, empty, c_mat, z
        lower = np.concatenate([c.lower for c in cons])
        upper = np.concatenate([c.upper for c in cons])
        rows = tuple(c.G for c in cons)
        soft_flags = tuple(c.soft for c in cons)
        cached = self._c_cache
        if not (
            cached is not None
            and cached[1] == soft_flags
            and cached[2] is scale
            and all(a is b for a, b in zip(cached[0], rows, strict=True))
            and all(not g.flags.writeable for g in rows)
        ):
            c_mat = np.concatenate(rows)
            soft = np.repeat(soft_flags, [c.lower.shape[0] for c in cons])
            cached = (rows, soft_flags, scale, c_mat, soft, {})
            self._c_cache = cached
        c_mat, soft, scaled = cached[3], cached[4], cached[5]
        fixed = (lower == upper) & ~soft
        key = fixed.tobytes()
        if key not in scaled:
            c_y, factor = _row_scale(c_mat[~fixed] * scale)
            c_y.flags.writeable = False
            scaled[key] = (c_y, factor)
        return c_mat, lower, upper, soft, fixed, *scaled[key]

    # --- proxsuite --------------------------------------------------------------------------
    def _qp(
        self, key: tuple, n: int, n_eq: int, n_in: int, feasible_at_zero: bool = False
    ) -> tuple[object, bool]:
        qp = self._qps.get((key, n, n_eq, n_in))
        if qp is not None:
            return qp, False
        qp = proxsuite.proxqp.dense.QP(n, n_eq, n_in)
        s = qp.settings
        s.eps_abs, s.eps_rel, s.verbose = EPS_ABS, EPS_REL, False
        s.max_iter, s.max_iter_in = MAX_ITER, MAX_ITER_IN
        if feasible_at_zero:
            # Levels below the first cannot be infeasible (z = 0 is feasible): a stricter
            # certificate tolerance avoids false verdicts at degenerate vertices.
            s.eps_primal_inf = EPS_PRIMAL_INFEASIBLE_LOWER
        s.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        self._qps[(key, n, n_eq, n_in)] = qp
        return qp, True

    def _budgeted_qp(self, *args: object, **kwargs: object) -> tuple[np.ndarray | None, int]:
        """:meth:`_solve_qp` if the deadline has not passed, else (None, 0) (module docstring)."""
        if time.perf_counter() > self._deadline_s:
            self.budget_exhausted = True
            return None, 0
        return self._solve_qp(*args, **kwargs)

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
        n, n_eq, n_in = h.shape[0], e_mat.shape[0], c_mat.shape[0]
        # The objective is scaled to a unit Hessian diagonal peak (same minimiser), so that the
        # absolute dual tolerance means the same for any weights (unless the caller did).
        peak = 1.0 if normalised or not n else float(abs(h.diagonal()).max())
        if peak != 1.0 and peak > 0.0 and np.isfinite(peak):
            h, g = h / peak, g / peak
        args = (
            h,
            g,
            e_mat if n_eq else None,
            e_vec if n_eq else None,
            c_mat if n_in else None,
            lower if n_in else None,
            upper if n_in else None,
        )
        iterations = 0
        qp_key = (key, n, n_eq, n_in)
        for _ in range(2):  # a warm start that fails is retried once from a cold start
            qp, new = self._qp(key, n, n_eq, n_in, feasible_at_zero)
            if new:
                qp.init(*args)
            elif n_in and self._last_c.get(qp_key) is c_mat:
                qp.update(*args[:4], None, *args[5:])  # C unchanged: proxsuite keeps its copy
            else:
                qp.update(*args)
            self._last_c[qp_key] = c_mat
            qp.solve()
            info, x = qp.results.info, qp.results.x
            iterations += int(info.iter)
            if info.status == _SOLVED and np.isfinite(x).all():
                return x.copy(), iterations
            self._qps.pop(qp_key, None)
            self._last_c.pop(qp_key, None)
            if new:
                break
        return None, iterations

    # --- the hierarchy ----------------------------------------------------------------------
    def solve(self, problem: Problem, deadline_s: float = math.inf) -> Solution:
        """Solve a problem (see the module docstring); never raises on a numerical failure.

        No QP starts after ``deadline_s`` (``time.perf_counter()`` seconds; module docstring);
        ``budget_exhausted`` then says so. The QPs are solved in scaled variables y = x ⊘ s,
        s = 1/√D (so ε ‖y‖² is the regularisation), with every constraint row scaled to unit
        ∞-norm (:meth:`scaled`); the check is done on the problem's own, unscaled matrices.
        """
        t0 = time.perf_counter()
        return self.solve_scaled(self.scaled(problem), deadline_s, t0)

    def scaled(self, problem: Problem) -> ScaledProblem:
        """The problem in scaled variables, as :meth:`solve_scaled` takes it.

        Fixed hard rows (l = u: a dead thruster) join the equalities.
        """
        scale = self._variable_scale(problem.metric)  # (n,)
        e_mat, e_vec = problem.stacked_equalities()
        c_mat, lower, upper, soft, fixed, c_y, row = self._inequalities(problem, scale)
        free = ~fixed
        if fixed.any():
            e_mat = np.vstack([e_mat, c_mat[fixed]])
            e_vec = np.concatenate([e_vec, lower[fixed]])
            c_f, l_f, u_f, soft_f = c_mat[free], lower[free], upper[free], soft[free]
        else:
            free = None
            c_f, l_f, u_f, soft_f = c_mat, lower, upper, soft
        e_y, e_vec_y = _row_normalised(e_mat * scale, e_vec)
        levels_y = []
        for lv in problem.levels:
            a, b = lv.stacked(problem.n)
            a *= scale
            levels_y.append((lv.priority, a, b))
        return ScaledProblem(
            scale,
            levels_y,
            problem.regularization,
            e_mat,
            e_vec,
            e_y,
            e_vec_y,
            ConstraintRows(c_mat, lower, upper, free),
            ConstraintRows(c_f, l_f, u_f, None),
            soft_f,
            c_y,
            row,
        )

    def solve_scaled(
        self, problem: ScaledProblem, deadline_s: float = math.inf, t0: float | None = None
    ) -> Solution:
        """Solve a problem already in scaled variables; see :meth:`solve`.

        From :meth:`scaled`, or from an assembly that writes the same arrays
        (:mod:`uvms_opt.hqp_assembly`).
        """
        t0 = time.perf_counter() if t0 is None else t0
        self._deadline_s, self.budget_exhausted = deadline_s, False
        n = problem.scale.shape[0]
        e_mat, e_vec, e_y, e_vec_y = problem.e_mat, problem.e_vec, problem.e_y, problem.e_vec_y
        c_f, l_f, u_f, _ = problem.free_rows
        soft_f, c_y, row, levels_y = problem.soft, problem.c_y, problem.row, problem.levels_y
        eps = problem.regularization
        status, message = "solved", ""
        lo_y, hi_y = l_f * row, u_f * row
        y, levels = self._hierarchy(
            levels_y, e_y, e_vec_y, c_y, lo_y, hi_y, eps, weighted=problem.weighted
        )
        slack = np.zeros(len(l_f))
        if y is None:
            widening = self._phase_one(e_y, e_vec_y, c_y, lo_y, hi_y, soft_f, eps)
            if widening is not None:
                slack_lo, slack_hi = widening[0] / row, widening[1] / row
                l_f, u_f = l_f - slack_lo, u_f + slack_hi
                slack = np.maximum(slack_lo, slack_hi)
                y, levels = self._hierarchy(
                    levels_y, e_y, e_vec_y, c_y, l_f * row, u_f * row, eps, tag="relaxed"
                )
                status = "relaxed"
                worst = int(np.argmax(slack))
                message = (
                    "hard constraints infeasible: soft rows widened by least-squares slack "
                    f"(largest {slack[worst]:.3g} on inequality row {worst})"
                )
        if y is None:
            if self.budget_exhausted:
                message = "step budget exhausted before the first level was solved"
            return self._failed(n, levels, t0, message or "QP failed at the first level")
        x = problem.scale * y
        if any(not lv.solved for lv in levels):
            status = "truncated" if status == "solved" else status
            dropped = [lv.priority for lv in levels if not lv.solved]
            why = " (step budget exhausted)" if self.budget_exhausted else ""
            message = (message + "; " if message else "") + f"levels {dropped} dropped{why}"
        eq_res, viol, cx = self._check(x, e_mat, e_vec, c_f, l_f, u_f)
        tol = self.check_tolerance
        eq_ok = eq_res <= tol * (1.0 + (abs(e_vec).max() if e_vec.size else 0.0))
        if not (np.isfinite(x).all() and eq_ok and viol <= 0.0):
            return self._failed(
                n,
                levels,
                t0,
                f"independent check failed: |Ex - e|_inf = {eq_res:.3g}, "
                f"inequality violation beyond tolerance {viol:.3g}",
            )
        c_mat, lower, upper, free = problem.all_rows
        if free is None:
            full_slack, cx_all = slack, cx
        else:
            full_slack = np.zeros(len(lower))
            full_slack[free] = slack
            cx_all = c_mat @ x
        return Solution(
            True,
            x,
            status,
            tuple(levels),
            eq_res,
            _violation(cx_all, lower, upper),
            full_slack,
            time.perf_counter() - t0,
            message,
        )

    def solve_or_raise(self, problem: Problem) -> Solution:
        """:meth:`solve`, raising :class:`~uvms_opt.errors.InfeasibleProblem` when not found.

        For offline use (feasibility checks, replaying a saved problem); the control loop uses
        :meth:`solve` and acts on the status instead.
        """
        solution = self.solve(problem)
        if not solution.found:
            raise InfeasibleProblem(solution.message, problem, solution)
        return solution

    def _failed(self, n: int, levels: list, t0: float, message: str) -> Solution:
        return Solution(
            False,
            np.zeros(n),
            "failed",
            tuple(levels),
            np.inf,
            np.inf,
            np.zeros(0),
            time.perf_counter() - t0,
            message,
        )

    def _check(
        self,
        x: np.ndarray,
        e_mat: np.ndarray,
        e_vec: np.ndarray,
        c_mat: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> tuple[float, float, np.ndarray]:
        """(‖E x − e‖∞, largest violation beyond the relative tolerance, C x) — recomputed here.

        The violation is max(l − C x − tol (1 + |l|), C x − u − tol (1 + |u|)) over the rows.
        """
        eq_res = float(np.abs(e_mat @ x - e_vec).max()) if e_vec.size else 0.0
        cx = c_mat @ x
        if not lower.size:
            return eq_res, 0.0, cx
        tol = self.check_tolerance
        below = lower - cx - tol * (1.0 + np.abs(lower))
        above = cx - upper - tol * (1.0 + np.abs(upper))
        return eq_res, float(np.maximum(below, above).max()), cx

    def _hierarchy(
        self,
        levels: list[tuple[int, np.ndarray, np.ndarray]],
        e_mat: np.ndarray,
        e_vec: np.ndarray,
        c_mat: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        eps: float,
        tag: str = "",
        weighted: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray | None, list[LevelResult]]:
        """Solve the levels in scaled variables (regularisation ε ‖y‖²).

        ``weighted``: the one level's normalised (H, g) when already computed
        (:class:`ScaledProblem`).
        """
        n = e_mat.shape[1]
        if len(levels) <= 1:
            prio, a, b = levels[0] if levels else (1, np.zeros((0, n)), np.zeros(0))
            normalised = weighted is not None
            if weighted is None:
                h = a.T @ a
                h.flat[:: n + 1] += eps
                weighted = (h, -(a.T @ b))
            y, it = self._budgeted_qp(
                ("w", tag), *weighted, e_mat, e_vec, c_mat, lower, upper, normalised=normalised
            )
            if y is None:
                return None, []
            return y, [LevelResult(prio, _norm(a @ y - b), it, 0, True)]
        # Strict: eliminate the equalities, then one QP per level in the remaining null space.
        if e_vec.size:
            # One SVD: the minimum-norm solution y = V_r S_r⁻¹ U_rᵀ e and the null space V_{r+1:}.
            u, sv, vt, rank = _svd(e_mat)
            y = vt[:rank].T @ ((u[:, :rank].T @ e_vec) / sv[:rank])
            basis = vt[rank:].T
        else:
            y, basis = np.zeros(n), np.eye(n)
        results: list[LevelResult] = []
        solved_any = False
        for k, (prio, a, b) in enumerate(levels):
            r = basis.shape[1]
            if r == 0 or a.shape[0] == 0:
                results.append(LevelResult(prio, _norm(a @ y - b), 0, r, True))
                continue
            az = a @ basis  # (m, r)
            hz = az.T @ az + eps * (basis.T @ basis)
            gz = az.T @ (a @ y - b) + eps * (basis.T @ y)
            cy = c_mat @ y
            lo_z, hi_z = lower - cy, upper - cy
            if solved_any:
                # Below the first level z = 0 is feasible by construction: keep it exactly so
                # (the level above met the bounds to the solver's tolerance only).
                lo_z, hi_z = np.minimum(lo_z, 0.0), np.maximum(hi_z, 0.0)
            cz = c_mat @ basis
            # Rows (nearly) orthogonal to the remaining freedom that z = 0 meets constrain
            # nothing but make the QP degenerate: drop them (their change is ≤ 1e-9 |z|).
            peak = np.abs(cz).max(axis=1)
            keep = (peak > DEGENERATE_ROW) | (lo_z > 0.0) | (hi_z < 0.0)
            # Unit rows again in the reduced variables (a zero row that is kept stays as it is).
            kept_peak = peak[keep]
            factor = 1.0 / np.where(kept_peak > 0.0, kept_peak, 1.0)
            cz = cz[keep] * factor[:, None]
            z, it = self._budgeted_qp(
                ("s", tag, k, int(np.count_nonzero(keep))),
                hz,
                gz,
                np.zeros((0, r)),
                np.zeros(0),
                cz,
                lo_z[keep] * factor,
                hi_z[keep] * factor,
                feasible_at_zero=solved_any,
            )
            if z is None:
                if not solved_any:
                    return None, results
                results.append(LevelResult(prio, _norm(a @ y - b), it, r, False))
                break
            solved_any = True
            y = y + basis @ z
            if k + 1 < len(levels):
                basis = basis @ _nullspace(az)
                dof_left = basis.shape[1]
            else:  # the last level: only the dimension left is reported
                dof_left = r - _rank(az)
            results.append(LevelResult(prio, _norm(a @ y - b), it, dof_left, True))
        if not solved_any and basis.shape[1]:
            # No level used the freedom: the regularisation alone places y within the bounds.
            r = basis.shape[1]
            cy = c_mat @ y
            z, _ = self._budgeted_qp(
                ("s", tag, "reg"),
                eps * (basis.T @ basis),
                eps * (basis.T @ y),
                np.zeros((0, r)),
                np.zeros(0),
                c_mat @ basis,
                lower - cy,
                upper - cy,
            )
            if z is None:
                return None, results
            y = y + basis @ z
        return y, results

    def _phase_one(
        self,
        e_mat: np.ndarray,
        e_vec: np.ndarray,
        c_mat: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        soft: np.ndarray,
        eps: float,
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Least-squares slack of the soft rows: min ‖s‖² + ε ‖y‖², hard rows kept.

        Returns:
            (widening of the lower bounds, widening of the upper bounds), each (m_in,) ≥ 0 in
            the scaled rows, or ``None`` when even the hard rows alone are infeasible.
        """
        n, m_s = e_mat.shape[1], int(np.sum(soft))
        if m_s == 0:
            return None
        # Variables [y (n); s (m_s)]: E y = e; hard l ≤ C y ≤ u; soft l ≤ C y + s ≤ u.
        h = np.zeros((n + m_s, n + m_s))
        h[np.diag_indices(n)] = eps
        h[n:, n:] = SLACK_WEIGHT * np.eye(m_s)
        e_ext = np.hstack([e_mat, np.zeros((e_mat.shape[0], m_s))])
        c_ext = np.hstack([c_mat, np.zeros((c_mat.shape[0], m_s))])
        c_ext[np.flatnonzero(soft), n + np.arange(m_s)] = 1.0
        sol, _ = self._budgeted_qp(("p1",), h, np.zeros(n + m_s), e_ext, e_vec, c_ext, lower, upper)
        if sol is None:
            return None
        cy = c_mat @ sol[:n]
        margin = RELAX_MARGIN * (1 + np.abs(cy))
        lo = np.where(soft, np.maximum(0.0, lower - cy + margin), 0.0)
        hi = np.where(soft, np.maximum(0.0, cy - upper + margin), 0.0)
        lo[lo <= margin] = 0.0
        hi[hi <= margin] = 0.0
        return lo, hi


def _violation(cx: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """Largest violation max(0, l − C x, C x − u) of the rows (0 without rows)."""
    if not lower.size:
        return 0.0
    return max(0.0, float(np.maximum(lower - cx, cx - upper).max()))


def _norm(v: np.ndarray) -> float:
    return math.sqrt(float(v @ v))


def _row_scale(mat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows scaled to unit ∞-norm, the row factors) (zero rows left as they are)."""
    if not mat.shape[0]:
        return mat, np.zeros(0)
    peak = abs(mat).max(axis=1)
    if peak.min() > 0.0:
        factor = 1.0 / peak
    else:
        factor = np.where(peak > 0, 1.0 / np.where(peak > 0, peak, 1.0), 1.0)
    return mat * factor[:, None], factor


def _row_normalised(mat: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows and right-hand side scaled together to unit ∞-norm rows."""
    scaled, factor = _row_scale(mat)
    return scaled, rhs * factor if factor.size else rhs
