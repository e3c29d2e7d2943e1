"""Gauss–Newton SQP / real-time iterations on the tracking OCP.

One iteration at the guess w (the shifted previous solution): the stages' Gauss–Newton data
(:mod:`uvms_opt.nmpc.linearisation`, compiled C), then the QP

    min_Δw ½ Δwᵀ H Δw + gᵀ Δw   s.t.  ∂F_k Δz_k − Δx_{k+1} = −(F_k − x_{k+1}),  lb − w ≤ Δw ≤ ub − w

with H = blockdiag(J_kᵀ J_k + εI), g = [J_kᵀ r_k], and w ← w + Δw. With ``iterations = 1`` this is
the real-time iteration scheme; more iterations converge the Gauss–Newton SQP (full steps, no
globalisation: the guess is a shifted solution, close to the new one). The QP is solved either
condensed to the inputs (:mod:`uvms_opt.nmpc.condensed_qp`: about 180 variables at N = 20)
by DAQP or proxsuite dense (:mod:`uvms_opt.nmpc.dense_qp`), or in its sparse form by HPIPM
(:mod:`uvms_opt.nmpc.hpipm_qp`, linear in N, for long horizons); all give the same step
(within the tolerances ``benchmarks/bench_nmpc.py`` measures). No iteration starts after the
deadline: a first QP not solved by then fails the solve; later SQP iterations are dropped (the
iterate of the last solved QP is kept, ``status`` says so).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from uvms_opt.errors import ControllerError
from uvms_opt.nmpc.condensed_qp import CondensedQp
from uvms_opt.nmpc.hpipm_qp import HpipmQp
from uvms_opt.nmpc.linearisation import Linearisation
from uvms_opt.nmpc.ocp import Bounds, TrackingOcp
from uvms_opt.nmpc.params import QP_SOLVERS

STEP_TOLERANCE = 1e-6
"""Stop the SQP iterations once max |Δw| is below this (mixed units of a normalised problem)."""


@dataclasses.dataclass(frozen=True)
class RtiResult:
    """Outcome of :meth:`RtiSolver.solve`.

    Attributes:
        w: The new decision vector (n_w,) (the guess if the first QP failed).
        success: Every QP solved and everything is finite.
        status: The QP solver's status of the last QP (or the reason of the failure).
        iterations: SQP iterations done.
        qp_iterations: QP solver iterations, summed.
        cost: ½‖r‖² at the last linearisation point.
        max_gap: Largest dynamics gap |F_k − x_{k+1}| at the last linearisation.
        budget_exhausted: The deadline stopped the iterations (``status`` says where).
    """

    w: np.ndarray
    success: bool
    status: str
    iterations: int
    qp_iterations: int
    cost: float
    max_gap: float
    budget_exhausted: bool = False


class RtiSolver:
    """The RTI machinery for one :class:`TrackingOcp`, built once.

    Args:
        ocp: The OCP (its horizon and sizes fix the QP's structure).
        qp_solver: ``"proxsuite"``, ``"daqp"`` (condensed, dense) or ``"hpipm"`` (sparse,
            Riccati).
        compile: Compile the stage functions to C (cached on disk, :mod:`uvms_opt.codegen`);
            False, or a failed compilation, keeps CasADi's interpreter.

    Attributes:
        linearisation: The stage functions and their buffers (``compiled`` says which).
    """

    def __init__(self, ocp: TrackingOcp, qp_solver: str = "daqp", compile: bool = True) -> None:
        if qp_solver not in QP_SOLVERS:
            raise ControllerError(
                f"nmpc.qp_solver: unknown value {qp_solver!r}; valid: {', '.join(QP_SOLVERS)}"
            )
        self.ocp = ocp
        self.linearisation = Linearisation(ocp, compile)
        self.qp: CondensedQp | HpipmQp = (
            HpipmQp(ocp) if qp_solver == "hpipm" else CondensedQp(ocp, qp_solver)
        )

    def reset(self) -> None:
        """Forget the QP solver's warm start."""
        self.qp.reset()

    def solve(
        self,
        w: np.ndarray,
        model_params: np.ndarray,
        target: np.ndarray,
        weights: np.ndarray,
        references: np.ndarray,
        bounds: Bounds,
        iterations: int = 1,
        deadline_s: float = math.inf,
    ) -> RtiResult:
        """Run up to ``iterations`` Gauss–Newton SQP iterations from the guess ``w``.

        None starts after ``deadline_s`` (``time.perf_counter()`` seconds).
        """
        lin = self.linearisation
        w = np.clip(np.asarray(w, dtype=float), bounds.lower, bounds.upper)
        lin.set_parameters(model_params, target, weights, references)
        qp_iterations, status, cost, gap = 0, "not run", float("nan"), float("nan")
        done = 0
        for done in range(1, iterations + 1):
            if done > 1 and time.perf_counter() > deadline_s:
                status = f"step budget exhausted after {done - 1} of {iterations} iterations"
                return RtiResult(w, True, status, done - 1, qp_iterations, cost, gap, True)
            lin.evaluate_at(w)
            cost, gap = lin.cost, float(np.max(np.abs(lin.gaps)))
            if not lin.finite():
                reason = "non-finite linearisation"
                return RtiResult(w, False, reason, done, qp_iterations, cost, gap)
            step = self.qp.solve(lin, w, bounds, deadline_s)
            qp_iterations += step.iterations
            status = step.status
            if not step.success:
                late = time.perf_counter() > deadline_s
                return RtiResult(w, False, status, done, qp_iterations, cost, gap, late)
            w = np.clip(w + step.dw, bounds.lower, bounds.upper)
            if np.max(np.abs(step.dw)) < STEP_TOLERANCE:
                break
        return RtiResult(w, True, status, done, qp_iterations, cost, gap)
