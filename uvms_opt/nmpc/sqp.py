"""The tracking OCP solved to convergence: Gauss–Newton SQP with a merit line search.

For long horizons solved offline (the feasibility check's whole trajectory): the Gauss–Newton QP
of :mod:`uvms_opt.nmpc.rti` (compiled stage functions, the sparse QP by HPIPM, linear in N), then
a backtracking line search on the ℓ1 merit function

    φ(w) = ½‖r(w)‖² + μ ‖c(w)‖₁,   φ(w + αΔw) ≤ φ(w) + η α D,   D = gᵀΔw − μ ‖c‖₁

with the penalty raised when needed to μ ≥ (gᵀΔw + ½ Δwᵀ H Δw) / ((1 − ρ) ‖c‖₁) (Nocedal and
Wright, eq. 18.36, ρ = 1/2), so that Δw is a descent direction; η = 1e-4, α halved down to
:data:`MIN_STEP`. Gauss–Newton drops the residuals' and the dynamics' curvature from the
Hessian, not from the conditions it converges to: a fixed point (Δw = 0) is a KKT point of the
NLP ½‖r‖² s.t. gaps = 0 and the bounds. It stops when max |Δw| < :data:`STEP_TOLERANCE` with
every gap below :data:`GAP_TOLERANCE` (a KKT point), or once the step's first-order merit
decrease −D is below :data:`DECREASE_TOLERANCE` × (1 + φ) with the gaps below
:data:`GAP_TOLERANCE`: Gauss–Newton converges only linearly where the residuals stay large (a
trajectory the robot cannot follow) and then creeps along flat directions (redundant thrusters)
that no longer change the cost; or after ``max_iterations`` (not converged).
"""

from __future__ import annotations

import numpy as np

from uvms_opt.nmpc.hpipm_qp import HpipmQp
from uvms_opt.nmpc.linearisation import Linearisation
from uvms_opt.nmpc.ocp import Bounds, TrackingOcp
from uvms_opt.nmpc.rti import RtiResult

STEP_TOLERANCE = 1e-6
"""On max |Δw| (mixed units of the normalised problem: N, m, rad, m/s)."""
GAP_TOLERANCE = 1e-6
"""On the largest dynamics gap |F_k − x_{k+1}| [state units: m, rad, m/s, N]."""
DECREASE_TOLERANCE = 1e-5
"""On the first-order merit decrease of a step, relative to 1 + φ. On the 90 s approach under
the 75 % jet Gauss–Newton then creeps at 1–2e-6 per step (α = 1/4, the redundant thrusters):
stopping at 1e-5 (iteration ~60 instead of > 220) moves the cost by 5e-6 relative and the
maximum deviations by < 0.1 mm."""
MIN_STEP = 1.0 / 1024.0
ARMIJO = 1e-4
PENALTY_RHO = 0.5


class SqpSolver:
    """Gauss–Newton SQP with a line search for one :class:`TrackingOcp` (module docstring).

    Args:
        ocp: The OCP.
        max_iterations: SQP iterations at most.
        compile: Compile the stage functions (:class:`~uvms_opt.nmpc.linearisation.Linearisation`).
    """

    def __init__(self, ocp: TrackingOcp, max_iterations: int = 100, compile: bool = True) -> None:
        self.ocp, self.max_iterations = ocp, int(max_iterations)
        self.linearisation = Linearisation(ocp, compile)
        self.qp = HpipmQp(ocp)

    def reset(self) -> None:
        """Nothing to forget (each solve starts from its guess)."""

    def _evaluate(self, w: np.ndarray) -> tuple[float, float, float]:
        """Linearise at w; its cost, ‖gaps‖₁ and max |gap|."""
        lin = self.linearisation
        lin.evaluate_at(w)
        gaps = np.abs(lin.gaps)
        return lin.cost, float(np.sum(gaps)), float(np.max(gaps))

    def _model_terms(self, dw: np.ndarray) -> tuple[float, float]:
        """gᵀΔw and ΔwᵀHΔw of the current linearisation."""
        lin, ocp = self.linearisation, self.ocp
        z = np.concatenate([ocp.states(dw)[:-1], ocp.inputs(dw)], axis=1)  # (N, nz)
        x_n = dw[-ocp.nx :]
        slope = float(np.sum(lin.gradient * z) + lin.terminal_gradient @ x_n)
        curvature = float(
            np.einsum("ki,kij,kj->", z, lin.hessian, z) + x_n @ lin.terminal_hessian @ x_n
        )
        return slope, curvature

    def solve(
        self,
        w: np.ndarray,
        model_params: np.ndarray,
        target: np.ndarray,
        weights: np.ndarray,
        references: np.ndarray,
        bounds: Bounds,
        iterations: int | None = None,
    ) -> RtiResult:
        """Iterate from the guess ``w`` (``iterations`` overrides ``max_iterations``)."""
        lin = self.linearisation
        w = np.clip(np.asarray(w, dtype=float), bounds.lower, bounds.upper)
        lin.set_parameters(model_params, target, weights, references)
        cost, l1, gap = self._evaluate(w)
        penalty, qp_iterations, status = 1.0, 0, "not run"
        limit = self.max_iterations if iterations is None else int(iterations)
        for done in range(1, limit + 1):
            if not lin.finite():
                return RtiResult(
                    w, False, "non-finite linearisation", done, qp_iterations, cost, gap
                )
            step = self.qp.solve(lin, w, bounds)
            qp_iterations += step.iterations
            status = step.status
            if not step.success:
                return RtiResult(w, False, f"QP: {status}", done, qp_iterations, cost, gap)
            size = float(np.max(np.abs(step.dw)))
            if size < STEP_TOLERANCE and gap < GAP_TOLERANCE:
                return RtiResult(w, True, "converged", done, qp_iterations, cost, gap)
            slope, curvature = self._model_terms(step.dw)
            if l1 > 0.0:
                penalty = max(penalty, (slope + 0.5 * curvature) / ((1 - PENALTY_RHO) * l1))
            merit, descent = cost + penalty * l1, slope - penalty * l1
            if -descent < DECREASE_TOLERANCE * (1.0 + merit) and gap < GAP_TOLERANCE:
                return RtiResult(w, True, "converged (decrease)", done, qp_iterations, cost, gap)
            alpha = 1.0
            while True:
                trial = np.clip(w + alpha * step.dw, bounds.lower, bounds.upper)
                t_cost, t_l1, t_gap = self._evaluate(trial)
                if t_cost + penalty * t_l1 <= merit + ARMIJO * alpha * descent or alpha <= MIN_STEP:
                    break
                alpha *= 0.5
            w, cost, l1, gap = trial, t_cost, t_l1, t_gap
        return RtiResult(
            w, False, f"{limit} iterations, not converged", limit, qp_iterations, cost, gap
        )
